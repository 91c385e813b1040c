//! The course editor's tile palette: every CMS tile type sorted into the
//! groups a course designer looks for (straights, curves, gaps, intersections,
//! the seesaw, the exit, the evacuation zone), with the sides its line uses.

use serde::Serialize;

use super::cms::{Side, TileType, tile_types};

/// A palette group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TileGroup {
    /// One line from one side to the opposite side.
    Straight,
    /// One line between two neighbouring sides.
    Curve,
    /// Two lines that do not meet.
    TwoLines,
    /// A line with a gap in it.
    Gap,
    /// A junction or dead end with green markers.
    Intersection,
    /// The seesaw.
    Seesaw,
    /// The red exit line, where a run ends.
    Exit,
    /// Evacuation-zone floor, edge and corner.
    Zone,
}

/// One tile in the palette.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaletteTile {
    /// The name a course uses (`tile` field), e.g. `tile-0`.
    pub tile: String,
    /// Its group.
    pub group: TileGroup,
    /// The sides (unturned) the line touches: `top`, `right`, `bottom`, `left`.
    pub sides: Vec<&'static str>,
}

/// Every tile type, grouped, in the CMS's order within a group.
pub fn palette() -> Vec<PaletteTile> {
    let mut tiles: Vec<PaletteTile> = tile_types()
        .iter()
        .map(|t| PaletteTile {
            tile: t.image.trim_end_matches(".png").to_owned(),
            group: group_of(t),
            sides: t.entries().map(Side::name).collect(),
        })
        .collect();
    tiles.sort_by_key(|t| t.group);
    tiles
}

fn group_of(tile: &TileType) -> TileGroup {
    let sides: Vec<Side> = tile.entries().collect();
    if tile.is_evacuation() {
        TileGroup::Zone
    } else if tile.is_exit() {
        TileGroup::Exit
    } else if tile.seesaw > 0 || tile.image == "seesaw.png" {
        TileGroup::Seesaw
    } else if tile.intersections > 0 {
        TileGroup::Intersection
    } else if tile.gaps > 0 {
        TileGroup::Gap
    } else if sides.len() > 2 {
        TileGroup::TwoLines
    } else if sides.len() == 2 && sides[0].opposite() == sides[1] {
        TileGroup::Straight
    } else {
        TileGroup::Curve
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(tile: &str) -> Option<TileGroup> {
        palette().into_iter().find(|t| t.tile == tile).map(|t| t.group)
    }

    #[test]
    fn every_tile_type_is_in_the_palette_once() {
        let list = palette();
        assert_eq!(list.len(), tile_types().len());
        let mut names: Vec<&str> = list.iter().map(|t| t.tile.as_str()).collect();
        names.dedup();
        assert_eq!(names.len(), list.len());
    }

    #[test]
    fn tiles_land_in_the_groups_a_designer_expects() {
        assert_eq!(group("tile-0"), Some(TileGroup::Straight));
        assert_eq!(group("tile-3"), Some(TileGroup::Curve));
        assert_eq!(group("tile-4"), Some(TileGroup::TwoLines));
        assert_eq!(group("tile-11"), Some(TileGroup::Gap));
        assert_eq!(group("tile-31"), Some(TileGroup::Intersection));
        assert_eq!(group("seesaw"), Some(TileGroup::Seesaw));
        assert_eq!(group("exit"), Some(TileGroup::Exit));
        assert_eq!(group("ev3"), Some(TileGroup::Zone));
    }
}
