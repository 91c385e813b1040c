//! The path through a course: from the start tile, follow each tile's line
//! (its `paths`, rotated with the tile) to the next tile, jump over the
//! evacuation zone to the tile after it, and stop on the exit tile. This is
//! the CMS's `helper/pathFinder.js`, so path positions (`index`), the
//! evacuation zone's entrance and exit, and which lack-of-progress count the
//! zone uses come out as the CMS computes them.

use std::collections::{BTreeMap, BTreeSet};

use super::cms::{CmsMap, CmsTile, Coord, Side, TileType, tile_type};

/// One position along the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathStep {
    /// The tile.
    pub coord: Coord,
    /// The side (map frame) the robot comes in by; `None` where the CMS has no direction (a start with no
    /// neighbour on its line).
    pub entry: Option<Side>,
    /// The side it leaves by; `None` on the exit tile or where the line ends.
    pub exit: Option<Side>,
}

/// The path through a course.
#[derive(Clone, Debug, PartialEq)]
pub struct CoursePath {
    /// Path positions in order (a tile crossed twice appears twice).
    pub steps: Vec<PathStep>,
    /// Where the path meets the evacuation zone: the zone tile and the side (of that tile) it is entered by.
    pub evacuation_entrance: Option<(Coord, Side)>,
    /// Where the path leaves the zone: the zone tile and the side (of that tile) it is left by.
    pub evacuation_exit: Option<(Coord, Side)>,
    /// Checkpoints passed before the zone: the zone's lack-of-progress count is `LoPs[this]`.
    pub evacuation_lop_index: Option<usize>,
}

/// Why no path could be found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathError {
    /// `startTile` names an empty cell.
    #[error("the start tile {0} is not on the map: set startTile to a tile with a line")]
    NoStartTile(String),
    /// A tile type id that is neither in the map nor in the CMS's tile set.
    #[error("tile {0} has a tile type this program does not know ({1}); use a tile type of the CMS's tile set")]
    UnknownTileType(String, String),
    /// Following the lines comes back to a tile in the same direction.
    #[error("the path runs in a circle at tile {0} and never reaches the exit: check the tiles' rotations")]
    Loops(String),
}

/// The map's tiles by position, with their resolved tile types.
struct Grid<'a> {
    tiles: BTreeMap<Coord, (&'a CmsTile, &'a TileType)>,
}

impl<'a> Grid<'a> {
    fn new(map: &'a CmsMap) -> Result<Self, PathError> {
        let mut tiles = BTreeMap::new();
        for tile in map.tiles.iter() {
            let kind = tile_type(&tile.tile_type)
                .ok_or_else(|| PathError::UnknownTileType(tile.coord().key(), tile.tile_type.id().to_owned()))?;
            tiles.insert(tile.coord(), (tile, kind));
        }
        Ok(Self { tiles })
    }

    fn get(&self, coord: Coord) -> Option<(&'a CmsTile, &'a TileType)> {
        self.tiles.get(&coord).copied()
    }
}

/// The side the line leaves `tile` by when it comes in by `entry` (both in the map's frame).
fn exit_side(tile: &CmsTile, kind: &TileType, entry: Side) -> Option<Side> {
    let turns = tile.quarter_turns();
    kind.exit_for(entry.turned(-turns)).map(|exit| exit.turned(turns))
}

/// The tile reached by leaving `tile` by `exit`: a ramp's level change moves a floor up or down.
fn next_coord(tile: &CmsTile, exit: Side) -> Coord {
    let mut next = tile.coord().beside(exit);
    if tile.level_up == Some(exit) {
        next.z += 1;
    } else if tile.level_down == Some(exit) {
        next.z -= 1;
    }
    next
}

/// Finds the path through `map`.
pub fn find(map: &CmsMap) -> Result<CoursePath, PathError> {
    let grid = Grid::new(map)?;
    let start = map.start_tile;
    let (start_tile, start_kind) = grid.get(start).ok_or_else(|| PathError::NoStartTile(start.key()))?;
    // Like the CMS: the last of the start tile's entries whose line leads to a tile on the map.
    let turns = start_tile.quarter_turns();
    let mut entry = None;
    for side in start_kind.entries().map(|s| s.turned(turns)) {
        if exit_side(start_tile, start_kind, side).is_some_and(|exit| grid.get(next_coord(start_tile, exit)).is_some())
        {
            entry = Some(side);
        }
    }
    let mut path =
        CoursePath { steps: Vec::new(), evacuation_entrance: None, evacuation_exit: None, evacuation_lop_index: None };
    let mut seen = BTreeSet::new();
    let (mut at, mut checkpoints, mut after_zone) = (start, 0, false);
    while let Some((tile, kind)) = grid.get(at) {
        if !seen.insert((at, entry)) {
            return Err(PathError::Loops(at.key()));
        }
        if tile.check_point {
            checkpoints += 1;
        }
        let exit = if kind.is_exit() { None } else { entry.and_then(|e| exit_side(tile, kind, e)) };
        path.steps.push(PathStep { coord: at, entry, exit });
        if kind.is_exit() {
            break;
        }
        let next = exit.map(|e| next_coord(tile, e));
        let next_tile = next.and_then(|n| grid.get(n));
        match next_tile {
            Some((_, next_kind)) if !next_kind.is_evacuation() => {
                entry = exit.map(Side::opposite);
                at = next.unwrap_or(at);
            }
            _ => {
                // The line ends, or runs into the evacuation zone: go on from the tile after the zone.
                if let (Some(next), Some(_), Some(exit)) = (next, next_tile, exit) {
                    path.evacuation_entrance = Some((next, exit.opposite()));
                }
                path.evacuation_lop_index = Some(checkpoints);
                let Some((restart, restart_kind)) = map.start_tile2.and_then(|c| grid.get(c)) else { break };
                if after_zone {
                    break;
                }
                after_zone = true;
                let turns = restart.quarter_turns();
                entry = None;
                for side in restart_kind.entries().map(|s| s.turned(turns)) {
                    let from = restart.coord().beside(side);
                    if grid.get(from).is_some_and(|(_, k)| k.is_evacuation()) {
                        path.evacuation_exit = Some((from, side.opposite()));
                        entry = Some(side);
                        break;
                    }
                }
                at = restart.coord();
            }
        }
    }
    Ok(path)
}

/// What the CMS stores on a tile about the path: positions, next tiles, exit sides.
type StoredPath = (Vec<u32>, Vec<String>, Vec<Option<Side>>);

/// Finds the path and writes it into the map's tiles as the CMS stores it (`index`, `next`, `next_dir`,
/// `evacEntrance`, `evacExit`).
pub fn annotate(map: &mut CmsMap) -> Result<CoursePath, PathError> {
    let path = find(map)?;
    let snapshot = map.clone();
    let grid = Grid::new(&snapshot)?;
    let mut by_coord: BTreeMap<Coord, StoredPath> = BTreeMap::new();
    for (i, step) in path.steps.iter().enumerate() {
        let entry = by_coord.entry(step.coord).or_default();
        entry.0.push(i as u32);
        // The CMS writes the exit side of every visit but the exit tile's, `null` where there is none.
        let on_exit_tile = grid.get(step.coord).is_some_and(|(_, kind)| kind.is_exit());
        if !on_exit_tile {
            entry.2.push(step.exit);
        }
        if let Some(next) = path.steps.get(i + 1) {
            entry.1.push(next.coord.key());
        }
    }
    for tile in map.tiles.iter_mut() {
        let (index, next, next_dir) = by_coord.remove(&tile.coord()).unwrap_or_default();
        tile.index = index;
        tile.next = next;
        tile.next_dir = next_dir;
        tile.evac_entrance = path.evacuation_entrance.filter(|(c, _)| *c == tile.coord()).map(|(_, s)| s.degrees());
        tile.evac_exit = path.evacuation_exit.filter(|(c, _)| *c == tile.coord()).map(|(_, s)| s.degrees());
    }
    Ok(path)
}
