//! A run's `report.html` (`tracksim replay LOG --report DIR`): its settings, its verdict
//! criterion by criterion, its figures, and the paper's figure for the same cell.

use super::{document, figure, number};
use crate::figure::Drawn;
use crate::replay::Replay;
use crate::report::{criterion_unit, Bound};
use crate::study::paper;
use maud::{html, Markup};

/// A figure's cell: counts (names without a unit suffix, whole numbers) as integers,
/// the rest to six decimals, as the summary writes them.
fn figure_cell(name: &str, v: Option<f64>) -> Markup {
    let whole = v.is_some_and(|x| x.fract() == 0.0 && x.abs() < 1e15);
    number(
        v,
        if criterion_unit(name).is_none() && whole {
            0
        } else {
            6
        },
    )
}

fn settings(r: &Replay, log: &str) -> Markup {
    let w = &r.world;
    let rep = &r.outcome.report;
    html! {
        table.settings {
            tr { th { "world" } td { (w.name) } }
            tr { th { "description" } td { (w.description) } }
            tr { th { "plant" } td { (rep.plant) } }
            tr { th { "tracker" } td { (rep.tracker) } }
            tr { th { "gains" } td { (w.describe_tracker(&rep.tracker)) } }
            tr { th { "To (s)" } td { (rep.to_s) } }
            tr { th { "Vref (m/s)" } td { (rep.vref_m_per_s) } }
            tr { th { "pose given to the tracker" } td { (rep.pose_source) } }
            tr { th { "seed" } td { (rep.seed) } }
            tr { th { "simulated time (s)" } td { (rep.sim_time_s) } }
            tr { th { "log" } td { code { (log) } } }
            tr { th { "tracksim" } td { (rep.tracksim_version) } }
        }
        details {
            summary { "The world file, as the log keeps it" }
            pre { (w.to_toml()) }
        }
    }
}

fn verdict(r: &Replay) -> Markup {
    let rep = &r.outcome.report;
    let passed = rep.failure_reasons.is_empty();
    html! {
        p {
            "Status: "
            span class=(if passed { "pass" } else { "fail" }) { (format!("{:?}", rep.status).to_lowercase()) }
        }
        @if !passed {
            ul #failure-reasons { @for reason in &rep.failure_reasons { li { (reason) } } }
        }
        table #criteria {
            tr { th { "criterion" } th { "value" } th { "bound" } th { "limit" } th { "verdict" } }
            @for v in &rep.criteria {
                tr.fail[!v.pass] {
                    td { code { (v.name) } }
                    (figure_cell(v.name, v.value))
                    td { (match v.bound { Bound::AtMost => "≤", Bound::AtLeast => "≥" }) }
                    (figure_cell(v.name, Some(v.limit)))
                    td { @if v.pass { "pass" } @else { "fail" } }
                }
            }
        }
    }
}

/// Every figure of the RunReport that is a number, by its JSON name.
fn figures_table(r: &Replay) -> Markup {
    let json = serde_json::to_value(&r.outcome.report).unwrap_or_default();
    let numbers: Vec<(String, f64)> = json
        .as_object()
        .map(|o| {
            o.iter()
                .filter(|(name, _)| name.as_str() != "wall_time_s")
                .filter_map(|(name, v)| v.as_f64().map(|x| (name.clone(), x)))
                .collect()
        })
        .unwrap_or_default();
    html! {
        table #figures-table {
            tr { th { "figure" } th { "value" } }
            @for (name, x) in &numbers { tr { td { code { (name) } } (figure_cell(name, Some(*x))) } }
        }
    }
}

fn beside_the_paper(r: &Replay) -> Markup {
    let rep = &r.outcome.report;
    let m = &rep.metrics;
    let table = rep.capabilities.paper_table;
    let paper_m = paper::figure_for(table, rep.vref_m_per_s, rep.to_s);
    let ours_m = serde_json::to_value(m)
        .ok()
        .and_then(|v| v.get(rep.capabilities.compared_field())?.as_f64());
    let what = if table == crate::plant::PaperTable::Table1 {
        "Table 1 (the real Pioneer 2DX on the circle, max error) beside this run's max error by the tracker's pose"
    } else {
        "Table 2 (the paper's simulation of the ideal unicycle) beside this run's max error between samples"
    };
    html! {
        @if let Some(p) = paper_m {
            p { (what) "." }
            table #paper {
                tr { th { "paper (mm)" } th { "tracksim (mm)" } th { "tracksim / paper" } }
                tr { (number(Some(p * 1e3), 4)) (number(ours_m.map(|e| e * 1e3), 4)) (number(ours_m.map(|e| e / p), 3)) }
            }
            @if r.world.name != "circle" {
                p { "The paper's figure is for its circle; this world is " (r.world.name) "." }
            }
        } @else {
            p { "The paper reports no figure for this plant at Vref = " (rep.vref_m_per_s) " m/s, To = " (rep.to_s) " s." }
        }
    }
}

/// The page of the run in `replay`, read from `log`, with its `figures`.
pub fn render(replay: &Replay, log: &str, figures: &[Drawn]) -> String {
    let name = &replay.world.name;
    let body = html! {
        h1 { "Run of " (name) }
        section #settings { h2 { "Settings" } (settings(replay, log)) }
        section #verdict { h2 { "Verdict" } (verdict(replay)) }
        section #beside-the-paper { h2 { "Beside the paper" } (beside_the_paper(replay)) }
        section #figures { h2 { "Figures" } @for d in figures { (figure(d)) } }
        section #report { h2 { "The run's figures" } (figures_table(replay)) }
        @if let Some(damage) = replay.contents.damage_text() {
            section #damage { h2 { "Damage in the log" } pre { (damage) } }
        }
    };
    document(&format!("tracksim run: {name}"), body)
}

/// Writes the run's figures, in `formats`, and its `report.html` into `dir`; returns
/// the files written.
pub fn write(
    dir: &std::path::Path,
    replay: &Replay,
    log: &str,
    figures: &[Drawn],
    formats: &[crate::figure::Format],
) -> Result<Vec<std::path::PathBuf>, crate::figure::FigureError> {
    let mut files = crate::figure::write(figures, dir, formats)?;
    files.push(super::write_page(dir, &render(replay, log, figures))?);
    Ok(files)
}
