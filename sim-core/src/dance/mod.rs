//! Dance (OnStage): the judge that watches a routine and gives formative
//! feedback — the judges stay in charge of the real score. It calls every beat
//! of the music and every change of a robot's move or LED (on the beat or
//! not; changes under half a beat apart are one move's ornaments, like a
//! shake's wiggles), notices robots leaving the stage, ends the routine when the music is
//! over or everyone has stood still for a while, and sums it up in metrics
//! with a sentence and a tip each: length, time on stage, beat sync, stage
//! coverage, variety of moves, coordination and reactions to sensors.

pub mod sheet;
pub mod sheet_html;

use std::collections::BTreeSet;

use serde_json::{Value, json};

use crate::data::music::Song;
use crate::events::{DanceCall, DanceRule, Event, EventKind};
use crate::geometry::Vec2;
use crate::judge::Pitch;

/// The rules' shortest routine, in seconds (shorter scores 0 for performance).
const MIN_ROUTINE_SECS: f64 = 90.0;
/// Everyone still this long (after having danced) ends the routine, in seconds.
const STILL_ENDS_SECS: f64 = 8.0;
/// Side of a stage-coverage cell, in cm.
const CELL_CM: f32 = 50.0;
/// A new move this soon after reading a distance sensor or bumper, off the beat, is a reaction to it (µs).
const REACTION_US: u64 = 150_000;

/// What a robot's motors are asked to do, as a judge names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Move {
    Still,
    Forward,
    Backward,
    SpinLeft,
    SpinRight,
    ArcLeft,
    ArcRight,
    Sideways,
}

/// A move held shorter than this (s) is not seen as a move of its own for variety (a flick, a shake's wiggle).
const MIN_HELD_SECS: f64 = 0.25;
/// Beats in a bar (the metre is 4/4).
const BEATS_PER_BAR: f64 = 4.0;
/// Moves there are to vary among (all but standing still).
const MOVE_KINDS: f64 = 7.0;

impl Move {
    fn name(self) -> &'static str {
        match self {
            Self::Still => "still",
            Self::Forward => "forward",
            Self::Backward => "backward",
            Self::SpinLeft => "spin_left",
            Self::SpinRight => "spin_right",
            Self::ArcLeft => "arc_left",
            Self::ArcRight => "arc_right",
            Self::Sideways => "sideways",
        }
    }

    /// Names the commanded body motion: forward/sideways speed in cm/s and turn rate in rad/s, for a robot whose
    /// wheels reach `max_cm_per_s`.
    fn of(velocity: Vec2, omega: f32, max_cm_per_s: f32) -> Self {
        let slow = 0.05 * max_cm_per_s;
        let (forward, sideways) = (velocity.x, velocity.y);
        let turning = omega.abs() > 0.3;
        if forward.abs() < slow && sideways.abs() < slow {
            return match (turning, omega > 0.0) {
                (false, _) => Self::Still,
                (true, true) => Self::SpinLeft,
                (true, false) => Self::SpinRight,
            };
        }
        if sideways.abs() > forward.abs() {
            return Self::Sideways;
        }
        match (turning, omega > 0.0, forward > 0.0) {
            (false, _, true) => Self::Forward,
            (false, _, false) => Self::Backward,
            (true, true, _) => Self::ArcLeft,
            (true, false, _) => Self::ArcRight,
        }
    }
}

/// One dancer's tally.
#[derive(Clone, Debug)]
struct Dancer {
    slot: String,
    on_stage_ticks: u64,
    was_on_stage: bool,
    last_move: Move,
    last_command: (Vec2, f32),
    /// When the command last changed (a new move or an ornament), in s.
    last_change_secs: f64,
    led: Option<String>,
    /// Times (s) of each change of move and whether it was on the beat.
    move_changes: Vec<(f64, bool)>,
    led_changes: Vec<(f64, bool)>,
    /// The kinds of move held long enough to be seen (see [`MIN_HELD_SECS`]).
    moves_used: BTreeSet<Move>,
    reactions: u32,
    left_stage: u32,
}

/// The Dance judge.
#[derive(Clone, Debug)]
pub(crate) struct DanceJudge {
    song: Song,
    half_stage: Vec2,
    tolerance_secs: f64,
    tick_secs: f64,
    dancers: Vec<Dancer>,
    /// Stage cells a robot's centre has been in, row by row.
    visited: Vec<bool>,
    columns: usize,
    last_beat_called: i64,
    /// When someone last moved or changed LED, in s.
    last_active_secs: f64,
    ended_secs: Option<f64>,
    ticks: u64,
    /// How long the run is (its ticks), in s: the routine's bars are counted over it, whenever the routine ended.
    run_secs: f64,
}

impl DanceJudge {
    pub(crate) fn new(
        song: Song,
        stage_cm: [f32; 2],
        beat_tolerance_ms: f32,
        slots: Vec<String>,
        tick_secs: f64,
    ) -> Self {
        let columns = (stage_cm[0] / CELL_CM).ceil().max(1.0) as usize;
        let rows = (stage_cm[1] / CELL_CM).ceil().max(1.0) as usize;
        let dancers = slots
            .into_iter()
            .map(|slot| Dancer {
                slot,
                on_stage_ticks: 0,
                was_on_stage: true,
                last_move: Move::Still,
                last_command: (Vec2::new(0.0, 0.0), 0.0),
                last_change_secs: f64::NEG_INFINITY,
                led: None,
                move_changes: Vec::new(),
                led_changes: Vec::new(),
                moves_used: BTreeSet::new(),
                reactions: 0,
                left_stage: 0,
            })
            .collect();
        Self {
            song,
            half_stage: Vec2::new(stage_cm[0] / 2.0, stage_cm[1] / 2.0),
            tolerance_secs: f64::from(beat_tolerance_ms) / 1000.0,
            tick_secs,
            dancers,
            visited: vec![false; columns * rows],
            columns,
            last_beat_called: -1,
            last_active_secs: 0.0,
            ended_secs: None,
            ticks: 0,
            run_secs: 0.0,
        }
    }

    pub(crate) fn has_ended(&self) -> bool {
        self.ended_secs.is_some()
    }

    fn on_beat(&self, secs: f64) -> bool {
        self.song.off_beat_secs(secs) <= self.tolerance_secs
    }

    /// Watches one tick.
    pub(crate) fn judge(&mut self, pitch: &mut Pitch<'_>) {
        self.run_secs = pitch.total_ticks as f64 * self.tick_secs;
        if self.ended_secs.is_some() {
            return;
        }
        self.ticks += 1;
        let t_secs = pitch.tick as f64 * self.tick_secs;
        let beat = self.song.beat_at(t_secs);
        let call = |kind, slot: Option<&str>, on_beat, to: Option<String>, explanation: Option<String>| Event {
            t_secs,
            kind: EventKind::Dance(DanceCall { kind, slot: slot.map(str::to_owned), beat, on_beat, to, explanation }),
        };
        let whole = beat.floor() as i64;
        if beat >= 0.0 && whole > self.last_beat_called && beat <= self.song.length_beats {
            self.last_beat_called = whole;
            pitch.events.push(call(DanceRule::Beat, None, None, None, None));
        }
        // The same for every robot this tick.
        let on_beat = self.on_beat(t_secs);
        let half_beat_secs = 0.5 * 60.0 / self.song.bpm_at(t_secs);
        for i in 0..self.dancers.len() {
            let robot = &pitch.robots[i];
            let (velocity, omega) = robot.drive.commanded_motion();
            let max = robot.drive.max_speed_cm_per_s();
            let sensed_at = robot.last_sensor_read_us;
            let led = robot.led.clone();
            let position = pitch.robot_pos(i);
            let dancer = &mut self.dancers[i];
            // A change of command by more than 5 % of top speed is a new move (a spin's speed-up is not).
            let changed =
                (velocity - dancer.last_command.0).length() > 0.05 * max || (omega - dancer.last_command.1).abs() > 0.3;
            if changed {
                // Changes faster than half a beat apart are one move's ornaments (a shake's wiggles): they count
                // for variety, not as new moves.
                let held = t_secs - dancer.last_change_secs;
                let ornament = held < half_beat_secs;
                // The move that ends now counts for variety only if an audience could see it: a 50 ms flick
                // through every kind of move is no variety.
                if held >= MIN_HELD_SECS {
                    dancer.moves_used.insert(dancer.last_move);
                }
                dancer.last_command = (velocity, omega);
                dancer.last_change_secs = t_secs;
                let new = Move::of(velocity, omega, max);
                dancer.last_move = new;
                if !ornament {
                    dancer.move_changes.push((t_secs, on_beat));
                    if !on_beat && sensed_at.is_some_and(|at| (t_secs * 1e6) as u64 <= at + REACTION_US) {
                        dancer.reactions += 1;
                    }
                    let slot = dancer.slot.clone();
                    pitch.events.push(call(
                        DanceRule::MoveChange,
                        Some(&slot),
                        Some(on_beat),
                        Some(new.name().to_owned()),
                        None,
                    ));
                }
            }
            if changed || dancer.last_move != Move::Still {
                self.last_active_secs = t_secs;
            }
            if led != dancer.led {
                dancer.led.clone_from(&led);
                dancer.led_changes.push((t_secs, on_beat));
                self.last_active_secs = t_secs;
                let slot = dancer.slot.clone();
                let to = led.unwrap_or_else(|| "off".to_owned());
                pitch.events.push(call(DanceRule::LedChange, Some(&slot), Some(on_beat), Some(to), None));
            }
            let on_stage = position.x.abs() <= self.half_stage.x && position.y.abs() <= self.half_stage.y;
            if on_stage {
                dancer.on_stage_ticks += 1;
                let column = ((position.x + self.half_stage.x) / CELL_CM) as usize;
                let row = ((position.y + self.half_stage.y) / CELL_CM) as usize;
                let rows = self.visited.len() / self.columns;
                let cell = row.min(rows - 1) * self.columns + column.min(self.columns - 1);
                self.visited[cell] = true;
            } else if dancer.was_on_stage {
                dancer.left_stage += 1;
                let slot = dancer.slot.clone();
                let text = format!(
                    "{slot} left the stage: the audience cannot see it there; keep routines on the 5 × 4 m stage"
                );
                pitch.events.push(call(DanceRule::LeftStage, Some(&slot), None, None, Some(text)));
            }
            self.dancers[i].was_on_stage = on_stage;
        }
        let music_over = t_secs >= self.song.duration_secs();
        let everyone_still = self.dancers.iter().all(|d| d.last_move == Move::Still);
        let stood_still =
            everyone_still && t_secs - self.last_active_secs >= STILL_ENDS_SECS && self.last_active_secs > 0.0;
        let last_tick = pitch.tick + 1 >= pitch.total_ticks;
        if music_over || stood_still || last_tick {
            let length = if stood_still { self.last_active_secs } else { t_secs };
            self.ended_secs = Some(length);
            let why = if music_over {
                "the music is over"
            } else if stood_still {
                "every robot has stood still for 8 s"
            } else {
                "the time is up"
            };
            let text = format!(
                "The routine ends: {why}. It lasted {length:.1} s{}.",
                if length < MIN_ROUTINE_SECS {
                    " — under the rules' 90 s, which scores 0 for performance"
                } else {
                    ""
                }
            );
            pitch.events.push(call(DanceRule::RoutineEnd, None, None, None, Some(text)));
        }
    }

    /// `{ "metrics": {…}, "automatic_total": n, "feedback": [{metric, value, explanation, tip}], "robots": {…} }`.
    pub(crate) fn score(&self) -> Value {
        let duration = self.ended_secs.unwrap_or(self.ticks as f64 * self.tick_secs);
        let ticks = self.ticks.max(1) as f64;
        let dancers = self.dancers.len().max(1) as f64;
        let on_stage = self.dancers.iter().map(|d| d.on_stage_ticks as f64 / ticks).sum::<f64>() / dancers;
        let changes: Vec<bool> =
            self.dancers.iter().flat_map(|d| d.move_changes.iter().chain(&d.led_changes).map(|(_, on)| *on)).collect();
        let beat_sync = if changes.is_empty() { 0.0 } else { count(&changes) / changes.len() as f64 };
        let coverage = self.visited.iter().filter(|v| **v).count() as f64 / self.visited.len() as f64;
        let moves_used: Vec<BTreeSet<Move>> = self.dancers.iter().map(|d| self.moves_seen(d, duration)).collect();
        let variety = moves_used
            .iter()
            .map(|used| used.iter().filter(|m| **m != Move::Still).count() as f64 / MOVE_KINDS)
            .fold(0.0, f64::max)
            .min(1.0);
        let coordination = self.coordination();
        let bars_danced = self.bars_danced();
        let reactions: u32 = self.dancers.iter().map(|d| d.reactions).sum();
        let reactions_part = (f64::from(reactions) / 4.0).min(1.0);
        let weighted = 0.30 * beat_sync
            + 0.20 * coverage
            + 0.15 * variety
            + 0.15 * on_stage
            + 0.10 * coordination.unwrap_or(beat_sync)
            + 0.10 * reactions_part;
        let total = if duration < MIN_ROUTINE_SECS { 0.0 } else { (100.0 * weighted).round() };
        let metrics = json!({
            "duration_secs": r2(duration),
            "on_stage_fraction": r2(on_stage),
            "beat_sync": r2(beat_sync),
            "coverage": r2(coverage),
            "variety": r2(variety),
            "coordination": coordination.map(r2),
            "reactions": reactions,
            "bars_danced": r2(bars_danced),
        });
        let robots: serde_json::Map<String, Value> = self
            .dancers
            .iter()
            .zip(&moves_used)
            .map(|(d, used)| {
                let on_beat = d.move_changes.iter().filter(|(_, on)| *on).count();
                (
                    d.slot.clone(),
                    json!({
                        "move_changes": d.move_changes.len(),
                        "on_beat": on_beat,
                        "led_changes": d.led_changes.len(),
                        "moves": used.iter().map(|m| m.name()).collect::<Vec<_>>(),
                        "left_stage": d.left_stage,
                        "reactions": d.reactions,
                        "bars_danced": r2(self.bars_danced_by(d)),
                    }),
                )
            })
            .collect();
        json!({
            "metrics": metrics,
            "automatic_total": total,
            "feedback": self.feedback(duration, on_stage, beat_sync, coverage, variety, coordination, reactions),
            "robots": robots,
        })
    }

    /// The kinds of move a robot was seen doing: each held at least [`MIN_HELD_SECS`], the last one until the
    /// routine's end.
    fn moves_seen(&self, dancer: &Dancer, end_secs: f64) -> BTreeSet<Move> {
        let mut used = dancer.moves_used.clone();
        if end_secs - dancer.last_change_secs >= MIN_HELD_SECS {
            used.insert(dancer.last_move);
        }
        used
    }

    /// Beat sync over the whole routine: the share of the music's bars (4 beats), from its first beat to the end of
    /// the run or of the music, in which a robot started a move on the beat; the average over the robots. One move
    /// on the beat, or a burst of them at the start, is not a routine danced to the music.
    fn bars_danced(&self) -> f64 {
        if self.dancers.is_empty() {
            return 0.0;
        }
        self.dancers.iter().map(|d| self.bars_danced_by(d)).sum::<f64>() / self.dancers.len() as f64
    }

    /// [`Self::bars_danced`] for one robot.
    fn bars_danced_by(&self, dancer: &Dancer) -> f64 {
        let end = self.run_secs.min(self.song.duration_secs());
        let bars = (self.song.beat_at(end) / BEATS_PER_BAR).ceil();
        if bars.is_nan() || bars < 1.0 {
            return 0.0;
        }
        let danced: BTreeSet<i64> = dancer
            .move_changes
            .iter()
            .filter(|(t, on_beat)| *on_beat && *t <= end)
            // A move a little before the first beat is on it.
            .map(|(t, _)| (self.song.beat_at(*t).max(0.0) / BEATS_PER_BAR).floor() as i64)
            .collect();
        (danced.len() as f64 / bars).min(1.0)
    }

    /// The share of move changes that another robot made at the same moment (within the beat tolerance); `None`
    /// for a solo.
    fn coordination(&self) -> Option<f64> {
        if self.dancers.len() < 2 {
            return None;
        }
        let mut together = 0usize;
        let mut all = 0usize;
        for (i, dancer) in self.dancers.iter().enumerate() {
            for (t, _) in &dancer.move_changes {
                all += 1;
                let matched = self.dancers.iter().enumerate().any(|(j, other)| {
                    j != i && other.move_changes.iter().any(|(u, _)| (u - t).abs() <= self.tolerance_secs)
                });
                if matched {
                    together += 1;
                }
            }
        }
        Some(if all == 0 { 0.0 } else { together as f64 / all as f64 })
    }

    #[allow(clippy::too_many_arguments)]
    fn feedback(
        &self,
        duration: f64,
        on_stage: f64,
        beat_sync: f64,
        coverage: f64,
        variety: f64,
        coordination: Option<f64>,
        reactions: u32,
    ) -> Value {
        let pct = |x: f64| format!("{:.0} %", 100.0 * x);
        let mut items = vec![
            item(
                "duration_secs",
                format!("{duration:.1} s"),
                format!(
                    "The routine lasted {duration:.1} s; the rules ask for at least 90 s (and 7 minutes on stage at most)."
                ),
                if duration < MIN_ROUTINE_SECS {
                    (
                        "duration_short",
                        "Add moves or repeat a part with a variation until it lasts 90 s; a shorter routine scores 0.",
                    )
                } else {
                    ("duration_ok", "Long enough. Plan a clear start and a clear ending pose.")
                },
            ),
            item(
                "on_stage_fraction",
                pct(on_stage),
                "How much of the time the robots were on the stage.".to_owned(),
                if on_stage < 0.95 {
                    (
                        "on_stage_low",
                        "Keep moves smaller or turn back before the edge: use the distance sensor, or count your steps.",
                    )
                } else {
                    ("on_stage_ok", "Your robots stayed on stage.")
                },
            ),
            item(
                "beat_sync",
                pct(beat_sync),
                format!(
                    "Changes of move or LED within {:.0} ms of a beat, out of all changes.",
                    self.tolerance_secs * 1000.0
                ),
                if beat_sync < 0.6 {
                    (
                        "beat_sync_low",
                        "Start each move with wait_until_beat(n) or wait_beats(n) instead of wait(ms), so it lands on the beat.",
                    )
                } else {
                    ("beat_sync_ok", "Moves land on the beat. Try a half-beat (wait_beats(0.5)) accent for surprise.")
                },
            ),
            item(
                "coverage",
                pct(coverage),
                "How much of the stage (50 cm squares) the robots danced over.".to_owned(),
                if coverage < 0.3 {
                    (
                        "coverage_low",
                        "Use more of the stage: travel to the front, the back and both sides during the song.",
                    )
                } else {
                    ("coverage_ok", "Good use of the stage.")
                },
            ),
            item(
                "variety",
                pct(variety),
                "How many kinds of move (forward, back, spins, arcs, sideways) the most varied robot used.".to_owned(),
                if variety < 0.5 {
                    ("variety_low", "Mix in spins, arcs and shakes: spin(2), arc(2, 50, 30), shake(1).")
                } else {
                    ("variety_ok", "A varied routine.")
                },
            ),
        ];
        items.push(match coordination {
            None => item(
                "coordination",
                "solo".to_owned(),
                "A solo: coordination is about several robots moving together.".to_owned(),
                ("coordination_solo", "Add a second robot that mirrors or answers this one."),
            ),
            Some(c) => item(
                "coordination",
                pct(c),
                "Changes of move made at the same moment as another robot's.".to_owned(),
                if c < 0.5 {
                    (
                        "coordination_low",
                        "Let the robots start moves on the same beats, or answer each other a beat later.",
                    )
                } else {
                    ("coordination_ok", "The robots move together.")
                },
            ),
        });
        items.push(item(
            "reactions",
            reactions.to_string(),
            "New moves made off the beat just after reading a distance sensor or bumper: moves made because of what the robot sensed, not the music.".to_owned(),
            if reactions == 0 {
                ("reactions_none", "Interaction is highly rewarded: make a robot turn away when distance(0) sees another one close.")
            } else {
                ("reactions_some", "Your robots react to what they sense.")
            },
        ));
        Value::Array(items)
    }
}

/// One metric's feedback; `tip_key` names the tip for translations (`dance.tip.KEY` in `assets/i18n`).
fn item(metric: &str, value: String, explanation: String, (tip_key, tip): (&str, &str)) -> Value {
    json!({ "metric": metric, "value": value, "explanation": explanation, "tip": tip, "tip_key": tip_key })
}

fn count(flags: &[bool]) -> f64 {
    flags.iter().filter(|f| **f).count() as f64
}

fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}
