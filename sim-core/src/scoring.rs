//! Scorers: watch the world each tick and turn what they see into the run's score.

use serde_json::{Value, json};

use crate::dance::DanceJudge;
use crate::data::scenario::{Scenario, Scoring};
use crate::events::{Event, EventKind};
use crate::floor::FloorMap;
use crate::geometry::{Vec2, wrap_pi};
use crate::rescue::judge::RescueJudge;
use crate::soccer::Referee;
use crate::sumo::SumoJudge;

/// Rounds to one decimal for the score object.
fn r1(value: f64) -> f64 {
    (value * 10.0).round() / 10.0
}
use crate::robot::Robot;

/// Per-robot line-following tally.
#[derive(Clone, Debug, Default)]
pub(crate) struct LineTally {
    ticks_on_line: u64,
    last_angle: Option<f32>,
    /// Total angle swept around the lap centre, in radians (counter-clockwise positive).
    swept_rad: f64,
    laps: u32,
}

/// The scorer chosen by the scenario.
#[derive(Clone, Debug)]
pub(crate) enum Scorer {
    Free,
    LineFollow {
        within_cm: f32,
        center: Vec2,
        tallies: Vec<LineTally>,
    },
    /// Soccer: the referee keeps the score.
    Soccer(Box<Referee>),
    /// Rescue Line: the referee follows the robot along the course.
    Rescue(Box<RescueJudge>),
    /// Line sumo: who holds the circle.
    Sumo(Box<SumoJudge>),
    /// Dance: beats, moves and feedback.
    Dance(Box<DanceJudge>),
}

impl Scorer {
    pub(crate) fn new(scenario: &Scenario, tick_us: u64) -> Self {
        let robot_count = scenario.robots.len();
        match &scenario.scoring {
            Scoring::Soccer { rules, half_secs, .. } => match Referee::new(scenario, *rules, *half_secs, tick_us) {
                Some(referee) => Self::Soccer(Box::new(referee)),
                // Loading checks soccer scenarios (field, team slots); an unchecked one just goes unrefereed.
                None => Self::Free,
            },
            Scoring::RescueLine { no_progress_secs, skip_after_three } => {
                let judge = scenario
                    .arena
                    .rescue
                    .as_deref()
                    .and_then(|course| RescueJudge::new(course, *no_progress_secs, *skip_after_three, tick_us));
                // Loading checks that the arena is a course with a path; an unchecked one goes unscored.
                judge.map_or(Self::Free, |judge| Self::Rescue(Box::new(judge)))
            }
            Scoring::LineSumo { circle_center, circle_radius_cm } => Self::Sumo(Box::new(SumoJudge::new(
                *circle_center,
                *circle_radius_cm,
                scenario.robots.iter().map(|r| r.slot.clone()).collect(),
                tick_us as f64 / 1e6,
            ))),
            Scoring::Dance { music, stage_cm, beat_tolerance_ms } => Self::Dance(Box::new(DanceJudge::new(
                music.clone(),
                *stage_cm,
                *beat_tolerance_ms,
                scenario.robots.iter().map(|r| r.slot.clone()).collect(),
                tick_us as f64 / 1e6,
            ))),
            Scoring::Free => Self::Free,
            Scoring::LineFollow { on_line_within_cm, lap_center } => Self::LineFollow {
                within_cm: *on_line_within_cm,
                center: Vec2::new(lap_center[0], lap_center[1]),
                tallies: vec![LineTally::default(); robot_count],
            },
        }
    }

    /// Looks at robot `index` at the end of a tick.
    pub(crate) fn observe(
        &mut self,
        robot: &Robot,
        index: usize,
        position_cm: Vec2,
        floor: &FloorMap,
        t_secs: f64,
        events: &mut Vec<Event>,
    ) {
        let Self::LineFollow { within_cm, center, tallies } = self else {
            return;
        };
        let Some(tally) = tallies.get_mut(index) else {
            return;
        };
        if floor.distance_to_black_line(position_cm) <= *within_cm {
            tally.ticks_on_line += 1;
        }
        let angle = (position_cm - *center).angle();
        if let Some(last) = tally.last_angle {
            tally.swept_rad += f64::from(wrap_pi(angle - last));
        }
        tally.last_angle = Some(angle);
        let laps = (tally.swept_rad.abs() / std::f64::consts::TAU) as u32;
        if laps > tally.laps {
            tally.laps = laps;
            events.push(Event { t_secs, kind: EventKind::Lap { slot: robot.slot.clone(), laps } });
        }
    }

    /// The score object, given how many ticks ran.
    pub(crate) fn score(&self, robots: &[Robot], ticks: u64) -> Value {
        match self {
            Self::Soccer(referee) => referee.score(),
            Self::Rescue(judge) => judge.score(),
            Self::Sumo(judge) => judge.score(),
            Self::Dance(judge) => judge.score(),
            Self::Free => Value::Object(
                robots
                    .iter()
                    .map(|r| (r.slot.clone(), json!({ "distance_travelled_cm": r1(r.distance_travelled_cm) })))
                    .collect(),
            ),
            Self::LineFollow { tallies, .. } => {
                let per_robot: serde_json::Map<String, Value> = robots
                    .iter()
                    .zip(tallies)
                    .map(|(robot, tally)| {
                        let pct = if ticks == 0 { 0.0 } else { 100.0 * tally.ticks_on_line as f64 / ticks as f64 };
                        let laps_exact = tally.swept_rad.abs() / std::f64::consts::TAU;
                        (
                            robot.slot.clone(),
                            json!({
                                "on_line_pct": r1(pct),
                                "laps": tally.laps,
                                "lap_progress": (laps_exact * 100.0).round() / 100.0,
                                "distance_travelled_cm": r1(robot.distance_travelled_cm),
                            }),
                        )
                    })
                    .collect();
                Value::Object(per_robot)
            }
        }
    }
}
