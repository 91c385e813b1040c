//! How a two-robot soccer team shares the work, read from a match: each robot shows its role with its LED (one
//! colour attacking, another guarding the goal), and the recorded frames say whether the guard is really at the
//! goal and, at each swap, whether the robot taking over the attack was the nearer to the ball — a swap for a
//! reason — or not (a swap on a timer, say). What a `roles` check judges.

use sim_core::data::scenario::Scoring;
use sim_core::data::team::Team;
use sim_core::events::EventKind;
use sim_core::{Outcome, World};

/// What a `roles` check asks for over its matches (see [`crate::check::CheckKind::Roles`]).
pub struct RoleTargets {
    /// The opponent in every slot of the other team, e.g. `bot:level2`.
    pub opponent: String,
    /// How many matches.
    pub seeds: u32,
    /// The LED colour of the attacking robot.
    pub attack_led: String,
    /// The LED colour of the robot guarding the goal.
    pub guard_led: String,
    /// The guard is this near the middle of its own goal line (cm).
    pub guard_cm: f32,
    /// Percent of the time the goal is guarded, at least.
    pub min_guarded_pct: f32,
    /// Swaps over all matches, at least.
    pub min_swaps: u32,
    /// Percent of the swaps for a reason, at least.
    pub min_sensible_pct: f32,
}

/// After a swap the new guard has this long (frames, 3 s) to get back to the goal.
const WAY_BACK_FRAMES: usize = 300;

/// A swap counts once the new roles have held this many frames (half a second).
const HOLD_FRAMES: usize = 50;

/// The first second is the robots' own: time to look around and agree.
const SETTLE_FRAMES: usize = 100;

/// Counts over one match or several.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RoleStats {
    /// Frames judged (both robots on the field, after the first second).
    pub frames: u64,
    /// Of those, frames with one robot showing the attack colour and the other the guard colour.
    pub shown: u64,
    /// Of those, frames with one robot showing the attack colour, the other the guard colour, and the guard
    /// within the guard distance of its goal (or on its way back after a swap).
    pub guarded: u64,
    /// Times the two traded colours and kept them for half a second.
    pub swaps: u32,
    /// Of those, swaps where the robot taking over the attack was the nearer to the ball.
    pub sensible: u32,
}

impl RoleStats {
    /// Percent of the frames with the goal guarded.
    pub fn guarded_pct(&self) -> f64 {
        if self.frames == 0 { 0.0 } else { 100.0 * self.guarded as f64 / self.frames as f64 }
    }

    /// Percent of the swaps that were for a reason (0 without swaps).
    pub fn sensible_pct(&self) -> f64 {
        if self.swaps == 0 { 0.0 } else { 100.0 * f64::from(self.sensible) / f64::from(self.swaps) }
    }

    /// Adds another match's counts.
    pub fn add(&mut self, other: &Self) {
        self.frames += other.frames;
        self.shown += other.shown;
        self.guarded += other.guarded;
        self.swaps += other.swaps;
        self.sensible += other.sensible;
    }
}

/// The counts of one match (`world` run to its `outcome`) for `team` (e.g. `yellow`), which must have two robots.
pub fn role_stats(world: &World, outcome: &Outcome, team: &str, targets: &RoleTargets) -> Result<RoleStats, String> {
    let scenario = world.scenario();
    let ours: Vec<usize> =
        scenario.robots.iter().enumerate().filter(|(_, r)| r.slot.starts_with(team)).map(|(i, _)| i).collect();
    let [first, second] = ours[..] else {
        return Err(format!("a roles check needs a team of two robots, and {team} has {}", ours.len()));
    };
    let Some(marks) = &scenario.arena.soccer else { return Err("a roles check needs a soccer field".to_owned()) };
    let Some(side) = Team::from_slot(team) else { return Err(format!("'{team}' is no soccer team")) };
    if scenario.balls.is_empty() {
        return Err("a roles check needs a ball".to_owned());
    }
    let slots = [scenario.robots[first].slot.as_str(), scenario.robots[second].slot.as_str()];
    // Each robot's LED colour changes, in time order.
    let leds: Vec<(f64, usize, &str)> = outcome
        .events
        .iter()
        .filter_map(|event| match &event.kind {
            EventKind::Led { slot, color } => {
                slots.iter().position(|s| s == slot).map(|robot| (event.t_secs, robot, color.as_str()))
            }
            _ => None,
        })
        .collect();
    let ball = scenario.robots.len();
    let goal_line_x = marks.half_playing_cm[0];
    let half_secs = match scenario.scoring {
        Scoring::Soccer { half_secs, .. } => f64::from(half_secs),
        _ => f64::INFINITY,
    };
    let (half_width, half_height) = (scenario.arena.width_cm / 2.0, scenario.arena.height_cm / 2.0);
    let on_field = |(x, y): (f32, f32)| x.abs() <= half_width && y.abs() <= half_height;
    let gap = |p: (f32, f32), q: (f32, f32)| ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt();
    let frames = world.recorder();
    let tick_secs = sim_core::SimParams::STANDARD.tick_us as f64 / 1e6;
    let mut stats = RoleStats::default();
    let mut colours: [&str; 2] = ["off", "off"];
    let mut next_led = 0;
    // The attacker (0: `first`, 1: `second`) of the roles as last settled; a new split with the frame it began,
    // whether the robot taking over the attack was then the nearer to the ball; the frame the last swap began.
    let mut attacker: Option<usize> = None;
    let mut pending: Option<(usize, usize, bool)> = None;
    let mut swapped_at: Option<usize> = None;
    for frame in 0..frames.frame_count() {
        let secs = frame as f64 * tick_secs;
        while let Some(&(t, robot, colour)) = leds.get(next_led)
            && t <= secs
        {
            colours[robot] = colour;
            next_led += 1;
        }
        let (Some(a), Some(b), Some(at_ball)) =
            (frames.position_cm(frame, first), frames.position_cm(frame, second), frames.position_cm(frame, ball))
        else {
            break;
        };
        let split = match colours {
            [x, y] if x == targets.attack_led && y == targets.guard_led => Some(0),
            [x, y] if y == targets.attack_led && x == targets.guard_led => Some(1),
            _ => None,
        };
        match (attacker, split) {
            // In the first second, and before the two first split the roles, there is nothing to swap from.
            (None, Some(new)) => attacker = Some(new),
            (Some(_), Some(new)) if frame < SETTLE_FRAMES => attacker = Some(new),
            (Some(old), Some(new)) if new != old => {
                if pending.is_none_or(|(pending_new, _, _)| pending_new != new) {
                    let (new_attacker, new_guard) = if new == 0 { (a, b) } else { (b, a) };
                    pending = Some((new, frame, gap(new_attacker, at_ball) < gap(new_guard, at_ball)));
                }
                // Roles that flicker are no swap: the new split must hold for half a second.
                if let Some((new, since, sensible)) = pending
                    && frame - since + 1 >= HOLD_FRAMES
                {
                    attacker = Some(new);
                    pending = None;
                    stats.swaps += 1;
                    stats.sensible += u32::from(sensible);
                    swapped_at = Some(since);
                }
            }
            (Some(old), Some(new)) if new == old => pending = None,
            _ => {}
        }
        if frame < SETTLE_FRAMES || !on_field(a) || !on_field(b) {
            continue;
        }
        stats.frames += 1;
        let Some(split) = split else { continue };
        stats.shown += 1;
        // Yellow defends the west goal in the first half, blue the east; they change ends at half time.
        let west = (side == Team::Yellow) == (secs < half_secs);
        let goal = (if west { -goal_line_x } else { goal_line_x }, 0.0);
        let guard = if split == 0 { b } else { a };
        let on_the_way_back = swapped_at.is_some_and(|at| frame - at < WAY_BACK_FRAMES);
        if gap(guard, goal) <= targets.guard_cm || on_the_way_back {
            stats.guarded += 1;
        }
    }
    Ok(stats)
}
