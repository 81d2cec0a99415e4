//! Maps in the ROS map_server format: a YAML file naming an image (PGM or PNG), its
//! resolution and origin, read into occupied cells and merged into rectangles, each a
//! static collider, so that a 400 × 400 map is hundreds of bodies for rapier, not 160 000.
//!
//! The YAML's fields, as map_server reads them (trinary mode): `image` (relative to the
//! YAML), `resolution` (m per pixel), `origin` [x, y, yaw] (the pose of the lower-left
//! pixel's corner), `negate`, `occupied_thresh`, `free_thresh`. A pixel's occupancy is
//! p = (255 − v)/255 (v/255 with `negate: 1`); p > occupied_thresh is occupied, and only
//! occupied cells collide (free and unknown cells are open floor). Row 0 of the image is
//! the top of the map.

use crate::pose::{Pose, Vec2};
use crate::scene::Obstacle;
use crate::spec::check::{coordinate, SpecError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A map_server YAML.
#[derive(Debug, Clone, Deserialize)]
pub struct MapYaml {
    /// The image (PGM or PNG), relative to the YAML.
    pub image: String,
    /// Side of a pixel, m.
    pub resolution: f64,
    /// [x, y, yaw] of the lower-left pixel's corner in the world, m, m, rad.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    pub origin: [f64; 3],
    /// 1: a pixel's occupancy is v/255 rather than (255 − v)/255.
    #[serde(default)]
    pub negate: u8,
    /// Occupancy above which a pixel is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// Occupancy below which a pixel is free, in [0, 1]; free and unknown cells are both
    /// open floor here.
    pub free_thresh: f64,
    /// map_server's mode: only `trinary` is read.
    #[serde(default)]
    pub mode: Option<String>,
}

/// The occupied cells of a map merged into rectangles, in the map's own frame (origin at
/// the lower-left corner, before `yaw`): what the world keeps, inline, once loaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapRects {
    /// [x, y, yaw] of the map frame in the world, m, m, rad.
    #[serde(deserialize_with = "crate::spec::exact::array")]
    pub origin: [f64; 3],
    /// [x_min, y_min, x_max, y_max] in the map frame, m.
    #[serde(deserialize_with = "crate::spec::exact::arrays")]
    pub rects: Vec<[f64; 4]>,
    /// Columns of the map image, cells (kept, with `height` and `occupied`, for the
    /// record).
    pub width: u32,
    /// Rows of the map image, cells.
    pub height: u32,
    /// Occupied cells.
    pub occupied: u64,
}

impl MapRects {
    /// Checks the rectangles as a world keeps them (`[map] loaded`, which a resolved
    /// world carries), naming a field under `loaded`; and the obstacles they make, each
    /// a static box named `map[i]`.
    pub fn obstacles(&self) -> Result<Vec<Obstacle>, SpecError> {
        let [ox, oy, yaw] = self.origin;
        for (k, v) in self.origin.iter().enumerate() {
            coordinate(&format!("loaded.origin[{k}]"), *v)?;
        }
        if self.rects.len() > MAX_MAP_RECTS {
            return Err(SpecError::new(
                "loaded.rects",
                format!("at most {MAX_MAP_RECTS} rectangles"),
            ));
        }
        let map_pose = Pose::new(ox, oy, yaw);
        let mut out = Vec::with_capacity(self.rects.len());
        for (i, r) in self.rects.iter().enumerate() {
            if r.iter().any(|v| !v.is_finite()) || r[2] <= r[0] || r[3] <= r[1] {
                return Err(SpecError::new(
                    format!("loaded.rects[{i}]"),
                    "must be [x_min, y_min, x_max, y_max], finite",
                ));
            }
            let centre =
                map_pose.transform_point(Vec2::new((r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0));
            out.push(Obstacle {
                name: format!("map[{i}]"),
                pose: Pose::new(centre.x, centre.y, yaw),
                half_extents: Vec2::new((r[2] - r[0]) / 2.0, (r[3] - r[1]) / 2.0),
                movable: None,
                friction: 0.5,
            });
        }
        Ok(out)
    }
}

/// The most pixels a map may have (a 10 000 × 10 000 map at 5 cm is 500 m on a side).
pub const MAX_MAP_PIXELS: u64 = 100_000_000;

/// The most rectangles a map may merge into: each is a rapier collider and a cube in the
/// log's scene. A building's walls are hundreds; a noisy scan of one can be a million.
pub const MAX_MAP_RECTS: usize = 20_000;

/// Why a map cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The YAML or its image is not a regular file, is too large, or cannot be read.
    #[error("{0}")]
    File(#[from] super::named_file::NamedFileError),
    /// The YAML or its image cannot be read or decoded.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The YAML does not parse as a map_server YAML.
    #[error("{path}:{line}:{column}: {message}")]
    Yaml {
        /// The YAML.
        path: String,
        /// 1-based line of the error.
        line: u64,
        /// 1-based column of the error.
        column: u64,
        /// What is wrong.
        message: String,
    },
    /// A field of the YAML has a value map_server's trinary mode cannot take.
    #[error("{path}: {field}: {message}")]
    Field {
        /// The YAML.
        path: String,
        /// The field (`resolution`).
        field: &'static str,
        /// What it must be.
        message: String,
    },
}

/// Reads `yaml` and its image and merges the occupied cells.
pub fn load(yaml: &Path) -> Result<MapRects, MapError> {
    let path = yaml.display().to_string();
    let read = |at: &Path, max| super::named_file::read_bounded(at, max).map_err(MapError::File);
    let text = String::from_utf8(read(yaml, super::limits::MAX_MAP_YAML_BYTES)?).map_err(|e| {
        MapError::Read {
            path: path.clone(),
            message: format!("not UTF-8 text: {e}"),
        }
    })?;
    let spec: MapYaml = serde_saphyr::from_str(&text).map_err(|e| {
        let (line, column) = e.location().map_or((1, 1), |l| (l.line(), l.column()));
        MapError::Yaml {
            path: path.clone(),
            line,
            column,
            message: e.to_string().lines().next().unwrap_or("bad YAML").into(),
        }
    })?;
    let field = |field, message: String| MapError::Field {
        path: path.clone(),
        field,
        message,
    };
    if !(spec.resolution.is_finite() && spec.resolution > 0.0) {
        return Err(field(
            "resolution",
            format!("must be > 0, got {}", spec.resolution),
        ));
    }
    if spec.origin.iter().any(|v| !v.is_finite()) {
        return Err(field("origin", "must be three finite numbers".into()));
    }
    for (name, t) in [
        ("occupied_thresh", spec.occupied_thresh),
        ("free_thresh", spec.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&t) {
            return Err(field(name, format!("must be in [0, 1], got {t}")));
        }
    }
    if spec.free_thresh > spec.occupied_thresh {
        return Err(field(
            "free_thresh",
            format!(
                "must not exceed occupied_thresh ({} > {})",
                spec.free_thresh, spec.occupied_thresh
            ),
        ));
    }
    if spec.negate > 1 {
        return Err(field(
            "negate",
            format!("must be 0 or 1, got {}", spec.negate),
        ));
    }
    if let Some(mode) = spec.mode.as_deref().filter(|m| *m != "trinary") {
        return Err(field(
            "mode",
            format!("only map_server's trinary mode is read, got `{mode}`"),
        ));
    }
    let image_path = yaml.parent().unwrap_or(Path::new(".")).join(&spec.image);
    let bytes = read(&image_path, super::limits::MAX_MAP_IMAGE_BYTES)?;
    let image = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| MapError::Read {
            path: image_path.display().to_string(),
            message: e.to_string(),
        })?;
    let (w, h) = image.into_dimensions().map_err(|e| MapError::Read {
        path: image_path.display().to_string(),
        message: e.to_string(),
    })?;
    if u64::from(w) * u64::from(h) > MAX_MAP_PIXELS {
        return Err(field(
            "image",
            format!("{w} × {h} pixels; at most {MAX_MAP_PIXELS}"),
        ));
    }
    let grey = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())
        .and_then(|r| r.decode().map_err(|e| e.to_string()))
        .map_err(|message| MapError::Read {
            path: image_path.display().to_string(),
            message,
        })?
        .to_luma8();
    let occupied = |col: u32, row: u32| {
        let v = f64::from(grey.get_pixel(col, row).0[0]) / 255.0;
        let p = if spec.negate == 1 { v } else { 1.0 - v };
        p > spec.occupied_thresh
    };
    let (rects, count) = merge(w, h, occupied, spec.resolution);
    if rects.len() > MAX_MAP_RECTS {
        return Err(field(
            "image",
            format!(
                "its {count} occupied pixels merge into {} rectangles; at most {MAX_MAP_RECTS} \
                 (clean the map: isolated pixels are rectangles of their own)",
                rects.len()
            ),
        ));
    }
    Ok(MapRects {
        origin: spec.origin,
        rects,
        width: w,
        height: h,
        occupied: count,
    })
}

/// Merges the occupied cells into rectangles: runs along each row, and a run continues
/// the rectangle above it when it spans the same columns. Returns the rectangles in the
/// map frame (row 0 at the top, so at y = (height − 1)·res) and the occupied count.
pub fn merge(
    width: u32,
    height: u32,
    occupied: impl Fn(u32, u32) -> bool,
    res: f64,
) -> (Vec<[f64; 4]>, u64) {
    // Open rectangles by their column span: (first row, index into `out` when closed).
    let mut open: std::collections::BTreeMap<(u32, u32), u32> = Default::default();
    let mut out = Vec::new();
    let mut count = 0;
    let close = |(c0, c1): (u32, u32), top: u32, bottom: u32, out: &mut Vec<[f64; 4]>| {
        // Rows top..=bottom (image rows); y grows upwards.
        let y_max = f64::from(height - top) * res;
        let y_min = f64::from(height - bottom - 1) * res;
        out.push([f64::from(c0) * res, y_min, f64::from(c1 + 1) * res, y_max]);
    };
    for row in 0..height {
        let mut runs = Vec::new();
        let mut col = 0;
        while col < width {
            if occupied(col, row) {
                let start = col;
                while col < width && occupied(col, row) {
                    col += 1;
                }
                count += u64::from(col - start);
                runs.push((start, col - 1));
            } else {
                col += 1;
            }
        }
        let mut next = std::collections::BTreeMap::new();
        for span in runs {
            let top = open.remove(&span).unwrap_or(row);
            next.insert(span, top);
        }
        for (span, top) in std::mem::replace(&mut open, next) {
            close(span, top, row - 1, &mut out);
        }
    }
    for (span, top) in open {
        close(span, top, height - 1, &mut out);
    }
    (out, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merging_covers_exactly_the_occupied_cells() {
        // An L and a separate cell, on a 6 × 4 image (rows from the top).
        let image = ["##....", "##..#.", "##....", "######"];
        let occ = |c: u32, r: u32| image[r as usize].as_bytes()[c as usize] == b'#';
        let (rects, count) = merge(6, 4, occ, 1.0);
        assert_eq!(count, 13);
        let area: f64 = rects.iter().map(|r| (r[2] - r[0]) * (r[3] - r[1])).sum();
        assert_eq!(area, 13.0);
        // Every occupied cell's centre is in exactly one rectangle, every free one in none.
        for r in 0..4 {
            for c in 0..6 {
                let (x, y) = (c as f64 + 0.5, (3 - r) as f64 + 0.5);
                let inside = rects
                    .iter()
                    .filter(|q| q[0] < x && x < q[2] && q[1] < y && y < q[3])
                    .count();
                assert_eq!(inside, usize::from(occ(c, r)), "cell ({c}, {r})");
            }
        }
        // The left column of the L is one rectangle of three rows, not three runs.
        assert!(rects.contains(&[0.0, 1.0, 2.0, 4.0]), "{rects:?}");
    }
}
