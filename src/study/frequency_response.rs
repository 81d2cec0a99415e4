//! Frequency responses of a plant's velocity loops: how the forward speed (or the turn
//! rate) follows a sinusoidal command about an operating point.
//!
//! The plant is built from its world as a run builds it and driven on its own, without a
//! tracker or the host–robot link: the command is held at the operating point (V₀, W₀)
//! for a settling time, then one of its two components becomes X₀ + A·sin(2πft),
//! updated every tick. The response is read from the true pose (the tick's displacement
//! along the heading over dt, and the heading's change over dt), so a plant needs no
//! method of its own to be measured. Over whole periods after the settling,
//! y(t) ≈ a + b·t + c·sin(2πft) + d·cos(2πft) is fitted by least squares (the slope b takes
//! a slow drift out of the fit): the gain is √(c² + d²)/A, the phase atan2(d, c).
//!
//! The fit's residual, as an RMS over A, is reported as the distortion: what the loop did
//! that is not a sinusoid at f. It is the measure of how linear the loop was at this
//! amplitude: the physics plant's firmware ramps its setpoint at TransAcc/RotAcc, so a
//! sinusoid whose acceleration 2πf·A exceeds that is rate-limited, and its response is a
//! triangle of smaller amplitude and later phase (a describing function, not a transfer
//! function). The identified model holds the ramps in its fitted lags, not in its input
//! (`plant/identified.rs`), and stays linear at any amplitude.

use crate::sim::{build_plant, build_scene, SimError};
use crate::world::World;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::TAU;

/// Which velocity loop is probed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityLoop {
    /// The forward speed V.
    Translation,
    /// The turn rate W.
    Rotation,
}

/// One sinusoidal probe of a loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The loop probed.
    pub velocity_loop: VelocityLoop,
    /// The operating point (V₀ m/s, W₀ rad/s) the sinusoid is added to.
    pub operating: (f64, f64),
    /// The sinusoid's amplitude A, in the loop's unit (m/s or rad/s).
    pub amplitude: f64,
    /// Its frequency f, Hz.
    pub frequency_hz: f64,
    /// Time at the operating point before the sinusoid starts, s.
    pub settle_s: f64,
    /// Whole periods fitted (after one period of the sinusoid's own transient).
    pub periods: usize,
}

/// What a probe measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyPoint {
    /// f, Hz.
    pub frequency_hz: f64,
    /// |Y/X| at f.
    pub gain: f64,
    /// arg(Y/X) at f, degrees, in (−180°, 180°] (negative: the response lags; a lag past
    /// 180° wraps to positive).
    pub phase_deg: f64,
    /// RMS of the fit's residual over the amplitude: 0 for a linear loop.
    pub distortion: f64,
}

/// The response of `world`'s plant to `probe`.
pub fn measure(world: &World, probe: &Probe) -> Result<FrequencyPoint, SimError> {
    let mut plant = build_plant(world)?;
    let mut scene = build_scene(world);
    let dt = world.dt();
    let (v0, w0) = probe.operating;
    let omega = TAU * probe.frequency_hz;
    let period_ticks = (1.0 / (probe.frequency_hz * dt)).round().max(1.0) as usize;
    let settle_ticks = (probe.settle_s / dt).round() as usize;
    // One period of the sinusoid's own transient, then the fitted ones.
    let sine_ticks = period_ticks * (probe.periods + 1);
    let mut samples = Vec::with_capacity(period_ticks * probe.periods);
    let mut before = plant.pose_in_world();
    for tick in 0..settle_ticks + sine_ticks {
        let t = tick.saturating_sub(settle_ticks) as f64 * dt;
        let x = if tick < settle_ticks {
            0.0
        } else {
            probe.amplitude * (omega * t).sin()
        };
        match probe.velocity_loop {
            VelocityLoop::Translation => plant.command(v0 + x, w0),
            VelocityLoop::Rotation => plant.command(v0, w0 + x),
        }
        plant.step(dt, scene.as_mut());
        let after = plant.pose_in_world();
        if tick >= settle_ticks + period_ticks {
            let (along, turn) = along_and_turn(before, after);
            let y = match probe.velocity_loop {
                VelocityLoop::Translation => along / dt,
                VelocityLoop::Rotation => turn / dt,
            };
            // The displacement over the tick is the mean velocity over it: its instant
            // is the tick's middle, and the command's was its start.
            samples.push((t + 0.5 * dt, y));
        }
        before = after;
    }
    Ok(fit(&samples, omega, probe.amplitude, probe.frequency_hz))
}

/// The displacement along the heading at the tick's middle, and the heading's change.
fn along_and_turn(before: crate::pose::Pose, after: crate::pose::Pose) -> (f64, f64) {
    let turn = crate::pose::wrap_to_pi(after.theta - before.theta);
    let heading = before.theta + 0.5 * turn;
    let along = (after.x - before.x) * heading.cos() + (after.y - before.y) * heading.sin();
    (along, turn)
}

/// The least-squares fit of a + b·t + c·sin(ωt) + d·cos(ωt) to `samples` (t, y).
fn fit(samples: &[(f64, f64)], omega: f64, amplitude: f64, frequency_hz: f64) -> FrequencyPoint {
    let n = samples.len();
    let basis = |t: f64| [1.0, t, (omega * t).sin(), (omega * t).cos()];
    let x = DMatrix::from_fn(n, 4, |i, j| basis(samples[i].0)[j]);
    let y = DVector::from_fn(n, |i, _| samples[i].1);
    let coefficients = x
        .clone()
        .svd(true, true)
        .solve(&y, 1e-12)
        // A fit that cannot be solved says so: NaN, not a gain of 0.
        .unwrap_or_else(|_| DVector::from_element(4, f64::NAN));
    let residual = &y - &x * &coefficients;
    let (c, d) = (coefficients[2], coefficients[3]);
    FrequencyPoint {
        frequency_hz,
        gain: c.hypot(d) / amplitude,
        phase_deg: d.atan2(c).to_degrees(),
        distortion: residual.norm() / (n.max(1) as f64).sqrt() / amplitude,
    }
}

/// The frequencies a Bode table of the velocity loops is measured at, Hz: from well inside
/// the loops' bandwidth to the Nyquist frequency of the paper's To = 0.1 s.
pub const BODE_HZ: [f64; 7] = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0];

/// The probe of `velocity_loop` at `frequency_hz` with the settling and periods a Bode
/// table uses: 3 s at the operating point, then at least 10 s of fitted periods.
pub fn bode_probe(
    velocity_loop: VelocityLoop,
    operating: (f64, f64),
    amplitude: f64,
    frequency_hz: f64,
) -> Probe {
    Probe {
        velocity_loop,
        operating,
        amplitude,
        frequency_hz,
        settle_s: 3.0,
        periods: ((10.0 * frequency_hz).ceil() as usize).max(2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_sinusoids_gain_and_phase_under_a_drift() {
        let (omega, a) = (TAU * 0.5, 0.1);
        let samples: Vec<(f64, f64)> = (0..4000)
            .map(|i| {
                let t = i as f64 * 0.001;
                (t, 0.3 + 0.01 * t + 0.7 * a * (omega * t - 0.6).sin())
            })
            .collect();
        let p = fit(&samples, omega, a, 0.5);
        assert!((p.gain - 0.7).abs() < 1e-9, "{p:?}");
        assert!((p.phase_deg + 0.6f64.to_degrees()).abs() < 1e-7, "{p:?}");
        assert!(p.distortion < 1e-9, "{p:?}");
    }
}
