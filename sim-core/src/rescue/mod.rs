//! RoboCupJunior Rescue Line: the official 2025 score of a run record
//! ([`official_score`]) and the referee that keeps that record while a robot
//! runs (`judge`). The courses themselves — the official competition
//! management system's format ([`cms`]), the path through them ([`path`]),
//! conversion ([`convert`]) — are data (`crate::data`), named here too.
//! Facts: `../shared/RCJ.md` (Rescue Line).

pub(crate) mod judge;
pub mod official_score;
pub mod palette;

// The course data these work on lives in the data layer, which depends on nothing above it.
pub use crate::data::{cms, convert, generate, path, zone};

pub use cms::{CmsMap, Side};
pub use path::{CoursePath, PathError};
