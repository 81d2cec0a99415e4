//! Planar poses and the angle helpers every module shares.
//!
//! Headings are kept *unwrapped* (continuous) wherever they are integrated, so that
//! plots of θ(t) have no 2π jumps; differences of headings go through [`wrap_to_pi`].

use nalgebra::Vector2;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// A point or displacement in the plane, metres.
pub type Vec2 = Vector2<f64>;

/// A planar pose (x, y, θ): metres and radians, in whatever frame the name of the
/// variable holding it says (`pose_in_world`, `pose_in_odom`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading θ, rad, counter-clockwise from the frame's x axis (unwrapped where integrated).
    pub theta: f64,
}

impl Pose {
    /// The pose (x, y, θ), m and rad.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// Its position (x, y), m.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// A pose is also the rigid transform (SE(2)) from its own frame to the frame it is
    /// given in: `world_from_base`. The point `p_in_base`, in that frame.
    pub fn transform_point(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        Vec2::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y)
    }

    /// The inverse: `p_in_world` in the pose's own frame (base_from_world applied).
    pub fn inverse_transform_point(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Vec2::new(c * dx + s * dy, -s * dx + c * dy)
    }

    /// `self ∘ other`: with self = world_from_base and other = base_from_laser, the
    /// world_from_laser transform. Headings add, unwrapped.
    pub fn compose(&self, other: Pose) -> Pose {
        let p = self.transform_point(other.position());
        Pose::new(p.x, p.y, self.theta + other.theta)
    }

    /// The inverse transform: base_from_world from world_from_base.
    pub fn inverse(&self) -> Pose {
        let p = rotate(-self.theta, -self.position());
        Pose::new(p.x, p.y, -self.theta)
    }
}

/// ω × a for a planar vector a (ω about the vertical): the velocity of a point at a from
/// a centre turning at ω.
pub fn cross(omega: f64, a: Vec2) -> Vec2 {
    Vec2::new(-omega * a.y, omega * a.x)
}

/// `v` turned by `theta` (the rotation part of SE(2)).
pub fn rotate(theta: f64, v: Vec2) -> Vec2 {
    let (s, c) = theta.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// A turn by an angle, its sine and cosine computed once: [`rotate`] for one angle used
/// many times (the same arithmetic, so the same bits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    sin: f64,
    cos: f64,
}

impl Rotation {
    /// The turn by `theta`, rad.
    pub fn of(theta: f64) -> Self {
        let (sin, cos) = theta.sin_cos();
        Self { sin, cos }
    }

    /// `v` turned: `rotate(theta, v)`.
    pub fn apply(&self, v: Vec2) -> Vec2 {
        let (s, c) = (self.sin, self.cos);
        Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
}

/// The unit vector at heading `theta`.
pub fn unit(theta: f64) -> Vec2 {
    Vec2::new(theta.cos(), theta.sin())
}

/// Maps an angle to (−π, π].
pub fn wrap_to_pi(angle: f64) -> f64 {
    let wrapped = angle - TAU * (angle / TAU).round();
    // `round` leaves [−π, π]; fold the lower end onto +π so the range is half-open.
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

/// The representative of `angle` (mod 2π) nearest to `near`: the branch choice of
/// PAPER.md step 2 ("take the branch of θez nearest θ\[n\]").
pub fn nearest_branch(angle: f64, near: f64) -> f64 {
    near + wrap_to_pi(angle - near)
}

/// sin(u)/u, with its limit 1 at u = 0 (series below 1e-4, where the quotient loses digits).
pub fn sinc(u: f64) -> f64 {
    if u.abs() < 1e-4 {
        1.0 - u * u / 6.0
    } else {
        u.sin() / u
    }
}

/// The exact arc step of the unicycle (PAPER.md) from `pose` under (v, w) held for `h`
/// seconds. With (V, W) held the unicycle drives an arc, whose chord has length
/// V·h·sinc(W h/2) and direction θ + W h/2: the paper's zero-order-hold step written
/// without the V/W quotient, so W = 0 needs no special case.
pub fn arc_step(pose: Pose, v: f64, w: f64, h: f64) -> Pose {
    let half_turn = 0.5 * w * h;
    let chord = v * h * sinc(half_turn);
    let chord_heading = pose.theta + half_turn;
    Pose {
        x: pose.x + chord * chord_heading.cos(),
        y: pose.y + chord * chord_heading.sin(),
        theta: pose.theta + w * h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_turns_as_rotate_does_bit_for_bit() {
        for k in -50..50 {
            let theta = f64::from(k) * 0.377;
            let v = Vec2::new(0.3 * f64::from(k), -1.7);
            assert_eq!(Rotation::of(theta).apply(v), rotate(theta, v));
        }
    }

    #[test]
    fn a_transform_and_its_inverse_undo_each_other() {
        let world_from_base = Pose::new(1.0, -2.0, 0.7);
        let p = Vec2::new(0.3, 0.4);
        let q = world_from_base.transform_point(p);
        assert!((world_from_base.inverse_transform_point(q) - p).norm() < 1e-15);
        let identity = world_from_base.compose(world_from_base.inverse());
        assert!(identity.position().norm() < 1e-15 && identity.theta.abs() < 1e-15);
        // Composition carries a point through both frames.
        let base_from_laser = Pose::new(0.13, 0.02, 0.1);
        let world_from_laser = world_from_base.compose(base_from_laser);
        let direct = world_from_base.transform_point(base_from_laser.transform_point(p));
        assert!((world_from_laser.transform_point(p) - direct).norm() < 1e-15);
        assert!((rotate(std::f64::consts::FRAC_PI_2, Vec2::x()) - Vec2::y()).norm() < 1e-15);
    }

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap_to_pi(PI), PI);
        assert_eq!(wrap_to_pi(-PI), PI);
        assert!((wrap_to_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_to_pi(0.5 + 4.0 * TAU) - 0.5).abs() < 1e-12);
        assert!((wrap_to_pi(-0.5 - 3.0 * TAU) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn nearest_branch_stays_within_pi() {
        for &(a, near) in &[(0.1, 10.0), (-3.0, 3.0), (100.0, -7.0)] {
            let b = nearest_branch(a, near);
            assert!((b - near).abs() <= PI + 1e-12);
            assert!(wrap_to_pi(b - a).abs() < 1e-9);
        }
    }

    #[test]
    fn sinc_is_continuous_at_the_switch() {
        let below = sinc(0.999_999e-4);
        let above = sinc(1.000_001e-4);
        assert!((below - above).abs() < 1e-12);
        assert_eq!(sinc(0.0), 1.0);
    }

    #[test]
    fn matches_the_papers_quotient_form() {
        let p = Pose::new(0.3, -0.2, 0.7);
        let (v, w, h) = (0.4, 1.3, 0.1);
        let next = arc_step(p, v, w, h);
        let th1 = p.theta + w * h;
        let x1 = p.x + (v / w) * (th1.sin() - p.theta.sin());
        let y1 = p.y + (v / w) * (p.theta.cos() - th1.cos());
        assert!((next.x - x1).abs() < 1e-15);
        assert!((next.y - y1).abs() < 1e-15);
        assert_eq!(next.theta, th1);
    }

    #[test]
    fn straight_line_when_w_is_zero() {
        let next = arc_step(Pose::new(1.0, 2.0, 0.5), 2.0, 0.0, 0.25);
        assert!((next.x - (1.0 + 0.5 * 0.5f64.cos())).abs() < 1e-15);
        assert!((next.y - (2.0 + 0.5 * 0.5f64.sin())).abs() < 1e-15);
    }

    #[test]
    fn sub_steps_compose_to_the_whole_step() {
        let p = Pose::new(0.0, 0.0, 0.2);
        let whole = arc_step(p, 0.8, 2.0, 0.1);
        let mut q = p;
        for _ in 0..100 {
            q = arc_step(q, 0.8, 2.0, 0.001);
        }
        assert!((q.x - whole.x).abs() < 1e-14 && (q.y - whole.y).abs() < 1e-14);
        assert!((q.theta - whole.theta).abs() < 1e-14);
    }
}
