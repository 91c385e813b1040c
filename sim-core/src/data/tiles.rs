//! Tile artwork as floor: the Rescue Line tiles of the official CMS
//! (`assets/tiles/cms/*.png`, embedded) decoded into what a floor sensor sees
//! at each pixel — a colour name and the light it reflects. Anti-aliased edges
//! read in between, as a real sensor half over the line does.
//!
//! Decoding is exact integer work (the `png` crate), so the same image gives
//! the same floor natively and in the browser. Decoded tiles are kept for the
//! life of the program; they never change.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, OnceLock};

use include_dir::{Dir, include_dir};

use super::arena::{ColorName, Paint};

static TILE_ART: Dir<'_> = include_dir!("$CARGO_MANIFEST_DIR/../assets/tiles/cms");

/// A decoded tile: one palette index per pixel, rows from the top of the picture.
#[derive(Debug)]
pub struct TileImage {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Index into [`TileImage::palette`] for each pixel, row by row.
    indices: Vec<u8>,
    /// What each index reads as.
    palette: Vec<Paint>,
}

/// Why a tile picture cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TileError {
    /// No such file among the built-in tiles.
    #[error("there is no tile picture '{0}' (the built-in ones are the CMS's, e.g. tile-0.png; see assets/tiles/cms/)")]
    Unknown(String),
    /// The file is not a PNG this program can read.
    #[error("tile picture '{0}' cannot be read as PNG: {1}")]
    Unreadable(String, String),
}

/// Gray levels in the palette (then green, red, blue, yellow, other).
const GRAYS: u8 = 16;

fn palette() -> Vec<Paint> {
    let mut palette: Vec<Paint> = (0..GRAYS)
        .map(|level| {
            let lum = f32::from(level) / f32::from(GRAYS - 1);
            let color = match level {
                0..=5 => ColorName::Black,
                11.. => ColorName::White,
                _ => ColorName::Other,
            };
            let (dark, bright) = (ColorName::Black.default_reflectance(), ColorName::White.default_reflectance());
            Paint { color, light: Some(libm::roundf(dark + (bright - dark) * lum)) }
        })
        .collect();
    for color in [ColorName::Green, ColorName::Red, ColorName::Blue, ColorName::Yellow, ColorName::Other] {
        palette.push(Paint { color, light: None });
    }
    palette
}

/// The palette index of an opaque pixel.
fn classify(r: u8, g: u8, b: u8) -> u8 {
    let (r, g, b) = (u32::from(r), u32::from(g), u32::from(b));
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max - min > 60 {
        let hue = if g == max && g > r + 30 {
            0 // green
        } else if r == max && g < r * 3 / 4 && b < r * 3 / 4 {
            1 // red (and orange)
        } else if b == max && b > r + 30 {
            2 // blue
        } else if r > b + 60 && g > b + 60 {
            3 // yellow
        } else {
            4
        };
        return GRAYS + hue;
    }
    let lum = (299 * r + 587 * g + 114 * b) / 1000;
    u8::try_from(lum * u32::from(GRAYS - 1) / 255).unwrap_or(GRAYS - 1)
}

/// Decodes PNG bytes into `(width, height, RGBA pixels over a white tile)`.
fn decode_rgba(name: &str, bytes: &[u8]) -> Result<(u32, u32, Vec<[u8; 4]>), TileError> {
    let unreadable = |e: &dyn std::fmt::Display| TileError::Unreadable(name.to_owned(), e.to_string());
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| unreadable(&e))?;
    let mut buffer = vec![0; reader.output_buffer_size().ok_or_else(|| unreadable(&"image too large"))?];
    let frame = reader.next_frame(&mut buffer).map_err(|e| unreadable(&e))?;
    let channels = frame.color_type.samples();
    let pixels = buffer[..frame.buffer_size()]
        .chunks_exact(channels)
        .map(|p| {
            let (rgb, alpha) = match channels {
                1 => ([p[0]; 3], 255),
                2 => ([p[0]; 3], p[1]),
                3 => ([p[0], p[1], p[2]], 255),
                _ => ([p[0], p[1], p[2]], p[3]),
            };
            let over_white = |c: u8| {
                let (c, a) = (u32::from(c), u32::from(alpha));
                u8::try_from((c * a + 255 * (255 - a)) / 255).unwrap_or(255)
            };
            [over_white(rgb[0]), over_white(rgb[1]), over_white(rgb[2]), 255]
        })
        .collect();
    Ok((frame.width, frame.height, pixels))
}

/// A built-in tile picture as `(width, height, RGBA bytes)`, transparent parts white (the browser draws it).
pub fn rgba(name: &str) -> Option<(u32, u32, Vec<u8>)> {
    let (width, height, pixels) = decode_rgba(name, png_bytes(name)?).ok()?;
    Some((width, height, pixels.into_iter().flatten().collect()))
}

impl TileImage {
    /// Decodes PNG bytes; transparent parts read as white tile.
    fn decode(name: &str, bytes: &[u8]) -> Result<Self, TileError> {
        let (width, height, pixels) = decode_rgba(name, bytes)?;
        let indices = pixels.into_iter().map(|[r, g, b, _]| classify(r, g, b)).collect();
        Ok(Self { width, height, indices, palette: palette() })
    }

    /// What the floor reads at `(u, v)`, both 0–1 across and down the picture (clamped to its edges).
    pub fn paint_at(&self, u: f32, v: f32) -> &Paint {
        let column = ((u * self.width as f32) as u32).min(self.width - 1);
        let row = ((v * self.height as f32) as u32).min(self.height - 1);
        let index = self.indices.get((row * self.width + column) as usize).copied().unwrap_or(GRAYS - 1);
        &self.palette[usize::from(index)]
    }
}

/// Where in a tile's picture a point of the laid tile falls: `(u, v)` across and down the tile as it lies on the
/// floor (north up), for a picture turned `quarter_turns` clockwise, gives the picture's own `(u, v)`.
pub fn picture_uv(quarter_turns: u8, u: f32, v: f32) -> (f32, f32) {
    match quarter_turns % 4 {
        0 => (u, v),
        1 => (v, 1.0 - u),
        2 => (1.0 - u, 1.0 - v),
        _ => (1.0 - v, u),
    }
}

/// The names of the built-in tile pictures, sorted.
pub fn names() -> Vec<&'static str> {
    let mut names: Vec<&str> =
        TILE_ART.files().filter_map(|f| f.path().to_str()).filter(|n| n.ends_with(".png")).collect();
    names.sort_unstable();
    names
}

/// The raw PNG bytes of a built-in tile picture (the browser draws them).
pub fn png_bytes(name: &str) -> Option<&'static [u8]> {
    TILE_ART.get_file(name).map(include_dir::File::contents)
}

/// The decoded tile picture `name` (decoded once, then shared).
pub fn image(name: &str) -> Result<Arc<TileImage>, TileError> {
    static DECODED: OnceLock<Mutex<BTreeMap<String, Arc<TileImage>>>> = OnceLock::new();
    let cache = DECODED.get_or_init(Default::default);
    if let Some(image) = cache.lock().ok().and_then(|c| c.get(name).cloned()) {
        return Ok(image);
    }
    let bytes = png_bytes(name).ok_or_else(|| TileError::Unknown(name.to_owned()))?;
    let image = Arc::new(TileImage::decode(name, bytes)?);
    if let Ok(mut cache) = cache.lock() {
        cache.insert(name.to_owned(), Arc::clone(&image));
    }
    Ok(image)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn a_straight_tile_reads_white_above_and_black_on_its_line() {
        // tile-0: a horizontal line through the middle.
        let tile = image("tile-0.png").unwrap();
        assert_eq!(tile.paint_at(0.5, 0.2).color, ColorName::White);
        assert_eq!(tile.paint_at(0.5, 0.5).color, ColorName::Black);
        assert!(tile.paint_at(0.5, 0.5).reflectance() < 15.0);
        assert!(tile.paint_at(0.5, 0.2).reflectance() > 80.0);
    }

    #[test]
    fn green_markers_read_green() {
        // tile-31: a cross with green markers above the horizontal line, left and right of the vertical one.
        let tile = image("tile-31.png").unwrap();
        assert_eq!(tile.paint_at(0.42, 0.38).color, ColorName::Green);
    }

    #[test]
    fn every_built_in_tile_decodes() {
        let names = names();
        assert!(names.len() > 90, "{}", names.len());
        for name in names {
            image(name).unwrap();
        }
    }

    #[test]
    fn unknown_tiles_are_named_in_the_error() {
        assert!(image("tile-999.png").unwrap_err().to_string().contains("tile-999.png"));
    }
}
