//! Which of a sweep's points one process runs: all of them, or those of one shard.
//!
//! A point's shard is its id's CRC-32 modulo the shard count, so it depends on the
//! point's values alone, never on the order or size of the grid. The shard's index comes
//! from `--shard I/N`, or with `--shards N` from the variable a job array sets in each of
//! its tasks (Slurm's, or a Kubernetes Indexed Job's), so that every task of the array
//! runs the same command line; nothing here schedules work across machines.

use super::grid::GridPoint;

/// Why the shard asked for cannot be told.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ShardError {
    /// A `--shard`, or `--shards` with the job array's index, that is not `I/N` with
    /// 0 ≤ I < N.
    #[error("--shard: `{0}` is not I/N with 0 <= I < N")]
    NotAShard(String),
    /// `--shards N` with neither of [`INDEX_VARIABLES`] set.
    #[error("--shards: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set")]
    NoIndex,
}

/// The variables a job array sets to its task's index, in the order they are read:
/// Slurm's job array, then a Kubernetes Indexed Job.
pub const INDEX_VARIABLES: [&str; 2] = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"];

/// The part of the grid a process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shard {
    /// Every point.
    All,
    /// The points whose id falls in shard `index` of `count`.
    One {
        /// The shard's index, from 0.
        index: u32,
        /// How many shards the grid is split into.
        count: u32,
    },
}

impl Shard {
    /// The shard that `--shard` (`I/N`) or `--shards` (`N`, the index read through
    /// `variable`, which is `std::env::var` but for a test) ask for; all points with
    /// neither.
    pub fn from_flags(
        shard: Option<&str>,
        shards: Option<u32>,
        variable: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, ShardError> {
        let (index, count) = match (shard, shards) {
            (Some(text), _) => parse_shard(text)?,
            (None, Some(n)) => {
                let index = INDEX_VARIABLES
                    .iter()
                    .find_map(|name| variable(name))
                    .ok_or(ShardError::NoIndex)?;
                parse_shard(&format!("{index}/{n}"))?
            }
            (None, None) => return Ok(Shard::All),
        };
        Ok(Shard::One { index, count })
    }

    /// Whether the point `id` is this shard's to run.
    pub fn holds(&self, id: &str) -> bool {
        match *self {
            Shard::All => true,
            Shard::One { index, count } => shard_of(id, count) == index,
        }
    }

    /// This shard's points of `points`, in their order.
    pub fn select(&self, points: Vec<GridPoint>) -> Vec<GridPoint> {
        points.into_iter().filter(|p| self.holds(&p.id)).collect()
    }
}

/// `I/N`.
pub fn parse_shard(text: &str) -> Result<(u32, u32), ShardError> {
    let bad = || ShardError::NotAShard(text.into());
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (u32, u32) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    (n > 0 && i < n).then_some((i, n)).ok_or_else(bad)
}

/// The shard a point belongs to.
pub fn shard_of(id: &str, shards: u32) -> u32 {
    crc32fast::hash(id.as_bytes()) % shards
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::names::{PlantName, TrackerName};
    use crate::study::grid::{grid, Axes};

    #[test]
    fn shards_split_the_grid_without_overlap() {
        let axes = Axes {
            trackers: vec![TrackerName::SCAGLIA2010, TrackerName::PURE_PURSUIT],
            plants: vec![PlantName::KINEMATIC, PlantName::PHYSICS],
            tos: vec![0.1, 0.05],
            vrefs: vec![0.1, 0.2, 0.3],
            seeds: 2,
        };
        let g = grid("circle", &axes, "");
        let mut seen = 0;
        for index in 0..3 {
            seen += Shard::One { index, count: 3 }.select(g.clone()).len();
        }
        assert_eq!(seen, g.len());
        assert_eq!(Shard::All.select(g.clone()), g);
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
        assert!(parse_shard("3/3").is_err());
        assert!(parse_shard("1/0").is_err());
    }

    #[test]
    fn a_job_arrays_index_is_read_from_its_variable() {
        let none = |_: &str| None;
        let slurm = |v: &str| (v == "SLURM_ARRAY_TASK_ID").then(|| "2".to_string());
        let k8s = |v: &str| (v == "JOB_COMPLETION_INDEX").then(|| "1".to_string());
        let both = |v: &str| Some(if v == "SLURM_ARRAY_TASK_ID" { "0" } else { "1" }.into());
        assert_eq!(Shard::from_flags(None, None, none), Ok(Shard::All));
        assert_eq!(
            Shard::from_flags(Some("1/4"), None, none),
            Ok(Shard::One { index: 1, count: 4 })
        );
        assert_eq!(
            Shard::from_flags(None, Some(3), slurm),
            Ok(Shard::One { index: 2, count: 3 })
        );
        assert_eq!(
            Shard::from_flags(None, Some(3), k8s),
            Ok(Shard::One { index: 1, count: 3 })
        );
        // Slurm's is read first when both are set.
        assert_eq!(
            Shard::from_flags(None, Some(3), both),
            Ok(Shard::One { index: 0, count: 3 })
        );
        assert_eq!(
            Shard::from_flags(None, Some(3), none),
            Err(ShardError::NoIndex)
        );
        assert_eq!(
            Shard::from_flags(None, Some(2), slurm),
            Err(ShardError::NotAShard("2/2".into()))
        );
    }
}
