//! How tracksim generates a JSON Schema from a type: draft 2020-12, by schemars, with
//! each doc comment as the field's description.

use serde_json::Value;

/// The schema of `T`, as every schema of tracksim is generated ([`generator`]).
pub fn of<T: schemars::JsonSchema>() -> Value {
    generator().into_root_schema_for::<T>().to_value()
}

/// The generator of every schema: draft 2020-12, with the doc comments that become
/// descriptions read as text rather than rustdoc (`e\[n\]`, escaped so that rustdoc
/// does not take `[n]` for a link, is `e[n]` in a schema).
pub fn generator() -> schemars::SchemaGenerator {
    schemars::generate::SchemaSettings::draft2020_12()
        .with_transform(unescape_descriptions)
        .into_generator()
}

fn unescape_descriptions(schema: &mut schemars::Schema) {
    if let Some(Value::String(text)) = schema.get_mut("description") {
        *text = text.replace("\\[", "[").replace("\\]", "]");
    }
    schemars::transform::transform_subschemas(&mut unescape_descriptions, schema);
}
