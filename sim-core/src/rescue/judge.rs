//! The Rescue Line referee and scorer: watches the robot tile by tile along
//! the course's path and writes every point earned or lost as an event with
//! its tile and reason (the score trace). Scoring is the official 2025 one
//! ([`super::official_score`]) applied to a run record kept in the CMS's own
//! shape, so a run here scores what the CMS would give for it.
//!
//! - A tile is **reached** when the robot's centre is on it (for a round robot, more than half of it), in path
//!   order. Its items (gap, intersection, obstacle, speed bump, ramp, seesaw) score when the robot goes on to
//!   the next tile; the tiles themselves score at the next checkpoint, 5 each less 2 per lack of progress.
//! - **Lack of progress**: the robot's centre on a tile that is not the current, previous or next one (a wrong
//!   turn) for a second, off the course for two seconds, or no new tile for `no_progress_secs`. The robot is put
//!   back on the last checkpoint, facing along the line; after three in one section it may skip to the next.
//! - **Victims**: a victim ball lying (not held) on an evacuation point is rescued and leaves play; the order goes
//!   into the run record, so the multiplier follows the live-before-dead rule. After a lack of progress the
//!   victims not yet rescued go back to where they started. Next to an obstacle a robot may leave its tile for a
//!   few seconds to drive round it.
//! - The run ends on the exit tile (exit bonus and the last tiles score) or at the course's time limit.

use serde_json::{Value, json};

use super::cms::{Side, tile_types};
use super::convert::course_path;
use super::official_score::{CmsRun, MapFacts, Rescue, RunTile, ScoredItem, VictimType, ZoneType, score_2025};
use super::path::CoursePath;
use super::zone::EvacuationTriangle;
use crate::data::course::Course;
use crate::data::course::EvacuationPoint;
use crate::data::scenario::BallKind;
use crate::events::{Event, EventKind, RescueCall, RescueRule};
use crate::geometry::Vec2;
use crate::judge::Pitch;
use crate::physics::BodyPose;

/// A wrong tile for this long is a wrong turn, not a robot brushing a corner.
const WRONG_TILE_SECS: f64 = 1.0;
/// Off the course for this long is a lost line.
const OFF_COURSE_SECS: f64 = 2.0;
/// Next to an obstacle a robot may leave its tile this long to drive around it.
const OBSTACLE_DETOUR_SECS: f64 = 6.0;

/// One line of the score breakdown.
#[derive(Clone, Debug, PartialEq)]
struct Award {
    item: &'static str,
    tile: [i32; 2],
    points: i32,
}

/// The referee of one Rescue Line run.
#[derive(Clone, Debug)]
pub(crate) struct RescueJudge {
    course: Course,
    path: CoursePath,
    /// The run as the CMS records it: items per path position, lack of progress per section, exit.
    run: CmsRun,
    /// Path positions of the checkpoints after the start, in order.
    checkpoints: Vec<usize>,
    no_progress_secs: f32,
    skip_after_three: bool,
    /// The last path position reached.
    position: usize,
    /// The path position of the last checkpoint reached (0: the start).
    restart: usize,
    /// Checkpoint section the robot is in (0 before the first checkpoint; 1 from the start when the start tile
    /// is a checkpoint, as the CMS counts it).
    section: usize,
    /// The path position whose line runs into the evacuation zone.
    before_zone: Option<usize>,
    /// Since which tick the robot has been somewhere it should not be.
    astray_since: Option<u64>,
    last_progress_tick: u64,
    time_limit_ticks: u64,
    awards: Vec<Award>,
    ended: bool,
    /// The evacuation points.
    evacuation: Vec<EvacuationTriangle>,
    /// Per ball: where it started (taken at the start of the run; victims go back there after a lack of
    /// progress) and whether it has been rescued.
    victims: Vec<(Vec2, bool)>,
}

fn item(name: &str, count: u32) -> ScoredItem {
    ScoredItem { item: name.to_owned(), scored: false, count }
}

impl RescueJudge {
    /// A judge for the course of the scenario's arena, if it has one with a path.
    pub(crate) fn new(course: &Course, no_progress_secs: f32, skip_after_three: bool, tick_us: u64) -> Option<Self> {
        let path = course_path(course).ok()?;
        let before_zone = path.steps.iter().position(|step| {
            step.exit.is_some_and(|exit| {
                let next = step.coord.beside(exit);
                course.tile_at([next.x, next.y]).is_some_and(crate::data::course::CourseTile::is_zone)
            })
        });
        let mut checkpoints = Vec::new();
        let mut start_is_checkpoint = false;
        let tiles = path
            .steps
            .iter()
            .enumerate()
            .map(|(i, step)| {
                let Some(tile) = course.tile_at([step.coord.x, step.coord.y]) else { return RunTile::default() };
                let kind = tile_types().iter().find(|t| t.image == tile.image());
                let (gaps, intersections, seesaws) = kind.map_or((0, 0, 0), |k| (k.gaps, k.intersections, k.seesaw));
                // The CMS's items of a path position, in the order its `initRunData.js` lists them.
                let mut items = Vec::new();
                for (name, count) in [
                    ("obstacle", tile.obstacles),
                    ("speedbump", tile.speed_bumps),
                    ("gap", gaps),
                    ("intersection", intersections),
                    ("seesaw", seesaws),
                    ("ramp", u32::from(tile.ramp)),
                    ("checkpoint", u32::from(tile.checkpoint)),
                ] {
                    if count > 0 {
                        items.push(item(name, if name == "ramp" || name == "checkpoint" { 1 } else { count }));
                    }
                }
                if tile.checkpoint {
                    if i == 0 {
                        // A checkpoint on the start tile is a section of no tiles: the robot is there at once.
                        start_is_checkpoint = true;
                        if let Some(checkpoint) = items.last_mut() {
                            checkpoint.scored = true;
                        }
                    } else {
                        checkpoints.push(i);
                    }
                }
                RunTile { scored_items: items }
            })
            .collect();
        let run = CmsRun {
            tiles,
            lops: vec![0; checkpoints.len() + usize::from(start_is_checkpoint) + 1],
            exit_bonus: false,
            showed_up: true,
            rescue_order: Vec::new(),
        };
        let time_limit_ticks = (f64::from(course.time_limit_secs) * 1e6 / tick_us as f64).round() as u64;
        Some(Self {
            course: course.clone(),
            path,
            run,
            checkpoints,
            no_progress_secs,
            skip_after_three,
            position: 0,
            restart: 0,
            section: usize::from(start_is_checkpoint),
            before_zone,
            astray_since: None,
            last_progress_tick: 0,
            time_limit_ticks,
            awards: vec![Award { item: "start", tile: course.start, points: 5 }],
            ended: false,
            evacuation: super::zone::evacuation_points(course),
            victims: Vec::new(),
        })
    }

    /// Whether the run is over (exit reached or time up).
    pub(crate) fn has_ended(&self) -> bool {
        self.ended
    }

    fn tile(&self, position: usize) -> [i32; 2] {
        let c = self.path.steps[position].coord;
        [c.x, c.y]
    }

    fn call(&self, pitch: &mut Pitch<'_>, kind: RescueRule, position: usize, points: i32, explanation: String) {
        let at = pitch.robot_pos(0);
        let call = RescueCall {
            kind,
            slot: pitch.robots[0].slot.clone(),
            tile: self.tile(position),
            points,
            at_cm: [at.x, at.y],
            explanation,
        };
        pitch.events.push(Event { t_secs: pitch.seconds(), kind: EventKind::Rescue(call) });
    }

    fn award(
        &mut self,
        pitch: &mut Pitch<'_>,
        kind: RescueRule,
        item: &'static str,
        position: usize,
        points: i32,
        text: String,
    ) {
        self.awards.push(Award { item, tile: self.tile(position), points });
        self.call(pitch, kind, position, points, text);
    }

    /// Looks at the robot after a physics step.
    pub(crate) fn judge(&mut self, pitch: &mut Pitch<'_>) {
        if self.ended || pitch.robots.is_empty() {
            return;
        }
        if self.victims.is_empty() {
            self.victims = pitch.balls.iter().map(|b| (pitch.physics.pose(b.body).position_cm, false)).collect();
        }
        self.watch_victims(pitch);
        let here = self.course.cell_at(pitch.robot_pos(0));
        if Some(self.position) == self.before_zone
            && here.and_then(|at| self.course.tile_at(at)).is_some_and(crate::data::course::CourseTile::is_zone)
        {
            // Into the evacuation zone from the tile before it: that tile is done (the next path position is the
            // tile after the zone, reached only on the way out).
            self.finish_items(pitch, self.position);
        }
        let next = self.position + 1;
        if next < self.path.steps.len() && here == Some(self.tile(next)) {
            self.reach(pitch, next);
        } else {
            self.watch_for_lack_of_progress(pitch, here);
        }
        let limit_ticks = self.time_limit_ticks.min(pitch.total_ticks.saturating_sub(1));
        if !self.ended && pitch.tick >= limit_ticks {
            let limit = limit_ticks as f64 * pitch.tick_secs;
            let text = format!("Time is up ({limit:.0} s): the run ends here.");
            self.call(pitch, RescueRule::TimeUp, self.position, 0, text);
            self.ended = true;
        }
    }

    /// The robot went on from path position `done`: the items it crossed there score (each once: a scored
    /// item stays scored).
    fn finish_items(&mut self, pitch: &mut Pitch<'_>, done: usize) {
        let mut earned = Vec::new();
        for scored in &mut self.run.tiles[done].scored_items {
            let (kind, label, points) = match scored.item.as_str() {
                "gap" => (RescueRule::Gap, "gap", 10),
                "speedbump" => (RescueRule::SpeedBump, "speed_bump", 10),
                "intersection" => (RescueRule::Intersection, "intersection", 10 * scored.count as i32),
                "ramp" => (RescueRule::Ramp, "ramp", 10 * scored.count as i32),
                "obstacle" => (RescueRule::Obstacle, "obstacle", 20 * scored.count as i32),
                "seesaw" => (RescueRule::Seesaw, "seesaw", 20 * scored.count as i32),
                _ => continue,
            };
            if !scored.scored {
                scored.scored = true;
                earned.push((kind, label, points));
            }
        }
        for (kind, label, points) in earned {
            let text = format!("{} on tile {:?}: +{points} points.", explain_item(label), self.tile(done));
            self.award(pitch, kind, label, done, points, text);
        }
    }

    fn reach(&mut self, pitch: &mut Pitch<'_>, position: usize) {
        // The tile just left is done: its items score.
        self.finish_items(pitch, position - 1);
        self.position = position;
        self.last_progress_tick = pitch.tick;
        self.astray_since = None;
        let last = position + 1 == self.path.steps.len();
        let is_exit = self.course.tile_at(self.tile(position)).is_some_and(|t| t.tile == "exit");
        let each = |judge: &Self| (5 - 2 * judge.run.lops[judge.section] as i32).max(0);
        let mut told = false;
        if let Some(checkpoint) =
            self.run.tiles[position].scored_items.iter_mut().find(|s| s.item == "checkpoint" && !s.scored)
        {
            checkpoint.scored = true;
            let tiles = (position - self.restart) as i32;
            let each = each(self);
            let points = tiles * each;
            let text = format!("Checkpoint {:?}: {tiles} tiles × {each} points = {points}.", self.tile(position));
            self.award(pitch, RescueRule::Checkpoint, "checkpoint", position, points, text);
            self.restart = position;
            self.section += 1;
            told = true;
        }
        // An exit tile that is also a checkpoint: the checkpoint pays for the tiles up to it, the exit still ends
        // the run with its bonus (the CMS scores both).
        if last && is_exit {
            self.run.exit_bonus = true;
            let all_lops: i32 = self.run.lops.iter().map(|l| *l as i32).sum();
            let bonus = (60 - 5 * all_lops).max(0);
            let tiles = (position - self.restart) as i32;
            let each = each(self);
            let text = format!(
                "Exit reached! Exit bonus 60 − 5 × {all_lops} lack of progress = {bonus}, and the last {tiles} tiles \
                 × {each} = {}. The run ends.",
                tiles * each
            );
            self.award(pitch, RescueRule::Exit, "exit", position, bonus, text);
            self.awards.push(Award { item: "tiles", tile: self.tile(position), points: tiles * each });
            self.ended = true;
        } else if !told {
            let text =
                format!("Tile {:?} reached: worth {} at the next checkpoint.", self.tile(position), points(each(self)));
            self.call(pitch, RescueRule::Tile, position, 0, text);
        }
    }

    fn watch_for_lack_of_progress(&mut self, pitch: &mut Pitch<'_>, here: Option<[i32; 2]>) {
        let near = |offset: isize| {
            self.position.checked_add_signed(offset).filter(|p| *p < self.path.steps.len()).map(|p| self.tile(p))
        };
        let (previous, current, following) = (near(-1), near(0), near(1));
        let in_zone = here.and_then(|at| self.course.tile_at(at)).is_some_and(crate::data::course::CourseTile::is_zone);
        let expected = here.is_some_and(|at| [previous, current].contains(&Some(at))) || in_zone;
        let near_obstacle = [previous, current, following]
            .iter()
            .flatten()
            .any(|at| self.course.tile_at(*at).is_some_and(|t| t.obstacles > 0));
        let (wrong_tile_secs, off_course_secs) = if near_obstacle {
            (OBSTACLE_DETOUR_SECS, OBSTACLE_DETOUR_SECS)
        } else {
            (WRONG_TILE_SECS, OFF_COURSE_SECS)
        };
        let reason = if expected {
            self.astray_since = None;
            None
        } else {
            let since = *self.astray_since.get_or_insert(pitch.tick);
            let astray_secs = (pitch.tick - since) as f64 * pitch.tick_secs;
            match here {
                None if astray_secs >= off_course_secs => Some("the robot left the course".to_owned()),
                Some(at) if astray_secs >= wrong_tile_secs => Some(format!(
                    "the robot went to tile {at:?}, but the line goes on to tile {:?}",
                    following.or(current).unwrap_or_default()
                )),
                _ => None,
            }
        };
        let stuck_secs = (pitch.tick - self.last_progress_tick) as f64 * pitch.tick_secs;
        let reason = reason.or_else(|| {
            (stuck_secs >= f64::from(self.no_progress_secs))
                .then(|| format!("no new tile for {:.0} s", self.no_progress_secs))
        });
        if let Some(reason) = reason {
            self.lack_of_progress(pitch, &reason);
        }
    }

    fn lack_of_progress(&mut self, pitch: &mut Pitch<'_>, reason: &str) {
        self.run.lops[self.section] += 1;
        let count = self.run.lops[self.section];
        let each = (5 - 2 * count as i32).max(0);
        let next_checkpoint = self.checkpoints.iter().copied().find(|c| *c > self.restart);
        let text = format!(
            "Lack of progress ({count} in this section): {reason}. Back to the last checkpoint; the tiles of this \
             section are now worth {} each, the exit bonus 5 less.",
            points(each)
        );
        self.call(pitch, RescueRule::LackOfProgress, self.position, 0, text);
        if count >= 3
            && self.skip_after_three
            && let Some(skip_to) = next_checkpoint
        {
            let text =
                format!("Third lack of progress: the robot skips to the next checkpoint {:?}.", self.tile(skip_to));
            self.restart = skip_to;
            self.section += 1;
            self.call(pitch, RescueRule::Skip, skip_to, 0, text);
        }
        self.position = self.restart;
        self.place_on(pitch, self.restart);
        self.put_victims_back(pitch);
        self.last_progress_tick = pitch.tick;
        self.astray_since = None;
    }

    /// A victim lying (not held) on an evacuation point is rescued: it goes into the rescue order and out of play.
    fn watch_victims(&mut self, pitch: &mut Pitch<'_>) {
        for (i, ball) in pitch.balls.iter().enumerate() {
            let victim_type = match ball.kind {
                BallKind::Live => VictimType::Live,
                BallKind::Dead => VictimType::Dead,
                BallKind::Ir | BallKind::Orange | BallKind::Light => continue,
            };
            if self.victims.get(i).is_none_or(|v| v.1) || !pitch.physics.is_in_play(ball.body) {
                continue;
            }
            let centre = pitch.physics.pose(ball.body).position_cm;
            let Some(point) = self.evacuation.iter().find(|t| t.contains(centre)) else { continue };
            let zone_type = match point.colour {
                EvacuationPoint::Green => ZoneType::Green,
                EvacuationPoint::Red => ZoneType::Red,
            };
            let counts = self.course.cms_victims();
            let live_total = counts.live;
            let live_before = self.run.rescue_order.iter().filter(|r| r.victim_type == VictimType::Live).count();
            let live_counted = self
                .run
                .rescue_order
                .iter()
                .filter(|r| r.victim_type == VictimType::Live && r.zone_type != Some(ZoneType::Red))
                .count() as u32;
            let dead_before = self.run.rescue_order.iter().filter(|r| r.victim_type == VictimType::Dead).count();
            let each = (1400 - 50 * i64::from(self.zone_lops())).max(1250) as f64 / 1000.0;
            // The CMS's judge screen takes no more rescues of a kind than the map has victims of it.
            let (before, most) = match victim_type {
                VictimType::Dead => (dead_before, counts.dead),
                _ => (live_before, counts.live),
            };
            if before as u32 >= most {
                self.victims[i].1 = true;
                pitch.physics.set_in_play(ball.body, false);
                let text = format!(
                    "A {} more on an evacuation point, but the course has only {most}: the referee records no more \
                     (the CMS takes at most the map's count).",
                    victim_type.describe()
                );
                self.call(pitch, RescueRule::VictimRescued, self.position, 0, text);
                continue;
            }
            let text = match (victim_type, zone_type) {
                (VictimType::Live, ZoneType::Green) => {
                    format!("Live victim on the green evacuation point: the score is multiplied by {each:.2}.")
                }
                (VictimType::Dead, ZoneType::Red) if live_counted == live_total => {
                    format!("Dead victim on the red evacuation point: the score is multiplied by {each:.2}.")
                }
                (VictimType::Dead, ZoneType::Red) => "Dead victim on the red evacuation point, but before every live \
                     victim was rescued: it does not count (rescue the silver balls first)."
                    .to_owned(),
                (VictimType::Live, _) => "Live victim on the red point: it belongs on the green one, so it does not \
                     count."
                    .to_owned(),
                (_, _) => "Dead victim on the green point: it belongs on the red one, so it does not \
                     count."
                    .to_owned(),
            };
            self.run.rescue_order.push(Rescue { victim_type, zone_type: Some(zone_type) });
            self.victims[i].1 = true;
            pitch.physics.set_in_play(ball.body, false);
            self.last_progress_tick = pitch.tick;
            self.call(pitch, RescueRule::VictimRescued, self.position, 0, text);
        }
    }

    /// Lacks of progress in the checkpoint section of the evacuation zone (they lower the victim multiplier).
    fn zone_lops(&self) -> u32 {
        self.run.lops.get(self.path.evacuation_lop_index.unwrap_or(0)).copied().unwrap_or(0)
    }

    /// After a lack of progress, victims not yet rescued go back to where they started (the gripper lets go).
    fn put_victims_back(&mut self, pitch: &mut Pitch<'_>) {
        for robot in pitch.robots.iter_mut() {
            robot.holding = None;
            robot.grip_request = None;
        }
        for (ball, (start, rescued)) in pitch.balls.iter().zip(&self.victims) {
            if !rescued && matches!(ball.kind, BallKind::Live | BallKind::Dead) {
                pitch.physics.place(ball.body, BodyPose { position_cm: *start, angle_rad: 0.0 });
                pitch.physics.set_in_play(ball.body, true);
            }
        }
    }

    /// Puts the robot on the tile of path position `position`, facing the way the line leaves it.
    fn place_on(&self, pitch: &mut Pitch<'_>, position: usize) {
        let step = self.path.steps[position];
        let [x, y] = self.course.cell_center(self.tile(position));
        let facing = step.exit.or(step.entry.map(Side::opposite)).unwrap_or(Side::Right);
        let angle_rad = match facing {
            Side::Right => 0.0,
            Side::Top => core::f32::consts::FRAC_PI_2,
            Side::Left => core::f32::consts::PI,
            Side::Bottom => -core::f32::consts::FRAC_PI_2,
        };
        pitch.place_robot(0, BodyPose { position_cm: Vec2::new(x, y), angle_rad });
    }

    /// The score object: the official total, its breakdown, lacks of progress, victims and the run record.
    pub(crate) fn score(&self) -> Value {
        let counts = self.course.cms_victims();
        let facts =
            MapFacts { live_victims: counts.live, evacuation_lop_index: self.path.evacuation_lop_index.unwrap_or(0) };
        // The judge keeps one count per section, so the formula always finds what it reads.
        let (total, raw, multiplier) =
            score_2025(&self.run, facts).map_or((0, 0, 1.0), |s| (s.score, s.raw_score, s.multiplier));
        let breakdown: Vec<Value> =
            self.awards.iter().map(|a| json!({ "item": a.item, "tile": a.tile, "points": a.points })).collect();
        json!({
            "total": total,
            "raw": raw,
            "multiplier": multiplier,
            "breakdown": breakdown,
            "lack_of_progress": self.run.lops.iter().sum::<u32>(),
            "victims": { "rescued": self.run.rescue_order.len(), "live": counts.live, "dead": counts.dead },
            "tiles_reached": self.position,
            "path_tiles": self.path.steps.len(),
            "exit": self.run.exit_bonus,
            "cms_run": self.run,
        })
    }
}

/// "1 point", "3 points".
fn points(n: i32) -> String {
    if n == 1 { "1 point".to_owned() } else { format!("{n} points") }
}

fn explain_item(label: &str) -> &'static str {
    match label {
        "gap" => "Gap crossed",
        "speed_bump" => "Speed bump crossed",
        "intersection" => "Intersection taken the right way",
        "ramp" => "Ramp climbed",
        "obstacle" => "Obstacle passed",
        "seesaw" => "Seesaw crossed",
        _ => "Item",
    }
}
