//! Reading a student's Python without running it: which constructs it *uses* (a loop that repeats work, an `if`
//! whose branches differ, a function that is called, a parameter the function reads, a variable that is read, a
//! list that is indexed or walked), which functions it calls and how many statements it has — each with the line,
//! using the same parser as the interpreter (ruff's).
//!
//! A construct only counts when it does something: `for i in range(1):`, `while False:`, a `def` nobody calls,
//! `if True:` or an `if` whose two branches are the same, a variable written and never read. That is what makes a
//! `uses` check mean the skill is there rather than that the word is in the file.

use std::collections::{BTreeMap, BTreeSet};

use ruff_python_ast::visitor::{Visitor, walk_expr, walk_stmt};
use ruff_python_ast::{Expr, ExprContext, Stmt};
use ruff_text_size::{Ranged, TextRange};

use crate::check::Construct;

/// What a program contains.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SourceFacts {
    /// The constructs the program really uses, each with the first line it is on.
    pub constructs: BTreeMap<&'static str, u32>,
    /// Constructs that are written but do nothing (an unused `def`, a loop that runs once), with their line: the
    /// grader says why they do not count.
    pub idle: BTreeMap<&'static str, u32>,
    /// Every function called by name, with the first line it is called on.
    pub calls: BTreeMap<String, u32>,
    /// Functions the program defines itself.
    pub defined: Vec<String>,
    /// Statements, counted at every depth (a docstring does not count).
    pub statements: u32,
}

/// A program that does not parse: the line and the parser's words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxProblem {
    /// 1-based line.
    pub line: u32,
    /// What the parser says.
    pub message: String,
}

impl SourceFacts {
    /// Reads `source`.
    pub fn of(source: &str) -> Result<Self, SyntaxProblem> {
        // The parser and this reader recurse once per level: a program nested thousands deep is refused first,
        // as the interpreter refuses it, instead of overflowing the grader's stack.
        if let Some(line) = sim_core::brain::too_deeply_nested(source) {
            return Err(SyntaxProblem { line, message: "the program is nested too deeply".to_owned() });
        }
        let lines = LineIndex::new(source);
        let parsed = ruff_python_parser::parse_module(source).map_err(|e| SyntaxProblem {
            line: lines.line_of(e.location.start().to_usize()),
            message: e.error.to_string(),
        })?;
        let mut reader = Reader { source, lines, found: Found::default(), statements: 0 };
        for stmt in &parsed.syntax().body {
            reader.visit_stmt(stmt);
        }
        Ok(reader.finish())
    }

    /// Whether the program uses `construct`, and on which line first.
    pub fn uses(&self, construct: Construct) -> Option<u32> {
        first_line(&self.constructs, construct)
    }

    /// Where the program writes `construct` without it doing anything (for the grader's explanation).
    pub fn idle(&self, construct: Construct) -> Option<u32> {
        first_line(&self.idle, construct)
    }
}

/// The first line of `construct` in `found` (a `loop` is a `for` or a `while`, whichever comes first).
fn first_line(found: &BTreeMap<&'static str, u32>, construct: Construct) -> Option<u32> {
    match construct {
        Construct::Loop => ["for", "while"].iter().filter_map(|c| found.get(c).copied()).min(),
        other => found.get(other.as_str()).copied(),
    }
}

/// Byte offset → line, in O(log n) per lookup (a 10 MB program has as many lookups as it has names).
/// Line numbers of byte offsets in a source text.
pub(crate) struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(source: &str) -> Self {
        let starts = std::iter::once(0).chain(source.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Self { starts }
    }

    /// The 1-based line `offset` is on.
    pub(crate) fn line_of(&self, offset: usize) -> u32 {
        let line = self.starts.partition_point(|&start| start <= offset);
        u32::try_from(line.max(1)).unwrap_or(u32::MAX)
    }
}

/// A function definition and what it needs to count as used.
struct Definition {
    name: String,
    range: TextRange,
    line: u32,
    parameters: Vec<String>,
    /// A parameter is read in its body.
    reads_parameter: bool,
}

/// A call by name: where, and with how many arguments.
struct CallSite {
    name: String,
    at: usize,
    arguments: usize,
}

/// Raw findings, turned into [`SourceFacts`] once the whole program has been read.
#[derive(Default)]
struct Found {
    definitions: Vec<Definition>,
    calls: Vec<CallSite>,
    /// `(construct, line, does something)` for loops and ifs.
    blocks: Vec<(&'static str, u32, bool)>,
    /// Names written, with the line of the first write.
    written: BTreeMap<String, u32>,
    /// Names read.
    read: BTreeSet<String>,
    /// Names given a list, with the line.
    lists: BTreeMap<String, u32>,
    /// Names indexed (`moves[i]`), walked (`for m in moves`) or measured (`len(moves)`).
    walked: BTreeSet<String>,
    /// A `for` over a list written out (`for m in ["spin", "shake"]`), with its line.
    literal_list_loop: Option<u32>,
}

struct Reader<'s> {
    source: &'s str,
    lines: LineIndex,
    found: Found,
    statements: u32,
}

impl Reader<'_> {
    fn line(&self, offset: usize) -> u32 {
        self.lines.line_of(offset)
    }

    /// The source of `body` with spaces taken out, to compare two branches.
    fn text_of(&self, body: &[Stmt]) -> String {
        let (Some(first), Some(last)) = (body.first(), body.last()) else { return String::new() };
        let text = self.source.get(first.range().start().to_usize()..last.range().end().to_usize()).unwrap_or("");
        text.chars().filter(|c| !c.is_whitespace()).collect()
    }

    fn finish(self) -> SourceFacts {
        let found = self.found;
        let mut facts = SourceFacts { statements: self.statements, ..SourceFacts::default() };
        let mut note = |live: bool, construct: &'static str, line: u32| {
            let map = if live { &mut facts.constructs } else { &mut facts.idle };
            let entry = map.entry(construct).or_insert(line);
            *entry = (*entry).min(line);
        };
        for (construct, line, live) in &found.blocks {
            note(*live, construct, *line);
        }
        for definition in &found.definitions {
            let (start, end) = (definition.range.start().to_usize(), definition.range.end().to_usize());
            let outside = |call: &&CallSite| call.name == definition.name && !(start..end).contains(&call.at);
            let called = found.calls.iter().filter(outside).count() > 0;
            let called_with_argument = found.calls.iter().filter(outside).any(|c| c.arguments > 0);
            note(called, "function", definition.line);
            if !definition.parameters.is_empty() {
                note(called_with_argument && definition.reads_parameter, "parameter", definition.line);
            }
        }
        for (name, line) in &found.written {
            note(found.read.contains(name), "variable", *line);
        }
        for (name, line) in &found.lists {
            note(found.walked.contains(name), "list", *line);
        }
        if let Some(line) = found.literal_list_loop {
            note(true, "list", line);
        }
        facts.defined = found.definitions.iter().map(|d| d.name.clone()).collect();
        for call in &found.calls {
            let line = self.lines.line_of(call.at);
            let entry = facts.calls.entry(call.name.clone()).or_insert(line);
            *entry = (*entry).min(line);
        }
        facts
    }
}

/// Whether `expr` is a constant that Python reads as false (`False`, `0`, `None`, `""`).
fn constant_falsy(expr: &Expr) -> bool {
    match expr {
        Expr::BooleanLiteral(b) => !b.value,
        Expr::NoneLiteral(_) => true,
        Expr::NumberLiteral(n) => matches!(&n.value, ruff_python_ast::Number::Int(i) if i.as_u8() == Some(0)),
        Expr::StringLiteral(s) => s.value.is_empty(),
        _ => false,
    }
}

/// `range(0)`, `range(1)` (or `range(n, n + 1)` written as two equal-ish constants): a loop that cannot repeat.
fn range_of_at_most_one(expr: &Expr) -> bool {
    let Expr::Call(call) = expr else { return false };
    let Expr::Name(name) = call.func.as_ref() else { return false };
    if name.id.as_str() != "range" {
        return false;
    }
    let constant = |e: &Expr| match e {
        Expr::NumberLiteral(n) => match &n.value {
            ruff_python_ast::Number::Int(i) => i.as_i64(),
            _ => None,
        },
        _ => None,
    };
    match call.arguments.args.as_ref() {
        [one] => constant(one).is_some_and(|n| n <= 1),
        [from, to] => matches!((constant(from), constant(to)), (Some(a), Some(b)) if b - a <= 1),
        _ => false,
    }
}

/// Whether `body` calls anything (a loop that calls nothing repeats nothing a robot does).
fn calls_something(body: &[Stmt]) -> bool {
    struct Finder(bool);
    impl<'a> Visitor<'a> for Finder {
        fn visit_expr(&mut self, expr: &'a Expr) {
            if matches!(expr, Expr::Call(_)) {
                self.0 = true;
            }
            walk_expr(self, expr);
        }
    }
    let mut finder = Finder(false);
    for stmt in body {
        finder.visit_stmt(stmt);
    }
    finder.0
}

/// Whether `body` reads any of `names`.
fn reads_any(body: &[Stmt], names: &[String]) -> bool {
    struct Finder<'n>(&'n [String], bool);
    impl<'a> Visitor<'a> for Finder<'_> {
        fn visit_expr(&mut self, expr: &'a Expr) {
            if let Expr::Name(name) = expr
                && matches!(name.ctx, ExprContext::Load)
                && self.0.iter().any(|n| n == name.id.as_str())
            {
                self.1 = true;
            }
            walk_expr(self, expr);
        }
    }
    let mut finder = Finder(names, false);
    for stmt in body {
        finder.visit_stmt(stmt);
    }
    finder.1
}

fn is_list_value(expr: &Expr) -> bool {
    match expr {
        Expr::List(_) | Expr::ListComp(_) => true,
        Expr::Call(call) => matches!(call.func.as_ref(), Expr::Name(n) if n.id.as_str() == "list"),
        Expr::BinOp(op) => is_list_value(&op.left) || is_list_value(&op.right),
        _ => false,
    }
}

impl<'a> Visitor<'a> for Reader<'_> {
    fn visit_stmt(&mut self, stmt: &'a Stmt) {
        let line = self.line(stmt.range().start().to_usize());
        let docstring = matches!(stmt, Stmt::Expr(e) if matches!(e.value.as_ref(), Expr::StringLiteral(_)));
        if !docstring {
            self.statements = self.statements.saturating_add(1);
        }
        match stmt {
            Stmt::For(f) => {
                let live = !range_of_at_most_one(&f.iter) && calls_something(&f.body);
                self.found.blocks.push(("for", line, live));
                match f.iter.as_ref() {
                    Expr::Name(name) => {
                        self.found.walked.insert(name.id.to_string());
                    }
                    Expr::List(list) if list.elts.len() >= 2 => {
                        self.found.literal_list_loop.get_or_insert(line);
                    }
                    _ => {}
                }
            }
            Stmt::While(w) => {
                let live = !constant_falsy(&w.test) && calls_something(&w.body);
                self.found.blocks.push(("while", line, live));
            }
            Stmt::If(i) => {
                let constant = i.test.is_literal_expr();
                let body = self.text_of(&i.body);
                let same = !i.elif_else_clauses.is_empty()
                    && i.elif_else_clauses.iter().all(|clause| self.text_of(&clause.body) == body);
                self.found.blocks.push(("if", line, !constant && !same));
            }
            Stmt::FunctionDef(def) => {
                let parameters: Vec<String> = def.parameters.iter().map(|p| p.name().id.to_string()).collect();
                let reads_parameter = reads_any(&def.body, &parameters);
                self.found.definitions.push(Definition {
                    name: def.name.id.to_string(),
                    range: def.range(),
                    line,
                    parameters,
                    reads_parameter,
                });
            }
            Stmt::Assign(assign) => {
                for target in &assign.targets {
                    if let Expr::Name(name) = target {
                        self.found.written.entry(name.id.to_string()).or_insert(line);
                        if is_list_value(&assign.value) {
                            self.found.lists.entry(name.id.to_string()).or_insert(line);
                        }
                    }
                }
            }
            Stmt::AnnAssign(assign) => {
                if let Expr::Name(name) = assign.target.as_ref() {
                    self.found.written.entry(name.id.to_string()).or_insert(line);
                }
            }
            Stmt::AugAssign(assign) => {
                if let Expr::Name(name) = assign.target.as_ref() {
                    self.found.written.entry(name.id.to_string()).or_insert(line);
                }
            }
            _ => {}
        }
        walk_stmt(self, stmt);
    }

    fn visit_expr(&mut self, expr: &'a Expr) {
        match expr {
            Expr::Call(call) => {
                if let Expr::Name(name) = call.func.as_ref() {
                    let arguments = call.arguments.args.len() + call.arguments.keywords.len();
                    let at = name.range().start().to_usize();
                    self.found.calls.push(CallSite { name: name.id.to_string(), at, arguments });
                    if name.id.as_str() == "len"
                        && let [Expr::Name(list)] = call.arguments.args.as_ref()
                    {
                        self.found.walked.insert(list.id.to_string());
                    }
                }
            }
            Expr::If(i) => {
                let line = self.line(expr.range().start().to_usize());
                self.found.blocks.push(("if", line, !i.test.is_literal_expr()));
            }
            Expr::Named(named) => {
                if let Expr::Name(name) = named.target.as_ref() {
                    let line = self.line(expr.range().start().to_usize());
                    self.found.written.entry(name.id.to_string()).or_insert(line);
                }
            }
            Expr::Subscript(subscript) => {
                if let Expr::Name(name) = subscript.value.as_ref() {
                    self.found.walked.insert(name.id.to_string());
                }
            }
            Expr::Name(name) if matches!(name.ctx, ExprContext::Load) => {
                self.found.read.insert(name.id.to_string());
            }
            _ => {}
        }
        walk_expr(self, expr);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn facts(source: &str) -> SourceFacts {
        SourceFacts::of(source).unwrap()
    }

    /// Bounded fuzzing (issue 20): random programs of brackets, operators, blocks and calls, some thousands deep,
    /// read on a 2 MiB stack (a server thread's): each is read or refused with a line, none overflows.
    #[test]
    fn random_programs_are_read_or_refused_never_overflow() {
        let pieces = [
            "(",
            ")",
            "[",
            "]",
            "-",
            "not ",
            "x",
            "1",
            " + ",
            "\n",
            ":",
            "if x:\n ",
            "for i in range(2):\n  ",
            "def f(a):\n   ",
            "motors(a, 1)",
            "lambda: ",
            "((((((((((",
            "----------",
            "\"s\"",
            "#",
            "    ",
        ];
        let programs = crate::fuzz::random_texts(&pieces, 300, 3000, 0x2545_F491_4F6C_DD1D);
        std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || {
                for program in &programs {
                    if let Err(problem) = SourceFacts::of(program) {
                        assert!(problem.line >= 1, "{problem:?}");
                    }
                }
            })
            .unwrap()
            .join()
            .unwrap();
    }

    #[test]
    fn constructs_and_calls_are_found_with_their_lines() {
        let facts = facts("speed = 50\nfor i in range(4):\n    motors(speed, speed)\n    wait(1000)\n");
        assert_eq!(facts.uses(Construct::Variable), Some(1));
        assert_eq!(facts.uses(Construct::Loop), Some(2));
        assert_eq!(facts.uses(Construct::While), None);
        assert_eq!(facts.calls.get("motors"), Some(&3));
        assert_eq!(facts.calls.get("range"), Some(&2));
        assert_eq!(facts.statements, 4);
    }

    #[test]
    fn a_comment_or_a_string_is_not_a_loop() {
        let facts = facts("# for ever\nprint('while True')\n");
        assert_eq!(facts.uses(Construct::Loop), None);
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let problem = SourceFacts::of("motors(50, 50)\nwhile True\n    wait(10)\n").unwrap_err();
        assert_eq!(problem.line, 2, "{problem:?}");
    }

    #[test]
    fn a_loop_that_cannot_repeat_or_repeats_nothing_does_not_count() {
        for dead in [
            "for i in range(1):\n    motors(50, 50)\n",
            "for i in range(0, 1):\n    motors(50, 50)\n",
            "while False:\n    motors(50, 50)\n",
            "while 0:\n    wait(10)\n",
            "for i in range(4):\n    x = i\n",
        ] {
            let facts = facts(dead);
            assert_eq!(facts.uses(Construct::Loop), None, "{dead}");
            assert_eq!(facts.idle(Construct::Loop), Some(1), "{dead}");
        }
        assert_eq!(facts("while True:\n    wait(10)\n").uses(Construct::While), Some(1));
    }

    #[test]
    fn a_function_counts_only_when_called_and_a_parameter_only_when_read() {
        let unused = facts("def turn(degrees):\n    motors(50, -50)\n    wait(440)\nmotors(50, 50)\n");
        assert_eq!(unused.uses(Construct::Function), None);
        assert_eq!(unused.idle(Construct::Function), Some(1));
        let ignored = facts("def turn(degrees):\n    motors(50, -50)\n    wait(440)\nturn(120)\n");
        assert_eq!(ignored.uses(Construct::Function), Some(1));
        assert_eq!(ignored.uses(Construct::Parameter), None, "the parameter is never read");
        let used = facts("def turn(degrees):\n    wait(degrees * 3.7)\nturn(120)\n");
        assert_eq!(used.uses(Construct::Parameter), Some(1));
        let only_itself = facts("def spin(n):\n    if n > 0:\n        spin(n - 1)\n");
        assert_eq!(only_itself.uses(Construct::Function), None, "calling itself from inside is not a use");
    }

    #[test]
    fn an_if_must_test_something_and_branch_differently() {
        assert_eq!(facts("if True:\n    stop()\n").uses(Construct::If), None);
        let same = "if light(0) < 50:\n    motors(40, 40)\nelse:\n    motors(40,40)\n";
        assert_eq!(facts(same).uses(Construct::If), None);
        let real = "if light(0) < 50:\n    motors(40, 15)\nelse:\n    motors(15, 40)\n";
        assert_eq!(facts(real).uses(Construct::If), Some(1));
    }

    #[test]
    fn a_variable_must_be_read_and_a_list_walked() {
        assert_eq!(facts("target = 1023\nmotors(30, 30)\n").uses(Construct::Variable), None);
        assert_eq!(facts("target = 1023\nwait(target)\n").uses(Construct::Variable), Some(1));
        assert_eq!(facts("moves = [1, 2]\nwait(10)\n").uses(Construct::List), None);
        assert_eq!(facts("moves = [1, 2]\nfor m in moves:\n    wait(m)\n").uses(Construct::List), Some(1));
        assert_eq!(facts("moves = [1, 2]\nwait(moves[0])\n").uses(Construct::List), Some(1));
        assert_eq!(facts("for m in [100, 200]:\n    wait(m)\n").uses(Construct::List), Some(1));
    }

    #[test]
    fn lines_are_found_in_a_long_program_quickly() {
        let source = "wait(1)\n".repeat(200_000);
        let facts = facts(&source);
        assert_eq!(facts.statements, 200_000);
        assert_eq!(facts.calls.get("wait"), Some(&1));
    }
}
