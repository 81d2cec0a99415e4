//! The paper's figures, as SVG, drawn from a log (plotters, SVG backend only, so no
//! fonts are needed to build or run).

use crate::pose::Vec2;
use crate::replay::Replay;
use crate::scene::Obstacle;
use plotters::prelude::*;
use std::path::Path;

type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

#[derive(Debug, thiserror::Error)]
#[error("drawing {path}: {reason}")]
pub struct PlotError {
    pub path: String,
    pub reason: String,
}

/// The box round `series` and `extra` points, widened by `pad` of its size.
fn bounds<'a>(
    series: &'a [Series<'_>],
    extra: impl Iterator<Item = &'a (f64, f64)>,
    pad: f64,
) -> ((f64, f64), (f64, f64)) {
    let pts = series.iter().flat_map(|s| s.2.iter()).chain(extra);
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let (dx, dy) = ((x1 - x0).max(1e-9) * pad, (y1 - y0).max(1e-9) * pad);
    ((x0 - dx, x1 + dx), (y0 - dy, y1 + dy))
}

fn drawing_error(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> PlotError + '_ {
    move |e| PlotError {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// A line chart of `series` against a shared x.
fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> Result<(), PlotError> {
    let err = drawing_error(path);
    let root = SVGBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let ((x0, x1), (y0, y1)) = bounds(series, std::iter::empty(), 0.03);
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(|e| err(&e))?;
    lines_and_legend(&mut c, series).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws each series as a labelled line, then the legend.
fn lines_and_legend<'a>(
    c: &mut Chart<'a, 'a>,
    series: &[Series<'_>],
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    for (name, color, points) in series {
        let color = *color;
        c.draw_series(LineSeries::new(
            points.iter().copied(),
            color.stroke_width(2),
        ))?
        .label(*name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

fn rectangle(o: &Obstacle) -> Vec<(f64, f64)> {
    let h = o.half_extents;
    [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
    ]
    .iter()
    .map(|(a, b)| {
        let corner = o.pose.transform_point(Vec2::new(a * h.x, b * h.y));
        (corner.x, corner.y)
    })
    .collect()
}

/// The xy figure: path against reference, walls and boxes, the obstacle map.
fn xy(path: &Path, replay: &Replay, map: &[(f64, f64)]) -> Result<(), PlotError> {
    let samples = &replay.outcome.trace.samples;
    let reference: Vec<_> = samples
        .iter()
        .map(|s| (s.reference.position.x, s.reference.position.y))
        .collect();
    let driven: Vec<_> = samples
        .iter()
        .map(|s| (s.pose_in_world.x, s.pose_in_world.y))
        .collect();
    let odom: Vec<_> = samples
        .iter()
        .map(|s| (s.pose_in_odom.x, s.pose_in_odom.y))
        .collect();
    let paths: Vec<Series<'_>> = vec![
        ("reference", GREEN, reference),
        ("driven (truth)", RED, driven),
        ("odometry", BLUE, odom),
    ];
    let outlines: Vec<_> = replay.world.obstacles.iter().map(rectangle).collect();
    let err = drawing_error(path);
    let ((x0, x1), (y0, y1)) = bounds(&paths, outlines.iter().flatten(), 0.05);
    // Equal axes: widen the narrower range.
    let (cx, cy, half) = (
        (x0 + x1) / 2.0,
        (y0 + y1) / 2.0,
        ((x1 - x0).max(y1 - y0)) / 2.0,
    );
    let root = SVGBackend::new(path, (800, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut c = ChartBuilder::on(&root)
        .caption("xy: path against the reference", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(|e| err(&e))?;
    for o in &outlines {
        c.draw_series(LineSeries::new(o.iter().copied(), BLACK.stroke_width(2)))
            .map_err(|e| err(&e))?;
    }
    c.draw_series(
        map.iter()
            .map(|&(x, y)| Circle::new((x, y), 1, MAGENTA.filled())),
    )
    .map_err(|e| err(&e))?
    .label("obstacle map (odom)")
    .legend(|(x, y)| Circle::new((x, y), 3, MAGENTA.filled()));
    lines_and_legend(&mut c, &paths).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// Writes the paper's figures into `dir`; returns the files.
pub fn write_figures(replay: &Replay, dir: &Path) -> Result<Vec<String>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let s = &replay.outcome.trace.samples;
    let series =
        |f: fn(&crate::sim::Sample) -> f64| s.iter().map(|x| (x.t, f(x))).collect::<Vec<_>>();
    let map = map_points(replay);
    let mut files = Vec::new();
    let mut emit = |name: &str| {
        let p = dir.join(name);
        files.push(p.display().to_string());
        p
    };
    xy(&emit("xy.svg"), replay, &map)?;
    chart(
        &emit("error.svg"),
        "error e(t)",
        "t (s)",
        "e (m)",
        &[
            ("e (tracker's pose)", RED, series(|x| x.error_m)),
            ("e (truth)", BLUE, series(|x| x.error_truth_m)),
        ],
    )?;
    chart(
        &emit("xy_t.svg"),
        "x(t) and y(t)",
        "t (s)",
        "m",
        &[
            ("x", RED, series(|x| x.pose.x)),
            ("xref", MAGENTA, series(|x| x.reference.position.x)),
            ("y", BLUE, series(|x| x.pose.y)),
            ("yref", CYAN, series(|x| x.reference.position.y)),
        ],
    )?;
    // The tracker's own quantities, named as it logs them: its angles (θez and θd of the
    // paper, θe of Kanayama's; names starting with "theta") beside θ, the others in a
    // figure of their own.
    let diagnostics = |angles: bool| -> Vec<(String, Vec<(f64, f64)>)> {
        s.first()
            .map(|first| {
                let d = &first.out.diagnostics;
                d.values
                    .iter()
                    .filter(|(n, _)| n.starts_with("theta") == angles)
                    .map(|(n, _)| {
                        let points = s
                            .iter()
                            .filter_map(|x| x.out.diagnostics.get(n).map(|v| (x.t, v)))
                            .collect();
                        (format!("{} {n}", d.tracker), points)
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let tracker_angles = diagnostics(true);
    let tracker_others = diagnostics(false);
    let mut headings: Vec<Series<'_>> = vec![
        ("θ", RED, series(|x| x.pose.theta)),
        ("θref", GREEN, series(|x| x.reference.heading)),
    ];
    for ((name, points), colour) in tracker_angles.iter().zip([BLUE, MAGENTA, CYAN]) {
        headings.push((name.as_str(), colour, points.clone()));
    }
    chart(
        &emit("headings.svg"),
        "θ, θref and the tracker's angles",
        "t (s)",
        "rad",
        &headings,
    )?;
    if !tracker_others.is_empty() {
        let palette = [RED, BLUE, GREEN, MAGENTA, CYAN];
        let series: Vec<Series<'_>> = tracker_others
            .iter()
            .zip(palette.iter().cycle())
            .map(|((name, points), colour)| (name.as_str(), *colour, points.clone()))
            .collect();
        chart(
            &emit("tracker.svg"),
            "the tracker's own quantities",
            "t (s)",
            "SI units (m, 1/m, m/s)",
            &series,
        )?;
    }
    chart(
        &emit("v_w.svg"),
        "V(t) and W(t) sent to the robot",
        "t (s)",
        "m/s, rad/s",
        &[
            ("V", RED, series(|x| x.v_out)),
            ("W", BLUE, series(|x| x.w_out)),
        ],
    )?;
    let wheels = replay.wheels();
    if !wheels.is_empty() {
        chart(
            &emit("wheels.svg"),
            "wheel torques",
            "t (s)",
            "N·m",
            &[
                (
                    "right",
                    RED,
                    wheels
                        .iter()
                        .map(|w| (w.t, f64::from(w.right.torque)))
                        .collect(),
                ),
                (
                    "left",
                    BLUE,
                    wheels
                        .iter()
                        .map(|w| (w.t, f64::from(w.left.torque)))
                        .collect(),
                ),
            ],
        )?;
    }
    Ok(files)
}

/// The obstacle map's cells, from the `/scene` map entities.
fn map_points(replay: &Replay) -> Vec<(f64, f64)> {
    use foxglove::messages::SceneUpdate;
    use foxglove::Decode;
    let mut out = Vec::new();
    for m in replay.contents.on("/scene") {
        if let Ok(update) = SceneUpdate::decode(m.data.as_slice()) {
            for e in update.entities.iter().filter(|e| e.id.starts_with("map/")) {
                for c in &e.cubes {
                    if let Some(p) = c.pose.as_ref().and_then(|p| p.position.as_ref()) {
                        out.push((p.x, p.y));
                    }
                }
            }
        }
    }
    out
}

/// A sweep's figures: max error against Vref per tracker and To, one chart per plant, with the
/// paper's tables beside (Table 1 for the physics plant; Table 2, inter-sample, for the
/// kinematic one, whose sample-instant error is round-off).
pub fn write_sweep_figures(
    rows: &[crate::study::sweep::Row],
    dir: &Path,
) -> Result<Vec<String>, PlotError> {
    use crate::study::paper;
    let palette = [
        RED,
        BLUE,
        GREEN,
        MAGENTA,
        CYAN,
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(128, 128, 128),
    ];
    let mut files = Vec::new();
    for plant in crate::world::PlantKind::ALL {
        let dynamic = plant.has_firmware();
        let mine: Vec<_> = rows.iter().filter(|r| r.plant == plant).collect();
        if mine.is_empty() {
            continue;
        }
        // One line per tracker and To, the tracker named when there are several.
        let mut lines: Vec<(crate::control::TrackerKind, f64)> =
            mine.iter().map(|r| (r.tracker, r.to)).collect();
        lines.dedup();
        let several_trackers = lines.iter().any(|(t, _)| *t != lines[0].0);
        let names: Vec<String> = lines
            .iter()
            .map(|(tracker, to)| {
                let who = if several_trackers {
                    format!("{tracker}")
                } else {
                    "tracksim".to_string()
                };
                if dynamic {
                    format!("{who}, To = {to} s")
                } else {
                    format!("{who} between samples, To = {to} s")
                }
            })
            .collect();
        let mut series: Vec<Series<'_>> = Vec::new();
        for (k, (tracker, to)) in lines.iter().enumerate() {
            let points = mine
                .iter()
                .filter(|r| r.tracker == *tracker && r.to == *to)
                .filter_map(|r| {
                    let v = if dynamic {
                        r.ours.mean_mm
                    } else {
                        r.inter_sample_mm
                    };
                    v.map(|v| (r.vref, v))
                })
                .collect();
            series.push((names[k].as_str(), palette[k % palette.len()], points));
        }
        let paper_name = if dynamic {
            "paper, Table 1 (To = 0.1 s)"
        } else {
            "paper, Table 2"
        };
        let paper_points: Vec<(f64, f64)> = if dynamic {
            paper::TABLE_1.iter().map(|(v, e)| (*v, e * 1e3)).collect()
        } else {
            paper::TABLE_2
                .iter()
                .filter(|(t, _, _)| (*t - 0.1).abs() < 1e-9)
                .map(|(_, v, e)| (*v, e * 1e3))
                .collect()
        };
        series.push((paper_name, BLACK, paper_points));
        let path = dir.join(format!("max_error_{plant}.svg"));
        chart(
            &path,
            &format!("max error against Vref: {plant} plant"),
            "Vref (m/s)",
            "max error (mm)",
            &series,
        )?;
        files.push(path.display().to_string());
    }
    Ok(files)
}
