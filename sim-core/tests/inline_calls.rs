//! Issue 24: robot calls answered inside the interpreter's loop (`vendor/PATCHES.md`) give the same run as when
//! every call suspends the interpreter — events, console lines and their times, errors with their lines, the state
//! hash — for the programs where the two paths could part: printing between calls, a `wait` that crosses a tick,
//! a robot error caught by `try`, keyword arguments, calls inside functions and recursion, a call from inside a
//! native helper (`sorted`'s key), a missing sensor, a budget error the program swallows.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use sim_core::brain::PythonLimits;
use sim_core::outcome::Outcome;
use sim_core::{Program, World};

fn run_with(scenario: &str, secs: f32, programs: &BTreeMap<String, Program>, inline: bool) -> Outcome {
    let limits = PythonLimits { answer_calls_inline: inline, ..PythonLimits::default() };
    let mut world = World::with_limits(common::scenario(scenario, secs), programs.clone(), limits).unwrap();
    world.run_to_end();
    world.outcome()
}

/// The run with calls answered inline and with every call suspended, which must be the same.
fn both(scenario: &str, secs: f32, source: &str) -> Outcome {
    let programs = common::python(source);
    let inline = run_with(scenario, secs, &programs, true);
    let suspended = run_with(scenario, secs, &programs, false);
    let show = |o: &Outcome| serde_json::to_string_pretty(&(&o.events, &o.console, &o.errors, &o.robots)).unwrap();
    assert_eq!(show(&inline), show(&suspended), "inline and suspended runs differ for:\n{source}");
    assert_eq!(inline.state_hash, suspended.state_hash, "{source}");
    inline
}

#[test]
fn printing_between_calls_and_waits_across_ticks_keep_their_times() {
    let out = both(
        "line-oval",
        1.0,
        "n = 0\nwhile True:\n    v = light(0)\n    print('light', v, time())\n    n += 1\n    if n % 3 == 0:\n        wait(37)\n    print('after', time())\n",
    );
    assert!(out.console.len() > 20, "{:?}", out.console.len());
}

#[test]
fn robot_errors_caught_by_try_and_keyword_arguments() {
    let out = both(
        "sandbox",
        0.5,
        "caught = 0\nfor i in range(50):\n    try:\n        drive(direction_deg='left', speed=10)\n    except TypeError as e:\n        caught += 1\n    try:\n        wait(-5)\n    except ValueError:\n        caught += 1\n    drive(direction_deg=0, speed=20, turn=5)\n    wait(3)\nprint('caught', caught)\n",
    );
    assert!(common::printed(&out).iter().any(|l| l == "caught 100"), "{:?}", common::printed(&out));
}

#[test]
fn calls_inside_functions_and_recursion_and_native_helpers() {
    both(
        "line-oval",
        0.5,
        "def depth(n):\n    if n == 0:\n        return light(0)\n    return depth(n - 1) + 0\n\nwhile True:\n    print(depth(30))\n    try:\n        print(sorted([2, 1], key=lambda i: light(0)))\n    except Exception as e:\n        print(type(e).__name__)\n    wait(5)\n",
    );
}

#[test]
fn a_missing_sensor_stops_the_program_at_the_same_time_and_line() {
    let out = both(
        "line-oval",
        1.0,
        "for i in range(20):\n    light(0)\n    wait(7)\ntry:\n    ball()\nexcept Exception:\n    print('caught')\n",
    );
    let error = out.errors.first().expect("stopped");
    assert_eq!(error.line, Some(5), "{error:?}");
}

#[test]
fn a_swallowed_budget_error_stops_the_program_at_its_next_call() {
    let out = both(
        "sandbox",
        5.0,
        "while True:\n    try:\n        while True:\n            pass\n    except Exception:\n        print('swallowed')\n    light(0)\n",
    );
    assert!(!out.errors.is_empty(), "the program is stopped");
}
