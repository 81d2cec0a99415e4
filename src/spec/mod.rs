//! What a world file sets, as plain data that nothing below depends on, and how each
//! piece checks itself: the world (`world/`) reads these, the plants and the loop use
//! them. Kept apart so that the world does not depend on the plants that depend on it.

pub mod check;
/// Fixed-size arrays read exactly (serde would drop extra elements).
pub mod exact;
pub mod identified;
pub mod link;
pub mod schema;
pub mod settings;
pub mod ticks;
