//! The obstacle map the robot builds as it goes (the paper's Fig. 7: obstacles "added to
//! the map as they are detected"): scan returns in the odometry frame, one point per
//! occupied cell of a fixed grid.
//!
//! A `BTreeSet` of cells keeps the map's order (and so every log of it) deterministic.

use crate::pose::{Pose, Vec2};
use crate::sensors::laser::{LaserSpec, Scan};
use std::collections::BTreeSet;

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
    cells: BTreeSet<(i64, i64)>,
}

impl ObstacleMap {
    /// An empty map of square cells `cell_m` (m) on a side, cell (0, 0) at odom's origin.
    pub fn new(cell_m: f64) -> Self {
        Self {
            cell_m,
            cells: BTreeSet::new(),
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
            if self.cells.insert(cell) {
                new += 1;
            }
        }
        new
    }

    /// The map as a dense grid over the occupied cells' bounding box (odometry frame), or
    /// `None` while it is empty, or when its box passes `MAX_GRID_CELLS`: what Foxglove's
    /// Grid and ROS's OccupancyGrid draw.
    pub fn grid(&self) -> Option<MapGrid> {
        // The set is ordered by (i, j): the first and last cells bound i; j takes a pass.
        let (i0, i1) = (self.cells.first()?.0, self.cells.last()?.0);
        let (j0, j1) = self.cells.iter().fold((i64::MAX, i64::MIN), |(lo, hi), c| {
            (lo.min(c.1), hi.max(c.1))
        });
        let (columns, rows) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        // A map spread over more than a log should hold (cells far apart on a long run)
        // is not gridded: its bounding box would be mostly empty, and huge.
        if columns.saturating_mul(rows) > crate::world::limits::MAX_GRID_CELLS {
            return None;
        }
        let mut occupied = vec![false; columns * rows];
        for &(i, j) in &self.cells {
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

    /// Centres of the occupied cells, in the odometry frame.
    pub fn points(&self) -> Vec<Vec2> {
        self.cells.iter().map(|&c| self.centre(c)).collect()
    }

    /// How many cells are occupied.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether no return has been added yet.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_holds_exactly_the_cells_in_their_places() {
        let mut map = ObstacleMap::new(0.5);
        assert!(map.grid().is_none());
        map.cells.extend([(-2, 1), (1, 3), (0, 1)]);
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
