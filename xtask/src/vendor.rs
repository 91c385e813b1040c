//! The vendored interpreter (`vendor/monty`, `vendor/monty-types`, used through `[patch.crates-io]`): a check that
//! each is exactly the registry's published crate plus `vendor/monty.patch`, and the task that writes that patch from
//! the vendored trees after a change. See `vendor/PATCHES.md`.
//!
//! The published crates come from cargo itself (a throw-away project that depends on them, outside this workspace),
//! so they are the registry's bytes, checked against the index's checksums; the comparison is byte for byte over the
//! files kept in the vendored copies ([`KEPT`]): the crates' own tests are not built here and are left out.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};

use crate::step;

/// The vendored crates, at the version the workspace pins.
const CRATES: [(&str, &str); 2] = [("monty", "1.4.0"), ("monty-types", "1.4.0")];

/// What a vendored copy keeps of a published crate (the rest — tests, test data, cargo's own marker files — is not
/// built by this workspace).
const KEPT: [&str; 4] = ["src", "Cargo.toml", "Cargo.toml.orig", "README.md"];

/// The one patch over both crates (paths `a/a/monty/…`, `b/b/monty-types/…`: `git apply -p2` in a folder holding both).
const PATCH: &str = "vendor/monty.patch";

/// `cargo xtask test`'s step: every vendored file is the published one with the patch applied, and nothing is added or
/// missing.
pub fn check(root: &Path) -> anyhow::Result<()> {
    step(&format!("vendored monty = the registry's {} plus {PATCH}", CRATES[0].1));
    let (scratch, expected) = expected_trees(root)?;
    let (mut problems, mut compared) = (Vec::new(), 0);
    for (name, _) in CRATES {
        let want = files(&expected.join(name))?;
        let have = files(&root.join("vendor").join(name))?;
        compared += have.len();
        problems.extend(differences(name, &want, &have));
    }
    let _ = std::fs::remove_dir_all(&scratch);
    if !problems.is_empty() {
        bail!(
            "the vendored interpreter is not the published crate plus {PATCH}:\n  {}\n\
             After changing vendor/, run `cargo xtask vendor-patch` to write the patch again (and say why in vendor/PATCHES.md).",
            problems.join("\n  ")
        );
    }
    println!("vendored trees match ({compared} files)");
    Ok(())
}

/// Every file of `want` (the published crate plus the patch) that `have` (the vendored copy of crate `name`) lacks
/// or holds otherwise, and every file `have` has beyond it.
fn differences(name: &str, want: &BTreeMap<String, Vec<u8>>, have: &BTreeMap<String, Vec<u8>>) -> Vec<String> {
    let mut problems = Vec::new();
    for (path, bytes) in want {
        match have.get(path) {
            None => problems.push(format!("vendor/{name}/{path} is missing")),
            Some(b) if b != bytes => {
                problems.push(format!("vendor/{name}/{path} differs from the published file plus the patch"))
            }
            Some(_) => {}
        }
    }
    problems.extend(have.keys().filter(|p| !want.contains_key(*p)).map(|p| format!("vendor/{name}/{p} is extra")));
    problems
}

/// `cargo xtask vendor-patch`: writes `vendor/monty.patch`, the difference from the published crates to the vendored
/// trees (empty when they are the same).
pub fn write_patch(root: &Path) -> anyhow::Result<()> {
    let scratch = scratch_dir()?;
    let published = scratch.join("a");
    for (name, version) in CRATES {
        copy_kept(&published_source(&scratch, name, version)?, &published.join(name))?;
    }
    let vendored = scratch.join("b");
    for (name, _) in CRATES {
        copy_kept(&root.join("vendor").join(name), &vendored.join(name))?;
    }
    step(&format!("git diff --no-index (published → vendor/) > {PATCH}"));
    let output = Command::new("git")
        .args(["diff", "--no-index", "--no-color", "--", "a", "b"])
        .current_dir(&scratch)
        .output()
        .context("cannot run git")?;
    // `git diff --no-index` exits 1 when the trees differ.
    if output.status.code().is_none_or(|c| c > 1) {
        bail!("git diff failed: {}", String::from_utf8_lossy(&output.stderr));
    }
    // Its paths read `a/a/monty/src/x.rs` and `b/b/monty/src/x.rs`: applied with -p2 from a folder holding both crates.
    let text = String::from_utf8(output.stdout).context("the patch is not UTF-8")?;
    std::fs::write(root.join(PATCH), &text)?;
    let _ = std::fs::remove_dir_all(&scratch);
    println!("{PATCH}: {} lines", text.lines().count());
    Ok(())
}

/// The published crates' kept files with the patch applied, in a scratch folder outside the repository (the scratch
/// folder, and the trees in it).
fn expected_trees(root: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    let scratch = scratch_dir()?;
    let expected = scratch.join("expected");
    for (name, version) in CRATES {
        copy_kept(&published_source(&scratch, name, version)?, &expected.join(name))?;
    }
    let patch = root.join(PATCH);
    if std::fs::metadata(&patch).is_ok_and(|m| m.len() > 0) {
        let status = Command::new("git")
            .args(["apply", "-p2", "--whitespace=nowarn"])
            .arg(&patch)
            .current_dir(&expected)
            // Outside any repository, `git apply` works on the files as `patch` would.
            .env("GIT_CEILING_DIRECTORIES", &scratch)
            .status()
            .context("cannot run git apply")?;
        if !status.success() {
            bail!("{PATCH} does not apply to the published crates");
        }
    }
    Ok((scratch, expected))
}

/// A fresh scratch folder in the system's temporary folder (outside the repository, so git treats it as no repo).
fn scratch_dir() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("arena-vendor-check-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// Where cargo unpacked the published crate `name` `version` (downloading it when needed).
fn published_source(scratch: &Path, name: &str, version: &str) -> anyhow::Result<PathBuf> {
    let project = scratch.join(format!("fetch-{name}"));
    std::fs::create_dir_all(project.join("src"))?;
    std::fs::write(project.join("src/lib.rs"), "")?;
    std::fs::write(
        project.join("Cargo.toml"),
        format!(
            "[package]\nname = \"fetch\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[dependencies]\n{name} = \"={version}\"\n\n[workspace]\n"
        ),
    )?;
    // The toolchain's own cargo (`cargo xtask` sets CARGO): the scratch folder is outside the repository, where
    // rust-toolchain.toml does not reach and a fresh machine may have no default toolchain.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--manifest-path"])
        .arg(project.join("Cargo.toml"))
        .output()
        .context("cannot run cargo metadata")?;
    if !output.status.success() {
        bail!("cargo could not fetch {name} {version}: {}", String::from_utf8_lossy(&output.stderr));
    }
    let metadata: serde_json::Value = serde_json::from_slice(&output.stdout)?;
    let manifest = metadata["packages"]
        .as_array()
        .and_then(|packages| {
            packages.iter().find(|p| p["name"] == name && p["version"] == version && p["source"].as_str().is_some())
        })
        .and_then(|p| p["manifest_path"].as_str())
        .with_context(|| format!("cargo metadata does not list the published {name} {version}"))?;
    Ok(Path::new(manifest).parent().context("a manifest without a folder")?.to_path_buf())
}

/// Copies the [`KEPT`] entries of `from` into `to`.
fn copy_kept(from: &Path, to: &Path) -> anyhow::Result<()> {
    for entry in KEPT {
        copy_all(&from.join(entry), &to.join(entry))
            .with_context(|| format!("cannot copy {}", from.join(entry).display()))?;
    }
    Ok(())
}

fn copy_all(from: &Path, to: &Path) -> anyhow::Result<()> {
    if from.is_dir() {
        std::fs::create_dir_all(to)?;
        for entry in std::fs::read_dir(from)? {
            let entry = entry?;
            copy_all(&entry.path(), &to.join(entry.file_name()))?;
        }
    } else {
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::copy(from, to)?;
    }
    Ok(())
}

/// Every file under `dir` by its path relative to `dir` (with `/`), with its bytes.
fn files(dir: &Path) -> anyhow::Result<BTreeMap<String, Vec<u8>>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) -> anyhow::Result<()> {
        for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                walk(base, &path, out)?;
            } else {
                let relative = path
                    .strip_prefix(base)?
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join("/");
                out.insert(relative, std::fs::read(&path)?);
            }
        }
        Ok(())
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(files: &[(&str, &str)]) -> BTreeMap<String, Vec<u8>> {
        files.iter().map(|(p, b)| ((*p).to_owned(), b.as_bytes().to_vec())).collect()
    }

    /// A vendored copy edited without its patch, with a file added or one dropped, is named file by file.
    #[test]
    fn an_edited_added_or_missing_vendored_file_is_named() {
        let published = tree(&[("src/lib.rs", "pub fn f() {}\n"), ("README.md", "monty\n")]);
        assert!(differences("monty", &published, &published).is_empty());
        let edited = tree(&[("src/lib.rs", "pub fn f() {} // junior-arena: unrecorded\n"), ("README.md", "monty\n")]);
        assert_eq!(
            differences("monty", &published, &edited),
            ["vendor/monty/src/lib.rs differs from the published file plus the patch"]
        );
        let mut added = published.clone();
        added.insert("src/extra.rs".to_owned(), Vec::new());
        assert_eq!(differences("monty", &published, &added), ["vendor/monty/src/extra.rs is extra"]);
        let missing = tree(&[("src/lib.rs", "pub fn f() {}\n")]);
        assert_eq!(differences("monty", &published, &missing), ["vendor/monty/README.md is missing"]);
    }
}
