//! Static world geometry: walls as thick segments, boxes static or movable.
//!
//! Kept in f64 world coordinates; the physics plant converts to rapier's f32 when it
//! builds its colliders, and the laser sees the same colliders.

use crate::pose::{Pose, Vec2};
use crate::reference::MIN_SEGMENT_M;
use crate::robot::RobotSpec;
use crate::scene::Obstacle;
use crate::spec::check::{coordinate, finite, non_negative, range, within, SpecError};
use rapier2d::parry::math::{Pose as ParryPose, Vector as ParryVector};
use rapier2d::parry::query::intersection_test;
use rapier2d::parry::shape::Cuboid;
use serde::{Deserialize, Serialize};

/// A wall from `from` to `to`, `thickness` wide, capped so that walls meeting at a corner
/// close it. Rooms and doorways are written as runs of these.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// One end of the wall's centre line, (x, y) in the world frame, m.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
    pub from: [f64; 2],
    /// The other end, (x, y) in the world frame, m.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
    pub to: [f64; 2],
    /// The wall's thickness, m; each end is capped by half of it.
    #[serde(default = "default_thickness")]
    #[schemars(range(min = range::EXTENT_M.0, max = range::EXTENT_M.1))]
    pub thickness: f64,
}

fn default_thickness() -> f64 {
    0.1
}

/// A box: static (furniture, pillars) or movable (mass, and floor friction).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// The box's centre, (x, y) in the world frame, m.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
    pub center: [f64; 2],
    /// Side lengths along the box's own x and y, m.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    #[schemars(inner(range(min = crate::spec::check::range::EXTENT_M.0, max = crate::spec::check::range::EXTENT_M.1)))]
    pub size: [f64; 2],
    /// The box's heading: its x axis from the world's, rad.
    #[serde(default)]
    pub angle: f64,
    /// Whether the robot can push it (a body of `mass_kg` on the floor), or it is fixed.
    #[serde(default)]
    pub movable: bool,
    /// Mass of a movable box, kg.
    #[serde(default = "default_box_mass")]
    #[schemars(range(min = crate::spec::check::range::BOX_MASS_KG.0, max = crate::spec::check::range::BOX_MASS_KG.1))]
    pub mass_kg: f64,
    /// Friction coefficient, against the robot and (movable boxes) the floor.
    #[serde(default = "default_box_friction")]
    #[schemars(range(min = 0.0))]
    pub friction: f64,
}

fn default_box_mass() -> f64 {
    5.0
}

fn default_box_friction() -> f64 {
    0.5
}

fn point(field: &str, p: [f64; 2]) -> Result<(), SpecError> {
    coordinate(&format!("{field}[0]"), p[0])?;
    coordinate(&format!("{field}[1]"), p[1])?;
    Ok(())
}

impl WallSpec {
    /// Checks the wall, naming a field as its `[[walls]]` entry does (`to`).
    pub fn check(&self) -> Result<(), SpecError> {
        point("from", self.from)?;
        point("to", self.to)?;
        let (a, b) = (Vec2::from(self.from), Vec2::from(self.to));
        if (b - a).norm() < MIN_SEGMENT_M {
            return Err(SpecError::new(
                "to",
                format!("must be at least {MIN_SEGMENT_M} m from `from`"),
            ));
        }
        within("thickness", self.thickness, range::EXTENT_M, "m")?;
        Ok(())
    }

    /// The wall as the scene's obstacle number `index`.
    pub fn obstacle(&self, index: usize) -> Obstacle {
        let (a, b) = (Vec2::from(self.from), Vec2::from(self.to));
        let along = b - a;
        let centre = (a + b) / 2.0;
        Obstacle {
            name: format!("walls[{index}]"),
            pose: Pose::new(centre.x, centre.y, along.y.atan2(along.x)),
            half_extents: Vec2::new((along.norm() + self.thickness) / 2.0, self.thickness / 2.0),
            movable: None,
            friction: 0.5,
        }
    }
}

impl BoxSpec {
    /// Checks the box, naming a field as its `[[boxes]]` entry does (`size[1]`).
    pub fn check(&self) -> Result<(), SpecError> {
        point("center", self.center)?;
        for (k, field) in ["size[0]", "size[1]"].into_iter().enumerate() {
            within(field, self.size[k], range::EXTENT_M, "m")?;
        }
        finite("angle", self.angle)?;
        within("mass_kg", self.mass_kg, range::BOX_MASS_KG, "kg")?;
        non_negative("friction", self.friction)?;
        Ok(())
    }

    /// The box as the scene's obstacle number `index`.
    pub fn obstacle(&self, index: usize) -> Obstacle {
        Obstacle {
            name: format!("boxes[{index}]"),
            pose: Pose::new(self.center[0], self.center[1], self.angle),
            half_extents: Vec2::new(self.size[0] / 2.0, self.size[1] / 2.0),
            movable: self.movable.then_some((self.mass_kg, self.friction)),
            friction: self.friction,
        }
    }
}

/// A pose in parry's f32 types.
pub fn to_parry(pose: Pose) -> ParryPose {
    ParryPose::new(
        ParryVector::new(pose.x as f32, pose.y as f32),
        pose.theta as f32,
    )
}

/// The chassis rectangle's pose in the world when base_link is at `pose_in_world`.
pub fn chassis_pose(robot: &RobotSpec, pose_in_world: Pose) -> Pose {
    pose_in_world.compose(Pose::new(robot.body_offset_x_m, 0.0, 0.0))
}

/// The chassis rectangle as a parry shape.
pub fn chassis_shape(robot: &RobotSpec) -> Cuboid {
    Cuboid::new(ParryVector::new(
        (robot.length_m / 2.0) as f32,
        (robot.width_m / 2.0) as f32,
    ))
}

/// The first obstacle the chassis overlaps at `pose_in_world`, if any.
pub fn first_overlap<'o>(
    robot: &RobotSpec,
    pose_in_world: Pose,
    obstacles: &'o [Obstacle],
) -> Option<&'o Obstacle> {
    let chassis = chassis_shape(robot);
    let chassis_pose = to_parry(chassis_pose(robot, pose_in_world));
    obstacles.iter().find(|o| {
        let shape = Cuboid::new(ParryVector::new(
            o.half_extents.x as f32,
            o.half_extents.y as f32,
        ));
        intersection_test(&chassis_pose, &chassis, &to_parry(o.pose), &shape)
            .map(|hit| hit.intersecting)
            .unwrap_or(false)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_is_capped_and_rotated() {
        let w = WallSpec {
            from: [0.0, 0.0],
            to: [0.0, 2.0],
            thickness: 0.2,
        }
        .obstacle(3);
        assert_eq!(w.name, "walls[3]");
        assert!((w.pose.x).abs() < 1e-12 && (w.pose.y - 1.0).abs() < 1e-12);
        assert!((w.pose.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((w.half_extents.x - 1.1).abs() < 1e-12 && (w.half_extents.y - 0.1).abs() < 1e-12);
    }

    #[test]
    fn overlap_sees_the_chassis_not_just_base_link() {
        let robot = RobotSpec::pioneer_2dx();
        // A wall 0.2 m behind base_link: the chassis reaches back 0.26 m.
        let wall = WallSpec {
            from: [-0.2, -1.0],
            to: [-0.2, 1.0],
            thickness: 0.02,
        }
        .obstacle(0);
        let start = Pose::new(0.0, 0.0, 0.0);
        assert!(first_overlap(&robot, start, std::slice::from_ref(&wall)).is_some());
        let clear = Pose::new(0.5, 0.0, 0.0);
        assert!(first_overlap(&robot, clear, std::slice::from_ref(&wall)).is_none());
    }
}
