//! Line sumo (the bonus scenario `line-sumo`, after RoboCupJunior 2000's
//! line-following sumo): two robots follow wiggly lines from opposite sides to
//! a circle in the middle and compete for it. A robot **holds** the circle
//! while its centre is inside and the other robot's is not; the score is the
//! seconds each robot held it. Both inside is a shoving match (pushing is
//! allowed there) and nobody scores until one is out. Every change of holder is
//! an event with a sentence a student can read.

use serde_json::{Value, json};

use crate::events::{Event, EventKind, SumoCall, SumoRule};
use crate::geometry::Vec2;
use crate::judge::Pitch;

/// Who has the circle right now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Circle {
    /// No robot inside.
    Empty,
    /// Exactly this robot inside.
    HeldBy(usize),
    /// Both robots inside.
    Contested,
}

/// The line-sumo judge.
#[derive(Clone, Debug)]
pub(crate) struct SumoJudge {
    center: Vec2,
    radius_cm: f32,
    slots: Vec<String>,
    /// Ticks each robot held the circle.
    ticks_held: Vec<u64>,
    circle: Circle,
    tick_secs: f64,
}

impl SumoJudge {
    pub(crate) fn new(center: [f32; 2], radius_cm: f32, slots: Vec<String>, tick_secs: f64) -> Self {
        let ticks_held = vec![0; slots.len()];
        Self { center: Vec2::new(center[0], center[1]), radius_cm, slots, ticks_held, circle: Circle::Empty, tick_secs }
    }

    /// Looks at the robots after a tick: who is inside, who holds the circle, and calls a change.
    pub(crate) fn judge(&mut self, pitch: &mut Pitch<'_>) {
        let inside: Vec<usize> = (0..pitch.robots.len())
            .filter(|&i| pitch.physics.is_in_play(pitch.robots[i].body))
            .filter(|&i| (pitch.robot_pos(i) - self.center).length() <= self.radius_cm)
            .collect();
        let circle = match inside.as_slice() {
            [] => Circle::Empty,
            [one] => Circle::HeldBy(*one),
            _ => Circle::Contested,
        };
        if let Circle::HeldBy(i) = circle {
            self.ticks_held[i] += 1;
        }
        if circle == self.circle {
            return;
        }
        let before = self.circle;
        self.circle = circle;
        let t_secs = pitch.tick as f64 * self.tick_secs;
        let call = match circle {
            Circle::HeldBy(i) => {
                let slot = self.slots[i].clone();
                let how = if before == Circle::Contested { "pushed the other robot out and " } else { "" };
                SumoCall {
                    kind: SumoRule::CircleHeld,
                    explanation: format!("{slot} {how}holds the circle: its seconds count from now"),
                    at_cm: {
                        let p = pitch.robot_pos(i);
                        [p.x, p.y]
                    },
                    slot: Some(slot),
                }
            }
            Circle::Contested => SumoCall {
                kind: SumoRule::CircleContested,
                slot: None,
                at_cm: [self.center.x, self.center.y],
                explanation: "both robots are in the circle: nobody scores until one pushes the other out".to_owned(),
            },
            Circle::Empty => SumoCall {
                kind: SumoRule::CircleEmpty,
                slot: None,
                at_cm: [self.center.x, self.center.y],
                explanation: "the circle is empty: nobody scores until a robot drives in".to_owned(),
            },
        };
        pitch.events.push(Event { t_secs, kind: EventKind::Sumo(call) });
    }

    /// `{ "<slot>": { "held_secs": s }, …, "leader": slot }` (no leader while the seconds are level).
    pub(crate) fn score(&self) -> Value {
        let mut score = serde_json::Map::new();
        for (slot, ticks) in self.slots.iter().zip(&self.ticks_held) {
            let secs = (*ticks as f64 * self.tick_secs * 100.0).round() / 100.0;
            score.insert(slot.clone(), json!({ "held_secs": secs }));
        }
        let best = self.ticks_held.iter().copied().max().unwrap_or(0);
        let leaders: Vec<&String> =
            self.slots.iter().zip(&self.ticks_held).filter(|(_, t)| **t == best && best > 0).map(|(s, _)| s).collect();
        if let [one] = leaders.as_slice() {
            score.insert("leader".to_owned(), Value::String((*one).clone()));
        }
        Value::Object(score)
    }
}
