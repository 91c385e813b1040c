//! The official CMS's map format, path finder and 2025 score, checked against
//! the worked example in `assets/courses/cms-example-6x5.json` (a map in the
//! CMS map editor's export format, its path checked with the CMS's own
//! `pathFinder.js`) and a fully scored run on it whose official score the CMS's
//! `scoreCalculatorRules/2025.js` gives as raw 155 × 2.744 = 425.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use sim_core::rescue::cms::{CmsMap, Side};
use sim_core::rescue::official_score::{CmsRun, MapFacts, OfficialScore, score_2025};
use sim_core::rescue::path;

const EXAMPLE_MAP: &str = include_str!("../../assets/courses/cms-example-6x5.json");
const EXAMPLE_RUN: &str = include_str!("data/cms-example-run-max.json");

fn score(run: &CmsRun, live_victims: u32, evacuation_lop_index: usize) -> OfficialScore {
    score_2025(run, MapFacts { live_victims, evacuation_lop_index }).unwrap()
}

fn example_map() -> CmsMap {
    serde_json::from_str(EXAMPLE_MAP).unwrap()
}

#[test]
fn the_path_through_the_example_map_is_the_one_the_cms_computed() {
    let stored = example_map();
    let mut map = stored.clone();
    for tile in map.tiles.iter_mut() {
        tile.index.clear();
        tile.next.clear();
        tile.next_dir.clear();
        tile.evac_entrance = None;
        tile.evac_exit = None;
    }
    let found = path::annotate(&mut map).unwrap();
    assert_eq!(found.steps.len(), 9, "start, 5 tiles to the zone, 2 after it and the exit");
    for (ours, theirs) in map.tiles.iter().zip(stored.tiles.iter()) {
        assert_eq!(ours.index, theirs.index, "index of tile {}", ours.coord().key());
        assert_eq!(ours.next, theirs.next, "next of tile {}", ours.coord().key());
        assert_eq!(ours.next_dir, theirs.next_dir, "next_dir of tile {}", ours.coord().key());
        assert_eq!(ours.evac_entrance, theirs.evac_entrance, "evacEntrance of tile {}", ours.coord().key());
        assert_eq!(ours.evac_exit, theirs.evac_exit, "evacExit of tile {}", ours.coord().key());
    }
    assert_eq!(found.evacuation_lop_index, Some(1), "one checkpoint before the zone");
    assert_eq!(found.steps[4].exit, Some(Side::Bottom));
}

#[test]
fn a_map_survives_reading_and_writing_unchanged() {
    let map = example_map();
    let written = serde_json::to_string_pretty(&map).unwrap();
    let again: CmsMap = serde_json::from_str(&written).unwrap();
    assert_eq!(map, again);
    let original: serde_json::Value = serde_json::from_str(EXAMPLE_MAP).unwrap();
    let ours: serde_json::Value = serde_json::from_str(&written).unwrap();
    assert_eq!(original, ours, "every field the CMS wrote is written back");
}

#[test]
fn the_example_run_scores_what_the_official_cms_gives() {
    let run: CmsRun = serde_json::from_str(EXAMPLE_RUN).unwrap();
    let expected: serde_json::Value =
        serde_json::from_str::<serde_json::Value>(EXAMPLE_RUN).unwrap()["expected_2025"].clone();
    let lop_index = path::find(&example_map()).unwrap().evacuation_lop_index.unwrap();
    let score = score(&run, 2, lop_index);
    assert_eq!(score.raw_score as u64, expected["raw_score"].as_u64().unwrap());
    assert_eq!(score.score as u64, expected["score"].as_u64().unwrap());
    assert!((score.multiplier - expected["multiplier"].as_f64().unwrap()).abs() < 1e-9);
}

#[test]
fn lack_of_progress_lowers_tile_points_exit_bonus_and_victim_multipliers() {
    let mut run: CmsRun = serde_json::from_str(EXAMPLE_RUN).unwrap();
    // One LoP before the checkpoint, two in the zone's section.
    run.lops = vec![1, 2];
    let score = score(&run, 2, 1);
    // Checkpoint: 2 tiles × (5 − 2) = 6; items 50; exit: 60 − 15 = 45 and 6 tiles × max(5 − 4, 0) = 6; show-up 5.
    assert_eq!(score.raw_score, 6 + 50 + 45 + 6 + 5);
    // Each victim: max(1.40 − 0.10, 1.25) = 1.30.
    assert!((score.multiplier - 1.3 * 1.3 * 1.3).abs() < 1e-9);
}

#[test]
fn a_dead_victim_counts_only_after_every_live_one_and_wrong_zones_do_not_count() {
    let mut run: CmsRun = serde_json::from_str(EXAMPLE_RUN).unwrap();
    run.rescue_order.rotate_right(1); // dead first, then the two live ones
    assert!((score(&run, 2, 1).multiplier - 1.4 * 1.4).abs() < 1e-9, "the early dead victim is not counted");
    run.rescue_order.rotate_left(1);
    run.rescue_order[0].zone_type = Some(sim_core::rescue::official_score::ZoneType::Red); // a live victim in the red zone
    assert!((score(&run, 2, 1).multiplier - 1.4).abs() < 1e-9, "only the second live one counts; the dead one waits");
}

#[test]
fn a_cms_map_becomes_a_course_and_back_with_the_same_path() {
    use sim_core::rescue::convert::{course_from_cms, course_to_cms};
    let stored = example_map();
    let course = course_from_cms(&stored, Some("example")).unwrap();
    assert_eq!(course.tiles.len(), 21);
    assert_eq!(course.start, [0, 0]);
    assert_eq!(course.after_zone, Some([0, 3]));
    // The zone is entered at (4, 2) from above and left at (1, 3) to the west, as the CMS found.
    let entrance = course.tile_at([4, 2]).unwrap();
    assert_eq!(entrance.zone_entrance, Some(Side::Top));
    assert_eq!(course.tile_at([1, 3]).unwrap().zone_exit, Some(Side::Left));
    let back = course_to_cms(&course).unwrap();
    for theirs in stored.tiles.iter() {
        let ours = back.tiles.iter().find(|t| t.coord() == theirs.coord()).unwrap();
        assert_eq!(ours.tile_type.id(), theirs.tile_type.id());
        assert_eq!((ours.rot, ours.check_point, ours.items), (theirs.rot, theirs.check_point, theirs.items));
        assert_eq!((&ours.index, &ours.next, &ours.next_dir), (&theirs.index, &theirs.next, &theirs.next_dir));
        assert_eq!((ours.evac_entrance, ours.evac_exit), (theirs.evac_entrance, theirs.evac_exit));
    }
}

#[test]
fn the_first_built_in_course_runs_from_its_start_to_the_exit() {
    let course = sim_core::builtin::course("rescue-first-line").unwrap();
    let path = sim_core::rescue::convert::course_path(&course).unwrap();
    assert_eq!(path.steps.len(), 9);
    let last = path.steps.last().unwrap().coord;
    assert_eq!(course.tile_at([last.x, last.y]).unwrap().tile, "exit");
}

#[test]
fn a_course_with_a_broken_path_is_refused_with_the_tile_named() {
    let text = include_str!("../../assets/courses/rescue-first-line.json")
        .replace(r#""tile": "tile-12" }"#, r#""tile": "tile-12", "turns": 2 }"#);
    let error = sim_core::data::parse_course("my-course.json", &text).unwrap_err().to_string();
    assert!(
        error.contains("my-course.json: at `tiles[3]`") && error.contains("the line from the start ends at [3, 0]"),
        "{error}"
    );
    let text = include_str!("../../assets/courses/rescue-first-line.json").replace("tile-70", "tile-700");
    let error = sim_core::data::parse_course("my-course.json", &text).unwrap_err().to_string();
    assert!(error.contains("tiles[6].tile") && error.contains("tile-700"), "{error}");
}

#[test]
fn a_map_with_the_cms_null_exit_side_reads_and_keeps_it() {
    // The CMS writes `next_dir: [null]` where a tile is entered from a side without a line.
    let mut value: serde_json::Value = serde_json::from_str(EXAMPLE_MAP).unwrap();
    value["tiles"]["0,0,0"]["next_dir"] = serde_json::json!([null]);
    let map: CmsMap = serde_json::from_value(value).unwrap();
    assert!(map.tiles.iter().any(|t| t.next_dir == [None]));
    let course = sim_core::rescue::convert::course_from_cms(&map, None).unwrap();
    assert_eq!(course.name, map.name, "an imported course keeps the map's name");
    let written: serde_json::Value = serde_json::to_value(&map).unwrap();
    assert!(written["tiles"].as_object().unwrap().values().any(|t| t["next_dir"] == serde_json::json!([null])));
}

#[test]
fn an_exported_course_without_a_zone_says_so_the_way_the_cms_reads_it() {
    let course = sim_core::builtin::course("rescue-first-line").unwrap();
    let map = serde_json::to_value(sim_core::rescue::convert::course_to_cms(&course).unwrap()).unwrap();
    assert_eq!(map["startTile2"], serde_json::json!({ "x": -1, "y": -1, "z": -1 }));
    assert_eq!(map["victims"], serde_json::json!({ "live": 0, "dead": 0 }));
}
