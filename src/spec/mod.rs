//! What a world file sets, as plain data that nothing below depends on: the world
//! (`world/`) reads these, the plants and the loop use them. Kept apart so that the
//! world does not depend on the plants that depend on it.

/// Fixed-size arrays read exactly (serde would drop extra elements).
pub mod exact;
pub mod identified;
pub mod link;
