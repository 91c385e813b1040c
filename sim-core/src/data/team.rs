//! The two soccer teams, named after the goal each defends in the first half; a robot's slot name says which
//! it plays for (`yellow1`, `blue2`). Data: scenarios, fields and the referee all speak of them.

/// A soccer team, named after the goal it defends in the first half.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Team {
    /// Slots `yellow1`, `yellow2`: defends the yellow goal (west) in the first half.
    Yellow,
    /// Slots `blue1`, `blue2`: defends the blue goal (east) in the first half.
    Blue,
}

impl Team {
    /// The team a slot plays for, from its name.
    pub fn from_slot(slot: &str) -> Option<Self> {
        if slot.starts_with("yellow") {
            Some(Self::Yellow)
        } else if slot.starts_with("blue") {
            Some(Self::Blue)
        } else {
            None
        }
    }

    /// `yellow` or `blue`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Yellow => "yellow",
            Self::Blue => "blue",
        }
    }

    /// The other team.
    pub fn other(self) -> Self {
        match self {
            Self::Yellow => Self::Blue,
            Self::Blue => Self::Yellow,
        }
    }

    /// 0 for yellow, 1 for blue (for per-team arrays).
    pub(crate) fn index(self) -> usize {
        match self {
            Self::Yellow => 0,
            Self::Blue => 1,
        }
    }

    /// The side (−1 west, +1 east) of the goal this team defends in `half` (1 or 2).
    pub fn defends(self, half: u8) -> f32 {
        let first = match self {
            Self::Yellow => -1.0,
            Self::Blue => 1.0,
        };
        if half == 1 { first } else { -first }
    }
}
