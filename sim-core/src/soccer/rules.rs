//! The numbers each rule set uses. Values the rules leave to the referee's judgement
//! (how long is "no progress") follow the Soccer Simulation league's automatic referee.

use crate::data::scenario::SoccerRuleSet;

/// What the referee calls and after how long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuleParams {
    /// Out of bounds is called at all (not in Entry 1 v 1 nor in the Simulation league); so are the goals it
    /// disallows.
    pub out_of_bounds: bool,
    /// Seconds a robot stays off after out of bounds (the clock runs).
    pub out_secs: f32,
    /// Seconds without progress of the ball before lack of progress (sim league: 10).
    pub lack_of_progress_secs: f32,
    /// How the ball's progress is judged.
    pub ball_progress: Progress,
    /// Seconds a robot may make no progress before the referee acts (sim league: 15).
    pub immobile_secs: f32,
    /// How a robot's progress is judged.
    pub robot_progress: Progress,
    /// A robot that makes no progress: `false` damaged (RCJ: "unable to move"), `true` moved to a neutral spot
    /// and plays on (the Simulation league's lack of progress of a robot).
    pub idle_robot_respawns: bool,
    /// Seconds a damaged robot stays off at least (it also waits for the next kick-off).
    pub damaged_secs: f32,
    /// Multiple defence is called (two robots of a team in a penalty area).
    pub multiple_defence: bool,
    /// Pushing in a penalty area is called.
    pub pushing: bool,
    /// A ball that leaves the field makes the robot that moved it damaged (RCJ); otherwise it is lack of progress
    /// (the Simulation league's "ball outside").
    pub ball_out_damages: bool,
    /// The final score is trimmed to at most this goal difference (play goes on).
    pub goal_difference_cap: u32,
    /// Largest robot: it must fit a cylinder of this diameter, in cm (`None`: no limit).
    pub max_diameter_cm: Option<f32>,
    /// Heaviest robot, in grams (`None`: no limit).
    pub max_mass_g: Option<f32>,
    /// The Simulation league's limit on staying in a penalty area (`None`: no limit).
    pub penalty_area_stay: Option<AreaStay>,
    /// Seconds from a goal to the kick-off, play going on meanwhile (the Simulation league's 3; RCJ: at once).
    pub post_goal_wait_secs: f32,
    /// The first kick-off goes to a team drawn from the scenario's seed (the Simulation league); otherwise yellow.
    pub random_first_kickoff: bool,
    /// At every kick-off each robot starts up to this far (cm, in x and in y) from its kick-off position, drawn
    /// from the seed (the Simulation league's ±7.5 cm); RCJ teams place their robots exactly.
    pub start_noise_cm: f32,
    /// How a neutral spot is picked and when it counts as occupied.
    pub spots: SpotRule,
    /// A goal when the ball's centre is this far past the goal line (negative: short of it) inside the goal's
    /// width — rcj-soccersim's `is_in_*_goal` (0.5 cm short of the mouth); `None`: when the ball touches the goal's
    /// back wall (RCJ: "A goal is scored when the ball strikes or touches the back wall of the goal").
    pub goal_centre_past_line_cm: Option<f32>,
    /// At a kick-off the kicking team's last robot (its robot 3 in the Simulation league) stands this far from
    /// the centre spot on its own side, facing the goal it attacks (`None`: every robot at its kick-off position).
    pub kickoff_robot_from_centre_cm: Option<f32>,
}

/// How progress of the ball or a robot is judged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    /// It must leave a circle of this radius (cm) round where it last did.
    Circle { radius_cm: f32 },
    /// Its path over the window must be at least this long (cm): rcj-soccersim's progress checker.
    Path { min_cm: f32 },
}

/// The Simulation league's penalty-area limit, judged on the robot's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaStay {
    /// Longest stay, in seconds (15).
    pub allowed_secs: f32,
    /// A robot out of the area for longer than this starts afresh; back sooner, its first entry counts (2).
    pub reset_after_secs: f32,
}

/// How a neutral spot is picked and when it counts as occupied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotRule {
    /// For lack of progress: one of this many nearest free spots, drawn from the seed (the Simulation league's 3;
    /// RCJ: 1, the nearest).
    pub nearest_of: usize,
    /// A spot is also occupied with a robot's or the ball's centre this close, in cm (the Simulation league's 8).
    /// Either way a spot is never used where the placed robot or ball would not fit.
    pub occupied_within_cm: f32,
}

impl RuleParams {
    /// The numbers of a rule set.
    pub fn of(rules: SoccerRuleSet) -> Self {
        let standard = Self {
            out_of_bounds: true,
            out_secs: 60.0,
            lack_of_progress_secs: 10.0,
            ball_progress: Progress::Circle { radius_cm: 5.0 },
            immobile_secs: 15.0,
            robot_progress: Progress::Circle { radius_cm: 2.0 },
            idle_robot_respawns: false,
            damaged_secs: 60.0,
            multiple_defence: true,
            pushing: true,
            ball_out_damages: true,
            goal_difference_cap: 10,
            max_diameter_cm: Some(22.0),
            max_mass_g: Some(1400.0),
            penalty_area_stay: None,
            post_goal_wait_secs: 0.0,
            random_first_kickoff: false,
            start_noise_cm: 0.0,
            spots: SpotRule { nearest_of: 1, occupied_within_cm: 0.0 },
            goal_centre_past_line_cm: None,
            kickoff_robot_from_centre_cm: None,
        };
        match rules {
            SoccerRuleSet::Lightweight2v2 => standard,
            SoccerRuleSet::Open2v2 => Self { max_diameter_cm: Some(18.0), max_mass_g: Some(2200.0), ..standard },
            // The Entry rules' robot limits are not in RCJ.md: Lightweight's are used (unverified).
            SoccerRuleSet::Entry1v1 => Self { out_of_bounds: false, multiple_defence: false, ..standard },
            // RCJ 2000–2003 (the 2003 rules are the earliest found; docs/SOCCER.md): 14 cm walls all round, the
            // goals set into the end walls, a greyscale floor without lines. Nothing to go out of, no penalty area
            // to crowd or push in, a ball that cannot jump the walls. Robot limits are Lightweight's (unverified).
            SoccerRuleSet::Classic2000 => Self {
                out_of_bounds: false,
                multiple_defence: false,
                pushing: false,
                ball_out_damages: false,
                goal_difference_cap: u32::MAX,
                ..standard
            },
            // rcj-soccersim's referee (`referee/referee.py`, its constants in `rcj_soccer_referee_supervisor.py`
            // and `referee/consts.py`): no out of bounds, multiple defence, pushing or damaged robots; progress is
            // path length (0.5 m) over 10 s (ball) and 15 s (robots), a robot without it is moved to a neutral
            // spot; 15 s in a penalty area with 2 s grace; 3 s from a goal to the kick-off; a random first
            // kick-off, ±7.5 cm start noise, one of the 3 nearest free spots, occupied within 8 cm; no kit limits,
            // no trimmed score.
            SoccerRuleSet::Simulation => Self {
                out_of_bounds: false,
                ball_progress: Progress::Path { min_cm: 50.0 },
                robot_progress: Progress::Path { min_cm: 50.0 },
                idle_robot_respawns: true,
                multiple_defence: false,
                pushing: false,
                ball_out_damages: false,
                max_diameter_cm: None,
                max_mass_g: None,
                penalty_area_stay: Some(AreaStay { allowed_secs: 15.0, reset_after_secs: 2.0 }),
                post_goal_wait_secs: 3.0,
                random_first_kickoff: true,
                start_noise_cm: 7.5,
                spots: SpotRule { nearest_of: 3, occupied_within_cm: 8.0 },
                // rcj-soccersim's referee keeps the score as it is.
                goal_difference_cap: u32::MAX,
                goal_centre_past_line_cm: Some(-0.5),
                kickoff_robot_from_centre_cm: Some(10.0),
                ..standard
            },
        }
    }
}
