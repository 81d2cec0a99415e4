//! Foxglove well-known messages built from the simulation's state.
//!
//! Frames follow REP-105: `world` (truth), `odom` (where odometry started: the world at
//! t = 0, drifting from it as odometry does), `base_link`, `laser`.

use crate::pose::{Pose, Vec2};
use crate::record::logged::{self, compose_inverse};
use crate::sensors::laser::{LaserSpec, Scan};
use crate::sim::Sample;
use crate::world::World;
use foxglove::messages::{
    self as fg, Color, CubePrimitive, FrameTransform, FrameTransforms, LaserScan, LinePrimitive,
    PoseInFrame, Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
};

pub use fg::log::Level;

/// `ns` simulated nanoseconds since the run's start, as a Foxglove timestamp.
pub fn timestamp(ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new(
        (ns / 1_000_000_000) as u32,
        (ns % 1_000_000_000) as u32,
    ))
}

fn quaternion(theta: f64) -> Option<Quaternion> {
    let half = theta / 2.0;
    Some(Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    })
}

fn fg_pose(p: Pose) -> Option<fg::Pose> {
    Some(fg::Pose {
        position: Some(Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        }),
        orientation: quaternion(p.theta),
    })
}

fn transform(ns: u64, parent: &str, child: &str, p: Pose) -> FrameTransform {
    FrameTransform {
        timestamp: timestamp(ns),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: Some(Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        }),
        rotation: quaternion(p.theta),
    }
}

/// world → odom → base_link → laser at a sample.
pub fn transforms(ns: u64, s: &Sample, laser: Option<&LaserSpec>) -> FrameTransforms {
    let world_from_odom = compose_inverse(s.pose_in_world, s.pose_in_odom);
    let mut transforms = vec![
        transform(ns, "world", "odom", world_from_odom),
        transform(ns, "odom", "base_link", s.pose_in_odom),
    ];
    if let Some(l) = laser {
        let [x, y, theta] = l.mount;
        transforms.push(transform(ns, "base_link", "laser", Pose::new(x, y, theta)));
    }
    FrameTransforms { transforms }
}

/// The pose `p` (x, y in m, θ in rad) in `frame`, at `ns` simulated nanoseconds.
pub fn pose_in_frame(ns: u64, frame: &str, p: Pose) -> PoseInFrame {
    PoseInFrame {
        timestamp: timestamp(ns),
        frame_id: frame.into(),
        pose: fg_pose(p),
    }
}

/// A scan as Foxglove draws it: a beam with no return is NaN, so nothing is drawn for it
/// (a range at the maximum would be drawn as a phantom arc).
pub fn laser_scan(ns: u64, scan: &Scan) -> LaserScan {
    let ranges = scan
        .ranges
        .iter()
        .map(|&r| logged::range(r, scan.range_max).unwrap_or(f64::NAN))
        .collect();
    LaserScan {
        timestamp: timestamp(ns),
        frame_id: "laser".into(),
        pose: fg_pose(Pose::new(0.0, 0.0, 0.0)),
        start_angle: scan.angle_min,
        end_angle: scan.angle_min + scan.angle_increment * (scan.ranges.len() as f64 - 1.0),
        ranges,
        intensities: Vec::new(),
    }
}

/// An event of the run as a Foxglove log message from `tracksim`, at its level.
pub fn log(ns: u64, level: Level, message: String) -> fg::Log {
    fg::Log {
        timestamp: timestamp(ns),
        level: level as i32,
        message,
        name: "tracksim".into(),
        file: String::new(),
        line: 0,
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn cube(p: Pose, size: Vec2, height: f64, c: Option<Color>) -> CubePrimitive {
    CubePrimitive {
        pose: Some(fg::Pose {
            position: Some(Vector3 {
                x: p.x,
                y: p.y,
                z: height / 2.0,
            }),
            orientation: quaternion(p.theta),
        }),
        size: Some(Vector3 {
            x: size.x,
            y: size.y,
            z: height,
        }),
        color: c,
    }
}

fn line(points: impl Iterator<Item = Vec2>, thickness: f64, c: Option<Color>) -> LinePrimitive {
    LinePrimitive {
        r#type: fg::line_primitive::Type::LineStrip as i32,
        thickness,
        scale_invariant: false,
        points: points
            .map(|p| fg::Point3 {
                x: p.x,
                y: p.y,
                z: 0.01,
            })
            .collect(),
        color: c,
        ..LinePrimitive::default()
    }
}

fn entity(ns: u64, frame: &str, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: timestamp(ns),
        frame_id: frame.into(),
        id: id.into(),
        ..SceneEntity::default()
    }
}

/// Walls, static boxes, and the reference path: sent at the start and again every second,
/// so that a viewer that seeks into the log still shows them.
pub fn static_scene(world: &World, ns: u64) -> SceneUpdate {
    let mut fixed = entity(ns, "world", "walls_and_boxes");
    for o in world.obstacles.iter().filter(|o| o.movable.is_none()) {
        let c = if o.name.starts_with("walls") {
            color(0.5, 0.5, 0.55, 1.0)
        } else {
            color(0.6, 0.4, 0.2, 1.0)
        };
        fixed.cubes.push(cube(o.pose, 2.0 * o.half_extents, 0.5, c));
    }
    let mut reference = entity(ns, "world", "reference");
    let end = world
        .reference
        .stops_at()
        .unwrap_or(world.duration)
        .min(world.duration);
    // A line is drawn by its ends; other paths by 200 steps in time.
    let steps = match world.reference.path {
        crate::reference::Path::Line { .. } => 1,
        _ => 200,
    };
    let points = (0..=steps).map(|i| world.reference.position(end * i as f64 / steps as f64));
    reference
        .lines
        .push(line(points, 0.02, color(0.1, 0.7, 0.2, 1.0)));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![fixed, reference],
    }
}

/// Movable boxes where they are now, and the path driven in the last second as an entity
/// of its own (`path_driven/<k>`, the last point of the one before included so that the
/// line is unbroken): sent every second. Foxglove keeps earlier entities, so the path
/// grows, and the log holds each point once.
pub fn moving_scene(
    world: &World,
    ns: u64,
    poses: Option<&[Pose]>,
    k: u64,
    path: &[Vec2],
) -> SceneUpdate {
    let mut movable = entity(ns, "world", "movable_boxes");
    if let Some(poses) = poses {
        for (o, p) in world.obstacles.iter().zip(poses) {
            if o.movable.is_some() {
                movable.cubes.push(cube(
                    *p,
                    2.0 * o.half_extents,
                    0.4,
                    color(0.9, 0.6, 0.1, 1.0),
                ));
            }
        }
    }
    let mut driven = entity(ns, "world", &format!("path_driven/{k}"));
    driven
        .lines
        .push(line(path.iter().copied(), 0.02, color(0.8, 0.1, 0.1, 1.0)));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![movable, driven],
    }
}

/// The obstacle map as a Foxglove Grid in the odometry frame: one UINT8 field,
/// `occupancy`, 100 for an occupied cell and 0 otherwise (ROS's OccupancyGrid values).
pub fn map_grid(ns: u64, grid: &crate::map::MapGrid) -> fg::Grid {
    use fg::packed_element_field::NumericType;
    fg::Grid {
        timestamp: timestamp(ns),
        frame_id: "odom".into(),
        pose: fg_pose(Pose::new(grid.corner.x, grid.corner.y, 0.0)),
        column_count: grid.columns as u32,
        cell_size: Some(fg::Vector2 {
            x: grid.cell_m,
            y: grid.cell_m,
        }),
        row_stride: grid.columns as u32,
        cell_stride: 1,
        fields: vec![fg::PackedElementField {
            name: "occupancy".into(),
            offset: 0,
            r#type: NumericType::Uint8 as i32,
        }],
        data: grid
            .occupied
            .iter()
            .map(|&o| if o { 100u8 } else { 0 })
            .collect::<Vec<u8>>()
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight reference is drawn by its two ends (the reference at 0 and where it
    /// stops); a curved one by 201 points along it.
    #[test]
    fn a_line_is_drawn_by_its_ends_and_a_circle_by_points_along_it() {
        let reference_points = |name: &str| {
            let world = crate::world::load(name).unwrap();
            let scene = static_scene(&world, 0);
            let e = scene.entities.iter().find(|e| e.id == "reference").unwrap();
            let points: Vec<(f64, f64)> = e.lines[0].points.iter().map(|p| (p.x, p.y)).collect();
            (world, points)
        };
        let (lab, points) = reference_points("lab");
        let crate::reference::Path::Line { a, b, .. } = lab.reference.path else {
            panic!("the lab follows a line");
        };
        assert_eq!(points.len(), 2);
        for (p, q) in points.iter().zip([a, b]) {
            assert!(
                (p.0 - q.x).abs() < 1e-9 && (p.1 - q.y).abs() < 1e-9,
                "{p:?} {q:?}"
            );
        }
        let (_, points) = reference_points("circle");
        assert_eq!(points.len(), 201);
    }
}
