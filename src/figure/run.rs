//! The figures of one run, from its log: the path in the room, e(t), x(t) and y(t), the
//! headings, the tracker's own quantities, V(t) and W(t), the wheel torques.

use super::chart::{Figure, Mark, Panel, Series, YAxis};
use super::style::{self, Dash, Stroke};
use crate::pose::Vec2;
use crate::replay::Replay;
use crate::scene::Obstacle;
use crate::sim::Sample;

/// Width of a run's time-series figures, px. Plotters rounds SVG coordinates to whole
/// pixels, so figures are drawn large: at 1800 px a step is 0.1 mm of a 7 in print.
const WIDTH: u32 = 1800;

/// A run's figures, by file stem, in the order a reader takes them.
pub fn figures(replay: &Replay) -> Vec<(&'static str, Figure)> {
    let s = &replay.outcome.trace.samples;
    let pose = tracker_pose(replay.world.pose_source);
    let diagnostics = tracker_diagnostics(s);
    let mut out = vec![
        ("xy", xy(replay)),
        ("error", tracking_error(s, pose)),
        ("xy_t", positions(s, pose)),
        ("headings", headings(s, pose, &diagnostics)),
    ];
    out.extend(tracker_quantities(&diagnostics).map(|f| ("tracker", f)));
    out.push(("v_w", commands(s)));
    out.extend(wheel_torques(replay).map(|f| ("wheels", f)));
    out
}

/// The pose the tracker was given, as a legend names it: the figures set it beside the
/// true pose, and which one it was decides what the gap between them means.
fn tracker_pose(source: crate::world::PoseSource) -> &'static str {
    match source {
        crate::world::PoseSource::Truth => "truth",
        crate::world::PoseSource::Odometry => "odometry",
    }
}

/// One quantity of every sample, against its time.
fn over_time(s: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    s.iter().map(|x| (x.t, f(x))).collect()
}

/// e(t) by truth and by the pose the tracker used: they part by the odometry's drift.
fn tracking_error(s: &[Sample], pose: &str) -> Figure {
    let mut error = Panel::new("t (s)", "tracking error e (mm)");
    error.y_axis = YAxis::FromZero;
    error.series = vec![
        Series::line(
            "e, true pose",
            style::TRUTH,
            over_time(s, |x| 1e3 * x.error_truth_m),
        ),
        Series::line(
            format!("e, tracker's pose ({pose})"),
            style::ODOMETRY,
            over_time(s, |x| 1e3 * x.error_m),
        ),
    ];
    time_figure("tracking error e(t)", vec![error])
}

/// x(t) and y(t), each against the reference, by truth and by the tracker's pose.
fn positions(s: &[Sample], pose: &str) -> Figure {
    let x = position(s, pose, "x", |v| v.x);
    let y = position(s, pose, "y", |v| v.y);
    time_figure("x(t) and y(t)", vec![x, y])
}

/// One coordinate (`of`) of the reference, the true pose and the tracker's pose.
fn position(s: &[Sample], pose: &str, axis: &str, of: fn(Vec2) -> f64) -> Panel {
    let mut p = Panel::new("t (s)", &format!("{axis} (m)"));
    p.series = vec![
        Series::line(
            "reference",
            style::REFERENCE,
            over_time(s, |x| of(x.reference.position)),
        ),
        Series::line(
            "true pose",
            style::TRUTH,
            over_time(s, |x| of(x.pose_in_world.position())),
        ),
        Series::line(
            format!("tracker's pose ({pose})"),
            style::ODOMETRY,
            over_time(s, |x| of(x.pose.position())),
        ),
    ];
    p
}

/// θ against θref, with the tracker's own angles (θez and θd of the paper, θe of
/// Kanayama's: its quantities in rad) beside them, since they share the axis.
fn headings(s: &[Sample], pose: &str, diagnostics: &[Diagnostic]) -> Figure {
    let mut headings = Panel::new("t (s)", "angle (rad)");
    headings.series = vec![
        Series::line(
            "θref",
            style::REFERENCE,
            over_time(s, |x| x.reference.heading),
        ),
        Series::line(
            "θ, true pose",
            style::TRUTH,
            over_time(s, |x| x.pose_in_world.theta),
        ),
        Series::line(
            format!("θ, tracker's pose ({pose})"),
            style::ODOMETRY,
            over_time(s, |x| x.pose.theta),
        ),
    ];
    let angles = diagnostics.iter().filter(|d| d.unit == "rad");
    for (k, d) in angles.enumerate() {
        headings.series.push(Series::line(
            d.label.clone(),
            Stroke::new(style::series_colour(k + 2), Dash::nth(k)),
            d.points.clone(),
        ));
    }
    time_figure("θ, θref and the tracker's angles", vec![headings])
}

/// The tracker's quantities that are not angles, a panel per unit (lengths, pure
/// pursuit's curvature); none for a tracker that logs only angles.
fn tracker_quantities(diagnostics: &[Diagnostic]) -> Option<Figure> {
    let mut panels: Vec<Panel> = Vec::new();
    for unit in ["m", "1/m"] {
        let mine: Vec<_> = diagnostics.iter().filter(|d| d.unit == unit).collect();
        if mine.is_empty() {
            continue;
        }
        let quantity = if unit == "m" { "length" } else { "curvature" };
        let mut p = Panel::new("t (s)", &format!("{quantity} ({unit})"));
        for (k, d) in mine.iter().enumerate() {
            p.series.push(Series::line(
                d.label.clone(),
                Stroke::nth(k),
                d.points.clone(),
            ));
        }
        panels.push(p);
    }
    (!panels.is_empty()).then(|| time_figure("the tracker's own quantities", panels))
}

/// V(t) and W(t): the tracker's command dashed over what was sent, so that they part
/// where the avoider acted.
fn commands(s: &[Sample]) -> Figure {
    let mut v = Panel::new("t (s)", "V (m/s)");
    v.series = vec![
        Series::line("sent to the robot", style::TRUTH, over_time(s, |x| x.v_out)),
        Series::line(
            "the tracker's command",
            Stroke::nth(1),
            over_time(s, |x| x.out.v),
        ),
    ];
    let mut w = Panel::new("t (s)", "W (rad/s)");
    w.series = vec![
        Series::line("sent to the robot", style::TRUTH, over_time(s, |x| x.w_out)),
        Series::line(
            "the tracker's command",
            Stroke::nth(1),
            over_time(s, |x| x.out.w),
        ),
    ];
    time_figure("V(t) and W(t) sent to the robot", vec![v, w])
}

/// The wheel torques from the log's `/wheels`; none for a plant without wheels.
fn wheel_torques(replay: &Replay) -> Option<Figure> {
    let wheels = replay.wheels();
    if wheels.is_empty() {
        return None;
    }
    let mut p = Panel::new("t (s)", "wheel torque (N·m)");
    p.series = vec![
        Series::line(
            "right",
            Stroke::new(style::okabe_ito::BLUE, Dash::Solid),
            wheels
                .iter()
                .map(|w| (w.t, f64::from(w.right.torque)))
                .collect(),
        ),
        Series::line(
            "left",
            Stroke::new(style::okabe_ito::VERMILLION, Dash::Dashed),
            wheels
                .iter()
                .map(|w| (w.t, f64::from(w.left.torque)))
                .collect(),
        ),
    ];
    Some(time_figure("wheel torques", vec![p]))
}

/// Panels stacked over a shared time axis.
fn time_figure(title: &str, panels: Vec<Panel>) -> Figure {
    let stacked = panels.len() > 1;
    Figure {
        title: title.into(),
        width: WIDTH,
        panel_height: if stacked { 660 } else { 900 },
        columns: 1,
        panels,
        caption: Vec::new(),
    }
}

/// One of the tracker's logged quantities over time, with its unit.
struct Diagnostic {
    label: String,
    unit: &'static str,
    points: Vec<(f64, f64)>,
}

/// The unit of a tracker quantity, by its name as the trackers log them (angles start
/// with "theta", pure pursuit's curvature is 1/m; every other one is a length).
fn unit_of(name: &str) -> &'static str {
    if name.starts_with("theta") {
        "rad"
    } else if name == "curvature" {
        "1/m"
    } else {
        "m"
    }
}

fn tracker_diagnostics(s: &[Sample]) -> Vec<Diagnostic> {
    let Some(first) = s.first() else {
        return Vec::new();
    };
    let d = &first.out.diagnostics;
    d.values
        .iter()
        .map(|(n, _)| Diagnostic {
            label: format!("{} {n}", d.tracker),
            unit: unit_of(n),
            points: s
                .iter()
                .filter_map(|x| x.out.diagnostics.get(n).map(|v| (x.t, v)))
                .collect(),
        })
        .collect()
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

/// The path in the room: reference dotted, truth solid, odometry dashed over it (so the
/// truth shows through), walls and boxes, the obstacle map's cells.
fn xy(replay: &Replay) -> Figure {
    let samples = &replay.outcome.trace.samples;
    let pick = |f: fn(&Sample) -> (f64, f64)| samples.iter().map(f).collect::<Vec<_>>();
    let mut p = Panel::new("x (m)", "y (m)");
    p.equal_axes = true;
    for (k, o) in replay.world.obstacles.iter().enumerate() {
        p.series.push(Series {
            name: (k == 0).then(|| "walls and boxes".to_string()),
            mark: Mark::Outline,
            points: rectangle(o),
        });
    }
    let map = map_points(replay);
    if !map.is_empty() {
        p.series.push(Series {
            name: Some("obstacle map (odometry frame)".into()),
            mark: Mark::Cells(style::GREY),
            points: map,
        });
    }
    p.series.extend([
        Series::line(
            "reference",
            style::REFERENCE,
            pick(|s| (s.reference.position.x, s.reference.position.y)),
        ),
        Series::line(
            "true pose",
            style::TRUTH,
            pick(|s| (s.pose_in_world.x, s.pose_in_world.y)),
        ),
        Series::line(
            "odometry",
            style::ODOMETRY,
            pick(|s| (s.pose_in_odom.x, s.pose_in_odom.y)),
        ),
    ]);
    Figure {
        title: "path against the reference".into(),
        width: 1600,
        panel_height: 1520,
        columns: 1,
        panels: vec![p],
        caption: Vec::new(),
    }
}

/// The obstacle map's occupied cells' centres, from the last `/map` grid of a Foxglove
/// log (`topics::map_grid`: row-major bytes from the grid's corner, one per cell, in
/// odom); none from a ROS 2 log.
fn map_points(replay: &Replay) -> Vec<(f64, f64)> {
    use foxglove::messages::Grid;
    use foxglove::Decode;
    let Some(grid) = replay
        .contents
        .on("/map")
        .filter_map(|m| Grid::decode(m.data.as_slice()).ok())
        .last()
    else {
        return Vec::new();
    };
    let (Some(cell), Some(corner)) = (grid.cell_size, grid.pose.and_then(|p| p.position)) else {
        return Vec::new();
    };
    let stride = grid.row_stride.max(1) as usize;
    let step = grid.cell_stride.max(1) as usize;
    grid.data
        .iter()
        .enumerate()
        .filter(|(k, &v)| k % step == 0 && v > 0)
        .map(|(k, _)| {
            let (row, col) = (k / stride, (k % stride) / step);
            (
                corner.x + (col as f64 + 0.5) * cell.x,
                corner.y + (row as f64 + 0.5) * cell.y,
            )
        })
        .collect()
}
