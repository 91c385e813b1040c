//! The evacuation zone's contents: its two evacuation points (30 × 30 cm
//! triangles in corners, green for live victims and red for dead ones) and
//! where its victim balls start (drawn from the scenario's seed, so a run is
//! the same every time with the same seed and different with another).

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

use super::cms::Side;
use crate::data::course::{Course, CourseTile, EvacuationPoint, TILE_CM};
use crate::data::scenario::{BallKind, BallPlacement};
use crate::geometry::{Vec2, polygon_contains};

/// A victim ball's diameter in cm (the rules: 4–5 cm).
pub const VICTIM_DIAMETER_CM: f32 = 4.5;
/// A victim ball's mass in grams.
pub const VICTIM_MASS_G: f32 = 60.0;
/// Victims start at least this far from each other, the zone's walls and its ways in and out, in cm.
const VICTIM_CLEARANCE_CM: f32 = 8.0;

/// One evacuation point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvacuationTriangle {
    /// Green (live victims) or red (dead victims).
    pub colour: EvacuationPoint,
    /// Its corners `[x, y]` in arena cm; the first is the zone's corner.
    pub corners: [[f32; 2]; 3],
}

impl EvacuationTriangle {
    /// Whether `p` (arena cm) lies on the triangle.
    pub fn contains(&self, p: Vec2) -> bool {
        polygon_contains(&self.corners, p)
    }

    /// The triangle's centre (where a camera aims).
    pub fn centre(&self) -> Vec2 {
        let [a, b, c] = self.corners;
        Vec2::new((a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0)
    }
}

/// Where a side of a tile points in the arena (north, +y, is up the map).
fn outward(side: Side) -> Vec2 {
    let [x, y] = crate::data::course::outward(side);
    Vec2::new(x, y)
}

/// The two walled sides of a zone corner tile (`ev3`: top and right before turning).
fn corner_sides(tile: &CourseTile) -> [Side; 2] {
    [Side::Top, Side::Right].map(|s| s.turned(i32::from(tile.turns)))
}

/// The course's evacuation points: the corner tiles that name one, else the first two corners (in tile order)
/// away from the zone's entrance and exit, green first.
pub fn evacuation_points(course: &Course) -> Vec<EvacuationTriangle> {
    let corners: Vec<&CourseTile> = course.tiles.iter().filter(|t| t.tile == "ev3").collect();
    let named: Vec<(&CourseTile, EvacuationPoint)> =
        corners.iter().filter_map(|t| t.evacuation_point.map(|p| (*t, p))).collect();
    let chosen = if named.is_empty() {
        let free = corners.iter().filter(|t| t.zone_entrance.is_none() && t.zone_exit.is_none());
        let mut order: Vec<&CourseTile> = free.copied().collect();
        order.extend(corners.iter().filter(|t| t.zone_entrance.is_some() || t.zone_exit.is_some()));
        order.into_iter().zip([EvacuationPoint::Green, EvacuationPoint::Red]).collect()
    } else {
        named
    };
    chosen
        .into_iter()
        .map(|(tile, colour)| {
            let centre = course.cell_center(tile.at);
            let [u1, u2] = corner_sides(tile).map(outward);
            let half = TILE_CM / 2.0;
            let corner = Vec2::new(centre[0], centre[1]) + (u1 + u2) * half;
            let leg = |u: Vec2| {
                let p = corner - u * TILE_CM;
                [p.x, p.y]
            };
            EvacuationTriangle { colour, corners: [[corner.x, corner.y], leg(u1), leg(u2)] }
        })
        .collect()
}

/// Where the course's victims start: live ones first, each on a random free spot of the zone's floor, drawn
/// from `seed`. Spots keep clear of the evacuation points, the zone's ways in and out, the walls and each other.
pub fn victim_placements(course: &Course, seed: u64) -> Vec<BallPlacement> {
    let Some(count) = course.victims else { return Vec::new() };
    let zone: Vec<&CourseTile> = course.tiles.iter().filter(|t| t.is_zone()).collect();
    if zone.is_empty() {
        return Vec::new();
    }
    let triangles = evacuation_points(course);
    let doors: Vec<Vec2> = zone
        .iter()
        .flat_map(|t| {
            let centre = course.cell_center(t.at);
            [t.zone_entrance, t.zone_exit]
                .into_iter()
                .flatten()
                .map(move |side| Vec2::new(centre[0], centre[1]) + outward(side) * (TILE_CM / 2.0))
        })
        .collect();
    let in_zone = |p: Vec2| course.cell_at(p).and_then(|at| course.tile_at(at)).is_some_and(CourseTile::is_zone);
    let mut rng = Pcg32::seed_from_u64(seed ^ 0x0005_EED0_F71C_71A5);
    let mut unit = move || (rng.next_u32() >> 8) as f32 / 16_777_216.0;
    let kinds = std::iter::repeat_n(BallKind::Live, count.live as usize)
        .chain(std::iter::repeat_n(BallKind::Dead, count.dead as usize));
    let mut placed: Vec<BallPlacement> = Vec::new();
    for kind in kinds {
        for attempt in 0..400 {
            let tile = zone[(unit() * zone.len() as f32) as usize % zone.len()];
            let centre = course.cell_center(tile.at);
            let p = Vec2::new(centre[0] + (unit() - 0.5) * TILE_CM, centre[1] + (unit() - 0.5) * TILE_CM);
            let clear = VICTIM_CLEARANCE_CM;
            let near_wall =
                [Vec2::new(clear, 0.0), Vec2::new(-clear, 0.0), Vec2::new(0.0, clear), Vec2::new(0.0, -clear)]
                    .iter()
                    .any(|d| !in_zone(p + *d));
            let crowded = placed.iter().any(|b| Vec2::new(b.x_cm, b.y_cm).distance(p) < 2.0 * clear);
            let on_point = triangles.iter().any(|t| t.contains(p) || t.centre().distance(p) < TILE_CM / 2.0);
            let at_door = doors.iter().any(|d| d.distance(p) < TILE_CM / 2.0);
            // After many tries, take any spot on the zone's floor rather than none.
            if attempt < 300 && (near_wall || crowded || on_point || at_door) || !in_zone(p) {
                continue;
            }
            placed.push(BallPlacement {
                x_cm: p.x,
                y_cm: p.y,
                diameter_cm: VICTIM_DIAMETER_CM,
                mass_g: VICTIM_MASS_G,
                kind,
                velocity_cm_per_s: [0.0, 0.0],
            });
            break;
        }
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone_course() -> Course {
        crate::data::builtin::course("rescue-zone").expect("the built-in course")
    }

    #[test]
    fn two_evacuation_points_in_corners_away_from_the_doors() {
        let course = zone_course();
        let points = evacuation_points(&course);
        assert_eq!(points.iter().map(|p| p.colour).collect::<Vec<_>>(), [EvacuationPoint::Green, EvacuationPoint::Red]);
        for point in &points {
            let [a, b, c] = point.corners;
            let area = ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs() / 2.0;
            assert!((area - 450.0).abs() < 1.0, "a 30 × 30 cm right triangle: {area}");
            assert!(point.contains(point.centre()));
        }
    }

    #[test]
    fn victims_start_apart_inside_the_zone_and_depend_on_the_seed() {
        let course = zone_course();
        let first = victim_placements(&course, 1);
        assert_eq!(first.len(), 3);
        assert_eq!(first.iter().filter(|b| b.kind == BallKind::Live).count(), 2);
        assert_eq!(victim_placements(&course, 1), first, "same seed, same places");
        assert_ne!(victim_placements(&course, 2), first, "another seed, other places");
        let points = evacuation_points(&course);
        for (i, ball) in first.iter().enumerate() {
            let p = Vec2::new(ball.x_cm, ball.y_cm);
            let at = course.cell_at(p).expect("on the course");
            assert!(course.tile_at(at).is_some_and(CourseTile::is_zone), "victim {i} at {p:?} is in the zone");
            assert!(points.iter().all(|t| !t.contains(p)));
            for other in &first[i + 1..] {
                assert!(Vec2::new(other.x_cm, other.y_cm).distance(p) >= 2.0 * VICTIM_CLEARANCE_CM);
            }
        }
    }
}
