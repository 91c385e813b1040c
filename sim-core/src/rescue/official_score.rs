//! The official 2025 Rescue Line score of a run, as the CMS computes it
//! (`helper/scoreCalculatorRules/2025.js`, `calculateLineScore`), from a run
//! record in the CMS's shape: per path position the items the referee scored,
//! the lack-of-progress counts per checkpoint section, the exit bonus and the
//! order in which victims were rescued.
//!
//! - A checkpoint scores `tiles since the last checkpoint × max(5 − 2·LoPs of that section, 0)`; so do the tiles
//!   from the last checkpoint to the end when the robot exits.
//! - Gap 10, speed bump 10 (once per tile), intersection 10, obstacle 20, ramp 10, seesaw 20 (each per count).
//! - Exit bonus `max(60 − 5·all LoPs, 0)`; 5 for showing up.
//! - Each victim in the right zone multiplies by `max(1.4 − 0.05·LoPs in the zone, 1.25)`; a dead victim counts
//!   only once every live one is rescued. The result is rounded.

use serde::{Deserialize, Serialize};

/// An item the referee scored on a path position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredItem {
    /// `checkpoint`, `gap`, `intersection`, `obstacle`, `speedbump`, `ramp` or `seesaw`.
    pub item: String,
    /// Whether the robot got it.
    pub scored: bool,
    /// How many of it the tile has.
    #[serde(default = "one")]
    pub count: u32,
}

fn one() -> u32 {
    1
}

/// One path position of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RunTile {
    /// The items on this position and whether each was scored.
    #[serde(default)]
    pub scored_items: Vec<ScoredItem>,
}

/// A victim carried to an evacuation point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Rescue {
    /// Which victim.
    pub victim_type: VictimType,
    /// Where it was put.
    pub zone_type: ZoneType,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
/// A victim ball.
pub enum VictimType {
    /// A silver ball.
    Live,
    /// A black ball.
    Dead,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
/// An evacuation point.
pub enum ZoneType {
    /// For live victims.
    Green,
    /// For dead victims.
    Red,
}

/// A run as the CMS records it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CmsRun {
    /// One entry per path position, in path order.
    pub tiles: Vec<RunTile>,
    /// Lack-of-progress count per checkpoint section (the section before the first checkpoint first).
    #[serde(rename = "LoPs")]
    pub lops: Vec<u32>,
    /// The robot left the course over the exit.
    #[serde(default)]
    pub exit_bonus: bool,
    /// The team placed its robot on the start tile.
    #[serde(default)]
    pub showed_up: bool,
    /// Victims in the order they were put on evacuation points.
    #[serde(default)]
    pub rescue_order: Vec<Rescue>,
}

/// The score and how it was reached.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OfficialScore {
    /// Points before the victim multiplier.
    pub raw_score: u32,
    /// The victim multiplier.
    pub multiplier: f64,
    /// `round(raw_score × multiplier)`.
    pub score: u32,
}

/// The 2025 score of `run` on a map with `live_victims` live victims whose evacuation zone is in checkpoint
/// section `evacuation_lop_index` (see [`super::path::CoursePath::evacuation_lop_index`]).
pub fn score_2025(run: &CmsRun, live_victims: u32, evacuation_lop_index: usize) -> OfficialScore {
    let lops = |section: usize| run.lops.get(section).copied().unwrap_or(0) as i64;
    let tile_points = |tiles: i64, section: usize| (tiles * (5 - 2 * lops(section))).max(0);
    let mut score: i64 = 0;
    let (mut last_checkpoint, mut section) = (0_i64, 0_usize);
    for (i, tile) in run.tiles.iter().enumerate() {
        for item in &tile.scored_items {
            let scored = i64::from(item.scored);
            let count = i64::from(item.count);
            score += match item.item.as_str() {
                "checkpoint" => {
                    let points = tile_points(i as i64 - last_checkpoint, section) * scored;
                    last_checkpoint = i as i64;
                    section += 1;
                    points
                }
                "gap" | "speedbump" => 10 * scored,
                "intersection" | "ramp" => 10 * scored * count,
                "obstacle" | "seesaw" => 20 * scored * count,
                _ => 0,
            };
        }
    }
    // The multiplier in thousandths, as the CMS computes it (exact integers, divided once at the end).
    let (mut numerator, mut denominator) = (1_i64, 1_i64);
    let mut live = 0;
    for rescue in &run.rescue_order {
        let right_zone = matches!(
            (rescue.victim_type, rescue.zone_type),
            (VictimType::Live, ZoneType::Green) | (VictimType::Dead, ZoneType::Red)
        );
        if !right_zone || (rescue.victim_type == VictimType::Dead && live != live_victims) {
            continue;
        }
        numerator *= (1400 - 50 * lops(evacuation_lop_index)).max(1250);
        denominator *= 1000;
        if rescue.victim_type == VictimType::Live {
            live += 1;
        }
    }
    let multiplier = numerator as f64 / denominator as f64;
    if run.exit_bonus {
        let all_lops: i64 = run.lops.iter().map(|l| i64::from(*l)).sum();
        score += (60 - 5 * all_lops).max(0);
        score += tile_points(run.tiles.len() as i64 - last_checkpoint - 1, section);
    }
    if run.showed_up || score > 0 {
        score += 5;
    }
    let raw_score = u32::try_from(score.max(0)).unwrap_or(u32::MAX);
    // JavaScript's Math.round: halves round up.
    let score = libm::floor(f64::from(raw_score) * multiplier + 0.5) as u32;
    OfficialScore { raw_score, multiplier, score }
}
