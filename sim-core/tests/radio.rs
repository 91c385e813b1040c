//! Team radio (`send`, `receive`): who hears a message, when it arrives, what it may carry, and what a program that
//! sends the wrong thing is told.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::scenario;
use sim_core::outcome::Outcome;
use sim_core::{Program, World};

fn programs(slots: &[(&str, &str)]) -> BTreeMap<String, Program> {
    slots
        .iter()
        .map(|(slot, source)| {
            ((*slot).to_owned(), Program::Python { file_name: format!("{slot}.py"), source: (*source).to_owned() })
        })
        .collect()
}

fn run(name: &str, secs: f32, slots: &[(&str, &str)]) -> Outcome {
    let mut world = World::new(scenario(name, secs), programs(slots)).unwrap();
    world.run_to_end();
    world.outcome()
}

fn printed_by(outcome: &Outcome, slot: &str) -> Vec<String> {
    outcome.console.iter().filter(|l| l.slot == slot).map(|l| l.text.clone()).collect()
}

/// Waits for a message, up to a second, and prints it with how long it took.
const LISTEN: &str = "start = time()\nheard = None\nwhile heard is None and time() - start < 1000:\n    heard = receive()\n    wait(5)\nprint(heard)\nprint(receive())\n";

#[test]
fn a_team_mate_hears_a_message_once_and_an_opponent_never() {
    let outcome = run(
        "soccer-2v2",
        1.5,
        &[
            ("yellow1", "send(42)\nsend(\"attack\")\nwhile True:\n    wait(100)\n"),
            ("yellow2", LISTEN),
            ("blue1", LISTEN),
        ],
    );
    // The newest message of the tick wins, and a second receive() gives None: nothing new came.
    assert_eq!(printed_by(&outcome, "yellow2"), vec!["attack", "None"]);
    assert_eq!(printed_by(&outcome, "blue1"), vec!["None", "None"], "the other team must not hear yellow's radio");
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
}

#[test]
fn a_message_arrives_at_the_end_of_the_tick_it_was_sent_in() {
    // robot2 runs after robot1 in a tick and robot1 before robot2: both hear the other only in the next tick, so the
    // robots' order in the scenario never decides what one hears.
    let talk = "send(time())\nwait(10)\nprint(receive())\n";
    let outcome = run(
        "sandbox-four",
        0.1,
        &[("robot1", talk), ("robot2", talk), ("robot3", "wait(1)\n"), ("robot4", "wait(1)\n")],
    );
    assert_eq!(printed_by(&outcome, "robot1"), vec!["0"]);
    assert_eq!(printed_by(&outcome, "robot2"), vec!["0"]);
}

#[test]
fn numbers_keep_their_type_and_floats_their_value() {
    let outcome = run(
        "soccer-2v2",
        0.5,
        &[
            ("yellow1", "send(2.5)\nwait(20)\nsend(-7)\nwait(20)\nsend(\"\")\n"),
            (
                "yellow2",
                "wait(15)\na = receive()\nwait(20)\nb = receive()\nwait(20)\nc = receive()\nprint(a, type(a).__name__)\nprint(b + 1)\nprint(repr(c))\n",
            ),
        ],
    );
    assert_eq!(printed_by(&outcome, "yellow2"), vec!["2.5 float", "-6", "''"]);
}

#[test]
fn wrong_messages_are_explained_with_their_line() {
    for (source, expected) in [
        ("wait(1)\nsend([1, 2, 3])\n", "a number or a text"),
        ("wait(1)\nsend(None)\n", "a number or a text"),
        ("wait(1)\nsend(True)\n", "a number or a text"),
        ("wait(1)\nsend(\"x\" * 41)\n", "at most 40 characters"),
        ("wait(1)\nsend(float(\"nan\"))\n", "not nan"),
        ("wait(1)\nsend()\n", "send()"),
        ("wait(1)\nreceive(1)\n", "receive()"),
    ] {
        let outcome = run("soccer-2v2", 0.2, &[("yellow1", source)]);
        let error = outcome.errors.first().unwrap_or_else(|| panic!("no error for {source:?}"));
        assert_eq!(error.line, Some(2), "{source:?}: {error:?}");
        assert!(error.message.contains(expected), "{source:?}: {}", error.message);
    }
}

#[test]
fn a_robot_that_sends_every_call_changes_nothing_but_robot_time() {
    // The radio holds one message per robot: a flood is no more than the last message.
    let flood = "while True:\n    send(\"spam\")\n";
    let outcome =
        run("soccer-2v2", 2.0, &[("yellow1", flood), ("yellow2", "wait(1500)\nprint(receive())\nprint(receive())\n")]);
    assert_eq!(printed_by(&outcome, "yellow2"), vec!["spam", "None"]);
    assert!(outcome.errors.is_empty(), "{:?}", outcome.errors);
}
