//! Worlds: what one run simulates, loaded from TOML and checked before anything runs.
//!
//! `load` turns a path or built-in name into a [`World`]; every problem comes back as one
//! [`WorldError`] naming file, line:column and field. Nothing downstream re-checks.

mod builtin;
mod error;
pub mod file;
pub mod geometry;
pub mod limits;
pub mod occupancy;
mod span;

pub use builtin::{builtin_names, builtin_text, BUILTINS, DEFAULT_WORLD};
pub use error::{BadInput, WorldError};
pub use file::{Criteria, PlantKind, PoseSource, SettleRule, WorldFile};

use crate::control::{LicGains, TrackerGains, TrackerKind};
use crate::pose::{Pose, Vec2};
use crate::reference::{Path as RefPath, Reference};
use crate::robot::{DynamicsSpec, RobotSpec, PWM_FULL_SCALE};
use crate::scene::Obstacle;
use crate::spec::identified::{IdentifiedSet, IdentifiedSpec};
use crate::spec::link::{Link, LinkMode, LinkSpec, BAUD_RATES};
use file::{ReferenceFile, TrackerFile};
use limits::{range, within};
use span::{key_on_line, line_col, SpanIndex};
use std::path::Path;

/// A checked world, ready to simulate.
#[derive(Debug, Clone)]
pub struct World {
    /// Built-in name or file stem.
    pub name: String,
    pub description: String,
    pub start: Pose,
    pub reference: Reference,
    /// The tracker that drives the robot.
    pub tracker: TrackerKind,
    /// Every tracker's gains, checked.
    pub gains: TrackerGains,
    /// The sample time To of the tracker, s.
    pub to: f64,
    pub plant: PlantKind,
    pub pose_source: PoseSource,
    pub robot: RobotSpec,
    pub dynamics: DynamicsSpec,
    /// Walls then boxes, named as in the file.
    pub obstacles: Vec<Obstacle>,
    /// Physics tick, s.
    pub dt: f64,
    /// Ticks per rapier step and per PID cycle.
    pub rigid_body_ticks: u64,
    pub pid_ticks: u64,
    /// The host–robot link on the tick clock (ideal on the kinematic plant).
    pub link: Link,
    /// θ1…θ6 of the identified plant.
    pub identified: IdentifiedSpec,
    pub laser: Option<crate::sensors::laser::LaserSpec>,
    pub laser_ticks: u64,
    pub avoid: Option<crate::avoid::AvoidSpec>,
    /// Simulated time, s.
    pub duration: f64,
    pub seed: u64,
    pub criteria: Criteria,
    pub settle: SettleRule,
    /// The file as loaded, with every override applied; what a log's metadata keeps.
    pub file: WorldFile,
}

/// Values given on the command line that replace the world's own.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub vref: Option<f64>,
    pub to: Option<f64>,
    pub plant: Option<PlantKind>,
    pub seed: Option<u64>,
    pub pose_source: Option<PoseSource>,
    pub tracker: Option<TrackerKind>,
}

/// Loads a world from a file path or a built-in name.
pub fn load(name_or_path: &str) -> Result<World, WorldError> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        let bytes = std::fs::read(path).map_err(|source| WorldError::Read {
            path: path.to_owned(),
            source,
        })?;
        let text = utf8(path, bytes)?;
        let name = path
            .file_stem()
            .map_or_else(|| name_or_path.to_string(), |s| s.to_string_lossy().into());
        let base = path.parent().unwrap_or(Path::new("."));
        return parse_in(&name, &path.display().to_string(), &text, base);
    }
    if let Some(text) = builtin_text(name_or_path) {
        return parse(name_or_path, &format!("<builtin {name_or_path}>"), text);
    }
    let looks_like_path = name_or_path.contains(['/', '\\']) || name_or_path.ends_with(".toml");
    if looks_like_path || path.exists() {
        // Let the OS say why (missing, a directory, no permission).
        let source = std::fs::read_to_string(path)
            .err()
            .unwrap_or_else(|| std::io::Error::other("not a regular file"));
        return Err(WorldError::Read {
            path: path.to_owned(),
            source,
        });
    }
    Err(WorldError::UnknownBuiltin {
        name: name_or_path.into(),
        known: builtin_names().join(", "),
    })
}

/// A world file's text, or where it stops being UTF-8 (TOML is UTF-8).
fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String, WorldError> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let valid = std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or_default();
        WorldError::Bad(BadInput {
            origin: path.display().to_string(),
            location: Some(line_col(valid, at)),
            field: None,
            message: format!("not UTF-8 text (byte {at}); a world file is TOML, which is UTF-8"),
        })
    })
}

/// Parses and checks world text; `origin` is how messages name it. Files it names (a
/// CSV reference) are read relative to the working directory.
pub fn parse(name: &str, origin: &str, text: &str) -> Result<World, WorldError> {
    parse_in(name, origin, text, Path::new("."))
}

/// As [`parse`], with the files it names read relative to `base`.
pub fn parse_in(name: &str, origin: &str, text: &str, base: &Path) -> Result<World, WorldError> {
    let index = SpanIndex::new(text);
    let mut file: WorldFile = toml::from_str(text).map_err(|e| {
        let offset = e.span().map(|s| s.start);
        // An empty span at 0, or one over the whole file, is the top-level table: no key
        // names it (toml gives 0..0 for a missing top-level field).
        let whole_file = e
            .span()
            .is_some_and(|s| s.start == 0 && (s.end == 0 || s.end >= text.len()));
        let mut field = offset
            .filter(|_| !whole_file)
            .and_then(|o| index.path_at(o).or_else(|| key_on_line(text, o)));
        // "missing field `kx`" points at the table; name the field itself.
        if let Some(missing) = backticked(e.message(), "missing field `") {
            field = Some(match field {
                Some(table) => format!("{table}.{missing}"),
                None => missing.to_string(),
            });
        }
        let mut message = e.message().trim().to_string();
        if message.contains("wanted exactly 1 element") {
            field = Some("reference".into());
            message = "give exactly one of [reference.line], [reference.circle], \
                       [reference.waypoints], [reference.csv], [reference.pose]"
                .into();
        }
        WorldError::Bad(BadInput {
            origin: origin.into(),
            location: offset.map(|o| line_col(text, o)),
            field,
            message,
        })
    })?;
    if let ReferenceFile::Csv {
        file: csv,
        samples: samples @ None,
        ..
    } = &mut file.reference
    {
        *samples = Some(read_csv_reference(&base.join(&*csv))?);
    }
    if let Some(map) = file.map.as_mut().filter(|m| m.loaded.is_none()) {
        let field = index.offset_of("map.yaml").map(|o| line_col(text, o));
        map.loaded = Some(occupancy::load(&base.join(&map.yaml)).map_err(|e| {
            WorldError::Bad(BadInput {
                origin: origin.into(),
                location: field,
                field: Some("map.yaml".into()),
                message: e.to_string(),
            })
        })?);
    }
    World::from_file(name, file).map_err(|invalid| {
        WorldError::Bad(BadInput {
            origin: origin.into(),
            location: index.offset_of(&invalid.field).map(|o| line_col(text, o)),
            field: Some(invalid.field),
            message: invalid.message,
        })
    })
}

/// The rows `t, x, y` of a CSV reference. A first line that is not numbers is a header;
/// blank lines and lines starting with `#` are skipped. Errors name the file, line:column
/// and the column's name.
fn read_csv_reference(path: &Path) -> Result<Vec<[f64; 3]>, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|source| WorldError::Read {
        path: path.to_owned(),
        source,
    })?;
    let bad = |line: usize, col: usize, field: &str, message: String| {
        WorldError::Bad(BadInput {
            origin: path.display().to_string(),
            location: Some((line, col)),
            field: Some(field.into()),
            message,
        })
    };
    let mut rows = Vec::new();
    let mut seen_first = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        // Each cell with its 1-based column in the raw line.
        let mut cells = Vec::new();
        let mut offset = 0;
        for cell in raw.split(',') {
            let lead = cell.len() - cell.trim_start().len();
            cells.push((cell.trim(), offset + lead + 1));
            offset += cell.len() + 1;
        }
        let numbers: Vec<Option<f64>> = cells.iter().map(|(c, _)| c.parse().ok()).collect();
        if !seen_first && numbers.iter().all(Option::is_none) {
            seen_first = true;
            continue; // the header: the first line that is not a comment, if not numbers
        }
        seen_first = true;
        if cells.len() != 3 {
            return Err(bad(
                i + 1,
                1,
                "t, x, y",
                format!("a row is t, x, y: got {} columns", cells.len()),
            ));
        }
        let mut row = [0.0; 3];
        for (k, ((cell, col), value)) in cells.iter().zip(&numbers).enumerate() {
            let name = ["t", "x", "y"][k];
            match value {
                Some(v) if v.is_finite() => row[k] = *v,
                _ => {
                    return Err(bad(
                        i + 1,
                        *col,
                        name,
                        format!("must be a finite number, got `{cell}`"),
                    ))
                }
            }
        }
        if rows.len() >= MAX_WAYPOINTS {
            return Err(bad(i + 1, 1, "t", format!("at most {MAX_WAYPOINTS} rows")));
        }
        if let Some(prev) = rows.last().map(|r: &[f64; 3]| r[0]) {
            if row[0] <= prev {
                return Err(bad(
                    i + 1,
                    1,
                    "t",
                    format!("times must increase: {} after {prev}", row[0]),
                ));
            }
        }
        rows.push(row);
    }
    if rows.len() < 2 {
        return Err(bad(1, 1, "t, x, y", "give at least two rows".into()));
    }
    Ok(rows)
}

fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    rest.split('`').next()
}

/// A value that failed validation: its dotted path and why.
#[derive(Debug)]
struct Invalid {
    field: String,
    message: String,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> Invalid {
    Invalid {
        field: field.into(),
        message: message.into(),
    }
}

fn finite(field: &str, value: f64) -> Result<f64, Invalid> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(
            field,
            format!("must be a finite number, got {value}"),
        ))
    }
}

fn positive(field: &str, value: f64) -> Result<f64, Invalid> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(invalid(field, format!("must be > 0, got {value}")))
    }
}

fn non_negative(field: &str, value: f64) -> Result<f64, Invalid> {
    if finite(field, value)? >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(field, format!("must be >= 0, got {value}")))
    }
}

fn open_unit(field: &str, value: f64) -> Result<f64, Invalid> {
    if finite(field, value)? > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(invalid(field, format!("must be in (0, 1), got {value}")))
    }
}

fn point(field: &str, p: [f64; 2]) -> Result<Vec2, Invalid> {
    coordinate(&format!("{field}[0]"), p[0])?;
    coordinate(&format!("{field}[1]"), p[1])?;
    Ok(Vec2::new(p[0], p[1]))
}

/// A position's x or y: finite and within [`limits::MAX_COORDINATE_M`] of the origin.
fn coordinate(field: &str, v: f64) -> Result<f64, Invalid> {
    let max = limits::MAX_COORDINATE_M;
    within(field, v, (-max, max), "m")
}

/// A reference's speed, m/s.
fn speed(field: &str, v: f64) -> Result<f64, Invalid> {
    within(field, v, range::SPEED_M_S, "m/s")
}

/// Shorter than this, a segment has no heading to speak of, m.
const MIN_SEGMENT_M: f64 = 1e-3;

/// The most waypoints a reference may have (a map of a building is a few hundred).
pub const MAX_WAYPOINTS: usize = 100_000;

/// How many ticks of `dt` make `period`, if it is a whole number of them.
pub fn whole_ticks(period: f64, dt: f64) -> Option<u64> {
    let ratio = period / dt;
    let n = ratio.round();
    (n >= 1.0 && (ratio - n).abs() <= 1e-9 * n).then_some(n as u64)
}

impl World {
    fn from_file(name: &str, file: WorldFile) -> Result<World, Invalid> {
        let duration = positive("duration", file.duration)?;
        let s = file.start;
        let start = Pose::new(
            coordinate("start.x", s.x)?,
            coordinate("start.y", s.y)?,
            finite("start.theta", s.theta)?,
        );
        let reference = reference(&file.reference)?;
        let dt = positive("sim.dt", file.sim.dt)?;
        let to = positive("tracker.to", file.tracker.to)?;
        limits::check_periods(duration, dt, to)?;
        ticks_of("tracker.to", to, dt)?;
        let gains = gains(&file.tracker)?;
        let criteria = criteria(&file.criteria)?;
        let settle = settle_rule(&file.metrics)?;
        let rigid_body_dt = positive("sim.rigid_body_dt", file.sim.rigid_body_dt)?;
        let rigid_body_ticks = ticks_of("sim.rigid_body_dt", rigid_body_dt, dt).map_err(|e| {
            if rigid_body_dt == file::default_rigid_body_dt() {
                blame_dt("sim.rigid_body_dt", rigid_body_dt, dt)
            } else {
                e
            }
        })?;
        let robot = robot(&file.robot)?;
        let dynamics = dynamics(&file.dynamics)?;
        let pid_ticks = servo_ticks(&dynamics, dt, file.plant.kind)?;
        // Checked on every plant, so a world's [link] is good whichever plant runs it.
        let resolved_link = link(&file.link, to, dt)?;
        let link = if file.plant.kind.has_firmware() {
            resolved_link
        } else {
            Link::ideal(dt)
        };
        let identified = identified(&file.identified, &dynamics)?;
        let obstacles = obstacles(&file)?;
        let laser = file.laser.map(|l| laser(&l)).transpose()?;
        let laser_ticks = match &laser {
            Some(l) => ticks_of("laser.rate_hz", 1.0 / l.rate_hz, dt).map_err(|_| {
                invalid(
                    "laser.rate_hz",
                    format!("1/rate must be a whole number of ticks (sim.dt = {dt} s)"),
                )
            })?,
            None => 0,
        };
        limits::check_scene(duration, laser.as_ref(), obstacles.len())?;
        let avoid = file.avoid.map(|a| avoid(&a)).transpose()?;
        if avoid.is_some() && laser.is_none() {
            return Err(invalid("avoid", "the avoider needs a [laser]"));
        }
        if let Some(hit) = geometry::first_overlap(&robot, start, &obstacles) {
            return Err(invalid(
                "start",
                format!(
                    "the robot's chassis at ({}, {}, {}) overlaps {}",
                    start.x, start.y, start.theta, hit.name
                ),
            ));
        }
        Ok(World {
            name: name.into(),
            description: file.description.clone(),
            start,
            reference,
            tracker: file.tracker.kind,
            gains,
            to,
            plant: file.plant.kind,
            pose_source: file.tracker.pose_source,
            robot,
            dynamics,
            obstacles,
            dt,
            rigid_body_ticks,
            pid_ticks,
            link,
            identified,
            laser,
            laser_ticks,
            avoid,
            duration,
            seed: file.seed,
            criteria,
            settle,
            file,
        })
    }

    /// This world with command-line values in place of its own, checked like the file's.
    pub fn with_overrides(&self, o: &Overrides) -> Result<World, WorldError> {
        let mut file = self.file.clone();
        if let Some(vref) = o.vref {
            match &mut file.reference {
                ReferenceFile::Line { vref: v, .. }
                | ReferenceFile::Circle { vref: v, .. }
                | ReferenceFile::Waypoints { vref: v, .. } => *v = vref,
                ReferenceFile::Pose { .. } => {
                    return Err(WorldError::flag(
                        "--vref",
                        "this world's reference is a pose target, which has no speed",
                    ))
                }
                ReferenceFile::Csv { .. } => {
                    return Err(WorldError::flag(
                        "--vref",
                        "this world's reference is timed samples, whose times set its speed",
                    ))
                }
            }
        }
        if let Some(to) = o.to {
            file.tracker.to = to;
        }
        if let Some(plant) = o.plant {
            file.plant.kind = plant;
        }
        if let Some(seed) = o.seed {
            file.seed = seed;
        }
        if let Some(tracker) = o.tracker {
            file.tracker.kind = tracker;
        }
        if let Some(source) = o.pose_source {
            file.tracker.pose_source = source;
        }
        World::from_file(&self.name, file).map_err(|bad| {
            let flag = match bad.field.as_str() {
                "reference.line.vref" | "reference.circle.vref" | "reference.waypoints.vref" => {
                    "--vref".to_string()
                }
                "tracker.to" => "--to".to_string(),
                other => other.to_string(),
            };
            WorldError::flag(&flag, bad.message)
        })
    }

    /// The resolved world file, every default filled in, as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.file).unwrap_or_default()
    }
}

fn reference(r: &ReferenceFile) -> Result<Reference, Invalid> {
    let freeze = |field: &str, f: Option<f64>| f.map(|t| non_negative(field, t)).transpose();
    Ok(match *r {
        ReferenceFile::Csv {
            ref samples,
            epsilon,
            ..
        } => {
            let field = "reference.csv.samples";
            let rows = samples.as_deref().unwrap_or_default();
            if rows.len() < 2 || rows.len() > MAX_WAYPOINTS {
                return Err(invalid(
                    field,
                    format!("2 to {MAX_WAYPOINTS} rows, got {}", rows.len()),
                ));
            }
            let mut times = Vec::with_capacity(rows.len());
            let mut points = Vec::with_capacity(rows.len());
            for (i, &[t, x, y]) in rows.iter().enumerate() {
                let t = finite(&format!("{field}[{i}][0]"), t)?;
                if times.last().is_some_and(|&prev| t <= prev) {
                    return Err(invalid(format!("{field}[{i}][0]"), "times must increase"));
                }
                times.push(t);
                points.push(point(&format!("{field}[{i}]"), [x, y])?);
            }
            Reference {
                path: RefPath::timed(times, points),
                freeze_at: None,
                stop_epsilon: positive("reference.csv.epsilon", epsilon)?,
            }
        }
        ReferenceFile::Waypoints {
            ref points,
            vref,
            freeze_at,
            epsilon,
        } => {
            let field = "reference.waypoints.points";
            if points.len() < 2 {
                return Err(invalid(field, "give at least two points"));
            }
            if points.len() > MAX_WAYPOINTS {
                return Err(invalid(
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
                    return Err(invalid(
                        format!("{field}[{i}]"),
                        format!(
                            "is within {MIN_SEGMENT_M} m of the point before it (a segment \
                             needs a length)"
                        ),
                    ));
                }
                checked.push(p);
            }
            Reference {
                path: RefPath::polyline(checked, speed("reference.waypoints.vref", vref)?),
                freeze_at: freeze("reference.waypoints.freeze_at", freeze_at)?,
                stop_epsilon: positive("reference.waypoints.epsilon", epsilon)?,
            }
        }
        ReferenceFile::Line {
            a,
            b,
            vref,
            freeze_at,
            epsilon,
        } => {
            let (a, b) = (point("reference.line.a", a)?, point("reference.line.b", b)?);
            if (b - a).norm() < MIN_SEGMENT_M {
                return Err(invalid(
                    "reference.line.b",
                    format!("must be at least {MIN_SEGMENT_M} m from a"),
                ));
            }
            Reference {
                path: RefPath::Line {
                    a,
                    b,
                    vref: speed("reference.line.vref", vref)?,
                },
                freeze_at: freeze("reference.line.freeze_at", freeze_at)?,
                stop_epsilon: positive("reference.line.epsilon", epsilon)?,
            }
        }
        ReferenceFile::Circle {
            center,
            radius,
            vref,
            start_angle,
            direction,
            freeze_at,
            epsilon,
        } => Reference {
            path: RefPath::Circle {
                center: point("reference.circle.center", center)?,
                radius: within("reference.circle.radius", radius, range::EXTENT_M, "m")?,
                vref: speed("reference.circle.vref", vref)?,
                start_angle: finite("reference.circle.start_angle", start_angle)?,
                direction,
            },
            freeze_at: freeze("reference.circle.freeze_at", freeze_at)?,
            stop_epsilon: positive("reference.circle.epsilon", epsilon)?,
        },
        ReferenceFile::Pose {
            x,
            y,
            theta_f,
            epsilon,
        } => Reference {
            path: RefPath::PoseTarget {
                target: Vec2::new(
                    coordinate("reference.pose.x", x)?,
                    coordinate("reference.pose.y", y)?,
                ),
                theta_f: finite("reference.pose.theta_f", theta_f)?,
                epsilon: positive("reference.pose.epsilon", epsilon)?,
            },
            freeze_at: None,
            stop_epsilon: epsilon,
        },
    })
}

fn ticks_of(field: &str, period: f64, dt: f64) -> Result<u64, Invalid> {
    whole_ticks(positive(field, period)?, dt).ok_or_else(|| {
        invalid(
            field,
            format!("must be a whole number of physics ticks (sim.dt = {dt} s), got {period}"),
        )
    })
}

/// Ticks per servo cycle. A period the world sets is checked on every plant (a world is
/// good whichever plant runs it); the default, which the user never wrote, only where
/// there is a servo.
fn servo_ticks(d: &DynamicsSpec, dt: f64, plant: PlantKind) -> Result<u64, Invalid> {
    let period = d.pid_period_s;
    let default = period == DynamicsSpec::default().pid_period_s;
    match ticks_of("dynamics.pid_period_s", period, dt) {
        Ok(n) => Ok(n),
        Err(_) if default && !plant.has_firmware() => Ok(((period / dt).round() as u64).max(1)),
        Err(_) if default => Err(blame_dt("dynamics.pid_period_s", period, dt)),
        Err(e) => Err(e),
    }
}

/// A `sim.dt` that does not divide a default period: the error names `sim.dt`, the value
/// the user wrote, rather than the default they never saw.
fn blame_dt(field: &str, period: f64, dt: f64) -> Invalid {
    invalid(
        "sim.dt",
        format!("must divide {field} ({period} s, the default), got {dt}"),
    )
}

/// Longest delay of the link a world may ask for, s: far beyond any robot's, and short
/// enough that its history of poses fits in memory.
const MAX_LINK_DELAY_S: f64 = 10.0;

/// The largest clock drift between host and firmware a world may ask for, ppm.
const MAX_CLOCK_DRIFT_PPM: f64 = 1000.0;

/// A delay of the link (0 to 10 s), in the nearest whole number of ticks.
fn nearest_ticks(field: &str, delay: f64, dt: f64) -> Result<u64, Invalid> {
    if non_negative(field, delay)? > MAX_LINK_DELAY_S {
        return Err(invalid(
            field,
            format!("must be at most {MAX_LINK_DELAY_S} s, got {delay}"),
        ));
    }
    Ok((delay / dt).round() as u64)
}

/// The `[link]` table on the tick clock. In chained mode the SIP cycle is To: ARIA runs
/// the host's cycle on each SIP, so a controller stepped at To needs the firmware's SIP
/// cycle set to To.
fn link(l: &LinkSpec, to: f64, dt: f64) -> Result<Link, Invalid> {
    if !BAUD_RATES.contains(&l.baud) {
        return Err(invalid(
            "link.baud",
            format!("must be one of ARIA's rates {BAUD_RATES:?}, got {}", l.baud),
        ));
    }
    if l.sip_bytes == 0 {
        return Err(invalid("link.sip_bytes", "must be at least 1"));
    }
    let sip_cycle_s = match (l.mode, l.sip_cycle_s) {
        (_, Some(c)) => positive("link.sip_cycle_s", c)?,
        (LinkMode::Chained, None) => to,
        // ARCOS's default SIP cycle.
        (_, None) => 0.1,
    };
    // The line is full duplex: SIPs and commands each need less than a cycle on the wire,
    // or they queue without end.
    for (field, bytes) in [
        ("link.sip_bytes", l.sip_bytes),
        ("link.command_bytes", l.command_bytes),
    ] {
        if l.mode != LinkMode::Ideal && l.wire_s(bytes) >= sip_cycle_s.min(to) {
            return Err(invalid(
                field,
                format!(
                    "{bytes} bytes take {:.1} ms on the wire at {} baud, not less than the \
                     {} s cycle",
                    1e3 * l.wire_s(bytes),
                    l.baud,
                    sip_cycle_s.min(to)
                ),
            ));
        }
    }
    let sip_ticks = nearest_ticks("link.sip_cycle_s", sip_cycle_s, dt)?;
    if sip_ticks == 0 {
        return Err(invalid(
            "link.sip_cycle_s",
            format!("must be at least one tick (sim.dt = {dt} s), got {sip_cycle_s}"),
        ));
    }
    if l.mode == LinkMode::Chained && whole_ticks(sip_cycle_s, dt) != whole_ticks(to, dt) {
        return Err(invalid(
            "link.sip_cycle_s",
            format!(
                "a chained link runs the host's cycle on each SIP, so the SIP cycle is the \
                 control period: {sip_cycle_s} s ≠ tracker.to = {to} s (leave sip_cycle_s \
                 out, or use mode = \"timer\")"
            ),
        ));
    }
    let sip_wire_ticks = nearest_ticks("link.sip_bytes", l.wire_s(l.sip_bytes), dt)?;
    let command_wire_ticks = nearest_ticks("link.command_bytes", l.wire_s(l.command_bytes), dt)?;
    non_negative("link.host_compute_s", l.host_compute_s)?;
    non_negative("link.jitter_s", l.jitter_s)?;
    // The host must have its reply on the wire before its next cycle.
    let reply_s = l.host_compute_s + l.jitter_s + l.wire_s(l.command_bytes);
    if l.mode != LinkMode::Ideal && reply_s >= to {
        return Err(invalid(
            "link.host_compute_s",
            format!(
                "the host's reply (compute {} s + jitter {} s + {:.1} ms on the wire) must \
                 leave within its cycle, tracker.to = {to} s",
                l.host_compute_s,
                l.jitter_s,
                1e3 * l.wire_s(l.command_bytes)
            ),
        ));
    }
    // Rounded once, as a sum, so the roundings do not add up.
    let command_ticks = nearest_ticks(
        "link.host_compute_s",
        l.host_compute_s + l.wire_s(l.command_bytes),
        dt,
    )?;
    let jitter_ticks = nearest_ticks("link.jitter_s", l.jitter_s, dt)?;
    let timer_phase_s = non_negative("link.timer_phase_s", l.timer_phase_s)?;
    if timer_phase_s >= sip_cycle_s {
        return Err(invalid(
            "link.timer_phase_s",
            format!("must be less than the SIP cycle, {sip_cycle_s} s, got {timer_phase_s}"),
        ));
    }
    let drift = finite("link.timer_drift_ppm", l.timer_drift_ppm)?;
    if drift.abs() > MAX_CLOCK_DRIFT_PPM {
        return Err(invalid(
            "link.timer_drift_ppm",
            format!(
                "must be within ±{MAX_CLOCK_DRIFT_PPM} ppm (a quartz clock is good to tens), \
                 got {drift}"
            ),
        ));
    }
    let ideal = l.mode == LinkMode::Ideal;
    Ok(Link {
        mode: l.mode,
        sip_ticks,
        sip_wire_ticks: if ideal { 0 } else { sip_wire_ticks },
        command_ticks: if ideal { 0 } else { command_ticks },
        command_wire_ticks: if ideal { 0 } else { command_wire_ticks },
        jitter_ticks: if ideal { 0 } else { jitter_ticks },
        timer_phase_s,
        timer_rate: 1.0 + drift * 1e-6,
        dt,
    })
}

/// A custom θ must make the model a stable lag at every speed the firmware allows:
/// θ1, θ2 (s) and θ4, θ6 positive and of a physical size, and the turn rate's damping
/// θ5·u + θ6 positive up to TransVelMax.
fn identified(i: &IdentifiedSpec, d: &DynamicsSpec) -> Result<IdentifiedSpec, Invalid> {
    match (i.set, i.theta) {
        (IdentifiedSet::Custom, None) => Err(invalid(
            "identified.theta",
            "set = \"custom\" needs theta = [θ1, θ2, θ3, θ4, θ5, θ6]",
        )),
        (IdentifiedSet::Custom, Some(theta)) => {
            for (k, t) in theta.iter().enumerate() {
                finite(&format!("identified.theta[{k}]"), *t)?;
            }
            for k in [0, 1, 3, 5] {
                let t = positive(&format!("identified.theta[{k}]"), theta[k])?;
                if !(1e-3..=1e3).contains(&t) {
                    return Err(invalid(
                        format!("identified.theta[{k}]"),
                        format!("must be within 1e-3 to 1e3, got {t}"),
                    ));
                }
            }
            for k in [2, 4] {
                if theta[k].abs() > 1e3 {
                    return Err(invalid(
                        format!("identified.theta[{k}]"),
                        format!("must be within ±1e3, got {}", theta[k]),
                    ));
                }
            }
            if theta[5] - theta[4].abs() * d.trans_vel_max_m_s <= 0.0 {
                return Err(invalid(
                    "identified.theta[4]",
                    format!(
                        "θ5·u + θ6 must stay positive up to TransVelMax ({} m/s), or the \
                         turn rate grows without bound",
                        d.trans_vel_max_m_s
                    ),
                ));
            }
            Ok(*i)
        }
        (_, Some(_)) => Err(invalid(
            "identified.theta",
            format!(
                "is only for set = \"custom\"; `{}` has its own θ",
                i.set.name()
            ),
        )),
        (_, None) => Ok(*i),
    }
}

fn robot(r: &RobotSpec) -> Result<RobotSpec, Invalid> {
    within("robot.mass_kg", r.mass_kg, range::MASS_KG, "kg")?;
    if let Some(i) = r.inertia_kg_m2 {
        within("robot.inertia_kg_m2", i, range::INERTIA_KG_M2, "kg·m²")?;
    }
    within("robot.length_m", r.length_m, range::BODY_M, "m")?;
    within("robot.width_m", r.width_m, range::BODY_M, "m")?;
    within(
        "robot.body_offset_x_m",
        r.body_offset_x_m,
        range::OFFSET_M,
        "m",
    )?;
    within("robot.com_x_m", r.com_x_m, range::OFFSET_M, "m")?;
    within(
        "robot.wheel_radius_m",
        r.wheel_radius_m,
        range::WHEEL_RADIUS_M,
        "m",
    )?;
    within("robot.track_m", r.track_m, range::BODY_M, "m")?;
    if within("robot.caster_x_m", r.caster_x_m, range::OFFSET_M, "m")? >= 0.0 {
        return Err(invalid(
            "robot.caster_x_m",
            "the rear caster must be behind the axle (< 0)",
        ));
    }
    if r.com_x_m > 0.0 || r.com_x_m < r.caster_x_m {
        return Err(invalid(
            "robot.com_x_m",
            "the centre of mass must lie between the caster and the axle",
        ));
    }
    within(
        "robot.wheel_inertia_kg_m2",
        r.wheel_inertia_kg_m2,
        range::WHEEL_INERTIA_KG_M2,
        "kg·m²",
    )?;
    if r.encoder_ticks_per_rev == 0 {
        return Err(invalid("robot.encoder_ticks_per_rev", "must be at least 1"));
    }
    Ok(*r)
}

fn dynamics(d: &DynamicsSpec) -> Result<DynamicsSpec, Invalid> {
    positive("dynamics.stall_torque_nm", d.stall_torque_nm)?;
    non_negative("dynamics.no_load_speed_rad_s", d.no_load_speed_rad_s)?;
    non_negative("dynamics.mu", d.mu)?;
    positive(
        "dynamics.tyre_stiffness_n_s_per_m",
        d.tyre_stiffness_n_s_per_m,
    )?;
    positive("dynamics.trans_acc_m_s2", d.trans_acc_m_s2)?;
    positive("dynamics.trans_decel_m_s2", d.trans_decel_m_s2)?;
    positive("dynamics.rot_acc_rad_s2", d.rot_acc_rad_s2)?;
    positive("dynamics.rot_decel_rad_s2", d.rot_decel_rad_s2)?;
    positive("dynamics.trans_vel_max_m_s", d.trans_vel_max_m_s)?;
    positive("dynamics.rot_vel_max_rad_s", d.rot_vel_max_rad_s)?;
    for (field, gain) in [
        ("dynamics.trans_kp", d.trans_kp),
        ("dynamics.trans_kv", d.trans_kv),
        ("dynamics.trans_ki", d.trans_ki),
        ("dynamics.rot_kp", d.rot_kp),
        ("dynamics.rot_kv", d.rot_kv),
        ("dynamics.rot_ki", d.rot_ki),
    ] {
        non_negative(field, gain)?;
    }
    positive("dynamics.pwm_per_unit", d.pwm_per_unit)?;
    if positive("dynamics.pwm_max", d.pwm_max)? > PWM_FULL_SCALE {
        return Err(invalid(
            "dynamics.pwm_max",
            format!(
                "must be at most {PWM_FULL_SCALE} (full duty), got {}",
                d.pwm_max
            ),
        ));
    }
    non_negative(
        "dynamics.following_error_limit_counts",
        d.following_error_limit_counts,
    )?;
    if let Some(limit) = d.integral_limit_counts {
        non_negative("dynamics.integral_limit_counts", limit)?;
    }
    non_negative("dynamics.coulomb_friction_nm", d.coulomb_friction_nm)?;
    non_negative("dynamics.viscous_friction_nm_s", d.viscous_friction_nm_s)?;
    non_negative("dynamics.caster_rolling_coeff", d.caster_rolling_coeff)?;
    Ok(*d)
}

fn laser(
    l: &crate::sensors::laser::LaserSpec,
) -> Result<crate::sensors::laser::LaserSpec, Invalid> {
    if l.beams < 2 {
        return Err(invalid("laser.beams", "must be at least 2"));
    }
    let fov = positive("laser.fov_rad", l.fov_rad)?;
    if fov > std::f64::consts::TAU {
        return Err(invalid(
            "laser.fov_rad",
            format!("must be at most 2π, got {fov}"),
        ));
    }
    within("laser.range_m", l.range_m, range::RANGE_M, "m")?;
    positive("laser.rate_hz", l.rate_hz)?;
    for (i, m) in l.mount.iter().enumerate() {
        within(
            &format!("laser.mount[{i}]"),
            *m,
            range::OFFSET_M,
            "m or rad",
        )?;
    }
    non_negative("laser.noise_m", l.noise_m)?;
    Ok(*l)
}

fn avoid(a: &crate::avoid::AvoidSpec) -> Result<crate::avoid::AvoidSpec, Invalid> {
    positive("avoid.influence_m", a.influence_m)?;
    non_negative("avoid.robot_radius_m", a.robot_radius_m)?;
    non_negative("avoid.repulsion_gain", a.repulsion_gain)?;
    non_negative("avoid.max_turn_rad_s", a.max_turn_rad_s)?;
    positive("avoid.heading_time_s", a.heading_time_s)?;
    let stop = non_negative("avoid.stop_m", a.stop_m)?;
    if positive("avoid.slow_m", a.slow_m)? <= stop {
        return Err(invalid("avoid.slow_m", "must be greater than stop_m"));
    }
    non_negative("avoid.corridor_margin_m", a.corridor_margin_m)?;
    positive("avoid.max_speed_m_s", a.max_speed_m_s)?;
    non_negative("avoid.near_speed_m_s", a.near_speed_m_s)?;
    non_negative("avoid.brake_m_s2", a.brake_m_s2)?;
    Ok(*a)
}

fn obstacles(file: &WorldFile) -> Result<Vec<Obstacle>, Invalid> {
    let mut out = Vec::with_capacity(file.walls.len() + file.boxes.len());
    for (i, w) in file.walls.iter().enumerate() {
        let field = |name: &str| format!("walls[{i}].{name}");
        let (a, b) = (point(&field("from"), w.from)?, point(&field("to"), w.to)?);
        if (b - a).norm() < MIN_SEGMENT_M {
            return Err(invalid(
                field("to"),
                format!("must be at least {MIN_SEGMENT_M} m from `from`"),
            ));
        }
        within(&field("thickness"), w.thickness, range::EXTENT_M, "m")?;
        out.push(w.obstacle(i));
    }
    if let Some(loaded) = file.map.as_ref().and_then(|m| m.loaded.as_ref()) {
        let [ox, oy, yaw] = loaded.origin;
        for (k, v) in loaded.origin.iter().enumerate() {
            coordinate(&format!("map.loaded.origin[{k}]"), *v)?;
        }
        if loaded.rects.len() > occupancy::MAX_MAP_RECTS {
            return Err(invalid(
                "map.loaded.rects",
                format!("at most {} rectangles", occupancy::MAX_MAP_RECTS),
            ));
        }
        let map_pose = Pose::new(ox, oy, yaw);
        for (i, r) in loaded.rects.iter().enumerate() {
            let field = format!("map.loaded.rects[{i}]");
            if r.iter().any(|v| !v.is_finite()) || r[2] <= r[0] || r[3] <= r[1] {
                return Err(invalid(
                    field,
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
    }
    for (i, b) in file.boxes.iter().enumerate() {
        let field = |name: &str| format!("boxes[{i}].{name}");
        point(&field("center"), b.center)?;
        for k in 0..2 {
            let size = format!("{}[{k}]", field("size"));
            within(&size, b.size[k], range::EXTENT_M, "m")?;
        }
        finite(&field("angle"), b.angle)?;
        within(&field("mass_kg"), b.mass_kg, range::BOX_MASS_KG, "kg")?;
        non_negative(&field("friction"), b.friction)?;
        out.push(b.obstacle(i));
    }
    Ok(out)
}

fn gains(t: &TrackerFile) -> Result<TrackerGains, Invalid> {
    let scaglia2010 = LicGains {
        kx: open_unit("tracker.kx", t.kx)?,
        ky: open_unit("tracker.ky", t.ky)?,
        ktheta: open_unit("tracker.ktheta", t.ktheta)?,
    };
    let gains = TrackerGains {
        scaglia2010,
        kanayama1990: t.kanayama1990,
        pointahead: t.pointahead,
        pure_pursuit: t.pure_pursuit,
    };
    gains
        .check_baselines()
        .map_err(|e| invalid(e.field, e.message))?;
    Ok(gains)
}

fn criteria(c: &Criteria) -> Result<Criteria, Invalid> {
    let limits = [
        ("criteria.max_error_m", c.max_error_m),
        ("criteria.rms_error_m", c.rms_error_m),
        (
            "criteria.inter_sample_max_error_m",
            c.inter_sample_max_error_m,
        ),
        ("criteria.final_error_m", c.final_error_m),
        (
            "criteria.final_heading_error_rad",
            c.final_heading_error_rad,
        ),
        ("criteria.settle_time_s", c.settle_time_s),
        ("criteria.freeze_final_error_m", c.freeze_final_error_m),
        ("criteria.goal_tolerance_m", c.goal_tolerance_m),
        ("criteria.min_clearance_m", c.min_clearance_m),
    ];
    for (field, limit) in limits {
        if let Some(v) = limit {
            non_negative(field, v)?;
        }
    }
    Ok(*c)
}

fn settle_rule(m: &SettleRule) -> Result<SettleRule, Invalid> {
    let tail = positive("metrics.tail_fraction", m.tail_fraction)?;
    if tail > 1.0 {
        return Err(invalid(
            "metrics.tail_fraction",
            format!("must be in (0, 1], got {tail}"),
        ));
    }
    if finite("metrics.margin", m.margin)? < 1.0 {
        return Err(invalid(
            "metrics.margin",
            format!("must be >= 1, got {}", m.margin),
        ));
    }
    non_negative("metrics.floor_m", m.floor_m)?;
    non_negative("metrics.hold_s", m.hold_s)?;
    Ok(*m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads_and_matches_its_file() {
        for (name, text) in BUILTINS {
            let on_disk = std::fs::read_to_string(format!("worlds/{name}.toml")).unwrap();
            assert_eq!(
                &on_disk, text,
                "worlds/{name}.toml differs from the built-in"
            );
            let world = load(name).unwrap();
            assert!(!world.description.is_empty(), "{name} has no description");
        }
    }

    #[test]
    fn whole_ticks_accepts_only_multiples() {
        assert_eq!(whole_ticks(0.1, 0.001), Some(100));
        assert_eq!(whole_ticks(0.05, 0.001), Some(50));
        assert_eq!(whole_ticks(0.1005, 0.001), None);
        assert_eq!(whole_ticks(0.0004, 0.001), None);
    }

    /// The circle world on the physics plant with `extra` appended.
    fn physics_circle(extra: &str) -> Result<World, WorldError> {
        let text = std::fs::read_to_string("worlds/circle.toml").unwrap();
        parse(
            "circle",
            "<test>",
            &format!("{text}\n[plant]\nkind = \"physics\"\n{extra}"),
        )
    }

    #[test]
    fn link_delays_go_to_the_nearest_tick_at_any_tick() {
        let circle = physics_circle;
        // 40 bytes at 38400 baud is 10.4 ms: 10 ticks of 1 ms, 2 of 5 ms.
        let fine = circle("").unwrap();
        assert_eq!((fine.link.sip_wire_ticks, fine.link.sip_ticks), (10, 100));
        let coarse = circle("[sim]\ndt = 0.005\nrigid_body_dt = 0.005\n").unwrap();
        assert_eq!((coarse.link.sip_wire_ticks, coarse.link.sip_ticks), (2, 20));
        let slow = circle("[link]\nbaud = 9600\n").unwrap();
        assert_eq!(slow.link.sip_wire_ticks, 42);
        // The host's reply must leave within its cycle.
        let err = circle("[link]\njitter_s = 0.11\n").unwrap_err().to_string();
        assert!(
            err.contains("link.host_compute_s") && err.contains("within its cycle"),
            "{err}"
        );
        // A timer's phase lies within a SIP cycle, its drift within a quartz's reach.
        let err = circle("[link]\nmode = \"timer\"\ntimer_phase_s = 0.2\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("link.timer_phase_s"), "{err}");
        let err = circle("[link]\nmode = \"timer\"\ntimer_drift_ppm = -50000.0\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("link.timer_drift_ppm"), "{err}");
        // A chained SIP cycle a hair off To is refused, not rounded onto it.
        let err = circle("[link]\nsip_cycle_s = 0.1004\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("link.sip_cycle_s"), "{err}");
    }

    #[test]
    fn a_chained_link_must_run_at_the_control_period() {
        let circle = physics_circle;
        let err = circle("[link]\nsip_cycle_s = 0.05\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("link.sip_cycle_s") && err.contains("tracker.to") && err.contains("timer"),
            "{err}"
        );
        // Timer mode takes any SIP cycle; chained follows To.
        let timer = circle("[link]\nmode = \"timer\"\nsip_cycle_s = 0.05\n").unwrap();
        assert_eq!(timer.link.sip_ticks, 50);
        let err = circle("[link]\nbaud = 1200\n").unwrap_err().to_string();
        assert!(err.contains("link.baud"), "{err}");
        // The kinematic plant is the ideal robot: no link at all.
        let text = std::fs::read_to_string("worlds/circle.toml").unwrap();
        let ideal = parse("circle", "<test>", &text).unwrap();
        assert_eq!(ideal.link.mode, LinkMode::Ideal);
    }

    #[test]
    fn resolved_toml_round_trips() {
        let world = load("circle").unwrap();
        let again = parse("circle", "<resolved>", &world.to_toml()).unwrap();
        assert_eq!(again.reference, world.reference);
        assert_eq!(again.gains, world.gains);
    }
}
