//! What a user of tracksim as a library needs, in one `use tracksim::prelude::*;`: worlds
//! (loaded, built in code, checked), a run and its report, the tracker, plant and sensor
//! traits with their registry entries, and the names that pick them.

pub use crate::control::{
    Diagnostics, PoseSource, RunEnd, Tracker, TrackerContext, TrackerEntry, TrackerFault,
    TrackerInput, TrackerOutput, TrackerSettings,
};
pub use crate::names::{PlantName, SensorName, TrackerName};
pub use crate::plant::{Plant, PlantCapabilities, PlantContext, PlantEntry};
pub use crate::reference::ReferenceFile;
pub use crate::registry::Registry;
pub use crate::report::{RunReport, Status};
pub use crate::run::{run, RunError, RunOutcome};
pub use crate::sensors::{Sensor, SensorContext, SensorEntry, SensorSpec, SensorView};
pub use crate::sim::{Observer, Sim, SimError, Trace};
pub use crate::world::file::TrackerFile;
pub use crate::world::{Loader, Overrides, World, WorldError, WorldFile};
