//! The data layer (`sim-core/src/data/`) depends on nothing above it: its files name only `crate::data` and the
//! `crate::geometry` leaf, so loading and checking data never reaches into the referees, brains or the world.

#![allow(clippy::unwrap_used)]

use std::path::Path;

fn rust_files(dir: &Path, found: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, found);
        } else if path.extension().is_some_and(|e| e == "rs") {
            found.push(path);
        }
    }
}

#[test]
fn the_data_layer_uses_only_itself_and_geometry() {
    let mut files = Vec::new();
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src/data"), &mut files);
    assert!(files.len() > 10, "{files:?}");
    let mut upward = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for (i, _) in code.match_indices("crate::") {
                let rest = &code[i + "crate::".len()..];
                if !(rest.starts_with("data") || rest.starts_with("geometry")) {
                    upward.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(upward.is_empty(), "the data layer reaches above itself:\n{}", upward.join("\n"));
}
