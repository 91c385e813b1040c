//! Scenarios: one complete, reproducible simulation setup (arena, robots, balls, noise, rules, seed, duration).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::arena::Arena;
use super::kit::RobotKit;

/// A complete simulation setup. Given the same scenario, programs and seed the
/// simulator produces the same events, score and state hash everywhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short machine name, e.g. `line-oval`.
    pub name: String,
    /// One line saying what happens in it.
    pub description: String,
    /// Floor and walls: an arena object, or the name of a built-in soccer field (`assets/fields/NAME.json`),
    /// whose lines, goals and walls are then derived from the field's numbers, or of a Rescue Line course
    /// (`assets/courses/NAME.json`), whose tiles are laid on the floor.
    #[serde(deserialize_with = "super::field::arena_or_field_name")]
    #[schemars(with = "super::field::ArenaOrFieldName")]
    pub arena: Arena,
    /// The robots and where they start.
    pub robots: Vec<RobotPlacement>,
    /// Balls (IR-emitting) on the floor.
    #[serde(default)]
    pub balls: Vec<BallPlacement>,
    /// Props on the stage (Dance): performers walking a path, boxes robots can push.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub props: Vec<super::props::Prop>,
    /// Sensor noise; everything exact when left out.
    #[serde(default)]
    pub sensor_noise: SensorNoise,
    /// How the run is scored.
    #[serde(default)]
    pub scoring: Scoring,
    /// Seed of every random choice (sensor noise, Python's `random`).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Simulated length of the run, in seconds.
    pub duration_secs: f32,
}

fn default_seed() -> u64 {
    1
}

/// Longest run a scenario may last, in simulated seconds.
pub const MAX_DURATION_SECS: f32 = 3600.0;

/// The fastest a ball may start rolling, in cm/s (a hard kick is about 300).
pub const MAX_BALL_SPEED_CM_PER_S: f32 = 600.0;

impl Scenario {
    /// The music robots hear beats from: the Dance song, or a 120 bpm metronome for other scoring.
    pub fn song(&self) -> super::music::Song {
        match &self.scoring {
            Scoring::Dance { music, .. } => music.clone(),
            _ => super::music::default_song(),
        }
    }

    /// Replaces the seed and/or the duration, as `arena run --seed/--duration` and the
    /// page's `run({ seed, duration })` do. The error names the bad value and the allowed range.
    pub fn override_run(&mut self, seed: Option<u64>, duration_secs: Option<f32>) -> Result<(), String> {
        if let Some(duration) = duration_secs {
            if !(duration > 0.0 && duration <= MAX_DURATION_SECS) {
                return Err(format!(
                    "duration {duration}: give a number of seconds above 0 and at most {MAX_DURATION_SECS}"
                ));
            }
            self.duration_secs = duration;
        }
        if let Some(seed) = seed {
            self.seed = seed;
            self.remake_random_course()?;
        }
        Ok(())
    }

    /// On the `rescue-random` course: makes the course from the scenario's seed and puts the first robot on its
    /// start tile, facing along the line. Other arenas are left alone.
    pub fn remake_random_course(&mut self) -> Result<(), String> {
        let Some(random) = self.arena.rescue.as_ref().and_then(|c| c.random) else { return Ok(()) };
        let course = crate::data::generate::builtin_random(self.seed, Some(random)).map_err(|e| e.to_string())?;
        self.lay_course(&course)
    }

    /// This scenario (robots, kit, noise, scoring) on another Rescue Line course: the course becomes the arena,
    /// the first robot starts on its start tile facing along the line, the run lasts the course's time limit and
    /// takes the course's name. The course editor's "Try it" and `arena run COURSE.json` use it.
    pub fn on_course(mut self, course: &crate::data::course::Course) -> Result<Self, String> {
        self.lay_course(course)?;
        self.name.clone_from(&course.name);
        self.description.clone_from(&course.description);
        self.duration_secs = course.time_limit_secs;
        Ok(self)
    }

    fn lay_course(&mut self, course: &crate::data::course::Course) -> Result<(), String> {
        let path = crate::data::convert::course_path(course).map_err(|e| e.to_string())?;
        let [x, y] = course.cell_center(course.start);
        let heading_deg = match path.steps.first().and_then(|s| s.exit) {
            Some(crate::data::cms::Side::Right) | None => -90.0,
            Some(crate::data::cms::Side::Bottom) => 180.0,
            Some(crate::data::cms::Side::Left) => 90.0,
            Some(crate::data::cms::Side::Top) => 0.0,
        };
        if let Some(robot) = self.robots.first_mut() {
            (robot.x_cm, robot.y_cm, robot.heading_deg) = (x, y, heading_deg);
        }
        self.arena = course.to_arena();
        Ok(())
    }
}

/// Where a robot starts and which kit it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotPlacement {
    /// Program slot name, e.g. `robot` or `yellow1`.
    pub slot: String,
    /// Kit: the name of a built-in kit (`assets/robots/NAME.json`) or an inline kit.
    pub kit: KitRef,
    /// Start position x in cm (field coordinates).
    pub x_cm: f32,
    /// Start position y in cm (field coordinates).
    pub y_cm: f32,
    /// Start heading in degrees (0 = facing north / +y, 90 = facing west).
    #[serde(default)]
    pub heading_deg: f32,
    /// Program used when none is given on the command line: a built-in bot (`bot:wanderer`), or `remote` for a
    /// robot driven by hand (the page shows the drive pad; a replay keeps the drive).
    #[serde(default)]
    pub default_program: Option<String>,
    /// The robot only takes part when it is given a program (a dance stage has room for four; a solo uses one).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub optional: bool,
    /// How the robot looks (Dance): body colour, pattern, accessories, a name. Only its `mass_g` touches the physics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub costume: Option<Costume>,
    /// Sensors that tell the program nothing in this run (a what-if: a lesson's check that the program needs the
    /// sensor runs it again with the sensor frozen).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub frozen_sensors: Vec<FrozenSensor>,
}

/// A sensor that can be frozen for a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FrozenSensor {
    /// `tilt()` reads level floor (0, with the usual noise) everywhere, on ramps and seesaws too.
    Tilt,
}

/// A robot's costume, drawn in the browser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Costume {
    /// A name shown on the robot's label instead of its slot, e.g. `Sunny`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Body colour: a name (`red`, `orange`, `yellow`, `green`, `cyan`, `blue`, `purple`, `pink`, `white`,
    /// `black`, `silver`, `gold`) or `#rrggbb`.
    pub color: String,
    /// A pattern on the body.
    #[serde(default)]
    pub pattern: CostumePattern,
    /// The pattern's colour (same forms as `color`; white when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pattern_color: Option<String>,
    /// Things worn, drawn on top.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accessories: Vec<Accessory>,
    /// What the costume weighs, in g: added to the kit's mass (0–500).
    #[serde(default)]
    pub mass_g: f32,
}

/// A pattern on a costume.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CostumePattern {
    /// One colour.
    #[default]
    Plain,
    /// Stripes across the body.
    Stripes,
    /// Polka dots.
    Dots,
    /// A star in the middle.
    Star,
}

/// Something a costume wears.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Accessory {
    /// A pointed hat in the middle.
    Hat,
    /// A bow at the front.
    Bow,
    /// Two antennae at the front.
    Antennae,
    /// A cape trailing behind.
    Cape,
    /// A flower on top.
    Flower,
}

/// The colour names a costume may use, with their RGB.
pub const COSTUME_COLOURS: &[(&str, [u8; 3])] = &[
    ("red", [220, 50, 47]),
    ("orange", [245, 140, 30]),
    ("yellow", [240, 210, 40]),
    ("green", [60, 170, 70]),
    ("cyan", [40, 190, 210]),
    ("blue", [50, 100, 220]),
    ("purple", [140, 70, 190]),
    ("pink", [240, 120, 180]),
    ("white", [245, 245, 245]),
    ("black", [30, 30, 30]),
    ("silver", [190, 195, 200]),
    ("gold", [212, 175, 55]),
];

/// The RGB of a costume colour (a name or `#rrggbb`), or `None` when it is neither.
pub fn costume_rgb(colour: &str) -> Option<[u8; 3]> {
    if let Some(hex) = colour.strip_prefix('#') {
        if hex.len() != 6 {
            return None;
        }
        let byte = |i: usize| u8::from_str_radix(hex.get(i..i + 2)?, 16).ok();
        return Some([byte(0)?, byte(2)?, byte(4)?]);
    }
    COSTUME_COLOURS.iter().find(|(name, _)| name.eq_ignore_ascii_case(colour)).map(|(_, rgb)| *rgb)
}

/// A kit given by name or written out in full.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum KitRef {
    /// The name of a built-in kit.
    Named(String),
    /// A kit written out in the scenario.
    Inline(Box<RobotKit>),
}

/// A ball and where it starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BallPlacement {
    /// Start position x in cm.
    pub x_cm: f32,
    /// Start position y in cm.
    pub y_cm: f32,
    /// Diameter in cm (the RCJ IR ball is 7.4 cm).
    #[serde(default = "default_ball_diameter_cm")]
    pub diameter_cm: f32,
    /// Mass in grams.
    #[serde(default = "default_ball_mass_g")]
    pub mass_g: f32,
    /// What sensors see it: the Lightweight IR ball (`ir`, IR seekers) or the Open league's orange ball
    /// (`orange`, cameras).
    #[serde(default)]
    pub kind: BallKind,
    /// How fast and which way it is rolling at the start, in cm/s (field frame; default at rest): a shot rolled
    /// at a goal for a goalkeeper to save, a pass to take.
    #[serde(default, skip_serializing_if = "is_at_rest")]
    pub velocity_cm_per_s: [f32; 2],
}

fn is_at_rest(velocity: &[f32; 2]) -> bool {
    *velocity == [0.0, 0.0]
}

/// Which sensors see a ball.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BallKind {
    /// The pulsed infrared ball (7.4 cm): `ball()` finds it.
    #[default]
    Ir,
    /// The orange golf ball of the Open league (4.2 cm): `camera_ball()` finds it.
    Orange,
    /// A ball that glows with visible light (the Japan Open 2001's): `ball()` finds it with a light seeker.
    Light,
    /// A live victim in a Rescue Line evacuation zone: a silver ball (4–5 cm); `camera_victim()` finds it.
    Live,
    /// A dead victim: a black ball; `camera_victim()` finds it.
    Dead,
}

impl BallKind {
    /// `"live"` or `"dead"` for a victim (what `camera_victim()` and `holding()` report); `None` for a soccer ball.
    pub fn victim_name(self) -> Option<&'static str> {
        match self {
            Self::Live => Some("live"),
            Self::Dead => Some("dead"),
            Self::Ir | Self::Orange | Self::Light => None,
        }
    }
}

fn default_ball_diameter_cm() -> f32 {
    7.4
}
fn default_ball_mass_g() -> f32 {
    80.0
}

/// Standard deviations of the Gaussian noise added to each sensor reading (0 = exact).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Floor light reading, in light units (0–100).
    pub light: f32,
    /// Distance sensors, in cm.
    pub distance_cm: f32,
    /// Compass, in degrees.
    pub heading_deg: f32,
    /// Gyro, in degrees per second.
    pub gyro_deg_per_s: f32,
    /// IR seeker direction, in degrees.
    pub ball_direction_deg: f32,
}

/// How a run is scored.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Scoring {
    /// No challenge: the score reports distance travelled.
    #[default]
    Free,
    /// Line following: time on the line and laps around a centre point.
    LineFollow {
        /// A robot counts as on the line while its centre is within this distance of a black line, in cm.
        #[serde(default = "default_on_line_cm")]
        on_line_within_cm: f32,
        /// Laps are full turns of the robot around this point `[x_cm, y_cm]`.
        lap_center: [f32; 2],
    },
    /// Soccer with the automatic referee: the score is goals per team (`yellow`, `blue`).
    /// The arena must be a soccer field; robot slots are `yellow1`, `yellow2`, `blue1`, `blue2`.
    Soccer {
        /// Which rules the referee applies.
        rules: SoccerRuleSet,
        /// Length of each half in seconds (the rules: 600). The run's `duration_secs` may end the match early.
        #[serde(default = "default_half_secs")]
        half_secs: f32,
        /// A practice drill (a penalty kick, an empty goal): robots and ball start where the drill needs them.
        /// A match (`false`, the default) must start from a legal kick-off: the ball on the centre spot, every robot
        /// on its own half and outside the centre circle, which the loader checks.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        drill: bool,
    },
    /// Rescue Line with the official 2025 scoring: the arena must be a course (`"arena": "rescue-first-line"`);
    /// the first robot runs it. The run ends at the exit or at the course's time limit.
    RescueLine {
        /// Seconds without reaching a new tile before the referee calls a lack of progress.
        #[serde(default = "default_no_progress_secs")]
        no_progress_secs: f32,
        /// After three lacks of progress in a section, skip to the next checkpoint (the rules let a team ask).
        #[serde(default = "yes")]
        skip_after_three: bool,
    },
    /// Line sumo: two robots follow lines to a circle and compete for it; the score is the seconds each held it
    /// (inside while the other is not). The bonus scenario `line-sumo`.
    LineSumo {
        /// The circle's centre `[x_cm, y_cm]`.
        circle_center: [f32; 2],
        /// The circle's radius in cm; a robot is inside while its centre is.
        circle_radius_cm: f32,
    },
    /// Dance (OnStage): robots perform to music; the score is formative feedback (beat sync, stage coverage,
    /// variety, coordination, reactions) for the judges, who stay in charge.
    Dance {
        /// The song: the name of a built-in one (`assets/music/NAME.json`) or a song written out (a team's own
        /// recording as a beat map). `beat()` and the judge use its beats.
        #[serde(deserialize_with = "super::music::song_or_name")]
        #[schemars(with = "super::music::SongOrName")]
        music: super::music::Song,
        /// The stage `[width along x, depth along y]` in cm, centred on the arena (the rules: 500 × 400).
        #[serde(default = "default_stage_cm")]
        stage_cm: [f32; 2],
        /// A change of move or LED counts as on the beat within this many ms of one.
        #[serde(default = "default_beat_tolerance_ms")]
        beat_tolerance_ms: f32,
    },
}

fn default_stage_cm() -> [f32; 2] {
    [500.0, 400.0]
}

fn default_beat_tolerance_ms() -> f32 {
    100.0
}

fn default_no_progress_secs() -> f32 {
    60.0
}

fn yes() -> bool {
    true
}

/// Rule sets of the soccer referee (`docs/SOCCER.md` lists what each one calls).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SoccerRuleSet {
    /// RCJ Soccer Lightweight, 2 v 2, IR ball.
    #[serde(rename = "lightweight-2v2")]
    Lightweight2v2,
    /// RCJ Soccer Open, 2 v 2, orange ball for cameras.
    #[serde(rename = "open-2v2")]
    Open2v2,
    /// RCJ Soccer Entry, 1 v 1: no out of bounds, walls may be touched.
    #[serde(rename = "entry-1v1")]
    Entry1v1,
    /// Like the Soccer Simulation league's automatic referee (rcj-soccersim timings).
    Simulation,
    /// RoboCupJunior's first soccer (2000–2003): walls all round and no lines, so no out of bounds, multiple
    /// defence or pushing; the ball cannot leave the field; no cap on the goal difference.
    #[serde(rename = "classic-2000")]
    Classic2000,
}

impl SoccerRuleSet {
    /// Every rule set, in the order the kit builder lists their inspections.
    pub const ALL: [Self; 5] =
        [Self::Lightweight2v2, Self::Open2v2, Self::Entry1v1, Self::Classic2000, Self::Simulation];

    /// The name scenario files use (`"lightweight-2v2"`, …).
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Lightweight2v2 => "lightweight-2v2",
            Self::Open2v2 => "open-2v2",
            Self::Entry1v1 => "entry-1v1",
            Self::Simulation => "simulation",
            Self::Classic2000 => "classic-2000",
        }
    }
}

fn default_half_secs() -> f32 {
    600.0
}

fn default_on_line_cm() -> f32 {
    6.0
}

impl KitRef {
    /// The kit itself: a built-in kit looked up by name, or a copy of the one written out.
    pub fn resolve(&self) -> Result<RobotKit, super::DataError> {
        match self {
            Self::Named(name) => super::builtin::kit(name),
            Self::Inline(kit) => Ok((**kit).clone()),
        }
    }
}

impl<'de> Deserialize<'de> for KitRef {
    /// A string is a kit name; an object is a kit, parsed strictly so that a
    /// mistake inside it is reported with its own field path.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct KitRefVisitor;

        impl<'de> serde::de::Visitor<'de> for KitRefVisitor {
            type Value = KitRef;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a kit name such as \"lego-small\" or a kit object")
            }

            fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<KitRef, E> {
                Ok(KitRef::Named(name.to_owned()))
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<KitRef, A::Error> {
                let kit = RobotKit::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(KitRef::Inline(Box::new(kit)))
            }
        }

        deserializer.deserialize_any(KitRefVisitor)
    }
}
