//! A replay written after a run re-simulates to the same hash and frames.

#![allow(clippy::unwrap_used)]

mod common;

use common::{python, scenario};
use sim_core::World;
use sim_core::replay::Replay;

#[test]
fn replay_round_trip_matches() {
    let mut world =
        World::new(scenario("line-oval", 5.0), python(include_str!("../../examples/line_follower.py"))).unwrap();
    world.run_to_end();
    let replay = Replay::from_world(&world);
    assert_eq!(replay.frames.frame_count(), 501);
    let text = serde_json::to_string(&replay).unwrap();
    let parsed = Replay::parse("test.replay.json", &text).unwrap();
    assert_eq!(parsed, replay);
    let check = parsed.verify("test.replay.json").unwrap();
    assert!(check.matches(), "{check:?}");
}

#[test]
fn a_tampered_replay_does_not_verify() {
    let mut world =
        World::new(scenario("line-oval", 2.0), python(include_str!("../../examples/line_follower.py"))).unwrap();
    world.run_to_end();
    let mut replay = Replay::from_world(&world);
    if let sim_core::Program::Python { source, .. } = replay.programs.get_mut("robot").unwrap() {
        *source = source.replace("SPEED = 30", "SPEED = 31");
    }
    let check = replay.verify("tampered").unwrap();
    assert!(!check.matches());
    assert!(check.first_differing_frame.is_some());
}

#[test]
fn a_newer_format_is_refused_with_a_clear_message() {
    let err = Replay::parse("new.json", r#"{"format": "junior-arena-replay", "format_version": 99}"#).unwrap_err();
    assert!(err.to_string().contains("newer"), "{err}");
    let err = Replay::parse("other.json", r#"{"hello": 1}"#).unwrap_err();
    assert!(err.to_string().contains("not a Junior Arena replay"), "{err}");
}
