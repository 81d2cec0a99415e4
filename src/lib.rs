//! tracksim: a testbed for trajectory-tracking controllers of differential-drive robots,
//! built around the linear-interpolation controller of Scaglia et al. 2010.
//!
//! Data flow of one run (see DESIGN.md): a world file is loaded and checked
//! ([`world`]), the loop of [`sim`] steps a [`plant`] on an integer tick clock and a
//! [`control::Tracker`] every To, and [`metrics`] and [`report`] turn the trace into the
//! RunReport that CI reads.

pub mod avoid;
pub mod control;
pub mod figure;
pub mod map;
pub mod metrics;
pub mod names;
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
