//! The simulator view: the arena to scale with robots, balls, sensor
//! visualisation and path trails, with zoom (scroll) and pan (drag).

use egui::{Color32, Pos2, Rect, Sense, Shape, Stroke, Vec2 as EVec2};
use sim_core::data::arena::{ColorName, FloorShape, FloorTile, Paint};
use sim_core::data::kit::{BodyShape, SensorKind};
use sim_core::data::scenario::BallKind;
use sim_core::telemetry::RobotView;

use crate::session::Session;

/// Gap between the readings box and the view's edge or the arena, in points.
const HUD_GAP_PX: f32 = 8.0;

/// Widest the readings box gets beside the arena, in points.
const HUD_BESIDE_MAX_PX: f32 = 320.0;

/// Height of the strip below a soccer field where robots that are off wait, in cm.
const BENCH_STRIP_CM: f32 = 45.0;

/// Robot trail colours by slot index (distinct for colour-blind viewers: blue, orange, purple, teal).
pub const ROBOT_COLOURS: [Color32; 4] = [
    Color32::from_rgb(0, 114, 178),
    Color32::from_rgb(230, 159, 0),
    Color32::from_rgb(204, 121, 167),
    Color32::from_rgb(0, 158, 115),
];

/// What the view shows, toggled by the user.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewOptions {
    /// Light spots, distance rays and IR direction.
    pub sensors: bool,
    /// The path each robot has driven in the last 30 s.
    pub trail: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self { sensors: true, trail: true }
    }
}

/// Zoom and pan state.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    zoom: f32,
    pan: EVec2,
}

impl Default for Camera {
    fn default() -> Self {
        Self { zoom: 1.0, pan: EVec2::ZERO }
    }
}

fn paint_colour(paint: &Paint) -> Color32 {
    match paint.color {
        ColorName::White => Color32::from_rgb(250, 250, 250),
        ColorName::Black => Color32::from_rgb(20, 20, 20),
        ColorName::Green => Color32::from_rgb(47, 158, 68),
        ColorName::Silver => Color32::from_rgb(192, 198, 204),
        ColorName::Red => Color32::from_rgb(214, 40, 40),
        ColorName::Blue => Color32::from_rgb(29, 78, 216),
        ColorName::Yellow => Color32::from_rgb(250, 204, 21),
        // A grey: as light as what a floor sensor reads there (a greyscale soccer mat), else mid-grey.
        ColorName::Other => {
            let level = paint.light.map_or(136, |light| (light.clamp(0.0, 100.0) * 2.55).round() as u8);
            Color32::from_gray(level)
        }
    }
}

/// Maps field cm (y up) to screen points (y down).
struct Transform {
    centre: Pos2,
    scale: f32,
}

impl Transform {
    fn to_screen(&self, x_cm: f32, y_cm: f32) -> Pos2 {
        Pos2::new(self.centre.x + x_cm * self.scale, self.centre.y - y_cm * self.scale)
    }
}

/// Where the readings box (app.rs) goes and how the arena fits around it.
struct Layout {
    /// Points per cm before the user's zoom.
    fit: f32,
    /// The arena's centre, moved from the view's centre to leave room for the box.
    shift: EVec2,
    /// Where the box goes.
    hud: HudSpot,
}

/// Where the readings box goes: its rectangle, and the width its text was measured wrapped at (draw it wrapped
/// there too, so it fills the rectangle exactly).
#[derive(Clone, Copy, Debug)]
pub struct HudSpot {
    /// The box's rectangle.
    pub rect: Rect,
    /// The width passed to `hud_size` for it.
    pub wrap_width: f32,
}

/// Puts the readings box beside the arena (right) when the view is wide, under it (bottom right) when tall: the
/// side where the arena stays larger, so the box never covers the field. `hud_size(wrap_width)` is the box's size
/// with its text wrapped at that width.
fn layout(rect: Rect, arena_cm: EVec2, hud_size: &dyn Fn(f32) -> EVec2) -> Layout {
    let margin = 20.0;
    let (beside_wrap, below_wrap) =
        ((rect.width() * 0.4).min(HUD_BESIDE_MAX_PX), rect.width() / 2.0 - 2.0 * HUD_GAP_PX);
    let (beside, below) = (hud_size(beside_wrap), hud_size(below_wrap));
    let fit_beside =
        ((rect.width() - margin - beside.x - HUD_GAP_PX) / arena_cm.x).min((rect.height() - margin) / arena_cm.y);
    let fit_below =
        ((rect.width() - margin) / arena_cm.x).min((rect.height() - margin - below.y - HUD_GAP_PX) / arena_cm.y);
    if fit_beside > fit_below {
        let rect = Rect::from_min_size(rect.right_top() + EVec2::new(-HUD_GAP_PX - beside.x, HUD_GAP_PX), beside);
        let hud = HudSpot { rect, wrap_width: beside_wrap };
        Layout { fit: fit_beside.max(0.1), shift: EVec2::new(-(beside.x + HUD_GAP_PX) / 2.0, 0.0), hud }
    } else {
        let rect = Rect::from_min_size(rect.right_bottom() - below - EVec2::splat(HUD_GAP_PX), below);
        let hud = HudSpot { rect, wrap_width: below_wrap };
        Layout { fit: fit_below.max(0.1), shift: EVec2::new(0.0, -(below.y + HUD_GAP_PX) / 2.0), hud }
    }
}

/// Draws the arena and everything on it; returns where the readings box goes (`hud_size` as for [`layout`]).
pub fn simulator_ui(
    ui: &mut egui::Ui,
    session: &Session,
    camera: &mut Camera,
    options: ViewOptions,
    hud_size: &dyn Fn(f32) -> EVec2,
) -> HudSpot {
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
    let rect = response.rect;
    if response.dragged() {
        camera.pan += response.drag_delta();
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            camera.zoom = (camera.zoom * (1.0 + scroll * 0.002)).clamp(0.3, 8.0);
        }
    }
    if response.double_clicked() {
        *camera = Camera::default();
    }
    let arena = &session.scenario().arena;
    // Soccer robots that are off wait beside the field (below it): keep that strip in view.
    let bench_cm = if arena.soccer.is_some() { BENCH_STRIP_CM } else { 0.0 };
    let placed = layout(rect, EVec2::new(arena.width_cm, arena.height_cm + bench_cm), hud_size);
    let scale = placed.fit * camera.zoom;
    let shift = placed.shift + EVec2::new(0.0, -bench_cm / 2.0 * scale);
    let t = Transform { centre: rect.center() + camera.pan + shift, scale };
    painter.rect_filled(rect, 0.0, Color32::from_rgb(60, 64, 72));
    draw_floor(&painter, &t, session);
    let poses = session.poses_at_shown_tick();
    let views = session.robot_views();
    if options.trail {
        draw_trails(&painter, &t, session);
    }
    let live = session.shown_tick() == session.world().tick();
    for (index, view) in views.iter().enumerate() {
        let Some(&(x, y, angle)) = poses.get(index) else { continue };
        if options.sensors && live && view.in_play {
            draw_sensors(&painter, &t, view);
        }
        draw_robot(&painter, &t, view, (x, y, angle), ROBOT_COLOURS[index % ROBOT_COLOURS.len()]);
    }
    // The goals' light beacons (the Japan Open 2001's field).
    if let Some(marks) = &session.world().scenario().arena.soccer {
        for color in [ColorName::Yellow, ColorName::Blue] {
            if let Some([x, y]) = marks.beacon_cm(color) {
                let glow = Color32::from_rgb(255, 250, 200);
                painter.circle(t.to_screen(x, y), 4.0, glow, Stroke::new(1.5, Color32::from_rgb(255, 170, 0)));
            }
        }
    }
    let kinds = session.world().ball_kinds();
    let balls = session.world().ball_views();
    for (i, (_, diameter)) in balls.iter().enumerate() {
        if let Some(&(x, y, _)) = poses.get(views.len() + i) {
            let r = (diameter / 2.0 * t.scale).max(3.0);
            // Soccer balls orange; victims silver (live) or black (dead) with a light rim so they show on the line.
            let (fill, rim) = match kinds.get(i) {
                Some(BallKind::Live) => (Color32::from_rgb(200, 206, 214), Color32::from_rgb(60, 60, 70)),
                // A glowing ball: bright, with a warm rim.
                Some(BallKind::Light) => (Color32::from_rgb(255, 250, 200), Color32::from_rgb(255, 170, 0)),
                Some(BallKind::Dead) => (Color32::from_rgb(20, 20, 20), Color32::from_rgb(200, 200, 200)),
                _ => (Color32::from_rgb(255, 120, 0), Color32::BLACK),
            };
            painter.circle(t.to_screen(x, y), r, fill, Stroke::new(1.5, rim));
        }
    }
    let first_prop = views.len() + balls.len();
    let to_screen = |x: f32, y: f32| t.to_screen(x, y);
    for (i, prop) in session.scenario().props.iter().enumerate() {
        if let Some(&pose) = poses.get(first_prop + i) {
            crate::props::draw(&painter, &to_screen, t.scale, prop, pose);
        }
    }
    placed.hud
}

fn draw_floor(painter: &egui::Painter, t: &Transform, session: &Session) {
    let arena = &session.scenario().arena;
    let (hw, hh) = (arena.width_cm / 2.0, arena.height_cm / 2.0);
    let floor = Rect::from_two_pos(t.to_screen(-hw, hh), t.to_screen(hw, -hh));
    painter.rect_filled(floor, 0.0, paint_colour(&arena.floor.base));
    for tile in &arena.floor.tiles {
        draw_tile(painter, t, tile);
    }
    for shape in &arena.floor.shapes {
        match shape {
            FloorShape::Line { points, width_cm, closed, paint } => {
                let mut pts: Vec<Pos2> = points.iter().map(|p| t.to_screen(p[0], p[1])).collect();
                if *closed && let Some(first) = pts.first().copied() {
                    pts.push(first);
                }
                painter.add(Shape::line(pts, Stroke::new(width_cm * t.scale, paint_colour(paint))));
            }
            FloorShape::Arc { center, radius_cm, start_deg, sweep_deg, width_cm, paint } => {
                let steps = (sweep_deg.abs() / 4.0).ceil().max(2.0) as usize;
                let pts: Vec<Pos2> = (0..=steps)
                    .map(|i| {
                        let a = (start_deg + sweep_deg * i as f32 / steps as f32).to_radians();
                        t.to_screen(center[0] + radius_cm * a.cos(), center[1] + radius_cm * a.sin())
                    })
                    .collect();
                painter.add(Shape::line(pts, Stroke::new(width_cm * t.scale, paint_colour(paint))));
            }
            FloorShape::Rect { center, size_cm, paint } => {
                let r = Rect::from_two_pos(
                    t.to_screen(center[0] - size_cm[0] / 2.0, center[1] + size_cm[1] / 2.0),
                    t.to_screen(center[0] + size_cm[0] / 2.0, center[1] - size_cm[1] / 2.0),
                );
                painter.rect_filled(r, 0.0, paint_colour(paint));
            }
            FloorShape::Polygon { points, paint } => {
                let pts: Vec<Pos2> = points.iter().map(|p| t.to_screen(p[0], p[1])).collect();
                painter.add(Shape::convex_polygon(pts, paint_colour(paint), Stroke::NONE));
            }
            FloorShape::Disc { center, radius_cm, paint } => {
                painter.circle_filled(t.to_screen(center[0], center[1]), radius_cm * t.scale, paint_colour(paint));
            }
        }
    }
    if let Some(course) = &arena.rescue {
        draw_course_marks(painter, t, session.scenario_name(), course);
    }
    let to_screen = |x: f32, y: f32| t.to_screen(x, y);
    crate::elements::draw_inclines(painter, &to_screen, &arena.inclines);
    crate::elements::draw_blocks(painter, &to_screen, &arena.blocks);
    let wall = Stroke::new((2.0 * t.scale).max(2.0), Color32::from_rgb(40, 40, 40));
    if arena.border_walls {
        painter.rect_stroke(floor, 0.0, wall, egui::StrokeKind::Outside);
    }
    for w in &arena.walls {
        let colour = w.color.map_or(Color32::from_rgb(40, 40, 40), |c| paint_colour(&Paint { color: c, light: None }));
        // A crossbar is drawn lighter: the ball rolls under it.
        let colour = if w.ball_passes { colour.gamma_multiply(0.55) } else { colour };
        painter.line_segment(
            [t.to_screen(w.from[0], w.from[1]), t.to_screen(w.to[0], w.to[1])],
            Stroke::new((w.thickness_cm * t.scale).max(1.5), colour),
        );
    }
}

/// What the view marks on a Rescue Line course: each tile's places along the path, the start and the checkpoints.
#[derive(Clone, Debug, Default)]
struct CourseMarks {
    /// Tile centre and its path positions (1-based; a tile crossed twice has two).
    order: Vec<([f32; 2], String)>,
    start: [f32; 2],
    checkpoints: Vec<[f32; 2]>,
}

impl CourseMarks {
    fn of(course: &sim_core::data::course::Course) -> Self {
        let mut order: Vec<([f32; 2], String)> = Vec::new();
        if let Ok(path) = sim_core::rescue::convert::course_path(course) {
            for (i, step) in path.steps.iter().enumerate() {
                let centre = course.cell_center([step.coord.x, step.coord.y]);
                match order.iter_mut().find(|(c, _)| *c == centre) {
                    Some((_, label)) => label.push_str(&format!(",{}", i + 1)),
                    None => order.push((centre, (i + 1).to_string())),
                }
            }
        }
        let checkpoints = course.tiles.iter().filter(|t| t.checkpoint).map(|t| course.cell_center(t.at)).collect();
        Self { order, start: course.cell_center(course.start), checkpoints }
    }
}

/// Path order numbers in each tile's corner, a blue frame round the start and orange ones round checkpoints
/// (worked out once per scenario, kept in egui memory).
fn draw_course_marks(painter: &egui::Painter, t: &Transform, scenario: &str, course: &sim_core::data::course::Course) {
    let ctx = painter.ctx();
    let id = egui::Id::unique(("course-marks", scenario));
    let marks = ctx.data(|d| d.get_temp::<std::sync::Arc<CourseMarks>>(id)).unwrap_or_else(|| {
        let marks = std::sync::Arc::new(CourseMarks::of(course));
        ctx.data_mut(|d| d.insert_temp(id, std::sync::Arc::clone(&marks)));
        marks
    });
    let half = sim_core::data::course::TILE_CM / 2.0;
    let frame = |centre: [f32; 2], colour: Color32| {
        let r = Rect::from_two_pos(
            t.to_screen(centre[0] - half, centre[1] + half),
            t.to_screen(centre[0] + half, centre[1] - half),
        );
        painter.rect_stroke(r.shrink(1.5), 0.0, Stroke::new(2.5, colour), egui::StrokeKind::Inside);
    };
    frame(marks.start, Color32::from_rgb(30, 100, 220));
    for checkpoint in &marks.checkpoints {
        frame(*checkpoint, Color32::from_rgb(240, 140, 20));
    }
    if t.scale < 1.2 {
        return; // too small to read
    }
    for (centre, label) in &marks.order {
        let corner = t.to_screen(centre[0] - half + 1.5, centre[1] + half - 1.5);
        let galley =
            painter.layout_no_wrap(label.clone(), egui::FontId::monospace(10.0), Color32::from_rgb(70, 70, 70));
        let pill = Rect::from_min_size(corner, galley.size()).expand(2.0);
        painter.rect_filled(pill, 3.0, Color32::from_white_alpha(210));
        painter.galley(corner, galley, Color32::from_rgb(70, 70, 70));
    }
}

/// A tile's picture, turned by its quarter turns (textures are made once per picture and kept).
fn draw_tile(painter: &egui::Painter, t: &Transform, tile: &FloorTile) {
    let ctx = painter.ctx();
    let id = egui::Id::unique(("tile-texture", tile.image.as_str()));
    let texture = ctx.data(|d| d.get_temp::<egui::TextureHandle>(id)).or_else(|| {
        let (width, height, rgba) = sim_core::tiles::rgba(&tile.image)?;
        let image = egui::ColorImage::from_rgba_unmultiplied([width as usize, height as usize], &rgba);
        let handle = ctx.load_texture(tile.image.clone(), image, egui::TextureOptions::LINEAR);
        ctx.data_mut(|d| d.insert_temp(id, handle.clone()));
        Some(handle)
    });
    let Some(texture) = texture else { return };
    let [cx, cy] = tile.center;
    let h = tile.size_cm / 2.0;
    // Corners clockwise from the top left, as `(u, v)` across and down the laid tile; each shows the picture's
    // point `picture_uv` finds for it.
    let mut mesh = egui::Mesh::with_texture(texture.id());
    for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        let (pu, pv) = sim_core::tiles::picture_uv(tile.quarter_turns, u, v);
        let pos = t.to_screen(cx - h + 2.0 * h * u, cy + h - 2.0 * h * v);
        mesh.vertices.push(egui::epaint::Vertex { pos, uv: Pos2::new(pu, pv), color: Color32::WHITE });
    }
    mesh.indices.extend([0, 1, 2, 0, 2, 3]);
    painter.add(Shape::mesh(mesh));
}

/// How much path the trail shows: the last this many ticks before the tick on screen.
const TRAIL_TICKS: usize = 3000;
/// Ticks between trail points (20 per second).
const TRAIL_STEP_TICKS: usize = 5;
/// Farther than this between two trail points (a quarter second apart) is a jump, not driving.
const TRAIL_JUMP_CM: f32 = 40.0;
/// A trail point closer than this to the previous one is skipped (a robot standing still adds nothing).
const TRAIL_MIN_STEP_CM: f32 = 0.5;

fn draw_trails(painter: &egui::Painter, t: &Transform, session: &Session) {
    let frames = session.world().recorder();
    let per_frame = 3 * (frames.bodies as usize).max(1);
    let shown = session.shown_tick() as usize;
    let first = shown.saturating_sub(TRAIL_TICKS);
    let pose = |tick: usize, index: usize| {
        let at = tick * per_frame + 3 * index;
        frames.data.get(at..at + 2).map(|xy| (xy[0] as f32 / 100.0, xy[1] as f32 / 100.0))
    };
    for index in 0..session.world().robot_count() {
        let colour = ROBOT_COLOURS[index % ROBOT_COLOURS.len()].gamma_multiply(0.7);
        let mut pts: Vec<Pos2> = Vec::with_capacity(TRAIL_TICKS / TRAIL_STEP_TICKS + 2);
        let mut last: Option<(f32, f32)> = None;
        let ticks = (first..shown).step_by(TRAIL_STEP_TICKS).chain(std::iter::once(shown));
        for (x, y) in ticks.filter_map(|tick| pose(tick, index)) {
            let step = last.map_or(f32::INFINITY, |(lx, ly)| (x - lx).abs() + (y - ly).abs());
            if step > TRAIL_JUMP_CM && pts.len() > 1 {
                // Placed by a referee: the path breaks instead of drawing a line across the field.
                painter.add(Shape::line(std::mem::take(&mut pts), Stroke::new(1.5, colour)));
            }
            if step >= TRAIL_MIN_STEP_CM {
                if step > TRAIL_JUMP_CM {
                    pts.clear();
                }
                pts.push(t.to_screen(x, y));
                last = Some((x, y));
            }
        }
        painter.add(Shape::line(pts, Stroke::new(1.5, colour)));
    }
}

fn draw_sensors(painter: &egui::Painter, t: &Transform, view: &RobotView) {
    for sensor in &view.sensors {
        let at = t.to_screen(sensor.position_cm.x, sensor.position_cm.y);
        match &sensor.kind {
            SensorKind::Floor { spot_radius_cm } if sensor.call.starts_with("light") => {
                let level = sensor.value.unwrap_or(0.0).clamp(0.0, 100.0) as f32 / 100.0;
                let grey = (level * 255.0) as u8;
                let r = (spot_radius_cm * t.scale).max(3.0);
                painter.circle(at, r, Color32::from_gray(grey), Stroke::new(1.5, Color32::from_rgb(220, 38, 38)));
            }
            SensorKind::Distance { .. } => {
                let d = sensor.value.unwrap_or(0.0) as f32;
                let end = sensor.position_cm + sim_core::geometry::Vec2::from_angle(sensor.angle_rad) * d;
                painter.line_segment(
                    [at, t.to_screen(end.x, end.y)],
                    Stroke::new(1.0, Color32::from_rgba_unmultiplied(0, 160, 255, 160)),
                );
            }
            SensorKind::Camera { fov_deg, .. } if sensor.call == "camera_ball()" => {
                // The field of view as a translucent cone (a ring for a 360° camera), 40 cm long.
                let reach = 40.0;
                let fill = Color32::from_rgba_unmultiplied(255, 255, 255, 28);
                let edge = Stroke::new(1.0, Color32::from_rgba_unmultiplied(255, 255, 255, 120));
                if *fov_deg >= 359.0 {
                    painter.circle(at, reach * t.scale, fill, edge);
                } else {
                    let half = fov_deg.to_radians() / 2.0;
                    let mut pts = vec![at];
                    for k in 0..=16 {
                        let a = sensor.angle_rad - half + 2.0 * half * k as f32 / 16.0;
                        let p = sensor.position_cm + sim_core::geometry::Vec2::from_angle(a) * reach;
                        pts.push(t.to_screen(p.x, p.y));
                    }
                    painter.add(Shape::convex_polygon(pts, fill, edge));
                }
            }
            SensorKind::Seeker { .. } => {
                if let Some(direction_deg) = sensor.value {
                    let a = view.angle_rad + (direction_deg as f32).to_radians();
                    let end = sensor.position_cm + sim_core::geometry::Vec2::from_angle(a) * 25.0;
                    painter.arrow(at, t.to_screen(end.x, end.y) - at, Stroke::new(2.0, Color32::from_rgb(255, 120, 0)));
                }
            }
            _ => {}
        }
    }
}

fn draw_robot(painter: &egui::Painter, t: &Transform, view: &RobotView, pose: (f32, f32, f32), colour: Color32) {
    let (x, y, angle) = pose;
    let (s, c) = angle.sin_cos();
    let local = |lx: f32, ly: f32| t.to_screen(x + lx * c - ly * s, y + lx * s + ly * c);
    let outline = Stroke::new(1.5, Color32::from_rgb(15, 15, 15));
    // A robot that is off (soccer) is drawn faded beside the field.
    let colour = view.costume.as_ref().map_or(colour, |c| crate::costume::colour(&c.color));
    let body_fill = if view.in_play { colour.gamma_multiply(0.85) } else { colour.gamma_multiply(0.35) };
    let (front_cm, half_width) = match view.kit.body {
        BodyShape::Box { length_cm, width_cm } => {
            let (hl, hw) = (length_cm / 2.0, width_cm / 2.0);
            let pts = vec![local(hl, hw), local(-hl, hw), local(-hl, -hw), local(hl, -hw)];
            painter.add(Shape::convex_polygon(pts, body_fill, outline));
            (hl, hw)
        }
        BodyShape::Circle { diameter_cm } => {
            painter.circle(t.to_screen(x, y), diameter_cm / 2.0 * t.scale, body_fill, outline);
            (diameter_cm / 2.0, diameter_cm / 2.0 * 0.7)
        }
    };
    if let Some(costume) = &view.costume {
        crate::costume::draw(painter, &local, front_cm, half_width, t.scale, costume);
    }
    painter.line_segment([t.to_screen(x, y), local(front_cm, 0.0)], Stroke::new(2.5, Color32::WHITE));
    if let Some(led) = &view.led {
        let led_colour = match led.as_str() {
            "red" => Color32::RED,
            "green" => Color32::GREEN,
            "blue" => Color32::from_rgb(60, 120, 255),
            "yellow" => Color32::YELLOW,
            "white" => Color32::WHITE,
            other => sim_core::data::scenario::costume_rgb(other)
                .map_or(Color32::from_rgb(255, 0, 255), |[r, g, b]| Color32::from_rgb(r, g, b)),
        };
        painter.circle(local(-front_cm * 0.5, 0.0), 4.0, led_colour, Stroke::new(1.0, Color32::BLACK));
    }
    let anchor = t.to_screen(x, y) + EVec2::new(0.0, -front_cm * t.scale - 6.0);
    let label = view.costume.as_ref().and_then(|c| c.name.clone()).unwrap_or_else(|| view.slot.clone());
    draw_tag(painter, anchor, &label);
}

/// A name on a dark tag above `anchor`, so it reads on white and green floors alike.
pub(crate) fn draw_tag(painter: &egui::Painter, anchor: Pos2, label: &str) {
    let galley = painter.layout_no_wrap(label.to_owned(), egui::FontId::proportional(12.0), Color32::WHITE);
    let tag = egui::Rect::from_center_size(
        anchor - EVec2::new(0.0, galley.size().y / 2.0),
        galley.size() + EVec2::new(8.0, 2.0),
    );
    painter.rect_filled(tag, 3.0, Color32::from_black_alpha(170));
    painter.galley(tag.center() - galley.size() / 2.0, galley, Color32::WHITE);
}
