//! The official 2025 Rescue Line score of a run, as the CMS computes it
//! (`helper/scoreCalculatorRules/2025.js`, `calculateLineScore`), from a run
//! record in the CMS's shape: per path position the items the referee scored,
//! the lack-of-progress counts per checkpoint section, the exit bonus and the
//! order in which victims were rescued.
//!
//! - A checkpoint scores `tiles since the last checkpoint × max(5 − 2·LoPs of that section, 0)`; so do the tiles
//!   from the last checkpoint to the end when the robot exits.
//! - Gap 10, speed bump 10 (once per tile), intersection 10, obstacle 20, ramp 10, seesaw 20 (each per count).
//! - Exit bonus `max(60 − 5·all LoPs, 0)`; 5 for showing up (or for scoring anything).
//! - Each rescue counts as `max(1400 − 50·LoPs in the zone's section, 1250) / 1000`: a live victim on any point
//!   but the red one, a dead victim on any but the green one once as many live victims as the map has are
//!   counted, and a rescue kit (`KIT`) wherever it lies. The result is rounded, halves up.
//!
//! The arithmetic is JavaScript's: every number a double, the multiplier a product of thousands divided once at
//! the end, so ours equals the CMS's to the last bit on any record (seven victims and more included). Where the
//! CMS reads a lack-of-progress count the record does not have, its score is `NaN`, and with 98 or more rescues
//! that count its multiplier overflows to `Infinity`; we refuse such records and say why.

use serde::{Deserialize, Serialize};

/// An item the referee scored on a path position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredItem {
    /// `checkpoint`, `gap`, `intersection`, `obstacle`, `speedbump`, `ramp` or `seesaw` (the CMS ignores others).
    pub item: String,
    /// Whether the robot got it.
    #[serde(default)]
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

/// A victim (or rescue kit) put in the evacuation zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Rescue {
    /// Which victim.
    pub victim_type: VictimType,
    /// Where it was put (the CMS leaves it out for a kit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_type: Option<ZoneType>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
/// What was rescued (the CMS's `VICTIM_TYPE`).
pub enum VictimType {
    /// A silver ball.
    Live,
    /// A black ball.
    Dead,
    /// A rescue kit.
    Kit,
}

impl VictimType {
    /// `live victim`, `dead victim`, `rescue kit`.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Live => "live victim",
            Self::Dead => "dead victim",
            Self::Kit => "rescue kit",
        }
    }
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

/// What the score needs to know about the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapFacts {
    /// Live victims the map has (`victims.live`): dead ones count only after this many live ones.
    pub live_victims: u32,
    /// The checkpoint section of the evacuation zone (`EvacuationAreaLoPIndex`): its lacks of progress lower
    /// each victim's multiplier.
    pub evacuation_lop_index: usize,
}

/// One scored (or missed) item of the breakdown.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ItemLine {
    /// Path position.
    pub position: usize,
    /// The CMS's item name.
    pub item: String,
    /// How many the tile has.
    pub count: u32,
    /// Whether the robot got it.
    pub scored: bool,
    /// Points it gave.
    pub points: i64,
    /// For a checkpoint: the tiles it pays for, and the section's lacks of progress.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tiles: Option<i64>,
    /// For a checkpoint: the lacks of progress of its section.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lops: Option<u32>,
}

/// One rescue of the breakdown.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VictimLine {
    /// What was rescued.
    pub victim_type: VictimType,
    /// Where.
    pub zone_type: Option<ZoneType>,
    /// The factor it multiplies by (`None`: it does not count).
    pub factor: Option<f64>,
    /// Why it counts or not, in a referee's words.
    pub why: &'static str,
}

/// The exit bonus and the tiles from the last checkpoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ExitLine {
    /// `max(60 − 5·all LoPs, 0)`.
    pub bonus: i64,
    /// Tiles after the last checkpoint.
    pub tiles: i64,
    /// Their points.
    pub tile_points: i64,
}

/// The score and how it was reached, line by line.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OfficialScore {
    /// Points before the victim multiplier.
    pub raw_score: i64,
    /// The victim multiplier.
    pub multiplier: f64,
    /// `round(raw_score × multiplier)`.
    pub score: i64,
    /// Every item of the record, in path order.
    pub items: Vec<ItemLine>,
    /// Every rescue, in order.
    pub victims: Vec<VictimLine>,
    /// The exit, if the robot got there.
    pub exit: Option<ExitLine>,
    /// 5 for showing up (or 0).
    pub show_up: i64,
    /// The record's lack-of-progress counts per section.
    pub lops: Vec<u32>,
    /// The zone's section (its lacks of progress lower the multiplier).
    pub evacuation_lop_index: usize,
}

/// A record the CMS cannot score either (its formula would give `NaN`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ScoreError {
    /// A lack-of-progress count the formula reads is not in `LoPs`.
    #[error(
        "`LoPs[{index}]` is missing ({why}); `LoPs` has {len} entries, the CMS gives a run one per checkpoint \
         section: checkpoints + 1"
    )]
    MissingLops {
        /// The index read.
        index: usize,
        /// What read it.
        why: String,
        /// `LoPs.len()`.
        len: usize,
    },
    /// So many rescues count that the CMS's multiplier leaves the range of a double (`Infinity` or `NaN`).
    #[error(
        "`rescueOrder` has {counted} rescues that count: the CMS multiplies 1.25 to 1.40 per rescue in a double, \
         which overflows beyond 97, so it gives no score (Infinity) either"
    )]
    Overflow {
        /// Rescues that count.
        counted: usize,
    },
}

/// JavaScript's `Math.round`: to the nearest integer, halves towards +∞.
fn js_round(x: f64) -> f64 {
    let down = libm::floor(x);
    if x - down >= 0.5 { down + 1.0 } else { down }
}

/// The 2025 score of `run` on a map with these facts.
pub fn score_2025(run: &CmsRun, map: MapFacts) -> Result<OfficialScore, ScoreError> {
    let lops = |index: usize, why: &dyn Fn() -> String| {
        run.lops.get(index).map(|l| i64::from(*l)).ok_or_else(|| ScoreError::MissingLops {
            index,
            why: why(),
            len: run.lops.len(),
        })
    };
    let mut score: i64 = 0;
    let mut items = Vec::new();
    let (mut last_checkpoint, mut checkpoints) = (0_usize, 0_usize);
    for (i, tile) in run.tiles.iter().enumerate() {
        for scored_item in &tile.scored_items {
            let scored = i64::from(scored_item.scored);
            let count = i64::from(scored_item.count);
            let mut line = ItemLine {
                position: i,
                item: scored_item.item.clone(),
                count: scored_item.count,
                scored: scored_item.scored,
                points: 0,
                tiles: None,
                lops: None,
            };
            line.points = match scored_item.item.as_str() {
                "checkpoint" => {
                    let tiles = i as i64 - last_checkpoint as i64;
                    let section =
                        lops(checkpoints, &|| format!("the checkpoint at path position {i} reads its section's"))?;
                    line.tiles = Some(tiles);
                    line.lops = Some(section as u32);
                    last_checkpoint = i;
                    checkpoints += 1;
                    (tiles * (5 - 2 * section)).max(0) * scored
                }
                "gap" | "speedbump" => 10 * scored,
                "intersection" | "ramp" => 10 * scored * count,
                "obstacle" | "seesaw" => 20 * scored * count,
                _ => 0,
            };
            score += line.points;
            items.push(line);
        }
    }
    let mut multiplier = 1.0_f64;
    let mut error = 1.0_f64;
    let mut live = 0_u32;
    let mut victims = Vec::new();
    for rescue in &run.rescue_order {
        let (victim_type, zone_type) = (rescue.victim_type, rescue.zone_type);
        let skipped = match (victim_type, zone_type) {
            (VictimType::Live, Some(ZoneType::Red)) => Some("a live victim on the red point does not count"),
            (VictimType::Dead, Some(ZoneType::Green)) => Some("a dead victim on the green point does not count"),
            (VictimType::Dead, _) if live != map.live_victims => {
                Some("a dead victim counts only after every live victim of the map")
            }
            _ => None,
        };
        if let Some(why) = skipped {
            victims.push(VictimLine { victim_type, zone_type, factor: None, why });
            continue;
        }
        let zone_lops = lops(map.evacuation_lop_index, &|| "the evacuation zone's section, for a victim".to_owned())?;
        let thousandths = (1400 - 50 * zone_lops).max(1250);
        multiplier *= thousandths as f64;
        error *= 1000.0;
        if victim_type == VictimType::Live {
            live += 1;
        }
        let why = match victim_type {
            VictimType::Live => "a live victim rescued",
            VictimType::Dead => "a dead victim rescued after the live ones",
            VictimType::Kit => "a rescue kit delivered",
        };
        victims.push(VictimLine { victim_type, zone_type, factor: Some(thousandths as f64 / 1000.0), why });
    }
    multiplier /= error;
    if !multiplier.is_finite() {
        return Err(ScoreError::Overflow { counted: victims.iter().filter(|v| v.factor.is_some()).count() });
    }
    let mut exit = None;
    if run.exit_bonus {
        let all_lops: i64 = run.lops.iter().map(|l| i64::from(*l)).sum();
        let bonus = (60 - 5 * all_lops).max(0);
        let tiles = run.tiles.len() as i64 - last_checkpoint as i64 - 1;
        let section = lops(checkpoints, &|| "the exit reads the last section's".to_owned())?;
        let tile_points = (tiles * (5 - 2 * section)).max(0);
        score += bonus + tile_points;
        exit = Some(ExitLine { bonus, tiles, tile_points });
    }
    let show_up = if run.showed_up || score > 0 { 5 } else { 0 };
    score += show_up;
    let rounded = js_round(score as f64 * multiplier) as i64;
    Ok(OfficialScore {
        raw_score: score,
        multiplier,
        score: rounded,
        items,
        victims,
        exit,
        show_up,
        lops: run.lops.clone(),
        evacuation_lop_index: map.evacuation_lop_index,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn run_with_victims(n: usize, lops: Vec<u32>) -> CmsRun {
        CmsRun {
            tiles: vec![RunTile::default(); 3],
            lops,
            exit_bonus: false,
            showed_up: true,
            rescue_order: vec![Rescue { victim_type: VictimType::Live, zone_type: Some(ZoneType::Green) }; n],
        }
    }

    #[test]
    fn many_victims_multiply_in_floating_point_as_the_cms_does() {
        // 1400^7 does not fit in an integer; the CMS works in doubles: 5 × 1.4^7 = 52.7 → 53.
        let facts = MapFacts { live_victims: 100, evacuation_lop_index: 0 };
        let score = score_2025(&run_with_victims(7, vec![0]), facts).unwrap();
        let expected = (0..7).fold(1.0_f64, |m, _| m * 1400.0) / (0..7).fold(1.0_f64, |e, _| e * 1000.0);
        assert_eq!(score.multiplier.to_bits(), expected.to_bits());
        assert_eq!(score.score, 53);
        // 97 still fit in a double; from 98 on 1400^n is Infinity in JavaScript, and the CMS's score with it.
        let score = score_2025(&run_with_victims(97, vec![0]), facts).unwrap();
        assert!(score.multiplier.is_finite() && score.score > 0, "{}", score.score);
        let error = score_2025(&run_with_victims(98, vec![0]), facts).unwrap_err();
        assert_eq!(error, ScoreError::Overflow { counted: 98 });
    }

    #[test]
    fn a_kit_counts_wherever_it_lies_and_a_live_victim_without_a_zone_counts() {
        let mut run = run_with_victims(0, vec![0]);
        run.rescue_order = vec![
            Rescue { victim_type: VictimType::Kit, zone_type: None },
            Rescue { victim_type: VictimType::Kit, zone_type: Some(ZoneType::Red) },
            Rescue { victim_type: VictimType::Live, zone_type: None },
        ];
        let score = score_2025(&run, MapFacts { live_victims: 2, evacuation_lop_index: 0 }).unwrap();
        assert!((score.multiplier - 1.4 * 1.4 * 1.4).abs() < 1e-12);
    }

    #[test]
    fn a_missing_lack_of_progress_count_is_refused_as_the_cms_would_give_nan() {
        let mut run = run_with_victims(1, vec![]);
        let facts = MapFacts { live_victims: 1, evacuation_lop_index: 0 };
        let error = score_2025(&run, facts).unwrap_err().to_string();
        assert!(error.contains("`LoPs[0]` is missing"), "{error}");
        // Without a victim and without an exit the CMS never reads it.
        run.rescue_order.clear();
        assert_eq!(score_2025(&run, facts).unwrap().score, 5);
    }

    #[test]
    fn halves_round_up_like_math_round() {
        assert_eq!(js_round(2.5), 3.0);
        assert_eq!(js_round(-2.5), -2.0);
        assert_eq!(js_round(0.499_999_999_999_999_94), 0.0);
    }
}
