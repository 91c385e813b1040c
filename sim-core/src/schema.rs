//! JSON Schemas of the data formats, generated from the Rust types
//! (committed under `assets/schema/`; a test keeps them in sync).

use crate::data::kit::RobotKit;
use crate::data::scenario::Scenario;

/// JSON Schema of a scenario file.
pub fn scenario_schema() -> String {
    pretty(&schemars::schema_for!(Scenario))
}

/// JSON Schema of a Rescue Line course file.
pub fn course_schema() -> String {
    pretty(&schemars::schema_for!(crate::data::course::Course))
}

/// JSON Schema of a song file (`assets/music/*.json`).
pub fn song_schema() -> String {
    pretty(&schemars::schema_for!(crate::data::music::Song))
}

/// JSON Schema of a robot kit file.
pub fn kit_schema() -> String {
    pretty(&schemars::schema_for!(RobotKit))
}

fn pretty(schema: &schemars::Schema) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}
