//! The floor map that floor sensors sample: which paint is at a point.

use std::sync::Arc;

use crate::data::arena::{ColorName, Floor, FloorShape, FloorTile, Paint};
use crate::geometry::{Vec2, distance_to_segment, wrap_pi};
use crate::tiles::TileImage;

/// A floor ready for sampling (positions in cm).
#[derive(Clone, Debug)]
pub struct FloorMap {
    floor: Floor,
    /// Bounding box of each shape (grown by its half width): points outside it cannot be on it.
    bounds: Vec<Bounds>,
    /// The decoded picture of each tile (`None` for a picture that does not exist: validation reports it).
    tile_images: Vec<Option<Arc<TileImage>>>,
}

/// An axis-aligned box `[min_x, min_y, max_x, max_y]` in cm.
#[derive(Clone, Copy, Debug)]
struct Bounds([f32; 4]);

impl Bounds {
    fn around(points: impl Iterator<Item = Vec2>, margin: f32) -> Self {
        let mut b = [f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
        for p in points {
            b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
        Self([b[0] - margin, b[1] - margin, b[2] + margin, b[3] + margin])
    }

    fn contains(&self, p: Vec2) -> bool {
        p.x >= self.0[0] && p.y >= self.0[1] && p.x <= self.0[2] && p.y <= self.0[3]
    }
}

fn bounds_of(shape: &FloorShape) -> Bounds {
    match shape {
        FloorShape::Line { points, width_cm, .. } => Bounds::around(points.iter().map(|p| to_vec(*p)), width_cm / 2.0),
        FloorShape::Arc { center, radius_cm, width_cm, .. } => {
            let c = to_vec(*center);
            let r = radius_cm + width_cm / 2.0;
            Bounds::around([c - Vec2::new(r, r), c + Vec2::new(r, r)].into_iter(), 0.0)
        }
        FloorShape::Rect { center, size_cm, .. } => {
            let half = Vec2::new(size_cm[0] / 2.0, size_cm[1] / 2.0);
            Bounds::around([to_vec(*center) - half, to_vec(*center) + half].into_iter(), 0.0)
        }
        FloorShape::Polygon { points, .. } => Bounds::around(points.iter().map(|p| to_vec(*p)), 0.0),
        FloorShape::Disc { center, radius_cm, .. } => {
            let r = Vec2::new(*radius_cm, *radius_cm);
            Bounds::around([to_vec(*center) - r, to_vec(*center) + r].into_iter(), 0.0)
        }
    }
}

impl FloorMap {
    /// Prepares the floor for sampling.
    pub fn new(floor: Floor) -> Self {
        let bounds = floor.shapes.iter().map(bounds_of).collect();
        let tile_images = floor.tiles.iter().map(|t| crate::tiles::image(&t.image).ok()).collect();
        Self { floor, bounds, tile_images }
    }

    /// The floor description.
    pub fn floor(&self) -> &Floor {
        &self.floor
    }

    /// The topmost paint at `p_cm`: a shape, else a tile's picture, else the bare floor.
    pub fn paint_at(&self, p_cm: Vec2) -> &Paint {
        let shape = self
            .floor
            .shapes
            .iter()
            .zip(&self.bounds)
            .rev()
            .find(|(shape, bounds)| bounds.contains(p_cm) && contains(shape, p_cm));
        if let Some((shape, _)) = shape {
            return shape_paint(shape);
        }
        self.floor
            .tiles
            .iter()
            .zip(&self.tile_images)
            .rev()
            .find_map(|(tile, image)| tile_paint(tile, image.as_deref()?, p_cm))
            .unwrap_or(&self.floor.base)
    }

    /// Distance from `p_cm` to the nearest black line or arc centre-line edge, in cm
    /// (0 when on it). `f32::INFINITY` when the floor has no black lines.
    pub fn distance_to_black_line(&self, p_cm: Vec2) -> f32 {
        self.floor
            .shapes
            .iter()
            .filter(|shape| shape_paint(shape).color == ColorName::Black)
            .filter_map(|shape| match shape {
                FloorShape::Line { .. } | FloorShape::Arc { .. } => {
                    Some((centre_line_distance(shape, p_cm) - half_width(shape)).max(0.0))
                }
                FloorShape::Rect { .. } | FloorShape::Polygon { .. } | FloorShape::Disc { .. } => None,
            })
            .fold(f32::INFINITY, f32::min)
    }
}

/// What `tile`'s picture shows at `p`, if `p` is on the tile.
fn tile_paint<'a>(tile: &FloorTile, image: &'a TileImage, p: Vec2) -> Option<&'a Paint> {
    let half = tile.size_cm / 2.0;
    let d = p - to_vec(tile.center);
    if d.x.abs() > half || d.y.abs() > half {
        return None;
    }
    // Across and down the tile as it lies (y points up, picture rows run down), then into the turned picture.
    let (u, v) = crate::tiles::picture_uv(tile.quarter_turns, (d.x + half) / tile.size_cm, (half - d.y) / tile.size_cm);
    Some(image.paint_at(u, v))
}

fn shape_paint(shape: &FloorShape) -> &Paint {
    match shape {
        FloorShape::Line { paint, .. }
        | FloorShape::Arc { paint, .. }
        | FloorShape::Rect { paint, .. }
        | FloorShape::Polygon { paint, .. }
        | FloorShape::Disc { paint, .. } => paint,
    }
}

fn half_width(shape: &FloorShape) -> f32 {
    match shape {
        FloorShape::Line { width_cm, .. } | FloorShape::Arc { width_cm, .. } => width_cm / 2.0,
        FloorShape::Rect { .. } | FloorShape::Polygon { .. } | FloorShape::Disc { .. } => 0.0,
    }
}

fn to_vec(p: [f32; 2]) -> Vec2 {
    Vec2::new(p[0], p[1])
}

/// Distance from `p` to the centre line of a line or arc shape.
fn centre_line_distance(shape: &FloorShape, p: Vec2) -> f32 {
    match shape {
        FloorShape::Line { points, closed, .. } => {
            let open = points.windows(2).map(|pair| distance_to_segment(p, to_vec(pair[0]), to_vec(pair[1])));
            let closing = match (closed, points.first(), points.last()) {
                (true, Some(first), Some(last)) => Some(distance_to_segment(p, to_vec(*last), to_vec(*first))),
                _ => None,
            };
            open.chain(closing).fold(f32::INFINITY, f32::min)
        }
        FloorShape::Arc { center, radius_cm, start_deg, sweep_deg, .. } => {
            let c = to_vec(*center);
            let rel = p - c;
            if sweep_deg.abs() >= 360.0 || angle_in_sweep(rel.angle(), start_deg.to_radians(), sweep_deg.to_radians()) {
                (rel.length() - radius_cm).abs()
            } else {
                let a = c + Vec2::from_angle(start_deg.to_radians()) * *radius_cm;
                let b = c + Vec2::from_angle((start_deg + sweep_deg).to_radians()) * *radius_cm;
                p.distance(a).min(p.distance(b))
            }
        }
        FloorShape::Rect { .. } | FloorShape::Polygon { .. } | FloorShape::Disc { .. } => f32::INFINITY,
    }
}

/// Whether direction `angle` lies within the sweep starting at `start` (all radians).
fn angle_in_sweep(angle: f32, start: f32, sweep: f32) -> bool {
    let (start, sweep) = if sweep < 0.0 { (start + sweep, -sweep) } else { (start, sweep) };
    let offset = wrap_pi(angle - start);
    let offset = if offset < 0.0 { offset + std::f32::consts::TAU } else { offset };
    offset <= sweep
}

fn contains(shape: &FloorShape, p: Vec2) -> bool {
    match shape {
        // A point within half a width of an arc is within that of its circle too
        // (triangle inequality), so the cheap ring test can come first.
        FloorShape::Arc { center, radius_cm, width_cm, .. }
            if (p.distance(to_vec(*center)) - radius_cm).abs() > width_cm / 2.0 =>
        {
            false
        }
        FloorShape::Line { .. } | FloorShape::Arc { .. } => centre_line_distance(shape, p) <= half_width(shape),
        FloorShape::Rect { center, size_cm, .. } => {
            (p.x - center[0]).abs() <= size_cm[0] / 2.0 && (p.y - center[1]).abs() <= size_cm[1] / 2.0
        }
        FloorShape::Polygon { points, .. } => crate::geometry::polygon_contains(points, p),
        FloorShape::Disc { center, radius_cm, .. } => p.distance(to_vec(*center)) <= *radius_cm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn black() -> Paint {
        Paint { color: ColorName::Black, light: None }
    }

    fn map() -> FloorMap {
        FloorMap::new(Floor {
            base: Paint { color: ColorName::White, light: None },
            shapes: vec![
                FloorShape::Line {
                    points: vec![[-50.0, 0.0], [50.0, 0.0]],
                    width_cm: 2.0,
                    closed: false,
                    paint: black(),
                },
                FloorShape::Arc {
                    center: [0.0, 0.0],
                    radius_cm: 30.0,
                    start_deg: 0.0,
                    sweep_deg: 90.0,
                    width_cm: 2.0,
                    paint: black(),
                },
            ],
            tiles: Vec::new(),
        })
    }

    #[test]
    fn line_is_black_and_floor_is_white() {
        let map = map();
        assert_eq!(map.paint_at(Vec2::new(10.0, 0.5)).color, ColorName::Black);
        assert_eq!(map.paint_at(Vec2::new(10.0, 1.5)).color, ColorName::White);
    }

    #[test]
    fn arc_only_covers_its_sweep() {
        let map = map();
        let on_arc = Vec2::from_angle(45f32.to_radians()) * 30.0;
        assert_eq!(map.paint_at(on_arc).color, ColorName::Black);
        let off_sweep = Vec2::from_angle(200f32.to_radians()) * 30.0;
        assert_eq!(map.paint_at(off_sweep).color, ColorName::White);
    }

    #[test]
    fn distance_to_black_line_is_zero_on_the_line() {
        let map = map();
        assert!(map.distance_to_black_line(Vec2::new(0.0, 0.5)) < 1e-6);
        assert!((map.distance_to_black_line(Vec2::new(-20.0, 10.0)) - 9.0).abs() < 1e-4);
    }

    /// A floor of `base` with one 30 cm tile of `image` centred at (15, 15), turned `quarter_turns` clockwise.
    fn one_tile(base: ColorName, image: &str, quarter_turns: u8) -> FloorMap {
        FloorMap::new(Floor {
            base: Paint { color: base, light: None },
            shapes: Vec::new(),
            tiles: vec![FloorTile { image: image.to_owned(), center: [15.0, 15.0], size_cm: 30.0, quarter_turns }],
        })
    }

    #[test]
    fn a_turned_tile_shows_its_picture_turned() {
        // tile-0: a straight line across the middle.
        let tile = |quarter_turns| one_tile(ColorName::Green, "tile-0.png", quarter_turns);
        // Unturned, the straight line runs across (y = 15); turned a quarter, it runs up and down (x = 15).
        assert_eq!(tile(0).paint_at(Vec2::new(5.0, 15.0)).color, ColorName::Black);
        assert_eq!(tile(0).paint_at(Vec2::new(15.0, 5.0)).color, ColorName::White);
        assert_eq!(tile(1).paint_at(Vec2::new(15.0, 5.0)).color, ColorName::Black);
        assert_eq!(tile(1).paint_at(Vec2::new(5.0, 15.0)).color, ColorName::White);
        // Off the tile: the bare floor.
        assert_eq!(tile(0).paint_at(Vec2::new(-5.0, 15.0)).color, ColorName::Green);
    }

    #[test]
    fn a_green_marker_turns_with_its_tile() {
        // tile-31's markers sit above the line, left of the crossing (picture u 0.42, v 0.38 → tile x 12.6, y 18.6
        // with y up). Turned clockwise once, that spot moves to x 18.6, y 17.4.
        let floor = |quarter_turns| one_tile(ColorName::White, "tile-31.png", quarter_turns);
        assert_eq!(floor(0).paint_at(Vec2::new(12.6, 18.6)).color, ColorName::Green);
        assert_eq!(floor(1).paint_at(Vec2::new(18.6, 17.4)).color, ColorName::Green);
    }
}
