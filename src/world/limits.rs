//! What a world may ask for: resource limits, and the ranges in which its geometry and
//! masses mean something physically. Both are checked when the world loads, before the
//! run allocates anything, and a refusal names the field and the limit.
//!
//! The limits are far beyond any experiment in the paper or the examples (the lab is
//! 50 000 ticks, 501 samples, 501 scans of 181 beams), and low enough that a run fits in
//! memory and ends in minutes. The trace keeps every control sample (the metrics and the
//! figures need them all), so a run's memory grows with its samples: at most
//! [`MAX_SAMPLES`] of them, each [`crate::sim::Sample`] 344 bytes inline (a test holds
//! the total under 150 MB) and the tracker's few named diagnostics on the heap, about
//! 100 MB in all; plus the obstacle map, of which a log grids at most [`MAX_GRID_CELLS`].

use crate::spec::check::SpecError;

/// Physics ticks per run: 10⁸, a day and more at the default 1 ms.
pub const MAX_TICKS: u64 = 100_000_000;
/// The shortest physics tick, s: rapier and the firmware are not meant for less.
pub const MIN_DT_S: f64 = 1e-5;
/// Control samples per run (each kept in the trace): 2·10⁵, 5.5 h at To = 0.1 s.
pub const MAX_SAMPLES: u64 = 200_000;
/// Beams per scan: 0.05° over 180° (the LMS200 has 181 or 361). Kept beside the laser's
/// spec (whose schema states it), which the world reads, not the other way round.
pub const MAX_BEAMS: u32 = crate::sensors::laser::MAX_BEAMS;
/// Scans per run.
pub const MAX_SCANS: u64 = 200_000;
/// Beams cast per run, scans × beams: 5·10⁷ (the lab casts 90 681).
pub const MAX_RAYS: u64 = 50_000_000;
/// Colliders in the scene: walls, boxes and a map's rectangles.
pub const MAX_BODIES: usize = 25_000;
/// Cells of the obstacle map's grid a log stores (its bounding box: 2 000 × 2 000 cells,
/// 100 m square at 5 cm). A larger map is still used by the avoider, but not logged.
pub const MAX_GRID_CELLS: usize = 4_000_000;
/// The largest world file read, bytes: 16 MiB (the lab is 1.5 kB).
pub const MAX_WORLD_BYTES: u64 = 16 << 20;
/// The largest CSV reference read, bytes: 64 MiB, five times [`MAX_SAMPLES`] rows of three
/// 20-digit numbers.
pub const MAX_CSV_BYTES: u64 = 64 << 20;
/// The largest map YAML read, bytes: 1 MiB (map_server's are a few hundred bytes).
pub const MAX_MAP_YAML_BYTES: u64 = 1 << 20;
/// The largest map image read, bytes: 256 MiB, more than a PGM of
/// [`super::occupancy::MAX_MAP_PIXELS`] pixels takes at 8 bits (100 MB) or 16 (200 MB).
pub const MAX_MAP_IMAGE_BYTES: u64 = 256 << 20;
/// How far from the origin anything may be, m: 100 km.
pub use crate::spec::check::MAX_COORDINATE_M;

/// The run's ticks and samples, from its periods: refused past either limit (checked
/// first, before anything is derived from them).
pub(super) fn check_periods(duration: f64, dt: f64, to: f64) -> Result<(), SpecError> {
    if dt < MIN_DT_S {
        return Err(SpecError::new(
            "sim.dt",
            format!("must be at least {MIN_DT_S} s, got {dt}"),
        ));
    }
    if duration < to {
        return Err(SpecError::new(
            "duration",
            format!("must be at least one sample time To ({to} s), got {duration}"),
        ));
    }
    let ticks = duration / dt;
    if ticks > MAX_TICKS as f64 {
        return Err(SpecError::new(
            "duration",
            format!(
                "{duration} s at sim.dt = {dt} s is {ticks:.3e} ticks; at most {MAX_TICKS:.0e}"
            ),
        ));
    }
    let samples = duration / to;
    if samples > MAX_SAMPLES as f64 {
        return Err(SpecError::new(
            "tracker.to",
            format!(
                "{duration} s at To = {to} s is {samples:.3e} control samples; at most \
                 {MAX_SAMPLES} (the trace keeps each)"
            ),
        ));
    }
    Ok(())
}

/// The scans, beams and bodies of a run of `duration`: refused past any limit.
pub(super) fn check_scene(
    duration: f64,
    laser: Option<&crate::sensors::laser::LaserSpec>,
    bodies: usize,
) -> Result<(), SpecError> {
    if let Some(l) = laser {
        if l.beams > MAX_BEAMS {
            return Err(SpecError::new(
                "laser.beams",
                format!("at most {MAX_BEAMS}, got {}", l.beams),
            ));
        }
        let scans = duration * l.rate_hz;
        if scans > MAX_SCANS as f64 {
            return Err(SpecError::new(
                "laser.rate_hz",
                format!(
                    "{duration} s at {} Hz is {scans:.3e} scans; at most {MAX_SCANS}",
                    l.rate_hz
                ),
            ));
        }
        let rays = scans * f64::from(l.beams);
        if rays > MAX_RAYS as f64 {
            return Err(SpecError::new(
                "laser.beams",
                format!(
                    "{scans:.0} scans of {} beams is {rays:.3e} rays; at most {MAX_RAYS:.0e}",
                    l.beams
                ),
            ));
        }
    }
    if bodies > MAX_BODIES {
        return Err(SpecError::new(
            "boxes",
            format!("{bodies} walls, boxes and map rectangles; at most {MAX_BODIES}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_full_trace_fits_in_the_stated_bound() {
        let bytes = std::mem::size_of::<crate::sim::Sample>() as u64 * super::MAX_SAMPLES;
        assert!(bytes < 150_000_000, "{bytes} bytes");
    }
}
