//! Dance costumes drawn on a robot seen from above: the body's colour and
//! pattern, and accessories (hat, bow, antennae, cape, flower) on top. A
//! costume changes nothing in the simulation but the mass its scenario gives.

use egui::{Color32, Pos2, Shape, Stroke};
use sim_core::data::scenario::{Accessory, Costume, CostumePattern, costume_rgb};

/// A costume colour as egui's (white for anything the loader would have refused).
pub fn colour(name: &str) -> Color32 {
    costume_rgb(name).map_or(Color32::WHITE, |[r, g, b]| Color32::from_rgb(r, g, b))
}

/// Draws the pattern and accessories. `local(x, y)` maps robot-frame cm (x forward, y left) to the screen; the
/// body spans ±`half_length` × ±`half_width` cm; `px_per_cm` scales line widths and dots.
pub fn draw(
    painter: &egui::Painter,
    local: &dyn Fn(f32, f32) -> Pos2,
    half_length: f32,
    half_width: f32,
    px_per_cm: f32,
    costume: &Costume,
) {
    let ink = costume.pattern_color.as_deref().map_or(Color32::WHITE, colour);
    let outline = Stroke::new(1.0, Color32::from_black_alpha(160));
    match costume.pattern {
        CostumePattern::Plain => {}
        CostumePattern::Stripes => {
            for k in [-0.5f32, 0.0, 0.5] {
                let x = k * half_length;
                painter.line_segment(
                    [local(x, -half_width), local(x, half_width)],
                    Stroke::new(0.25 * half_length * px_per_cm, ink),
                );
            }
        }
        CostumePattern::Dots => {
            for (x, y) in [(-0.5, -0.5), (-0.5, 0.5), (0.0, 0.0), (0.5, -0.5), (0.5, 0.5)] {
                painter.circle_filled(local(x * half_length, y * half_width), 0.14 * half_width * px_per_cm + 1.0, ink);
            }
        }
        CostumePattern::Star => {
            let r = 0.6 * half_width.min(half_length);
            let points: Vec<Pos2> = (0..10)
                .map(|i| {
                    let a = i as f32 * std::f32::consts::PI / 5.0;
                    let radius = if i % 2 == 0 { r } else { r * 0.45 };
                    local(radius * a.cos(), radius * a.sin())
                })
                .collect();
            // A star is not convex: draw it as a closed outline over five filled points' triangles.
            for i in (0..10).step_by(2) {
                let tri = vec![points[i], points[(i + 9) % 10], points[(i + 1) % 10]];
                painter.add(Shape::convex_polygon(tri, ink, Stroke::NONE));
            }
            let inner: Vec<Pos2> = (1..10).step_by(2).map(|i| points[i]).collect();
            painter.add(Shape::convex_polygon(inner, ink, Stroke::NONE));
        }
    }
    for accessory in &costume.accessories {
        match accessory {
            Accessory::Hat => {
                painter.circle(local(0.0, 0.0), 0.45 * half_width * px_per_cm, Color32::from_rgb(40, 40, 40), outline);
                painter.circle_filled(local(0.0, 0.0), 0.15 * half_width * px_per_cm + 1.0, ink);
            }
            Accessory::Bow => {
                let (x, w) = (half_length * 0.8, half_width * 0.45);
                let red = Color32::from_rgb(220, 40, 80);
                painter.add(Shape::convex_polygon(
                    vec![local(x, 0.0), local(x + 2.0, w), local(x - 2.0, w)],
                    red,
                    outline,
                ));
                painter.add(Shape::convex_polygon(
                    vec![local(x, 0.0), local(x - 2.0, -w), local(x + 2.0, -w)],
                    red,
                    outline,
                ));
            }
            Accessory::Antennae => {
                for side in [-1.0f32, 1.0] {
                    let tip = local(half_length + 3.0, side * half_width * 0.7);
                    painter.line_segment(
                        [local(half_length * 0.6, side * half_width * 0.3), tip],
                        Stroke::new(1.5, Color32::BLACK),
                    );
                    painter.circle_filled(tip, 2.5, ink);
                }
            }
            Accessory::Cape => {
                let back = -half_length;
                let cape = vec![
                    local(back, half_width),
                    local(back - 5.0, half_width + 2.0),
                    local(back - 5.0, -half_width - 2.0),
                    local(back, -half_width),
                ];
                painter.add(Shape::convex_polygon(cape, Color32::from_rgb(150, 20, 40), outline));
            }
            Accessory::Flower => {
                let centre = local(-half_length * 0.3, 0.0);
                let r = 0.25 * half_width;
                for i in 0..5 {
                    let a = i as f32 * std::f32::consts::TAU / 5.0;
                    painter.circle_filled(
                        local(-half_length * 0.3 + r * a.cos(), r * a.sin()),
                        r * 0.7 * px_per_cm + 1.0,
                        Color32::from_rgb(250, 130, 190),
                    );
                }
                painter.circle_filled(centre, r * 0.6 * px_per_cm + 1.0, Color32::from_rgb(250, 210, 40));
            }
        }
    }
}
