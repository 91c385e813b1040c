//! Teachers' own checks: a boolean expression (evalexpr) over the numbers of a run's outcome, each named by its
//! path — `score.total`, `score.metrics.beat_sync`, `robots.robot.x_cm`, `robots.robot.wall_hits`, `sim_secs`,
//! `errors`, and in soccer the referee's calls by rule and robot or team, `calls.out_of_bounds.yellow1` — with
//! `true`/`false` counted as 1/0. Built-in functions are off, so only arithmetic and comparisons
//! run: the same result on every machine.

use evalexpr::{Context as _, ContextWithMutableVariables as _, HashMapContext, Value};
use sim_core::Outcome;
use sim_core::events::{EventKind, RefereeRule};

/// The outcome's numbers by path, sorted.
pub fn numbers(outcome: &Outcome) -> Vec<(String, f64)> {
    let mut out = vec![("sim_secs".to_owned(), outcome.sim_secs), ("errors".to_owned(), outcome.errors.len() as f64)];
    flatten("score", &outcome.score, &mut out);
    for robot in &outcome.robots {
        let at = format!("robots.{}", robot.slot);
        for (name, value) in [
            ("x_cm", f64::from(robot.x_cm)),
            ("y_cm", f64::from(robot.y_cm)),
            ("heading_deg", f64::from(robot.heading_deg)),
            ("distance_travelled_cm", f64::from(robot.distance_travelled_cm)),
            ("wall_hits", f64::from(robot.wall_hits)),
        ] {
            out.push((format!("{at}.{name}"), value));
        }
    }
    referee_calls(outcome, &mut out);
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Soccer: how many calls of each rule concerned each robot (`calls.multiple_defence.yellow1`) and each team
/// (`calls.goal.blue`), 0 for a rule nobody broke — every rule, every robot and both teams, so that "no fouls" reads
/// `calls.out_of_bounds.yellow1 == 0` whether or not one happened. Nothing outside soccer.
fn referee_calls(outcome: &Outcome, out: &mut Vec<(String, f64)>) {
    let calls: Vec<_> = outcome
        .events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Referee(call) => Some(call),
            _ => None,
        })
        .collect();
    if calls.is_empty() {
        return;
    }
    let who: Vec<&str> = outcome.robots.iter().map(|r| r.slot.as_str()).chain(["yellow", "blue"]).collect();
    for rule in RefereeRule::ALL {
        for &name in &who {
            let count = calls
                .iter()
                .filter(|c| c.kind == rule && (c.slot.as_deref() == Some(name) || c.team.as_deref() == Some(name)))
                .count();
            out.push((format!("calls.{}.{name}", rule.name()), count as f64));
        }
    }
}

/// The known names for a message: every name, but the referee's calls as one pattern (there are dozens).
fn listed(known: &[(String, f64)]) -> String {
    let mut names: Vec<&str> = known.iter().map(|(n, _)| n.as_str()).filter(|n| !n.starts_with("calls.")).collect();
    let pattern;
    if known.iter().any(|(n, _)| n.starts_with("calls.")) {
        let rules: Vec<&str> = RefereeRule::ALL.iter().map(|r| r.name()).collect();
        pattern = format!("calls.RULE.SLOT or calls.RULE.TEAM (RULE one of {})", rules.join(", "));
        names.push(&pattern);
    }
    names.join(", ")
}

fn flatten(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, f64)>) {
    match value {
        serde_json::Value::Number(n) => out.push((prefix.to_owned(), n.as_f64().unwrap_or_default())),
        serde_json::Value::Bool(b) => out.push((prefix.to_owned(), f64::from(u8::from(*b)))),
        serde_json::Value::Object(map) => {
            for (key, v) in map {
                flatten(&format!("{prefix}.{key}"), v, out);
            }
        }
        _ => {}
    }
}

/// The longest expression a check may have, in characters.
pub const MAX_EXPRESSION_CHARS: usize = 2000;
/// The deepest nesting of brackets (and of `!` and `-` in a row) an expression may have: the evaluator recurses
/// once per level, and a pack with thousands of them must get a message, not overflow a server thread's stack.
pub const MAX_EXPRESSION_DEPTH: usize = 32;

/// Refuses an expression too long or too deeply nested to work out safely, saying which and where.
fn within_limits(expr: &str) -> Result<(), String> {
    let chars = expr.chars().count();
    if chars > MAX_EXPRESSION_CHARS {
        return Err(format!(
            "the expression is {chars} characters long; at most {MAX_EXPRESSION_CHARS} are worked out (split it into several checks)"
        ));
    }
    let (mut depth, mut deepest, mut prefix) = (0usize, 0usize, 0usize);
    for (at, c) in expr.chars().enumerate() {
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        // Unary operators in a row nest as deeply as brackets do.
        prefix = match c {
            '!' | '-' => prefix + 1,
            c if c.is_whitespace() || c == '(' => prefix,
            _ => 0,
        };
        deepest = deepest.max(depth + prefix);
        if deepest > MAX_EXPRESSION_DEPTH {
            return Err(format!(
                "the expression nests more than {MAX_EXPRESSION_DEPTH} deep (at character {}): write it flatter",
                at + 1
            ));
        }
    }
    Ok(())
}

/// Whether `expr` holds for `outcome`; an error names an unknown number (with the ones there are) or a mistake.
pub fn holds(expr: &str, outcome: &Outcome) -> Result<bool, String> {
    within_limits(expr)?;
    let mut context = HashMapContext::new();
    context.set_builtin_functions_disabled(true).map_err(|e| e.to_string())?;
    let known = numbers(outcome);
    for (name, value) in &known {
        // Whole numbers as integers, so that `score.exit == 1` and `score.total == 105` compare as they read.
        let value =
            if value.fract() == 0.0 && value.abs() < 1e15 { Value::Int(*value as i64) } else { Value::Float(*value) };
        context.set_value(name.clone(), value).map_err(|e| e.to_string())?;
    }
    evalexpr::eval_boolean_with_context(expr, &context).map_err(|e| match e {
        evalexpr::EvalexprError::VariableIdentifierNotFound(name) => {
            format!("'{name}' is not a number of this run's outcome; there are: {}", listed(&known))
        }
        other => format!("the expression '{expr}' cannot be worked out: {other}"),
    })
}

/// The outcome's numbers that `expr` names, as `name = value` (to say why it is not true).
pub fn values_in(expr: &str, outcome: &Outcome) -> String {
    if within_limits(expr).is_err() {
        return String::new();
    }
    let Ok(tree) = evalexpr::build_operator_tree(expr) else { return String::new() };
    let known = numbers(outcome);
    let mut names: Vec<&str> = tree.iter_variable_identifiers().collect();
    names.dedup();
    names
        .iter()
        .filter_map(|name| known.iter().find(|(n, _)| n == name).map(|(n, v)| format!("{n} = {v}")))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `sentence` with each `{name}` replaced by that number of the outcome (whole numbers without a decimal point).
pub fn fill(sentence: &str, outcome: &Outcome) -> String {
    numbers(outcome).iter().fold(sentence.to_owned(), |text, (name, value)| {
        let shown = if value.fract() == 0.0 { format!("{value:.0}") } else { format!("{:.2}", value) };
        text.replace(&format!("{{{name}}}"), &shown)
    })
}

/// The `{name}`s in `sentence` that `expr` does not use (a result sentence may only quote the expression's numbers,
/// which are sure to be in the outcome whenever the expression can be worked out).
pub fn unknown_names_in(sentence: &str, expr: &str) -> Vec<String> {
    if within_limits(expr).is_err() {
        return Vec::new();
    }
    let used: Vec<String> = evalexpr::build_operator_tree(expr)
        .map(|tree| tree.iter_variable_identifiers().map(str::to_owned).collect())
        .unwrap_or_default();
    sentence
        .split('{')
        .skip(1)
        .filter_map(|part| part.split_once('}').map(|(name, _)| name.to_owned()))
        .filter(|name| !used.contains(name))
        .collect()
}

/// Whether `expr` is a well-formed true-or-false expression (for checking packs before any run): it is worked out
/// once with every name it uses set to 0.
pub fn parses(expr: &str) -> Result<(), String> {
    within_limits(expr)?;
    let wrong = |e: evalexpr::EvalexprError| format!("'{expr}' is not a true-or-false expression: {e}");
    let tree = evalexpr::build_operator_tree(expr).map_err(wrong)?;
    let mut context = HashMapContext::new();
    context.set_builtin_functions_disabled(true).map_err(wrong)?;
    for name in tree.iter_variable_identifiers() {
        context.set_value(name.to_owned(), Value::Int(0)).map_err(wrong)?;
    }
    tree.eval_boolean_with_context(&context).map(|_| ()).map_err(wrong)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn outcome() -> Outcome {
        Outcome {
            scenario: "sandbox".to_owned(),
            seed: 1,
            sim_secs: 10.0,
            ticks: 1000,
            state_hash: String::new(),
            score: serde_json::json!({ "total": 60, "exit": true, "metrics": { "beat_sync": 0.8 } }),
            events: Vec::new(),
            robots: Vec::new(),
            console: Vec::new(),
            errors: Vec::new(),
        }
    }

    #[test]
    fn expressions_read_the_outcome_by_path() {
        assert_eq!(
            holds("score.total >= 50 && score.exit == 1 && score.metrics.beat_sync > 0.5", &outcome()),
            Ok(true)
        );
        assert_eq!(holds("score.total > 60 || errors > 0", &outcome()), Ok(false));
        let unknown = holds("score.points > 1", &outcome()).unwrap_err();
        assert!(unknown.contains("score.points") && unknown.contains("score.total"), "{unknown}");
        assert!(parses("score.total >=").is_err());
    }

    fn soccer_outcome() -> Outcome {
        use sim_core::events::{Event, RefereeCall};
        use sim_core::outcome::RobotSummary;
        let call = |kind, slot: &str, team: &str| Event {
            t_secs: 1.0,
            kind: EventKind::Referee(RefereeCall {
                kind,
                slot: Some(slot.to_owned()),
                team: Some(team.to_owned()),
                at_cm: [0.0, 0.0],
                explanation: String::new(),
            }),
        };
        let robot = |slot: &str| RobotSummary {
            slot: slot.to_owned(),
            kit: "omni-soccer".to_owned(),
            x_cm: 0.0,
            y_cm: 0.0,
            heading_deg: 0.0,
            distance_travelled_cm: 0.0,
            program: "running".to_owned(),
            on_field: true,
            wall_hits: 0,
        };
        Outcome {
            score: serde_json::json!({ "yellow": 1, "blue": 0 }),
            events: vec![
                call(RefereeRule::OutOfBounds, "yellow1", "yellow"),
                call(RefereeRule::OutOfBounds, "yellow1", "yellow"),
                call(RefereeRule::Goal, "yellow1", "yellow"),
            ],
            robots: vec![robot("yellow1"), robot("blue1")],
            ..outcome()
        }
    }

    /// A rule nobody broke reads 0, for every robot and team; a misspelt rule gets the pattern and the rules.
    #[test]
    fn soccer_calls_count_by_rule_and_robot_or_team() {
        let soccer = soccer_outcome();
        assert_eq!(holds("calls.out_of_bounds.yellow1 == 2 && calls.out_of_bounds.blue1 == 0", &soccer), Ok(true));
        assert_eq!(holds("calls.multiple_defence.yellow1 + calls.pushing.yellow1 == 0", &soccer), Ok(true));
        assert_eq!(holds("calls.goal.yellow == 1 && calls.goal.blue == 0", &soccer), Ok(true));
        let misspelt = holds("calls.offside.yellow1 == 0", &soccer).unwrap_err();
        assert!(misspelt.contains("calls.RULE.SLOT") && misspelt.contains("multiple_defence"), "{misspelt}");
        assert!(!misspelt.contains("calls.goal.blue"), "the calls are listed as one pattern: {misspelt}");
        assert_eq!(values_in("calls.out_of_bounds.yellow1 <= 1", &soccer), "calls.out_of_bounds.yellow1 = 2");
        // Outside soccer there are no calls to count.
        assert!(holds("calls.goal.yellow == 0", &outcome()).is_err());
    }

    /// Issue 20: a teacher's pack with an expression 20 000 brackets deep overflowed a server thread's stack.
    #[test]
    fn deep_or_huge_expressions_are_refused_with_a_message() {
        let huge = format!("{}score.total{} > 1", "(".repeat(20_000), ")".repeat(20_000));
        assert!(parses(&huge).unwrap_err().contains("characters long"));
        let deep = format!("{}score.total{} > 1", "(".repeat(100), ")".repeat(100));
        assert!(parses(&deep).unwrap_err().contains("nests more than 32 deep"));
        assert!(holds(&deep, &outcome()).unwrap_err().contains("nests more than 32 deep"));
        assert!(values_in(&deep, &outcome()).is_empty());
        let nots = format!("{}(score.total > 1)", "!".repeat(500));
        assert!(parses(&nots).unwrap_err().contains("deep"));
        let long = vec!["score.total > 1"; 200].join(" && ");
        assert!(parses(&long).unwrap_err().contains("characters long"));
        // Reasonable nesting still works.
        let fine = format!("{}score.total{} >= 60", "(".repeat(20), ")".repeat(20));
        assert_eq!(holds(&fine, &outcome()), Ok(true));
        assert_eq!(holds("!!(score.total > 50) && -(-score.total) == 60", &outcome()), Ok(true));
    }

    /// Bounded fuzzing: whatever a teacher types, the evaluator answers (true, false or a message), never panics.
    #[test]
    fn random_expressions_never_panic() {
        let pieces = ["(", ")", "!", "-", "score.total", "1", "2.5", "&&", "||", ">=", "==", "+", "*", "/", " ", "x"];
        for expr in crate::fuzz::random_texts(&pieces, 2000, 40, 0x9E37_79B9_7F4A_7C15) {
            let _ = parses(&expr);
            let _ = holds(&expr, &outcome());
        }
    }

    #[test]
    fn result_sentences_quote_the_expressions_numbers() {
        let sentence = "{score.total} points, beat {score.metrics.beat_sync}.";
        assert_eq!(fill(sentence, &outcome()), "60 points, beat 0.80.");
        assert_eq!(
            unknown_names_in(sentence, "score.total > 70 && score.metrics.beat_sync > 0.9"),
            Vec::<String>::new()
        );
        assert_eq!(unknown_names_in("{score.totl} points", "score.total > 70"), vec!["score.totl".to_owned()]);
        // A brace that opens nothing is text.
        assert!(unknown_names_in("a { b", "score.total > 1").is_empty());
    }
}
