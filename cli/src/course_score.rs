//! `arena course score MAP RUN`: the official score of a CMS run record on a map, with the breakdown a referee
//! reads (tiles per checkpoint, each kind of item, lacks of progress by section, victims in order with their
//! factors, the exit bonus), or the same as JSON for tools. The arithmetic is `sim_core::rescue::official_score`,
//! the CMS's own formula.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use sim_core::rescue::cms::{CmsMap, Coord};
use sim_core::rescue::official_score::{CmsRun, MapFacts, OfficialScore, score_2025};

use crate::InputError;
use crate::inputs::read_text;

/// The rule years whose formula this program has.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Rules {
    /// RoboCupJunior Rescue Line 2025 (the CMS's `scoreCalculatorRules/2025.js`).
    #[value(name = "2025")]
    Y2025,
}

/// The map a record is scored on, as the CMS sees it.
struct ScoredMap {
    name: String,
    facts: MapFacts,
    /// The tile of each path position.
    tiles: Vec<Coord>,
    /// Checkpoints along the path (tiles crossed twice count twice), so the record needs this many + 1 counts.
    checkpoints: usize,
}

/// `arena course score`.
pub fn run(map: &str, record: &Path, json: bool) -> anyhow::Result<ExitCode> {
    let map = load_map(map)?;
    let file = record.display().to_string();
    let text = read_text(record)?;
    let run: CmsRun = sim_core::data::parse_strict(&file, &text).map_err(|e| {
        InputError(format!("{e}\n(a run record has `tiles`, `LoPs`, `exitBonus`, `showedUp` and `rescueOrder`)"))
    })?;
    let score = score_2025(&run, map.facts).map_err(|e| InputError(format!("{file}: {e}")))?;
    let notes = notes(&run, &map);
    if json {
        let value = serde_json::json!({
            "map": map.name,
            "rules": "2025",
            "score": score.score,
            "raw_score": score.raw_score,
            "multiplier": score.multiplier,
            "breakdown": score,
            "notes": notes,
        });
        crate::emit(&(serde_json::to_string_pretty(&value)? + "\n"));
    } else {
        crate::emit(&describe(&file, &map, &score, &notes));
    }
    Ok(ExitCode::SUCCESS)
}

/// A CMS map export as it is (several floors too), or one of our courses (built in or a file) as the CMS would
/// store it.
fn load_map(name_or_file: &str) -> Result<ScoredMap, InputError> {
    let path = Path::new(name_or_file);
    let is_builtin = sim_core::builtin::COURSES.iter().any(|(n, _, _)| *n == name_or_file);
    let cms_text = if is_builtin || !path.exists() { None } else { Some(read_text(path)?) }
        .filter(|text| sim_core::rescue::convert::looks_like_cms_map(text));
    let map: CmsMap = match cms_text {
        Some(text) => {
            sim_core::data::parse_strict(&path.display().to_string(), &text).map_err(|e| InputError(e.to_string()))?
        }
        None => {
            let course = crate::course::load(name_or_file)?;
            sim_core::rescue::convert::course_to_cms(&course).map_err(|e| InputError(format!("{name_or_file}: {e}")))?
        }
    };
    let path = sim_core::rescue::path::find(&map).map_err(|e| InputError(format!("{name_or_file}: {e}")))?;
    let checkpoint_at: std::collections::BTreeMap<Coord, bool> =
        map.tiles.iter().map(|t| (t.coord(), t.check_point)).collect();
    let checkpoints = path.steps.iter().filter(|s| checkpoint_at.get(&s.coord).copied().unwrap_or(false)).count();
    Ok(ScoredMap {
        name: map.name.clone(),
        facts: MapFacts {
            live_victims: map.victims.live,
            evacuation_lop_index: path.evacuation_lop_index.unwrap_or(0),
        },
        tiles: path.steps.iter().map(|s| s.coord).collect(),
        checkpoints,
    })
}

/// Things a referee should know that do not change the score: a record that does not fit the map.
fn notes(run: &CmsRun, map: &ScoredMap) -> Vec<String> {
    let mut notes = Vec::new();
    if run.tiles.len() != map.tiles.len() {
        notes.push(format!(
            "the record has {} path positions, the map's path {}: is it a run on another map? (scored as it is)",
            run.tiles.len(),
            map.tiles.len()
        ));
    }
    if run.lops.len() != map.checkpoints + 1 {
        notes.push(format!(
            "the record has {} lack-of-progress counts, the map's {} checkpoint sections would give {}",
            run.lops.len(),
            map.checkpoints + 1,
            map.checkpoints + 1
        ));
    }
    notes
}

/// Where path position `i` is, for the printout.
fn at(map: &ScoredMap, i: usize) -> String {
    map.tiles.get(i).map_or_else(String::new, |c| format!(" [{}, {}]", c.x, c.y))
}

/// The referee's breakdown.
fn describe(file: &str, map: &ScoredMap, score: &OfficialScore, notes: &[String]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{file} on map '{}' (RoboCupJunior Rescue Line 2025, as the CMS scores it)", map.name);
    let _ = writeln!(out, "Checkpoints (tiles since the last one × max(5 − 2 × lacks of progress, 0)):");
    let mut any = false;
    for line in score.items.iter().filter(|l| l.item == "checkpoint") {
        any = true;
        let (tiles, lops) = (line.tiles.unwrap_or(0), line.lops.unwrap_or(0));
        let each = (5 - 2 * i64::from(lops)).max(0);
        let verdict =
            if line.scored { format!("{tiles} × {each} = {}", line.points) } else { "not reached: 0".into() };
        let _ = writeln!(out, "  position {:>3}{}: {verdict} ({lops} LoP)", line.position, at(map, line.position));
    }
    if !any {
        let _ = writeln!(out, "  (none on this map)");
    }
    let _ = writeln!(out, "Items:");
    for (item, label, each, per_count) in [
        ("gap", "gaps", 10, false),
        ("obstacle", "obstacles", 20, true),
        ("speedbump", "speed bumps", 10, false),
        ("ramp", "ramps", 10, true),
        ("seesaw", "seesaws", 20, true),
        ("intersection", "intersections", 10, true),
    ] {
        let lines: Vec<_> = score.items.iter().filter(|l| l.item == item).collect();
        if lines.is_empty() {
            continue;
        }
        let weight = |l: &&sim_core::rescue::official_score::ItemLine| if per_count { i64::from(l.count) } else { 1 };
        let got: i64 = lines.iter().filter(|l| l.scored).map(weight).sum();
        let all: i64 = lines.iter().map(weight).sum();
        let points: i64 = lines.iter().map(|l| l.points).sum();
        let missed: Vec<String> =
            lines.iter().filter(|l| !l.scored).map(|l| format!("{}{}", l.position, at(map, l.position))).collect();
        let missed =
            if missed.is_empty() { String::new() } else { format!("; missed at position {}", missed.join(", ")) };
        let _ = writeln!(out, "  {label:<14} {got} of {all} × {each} = {points}{missed}");
    }
    let _ = writeln!(out, "Lacks of progress by section:");
    for (section, lops) in score.lops.iter().enumerate() {
        let zone = if section == score.evacuation_lop_index { " (the evacuation zone's section)" } else { "" };
        let from = if section == 0 { "the start".to_owned() } else { format!("checkpoint {section}") };
        let _ = writeln!(out, "  section {section} (from {from}): {lops}{zone}");
    }
    let _ = writeln!(out, "Victims, in the order they were rescued:");
    if score.victims.is_empty() {
        let _ = writeln!(out, "  (none)");
    }
    for (n, victim) in score.victims.iter().enumerate() {
        let zone = victim.zone_type.map_or("no point", |z| match z {
            sim_core::rescue::official_score::ZoneType::Green => "green point",
            sim_core::rescue::official_score::ZoneType::Red => "red point",
        });
        let factor = victim.factor.map_or_else(|| "does not count".to_owned(), |f| format!("× {f:.2}"));
        let _ =
            writeln!(out, "  {}. {} on the {zone}: {factor} — {}", n + 1, victim.victim_type.describe(), victim.why);
    }
    match score.exit {
        Some(exit) => {
            let all: u32 = score.lops.iter().sum();
            let _ = writeln!(
                out,
                "Exit: bonus max(60 − 5 × {all}, 0) = {}; the {} tiles after the last checkpoint = {}",
                exit.bonus, exit.tiles, exit.tile_points
            );
        }
        None => {
            let _ = writeln!(out, "Exit: not reached (no bonus)");
        }
    }
    let _ = writeln!(out, "Showing up: {}", score.show_up);
    let _ = writeln!(out, "Score: {} × {:.4} = {} points", score.raw_score, score.multiplier, score.score);
    for note in notes {
        let _ = writeln!(out, "Note: {note}");
    }
    out
}
