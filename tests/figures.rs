//! Figures and report pages, read back as a reader of the paper (or a browser) would:
//! text size, what a sweep that loses the track still shows, PNG and PDF, and report.html
//! against table.csv.

mod common;

use common::{assert_exit, tracksim};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    common::scratch("figures", name)
}

/// The circle on the physics plant, To 0.1 and 0.05 s, up to 0.8 m/s (the paper's range)
/// and at 1.5 m/s, where every run loses the track; two seeds.
fn lossy_sweep() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("lossy");
        let o = tracksim(&[
            "sweep",
            "circle",
            "--plant",
            "physics",
            "--vref",
            "0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,1.5",
            "--to",
            "0.1,0.05",
            "--seeds",
            "2",
            "--format",
            "svg,png,pdf",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        dir
    })
}

/// A kinematic sweep beside it: Table 2's panel.
fn kinematic_sweep() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("kinematic");
        let o = tracksim(&[
            "sweep",
            "circle",
            "--plant",
            "kinematic,identified",
            "--tracker",
            "scaglia2010,pure_pursuit",
            "--vref",
            "0.1,0.7",
            "--log-y",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        dir
    })
}

/// A recorded lab run on physics, replayed with --plots and --report.
fn lab_report() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("lab");
        let log = dir.join("lab.mcap");
        assert_exit(
            &tracksim(&[
                "run",
                "lab",
                "--plant",
                "physics",
                "--out",
                log.to_str().unwrap(),
            ]),
            0,
        );
        let o = tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--report",
            dir.join("report").to_str().unwrap(),
            "--plots",
            dir.join("plots").to_str().unwrap(),
            "--format",
            "svg,png,pdf",
        ]);
        assert_exit(&o, 0);
        dir
    })
}

/// A pure-pursuit run (curvature, a quantity of its own unit) replayed with --plots.
fn pure_pursuit_plots() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("pure_pursuit");
        let log = dir.join("pp.mcap");
        let o = tracksim(&[
            "run",
            "circle",
            "--tracker",
            "pure_pursuit",
            "--out",
            log.to_str().unwrap(),
        ]);
        assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
        let o = tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--plots",
            dir.join("plots").to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        dir.join("plots")
    })
}

fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    out.sort();
    out
}

fn number(s: &str) -> f64 {
    s.trim_end_matches("px")
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {s}"))
}

/// Every text of `svg` and its width: (font sizes, width).
fn text_sizes(svg: &str) -> (Vec<(String, f64)>, f64) {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let root = doc.root_element();
    let width = number(root.attribute("width").unwrap());
    let texts = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| {
            let size = n
                .attribute("font-size")
                .map(number)
                .expect("every text names its size");
            (n.text().unwrap_or_default().to_string(), size)
        })
        .collect();
    (texts, width)
}

#[test]
fn every_svg_text_is_at_least_a_63rd_of_its_width() {
    let mut dirs = vec![
        lossy_sweep().to_path_buf(),
        kinematic_sweep().to_path_buf(),
        lab_report().join("report"),
        lab_report().join("plots"),
        pure_pursuit_plots().to_path_buf(),
    ];
    dirs.dedup();
    let mut seen = 0;
    for dir in &dirs {
        for path in files_with(dir, "svg") {
            let svg = std::fs::read_to_string(&path).unwrap();
            let (texts, width) = text_sizes(&svg);
            assert!(!texts.is_empty(), "{}: no text", path.display());
            for (text, size) in texts {
                assert!(
                    size >= width / 63.0,
                    "{}: {text:?} is {size} px on a {width} px figure (under {:.2})",
                    path.display(),
                    width / 63.0
                );
            }
            seen += 1;
        }
    }
    // xy, error, xy_t, headings, v_w, wheels (+ tracker) of two runs, two sweep figures.
    assert!(seen >= 14, "{seen} figures");
    // tracker.svg of pure pursuit has its curvature in 1/m, the lengths in m.
    let tracker = std::fs::read_to_string(pure_pursuit_plots().join("tracker.svg")).unwrap();
    assert!(tracker.contains("curvature (1/m)") && tracker.contains("length (m)"));
}

/// The pixel box of the panel's frame: the one unfilled black rectangle.
fn frame(doc: &roxmltree::Document) -> (f64, f64, f64, f64) {
    let frames: Vec<_> = doc
        .descendants()
        .filter(|n| {
            n.tag_name().name() == "rect"
                && n.attribute("fill") == Some("none")
                && n.attribute("stroke") == Some("#000000")
        })
        .map(|n| {
            let a = |k: &str| number(n.attribute(k).unwrap());
            (a("x"), a("y"), a("width"), a("height"))
        })
        .collect();
    assert_eq!(frames.len(), 1, "one panel, one frame: {frames:?}");
    frames[0]
}

#[test]
fn a_sweep_that_loses_the_track_still_shows_table_1_and_our_line_over_half_the_height() {
    let dir = lossy_sweep();
    let svg = std::fs::read_to_string(dir.join("max_error.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    // Some runs lost the track: at 1.5 m/s they are off by metres.
    let text: String = doc
        .descendants()
        .filter(|n| n.is_text())
        .map(|n| n.text().unwrap())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(text.contains("4 of 36 runs lost the track"), "{text}");
    let (x, y, w, h) = frame(&doc);
    let inside = |px: f64, py: f64| px >= x && px <= x + w && py >= y - 1.0 && py <= y + h + 1.0;
    // Table 1: the hollow black circles inside the frame.
    let table_1: Vec<f64> = doc
        .descendants()
        .filter(|n| {
            n.tag_name().name() == "circle"
                && n.attribute("fill") == Some("none")
                && n.attribute("stroke") == Some("#000000")
        })
        .map(|n| {
            (
                number(n.attribute("cx").unwrap()),
                number(n.attribute("cy").unwrap()),
            )
        })
        .filter(|&(cx, cy)| inside(cx, cy))
        .map(|(_, cy)| cy)
        .collect();
    assert_eq!(table_1.len(), 8, "Table 1's eight points");
    // Our To = 0.1 s line: the first series colour (Okabe–Ito blue), solid.
    let ours: Vec<f64> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline" && n.attribute("stroke") == Some("#0072B2"))
        .flat_map(|n| {
            n.attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (a, b) = p.split_once(',').unwrap();
                    (number(a), number(b))
                })
                .collect::<Vec<_>>()
        })
        .filter(|&(px, py)| inside(px, py))
        .map(|(_, py)| py)
        .collect();
    assert!(
        ours.len() >= 8,
        "our To = 0.1 s line: {} points",
        ours.len()
    );
    let span = |v: &[f64]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    assert!(
        span(&table_1) >= 0.5 * h,
        "Table 1 spans {} of {h} px",
        span(&table_1)
    );
    assert!(
        span(&ours) >= 0.5 * h,
        "To = 0.1 s spans {} of {h} px",
        span(&ours)
    );
    // The lost runs are triangles on the top edge, not points metres up.
    let triangles_on_top = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polygon")
        .filter(|n| {
            n.attribute("points").unwrap().split_whitespace().any(|p| {
                let (_, b) = p.split_once(',').unwrap();
                (number(b) - y).abs() < 15.0
            })
        })
        .count();
    assert!(triangles_on_top >= 2, "{triangles_on_top} clipped markers");
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn png_and_pdf_are_the_svg_at_seven_inches() {
    let mut checked = 0;
    for dir in [lossy_sweep().to_path_buf(), lab_report().join("plots")] {
        for svg_path in files_with(&dir, "svg") {
            let svg = std::fs::read_to_string(&svg_path).unwrap();
            let (_, width) = text_sizes(&svg);
            let doc = roxmltree::Document::parse(&svg).unwrap();
            let height = number(doc.root_element().attribute("height").unwrap());
            let png = std::fs::read(svg_path.with_extension("png")).unwrap();
            // 7 in at 300 dpi, the height in proportion.
            assert_eq!(
                png_size(&png),
                (2100, (2100.0 * height / width).round() as u32),
                "{}",
                svg_path.display()
            );
            // And it decodes, to an image that is not blank.
            let img = image::load_from_memory(&png).unwrap().to_luma8();
            assert!(img.pixels().any(|p| p.0[0] < 64), "{}", svg_path.display());
            let pdf = std::fs::read(svg_path.with_extension("pdf")).unwrap();
            assert!(pdf.starts_with(b"%PDF-"), "{}", svg_path.display());
            // 7 in wide, so that its text is at least 8 pt at its own size.
            let text = String::from_utf8_lossy(&pdf);
            let media_box: Vec<f64> = text
                .split_once("/MediaBox [")
                .and_then(|(_, rest)| rest.split_once(']'))
                .map(|(numbers, _)| numbers.split_whitespace().map(number).collect())
                .unwrap_or_default();
            assert_eq!(media_box.len(), 4, "{}", svg_path.display());
            assert!((media_box[2] - 504.0).abs() < 0.01, "{media_box:?}");
            assert!(
                (media_box[3] - 504.0 * height / width).abs() < 0.01,
                "{media_box:?}"
            );
            assert!(
                pdf.windows(5).rev().take(64).any(|w| w == b"%%EOF"),
                "{}",
                svg_path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 7, "{checked}");
}

#[test]
fn figures_and_pages_are_the_same_bytes_every_time() {
    let a = scratch("same_a");
    let b = scratch("same_b");
    let log = lab_report().join("lab.mcap");
    for d in [&a, &b] {
        let o = tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--report",
            d.to_str().unwrap(),
            "--format",
            "svg,png,pdf",
        ]);
        assert_exit(&o, 0);
    }
    let names: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(names.len() > 3 * 6, "{names:?}");
    for n in names {
        let (x, y) = (
            std::fs::read(a.join(&n)).unwrap(),
            std::fs::read(b.join(&n)).unwrap(),
        );
        assert!(x == y, "{n:?} differs");
    }
}

#[test]
fn bad_figure_flags_are_bad_input() {
    let dir = scratch("bad");
    for (args, says) in [
        (vec!["--format", "svg,gif"], "--format"),
        (vec!["--format", "svg,svg"], "--format"),
        (vec!["--lost-above-mm", "0"], "--lost-above-mm"),
        (vec!["--lost-above-mm", "nan"], "--lost-above-mm"),
    ] {
        let mut all = vec![
            "sweep",
            "circle",
            "--vref",
            "0.3",
            "--out",
            dir.to_str().unwrap(),
        ];
        all.extend(args.iter());
        let o = tracksim(&all);
        assert_exit(&o, 2);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        // Nothing ran.
        assert!(!dir.join("points").exists(), "{args:?}");
    }
    let log = lab_report().join("lab.mcap");
    let o = tracksim(&[
        "replay",
        log.to_str().unwrap(),
        "--plots",
        dir.to_str().unwrap(),
        "--format",
        "jpeg",
    ]);
    assert_exit(&o, 2);
}

mod report_html {
    use super::*;
    use scraper::{ElementRef, Html, Selector};

    fn sel(s: &str) -> Selector {
        Selector::parse(s).unwrap()
    }

    fn page(path: &Path) -> Html {
        let text = std::fs::read_to_string(path).unwrap();
        // Self-contained: nothing is fetched from anywhere.
        for fetch in ["http://", "https://", "<script", "<link", "src=", "@import"] {
            let found = text
                .match_indices(fetch)
                .map(|(at, _)| &text[at.saturating_sub(40)..(at + 60).min(text.len())])
                .find(|ctx| !ctx.contains("xmlns=\"http://www.w3.org/2000/svg\""));
            assert!(found.is_none(), "{}: {fetch} in {found:?}", path.display());
        }
        Html::parse_document(&text)
    }

    fn cells(row: ElementRef) -> Vec<ElementRef> {
        row.select(&sel("td")).collect()
    }

    #[test]
    fn a_sweeps_page_has_its_table_as_the_csv_its_figure_and_its_lost_runs() {
        let dir = lossy_sweep();
        let html = page(&dir.join("report.html"));
        let csv = std::fs::read_to_string(dir.join("table.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let headings: Vec<String> = html
            .select(&sel("table#results th"))
            .map(|th| th.value().attr("data-column").unwrap().to_string())
            .collect();
        assert_eq!(headings, header);
        let rows: Vec<ElementRef> = html
            .select(&sel("table#results tr"))
            .filter(|r| r.select(&sel("td")).next().is_some())
            .collect();
        let csv_rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), csv_rows.len());
        assert_eq!(rows.len(), 18);
        for (row, want) in rows.iter().zip(&csv_rows) {
            let tds = cells(*row);
            assert_eq!(tds.len(), want.len());
            for (td, want) in tds.iter().zip(want) {
                // The exact figure, as the CSV has it, and the shown one rounded from it.
                assert_eq!(td.value().attr("data-value"), Some(*want));
                let shown: String = td.text().collect();
                if let (Ok(exact), Ok(shown)) = (want.parse::<f64>(), shown.parse::<f64>()) {
                    assert!(
                        (exact - shown).abs() <= 5e-4 * exact.abs().max(1.0),
                        "{shown} vs {exact}"
                    );
                } else if want.is_empty() {
                    assert_eq!(shown, "—");
                } else {
                    assert_eq!(shown, *want);
                }
            }
        }
        // Beside the paper: Table 1's figures at To = 0.1 s.
        let paper: Vec<f64> = html
            .select(&sel("table#paper tr"))
            .filter_map(|r| {
                let tds = cells(r);
                tds.get(4)
                    .and_then(|td| td.value().attr("data-value")?.parse().ok())
            })
            .collect();
        let mut expected: Vec<f64> = tracksim::study::paper::TABLE_1
            .iter()
            .map(|(_, e)| e * 1e3)
            .collect();
        let mut got = paper.clone();
        got.sort_by(f64::total_cmp);
        got.dedup();
        expected.sort_by(f64::total_cmp);
        assert_eq!(got, expected);
        // The figure, inline, with its caption.
        let figures: Vec<ElementRef> = html.select(&sel("figure")).collect();
        assert_eq!(figures.len(), 1);
        assert!(figures[0].select(&sel("svg")).next().is_some());
        assert_eq!(figures[0].value().attr("data-file"), Some("max_error.svg"));
        let caption: String = figures[0]
            .select(&sel("figcaption"))
            .next()
            .unwrap()
            .text()
            .collect();
        assert!(caption.contains("kx = 0.9"), "{caption}");
        // The lost runs, listed: those of 1.5 m/s.
        let lost: Vec<String> = html
            .select(&sel("ul#lost li"))
            .map(|li| li.text().collect())
            .collect();
        assert_eq!(lost.len(), 4, "{lost:?}");
        assert!(lost.iter().all(|l| l.contains("-v1.5-")), "{lost:?}");
        // The settings name the grid.
        let settings: String = html
            .select(&sel("table.settings"))
            .next()
            .unwrap()
            .text()
            .collect();
        for s in ["physics", "0.05", "0.1", "0, 1", "scaglia2010", "kx = 0.9"] {
            assert!(settings.contains(s), "{s}: {settings}");
        }
    }

    #[test]
    fn a_merged_sweep_has_the_same_page() {
        let merged = scratch("merged");
        let o = tracksim(&[
            "sweep",
            "merge",
            lossy_sweep().to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        let a = std::fs::read_to_string(lossy_sweep().join("report.html")).unwrap();
        let b = std::fs::read_to_string(merged.join("report.html")).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn a_runs_page_has_its_criteria_its_figures_and_the_paper() {
        let dir = lab_report();
        let html = page(&dir.join("report").join("report.html"));
        let log = dir.join("lab.mcap");
        let o = tracksim(&["replay", log.to_str().unwrap(), "--json"]);
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let criteria = report["criteria"].as_array().unwrap();
        let rows: Vec<ElementRef> = html
            .select(&sel("table#criteria tr"))
            .filter(|r| r.select(&sel("td")).next().is_some())
            .collect();
        assert_eq!(rows.len(), criteria.len());
        for (row, c) in rows.iter().zip(criteria) {
            let tds = cells(*row);
            let name: String = tds[0].text().collect();
            assert_eq!(name, c["name"].as_str().unwrap());
            let value = tds[1].value().attr("data-value").unwrap();
            match c["value"].as_f64() {
                Some(v) => assert_eq!(value.parse::<f64>().unwrap(), v),
                None => assert_eq!(value, ""),
            }
        }
        // Every figure written beside the page is inline in it.
        let svgs = files_with(&dir.join("report"), "svg");
        let inline: Vec<String> = html
            .select(&sel("figure"))
            .map(|f| f.value().attr("data-file").unwrap().to_string())
            .collect();
        let files: Vec<String> = svgs
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        let mut sorted = inline.clone();
        sorted.sort();
        assert_eq!(sorted, files);
        assert_eq!(html.select(&sel("figure svg")).count(), files.len());
        // The RunReport's figures, as its JSON has them.
        let max_error = html
            .select(&sel("table#figures-table tr"))
            .find(|r| r.text().collect::<String>().starts_with("max_error_m"))
            .map(|r| {
                cells(r)[1]
                    .value()
                    .attr("data-value")
                    .unwrap()
                    .parse::<f64>()
                    .unwrap()
            });
        assert_eq!(max_error, report["max_error_m"].as_f64());
        let paper: String = html
            .select(&sel("section#beside-the-paper"))
            .next()
            .unwrap()
            .text()
            .collect();
        // The lab's Vref (0.37 m/s) is none of Table 1's.
        let vref = report["vref_m_per_s"].as_f64().unwrap();
        let none = format!("reports no figure for this plant at Vref = {vref} m/s");
        assert!(
            paper.contains(&none) || paper.contains("Table 1"),
            "{paper}"
        );
    }
}

/// The review's cases: what the figures must hold on grids other than the default.
mod odd_grids {
    use super::*;

    fn elements<'a>(doc: &'a roxmltree::Document, tag: &str) -> Vec<roxmltree::Node<'a, 'a>> {
        doc.descendants()
            .filter(|n| n.tag_name().name() == tag)
            .collect()
    }

    #[test]
    fn the_papers_markers_are_hollow_and_ours_filled_whatever_the_to_values() {
        let dir = scratch("three_to");
        let o = tracksim(&[
            "sweep",
            "circle",
            "--plant",
            "physics",
            "--to",
            "0.2,0.15,0.1,0.05",
            "--vref",
            "0.2,0.4",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        let svg = std::fs::read_to_string(dir.join("max_error.svg")).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        // Nothing but text is filled black: the paper's markers are outlines.
        for tag in ["circle", "polygon", "rect"] {
            let black = elements(&doc, tag)
                .iter()
                .filter(|n| n.attribute("fill") == Some("#000000"))
                .count();
            assert_eq!(black, 0, "{tag}s filled black");
        }
        // Table 1 at To = 0.1 s, the third To: hollow diamonds, 8 and one in the legend.
        let outlines = elements(&doc, "polyline")
            .iter()
            .filter(|n| n.attribute("stroke") == Some("#000000"))
            .filter(|n| n.attribute("points").unwrap().split_whitespace().count() == 5)
            .count();
        assert_eq!(outlines, 8 + 1);
        // Ours are filled, in the series colours; no To is drawn with the lost runs'
        // triangle (no run is lost here, so no triangle at all).
        let filled = elements(&doc, "polygon").len() + elements(&doc, "circle").len();
        assert!(filled >= 4 * 2, "{filled}");
        let triangles = elements(&doc, "polygon")
            .iter()
            .filter(|n| n.attribute("points").unwrap().split_whitespace().count() == 3)
            .count();
        assert_eq!(triangles, 0);
    }

    fn numeric_labels(svg: &str) -> Vec<String> {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants()
            .filter(|n| n.tag_name().name() == "text")
            .filter_map(|n| n.text())
            .map(|t| t.trim().to_string())
            .filter(|t| t.replace('−', "-").parse::<f64>().is_ok())
            .collect()
    }

    #[test]
    fn flat_and_near_zero_series_get_ticks_that_differ_and_read_plainly() {
        let dir = scratch("line");
        let log = dir.join("line.mcap");
        assert_exit(
            &tracksim(&[
                "run",
                "line",
                "--plant",
                "kinematic",
                "--out",
                log.to_str().unwrap(),
            ]),
            0,
        );
        let plots = dir.join("plots");
        let o = tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--plots",
            plots.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        // One panel: every tick label differs (the heading is flat at 0.885067 rad).
        let headings =
            numeric_labels(&std::fs::read_to_string(plots.join("headings.svg")).unwrap());
        let mut unique = headings.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), headings.len(), "{headings:?}");
        // W is round-off about zero: no tick reads like 1.292e−26.
        let v_w = numeric_labels(&std::fs::read_to_string(plots.join("v_w.svg")).unwrap());
        assert!(v_w.iter().all(|t| !t.contains('e')), "{v_w:?}");
        assert!(v_w.contains(&"0".to_string()), "{v_w:?}");
    }

    #[test]
    fn stacked_panels_share_their_time_axis() {
        let plots = lab_report().join("plots");
        for name in ["v_w", "xy_t"] {
            let svg = std::fs::read_to_string(plots.join(format!("{name}.svg"))).unwrap();
            let doc = roxmltree::Document::parse(&svg).unwrap();
            let frames: Vec<(String, String)> = elements(&doc, "rect")
                .iter()
                .filter(|n| {
                    n.attribute("fill") == Some("none") && n.attribute("stroke") == Some("#000000")
                })
                .map(|n| {
                    (
                        n.attribute("x").unwrap().into(),
                        n.attribute("width").unwrap().into(),
                    )
                })
                .collect();
            assert_eq!(frames.len(), 2, "{name}");
            assert_eq!(frames[0], frames[1], "{name}: panels' x and width");
        }
    }

    #[test]
    fn shards_writing_one_directory_at_once_all_succeed() {
        let dir = scratch("shards_at_once");
        // Started together, then waited for: the four write study.json at once.
        let children: Vec<_> = (0..4)
            .map(|s| {
                std::process::Command::new(env!("CARGO_BIN_EXE_tracksim"))
                    .args(["sweep", "circle", "--plant", "kinematic"])
                    .args(["--vref", "0.2,0.3,0.4,0.5", "--to", "0.1"])
                    .args(["--shard", &format!("{s}/4"), "--out", dir.to_str().unwrap()])
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert_exit(&o, 0);
        }
        assert!(dir.join("study.json").is_file());
    }

    #[test]
    fn an_empty_merge_is_bad_input() {
        let dir = scratch("empty_merge");
        std::fs::create_dir_all(dir.join("points")).unwrap();
        let o = tracksim(&["sweep", "merge", dir.to_str().unwrap()]);
        assert_exit(&o, 2);
        assert!(String::from_utf8_lossy(&o.stderr).contains("no point results"));
        assert!(!dir.join("report.html").exists());
    }

    #[test]
    fn a_runs_page_writes_bounds_as_signs_and_counts_as_integers() {
        let html =
            std::fs::read_to_string(lab_report().join("report").join("report.html")).unwrap();
        let doc = scraper::Html::parse_document(&html);
        let row = scraper::Selector::parse("table#criteria tr").unwrap();
        let td = scraper::Selector::parse("td").unwrap();
        for r in doc.select(&row).skip(1) {
            let cells: Vec<String> = r.select(&td).map(|c| c.text().collect()).collect();
            assert!(cells[2] == "≤" || cells[2] == "≥", "{cells:?}");
        }
        let steps = doc
            .select(&scraper::Selector::parse("table#figures-table tr").unwrap())
            .find(|r| r.text().collect::<String>().starts_with("steps"))
            .map(|r| r.select(&td).nth(1).unwrap().text().collect::<String>())
            .unwrap();
        assert!(steps.parse::<u64>().is_ok(), "{steps}");
    }
}

#[test]
fn a_long_runs_time_series_are_thinned_to_the_pixels_they_fill() {
    let dir = scratch("long_run");
    let world = dir.join("long_circle.toml");
    let text = tracksim::world::builtin_text("circle")
        .unwrap()
        .replace("duration = 35.0", "duration = 3000.0");
    std::fs::write(&world, text).unwrap();
    let log = dir.join("long.mcap");
    assert_exit(
        &tracksim(&[
            "run",
            world.to_str().unwrap(),
            "--out",
            log.to_str().unwrap(),
        ]),
        0,
    );
    let plots = dir.join("plots");
    assert_exit(
        &tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--plots",
            plots.to_str().unwrap(),
        ]),
        0,
    );
    let svg = std::fs::read_to_string(plots.join("error.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let (_, _, width, _) = frame(&doc);
    let longest = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .map(|n| n.attribute("points").unwrap().split_whitespace().count())
        .max()
        .unwrap();
    // 30 000 samples; at most four points a pixel column, and still a line.
    assert!(
        longest <= 4 * width as usize + 4,
        "{longest} points over {width} px"
    );
    assert!(longest > 100, "{longest}");
}

/// A legend entry as greyscale shows it: dash, marker shape, hollow or filled, and its
/// grey level in tenths (Rec. 601 luma).
fn greyscale_key(mark: &tracksim::figure::chart::Mark) -> String {
    use tracksim::figure::chart::Mark;
    let grey = |c: plotters::style::RGBColor| {
        ((0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2)) / 25.5).round()
    };
    match mark {
        Mark::Line(s) => format!("line {:?} {}", s.dash, grey(s.colour)),
        Mark::MarkedLine { stroke, shape } => {
            format!("line {:?} {shape:?} {}", stroke.dash, grey(stroke.colour))
        }
        Mark::Points {
            shape,
            colour,
            hollow,
        } => format!("points {shape:?} {hollow} {}", grey(*colour)),
        other => format!("{other:?}"),
    }
}

#[test]
fn every_series_of_a_sweep_legend_reads_apart_in_greyscale() {
    // Both panels' kinds side by side: the unicycle (between samples, Table 2) and the
    // physics robot (at samples, Table 1), two To each.
    let dir = scratch("legend");
    let o = tracksim(&[
        "sweep",
        "circle",
        "--plant",
        "kinematic,physics",
        "--vref",
        "0.2,0.6",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_exit(&o, 0);
    let results = tracksim::study::sweep::collect(std::slice::from_ref(&dir)).unwrap();
    let registry = tracksim::registry::Registry::builtin();
    let figure =
        tracksim::figure::sweep::figure(&results, None, &registry, Default::default()).figure;
    let mut entries: Vec<(String, String)> = Vec::new();
    for series in figure.panels.iter().flat_map(|p| &p.series) {
        if let Some(name) = &series.name {
            if !entries.iter().any(|(n, _)| n == name) {
                entries.push((name.clone(), greyscale_key(&series.mark)));
            }
        }
    }
    // tracksim at and between samples, two To each; Table 1; Table 2 at two To.
    assert!(entries.len() >= 7, "{entries:#?}");
    for (i, (name, key)) in entries.iter().enumerate() {
        for (other, other_key) in &entries[..i] {
            assert_ne!(
                key, other_key,
                "{name} and {other} look the same in greyscale"
            );
        }
    }
    // The caption is once on the page: the inline figure is drawn without it.
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        figure.caption[0].starts_with("Lines: the mean"),
        "{:?}",
        figure.caption
    );
    assert_eq!(page.matches("Lines: the mean").count(), 1);
    // The SVG file keeps it, for a figure on its own.
    let svg = std::fs::read_to_string(dir.join("max_error.svg")).unwrap();
    assert_eq!(svg.matches("Lines: the mean").count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}
