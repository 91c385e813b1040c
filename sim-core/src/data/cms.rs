//! The official RCJ Rescue CMS map format (`models/lineMap.js` and the map
//! editor's JSON export of <https://github.com/robocup-junior/rcj-rescue-cms>):
//! a grid of tiles, `x` to the right, `y` **downward**, `z` the floor level,
//! each tile rotated clockwise by 0/90/180/270°.
//!
//! These types accept what the CMS exports (tiles as an object keyed by
//! `"x,y,z"` or as an array; a tile type as a whole object or only its id) and
//! ignore fields they do not know, because the file comes from another program.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One side of a tile. In a rotated tile, sides are given in the map's frame unless said otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Towards `y - 1`.
    Top,
    /// Towards `x + 1`.
    Right,
    /// Towards `y + 1`.
    Bottom,
    /// Towards `x - 1`.
    Left,
}

impl Side {
    /// All four, clockwise from the top.
    pub const ALL: [Self; 4] = [Self::Top, Self::Right, Self::Bottom, Self::Left];

    /// The side `quarter_turns` clockwise quarter turns further on.
    pub fn turned(self, quarter_turns: i32) -> Self {
        let index = Self::ALL.iter().position(|s| *s == self).unwrap_or(0) as i32;
        Self::ALL[(index + quarter_turns).rem_euclid(4) as usize]
    }

    /// The opposite side.
    pub fn opposite(self) -> Self {
        self.turned(2)
    }

    /// The grid step `(dx, dy)` to the neighbour on this side (`y` grows downward).
    pub fn step(self) -> (i32, i32) {
        match self {
            Self::Top => (0, -1),
            Self::Right => (1, 0),
            Self::Bottom => (0, 1),
            Self::Left => (-1, 0),
        }
    }

    /// The CMS's number for a side: its clockwise angle from the top (0, 90, 180, 270).
    pub fn degrees(self) -> i32 {
        match self {
            Self::Top => 0,
            Self::Right => 90,
            Self::Bottom => 180,
            Self::Left => 270,
        }
    }

    /// `top`, `right`, `bottom` or `left`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Top => "top",
            Self::Right => "right",
            Self::Bottom => "bottom",
            Self::Left => "left",
        }
    }

    pub(crate) fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// A tile type: its artwork, the scoring elements on it and the line it means the robot to follow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TileType {
    /// The CMS's id (a MongoDB ObjectId as hex).
    #[serde(rename = "_id")]
    pub id: String,
    /// Artwork file in `assets/tiles/cms/`.
    #[serde(default)]
    pub image: String,
    /// Gaps in the line on this tile.
    #[serde(default)]
    pub gaps: u32,
    /// Intersections or dead ends (with green markers) on this tile.
    #[serde(default)]
    pub intersections: u32,
    /// Seesaws on this tile.
    #[serde(default)]
    pub seesaw: u32,
    /// Side entered by → side left by, in the unrotated tile. The CMS also stores bookkeeping keys such as
    /// `$init`; [`TileType::exit_for`] ignores anything that is not a side.
    #[serde(default, with = "ordered")]
    pub paths: Vec<(String, serde_json::Value)>,
}

/// An object read and written as its `(key, value)` pairs in file order: the CMS's path finder depends on it.
mod ordered {
    use serde::de::{MapAccess, Visitor};
    use serde::ser::SerializeMap;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(pairs: &[(String, serde_json::Value)], serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(pairs.len()))?;
        for (key, value) in pairs {
            map.serialize_entry(key, value)?;
        }
        map.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Vec<(String, serde_json::Value)>, D::Error> {
        struct Pairs;
        impl<'de> Visitor<'de> for Pairs {
            type Value = Vec<(String, serde_json::Value)>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of sides, e.g. {\"left\": \"right\"}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<Self::Value, A::Error> {
                let mut pairs = Vec::new();
                while let Some(pair) = access.next_entry()? {
                    pairs.push(pair);
                }
                Ok(pairs)
            }
        }
        deserializer.deserialize_map(Pairs)
    }
}

/// The special tile types the path finder knows by id.
pub mod special {
    /// The red exit line: the path ends on it.
    pub const EXIT: &str = "58cfd6549792e9313b1610e0";
    /// Evacuation-zone floor, wall edge and corner tiles.
    pub const EVACUATION: [&str; 3] =
        ["58cfd6549792e9313b1610e1", "58cfd6549792e9313b1610e2", "58cfd6549792e9313b1610e3"];
}

impl TileType {
    /// The side the line leaves by when the robot enters the **unrotated** tile by `entry`, if the tile has a path
    /// from there.
    pub fn exit_for(&self, entry: Side) -> Option<Side> {
        let (_, to) = self.paths.iter().find(|(from, _)| from == entry.name())?;
        to.as_str().and_then(Side::parse)
    }

    /// The sides a path enters by, in the unrotated tile, in the CMS's schema order (top, right, bottom, left)
    /// whatever order a file lists them in: the CMS's path finder enumerates a stored tile type's `paths` in that
    /// order, and the start direction depends on it.
    pub fn entries(&self) -> impl Iterator<Item = Side> + '_ {
        Side::ALL.into_iter().filter(|side| self.exit_for(*side).is_some())
    }

    /// Whether this is one of the evacuation-zone tiles.
    pub fn is_evacuation(&self) -> bool {
        special::EVACUATION.contains(&self.id.as_str())
    }

    /// Whether this is the exit tile.
    pub fn is_exit(&self) -> bool {
        self.id == special::EXIT
    }
}

/// A tile type as a map file gives it: the whole type, or only its id (looked up in the tile set).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TileTypeRef {
    /// The whole tile type (the map editor's export).
    Full(TileType),
    /// Only the id.
    Id(String),
}

impl TileTypeRef {
    /// The tile type's id.
    pub fn id(&self) -> &str {
        match self {
            Self::Full(t) => &t.id,
            Self::Id(id) => id,
        }
    }
}

/// A grid position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
/// None
pub struct Coord {
    /// Column, growing to the right.
    pub x: i32,
    /// Row, growing downward.
    pub y: i32,
    /// Floor level.
    #[serde(default)]
    pub z: i32,
}

impl Coord {
    /// The neighbour across `side` on the same floor.
    pub fn beside(self, side: Side) -> Self {
        let (dx, dy) = side.step();
        Self { x: self.x + dx, y: self.y + dy, z: self.z }
    }

    /// The CMS's key, `"x,y,z"`.
    pub fn key(self) -> String {
        format!("{},{},{}", self.x, self.y, self.z)
    }
}

/// Scoring items placed on a tile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TileItems {
    /// Obstacles (bricks) on the tile.
    #[serde(default)]
    pub obstacles: u32,
    /// Speed bumps on the tile.
    #[serde(default)]
    pub speedbumps: u32,
    /// The tile is a ramp that scores.
    #[serde(default)]
    pub ramp_points: bool,
}

/// One placed tile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CmsTile {
    /// Column.
    pub x: i32,
    /// Row (downward).
    pub y: i32,
    /// Floor.
    #[serde(default)]
    pub z: i32,
    /// What is drawn on it.
    pub tile_type: TileTypeRef,
    /// Clockwise rotation in degrees: 0, 90, 180 or 270.
    #[serde(default)]
    pub rot: i32,
    /// Scoring items placed on it.
    #[serde(default)]
    pub items: TileItems,
    /// A checkpoint tile: the robot restarts here after a lack of progress.
    #[serde(default)]
    pub check_point: bool,
    /// Leaving by this side goes one floor up (a ramp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level_up: Option<Side>,
    /// Leaving by this side goes one floor down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level_down: Option<Side>,
    /// Computed by the path finder: the tile's positions along the path.
    #[serde(default)]
    pub index: Vec<u32>,
    /// Computed: the tile after this one at each position, as `"x,y,z"`.
    #[serde(default)]
    pub next: Vec<String>,
    /// Computed: the side the path leaves by at each position (`null` where the tile has no line from the side
    /// it is entered by, as the CMS writes it).
    #[serde(default, rename = "next_dir")]
    pub next_dir: Vec<Option<Side>>,
    /// Computed: the side the path enters the evacuation zone by (degrees), on the zone tile it enters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evac_entrance: Option<i32>,
    /// Computed: the side the path leaves the evacuation zone by (degrees), on the zone tile it leaves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evac_exit: Option<i32>,
}

impl CmsTile {
    /// Where the tile is.
    pub fn coord(&self) -> Coord {
        Coord { x: self.x, y: self.y, z: self.z }
    }

    /// Clockwise quarter turns of the tile.
    pub fn quarter_turns(&self) -> i32 {
        self.rot.rem_euclid(360) / 90
    }
}

/// The tiles of a map, as the CMS writes them: keyed by `"x,y,z"`, or as a list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CmsTiles {
    /// Keyed by `"x,y,z"` (the map editor's export).
    Keyed(BTreeMap<String, CmsTile>),
    /// A list (the CMS's database and API).
    List(Vec<CmsTile>),
}

impl CmsTiles {
    /// Every tile, in a stable order (by key for keyed tiles, as listed otherwise).
    pub fn iter(&self) -> Box<dyn Iterator<Item = &CmsTile> + '_> {
        match self {
            Self::Keyed(map) => Box::new(map.values()),
            Self::List(list) => Box::new(list.iter()),
        }
    }

    /// Every tile, mutably.
    pub fn iter_mut(&mut self) -> Box<dyn Iterator<Item = &mut CmsTile> + '_> {
        match self {
            Self::Keyed(map) => Box::new(map.values_mut()),
            Self::List(list) => Box::new(list.iter_mut()),
        }
    }
}

/// How many victims the evacuation zone holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Victims {
    /// Silver balls.
    pub live: u32,
    /// Black balls.
    pub dead: u32,
}

impl Default for Victims {
    fn default() -> Self {
        Self { live: 2, dead: 1 }
    }
}

fn default_duration() -> u32 {
    480
}

/// A Rescue Line map in the CMS map editor's export format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CmsMap {
    /// The course's name.
    pub name: String,
    /// Columns (x).
    pub width: u32,
    /// Rows (y).
    pub length: u32,
    /// Floors (z).
    #[serde(default = "one")]
    pub height: u32,
    /// Time limit in seconds.
    #[serde(default = "default_duration")]
    pub duration: u32,
    /// The map is ready for runs.
    #[serde(default)]
    pub finished: bool,
    /// Where the robot starts.
    pub start_tile: Coord,
    /// The first tile after the evacuation zone (`x = -1` when there is none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_tile2: Option<Coord>,
    /// Victims in the evacuation zone.
    #[serde(default)]
    pub victims: Victims,
    /// The tile set the tile-type ids refer to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tile_set: Option<String>,
    /// The placed tiles.
    pub tiles: CmsTiles,
}

fn one() -> u32 {
    1
}

/// The CMS's 87 tile types (`assets/tiles/cms/tile-types.json`).
pub fn tile_types() -> &'static [TileType] {
    static TYPES: std::sync::OnceLock<Vec<TileType>> = std::sync::OnceLock::new();
    TYPES.get_or_init(|| {
        serde_json::from_str(include_str!("../../../assets/tiles/cms/tile-types.json")).unwrap_or_default()
    })
}

/// The tile type a map's tile refers to: the CMS's own type with that id (its upload keeps only the id, so a
/// map's copy of a known type changes nothing), else the map's copy (a tile set of its own).
pub fn tile_type(reference: &TileTypeRef) -> Option<&TileType> {
    tile_types().iter().find(|t| t.id == reference.id()).or(match reference {
        TileTypeRef::Full(t) => Some(t),
        TileTypeRef::Id(_) => None,
    })
}
