//! The judges' OnStage performance sheets as one HTML page: one sheet per judge
//! with the official 2025 row texts and fields for the marks, deductions and
//! comments that add up as they are typed (a mark over its row's maximum is
//! flagged and counted as the maximum), print cleanly, and download as the CSV
//! `arena dance combine` reads; the head judge's override of the 90 s minimum,
//! with a reason, when the routine was measured shorter; and the routine's
//! automatic feedback last (formative, so that it does not lead the marks).
//! The CLI (`arena dance sheet`) and the browser write the same page.

use std::fmt::Write as _;

use crate::data::scenario::{Scenario, Scoring};
use crate::outcome::Outcome;

use super::sheet::{DEDUCTION, FEATURE_MAX, INTERACTION_MAX, MAX_TEXT_CHARS, MIN_ROUTINE_SECS, SHEET_MAX, VISUAL_MAX};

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
    let short = duration < MIN_ROUTINE_SECS;
    let short_warning = if short {
        r#"<p class="warn">The routine lasted under 90 s: the rules score its performance 0, unless the head judge
counts it in the box at the top (for example when the measurement started late).</p>"#
    } else {
        ""
    };
    let mark = |name: &str, label: &str, max: f64| {
        format!(
            r#"<input class="mark" name="{name}" type="number" min="0" max="{max}" step="0.5" inputmode="decimal" data-name="{label}" aria-label="{label}, 0 to {max}">"#
        )
    };
    let count = |name: &str, label: &str| {
        format!(
            r#"<input class="count" name="{name}" type="number" min="0" step="1" value="0" data-name="{label}" aria-label="{label}">"#
        )
    };
    let list =
        |items: &[&str]| format!("<ul>{}</ul>", items.iter().map(|i| format!("<li>{i}</li>")).collect::<String>());
    let mut pages = String::new();
    for judge in 1..=judges.clamp(1, 12) {
        let features: String = (1..=4)
            .map(|f| {
                format!(
                    r#"<tr><td>Feature {f}: <input class="feature" name="feature{f}" placeholder="the feature the team presented" aria-label="Feature {f}, as the team named it"></td><td>{}</td><td>/ {FEATURE_MAX}</td></tr>"#,
                    mark(&format!("f{f}"), &format!("Feature {f}"), FEATURE_MAX)
                )
            })
            .collect();
        let _ = write!(
            pages,
            r#"<section class="sheet" data-judge="{judge}"><h2>OnStage Performance Score Sheet 2025 — judge <input class="judge" name="judge" value="{judge}" aria-label="Judge"></h2>
<p>Team <strong>{team}</strong> · song {song} · robots {robots} · routine length (measured) <strong>{duration:.1} s</strong></p>{short_warning}
<table class="marks">
<tr><th>Category</th><th>Examples of how high marks may be achieved are:</th><th colspan="2">Mark</th></tr>
<tr><th>Visual Impact and Quality of the Whole Performance</th><td><strong>The robotic performance is engaging. For example:</strong>{visual_list}</td><td>{visual}</td><td>/ {VISUAL_MAX}</td></tr>
<tr><th>Robotic Interaction and System Integration</th><td>{interaction_list}</td><td>{interaction}</td><td>/ {INTERACTION_MAX}</td></tr>
<tr><th rowspan="5">Effective implementation of features presented by the team.</th><td colspan="3"><strong>Implementation of four chosen features:</strong> Excellent implementation, visibility, and impact - features works as expected and add extensive value to the performance:</td></tr>
{features}
<tr><th>Deductions <em>(-3 for each at discretion of the judges)</em></th><td>
<label>{interventions} -3 for each unplanned human intervention inside the marked stage area (including remote or human controlled actions)</label><br>
<label>{restarts} -3 for each restart</label><br>
<label>{overtime} -3 each 10 seconds over the allotted time (on stage or performance)</label><br>
Performances that do not reach the minimum performance time will be scored zero.<br>
<em>If a problem is not the fault of a team no deductions will be applied.</em></td><td class="deduct">0</td><td>points off</td></tr>
<tr class="total"><th>Total Score</th><td>marks − deductions (at least 0)</td><td class="sum">0</td><td>/ {SHEET_MAX}</td></tr>
</table>
<p class="problems" role="alert"></p>
<label class="comments">Comments for the team<br><textarea name="comments" rows="3" maxlength="{MAX_TEXT_CHARS}"></textarea></label>
<p class="note"><em>Teams that infringe the rules will be warned that such infringements will not be allowed in the second performance.</em></p></section>"#,
            team = escape(team),
            song = escape(song_title),
            robots = escape(&robots.join(", ")),
            visual_list = list(&[
                "The theme is clearly shown throughout the performance.",
                "Performance entertains and triggers an emotional response from the audience.",
                "The performance area and set are used effectively.",
                "Robot costumes add value to the performance.",
            ]),
            interaction_list = list(&[
                "Complex or challenging movements that fit the theme and add value to the performance.",
                "Interesting, smooth, natural interaction between robots and/or humans.",
                "Humans ensure they never distract the audience from robot actions, and their movements enhance the overall robotic performance.",
                "All robotic systems (e.g. sensors, motors) are used effectively, in multiple ways, and throughout the performance.",
                "Props are interactive and add value to the performance.",
            ]),
            visual = mark("visual", "Visual impact", VISUAL_MAX),
            interaction = mark("interaction", "Robotic interaction", INTERACTION_MAX),
            interventions = count("interventions", "Unplanned human interventions"),
            restarts = count("restarts", "Restarts"),
            overtime = count("overtime_10s", "10 second periods over time"),
        );
    }
    let head_judge = if short {
        format!(
            r#"<section class="head-judge"><h2>Head judge: the minimum length</h2>
<p>Junior Arena measured {duration:.1} s, under the 90 s minimum, so every sheet totals 0. If the routine did reach
90 s (the measurement started late, the music stopped early, …), count it and say why; the reason goes into the CSV
with every sheet.</p>
<label>Reason for counting this routine <input name="length_override" maxlength="{MAX_TEXT_CHARS}" size="60" placeholder="e.g. the timer started when the music did, 12 s after the robots"></label></section>"#
        )
    } else {
        String::new()
    };
    format!(
        r#"<!doctype html><html lang="en"><head><meta charset="utf-8"><title>OnStage sheets — {team}</title>
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; margin: 24px; color: #1f2328; }}
h1 {{ font-size: 20px; }} h2 {{ font-size: 16px; margin-top: 0; }}
table {{ border-collapse: collapse; width: 100%; margin: 8px 0; }}
th, td {{ border: 1px solid #8c959f; padding: 6px 8px; text-align: left; vertical-align: top; }}
td ul {{ margin: 4px 0; padding-left: 20px; }}
input.mark, input.count {{ width: 4.5em; font: inherit; }} input.feature {{ width: 70%; font: inherit; }}
input.judge {{ width: 12em; font: inherit; }} .head-judge input, select {{ font: inherit; }}
input[aria-invalid="true"] {{ outline: 3px solid #cf222e; background: #ffebe9; }}
textarea {{ width: 100%; font: inherit; }}
.total th, .total td {{ font-weight: 700; }}
.warn, .problems {{ color: #cf222e; font-weight: 600; }}
.sheet, .feedback {{ page-break-before: always; padding-top: 8px; }}
.head-judge {{ border: 2px solid #bf8700; padding: 8px 12px; margin: 12px 0; }}
.actions button {{ font: inherit; padding: 4px 12px; margin-right: 8px; }}
@media print {{ body {{ margin: 10mm; }} .actions, .problems:empty {{ display: none; }} input, textarea {{ border: none; border-bottom: 1px solid #000; }} }}
</style></head><body data-team="{team}" data-duration="{duration}">
<h1>OnStage performance sheets — {team}</h1>
<p class="actions"><button id="print">Print</button><button id="csv">Download CSV</button>
Type each judge's marks below, or print the sheets and mark them by hand. <code>arena dance combine</code> reads the
CSV (all sheets of all teams in one file) and gives each team its performance score — the best of its
performances. Junior Arena's automatic feedback on the routine follows the sheets, so that it does not lead the
judges' marks.</p>
<p><label>These sheets mark the team's performance <select name="performance"><option>1</option><option>2</option><option>3</option></select></label></p>
{head_judge}
{pages}
<section class="feedback"><h2>Automatic feedback ({automatic} of 100)</h2>
<p>From Junior Arena's run of the routine. It is formative, for the judges' information after they have marked: the
judges' marks above are the performance score.</p>
<table>{feedback}</table></section>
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
    SHEET_SCRIPT
        .replace("DEDUCTION_PLACEHOLDER", &DEDUCTION.to_string())
        .replace("MIN_SECS_PLACEHOLDER", &MIN_ROUTINE_SECS.to_string())
}

const SHEET_SCRIPT: &str = r##"const num = (el) => Number(el?.value || 0);
const overrideReason = () => (document.querySelector('[name=length_override]')?.value ?? '').trim();
// A mark counts as typed when it is within its row (0 to the row's maximum); otherwise it is flagged and
// counted as the nearest allowed value, so the total never shows more than the sheet allows.
function checkMarks(sheet) {
  const problems = [];
  let marks = 0;
  for (const el of sheet.querySelectorAll('input.mark, input.count')) {
    const max = el.max === '' ? Infinity : Number(el.max);
    const value = num(el);
    const whole = el.classList.contains('count');
    let problem = '';
    if (!Number.isFinite(value) || el.validity.badInput) problem = 'is not a number';
    else if (value < 0) problem = 'is below 0';
    else if (value > max) problem = 'is over the most this row gives, ' + max;
    else if (whole && !Number.isInteger(value)) problem = 'must be a whole number';
    el.setAttribute('aria-invalid', problem ? 'true' : 'false');
    if (problem) problems.push(el.dataset.name + ': ' + el.value + ' ' + problem);
    if (el.classList.contains('mark')) marks += Number.isFinite(value) ? Math.min(Math.max(value, 0), max) : 0;
  }
  return { marks, problems };
}
function update(sheet) {
  const { marks, problems } = checkMarks(sheet);
  const off = DEDUCTION_PLACEHOLDER * [...sheet.querySelectorAll('input.count')].reduce((s, el) => s + Math.max(0, Math.floor(num(el)) || 0), 0);
  sheet.querySelector('.deduct').textContent = off;
  const short = Number(document.body.dataset.duration) < MIN_SECS_PLACEHOLDER && !overrideReason();
  sheet.querySelector('.sum').textContent = short ? 0 : Math.max(0, marks - off);
  sheet.querySelector('.problems').textContent = problems.length ? problems.join('; ') + ' (counted as the nearest allowed mark).' : '';
  return problems;
}
const sheets = () => [...document.querySelectorAll('.sheet')];
for (const sheet of sheets()) {
  sheet.addEventListener('input', () => update(sheet));
  update(sheet);
}
document.querySelector('[name=length_override]')?.addEventListener('input', () => sheets().forEach(update));
document.getElementById('print').addEventListener('click', () => window.print());
document.getElementById('csv').addEventListener('click', () => {
  const wrong = sheets().flatMap((sheet) => update(sheet).map((p) => 'judge ' + sheet.querySelector('[name=judge]').value + ', ' + p));
  if (wrong.length) {
    window.alert('Please correct these marks first; nothing was downloaded:\n' + wrong.join('\n'));
    return;
  }
  // Quoted as CSV; a text starting like a formula gets a leading apostrophe, so a spreadsheet shows it as text.
  const q = (text) => {
    const s = /^[=+\-@\t\r]/.test(text) ? "'" + text : text;
    return /[",\n\r]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
  };
  const rows = ['team,judge,visual,interaction,f1,f2,f3,f4,restarts,interventions,overtime_10s,duration_secs,comments,length_override,performance'];
  for (const sheet of sheets()) {
    const v = (name) => num(sheet.querySelector('[name=' + name + ']'));
    rows.push([q(document.body.dataset.team), q(sheet.querySelector('[name=judge]').value), v('visual'), v('interaction'),
      v('f1'), v('f2'), v('f3'), v('f4'), v('restarts'), v('interventions'), v('overtime_10s'), document.body.dataset.duration,
      q(sheet.querySelector('[name=comments]').value), q(overrideReason()), document.querySelector('[name=performance]').value].join(','));
  }
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([rows.join('\n') + '\n'], { type: 'text/csv' }));
  a.download = 'onstage-' + document.body.dataset.team.replace(/\W+/g, '-') + '.csv';
  a.click();
});
"##;
