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
    /// The error axis on a log scale.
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
    /// The point's id.
    pub id: String,
    /// Its error as the figure draws it (the figure the paper's table has), mm.
    pub error_mm: f64,
}

/// The figure, and the runs it clipped.
pub struct SweepFigure {
    /// Max error against Vref, a panel per plant (and per tracker, if several).
    pub figure: Figure,
    /// The runs that lost the track, clipped at the panels' top edge.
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
    let layout = Layout::of(results, registry, style_of);
    let mut tally = Tally {
        seeds: (usize::MAX, 0),
        failed: results
            .iter()
            .filter(|r| error_m(r, registry).is_none())
            .count(),
        not_positive: 0,
        runs: 0,
        lost: Vec::new(),
        posterior: false,
    };
    let mut panels = Vec::new();
    for tracker in &layout.trackers {
        for plant in &layout.plants {
            panels.push(layout.panel(tracker, plant, &mut tally));
        }
    }
    let caption = layout.caption(&tally, world);
    SweepFigure {
        figure: layout.figure(panels, caption),
        lost: tally.lost,
    }
}

/// What the figure is laid out by: a panel per tracker and plant in the results, a line
/// per To, and the marker shape of each To.
struct Layout<'a> {
    results: &'a [PointResult],
    registry: &'a Registry,
    style: SweepStyle,
    plants: Vec<PlantName>,
    trackers: Vec<TrackerName>,
    /// To, largest first (as the tables).
    tos: Vec<f64>,
    /// The To values in the order their marker shapes go: ours, then the paper's own, so
    /// that a To's marker shape is the same for ours and the paper's.
    shapes_of: Vec<f64>,
    /// How far apart the lost runs of neighbouring To values are drawn at one Vref, m/s.
    x_step: f64,
}

/// What drawing the runs counted, for the caption, and the runs that lost the track.
struct Tally {
    /// Seeds that gave a figure, per point: (fewest, most).
    seeds: (usize, usize),
    /// Points that failed to run or measured no error.
    failed: usize,
    /// Runs with a max error of 0, which a log axis cannot draw.
    not_positive: usize,
    /// Runs that measured an error.
    runs: usize,
    lost: Vec<LostRun>,
    /// The runs were at posterior samples (`sweep --posterior`): the lines are the
    /// predictive bands' medians, the bands their 5–95 %.
    posterior: bool,
}

/// One To's line in a panel: the mean over the seeds at each Vref, the band from the
/// least to the most, and the runs that lost the track, at the top edge.
struct ToLine {
    /// The `k`th To, `to`: its place in the line styles and beside the others' lost runs.
    k: usize,
    to: f64,
    line: Vec<(f64, f64)>,
    band: Vec<(f64, f64, f64)>,
    clipped: Vec<(f64, f64)>,
}

impl<'a> Layout<'a> {
    fn of(results: &'a [PointResult], registry: &'a Registry, style: SweepStyle) -> Self {
        let plants = distinct(results, |r| &r.point.plant, |p| registry.plant_rank(p));
        let trackers = distinct(results, |r| &r.point.tracker, |t| registry.tracker_rank(t));
        let mut tos: Vec<f64> = results.iter().map(|r| r.point.to).collect();
        tos.sort_by(|a, b| b.total_cmp(a));
        tos.dedup_by(|a, b| close(*a, *b));
        let mut shapes_of: Vec<f64> = tos.clone();
        for (to, _, _) in paper::TABLE_2 {
            if !shapes_of.iter().any(|t| close(*t, to)) {
                shapes_of.push(to);
            }
        }
        let (v_lo, v_hi) = results
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.point.vref), b.max(r.point.vref))
            });
        Self {
            results,
            registry,
            style,
            plants,
            trackers,
            tos,
            shapes_of,
            x_step: 0.02 * (v_hi - v_lo).max(0.1),
        }
    }

    /// The marker shape of `to`, ours and the paper's alike.
    fn shape(&self, to: f64) -> Shape {
        Shape::nth(
            self.shapes_of
                .iter()
                .position(|t| close(*t, to))
                .unwrap_or(0),
        )
    }

    /// The panel of one tracker on one plant: a line per To, then the paper's table for
    /// that plant (Table 1 for a robot with firmware, Table 2 for the ideal unicycle).
    fn panel(&self, tracker: &TrackerName, plant: &PlantName, tally: &mut Tally) -> Panel {
        let mine: Vec<&PointResult> = self
            .results
            .iter()
            .filter(|r| r.point.plant == *plant && r.point.tracker == *tracker)
            .collect();
        let dynamic =
            paper::capabilities_of(self.registry, plant).paper_table == PaperTable::Table1;
        let mut panel = self.empty_panel(tracker, plant, dynamic);
        for (k, &to) in self.tos.iter().enumerate() {
            let at_to: Vec<&PointResult> = mine
                .iter()
                .copied()
                .filter(|r| close(r.point.to, to))
                .collect();
            if at_to.is_empty() {
                continue;
            }
            let line = self.to_line(k, to, &at_to, tally);
            self.draw_to_line(&mut panel, dynamic, line);
        }
        panel.series.extend(self.paper_series(dynamic));
        panel
    }

    /// A panel's axes and title. The axis label stays short enough for a third of a 7 in
    /// figure; the title says which error it is.
    fn empty_panel(&self, tracker: &TrackerName, plant: &PlantName, dynamic: bool) -> Panel {
        let mut panel = Panel::new("Vref (m/s)", "max error (mm)");
        let which = if dynamic { "" } else { " (between samples)" };
        panel.title = Some(if self.trackers.len() > 1 {
            format!("{plant} plant, {tracker}{which}")
        } else {
            format!("{plant} plant{which}")
        });
        panel.y_axis = if self.style.log_y {
            YAxis::Log
        } else {
            YAxis::FromZero
        };
        panel
    }

    /// The line of the `k`th To, `to`, through the runs `at_to` at it, Vref by Vref.
    fn to_line(&self, k: usize, to: f64, at_to: &[&PointResult], tally: &mut Tally) -> ToLine {
        let mut vrefs: Vec<f64> = at_to.iter().map(|r| r.point.vref).collect();
        vrefs.sort_by(f64::total_cmp);
        vrefs.dedup_by(|a, b| close(*a, *b));
        let mut line = ToLine {
            k,
            to,
            line: Vec::new(),
            band: Vec::new(),
            clipped: Vec::new(),
        };
        for &v in &vrefs {
            let at_v: Vec<&PointResult> = at_to
                .iter()
                .copied()
                .filter(|r| close(r.point.vref, v))
                .collect();
            self.add_vref(v, &at_v, tally, &mut line);
        }
        line
    }

    /// The seeds of one Vref on a To's line: the mean, least and most of those that kept
    /// the track, each that lost it as a triangle; a run that measured no error is not
    /// drawn.
    fn add_vref(&self, v: f64, at_v: &[&PointResult], tally: &mut Tally, line: &mut ToLine) {
        let mut kept = Vec::new();
        let mut measured = 0;
        for r in at_v {
            let Some(e_m) = error_m(r, self.registry) else {
                continue;
            };
            let e = 1e3 * e_m;
            tally.runs += 1;
            measured += 1;
            if self.style.log_y && e <= 0.0 {
                // Not on a log axis; counted in the caption.
                tally.not_positive += 1;
                continue;
            }
            if e > self.style.lost_above_mm {
                line.clipped.push((v + self.lost_shift(line.k), e));
                tally.lost.push(LostRun {
                    id: r.point.id.clone(),
                    error_mm: e,
                });
            } else {
                kept.push(e_m);
            }
        }
        if measured > 0 {
            tally.seeds = (tally.seeds.0.min(measured), tally.seeds.1.max(measured));
        }
        if let Some((band, _)) = crate::study::sweep::posterior_band(at_v) {
            // At posterior samples: the predictive band, its top held to the axis.
            tally.posterior = true;
            let [lo, mid, hi] = band.map(|e| 1e3 * e);
            line.line.push((v, mid));
            line.band.push((v, lo, hi.min(self.style.lost_above_mm)));
            return;
        }
        let over = OverSeeds::of(kept.len(), 0, &kept, &[]);
        if let (Some(mean), Some(lo), Some(hi)) = (over.mean_mm, over.min_mm, over.max_mm) {
            line.line.push((v, mean));
            line.band.push((v, lo, hi));
        }
    }

    /// Where the `k`th To's lost runs sit beside the Vref, m/s: side by side per To, so
    /// that one To's triangle does not hide another's at the same Vref.
    fn lost_shift(&self, k: usize) -> f64 {
        (k as f64 - (self.tos.len() as f64 - 1.0) / 2.0) * self.x_step
    }

    /// Draws a To's line into `panel`: the band where the seeds differ, the line with its
    /// markers, and the lost runs in the line's colour.
    fn draw_to_line(&self, panel: &mut Panel, dynamic: bool, line: ToLine) {
        // Between samples (the unicycle's panel) a To's line has its own colour and dash,
        // so that the legend tells it from the line at samples without the panel titles.
        let k = if dynamic {
            line.k
        } else {
            line.k + self.tos.len()
        };
        let (stroke, to) = (Stroke::nth(k), line.to);
        let who = if dynamic {
            "tracksim"
        } else {
            "tracksim between samples"
        };
        if line.band.iter().any(|(_, lo, hi)| hi > lo) {
            panel.bands.push(Band {
                colour: stroke.colour,
                points: line.band,
            });
        }
        panel.series.push(Series {
            name: Some(format!("{who}, To = {to} s")),
            mark: Mark::MarkedLine {
                stroke,
                shape: self.shape(to),
            },
            points: line.line,
        });
        if !line.clipped.is_empty() {
            panel.series.push(Series {
                name: Some(format!(
                    "lost the track (> {} mm), To = {to} s",
                    style::tick(self.style.lost_above_mm)
                )),
                mark: Mark::Clipped(stroke.colour),
                points: line.clipped,
            });
        }
    }

    /// The paper's figures for a panel, hollow black markers at their own points: Table 1
    /// (the real robot) beside a plant with firmware, Table 2 (the ideal unicycle, between
    /// samples) beside the kinematic plant, one series per To.
    fn paper_series(&self, dynamic: bool) -> Vec<Series> {
        // Table 1 hollow black, Table 2 filled grey: told apart in the legend, also in
        // greyscale, and from tracksim's filled coloured markers on their lines.
        let paper_marker = |to: f64, table_1: bool| Mark::Points {
            shape: self.shape(to),
            colour: if table_1 {
                style::okabe_ito::BLACK
            } else {
                style::GREY
            },
            hollow: table_1,
        };
        if dynamic {
            return vec![Series {
                name: Some("paper, Table 1 (real robot, To = 0.1 s)".into()),
                mark: paper_marker(0.1, true),
                points: paper::TABLE_1.iter().map(|(v, e)| (*v, e * 1e3)).collect(),
            }];
        }
        let mut paper_tos: Vec<f64> = paper::TABLE_2.iter().map(|t| t.0).collect();
        paper_tos.dedup_by(|a, b| close(*a, *b));
        paper_tos
            .into_iter()
            .map(|to| Series {
                name: Some(format!("paper, Table 2 (ideal unicycle, To = {to} s)")),
                mark: paper_marker(to, false),
                points: paper::TABLE_2
                    .iter()
                    .filter(|(t, _, _)| close(*t, to))
                    .map(|(_, v, e)| (*v, e * 1e3))
                    .collect(),
            })
            .collect()
    }

    /// The caption: what the lines and markers are, what was not drawn and why, and the
    /// settings a reader needs to reproduce the figure.
    fn caption(&self, tally: &Tally, world: Option<&World>) -> Vec<String> {
        let mut caption = vec![if tally.posterior {
            format!(
                "Lines: the median of each point's posterior predictive max error over {} runs at posterior samples (each × exp(σ·z)); band: its 5 to 95 %; markers alone: the paper's tables at their own points (hollow black: Table 1, filled grey: Table 2).",
                tally.seeds.1
            )
        } else {
            lines_sentence(tally.seeds)
        }];
        if tally.failed > 0 {
            caption.push(format!(
                "{} of {} points failed to run or measured no error, and are not drawn.",
                tally.failed,
                self.results.len()
            ));
        }
        if tally.not_positive > 0 {
            caption.push(format!(
                "{} runs with a max error of 0 are not drawn on the log axis.",
                tally.not_positive
            ));
        }
        caption.push(self.lost_sentence(tally));
        caption.push(self.settings_sentence(world));
        caption
    }

    /// How many runs lost the track, and how far, or that none did.
    fn lost_sentence(&self, tally: &Tally) -> String {
        let limit = style::tick(self.style.lost_above_mm);
        if tally.lost.is_empty() {
            format!("No run lost the track (max error above {limit} mm).")
        } else {
            format!(
                "{} of {} runs lost the track (max error above {limit} mm, up to {} mm): drawn as ▲ at the top edge, {}.",
                tally.lost.len(),
                tally.runs,
                style::tick(tally.lost.iter().map(|l| l.error_mm).fold(0.0, f64::max).round()),
                if tally.posterior {
                    "counted in the bands, whose top is held to the edge"
                } else {
                    "left out of the mean"
                },
            )
        }
    }

    /// The trackers' gains and the To values, or the To values alone where the sweep did
    /// not record its gains.
    fn settings_sentence(&self, world: Option<&World>) -> String {
        let to_text = self
            .tos
            .iter()
            .map(|t| format!("{t} s"))
            .collect::<Vec<_>>()
            .join(", ");
        match world {
            Some(w) => format!(
                "Gains: {}; To = {to_text}.",
                self.trackers
                    .iter()
                    .map(|t| format!("{t} {}", w.describe_tracker(t)))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            None => format!("To = {to_text}; the gains were not recorded with this sweep."),
        }
    }

    /// The figure of `panels`, a column per plant, drawn large as a run's figures are
    /// (`run::WIDTH`).
    fn figure(&self, panels: Vec<Panel>, caption: Vec<String>) -> Figure {
        let columns = self.plants.len().max(1);
        let width = (1280 * columns as u32).max(1800);
        Figure {
            title: "max error against Vref".into(),
            width,
            // One panel is a landscape figure; side by side, panels are near square.
            panel_height: (width as f64 / columns as f64 * if columns == 1 { 0.6 } else { 0.95 })
                as u32,
            columns,
            panels,
            caption,
        }
    }
}

/// The caption's first sentence: what a line and a band are, over how many seeds.
fn lines_sentence(seeds: (usize, usize)) -> String {
    let seed_text = match seeds {
        (1, 1) => "1 seed".to_string(),
        (a, b) if a == b => format!("{a} seeds"),
        (a, b) if a <= b => format!("{a} to {b} seeds"),
        _ => "no seed".to_string(),
    };
    format!(
        "Lines: the mean over {seed_text} of each point's max error{}; markers alone: the paper's tables at their own points (hollow black: Table 1, filled grey: Table 2).",
        if seeds.1 > 1 { ", band: min to max over the seeds, where they differ" } else { "" },
    )
}
