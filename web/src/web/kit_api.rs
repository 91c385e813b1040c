//! The kit builder's side of `WebHandle`: the built-in kits to start from, a live check of a kit being built
//! (every field's problem, the footprint, each soccer league's inspection, and the loaded scenario's own), and
//! giving a robot the kit for the next run.

use serde::Serialize;
use wasm_bindgen::prelude::*;

use super::{WebHandle, js_error, to_json};
use sim_core::data::kit::RobotKit;
use sim_core::soccer::LeagueInspection;

/// The longest kit text the page checks (a kit is a few kilobytes).
const MAX_KIT_TEXT: usize = 1 << 20;

/// What the kit builder shows about a kit.
#[derive(Serialize)]
struct KitReport {
    /// Every problem, each naming its field (`[{path, message}]`); the rest is empty while there are any.
    problems: Vec<Problem>,
    /// The kit's shape is right (it parsed): the builder can show it, problems and all.
    parsed: bool,
    /// The smallest cylinder that holds the whole robot.
    footprint: Option<sim_core::data::Footprint>,
    /// Each soccer league's inspection.
    leagues: Vec<League>,
    /// Why the loaded scenario's rules would refuse the kit, if they would.
    here: Option<String>,
}

#[derive(Serialize)]
struct Problem {
    path: String,
    message: String,
    /// The JSON's shape is wrong here (a missing field, a word for a number), not just a value out of range.
    #[serde(skip)]
    invalid: bool,
}

#[derive(Serialize)]
struct League {
    rules: &'static str,
    passes: bool,
    checks: Vec<Check>,
}

#[derive(Serialize)]
struct Check {
    measure: sim_core::soccer::Measure,
    measured: f32,
    limit: f32,
    passes: bool,
}

impl From<&sim_core::data::DataError> for Problem {
    fn from(error: &sim_core::data::DataError) -> Self {
        Self {
            path: error.path().to_owned(),
            message: error.message(),
            invalid: matches!(error, sim_core::data::DataError::Invalid { .. }),
        }
    }
}

impl From<LeagueInspection> for League {
    fn from(league: LeagueInspection) -> Self {
        Self {
            rules: league.rules.file_name(),
            passes: league.passes(),
            checks: league
                .checks
                .iter()
                .map(|c| Check { measure: c.measure, measured: c.measured, limit: c.limit, passes: c.passes() })
                .collect(),
        }
    }
}

fn parse(text: &str) -> Result<RobotKit, JsValue> {
    if text.len() > MAX_KIT_TEXT {
        return Err(js_error(format!(
            "a kit is a few kilobytes; this is {} KB: is it the right file?",
            text.len() >> 10
        )));
    }
    sim_core::data::parse_kit("kit.json", text).map_err(|e| js_error(e.to_string()))
}

#[wasm_bindgen]
impl WebHandle {
    /// The built-in kits, as JSON `[kit…]` (the kit format: `assets/schema/kit.schema.json`), to start from.
    #[wasm_bindgen(js_name = builtinKits)]
    pub fn builtin_kits(&self) -> Result<String, JsValue> {
        let kits: Result<Vec<RobotKit>, _> =
            sim_core::builtin::KITS.iter().map(|(name, _, _)| sim_core::builtin::kit(name)).collect();
        to_json(&kits.map_err(|e| js_error(e.to_string()))?)
    }

    /// The kit `slot`'s robot has now, as JSON.
    #[wasm_bindgen(js_name = kitOf)]
    pub fn kit_of(&self, slot: &str) -> Result<String, JsValue> {
        to_json(&self.session.borrow().kit_of(slot).map_err(js_error)?)
    }

    /// Checks a kit's JSON text for the kit builder: `{problems: [{path, message}], parsed, footprint: {centre_cm, diameter_cm}, leagues: [{rules,
    /// passes, checks: [{measure, measured, limit, passes}]}], here}` (`here`: why the loaded scenario's rules
    /// refuse it, or null).
    #[wasm_bindgen(js_name = checkKit)]
    pub fn check_kit(&self, text: &str) -> Result<String, JsValue> {
        let checked = if text.len() > MAX_KIT_TEXT {
            Err(vec![Problem {
                path: "(top level)".into(),
                message: "the kit is over 1 MB: is it the right file?".into(),
                invalid: true,
            }])
        } else {
            sim_core::data::check_kit("kit.json", text).map_err(|errors| errors.iter().map(Problem::from).collect())
        };
        let report = match checked {
            Ok(kit) => {
                let here = match &self.session.borrow().scenario().scoring {
                    sim_core::data::scenario::Scoring::Soccer { rules, .. } => {
                        sim_core::soccer::RuleParams::of(*rules).inspect(&kit)
                    }
                    _ => None,
                };
                KitReport {
                    problems: Vec::new(),
                    parsed: true,
                    footprint: Some(kit.footprint()),
                    leagues: sim_core::soccer::inspect_everywhere(&kit).into_iter().map(League::from).collect(),
                    here,
                }
            }
            Err(problems) => {
                let parsed = problems.iter().all(|p| !p.invalid);
                KitReport { problems, parsed, footprint: None, leagues: Vec::new(), here: None }
            }
        };
        to_json(&report)
    }

    /// Gives `slot`'s robot the kit `text` (JSON) and resets the world; refused, keeping the robot's kit, when the
    /// kit has a problem or the scenario's rules refuse it at inspection.
    #[wasm_bindgen(js_name = setKit)]
    pub fn set_kit(&self, slot: &str, text: &str) -> Result<(), JsValue> {
        let kit = parse(text)?;
        self.session.borrow_mut().set_kit(slot, kit).map_err(js_error)?;
        self.repaint();
        Ok(())
    }
}
