//! What a program does, for checking a conversion: two programs are the same program when their statements are
//! the same once parsed, apart from what does not change what they do — the preamble Blockly writes (`x = None`
//! lines, imports), `global` lines, `x += e` for `x = x + e`, and where the function definitions stand.

use ruff_python_ast::comparable::ComparableStmt;
use ruff_python_ast::{Expr, Stmt};
use ruff_text_size::Ranged;

/// A program reduced to what it does: the preamble (imports, `x = None`) aside, `global` lines out, `x += e` as
/// `x = x + e`, function definitions first.
pub(super) struct Normalised {
    /// Each import, compared as text, with where it is.
    pub(super) imports: Vec<(String, usize)>,
    pub(super) body: Vec<Stmt>,
}

pub(super) fn normalised(body: Vec<Stmt>) -> Normalised {
    let mut imports = Vec::new();
    let mut rest = Vec::new();
    let mut preamble = true;
    for stmt in body {
        match &stmt {
            Stmt::Import(_) | Stmt::ImportFrom(_) => {
                imports.push((format!("{:?}", ComparableStmt::from(&stmt)), stmt.range().start().to_usize()));
                continue;
            }
            Stmt::Assign(assign)
                if preamble
                    && matches!(assign.targets.as_slice(), [Expr::Name(_)])
                    && assign.value.is_none_literal_expr() =>
            {
                continue;
            }
            _ => preamble = false,
        }
        rest.push(stmt);
    }
    let mut body = rewrite(rest);
    // Definitions first, each keeping its place among the others (the generator writes them before the code).
    body.sort_by_key(|stmt| !matches!(stmt, Stmt::FunctionDef(_)));
    Normalised { imports, body }
}

/// `x op= e` as `x = x op e`, and no `global` lines, at every depth.
fn rewrite(body: Vec<Stmt>) -> Vec<Stmt> {
    body.into_iter()
        .filter(|stmt| !matches!(stmt, Stmt::Global(_)))
        .map(|stmt| match stmt {
            Stmt::AugAssign(aug) => Stmt::Assign(ruff_python_ast::StmtAssign {
                node_index: aug.node_index.clone(),
                range: aug.range,
                targets: vec![(*aug.target).clone()],
                value: Box::new(Expr::BinOp(ruff_python_ast::ExprBinOp {
                    node_index: aug.node_index,
                    range: aug.range,
                    left: aug.target,
                    op: aug.op,
                    right: aug.value,
                })),
            }),
            Stmt::If(mut stmt) => {
                stmt.body = rewrite(stmt.body.into_iter().collect()).into();
                for clause in &mut stmt.elif_else_clauses {
                    clause.body = rewrite(std::mem::take(&mut clause.body).into_iter().collect()).into();
                }
                Stmt::If(stmt)
            }
            Stmt::While(mut stmt) => {
                stmt.body = rewrite(stmt.body.into_iter().collect()).into();
                Stmt::While(stmt)
            }
            Stmt::For(mut stmt) => {
                stmt.body = rewrite(stmt.body.into_iter().collect()).into();
                Stmt::For(stmt)
            }
            Stmt::FunctionDef(mut stmt) => {
                stmt.body = rewrite(stmt.body.into_iter().collect()).into();
                Stmt::FunctionDef(stmt)
            }
            other => other,
        })
        .collect()
}

/// Where two normalised programs first differ (a byte offset in the first), or `None` when they are the same.
pub(super) fn first_difference(original: &Normalised, again: &Normalised) -> Option<usize> {
    for (i, stmt) in original.body.iter().enumerate() {
        match again.body.get(i) {
            Some(other) if ComparableStmt::from(stmt) == ComparableStmt::from(other) => {}
            _ => return Some(deepest_difference(stmt, again.body.get(i))),
        }
    }
    if again.body.len() != original.body.len() {
        return Some(original.body.last().map_or(0, |s| s.range().start().to_usize()));
    }
    // The generator may import more than the program did (`import math` for a rounding block), never less.
    original.imports.iter().find(|(import, _)| !again.imports.iter().any(|(i, _)| i == import)).map(|(_, at)| *at)
}

/// Inside a compound statement that differs, the first statement of its body that does (a better line to name).
fn deepest_difference(stmt: &Stmt, other: Option<&Stmt>) -> usize {
    let bodies = |s: &Stmt| -> Vec<Vec<Stmt>> {
        match s {
            Stmt::If(i) => {
                std::iter::once(i.body.to_vec()).chain(i.elif_else_clauses.iter().map(|c| c.body.to_vec())).collect()
            }
            Stmt::While(w) => vec![w.body.to_vec()],
            Stmt::For(f) => vec![f.body.to_vec()],
            Stmt::FunctionDef(d) => vec![d.body.to_vec()],
            _ => Vec::new(),
        }
    };
    let at = stmt.range().start().to_usize();
    let Some(other) = other else { return at };
    let (mine, theirs) = (bodies(stmt), bodies(other));
    if mine.len() != theirs.len() {
        return at;
    }
    for (a, b) in mine.iter().zip(&theirs) {
        for (i, inner) in a.iter().enumerate() {
            match b.get(i) {
                Some(x) if ComparableStmt::from(inner) == ComparableStmt::from(x) => {}
                found => return deepest_difference(inner, found),
            }
        }
    }
    at
}

/// The names `body` assigns (at any depth, not in nested functions) and those its `global` lines declare.
pub(super) fn assigned_in(body: &[Stmt]) -> (Vec<String>, Vec<String>) {
    let (mut assigned, mut declared) = (Vec::new(), Vec::new());
    for stmt in body {
        match stmt {
            Stmt::Assign(a) => {
                assigned.extend(a.targets.iter().filter_map(|t| t.as_name_expr()).map(|n| n.id.to_string()))
            }
            Stmt::AugAssign(a) => assigned.extend(a.target.as_name_expr().map(|n| n.id.to_string())),
            Stmt::Global(g) => declared.extend(g.names.iter().map(ToString::to_string)),
            _ => {}
        }
        let inner: Vec<&[Stmt]> = match stmt {
            Stmt::If(i) => {
                std::iter::once(&i.body[..]).chain(i.elif_else_clauses.iter().map(|c| &c.body[..])).collect()
            }
            Stmt::While(w) => vec![&w.body[..]],
            Stmt::For(f) => {
                assigned.extend(f.target.as_name_expr().map(|n| n.id.to_string()));
                vec![&f.body[..]]
            }
            _ => Vec::new(),
        };
        for body in inner {
            let (a, d) = assigned_in(body);
            assigned.extend(a);
            declared.extend(d);
        }
    }
    (assigned, declared)
}

/// Every name used in the program outside the function `except`.
pub(super) fn names_outside(body: &[Stmt], except: &str) -> std::collections::BTreeSet<String> {
    use ruff_python_ast::visitor::{Visitor, walk_expr, walk_stmt};
    struct Names(std::collections::BTreeSet<String>);
    impl<'a> Visitor<'a> for Names {
        fn visit_expr(&mut self, expr: &'a Expr) {
            if let Expr::Name(name) = expr {
                self.0.insert(name.id.to_string());
            }
            walk_expr(self, expr);
        }
        fn visit_stmt(&mut self, stmt: &'a Stmt) {
            if let Stmt::FunctionDef(def) = stmt {
                self.0.extend(def.parameters.args.iter().map(|a| a.parameter.name.to_string()));
            }
            walk_stmt(self, stmt);
        }
    }
    let mut names = Names(std::collections::BTreeSet::new());
    for stmt in body {
        if matches!(stmt, Stmt::FunctionDef(def) if def.name.as_str() == except) {
            continue;
        }
        names.visit_stmt(stmt);
    }
    names.0
}
