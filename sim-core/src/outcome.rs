//! The result of a run: score, events, console, errors, final robot states and the state hash.

use serde::{Deserialize, Serialize};

use crate::events::{ConsoleLine, Event, ProgramError};

/// Everything a run produced, as the CLI's `--json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Scenario name.
    pub scenario: String,
    /// Seed used.
    pub seed: u64,
    /// Simulated seconds that ran.
    pub sim_secs: f64,
    /// Ticks that ran.
    pub ticks: u64,
    /// Digest of the final world state (16 hex digits).
    pub state_hash: String,
    /// The scorer's result.
    pub score: serde_json::Value,
    /// Everything that happened, in time order.
    pub events: Vec<Event>,
    /// Final state of every robot.
    pub robots: Vec<RobotSummary>,
    /// Everything the programs printed.
    pub console: Vec<ConsoleLine>,
    /// Program errors (each also appears as an event).
    pub errors: Vec<ProgramError>,
}

/// A robot at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSummary {
    /// Slot name.
    pub slot: String,
    /// Kit name.
    pub kit: String,
    /// Final x in cm.
    pub x_cm: f32,
    /// Final y in cm.
    pub y_cm: f32,
    /// Final compass heading in degrees (0 = north, positive = left).
    pub heading_deg: f32,
    /// Path length in cm.
    pub distance_travelled_cm: f32,
    /// What its program did: `running`, `finished`, `error` or `none`.
    pub program: String,
    /// On the field at the end (false while a soccer referee has it off, waiting beside the field).
    pub on_field: bool,
    /// How many times it bumped into a wall or block.
    #[serde(default)]
    pub wall_hits: u32,
}

/// The score as short readable lines (`robot: on line 100.0 %, laps 1`), with units read off the key names.
pub fn describe_score(score: &serde_json::Value) -> Vec<String> {
    let mut lines = Vec::new();
    describe_into(&mut lines, "", score);
    lines
}

fn describe_into(lines: &mut Vec<String>, prefix: &str, value: &serde_json::Value) {
    let Some(map) = value.as_object() else {
        lines.push(format!("{prefix}{value}"));
        return;
    };
    let leaves: Vec<String> = map
        .iter()
        // Lists (a score breakdown) are told by the referee's calls instead.
        .filter(|(_, v)| !v.is_object() && !v.is_array())
        .map(|(key, v)| {
            let (name, unit) = [("_pct", " %"), ("_cm", " cm"), ("_secs", " s")]
                .iter()
                .find_map(|(suffix, unit)| key.strip_suffix(suffix).map(|name| (name, *unit)))
                .unwrap_or((key.as_str(), ""));
            format!("{} {v}{unit}", name.replace('_', " "))
        })
        .collect();
    if !leaves.is_empty() {
        lines.push(format!("{prefix}{}", leaves.join(", ")));
    }
    // A Rescue run's CMS record is for tools (`arena course score`, the CMS), not for reading.
    for (key, v) in map.iter().filter(|(key, v)| v.is_object() && *key != "cms_run") {
        describe_into(lines, &format!("{prefix}{key}: "), v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_read_as_sentences_with_units() {
        let score = serde_json::json!({ "robot": { "on_line_pct": 99.5, "laps": 2, "distance_travelled_cm": 10.0 } });
        assert_eq!(describe_score(&score), vec!["robot: distance travelled 10.0 cm, laps 2, on line 99.5 %"]);
    }
}
