//! A picture of a run: the arena floor, walls and each robot's path, as SVG.

use std::fmt::Write as _;

use base64::prelude::{BASE64_STANDARD, Engine as _};

use sim_core::Scenario;
use sim_core::data::arena::{ColorName, FloorShape, InclineKind, Paint};
use sim_core::replay::FrameRecorder;

/// Colours of robot paths, in slot order.
const PATH_COLOURS: &[&str] = &["#e4572e", "#2e86ab", "#7cb518", "#a23b72", "#f3a712"];

fn fill(paint: &Paint) -> String {
    let named = match paint.color {
        ColorName::White => "#ffffff",
        ColorName::Black => "#111111",
        ColorName::Green => "#2f9e44",
        ColorName::Silver => "#c0c6cc",
        ColorName::Red => "#d62828",
        ColorName::Blue => "#1d4ed8",
        ColorName::Yellow => "#facc15",
        // A grey as light as a floor sensor reads it (a greyscale soccer mat), else mid-grey.
        ColorName::Other => match paint.light {
            Some(light) => {
                let level = (light.clamp(0.0, 100.0) * 2.55).round() as u8;
                return format!("#{level:02x}{level:02x}{level:02x}");
            }
            None => "#888888",
        },
    };
    named.to_owned()
}

/// SVG of the arena with the robots' recorded paths (y up, 1 unit = 1 cm).
pub fn render(scenario: &Scenario, frames: &FrameRecorder) -> String {
    let arena = &scenario.arena;
    let (hw, hh) = (arena.width_cm / 2.0, arena.height_cm / 2.0);
    let margin = 6.0;
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="{} {} {} {}" width="{}" height="{}">"#,
        -hw - margin,
        -hh - margin,
        arena.width_cm + 2.0 * margin,
        arena.height_cm + 2.0 * margin + 10.0,
        (arena.width_cm + 2.0 * margin) * 4.0,
        (arena.height_cm + 2.0 * margin + 10.0) * 4.0
    );
    let _ = writeln!(svg, r#"<title>{}: {}</title>"#, scenario.name, escape(&scenario.description));
    // Flip y so north is up.
    svg.push_str(r#"<g transform="scale(1,-1)">"#);
    let _ = writeln!(
        svg,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" stroke="#444" stroke-width="2"/>"##,
        -hw,
        -hh,
        arena.width_cm,
        arena.height_cm,
        fill(&arena.floor.base)
    );
    for tile in &arena.floor.tiles {
        let Some(png) = sim_core::tiles::png_bytes(&tile.image) else { continue };
        let half = tile.size_cm / 2.0;
        // The picture is drawn upright (rows downward), so undo the flip, then turn it clockwise.
        let _ = writeln!(
            svg,
            r#"<image href="data:image/png;base64,{}" x="{}" y="{}" width="{}" height="{}" transform="translate({} {}) scale(1,-1) rotate({})" preserveAspectRatio="none"/>"#,
            BASE64_STANDARD.encode(png),
            -half,
            -half,
            tile.size_cm,
            tile.size_cm,
            tile.center[0],
            tile.center[1],
            u32::from(tile.quarter_turns) * 90,
        );
    }
    for shape in &arena.floor.shapes {
        match shape {
            FloorShape::Line { points, width_cm, closed, paint } => {
                let pts: Vec<String> = points.iter().map(|p| format!("{},{}", p[0], p[1])).collect();
                let tag = if *closed { "polygon" } else { "polyline" };
                let _ = writeln!(
                    svg,
                    r#"<{tag} points="{}" fill="none" stroke="{}" stroke-width="{width_cm}"/>"#,
                    pts.join(" "),
                    fill(paint)
                );
            }
            FloorShape::Arc { center, radius_cm, start_deg, sweep_deg, width_cm, paint } => {
                let steps = (sweep_deg.abs() / 5.0).ceil().max(2.0) as usize;
                let pts: Vec<String> = (0..=steps)
                    .map(|i| {
                        let a = (start_deg + sweep_deg * i as f32 / steps as f32).to_radians();
                        format!("{:.2},{:.2}", center[0] + radius_cm * a.cos(), center[1] + radius_cm * a.sin())
                    })
                    .collect();
                let _ = writeln!(
                    svg,
                    r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width_cm}"/>"#,
                    pts.join(" "),
                    fill(paint)
                );
            }
            FloorShape::Rect { center, size_cm, paint } => {
                let _ = writeln!(
                    svg,
                    r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}"/>"#,
                    center[0] - size_cm[0] / 2.0,
                    center[1] - size_cm[1] / 2.0,
                    size_cm[0],
                    size_cm[1],
                    fill(paint)
                );
            }
            FloorShape::Polygon { points, paint } => {
                let pts: Vec<String> = points.iter().map(|p| format!("{},{}", p[0], p[1])).collect();
                let _ = writeln!(svg, r#"<polygon points="{}" fill="{}"/>"#, pts.join(" "), fill(paint));
            }
            FloorShape::Disc { center, radius_cm, paint } => {
                let _ = writeln!(
                    svg,
                    r#"<circle cx="{}" cy="{}" r="{radius_cm}" fill="{}"/>"#,
                    center[0],
                    center[1],
                    fill(paint)
                );
            }
        }
    }
    for incline in &arena.inclines {
        let colour = match incline.kind {
            InclineKind::Ramp => "#286edc",
            InclineKind::SpeedBump => "#e6aa14",
            InclineKind::Seesaw => "#e66e14",
        };
        let _ = writeln!(
            svg,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{colour}" fill-opacity="0.35"/>"#,
            incline.center[0] - incline.size_cm[0] / 2.0,
            incline.center[1] - incline.size_cm[1] / 2.0,
            incline.size_cm[0],
            incline.size_cm[1],
        );
    }
    for block in &arena.blocks {
        let points: Vec<String> = block.corners().iter().map(|c| format!("{},{}", c[0], c[1])).collect();
        let _ = writeln!(svg, r##"<polygon points="{}" fill="#b2402e" stroke="#46140c"/>"##, points.join(" "));
    }
    for wall in &arena.walls {
        let _ = writeln!(
            svg,
            r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#444" stroke-width="{}"/>"##,
            wall.from[0], wall.from[1], wall.to[0], wall.to[1], wall.thickness_cm
        );
    }
    let bodies = frames.bodies as usize;
    let per_frame = 3 * bodies.max(1);
    for (index, robot) in scenario.robots.iter().enumerate() {
        let colour = PATH_COLOURS[index % PATH_COLOURS.len()];
        let points: Vec<(f32, f32)> = frames
            .data
            .chunks(per_frame)
            .step_by(5)
            .filter_map(|frame| frame.get(3 * index..3 * index + 2))
            .map(|xy| (xy[0] as f32 / 100.0, xy[1] as f32 / 100.0))
            .collect();
        let path: Vec<String> = points.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="0.8" stroke-opacity="0.85"/>"#,
            path.join(" ")
        );
        if let (Some(start), Some(end)) = (points.first(), points.last()) {
            let _ = writeln!(
                svg,
                r#"<circle cx="{}" cy="{}" r="2.5" fill="none" stroke="{colour}" stroke-width="0.8"/>"#,
                start.0, start.1
            );
            let _ = writeln!(svg, r#"<circle cx="{}" cy="{}" r="2.5" fill="{colour}"/>"#, end.0, end.1);
        }
        let _ = robot;
    }
    svg.push_str("</g>\n");
    let legend: Vec<String> = scenario
        .robots
        .iter()
        .enumerate()
        .map(|(i, r)| {
            format!(r#"<tspan fill="{}">● {}</tspan>"#, PATH_COLOURS[i % PATH_COLOURS.len()], escape(&r.slot))
        })
        .collect();
    let _ = writeln!(
        svg,
        r##"<text x="{}" y="{}" font-family="sans-serif" font-size="5" fill="#222">{} · path of {} (○ start, ● end)</text>"##,
        -hw,
        hh + margin + 4.0,
        escape(&scenario.name),
        legend.join(" ")
    );
    svg.push_str("</svg>\n");
    svg
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
