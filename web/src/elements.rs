//! Drawing the physical things on a Rescue Line course that are not floor paint: obstacle bricks, and the
//! ramps, speed bumps and seesaws (shaded, with chevrons pointing uphill so a student sees which way is up).

use egui::{Color32, Pos2, Shape, Stroke};
use sim_core::data::arena::{Block, Incline, InclineKind};

/// Draws `blocks` as bricks; `to_screen` maps arena cm to the screen.
pub fn draw_blocks(painter: &egui::Painter, to_screen: &dyn Fn(f32, f32) -> Pos2, blocks: &[Block]) {
    for block in blocks {
        let corners: Vec<Pos2> = block.corners().iter().map(|c| to_screen(c[0], c[1])).collect();
        painter.add(Shape::convex_polygon(
            corners,
            Color32::from_rgb(178, 64, 46),
            Stroke::new(1.5, Color32::from_rgb(70, 20, 12)),
        ));
    }
}

/// Draws `inclines` as translucent areas with chevrons: a ramp's point uphill, a ridge's toward its top.
pub fn draw_inclines(painter: &egui::Painter, to_screen: &dyn Fn(f32, f32) -> Pos2, inclines: &[Incline]) {
    for incline in inclines {
        let [cx, cy] = incline.center;
        let [hw, hh] = [incline.size_cm[0] / 2.0, incline.size_cm[1] / 2.0];
        let area = egui::Rect::from_two_pos(to_screen(cx - hw, cy + hh), to_screen(cx + hw, cy - hh));
        let colour = match incline.kind {
            InclineKind::Ramp => Color32::from_rgba_unmultiplied(40, 110, 220, 70),
            InclineKind::SpeedBump => Color32::from_rgba_unmultiplied(230, 170, 20, 110),
            InclineKind::Seesaw => Color32::from_rgba_unmultiplied(230, 110, 20, 80),
        };
        painter.rect_filled(area, 0.0, colour);
        let up = sim_core::geometry::Vec2::from_angle(incline.uphill_deg.to_radians());
        let side = sim_core::geometry::Vec2::new(-up.y, up.x);
        let reach = (hw * up.x).abs() + (hh * up.y).abs();
        let chevron = |at: f32, toward: f32| {
            let tip = (cx + up.x * at, cy + up.y * at);
            let back = at - toward * 3.0;
            let wing = |s: f32| to_screen(cx + up.x * back + side.x * s * 4.0, cy + up.y * back + side.y * s * 4.0);
            vec![wing(1.0), to_screen(tip.0, tip.1), wing(-1.0)]
        };
        let stroke = Stroke::new(1.5, colour.to_opaque().gamma_multiply(0.6));
        let marks: Vec<(f32, f32)> = match incline.kind {
            InclineKind::Ramp => vec![(-reach * 0.4, 1.0), (0.0, 1.0), (reach * 0.4, 1.0)],
            // Both halves rise toward the middle line.
            InclineKind::SpeedBump | InclineKind::Seesaw => vec![(-reach * 0.35, 1.0), (reach * 0.35, -1.0)],
        };
        for (at, toward) in marks {
            painter.add(Shape::line(chevron(at, toward), stroke));
        }
        if incline.kind == InclineKind::Seesaw {
            let width = (hw * side.x).abs() + (hh * side.y).abs();
            let pivot = [
                to_screen(cx + side.x * width, cy + side.y * width),
                to_screen(cx - side.x * width, cy - side.y * width),
            ];
            painter.line_segment(pivot, Stroke::new(2.0, Color32::from_rgb(120, 60, 10)));
        }
    }
}
