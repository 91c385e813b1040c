//! Props on a stage (Dance): a human performer who walks a scripted path, and objects robots can push.
//!
//! A performer is part of the routine, like a dancer on a real OnStage stage: robots bump into it and their
//! distance sensors see it, but nothing pushes it off its path. Its path is a list of points, each reached at a
//! beat of the song (so the walk follows the music when the song changes) or at a time in seconds.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A prop and where it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Prop {
    /// A human performer seen from above (shoulders and head), walking `path`.
    Performer {
        /// The name shown beside the figure, e.g. `Aiko`.
        #[serde(default)]
        name: String,
        /// Clothes colour: a costume colour name or `#rrggbb`.
        #[serde(default = "default_performer_colour")]
        color: String,
        /// Shoulder width in cm (the figure is 25 cm from chest to back).
        #[serde(default = "default_shoulders_cm")]
        shoulders_cm: f32,
        /// Where the performer faces before walking (0 = north, 180 = towards the judges); later they face the
        /// way they walk.
        #[serde(default = "default_performer_heading")]
        heading_deg: f32,
        /// The points walked to, in time order; the performer waits at the first until its time and stays at
        /// the last (or starts again, see `repeat`).
        path: Vec<PathPoint>,
        /// Walk the path again and again: after the last point the time starts over at the first point's time.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        repeat: bool,
    },
    /// A box on the floor that robots can push (a gift, a drum, a lantern).
    Box {
        /// The name shown beside it.
        #[serde(default)]
        name: String,
        /// Its colour: a costume colour name or `#rrggbb`.
        #[serde(default = "default_box_colour")]
        color: String,
        /// Centre `[x, y]` in cm.
        center: [f32; 2],
        /// Size `[along x, along y]` in cm.
        size_cm: [f32; 2],
        /// Turn counter-clockwise, in degrees.
        #[serde(default)]
        angle_deg: f32,
        /// Mass in g: a light box slides away, a heavy one needs a strong push.
        #[serde(default = "default_box_mass_g")]
        mass_g: f32,
    },
}

/// A point of a performer's path and when it is reached: give `beat` or `secs`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PathPoint {
    /// `[x, y]` in cm.
    pub at: [f32; 2],
    /// The beat of the song it is reached on (4.5 = half a beat after beat 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beat: Option<f64>,
    /// Or the time it is reached, in seconds from the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secs: Option<f64>,
}

/// Depth of a performer from chest to back, in cm.
pub const PERFORMER_DEPTH_CM: f32 = 25.0;

fn default_performer_colour() -> String {
    "purple".to_owned()
}
fn default_shoulders_cm() -> f32 {
    45.0
}
fn default_performer_heading() -> f32 {
    180.0
}
fn default_box_colour() -> String {
    "red".to_owned()
}
fn default_box_mass_g() -> f32 {
    300.0
}

impl Prop {
    /// The name shown beside the prop.
    pub fn name(&self) -> &str {
        match self {
            Self::Performer { name, .. } | Self::Box { name, .. } => name,
        }
    }

    /// Its colour (a costume colour name or `#rrggbb`).
    pub fn color(&self) -> &str {
        match self {
            Self::Performer { color, .. } | Self::Box { color, .. } => color,
        }
    }
}
