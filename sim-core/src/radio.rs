//! Team radio: the messages robots send each other, as RoboCupJunior soccer teams do over Bluetooth to agree who
//! attacks. `send(message)` broadcasts a number or a short text to the robot's team-mates (soccer: the same
//! team; elsewhere every other robot); `receive()` gives the newest message that arrived since the last
//! `receive()`, or `None`. A message sent during a tick arrives at the end of it, so the robots' order in the
//! scenario never decides what one hears, and it is at most one tick (10 ms) old when read. Each robot keeps only
//! the newest unread message, so the radio holds at most one message per robot whatever a program sends.

use crate::data::team::Team;
use crate::robot::Robot;

/// The longest text a message may carry, in characters.
pub const MAX_TEXT_CHARS: usize = 40;

/// What one message carries.
#[derive(Clone, Debug, PartialEq)]
pub enum RadioMessage {
    /// A whole number.
    Int(i64),
    /// A number with a fraction.
    Float(f64),
    /// A short text (at most [`MAX_TEXT_CHARS`] characters).
    Text(String),
}

impl RadioMessage {
    /// The bytes the state hash takes for this message (a tag, then the value).
    pub(crate) fn hash_bytes(&self) -> Vec<u8> {
        match self {
            Self::Int(value) => [b"i".as_slice(), &value.to_le_bytes()].concat(),
            Self::Float(value) => [b"f".as_slice(), &value.to_le_bytes()].concat(),
            Self::Text(text) => [b"t".as_slice(), text.as_bytes()].concat(),
        }
    }
}

/// Whether a message from `from` reaches `to`: team-mates in soccer, every other robot where there are no teams.
fn hears(from: &str, to: &str) -> bool {
    from != to
        && match (Team::from_slot(from), Team::from_slot(to)) {
            (Some(a), Some(b)) => a == b,
            (None, None) => true,
            _ => false,
        }
}

/// At the end of a tick: every message sent during it goes to the robots that hear its sender (the later robot's
/// message wins where two reach one robot in the same tick); the outboxes are emptied.
pub(crate) fn deliver(robots: &mut [Robot]) {
    for from in 0..robots.len() {
        let Some(message) = robots[from].radio_sent.take() else { continue };
        for to in 0..robots.len() {
            if hears(&robots[from].slot, &robots[to].slot) {
                robots[to].radio_inbox = Some(message.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::hears;

    #[test]
    fn team_mates_hear_each_other_and_opponents_do_not() {
        assert!(hears("yellow1", "yellow2"));
        assert!(!hears("yellow1", "blue1"));
        assert!(!hears("yellow1", "yellow1"));
        assert!(hears("robot1", "robot2"));
        assert!(!hears("robot1", "blue1"));
    }
}
