//! `arena kits`: the built-in robot kits, or kit files (the kit builder's "Save") checked and measured as each
//! soccer league's inspection measures them.

use std::path::{Path, PathBuf};

use sim_core::data::kit::{Drive, RobotKit};
use sim_core::soccer::{LeagueInspection, Measure};

use crate::InputError;
use crate::inputs::read_text_at_most;

/// The largest kit file read: a kit is a few kilobytes; anything bigger is the wrong file.
pub const MAX_KIT_BYTES: u64 = 1 << 20;

/// Lists the built-in kits, or checks and measures each file in `files`.
pub fn run(files: &[PathBuf]) -> anyhow::Result<()> {
    if files.is_empty() {
        for (name, file, text) in sim_core::builtin::KITS {
            let kit = sim_core::data::parse_kit(file, text)?;
            println!("{name:<17} {}", kit.description);
        }
        println!("\nCheck your own kit (the kit builder's Save) with: arena kits my-kit.json");
        return Ok(());
    }
    for (i, path) in files.iter().enumerate() {
        if i > 0 {
            println!();
        }
        let kit = read_kit(path)?;
        print!("{}", describe(&kit, &sim_core::soccer::inspect_everywhere(&kit)));
    }
    Ok(())
}

/// Reads and checks a kit file, with errors naming the file and field.
pub fn read_kit(path: &Path) -> Result<RobotKit, InputError> {
    let text = read_text_at_most(path, MAX_KIT_BYTES)?;
    sim_core::data::parse_kit(&path.display().to_string(), &text).map_err(|err| InputError(err.to_string()))
}

/// The kit in a few lines, then one line per league: pass or fail and why.
fn describe(kit: &RobotKit, leagues: &[LeagueInspection]) -> String {
    let drive = match &kit.drive {
        Drive::Differential { .. } => "two-wheel drive".to_owned(),
        Drive::Omni { wheel_angles_deg, .. } => format!("{} omni wheels", wheel_angles_deg.len()),
    };
    let mut out = format!(
        "{}: {}\n  {:.1} cm across (chassis, wheels and sensors), {} g, {drive}, {} sensor{}{}\n  inspection:\n",
        kit.name,
        kit.description,
        kit.footprint_diameter_cm(),
        kit.mass_g,
        kit.sensors.len(),
        if kit.sensors.len() == 1 { "" } else { "s" },
        if kit.kicker.is_some() { ", kicker" } else { "" },
    );
    for league in leagues {
        let verdict = if league.passes() { "pass" } else { "FAIL" };
        let checks: Vec<String> = league
            .checks
            .iter()
            .map(|c| {
                let what = match c.measure {
                    Measure::Diameter => "size",
                    Measure::Mass => "mass",
                };
                let sign = if c.passes() { "≤" } else { ">" };
                match c.measure {
                    Measure::Diameter => format!("{what} {:.1} {sign} {} cm", c.measured, c.limit),
                    Measure::Mass => format!("{what} {} {sign} {} g", c.measured, c.limit),
                }
            })
            .collect();
        let detail = if checks.is_empty() { "no size or weight limit".to_owned() } else { checks.join(", ") };
        out.push_str(&format!("    {:<16} {verdict}  {detail}\n", league.rules.file_name()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_big_kit_fails_the_small_leagues_and_says_by_how_much() {
        let kit = sim_core::builtin::kit("fischer-large").expect("built-in kit");
        let text = describe(&kit, &sim_core::soccer::inspect_everywhere(&kit));
        assert!(text.contains("lightweight-2v2  FAIL  size 32.8 > 22 cm"), "{text}");
        assert!(text.contains("simulation       pass  no size or weight limit"), "{text}");
    }
}
