//! The `[reference]` table as a world file writes it, and its check: exactly one of a
//! line, a circle, waypoints, timed samples from a CSV, or a pose target, each resolved
//! into a [`Reference`]. Fields are named relative to `[reference]` (`circle.radius`);
//! the world loader places them under it.

use super::{Direction, Path, Reference, DEFAULT_STOP_EPSILON};
use crate::pose::Vec2;
use crate::spec::check::{coordinate, finite, non_negative, positive, range, within, SpecError};
use serde::{Deserialize, Serialize};

/// Shorter than this, a segment has no heading to speak of, m.
pub const MIN_SEGMENT_M: f64 = 1e-3;

/// The most waypoints (or CSV rows) a reference may have (a map of a building is a few
/// hundred).
pub const MAX_WAYPOINTS: usize = 100_000;

/// Exactly one of `[reference.line]`, `[reference.circle]`, `[reference.waypoints]`,
/// `[reference.csv]`, `[reference.pose]`.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceFile {
    /// From `a` to `b` at `vref`, then holding at `b`.
    Line {
        /// Start point A, m.
        #[serde(deserialize_with = "crate::spec::exact::array")]
        #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
        a: [f64; 2],
        /// End point B, m.
        #[serde(deserialize_with = "crate::spec::exact::array")]
        #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
        b: [f64; 2],
        /// Vref, m/s.
        #[schemars(range(min = crate::spec::check::range::SPEED_M_S.0, max = crate::spec::check::range::SPEED_M_S.1))]
        vref: f64,
        /// From this time on (s), (xref, yref) stay where they are.
        #[schemars(range(min = 0.0))]
        freeze_at: Option<f64>,
        /// ε for finishing once the line has stopped, m (see `Reference::stop_epsilon`).
        #[serde(default = "stop_epsilon")]
        #[schemars(extend("exclusiveMinimum" = 0))]
        epsilon: f64,
    },
    /// A polyline through the points at constant speed; corners are not rounded.
    Waypoints {
        /// At least two, m; no two in a row equal.
        #[serde(deserialize_with = "crate::spec::exact::arrays")]
        #[schemars(inner(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M))))]
        points: Vec<[f64; 2]>,
        /// Vref, m/s, along the path.
        #[schemars(range(min = crate::spec::check::range::SPEED_M_S.0, max = crate::spec::check::range::SPEED_M_S.1))]
        vref: f64,
        /// From this time on (s), (xref, yref) stay where they are.
        #[schemars(range(min = 0.0))]
        freeze_at: Option<f64>,
        /// ε for finishing once the path has stopped, m.
        #[serde(default = "stop_epsilon")]
        #[schemars(extend("exclusiveMinimum" = 0))]
        epsilon: f64,
    },
    /// Timed positions from a CSV file of `t, x, y` rows (s, m, m), straight between rows.
    Csv {
        /// The CSV, relative to the world file (to the working directory for a world
        /// given as text).
        file: String,
        /// The rows, read from `file` when the world loads and kept here, so that the
        /// resolved world (a log's metadata, a sweep's points) needs no file.
        #[serde(
            default,
            skip_serializing_if = "Option::is_none",
            deserialize_with = "crate::spec::exact::option_arrays"
        )]
        samples: Option<Vec<[f64; 3]>>,
        /// ε for finishing once the samples end, m.
        #[serde(default = "stop_epsilon")]
        #[schemars(extend("exclusiveMinimum" = 0))]
        epsilon: f64,
    },
    /// Round a centre at constant speed (the paper's experiment 1).
    Circle {
        /// Centre, m.
        #[serde(deserialize_with = "crate::spec::exact::array")]
        #[schemars(inner(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M)))]
        center: [f64; 2],
        /// Radius, m.
        #[schemars(range(min = crate::spec::check::range::EXTENT_M.0, max = crate::spec::check::range::EXTENT_M.1))]
        radius: f64,
        /// Vref, m/s.
        #[schemars(range(min = crate::spec::check::range::SPEED_M_S.0, max = crate::spec::check::range::SPEED_M_S.1))]
        vref: f64,
        /// Polar angle of the first reference point, rad.
        #[serde(default)]
        start_angle: f64,
        /// ccw (the paper's) or cw.
        #[serde(default = "ccw")]
        direction: Direction,
        /// From this time on (s), (xref, yref) stay where they are.
        #[schemars(range(min = 0.0))]
        freeze_at: Option<f64>,
        /// ε for finishing once the circle has frozen, m.
        #[serde(default = "stop_epsilon")]
        #[schemars(extend("exclusiveMinimum" = 0))]
        epsilon: f64,
    },
    /// A fixed point to reach, then a heading to turn to (PAPER.md step 5).
    Pose {
        /// The point, m.
        #[schemars(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M))]
        x: f64,
        /// The point, m.
        #[schemars(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M))]
        y: f64,
        /// θf, rad.
        theta_f: f64,
        /// ε, m.
        #[schemars(extend("exclusiveMinimum" = 0))]
        epsilon: f64,
    },
}

fn stop_epsilon() -> f64 {
    DEFAULT_STOP_EPSILON
}

fn ccw() -> Direction {
    Direction::Ccw
}

fn point(field: &str, p: [f64; 2]) -> Result<Vec2, SpecError> {
    coordinate(&format!("{field}[0]"), p[0])?;
    coordinate(&format!("{field}[1]"), p[1])?;
    Ok(Vec2::new(p[0], p[1]))
}

fn speed(field: &str, v: f64) -> Result<f64, SpecError> {
    within(field, v, range::SPEED_M_S, "m/s")
}

fn freeze(field: &str, at: Option<f64>) -> Result<Option<f64>, SpecError> {
    at.map(|t| non_negative(field, t)).transpose()
}

impl ReferenceFile {
    /// The reference this table describes, checked.
    pub fn resolve(&self) -> Result<Reference, SpecError> {
        match self {
            ReferenceFile::Csv {
                samples, epsilon, ..
            } => csv_reference(samples.as_deref().unwrap_or_default(), *epsilon),
            ReferenceFile::Waypoints {
                points,
                vref,
                freeze_at,
                epsilon,
            } => Ok(Reference {
                path: Path::polyline(waypoints(points)?, speed("waypoints.vref", *vref)?),
                freeze_at: freeze("waypoints.freeze_at", *freeze_at)?,
                stop_epsilon: positive("waypoints.epsilon", *epsilon)?,
            }),
            ReferenceFile::Line {
                a,
                b,
                vref,
                freeze_at,
                epsilon,
            } => {
                let (a, b) = (point("line.a", *a)?, point("line.b", *b)?);
                if (b - a).norm() < MIN_SEGMENT_M {
                    return Err(SpecError::new(
                        "line.b",
                        format!("must be at least {MIN_SEGMENT_M} m from a"),
                    ));
                }
                Ok(Reference {
                    path: Path::Line {
                        a,
                        b,
                        vref: speed("line.vref", *vref)?,
                    },
                    freeze_at: freeze("line.freeze_at", *freeze_at)?,
                    stop_epsilon: positive("line.epsilon", *epsilon)?,
                })
            }
            ReferenceFile::Circle { .. } => self.circle(),
            ReferenceFile::Pose {
                x,
                y,
                theta_f,
                epsilon,
            } => Ok(Reference {
                path: Path::PoseTarget {
                    target: Vec2::new(coordinate("pose.x", *x)?, coordinate("pose.y", *y)?),
                    theta_f: finite("pose.theta_f", *theta_f)?,
                    epsilon: positive("pose.epsilon", *epsilon)?,
                },
                freeze_at: None,
                stop_epsilon: *epsilon,
            }),
        }
    }

    fn circle(&self) -> Result<Reference, SpecError> {
        let ReferenceFile::Circle {
            center,
            radius,
            vref,
            start_angle,
            direction,
            freeze_at,
            epsilon,
        } = *self
        else {
            unreachable!("called on a circle")
        };
        Ok(Reference {
            path: Path::Circle {
                center: point("circle.center", center)?,
                radius: within("circle.radius", radius, range::EXTENT_M, "m")?,
                vref: speed("circle.vref", vref)?,
                start_angle: finite("circle.start_angle", start_angle)?,
                direction,
            },
            freeze_at: freeze("circle.freeze_at", freeze_at)?,
            stop_epsilon: positive("circle.epsilon", epsilon)?,
        })
    }

    /// The field that holds Vref, if the reference has one: what `--vref` replaces.
    pub fn vref_mut(&mut self) -> Option<&mut f64> {
        match self {
            ReferenceFile::Line { vref, .. }
            | ReferenceFile::Circle { vref, .. }
            | ReferenceFile::Waypoints { vref, .. } => Some(vref),
            ReferenceFile::Pose { .. } | ReferenceFile::Csv { .. } => None,
        }
    }
}

/// A polyline's points, each a coordinate, no two in a row closer than a segment.
fn waypoints(points: &[[f64; 2]]) -> Result<Vec<Vec2>, SpecError> {
    let field = "waypoints.points";
    if points.len() < 2 {
        return Err(SpecError::new(field, "give at least two points"));
    }
    if points.len() > MAX_WAYPOINTS {
        return Err(SpecError::new(
            field,
            format!("at most {MAX_WAYPOINTS} points, got {}", points.len()),
        ));
    }
    let mut checked: Vec<Vec2> = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        let p = point(&format!("{field}[{i}]"), p)?;
        if checked
            .last()
            .is_some_and(|q| (p - q).norm() < MIN_SEGMENT_M)
        {
            return Err(SpecError::new(
                format!("{field}[{i}]"),
                format!(
                    "is within {MIN_SEGMENT_M} m of the point before it (a segment needs a \
                     length)"
                ),
            ));
        }
        checked.push(p);
    }
    Ok(checked)
}

/// Timed samples: 2 to [`MAX_WAYPOINTS`] rows, times increasing, positions coordinates.
fn csv_reference(rows: &[[f64; 3]], epsilon: f64) -> Result<Reference, SpecError> {
    let field = "csv.samples";
    if rows.len() < 2 || rows.len() > MAX_WAYPOINTS {
        return Err(SpecError::new(
            field,
            format!("2 to {MAX_WAYPOINTS} rows, got {}", rows.len()),
        ));
    }
    let mut times = Vec::with_capacity(rows.len());
    let mut points = Vec::with_capacity(rows.len());
    for (i, &[t, x, y]) in rows.iter().enumerate() {
        let t = finite(&format!("{field}[{i}][0]"), t)?;
        if times.last().is_some_and(|&prev| t <= prev) {
            return Err(SpecError::new(
                format!("{field}[{i}][0]"),
                "times must increase",
            ));
        }
        times.push(t);
        points.push(point(&format!("{field}[{i}]"), [x, y])?);
    }
    Ok(Reference {
        path: Path::timed(times, points),
        freeze_at: None,
        stop_epsilon: positive("csv.epsilon", epsilon)?,
    })
}
