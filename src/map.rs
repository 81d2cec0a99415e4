//! The obstacle map the robot builds as it goes (the paper's Fig. 7: obstacles "added to
//! the map as they are detected"): scan returns in the odometry frame, one point per
//! occupied cell of a fixed grid.
//!
//! The cells are held as bits in square tiles of 64 × 64 cells, found by a
//! tile index (a `BTreeMap`, so that every order the map is read in is deterministic)
//! with the last tile kept at hand: a scan's returns fall in one or two tiles, so adding
//! one is a few integer operations, not a search.

use crate::pose::{Pose, Vec2};
use crate::sensors::laser::{LaserSpec, Scan};
use std::collections::BTreeMap;

/// Cells along a tile's side: one `u64` of bits per row.
const TILE: i64 = 64;

/// The obstacle map as a dense grid, rows along y.
#[derive(Debug, Clone, PartialEq)]
pub struct MapGrid {
    /// The outer corner of cell (0, 0), odometry frame, m.
    pub corner: Vec2,
    /// Side of a square cell, m.
    pub cell_m: f64,
    /// Cells along x.
    pub columns: usize,
    /// Cells along y.
    pub rows: usize,
    /// Row-major (y-major): cell (c, r) at `r · columns + c`.
    pub occupied: Vec<bool>,
}

/// The obstacle map: the cells of a fixed grid in the odometry frame in which a laser
/// return has fallen, as the robot drives (the paper's Fig. 7).
#[derive(Debug, Clone)]
pub struct ObstacleMap {
    cell_m: f64,
    /// Each tile's 64 rows of 64 cells (bit `i` of row `j`: cell (i, j) of the tile).
    tiles: Vec<[u64; TILE as usize]>,
    /// Tile coordinates → index in `tiles`.
    index: BTreeMap<(i64, i64), usize>,
    /// The tile the last cell fell in, and its index.
    last: Option<((i64, i64), usize)>,
    /// Occupied cells.
    count: usize,
    /// The occupied cells' bounds: (i min, i max, j min, j max).
    bounds: Option<(i64, i64, i64, i64)>,
}

impl ObstacleMap {
    /// An empty map of square cells `cell_m` (m) on a side, cell (0, 0) at odom's origin.
    pub fn new(cell_m: f64) -> Self {
        Self {
            cell_m,
            tiles: Vec::new(),
            index: BTreeMap::new(),
            last: None,
            count: 0,
            bounds: None,
        }
    }

    /// Adds every return of `scan`, taken with base_link at `base_in_odom`. Returns how
    /// many cells were new.
    pub fn add(&mut self, scan: &Scan, spec: &LaserSpec, base_in_odom: Pose) -> usize {
        let laser = spec.laser_pose(base_in_odom);
        let mut new = 0;
        for (angle, range) in scan.returns() {
            let a = laser.theta + angle;
            let p = Vec2::new(laser.x + range * a.cos(), laser.y + range * a.sin());
            let cell = (
                (p.x / self.cell_m).floor() as i64,
                (p.y / self.cell_m).floor() as i64,
            );
            if self.insert(cell) {
                new += 1;
            }
        }
        new
    }

    /// Marks cell (i, j) occupied; whether it was not before.
    fn insert(&mut self, (i, j): (i64, i64)) -> bool {
        let key = (i.div_euclid(TILE), j.div_euclid(TILE));
        let tile = match self.last {
            Some((k, t)) if k == key => t,
            _ => {
                let fresh = self.tiles.len();
                let t = *self.index.entry(key).or_insert(fresh);
                if t == fresh {
                    self.tiles.push([0; TILE as usize]);
                }
                self.last = Some((key, t));
                t
            }
        };
        let (col, row) = (i.rem_euclid(TILE), j.rem_euclid(TILE) as usize);
        let bit = 1u64 << col;
        let word = &mut self.tiles[tile][row];
        if *word & bit != 0 {
            return false;
        }
        *word |= bit;
        self.count += 1;
        self.bounds = Some(match self.bounds {
            None => (i, i, j, j),
            Some((i0, i1, j0, j1)) => (i0.min(i), i1.max(i), j0.min(j), j1.max(j)),
        });
        true
    }

    /// Every occupied cell, in no particular order: each word's set bits, lowest first.
    fn cells(&self) -> impl Iterator<Item = (i64, i64)> + '_ {
        self.index.iter().flat_map(move |(&(ti, tj), &t)| {
            self.tiles[t]
                .iter()
                .enumerate()
                .flat_map(move |(row, &word)| {
                    let mut rest = word;
                    std::iter::from_fn(move || {
                        (rest != 0).then(|| {
                            let col = i64::from(rest.trailing_zeros());
                            rest &= rest - 1;
                            (ti * TILE + col, tj * TILE + row as i64)
                        })
                    })
                })
        })
    }

    /// The map as a dense grid over the occupied cells' bounding box (odometry frame), or
    /// `None` while it is empty, or when its box passes `MAX_GRID_CELLS`: what Foxglove's
    /// Grid and ROS's OccupancyGrid draw.
    pub fn grid(&self) -> Option<MapGrid> {
        let (i0, i1, j0, j1) = self.bounds?;
        let (columns, rows) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        // A map spread over more than a log should hold (cells far apart on a long run)
        // is not gridded: its bounding box would be mostly empty, and huge.
        if columns.saturating_mul(rows) > crate::world::limits::MAX_GRID_CELLS {
            return None;
        }
        let mut occupied = vec![false; columns * rows];
        for (i, j) in self.cells() {
            occupied[(j - j0) as usize * columns + (i - i0) as usize] = true;
        }
        Some(MapGrid {
            corner: Vec2::new(i0 as f64 * self.cell_m, j0 as f64 * self.cell_m),
            cell_m: self.cell_m,
            columns,
            rows,
            occupied,
        })
    }

    fn centre(&self, (i, j): (i64, i64)) -> Vec2 {
        Vec2::new(
            (i as f64 + 0.5) * self.cell_m,
            (j as f64 + 0.5) * self.cell_m,
        )
    }

    /// Centres of the occupied cells, in the odometry frame, ordered by cell (i, then j).
    pub fn points(&self) -> Vec<Vec2> {
        let mut cells: Vec<(i64, i64)> = self.cells().collect();
        cells.sort_unstable();
        cells.into_iter().map(|c| self.centre(c)).collect()
    }

    /// How many cells are occupied.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether no return has been added yet.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tiles_hold_the_same_cells_as_a_set() {
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut map = ObstacleMap::new(0.05);
        let mut set = std::collections::BTreeSet::new();
        // Cells on both sides of every tile edge, near and far from the origin.
        for k in 0..20_000 {
            let spread = if k % 2 == 0 { 70.0 } else { 5000.0 };
            let u = Uniform::new(-spread, spread).unwrap();
            let cell = (u.sample(&mut rng) as i64, u.sample(&mut rng) as i64);
            assert_eq!(map.insert(cell), set.insert(cell), "{cell:?}");
        }
        assert_eq!(map.len(), set.len());
        let expected: Vec<Vec2> = set.iter().map(|&c| map.centre(c)).collect();
        assert_eq!(map.points(), expected);
        let (i0, i1) = (set.first().unwrap().0, set.last().unwrap().0);
        let j0 = set.iter().map(|c| c.1).min().unwrap();
        let j1 = set.iter().map(|c| c.1).max().unwrap();
        assert_eq!(map.bounds, Some((i0, i1, j0, j1)));
    }

    #[test]
    fn the_grid_holds_exactly_the_cells_in_their_places() {
        let mut map = ObstacleMap::new(0.5);
        assert!(map.grid().is_none());
        for cell in [(-2, 1), (1, 3), (0, 1)] {
            assert!(map.insert(cell));
        }
        assert!(!map.insert((1, 3)));
        let g = map.grid().unwrap();
        assert_eq!((g.columns, g.rows), (4, 3));
        assert_eq!(g.corner, Vec2::new(-1.0, 0.5));
        let at = |c: usize, r: usize| g.occupied[r * g.columns + c];
        assert!(at(0, 0) && at(3, 2) && at(2, 0));
        assert_eq!(g.occupied.iter().filter(|&&o| o).count(), 3);
    }

    #[test]
    fn returns_land_in_cells_and_max_range_does_not() {
        let spec = LaserSpec {
            beams: 3,
            mount: [0.0, 0.0, 0.0],
            ..LaserSpec::default()
        };
        let scan = Scan {
            t: 0.0,
            angle_min: spec.angle_min(),
            angle_increment: spec.angle_increment(),
            range_max: 8.0,
            ranges: vec![1.0, 2.0, 8.0],
        };
        let mut map = ObstacleMap::new(0.05);
        assert_eq!(map.add(&scan, &spec, Pose::new(0.0, 0.0, 0.0)), 2);
        // The beam at −90° lands at (0, −1), the one at 0° at (2, 0).
        let pts = map.points();
        assert!(pts
            .iter()
            .any(|p| (p - Vec2::new(0.025, -0.975)).norm() < 1e-9));
        assert!(pts
            .iter()
            .any(|p| (p - Vec2::new(2.025, 0.025)).norm() < 1e-9));
        // The same scan again adds nothing.
        assert_eq!(map.add(&scan, &spec, Pose::new(0.0, 0.0, 0.0)), 0);
    }
}
