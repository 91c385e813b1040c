//! The site's precompressed copies: `NAME.br` and `NAME.gz` beside every text file and the wasm, so the server
//! sends them compressed without compressing on every request.
//!
//! Brotli at its best setting makes the 15 MB wasm 3.9 MB (the download a class waits for) but takes 40 s to 2 min
//! on 2 cores. Its output is kept by the content's hash under the target directory, so a build whose wasm did not
//! change (only the page's scripts did, say) copies it instead of compressing again.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::step;

/// How hard brotli works.
#[derive(Clone, Copy)]
pub enum Effort {
    /// Quality 11 (what the classroom server sends; the wasm 3.9 MB). (`wasm-opt -Os` was tried on top: 9 % smaller
    /// raw but 3 % *larger* compressed — docs/PERFORMANCE.md.)
    Best,
    /// Quality 5, for the browser tests, which measure no download: the wasm 4.5 MB in about 2.5 s.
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

/// Writes the compressed copies of every compressible file under `dir` whose copies are older than it; big files'
/// brotli output comes from (and goes to) `cache`.
pub fn site(dir: &Path, cache: &Path, effort: Effort) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            site(&path, cache, effort)?;
            continue;
        }
        let compressible =
            matches!(path.extension().and_then(|e| e.to_str()), Some("wasm" | "js" | "css" | "html" | "json"));
        let (gz, br) = (with_suffix(&path, ".gz"), with_suffix(&path, ".br"));
        if !compressible || (is_newer(&gz, &path) && is_newer(&br, &path)) {
            continue;
        }
        let data = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        encoder.write_all(&data)?;
        std::fs::write(&gz, encoder.finish()?)?;
        std::fs::write(&br, brotli_cached(&path, &data, cache, effort)?)?;
    }
    Ok(())
}

/// `data` (the contents of `path`) brotli-compressed; files over 1 MB through `cache`.
fn brotli_cached(path: &Path, data: &[u8], cache: &Path, effort: Effort) -> anyhow::Result<Vec<u8>> {
    const BIG: usize = 1_000_000;
    let (quality, lgwin) = effort.params();
    let kept = cache.join(format!("{:016x}-{}-q{quality}.br", Fnv::of(data), data.len()));
    if data.len() > BIG
        && let Ok(compressed) = std::fs::read(&kept)
    {
        return Ok(compressed);
    }
    if data.len() > BIG {
        step(&format!("brotli-compressing {} ({:.1} MB)", path.display(), data.len() as f64 / 1e6));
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
    if data.len() > BIG {
        // Only a cache: a failure to keep it costs the next build the same time again, nothing else.
        let _ = std::fs::create_dir_all(cache).and_then(|()| std::fs::write(&kept, &compressed));
    }
    Ok(compressed)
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
