//! The numbers each rule set uses. Values the rules leave to the referee's judgement
//! (how long is "no progress") follow the Soccer Simulation league's automatic referee.

use crate::data::scenario::SoccerRuleSet;

/// What the referee calls and after how long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuleParams {
    /// Out of bounds is called at all (not in Entry 1 v 1).
    pub out_of_bounds: bool,
    /// Seconds a robot stays off after out of bounds (the clock runs).
    pub out_secs: f32,
    /// Seconds without clear ball movement before lack of progress (sim league: 10).
    pub lack_of_progress_secs: f32,
    /// The ball must leave a circle of this radius to count as moving, in cm.
    pub progress_radius_cm: f32,
    /// Seconds a robot may stand still before it is called damaged (sim league: 15).
    pub immobile_secs: f32,
    /// A robot must leave a circle of this radius to count as moving, in cm.
    pub immobile_radius_cm: f32,
    /// Seconds a damaged robot stays off at least (it also waits for the next kick-off).
    pub damaged_secs: f32,
    /// Multiple defence is called (two robots of a team in their own penalty area).
    pub multiple_defence: bool,
    /// The final score is trimmed to at most this goal difference (play goes on).
    pub goal_difference_cap: u32,
    /// Largest robot: it must fit a cylinder of this diameter, in cm (`None`: no limit).
    pub max_diameter_cm: Option<f32>,
    /// Heaviest robot, in grams (`None`: no limit).
    pub max_mass_g: Option<f32>,
    /// Longest a robot may stay (partly) in a penalty area, in seconds (the Simulation league's 15 s; `None`: no
    /// limit).
    pub penalty_area_max_secs: Option<f32>,
}

impl RuleParams {
    /// The numbers of a rule set.
    pub fn of(rules: SoccerRuleSet) -> Self {
        let standard = Self {
            out_of_bounds: true,
            out_secs: 60.0,
            lack_of_progress_secs: 10.0,
            progress_radius_cm: 5.0,
            immobile_secs: 15.0,
            immobile_radius_cm: 2.0,
            damaged_secs: 60.0,
            multiple_defence: true,
            goal_difference_cap: 10,
            max_diameter_cm: Some(22.0),
            max_mass_g: Some(1400.0),
            penalty_area_max_secs: None,
        };
        match rules {
            SoccerRuleSet::Lightweight2v2 => standard,
            SoccerRuleSet::Open2v2 => Self { max_diameter_cm: Some(18.0), max_mass_g: Some(2200.0), ..standard },
            // The Entry rules' robot limits are not in RCJ.md: Lightweight's are used (unverified).
            SoccerRuleSet::Entry1v1 => Self { out_of_bounds: false, multiple_defence: false, ..standard },
            // rcj-soccersim respawns robots rather than sending them off for a minute, limits the time in a
            // penalty area, and has no kit limits.
            SoccerRuleSet::Simulation => Self {
                out_secs: 5.0,
                damaged_secs: 5.0,
                max_diameter_cm: None,
                max_mass_g: None,
                penalty_area_max_secs: Some(15.0),
                ..standard
            },
        }
    }
}

impl RuleParams {
    /// The inspection before kick-off: what is wrong with a kit under these rules, if anything.
    pub fn inspect(&self, kit: &crate::data::kit::RobotKit) -> Option<String> {
        let diameter = kit.body.enclosing_diameter_cm();
        if let Some(max) = self.max_diameter_cm
            && diameter > max + 1e-3
        {
            return Some(format!("kit '{}' needs a {diameter:.1} cm cylinder; these rules allow {max} cm", kit.name));
        }
        if let Some(max) = self.max_mass_g
            && kit.mass_g > max
        {
            return Some(format!("kit '{}' weighs {} g; these rules allow {max} g", kit.name, kit.mass_g));
        }
        None
    }
}
