//! The site's precompressed copies: `NAME.br` and `NAME.gz` beside every text file and the wasm, so the server
//! sends them compressed without compressing on every request.
//!
//! Brotli at its best setting makes the 15 MB wasm 3.9 MB (the download a class waits for) but takes 40 s to 2 min
//! on 2 cores. So a build can write quick copies first (quality 5: 4.5 MB in about 2.5 s) and put the best ones in
//! their place later, while the server already runs ([`upgrade`]; the server looks for `NAME.br` on every request).
//! Best output is kept by the content's hash under the target directory, so a build whose wasm did not change (only
//! the page's scripts did, say) copies it instead of compressing again.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::step;

/// How hard brotli works now.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Effort {
    /// Quality 11 (what the classroom server should send; the wasm 3.9 MB). (`wasm-opt -Os` was tried on top: 9 %
    /// smaller raw but 3 % *larger* compressed — docs/PERFORMANCE.md.)
    Best,
    /// Quality 5 for big files (over 1 MB) unless their best copy is already kept: the wasm 4.5 MB in about 2.5 s.
    /// [`site`] returns what is still to be improved.
    Quick,
}

impl Effort {
    /// Brotli's (quality, window bits).
    fn params(self) -> (i32, i32) {
        match self {
            Self::Best => (11, 24),
            Self::Quick => (5, 22),
        }
    }
}

/// Files over this size keep their best brotli output in the cache (smaller ones take a second or less).
const BIG: usize = 1_000_000;

/// How many best copies the cache keeps (a wasm's is 3.9 MB; older builds' are removed).
const CACHE_ENTRIES: usize = 8;

/// Files whose `.br` is not yet the best one (after [`site`] with [`Effort::Quick`]).
#[must_use = "the quick copies stay unless they are upgraded"]
pub struct Pending(Vec<PathBuf>);

/// Writes the compressed copies of every compressible file under `dir` whose copies are older than it; big files'
/// best brotli output comes from (and goes to) `cache`.
pub fn site(dir: &Path, cache: &Path, effort: Effort) -> anyhow::Result<Pending> {
    let mut pending = Vec::new();
    compress_dir(dir, cache, effort, &mut pending)?;
    Ok(Pending(pending))
}

fn compress_dir(dir: &Path, cache: &Path, effort: Effort, pending: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            compress_dir(&path, cache, effort, pending)?;
            continue;
        }
        if path.extension().is_some_and(|e| e == "partial") {
            // Left by a build that was stopped while writing it.
            let _ = std::fs::remove_file(&path);
            continue;
        }
        let compressible =
            matches!(path.extension().and_then(|e| e.to_str()), Some("wasm" | "js" | "css" | "html" | "json"));
        if !compressible {
            continue;
        }
        let (gz, br) = (with_suffix(&path, ".gz"), with_suffix(&path, ".br"));
        let big = std::fs::metadata(&path).with_context(|| format!("reading {}", path.display()))?.len() > BIG as u64;
        // A big file's `.br` may be a quick one from a build stopped before its upgrade, however new: the cache
        // says. A small file's copies are done when they are newer than it.
        if !big && is_newer(&gz, &path) && is_newer(&br, &path) {
            continue;
        }
        let data = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        if !is_newer(&gz, &path) {
            let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
            encoder.write_all(&data)?;
            write_atomically(&gz, &encoder.finish()?)?;
        }
        if big {
            let kept = cached(cache, &data);
            if let Ok(best) = std::fs::read(&kept) {
                touch(&kept);
                write_atomically(&br, &best)?;
                continue;
            }
        } else if is_newer(&br, &path) {
            continue;
        }
        // Small files take a second or less at the best setting: only big ones are worth a quick copy first.
        let effort = if big { effort } else { Effort::Best };
        let compressed = brotli(&path, &data, effort)?;
        write_atomically(&br, &compressed)?;
        if effort == Effort::Best {
            keep(cache, &data, &compressed);
        } else {
            pending.push(path);
        }
    }
    Ok(())
}

/// Replaces each pending quick `.br` with the best one (big files' through `cache`), one file at a time, each
/// replaced whole (a request in between gets the quick copy or the best, never half a file). Returns how many.
pub fn upgrade(Pending(files): Pending, cache: &Path) -> anyhow::Result<usize> {
    for path in &files {
        let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let compressed = brotli(path, &data, Effort::Best)?;
        write_atomically(&with_suffix(path, ".br"), &compressed)?;
        keep(cache, &data, &compressed);
    }
    Ok(files.len())
}

/// `data` (the contents of `path`) brotli-compressed at `effort`.
fn brotli(path: &Path, data: &[u8], effort: Effort) -> anyhow::Result<Vec<u8>> {
    let (quality, lgwin) = effort.params();
    if data.len() > BIG {
        step(&format!("brotli (quality {quality}) {} ({:.1} MB)", path.display(), data.len() as f64 / 1e6));
    }
    let params = brotli::enc::BrotliEncoderParams {
        quality,
        lgwin,
        size_hint: data.len(),
        ..brotli::enc::BrotliEncoderParams::default()
    };
    let mut compressed = Vec::new();
    brotli::BrotliCompress(&mut &data[..], &mut compressed, &params)
        .with_context(|| format!("brotli-compressing {}", path.display()))?;
    Ok(compressed)
}

/// Where the best brotli copy of `data` is kept.
fn cached(cache: &Path, data: &[u8]) -> PathBuf {
    cache.join(format!("{:016x}-{}-q11.br", Fnv::of(data), data.len()))
}

/// Keeps the best brotli copy `compressed` of a big file's `data` in `cache`, and drops the oldest copies beyond
/// [`CACHE_ENTRIES`]. Only a cache: a failure costs the next build the same time again, nothing else.
fn keep(cache: &Path, data: &[u8], compressed: &[u8]) {
    if data.len() <= BIG
        || std::fs::create_dir_all(cache).and_then(|()| std::fs::write(cached(cache, data), compressed)).is_err()
    {
        return;
    }
    let Ok(entries) = std::fs::read_dir(cache) else { return };
    let mut kept: Vec<_> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().ends_with("-q11.br"))
        .filter_map(|e| Some((e.metadata().and_then(|m| m.modified()).ok()?, e.path())))
        .collect();
    kept.sort_by_key(|entry| std::cmp::Reverse(entry.0));
    for (_, old) in kept.into_iter().skip(CACHE_ENTRIES) {
        let _ = std::fs::remove_file(old);
    }
}

/// Marks a cache entry as used now (so it is among the newest that [`keep`] leaves).
fn touch(path: &Path) {
    let _ = std::fs::File::options().append(true).open(path).and_then(|f| f.set_modified(std::time::SystemTime::now()));
}

/// Writes `path` through a temporary file beside it, so a reader sees the old contents or the new, whole.
fn write_atomically(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    let temporary = with_suffix(path, ".partial");
    std::fs::write(&temporary, contents).with_context(|| format!("writing {}", temporary.display()))?;
    std::fs::rename(&temporary, path).with_context(|| format!("writing {}", path.display()))
}

/// FNV-1a, 64 bits: enough to tell one build's files from another's (not a defence against anyone).
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn add(&mut self, bytes: &[u8]) {
        for byte in bytes {
            self.0 = (self.0 ^ u64::from(*byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn of(bytes: &[u8]) -> u64 {
        let mut hash = Self::default();
        hash.add(bytes);
        hash.0
    }
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Whether `derived` exists and was written after `source` changed.
fn is_newer(derived: &Path, source: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((modified(derived), modified(source)), (Some(d), Some(s)) if d >= s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decompressed(br: &Path) -> Vec<u8> {
        let mut out = Vec::new();
        brotli::BrotliDecompress(&mut &std::fs::read(br).expect("a .br file")[..], &mut out).expect("valid brotli");
        out
    }

    /// A big file gets a quick copy now and the best one later; the best is kept, so the next build (or one stopped
    /// before its upgrade) puts it in place at once; small files get the best copy straight away; a half-written
    /// copy left by a stopped build is removed.
    #[test]
    fn quick_copies_now_best_copies_later_and_kept() {
        let dir = std::env::temp_dir().join(format!("arena-compress-test-{}", std::process::id()));
        let (site_dir, cache) = (dir.join("site"), dir.join("cache"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&site_dir).expect("temp dir");
        // Text that compresses, but not to nothing: numbered lines of a little generator's output.
        let mut state = 12345_u32;
        let big: String = (0..120_000)
            .map(|i| {
                state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                format!("{i}:{}\n", state >> 20)
            })
            .collect();
        assert!(big.len() > BIG);
        let (wasm, small) = (site_dir.join("app.wasm"), site_dir.join("index.html"));
        std::fs::write(&wasm, &big).expect("write");
        std::fs::write(&small, "<html>hello</html>".repeat(50)).expect("write");
        std::fs::write(site_dir.join("app.wasm.br.partial"), b"half").expect("write");

        let pending = site(&site_dir, &cache, Effort::Quick).expect("quick copies");
        let (br, small_br) = (with_suffix(&wasm, ".br"), with_suffix(&small, ".br"));
        assert_eq!(decompressed(&br), big.as_bytes());
        assert_eq!(decompressed(&small_br), std::fs::read(&small).expect("read"));
        assert!(!site_dir.join("app.wasm.br.partial").exists(), "a stopped build's half-written copy is removed");
        let quick_len = std::fs::metadata(&br).expect("br").len();
        assert_eq!(upgrade(pending, &cache).expect("best copies"), 1, "only the big file was quick");
        let best_len = std::fs::metadata(&br).expect("br").len();
        assert!(best_len < quick_len, "the best copy is smaller ({best_len} vs {quick_len} bytes)");
        assert_eq!(decompressed(&br), big.as_bytes());

        // As if the last build was stopped before its upgrade: the quick copy is newer than the file, yet the
        // cache says a better one exists.
        std::fs::write(&br, vec![0_u8; 10]).expect("write");
        let pending = site(&site_dir, &cache, Effort::Quick).expect("again");
        assert_eq!(upgrade(pending, &cache).expect("nothing left"), 0);
        assert_eq!(std::fs::metadata(&br).expect("br").len(), best_len);
        assert_eq!(decompressed(&br), big.as_bytes());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
