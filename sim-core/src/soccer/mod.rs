//! The soccer referee: watches the match every tick and calls what a human RCJ
//! referee would (`../shared/RCJ.md`, Soccer). One module per rule, each with
//! its own tests on a constructed situation; [`Referee::judge`] runs them in a
//! fixed order so the same match always gets the same calls.

mod area_timer;
mod ball_out;
mod damaged;
mod goal;
mod halves;
mod inspection;
mod kickoff;
mod lack_of_progress;
mod multiple_defence;
mod out_of_bounds;
mod path_progress;
mod penalty_stay;
mod pitch;
mod pushing;
mod rules;
#[cfg(test)]
mod sim_tests;
#[cfg(test)]
mod tests;

use area_timer::AreaTimer;
pub use inspection::{InspectionCheck, LeagueInspection, Measure, RobotLimits, inspect_everywhere};
use path_progress::PathProgress;
pub(crate) use pitch::{Pitch, Placing};
use rules::Progress;
pub use rules::RuleParams;

use crate::data::field::SoccerMarks;
use crate::data::scenario::{Scenario, SoccerRuleSet};
use crate::geometry::Vec2;
use crate::physics::BodyPose;

pub use crate::data::team::Team;

/// Why a robot is off the field, and until when. Every robot off the field comes back at a kick-off too ("Before a
/// kick-off, all damaged or out-of-bounds robots are allowed to return to the playing field immediately"), except
/// one whose program crashed, which is never again "ready and fully functional".
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Off {
    /// Tick from which it may come back on a neutral spot.
    pub back_at_tick: u64,
    /// Whether it was sent off for out of bounds (a ball it played last then scores no goal).
    pub out_of_bounds: bool,
}

/// The match so far.
#[derive(Clone, Debug)]
pub(crate) struct MatchState {
    /// 1 or 2.
    pub half: u8,
    /// Goals of yellow and blue.
    pub goals: [u32; 2],
    /// Per robot: off the field, or in play.
    pub off: Vec<Option<Off>>,
    /// The robot that touched the ball last.
    pub last_touch: Option<usize>,
    /// Where the ball was when it last moved clearly, and since which tick.
    pub ball_anchor: (Vec2, u64),
    /// Per robot: where it was when it last moved clearly, and since which tick.
    pub robot_anchor: Vec<(Vec2, u64)>,
    /// Per robot: since which tick it has been (partly) inside a penalty area.
    pub in_area_since: Vec<Option<u64>>,
    /// Per robot: until which tick it is not called out of bounds, having been pushed out by an opponent.
    pub pushed_out_until: Vec<u64>,
    /// The ball's velocity after the last tick, in cm/s (how fast it hit a wall).
    pub ball_velocity: Vec2,
    /// Play is paused because every robot of one team is damaged at a kick-off: the other team, and the tick of
    /// its next goal (one per 30 s).
    pub paused_for: Option<(Team, u64)>,
    /// Events already looked at (kicks that hit the ball are touches).
    pub events_seen: usize,
    /// The ball's path, for rules that judge progress by it (the Simulation league).
    pub ball_path: PathProgress,
    /// Each robot's path, likewise.
    pub robot_paths: Vec<PathProgress>,
    /// Each robot's penalty-area timer (the Simulation league).
    pub area_timers: Vec<AreaTimer>,
    /// Path samples taken so far (one per [`path_progress::SAMPLE_US`]).
    pub samples_taken: u64,
    /// A goal was scored: the team that kicks off, and the tick of its kick-off (the Simulation league waits 3 s).
    pub kickoff_due: Option<(Team, u64, String)>,
    /// The match is over (full time).
    pub ended: bool,
}

/// The automatic referee of one match.
#[derive(Clone, Debug)]
pub struct Referee {
    pub(crate) params: RuleParams,
    pub(crate) marks: SoccerMarks,
    pub(crate) half_ticks: u64,
    pub(crate) teams: Vec<Team>,
    /// Kick-off pose of each robot in the first half (from the scenario); mirrored in the second.
    pub(crate) home: Vec<BodyPose>,
    /// Where the ball starts at a first-half kick-off (the centre spot, or a drill's spot).
    pub(crate) ball_home: Vec2,
    /// How the ball rolls when play first starts (a drill's shot; at rest in a match). Later kick-offs put it
    /// down at rest.
    ball_start_velocity: Vec2,
    pub(crate) state: MatchState,
    /// The team that kicked off the match (the other one kicks off the second half).
    pub(crate) first_kickoff: Team,
    /// The referee's own random stream (the Simulation league's draws: first kick-off, start noise, spots).
    pub(crate) rng: crate::noise::NoiseSource,
}

impl Referee {
    /// A referee for `scenario`, whose arena must be a soccer field and whose slots name teams
    /// (checked when the scenario is loaded).
    pub(crate) fn new(scenario: &Scenario, rules: SoccerRuleSet, half_secs: f32, tick_us: u64) -> Option<Self> {
        let marks = scenario.arena.soccer.clone()?;
        let teams: Option<Vec<Team>> = scenario.robots.iter().map(|r| Team::from_slot(&r.slot)).collect();
        let home = scenario
            .robots
            .iter()
            .map(|r| BodyPose {
                position_cm: Vec2::new(r.x_cm, r.y_cm),
                angle_rad: (r.heading_deg + 90.0).to_radians(),
            })
            .collect();
        let n = scenario.robots.len();
        let params = RuleParams::of(rules);
        let path_min = |p: Progress| match p {
            Progress::Path { min_cm } => min_cm,
            Progress::Circle { .. } => 0.0,
        };
        let (ball_min, robot_min) = (path_min(params.ball_progress), path_min(params.robot_progress));
        let seed = scenario.seed;
        Some(Self {
            params,
            marks,
            half_ticks: (f64::from(half_secs) * 1e6 / tick_us as f64).round() as u64,
            teams: teams?,
            home,
            ball_home: scenario.balls.first().map_or(Vec2::default(), |b| Vec2::new(b.x_cm, b.y_cm)),
            ball_start_velocity: scenario
                .balls
                .first()
                .map_or(Vec2::default(), |b| Vec2::new(b.velocity_cm_per_s[0], b.velocity_cm_per_s[1])),
            state: MatchState {
                half: 1,
                goals: [0, 0],
                off: vec![None; n],
                last_touch: None,
                ball_anchor: (Vec2::default(), 0),
                robot_anchor: vec![(Vec2::default(), 0); n],
                in_area_since: vec![None; n],
                pushed_out_until: vec![0; n],
                ball_velocity: Vec2::default(),
                paused_for: None,
                events_seen: 0,
                ball_path: PathProgress::over_secs(params.lack_of_progress_secs, ball_min),
                robot_paths: vec![PathProgress::over_secs(params.immobile_secs, robot_min); n],
                area_timers: vec![AreaTimer::default(); n],
                samples_taken: 0,
                kickoff_due: None,
                ended: false,
            },
            first_kickoff: Team::Yellow,
            rng: crate::noise::NoiseSource::new(seed, u32::MAX),
        })
    }

    /// The score object: goals per team, the difference trimmed to the cap ("The final game score will be
    /// trimmed so that there is at most 10-goal difference"), with the goals scored when they were trimmed.
    pub(crate) fn score(&self) -> serde_json::Value {
        let [yellow, blue] = self.state.goals;
        let [y, b] = self.trimmed_goals();
        if [y, b] == [yellow, blue] {
            serde_json::json!({ "yellow": y, "blue": b })
        } else {
            serde_json::json!({ "yellow": y, "blue": b, "scored": { "yellow": yellow, "blue": blue } })
        }
    }

    /// The goals with the difference trimmed to [`RuleParams::goal_difference_cap`].
    pub(crate) fn trimmed_goals(&self) -> [u32; 2] {
        let [yellow, blue] = self.state.goals;
        let cap = self.params.goal_difference_cap;
        [yellow.min(blue.saturating_add(cap)), blue.min(yellow.saturating_add(cap))]
    }

    /// Whether the match is over before its time.
    pub(crate) fn has_ended(&self) -> bool {
        self.state.ended
    }

    /// The first kick-off, before the first tick.
    pub(crate) fn start(&mut self, pitch: &mut Pitch<'_>) {
        if self.params.random_first_kickoff {
            // rcj-soccersim: "If the team is not specified, it will be chosen randomly."
            let team = if self.rng.below(2) == 0 { Team::Yellow } else { Team::Blue };
            self.first_kickoff = team;
            let text = format!("The match starts: {} kicks off (drawn).", team.name());
            kickoff::kick_off(self, pitch, team, &text);
        } else {
            kickoff::kick_off(self, pitch, Team::Yellow, "The match starts: yellow kicks off.");
        }
        if self.ball_start_velocity != Vec2::default()
            && let Some(ball) = pitch.balls.first()
        {
            pitch.physics.set_velocity(ball.body, self.ball_start_velocity);
        }
    }

    /// Looks at the pitch after a physics step and makes every call, in a fixed order.
    pub(crate) fn judge(&mut self, pitch: &mut Pitch<'_>) {
        if self.state.ended {
            return;
        }
        if halves::judge(self, pitch) {
            return;
        }
        if kickoff::paused(self, pitch) {
            return;
        }
        if kickoff::waiting_after_goal(self, pitch) {
            return;
        }
        self.sample_paths(pitch);
        if goal::judge(self, pitch) {
            return;
        }
        ball_out::judge(self, pitch);
        out_of_bounds::bring_back(self, pitch);
        out_of_bounds::judge(self, pitch);
        pushing::judge(self, pitch);
        multiple_defence::judge(self, pitch);
        damaged::judge(self, pitch);
        lack_of_progress::judge(self, pitch);
        // After progress, as rcj-soccersim's referee checks them (its only user is the Simulation rule set).
        penalty_stay::judge(self, pitch);
        self.note_touch(pitch);
    }

    /// The robot touching the ball now, if any, becomes the last to touch it; so does one whose kicker hit the
    /// ball since the last look (a kick reaches the ball from a few cm away).
    fn note_touch(&mut self, pitch: &Pitch<'_>) {
        let kicked =
            pitch.events[self.state.events_seen.min(pitch.events.len())..].iter().rev().find_map(|e| match &e.kind {
                crate::events::EventKind::Kick { slot, hit_ball: true } => {
                    pitch.robots.iter().position(|r| &r.slot == slot).filter(|&i| self.in_play(i))
                }
                _ => None,
            });
        self.state.events_seen = pitch.events.len();
        if let Some(i) = kicked {
            self.state.last_touch = Some(i);
            return;
        }
        let touching = (0..pitch.robots.len())
            .filter(|&i| self.state.off[i].is_none())
            .map(|i| (i, pitch.ball_gap(i)))
            .filter(|(_, gap)| *gap <= 1.0)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = touching {
            self.state.last_touch = Some(i);
        }
    }

    /// Takes a path sample of the ball and every robot in play, once per [`path_progress::SAMPLE_US`] of
    /// simulated time (only rules that judge progress by path use them).
    fn sample_paths(&mut self, pitch: &Pitch<'_>) {
        let due = pitch.tick * pitch.tick_us / path_progress::SAMPLE_US;
        if due <= self.state.samples_taken {
            return;
        }
        self.state.samples_taken = due;
        if let Some((ball, _)) = pitch.ball() {
            self.state.ball_path.track(ball);
        }
        for i in 0..pitch.robots.len() {
            if self.in_play(i) {
                self.state.robot_paths[i].track(pitch.robot_pos(i));
            }
        }
    }

    /// Forgets robot `i`'s progress and penalty-area timers (it was placed somewhere).
    pub(crate) fn reset_robot_timers(&mut self, pitch: &Pitch<'_>, i: usize) {
        self.state.robot_anchor[i] = (pitch.robot_pos(i), pitch.tick);
        self.state.in_area_since[i] = None;
        self.state.robot_paths[i].reset();
        self.state.area_timers[i].reset();
    }

    /// Forgets the ball's progress (it was placed somewhere).
    pub(crate) fn reset_ball_timers(&mut self, pitch: &Pitch<'_>) {
        let ball = pitch.ball().map_or(Vec2::default(), |(b, _)| b);
        self.state.ball_anchor = (ball, pitch.tick);
        self.state.ball_path.reset();
    }

    /// Whether robot `i` is on the field.
    pub(crate) fn in_play(&self, i: usize) -> bool {
        self.state.off.get(i).is_some_and(Option::is_none)
    }
}
