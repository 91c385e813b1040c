//! The inspection before kick-off, as typed checks: what the inspector measures (the robot's footprint, its
//! mass), the league's limit, and whether the robot passes. The referee refuses a robot that fails; the kit
//! builder and `arena kits FILE.json` show every league's checks side by side.

use serde::Serialize;

use super::RuleParams;
use crate::data::kit::RobotKit;
use crate::data::scenario::SoccerRuleSet;

/// What an inspector measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// The smallest cylinder that holds the whole robot from above (chassis, wheels, sensors), in cm.
    Diameter,
    /// The robot's mass, in grams.
    Mass,
}

impl Measure {
    /// The unit its numbers are in.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Diameter => "cm",
            Self::Mass => "g",
        }
    }
}

/// One thing an inspector measures, against the league's limit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InspectionCheck {
    /// What is measured.
    pub measure: Measure,
    /// What the robot measures.
    pub measured: f32,
    /// The most the rules allow.
    pub limit: f32,
}

/// How far over a limit still counts as on it (rounding in a kit file, not a bigger robot).
const TOLERANCE: f32 = 1e-3;

impl InspectionCheck {
    /// The robot is within the limit.
    pub fn passes(&self) -> bool {
        self.measured <= self.limit + TOLERANCE
    }

    /// Why `kit_name` fails this check, as the referee says it.
    pub fn failure(&self, kit_name: &str) -> String {
        let Self { measured, limit, .. } = *self;
        match self.measure {
            Measure::Diameter => format!(
                "kit '{kit_name}' needs a {measured:.1} cm cylinder (chassis, wheels and sensors); these rules allow {limit} cm"
            ),
            Measure::Mass => format!("kit '{kit_name}' weighs {measured} g; these rules allow {limit} g"),
        }
    }
}

/// The limits an inspector checks a robot against (`None`: no limit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotLimits {
    /// The robot must fit a cylinder of this diameter (chassis, wheels and sensors), in cm.
    pub max_diameter_cm: Option<f32>,
    /// The heaviest robot, in grams.
    pub max_mass_g: Option<f32>,
}

impl RobotLimits {
    /// Everything measured of `kit` against these limits.
    pub fn inspection(&self, kit: &RobotKit) -> Vec<InspectionCheck> {
        let diameter = self.max_diameter_cm.map(|limit| InspectionCheck {
            measure: Measure::Diameter,
            measured: kit.footprint_diameter_cm(),
            limit,
        });
        let mass = self.max_mass_g.map(|limit| InspectionCheck { measure: Measure::Mass, measured: kit.mass_g, limit });
        diameter.into_iter().chain(mass).collect()
    }

    /// Why `kit` is refused under these limits, if it is.
    pub fn inspect(&self, kit: &RobotKit) -> Option<String> {
        self.inspection(kit).into_iter().find(|check| !check.passes()).map(|check| check.failure(&kit.name))
    }
}

impl RuleParams {
    /// The robot limits of these rules.
    pub fn limits(&self) -> RobotLimits {
        RobotLimits { max_diameter_cm: self.max_diameter_cm, max_mass_g: self.max_mass_g }
    }

    /// Everything these rules measure of `kit` at inspection (nothing for rules without robot limits).
    pub fn inspection(&self, kit: &RobotKit) -> Vec<InspectionCheck> {
        self.limits().inspection(kit)
    }

    /// The inspection before kick-off: why `kit` is refused under these rules, if it is.
    pub fn inspect(&self, kit: &RobotKit) -> Option<String> {
        self.limits().inspect(kit)
    }
}

/// One league's inspection of a kit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeagueInspection {
    /// The rule set.
    pub rules: SoccerRuleSet,
    /// What it measures (empty: no robot limits).
    pub checks: Vec<InspectionCheck>,
}

impl LeagueInspection {
    /// The kit passes every check.
    pub fn passes(&self) -> bool {
        self.checks.iter().all(InspectionCheck::passes)
    }
}

/// `kit` at every soccer league's inspection, in [`SoccerRuleSet::ALL`]'s order.
pub fn inspect_everywhere(kit: &RobotKit) -> Vec<LeagueInspection> {
    SoccerRuleSet::ALL
        .iter()
        .map(|&rules| LeagueInspection { rules, checks: RuleParams::of(rules).inspection(kit) })
        .collect()
}
