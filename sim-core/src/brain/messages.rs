//! Friendly, student-readable explanations of program errors, with the line and a hint.

use monty_types::{ExcType, MontyException};

use super::ProgramFailure;
use super::python::PythonLimits;
use crate::api::FUNCTIONS;
use crate::events::ErrorCode;

/// A limit the host enforces itself (as opposed to an ordinary Python error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fault {
    /// Too many instructions without a robot API call.
    NoRobotCall,
    /// Too many instructions for the robot time that passed, over the whole run.
    TooMuchComputing,
    /// Too much `print` output.
    TooMuchOutput,
}

impl Fault {
    /// The exception raised inside the program when the limit is hit.
    pub(crate) fn exception(self) -> MontyException {
        match self {
            Self::NoRobotCall => MontyException::new(
                ExcType::TimeoutError,
                Some("the program ran too long without calling a robot function".to_owned()),
            ),
            Self::TooMuchComputing => MontyException::new(
                ExcType::TimeoutError,
                Some("the program computes too much for the robot time that passes".to_owned()),
            ),
            Self::TooMuchOutput => {
                MontyException::new(ExcType::MemoryError, Some("the program printed too much".to_owned()))
            }
        }
    }
}

/// The line of the innermost frame of the traceback that is in the student's program (not in the `prelude` lines
/// of helpers put before it), counted in the program.
fn line_of(exc: &MontyException, prelude: u32) -> Option<u32> {
    exc.traceback().iter().rev().map(|frame| frame.start.line).find(|line| *line > prelude).map(|line| line - prelude)
}

/// `detail` with every `line N` counted in the program instead of the program with its helpers.
fn program_lines(detail: &str, prelude: u32) -> String {
    if prelude == 0 {
        return detail.to_owned();
    }
    let mut out = String::with_capacity(detail.len());
    let mut rest = detail;
    while let Some(at) = rest.find("line ") {
        let (before, after) = rest.split_at(at + 5);
        out.push_str(before);
        let digits: String = after.chars().take_while(char::is_ascii_digit).collect();
        match digits.parse::<u32>() {
            Ok(n) if n > prelude => out.push_str(&(n - prelude).to_string()),
            Ok(_) => out.push_str(&format!("{digits} (a dance-move helper)")),
            Err(_) => {}
        }
        rest = &after[digits.len()..];
    }
    out.push_str(rest);
    out
}

fn at_line(line: Option<u32>) -> String {
    line.map_or_else(String::new, |l| format!("Line {l}: "))
}

/// Turns an interpreter exception (and any host fault) into a friendly failure.
pub(crate) fn failure_from_exception(
    exc: &MontyException,
    fault: Option<Fault>,
    limits: &PythonLimits,
    prelude: u32,
) -> ProgramFailure {
    let line = line_of(exc, prelude).or_else(|| syntax_line(exc).map(|l| l.saturating_sub(prelude)));
    let detail = program_lines(&exc.to_string(), prelude);
    let raw = exc.message().unwrap_or_default().to_owned();
    let (code, text) = match (fault, exc.exc_type()) {
        // The whole run's time backstop (see `PythonLimits::total_wall_backstop`).
        (None, ExcType::TimeoutError) if raw.starts_with("feed time limit") => (
            ErrorCode::ComputingTime,
            format!(
                "your program computed for more than {} s in all, so the robot stopped: some of its steps do a lot \
                 of work at once (a list of a million numbers, sorting a long list) every time round. Hint: make \
                 lists once before the loop, and keep them short.",
                limits.total_wall_backstop.as_secs()
            ),
        ),
        // One stretch's time backstop: steps too heavy for the count of them to stop the program first.
        (None, ExcType::TimeoutError) => (
            ErrorCode::ComputingTime,
            format!(
                "your program computed for more than {} s without calling a robot function, so the robot froze: \
                 some of its steps do a lot of work at once (a list of a million numbers, sorting a long list). \
                 Hint: make lists once, keep them short, and add wait() inside your loop.",
                limits.wall_backstop.as_secs()
            ),
        ),
        (Some(Fault::NoRobotCall), _) => (
            ErrorCode::NoRobotCall,
            format!(
                "your program ran for a long time (over {} million steps) without calling a robot function, so the robot froze. \
                 Hint: add wait() inside your loop, for example wait(10), or check that the loop can end.",
                u64::from(limits.checkpoints_per_call) * 255 / 1_000_000
            ),
        ),
        (Some(Fault::TooMuchComputing), _) => (
            ErrorCode::TooMuchComputing,
            format!(
                "your program computes too long between robot calls: over the run it may do about {} million steps \
                 per second of robot time, and it did more, so the robot stopped. Hint: wait() in your loop, and do \
                 heavy sums once before the loop instead of every time round.",
                u64::from(limits.checkpoints_per_robot_second) * 255 / 1_000_000
            ),
        ),
        (Some(Fault::TooMuchOutput), _) => (
            ErrorCode::TooMuchOutput,
            format!(
                "your program printed more than {} KB, which is too much to show. \
                 Hint: print less often, for example only when a value changes, or add wait() to your loop.",
                limits.max_output_bytes / 1024
            ),
        ),
        (None, ExcType::SyntaxError) => (
            ErrorCode::Syntax,
            format!(
                "Python cannot understand this line ({raw}). \
                 Hint: check for a missing ':' at the end of if/while/for/def lines, a missing bracket or quote, or wrong indentation."
            ),
        ),
        (None, ExcType::NameError | ExcType::UnboundLocalError) => {
            let name = quoted_name(&raw);
            let suggestion = name
                .as_deref()
                .and_then(closest_api_name)
                .map_or_else(String::new, |s| format!(" Did you mean {s}()?"));
            (
                ErrorCode::UnknownName,
                format!(
                    "'{}' is not a robot function or a variable your program has set yet.{suggestion} \
                     Hint: check the spelling (Python cares about capital letters), and set variables before you use them.",
                    name.unwrap_or(raw)
                ),
            )
        }
        (None, ExcType::TypeError) if raw.contains("'module' object is not callable") => (
            ErrorCode::WrongType,
            format!(
                "{raw}. Hint: an import with the same name as a robot function (like `import time`) hides that function; \
                 write `import time as clock` instead."
            ),
        ),
        (None, ExcType::TypeError) => (ErrorCode::WrongType, format!("{raw}.")),
        (None, ExcType::ValueError) => (ErrorCode::BadValue, format!("{raw}.")),
        (None, ExcType::RecursionError) => (
            ErrorCode::Recursion,
            format!(
                "a function called itself too many times (more than {} deep). \
                 Hint: make sure it has a case where it stops calling itself.",
                limits.max_recursion_depth
            ),
        ),
        (None, ExcType::MemoryError) => (
            ErrorCode::Memory,
            format!(
                "your program used too much memory (more than {} MB). Hint: is a list or text growing forever?",
                limits.max_memory_bytes / (1024 * 1024)
            ),
        ),
        (None, ExcType::ZeroDivisionError) => (
            ErrorCode::Runtime,
            "you divided by zero. Hint: check the value before dividing, for example with if x != 0:".to_owned(),
        ),
        (None, ExcType::NotImplementedError) => (ErrorCode::Unsupported, format!("{raw}.")),
        (None, ExcType::RuntimeError) if FUNCTIONS.iter().any(|f| raw.starts_with(&format!("{}(", f.name))) => {
            (ErrorCode::MissingHardware, raw.clone())
        }
        (None, other) => (ErrorCode::Runtime, format!("{other}: {raw}")),
    };
    ProgramFailure { line, code, message: format!("{}{text}", at_line(line)), detail }
}

/// Syntax errors may carry their position only in the message text.
fn syntax_line(exc: &MontyException) -> Option<u32> {
    let text = exc.to_string();
    let after = text.split("line ").nth(1)?;
    after.chars().take_while(char::is_ascii_digit).collect::<String>().parse().ok()
}

/// The first `'quoted'` word of a message.
fn quoted_name(message: &str) -> Option<String> {
    let start = message.find('\'')? + 1;
    let len = message[start..].find('\'')?;
    Some(message[start..start + len].to_owned())
}

/// The robot function closest in spelling to `name`, if it is close.
fn closest_api_name(name: &str) -> Option<&'static str> {
    let lower = name.to_lowercase();
    FUNCTIONS
        .iter()
        .map(|f| (edit_distance(&lower, f.name), f.name))
        .filter(|(d, candidate)| *d <= 2.max(candidate.len() / 3) && *d > 0 || (*d == 0 && name != *candidate))
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n)
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != *cb);
            current.push((previous[j] + cost).min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_robot_functions() {
        assert_eq!(closest_api_name("moters"), Some("motors"));
        assert_eq!(closest_api_name("Light"), Some("light"));
        assert_eq!(closest_api_name("banana_split"), None);
    }
}
