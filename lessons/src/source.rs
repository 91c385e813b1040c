//! Reading a student's Python without running it: which constructs it uses (loops, `if`, functions, variables)
//! and which functions it calls, with the line of each, using the same parser as the interpreter (ruff's).

use std::collections::BTreeMap;

use ruff_python_ast::visitor::{Visitor, walk_expr, walk_stmt};
use ruff_python_ast::{Expr, Stmt};
use ruff_text_size::Ranged;

use crate::check::Construct;

/// What a program contains.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SourceFacts {
    /// The constructs found, each with the first line it is on.
    pub constructs: BTreeMap<&'static str, u32>,
    /// Every function called by name, with the first line it is called on.
    pub calls: BTreeMap<String, u32>,
    /// Functions the program defines itself.
    pub defined: Vec<String>,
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
        let parsed = ruff_python_parser::parse_module(source).map_err(|e| SyntaxProblem {
            line: line_of(source, e.location.start().to_usize()),
            message: e.error.to_string(),
        })?;
        let mut reader = Reader { source, facts: Self::default() };
        for stmt in &parsed.syntax().body {
            reader.visit_stmt(stmt);
        }
        Ok(reader.facts)
    }

    /// Whether the program uses `construct`, and on which line first.
    pub fn uses(&self, construct: Construct) -> Option<u32> {
        match construct {
            Construct::Loop => match (self.constructs.get("for"), self.constructs.get("while")) {
                (Some(a), Some(b)) => Some(*a.min(b)),
                (a, b) => a.or(b).copied(),
            },
            other => self.constructs.get(other.as_str()).copied(),
        }
    }
}

fn line_of(source: &str, offset: usize) -> u32 {
    let upto = source.get(..offset.min(source.len())).unwrap_or(source);
    u32::try_from(upto.matches('\n').count() + 1).unwrap_or(u32::MAX)
}

struct Reader<'s> {
    source: &'s str,
    facts: SourceFacts,
}

impl Reader<'_> {
    fn found(&mut self, construct: &'static str, offset: usize) {
        let line = line_of(self.source, offset);
        self.facts.constructs.entry(construct).or_insert(line);
    }
}

impl<'a> Visitor<'a> for Reader<'_> {
    fn visit_stmt(&mut self, stmt: &'a Stmt) {
        let at = stmt.range().start().to_usize();
        match stmt {
            Stmt::For(_) => self.found("for", at),
            Stmt::While(_) => self.found("while", at),
            Stmt::If(_) => self.found("if", at),
            Stmt::FunctionDef(def) => {
                self.found("function", at);
                self.facts.defined.push(def.name.id.to_string());
            }
            Stmt::Assign(_) | Stmt::AugAssign(_) | Stmt::AnnAssign(_) => self.found("variable", at),
            _ => {}
        }
        walk_stmt(self, stmt);
    }

    fn visit_expr(&mut self, expr: &'a Expr) {
        match expr {
            Expr::Call(call) => {
                if let Expr::Name(name) = call.func.as_ref() {
                    let line = line_of(self.source, name.range().start().to_usize());
                    self.facts.calls.entry(name.id.to_string()).or_insert(line);
                }
            }
            Expr::If(_) => self.found("if", expr.range().start().to_usize()),
            Expr::Named(_) => self.found("variable", expr.range().start().to_usize()),
            _ => {}
        }
        walk_expr(self, expr);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn constructs_and_calls_are_found_with_their_lines() {
        let facts =
            SourceFacts::of("speed = 50\nfor i in range(4):\n    motors(speed, speed)\n    wait(1000)\n").unwrap();
        assert_eq!(facts.uses(Construct::Variable), Some(1));
        assert_eq!(facts.uses(Construct::Loop), Some(2));
        assert_eq!(facts.uses(Construct::While), None);
        assert_eq!(facts.calls.get("motors"), Some(&3));
        assert_eq!(facts.calls.get("range"), Some(&2));
    }

    #[test]
    fn a_comment_or_a_string_is_not_a_loop() {
        let facts = SourceFacts::of("# for ever\nprint('while True')\n").unwrap();
        assert_eq!(facts.uses(Construct::Loop), None);
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let problem = SourceFacts::of("motors(50, 50)\nwhile True\n    wait(10)\n").unwrap_err();
        assert_eq!(problem.line, 2, "{problem:?}");
    }
}
