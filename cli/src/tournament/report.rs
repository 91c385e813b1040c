//! What a tournament leaves behind: `results.json` (the same as `--json`),
//! `standings.csv`, `matches.csv`, `report.html` (tables, bracket, a link per
//! match to its replay), and the text summary.

use std::fmt::Write as _;
use std::path::Path;

use super::Results;
use competition::Row;
use lessons::export::spreadsheet_safe;
use unicode_width::UnicodeWidthStr as _;

/// Writes every file into `out`.
pub fn write(out: &Path, results: &Results) -> anyhow::Result<()> {
    let write = |name: &str, text: String| {
        std::fs::write(out.join(name), text)
            .map_err(|err| anyhow::anyhow!("cannot write {}: {err}", out.join(name).display()))
    };
    write("results.json", serde_json::to_string_pretty(results)?)?;
    write("standings.csv", standings_csv(results)?)?;
    write("matches.csv", matches_csv(results)?)?;
    write("report.html", html(results))?;
    Ok(())
}

fn tables(results: &Results) -> Vec<(String, &[Row])> {
    let mut tables: Vec<(String, &[Row])> = Vec::new();
    if !results.standings.is_empty() {
        tables.push((String::new(), &results.standings));
    }
    for group in &results.groups {
        tables.push((group.name.clone(), &group.standings));
    }
    tables
}

/// A CSV file from its header and rows (the callers make names [`spreadsheet_safe`]).
fn csv_text(header: &[&str], rows: impl IntoIterator<Item = Vec<String>>) -> anyhow::Result<String> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(header)?;
    for row in rows {
        csv.write_record(&row)?;
    }
    Ok(String::from_utf8(csv.into_inner().map_err(|err| anyhow::anyhow!("{err}"))?)?)
}

fn standings_csv(results: &Results) -> anyhow::Result<String> {
    let header = [
        "group",
        "rank",
        "team",
        "played",
        "won",
        "drawn",
        "lost",
        "goals_for",
        "goals_against",
        "goal_difference",
        "points",
    ];
    let rows = tables(results).into_iter().flat_map(|(group, rows)| {
        rows.iter().map(move |r| {
            let mut row = vec![group.clone(), r.rank.to_string(), spreadsheet_safe(&r.team).into_owned()];
            row.extend(r.figures().iter().map(i64::to_string));
            row
        })
    });
    csv_text(&header, rows)
}

fn matches_csv(results: &Results) -> anyhow::Result<String> {
    let header =
        ["id", "stage", "yellow", "blue", "seed", "yellow_goals", "blue_goals", "state_hash", "replay", "crashes"];
    let rows = results.matches.iter().map(|m| {
        let crashes: Vec<String> =
            m.crashes.iter().map(|c| format!("{} ({}): {}", c.team, c.slot, c.message)).collect();
        vec![
            m.id.clone(),
            m.stage.clone(),
            spreadsheet_safe(&m.yellow).into_owned(),
            spreadsheet_safe(&m.blue).into_owned(),
            m.seed.to_string(),
            m.yellow_goals.to_string(),
            m.blue_goals.to_string(),
            m.state_hash.clone(),
            m.replay.clone(),
            spreadsheet_safe(&crashes.join("; ")).into_owned(),
        ]
    });
    csv_text(&header, rows)
}

fn esc(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn html(results: &Results) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Tournament — {scenario}</title>\
         <style>body{{font:15px system-ui,sans-serif;margin:2em;max-width:70em}}table{{border-collapse:collapse;margin:.5em 0 1.5em}}\
         td,th{{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}}\
         .standings td,.standings th{{text-align:right}}.standings td:nth-child(2),.standings th:nth-child(2){{text-align:left}}\
         .crash{{color:#b91c1c}}.champion{{font-size:1.3em}}</style></head><body>\
         <h1>Tournament: {scenario}</h1><p>{format}, {seeds} seed(s) per pairing, each played with sides swapped. \
         <span class=\"champion\">Winner: <strong>{champion}</strong></span></p>",
        scenario = esc(&results.scenario),
        format = results.format.name(),
        seeds = results.seeds,
        champion = esc(&results.champion),
    );
    for (group, rows) in tables(results) {
        let title = if group.is_empty() { "Standings".to_owned() } else { format!("Group {group}") };
        let _ = write!(
            h,
            "<h2>{title}</h2><table class=\"standings\"><tr><th>#</th><th>Team</th><th>P</th><th>W</th><th>D</th><th>L</th><th>GF</th>\
             <th>GA</th><th>GD</th><th>Pts</th></tr>"
        );
        for r in rows {
            let [p, w, d, l, gf, ga, gd, pts] = r.figures();
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{p}</td><td>{w}</td><td>{d}</td><td>{l}</td><td>{gf}</td><td>{ga}</td>\
                 <td>{gd:+}</td><td><strong>{pts}</strong></td></tr>",
                r.rank,
                esc(&r.team),
            );
        }
        h.push_str("</table>");
    }
    if !results.bracket.is_empty() {
        h.push_str("<h2>Knockout</h2>");
        for round in &results.bracket {
            let _ = write!(h, "<h3>{}</h3><ul>", esc(&round.name));
            for tie in &round.ties {
                match &tie.away {
                    Some(away) => {
                        let _ = write!(
                            h,
                            "<li>{} {} – {} {} → <strong>{}</strong> ({})</li>",
                            esc(&tie.home),
                            tie.home_goals,
                            tie.away_goals,
                            esc(away),
                            esc(tie.winner.as_deref().unwrap_or("?")),
                            esc(&tie.decided_by)
                        );
                    }
                    None => {
                        let _ = write!(h, "<li>{} (bye)</li>", esc(&tie.home));
                    }
                }
            }
            h.push_str("</ul>");
        }
    }
    h.push_str(
        "<h2>Matches</h2><p>Open a replay in Junior Arena (<em>Open replay</em>) or check it with \
         <code>arena replay verify FILE</code>.</p><table><tr><th>Stage</th><th>Yellow</th><th>Score</th><th>Blue</th>\
         <th>Seed</th><th>Replay</th><th>Crashes</th></tr>",
    );
    for m in &results.matches {
        let crashes: Vec<String> = m
            .crashes
            .iter()
            .map(|c| format!("{} {} line {}: {}", esc(&c.team), esc(&c.slot), c.line.unwrap_or(0), esc(&c.message)))
            .collect();
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{} – {}</td><td>{}</td><td>{}</td><td><a href=\"{}\">{}</a></td><td class=\"crash\">{}</td></tr>",
            esc(&m.stage),
            esc(&m.yellow),
            m.yellow_goals,
            m.blue_goals,
            esc(&m.blue),
            m.seed,
            esc(&m.replay),
            esc(&m.id),
            crashes.join("<br>")
        );
    }
    h.push_str("</table></body></html>\n");
    h
}

/// `text` followed by spaces up to `width` terminal columns.
fn padded(text: &str, width: usize) -> String {
    format!("{text}{}", " ".repeat(width.saturating_sub(text.width())))
}

/// The text printed at the end.
pub fn summary(results: &Results, out: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{} matches of {} played.", results.matches.len(), results.scenario);
    for (group, rows) in tables(results) {
        let _ = writeln!(s, "\n{}", if group.is_empty() { "Standings".to_owned() } else { format!("Group {group}") });
        // The team column as wide as the longest name as a terminal shows it (a Japanese character takes two).
        let width = rows.iter().map(|r| r.team.width()).max().unwrap_or(0).max(24);
        let _ = writeln!(
            s,
            "  {:>2}  {} {:>3} {:>3} {:>3} {:>3} {:>4} {:>4} {:>5} {:>4}",
            "#",
            padded("team", width),
            "P",
            "W",
            "D",
            "L",
            "GF",
            "GA",
            "GD",
            "Pts"
        );
        for r in rows {
            let _ = writeln!(
                s,
                "  {:>2}  {} {:>3} {:>3} {:>3} {:>3} {:>4} {:>4} {:>+5} {:>4}",
                r.rank,
                padded(&r.team, width),
                r.played,
                r.won,
                r.drawn,
                r.lost,
                r.goals_for,
                r.goals_against,
                r.goal_difference,
                r.points
            );
        }
    }
    for round in &results.bracket {
        let _ = writeln!(s, "\n{}", round.name);
        for tie in &round.ties {
            match &tie.away {
                Some(away) => {
                    let _ = writeln!(
                        s,
                        "  {} {} – {} {}  → {} ({})",
                        tie.home,
                        tie.home_goals,
                        tie.away_goals,
                        away,
                        tie.winner.as_deref().unwrap_or("?"),
                        tie.decided_by
                    );
                }
                None => {
                    let _ = writeln!(s, "  {} (bye)", tie.home);
                }
            }
        }
    }
    let crashes: usize = results.matches.iter().map(|m| m.crashes.len()).sum();
    if crashes > 0 {
        let _ = writeln!(s, "\n{crashes} program crash(es) — see the report.");
    }
    let _ = writeln!(s, "\nWinner: {}", results.champion);
    let _ = writeln!(
        s,
        "Report: {} (also results.json, standings.csv, matches.csv, replays/)",
        out.join("report.html").display()
    );
    s
}

#[cfg(test)]
mod tests {
    use super::padded;
    use unicode_width::UnicodeWidthStr as _;

    #[test]
    fn team_names_are_padded_to_the_same_terminal_width_in_any_script() {
        for name in ["Rockets", "ロボ部チーム", "Team 09 (striker+striker)"] {
            assert_eq!(padded(name, 26).width(), 26, "{name}");
        }
        assert_eq!(padded("ロボ", 2), "ロボ", "never cut");
    }
}
