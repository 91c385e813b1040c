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
    /// The match ends when the goal difference reaches this.
    pub goal_difference_cap: u32,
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
        };
        match rules {
            SoccerRuleSet::Lightweight2v2 | SoccerRuleSet::Open2v2 => standard,
            SoccerRuleSet::Entry1v1 => Self { out_of_bounds: false, multiple_defence: false, ..standard },
            // rcj-soccersim respawns robots rather than sending them off for a minute.
            SoccerRuleSet::Simulation => Self { out_secs: 5.0, damaged_secs: 5.0, ..standard },
        }
    }
}
