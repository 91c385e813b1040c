//! RoboCupJunior Rescue Line: courses of 30 cm tiles, read and written in the
//! official competition management system's format ([`cms`]), the path a
//! robot must follow through them ([`path`]), and the official 2025 score of
//! a run ([`official_score`]); [`convert`] turns CMS maps into our courses
//! (`data::course`) and back. Facts: `../shared/RCJ.md` (Rescue Line).

pub mod cms;
pub mod convert;
pub mod generate;
pub(crate) mod judge;
pub mod official_score;
pub mod palette;
pub mod path;
pub mod zone;

pub use cms::{CmsMap, Side};
pub use path::{CoursePath, PathError};
