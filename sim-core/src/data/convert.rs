//! Converting between our courses (`data::course::Course`) and the official
//! CMS's maps (`cms::CmsMap`): `arena course import` and `arena course export`.
//! Both use the same grid (column `x`, row `y` downward), so a tile keeps its
//! place; tile types are named by their picture (`tile-0` is the CMS's
//! `tile-0.png`), rotations are quarter turns instead of degrees.

use super::cms::{CmsMap, CmsTile, CmsTiles, Coord, TileItems, TileTypeRef, Victims, tile_type, tile_types};
use super::path::{self, CoursePath, PathError};
use crate::data::course::{Course, CourseTile, VictimCount};

/// The CMS's built-in tile set (`Default(2022)`), which every tile type here belongs to.
pub const DEFAULT_TILE_SET: &str = "5c19d2439590f2d68b15b302";

/// Why a course or map could not be converted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// A tile type this program has no picture for.
    #[error("tile {at}: there is no tile type '{name}' (use a picture name from assets/tiles/cms/, e.g. tile-0)")]
    UnknownTile {
        /// `x,y` of the tile.
        at: String,
        /// The unknown name or id.
        name: String,
    },
    /// A map with several floors: a 2D simulator cannot lay them over each other.
    #[error("tile {0} is on floor {1}: maps with several floors cannot be shown in 2D yet; flatten the map in the CMS")]
    SeveralFloors(String, i32),
    /// Two tiles in one place.
    #[error("two tiles at {0}: keep one")]
    Overlap(String),
    /// The path cannot be followed.
    #[error(transparent)]
    Path(#[from] PathError),
}

/// Reads a CMS map as a course, with the evacuation zone's way in and out found by the path. The course is named
/// `name`, or the map's own name when that is `None`.
pub fn course_from_cms(map: &CmsMap, name: Option<&str>) -> Result<Course, ConvertError> {
    let mut tiles: Vec<CourseTile> = Vec::new();
    for tile in map.tiles.iter() {
        let at = format!("{},{}", tile.x, tile.y);
        if tile.z != 0 {
            return Err(ConvertError::SeveralFloors(at, tile.z));
        }
        let kind = tile_type(&tile.tile_type)
            .ok_or_else(|| ConvertError::UnknownTile { at: at.clone(), name: tile.tile_type.id().to_owned() })?;
        if tiles.iter().any(|t| t.at == [tile.x, tile.y]) {
            return Err(ConvertError::Overlap(at));
        }
        tiles.push(CourseTile {
            at: [tile.x, tile.y],
            tile: kind.image.trim_end_matches(".png").to_owned(),
            turns: u8::try_from(tile.quarter_turns()).unwrap_or(0),
            checkpoint: tile.check_point,
            obstacles: tile.items.obstacles,
            speed_bumps: tile.items.speedbumps,
            ramp: tile.items.ramp_points,
            ramp_down: false,
            ramp_slope_deg: None,
            zone_entrance: None,
            zone_exit: None,
            evacuation_point: None,
        });
    }
    tiles.sort_by_key(|t| (t.at[1], t.at[0]));
    let after_zone = map.start_tile2.filter(|c| tiles.iter().any(|t| t.at == [c.x, c.y])).map(|c| [c.x, c.y]);
    let name = match name {
        Some(name) => name.to_owned(),
        None if map.name.trim().is_empty() => "imported".to_owned(),
        None => map.name.clone(),
    };
    // The size the tiles need: one past the furthest column and row.
    let furthest = |axis: usize| tiles.iter().map(|t| t.at[axis] + 1).max().unwrap_or(0);
    let reach = [u32::try_from(furthest(0)).unwrap_or(0), u32::try_from(furthest(1)).unwrap_or(0)];
    let mut course = Course {
        name,
        description: format!("Imported from the RCJ CMS map '{}'.", map.name),
        time_limit_secs: map.duration as f32,
        tiles,
        start: [map.start_tile.x, map.start_tile.y],
        after_zone,
        victims: Some(VictimCount { live: map.victims.live, dead: map.victims.dead }),
        random: None,
        cms_size: ([map.width, map.length] != reach).then_some([map.width.max(reach[0]), map.length.max(reach[1])]),
    };
    mark_zone_sides(&mut course)?;
    Ok(course)
}

/// Whether `text` is a map exported from the CMS (it has `startTile`) rather than one of our courses.
pub fn looks_like_cms_map(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| v.get("startTile").is_some())
}

/// Reads a course file's text, either our course format or a CMS map export (named as the map is).
/// The error names the file and the field.
pub fn course_from_text(file: &str, text: &str) -> Result<Course, String> {
    if looks_like_cms_map(text) {
        let map: CmsMap = crate::data::parse_strict(file, text).map_err(|e| format!("{e} (not a CMS map export?)"))?;
        return course_from_cms(&map, None).map_err(|e| format!("{file}: {e}"));
    }
    crate::data::parse_course(file, text).map_err(|e| e.to_string())
}

/// Writes a course as a CMS map (the map editor's export, path fields filled in as the CMS computes them).
pub fn course_to_cms(course: &Course) -> Result<CmsMap, ConvertError> {
    let mut map = bare_map(course)?;
    path::annotate(&mut map)?;
    Ok(map)
}

/// The path through `course`.
pub fn course_path(course: &Course) -> Result<CoursePath, ConvertError> {
    Ok(path::find(&bare_map(course)?)?)
}

/// Sets each zone tile's `zone_entrance` / `zone_exit` from the path.
pub fn mark_zone_sides(course: &mut Course) -> Result<CoursePath, ConvertError> {
    let path = course_path(course)?;
    for tile in &mut course.tiles {
        let here =
            |found: Option<(Coord, super::cms::Side)>| found.filter(|(c, _)| [c.x, c.y] == tile.at).map(|(_, s)| s);
        tile.zone_entrance = here(path.evacuation_entrance);
        tile.zone_exit = here(path.evacuation_exit);
    }
    Ok(path)
}

fn bare_map(course: &Course) -> Result<CmsMap, ConvertError> {
    let mut tiles = std::collections::BTreeMap::new();
    for tile in &course.tiles {
        let image = tile.image();
        let kind = tile_types().iter().find(|t| t.image == image).ok_or_else(|| ConvertError::UnknownTile {
            at: format!("{},{}", tile.at[0], tile.at[1]),
            name: tile.tile.clone(),
        })?;
        let coord = Coord { x: tile.at[0], y: tile.at[1], z: 0 };
        let placed = CmsTile {
            x: coord.x,
            y: coord.y,
            z: 0,
            tile_type: TileTypeRef::Full(kind.clone()),
            rot: i32::from(tile.turns % 4) * 90,
            items: TileItems { obstacles: tile.obstacles, speedbumps: tile.speed_bumps, ramp_points: tile.ramp },
            check_point: tile.checkpoint,
            level_up: None,
            level_down: None,
            index: Vec::new(),
            next: Vec::new(),
            next_dir: Vec::new(),
            evac_entrance: None,
            evac_exit: None,
        };
        if tiles.insert(coord.key(), placed).is_some() {
            return Err(ConvertError::Overlap(format!("{},{}", coord.x, coord.y)));
        }
    }
    let (c0, r0, columns, rows) = course.extent();
    let [width, length] = course.cms_size.unwrap_or_default();
    let counts = course.cms_victims();
    Ok(CmsMap {
        name: course.name.clone(),
        width: u32::try_from(c0 + columns).unwrap_or(0).max(width),
        length: u32::try_from(r0 + rows).unwrap_or(0).max(length),
        height: 1,
        duration: libm::roundf(course.time_limit_secs) as u32,
        finished: true,
        start_tile: Coord { x: course.start[0], y: course.start[1], z: 0 },
        // The CMS's upload reads `startTile2.x` whatever the map: `-1` everywhere is its "no zone".
        start_tile2: Some(course.after_zone.map_or(Coord { x: -1, y: -1, z: -1 }, |[x, y]| Coord { x, y, z: 0 })),
        victims: Victims { live: counts.live, dead: counts.dead },
        tile_set: Some(DEFAULT_TILE_SET.to_owned()),
        tiles: CmsTiles::Keyed(tiles),
    })
}
