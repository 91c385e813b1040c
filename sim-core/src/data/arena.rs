//! Arenas: the floor picture that floor sensors see and the walls robots bump into.
//!
//! # Field coordinates (documented once, used everywhere)
//! Positions are in **centimetres**, with the **origin at the centre of the
//! floor**, `x` to the right and `y` away from the viewer ("north"), as the
//! arena is drawn from above with north at the top. World angles count
//! **counter-clockwise**; a robot's *heading* is 0° when it faces north (+y)
//! and 90° when it faces west (−x). Inside the engine the same positions are
//! kept in metres and angles in radians from +x.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// An arena: floor plus walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    /// Floor width (along x) in cm; the floor spans `-width/2 ..= width/2`.
    pub width_cm: f32,
    /// Floor height (along y) in cm; the floor spans `-height/2 ..= height/2`.
    pub height_cm: f32,
    /// What the floor looks like.
    pub floor: Floor,
    /// Put a wall along all four edges of the floor.
    #[serde(default)]
    pub border_walls: bool,
    /// Further walls, each a straight segment.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Fixed blocks on the floor (Rescue Line obstacles).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub blocks: Vec<Block>,
    /// Ramps, speed bumps and seesaws.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inclines: Vec<Incline>,
    /// Goals, penalty areas and neutral spots, for soccer arenas (derived from a soccer field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soccer: Option<super::field::SoccerMarks>,
    /// The Rescue Line course the arena was laid from (its tiles, path and checkpoints, for the scorer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rescue: Option<Box<super::course::Course>>,
}

/// The floor picture: a base colour with shapes painted on top, later ones over earlier ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Floor {
    /// Colour of the bare floor.
    pub base: Paint,
    /// Painted shapes, drawn in order over the tiles.
    #[serde(default)]
    pub shapes: Vec<FloorShape>,
    /// Square tiles with a picture (Rescue Line), laid on the bare floor under the shapes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tiles: Vec<FloorTile>,
}

/// A square floor tile showing a picture, e.g. one of the official Rescue Line tiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FloorTile {
    /// The picture: a file in `assets/tiles/cms/`, e.g. `tile-0.png` (a straight line).
    pub image: String,
    /// Centre of the tile `[x, y]` in cm.
    pub center: [f32; 2],
    /// Side of the tile in cm (Rescue Line: 30).
    #[serde(default = "default_tile_cm")]
    pub size_cm: f32,
    /// Clockwise quarter turns of the picture as seen from above (the CMS's `rot` / 90).
    #[serde(default)]
    pub quarter_turns: u8,
}

fn default_tile_cm() -> f32 {
    30.0
}

/// A colour on the floor and the light a floor sensor reads from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Paint {
    /// The colour name that `color()` reports.
    pub color: ColorName,
    /// Reflected light 0–100 that `light()` reads; defaults to the colour's usual value.
    #[serde(default)]
    pub light: Option<f32>,
}

impl Paint {
    /// Reflected light 0–100 a floor sensor reads over this paint.
    pub fn reflectance(&self) -> f32 {
        self.light.unwrap_or_else(|| self.color.default_reflectance())
    }
}

/// The colour names the robot API reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ColorName {
    /// White floor or tile.
    White,
    /// Black line or tape.
    Black,
    /// Green marker or soccer field.
    Green,
    /// Silver (reflective) tape.
    Silver,
    /// Red.
    Red,
    /// Blue.
    Blue,
    /// Yellow.
    Yellow,
    /// Anything else (grey, brown, …).
    Other,
}

impl ColorName {
    /// The lower-case name that `color()` returns.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::White => "white",
            Self::Black => "black",
            Self::Green => "green",
            Self::Silver => "silver",
            Self::Red => "red",
            Self::Blue => "blue",
            Self::Yellow => "yellow",
            Self::Other => "other",
        }
    }

    /// Typical reflected light of the colour for a red-LED floor sensor.
    pub fn default_reflectance(self) -> f32 {
        match self {
            Self::White => 90.0,
            Self::Black => 6.0,
            Self::Green => 22.0,
            Self::Silver => 100.0,
            Self::Red => 55.0,
            Self::Blue => 18.0,
            Self::Yellow => 80.0,
            Self::Other => 45.0,
        }
    }
}

/// A shape painted on the floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FloorShape {
    /// A line of constant width through the given points (tape).
    Line {
        /// Points `[x_cm, y_cm]` the line's centre passes through.
        points: Vec<[f32; 2]>,
        /// Line width in cm.
        width_cm: f32,
        /// Join the last point back to the first.
        #[serde(default)]
        closed: bool,
        /// Paint of the line.
        paint: Paint,
    },
    /// A circular arc of constant width.
    Arc {
        /// Centre `[x_cm, y_cm]`.
        center: [f32; 2],
        /// Radius of the line's centre, in cm.
        radius_cm: f32,
        /// Start angle in degrees, counter-clockwise from +x.
        start_deg: f32,
        /// Sweep in degrees (positive = counter-clockwise); 360 draws a full ring.
        sweep_deg: f32,
        /// Line width in cm.
        width_cm: f32,
        /// Paint of the line.
        paint: Paint,
    },
    /// An axis-aligned filled rectangle.
    Rect {
        /// Centre `[x_cm, y_cm]`.
        center: [f32; 2],
        /// Size `[width_cm, height_cm]`.
        size_cm: [f32; 2],
        /// Paint of the rectangle.
        paint: Paint,
    },
    /// A filled polygon (an evacuation point's triangle).
    Polygon {
        /// Corners `[x_cm, y_cm]` in order.
        points: Vec<[f32; 2]>,
        /// Paint of the polygon.
        paint: Paint,
    },
    /// A filled disc.
    Disc {
        /// Centre `[x_cm, y_cm]`.
        center: [f32; 2],
        /// Radius in cm.
        radius_cm: f32,
        /// Paint of the disc.
        paint: Paint,
    },
}

/// A straight wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// One end `[x_cm, y_cm]`.
    pub from: [f32; 2],
    /// Other end `[x_cm, y_cm]`.
    pub to: [f32; 2],
    /// Thickness in cm.
    #[serde(default = "default_wall_thickness_cm")]
    pub thickness_cm: f32,
    /// Its colour (drawn, and seen by cameras); black when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<ColorName>,
    /// A goal's crossbar: robots stop at it, the ball rolls under it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ball_passes: bool,
}

/// Default wall thickness in cm.
pub fn default_wall_thickness_cm() -> f32 {
    2.0
}

/// A fixed block standing on the floor that robots must drive around (a Rescue Line obstacle, a brick).
/// Distance sensors and cameras see it; nothing moves it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Centre `[x, y]` in cm.
    pub center: [f32; 2],
    /// Size `[along x, along y]` in cm (before turning).
    pub size_cm: [f32; 2],
    /// Turn counter-clockwise, in degrees.
    #[serde(default, skip_serializing_if = "is_zero_f32")]
    pub angle_deg: f32,
}

impl Block {
    /// The block's four corners `[x, y]` in cm, counter-clockwise.
    pub fn corners(&self) -> [[f32; 2]; 4] {
        let (sin, cos) = (libm::sinf(self.angle_deg.to_radians()), libm::cosf(self.angle_deg.to_radians()));
        let (hx, hy) = (self.size_cm[0] / 2.0, self.size_cm[1] / 2.0);
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .map(|(x, y)| [self.center[0] + x * cos - y * sin, self.center[1] + x * sin + y * cos])
    }
}

fn is_zero_f32(value: &f32) -> bool {
    *value == 0.0
}

/// A part of the floor that is not level: a ramp, a speed bump or a seesaw (see `incline.rs` for what each
/// does to a robot in a world seen from above).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Incline {
    /// What it is.
    pub kind: InclineKind,
    /// Centre `[x, y]` of the axis-aligned area it covers, in cm.
    pub center: [f32; 2],
    /// Size `[width, height]` in cm.
    pub size_cm: [f32; 2],
    /// The direction the floor rises (a ramp) or runs across the ridge (a speed bump, a seesaw), in degrees
    /// counter-clockwise from east (+x): 0, 90, 180 or 270.
    pub uphill_deg: f32,
    /// Steepness in degrees (the rules allow ramps up to 25°).
    pub slope_deg: f32,
}

/// Kinds of [`Incline`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InclineKind {
    /// A plane rising toward `uphill_deg`.
    Ramp,
    /// A low ridge across the way (≤ 1 cm high): up, then down.
    SpeedBump,
    /// A board on a pivot: it slopes up toward the pivot until the robot's centre passes it, then down.
    Seesaw,
}
