//! Range checks on parsed data: the shape is right, but are the numbers sensible?

mod course;
mod music;
mod props;
mod soccer;

pub(crate) use course::validate_course;
pub(crate) use music::validate_song;

use super::arena::{Arena, FloorShape};
use super::field::SoccerField;
use super::kit::{Drive, RobotKit, SensorKind};
use super::scenario::{KitRef, MAX_BALL_SPEED_CM_PER_S, Scenario};

/// One out-of-range value: where and why.
#[derive(Debug)]
pub struct Problem {
    /// Field path, e.g. `robots[0].x_cm`.
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// Collects problems while walking a document.
#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn range(&mut self, path: impl Into<String>, value: f32, min: f32, max: f32, unit: &str) {
        if !value.is_finite() || value < min || value > max {
            self.problems.push(Problem {
                path: path.into(),
                message: format!("{value} {unit} is out of range; use a value from {min} to {max} {unit}"),
            });
        }
    }

    /// A list of at most `max` things, named `what`: a file with thousands is refused before each is checked.
    fn at_most(&mut self, path: &str, count: usize, max: usize, what: &str) -> bool {
        if count > max {
            self.fail(path, format!("{count} {what}: at most {max} (is the file the right one?)"));
            return false;
        }
        true
    }

    fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem { path: path.into(), message: message.into() });
    }

    /// A costume or prop colour: one of the named colours or `#rrggbb`.
    fn colour(&mut self, path: impl Into<String>, colour: &str) {
        if super::scenario::costume_rgb(colour).is_none() {
            let names: Vec<&str> = super::scenario::COSTUME_COLOURS.iter().map(|(n, _)| *n).collect();
            self.fail(path, format!("'{colour}' is not a colour: use #rrggbb or one of {}", names.join(", ")));
        }
    }
}

/// Largest arena side in cm (a 5 × 4 m dance stage fits with room to spare).
const MAX_ARENA_CM: f32 = 2000.0;
/// Most robots in one scenario (a 2 v 2 match has 4, a dance up to 4 and a performer).
pub const MAX_ROBOTS: usize = 16;
/// Most balls, floor shapes, floor tiles, walls and points of one line in a scenario.
const MAX_BALLS: usize = 16;
const MAX_SHAPES: usize = 5000;
const MAX_TILES: usize = 2500;
const MAX_WALLS: usize = 2000;
const MAX_LINE_POINTS: usize = 10_000;
/// Most sensors on one robot kit.
const MAX_SENSORS: usize = 32;
/// Longest kit name, in characters.
const MAX_KIT_NAME_CHARS: usize = 60;
/// Longest kit description, in characters.
const MAX_DESCRIPTION_CHARS: usize = 1000;
/// Longest kicker reload, in ms.
const MAX_KICKER_RELOAD_MS: u32 = 60_000;

pub(crate) fn validate_field(field: &SoccerField) -> Vec<Problem> {
    let mut check = Checker::default();
    let [length, width] = field.playing_area_cm;
    check.range("playing_area_cm[0]", length, 50.0, MAX_ARENA_CM, "cm");
    check.range("playing_area_cm[1]", width, 50.0, MAX_ARENA_CM, "cm");
    check.range("outer_area_cm", field.outer_area_cm, field.goal_depth_cm + 2.0, 100.0, "cm");
    check.range("line_width_cm", field.line_width_cm, 0.5, 10.0, "cm");
    check.range("goal_width_cm", field.goal_width_cm, 10.0, width * 0.9, "cm");
    check.range("goal_depth_cm", field.goal_depth_cm, 2.0, 30.0, "cm");
    let [depth, area_width] = field.penalty_area_cm;
    check.range("penalty_area_cm[0]", depth, 5.0, length / 2.0 - 10.0, "cm");
    check.range("penalty_area_cm[1]", area_width, field.goal_width_cm, width, "cm");
    check.range("penalty_corner_radius_cm", field.penalty_corner_radius_cm, 0.0, depth.min(area_width / 2.0), "cm");
    check.range("centre_circle_diameter_cm", field.centre_circle_diameter_cm, 10.0, width, "cm");
    check.range("neutral_spot_from_goal_line_cm", field.neutral_spot_from_goal_line_cm, depth, length / 2.0, "cm");
    check.problems
}

pub(crate) fn validate_scenario(scenario: &Scenario) -> Vec<Problem> {
    let mut check = Checker::default();
    check.range("duration_secs", scenario.duration_secs, 0.01, super::scenario::MAX_DURATION_SECS, "s");
    if !check.at_most("robots", scenario.robots.len(), MAX_ROBOTS, "robots")
        || !check.at_most("balls", scenario.balls.len(), MAX_BALLS, "balls")
    {
        return check.problems;
    }
    validate_arena(&mut check, &scenario.arena);
    if scenario.robots.is_empty() {
        check.fail("robots", "a scenario needs at least one robot");
    }
    let half_w = scenario.arena.width_cm / 2.0;
    let half_h = scenario.arena.height_cm / 2.0;
    for (i, robot) in scenario.robots.iter().enumerate() {
        let at = format!("robots[{i}]");
        if robot.slot.is_empty() || !robot.slot.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            check.fail(format!("{at}.slot"), "a slot name uses letters, digits, '-' and '_' only");
        }
        if scenario.robots[..i].iter().any(|other| other.slot == robot.slot) {
            check.fail(format!("{at}.slot"), format!("slot '{}' is used twice", robot.slot));
        }
        if let Some(default) = &robot.default_program
            && default != "remote"
            && default.strip_prefix("bot:").is_none_or(str::is_empty)
        {
            check.fail(
                format!("{at}.default_program"),
                format!("'{default}' is neither a built-in bot (\"bot:NAME\", e.g. \"bot:chaser\") nor \"remote\" (driven by hand)"),
            );
        }
        check.range(format!("{at}.x_cm"), robot.x_cm, -half_w, half_w, "cm");
        check.range(format!("{at}.y_cm"), robot.y_cm, -half_h, half_h, "cm");
        check.range(format!("{at}.heading_deg"), robot.heading_deg, -360.0, 360.0, "°");
        match &robot.kit {
            KitRef::Inline(kit) => check.problems.extend(validate_kit(kit, &format!("{at}.kit."))),
            KitRef::Named(name) => {
                if !crate::data::builtin::KITS.iter().any(|(known, _, _)| known == name) {
                    check.fail(
                        format!("{at}.kit"),
                        format!(
                            "there is no built-in robot kit called '{name}' (built-in: {})",
                            crate::data::builtin::kit_names()
                        ),
                    );
                }
            }
        }
    }
    if matches!(scenario.scoring, super::scenario::Scoring::RescueLine { .. }) && scenario.arena.rescue.is_none() {
        check.fail("arena", "Rescue Line scoring needs a course as its arena, e.g. \"arena\": \"rescue-first-line\"");
    }
    if let super::scenario::Scoring::RescueLine { no_progress_secs, .. } = &scenario.scoring {
        check.range("scoring.no_progress_secs", *no_progress_secs, 1.0, 600.0, "s");
    }
    for (i, robot) in scenario.robots.iter().enumerate() {
        let Some(costume) = &robot.costume else { continue };
        let at = format!("robots[{i}].costume");
        check.colour(format!("{at}.color"), &costume.color);
        if let Some(colour) = &costume.pattern_color {
            check.colour(format!("{at}.pattern_color"), colour);
        }
        check.range(format!("{at}.mass_g"), costume.mass_g, 0.0, 500.0, "g");
        if costume.name.as_ref().is_some_and(|n| n.chars().count() > 24) {
            check.fail(format!("{at}.name"), "a costume name fits on the robot's label: 24 characters at most");
        }
    }
    if let super::scenario::Scoring::LineSumo { circle_center, circle_radius_cm } = &scenario.scoring {
        if scenario.robots.len() != 2 {
            check.fail("robots", format!("line sumo is for two robots, this scenario has {}", scenario.robots.len()));
        }
        check.range("scoring.circle_radius_cm", *circle_radius_cm, 5.0, half_w.min(half_h), "cm");
        check.range("scoring.circle_center[0]", circle_center[0], -half_w, half_w, "cm");
        check.range("scoring.circle_center[1]", circle_center[1], -half_h, half_h, "cm");
    }
    if let super::scenario::Scoring::Dance { music, stage_cm, beat_tolerance_ms } = &scenario.scoring {
        for problem in validate_song(music) {
            check.fail(format!("scoring.music.{}", problem.path), problem.message);
        }
        check.range("scoring.stage_cm[0]", stage_cm[0], 50.0, scenario.arena.width_cm, "cm");
        check.range("scoring.stage_cm[1]", stage_cm[1], 50.0, scenario.arena.height_cm, "cm");
        check.range("scoring.beat_tolerance_ms", *beat_tolerance_ms, 10.0, 500.0, "ms");
    }
    if let super::scenario::Scoring::Soccer { half_secs, drill, .. } = &scenario.scoring {
        soccer::validate(&mut check, scenario, *half_secs, *drill);
    }
    props::validate(&mut check, scenario);
    for (i, ball) in scenario.balls.iter().enumerate() {
        let at = format!("balls[{i}]");
        check.range(format!("{at}.x_cm"), ball.x_cm, -half_w, half_w, "cm");
        check.range(format!("{at}.y_cm"), ball.y_cm, -half_h, half_h, "cm");
        check.range(format!("{at}.diameter_cm"), ball.diameter_cm, 1.0, 30.0, "cm");
        check.range(format!("{at}.mass_g"), ball.mass_g, 1.0, 2000.0, "g");
        for (i, value) in ball.velocity_cm_per_s.into_iter().enumerate() {
            let path = format!("{at}.velocity_cm_per_s[{i}]");
            check.range(path, value, -MAX_BALL_SPEED_CM_PER_S, MAX_BALL_SPEED_CM_PER_S, "cm/s");
        }
    }
    let noise = &scenario.sensor_noise;
    for (name, value) in [
        ("light", noise.light),
        ("distance_cm", noise.distance_cm),
        ("heading_deg", noise.heading_deg),
        ("gyro_deg_per_s", noise.gyro_deg_per_s),
        ("ball_direction_deg", noise.ball_direction_deg),
    ] {
        check.range(format!("sensor_noise.{name}"), value, 0.0, 100.0, "");
    }
    check.problems
}

fn validate_arena(check: &mut Checker, arena: &Arena) {
    check.range("arena.width_cm", arena.width_cm, 10.0, MAX_ARENA_CM, "cm");
    check.range("arena.height_cm", arena.height_cm, 10.0, MAX_ARENA_CM, "cm");
    if !check.at_most("arena.floor.shapes", arena.floor.shapes.len(), MAX_SHAPES, "floor shapes")
        || !check.at_most("arena.floor.tiles", arena.floor.tiles.len(), MAX_TILES, "floor tiles")
        || !check.at_most("arena.walls", arena.walls.len(), MAX_WALLS, "walls")
    {
        return;
    }
    for (i, shape) in arena.floor.shapes.iter().enumerate() {
        let at = format!("arena.floor.shapes[{i}]");
        match shape {
            FloorShape::Line { points, width_cm, .. } => {
                if points.len() < 2 {
                    check.fail(format!("{at}.points"), "a line needs at least two points");
                }
                check.at_most(&format!("{at}.points"), points.len(), MAX_LINE_POINTS, "points");
                check.range(format!("{at}.width_cm"), *width_cm, 0.1, 100.0, "cm");
            }
            FloorShape::Arc { radius_cm, width_cm, .. } => {
                check.range(format!("{at}.radius_cm"), *radius_cm, 0.1, MAX_ARENA_CM, "cm");
                check.range(format!("{at}.width_cm"), *width_cm, 0.1, 100.0, "cm");
            }
            FloorShape::Rect { size_cm, .. } => {
                check.range(format!("{at}.size_cm[0]"), size_cm[0], 0.0, MAX_ARENA_CM, "cm");
                check.range(format!("{at}.size_cm[1]"), size_cm[1], 0.0, MAX_ARENA_CM, "cm");
            }
            FloorShape::Polygon { points, .. } => {
                if points.len() < 3 {
                    check.fail(format!("{at}.points"), "a polygon needs at least three corners");
                }
            }
            FloorShape::Disc { radius_cm, .. } => {
                check.range(format!("{at}.radius_cm"), *radius_cm, 0.0, MAX_ARENA_CM, "cm");
            }
        }
    }
    for (i, tile) in arena.floor.tiles.iter().enumerate() {
        let at = format!("arena.floor.tiles[{i}]");
        check.range(format!("{at}.size_cm"), tile.size_cm, 1.0, MAX_ARENA_CM, "cm");
        if tile.quarter_turns > 3 {
            check.fail(format!("{at}.quarter_turns"), format!("{} is not 0, 1, 2 or 3", tile.quarter_turns));
        }
        if let Err(error) = crate::data::tiles::image(&tile.image) {
            check.fail(format!("{at}.image"), error.to_string());
        }
    }
    for (i, wall) in arena.walls.iter().enumerate() {
        let at = format!("arena.walls[{i}]");
        check.range(format!("{at}.thickness_cm"), wall.thickness_cm, 0.1, 50.0, "cm");
        if wall.from == wall.to {
            check.fail(at, "a wall's two ends must differ");
        }
    }
}

pub(crate) fn validate_kit(kit: &RobotKit, prefix: &str) -> Vec<Problem> {
    let mut check = Checker::default();
    let p = |field: &str| format!("{prefix}{field}");
    if kit.name.trim().is_empty() || kit.name.chars().count() > MAX_KIT_NAME_CHARS {
        check.fail(p("name"), format!("give the kit a name of 1 to {MAX_KIT_NAME_CHARS} characters"));
    }
    if kit.description.chars().count() > MAX_DESCRIPTION_CHARS {
        check.fail(p("description"), format!("keep the description to {MAX_DESCRIPTION_CHARS} characters"));
    }
    check.range(p("mass_g"), kit.mass_g, 10.0, 20_000.0, "g");
    check.range(p("traction"), kit.traction, 0.05, 2.0, "");
    match kit.body {
        super::kit::BodyShape::Box { length_cm, width_cm } => {
            check.range(p("body.length_cm"), length_cm, 2.0, 100.0, "cm");
            check.range(p("body.width_cm"), width_cm, 2.0, 100.0, "cm");
        }
        super::kit::BodyShape::Circle { diameter_cm } => {
            check.range(p("body.diameter_cm"), diameter_cm, 2.0, 100.0, "cm");
        }
    }
    let motor = kit.drive.motor();
    check.range(p("drive.max_wheel_speed_cm_per_s"), motor.max_wheel_speed_cm_per_s, 1.0, 1000.0, "cm/s");
    check.range(p("drive.max_wheel_accel_cm_per_s2"), motor.max_wheel_accel_cm_per_s2, 1.0, 20_000.0, "cm/s²");
    if let Some(push) = motor.stall_push_n {
        check.range(p("drive.stall_push_n"), push, 0.1, 500.0, "N");
    }
    check.range(p("drive.wheel_diameter_cm"), kit.drive.wheel_diameter_cm(), 0.5, 30.0, "cm");
    match &kit.drive {
        Drive::Differential { track_width_cm, .. } => {
            check.range(p("drive.track_width_cm"), *track_width_cm, 1.0, 100.0, "cm");
        }
        Drive::Omni { wheel_angles_deg, base_radius_cm, .. } => {
            if !(3..=8).contains(&wheel_angles_deg.len()) {
                check.fail(p("drive.wheel_angles_deg"), "an omni drive needs 3 to 8 wheels");
            }
            check.range(p("drive.base_radius_cm"), *base_radius_cm, 1.0, 50.0, "cm");
            for (i, angle) in wheel_angles_deg.iter().enumerate() {
                check.range(p(&format!("drive.wheel_angles_deg[{i}]")), *angle, -360.0, 360.0, "°");
            }
        }
    }
    if let Some(kicker) = &kit.kicker {
        check.range(p("kicker.ball_speed_cm_per_s"), kicker.ball_speed_cm_per_s, 1.0, 1000.0, "cm/s");
        check.range(p("kicker.reach_cm"), kicker.reach_cm, 0.0, 20.0, "cm");
        if kicker.reload_ms > MAX_KICKER_RELOAD_MS {
            check.fail(p("kicker.reload_ms"), format!("use a reload time from 0 to {MAX_KICKER_RELOAD_MS} ms"));
        }
    }
    if let Some(gripper) = &kit.gripper {
        check.range(p("gripper.reach_cm"), gripper.reach_cm, 0.0, 20.0, "cm");
    }
    if !check.at_most(&p("sensors"), kit.sensors.len(), MAX_SENSORS, "sensors") {
        return check.problems;
    }
    for (i, sensor) in kit.sensors.iter().enumerate() {
        let at = p(&format!("sensors[{i}]"));
        check.range(format!("{at}.x_cm"), sensor.x_cm, -60.0, 60.0, "cm");
        check.range(format!("{at}.y_cm"), sensor.y_cm, -60.0, 60.0, "cm");
        check.range(format!("{at}.angle_deg"), sensor.angle_deg, -360.0, 360.0, "°");
        match sensor.kind {
            SensorKind::Floor { spot_radius_cm } => {
                check.range(format!("{at}.spot_radius_cm"), spot_radius_cm, 0.0, 5.0, "cm");
            }
            SensorKind::Distance { range_cm } | SensorKind::Seeker { range_cm, .. } => {
                check.range(format!("{at}.range_cm"), range_cm, 1.0, 2000.0, "cm");
            }
            SensorKind::Touch { reach_cm } => {
                check.range(format!("{at}.reach_cm"), reach_cm, 0.1, 10.0, "cm");
            }
            SensorKind::Camera { fov_deg, range_cm } => {
                check.range(format!("{at}.fov_deg"), fov_deg, 1.0, 360.0, "°");
                check.range(format!("{at}.range_cm"), range_cm, 1.0, 2000.0, "cm");
            }
            SensorKind::Compass | SensorKind::Gyro | SensorKind::Tilt | SensorKind::Gps => {}
        }
    }
    check.problems
}
