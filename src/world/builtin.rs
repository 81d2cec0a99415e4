//! Worlds compiled into the binary. Each is also a file in `worlds/`, so users can copy
//! one and change it; a test checks the two never drift apart.

/// (name, TOML text).
pub const BUILTINS: &[(&str, &str)] = &[
    ("lab", include_str!("../../worlds/lab.toml")),
    ("corridor", include_str!("../../worlds/corridor.toml")),
    ("closed_room", include_str!("../../worlds/closed_room.toml")),
    ("line", include_str!("../../worlds/line.toml")),
    ("circle", include_str!("../../worlds/circle.toml")),
    ("positioning", include_str!("../../worlds/positioning.toml")),
    ("waypoints", include_str!("../../worlds/waypoints.toml")),
];

/// The world `cargo run --release` runs when given none.
pub const DEFAULT_WORLD: &str = "lab";

/// The TOML text of the built-in world `name`, if there is one.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The built-in worlds' names, in [`BUILTINS`] order.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTINS.iter().map(|(n, _)| *n).collect()
}
