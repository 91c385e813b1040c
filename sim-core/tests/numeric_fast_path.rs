//! Issue 24: the interpreter answers `+ - * /`, comparisons and unary `-` on two plain numbers without its operator
//! protocol, and `min`/`max` of two numbers without argument binding (`vendor/PATCHES.md`, patch 3). The answers
//! must be Python's: every pair of edge-case numbers (64-bit overflow, a zero divisor, 2**53 + 1, -0.0, inf, nan,
//! bool, a long int) under every operator prints exactly what CPython prints, and an error the fast path hands back
//! to the general one still names its line.

#![allow(clippy::unwrap_used)]

mod common;

const PROGRAM: &str = include_str!("data/numeric_operators.py");
/// `python3 sim-core/tests/data/numeric_operators.py` with CPython 3.11.
const CPYTHON_PRINTS: &str = include_str!("data/numeric_operators.cpython.txt");

#[test]
fn every_operator_on_edge_case_numbers_gives_what_cpython_gives() {
    let out = common::run(common::scenario("sandbox", 1.0), common::python(PROGRAM));
    assert!(out.errors.is_empty(), "{:?}", out.errors);
    let printed = common::printed(&out);
    let expected: Vec<&str> = CPYTHON_PRINTS.lines().collect();
    assert_eq!(printed.len(), expected.len(), "line count");
    for (index, (ours, cpython)) in printed.iter().zip(&expected).enumerate() {
        if ours != cpython {
            let a: Vec<&str> = ours.split(' ').collect();
            let b: Vec<&str> = cpython.split(' ').collect();
            let first = a.iter().zip(&b).position(|(x, y)| x != y);
            panic!("line {} differs at item {first:?}:\n ours:    {ours}\n cpython: {cpython}", index + 1);
        }
    }
}

#[test]
fn errors_left_to_the_general_path_keep_their_type_and_line() {
    let source = "a = 2.5\nb = 0\nc = a * 3 + 1\nprint(c > 8, -c)\nd = a / b\n";
    let out = common::run(common::scenario("sandbox", 1.0), common::python(source));
    assert_eq!(common::printed(&out), ["True -8.5"]);
    let error = out.errors.first().expect("a ZeroDivisionError stops the program");
    assert_eq!(error.line, Some(5), "{error:?}");
    assert!(error.detail.contains("ZeroDivisionError"), "{error:?}");

    let overflow = "n = 9223372036854775807\nm = n + 1\nprint(m, m - 1 == n, -(-n - 1))\nprint(1 + 'x')\n";
    let out = common::run(common::scenario("sandbox", 1.0), common::python(overflow));
    assert_eq!(common::printed(&out), ["9223372036854775808 True 9223372036854775808"]);
    let error = out.errors.first().expect("a TypeError stops the program");
    assert_eq!(error.line, Some(4), "{error:?}");
    assert!(error.detail.contains("TypeError"), "{error:?}");
}
