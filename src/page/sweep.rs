//! A sweep's `report.html`: its settings, the figure, the comparison with the paper, the
//! whole table, and the points that failed or lost the track.

use super::{document, figure, number};
use crate::figure::style::tick;
use crate::figure::sweep::{LostRun, SweepStyle};
use crate::figure::Drawn;
use crate::study::sweep::{
    band_cells, row_cells, share_cells, share_columns, PointResult, Row, StudyRecord, BAND_COLUMNS,
    COLUMNS, SHARES_METHOD,
};
use maud::{html, Markup};

/// What a sweep's page shows.
pub struct SweepPage<'a> {
    /// The world's name, as the sweep's points name it.
    pub world: &'a str,
    /// The sweep's `study.json`, if it has one (its settings).
    pub study: Option<&'a StudyRecord>,
    /// The study's world, parsed again, if it was recorded (for its gains).
    pub parsed: Option<&'a crate::world::World>,
    /// Every point's result.
    pub results: &'a [PointResult],
    /// The comparison table's rows.
    pub rows: &'a [Row],
    /// The figures drawn, shown in order.
    pub figures: &'a [Drawn],
    /// The runs that lost the track, listed.
    pub lost: &'a [LostRun],
    /// How the figure was drawn (its lost-track threshold).
    pub style: SweepStyle,
}

/// The distinct values of one axis of the grid, in order of first appearance, as text.
fn values<T: ToString>(results: &[PointResult], f: impl Fn(&PointResult) -> T) -> String {
    let mut seen: Vec<String> = Vec::new();
    for r in results {
        let v = f(r).to_string();
        if !seen.contains(&v) {
            seen.push(v);
        }
    }
    seen.join(", ")
}

fn settings(p: &SweepPage) -> Markup {
    let world = p.parsed;
    let mut trackers: Vec<_> = Vec::new();
    for r in p.results {
        if !trackers.contains(&r.point.tracker) {
            trackers.push(r.point.tracker.clone());
        }
    }
    if let Some(w) = world {
        trackers.sort_by_key(|t| (w.registry().tracker_rank(t), t.clone()));
    } else {
        trackers.sort();
    }
    let mut vrefs: Vec<f64> = p.results.iter().map(|r| r.point.vref).collect();
    vrefs.sort_by(f64::total_cmp);
    vrefs.dedup();
    let seeds = values(p.results, |r| r.point.seed);
    html! {
        table.settings {
            tr { th { "world" } td { (p.world) } }
            @if let Some(w) = world {
                tr { th { "description" } td { (w.description) } }
                @for t in &trackers {
                    tr { th { "gains, " (t) } td { (w.describe_tracker(t)) } }
                }
                tr { th { "world's Vref, To" } td { (w.reference.vref()) " m/s, " (w.to) " s" } }
            } @else {
                tr { th { "gains" } td { "not recorded with this sweep (no study.json)" } }
            }
            tr { th { "plants" } td { (values(p.results, |r| r.point.plant.clone())) } }
            tr { th { "trackers" } td { (values(p.results, |r| r.point.tracker.clone())) } }
            tr { th { "To (s)" } td { (values(p.results, |r| r.point.to)) } }
            tr { th { "Vref (m/s)" } td { (vrefs.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")) } }
            tr { th { "seeds run" } td { (seeds) } }
            tr { th { "points" } td { (p.results.len()) } }
            tr { th { "lost the track" } td { "max error above " (tick(p.style.lost_above_mm)) " mm" } }
            @if let Some(s) = p.study {
                tr { th { "--set" } td {
                    @if s.sets.is_empty() { "none" }
                    @for (table, name, value) in &s.sets { code { (table) "." (name) "=" (value) } " " }
                } }
                tr { th { "tracksim" } td { (s.tracksim_version) } }
            }
        }
        @if let Some(s) = p.study {
            details {
                summary { "The world file, resolved" }
                pre { (s.world_toml) }
            }
        }
    }
}

/// Our figure beside the paper's, for every cell the paper has one for.
fn beside_the_paper(rows: &[Row]) -> Markup {
    let with_paper: Vec<&Row> = rows.iter().filter(|r| r.paper_mm.is_some()).collect();
    html! {
        @if with_paper.is_empty() {
            p { "None of this sweep's cells has a figure in the paper (Table 1: physics and identified plants, To = 0.1 s; Table 2: kinematic plant, To = 0.1 and 0.05 s at 0.1 and 0.7 m/s)." }
        } @else {
            p { "Table 1 is the real Pioneer 2DX's max error on the circle at To = 0.1 s, beside our robots with firmware (max error by the tracker's pose, mean over seeds). Table 2 is the paper's simulation of the ideal unicycle, beside our kinematic plant's error between samples." }
            table #paper {
                tr { th { "tracker" } th { "plant" } th { "To (s)" } th { "Vref (m/s)" } th { "paper (mm)" } th { "tracksim (mm)" } th { "tracksim / paper" } }
                @for r in &with_paper {
                    @let ours = r.compared_mm();
                    tr {
                        td { (r.tracker) } td { (r.plant) } td.n { (r.to) } td.n { (r.vref) }
                        (number(r.paper_mm, 4)) (number(ours, 4)) (number(r.ratio, 3))
                    }
                }
            }
        }
    }
}

/// The whole table, as `table.csv` has it.
fn results_table(rows: &[Row]) -> Markup {
    // `sweep --posterior`'s band columns, as `table.csv` has them.
    let banded = rows.iter().any(|r| r.max_error_band_m.is_some());
    html! {
        table #results {
            tr {
                @for (csv, heading) in COLUMNS { th data-column=(csv) { (heading) } }
                @if banded { @for (csv, heading) in BAND_COLUMNS { th data-column=(csv) { (heading) } } }
            }
            @for r in rows {
                @let (names, figures) = row_cells(r);
                tr.fail[r.ours.failed > 0] {
                    @for n in &names { td data-value=(n) { (n) } }
                    @for (k, v) in figures.iter().enumerate() {
                        // The ratio is dimensionless; three decimals read better.
                        (number(*v, if k == 6 { 3 } else { 4 }))
                    }
                    @if banded { @for v in band_cells(r) { (number(v, 4)) } }
                }
            }
        }
    }
}

/// `sweep --posterior`'s sensitivities, as `sensitivities.md` has them; nothing for a
/// sweep without a posterior.
fn sensitivities(rows: &[Row]) -> Markup {
    let Some(columns) = share_columns(rows) else {
        return html! {};
    };
    html! {
        section #sensitivities {
            h2 { "Sensitivities" }
            p { (SHARES_METHOD) " As " code { "sensitivities.md" } "." }
            table #shares {
                tr {
                    @for h in ["tracker", "plant", "To (s)", "Vref (m/s)"] { th { (h) } }
                    @for c in &columns { th { (c) } }
                }
                @for r in rows.iter().filter(|r| r.band_shares.is_some()) {
                    tr {
                        td { (r.tracker) } td { (r.plant) } td { (r.to) } td { (r.vref) }
                        @for v in share_cells(r, &columns) { (number(v.map(|v| 100.0 * v), 0)) }
                    }
                }
            }
        }
    }
}

fn failures(p: &SweepPage) -> Markup {
    let failed: Vec<&PointResult> = p.results.iter().filter(|r| r.status != "done").collect();
    html! {
        h3 { "Points that failed to run (" (failed.len()) ")" }
        @if failed.is_empty() { p { "None." } }
        @else {
            ul #failed { @for r in &failed {
                li { code { (r.point.id) } ": " (r.error.as_deref().unwrap_or("failed")) }
            } }
        }
        h3 { "Runs that lost the track (" (p.lost.len()) ")" }
        @if p.lost.is_empty() { p { "None: every run stayed within " (tick(p.style.lost_above_mm)) " mm." } }
        @else {
            p { "Their max error is above " (tick(p.style.lost_above_mm)) " mm; the figure draws them at its top edge and leaves them out of its mean (the tables keep them)." }
            ul #lost { @for l in p.lost {
                li { code { (l.id) } ": " (format!("{:.1}", l.error_mm)) " mm" }
            } }
        }
    }
}

/// The page.
pub fn render(p: &SweepPage) -> String {
    let body = html! {
        h1 { "Sweep of " (p.world) }
        section #settings { h2 { "Settings" } (settings(p)) }
        section #figures { h2 { "Figures" } @for d in p.figures { (figure(d)) } }
        section #beside-the-paper { h2 { "Beside the paper" } (beside_the_paper(p.rows)) }
        section #results-section {
            h2 { "Results" }
            p { "One row per tracker, plant, To and Vref, over its seeds, as " code { "table.csv" } " (hover a number for its full figure, kept in " code { "data-value" } ")." }
            (results_table(p.rows))
        }
        (sensitivities(p.rows))
        section #failures { h2 { "Failed and lost points" } (failures(p)) }
    };
    document(&format!("tracksim sweep: {}", p.world), body)
}

/// Writes a sweep's figure, in `formats`, and its `report.html` into `out`; returns the
/// files written.
#[allow(clippy::too_many_arguments)]
pub fn write(
    out: &std::path::Path,
    world: &str,
    study: Option<&StudyRecord>,
    results: &[PointResult],
    rows: &[Row],
    style: SweepStyle,
    formats: &[crate::figure::Format],
    registry: &std::sync::Arc<crate::registry::Registry>,
) -> Result<Vec<std::path::PathBuf>, crate::figure::FigureError> {
    let parsed = study.and_then(|s| s.parsed_world(registry));
    let (drawn, lost) = crate::figure::sweep_figure(results, parsed.as_ref(), registry, style)?;
    let figures = [drawn];
    let mut files = crate::figure::write(&figures, out, formats)?;
    let page = render(&SweepPage {
        world,
        study,
        parsed: parsed.as_ref(),
        results,
        rows,
        figures: &figures,
        lost: &lost,
        style,
    });
    files.push(super::write_page(out, &page)?);
    Ok(files)
}
