//! Checks on Rescue Line courses: known tiles, sensible turns and places, a
//! start tile, an evacuation zone with a way out, and a path that can be
//! followed from it.

use crate::data::cms::tile_types;
use crate::data::course::Course;

use super::{Checker, Problem};

/// The most obstacles, and the most speed bumps, one tile may have: a brick is at least 10 cm across on a 30 cm
/// tile (and a course file asking for millions would stop the simulator building it).
pub const MAX_ITEMS_PER_TILE: u32 = 4;

pub(crate) fn validate_course(course: &Course) -> Vec<Problem> {
    let mut check = Checker::default();
    check.range("time_limit_secs", course.time_limit_secs, 1.0, crate::data::scenario::MAX_DURATION_SECS, "s");
    if course.tiles.is_empty() {
        check.fail("tiles", "a course needs at least one tile");
    }
    for (i, tile) in course.tiles.iter().enumerate() {
        let at = format!("tiles[{i}]");
        if !tile_types().iter().any(|t| t.image == tile.image()) {
            check.fail(
                format!("{at}.tile"),
                format!(
                    "there is no tile '{}': use a picture name from assets/tiles/cms/ without .png, e.g. tile-0",
                    tile.tile
                ),
            );
        }
        for (field, count) in [("obstacles", tile.obstacles), ("speed_bumps", tile.speed_bumps)] {
            if count > MAX_ITEMS_PER_TILE {
                check.fail(
                    format!("{at}.{field}"),
                    format!(
                        "{:?} has {count} {}: a 30 cm tile holds at most {MAX_ITEMS_PER_TILE}",
                        tile.at,
                        field.replace('_', " ")
                    ),
                );
            }
        }
        // The rules: a checkpoint is a tile without elements (a robot put back there starts on a plain line).
        if tile.checkpoint && (tile.obstacles > 0 || tile.speed_bumps > 0 || tile.ramp) {
            check.fail(
                format!("{at}.checkpoint"),
                format!(
                    "{:?} is a checkpoint with a brick, a speed bump or a ramp on it: the rules keep checkpoints free of elements (a robot put back there starts on a plain line); move the checkpoint or the element",
                    tile.at
                ),
            );
        }
        if tile.ramp_down && !tile.ramp {
            check.fail(
                format!("{at}.ramp_down"),
                format!("{:?} has ramp_down but no ramp: add \"ramp\": true", tile.at),
            );
        }
        if let Some(slope) = tile.ramp_slope_deg {
            if !tile.ramp {
                check.fail(
                    format!("{at}.ramp_slope_deg"),
                    format!("{:?} has a ramp_slope_deg but no ramp: add \"ramp\": true", tile.at),
                );
            }
            check.range(format!("{at}.ramp_slope_deg"), slope, 5.0, 25.0, "°");
        }
        if tile.turns > 3 {
            check.fail(format!("{at}.turns"), format!("{} quarter turns: use 0, 1, 2 or 3", tile.turns));
        }
        if tile.at[0] < 0 || tile.at[1] < 0 || tile.at[0] > 60 || tile.at[1] > 60 {
            check.fail(format!("{at}.at"), format!("{:?}: columns and rows go from 0 to 60", tile.at));
        }
        if course.tiles[..i].iter().any(|other| other.at == tile.at) {
            check.fail(format!("{at}.at"), format!("two tiles at {:?}: keep one", tile.at));
        }
    }
    match course.tile_at(course.start) {
        None => check.fail("start", format!("there is no tile at {:?} to start on", course.start)),
        Some(tile) if tile.is_zone() => check.fail("start", "the start tile cannot be in the evacuation zone"),
        Some(_) => {}
    }
    if let Some(after) = course.after_zone
        && course.tile_at(after).is_none()
    {
        check.fail("after_zone", format!("there is no tile at {after:?}"));
    }
    validate_zone(&mut check, course);
    if check.problems.is_empty() {
        match crate::data::convert::course_path(course) {
            Err(error) => check.fail("tiles", error.to_string()),
            Ok(path) => {
                let Some(last) = path.steps.last() else { return check.problems };
                let at = [last.coord.x, last.coord.y];
                let ends_on_exit = course.tile_at(at).is_some_and(|t| t.tile == "exit");
                let ends_in_zone = path.evacuation_entrance.is_some() && course.after_zone.is_none();
                if !ends_on_exit && !ends_in_zone {
                    let index = course.tiles.iter().position(|t| t.at == at).unwrap_or(0);
                    let how = last.exit.map_or("has no line coming in from the tile before".to_owned(), |side| {
                        format!("leads out of its {} side, where no tile goes on", side.name())
                    });
                    check.fail(
                        format!("tiles[{index}]"),
                        format!(
                            "the line from the start ends at {at:?}: this tile {how}; check the turns of the tiles \
                             around it (the path must reach an exit tile)"
                        ),
                    );
                }
                if let Some(exit_tile) = course.tile_at(at).filter(|t| t.tile == "exit")
                    && let Some(entry) = last.entry
                    && entry != crate::data::cms::Side::Bottom.turned(i32::from(exit_tile.turns))
                {
                    let index = course.tiles.iter().position(|t| t.at == at).unwrap_or(0);
                    let turns = (0..4).find(|&t| crate::data::cms::Side::Bottom.turned(t) == entry).unwrap_or(0);
                    check.fail(
                        format!("tiles[{index}].turns"),
                        format!(
                            "the exit tile at {at:?} is turned so its red line does not meet the line coming in by \
                             its {} side: give it \"turns\": {turns}",
                            entry.name()
                        ),
                    );
                }
            }
        }
    }
    check.problems
}

/// The evacuation zone: victims need one, a zone needs a way out, and evacuation points go in its corners.
fn validate_zone(check: &mut Checker, course: &Course) {
    let has_zone = course.tiles.iter().any(crate::data::course::CourseTile::is_zone);
    if has_zone && course.after_zone.is_none() {
        check.fail(
            "after_zone",
            "the evacuation zone has no way out: set after_zone to the tile next to the zone where the line goes on",
        );
    }
    if !has_zone && course.victims.is_some_and(|v| v.live + v.dead > 0) {
        check.fail("victims", "there are victims but no evacuation zone (ev1/ev2/ev3 tiles) to put them in");
    }
    for (i, tile) in course.tiles.iter().enumerate() {
        if tile.evacuation_point.is_some() && tile.tile != "ev3" {
            check.fail(
                format!("tiles[{i}].evacuation_point"),
                format!("{:?} is not a zone corner (ev3): evacuation points go in the zone's corners", tile.at),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone_course() -> Course {
        crate::data::builtin::course("rescue-zone").expect("the built-in course")
    }

    #[test]
    fn a_zone_without_a_way_out_and_victims_without_a_zone_are_refused() {
        let mut course = zone_course();
        assert!(validate_course(&course).is_empty());
        course.after_zone = None;
        let problems = validate_course(&course);
        assert!(problems.iter().any(|p| p.path == "after_zone" && p.message.contains("no way out")), "{problems:?}");
        let mut plain = crate::data::builtin::course("rescue-first-line").expect("the built-in course");
        plain.victims = Some(crate::data::course::VictimCount { live: 2, dead: 1 });
        assert!(validate_course(&plain).iter().any(|p| p.path == "victims"));
    }

    #[test]
    fn an_evacuation_point_must_be_in_a_corner() {
        let mut course = zone_course();
        let edge = course.tiles.iter().position(|t| t.tile == "ev2").expect("an edge tile");
        course.tiles[edge].evacuation_point = Some(crate::data::course::EvacuationPoint::Green);
        let problems = validate_course(&course);
        assert!(problems.iter().any(|p| p.path == format!("tiles[{edge}].evacuation_point")), "{problems:?}");
    }
}
