//! The Python a Blockly workspace makes, generated in Rust: the same text as the page's block editor (Blockly's
//! Python generator and the robot blocks of `web/src-js/blocks.js`), so the grader never has to trust the Python
//! handed in next to the blocks. A hand-in whose Python is not what its blocks make (edited outside the block
//! editor) is refused, and block counts come from the blocks themselves. `web/tests/lesson-blocks.test.mjs`
//! compares this generator with Blockly's on every block program of the packs and on random workspaces.
//!
//! Only the blocks of the page's toolbox are known; a workspace with any other block, or with a field value no
//! dropdown offers, is refused (so a forged file cannot smuggle code into the generated program).

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

/// Blockly's operator precedence classes for Python (`generators/python/python_generator.ts`).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
struct Order(f64);

impl Order {
    const ATOMIC: Self = Self(0.0);
    const MEMBER: Self = Self(2.1);
    const FUNCTION_CALL: Self = Self(2.2);
    const EXPONENTIATION: Self = Self(3.0);
    const UNARY_SIGN: Self = Self(4.0);
    const MULTIPLICATIVE: Self = Self(5.0);
    const ADDITIVE: Self = Self(6.0);
    const RELATIONAL: Self = Self(11.0);
    const LOGICAL_NOT: Self = Self(12.0);
    const LOGICAL_AND: Self = Self(13.0);
    const LOGICAL_OR: Self = Self(14.0);
    const NONE: Self = Self(99.0);

    /// Pairs (outer, inner) that need no parentheses although their classes say so.
    fn overrides(outer: Self, inner: Self) -> bool {
        [
            (Self::FUNCTION_CALL, Self::MEMBER),
            (Self::FUNCTION_CALL, Self::FUNCTION_CALL),
            (Self::MEMBER, Self::MEMBER),
            (Self::MEMBER, Self::FUNCTION_CALL),
            (Self::LOGICAL_NOT, Self::LOGICAL_NOT),
            (Self::LOGICAL_AND, Self::LOGICAL_AND),
            (Self::LOGICAL_OR, Self::LOGICAL_OR),
        ]
        .contains(&(outer, inner))
    }
}

/// Python's words and built-in names, which Blockly never gives a variable or function (it adds a number).
const RESERVED: &str = "False,None,True,and,as,assert,break,class,continue,def,del,elif,else,except,exec,finally,for,\
from,global,if,import,in,is,lambda,nonlocal,not,or,pass,print,raise,return,try,while,with,yield,NotImplemented,\
Ellipsis,__debug__,quit,exit,copyright,license,credits,ArithmeticError,AssertionError,AttributeError,BaseException,\
BlockingIOError,BrokenPipeError,BufferError,BytesWarning,ChildProcessError,ConnectionAbortedError,ConnectionError,\
ConnectionRefusedError,ConnectionResetError,DeprecationWarning,EOFError,Ellipsis,EnvironmentError,Exception,\
FileExistsError,FileNotFoundError,FloatingPointError,FutureWarning,GeneratorExit,IOError,ImportError,ImportWarning,\
IndentationError,IndexError,InterruptedError,IsADirectoryError,KeyError,KeyboardInterrupt,LookupError,MemoryError,\
ModuleNotFoundError,NameError,NotADirectoryError,NotImplemented,NotImplementedError,OSError,OverflowError,\
PendingDeprecationWarning,PermissionError,ProcessLookupError,RecursionError,ReferenceError,ResourceWarning,\
RuntimeError,RuntimeWarning,StandardError,StopAsyncIteration,StopIteration,SyntaxError,SyntaxWarning,SystemError,\
SystemExit,TabError,TimeoutError,TypeError,UnboundLocalError,UnicodeDecodeError,UnicodeEncodeError,UnicodeError,\
UnicodeTranslateError,UnicodeWarning,UserWarning,ValueError,Warning,ZeroDivisionError,_,__build_class__,__debug__,\
__doc__,__import__,__loader__,__name__,__package__,__spec__,abs,all,any,apply,ascii,basestring,bin,bool,buffer,\
bytearray,bytes,callable,chr,classmethod,cmp,coerce,compile,complex,copyright,credits,delattr,dict,dir,divmod,\
enumerate,eval,exec,execfile,exit,file,filter,float,format,frozenset,getattr,globals,hasattr,hash,help,hex,id,input,\
int,intern,isinstance,issubclass,iter,len,license,list,locals,long,map,max,memoryview,min,next,object,oct,open,ord,\
pow,print,property,quit,range,raw_input,reduce,reload,repr,reversed,round,set,setattr,slice,sorted,staticmethod,str,\
sum,super,tuple,type,unichr,unicode,vars,xrange,zip";

const INDENT: &str = "  ";
const LED_COLOURS: &[&str] = &["red", "green", "blue", "yellow", "white", "purple", "cyan", "orange", "pink", "off"];
const FLOOR_COLOURS: &[&str] = &["black", "white", "green", "silver", "red", "blue", "yellow", "other"];

/// What is wrong with a workspace, in words for the student.
pub type BlocksProblem = String;

/// The Python the blocks of `workspace` (Blockly's saved JSON) make, exactly as the block editor writes it.
pub fn python_of(workspace: &Value) -> Result<String, BlocksProblem> {
    let mut generator = Generator::new(workspace)?;
    let mut top: Vec<&Value> = workspace["blocks"]["blocks"].as_array().map(|b| b.iter().collect()).unwrap_or_default();
    // Blockly's getTopBlocks(true): by height, leaning 3° so a row reads left to right.
    // sin(3°), Blockly's Workspace.SCAN_ANGLE.
    let lean = 0.052_335_956_242_943_835;
    let key = |b: &Value| b["y"].as_f64().unwrap_or(0.0) + lean * b["x"].as_f64().unwrap_or(0.0);
    top.sort_by(|a, b| key(a).total_cmp(&key(b)));
    let mut parts = Vec::new();
    for block in top {
        let code = match generator.block(block, 0)? {
            Code::Statement(code) => code,
            Code::Value(code, _) => format!("{code}\n"),
        };
        if !code.is_empty() {
            parts.push(code);
        }
    }
    Ok(generator.finish(&parts.join("\n")))
}

/// Blocks in a workspace: every block object (with a `type` and an `id`), not counting the shadow blocks that
/// hold a number or text in an input (the student sees them as part of the block).
pub fn count(value: &Value) -> u32 {
    match value {
        Value::Object(map) => {
            let own = u32::from(map.contains_key("type") && map.contains_key("id"));
            own.saturating_add(
                map.iter().filter(|(key, _)| *key != "shadow").map(|(_, v)| count(v)).fold(0, u32::saturating_add),
            )
        }
        Value::Array(items) => items.iter().map(count).fold(0, u32::saturating_add),
        _ => 0,
    }
}

/// Whether two programs are the same program: the same statements and expressions once parsed (spacing,
/// parentheses, comments and blank lines aside; the order of the `name = None` lines and imports Blockly puts
/// first, and of the names in a `global`, does not matter). `None` when one does not parse.
pub fn same_program(a: &str, b: &str) -> Option<bool> {
    use ruff_python_ast::comparable::ComparableStmt;
    use ruff_python_ast::{Expr, Stmt};
    // Nested too deeply to parse safely: not a program the generator made (and not one to compare).
    let parse = |text: &str| {
        if sim_core::brain::too_deeply_nested(text).is_some() {
            return None;
        }
        ruff_python_parser::parse_module(text).ok().map(|p| p.into_syntax().body)
    };
    let (mut a, mut b): (Vec<Stmt>, Vec<Stmt>) = (parse(a)?.into_iter().collect(), parse(b)?.into_iter().collect());
    // The preamble: leading `x = None` lines and imports, compared as sets.
    let preamble = |body: &mut Vec<Stmt>| {
        let length = body
            .iter()
            .take_while(|stmt| match stmt {
                Stmt::Import(_) | Stmt::ImportFrom(_) => true,
                Stmt::Assign(assign) => {
                    matches!(assign.targets.as_slice(), [Expr::Name(_)]) && assign.value.is_none_literal_expr()
                }
                _ => false,
            })
            .count();
        body.drain(..length).collect::<Vec<Stmt>>()
    };
    let sort_globals = |body: &mut [Stmt]| {
        for stmt in body.iter_mut() {
            if let Stmt::FunctionDef(def) = stmt {
                for inner in &mut def.body {
                    if let Stmt::Global(global) = inner {
                        global.names.sort_by(|x, y| x.id.cmp(&y.id));
                    }
                }
            }
        }
    };
    let (first_a, first_b) = (preamble(&mut a), preamble(&mut b));
    sort_globals(&mut a);
    sort_globals(&mut b);
    let set = |stmts: &[Stmt]| {
        let mut all: Vec<String> = stmts.iter().map(|s| format!("{:?}", ComparableStmt::from(s))).collect();
        all.sort();
        all.dedup();
        all
    };
    let same_body =
        a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| ComparableStmt::from(x) == ComparableStmt::from(y));
    Some(set(&first_a) == set(&first_b) && same_body)
}

enum Code {
    Statement(String),
    Value(String, Order),
}

/// Blockly's `Names`: a safe, distinct Python name for each variable and function.
#[derive(Default)]
struct Names {
    /// `(kind, name as the student wrote it)` → Python name.
    given: BTreeMap<(u8, String), String>,
    taken: BTreeSet<String>,
    reserved: BTreeSet<&'static str>,
}

const VARIABLE: u8 = 0;
const PROCEDURE: u8 = 1;

impl Names {
    fn new() -> Self {
        Self { reserved: RESERVED.split(',').collect(), ..Self::default() }
    }

    /// Blockly's `safeName`: spaces to `_`, then URI-encoded, then every non-word character to `_`.
    fn safe(name: &str) -> String {
        if name.is_empty() {
            return "unnamed".to_owned();
        }
        let mut out = String::new();
        for c in name.replace(' ', "_").chars() {
            if c.is_ascii_alphanumeric() || "-_.!~*'()".contains(c) || ";,/?:@&=+$#".contains(c) {
                out.push(if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' });
            } else {
                let mut bytes = [0; 4];
                for byte in c.encode_utf8(&mut bytes).bytes() {
                    out.push_str(&format!("_{byte:02X}"));
                }
            }
        }
        if out.starts_with(|c: char| c.is_ascii_digit()) {
            out.insert_str(0, "my_");
        }
        out
    }

    fn free(&self, candidate: &str) -> bool {
        !self.taken.contains(candidate) && !self.reserved.contains(candidate)
    }

    fn numbered(&self, base: &str) -> String {
        if self.free(base) {
            return base.to_owned();
        }
        (2..).map(|i| format!("{base}{i}")).find(|n| self.free(n)).unwrap_or_default()
    }

    /// The name for `name` of `kind`, the same every time it is asked for.
    fn get(&mut self, kind: u8, name: &str) -> String {
        let key = (kind, name.to_lowercase());
        if let Some(given) = self.given.get(&key) {
            return given.clone();
        }
        let chosen = self.numbered(&Self::safe(name));
        self.taken.insert(chosen.clone());
        self.given.insert(key, chosen.clone());
        chosen
    }

    /// A new name never given before (a loop's counter).
    fn distinct(&mut self, name: &str) -> String {
        let chosen = self.numbered(&Self::safe(name));
        self.taken.insert(chosen.clone());
        chosen
    }
}

struct Generator {
    names: Names,
    /// Variable id → name.
    variables: BTreeMap<String, String>,
    /// Names of the variables the blocks use, in Blockly's order.
    used: Vec<String>,
    /// `(key, code)` in the order first provided.
    definitions: Vec<(String, String)>,
    /// Procedure name → the Python name of each parameter.
    procedures: BTreeMap<String, Vec<String>>,
    /// Helper functions provided, by the name Blockly asks for.
    helpers: BTreeMap<String, String>,
}

/// How deep blocks may nest (a forged file cannot overflow the grader's stack).
const MAX_DEPTH: usize = 200;

impl Generator {
    fn new(workspace: &Value) -> Result<Self, BlocksProblem> {
        let mut variables = BTreeMap::new();
        for variable in workspace["variables"].as_array().into_iter().flatten() {
            let (Some(id), Some(name)) = (variable["id"].as_str(), variable["name"].as_str()) else { continue };
            variables.insert(id.to_owned(), name.to_owned());
        }
        let names = Names::new();
        let mut generator = Self {
            names,
            variables,
            used: Vec::new(),
            definitions: Vec::new(),
            procedures: BTreeMap::new(),
            helpers: BTreeMap::new(),
        };
        // Procedures are known before any block is generated (a call may come before its definition).
        let mut all = Vec::new();
        for block in workspace["blocks"]["blocks"].as_array().into_iter().flatten() {
            collect(block, &mut all, 0)?;
        }
        // Blockly's allUsedVarModels: every variable a block refers to, the blocks taken breadth first from the
        // top blocks (getAllBlocks(false)).
        let mut breadth: Vec<&Value> =
            workspace["blocks"]["blocks"].as_array().map(|b| b.iter().collect()).unwrap_or_default();
        let mut at = 0;
        while at < breadth.len() {
            let block = breadth[at];
            at += 1;
            breadth.extend(
                inputs_in_order(block)
                    .into_iter()
                    .filter_map(|input| input.get("block").or_else(|| input.get("shadow"))),
            );
            breadth.extend(block["next"].get("block"));
        }
        let mut used = Vec::new();
        for block in &breadth {
            if let Some(id) = block["fields"]["VAR"]["id"].as_str()
                && let Some(name) = generator.variables.get(id)
                && !used.contains(name)
            {
                used.push(name.clone());
            }
            for param in block["extraState"]["params"].as_array().into_iter().flatten() {
                if let Some(name) = param["name"].as_str().filter(|_| param["id"].is_string())
                    && !used.iter().any(|u| u == name)
                {
                    used.push(name.to_owned());
                }
            }
        }
        generator.used = used;
        // Blockly's populateVariables, then populateProcedures.
        for name in generator.used.clone() {
            generator.names.get(VARIABLE, &name);
        }
        // Blockly's allProcedures: those without a result, then those with one, each by name.
        let mut definitions: Vec<&&Value> =
            all.iter().filter(|b| matches!(kind(b), "procedures_defnoreturn" | "procedures_defreturn")).collect();
        definitions.sort_by_key(|b| {
            (kind(b) == "procedures_defreturn", b["fields"]["NAME"].as_str().unwrap_or_default().to_lowercase())
        });
        for block in definitions {
            {
                let name = block["fields"]["NAME"].as_str().unwrap_or_default().to_owned();
                generator.names.get(PROCEDURE, &name);
                let params = block["extraState"]["params"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|p| p["name"].as_str())
                    .map(|p| generator.names.get(VARIABLE, p))
                    .collect();
                generator.procedures.insert(name, params);
            }
        }
        let declarations: Vec<String> = generator
            .used
            .clone()
            .iter()
            .map(|name| format!("{} = None", generator.names.get(VARIABLE, name)))
            .collect();
        generator.definitions.push(("variables".to_owned(), declarations.join("\n")));
        Ok(generator)
    }

    /// Blockly's `PythonGenerator.finish` and the clean-up of `workspaceToCode`.
    fn finish(&self, code: &str) -> String {
        let is_import = |d: &str| d.starts_with("import ") || (d.starts_with("from ") && d.contains(" import "));
        let imports: Vec<&str> = self.definitions.iter().map(|(_, d)| d.as_str()).filter(|d| is_import(d)).collect();
        let others: Vec<&str> = self.definitions.iter().map(|(_, d)| d.as_str()).filter(|d| !is_import(d)).collect();
        let mut all = format!("{}\n\n{}", imports.join("\n"), others.join("\n\n"));
        while all.contains("\n\n\n") {
            all = all.replace("\n\n\n", "\n\n");
        }
        let mut text = format!("{}\n\n\n{code}", all.trim_end_matches('\n'));
        // /^\s+\n/ → '': the leading blank run, up to its last newline.
        let lead = text.len() - text.trim_start().len();
        if let Some(newline) = text[..lead].rfind('\n') {
            text.replace_range(..=newline, "");
        }
        // /\n\s+$/ → '\n'.
        let body_end = text.trim_end().len();
        if let Some(newline) = text[body_end..].find('\n')
            && text.len() > body_end + newline + 1
        {
            text.replace_range(body_end + newline.., "\n");
        }
        // /[ \t]+\n/g → '\n'.
        text.lines().map(|line| line.trim_end_matches([' ', '\t'])).collect::<Vec<_>>().join("\n")
            + if text.ends_with('\n') { "\n" } else { "" }
    }

    fn provide(&mut self, key: &str, code: String) {
        if !self.definitions.iter().any(|(k, _)| k == key) {
            self.definitions.push((key.to_owned(), code));
        }
    }

    fn variable(&mut self, block: &Value) -> Result<String, BlocksProblem> {
        let id = block["fields"]["VAR"]["id"].as_str().ok_or("a variable block names no variable")?;
        let name = self.variables.get(id).cloned().ok_or("a variable block names a variable the workspace lacks")?;
        Ok(self.names.get(VARIABLE, &name))
    }

    /// Code for `block` and the blocks after it (a stack is walked in a loop: only nesting goes deeper).
    fn block(&mut self, block: &Value, depth: usize) -> Result<Code, BlocksProblem> {
        if depth > MAX_DEPTH {
            return Err(format!("the blocks nest more than {MAX_DEPTH} deep"));
        }
        let mut code = String::new();
        let mut current = Some(block);
        let mut first = true;
        while let Some(block) = current {
            let disabled = block["enabled"] == Value::Bool(false)
                || block["disabledReasons"].as_array().is_some_and(|reasons| !reasons.is_empty());
            match if disabled { Code::Statement(String::new()) } else { self.one(block, depth)? } {
                Code::Value(value, order) if first => return Ok(Code::Value(value, order)),
                Code::Value(..) => return Err("a value block is joined under a statement".to_owned()),
                Code::Statement(more) => code.push_str(&more),
            }
            first = false;
            current = block["next"].get("block");
        }
        Ok(Code::Statement(code))
    }

    /// The block in input `name`: the block put there, else its shadow.
    fn input<'v>(block: &'v Value, name: &str) -> Option<&'v Value> {
        let input = block["inputs"].get(name)?;
        input.get("block").or_else(|| input.get("shadow"))
    }

    fn value(&mut self, block: &Value, name: &str, outer: Order, depth: usize) -> Result<String, BlocksProblem> {
        let Some(inner) = Self::input(block, name) else { return Ok(String::new()) };
        match self.block(inner, depth + 1)? {
            Code::Value(code, order) => {
                if code.is_empty() {
                    return Ok(code);
                }
                let (outer_class, inner_class) = (outer.0.floor(), order.0.floor());
                let needed = outer_class <= inner_class
                    && !(outer_class == inner_class && (outer_class == 0.0 || outer_class == 99.0))
                    && !Order::overrides(outer, order);
                Ok(if needed { format!("({code})") } else { code })
            }
            Code::Statement(code) if code.is_empty() => Ok(code),
            Code::Statement(_) => Err(format!("a statement block is plugged into the input {name}")),
        }
    }

    fn value_or(
        &mut self,
        block: &Value,
        name: &str,
        outer: Order,
        fallback: &str,
        depth: usize,
    ) -> Result<String, BlocksProblem> {
        let code = self.value(block, name, outer, depth)?;
        Ok(if code.is_empty() { fallback.to_owned() } else { code })
    }

    fn statements(&mut self, block: &Value, name: &str, depth: usize) -> Result<String, BlocksProblem> {
        let Some(inner) = Self::input(block, name) else { return Ok(String::new()) };
        match self.block(inner, depth + 1)? {
            Code::Statement(code) => Ok(indent(&code)),
            Code::Value(..) => Err(format!("a value block is put where statements go ({name})")),
        }
    }

    fn field<'v>(block: &'v Value, name: &str) -> &'v Value {
        &block["fields"][name]
    }

    /// A dropdown field's value, which must be one of `options`.
    fn choice(block: &Value, name: &str, options: &[&str]) -> Result<String, BlocksProblem> {
        let value = match Self::field(block, name) {
            Value::String(s) => s.clone(),
            Value::Number(n) => n.to_string(),
            _ => String::new(),
        };
        if options.contains(&value.as_str()) {
            Ok(value)
        } else {
            Err(format!("the field {name} of a {} block is '{value}', which it does not offer", kind(block)))
        }
    }

    /// A sensor-number field (0–9).
    fn index(block: &Value) -> Result<String, BlocksProblem> {
        match Self::field(block, "I").as_f64() {
            Some(i) if (0.0..=9.0).contains(&i) && i.fract() == 0.0 => Ok(format!("{}", i as u32)),
            _ => Err(format!("the sensor number of a {} block is not 0 to 9", kind(block))),
        }
    }

    fn one(&mut self, block: &Value, depth: usize) -> Result<Code, BlocksProblem> {
        let d = depth;
        let statement = |s: String| Ok(Code::Statement(s));
        let value = |s: String, o: Order| Ok(Code::Value(s, o));
        let none = Order::NONE;
        match kind(block) {
            // The robot blocks (web/src-js/blocks.js).
            "robot_forever" => {
                let body = self.statements(block, "DO", d)?;
                let body = if body.is_empty() { format!("{INDENT}wait(10)\n") } else { body };
                statement(format!("while True:\n{body}"))
            }
            "robot_motors" => {
                let (l, r) =
                    (self.value_or(block, "LEFT", none, "0", d)?, self.value_or(block, "RIGHT", none, "0", d)?);
                statement(format!("motors({l}, {r})\n"))
            }
            "robot_drive" => {
                let dir = self.value_or(block, "DIRECTION", none, "0", d)?;
                let speed = self.value_or(block, "SPEED", none, "0", d)?;
                let turn = self.value_or(block, "TURN", none, "0", d)?;
                statement(format!("drive({dir}, {speed}, {turn})\n"))
            }
            "robot_stop" => statement("stop()\n".to_owned()),
            "robot_wait" => statement(format!("wait({})\n", self.value_or(block, "MS", none, "10", d)?)),
            "robot_kick" => statement("kick()\n".to_owned()),
            "robot_grab" => statement("grab()\n".to_owned()),
            "robot_release" => statement("release()\n".to_owned()),
            "robot_led" => statement(format!("led(\"{}\")\n", Self::choice(block, "COLOR", LED_COLOURS)?)),
            "robot_sound" => {
                let freq = self.value_or(block, "FREQ", none, "440", d)?;
                let ms = self.value_or(block, "MS", none, "200", d)?;
                statement(format!("sound({freq}, {ms})\n"))
            }
            "robot_send" => statement(format!("send({})\n", self.value_or(block, "MESSAGE", none, "0", d)?)),
            "robot_wait_beats" => statement(format!("wait_beats({})\n", self.value_or(block, "N", none, "1", d)?)),
            "robot_wait_until_beat" => {
                statement(format!("wait_until_beat({})\n", self.value_or(block, "N", none, "1", d)?))
            }
            "robot_spin" => {
                let beats = self.value_or(block, "BEATS", none, "2", d)?;
                let speed = self.value_or(block, "SPEED", none, "50", d)?;
                statement(format!("spin({beats}, {speed})\n"))
            }
            "robot_arc" => {
                let beats = self.value_or(block, "BEATS", none, "2", d)?;
                let speed = self.value_or(block, "SPEED", none, "40", d)?;
                let turn = self.value_or(block, "TURN", none, "20", d)?;
                statement(format!("arc({beats}, {speed}, {turn})\n"))
            }
            "robot_shake" => statement(format!("shake({})\n", self.value_or(block, "BEATS", none, "1", d)?)),
            "robot_time" => value("time()".to_owned(), Order::FUNCTION_CALL),
            "robot_light" => value(format!("light({})", Self::index(block)?), Order::FUNCTION_CALL),
            "robot_color" => value(format!("color({})", Self::index(block)?), Order::FUNCTION_CALL),
            "robot_color_is" => value(
                format!("color({}) == \"{}\"", Self::index(block)?, Self::choice(block, "COLOR", FLOOR_COLOURS)?),
                Order::RELATIONAL,
            ),
            "robot_distance" => value(format!("distance({})", Self::index(block)?), Order::FUNCTION_CALL),
            "robot_touch" => value(format!("touch({})", Self::index(block)?), Order::FUNCTION_CALL),
            "robot_encoder" => value(format!("encoder({})", Self::index(block)?), Order::FUNCTION_CALL),
            "robot_heading" => value("heading()".to_owned(), Order::FUNCTION_CALL),
            "robot_gyro" => value("gyro()".to_owned(), Order::FUNCTION_CALL),
            "robot_tilt" => value("tilt()".to_owned(), Order::FUNCTION_CALL),
            "robot_ball_pulses" => value("ball_pulses()".to_owned(), Order::FUNCTION_CALL),
            "robot_receive" => value("receive()".to_owned(), Order::FUNCTION_CALL),
            "robot_beat" => value("beat()".to_owned(), Order::FUNCTION_CALL),
            "robot_bar" => value("bar()".to_owned(), Order::FUNCTION_CALL),
            "robot_bpm" => value("bpm()".to_owned(), Order::FUNCTION_CALL),
            "robot_ball_seen" => value("ball() is not None".to_owned(), Order::RELATIONAL),
            "robot_camera_ball_seen" => value("camera_ball() is not None".to_owned(), Order::RELATIONAL),
            "robot_camera_victim_seen" => value("camera_victim() is not None".to_owned(), Order::RELATIONAL),
            "robot_holding" => value("holding() is not None".to_owned(), Order::RELATIONAL),
            "robot_ball_direction" => value("(ball() or (0, 0))[0]".to_owned(), Order::MEMBER),
            "robot_ball_strength" => value("(ball() or (0, 0))[1]".to_owned(), Order::MEMBER),
            "robot_camera_ball" => value(
                format!("(camera_ball() or (0, 0))[{}]", Self::choice(block, "PART", &["0", "1"])?),
                Order::MEMBER,
            ),
            "robot_camera_goal_seen" => value(
                format!("camera_goal(\"{}\") is not None", Self::choice(block, "GOAL", &["yellow", "blue"])?),
                Order::RELATIONAL,
            ),
            "robot_camera_goal" => value(
                format!(
                    "(camera_goal(\"{}\") or (0, 0))[{}]",
                    Self::choice(block, "GOAL", &["yellow", "blue"])?,
                    Self::choice(block, "PART", &["0", "1"])?
                ),
                Order::MEMBER,
            ),
            "robot_beacon_seen" => value(
                format!("beacon(\"{}\") is not None", Self::choice(block, "GOAL", &["yellow", "blue"])?),
                Order::RELATIONAL,
            ),
            "robot_beacon" => value(
                format!(
                    "(beacon(\"{}\") or (0, 0))[{}]",
                    Self::choice(block, "GOAL", &["yellow", "blue"])?,
                    Self::choice(block, "PART", &["0", "1"])?
                ),
                Order::MEMBER,
            ),
            "robot_camera_victim" => value(
                format!("(camera_victim() or (0, 0, \"\"))[{}]", Self::choice(block, "PART", &["0", "1"])?),
                Order::MEMBER,
            ),
            "robot_camera_corner" => value(
                format!(
                    "(camera_corner(\"{}\") or (0, 0))[{}]",
                    Self::choice(block, "CORNER", &["green", "red"])?,
                    Self::choice(block, "PART", &["0", "1"])?
                ),
                Order::MEMBER,
            ),
            // Blockly's own blocks (generators/python/*.ts).
            "controls_if" => {
                let elifs = block["extraState"]["elseIfCount"].as_u64().unwrap_or(0);
                let mut code = String::new();
                for n in 0..=elifs {
                    let test = self.value_or(block, &format!("IF{n}"), none, "False", d)?;
                    let body = self.statements(block, &format!("DO{n}"), d)?;
                    let body = if body.is_empty() { format!("{INDENT}pass\n") } else { body };
                    code.push_str(&format!("{}{test}:\n{body}", if n == 0 { "if " } else { "elif " }));
                }
                if block["extraState"]["hasElse"] == Value::Bool(true) {
                    let body = self.statements(block, "ELSE", d)?;
                    let body = if body.is_empty() { format!("{INDENT}pass\n") } else { body };
                    code.push_str(&format!("else:\n{body}"));
                }
                statement(code)
            }
            "logic_compare" => {
                let op = match Self::choice(block, "OP", &["EQ", "NEQ", "LT", "LTE", "GT", "GTE"])?.as_str() {
                    "EQ" => "==",
                    "NEQ" => "!=",
                    "LT" => "<",
                    "LTE" => "<=",
                    "GT" => ">",
                    _ => ">=",
                };
                let a = self.value_or(block, "A", Order::RELATIONAL, "0", d)?;
                let b = self.value_or(block, "B", Order::RELATIONAL, "0", d)?;
                value(format!("{a} {op} {b}"), Order::RELATIONAL)
            }
            "logic_operation" => {
                let and = Self::choice(block, "OP", &["AND", "OR"])? == "AND";
                let (word, order) = if and { ("and", Order::LOGICAL_AND) } else { ("or", Order::LOGICAL_OR) };
                let mut a = self.value(block, "A", order, d)?;
                let mut b = self.value(block, "B", order, d)?;
                if a.is_empty() && b.is_empty() {
                    a = "False".to_owned();
                    b = "False".to_owned();
                } else {
                    let default = if and { "True" } else { "False" };
                    if a.is_empty() {
                        a = default.to_owned();
                    }
                    if b.is_empty() {
                        b = default.to_owned();
                    }
                }
                value(format!("{a} {word} {b}"), order)
            }
            "logic_negate" => value(
                format!("not {}", self.value_or(block, "BOOL", Order::LOGICAL_NOT, "True", d)?),
                Order::LOGICAL_NOT,
            ),
            "logic_boolean" => {
                let truth = Self::choice(block, "BOOL", &["TRUE", "FALSE"])? == "TRUE";
                value(if truth { "True" } else { "False" }.to_owned(), Order::ATOMIC)
            }
            "controls_repeat_ext" => {
                let times = self.value_or(block, "TIMES", none, "0", d)?;
                let repeats = match times.parse::<f64>() {
                    Ok(n) if n.is_finite() => format!("{}", n.trunc() as i64),
                    _ => format!("int({times})"),
                };
                let body = self.statements(block, "DO", d)?;
                let body = if body.is_empty() { format!("{INDENT}pass\n") } else { body };
                let counter = self.names.distinct("count");
                statement(format!("for {counter} in range({repeats}):\n{body}"))
            }
            "controls_whileUntil" => {
                let until = Self::choice(block, "MODE", &["WHILE", "UNTIL"])? == "UNTIL";
                let outer = if until { Order::LOGICAL_NOT } else { none };
                let mut test = self.value_or(block, "BOOL", outer, "False", d)?;
                let body = self.statements(block, "DO", d)?;
                let body = if body.is_empty() { format!("{INDENT}pass\n") } else { body };
                if until {
                    test = format!("not {test}");
                }
                statement(format!("while {test}:\n{body}"))
            }
            "controls_for" => self.controls_for(block, d),
            "controls_flow_statements" => {
                let flow = Self::choice(block, "FLOW", &["BREAK", "CONTINUE"])?;
                statement(if flow == "BREAK" { "break\n" } else { "continue\n" }.to_owned())
            }
            "math_number" => {
                let number = match Self::field(block, "NUM") {
                    Value::Number(n) => n.as_f64(),
                    Value::String(s) => s.trim().parse::<f64>().ok(),
                    _ => None,
                };
                let number = number.filter(|n| n.is_finite()).ok_or("a number block does not hold a number")?;
                value(js_number(number), if number < 0.0 { Order::UNARY_SIGN } else { Order::ATOMIC })
            }
            "math_arithmetic" => {
                let (op, order) =
                    match Self::choice(block, "OP", &["ADD", "MINUS", "MULTIPLY", "DIVIDE", "POWER"])?.as_str() {
                        "ADD" => (" + ", Order::ADDITIVE),
                        "MINUS" => (" - ", Order::ADDITIVE),
                        "MULTIPLY" => (" * ", Order::MULTIPLICATIVE),
                        "DIVIDE" => (" / ", Order::MULTIPLICATIVE),
                        _ => (" ** ", Order::EXPONENTIATION),
                    };
                let a = self.value_or(block, "A", order, "0", d)?;
                let b = self.value_or(block, "B", order, "0", d)?;
                value(format!("{a}{op}{b}"), order)
            }
            "math_single" | "math_round" => self.math_single(block, d),
            "math_modulo" => {
                let a = self.value_or(block, "DIVIDEND", Order::MULTIPLICATIVE, "0", d)?;
                let b = self.value_or(block, "DIVISOR", Order::MULTIPLICATIVE, "0", d)?;
                value(format!("{a} % {b}"), Order::MULTIPLICATIVE)
            }
            "math_constrain" => {
                let x = self.value_or(block, "VALUE", none, "0", d)?;
                let low = self.value_or(block, "LOW", none, "0", d)?;
                let high = self.value_or(block, "HIGH", none, "float('inf')", d)?;
                value(format!("min(max({x}, {low}), {high})"), Order::FUNCTION_CALL)
            }
            "math_random_int" => {
                self.provide("import_random", "import random".to_owned());
                let from = self.value_or(block, "FROM", none, "0", d)?;
                let to = self.value_or(block, "TO", none, "0", d)?;
                value(format!("random.randint({from}, {to})"), Order::FUNCTION_CALL)
            }
            "text" => value(quote(Self::field(block, "TEXT").as_str().unwrap_or_default()), Order::ATOMIC),
            "text_join" => self.text_join(block, d),
            "text_length" => {
                value(format!("len({})", self.value_or(block, "VALUE", none, "''", d)?), Order::FUNCTION_CALL)
            }
            "text_print" => statement(format!("print({})\n", self.value_or(block, "TEXT", none, "''", d)?)),
            "variables_get" => value(self.variable(block)?, Order::ATOMIC),
            "variables_set" => {
                let x = self.value_or(block, "VALUE", none, "0", d)?;
                statement(format!("{} = {x}\n", self.variable(block)?))
            }
            // The page's own "change by" (web/src-js/blocks.js): Blockly's imports `numbers`, which the robot lacks.
            "math_change" => {
                let delta = self.value_or(block, "DELTA", Order::ADDITIVE, "0", d)?;
                let name = self.variable(block)?;
                statement(format!("{name} = ({name} if isinstance({name}, (int, float)) else 0) + {delta}\n"))
            }
            "procedures_defnoreturn" | "procedures_defreturn" => self.procedure(block, d),
            "procedures_callnoreturn" => match self.call(block, d)? {
                Code::Value(code, _) => statement(format!("{code}\n")),
                other => Ok(other),
            },
            "procedures_callreturn" => self.call(block, d),
            "procedures_ifreturn" => {
                let test = self.value_or(block, "CONDITION", none, "False", d)?;
                let mut code = format!("if {test}:\n");
                if block["extraState"]["hasReturnValue"] == Value::Bool(false) {
                    code.push_str(&format!("{INDENT}return\n"));
                } else {
                    let result = self.value_or(block, "VALUE", none, "None", d)?;
                    code.push_str(&format!("{INDENT}return {result}\n"));
                }
                statement(code)
            }
            other => Err(format!("the block '{other}' is not one the block editor offers")),
        }
    }

    fn math_single(&mut self, block: &Value, d: usize) -> Result<Code, BlocksProblem> {
        let op = Self::choice(
            block,
            "OP",
            &[
                "NEG",
                "ABS",
                "ROOT",
                "LN",
                "LOG10",
                "EXP",
                "POW10",
                "ROUND",
                "ROUNDUP",
                "ROUNDDOWN",
                "SIN",
                "COS",
                "TAN",
                "ASIN",
                "ACOS",
                "ATAN",
            ],
        )?;
        if op == "NEG" {
            let x = self.value_or(block, "NUM", Order::UNARY_SIGN, "0", d)?;
            return Ok(Code::Value(format!("-{x}"), Order::UNARY_SIGN));
        }
        self.provide("import_math", "import math".to_owned());
        let outer = if ["SIN", "COS", "TAN"].contains(&op.as_str()) { Order::MULTIPLICATIVE } else { Order::NONE };
        let x = self.value_or(block, "NUM", outer, "0", d)?;
        let call = match op.as_str() {
            "ABS" => format!("math.fabs({x})"),
            "ROOT" => format!("math.sqrt({x})"),
            "LN" => format!("math.log({x})"),
            "LOG10" => format!("math.log10({x})"),
            "EXP" => format!("math.exp({x})"),
            "POW10" => format!("math.pow(10,{x})"),
            "ROUND" => format!("round({x})"),
            "ROUNDUP" => format!("math.ceil({x})"),
            "ROUNDDOWN" => format!("math.floor({x})"),
            "SIN" => format!("math.sin({x} / 180.0 * math.pi)"),
            "COS" => format!("math.cos({x} / 180.0 * math.pi)"),
            "TAN" => format!("math.tan({x} / 180.0 * math.pi)"),
            "ASIN" => return Ok(Code::Value(format!("math.asin({x}) / math.pi * 180"), Order::MULTIPLICATIVE)),
            "ACOS" => return Ok(Code::Value(format!("math.acos({x}) / math.pi * 180"), Order::MULTIPLICATIVE)),
            _ => return Ok(Code::Value(format!("math.atan({x}) / math.pi * 180"), Order::MULTIPLICATIVE)),
        };
        Ok(Code::Value(call, Order::FUNCTION_CALL))
    }

    fn text_join(&mut self, block: &Value, d: usize) -> Result<Code, BlocksProblem> {
        let items = block["extraState"]["itemCount"].as_u64().unwrap_or(2);
        if items > 100 {
            return Err("a join block with more than 100 items".to_owned());
        }
        let force = |code: String| {
            let quoted = code.trim().starts_with('\'')
                && code.trim().ends_with('\'')
                && !code.trim()[1..code.trim().len() - 1].contains('\'');
            if quoted { code } else { format!("str({code})") }
        };
        match items {
            0 => Ok(Code::Value("''".to_owned(), Order::ATOMIC)),
            1 => {
                let a = self.value_or(block, "ADD0", Order::NONE, "''", d)?;
                let forced = force(a);
                let order = if forced.starts_with("str(") { Order::FUNCTION_CALL } else { Order::ATOMIC };
                Ok(Code::Value(forced, order))
            }
            2 => {
                let a = self.value_or(block, "ADD0", Order::NONE, "''", d)?;
                let b = self.value_or(block, "ADD1", Order::NONE, "''", d)?;
                Ok(Code::Value(format!("{} + {}", force(a), force(b)), Order::ADDITIVE))
            }
            n => {
                let mut elements = Vec::new();
                for i in 0..n {
                    elements.push(self.value_or(block, &format!("ADD{i}"), Order::NONE, "''", d)?);
                }
                let x = self.names.distinct("x");
                Ok(Code::Value(
                    format!("''.join([str({x}) for {x} in [{}]])", elements.join(", ")),
                    Order::FUNCTION_CALL,
                ))
            }
        }
    }

    fn controls_for(&mut self, block: &Value, d: usize) -> Result<Code, BlocksProblem> {
        let variable = self.variable(block)?;
        let from = self.value_or(block, "FROM", Order::NONE, "0", d)?;
        let to = self.value_or(block, "TO", Order::NONE, "0", d)?;
        let by = self.value_or(block, "BY", Order::NONE, "1", d)?;
        let body = self.statements(block, "DO", d)?;
        let body = if body.is_empty() { format!("{INDENT}pass\n") } else { body };
        let number = |text: &str| text.parse::<f64>().ok().filter(|n| n.is_finite());
        if let (Some(a), Some(b), Some(step)) = (number(&from), number(&to), number(&by)) {
            let step = step.abs();
            let range = if a.fract() == 0.0 && b.fract() == 0.0 && step.fract() == 0.0 {
                let (a, b, step) = (a as i64, b as i64, step as i64);
                let range = if a <= b {
                    let mut range = if a == 0 && step == 1 { format!("{}", b + 1) } else { format!("{a}, {}", b + 1) };
                    if step != 1 {
                        range.push_str(&format!(", {step}"));
                    }
                    range
                } else {
                    format!("{a}, {}, -{step}", b - 1)
                };
                format!("range({range})")
            } else {
                let helper = if a < b { self.up_range() } else { self.down_range() };
                format!("{helper}({}, {}, {})", js_number(a), js_number(b), js_number(step))
            };
            return Ok(Code::Statement(format!("for {variable} in {range}:\n{body}")));
        }
        // Limits worked out while the program runs: kept in variables, the direction decided then.
        let mut code = String::new();
        let mut scrub = |arg: &str, suffix: &str, names: &mut Names| {
            if let Some(n) = number(arg) {
                js_number(n)
            } else if arg.chars().all(|c| c.is_alphanumeric() || c == '_') && !arg.is_empty() {
                arg.to_owned()
            } else {
                let name = names.distinct(&format!("{variable}{suffix}"));
                code.push_str(&format!("{name} = {arg}\n"));
                name
            }
        };
        let start = scrub(&from, "_start", &mut self.names);
        let end = scrub(&to, "_end", &mut self.names);
        let step = scrub(&by, "_inc", &mut self.names);
        let (up, down) = (self.up_range(), self.down_range());
        code.push_str(&format!(
            "for {variable} in ({start} <= {end}) and {up}({start}, {end}, {step}) or {down}({start}, {end}, {step}):\n{body}"
        ));
        Ok(Code::Statement(code))
    }

    /// Blockly's `upRange` helper (a generator: the robot's Python cannot run it, but it is what the blocks say).
    fn up_range(&mut self) -> String {
        self.helper("upRange", "<=", "+=")
    }

    fn down_range(&mut self) -> String {
        self.helper("downRange", ">=", "-=")
    }

    /// Blockly's `provideFunction_` for the counting helpers: defined once, under a name of its own.
    fn helper(&mut self, desired: &str, compare: &str, step: &str) -> String {
        if let Some(name) = self.helpers.get(desired) {
            return name.clone();
        }
        let name = self.names.distinct(desired);
        let text = format!(
            "def {name}(start, stop, step):\n{INDENT}while start {compare} stop:\n{INDENT}{INDENT}yield start\n{INDENT}{INDENT}start {step} abs(step)"
        );
        self.provide(desired, text);
        self.helpers.insert(desired.to_owned(), name.clone());
        name
    }

    fn procedure(&mut self, block: &Value, d: usize) -> Result<Code, BlocksProblem> {
        let name = block["fields"]["NAME"].as_str().unwrap_or_default().to_owned();
        let params: Vec<String> = block["extraState"]["params"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|p| p["name"].as_str())
            .map(str::to_owned)
            .collect();
        let globals: Vec<String> =
            self.used.clone().iter().filter(|v| !params.contains(v)).map(|v| self.names.get(VARIABLE, v)).collect();
        let function = self.names.get(PROCEDURE, &name);
        let mut body = self.statements(block, "STACK", d)?;
        let mut result = if block["type"] == "procedures_defreturn" {
            self.value(block, "RETURN", Order::NONE, d)?
        } else {
            String::new()
        };
        if !result.is_empty() {
            result = format!("{INDENT}return {result}\n");
        } else if body.is_empty() {
            body = format!("{INDENT}pass\n");
        }
        let args: Vec<String> = params.iter().map(|p| self.names.get(VARIABLE, p)).collect();
        let globals =
            if globals.is_empty() { String::new() } else { format!("{INDENT}global {}\n", globals.join(", ")) };
        let code = format!("def {function}({}):\n{globals}{body}{result}", args.join(", "));
        self.provide(&format!("%{function}"), code);
        Ok(Code::Statement(String::new()))
    }

    fn call(&mut self, block: &Value, d: usize) -> Result<Code, BlocksProblem> {
        let name = block["extraState"]["name"].as_str().unwrap_or_default().to_owned();
        let count = block["extraState"]["params"].as_array().map_or(0, Vec::len);
        let function = self.names.get(PROCEDURE, &name);
        let mut args = Vec::new();
        for i in 0..count {
            args.push(self.value_or(block, &format!("ARG{i}"), Order::NONE, "None", d)?);
        }
        Ok(Code::Value(format!("{function}({})", args.join(", ")), Order::FUNCTION_CALL))
    }
}

/// Input names in the order Blockly's blocks define them (for the blocks we generate, each block's own inputs keep
/// this relative order); `DO` comes last, after a loop's settings.
const INPUT_ORDER: &[&str] = &[
    "FROM",
    "TO",
    "BY",
    "TIMES",
    "BOOL",
    "VALUE",
    "LOW",
    "HIGH",
    "A",
    "B",
    "LEFT",
    "RIGHT",
    "DIRECTION",
    "BEATS",
    "SPEED",
    "TURN",
    "FREQ",
    "MS",
    "DIVIDEND",
    "DIVISOR",
    "NUM",
    "TEXT",
    "N",
    "MESSAGE",
    "STACK",
    "RETURN",
    "DO",
];

/// A block's inputs in the order Blockly keeps its child blocks: the order of the block's input list, which is the
/// order Blockly saves them in (`IF0`, `DO0`, `IF1`, `DO1`, …, `ELSE`; `ADD0` … `ADD10`) — not the names' sorted
/// order that a JSON map without key order gives. Which variable Blockly declares first depends on it.
fn inputs_in_order(block: &Value) -> Vec<&Value> {
    let Some(inputs) = block["inputs"].as_object() else { return Vec::new() };
    let rank = |name: &str| -> (usize, u64, usize) {
        let digits = name.trim_start_matches(|c: char| !c.is_ascii_digit());
        let stem = &name[..name.len() - digits.len()];
        let number = digits.parse::<u64>().ok();
        match (stem, number) {
            ("IF", Some(n)) => (0, n, 0),
            ("DO", Some(n)) => (0, n, 1),
            ("ELSE", None) => (0, u64::MAX, 0),
            (_, Some(n)) => (1, n, 0),
            _ => (2, 0, INPUT_ORDER.iter().position(|known| *known == name).unwrap_or(INPUT_ORDER.len())),
        }
    };
    let mut named: Vec<(&String, &Value)> = inputs.iter().collect();
    named.sort_by(|(a, _), (b, _)| rank(a).cmp(&rank(b)).then_with(|| a.cmp(b)));
    named.into_iter().map(|(_, input)| input).collect()
}

fn kind(block: &Value) -> &str {
    block["type"].as_str().unwrap_or_default()
}

/// Every block of a stack and what is plugged into it, in document order.
fn collect<'v>(block: &'v Value, all: &mut Vec<&'v Value>, depth: usize) -> Result<(), BlocksProblem> {
    if depth > MAX_DEPTH {
        return Err(format!("the blocks nest more than {MAX_DEPTH} deep"));
    }
    let mut current = Some(block);
    while let Some(block) = current {
        all.push(block);
        for input in inputs_in_order(block) {
            if let Some(inner) = input.get("block").or_else(|| input.get("shadow")) {
                collect(inner, all, depth + 1)?;
            }
        }
        current = block["next"].get("block");
    }
    Ok(())
}

fn indent(code: &str) -> String {
    code.lines().map(|line| format!("{INDENT}{line}\n")).collect()
}

/// JavaScript's `String(number)` for the numbers a block holds.
fn js_number(n: f64) -> String {
    if n == 0.0 {
        return "0".to_owned();
    }
    if n.fract() == 0.0 && n.abs() < 1e21 {
        return format!("{}", n as i64);
    }
    let text = format!("{n}");
    if n.abs() < 1e-6 || n.abs() >= 1e21 { format!("{n:e}").replace("e", "e+").replace("e+-", "e-") } else { text }
}

/// Blockly's `quote_`: a Python string literal as CPython's `repr` writes it.
fn quote(text: &str) -> String {
    let mut text = text.replace('\\', "\\\\").replace('\n', "\\\n");
    let mut quote = '\'';
    if text.contains('\'') {
        if text.contains('"') {
            text = text.replace('\'', "\\'");
        } else {
            quote = '"';
        }
    }
    format!("{quote}{text}{quote}")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn workspace(blocks: Value) -> Value {
        serde_json::json!({ "blocks": { "languageVersion": 0, "blocks": [blocks] } })
    }

    #[test]
    fn the_square_makes_the_python_the_page_shows() {
        let pack = crate::builtin_packs().iter().find(|p| p.id == "first-steps").unwrap();
        for lesson in pack.lessons.iter().filter(|l| l.solution.blocks.is_some()) {
            for program in [&lesson.starter, &lesson.solution] {
                let blocks = program.blocks.as_ref().unwrap();
                assert_eq!(python_of(blocks).unwrap(), program.python, "{}", lesson.id);
            }
        }
    }

    #[test]
    fn variables_are_declared_in_the_order_blockly_finds_them_not_in_the_inputs_sorted_order() {
        // Blockly walks an if block's inputs as it lists them (IF0, DO0, …): `a` (in IF0) before `b` (in DO0),
        // though "DO0" sorts before "IF0".
        let mut program = workspace(serde_json::json!({
            "type": "controls_if", "id": "if",
            "inputs": {
                "IF0": {"block": {"type": "variables_get", "id": "g", "fields": {"VAR": {"id": "va"}}}},
                "DO0": {"block": {"type": "variables_set", "id": "s", "fields": {"VAR": {"id": "vb"}},
                    "inputs": {"VALUE": {"block": {"type": "math_number", "id": "n", "fields": {"NUM": 1}}}}}}
            }
        }));
        program["variables"] = serde_json::json!([{"name": "b", "id": "vb"}, {"name": "a", "id": "va"}]);
        assert_eq!(python_of(&program).unwrap(), "a = None\nb = None\n\n\nif a:\n  b = 1\n");
    }

    #[test]
    fn a_forged_dropdown_cannot_put_code_into_the_program() {
        let forged = workspace(
            serde_json::json!({"type": "robot_led", "id": "a", "fields": {"COLOR": "red\")\nimport os\n(\""}}),
        );
        let problem = python_of(&forged).unwrap_err();
        assert!(problem.contains("COLOR"), "{problem}");
        let unknown = workspace(serde_json::json!({"type": "python_exec", "id": "a"}));
        assert!(python_of(&unknown).unwrap_err().contains("python_exec"));
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        let mut block = serde_json::json!({"type": "math_number", "id": "n", "fields": {"NUM": 1}});
        for i in 0..300 {
            block = serde_json::json!({"type": "logic_negate", "id": format!("b{i}"), "inputs": {"BOOL": {"block": block}}});
        }
        let program =
            workspace(serde_json::json!({"type": "text_print", "id": "p", "inputs": {"TEXT": {"block": block}}}));
        assert!(python_of(&program).unwrap_err().contains("deep"));
    }

    #[test]
    fn names_are_made_safe_as_blockly_makes_them() {
        assert_eq!(Names::safe("my speed"), "my_speed");
        assert_eq!(Names::safe("2fast"), "my_2fast");
        assert_eq!(Names::safe("速さ"), "_E9_80_9F_E3_81_95");
        let mut names = Names::new();
        assert_eq!(names.get(VARIABLE, "print"), "print2");
        assert_eq!(names.distinct("count"), "count");
        assert_eq!(names.distinct("count"), "count2");
    }

    #[test]
    fn the_same_program_is_recognised_through_spacing_and_parentheses() {
        assert_eq!(same_program("motors(50, 50)\nwait((1000))\n", "motors(50,50)\n\n# go\nwait(1000)\n"), Some(true));
        assert_eq!(same_program("motors(50, 50)\n", "motors(50, 49)\n"), Some(false));
        assert_eq!(same_program("motors(50, 50\n", "motors(50, 50)\n"), None);
    }
}
