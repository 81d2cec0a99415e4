//! The registry: every tracker, plant and sensor by name, the one place that turns a
//! name from a world file or the command line into a thing that runs.
//!
//! [`Registry::builtin`] holds what tracksim ships ([`crate::control::builtin_trackers`],
//! [`crate::plant::builtin_plants`], [`crate::sensors::builtin_sensors`]); a user's crate
//! starts from it and registers its own, and every world loaded with that registry
//! (`world::Loader`) may name them: `[tracker] kind`, `--tracker`, sweep and suite axes.
//! Names stay open: a log whose world names a tracker this registry does not have still
//! replays (its figures need no tracker), it only cannot be re-run.

use crate::control::{builtin_trackers, TrackerEntry};
use crate::names::{PlantName, SensorName, TrackerName, UnknownName};
use crate::plant::{builtin_plants, PlantCapabilities, PlantEntry};
use crate::sensors::{builtin_sensors, SensorEntry};
use std::sync::{Arc, OnceLock};

/// Trackers, plants and sensors by name, each kind in the order registered (built-ins
/// first): the order of tables, figures and completions.
#[derive(Debug, Clone)]
pub struct Registry {
    trackers: Vec<TrackerEntry>,
    plants: Vec<PlantEntry>,
    sensors: Vec<SensorEntry>,
}

/// A name registered twice.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a {what} named `{name}` is already registered")]
pub struct Duplicate {
    /// "tracker", "plant" or "sensor".
    pub what: &'static str,
    /// The name.
    pub name: String,
}

impl Registry {
    /// What tracksim ships.
    pub fn builtin() -> Self {
        Self {
            trackers: builtin_trackers(),
            plants: builtin_plants(),
            sensors: builtin_sensors(),
        }
    }

    /// The built-in registry, shared: what `world::load` uses.
    pub fn shared_builtin() -> Arc<Registry> {
        static BUILTIN: OnceLock<Arc<Registry>> = OnceLock::new();
        BUILTIN
            .get_or_init(|| Arc::new(Registry::builtin()))
            .clone()
    }

    /// Adds a tracker; its name must be new.
    pub fn register_tracker(&mut self, entry: TrackerEntry) -> Result<&mut Self, Duplicate> {
        if self.tracker(entry.name()).is_some() {
            return Err(Duplicate {
                what: "tracker",
                name: entry.name().to_string(),
            });
        }
        self.trackers.push(entry);
        Ok(self)
    }

    /// Adds a plant; its name must be new.
    pub fn register_plant(&mut self, entry: PlantEntry) -> Result<&mut Self, Duplicate> {
        if self.plant(entry.name()).is_some() {
            return Err(Duplicate {
                what: "plant",
                name: entry.name().to_string(),
            });
        }
        self.plants.push(entry);
        Ok(self)
    }

    /// Adds a sensor; its name must be new.
    pub fn register_sensor(&mut self, entry: SensorEntry) -> Result<&mut Self, Duplicate> {
        if self.sensor(entry.name().as_str()).is_some() {
            return Err(Duplicate {
                what: "sensor",
                name: entry.name().to_string(),
            });
        }
        self.sensors.push(entry);
        Ok(self)
    }

    /// The tracker named `name`, if registered.
    pub fn tracker(&self, name: &TrackerName) -> Option<&TrackerEntry> {
        self.trackers.iter().find(|e| e.name() == name)
    }

    /// The plant named `name`, if registered.
    pub fn plant(&self, name: &PlantName) -> Option<&PlantEntry> {
        self.plants.iter().find(|e| e.name() == name)
    }

    /// The sensor named `name`, if registered.
    pub fn sensor(&self, name: &str) -> Option<&SensorEntry> {
        self.sensors.iter().find(|e| e.name() == name)
    }

    /// The tracker named `name`, or an error listing the known ones.
    pub fn find_tracker(&self, name: &TrackerName) -> Result<&TrackerEntry, UnknownName> {
        self.tracker(name)
            .ok_or_else(|| UnknownName::new("tracker", name.as_str(), self.tracker_names()))
    }

    /// The plant named `name`, or an error listing the known ones.
    pub fn find_plant(&self, name: &PlantName) -> Result<&PlantEntry, UnknownName> {
        self.plant(name)
            .ok_or_else(|| UnknownName::new("plant", name.as_str(), self.plant_names()))
    }

    /// What the plant named `name` can do, if it is registered.
    pub fn capabilities(&self, name: &PlantName) -> Option<PlantCapabilities> {
        self.plant(name).map(PlantEntry::capabilities)
    }

    /// Every tracker, in order.
    pub fn trackers(&self) -> &[TrackerEntry] {
        &self.trackers
    }

    /// Every plant, in order.
    pub fn plants(&self) -> &[PlantEntry] {
        &self.plants
    }

    /// Every sensor, in order.
    pub fn sensors(&self) -> &[SensorEntry] {
        &self.sensors
    }

    /// Every tracker's name, in order.
    pub fn tracker_names(&self) -> Vec<TrackerName> {
        self.trackers.iter().map(|e| e.name().clone()).collect()
    }

    /// Every plant's name, in order.
    pub fn plant_names(&self) -> Vec<PlantName> {
        self.plants.iter().map(|e| e.name().clone()).collect()
    }

    /// Every sensor's name, in order.
    pub fn sensor_names(&self) -> Vec<SensorName> {
        self.sensors.iter().map(|e| e.name().clone()).collect()
    }

    /// Where `name` comes in the trackers' order (unknown names last).
    pub fn tracker_rank(&self, name: &TrackerName) -> usize {
        self.trackers
            .iter()
            .position(|e| e.name() == name)
            .unwrap_or(usize::MAX)
    }

    /// Where `name` comes in the plants' order (unknown names last).
    pub fn plant_rank(&self, name: &PlantName) -> usize {
        self.plants
            .iter()
            .position(|e| e.name() == name)
            .unwrap_or(usize::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtins_are_registered_once_each_in_order() {
        let r = Registry::builtin();
        let trackers: Vec<String> = r.tracker_names().iter().map(|n| n.to_string()).collect();
        assert_eq!(
            trackers,
            ["scaglia2010", "kanayama1990", "pointahead", "pure_pursuit"]
        );
        let plants: Vec<String> = r.plant_names().iter().map(|n| n.to_string()).collect();
        assert_eq!(plants, ["kinematic", "physics", "identified"]);
        let mut again = r.clone();
        let dup = again.register_tracker(crate::control::lic::entry());
        assert!(dup.is_err());
        let e = r
            .find_tracker(&TrackerName::new("nope").unwrap())
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown tracker `nope` (known: scaglia2010, kanayama1990, pointahead, pure_pursuit)"
        );
        let caps = r.capabilities(&PlantName::KINEMATIC).unwrap();
        assert!(!caps.has_link && !caps.has_dynamic_chassis);
        assert!(r.capabilities(&PlantName::PHYSICS).unwrap().has_link);
    }
}
