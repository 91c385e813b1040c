//! The judges' OnStage performance sheets as one HTML page: the routine's
//! automatic feedback on top (formative, for the judges' information), then
//! one sheet per judge with fields for the marks and deductions that add up as
//! they are typed, print cleanly, and download as the CSV `arena dance
//! combine` reads. The CLI (`arena dance sheet`) and the browser write the
//! same page.

use std::fmt::Write as _;

use crate::data::scenario::{Scenario, Scoring};
use crate::outcome::Outcome;

use super::sheet::{DEDUCTION, FEATURE_MAX, INTERACTION_MAX, SHEET_MAX, VISUAL_MAX};

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The page for `team`'s routine in `scenario`, run as `outcome`, with `judges` sheets (1–12).
pub fn sheets_html(team: &str, scenario: &Scenario, outcome: &Outcome, judges: u32) -> String {
    let song_title = match &scenario.scoring {
        Scoring::Dance { music, .. } => music.title.as_str(),
        _ => "—",
    };
    let score = &outcome.score;
    let duration = score["metrics"]["duration_secs"].as_f64().unwrap_or(0.0);
    let robots: Vec<&str> = outcome.robots.iter().map(|r| r.slot.as_str()).collect();
    let mut feedback = String::new();
    for item in score["feedback"].as_array().into_iter().flatten() {
        let field = |k: &str| escape(item[k].as_str().unwrap_or_default());
        let _ = write!(
            feedback,
            "<tr><th>{}</th><td>{}</td><td>{}<br><em>Tip: {}</em></td></tr>",
            field("metric").replace('_', " "),
            field("value"),
            field("explanation"),
            field("tip")
        );
    }
    let short = if duration < 90.0 {
        "<p class=\"warn\">The routine lasted under 90 s: the rules score its performance 0.</p>"
    } else {
        ""
    };
    let mark = |name: &str, max: f64| {
        format!(r#"<input class="mark" name="{name}" type="number" min="0" max="{max}" step="0.5">"#)
    };
    let count = |name: &str| format!(r#"<input class="count" name="{name}" type="number" min="0" step="1" value="0">"#);
    let mut pages = String::new();
    for judge in 1..=judges.clamp(1, 12) {
        let features: String = (1..=4)
            .map(|f| {
                format!(
                    r#"<tr><th>Feature {f}</th><td><input class="feature" name="feature{f}" placeholder="chosen by the team"></td><td>{}</td><td>/ {FEATURE_MAX}</td></tr>"#,
                    mark(&format!("f{f}"), FEATURE_MAX)
                )
            })
            .collect();
        let _ = write!(
            pages,
            r#"<section class="sheet" data-judge="{judge}"><h2>OnStage performance — judge <input class="judge" name="judge" value="{judge}"></h2>
<p>Team <strong>{team}</strong> · song {song} · robots {robots} · routine length (measured) <strong>{duration:.1} s</strong></p>{short}
<table class="marks">
<tr><th>Visual impact</th><td>costumes, staging, how the routine looks and tells its story</td><td>{visual}</td><td>/ {VISUAL_MAX}</td></tr>
<tr><th>Robotic interaction</th><td>robots with each other, with props and people, through sensors</td><td>{interaction}</td><td>/ {INTERACTION_MAX}</td></tr>
{features}
<tr><th>Deductions</th><td>restarts {restarts} human interventions {interventions} 10 s periods over time {overtime} (× {DEDUCTION} each)</td><td class="deduct">0</td><td>points off</td></tr>
<tr class="total"><th>Performance total</th><td>marks − deductions (at least 0; 0 under 90 s)</td><td class="sum">0</td><td>/ {SHEET_MAX}</td></tr>
</table></section>"#,
            team = escape(team),
            song = escape(song_title),
            robots = robots.join(", "),
            visual = mark("visual", VISUAL_MAX),
            interaction = mark("interaction", INTERACTION_MAX),
            restarts = count("restarts"),
            interventions = count("interventions"),
            overtime = count("overtime_10s"),
        );
    }
    format!(
        r#"<!doctype html><html lang="en"><head><meta charset="utf-8"><title>OnStage sheets — {team}</title>
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; margin: 24px; color: #1f2328; }}
h1 {{ font-size: 20px; }} h2 {{ font-size: 16px; margin-top: 0; }}
table {{ border-collapse: collapse; width: 100%; margin: 8px 0; }}
th, td {{ border: 1px solid #8c959f; padding: 6px 8px; text-align: left; vertical-align: top; }}
input.mark, input.count {{ width: 4.5em; font: inherit; }} input.feature {{ width: 95%; font: inherit; }}
input.judge {{ width: 12em; font: inherit; }}
.total th, .total td {{ font-weight: 700; }}
.warn {{ color: #cf222e; font-weight: 600; }}
.sheet {{ page-break-before: always; padding-top: 8px; }}
.actions button {{ font: inherit; padding: 4px 12px; margin-right: 8px; }}
@media print {{ body {{ margin: 10mm; }} .actions {{ display: none; }} input {{ border: none; border-bottom: 1px solid #000; }} }}
</style></head><body data-team="{team}" data-duration="{duration}">
<h1>OnStage performance sheets — {team}</h1>
<p class="actions"><button id="print">Print</button><button id="csv">Download CSV</button>
Type each judge's marks below, or print the sheets and mark them by hand. <code>arena dance combine</code> reads the
CSV (all sheets of all teams in one file) and gives each team its performance score.</p>
<p>Automatic feedback from Junior Arena's run of the routine ({automatic} of 100). It is formative, for the judges'
information only: the judges' marks below are the performance score.</p>
<table>{feedback}</table>
{pages}
<script>{script}</script>
</body></html>
"#,
        team = escape(team),
        automatic = score["automatic_total"],
        script = sheet_script(),
    )
}

/// The sheets' script (fields that add up, Print, the CSV download): the one script of the page, so that a
/// content-security policy can allow it by its hash while forbidding every other (the classroom server does).
pub fn sheet_script() -> String {
    SHEET_SCRIPT.replace("DEDUCTION_PLACEHOLDER", &DEDUCTION.to_string())
}

const SHEET_SCRIPT: &str = r#"const num = (el) => Number(el?.value || 0);
function update(sheet) {
  const marks = [...sheet.querySelectorAll('input.mark')].reduce((s, el) => s + num(el), 0);
  const off = DEDUCTION_PLACEHOLDER * [...sheet.querySelectorAll('input.count')].reduce((s, el) => s + num(el), 0);
  sheet.querySelector('.deduct').textContent = off;
  const short = Number(document.body.dataset.duration) < 90;
  sheet.querySelector('.sum').textContent = short ? 0 : Math.max(0, marks - off);
}
for (const sheet of document.querySelectorAll('.sheet')) {
  sheet.addEventListener('input', () => update(sheet));
  update(sheet);
}
document.getElementById('print').addEventListener('click', () => window.print());
document.getElementById('csv').addEventListener('click', () => {
  const q = (s) => /[",\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
  const rows = ['team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs'];
  for (const sheet of document.querySelectorAll('.sheet')) {
    const v = (name) => num(sheet.querySelector('[name=' + name + ']'));
    rows.push([q(document.body.dataset.team), q(sheet.querySelector('[name=judge]').value), v('visual'), v('interaction'),
      v('f1'), v('f2'), v('f3'), v('f4'), v('restarts'), v('interventions'), v('overtime_10s'), document.body.dataset.duration].join(','));
  }
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([rows.join('\n') + '\n'], { type: 'text/csv' }));
  a.download = 'onstage-' + document.body.dataset.team.replace(/\W+/g, '-') + '.csv';
  a.click();
});
"#;
