//! RoboCupJunior soccer fields described by the numbers of the rules
//! (`assets/fields/*.json`), and the arena derived from them: green floor with
//! white lines, goals, walls and the marks the referee needs (goals, penalty
//! areas, neutral spots).
//!
//! The long side of the field runs along `x`: the **yellow goal is west**
//! (−x) and the **blue goal east** (+x). Team yellow defends the yellow goal in
//! the first half; teams swap at half time.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::arena::{Arena, ColorName, Floor, FloorShape, Paint, Wall};

/// A soccer field as the rules give it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoccerField {
    /// Short machine name, e.g. `lightweight-2025`.
    pub name: String,
    /// One line saying which league's field this is.
    pub description: String,
    /// Playing area `[length along x, width along y]` in cm, measured to the outside of the white lines.
    pub playing_area_cm: [f32; 2],
    /// The outer area between the white line and the walls, in cm.
    pub outer_area_cm: f32,
    /// Width of the white lines, in cm.
    pub line_width_cm: f32,
    /// Inner width of each goal (along y), in cm.
    pub goal_width_cm: f32,
    /// Inner depth of each goal behind the goal line, in cm.
    pub goal_depth_cm: f32,
    /// Penalty area `[depth along x, width along y]` in cm.
    pub penalty_area_cm: [f32; 2],
    /// Radius of the penalty area's two front corners, in cm.
    pub penalty_corner_radius_cm: f32,
    /// Diameter of the centre circle, in cm.
    pub centre_circle_diameter_cm: f32,
    /// The four outer neutral spots lie this far from the goal lines (along x), in cm; they are in line with the
    /// penalty areas' sides (along y). The fifth is the centre spot.
    pub neutral_spot_from_goal_line_cm: f32,
    /// A ball that hits a wall faster than this (its speed towards the wall, in cm/s) would jump the wall in a real
    /// match (the wedge at the wall lifts it): the referee calls "ball out". Leave out for walls the ball never clears.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_clears_wall_cm_per_s: Option<f32>,
    /// The wedge at the foot of the walls, `[base, rise]` in cm (Lightweight/Open: a 10 cm base rising about
    /// 2 cm): a ball resting against a wall rolls back into play. Leave out for fields without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_wedge_cm: Option<[f32; 2]>,
    /// Neutral spots `[x, y]` in cm, the centre spot first, for fields that do not follow the RCJ layout (the
    /// Soccer Simulation league's seven); leave out for RCJ's five, derived from `neutral_spot_from_goal_line_cm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neutral_spots_cm: Option<Vec<[f32; 2]>>,
    /// Robots may drive into the goals (the Soccer Simulation league's); RCJ goals have a crossbar robots stop at.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub robots_enter_goals: bool,
    /// The walls stand on the playing area's edge, the goals set into the end walls (the Soccer Simulation
    /// league's field); the outer area is then only room behind the goal lines for the goals. RCJ fields have their
    /// walls round the outer area.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub walls_at_the_lines: bool,
    /// The floor: `green` (white lines on green, today's fields) or `greyscale` (RoboCupJunior 2000–2004's printed
    /// mat: no lines, white at the yellow goal shading evenly to black at the blue goal, so a floor sensor's
    /// `light()` says how far along the field the robot is).
    #[serde(default, skip_serializing_if = "FieldFloor::is_green")]
    pub floor: FieldFloor,
    /// Each goal has a light beacon in the middle of its back wall (the Japan Open 2001's field): a robot's light
    /// seeker finds it with `beacon(color)`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub goal_beacons: bool,
}

/// How a soccer field's floor is painted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FieldFloor {
    /// Green with white lines.
    #[default]
    Green,
    /// A grey scale along the field, white (west, yellow goal) to black (east, blue goal), without lines.
    Greyscale,
}

impl FieldFloor {
    fn is_green(&self) -> bool {
        *self == Self::Green
    }
}

/// A greyscale floor is printed in strips this wide (cm): `light()` steps by under 1.5 between them.
const GREYSCALE_STRIP_CM: f32 = 2.0;

/// The reflected light of a greyscale floor's white and black ends (the mat's print is not a perfect white or black).
const GREYSCALE_ENDS: [f32; 2] = [95.0, 5.0];

/// What the referee needs to know about a soccer arena, in field cm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoccerMarks {
    /// Half the playing area `[x, y]`: the white lines' outer edges are at `±x` and `±y`.
    pub half_playing_cm: [f32; 2],
    /// Goal lines are at `x = ±half_playing_cm[0]`; goals are this wide (along y).
    pub goal_width_cm: f32,
    /// And this deep behind the goal line: the back wall is at `±(half_playing_cm[0] + goal_depth_cm)`.
    pub goal_depth_cm: f32,
    /// Penalty area `[depth, width]`, in front of each goal line.
    pub penalty_area_cm: [f32; 2],
    /// Radius of the penalty area's front corners.
    pub penalty_corner_radius_cm: f32,
    /// Radius of the centre circle.
    pub centre_circle_radius_cm: f32,
    /// Neutral spots `[x, y]`; the first is the centre spot.
    pub neutral_spots: Vec<[f32; 2]>,
    /// A ball hitting a wall faster than this (towards the wall, cm/s) leaves the field; `None`: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_clears_wall_cm_per_s: Option<f32>,
    /// The wedge at the foot of the walls, `[base, rise]` in cm; `None`: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_wedge_cm: Option<[f32; 2]>,
    /// A light beacon in the middle of each goal's back wall (`beacon(color)` finds it).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub goal_beacons: bool,
}

impl SoccerMarks {
    /// Where the `yellow` (west) or `blue` (east) goal's beacon shines from, if the field has beacons.
    pub fn beacon_cm(&self, color: ColorName) -> Option<[f32; 2]> {
        let side = match color {
            ColorName::Yellow => -1.0,
            ColorName::Blue => 1.0,
            _ => return None,
        };
        // Just in front of the back wall's face.
        self.goal_beacons.then(|| [side * (self.half_playing_cm[0] + self.goal_depth_cm - 0.5), 0.0])
    }

    /// The wedges' push on a ball at `ball` (cm/s²): the slope's pull on a rolling ball (5/7 of g along it),
    /// away from each wall whose wedge the ball is on. `half_arena_cm` is half the arena to the walls. The end
    /// walls have no wedge across a goal's mouth.
    pub fn wedge_push(&self, half_arena_cm: [f32; 2], ball: [f32; 2]) -> [f32; 2] {
        let Some([base, rise]) = self.wall_wedge_cm else { return [0.0, 0.0] };
        if base <= 0.0 || rise <= 0.0 {
            return [0.0, 0.0];
        }
        let pull = 981.0 * 5.0 / 7.0 * rise / libm::hypotf(base, rise);
        let mut push = [0.0, 0.0];
        let in_mouth = ball[1].abs() < self.goal_width_cm / 2.0;
        if !in_mouth && half_arena_cm[0] - ball[0].abs() < base {
            push[0] = -ball[0].signum() * pull;
        }
        if half_arena_cm[1] - ball[1].abs() < base {
            push[1] = -ball[1].signum() * pull;
        }
        push
    }
}

const WHITE: Paint = Paint { color: ColorName::White, light: None };

/// The thin black marker the centre circle and the neutral spots are drawn with.
const BLACK_MARKER: Paint = Paint { color: ColorName::Black, light: None };

/// How wide a marker line is, in cm.
const MARKER_WIDTH_CM: f32 = 0.3;

/// A neutral spot is a 1 cm dot.
const NEUTRAL_SPOT_DIAMETER_CM: f32 = 1.0;

/// Height of wall the ball rolls under at a goal mouth: robots stop at the crossbar.
const CROSSBAR_THICKNESS_CM: f32 = 1.0;

impl SoccerField {
    /// The arena: floor, lines, goals, walls and the referee's marks.
    pub fn to_arena(&self) -> Arena {
        let [length, width] = self.playing_area_cm;
        let mut shapes = match self.floor {
            FieldFloor::Green => self.lines(),
            FieldFloor::Greyscale => self.greyscale(),
        };
        let marks = self.marks();
        // A greyscale mat has no marks: a black dot would read as the far end of the field.
        for [x, y] in marks.neutral_spots.iter().filter(|_| self.floor == FieldFloor::Green) {
            shapes.push(FloorShape::Disc {
                center: [*x, *y],
                radius_cm: NEUTRAL_SPOT_DIAMETER_CM / 2.0,
                paint: BLACK_MARKER,
            });
        }
        let walls = self.walls();
        Arena {
            width_cm: length + 2.0 * self.outer_area_cm,
            height_cm: width + 2.0 * self.outer_area_cm,
            floor: Floor { base: Paint { color: ColorName::Green, light: None }, shapes, tiles: Vec::new() },
            border_walls: true,
            walls,
            blocks: Vec::new(),
            inclines: Vec::new(),
            soccer: Some(marks),
            rescue: None,
        }
    }

    /// A greyscale mat over the whole arena floor (the goals' floors take the shade of their end), in strips.
    fn greyscale(&self) -> Vec<FloorShape> {
        let [length, width] = self.playing_area_cm;
        let full = [length + 2.0 * self.outer_area_cm, width + 2.0 * self.outer_area_cm];
        let hx = length / 2.0;
        let strips = (length / GREYSCALE_STRIP_CM).ceil().max(1.0) as usize;
        let strip = length / strips as f32;
        let [white, black] = GREYSCALE_ENDS;
        (0..strips)
            .map(|i| {
                let share = (i as f32 + 0.5) / strips as f32;
                let light = white + (black - white) * share;
                // The end strips reach to the walls behind the goals.
                let (from, to) = (-hx + strip * i as f32, -hx + strip * (i + 1) as f32);
                let from = if i == 0 { -full[0] / 2.0 } else { from };
                let to = if i + 1 == strips { full[0] / 2.0 } else { to };
                FloorShape::Rect {
                    center: [(from + to) / 2.0, 0.0],
                    size_cm: [to - from, full[1]],
                    paint: Paint { color: ColorName::Other, light: Some((light * 10.0).round() / 10.0) },
                }
            })
            .collect()
    }

    /// The white lines of a green field, and the thin black marker of its centre circle.
    fn lines(&self) -> Vec<FloorShape> {
        let [length, width] = self.playing_area_cm;
        let (hx, hy) = (length / 2.0, width / 2.0);
        let lw = self.line_width_cm;
        let mut shapes = Vec::new();
        // The playing area's boundary: the line's outer edge is the boundary.
        let (bx, by) = (hx - lw / 2.0, hy - lw / 2.0);
        shapes.push(FloorShape::Line {
            points: vec![[-bx, -by], [bx, -by], [bx, by], [-bx, by]],
            width_cm: lw,
            closed: true,
            paint: WHITE,
        });
        // The centre circle and the neutral spots are thin black marker, guidance for the referee at kick-off:
        // the only white lines are the boundary and the penalty areas (the rules' field specification), so a
        // floor sensor that sees white is at the edge of the field or of a penalty area. There is no halfway line.
        shapes.push(FloorShape::Arc {
            center: [0.0, 0.0],
            radius_cm: self.centre_circle_diameter_cm / 2.0,
            start_deg: 0.0,
            sweep_deg: 360.0,
            width_cm: MARKER_WIDTH_CM,
            paint: BLACK_MARKER,
        });
        for side in [-1.0f32, 1.0] {
            shapes.extend(self.penalty_area_lines(side));
        }
        shapes
    }

    /// The goals (walls in their colour and a crossbar) and, for a field walled at its lines, those walls.
    fn walls(&self) -> Vec<Wall> {
        let [length, width] = self.playing_area_cm;
        let (hx, hy) = (length / 2.0, width / 2.0);
        let mut walls = Vec::new();
        let (gw, gd) = (self.goal_width_cm / 2.0, self.goal_depth_cm);
        for (side, color) in [(-1.0f32, ColorName::Yellow), (1.0, ColorName::Blue)] {
            let back = side * (hx + gd);
            let mouth = side * hx;
            let t = super::arena::default_wall_thickness_cm();
            // Back and side walls of the goal, painted in its colour (cameras see it).
            walls.push(Wall {
                from: [back + side * t / 2.0, -gw - t],
                to: [back + side * t / 2.0, gw + t],
                thickness_cm: t,
                color: Some(color),
                ball_passes: false,
            });
            for y in [-gw - t / 2.0, gw + t / 2.0] {
                walls.push(Wall {
                    from: [mouth, y],
                    to: [back, y],
                    thickness_cm: t,
                    color: Some(color),
                    ball_passes: false,
                });
            }
            if !self.robots_enter_goals {
                walls.push(Wall {
                    from: [mouth + side * CROSSBAR_THICKNESS_CM / 2.0, -gw],
                    to: [mouth + side * CROSSBAR_THICKNESS_CM / 2.0, gw],
                    thickness_cm: CROSSBAR_THICKNESS_CM,
                    color: Some(color),
                    ball_passes: true,
                });
            }
        }
        if self.walls_at_the_lines {
            let t = super::arena::default_wall_thickness_cm();
            let wall =
                |from: [f32; 2], to: [f32; 2]| Wall { from, to, thickness_cm: t, color: None, ball_passes: false };
            for sy in [-1.0f32, 1.0] {
                walls.push(wall([-hx - t, sy * (hy + t / 2.0)], [hx + t, sy * (hy + t / 2.0)]));
                for sx in [-1.0f32, 1.0] {
                    walls.push(wall([sx * (hx + t / 2.0), sy * (gw + t)], [sx * (hx + t / 2.0), sy * (hy + t)]));
                }
            }
        }
        walls
    }

    /// The referee's marks.
    pub fn marks(&self) -> SoccerMarks {
        let [length, width] = self.playing_area_cm;
        let (hx, _) = (length / 2.0, width / 2.0);
        let sx = hx - self.neutral_spot_from_goal_line_cm;
        let sy = self.penalty_area_cm[1] / 2.0;
        SoccerMarks {
            half_playing_cm: [length / 2.0, width / 2.0],
            goal_width_cm: self.goal_width_cm,
            goal_depth_cm: self.goal_depth_cm,
            penalty_area_cm: self.penalty_area_cm,
            penalty_corner_radius_cm: self.penalty_corner_radius_cm,
            centre_circle_radius_cm: self.centre_circle_diameter_cm / 2.0,
            neutral_spots: self
                .neutral_spots_cm
                .clone()
                .unwrap_or_else(|| vec![[0.0, 0.0], [-sx, sy], [-sx, -sy], [sx, sy], [sx, -sy]]),
            ball_clears_wall_cm_per_s: self.ball_clears_wall_cm_per_s,
            wall_wedge_cm: self.wall_wedge_cm,
            goal_beacons: self.goal_beacons,
        }
    }

    /// The white outline of the penalty area on `side` (−1 west, +1 east), with rounded front corners.
    fn penalty_area_lines(&self, side: f32) -> Vec<FloorShape> {
        let hx = self.playing_area_cm[0] / 2.0;
        let [depth, width] = self.penalty_area_cm;
        let lw = self.line_width_cm;
        let r = self.penalty_corner_radius_cm.min(depth).min(width / 2.0);
        // Centre lines of the painted strips (the outer edge is the area's boundary).
        let front = side * (hx - depth + lw / 2.0);
        let half = width / 2.0 - lw / 2.0;
        // Square corners (the Simulation league's) have no arc.
        let rc = (r - lw / 2.0).max(0.0);
        let corner_x = front + side * rc;
        let mut shapes = vec![FloorShape::Line {
            points: vec![[front, -(half - rc)], [front, half - rc]],
            width_cm: lw,
            closed: false,
            paint: WHITE,
        }];
        for sign in [-1.0f32, 1.0] {
            let corner_y = sign * (half - rc);
            shapes.push(FloorShape::Line {
                points: vec![[corner_x, sign * half], [side * hx, sign * half]],
                width_cm: lw,
                closed: false,
                paint: WHITE,
            });
            if rc < 0.1 {
                continue;
            }
            // Quarter circle from the front line round to the side line.
            let start_deg = match (side > 0.0, sign > 0.0) {
                (true, true) => 90.0,
                (true, false) => 180.0,
                (false, true) => 0.0,
                (false, false) => 270.0,
            };
            shapes.push(FloorShape::Arc {
                center: [corner_x, corner_y],
                radius_cm: rc,
                start_deg,
                sweep_deg: 90.0,
                width_cm: lw,
                paint: WHITE,
            });
        }
        shapes
    }
}

impl SoccerMarks {
    /// Whether `p` is inside the penalty area on `side` (−1 west, +1 east), rounded corners included.
    pub fn in_penalty_area(&self, side: f32, p: [f32; 2]) -> bool {
        let hx = self.half_playing_cm[0];
        let [depth, width] = self.penalty_area_cm;
        let x_in = side * p[0]; // distance towards this side's goal line
        let (front, back) = (hx - depth, hx);
        if x_in < front || x_in > back || p[1].abs() > width / 2.0 {
            return false;
        }
        let r = self.penalty_corner_radius_cm.min(depth).min(width / 2.0);
        let (cx, cy) = (front + r, width / 2.0 - r);
        if x_in < cx && p[1].abs() > cy {
            let (dx, dy) = (cx - x_in, p[1].abs() - cy);
            return dx * dx + dy * dy <= r * r;
        }
        true
    }
}

/// How a scenario names its arena: written out, or a built-in soccer field or Rescue Line course by name.
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code, reason = "only describes the JSON for the schema")]
pub(crate) enum ArenaOrFieldName {
    /// The name of a built-in soccer field (`assets/fields/NAME.json`), e.g. `lightweight-2025`, or Rescue Line
    /// course (`assets/courses/NAME.json`), e.g. `rescue-first-line`.
    FieldName(String),
    /// An arena written out in the scenario.
    Arena(Box<Arena>),
}

/// Deserialises a scenario's `arena`: an object is an arena (parsed strictly, so a
/// mistake inside names its own field), a string names a built-in soccer field.
pub(crate) fn arena_or_field_name<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Arena, D::Error> {
    struct ArenaVisitor;

    impl<'de> serde::de::Visitor<'de> for ArenaVisitor {
        type Value = Arena;

        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("an arena object, or the name of a soccer field such as \"lightweight-2025\" or of a Rescue Line course such as \"rescue-first-line\"")
        }

        fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<Arena, E> {
            if crate::data::builtin::FIELDS.iter().any(|(n, _, _)| *n == name) {
                return crate::data::builtin::field(name)
                    .map(|field| field.to_arena())
                    .map_err(|err| E::custom(err.message()));
            }
            if let Some(random) = crate::data::generate::named_random(name) {
                // Made again from the scenario's seed once it is known (`Scenario::remake_random_course`).
                return crate::data::generate::builtin_random(1, Some(random))
                    .map(|course| course.to_arena())
                    .map_err(|err| E::custom(err.to_string()));
            }
            crate::data::builtin::course(name).map(|course| course.to_arena()).map_err(|err| E::custom(err.message()))
        }

        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Arena, A::Error> {
            Arena::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }

    deserializer.deserialize_any(ArenaVisitor)
}
