//! Random Rescue Line courses: a seeded random walk over the grid gives the
//! path, then each cell gets a tile whose line goes the walk's way, with
//! elements by difficulty where the rules allow them:
//!
//! | difficulty | adds |
//! |---|---|
//! | 1 | straights and gentle curves |
//! | 2 | sharper curves, zig-zags, gaps (only after a straight tile: the rules want line before a gap), speed bumps |
//! | 3 | obstacle bricks, crossings and T-junctions with green markers (only where their side branches lead nowhere) |
//! | 4 | ramps, seesaws |
//! | 5 | more of everything, fewer checkpoints |
//!
//! Checkpoints go on plain tiles every few tiles; the start is a plain straight and the last tile the exit. The
//! result is checked like any course, so a generated course is always valid.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

use super::cms::Side;
use super::cms::tile_types;
use crate::data::course::{Course, CourseTile};

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Request {
    /// Seed of every random choice.
    pub seed: u64,
    /// Tiles along the path, start and exit included (4–60).
    pub tiles: u32,
    /// 1 (easy) to 5 (hard).
    pub difficulty: u8,
}

/// Why no course came out.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum GenerateError {
    /// A number out of range.
    #[error("{0}")]
    BadRequest(String),
}

/// One cell of the walk: where it is and the sides the line comes in and goes out by.
#[derive(Clone, Copy, Debug)]
struct Step {
    at: [i32; 2],
    entry: Side,
    exit: Option<Side>,
}

/// A random course for `request` (the same request gives the same course).
pub fn generate(request: Request) -> Result<Course, GenerateError> {
    if !(4..=60).contains(&request.tiles) {
        return Err(GenerateError::BadRequest(format!(
            "--tiles {} is out of range: a course has 4 to 60 tiles",
            request.tiles
        )));
    }
    if !(1..=5).contains(&request.difficulty) {
        return Err(GenerateError::BadRequest(format!(
            "--difficulty {} is out of range: choose 1 (easy) to 5 (hard)",
            request.difficulty
        )));
    }
    let mut rng = Pcg32::seed_from_u64(request.seed ^ 0x0C0F_FEE0_5EED_0001);
    for _attempt in 0..200 {
        let Some(walk) = random_walk(&mut rng, request) else { continue };
        let course = lay_tiles(&mut rng, request, &walk);
        if crate::data::convert::course_path(&course).is_ok_and(|p| p.steps.len() == walk.len()) {
            return Ok(course);
        }
    }
    Err(GenerateError::BadRequest(format!(
        "no course of {} tiles came out for seed {}: try fewer tiles or another seed",
        request.tiles, request.seed
    )))
}

/// The built-in random courses by name: a scenario on one makes a new course from its seed. `rescue-random` is
/// the full course (12 tiles, difficulty 3); `rescue-random-easy` has curves, zig-zags, gaps and speed bumps only
/// (10 tiles, difficulty 2), for robots that follow a line but do not yet read green markers or pass bricks.
pub const RANDOM_COURSES: &[(&str, crate::data::course::RandomCourse)] = &[
    ("rescue-random", crate::data::course::RandomCourse { tiles: 12, difficulty: 3 }),
    ("rescue-random-easy", crate::data::course::RandomCourse { tiles: 10, difficulty: 2 }),
];

/// What the built-in random course `name` asks the generator for.
pub fn named_random(name: &str) -> Option<crate::data::course::RandomCourse> {
    RANDOM_COURSES.iter().find(|(n, _)| *n == name).map(|(_, random)| *random)
}

/// The built-in `rescue-random` course made from `seed`: 12 tiles, difficulty 3, unless `random` says otherwise.
pub fn builtin_random(seed: u64, random: Option<crate::data::course::RandomCourse>) -> Result<Course, GenerateError> {
    let random = random.unwrap_or(RANDOM_COURSES[0].1);
    let mut course = generate(Request { seed, tiles: random.tiles, difficulty: random.difficulty })?;
    course.name = RANDOM_COURSES.iter().find(|(_, r)| *r == random).map_or("rescue-random", |(n, _)| n).to_owned();
    course.random = Some(random);
    Ok(course)
}

/// A uniform number in `0..1`.
fn unit(rng: &mut Pcg32) -> f32 {
    (rng.next_u32() >> 8) as f32 / 16_777_216.0
}

/// A self-avoiding walk of `request.tiles` cells on a square grid, from the top-left heading right. The cell
/// behind the start stays free, so the start tile's line can only lead one way.
fn random_walk(rng: &mut Pcg32, request: Request) -> Option<Vec<Step>> {
    let side = (libm::ceilf(libm::sqrtf(request.tiles as f32)) as i32 + 1).max(3);
    let inside = |[x, y]: [i32; 2]| (0..side).contains(&x) && (0..side).contains(&y);
    // Easy courses keep straight more often.
    let keep_straight = 0.65 - 0.07 * f32::from(request.difficulty);
    let start = [1, 0];
    let reserved = [0, 0];
    let mut cells = vec![start];
    let mut heading = Side::Right;
    let mut steps = vec![Step { at: start, entry: Side::Left, exit: None }];
    while cells.len() < request.tiles as usize {
        let here = *cells.last()?;
        let mut options: Vec<Side> = [heading, heading.turned(1), heading.turned(-1)]
            .into_iter()
            .filter(|s| {
                let (dx, dy) = s.step();
                let next = [here[0] + dx, here[1] + dy];
                inside(next) && next != reserved && !cells.contains(&next)
            })
            .collect();
        if options.is_empty() {
            return None;
        }
        let straight_on = options.contains(&heading) && unit(rng) < keep_straight;
        if !straight_on && options.len() > 1 {
            options.retain(|s| *s != heading);
        }
        let choice =
            if straight_on { heading } else { options[(unit(rng) * options.len() as f32) as usize % options.len()] };
        let (dx, dy) = choice.step();
        let next = [here[0] + dx, here[1] + dy];
        if let Some(last) = steps.last_mut() {
            last.exit = Some(choice);
        }
        steps.push(Step { at: next, entry: choice.opposite(), exit: None });
        cells.push(next);
        heading = choice;
    }
    Some(steps)
}

/// Turns (clockwise quarter turns) of tile picture `name` whose line goes from `entry` to `exit` (map frame).
fn turns_for(name: &str, entry: Side, exit: Option<Side>) -> Option<u8> {
    let image = format!("{name}.png");
    let kind = tile_types().iter().find(|t| t.image == image)?;
    (0..4u8).find(|turns| {
        let t = i32::from(*turns);
        let out = kind.exit_for(entry.turned(-t)).map(|s| s.turned(t));
        match exit {
            Some(exit) => out == Some(exit),
            None => kind.entries().any(|s| s.turned(t) == entry),
        }
    })
}

/// The sides of the turned tile `name` that have line (for checking where a junction's branches lead).
fn line_sides(name: &str, turns: u8) -> Vec<Side> {
    let image = format!("{name}.png");
    let Some(kind) = tile_types().iter().find(|t| t.image == image) else { return Vec::new() };
    kind.paths
        .iter()
        .filter_map(|(from, to)| Some([Side::parse(from)?, Side::parse(to.as_str()?)?]))
        .flatten()
        .map(|s| s.turned(i32::from(turns)))
        .collect()
}

/// Gives every step of the walk a tile.
fn lay_tiles(rng: &mut Pcg32, request: Request, walk: &[Step]) -> Course {
    let d = request.difficulty;
    let cells: Vec<[i32; 2]> = walk.iter().map(|s| s.at).collect();
    let checkpoint_every = if d >= 5 { 6 } else { 4 };
    let element_chance = 0.15 + 0.1 * f32::from(d);
    let mut tiles: Vec<CourseTile> = Vec::new();
    let mut since_checkpoint = 0;
    for (i, step) in walk.iter().enumerate() {
        let last = i + 1 == walk.len();
        let straight = step.exit == Some(step.entry.opposite());
        let after_straight = i > 0 && walk[i - 1].exit == Some(walk[i - 1].entry.opposite());
        let plain = |name: &str| CourseTile {
            at: step.at,
            tile: name.to_owned(),
            turns: turns_for(name, step.entry, step.exit).unwrap_or(0),
            checkpoint: false,
            obstacles: 0,
            speed_bumps: 0,
            ramp: false,
            ramp_down: false,
            ramp_slope_deg: None,
            zone_entrance: None,
            zone_exit: None,
            evacuation_point: None,
        };
        if i == 0 {
            tiles.push(plain("tile-0"));
            continue;
        }
        if last {
            tiles.push(plain("exit"));
            continue;
        }
        since_checkpoint += 1;
        if since_checkpoint >= checkpoint_every && walk.len() - i > 2 {
            let mut tile = plain(if straight { "tile-0" } else { "tile-12" });
            tile.checkpoint = true;
            since_checkpoint = 0;
            tiles.push(tile);
            continue;
        }
        let mut candidates: Vec<(&str, u8)> = Vec::new();
        if straight {
            candidates.push(("tile-0", 1));
            if d >= 2 {
                candidates.push(("tile-7", 2));
                if after_straight {
                    candidates.extend([("tile-11_2", 2), ("tile-20", 2)]);
                }
            }
            if d >= 3 {
                candidates.push(("tile-35", 3));
                if after_straight && d >= 4 {
                    candidates.push(("tile-11", 4));
                }
            }
            if d >= 4 {
                candidates.push(("seesaw", 4));
            }
        } else {
            candidates.push(("tile-12", 1));
            if d >= 2 {
                candidates.extend([("tile-3", 2), ("tile-5", 2), ("tile-6", 2)]);
            }
            if d >= 3 {
                candidates.extend([("tile-15", 3), ("tile-16", 3)]);
            }
        }
        // An element on this tile, or a plain one.
        let fancy = unit(rng) < element_chance;
        let pick = if fancy { candidates.len() } else { 1 };
        let mut tile = None;
        for _ in 0..6 {
            let (name, _) = candidates[(unit(rng) * pick as f32) as usize % pick];
            let Some(turns) = turns_for(name, step.entry, step.exit) else { continue };
            // A junction's side branches must lead to no tile of the path.
            let branches_free = line_sides(name, turns).into_iter().all(|s| {
                Some(s) == step.exit || s == step.entry || {
                    let (dx, dy) = s.step();
                    let next = [step.at[0] + dx, step.at[1] + dy];
                    !cells.contains(&next) && next != [0, 0]
                }
            });
            if branches_free {
                tile = Some(CourseTile { turns, ..plain(name) });
                break;
            }
        }
        let mut tile = tile.unwrap_or_else(|| plain(if straight { "tile-0" } else { "tile-12" }));
        // Items that lie on a plain straight.
        if tile.tile == "tile-0" && fancy && d >= 2 {
            match (unit(rng) * f32::from(d.min(4))) as u8 {
                0 | 1 => tile.speed_bumps = 1,
                2 => tile.obstacles = 1,
                _ => tile.ramp = true,
            }
        }
        tiles.push(tile);
    }
    tiles.sort_by_key(|t| (t.at[1], t.at[0]));
    Course {
        name: format!("rescue-random-{}-d{}", request.seed, d),
        description: format!(
            "A random Rescue Line course: {} tiles, difficulty {d} of 5, seed {}. The same seed gives the same course.",
            walk.len(),
            request.seed
        ),
        time_limit_secs: 480.0,
        tiles,
        start: walk[0].at,
        after_zone: None,
        victims: None,
        random: None,
        cms_size: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_course_and_every_course_is_valid() {
        for difficulty in 1..=5 {
            for seed in 0..20 {
                let request = Request { seed, tiles: 12, difficulty };
                let course = generate(request).expect("a course");
                assert_eq!(generate(request).expect("again"), course);
                let text = serde_json::to_string(&course).expect("json");
                let problems = crate::data::course_problems("generated.json", &text);
                assert!(problems.is_empty(), "seed {seed} difficulty {difficulty}: {problems:?}");
                let path = crate::data::convert::course_path(&course).expect("a path");
                assert_eq!(path.steps.len(), 12);
            }
        }
    }

    #[test]
    fn harder_courses_have_more_elements() {
        let count = |difficulty| {
            (0..20)
                .map(|seed| {
                    let course = generate(Request { seed, tiles: 16, difficulty }).expect("a course");
                    course
                        .tiles
                        .iter()
                        .filter(|t| {
                            t.obstacles + t.speed_bumps > 0
                                || t.ramp
                                || !matches!(t.tile.as_str(), "tile-0" | "tile-12" | "exit")
                        })
                        .count()
                })
                .sum::<usize>()
        };
        let (easy, hard) = (count(1), count(5));
        assert_eq!(easy, 0, "difficulty 1 is straights and gentle curves only");
        assert!(hard > 40, "difficulty 5 has elements on many tiles: {hard}");
    }

    #[test]
    fn out_of_range_requests_say_what_is_allowed() {
        let error = generate(Request { seed: 1, tiles: 2, difficulty: 3 }).expect_err("too few tiles");
        assert!(error.to_string().contains("4 to 60"));
        let error = generate(Request { seed: 1, tiles: 12, difficulty: 9 }).expect_err("too hard");
        assert!(error.to_string().contains("1 (easy) to 5 (hard)"));
    }
}
