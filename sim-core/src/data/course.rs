//! Rescue Line courses (`assets/courses/*.json`): a grid of 30 cm tiles, each
//! one of the official tile pictures turned by quarter turns, with
//! checkpoints, scoring items, the start tile and the evacuation zone; and the
//! arena a course becomes (tile pictures on the floor, the zone's walls and
//! tapes).
//!
//! Grid positions are `[column, row]` with rows counting **downward**, as in
//! the official CMS (`rescue::cms`), so a course reads like its map; the arena
//! has north (+y) at the top, so row 0 is the northernmost.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::arena::{Arena, Block, ColorName, Floor, FloorShape, FloorTile, Incline, InclineKind, Paint, Wall};

/// Side of a tile in cm.
pub const TILE_CM: f32 = 30.0;

/// Free floor around the course inside the arena's border, in cm.
const MARGIN_CM: f32 = 15.0;

/// A Rescue Line course.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Course {
    /// Short machine name, e.g. `rescue-first-line`.
    pub name: String,
    /// One or two sentences for the course list.
    pub description: String,
    /// Time for a run, in seconds (the rules: 8 minutes).
    #[serde(default = "default_time_limit")]
    pub time_limit_secs: f32,
    /// The tiles.
    pub tiles: Vec<CourseTile>,
    /// The start tile `[column, row]`; it is also the first checkpoint.
    pub start: [i32; 2],
    /// The first tile after the evacuation zone, where the line goes on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_zone: Option<[i32; 2]>,
    /// Victims in the evacuation zone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub victims: Option<VictimCount>,
    /// The built-in `rescue-random` course: a scenario with it makes a new course from the scenario's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomCourse>,
    /// The CMS map's `[width, length]` in tiles when it is larger than the tiles reach (a course imported from
    /// the CMS keeps it, so it goes back the size it came).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cms_size: Option<[u32; 2]>,
}

/// What the course generator is asked for when a scenario's seed makes a `rescue-random` course.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomCourse {
    /// Tiles along the path (4–60).
    pub tiles: u32,
    /// 1 (easy) to 5 (hard).
    pub difficulty: u8,
}

fn default_time_limit() -> f32 {
    480.0
}

/// How many victims the evacuation zone holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VictimCount {
    /// Silver balls (alive), taken to the green corner.
    pub live: u32,
    /// Black balls (dead), taken to the red corner after every live one.
    pub dead: u32,
}

/// One tile of a course.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CourseTile {
    /// Position `[column, row]`; rows count downward.
    pub at: [i32; 2],
    /// The tile: the name of an official tile picture without `.png`, e.g. `tile-0` (straight), `tile-31`
    /// (a cross with green markers), `exit`, or `ev1`/`ev2`/`ev3` for the evacuation zone's floor, edge and corner.
    pub tile: String,
    /// Clockwise quarter turns, 0–3.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub turns: u8,
    /// A checkpoint: after a lack of progress the robot restarts on the last one it reached.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub checkpoint: bool,
    /// Obstacles (bricks) placed on the tile (at most 4).
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub obstacles: u32,
    /// Speed bumps on the tile (at most 4).
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub speed_bumps: u32,
    /// The tile is a scoring ramp: up the way the robot drives, or down it with `ramp_down`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ramp: bool,
    /// The ramp on this tile goes down the way the robot drives (back down from a level reached by a ramp up).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ramp_down: bool,
    /// How steep the ramp on this tile is, in degrees (the rules allow up to 25°; 20° when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_slope_deg: Option<f32>,
    /// The side (`top`, `right`, `bottom`, `left`, in the map) the evacuation zone is entered by — on the zone
    /// tile there; written by the path finder when the course is loaded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_entrance: Option<crate::data::cms::Side>,
    /// The side the zone is left by, on the zone tile there (also found by the path finder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_exit: Option<crate::data::cms::Side>,
    /// On a zone corner tile (`ev3`): the evacuation point in its corner. When no tile names one, the first two
    /// corners away from the entrance and exit get the green and the red point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evacuation_point: Option<EvacuationPoint>,
}

/// The two evacuation points, 30 × 30 cm triangles in corners of the zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum EvacuationPoint {
    /// Where live (silver) victims go.
    Green,
    /// Where dead (black) victims go.
    Red,
}

fn is_zero(n: &u8) -> bool {
    *n == 0
}

fn is_zero_u32(n: &u32) -> bool {
    *n == 0
}

impl Course {
    /// The victims the CMS map of this course says the zone holds: the course's count, or the CMS's default (2
    /// live, 1 dead) when a course with a zone gives none, and none without a zone.
    pub fn cms_victims(&self) -> VictimCount {
        self.victims.unwrap_or(if self.tiles.iter().any(CourseTile::is_zone) {
            VictimCount { live: 2, dead: 1 }
        } else {
            VictimCount { live: 0, dead: 0 }
        })
    }
}

impl CourseTile {
    /// Whether the tile belongs to the evacuation zone.
    pub fn is_zone(&self) -> bool {
        matches!(self.tile.as_str(), "ev1" | "ev2" | "ev3")
    }

    /// The tile's picture file.
    pub fn image(&self) -> String {
        format!("{}.png", self.tile)
    }
}

/// Where a tile side points in the arena (y is north, up the map).
pub(crate) fn outward(side: crate::data::cms::Side) -> [f32; 2] {
    match side {
        crate::data::cms::Side::Top => [0.0, 1.0],
        crate::data::cms::Side::Right => [1.0, 0.0],
        crate::data::cms::Side::Bottom => [0.0, -1.0],
        crate::data::cms::Side::Left => [-1.0, 0.0],
    }
}

impl Course {
    /// Columns and rows spanned: `(first column, first row, columns, rows)`.
    pub fn extent(&self) -> (i32, i32, i32, i32) {
        let columns = self.tiles.iter().map(|t| t.at[0]);
        let rows = self.tiles.iter().map(|t| t.at[1]);
        let (c0, c1) = (columns.clone().min().unwrap_or(0), columns.max().unwrap_or(0));
        let (r0, r1) = (rows.clone().min().unwrap_or(0), rows.max().unwrap_or(0));
        (c0, r0, c1 - c0 + 1, r1 - r0 + 1)
    }

    /// The arena centre of the tile at `[column, row]`, in cm.
    pub fn cell_center(&self, at: [i32; 2]) -> [f32; 2] {
        let (c0, r0, columns, rows) = self.extent();
        let x = ((at[0] - c0) as f32 + 0.5) * TILE_CM - columns as f32 * TILE_CM / 2.0;
        let y = rows as f32 * TILE_CM / 2.0 - ((at[1] - r0) as f32 + 0.5) * TILE_CM;
        [x, y]
    }

    /// The tile under the arena point `p` (cm), if there is one.
    pub fn cell_at(&self, p: crate::geometry::Vec2) -> Option<[i32; 2]> {
        let (c0, r0, columns, rows) = self.extent();
        let fx = (p.x + columns as f32 * TILE_CM / 2.0) / TILE_CM;
        let fy = (rows as f32 * TILE_CM / 2.0 - p.y) / TILE_CM;
        if fx < 0.0 || fy < 0.0 || fx >= columns as f32 || fy >= rows as f32 {
            return None;
        }
        let at = [c0 + fx as i32, r0 + fy as i32];
        self.tile_at(at).map(|_| at)
    }

    /// The tile at `[column, row]`.
    pub fn tile_at(&self, at: [i32; 2]) -> Option<&CourseTile> {
        self.tiles.iter().find(|t| t.at == at)
    }

    /// The arena: tile pictures on a grey table, the evacuation zone's white floor, walls and tapes.
    pub fn to_arena(&self) -> Arena {
        let (_, _, columns, rows) = self.extent();
        let mut floor_tiles = Vec::new();
        let mut shapes = Vec::new();
        let mut walls = Vec::new();
        let mut blocks = Vec::new();
        let mut inclines = Vec::new();
        let half = TILE_CM / 2.0;
        let travel = self.travel_directions();
        for tile in &self.tiles {
            let center = self.cell_center(tile.at);
            if !tile.is_zone() {
                floor_tiles.push(FloorTile {
                    image: tile.image(),
                    center,
                    size_cm: TILE_CM,
                    quarter_turns: tile.turns % 4,
                });
                let along = travel.get(&tile.at).copied().unwrap_or_else(|| tile_axis(tile.turns));
                tile_elements(tile, center, along, &mut blocks, &mut inclines);
                continue;
            }
            let white = Paint { color: ColorName::White, light: None };
            shapes.push(FloorShape::Rect { center, size_cm: [TILE_CM, TILE_CM], paint: white });
            // The zone's walls: the top side of an edge tile, top and right of a corner tile (before turning).
            let walled: &[crate::data::cms::Side] = match tile.tile.as_str() {
                "ev2" => &[crate::data::cms::Side::Top],
                "ev3" => &[crate::data::cms::Side::Top, crate::data::cms::Side::Right],
                _ => &[],
            };
            for side in walled.iter().map(|s| s.turned(i32::from(tile.turns))) {
                if Some(side) == tile.zone_entrance || Some(side) == tile.zone_exit {
                    continue; // the way in or out
                }
                let [ox, oy] = outward(side);
                let mid = [center[0] + ox * half, center[1] + oy * half];
                let (ax, ay) = (oy * half, -ox * half);
                walls.push(Wall {
                    from: [mid[0] - ax, mid[1] - ay],
                    to: [mid[0] + ax, mid[1] + ay],
                    thickness_cm: 2.0,
                    color: None,
                    ball_passes: false,
                });
            }
            // Tapes across the way in (silver, 25 × 250 mm) and the way out (black), inside the zone.
            for (side, color) in [(tile.zone_entrance, ColorName::Silver), (tile.zone_exit, ColorName::Black)] {
                let Some(side) = side else { continue };
                let [ox, oy] = outward(side);
                let depth = 2.5;
                let strip = [center[0] + ox * (half - depth / 2.0), center[1] + oy * (half - depth / 2.0)];
                let size = if ox == 0.0 { [25.0, depth] } else { [depth, 25.0] };
                shapes.push(FloorShape::Rect { center: strip, size_cm: size, paint: Paint { color, light: None } });
            }
        }
        for point in crate::data::zone::evacuation_points(self) {
            let color = match point.colour {
                EvacuationPoint::Green => ColorName::Green,
                EvacuationPoint::Red => ColorName::Red,
            };
            shapes.push(FloorShape::Polygon { points: point.corners.to_vec(), paint: Paint { color, light: None } });
        }
        Arena {
            width_cm: columns as f32 * TILE_CM + 2.0 * MARGIN_CM,
            height_cm: rows as f32 * TILE_CM + 2.0 * MARGIN_CM,
            floor: Floor { base: Paint { color: ColorName::Other, light: Some(50.0) }, shapes, tiles: floor_tiles },
            border_walls: true,
            walls,
            blocks,
            inclines,
            soccer: None,
            rescue: Some(Box::new(self.clone())),
        }
    }

    /// The direction (degrees counter-clockwise from east) the path first leaves each tile by; tiles off the
    /// path, or every tile when the path cannot be found, are left out.
    fn travel_directions(&self) -> std::collections::BTreeMap<[i32; 2], f32> {
        let mut directions = std::collections::BTreeMap::new();
        let Ok(path) = crate::data::convert::course_path(self) else { return directions };
        for step in &path.steps {
            let side = step.exit.or(step.entry.map(crate::data::cms::Side::opposite));
            if let Some(side) = side {
                let [ox, oy] = outward(side);
                directions.entry([step.coord.x, step.coord.y]).or_insert(libm::atan2f(oy, ox).to_degrees());
            }
        }
        directions
    }
}

/// Depth of a speed bump across the way, in cm, and its slope (≤ 1 cm high: up and down over 6 cm each).
const BUMP_DEPTH_CM: f32 = 12.0;
const BUMP_SLOPE_DEG: f32 = 10.0;
/// A scoring ramp's slope when its tile gives none (the rules allow up to 25°).
const RAMP_SLOPE_DEG: f32 = 20.0;
/// A seesaw board's tilt either side of its pivot.
const SEESAW_SLOPE_DEG: f32 = 12.0;
/// Side of an obstacle brick in cm.
const OBSTACLE_CM: f32 = 10.0;

/// The axis a tile's picture runs along before the path is known: left–right, turned with the tile.
fn tile_axis(turns: u8) -> f32 {
    if turns.is_multiple_of(2) { 0.0 } else { 90.0 }
}

/// The physical things on a line tile: obstacle bricks on the line, speed bumps across it, the ramp or the
/// seesaw under it. `along_deg` is the direction of travel across the tile.
fn tile_elements(
    tile: &CourseTile,
    center: [f32; 2],
    along_deg: f32,
    blocks: &mut Vec<Block>,
    inclines: &mut Vec<Incline>,
) {
    let along = crate::geometry::Vec2::from_angle(along_deg.to_radians());
    // Obstacles stand on the line, spread along the way when there are several.
    for i in 0..tile.obstacles {
        let offset = (i as f32 + 0.5) / tile.obstacles as f32 - 0.5;
        let at = [center[0] + along.x * offset * TILE_CM * 0.6, center[1] + along.y * offset * TILE_CM * 0.6];
        blocks.push(Block { center: at, size_cm: [OBSTACLE_CM, OBSTACLE_CM], angle_deg: 0.0 });
    }
    // Speed bumps cross the way, spread along it.
    let across_x = along.x.abs() > 0.5;
    for i in 0..tile.speed_bumps {
        let offset = (i as f32 + 0.5) / tile.speed_bumps as f32 - 0.5;
        let at = [center[0] + along.x * offset * TILE_CM * 0.7, center[1] + along.y * offset * TILE_CM * 0.7];
        let size_cm = if across_x { [BUMP_DEPTH_CM, TILE_CM] } else { [TILE_CM, BUMP_DEPTH_CM] };
        inclines.push(Incline {
            kind: InclineKind::SpeedBump,
            center: at,
            size_cm,
            uphill_deg: along_deg,
            slope_deg: BUMP_SLOPE_DEG,
        });
    }
    let whole =
        |kind, slope_deg| Incline { kind, center, size_cm: [TILE_CM, TILE_CM], uphill_deg: along_deg, slope_deg };
    if tile.ramp {
        let uphill_deg = if tile.ramp_down { along_deg + 180.0 } else { along_deg };
        inclines
            .push(Incline { uphill_deg, ..whole(InclineKind::Ramp, tile.ramp_slope_deg.unwrap_or(RAMP_SLOPE_DEG)) });
    }
    if tile.tile == "seesaw" {
        inclines.push(whole(InclineKind::Seesaw, SEESAW_SLOPE_DEG));
    }
}
