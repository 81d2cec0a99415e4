//! What both profiles log alike, so that their messages agree (an exported log equals a
//! recorded one, byte for byte): a scan's ranges on the log's grid, and the odometry
//! frame in the world.

use crate::pose::{rotate, Pose};

/// The log's range grid: 2⁻¹⁰ m (0.98 mm), the LMS200's 1 mm resolution on a binary grid,
/// so that each range's low mantissa bits are zero and zstd compresses the scans (full
/// doubles of noisy ranges made a third of a lab log). The simulation's own scans, which
/// the map and the avoider use, are not rounded.
pub const RANGE_STEP_M: f64 = 1.0 / 1024.0;

/// A range as the log keeps it: on the [`RANGE_STEP_M`] grid, or `None` for a beam with
/// no return. Every profile logs ranges through this, so their scans agree.
pub fn range(r: f64, range_max: f64) -> Option<f64> {
    if r >= range_max {
        return None;
    }
    let on_grid = (r / RANGE_STEP_M).round() * RANGE_STEP_M;
    // A return just short of the maximum stays short of it on the grid.
    Some(if on_grid >= range_max {
        ((range_max / RANGE_STEP_M).ceil() - 1.0) * RANGE_STEP_M
    } else {
        on_grid
    })
}

/// `a ∘ b⁻¹` for planar poses: with a = world_from_base and b = odom_from_base, the
/// world_from_odom transform (ROS 2's map → odom).
pub fn compose_inverse(a: Pose, b: Pose) -> Pose {
    // One rotation, by θa − θb: composing with b's inverse would round twice.
    let theta = a.theta - b.theta;
    let p = a.position() - rotate(theta, b.position());
    Pose::new(p.x, p.y, theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_from_odom_undoes_odometry() {
        let world_from_base = Pose::new(1.0, 2.0, 0.5);
        let odom_from_base = Pose::new(0.3, -0.1, 0.2);
        let w = compose_inverse(world_from_base, odom_from_base);
        // world_from_odom ∘ odom_from_base = world_from_base.
        let (s, c) = w.theta.sin_cos();
        let x = w.x + c * odom_from_base.x - s * odom_from_base.y;
        let y = w.y + s * odom_from_base.x + c * odom_from_base.y;
        assert!((x - 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12);
        assert!((w.theta + odom_from_base.theta - 0.5).abs() < 1e-12);
    }
}
