//! Stage props drawn from above: a performer (shoulders, arms and head, facing the way they walk) and boxes
//! (a gift with a ribbon), each with its name on a tag.

use egui::{Color32, Pos2, Shape, Stroke};
use sim_core::data::props::{PERFORMER_DEPTH_CM, Prop};

use crate::costume::colour;

/// Draws `prop` at `pose` (`x_cm`, `y_cm`, angle in radians from +x); `to_screen` maps field cm to the screen and
/// `px_per_cm` is the scale.
pub fn draw(
    painter: &egui::Painter,
    to_screen: &dyn Fn(f32, f32) -> Pos2,
    px_per_cm: f32,
    prop: &Prop,
    pose: (f32, f32, f32),
) {
    let (x, y, angle) = pose;
    let (s, c) = angle.sin_cos();
    let local = |lx: f32, ly: f32| to_screen(x + lx * c - ly * s, y + lx * s + ly * c);
    let outline = Stroke::new(1.5, Color32::from_rgb(15, 15, 15));
    let fill = colour(prop.color());
    let half_extent = match prop {
        Prop::Performer { shoulders_cm, .. } => {
            let (half_w, r) = (shoulders_cm / 2.0, PERFORMER_DEPTH_CM / 2.0);
            // Shoulders: a capsule across the body (local y), arms as darker ends, the head just ahead of centre.
            let mut outline_pts = Vec::new();
            for (centre_y, from_deg) in [(half_w - r, -90.0f32), (-(half_w - r), 90.0)] {
                for i in 0..=12 {
                    let a = (from_deg + 180.0 * i as f32 / 12.0).to_radians();
                    outline_pts.push(local(r * a.cos(), centre_y + r * a.sin()));
                }
            }
            painter.add(Shape::convex_polygon(outline_pts, fill, outline));
            for side in [-1.0f32, 1.0] {
                painter.circle_filled(
                    local(0.0, side * (half_w - r * 0.6)),
                    r * 0.45 * px_per_cm,
                    fill.gamma_multiply(0.7),
                );
            }
            let head = local(1.5, 0.0);
            painter.circle(head, 9.0 * px_per_cm, Color32::from_rgb(90, 60, 40), outline);
            painter.circle_filled(local(7.5, 0.0), 2.0 * px_per_cm + 1.0, Color32::from_rgb(235, 195, 160));
            half_w
        }
        Prop::Box { size_cm, .. } => {
            let (hx, hy) = (size_cm[0] / 2.0, size_cm[1] / 2.0);
            let pts = vec![local(hx, hy), local(-hx, hy), local(-hx, -hy), local(hx, -hy)];
            painter.add(Shape::convex_polygon(pts, fill, outline));
            let ribbon = Stroke::new((0.15 * hx.min(hy) * px_per_cm).max(1.5), Color32::from_rgb(250, 240, 200));
            painter.line_segment([local(-hx, 0.0), local(hx, 0.0)], ribbon);
            painter.line_segment([local(0.0, -hy), local(0.0, hy)], ribbon);
            hx.max(hy)
        }
    };
    if !prop.name().is_empty() {
        crate::view::draw_tag(painter, to_screen(x, y) + egui::vec2(0.0, -half_extent * px_per_cm - 6.0), prop.name());
    }
}
