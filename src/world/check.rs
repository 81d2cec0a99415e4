//! From a world file to a checked [`World`]: each component checks its own spec (placed
//! under its table), and here is what involves several: periods against the tick, names
//! against the registry, a plant's capabilities deciding its link and servo, the
//! avoider against the laser, the start against the walls.

use super::file::{self, WorldFile};
use super::geometry;
use super::limits;
use super::{Loader, Names, World};
use crate::names::{PlantName, TrackerName};
use crate::plant::{servo_stability, PlantCapabilities};
use crate::pose::Pose;
use crate::robot::DynamicsSpec;
use crate::scene::Obstacle;
use crate::sensors::SensorContext;
use crate::spec::check::{coordinate, finite, positive, SpecError};
use crate::spec::link::Link;
use crate::spec::ticks::ticks_of;
use std::path::Path;

/// Checks `file` into the world `name`, reading names through `loader`'s registry;
/// relative paths of the world are taken from `base`.
pub(super) fn world(
    name: &str,
    mut file: WorldFile,
    loader: &Loader,
    base: &Path,
) -> Result<World, SpecError> {
    let duration = positive("duration", file.duration)?;
    let s = file.start;
    let start = Pose::new(
        coordinate("start.x", s.x)?,
        coordinate("start.y", s.y)?,
        finite("start.theta", s.theta)?,
    );
    let reference = file.reference.resolve().map_err(|e| e.under("reference"))?;
    let dt = positive("sim.dt", file.sim.dt)?;
    let to = positive("tracker.to", file.tracker.to)?;
    limits::check_periods(duration, dt, to)?;
    ticks_of("tracker.to", to, dt)?;
    let paper_gains = file.tracker.paper_gains();
    paper_gains.check().map_err(|e| e.under("tracker"))?;
    tracker_tables(&mut file, loader)?;
    controllers(&mut file, loader, base)?;
    known_tracker(&file.tracker.kind, "tracker.kind", &file, loader)?;
    file.criteria.check().map_err(|e| e.under("criteria"))?;
    file.metrics.check().map_err(|e| e.under("metrics"))?;
    let rigid_body_ticks = rigid_body_ticks(&file, dt)?;
    file.robot.check().map_err(|e| e.under("robot"))?;
    file.dynamics.check().map_err(|e| e.under("dynamics"))?;
    let capabilities = capabilities(&file.plant.kind, "plant.kind", loader)?;
    let pid_ticks = servo_ticks(&file.dynamics, dt, capabilities.has_servo)?;
    if capabilities.has_servo {
        servo_stability::check(&file.robot, &file.dynamics, dt)?;
    }
    // Checked on every plant, so a world's [link] is good whichever plant runs it.
    let resolved_link = file.link.resolve(to, dt).map_err(|e| e.under("link"))?;
    let link = if capabilities.has_link {
        resolved_link
    } else {
        Link::ideal(dt)
    };
    file.identified
        .check(file.dynamics.trans_vel_max_m_s)
        .map_err(|e| e.under("identified"))?;
    let obstacles = obstacles(&file)?;
    let laser = file.laser;
    let laser_ticks = match &laser {
        Some(l) => {
            l.check().map_err(|e| e.under("laser"))?;
            l.period_ticks(dt).map_err(|e| e.under("laser"))?
        }
        None => 0,
    };
    limits::check_scene(duration, laser.as_ref(), obstacles.len())?;
    if let Some(a) = &file.avoid {
        a.check().map_err(|e| e.under("avoid"))?;
        if laser.is_none() {
            return Err(SpecError::new("avoid", "the avoider needs a [laser]"));
        }
    }
    sensors(&mut file, loader, dt)?;
    suite(&file, loader)?;
    if let Some(hit) = geometry::first_overlap(&file.robot, start, &obstacles) {
        return Err(SpecError::new(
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
        tracker: file.tracker.kind.clone(),
        paper_gains,
        to,
        plant: file.plant.kind.clone(),
        capabilities,
        pose_source: file.tracker.pose_source,
        robot: file.robot,
        dynamics: file.dynamics,
        obstacles,
        dt,
        rigid_body_ticks,
        pid_ticks,
        link,
        identified: file.identified,
        laser,
        laser_ticks,
        avoid: file.avoid,
        duration,
        seed: file.seed,
        criteria: file.criteria,
        settle: file.metrics,
        file,
        registry: loader.registry().clone(),
        names: loader.names,
        base_dir: base.to_owned(),
    })
}

/// Every tracker's table read and checked through its entry, every default filled in:
/// the resolved world holds every registered tracker's settings, so that a sweep may
/// switch the tracker without touching the file.
fn tracker_tables(file: &mut WorldFile, loader: &Loader) -> Result<(), SpecError> {
    let registry = loader.registry();
    let tables = std::mem::take(&mut file.tracker.tables);
    for (key, table) in tables {
        let entry = TrackerName::new(key.as_str())
            .ok()
            .and_then(|name| registry.tracker(&name));
        let resolved = match entry.and_then(|e| e.resolve_value(table.clone())) {
            Some(r) => {
                r.map_err(|e| SpecError::new("", e.to_string()).under(&format!("tracker.{key}")))?
            }
            None if loader.names == Names::Open => table,
            None => {
                return Err(SpecError::new(
                    format!("tracker.{key}"),
                    format!("unknown field `{key}`: not a tracker with a table of its own"),
                ))
            }
        };
        file.tracker.tables.insert(key, resolved);
    }
    for entry in registry.trackers() {
        if let Some(default) = entry.default_settings() {
            file.tracker
                .tables
                .entry(entry.name().to_string())
                .or_insert(default);
        }
    }
    Ok(())
}

/// Each controller checked (its name free, its spec good) and resolved: the directory it
/// runs in and the digest of what it runs.
fn controllers(file: &mut WorldFile, loader: &Loader, base: &Path) -> Result<(), SpecError> {
    for (name, spec) in file.controllers.iter_mut() {
        let field = format!("controllers.{name}");
        controller_name(name, loader.registry()).map_err(|e| e.under(&field))?;
        spec.check().map_err(|e| e.under(&field))?;
        // A world read to be run is digested afresh (a digest copied from a log's world
        // must not vouch for a changed file); a log's world keeps the one it ran with.
        if spec.digest.is_none() || loader.names == Names::Registered {
            *spec = spec.clone().resolved(base);
        }
    }
    Ok(())
}

/// A controller's name: a tracker name the registry does not have.
pub(super) fn controller_name(
    name: &str,
    registry: &crate::registry::Registry,
) -> Result<(), SpecError> {
    let tracker = TrackerName::new(name).map_err(|e| SpecError::new("", e.to_string()))?;
    if crate::control::SAMPLE_FIELDS.contains(&name) {
        return Err(SpecError::new(
            "",
            format!(
                "`{name}` is a field of /control's samples, where the controller's \
                 quantities are logged under its name: name the controller otherwise"
            ),
        ));
    }
    if registry.tracker(&tracker).is_some() {
        return Err(SpecError::new(
            "",
            format!("`{name}` is a tracker of tracksim's: name the controller otherwise"),
        ));
    }
    Ok(())
}

fn known_tracker(
    name: &TrackerName,
    field: &str,
    file: &WorldFile,
    loader: &Loader,
) -> Result<(), SpecError> {
    if file.controllers.contains_key(name.as_str()) {
        return Ok(());
    }
    match loader.registry().find_tracker(name) {
        Ok(_) => Ok(()),
        Err(_) if loader.names == Names::Open => Ok(()),
        Err(e) => Err(SpecError::new(field, e.to_string())),
    }
}

/// What the plant can do: the registry's word, or for a log's plant it does not have, a
/// robot's (the most it could be).
fn capabilities(
    name: &PlantName,
    field: &str,
    loader: &Loader,
) -> Result<PlantCapabilities, SpecError> {
    match loader.registry().find_plant(name) {
        Ok(entry) => Ok(entry.capabilities()),
        Err(_) if loader.names == Names::Open => Ok(PlantCapabilities::ROBOT),
        Err(e) => Err(SpecError::new(field, e.to_string())),
    }
}

/// `[check]`'s plants and trackers are names of the registry.
fn suite(file: &WorldFile, loader: &Loader) -> Result<(), SpecError> {
    let check = &file.check;
    for (i, plant) in check.plants.iter().enumerate() {
        capabilities(plant, &format!("check.plants[{i}]"), loader)?;
    }
    for (i, tracker) in check.trackers.iter().enumerate() {
        known_tracker(tracker, &format!("check.trackers[{i}]"), file, loader)?;
    }
    Ok(())
}

/// Each `[sensors.NAME]` read and checked through its entry, defaults filled in.
fn sensors(file: &mut WorldFile, loader: &Loader, dt: f64) -> Result<(), SpecError> {
    let registry = loader.registry().clone();
    let context = SensorContext {
        dt,
        seed: file.seed,
        robot: &file.robot,
    };
    let mut resolved = std::collections::BTreeMap::new();
    for (key, table) in &file.sensors {
        let under = |e: SpecError| e.under(&format!("sensors.{key}"));
        let Some(entry) = registry.sensor(key) else {
            if loader.names == Names::Open {
                resolved.insert(key.clone(), table.clone());
                continue;
            }
            let known: Vec<String> = registry
                .sensor_names()
                .iter()
                .map(|n| n.to_string())
                .collect();
            return Err(SpecError::new(
                format!("sensors.{key}"),
                format!("unknown sensor `{key}` (known: {})", known.join(", ")),
            ));
        };
        let table = entry
            .resolve_value(table.clone())
            .map_err(|e| under(SpecError::new("", e.to_string())))?;
        entry.check(&table, &context).map_err(under)?;
        resolved.insert(key.clone(), table);
    }
    file.sensors = resolved;
    Ok(())
}

fn rigid_body_ticks(file: &WorldFile, dt: f64) -> Result<u64, SpecError> {
    let rigid_body_dt = positive("sim.rigid_body_dt", file.sim.rigid_body_dt)?;
    ticks_of("sim.rigid_body_dt", rigid_body_dt, dt).map_err(|e| {
        if rigid_body_dt == file::default_rigid_body_dt() {
            blame_dt("sim.rigid_body_dt", rigid_body_dt, dt)
        } else {
            e
        }
    })
}

/// Ticks per servo cycle. A period the world sets is checked on every plant (a world is
/// good whichever plant runs it); the default, which the user never wrote, only where
/// there is a servo.
fn servo_ticks(d: &DynamicsSpec, dt: f64, has_servo: bool) -> Result<u64, SpecError> {
    let period = d.pid_period_s;
    let default = period == DynamicsSpec::default().pid_period_s;
    match ticks_of("dynamics.pid_period_s", period, dt) {
        Ok(n) => Ok(n),
        Err(_) if default && !has_servo => Ok(((period / dt).round() as u64).max(1)),
        Err(_) if default => Err(blame_dt("dynamics.pid_period_s", period, dt)),
        Err(e) => Err(e),
    }
}

/// A `sim.dt` that does not divide a default period: the error names `sim.dt`, the value
/// the user wrote, rather than the default they never saw.
fn blame_dt(field: &str, period: f64, dt: f64) -> SpecError {
    SpecError::new(
        "sim.dt",
        format!("must divide {field} ({period} s, the default), got {dt}"),
    )
}

/// Walls, then the map's rectangles, then boxes, each checked under its own entry.
fn obstacles(file: &WorldFile) -> Result<Vec<Obstacle>, SpecError> {
    let mut out = Vec::with_capacity(file.walls.len() + file.boxes.len());
    for (i, w) in file.walls.iter().enumerate() {
        w.check().map_err(|e| e.under(&format!("walls[{i}]")))?;
        out.push(w.obstacle(i));
    }
    if let Some(loaded) = file.map.as_ref().and_then(|m| m.loaded.as_ref()) {
        out.extend(loaded.obstacles().map_err(|e| e.under("map"))?);
    }
    for (i, b) in file.boxes.iter().enumerate() {
        b.check().map_err(|e| e.under(&format!("boxes[{i}]")))?;
        out.push(b.obstacle(i));
    }
    Ok(out)
}
