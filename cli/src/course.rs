//! `arena course`: check a Rescue Line course, draw it, and convert it to and
//! from the official RCJ CMS's map format (`sim_core::rescue::convert`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sim_core::data::arena::InclineKind;
use sim_core::data::course::{Course, TILE_CM};
use sim_core::rescue::cms::CmsMap;

use crate::InputError;
use crate::inputs::read_text;

/// The `arena course` subcommands.
#[derive(clap::Subcommand)]
pub enum CourseCommand {
    /// Check a course file and list every problem with its tile (exit code 2 when there is one).
    Check {
        /// A course JSON file, or the name of a built-in course.
        course: String,
    },
    /// Convert a map exported from the official RCJ CMS (map editor → Export) into a course.
    Import {
        /// The CMS map JSON file.
        file: PathBuf,
        /// Write the course here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The course's name (default: the map's name in the CMS).
        #[arg(long)]
        name: Option<String>,
    },
    /// Convert a course into the official RCJ CMS's map format (its map editor imports it).
    Export {
        /// A course JSON file, or the name of a built-in course.
        course: String,
        /// Write the map here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Make a random course: a connected path with elements where the rules allow them (the same seed gives the
    /// same course).
    Generate {
        /// Seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Tiles along the path, start and exit included (4–60).
        #[arg(long, default_value_t = 12)]
        tiles: u32,
        /// 1 = straights and gentle curves … 5 = gaps, bricks, junctions, ramps and seesaws everywhere.
        #[arg(long, default_value_t = 3)]
        difficulty: u8,
        /// Write the course here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Score a run record from the official CMS (or written by `arena run --cms-run`) on a map, with the
    /// breakdown a referee reads: checkpoints, items, lacks of progress by section, victims, exit bonus.
    Score {
        /// The map: a CMS map export, a course JSON file, or the name of a built-in course.
        map: String,
        /// The run record (JSON with `tiles`, `LoPs`, `exitBonus`, `showedUp`, `rescueOrder`).
        run: PathBuf,
        /// The rules whose formula scores it.
        #[arg(long, value_enum, default_value = "2025")]
        rules: crate::course_score::Rules,
        /// Print one JSON object instead of the breakdown.
        #[arg(long)]
        json: bool,
    },
    /// Draw a course from above as a PNG picture (tiles, evacuation zone, checkpoints in orange, start in blue).
    Render {
        /// A course JSON file, or the name of a built-in course.
        course: String,
        /// The picture to write (`.png`).
        #[arg(long)]
        out: PathBuf,
        /// Pixels per tile.
        #[arg(long, default_value_t = 150)]
        tile_px: u32,
    },
}

/// Runs an `arena course` subcommand.
pub fn run(command: &CourseCommand) -> anyhow::Result<ExitCode> {
    match command {
        CourseCommand::Check { course } => check(course),
        CourseCommand::Import { file, out, name } => {
            let text = read_text(file)?;
            let map: CmsMap = serde_json::from_str(&text)
                .map_err(|e| InputError(format!("{}: not a CMS map export ({e})", file.display())))?;
            let course = sim_core::rescue::convert::course_from_cms(&map, name.as_deref())
                .map_err(|e| InputError(format!("{}: {e}", file.display())))?;
            write_json(out.as_deref(), &course, "course")?;
            Ok(ExitCode::SUCCESS)
        }
        CourseCommand::Export { course, out } => {
            let course = load(course)?;
            let map = sim_core::rescue::convert::course_to_cms(&course).map_err(|e| InputError(e.to_string()))?;
            write_json(out.as_deref(), &map, "CMS map")?;
            Ok(ExitCode::SUCCESS)
        }
        CourseCommand::Generate { seed, tiles, difficulty, out } => {
            let request = sim_core::rescue::generate::Request { seed: *seed, tiles: *tiles, difficulty: *difficulty };
            let course = sim_core::rescue::generate::generate(request).map_err(|e| InputError(e.to_string()))?;
            write_json(out.as_deref(), &course, "course")?;
            Ok(ExitCode::SUCCESS)
        }
        CourseCommand::Score { map, run, rules: _, json } => crate::course_score::run(map, run, *json),
        CourseCommand::Render { course, out, tile_px } => {
            let course = load(course)?;
            let png = render_png(&course, (*tile_px).clamp(20, 600))?;
            std::fs::write(out, png).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
            println!("Picture of {} written to {}", course.name, out.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// A built-in course by name, or a course file (ours or a CMS map export).
pub(crate) fn load(name_or_file: &str) -> Result<Course, InputError> {
    if sim_core::builtin::COURSES.iter().any(|(n, _, _)| *n == name_or_file) {
        return sim_core::builtin::course(name_or_file).map_err(|e| InputError(e.to_string()));
    }
    let path = Path::new(name_or_file);
    if !path.exists() {
        return Err(InputError(format!(
            "there is no built-in course or file called '{name_or_file}' (built-in: {})",
            sim_core::builtin::course_names()
        )));
    }
    let text = read_text(path)?;
    sim_core::rescue::convert::course_from_text(&path.display().to_string(), &text).map_err(InputError)
}

fn check(name_or_file: &str) -> anyhow::Result<ExitCode> {
    let (file, text) = match sim_core::builtin::COURSES.iter().find(|(n, _, _)| *n == name_or_file) {
        Some((_, file, text)) => ((*file).to_owned(), (*text).to_owned()),
        None => (name_or_file.to_owned(), read_text(Path::new(name_or_file))?),
    };
    let problems = sim_core::data::course_problems(&file, &text);
    if problems.is_empty() {
        let course = sim_core::data::parse_course(&file, &text).map_err(|e| InputError(e.to_string()))?;
        let path = sim_core::rescue::convert::course_path(&course).map_err(|e| InputError(e.to_string()))?;
        let checkpoints = course.tiles.iter().filter(|t| t.checkpoint).count();
        println!(
            "{file}: fine — {} tiles, a path of {} tiles from {:?} to the exit, {checkpoints} checkpoint{}, time limit {:.0} s",
            course.tiles.len(),
            path.steps.len(),
            course.start,
            if checkpoints == 1 { "" } else { "s" },
            course.time_limit_secs
        );
        return Ok(ExitCode::SUCCESS);
    }
    for problem in &problems {
        eprintln!("{problem}");
    }
    eprintln!("{} problem{} in {file}", problems.len(), if problems.len() == 1 { "" } else { "s" });
    Ok(ExitCode::from(2))
}

fn write_json(out: Option<&Path>, value: &impl serde::Serialize, what: &str) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    match out {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
            eprintln!("{what} written to {}", path.display());
        }
        None => crate::emit(&text),
    }
    Ok(())
}

/// The course from above: each tile's picture turned into place, the evacuation zone white with its walls,
/// a blue frame round the start tile and orange frames round checkpoints.
fn render_png(course: &Course, tile_px: u32) -> anyhow::Result<Vec<u8>> {
    let arena = course.to_arena();
    let (_, _, columns, rows) = course.extent();
    let (width, height) = (columns as u32 * tile_px, rows as u32 * tile_px);
    let mut canvas = vec![136u8; (width * height * 4) as usize];
    let px_per_cm = tile_px as f32 / TILE_CM;
    let (left, top) = (-(columns as f32) * TILE_CM / 2.0, rows as f32 * TILE_CM / 2.0);
    let floor = sim_core::floor::FloorMap::new(arena.floor.clone());
    for tile in &course.tiles {
        let [cx, cy] = course.cell_center(tile.at);
        let picture = if tile.is_zone() { None } else { sim_core::tiles::rgba(&tile.image()) };
        let (x0, y0) = (((cx - left) * px_per_cm) as u32 - tile_px / 2, ((top - cy) * px_per_cm) as u32 - tile_px / 2);
        for py in 0..tile_px {
            for px in 0..tile_px {
                // Picture coordinates of this pixel, undoing the tile's clockwise quarter turns.
                let (u, v) = sim_core::tiles::picture_uv(
                    tile.turns,
                    (px as f32 + 0.5) / tile_px as f32,
                    (py as f32 + 0.5) / tile_px as f32,
                );
                let rgb = match &picture {
                    Some((w, h, rgba)) => {
                        let (sx, sy) = (((u * *w as f32) as u32).min(w - 1), ((v * *h as f32) as u32).min(h - 1));
                        let i = ((sy * w + sx) * 4) as usize;
                        [rgba[i], rgba[i + 1], rgba[i + 2]]
                    }
                    // The zone: its floor and tapes as the sensors see them.
                    None => {
                        let p = sim_core::geometry::Vec2::new(
                            left + (x0 + px) as f32 / px_per_cm,
                            top - (y0 + py) as f32 / px_per_cm,
                        );
                        match floor.paint_at(p).color {
                            sim_core::data::arena::ColorName::Silver => [180, 188, 196],
                            sim_core::data::arena::ColorName::Black => [20, 20, 20],
                            sim_core::data::arena::ColorName::Green => [0, 160, 80],
                            sim_core::data::arena::ColorName::Red => [210, 30, 30],
                            _ => [255, 255, 255],
                        }
                    }
                };
                let frame = px < 4 || py < 4 || px >= tile_px - 4 || py >= tile_px - 4;
                let rgb = match (frame, tile.at == course.start, tile.checkpoint) {
                    (true, true, _) => [30, 100, 220],
                    (true, false, true) => [240, 140, 20],
                    _ => rgb,
                };
                let i = (((y0 + py) * width + x0 + px) * 4) as usize;
                canvas[i..i + 4].copy_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
        }
    }
    let to_px = |p: [f32; 2]| ((p[0] - left) * px_per_cm, (top - p[1]) * px_per_cm);
    let mut blend = |(x0, y0): (f32, f32), (x1, y1): (f32, f32), rgb: [u8; 3], alpha: f32| {
        for y in (y0.min(y1).max(0.0) as u32)..(y0.max(y1).min(height as f32) as u32) {
            for x in (x0.min(x1).max(0.0) as u32)..(x0.max(x1).min(width as f32) as u32) {
                let i = ((y * width + x) * 4) as usize;
                for (c, value) in canvas[i..i + 3].iter_mut().zip(rgb) {
                    *c = (f32::from(*c) * (1.0 - alpha) + f32::from(value) * alpha) as u8;
                }
            }
        }
    };
    // Ramps blue, speed bumps yellow, seesaws orange; obstacle bricks red (axis-aligned bounds).
    for incline in &arena.inclines {
        let ([cx, cy], [hw, hh]) = (incline.center, [incline.size_cm[0] / 2.0, incline.size_cm[1] / 2.0]);
        let rgb = match incline.kind {
            InclineKind::Ramp => [40, 110, 220],
            InclineKind::SpeedBump => [230, 170, 20],
            InclineKind::Seesaw => [230, 110, 20],
        };
        blend(to_px([cx - hw, cy + hh]), to_px([cx + hw, cy - hh]), rgb, 0.35);
    }
    for block in &arena.blocks {
        let corners = block.corners();
        let (xs, ys) = (corners.map(|c| c[0]), corners.map(|c| c[1]));
        let min = [xs.iter().copied().fold(f32::MAX, f32::min), ys.iter().copied().fold(f32::MAX, f32::min)];
        let max = [xs.iter().copied().fold(f32::MIN, f32::max), ys.iter().copied().fold(f32::MIN, f32::max)];
        blend(to_px([min[0], max[1]]), to_px([max[0], min[1]]), [178, 64, 46], 1.0);
    }
    for wall in &arena.walls {
        let ((ax, ay), (bx, by)) = (to_px(wall.from), to_px(wall.to));
        let steps = ((bx - ax).abs().max((by - ay).abs()) as u32).max(1);
        let thick = (wall.thickness_cm * px_per_cm / 2.0).max(1.0) as i32;
        for s in 0..=steps {
            let t = s as f32 / steps as f32;
            let (x, y) = ((ax + (bx - ax) * t) as i32, (ay + (by - ay) * t) as i32);
            for dy in -thick..=thick {
                for dx in -thick..=thick {
                    let (x, y) = (x + dx, y + dy);
                    if x >= 0 && y >= 0 && (x as u32) < width && (y as u32) < height {
                        let i = ((y as u32 * width + x as u32) * 4) as usize;
                        canvas[i..i + 4].copy_from_slice(&[60, 60, 60, 255]);
                    }
                }
            }
        }
    }
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&canvas)?;
    }
    Ok(png)
}
