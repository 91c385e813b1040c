//! What a competition's played matches add up to, from its stored rows: the round-robin table, the knockout bracket
//! (and the fixtures it needs next), the friendship table (each student by their sides' results) and a trial's
//! ranking. Pure functions over rows, so the API's view and the workers' bracket advancement agree.

use serde_json::{Value, json};

use crate::store::{CompetitionRow, EntryRow, MatchRow, NewMatch};

/// A house robot's entry number in a friendship match.
pub const HOUSE: i64 = -1;

/// The built-in bot that fills a friendship side.
pub const HOUSE_BOT: &str = "level2";

/// The entries' nicknames, in order.
pub fn names(entries: &[EntryRow]) -> Vec<String> {
    entries.iter().map(|e| e.nickname.clone()).collect()
}

/// The played soccer matches as `competition::Played`.
pub fn played(entries: &[EntryRow], matches: &[MatchRow]) -> Vec<competition::Played> {
    let names = names(entries);
    matches
        .iter()
        .filter_map(|m| {
            let (yellow_goals, blue_goals) = (m.yellow_score?, m.blue_score?);
            Some(competition::Played {
                id: m.fixture.clone(),
                stage: m.stage.clone(),
                yellow: names.get(m.yellow as usize).cloned().unwrap_or_default(),
                blue: names.get(m.blue as usize).cloned().unwrap_or_default(),
                seed: m.seed as u64,
                yellow_goals: yellow_goals as u32,
                blue_goals: blue_goals as u32,
                state_hash: String::new(),
                replay: String::new(),
                crashes: Vec::new(),
                yellow_index: m.yellow as usize,
                blue_index: m.blue as usize,
            })
        })
        .collect()
}

/// The seeding of a knockout: the entries in order (the server stores them best lesson grade first).
fn seeded(entries: &[EntryRow]) -> Vec<usize> {
    (0..entries.len()).collect()
}

/// Where a knockout stands.
pub fn bracket(
    competition: &CompetitionRow,
    entries: &[EntryRow],
    matches: &[MatchRow],
) -> competition::knockout::Progress {
    let seeds = competition.seeds.max(1) as u64;
    competition::knockout::progress(&seeded(entries), &names(entries), seeds, &played(entries, matches))
}

/// The first round of a knockout of `entries` entries.
pub fn first_round(entries: &[EntryRow], seeds: u64) -> Vec<NewMatch> {
    let progress = competition::knockout::progress(&seeded(entries), &names(entries), seeds, &[]);
    progress.next.into_iter().map(NewMatch::from).collect()
}

/// The round robin's table.
fn round_robin_table(entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    let members = seeded(entries);
    serde_json::to_value(competition::table(&members, &names(entries), &played(entries, matches)))
        .unwrap_or(Value::Null)
}

/// The entries on a friendship side (house robots left out).
fn side(first: i64, second: Option<i64>) -> Vec<usize> {
    [Some(first), second].into_iter().flatten().filter(|&e| e != HOUSE).map(|e| e as usize).collect()
}

/// The friendship table: each student by their sides' results.
fn friendship_table(entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    let results: Vec<competition::friendship::FriendshipResult> = matches
        .iter()
        .filter_map(|m| {
            Some(competition::friendship::FriendshipResult {
                yellow: side(m.yellow, m.yellow2),
                blue: side(m.blue, m.blue2),
                yellow_goals: m.yellow_score? as u32,
                blue_goals: m.blue_score? as u32,
            })
        })
        .collect();
    serde_json::to_value(competition::friendship::table(&names(entries), &results)).unwrap_or(Value::Null)
}

/// A trial's ranking: points, then the shorter run, then the name.
fn trial_ranking(entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    let mut runs: Vec<(f64, f64, &str)> = matches
        .iter()
        .filter_map(|m| {
            let result: Value = serde_json::from_str(m.result.as_deref()?).ok()?;
            let entry = entries.get(m.yellow as usize)?;
            Some((
                result["points"].as_f64().unwrap_or(0.0),
                result["sim_secs"].as_f64().unwrap_or(0.0),
                entry.nickname.as_str(),
            ))
        })
        .collect();
    runs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(b.2)));
    Value::Array(
        runs.iter()
            .enumerate()
            .map(|(place, (points, secs, name))| json!({ "rank": place + 1, "team": name, "points": points, "secs": secs }))
            .collect(),
    )
}

/// The standings for the competition's format (empty for a knockout, whose table is its bracket).
pub fn standings(competition: &CompetitionRow, entries: &[EntryRow], matches: &[MatchRow]) -> Value {
    match competition.format.as_str() {
        "round-robin" => round_robin_table(entries, matches),
        "friendship" => friendship_table(entries, matches),
        "knockout" => Value::Array(Vec::new()),
        _ => trial_ranking(entries, matches),
    }
}

/// A side's name in a match list: one nickname, or two joined with "&" (a house robot as "house robot").
pub fn side_name(entries: &[EntryRow], first: i64, second: Option<i64>) -> Value {
    let name = |e: i64| {
        if e == HOUSE {
            "house robot".to_owned()
        } else {
            entries.get(e as usize).map(|e| e.nickname.clone()).unwrap_or_default()
        }
    };
    match (first, second) {
        (first, Some(second)) => format!("{} & {}", name(first), name(second)).into(),
        (first, None) if first >= 0 => name(first).into(),
        _ => Value::Null,
    }
}

/// `(played, total)` for a progress bar: a knockout's total counts the rounds still to come.
pub fn progress(competition: &CompetitionRow, entries: usize, played: i64, total: i64) -> (i64, i64) {
    if competition.format == "knockout" {
        let base = competition::knockout::base_matches(entries, competition.seeds.max(1) as u64) as i64;
        (played, total.max(base))
    } else {
        (played, total)
    }
}
