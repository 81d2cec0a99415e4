//! A sweep's grid: tracker × plant × To × Vref × seed, each point with a stable id.
//!
//! Ids are made from the point's values alone, so the same grid gives the same ids on
//! every machine, and a point's shard (shard.rs, from its id) never depends on the order
//! or size of the grid.

use crate::names::{PlantName, TrackerName};
use serde::{Deserialize, Serialize};

/// Why a sweep's grid cannot be made from the command line.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GridError {
    /// A `--vref` that is neither a range nor a list of finite numbers, or a range of more
    /// than 10 000 steps.
    #[error("--vref: `{0}` is not START:END:STEP or a comma list of numbers (m/s)")]
    Vref(String),
    /// A `--to` that is not a list of finite numbers.
    #[error("--to: `{0}` is not a comma list of numbers (s)")]
    To(String),
    /// A `--set` that is not `TABLE.NAME=VALUE` with TABLE one of [`SET_TABLES`].
    #[error("--set: `{0}` is not TABLE.NAME=VALUE, TABLE one of dynamics, robot, avoid, laser, link, identified")]
    Set(String),
    /// A grid of more than [`MAX_POINTS`] points (how many).
    #[error("the grid has {0} points (tracker × plant × To × Vref × seed); at most {MAX_POINTS}")]
    TooLarge(String),
}

/// The most points a sweep may have.
pub const MAX_POINTS: u64 = 1_000_000;

/// Checks that a grid of these sizes is one a sweep can hold.
pub fn check_size(
    vrefs: usize,
    tos: usize,
    plants: usize,
    trackers: usize,
    seeds: u64,
) -> Result<(), GridError> {
    let n = [vrefs, tos, plants, trackers]
        .iter()
        .try_fold(seeds.max(1), |n, &k| n.checked_mul(k as u64));
    match n {
        Some(n) if n <= MAX_POINTS => Ok(()),
        Some(n) => Err(GridError::TooLarge(n.to_string())),
        None => Err(GridError::TooLarge("more than 2^64".into())),
    }
}

/// The most values a range may expand to: a sweep is a study, not a denial of service.
const MAX_STEPS: f64 = 10_000.0;

/// A `--set` value: (table, name, TOML value).
pub type Setting = (String, String, String);

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// `<world><variant>-<tracker>-<plant>-to<To>-v<Vref>-s<seed>`: its result file's and
    /// log's name.
    pub id: String,
    /// Reference speed Vref, m/s.
    pub vref: f64,
    /// Sample time To, s.
    pub to: f64,
    /// The plant it runs on.
    pub plant: PlantName,
    /// Absent in the result files of sweeps from before trackers were an axis, which
    /// `merge` then reads as the paper's (such a sweep is not resumed: its ids differ).
    #[serde(default)]
    pub tracker: TrackerName,
    /// The run's seed.
    pub seed: u64,
    /// The posterior sample it runs at (`sweep --posterior`): its values, set on the
    /// world after the sweep's own, and its σ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posterior: Option<PosteriorDraw>,
}

impl GridPoint {
    /// A run of Table 1's experiment: the physics plant under the paper's controller
    /// (Table 1 was measured with it), at `vref` and `to`, seed `seed`.
    pub fn table_1(id: String, vref: f64, to: f64, seed: u64) -> Self {
        Self {
            id,
            vref,
            to,
            plant: PlantName::PHYSICS,
            tracker: TrackerName::SCAGLIA2010,
            seed,
            posterior: None,
        }
    }
}

/// One posterior sample a point runs at (`sweep --posterior`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosteriorDraw {
    /// Its index among the samples the sweep runs (the id's `-p<index>`).
    pub index: usize,
    /// Its parameter values, as `--set` values.
    pub sets: Vec<Setting>,
    /// Table 1's relative spread σ at this sample: the predictive draw is the run's max
    /// error times exp(σ·z).
    pub sigma: f64,
}

/// Every point of `points` once at each of `draws`, its id suffixed `-p<index>-<crc>`:
/// the CRC of the draw's values and σ, so that a sweep resumed with another posterior
/// runs its points again rather than taking another's results.
pub fn at_posterior(points: Vec<GridPoint>, draws: &[PosteriorDraw]) -> Vec<GridPoint> {
    points
        .into_iter()
        .flat_map(|p| {
            draws.iter().map(move |d| GridPoint {
                id: format!("{}-p{}-{:08x}", p.id, d.index, draw_crc(d)),
                posterior: Some(d.clone()),
                ..p.clone()
            })
        })
        .collect()
}

fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(',')
        .map(|s| s.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

/// `0.1:0.8:0.1` (end included, steps counted in integers so 0.8 is not lost to round-off)
/// or `0.1,0.37,0.8`.
pub fn parse_vref(text: &str) -> Result<Vec<f64>, GridError> {
    let bad = || GridError::Vref(text.into());
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [single] => numbers(single).ok_or_else(bad),
        [a, b, step] => {
            let (a, b, step): (f64, f64, f64) = (
                a.parse().map_err(|_| bad())?,
                b.parse().map_err(|_| bad())?,
                step.parse().map_err(|_| bad())?,
            );
            if !(step > 0.0 && b >= a && a.is_finite() && b.is_finite()) {
                return Err(bad());
            }
            let n = ((b - a) / step + 1e-9).floor();
            if n > MAX_STEPS {
                return Err(bad());
            }
            let n = n as u64;
            // Rounded to 1e-9 so that 0.1 + 2·0.1 prints, and names, as 0.3.
            Ok((0..=n)
                .map(|i| ((a + i as f64 * step) * 1e9).round() / 1e9)
                .collect())
        }
        _ => Err(bad()),
    }
}

/// `0.1,0.05`: a comma list of sample times To, s.
pub fn parse_to(text: &str) -> Result<Vec<f64>, GridError> {
    numbers(text).ok_or_else(|| GridError::To(text.into()))
}

/// The world tables `--set` may change.
pub const SET_TABLES: [&str; 6] = ["dynamics", "robot", "avoid", "laser", "link", "identified"];

/// `TABLE.NAME=VALUE` for the tables a sweep may vary ([`SET_TABLES`]), as (table, name,
/// TOML value).
pub fn parse_set(text: &str) -> Result<(String, String, String), GridError> {
    let bad = || GridError::Set(text.into());
    let (key, value) = text.split_once('=').ok_or_else(bad)?;
    let (table, name) = key.split_once('.').ok_or_else(bad)?;
    if !SET_TABLES.contains(&table) || name.is_empty() || value.is_empty() {
        return Err(bad());
    }
    Ok((table.into(), name.into(), value.into()))
}

/// Longest `--set` list spelled out in a point id; a longer one, or one with a character
/// a file name should not have, is named by its CRC-32, so that ids stay well inside a
/// file name's 255 bytes and in one directory.
const MAX_SETTINGS_IN_ID: usize = 96;

/// The part of a point id that names what was run: the resolved world (the CRC-32 of its
/// TOML with every default filled in, so that a sweep resumed after the world file or the
/// built-in defaults changed does not keep results of the old one) and the `--set`
/// replacements.
pub fn variant_id(resolved_world: &str, sets: &[(String, String, String)]) -> String {
    let settings: String = sets
        .iter()
        .map(|(t, n, v)| format!("-{t}.{n}={v}"))
        .collect();
    let safe = |c: char| c.is_ascii_alphanumeric() || "._=+-".contains(c);
    let settings = if settings.len() > MAX_SETTINGS_IN_ID || !settings.chars().all(safe) {
        format!("-sets{:08x}", crc32fast::hash(settings.as_bytes()))
    } else {
        settings
    };
    format!(
        "-{:08x}{settings}",
        crc32fast::hash(resolved_world.as_bytes())
    )
}

/// The CRC-32 of a draw's values and σ, as text.
fn draw_crc(d: &PosteriorDraw) -> u32 {
    let text: String = d
        .sets
        .iter()
        .map(|(t, n, v)| format!("{t}.{n}={v};"))
        .chain(std::iter::once(format!("sigma={}", d.sigma)))
        .collect();
    crc32fast::hash(text.as_bytes())
}

/// The axes of a sweep's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// The trackers.
    pub trackers: Vec<TrackerName>,
    /// The plants.
    pub plants: Vec<PlantName>,
    /// The sample times To, s.
    pub tos: Vec<f64>,
    /// The reference speeds Vref, m/s.
    pub vrefs: Vec<f64>,
    /// Seeds 0 … seeds−1 (at least one).
    pub seeds: u64,
}

impl Axes {
    /// Checks that the grid of these axes is one a sweep can hold.
    pub fn check_size(&self) -> Result<(), GridError> {
        check_size(
            self.vrefs.len(),
            self.tos.len(),
            self.plants.len(),
            self.trackers.len(),
            self.seeds,
        )
    }
}

/// Every point, in a fixed order: tracker, plant, To, Vref, seed.
pub fn grid(world: &str, axes: &Axes, variant: &str) -> Vec<GridPoint> {
    let mut out = Vec::new();
    for tracker in &axes.trackers {
        for plant in &axes.plants {
            for &to in &axes.tos {
                for &vref in &axes.vrefs {
                    for seed in 0..axes.seeds.max(1) {
                        let id =
                            format!("{world}{variant}-{tracker}-{plant}-to{to}-v{vref}-s{seed}");
                        out.push(GridPoint {
                            id,
                            vref,
                            to,
                            plant: plant.clone(),
                            tracker: tracker.clone(),
                            seed,
                            posterior: None,
                        });
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_their_end_exactly() {
        let v = parse_vref("0.1:0.8:0.1").unwrap();
        assert_eq!(v, vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]);
        assert_eq!(parse_vref("0.37").unwrap(), vec![0.37]);
        assert!(parse_vref("0.8:0.1:0.1").is_err());
        assert!(parse_vref("a:b").is_err());
        assert!(parse_vref("0:1e9:1e-9").is_err());
    }

    #[test]
    fn every_point_has_an_id_of_its_own() {
        let axes = Axes {
            trackers: vec![TrackerName::SCAGLIA2010, TrackerName::PURE_PURSUIT],
            plants: vec![PlantName::KINEMATIC, PlantName::PHYSICS],
            tos: vec![0.1, 0.05],
            vrefs: vec![0.1, 0.2, 0.3],
            seeds: 2,
        };
        let g = grid("circle", &axes, "");
        assert_eq!(g.len(), 2 * 2 * 2 * 3 * 2);
        let ids: std::collections::BTreeSet<_> = g.iter().map(|p| p.id.as_str()).collect();
        assert_eq!(ids.len(), g.len(), "ids are unique");
    }

    #[test]
    fn only_the_tables_a_sweep_may_vary_are_set() {
        assert!(parse_set("dynamics.mu=0.5").is_ok());
        assert!(parse_set("tracker.kx=0.5").is_err());
    }

    #[test]
    fn a_long_set_list_is_named_by_its_hash() {
        let set = |n: &str| ("dynamics".to_string(), n.to_string(), "false".to_string());
        let short = variant_id("w", &[set("slip")]);
        assert!(short.ends_with("-dynamics.slip=false"), "{short}");
        let many: Vec<_> = (0..12)
            .map(|i| set(&format!("effect_number_{i}")))
            .collect();
        let long = variant_id("w", &many);
        assert!(long.len() < 40, "{long}");
        assert_ne!(long, variant_id("w", &many[1..]));
        assert_eq!(long, variant_id("w", &many));
        let odd = ("laser".to_string(), "x".to_string(), "\"a/b\"".to_string());
        assert!(!variant_id("w", &[odd]).contains('/'));
    }
}
