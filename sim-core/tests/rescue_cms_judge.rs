//! The Rescue Line referee keeps its run record the way the CMS reads one, on the courses where they had
//! parted: a checkpoint on the start tile (a section of no tiles, so every later section moves up one), a
//! checkpoint on the exit tile (the run still ends there with its bonus), items on the tile before the evacuation
//! zone (scored on entering the zone, not on leaving it), and more victims than the course has (the CMS's judge
//! screen records no more than the map's count). Each run's total is the CMS formula applied to its record.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use serde_json::Value;
use sim_core::rescue::official_score::{CmsRun, MapFacts, score_2025};
use sim_core::{Program, World};

/// Runs `bot:line-pro` on a built-in course changed by `edit`.
fn run_course(name: &str, edit: impl Fn(&mut Value)) -> sim_core::Outcome {
    run_with(name, edit, |_| {})
}

/// Runs `bot:line-pro` on a built-in course changed by `edit`, in its scenario changed by `edit_scenario`.
fn run_with(
    name: &str,
    edit: impl Fn(&mut Value),
    edit_scenario: impl Fn(&mut sim_core::data::scenario::Scenario),
) -> sim_core::Outcome {
    let file = format!("assets/courses/{name}.json");
    let text = std::fs::read_to_string(format!("{}/../{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let mut json: Value = serde_json::from_str(&text).unwrap();
    edit(&mut json);
    let course = sim_core::data::parse_course(&file, &json.to_string()).unwrap();
    let mut scenario = sim_core::builtin::course_scenario(&course).unwrap();
    edit_scenario(&mut scenario);
    let programs = BTreeMap::from([("robot".to_owned(), Program::Builtin { name: "line-pro".to_owned() })]);
    let mut world = World::new(scenario, programs).unwrap();
    world.run_to_end();
    world.outcome()
}

fn tile_mut(course: &mut Value, at: [i64; 2]) -> &mut Value {
    course["tiles"].as_array_mut().unwrap().iter_mut().find(|t| t["at"] == serde_json::json!(at)).unwrap()
}

fn record(outcome: &sim_core::Outcome) -> CmsRun {
    serde_json::from_value(outcome.score["cms_run"].clone()).unwrap()
}

fn rescue_texts(outcome: &sim_core::Outcome) -> Vec<String> {
    outcome
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            sim_core::events::EventKind::Rescue(call) => Some(call.explanation.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_checkpoint_on_the_start_tile_is_a_section_of_its_own_as_the_cms_counts_it() {
    let plain = run_course("rescue-championship", |_| {});
    let start_checkpoint = run_course("rescue-championship", |c| tile_mut(c, [0, 0])["checkpoint"] = true.into());
    let (before, after) = (record(&plain), record(&start_checkpoint));
    assert_eq!(after.lops.len(), before.lops.len() + 1, "one more section: the start's, of no tiles");
    let first = &after.tiles[0].scored_items;
    assert!(first.iter().any(|i| i.item == "checkpoint"), "the CMS lists the start's checkpoint: {first:?}");
    // The same run: the same lacks of progress, one section later; the same score (the zone's LoP counts).
    assert_eq!(after.lops[1..], before.lops[..]);
    assert_eq!(start_checkpoint.score["total"], plain.score["total"], "{}", start_checkpoint.score);
    assert_eq!(plain.score["total"], 517);
    let victim_text =
        |o: &sim_core::Outcome| rescue_texts(o).into_iter().filter(|t| t.contains("multiplied")).collect::<Vec<_>>();
    assert_eq!(victim_text(&start_checkpoint), victim_text(&plain), "the victims' factors read the zone's section");
}

#[test]
fn a_checkpoint_on_the_exit_tile_still_ends_the_run_with_the_exit_bonus() {
    let plain = run_course("rescue-first-line", |_| {});
    let exit_checkpoint = run_course("rescue-first-line", |c| {
        let exit = c["tiles"].as_array_mut().unwrap().iter_mut().find(|t| t["tile"] == "exit").unwrap();
        exit["checkpoint"] = true.into();
    });
    assert_eq!(exit_checkpoint.score["exit"], true, "{}", exit_checkpoint.score);
    assert_eq!(exit_checkpoint.score["lack_of_progress"], 0);
    // The checkpoint pays for the tiles up to the exit, the exit its bonus: 105 as without the checkpoint.
    assert_eq!(exit_checkpoint.score["total"], 105);
    assert_eq!(plain.score["total"], 105);
    assert!(exit_checkpoint.sim_secs < 60.0, "the run ends at the exit: {}", exit_checkpoint.sim_secs);
    let run = record(&exit_checkpoint);
    let official = score_2025(&run, MapFacts { live_victims: 0, evacuation_lop_index: 0 }).unwrap();
    assert_eq!(official.score, 105);
}

#[test]
fn items_on_the_tile_before_the_zone_score_when_the_robot_enters_the_zone() {
    let outcome = run_course("rescue-zone", |c| tile_mut(c, [4, 0])["speed_bumps"] = 1.into());
    let texts = rescue_texts(&outcome);
    let bump = texts.iter().position(|t| t.starts_with("Speed bump crossed on tile [4, 0]")).unwrap();
    let first_victim = texts.iter().position(|t| t.contains("victim on the")).unwrap();
    assert!(bump < first_victim, "the bump scores on the way into the zone, not after it: {texts:#?}");
    let run = record(&outcome);
    let official = score_2025(&run, MapFacts { live_victims: 2, evacuation_lop_index: 1 }).unwrap();
    assert_eq!(i64::try_from(outcome.score["total"].as_u64().unwrap()).unwrap(), official.score);
    assert_eq!(official.raw_score, 105, "5 + checkpoint 10 + bump 10 + exit 60 + last tiles 20");
}

#[test]
fn no_more_victims_are_recorded_than_the_course_has() {
    // The course has 2 live victims; a third silver ball lies on the green point from the start.
    let outcome = run_with(
        "rescue-zone",
        |_| {},
        |scenario| {
            let course = scenario.arena.rescue.as_deref().unwrap().clone();
            let mut balls = sim_core::rescue::zone::victim_placements(&course, scenario.seed);
            let green = sim_core::rescue::zone::evacuation_points(&course)
                .into_iter()
                .find(|p| p.colour == sim_core::data::course::EvacuationPoint::Green)
                .unwrap()
                .centre();
            let mut extra = balls[0].clone();
            (extra.x_cm, extra.y_cm) = (green.x, green.y);
            balls.push(extra);
            scenario.balls = balls;
        },
    );
    let run = record(&outcome);
    let live = run.rescue_order.iter().filter(|r| r.victim_type == sim_core::rescue::official_score::VictimType::Live);
    assert_eq!(live.count(), 2, "{:?}", run.rescue_order);
    let texts = rescue_texts(&outcome);
    assert!(texts.iter().any(|t| t.contains("the course has only 2")), "{texts:#?}");
}
