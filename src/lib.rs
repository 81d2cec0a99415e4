//! tracksim: a testbed for trajectory-tracking controllers of differential-drive robots,
//! built around the linear-interpolation controller of Scaglia et al. 2010.
//!
//! One run, as data (ARCHITECTURE.md in the repository has the whole picture): a world
//! file is loaded and checked into a [`world::World`] through a [`registry::Registry`]
//! of trackers, plants and sensors by name; [`sim::Sim`] steps a [`plant::Plant`] on an
//! integer tick clock and a [`control::Tracker`] every To, the recorder
//! ([`record`]) watching; [`metrics`] and [`report`] turn the trace into the RunReport
//! that CI reads. The command line is [`cli`], a library function a user's crate can
//! call with its own registry.
//!
//! ```
//! use tracksim::prelude::*;
//!
//! // The paper's circle on the physics Pioneer, unrecorded.
//! let world = tracksim::world::load("circle")?.with_overrides(&Overrides {
//!     plant: Some(PlantName::PHYSICS),
//!     ..Overrides::default()
//! })?;
//! let outcome = run(&world)?;
//! assert_eq!(outcome.report.status, Status::Pass);
//! let max_error_mm = 1e3 * outcome.report.metrics.max_error_m.unwrap();
//! assert!(max_error_mm > 5.0 && max_error_mm < 60.0, "{max_error_mm}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod avoid;
pub mod cli;
pub mod control;
pub mod figure;
pub mod map;
pub mod metrics;
pub mod names;
pub mod output;
pub mod page;
pub mod plant;
pub mod pose;
pub mod prelude;
pub mod record;
pub mod reference;
pub mod registry;
pub mod replay;
pub mod report;
pub mod robot;
pub mod run;
pub mod scene;
pub mod schema;
pub mod sensors;
pub mod sim;
pub mod spec;
pub mod study;
pub mod world;
