//! Determinism across targets: the golden cases run as a wasm32-wasip1 build
//! of `arena` under Node's WASI must give the hashes the native tests check.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, bail};

use crate::{run, step};

/// Builds `arena` for WASI and checks every golden case under Node.
pub fn determinism(root: &Path) -> anyhow::Result<()> {
    ensure_target("wasm32-wasip1")?;
    run("cargo", &["build", "--release", "-p", "arena-cli", "--target", "wasm32-wasip1"])?;
    let wasm = crate::target_dir(root).join("wasm32-wasip1/release/arena.wasm");
    let golden_path = root.join("tests/wasm/golden.json");
    let golden: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&golden_path)?)
        .with_context(|| format!("{} is not valid JSON", golden_path.display()))?;
    let Some(cases) = golden["cases"].as_object() else {
        bail!("{} has no cases", golden_path.display());
    };
    step("golden cases in wasm (node, WASI)");
    let (mut passed, mut failed) = (0, 0);
    for (name, case) in cases {
        let mut args = vec![
            "run".to_owned(),
            case["scenario"].as_str().unwrap_or_default().to_owned(),
            "--json".to_owned(),
            "--duration".to_owned(),
            case["duration_secs"].to_string(),
            "--seed".to_owned(),
            case["seed"].to_string(),
        ];
        for (slot, file) in case["programs"].as_object().into_iter().flatten() {
            args.push("--program".to_owned());
            args.push(format!("{slot}={}", file.as_str().unwrap_or_default()));
        }
        let output = Command::new("node")
            .arg("--no-warnings")
            .arg(root.join("tests/wasm/run-wasi.mjs"))
            .arg(&wasm)
            .arg(root)
            .arg("--")
            .args(&args)
            .output()
            .context("cannot start node (Node.js 20 or newer is needed for the wasm tests)")?;
        let stdout = String::from_utf8_lossy(&output.stdout);
        let actual = serde_json::from_str::<serde_json::Value>(&stdout)
            .ok()
            .and_then(|v| v["state_hash"].as_str().map(str::to_owned));
        let expected = case["state_hash"].as_str().unwrap_or_default();
        match actual {
            Some(hash) if hash == expected => {
                passed += 1;
                println!("wasm {name} ... ok ({hash})");
            }
            other => {
                failed += 1;
                println!(
                    "wasm {name} ... FAILED: expected {expected}, got {other:?}\n{}",
                    String::from_utf8_lossy(&output.stderr)
                );
            }
        }
    }
    println!("wasm determinism: {passed} passed, {failed} failed");
    if failed > 0 || passed == 0 {
        bail!("wasm results differ from native");
    }
    Ok(())
}

/// Installs a rustup target when it is missing (rust-toolchain.toml lists it,
/// but an already-installed toolchain does not always pick new targets up).
pub fn ensure_target(target: &str) -> anyhow::Result<()> {
    let installed = Command::new("rustup").args(["target", "list", "--installed"]).output();
    match installed {
        Ok(output) if String::from_utf8_lossy(&output.stdout).lines().any(|l| l.trim() == target) => Ok(()),
        Ok(_) => run("rustup", &["target", "add", target]),
        // Without rustup the build below reports the missing target itself.
        Err(_) => Ok(()),
    }
}
