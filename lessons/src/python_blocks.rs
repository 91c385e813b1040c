//! Python back to blocks: the blocks a student's Python is made of, for the part of Python the block editor covers,
//! so a student who tried the Python tab can go back to blocks without losing their program.
//!
//! Every conversion is checked the other way: the Python the new blocks make ([`crate::blocks::python_of`], the
//! block editor's own generator) must be the student's program again — the same statements once parsed, with the
//! differences that do not change what a program does (`x += 1` is `x = x + 1`; the `x = None` lines, imports and
//! `global` lines Blockly writes; function definitions first). Anything else is refused with the first line that has
//! no block, and the Python is left as it was: a conversion never changes what the robot does.

use std::collections::BTreeMap;

use ruff_python_ast::{BoolOp, CmpOp, Expr, Number, Operator, Stmt, UnaryOp};
use ruff_text_size::Ranged;
use serde::Serialize;
use serde_json::{Value, json};

use crate::source::LineIndex;

mod meaning;

use meaning::{assigned_in, first_difference, names_outside, normalised};

/// Why a program stays in Python: the first line without a block.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct NoBlock {
    /// 1-based line.
    pub line: u32,
    /// That line's text, trimmed.
    pub code: String,
    /// The program does not parse at all (then `code` is the parser's words).
    pub syntax: bool,
}

/// The robot's statements: function, the block, and its inputs in order.
const STATEMENTS: &[(&str, &str, &[&str])] = &[
    ("motors", "robot_motors", &["LEFT", "RIGHT"]),
    ("drive", "robot_drive", &["DIRECTION", "SPEED", "TURN"]),
    ("stop", "robot_stop", &[]),
    ("wait", "robot_wait", &["MS"]),
    ("kick", "robot_kick", &[]),
    ("grab", "robot_grab", &[]),
    ("release", "robot_release", &[]),
    ("sound", "robot_sound", &["FREQ", "MS"]),
    ("send", "robot_send", &["MESSAGE"]),
    ("wait_beats", "robot_wait_beats", &["N"]),
    ("wait_until_beat", "robot_wait_until_beat", &["N"]),
    ("spin", "robot_spin", &["BEATS", "SPEED"]),
    ("arc", "robot_arc", &["BEATS", "SPEED", "TURN"]),
    ("shake", "robot_shake", &["BEATS"]),
    ("print", "text_print", &["TEXT"]),
];

/// The robot's readings without an argument: function and block.
const READINGS: &[(&str, &str)] = &[
    ("time", "robot_time"),
    ("heading", "robot_heading"),
    ("gyro", "robot_gyro"),
    ("tilt", "robot_tilt"),
    ("ball_pulses", "robot_ball_pulses"),
    ("receive", "robot_receive"),
    ("beat", "robot_beat"),
    ("bar", "robot_bar"),
    ("bpm", "robot_bpm"),
];

/// The readings of sensor number `i` (0–9): function and block.
const NUMBERED: &[(&str, &str)] = &[
    ("light", "robot_light"),
    ("color", "robot_color"),
    ("distance", "robot_distance"),
    ("touch", "robot_touch"),
    ("encoder", "robot_encoder"),
];

/// `f() is not None` for these functions: function and block.
const SEEN: &[(&str, &str)] = &[
    ("ball", "robot_ball_seen"),
    ("camera_ball", "robot_camera_ball_seen"),
    ("camera_victim", "robot_camera_victim_seen"),
    ("holding", "robot_holding"),
];

const LED_COLOURS: &[&str] = &["red", "green", "blue", "yellow", "white", "purple", "cyan", "orange", "pink", "off"];

/// The blocks (Blockly's saved workspace JSON) that make `python`, or the first line that has none.
pub fn blocks_of(python: &str) -> Result<Value, NoBlock> {
    if let Some(line) = sim_core::brain::too_deeply_nested(python) {
        return Err(NoBlock { line, code: "the program is nested too deeply".to_owned(), syntax: true });
    }
    let lines = LineIndex::new(python);
    let parsed = ruff_python_parser::parse_module(python).map_err(|e| NoBlock {
        line: lines.line_of(e.location.start().to_usize()),
        code: e.error.to_string(),
        syntax: true,
    })?;
    let written: Vec<Stmt> = parsed.into_syntax().body.into_iter().collect();
    let mut builder =
        Builder { source: python, lines, variables: BTreeMap::new(), procedures: BTreeMap::new(), ids: 0 };
    builder.check_function_locals(&written)?;
    let original = normalised(written);
    builder.declare_procedures(&original.body)?;
    let mut top = Vec::new();
    let (definitions, main): (Vec<&Stmt>, Vec<&Stmt>) =
        original.body.iter().partition(|stmt| matches!(stmt, Stmt::FunctionDef(_)));
    if let Some(stack) = builder.stack(&main.into_iter().cloned().collect::<Vec<_>>())? {
        top.push(stack);
    }
    for definition in definitions {
        if let Stmt::FunctionDef(def) = definition {
            top.push(builder.procedure(def)?);
        }
    }
    // One column, top to bottom, in the program's order (the generator reads top blocks by height).
    for (i, block) in top.iter_mut().enumerate() {
        block["x"] = json!(20);
        block["y"] = json!(20 + 400 * i);
    }
    let variables: Vec<Value> = builder.variables.iter().map(|(name, id)| json!({ "name": name, "id": id })).collect();
    let workspace = json!({ "blocks": { "languageVersion": 0, "blocks": top }, "variables": variables });
    // The check: the blocks make this program again.
    let back = crate::blocks::python_of(&workspace).map_err(|_| builder.no_block_at(0))?;
    let again = ruff_python_parser::parse_module(&back).map_err(|_| builder.no_block_at(0))?;
    let again = normalised(again.into_syntax().body.into_iter().collect());
    if let Some(at) = first_difference(&original, &again) {
        return Err(builder.no_block_at(at));
    }
    Ok(workspace)
}

struct Builder<'s> {
    source: &'s str,
    lines: LineIndex,
    /// Variable name → its id in the workspace.
    variables: BTreeMap<String, String>,
    /// Function name → its parameters and whether it gives a result.
    procedures: BTreeMap<String, (Vec<String>, bool)>,
    ids: u32,
}

type Built = Result<Value, NoBlock>;

impl Builder<'_> {
    fn no_block_at(&self, offset: usize) -> NoBlock {
        let line = self.lines.line_of(offset);
        let code = self.source.lines().nth(line.saturating_sub(1) as usize).unwrap_or_default().trim().to_owned();
        NoBlock { line, code, syntax: false }
    }

    fn no_block(&self, node: &impl Ranged) -> NoBlock {
        self.no_block_at(node.range().start().to_usize())
    }

    fn id(&mut self) -> String {
        self.ids += 1;
        format!("py{}", self.ids)
    }

    fn variable(&mut self, name: &str) -> Value {
        let next = format!("var{}", self.variables.len() + 1);
        json!({ "id": self.variables.entry(name.to_owned()).or_insert(next).clone() })
    }

    fn block(&mut self, kind: &str) -> Value {
        json!({ "type": kind, "id": self.id() })
    }

    /// Every function the program defines, before any call is read (a call may come before its definition).
    fn declare_procedures(&mut self, body: &[Stmt]) -> Result<(), NoBlock> {
        for stmt in body {
            let Stmt::FunctionDef(def) = stmt else { continue };
            let p = &def.parameters;
            if def.is_async
                || !def.decorator_list.is_empty()
                || def.returns.is_some()
                || def.type_params.is_some()
                || !p.posonlyargs.is_empty()
                || !p.kwonlyargs.is_empty()
                || p.vararg.is_some()
                || p.kwarg.is_some()
                || p.args.iter().any(|a| a.default.is_some() || a.parameter.annotation.is_some())
            {
                return Err(self.no_block(stmt));
            }
            let params = p.args.iter().map(|a| a.parameter.name.to_string()).collect();
            let returns = matches!(def.body.last(), Some(Stmt::Return(r)) if r.value.is_some());
            self.procedures.insert(def.name.to_string(), (params, returns));
        }
        Ok(())
    }

    /// Blockly's variables are all global: a name a function assigns without `global` is its own in Python, and
    /// would become the program's — refused when anything outside the function uses it too. (`body` as written:
    /// with its `global` lines.)
    fn check_function_locals(&self, body: &[Stmt]) -> Result<(), NoBlock> {
        for stmt in body {
            let Stmt::FunctionDef(def) = stmt else { continue };
            let params: Vec<String> = def.parameters.args.iter().map(|a| a.parameter.name.to_string()).collect();
            let (assigned, declared) = assigned_in(&def.body);
            let outside = names_outside(body, def.name.as_str());
            if assigned.iter().any(|name| !params.contains(name) && !declared.contains(name) && outside.contains(name))
            {
                return Err(self.no_block(stmt));
            }
        }
        Ok(())
    }

    /// A stack of statement blocks, joined by `next`; `None` for an empty body.
    fn stack(&mut self, body: &[Stmt]) -> Result<Option<Value>, NoBlock> {
        let mut blocks = Vec::new();
        for stmt in body {
            if let Some(block) = self.statement(stmt)? {
                blocks.push(block);
            }
        }
        let mut next: Option<Value> = None;
        while let Some(mut block) = blocks.pop() {
            if let Some(after) = next.take() {
                block["next"] = json!({ "block": after });
            }
            next = Some(block);
        }
        Ok(next)
    }

    fn put_statements(&mut self, block: &mut Value, input: &str, body: &[Stmt]) -> Result<(), NoBlock> {
        if let Some(stack) = self.stack(body)? {
            block["inputs"][input] = json!({ "block": stack });
        }
        Ok(())
    }

    fn put_value(&mut self, block: &mut Value, input: &str, expr: &Expr) -> Result<(), NoBlock> {
        let value = self.value(expr)?;
        // A number typed in a slot is a shadow there, as the toolbox puts it.
        block["inputs"][input] =
            if value["type"] == "math_number" { json!({ "shadow": value }) } else { json!({ "block": value }) };
        Ok(())
    }

    fn statement(&mut self, stmt: &Stmt) -> Result<Option<Value>, NoBlock> {
        let block = match stmt {
            Stmt::Pass(_) => return Ok(None),
            Stmt::Expr(e) => self.call_statement(&e.value).ok_or_else(|| self.no_block(stmt))??,
            Stmt::Assign(assign) => {
                let [Expr::Name(name)] = assign.targets.as_slice() else { return Err(self.no_block(stmt)) };
                // The "change by" block's Python: `x = (x if isinstance(x, (int, float)) else 0) + d`.
                if let Expr::BinOp(sum) = assign.value.as_ref()
                    && sum.op == Operator::Add
                    && let Expr::If(guard) = sum.left.as_ref()
                    && matches!(guard.test.as_ref(), Expr::Call(c) if matches!(c.func.as_ref(), Expr::Name(f) if f.id.as_str() == "isinstance"))
                {
                    let mut block = self.block("math_change");
                    block["fields"] = json!({ "VAR": self.variable(&name.id) });
                    self.put_value(&mut block, "DELTA", &sum.right)?;
                    return Ok(Some(block));
                }
                let mut block = self.block("variables_set");
                block["fields"] = json!({ "VAR": self.variable(&name.id) });
                self.put_value(&mut block, "VALUE", &assign.value)?;
                block
            }
            Stmt::If(i) => {
                // `if c: return x` inside a function is the "if … return" block.
                let mut block = self.block("controls_if");
                self.put_value(&mut block, "IF0", &i.test)?;
                self.put_statements(&mut block, "DO0", &i.body)?;
                let mut elifs = 0;
                let mut has_else = false;
                for clause in &i.elif_else_clauses {
                    match &clause.test {
                        Some(test) => {
                            elifs += 1;
                            self.put_value(&mut block, &format!("IF{elifs}"), test)?;
                            self.put_statements(&mut block, &format!("DO{elifs}"), &clause.body)?;
                        }
                        None => {
                            has_else = true;
                            self.put_statements(&mut block, "ELSE", &clause.body)?;
                        }
                    }
                }
                if elifs > 0 || has_else {
                    let mut state = serde_json::Map::new();
                    if elifs > 0 {
                        state.insert("elseIfCount".to_owned(), json!(elifs));
                    }
                    if has_else {
                        state.insert("hasElse".to_owned(), json!(true));
                    }
                    block["extraState"] = Value::Object(state);
                }
                block
            }
            Stmt::While(w) if w.orelse.is_empty() => {
                if matches!(w.test.as_ref(), Expr::BooleanLiteral(b) if b.value) {
                    let mut block = self.block("robot_forever");
                    self.put_statements(&mut block, "DO", &w.body)?;
                    block
                } else {
                    let mut block = self.block("controls_whileUntil");
                    block["fields"] = json!({ "MODE": "WHILE" });
                    self.put_value(&mut block, "BOOL", &w.test)?;
                    self.put_statements(&mut block, "DO", &w.body)?;
                    block
                }
            }
            Stmt::For(f) if f.orelse.is_empty() && !f.is_async => {
                self.for_range(f).ok_or_else(|| self.no_block(stmt))??
            }
            Stmt::Break(_) => {
                let mut block = self.block("controls_flow_statements");
                block["fields"] = json!({ "FLOW": "BREAK" });
                block
            }
            Stmt::Continue(_) => {
                let mut block = self.block("controls_flow_statements");
                block["fields"] = json!({ "FLOW": "CONTINUE" });
                block
            }
            _ => return Err(self.no_block(stmt)),
        };
        Ok(Some(block))
    }

    /// A call on its own line: a robot statement, `print`, or one of the program's functions.
    fn call_statement(&mut self, expr: &Expr) -> Option<Built> {
        let Expr::Call(call) = expr else { return None };
        let Expr::Name(name) = call.func.as_ref() else { return None };
        if !call.arguments.keywords.is_empty() {
            return None;
        }
        let args = &call.arguments.args;
        if name.id.as_str() == "led" {
            let [Expr::StringLiteral(colour)] = args.as_ref() else { return None };
            let colour = colour.value.to_str();
            if !LED_COLOURS.contains(&colour) {
                return None;
            }
            let mut block = self.block("robot_led");
            block["fields"] = json!({ "COLOR": colour });
            return Some(Ok(block));
        }
        if let Some((_, kind, inputs)) = STATEMENTS.iter().find(|(f, _, _)| *f == name.id.as_str()) {
            if args.len() != inputs.len() {
                return None;
            }
            let mut block = self.block(kind);
            for (input, arg) in inputs.iter().zip(args.iter()) {
                if let Err(problem) = self.put_value(&mut block, input, arg) {
                    return Some(Err(problem));
                }
            }
            return Some(Ok(block));
        }
        self.procedure_call(name.id.as_str(), args, "procedures_callnoreturn")
    }

    fn procedure_call(&mut self, name: &str, args: &[Expr], kind: &str) -> Option<Built> {
        let (params, _) = self.procedures.get(name)?.clone();
        if params.len() != args.len() {
            return None;
        }
        let mut block = self.block(kind);
        block["extraState"] = json!({ "name": name, "params": params });
        for (i, arg) in args.iter().enumerate() {
            if let Err(problem) = self.put_value(&mut block, &format!("ARG{i}"), arg) {
                return Some(Err(problem));
            }
        }
        Some(Ok(block))
    }

    /// `for i in range(…)` with whole-number constants: Blockly's "count with" block.
    fn for_range(&mut self, f: &ruff_python_ast::StmtFor) -> Option<Built> {
        let Expr::Name(var) = f.target.as_ref() else { return None };
        let Expr::Call(call) = f.iter.as_ref() else { return None };
        let Expr::Name(range) = call.func.as_ref() else { return None };
        if range.id.as_str() != "range" || !call.arguments.keywords.is_empty() {
            return None;
        }
        let int = |e: &Expr| match e {
            Expr::NumberLiteral(n) => match &n.value {
                Number::Int(i) => i.as_i64(),
                _ => None,
            },
            Expr::UnaryOp(u) if u.op == UnaryOp::USub => match u.operand.as_ref() {
                Expr::NumberLiteral(n) => match &n.value {
                    Number::Int(i) => i.as_i64().map(|v| -v),
                    _ => None,
                },
                _ => None,
            },
            _ => None,
        };
        let numbers: Option<Vec<i64>> = call.arguments.args.iter().map(int).collect();
        let (from, to, by) = match numbers?.as_slice() {
            [to] => (0, *to, 1),
            [from, to] => (*from, *to, 1),
            [from, to, by] if *by > 0 => (*from, *to, *by),
            _ => return None,
        };
        // `for count in range(n)`: the "repeat n times" block (its counter is `count`, `count2`, …; a program that
        // reads it, or names its own variable so, is told apart by the check afterwards).
        if call.arguments.args.len() == 1 && var.id.as_str().starts_with("count") {
            let mut block = self.block("controls_repeat_ext");
            block["inputs"]["TIMES"] =
                json!({ "shadow": { "type": "math_number", "id": self.id(), "fields": { "NUM": to } } });
            return Some(self.put_statements(&mut block, "DO", &f.body).map(|()| block));
        }
        // range(from, to) stops before `to`; the block counts to its last value.
        if to <= from {
            return None;
        }
        let last = from + (to - 1 - from) / by * by;
        let mut block = self.block("controls_for");
        block["fields"] = json!({ "VAR": self.variable(&var.id) });
        for (input, n) in [("FROM", from), ("TO", last), ("BY", by)] {
            block["inputs"][input] =
                json!({ "shadow": { "type": "math_number", "id": self.id(), "fields": { "NUM": n } } });
        }
        if let Err(problem) = self.put_statements(&mut block, "DO", &f.body) {
            return Some(Err(problem));
        }
        Some(Ok(block))
    }

    fn procedure(&mut self, def: &ruff_python_ast::StmtFunctionDef) -> Built {
        let (params, returns) = self.procedures.get(def.name.as_str()).cloned().unwrap_or_default();
        let mut block = self.block(if returns { "procedures_defreturn" } else { "procedures_defnoreturn" });
        let params: Vec<Value> =
            params.iter().map(|p| json!({ "name": p, "id": self.variable(p)["id"].clone() })).collect();
        block["fields"] = json!({ "NAME": def.name.as_str() });
        if !params.is_empty() {
            block["extraState"] = json!({ "params": params });
        }
        let body: &[Stmt] = if returns { &def.body[..def.body.len() - 1] } else { &def.body };
        self.put_statements(&mut block, "STACK", body)?;
        if returns
            && let Some(Stmt::Return(r)) = def.body.last()
            && let Some(value) = &r.value
        {
            self.put_value(&mut block, "RETURN", value)?;
        }
        Ok(block)
    }

    fn value(&mut self, expr: &Expr) -> Built {
        let fail = |b: &Self| Err(b.no_block(expr));
        match expr {
            Expr::NumberLiteral(n) => match &n.value {
                Number::Int(i) => match i.as_i64() {
                    Some(v) => Ok(self.number(v as f64)),
                    None => fail(self),
                },
                Number::Float(f) if f.is_finite() => Ok(self.number(*f)),
                _ => fail(self),
            },
            Expr::UnaryOp(u) if u.op == UnaryOp::USub && matches!(u.operand.as_ref(), Expr::NumberLiteral(_)) => {
                let mut inner = self.value(&u.operand)?;
                let n = inner["fields"]["NUM"].as_f64().unwrap_or(0.0);
                inner["fields"]["NUM"] = json!(-n);
                Ok(inner)
            }
            Expr::StringLiteral(s) => {
                let mut block = self.block("text");
                block["fields"] = json!({ "TEXT": s.value.to_str() });
                Ok(block)
            }
            Expr::BooleanLiteral(b) => {
                let mut block = self.block("logic_boolean");
                block["fields"] = json!({ "BOOL": if b.value { "TRUE" } else { "FALSE" } });
                Ok(block)
            }
            Expr::Name(name) => {
                let mut block = self.block("variables_get");
                block["fields"] = json!({ "VAR": self.variable(&name.id) });
                Ok(block)
            }
            // `math.asin(x) / math.pi * 180`: the blocks' arc functions give degrees.
            Expr::BinOp(b)
                if b.op == Operator::Mult
                    && matches!(b.right.as_ref(), Expr::NumberLiteral(n) if matches!(n.value, Number::Int(ref i) if i.as_u16() == Some(180)))
                    && matches!(b.left.as_ref(), Expr::BinOp(over) if over.op == Operator::Div && is_math_pi(&over.right)) =>
            {
                let Expr::BinOp(over) = b.left.as_ref() else { return fail(self) };
                let Expr::Call(call) = over.left.as_ref() else { return fail(self) };
                let Expr::Attribute(f) = call.func.as_ref() else { return fail(self) };
                let op = match f.attr.as_str() {
                    "asin" => "ASIN",
                    "acos" => "ACOS",
                    "atan" => "ATAN",
                    _ => return fail(self),
                };
                let ([x], true) = (
                    call.arguments.args.as_ref(),
                    matches!(f.value.as_ref(), Expr::Name(m) if m.id.as_str() == "math"),
                ) else {
                    return fail(self);
                };
                let mut block = self.block("math_single");
                block["fields"] = json!({ "OP": op });
                self.put_value(&mut block, "NUM", x)?;
                Ok(block)
            }
            Expr::BinOp(b) => {
                let op = match b.op {
                    Operator::Add => "ADD",
                    Operator::Sub => "MINUS",
                    Operator::Mult => "MULTIPLY",
                    Operator::Div => "DIVIDE",
                    Operator::Pow => "POWER",
                    Operator::Mod => {
                        let mut block = self.block("math_modulo");
                        self.put_value(&mut block, "DIVIDEND", &b.left)?;
                        self.put_value(&mut block, "DIVISOR", &b.right)?;
                        return Ok(block);
                    }
                    _ => return fail(self),
                };
                let mut block = self.block("math_arithmetic");
                block["fields"] = json!({ "OP": op });
                self.put_value(&mut block, "A", &b.left)?;
                self.put_value(&mut block, "B", &b.right)?;
                Ok(block)
            }
            Expr::UnaryOp(u) => match u.op {
                UnaryOp::Not => {
                    let mut block = self.block("logic_negate");
                    self.put_value(&mut block, "BOOL", &u.operand)?;
                    Ok(block)
                }
                UnaryOp::USub => {
                    let mut block = self.block("math_single");
                    block["fields"] = json!({ "OP": "NEG" });
                    self.put_value(&mut block, "NUM", &u.operand)?;
                    Ok(block)
                }
                _ => fail(self),
            },
            Expr::BoolOp(b) => {
                let op = if b.op == BoolOp::And { "AND" } else { "OR" };
                // `a and b and c` is ((a and b) and c), as the generator writes it back.
                let mut values = b.values.iter();
                let Some(first) = values.next() else { return fail(self) };
                let mut left = self.value(first)?;
                for next in values {
                    let mut block = self.block("logic_operation");
                    block["fields"] = json!({ "OP": op });
                    block["inputs"]["A"] = json!({ "block": left });
                    self.put_value(&mut block, "B", next)?;
                    left = block;
                }
                Ok(left)
            }
            Expr::Compare(c) => self.compare(c).unwrap_or_else(|| fail(self)),
            Expr::Subscript(sub) => self.part_of_reading(sub).map(Ok).unwrap_or_else(|| fail(self)),
            Expr::Call(call) if matches!(call.func.as_ref(), Expr::Attribute(_)) => {
                self.module_call(call).unwrap_or_else(|| fail(self))
            }
            Expr::Call(call) => self.call_value(call).unwrap_or_else(|| fail(self)),
            _ => fail(self),
        }
    }

    /// `(ball() or (0, 0))[0]` and its kin: one part of a reading that may be `None`.
    fn part_of_reading(&mut self, sub: &ruff_python_ast::ExprSubscript) -> Option<Value> {
        let Expr::NumberLiteral(n) = sub.slice.as_ref() else { return None };
        let Number::Int(part) = &n.value else { return None };
        let part = part.as_u8().filter(|p| *p <= 1)?;
        let Expr::BoolOp(or) = sub.value.as_ref() else { return None };
        let [Expr::Call(call), Expr::Tuple(_)] = or.values.as_slice() else { return None };
        let Expr::Name(name) = call.func.as_ref() else { return None };
        let text_arg = || match call.arguments.args.as_ref() {
            [Expr::StringLiteral(s)] => Some(s.value.to_str().to_owned()),
            _ => None,
        };
        let (kind, fields) = match (name.id.as_str(), call.arguments.args.is_empty()) {
            ("ball", true) => (if part == 0 { "robot_ball_direction" } else { "robot_ball_strength" }, json!({})),
            ("camera_ball", true) => ("robot_camera_ball", json!({ "PART": part.to_string() })),
            ("camera_victim", true) => ("robot_camera_victim", json!({ "PART": part.to_string() })),
            ("camera_goal", false) => ("robot_camera_goal", json!({ "GOAL": text_arg()?, "PART": part.to_string() })),
            ("beacon", false) => ("robot_beacon", json!({ "GOAL": text_arg()?, "PART": part.to_string() })),
            ("camera_corner", false) => {
                ("robot_camera_corner", json!({ "CORNER": text_arg()?, "PART": part.to_string() }))
            }
            _ => return None,
        };
        let mut block = self.block(kind);
        if fields.as_object().is_some_and(|f| !f.is_empty()) {
            block["fields"] = fields;
        }
        Some(block)
    }

    /// `math.sqrt(x)` and the other one-number functions of the Maths blocks, and `random.randint(a, b)`.
    fn module_call(&mut self, call: &ruff_python_ast::ExprCall) -> Option<Built> {
        let Expr::Attribute(attribute) = call.func.as_ref() else { return None };
        let Expr::Name(module) = attribute.value.as_ref() else { return None };
        if !call.arguments.keywords.is_empty() {
            return None;
        }
        let args = call.arguments.args.as_ref();
        let (kind, op) = match (module.id.as_str(), attribute.attr.as_str(), args) {
            ("random", "randint", [from, to]) => {
                let mut block = self.block("math_random_int");
                return Some(self.put_value(&mut block, "FROM", from).and_then(|()| {
                    self.put_value(&mut block, "TO", to)?;
                    Ok(block)
                }));
            }
            // `math.sin(x / 180.0 * math.pi)`: the blocks' sine takes degrees.
            ("math", name @ ("sin" | "cos" | "tan"), [Expr::BinOp(times)])
                if times.op == Operator::Mult
                    && is_math_pi(&times.right)
                    && matches!(times.left.as_ref(), Expr::BinOp(over) if over.op == Operator::Div
                        && matches!(over.right.as_ref(), Expr::NumberLiteral(n) if matches!(n.value, Number::Float(f) if f == 180.0))) =>
            {
                let Expr::BinOp(over) = times.left.as_ref() else { return None };
                let mut block = self.block("math_single");
                block["fields"] = json!({ "OP": name.to_uppercase() });
                return Some(self.put_value(&mut block, "NUM", &over.left).map(|()| block));
            }
            ("math", "pow", [Expr::NumberLiteral(ten), x]) if matches!(ten.value, Number::Int(ref i) if i.as_u8() == Some(10)) =>
            {
                let mut block = self.block("math_single");
                block["fields"] = json!({ "OP": "POW10" });
                return Some(self.put_value(&mut block, "NUM", x).map(|()| block));
            }
            ("math", "fabs", [_]) => ("math_single", "ABS"),
            ("math", "sqrt", [_]) => ("math_single", "ROOT"),
            ("math", "log", [_]) => ("math_single", "LN"),
            ("math", "log10", [_]) => ("math_single", "LOG10"),
            ("math", "exp", [_]) => ("math_single", "EXP"),
            ("math", "ceil", [_]) => ("math_round", "ROUNDUP"),
            ("math", "floor", [_]) => ("math_round", "ROUNDDOWN"),
            _ => return None,
        };
        let mut block = self.block(kind);
        block["fields"] = json!({ "OP": op });
        Some(self.put_value(&mut block, "NUM", &args[0]).map(|()| block))
    }

    fn number(&mut self, n: f64) -> Value {
        let mut block = self.block("math_number");
        block["fields"] = json!({ "NUM": n });
        block
    }

    fn compare(&mut self, c: &ruff_python_ast::ExprCompare) -> Option<Built> {
        let ([op], [left, right]) = (c.ops.as_ref(), c.operands.as_ref()) else { return None };
        // `ball() is not None` and its kin.
        if *op == CmpOp::IsNot && right.is_none_literal_expr() {
            let Expr::Call(call) = left else { return None };
            let Expr::Name(name) = call.func.as_ref() else { return None };
            let seen_goal = match name.id.as_str() {
                "camera_goal" => Some("robot_camera_goal_seen"),
                "beacon" => Some("robot_beacon_seen"),
                _ => None,
            };
            if let Some(kind) = seen_goal {
                let [Expr::StringLiteral(goal)] = call.arguments.args.as_ref() else { return None };
                let goal = goal.value.to_str();
                if !["yellow", "blue"].contains(&goal) {
                    return None;
                }
                let mut block = self.block(kind);
                block["fields"] = json!({ "GOAL": goal });
                return Some(Ok(block));
            }
            if !call.arguments.args.is_empty() {
                return None;
            }
            let (_, kind) = SEEN.iter().find(|(f, _)| *f == name.id.as_str())?;
            return Some(Ok(self.block(kind)));
        }
        let op = match op {
            CmpOp::Eq => "EQ",
            CmpOp::NotEq => "NEQ",
            CmpOp::Lt => "LT",
            CmpOp::LtE => "LTE",
            CmpOp::Gt => "GT",
            CmpOp::GtE => "GTE",
            _ => return None,
        };
        let mut block = self.block("logic_compare");
        block["fields"] = json!({ "OP": op });
        if let Err(problem) = self.put_value(&mut block, "A", left) {
            return Some(Err(problem));
        }
        if let Err(problem) = self.put_value(&mut block, "B", right) {
            return Some(Err(problem));
        }
        Some(Ok(block))
    }

    fn call_value(&mut self, call: &ruff_python_ast::ExprCall) -> Option<Built> {
        let Expr::Name(name) = call.func.as_ref() else { return None };
        if !call.arguments.keywords.is_empty() {
            return None;
        }
        let args = call.arguments.args.as_ref();
        let function = name.id.as_str();
        if let Some((_, kind)) = READINGS.iter().find(|(f, _)| *f == function) {
            return args.is_empty().then(|| Ok(self.block(kind)));
        }
        if let Some((_, kind)) = NUMBERED.iter().find(|(f, _)| *f == function) {
            let [Expr::NumberLiteral(n)] = args else { return None };
            let Number::Int(i) = &n.value else { return None };
            let i = i.as_u8().filter(|i| *i <= 9)?;
            let mut block = self.block(kind);
            block["fields"] = json!({ "I": i });
            return Some(Ok(block));
        }
        match (function, args) {
            ("round", [x]) => {
                let mut block = self.block("math_round");
                block["fields"] = json!({ "OP": "ROUND" });
                Some(self.put_value(&mut block, "NUM", x).map(|()| block))
            }
            ("str", [x]) => {
                let mut block = self.block("text_join");
                block["extraState"] = json!({ "itemCount": 1 });
                Some(self.put_value(&mut block, "ADD0", x).map(|()| block))
            }
            ("len", [x]) => {
                let mut block = self.block("text_length");
                Some(self.put_value(&mut block, "VALUE", x).map(|()| block))
            }
            ("min", [inner, high]) => {
                let Expr::Call(max) = inner else { return None };
                let Expr::Name(max_name) = max.func.as_ref() else { return None };
                let [x, low] = max.arguments.args.as_ref() else { return None };
                if max_name.id.as_str() != "max" || !max.arguments.keywords.is_empty() {
                    return None;
                }
                let mut block = self.block("math_constrain");
                for (input, e) in [("VALUE", x), ("LOW", low), ("HIGH", high)] {
                    if let Err(problem) = self.put_value(&mut block, input, e) {
                        return Some(Err(problem));
                    }
                }
                Some(Ok(block))
            }
            _ => self.procedure_call(function, args, "procedures_callreturn"),
        }
    }
}

/// `math.pi`.
fn is_math_pi(expr: &Expr) -> bool {
    matches!(expr, Expr::Attribute(a) if a.attr.as_str() == "pi" && matches!(a.value.as_ref(), Expr::Name(m) if m.id.as_str() == "math"))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn same_meaning(a: &str, b: &str) -> bool {
        let parse =
            |t: &str| normalised(ruff_python_parser::parse_module(t).unwrap().into_syntax().body.into_iter().collect());
        let (a, b) = (parse(a), parse(b));
        first_difference(&a, &b).is_none() && first_difference(&b, &a).is_none()
    }

    fn round_trip(python: &str) -> String {
        let blocks = blocks_of(python).unwrap_or_else(|e| panic!("{python}\nno block: {e:?}"));
        crate::blocks::python_of(&blocks).unwrap()
    }

    #[test]
    fn a_first_program_becomes_its_blocks() {
        let back = round_trip("motors(50, 50)\nwait(1000)\nstop()\n");
        assert_eq!(back, "motors(50, 50)\nwait(1000)\nstop()\n");
    }

    #[test]
    fn a_line_follower_with_variables_if_else_and_a_forever_loop() {
        let python = concat!(
            "speed = 40\n",
            "while True:\n",
            "    if light(0) < 50:\n",
            "        motors(speed, 10)\n",
            "    elif color(1) == \"green\":\n",
            "        stop()\n",
            "    else:\n",
            "        motors(10, speed)\n",
            "    wait(10)\n",
        );
        let back = round_trip(python);
        assert!(back.contains("while True:"), "{back}");
        assert!(same_meaning(&back, python), "{back}");
    }

    #[test]
    fn counting_with_plus_equals_loops_functions_and_readings() {
        let python = concat!(
            "lines = 0\n",
            "def turn(angle):\n",
            "    motors(-30, 30)\n",
            "    wait(angle * 5)\n",
            "    stop()\n",
            "for i in range(4):\n",
            "    drive(0, 50, 0)\n",
            "    lines += 1\n",
            "    turn(90)\n",
            "print(lines)\n",
            "if ball() is not None and distance(2) > 10:\n",
            "    kick()\n",
        );
        round_trip(python);
    }

    #[test]
    fn a_function_with_a_result_and_constrain_and_round() {
        round_trip(
            "def clamp(x):\n    y = min(max(x, -100), 100)\n    return round(y)\nmotors(clamp(heading() * 2), 50)\n",
        );
    }

    #[test]
    fn soccer_readings_change_by_and_the_maths_functions() {
        round_trip(concat!(
            "import math\n",
            "import random\n",
            "n = 0\n",
            "n = (n if isinstance(n, (int, float)) else 0) + 2\n",
            "if camera_goal(\"yellow\") is not None and (ball() or (0, 0))[0] > 10:\n",
            "    drive((camera_goal(\"blue\") or (0, 0))[1], math.sqrt(n), math.floor(random.randint(1, 6)))\n",
            "    print(str(math.sin(heading() / 180.0 * math.pi)) + str(math.atan(n) / math.pi * 180))\n",
        ));
    }

    #[test]
    fn the_first_line_without_a_block_is_named() {
        for (python, line, code) in [
            ("motors(50, 50)\nx = [1, 2, 3]\n", 2, "x = [1, 2, 3]"),
            (
                "while True:\n    motors(50, 50)\n    try:\n        kick()\n    except Exception:\n        pass\n",
                3,
                "try:",
            ),
            ("for i in range(n):\n    stop()\n", 1, "for i in range(n):"),
            ("led(\"rainbow\")\n", 1, "led(\"rainbow\")"),
            ("motors(50, 50, 50)\n", 1, "motors(50, 50, 50)"),
            ("import time\nmotors(1, 2)\n", 1, "import time"),
            ("x = 1\nx *= 2.0\n", 2, "x *= 2.0"),
            ("print(light(12))\n", 1, "print(light(12))"),
            ("def f(a=1):\n    stop()\n", 1, "def f(a=1):"),
            // A function's own `i` would become the loop's `i` in blocks.
            ("def f():\n    i = 5\n    wait(i)\nfor i in range(3):\n    f()\n", 1, "def f():"),
        ] {
            let problem = blocks_of(python).unwrap_err();
            assert_eq!((problem.line, problem.code.as_str(), problem.syntax), (line, code, false), "{python}");
        }
    }

    #[test]
    fn a_program_that_does_not_parse_says_where() {
        let problem = blocks_of("motors(50, 50\nwait(10)\n").unwrap_err();
        assert!(problem.syntax);
        assert!(problem.line >= 1);
        let deep = format!("x = {}1{}\n", "(".repeat(5000), ")".repeat(5000));
        assert!(blocks_of(&deep).unwrap_err().syntax);
    }

    #[test]
    fn every_block_program_of_the_packs_comes_back_from_its_python() {
        let mut checked = 0;
        for pack in crate::builtin_packs() {
            for lesson in &pack.lessons {
                for blocks in [lesson.starter.blocks.as_ref(), lesson.solution.blocks.as_ref()].into_iter().flatten() {
                    let python = crate::blocks::python_of(blocks).unwrap();
                    let again =
                        blocks_of(&python).unwrap_or_else(|e| panic!("{}#{}: {e:?}\n{python}", pack.id, lesson.id));
                    let back = crate::blocks::python_of(&again).unwrap();
                    assert!(same_meaning(&back, &python), "{}#{}:\n{python}\n---\n{back}", pack.id, lesson.id);
                    checked += 1;
                }
            }
        }
        assert!(checked >= 5, "only {checked} block programs in the packs");
    }

    /// Hostile or half-typed input never panics, and whatever becomes blocks makes the same program again.
    #[test]
    fn random_programs_either_stay_python_or_become_blocks_that_make_the_same_program() {
        let pieces = [
            "motors(",
            "50",
            ", ",
            ")",
            "\n",
            "while True:\n",
            "    ",
            "if ",
            "light(0)",
            " < ",
            ":",
            "x",
            " = ",
            " += 1",
            "wait(10)",
            "def f(a):\n",
            "return a",
            "for i in range(3):\n",
            "print(",
            "'hi'",
            " and ",
            "not ",
            "-",
            "1.5",
            "else:\n",
            "elif ",
            "break\n",
            "f(x)",
            "global x\n",
            "ball() is not None",
            " * ",
            "stop()\n",
            "(",
            "distance(2)",
            " == ",
            "color(1)",
            "\"green\"",
            "pass\n",
            "led('red')\n",
        ];
        let mut converted = 0;
        for text in crate::fuzz::random_texts(&pieces, 8000, 40, 0x9E37_79B9_7F4A_7C15) {
            let Ok(blocks) = blocks_of(&text) else { continue };
            let back = crate::blocks::python_of(&blocks).unwrap();
            assert!(same_meaning(&back, &text), "{text:?} became\n{back}");
            converted += 1;
        }
        assert!(converted > 40, "only {converted} random programs became blocks");
    }
}
