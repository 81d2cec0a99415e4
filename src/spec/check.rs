//! How a component checks its own spec: one error type, [`SpecError`], naming the field
//! that is wrong and what it must be, and the few rules every spec uses.
//!
//! Each spec checks itself beside its type (`LaserSpec::check` in `sensors/laser.rs`,
//! `AvoidSpec::check` in `avoid.rs`, …) and names its fields relative to its own table
//! (`beams`); the world loader places the error under the table it read
//! ([`SpecError::under`]: `laser.beams`) and at the field's line and column.

/// A value of a spec that failed its check: the field (dotted, relative to the spec's own
/// table) and why, in words that say what it must be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SpecError {
    /// The field, as the world file spells it: `beams`, `mount[2]`, `laser.beams`.
    pub field: String,
    /// What is wrong and what it must be.
    pub message: String,
    /// The field is the world's own (`tracker.to`), not the spec's: where a value the
    /// spec derives from another table is wrong, the error names what the user wrote.
    pub in_world: bool,
    /// Other fields of the world that the error is as much of, in order (a bound set by
    /// several values together): the loader places it at the first of `field` and these
    /// that the file writes, and names that one.
    pub also: Vec<String>,
}

impl SpecError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
            in_world: false,
            also: Vec::new(),
        }
    }

    /// The same error, as much of each of `fields` (see [`SpecError::also`]).
    pub fn or_at(self, fields: impl IntoIterator<Item = String>) -> Self {
        Self {
            also: fields.into_iter().collect(),
            ..self
        }
    }

    /// An error of the world's own `field` (`tracker.to`), which [`SpecError::under`]
    /// leaves as it is: for a spec's value that it takes from another table.
    pub fn of_world(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            in_world: true,
            ..Self::new(field, message)
        }
    }

    /// The same error seen from the table that holds the spec: `beams` under `laser` is
    /// `laser.beams`; an error of the whole spec (no field) becomes the table's.
    pub fn under(self, table: &str) -> Self {
        if self.in_world {
            return self;
        }
        let field = if self.field.is_empty() {
            table.to_string()
        } else if self.field.starts_with('[') {
            format!("{table}{}", self.field)
        } else {
            format!("{table}.{}", self.field)
        };
        Self { field, ..self }
    }
}

/// `value`, if it is a finite number.
pub fn finite(field: &str, value: f64) -> Result<f64, SpecError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SpecError::new(
            field,
            format!("must be a finite number, got {value}"),
        ))
    }
}

/// `value`, if it is finite and > 0.
pub fn positive(field: &str, value: f64) -> Result<f64, SpecError> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(SpecError::new(field, format!("must be > 0, got {value}")))
    }
}

/// `value`, if it is finite and ≥ 0.
pub fn non_negative(field: &str, value: f64) -> Result<f64, SpecError> {
    if finite(field, value)? >= 0.0 {
        Ok(value)
    } else {
        Err(SpecError::new(field, format!("must be >= 0, got {value}")))
    }
}

/// `value`, if it lies in the open interval (0, 1).
pub fn open_unit(field: &str, value: f64) -> Result<f64, SpecError> {
    if finite(field, value)? > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(SpecError::new(
            field,
            format!("must be in (0, 1), got {value}"),
        ))
    }
}

/// `value` in [lo, hi] (in `unit`), or a message that says the range and why.
pub fn within(field: &str, value: f64, (lo, hi): (f64, f64), unit: &str) -> Result<f64, SpecError> {
    finite(field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(SpecError::new(
            field,
            format!("must be in [{lo}, {hi}] {unit} to be physically meaningful, got {value}"),
        ))
    }
}

/// Every number of a spec, by field name, if each is finite and > 0: the check of a
/// tracker's gains, which are all rates, lengths and bounds. Reads the spec through
/// serde, so that a new field is checked without a new line.
pub fn all_positive<T: serde::Serialize>(spec: &T) -> Result<(), SpecError> {
    let value = serde_json::to_value(spec)
        .map_err(|e| SpecError::new("", format!("does not serialise: {e}")))?;
    let Some(fields) = value.as_object() else {
        return Ok(());
    };
    for (name, v) in fields {
        // serde_json writes a non-finite number as null: that is not a number either.
        let x = if v.is_null() {
            f64::NAN
        } else if let Some(x) = v.as_f64() {
            x
        } else {
            continue;
        };
        if !(x.is_finite() && x > 0.0) {
            return Err(SpecError::new(
                name,
                format!("must be a finite number > 0, got {x}"),
            ));
        }
    }
    Ok(())
}

/// Ranges for a robot and the things around it: from a toy to a truck, a coin to a room.
pub mod range {
    /// Robot mass, kg.
    pub const MASS_KG: (f64, f64) = (0.1, 10_000.0);
    /// Robot yaw inertia, kg·m².
    pub const INERTIA_KG_M2: (f64, f64) = (1e-4, 1e5);
    /// Body dimensions and track, m.
    pub const BODY_M: (f64, f64) = (0.01, 20.0);
    /// Wheel radius, m.
    pub const WHEEL_RADIUS_M: (f64, f64) = (0.005, 2.0);
    /// Wheel spin inertia, kg·m².
    pub const WHEEL_INERTIA_KG_M2: (f64, f64) = (0.0, 100.0);
    /// An offset on the body (centre of mass, caster, laser mount), m.
    pub const OFFSET_M: (f64, f64) = (-20.0, 20.0);
    /// Mass of a movable box, kg.
    pub const BOX_MASS_KG: (f64, f64) = (1e-3, 1e5);
    /// Box sizes, wall thickness, circle radius, m.
    pub const EXTENT_M: (f64, f64) = (1e-3, 1e4);
    /// A reference's speed, m/s.
    pub const SPEED_M_S: (f64, f64) = (1e-6, 100.0);
    /// Laser range, m.
    pub const RANGE_M: (f64, f64) = (1e-3, 1e4);
}

/// How far from the origin anything may be, m: 100 km.
pub const MAX_COORDINATE_M: f64 = 1e5;

/// A position's x or y: finite and within [`MAX_COORDINATE_M`] of the origin.
pub fn coordinate(field: &str, v: f64) -> Result<f64, SpecError> {
    within(field, v, (-MAX_COORDINATE_M, MAX_COORDINATE_M), "m")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_is_placed_under_its_table() {
        let e = SpecError::new("beams", "must be at least 2");
        assert_eq!(e.clone().under("laser").field, "laser.beams");
        assert_eq!(
            SpecError::new("[3].x", "m").under("walls").field,
            "walls[3].x"
        );
        assert_eq!(SpecError::new("", "no").under("avoid").field, "avoid");
        assert_eq!(e.to_string(), "beams: must be at least 2");
    }

    #[test]
    fn all_positive_reads_every_number() {
        #[derive(serde::Serialize)]
        struct Gains {
            a: f64,
            b: f64,
            name: &'static str,
        }
        assert!(all_positive(&Gains {
            a: 1.0,
            b: 2.0,
            name: "x"
        })
        .is_ok());
        let e = all_positive(&Gains {
            a: 1.0,
            b: 0.0,
            name: "x",
        })
        .unwrap_err();
        assert_eq!(e.field, "b");
        let e = all_positive(&Gains {
            a: f64::NAN,
            b: 1.0,
            name: "x",
        })
        .unwrap_err();
        assert_eq!(e.field, "a");
    }
}
