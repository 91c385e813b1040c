//! Golden state hashes (rapier's `snapshot_portability` style): the cases in
//! `tests/wasm/golden.json` are stepped natively here and must end in exactly
//! the hashes stored there. `cargo xtask test` runs the same cases as
//! wasm32-wasip1 under Node's WASI and checks the same hashes, which proves
//! native and wasm agree bit for bit. If a change alters results on purpose,
//! re-bless with `cargo xtask bless-hashes` and say why in the commit.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{python, run, scenario};
use sim_core::Program;

fn repo_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

fn run_golden_case(case: &serde_json::Value) -> String {
    let name = case["scenario"].as_str().unwrap();
    let mut s = match sim_core::builtin::scenario(name) {
        Some(builtin) => builtin.unwrap(),
        None => {
            let text = std::fs::read_to_string(repo_root().join(name)).unwrap();
            sim_core::data::parse_scenario(name, &text).unwrap()
        }
    };
    s.duration_secs = case["duration_secs"].as_f64().unwrap() as f32;
    s.seed = case["seed"].as_u64().unwrap();
    let mut programs = BTreeMap::new();
    for (slot, file) in case["programs"].as_object().unwrap() {
        let file = file.as_str().unwrap();
        // A `.json` program is a drive by hand, as `arena run --program SLOT=FILE.json` reads it.
        if file.ends_with(".json") {
            let text = std::fs::read_to_string(repo_root().join(file)).unwrap();
            programs.insert(slot.clone(), serde_json::from_str(&text).unwrap());
            continue;
        }
        let program = Program::builtin_from_ref(file).unwrap_or_else(|| Program::Python {
            file_name: Path::new(file).file_name().unwrap().to_string_lossy().into_owned(),
            source: std::fs::read_to_string(repo_root().join(file)).unwrap(),
        });
        programs.insert(slot.clone(), program);
    }
    run(s, programs).state_hash
}

#[test]
#[allow(clippy::disallowed_methods, reason = "comparing the platform functions with libm is the point")]
fn native_math_functions_are_the_ones_wasm_uses() {
    // Without this, math.sin & co. in a Python program differ in the last bit between the
    // C library and wasm's libm for a few percent of inputs (float-shim/src/lib.rs).
    assert!(arena_float_shim::install(), "f64::sin is not libm's: the float shim is not linked");
    for x in [-19.41165923625647_f64, 0.5, 3.0, 1e-3, 123.456] {
        assert_eq!(x.sin().to_bits(), libm::sin(x).to_bits());
        assert_eq!(x.cos().to_bits(), libm::cos(x).to_bits());
        assert_eq!(x.exp().to_bits(), libm::exp(x).to_bits());
        assert_eq!(x.abs().ln().to_bits(), libm::log(x.abs()).to_bits());
        assert_eq!(x.atan2(1.3).to_bits(), libm::atan2(x, 1.3).to_bits());
        assert_eq!(x.abs().powf(1.7).to_bits(), libm::pow(x.abs(), 1.7).to_bits());
    }
}

#[test]
fn golden_hashes_match() {
    arena_float_shim::install();
    let path = repo_root().join("tests/wasm/golden.json");
    let golden: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut actual = serde_json::Map::new();
    let mut mismatches = Vec::new();
    for (name, case) in golden["cases"].as_object().unwrap() {
        let hash = run_golden_case(case);
        if case["state_hash"].as_str() != Some(hash.as_str()) {
            mismatches.push(format!("{name}: expected {}, got {hash}", case["state_hash"]));
        }
        actual.insert(name.clone(), serde_json::Value::String(hash));
    }
    if std::env::var_os("ARENA_BLESS").is_some() {
        let mut blessed = golden.clone();
        for (name, hash) in &actual {
            blessed["cases"][name]["state_hash"] = hash.clone();
        }
        std::fs::write(&path, serde_json::to_string_pretty(&blessed).unwrap() + "\n").unwrap();
        return;
    }
    assert!(mismatches.is_empty(), "golden hashes changed:\n{}", mismatches.join("\n"));
}

#[test]
fn same_seed_gives_the_same_run_and_another_seed_changes_noisy_runs() {
    let noisy = |seed| {
        let mut s = scenario("sandbox", 10.0);
        s.seed = seed;
        s.sensor_noise.distance_cm = 5.0;
        run(s, python(include_str!("../../examples/wanderer.py")))
    };
    let (a, b, c) = (noisy(1), noisy(1), noisy(2));
    assert_eq!(a, b);
    assert_ne!(a.state_hash, c.state_hash);
}

#[test]
fn python_random_is_seeded_by_the_scenario() {
    let program = "import random\nprint(random.randint(1, 1000000))\n";
    let first = run(scenario("sandbox", 0.1), python(program));
    let again = run(scenario("sandbox", 0.1), python(program));
    assert_eq!(first.console, again.console);
    let mut other = scenario("sandbox", 0.1);
    other.seed = 99;
    assert_ne!(run(other, python(program)).console[0].text, first.console[0].text);
}
