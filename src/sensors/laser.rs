//! A SICK LMS200 as mounted on the Pioneer: a fan of beams over 180°, ray-cast against the
//! scene's walls and boxes, never against the robot itself.
//!
//! 181 beams at 1° (361 at 0.5°), 8.0 m range (the 8.192 m mode as an option), 10 Hz.
//! Each return gets seeded Gaussian noise (the LMS200's typical spread is about 5 mm in
//! its 8 m mode); a beam with no return reads the maximum range, exactly. The scan is
//! instantaneous: the LMS200's 13 ms sweep and its serial latency are not modelled.

use crate::pose::Pose;
use crate::scene::Scene;
use crate::sensors::beam_span;
use crate::spec::check::{non_negative, positive, range, within, SpecError};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier2d::prelude::{Ray, Vector};
use serde::{Deserialize, Serialize};

/// The most beams a scan may have: 0.05° over 180° (the LMS200 has 181 or 361); the
/// world's limit (`world/limits.rs`).
pub const MAX_BEAMS: u32 = 3_601;

/// The world file's `[laser]` table.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LaserSpec {
    /// Beams in the fan: 181 (1°) or 361 (0.5°) on the LMS200.
    #[schemars(range(min = 2, max = MAX_BEAMS))]
    pub beams: u32,
    /// Angle from first to last beam, rad (π: 180°).
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = std::f64::consts::TAU))]
    pub fov_rad: f64,
    /// Maximum range, m: 8.0, or 8.192 in the LMS200's mm mode.
    #[schemars(range(min = range::RANGE_M.0, max = range::RANGE_M.1))]
    pub range_m: f64,
    /// Scans per second; the period must be a whole number of ticks.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rate_hz: f64,
    /// Mount on the chassis, (x, y, θ) in base_link, m and rad. The LMS200 sits on the
    /// Pioneer's top plate near the front; 0.13 m ahead of the axle is an estimate from
    /// the chassis outline.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    #[schemars(inner(range(min = crate::spec::check::range::OFFSET_M.0, max = crate::spec::check::range::OFFSET_M.1)))]
    pub mount: [f64; 3],
    /// Standard deviation of the range noise, m.
    #[schemars(range(min = 0.0))]
    pub noise_m: f64,
}

impl Default for LaserSpec {
    fn default() -> Self {
        Self {
            beams: 181,
            fov_rad: std::f64::consts::PI,
            range_m: 8.0,
            rate_hz: 10.0,
            mount: [0.13, 0.0, 0.0],
            noise_m: 0.005,
        }
    }
}

impl LaserSpec {
    /// Checks the fan and its mount, naming a field as `[laser]` does.
    pub fn check(&self) -> Result<(), SpecError> {
        if self.beams < 2 {
            return Err(SpecError::new("beams", "must be at least 2"));
        }
        let fov = positive("fov_rad", self.fov_rad)?;
        if fov > std::f64::consts::TAU {
            return Err(SpecError::new(
                "fov_rad",
                format!("must be at most 2π, got {fov}"),
            ));
        }
        within("range_m", self.range_m, range::RANGE_M, "m")?;
        positive("rate_hz", self.rate_hz)?;
        for (i, m) in self.mount.iter().enumerate() {
            within(&format!("mount[{i}]"), *m, range::OFFSET_M, "m or rad")?;
        }
        non_negative("noise_m", self.noise_m)?;
        Ok(())
    }

    /// Ticks of `dt` between scans: 1/rate must be a whole number of them.
    pub fn period_ticks(&self, dt: f64) -> Result<u64, SpecError> {
        crate::spec::ticks::whole_ticks(1.0 / self.rate_hz, dt).ok_or_else(|| {
            SpecError::new(
                "rate_hz",
                format!("1/rate must be a whole number of ticks (sim.dt = {dt} s)"),
            )
        })
    }

    /// The first beam's angle in the laser frame, rad.
    pub fn angle_min(&self) -> f64 {
        -self.fov_rad / 2.0
    }

    /// The angle between beams, rad.
    pub fn angle_increment(&self) -> f64 {
        self.fov_rad / f64::from(self.beams - 1)
    }

    /// The laser's pose in the frame that `base` is given in.
    pub fn laser_pose(&self, base: Pose) -> Pose {
        let [mx, my, mt] = self.mount;
        base.compose(Pose::new(mx, my, mt))
    }
}

/// One sweep: ranges from `angle_min` in steps of `angle_increment`, in the laser frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Simulated time, s.
    pub t: f64,
    /// The first beam's angle in the laser frame, rad (−fov/2).
    pub angle_min: f64,
    /// The angle between consecutive beams, rad.
    pub angle_increment: f64,
    /// The laser's maximum range, m: a beam that reads it had no return.
    pub range_max: f64,
    /// Range of each beam, m, first to last (simulated, not rounded as the log rounds them).
    pub ranges: Vec<f64>,
}

impl Scan {
    /// (angle in the laser frame, range) of every beam that returned.
    pub fn returns(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.ranges
            .iter()
            .enumerate()
            .filter(|(_, &r)| r < self.range_max)
            .map(|(i, &r)| (self.angle_min + i as f64 * self.angle_increment, r))
    }
}

/// The simulated laser: its spec, a seeded noise stream and its scan period.
pub struct Laser {
    /// The `[laser]` table it was built from.
    pub spec: LaserSpec,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    /// Ticks between scans.
    period_ticks: u64,
}

/// The RNG stream of the laser's noise (other noise sources take other streams).
const LASER_STREAM: u64 = 1;

impl Laser {
    /// A laser of `spec` whose range noise is seeded by `seed`, scanning every tick until
    /// [`Laser::every`] says otherwise.
    pub fn new(spec: LaserSpec, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(LASER_STREAM);
        let noise =
            (spec.noise_m > 0.0).then(|| Normal::new(0.0, spec.noise_m).expect("validated σ"));
        Self {
            spec,
            rng,
            noise,
            period_ticks: 1,
        }
    }

    /// This laser, scanning every `ticks` ticks of the physics clock (1/rate_hz).
    pub fn every(self, ticks: u64) -> Self {
        Self {
            period_ticks: ticks.max(1),
            ..self
        }
    }

    /// Sweeps once from base_link at `base_in_world`. Without a scene there is nothing to
    /// see, and every beam reads the maximum.
    pub fn scan(&mut self, scene: Option<&Scene>, base_in_world: Pose, t: f64) -> Scan {
        let spec = self.spec;
        let laser = spec.laser_pose(base_in_world);
        let mut ranges = vec![spec.range_m; spec.beams as usize];
        if let Some(scene) = scene {
            for (range, toi) in ranges.iter_mut().zip(nearest_hits(scene, &spec, laser)) {
                if let Some(toi) = toi {
                    let noise = self.noise.map_or(0.0, |n| n.sample(&mut self.rng));
                    *range = (f64::from(toi) + noise).clamp(0.0, spec.range_m);
                }
            }
        }
        Scan {
            t,
            angle_min: spec.angle_min(),
            angle_increment: spec.angle_increment(),
            range_max: spec.range_m,
            ranges,
        }
    }
}

/// How much a collider's box is loosened before the beams that may meet it are picked, m:
/// far above the f32 round-off of a box or of a ray in the cuboid's frame (10⁻⁶ m in a
/// room), far below anything a laser resolves.
const BOX_SLACK_M: f32 = 1e-3;

/// The nearest hit of every beam of a scan from `laser` (world frame), as an f32 time of
/// impact, `None` for a beam that meets nothing within range.
///
/// The numbers are rapier's own: its query pipeline casts each ray through its broad
/// phase's tree and keeps the nearest of each collider's `Shape::cast_ray`; here one
/// query per scan finds the colliders within range, [`beam_span`] the beams that can
/// meet each one, and each of those beams gets the same `Shape::cast_ray` (whose time of
/// impact does not depend on the bound it is given) and keeps the nearest. A beam no
/// box covers meets nothing, so the minimum over the rest is rapier's, bit for bit.
fn nearest_hits(scene: &Scene, spec: &LaserSpec, laser: Pose) -> Vec<Option<f32>> {
    let beams = spec.beams as usize;
    let origin = Vector::new(laser.x as f32, laser.y as f32);
    let range = spec.range_m as f32;
    let fan = beam_span::Fan {
        origin: [f64::from(origin.x), f64::from(origin.y)],
        first_rad: laser.theta + spec.angle_min(),
        step_rad: spec.angle_increment(),
        beams,
    };
    // The direction of a beam, as it was cast before the culling: the f64 angle from the
    // first beam, its cosine and sine in f32.
    let directions: Vec<Vector> = (0..beams)
        .map(|i| {
            let angle = fan.first_rad + i as f64 * fan.step_rad;
            Vector::new(angle.cos() as f32, angle.sin() as f32)
        })
        .collect();
    let mut nearest = vec![f32::INFINITY; beams];
    for (collider, aabb) in scene.colliders_near(origin, range, BOX_SLACK_M) {
        let (mins, maxs) = (aabb.mins, aabb.maxs);
        let spans = fan.beams_meeting(
            [f64::from(mins.x), f64::from(mins.y)],
            [f64::from(maxs.x), f64::from(maxs.y)],
        );
        for i in spans.into_iter().flatten().flatten() {
            let ray = Ray::new(origin, directions[i]);
            if let Some(toi) = collider
                .shape()
                .cast_ray(collider.position(), &ray, range, true)
            {
                nearest[i] = nearest[i].min(toi);
            }
        }
    }
    // rapier's pipeline keeps a hit only short of the range.
    nearest
        .into_iter()
        .map(|toi| (toi < range).then_some(toi))
        .collect()
}

impl crate::sensors::Sensor for Laser {
    type Reading = Scan;

    fn period_ticks(&self) -> u64 {
        self.period_ticks
    }

    fn read(&mut self, view: &crate::sensors::SensorView<'_>) -> Scan {
        self.scan(view.scene, view.base_in_world, view.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{self, World};
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::Uniform;

    /// The scan as it was cast before the culling: rapier's pipeline, beam by beam.
    fn through_the_pipeline(scene: &Scene, spec: &LaserSpec, laser: Pose) -> Vec<Option<f32>> {
        let query = scene.query_pipeline();
        let origin = Vector::new(laser.x as f32, laser.y as f32);
        (0..spec.beams)
            .map(|i| {
                let angle = laser.theta + spec.angle_min() + f64::from(i) * spec.angle_increment();
                let ray = Ray::new(origin, Vector::new(angle.cos() as f32, angle.sin() as f32));
                query
                    .cast_ray(&ray, spec.range_m as f32, true)
                    .map(|(_, toi)| toi)
            })
            .collect()
    }

    fn same_ranges_everywhere(world: &World, spec: LaserSpec, poses: usize) {
        let scene = crate::sim::build_scene(world).expect("a world with walls");
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut u = |a: f64, b: f64| Uniform::new(a, b).unwrap().sample(&mut rng);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..poses {
            // Anywhere in and around the room, inside boxes too.
            let base = Pose::new(u(-6.0, 9.0), u(-9.0, 7.0), u(-7.0, 7.0));
            let laser = spec.laser_pose(base);
            let (culled, all) = (
                nearest_hits(&scene, &spec, laser),
                through_the_pipeline(&scene, &spec, laser),
            );
            assert_eq!(
                culled
                    .iter()
                    .map(|t| t.map(f32::to_bits))
                    .collect::<Vec<_>>(),
                all.iter().map(|t| t.map(f32::to_bits)).collect::<Vec<_>>(),
                "from {laser:?}"
            );
            hits += all.iter().flatten().count();
            misses += all.iter().filter(|t| t.is_none()).count();
        }
        assert!(
            hits > poses * 10 && misses > poses,
            "{hits} hits, {misses} misses"
        );
    }

    #[test]
    fn the_culled_scan_is_rapiers_bit_for_bit_in_the_lab() {
        let lab = world::load("lab").unwrap();
        for (beams, range_m) in [(181, 8.0), (1081, 8.0), (45, 3.0), (361, 30.0)] {
            let spec = LaserSpec {
                beams,
                range_m,
                ..LaserSpec::default()
            };
            same_ranges_everywhere(&lab, spec, 300);
        }
        let full_circle = LaserSpec {
            fov_rad: std::f64::consts::TAU,
            ..LaserSpec::default()
        };
        same_ranges_everywhere(&lab, full_circle, 300);
    }

    #[test]
    fn the_culled_scan_is_rapiers_bit_for_bit_on_a_map() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/maps/lab_map.toml");
        let map = world::load(path).unwrap();
        same_ranges_everywhere(&map, LaserSpec::default(), 300);
    }
}
