//! The site's offline cache: writes `web/dist/sw.js` from `web/sw.js` with the list of files a browser keeps for
//! offline use and a version that changes whenever any of them does (so a new build is a new cache), and copies the
//! web app manifest and its icons beside it.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

/// Files the offline cache leaves out: the precompressed copies (the browser stores what it decoded; `.partial` is
/// one being written), the worker itself, and the teacher's dashboard (it needs the classroom server anyway).
fn kept_offline(relative: &str) -> bool {
    !(relative.ends_with(".br")
        || relative.ends_with(".gz")
        || relative.ends_with(".partial")
        || relative == "sw.js"
        || relative == "teacher.html"
        || relative == "teacher.js")
}

/// Copies the manifest and icons into `dist`, then writes `dist/sw.js`. Run after every other file is in `dist`.
pub fn write(root: &Path, dist: &Path) -> anyhow::Result<()> {
    std::fs::copy(root.join("web/manifest.webmanifest"), dist.join("manifest.webmanifest"))
        .context("copying the web app manifest")?;
    let icons = dist.join("icons");
    std::fs::create_dir_all(&icons)?;
    for icon in ["icon-192.png", "icon-512.png"] {
        std::fs::copy(root.join("web/icons").join(icon), icons.join(icon))
            .with_context(|| format!("copying {icon}"))?;
    }
    let mut files = Vec::new();
    list(dist, dist, &mut files)?;
    files.sort();
    let mut version = crate::compress::Fnv::default();
    let mut urls = vec!["./".to_owned()];
    for (relative, path) in files.iter().filter(|(relative, _)| kept_offline(relative)) {
        version.add(relative.as_bytes());
        version.add(&std::fs::read(path).with_context(|| format!("reading {}", path.display()))?);
        urls.push(relative.clone());
    }
    let source = std::fs::read_to_string(root.join("web/sw.js")).context("reading web/sw.js")?;
    let built = source.replacen("'__VERSION__'", &format!("'{:016x}'", version.0), 1).replacen(
        "__FILES__",
        &serde_json::to_string(&urls)?,
        1,
    );
    anyhow::ensure!(!built.contains("__VERSION__") && !built.contains("__FILES__"), "web/sw.js lost its placeholders");
    std::fs::write(dist.join("sw.js"), built).context("writing web/dist/sw.js")?;
    Ok(())
}

/// Every file under `dir`, as (path relative to `base` with `/`, path).
fn list(base: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            list(base, &path, out)?;
        } else {
            let relative =
                path.strip_prefix(base)?.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>();
            out.push((relative.join("/"), path));
        }
    }
    Ok(())
}
