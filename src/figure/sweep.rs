//! A sweep's figure: max error against Vref, a panel per plant (and per tracker when a
//! sweep has several), a line per To with the spread over seeds, the paper's tables as
//! markers at their own points.
//!
//! Runs that lost the track (max error above a stated threshold) would flatten every other
//! line against the floor if plotted as points: they are drawn as triangles clipped at
//! the panel's top edge, left out of the mean and the band, and counted in the caption.

use super::chart::{Band, Figure, Mark, Panel, Series, YAxis};
use super::style::{self, Shape, Stroke};
use crate::names::{PlantName, TrackerName};
use crate::plant::PaperTable;
use crate::registry::Registry;
use crate::study::aggregate::OverSeeds;
use crate::study::paper::{self, close};
use crate::study::sweep::PointResult;
use crate::world::World;

/// How a sweep's figure is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepStyle {
    /// A run whose max error is above this, mm, lost the track.
    pub lost_above_mm: f64,
    pub log_y: bool,
}

/// The default for `lost_above_mm`: the circle's runs that keep the track stay under
/// 100 mm up to 1.2 m/s, and those that lose it are off by metres. 250 mm is more than
/// the Pioneer's half-width: its body is off the path.
pub const LOST_ABOVE_MM: f64 = 250.0;

impl Default for SweepStyle {
    fn default() -> Self {
        Self {
            lost_above_mm: LOST_ABOVE_MM,
            log_y: false,
        }
    }
}

/// A run that lost the track, for the report's list.
#[derive(Debug, Clone, PartialEq)]
pub struct LostRun {
    pub id: String,
    pub error_mm: f64,
}

/// The figure, and the runs it clipped.
pub struct SweepFigure {
    pub figure: Figure,
    pub lost: Vec<LostRun>,
}

/// The figure of a run that is drawn (the one the paper's table has), m.
fn error_m(r: &PointResult, registry: &Registry) -> Option<f64> {
    let field = paper::capabilities_of(registry, &r.point.plant).compared_field();
    let e = r.report.as_ref()?.get(field)?.as_f64()?;
    e.is_finite().then_some(e)
}

/// The distinct values of an axis of `results`, in the registry's order.
fn distinct<T: Clone + Ord>(
    results: &[PointResult],
    of: impl Fn(&PointResult) -> &T,
    rank: impl Fn(&T) -> usize,
) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for r in results {
        if !out.contains(of(r)) {
            out.push(of(r).clone());
        }
    }
    out.sort_by_key(|v| (rank(v), v.clone()));
    out
}

/// The sweep figure of `results`; `world` is the study's (for the gains in the
/// caption), if known; `registry` orders the plants and trackers and says which table
/// each plant compares with.
pub fn figure(
    results: &[PointResult],
    world: Option<&World>,
    registry: &Registry,
    style_of: SweepStyle,
) -> SweepFigure {
    let plants: Vec<PlantName> = distinct(results, |r| &r.point.plant, |p| registry.plant_rank(p));
    let trackers: Vec<TrackerName> =
        distinct(results, |r| &r.point.tracker, |t| registry.tracker_rank(t));
    // To, largest first (as the tables), and with the paper's own To values, so that a
    // To's marker shape is the same for ours and the paper's.
    let mut tos: Vec<f64> = results.iter().map(|r| r.point.to).collect();
    tos.sort_by(|a, b| b.total_cmp(a));
    tos.dedup_by(|a, b| close(*a, *b));
    let mut shapes_of: Vec<f64> = tos.clone();
    for (to, _, _) in paper::TABLE_2 {
        if !shapes_of.iter().any(|t| close(*t, to)) {
            shapes_of.push(to);
        }
    }
    let shape = |to: f64| Shape::nth(shapes_of.iter().position(|t| close(*t, to)).unwrap_or(0));
    // Seeds that gave a figure, per point (fewest, most), and what could not be drawn.
    let mut seeds = (usize::MAX, 0);
    let failed = results
        .iter()
        .filter(|r| error_m(r, registry).is_none())
        .count();
    let mut not_positive = 0;
    let (v_lo, v_hi) = results
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.point.vref), b.max(r.point.vref))
        });
    let x_step = 0.02 * (v_hi - v_lo).max(0.1);
    let mut lost = Vec::new();
    let mut runs = 0;
    let mut panels = Vec::new();
    for tracker in &trackers {
        for plant in &plants {
            let mine: Vec<&PointResult> = results
                .iter()
                .filter(|r| r.point.plant == *plant && r.point.tracker == *tracker)
                .collect();
            let dynamic = paper::capabilities_of(registry, plant).paper_table == PaperTable::Table1;
            // The axis label stays short enough for a third of a 7 in figure; the
            // panel's title says which error it is.
            let mut panel = Panel::new("Vref (m/s)", "max error (mm)");
            let which = if dynamic { "" } else { " (between samples)" };
            panel.title = Some(if trackers.len() > 1 {
                format!("{plant} plant, {tracker}{which}")
            } else {
                format!("{plant} plant{which}")
            });
            panel.y_axis = if style_of.log_y {
                YAxis::Log
            } else {
                YAxis::FromZero
            };
            for (k, &to) in tos.iter().enumerate() {
                let at_to: Vec<&&PointResult> =
                    mine.iter().filter(|r| close(r.point.to, to)).collect();
                if at_to.is_empty() {
                    continue;
                }
                let mut vrefs: Vec<f64> = at_to.iter().map(|r| r.point.vref).collect();
                vrefs.sort_by(f64::total_cmp);
                vrefs.dedup_by(|a, b| close(*a, *b));
                let (mut line, mut band, mut clipped) = (Vec::new(), Vec::new(), Vec::new());
                for &v in &vrefs {
                    let mut kept = Vec::new();
                    let mut measured = 0;
                    for r in at_to.iter().filter(|r| close(r.point.vref, v)) {
                        let Some(e_m) = error_m(r, registry) else {
                            continue;
                        };
                        let e = 1e3 * e_m;
                        runs += 1;
                        measured += 1;
                        if style_of.log_y && e <= 0.0 {
                            // Not on a log axis; counted in the caption.
                            not_positive += 1;
                            continue;
                        }
                        if e > style_of.lost_above_mm {
                            // Side by side per To, so that one To's triangle does not
                            // hide another's at the same Vref.
                            let shift = (k as f64 - (tos.len() as f64 - 1.0) / 2.0) * x_step;
                            clipped.push((v + shift, e));
                            lost.push(LostRun {
                                id: r.point.id.clone(),
                                error_mm: e,
                            });
                        } else {
                            kept.push(e_m);
                        }
                    }
                    if measured > 0 {
                        seeds = (seeds.0.min(measured), seeds.1.max(measured));
                    }
                    let over = OverSeeds::of(kept.len(), 0, &kept, &[]);
                    if let (Some(mean), Some(lo), Some(hi)) =
                        (over.mean_mm, over.min_mm, over.max_mm)
                    {
                        line.push((v, mean));
                        band.push((v, lo, hi));
                    }
                }
                let stroke = Stroke::nth(k);
                let who = if dynamic {
                    "tracksim"
                } else {
                    "tracksim between samples"
                };
                if band.iter().any(|(_, lo, hi)| hi > lo) {
                    panel.bands.push(Band {
                        colour: stroke.colour,
                        points: band,
                    });
                }
                panel.series.push(Series {
                    name: Some(format!("{who}, To = {to} s")),
                    mark: Mark::MarkedLine {
                        stroke,
                        shape: shape(to),
                    },
                    points: line,
                });
                if !clipped.is_empty() {
                    panel.series.push(Series {
                        name: Some(format!(
                            "lost the track (> {} mm), To = {to} s",
                            style::tick(style_of.lost_above_mm)
                        )),
                        mark: Mark::Clipped(stroke.colour),
                        points: clipped,
                    });
                }
            }
            if dynamic {
                panel.series.push(Series {
                    name: Some("paper, Table 1 (real robot, To = 0.1 s)".into()),
                    mark: Mark::Points {
                        shape: shape(0.1),
                        colour: style::okabe_ito::BLACK,
                        hollow: true,
                    },
                    points: paper::TABLE_1.iter().map(|(v, e)| (*v, e * 1e3)).collect(),
                });
            } else {
                let mut paper_tos: Vec<f64> = paper::TABLE_2.iter().map(|t| t.0).collect();
                paper_tos.dedup_by(|a, b| close(*a, *b));
                for to in paper_tos {
                    panel.series.push(Series {
                        name: Some(format!("paper, Table 2 (ideal unicycle, To = {to} s)")),
                        mark: Mark::Points {
                            shape: shape(to),
                            colour: style::okabe_ito::BLACK,
                            hollow: true,
                        },
                        points: paper::TABLE_2
                            .iter()
                            .filter(|(t, _, _)| close(*t, to))
                            .map(|(_, v, e)| (*v, e * 1e3))
                            .collect(),
                    });
                }
            }
            panels.push(panel);
        }
    }
    let columns = plants.len().max(1);
    // Drawn large, as a run's figures are (`run::WIDTH`).
    let width = (1280 * columns as u32).max(1800);
    let seed_text = match seeds {
        (1, 1) => "1 seed".to_string(),
        (a, b) if a == b => format!("{a} seeds"),
        (a, b) if a <= b => format!("{a} to {b} seeds"),
        _ => "no seed".to_string(),
    };
    let mut caption = vec![format!(
        "Lines: the mean over {seed_text} of each point's max error{}; hollow markers: the paper's tables at their own points.",
        if seeds.1 > 1 { ", band: min to max over the seeds, where they differ" } else { "" },
    )];
    if failed > 0 {
        caption.push(format!(
            "{failed} of {} points failed to run or measured no error, and are not drawn.",
            results.len()
        ));
    }
    if not_positive > 0 {
        caption.push(format!(
            "{not_positive} runs with a max error of 0 are not drawn on the log axis."
        ));
    }
    caption.push(if lost.is_empty() {
        format!(
            "No run lost the track (max error above {} mm).",
            style::tick(style_of.lost_above_mm)
        )
    } else {
        format!(
            "{} of {runs} runs lost the track (max error above {} mm, up to {} mm): drawn as ▲ at the top edge, left out of the mean.",
            lost.len(),
            style::tick(style_of.lost_above_mm),
            style::tick(lost.iter().map(|l| l.error_mm).fold(0.0, f64::max).round()),
        )
    });
    let to_text = tos
        .iter()
        .map(|t| format!("{t} s"))
        .collect::<Vec<_>>()
        .join(", ");
    caption.push(match world {
        Some(w) => format!(
            "Gains: {}; To = {to_text}.",
            trackers
                .iter()
                .map(|t| format!("{t} {}", w.describe_tracker(t)))
                .collect::<Vec<_>>()
                .join("; ")
        ),
        None => format!("To = {to_text}; the gains were not recorded with this sweep."),
    });
    SweepFigure {
        figure: Figure {
            title: "max error against Vref".into(),
            width,
            // One panel is a landscape figure; side by side, panels are near square.
            panel_height: (width as f64 / columns as f64 * if columns == 1 { 0.6 } else { 0.95 })
                as u32,
            columns,
            panels,
            caption,
        },
        lost,
    }
}
