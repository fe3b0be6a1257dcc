//! The parser: one command per line. A line with an error is reported and
//! skipped, so one run reports every error of the file. Blocks (FOR, LOOP,
//! IF, SUB) are matched with END through a stack; a broken block opener
//! still opens a block so its END does not cascade into more errors.

// A parse error is met once per bad line; boxing it would only add noise.
#![allow(clippy::result_large_err)]

use crate::diag::Diagnostic;

use super::ast::*;
use super::lexer::lex_range;
use super::suggest::did_you_mean;
use super::token::{Span, Token, TokenKind, MAX_TEXT};
use crate::codes::Code;

/// Every command keyword, for "did you mean".
pub const COMMANDS: &[&str] = &[
    "POINT", "COORD", "USES", "MOVEJ", "MOVEL", "MOVE", "APPRO", "APPROS", "DEPART", "DEPARTS", "HOME", "SPEED",
    "DELAY", "OUT", "WAIT", "GRIP", "PRINT", "PAUSE", "STOP", "FOR", "LOOP", "IF", "ELSE", "END", "SUB", "CALL", "SET",
    "HERE", "TOOL", "WHILE", "PAYLOAD", "MOVEC", "BLEND", "BREAK",
];

/// The language's words that are not commands (operators, clauses,
/// options, axes); with [`COMMANDS`] and the callables, reserved as
/// variable names ([`is_reserved`]).
const WORDS: &[&str] = &[
    "AND", "OR", "NOT", "IN", "TO", "THEN", "BY", "ON", "OFF", "TIMEOUT", "OPEN", "CLOSE", "WORLD", "JOINT", "DX",
    "DY", "DZ", "RX", "RY", "RZ",
];

/// Whether `name` is a word of the language (any case): a SET / HERE
/// variable of that name could not be written in every expression.
pub fn is_reserved(name: &str) -> bool {
    COMMANDS.iter().chain(WORDS).copied().chain(callables()).any(|w| w.eq_ignore_ascii_case(name))
}

/// Whether `name` is a joint's name (`J1`, `j12`: J and digits, any case):
/// a variable of that name would read like the joint in `MOVE JOINT J1 +J1`.
pub fn is_joint_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some('J' | 'j')) && name.len() > 1 && chars.all(|c| c.is_ascii_digit())
}

/// The names that may be followed by `(` in an expression, for "did you mean".
fn callables() -> impl Iterator<Item = &'static str> {
    ["J", "W"].into_iter().chain(Func::ALL.iter().map(|f| f.name()))
}

/// Deepest block nesting accepted (keeps every later pass's recursion shallow).
pub const MAX_DEPTH: usize = 100;

/// Most operators (`+ - * /` and signs) in one line's expressions: a
/// tree is no deeper than its operators, so every recursive pass over it
/// (checks, evaluation) stays shallow.
pub const MAX_OPERATORS: usize = 256;

/// The allowed SPEED fractions (the pendant's quarter steps).
pub const SPEEDS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Parses a program; returns the tree (of every line that parsed) and
/// every lexical and syntax error.
pub fn parse(text: &str) -> (Program, Vec<Diagnostic>) {
    if text.len() > MAX_TEXT {
        let d = Diagnostic::error(
            Code::E0700,
            format!("the program is {} bytes, over the {MAX_TEXT} a program may have", text.len()),
        )
        .help("split it into several programs");
        return (Program::default(), vec![d]);
    }
    let mut diags = Vec::new();
    let mut program = Program::default();
    // At most a statement a line: reserved at once, the main body never
    // doubles (a doubling keeps up to twice the statements at the peak).
    program.body.reserve_exact(text.bytes().filter(|b| *b == b'\n').count() + 1);
    let mut stack: Vec<Block> = Vec::new();
    // One line's tokens at a time: the whole file's would be most of the
    // memory of a long program.
    let mut tokens = Vec::new();
    let mut lexed = Vec::new();
    let mut next_line = 0;
    while next_line < text.len() {
        let line_start = next_line;
        let line_end = text[line_start..].find('\n').map_or(text.len(), |n| line_start + n);
        next_line = line_end + 1;
        tokens.clear();
        lex_range(text, line_start..line_end, &mut tokens, &mut lexed);
        // A line with a lexical error gets no parse error on top of it.
        let lex_errors: Vec<usize> = lexed.iter().filter_map(|d| d.span.as_ref().map(|s| s.start)).collect();
        diags.append(&mut lexed);
        let line: Vec<&Token> = tokens.iter().collect();
        if line.is_empty() {
            continue;
        }
        let span = line[0].span.start..line[line.len() - 1].span.end;
        let mut p = LineParser { toks: &line, pos: 0, end: span.end, operators: 0 };
        let opener = ["FOR", "LOOP", "IF", "SUB", "WHILE"].iter().any(|k| line[0].is_kw(k));
        let lexically_bad = lex_errors.iter().any(|o| (span.start as usize..line_end).contains(o));
        let mut diags_line = Vec::new();
        let diags_all = &mut diags;
        match p.line() {
            Ok(l) => {
                if let Err(d) = p.finish() {
                    diags_line.push(d);
                    if opener {
                        stack.push(Block {
                            kind: BlockKind::Broken,
                            span: span.clone(),
                            body: Vec::new(),
                            otherwise: None,
                        });
                    }
                    if !lexically_bad {
                        diags_all.append(&mut diags_line);
                    }
                    continue;
                }
                apply(l, span, &mut stack, &mut program, diags_all);
            }
            Err(d) => {
                diags_line.push(d);
                if opener {
                    stack.push(Block { kind: BlockKind::Broken, span, body: Vec::new(), otherwise: None });
                }
            }
        }
        if !lexically_bad {
            diags_all.append(&mut diags_line);
        }
    }
    while let Some(b) = stack.pop() {
        if !matches!(b.kind, BlockKind::Broken) {
            let what = b.kind.keyword();
            diags.push(
                Diagnostic::error(Code::E0506, format!("this {what} block is never closed"))
                    .at(b.span.clone())
                    .label("opened here")
                    .help(format!("add `END` after the last command of the {what} block")),
            );
        }
        close(b, &mut stack, &mut program);
    }
    program.body.shrink_to_fit();
    program.subs.shrink_to_fit();
    diags.sort_by_key(|d| d.span.as_ref().map_or(0, |s| s.start));
    (program, diags)
}

/// What one line says.
enum Line {
    Stmt(StmtKind),
    Open(BlockKind),
    Else,
    End,
    Uses(String),
}

enum BlockKind {
    For {
        var: Name,
        from: Expr,
        to: Expr,
    },
    Loop {
        count: Expr,
    },
    If {
        input: Expr,
        on: bool,
    },
    IfCond {
        cond: Cond,
    },
    While {
        cond: Cond,
    },
    Sub {
        name: Name,
    },
    /// An opener that did not parse: swallows its body.
    Broken,
}

impl BlockKind {
    fn keyword(&self) -> &'static str {
        match self {
            BlockKind::For { .. } => "FOR",
            BlockKind::Loop { .. } => "LOOP",
            BlockKind::If { .. } | BlockKind::IfCond { .. } => "IF",
            BlockKind::While { .. } => "WHILE",
            BlockKind::Sub { .. } => "SUB",
            BlockKind::Broken => "block",
        }
    }
}

struct Block {
    kind: BlockKind,
    span: Span,
    body: Vec<Stmt>,
    /// Some once ELSE was seen (IF only).
    otherwise: Option<Vec<Stmt>>,
}

fn push_stmt(stmt: Stmt, stack: &mut [Block], program: &mut Program) {
    match stack.last_mut() {
        Some(b) => match &mut b.otherwise {
            Some(e) => e.push(stmt),
            None => b.body.push(stmt),
        },
        None => program.body.push(stmt),
    }
}

fn close(mut b: Block, stack: &mut [Block], program: &mut Program) {
    // A body is built by pushing; its spare capacity would stay for the run.
    b.body.shrink_to_fit();
    if let Some(o) = &mut b.otherwise {
        o.shrink_to_fit();
    }
    let span = b.span;
    let kind = match b.kind {
        BlockKind::For { var, from, to } => {
            StmtKind::For { var: Box::new(var), from: Box::new(from), to: Box::new(to), body: b.body }
        }
        BlockKind::Loop { count } => StmtKind::Loop { count: Box::new(count), body: b.body },
        BlockKind::If { input, on } => {
            StmtKind::If { input: Box::new(input), on, then: b.body, otherwise: b.otherwise.unwrap_or_default() }
        }
        BlockKind::IfCond { cond } => {
            StmtKind::IfCond { cond: Box::new(cond), then: b.body, otherwise: b.otherwise.unwrap_or_default() }
        }
        BlockKind::While { cond } => StmtKind::While { cond: Box::new(cond), body: b.body },
        BlockKind::Sub { name } => {
            program.subs.push(Sub { name, body: b.body, span });
            return;
        }
        BlockKind::Broken => return,
    };
    push_stmt(Stmt { kind, span }, stack, program);
}

fn apply(l: Line, span: Span, stack: &mut Vec<Block>, program: &mut Program, diags: &mut Vec<Diagnostic>) {
    match l {
        Line::Stmt(kind) => {
            if matches!(kind, StmtKind::Point { .. } | StmtKind::Coord { .. }) && !stack.is_empty() {
                diags.push(
                    Diagnostic::error(Code::E0516, "POINT and COORD declare names for the whole program")
                        .at(span.clone())
                        .label("inside a block")
                        .help("move this declaration to the top level, outside FOR/LOOP/IF/SUB"),
                );
            }
            push_stmt(Stmt { kind, span }, stack, program);
        }
        Line::Open(_) if stack.len() >= MAX_DEPTH => {
            diags.push(
                Diagnostic::error(Code::E0516, format!("blocks nested deeper than {MAX_DEPTH}"))
                    .at(span.clone())
                    .label("too deep")
                    .help("split the program into subroutines"),
            );
            stack.push(Block { kind: BlockKind::Broken, span, body: Vec::new(), otherwise: None });
        }
        Line::Open(kind) => {
            if matches!(kind, BlockKind::Sub { .. }) && !stack.is_empty() {
                diags.push(
                    Diagnostic::error(Code::E0516, "a SUB cannot be defined inside another block")
                        .at(span.clone())
                        .label("nested SUB")
                        .help("define subroutines at the top level and CALL them"),
                );
            }
            stack.push(Block { kind, span, body: Vec::new(), otherwise: None });
        }
        Line::Else => match stack.last_mut() {
            Some(b) if matches!(b.kind, BlockKind::If { .. } | BlockKind::IfCond { .. }) && b.otherwise.is_none() => {
                b.otherwise = Some(Vec::new())
            }
            Some(b) if matches!(b.kind, BlockKind::Broken) => {}
            Some(b) if matches!(b.kind, BlockKind::If { .. } | BlockKind::IfCond { .. }) => diags.push(
                Diagnostic::error(Code::E0516, "a second ELSE in the same IF")
                    .at(span)
                    .label("second ELSE")
                    .help("an IF has one THEN part and at most one ELSE part"),
            ),
            _ => diags.push(
                Diagnostic::error(Code::E0516, "ELSE outside an IF block")
                    .at(span)
                    .label("no IF is open here")
                    .help("ELSE belongs between `IF IN n ON THEN` and its END"),
            ),
        },
        Line::End => match stack.pop() {
            Some(b) => close(b, stack, program),
            None => diags.push(
                Diagnostic::error(Code::E0505, "END without an open block")
                    .at(span)
                    .label("nothing to close")
                    .help("END closes FOR, LOOP, IF, WHILE or SUB; remove this END or open a block above it"),
            ),
        },
        Line::Uses(file) => {
            if !stack.is_empty() {
                diags.push(
                    Diagnostic::error(Code::E0516, "USES belongs at the top level")
                        .at(span)
                        .help("name the positions file once, outside any block"),
                );
            } else if let Some((_, first)) = &program.uses {
                diags.push(
                    Diagnostic::error(Code::E0514, "a second USES")
                        .at(span)
                        .label("second positions file")
                        .help(format!("the positions file is already named at byte {}; keep one USES", first.start)),
                );
            } else {
                program.uses = Some((file, span));
            }
        }
    }
}

struct LineParser<'a> {
    toks: &'a [&'a Token],
    pos: usize,
    /// Byte offset of the end of the line, for "found end of line" carets.
    end: u32,
    /// Operators parsed so far on the line (at most [`MAX_OPERATORS`]).
    operators: usize,
}

type PResult<T> = Result<T, Diagnostic>;

impl LineParser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.pos).copied()
    }

    fn next(&mut self) -> Option<&Token> {
        let t = self.toks.get(self.pos).copied();
        self.pos += 1;
        t
    }

    fn here(&self) -> Span {
        self.peek().map_or(self.end..self.end, |t| t.span.clone())
    }

    fn found(&self) -> String {
        self.peek().map_or("end of line".into(), |t| t.kind.describe())
    }

    fn error(&self, expected: &str, help: &str) -> Diagnostic {
        Diagnostic::error(Code::E0504, format!("expected {expected}, found {}", self.found()))
            .at(self.here())
            .label(format!("expected {expected}"))
            .help(help.to_string())
    }

    fn at_kw(&self, kw: &str) -> bool {
        self.peek().is_some_and(|t| t.is_kw(kw))
    }

    fn eat(&mut self, kind: &TokenKind) -> bool {
        if self.peek().is_some_and(|t| &t.kind == kind) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, kind: TokenKind, help: &str) -> PResult<Span> {
        match self.peek() {
            Some(t) if t.kind == kind => {
                let s = t.span.clone();
                self.pos += 1;
                Ok(s)
            }
            _ => Err(self.error(&kind.describe(), help)),
        }
    }

    /// Expects one of `kws` (upper case); a near miss gets a suggestion.
    fn keyword(&mut self, kws: &[&'static str], help: &str) -> PResult<&'static str> {
        // Spelled out only for an error: most keywords are found.
        let want = || kws.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(" or ");
        match self.peek() {
            Some(Token { kind: TokenKind::Ident(s), span }) => {
                if let Some(k) = kws.iter().find(|k| s.eq_ignore_ascii_case(k)) {
                    self.pos += 1;
                    return Ok(k);
                }
                let want = want();
                let mut d = Diagnostic::error(Code::E0504, format!("expected {want}, found `{s}`"))
                    .at(span.clone())
                    .label(format!("expected {want}"));
                d = match did_you_mean(s, kws.iter().copied()) {
                    Some(k) => d.help(format!("did you mean `{k}`? {help}")),
                    None => d.help(help.to_string()),
                };
                Err(d)
            }
            _ => Err(self.error(&want(), help)),
        }
    }

    fn ident(&mut self, what: &str, help: &str) -> PResult<Name> {
        match self.peek() {
            Some(Token { kind: TokenKind::Ident(s), span }) => {
                let n = Name::new(s, span.clone());
                self.pos += 1;
                Ok(n)
            }
            _ => Err(self.error(what, help)),
        }
    }

    fn string(&mut self, help: &str) -> PResult<String> {
        match self.peek() {
            Some(Token { kind: TokenKind::Str(s), .. }) => {
                let s = s.clone();
                self.pos += 1;
                Ok(s)
            }
            _ => Err(self.error("a string in double quotes", help)),
        }
    }

    fn finish(&self) -> PResult<()> {
        match self.peek() {
            None => Ok(()),
            Some(_) => Err(self.error("end of line", "one command per line; comments start with `;`")),
        }
    }

    fn line(&mut self) -> PResult<Line> {
        let first = self.peek().expect("non-empty line").clone();
        let TokenKind::Ident(word) = &first.kind else {
            return Err(Diagnostic::error(Code::E0503, format!("expected a command, found {}", first.kind.describe()))
                .at(first.span.clone())
                .label("a line starts with a command")
                .help("commands: MOVEJ, MOVEL, MOVE, APPRO, DEPART, HOME, SPEED, DELAY, OUT, WAIT, GRIP, PRINT, FOR, LOOP, IF, SUB, CALL, ..."));
        };
        let upper = word.to_ascii_uppercase();
        self.pos += 1;
        let stmt = |k| Ok(Line::Stmt(k));
        match upper.as_str() {
            "POINT" => {
                let name =
                    self.ident("a point name", "write `POINT name = J(...)` or `POINT name = W(x, y, z, rx, ry, rz)`")?;
                self.expect(TokenKind::Eq, "write `POINT name = J(...)` or `POINT name = W(...)`")?;
                let value = self.target()?;
                if !matches!(value.kind, ExprKind::Joints(_) | ExprKind::World(_)) {
                    return Err(Diagnostic::error(Code::E0504, "a POINT is given as `J(...)` or `W(...)`")
                        .at(value.span.clone())
                        .label("not a J() or W() literal")
                        .help("joint values: `J(0, 30, -45, ...)` (deg/mm); world pose: `W(x, y, z, rx, ry, rz)` (mm/deg)"));
                }
                stmt(StmtKind::Point { name: Box::new(name), value })
            }
            "COORD" => {
                let name = self.ident("an array name", "write `COORD name[n]`, n the number of positions to teach")?;
                self.expect(TokenKind::LBracket, "write `COORD name[n]`")?;
                let (size, size_span) = match self.peek() {
                    Some(Token { kind: TokenKind::Number(n), span })
                        if *n >= 1.0 && n.fract() == 0.0 && *n <= 100_000.0 =>
                    {
                        let r = (*n as usize, span.clone());
                        self.pos += 1;
                        r
                    }
                    _ => {
                        return Err(self.error(
                            "a whole number of positions (1..100000)",
                            "write `COORD name[n]`, e.g. `COORD PICK[4]`",
                        ))
                    }
                };
                self.expect(TokenKind::RBracket, "close the size with `]`")?;
                stmt(StmtKind::Coord { name: Box::new(name), size, size_span })
            }
            "USES" => Ok(Line::Uses(self.string("write `USES \"positions.ron\"`")?)),
            "MOVEJ" => {
                let target = self.target()?;
                stmt(StmtKind::MoveJ { target: Box::new(target), speed: self.speed_suffix()? })
            }
            "MOVEL" => {
                let target = self.target()?;
                stmt(StmtKind::MoveL { target: Box::new(target), speed: self.speed_suffix()? })
            }
            "MOVEC" => {
                let via = self.target()?;
                self.expect(TokenKind::Comma, "separate the arc's via point and target with `,`: `MOVEC via, target`")?;
                let target = self.target()?;
                stmt(StmtKind::MoveC { via: Box::new(via), target: Box::new(target), speed: self.speed_suffix()? })
            }
            "BLEND" => stmt(StmtKind::Blend(self.expr()?)),
            "BREAK" => stmt(StmtKind::Break),
            "MOVE" => self.relative(),
            "APPRO" | "APPROS" => {
                let target = self.target()?;
                let distance = self.expr()?;
                stmt(StmtKind::Appro {
                    straight: upper == "APPROS",
                    target: Box::new(target),
                    distance: Box::new(distance),
                    speed: self.speed_suffix()?,
                })
            }
            "DEPART" | "DEPARTS" => {
                let distance = self.expr()?;
                stmt(StmtKind::Depart {
                    straight: upper == "DEPARTS",
                    distance: Box::new(distance),
                    speed: self.speed_suffix()?,
                })
            }
            "HOME" => stmt(StmtKind::Home { speed: self.speed_suffix()? }),
            "SPEED" => stmt(StmtKind::Speed(self.speed()?)),
            "DELAY" => stmt(StmtKind::Delay(self.expr()?)),
            "PAYLOAD" => stmt(StmtKind::Payload(self.expr()?)),
            "OUT" => {
                let output = self.expr()?;
                stmt(StmtKind::Out { output, on: self.on_off()? })
            }
            "WAIT" => {
                self.keyword(&["IN"], "write `WAIT IN n ON|OFF [TIMEOUT s]`")?;
                let input = self.expr()?;
                let on = self.on_off()?;
                let timeout = if self.at_kw("TIMEOUT") {
                    self.pos += 1;
                    Some(self.expr()?)
                } else {
                    None
                };
                stmt(StmtKind::WaitIn { input, on, timeout: timeout.map(Box::new) })
            }
            "GRIP" => {
                let k = self.keyword(&["OPEN", "CLOSE"], "write `GRIP OPEN` or `GRIP CLOSE`")?;
                stmt(StmtKind::Grip { close: k == "CLOSE" })
            }
            "PRINT" => stmt(StmtKind::Print(self.string("write `PRINT \"text\"`")?)),
            "PAUSE" => {
                let text = if self.peek().is_some() { self.string("write `PAUSE \"text\"`")? } else { String::new() };
                stmt(StmtKind::Pause(text))
            }
            "STOP" => stmt(StmtKind::Stop),
            "FOR" => {
                let var = self.ident("a loop variable", "write `FOR i = 1 TO 4`")?;
                self.expect(TokenKind::Eq, "write `FOR i = 1 TO 4`")?;
                let from = self.expr()?;
                self.keyword(&["TO"], "write `FOR i = 1 TO 4`")?;
                let to = self.expr()?;
                Ok(Line::Open(BlockKind::For { var, from, to }))
            }
            "LOOP" => Ok(Line::Open(BlockKind::Loop { count: self.expr()? })),
            "IF" if self.at_kw("IN") => {
                self.keyword(&["IN"], "write `IF IN n ON THEN`")?;
                let input = self.expr()?;
                let on = self.on_off()?;
                self.keyword(&["THEN"], "write `IF IN n ON THEN`")?;
                Ok(Line::Open(BlockKind::If { input, on }))
            }
            "IF" => {
                let cond = self.cond(0)?;
                self.keyword(&["THEN"], "write `IF IN n ON THEN` or `IF a < b THEN`")?;
                Ok(Line::Open(BlockKind::IfCond { cond }))
            }
            "WHILE" => Ok(Line::Open(BlockKind::While { cond: self.cond(0)? })),
            "SET" => {
                let help = "write `SET name = expression`, e.g. `SET n = n + 1` or `SET p = PICK[1] : TRANS(0, 0, 20, 0, 0, 0)`";
                let name = self.ident("a variable name", help)?;
                self.expect(TokenKind::Eq, help)?;
                stmt(StmtKind::Set { name: Box::new(name), value: self.expr()? })
            }
            "HERE" => stmt(StmtKind::Here(Box::new(self.ident("a variable name", "write `HERE name`")?))),
            "TOOL" => {
                let t = if self.peek().is_some() { Some(self.target()?) } else { None };
                stmt(StmtKind::Tool(t))
            }
            "SUB" => Ok(Line::Open(BlockKind::Sub { name: self.ident("a subroutine name", "write `SUB name`")? })),
            "ELSE" => Ok(Line::Else),
            "END" => Ok(Line::End),
            "CALL" => stmt(StmtKind::Call(self.ident("a subroutine name", "write `CALL name`")?)),
            _ => {
                let mut d = Diagnostic::error(Code::E0503, format!("unknown command `{word}`"))
                    .at(first.span.clone())
                    .label("not a command");
                d = match did_you_mean(word, COMMANDS.iter().copied()) {
                    Some(k) => d.help(format!("did you mean `{k}`?")),
                    None => d.help(format!("commands are: {}", COMMANDS.join(", "))),
                };
                Err(d)
            }
        }
    }

    fn relative(&mut self) -> PResult<Line> {
        let frame = self.keyword(
            &["JOINT", "WORLD", "TOOL"],
            "write `MOVE JOINT J2 +10`, `MOVE WORLD DZ -20` or `MOVE TOOL DZ 30`",
        )?;
        if frame == "JOINT" {
            let mut steps: Vec<JointStep> = Vec::new();
            while let Some(Token { kind: TokenKind::Ident(s), span }) = self.peek() {
                if s.eq_ignore_ascii_case("SPEED") {
                    break;
                }
                let joint = joint_number(s).ok_or_else(|| {
                    Diagnostic::error(Code::E0504, format!("expected a joint `J1`..`J8`, found `{s}`"))
                        .at(span.clone())
                        .label("not a joint name")
                        .help("write the joint and its step, e.g. `MOVE JOINT J2 +10 J3 -5` (deg / mm)")
                })?;
                let joint_span = span.clone();
                self.pos += 1;
                if steps.iter().any(|s| s.joint == joint) {
                    return Err(Diagnostic::error(Code::E0514, format!("J{joint} is given twice"))
                        .at(joint_span)
                        .label("again here")
                        .help("give each joint at most once per MOVE JOINT"));
                }
                let delta = self.expr()?;
                steps.push(JointStep::new(joint, joint_span, delta));
            }
            if steps.is_empty() {
                return Err(self.error("a joint step like `J2 +10`", "write `MOVE JOINT J2 +10 J3 -5` (deg / mm)"));
            }
            // An exact allocation (a shrunk vector leaves its tail free
            // between the statements).
            let steps = Box::<[JointStep]>::from(steps.as_slice());
            return Ok(Line::Stmt(StmtKind::MoveJoint { steps, speed: self.speed_suffix()? }));
        }
        const AXES: [&str; 6] = ["DX", "DY", "DZ", "RX", "RY", "RZ"];
        let mut steps: Vec<AxisStep> = Vec::new();
        while self.peek().is_some() && !self.at_kw("SPEED") {
            let span = self.here();
            let k = self.keyword(&AXES, "write axis steps like `DX 10 DZ -5 RZ 90` (mm / deg)")?;
            let axis = AXES.iter().position(|a| *a == k).expect("axis in table");
            if steps.iter().any(|s| s.axis == axis) {
                return Err(Diagnostic::error(Code::E0514, format!("{k} is given twice"))
                    .at(span)
                    .label("again here")
                    .help("give each axis at most once per MOVE"));
            }
            steps.push(AxisStep { axis, delta: self.expr()? });
        }
        if steps.is_empty() {
            return Err(self.error("an axis step like `DZ -20`", "axes: DX DY DZ (mm), RX RY RZ (deg)"));
        }
        let frame = if frame == "WORLD" { Frame::World } else { Frame::Tool };
        steps.shrink_to_fit();
        Ok(Line::Stmt(StmtKind::MoveRel { frame, steps, speed: self.speed_suffix()? }))
    }

    fn on_off(&mut self) -> PResult<bool> {
        Ok(self.keyword(&["ON", "OFF"], "a signal state is ON or OFF")? == "ON")
    }

    fn speed_suffix(&mut self) -> PResult<Option<Speed>> {
        if self.at_kw("SPEED") {
            self.pos += 1;
            Ok(Some(self.speed()?))
        } else {
            Ok(None)
        }
    }

    /// `1/4`, `1/2`, `3/4` or `1`.
    fn speed(&mut self) -> PResult<Speed> {
        let help = "SPEED is a fraction of the modules' maximum speed: 1/4, 1/2, 3/4 or 1";
        let start = self.here();
        let num = match self.peek() {
            Some(Token { kind: TokenKind::Number(n), .. }) => *n,
            _ => return Err(self.error("a speed 1/4, 1/2, 3/4 or 1", help)),
        };
        self.pos += 1;
        let mut span = start.clone();
        let mut value = num;
        if self.eat(&TokenKind::Slash) {
            match self.next() {
                Some(Token { kind: TokenKind::Number(d), span: ds }) => {
                    span = start.start..ds.end;
                    value = if *d == 0.0 { f64::NAN } else { num / d };
                }
                _ => {
                    self.pos -= 1;
                    return Err(self.error("a denominator", help));
                }
            }
        }
        match SPEEDS.iter().find(|s| (value - **s).abs() < 1e-9) {
            Some(s) => Ok(Speed { fraction: *s, span }),
            None => Err(Diagnostic::error(Code::E0512, "speed must be 1/4, 1/2, 3/4 or 1")
                .at(span)
                .label("not one of the pendant's speed steps")
                .help(help)),
        }
    }

    /// A motion target: pose terms joined by `:` (no `+ - * /` at the
    /// top level, so `APPRO p -50` keeps its distance).
    fn target(&mut self) -> PResult<Target> {
        let help = "a target is a point name, an array element `NAME[i]`, `J(j1, ...)`, `W(x, y, z, rx, ry, rz)` or a pose expression";
        if !self.peek().is_some_and(|t| matches!(t.kind, TokenKind::Ident(_) | TokenKind::LParen)) {
            return Err(self.error("a target", help));
        }
        let mut lhs = self.primary(0)?;
        while self.peek().is_some_and(|t| t.kind == TokenKind::Colon) {
            self.operator()?;
            self.pos += 1;
            let rhs = self.primary(0)?;
            let span = lhs.span.start..rhs.span.end;
            lhs = Expr { kind: ExprKind::Bin(BinOp::Compound, Box::new([lhs, rhs])), span };
        }
        Ok(lhs)
    }

    fn expr(&mut self) -> PResult<Expr> {
        self.expr_at(0)
    }

    /// Counts one operator at the current token.
    fn operator(&mut self) -> PResult<()> {
        self.operators += 1;
        if self.operators > MAX_OPERATORS {
            return Err(Diagnostic::error(Code::E0504, "expression too long")
                .at(self.here())
                .label(format!("operator {}", self.operators))
                .help(format!("at most {MAX_OPERATORS} operators on a line; split the computation")));
        }
        Ok(())
    }

    /// `sum { ":" sum }`: the compound binds loosest.
    fn expr_at(&mut self, depth: usize) -> PResult<Expr> {
        let mut lhs = self.sum(depth)?;
        while self.peek().is_some_and(|t| t.kind == TokenKind::Colon) {
            self.operator()?;
            self.pos += 1;
            let rhs = self.sum(depth)?;
            let span = lhs.span.start..rhs.span.end;
            lhs = Expr { kind: ExprKind::Bin(BinOp::Compound, Box::new([lhs, rhs])), span };
        }
        Ok(lhs)
    }

    fn sum(&mut self, depth: usize) -> PResult<Expr> {
        let mut lhs = self.term(depth)?;
        loop {
            let op = match self.peek().map(|t| &t.kind) {
                Some(TokenKind::Plus) => BinOp::Add,
                Some(TokenKind::Minus) => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.operator()?;
            self.pos += 1;
            let rhs = self.term(depth)?;
            let span = lhs.span.start..rhs.span.end;
            lhs = Expr { kind: ExprKind::Bin(op, Box::new([lhs, rhs])), span };
        }
    }

    fn term(&mut self, depth: usize) -> PResult<Expr> {
        let mut lhs = self.factor(depth)?;
        loop {
            let op = match self.peek().map(|t| &t.kind) {
                Some(TokenKind::Star) => BinOp::Mul,
                Some(TokenKind::Slash) => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.operator()?;
            self.pos += 1;
            let rhs = self.factor(depth)?;
            let span = lhs.span.start..rhs.span.end;
            lhs = Expr { kind: ExprKind::Bin(op, Box::new([lhs, rhs])), span };
        }
    }

    fn too_deep(&self, depth: usize) -> PResult<()> {
        // Bounded so a line of 100k `(` or `-` cannot overflow the stack.
        if depth > 64 {
            return Err(Diagnostic::error(Code::E0504, "expression nested too deeply")
                .at(self.here())
                .help("at most 64 levels"));
        }
        Ok(())
    }

    fn factor(&mut self, depth: usize) -> PResult<Expr> {
        self.too_deep(depth)?;
        match self.peek().map(|t| t.kind.clone()) {
            Some(k @ (TokenKind::Minus | TokenKind::Plus)) => {
                let start = self.here().start;
                self.operator()?;
                self.pos += 1;
                let inner = self.factor(depth + 1)?;
                let span = start..inner.span.end;
                if k == TokenKind::Plus {
                    return Ok(Expr { kind: inner.kind, span });
                }
                // `-5` is the number -5: a boxed negation of every negative
                // literal was a fifth of a long program's memory.
                if let ExprKind::Num(n) = inner.kind {
                    return Ok(Expr { kind: ExprKind::Num(-n), span });
                }
                Ok(Expr { kind: ExprKind::Neg(Box::new(inner)), span })
            }
            _ => self.primary(depth),
        }
    }

    /// A number, a name, `NAME[i]`, a literal or function call, or a
    /// parenthesised expression.
    fn primary(&mut self, depth: usize) -> PResult<Expr> {
        self.too_deep(depth)?;
        let help = "a value is a number, a variable, a point, a function like `SIN(30)` or an expression like `i+1`";
        let t = match self.peek() {
            Some(t) => t.clone(),
            None => return Err(self.error("a value", help)),
        };
        self.pos += 1;
        match &t.kind {
            TokenKind::Number(n) => Ok(Expr { kind: ExprKind::Num(*n), span: t.span }),
            TokenKind::Ident(s) => {
                let name = Name::new(s, t.span.clone());
                if self.peek().is_some_and(|t| t.kind == TokenKind::LParen) {
                    return self.call(name, depth);
                }
                if self.eat(&TokenKind::LBracket) {
                    let index = self.expr_at(depth + 1)?;
                    let end = self.expect(TokenKind::RBracket, "close the index with `]`")?.end;
                    let span = t.span.start..end;
                    return Ok(Expr { kind: ExprKind::Element(Box::new((name, index))), span });
                }
                Ok(Expr { kind: ExprKind::Var(Box::new(name)), span: t.span })
            }
            TokenKind::LParen => {
                let mut e = self.expr_at(depth + 1)?;
                let close = self.expect(TokenKind::RParen, "close the parenthesis with `)`")?;
                e.span = t.span.start..close.end;
                Ok(e)
            }
            _ => {
                self.pos -= 1;
                Err(self.error("a value", help))
            }
        }
    }

    /// `name(` ...: a J() or W() literal, or a built-in function with its
    /// number of arguments (`SHIFT(p BY dx, dy, dz)`).
    fn call(&mut self, name: Name, depth: usize) -> PResult<Expr> {
        let func = match name.key.as_str() {
            "J" | "W" => None,
            key => match Func::from_key(key) {
                Some(f) => Some(f),
                None => {
                    let mut d = Diagnostic::error(Code::E0530, format!("unknown function `{}`", name.text))
                        .at(name.span.clone())
                        .label("not a function");
                    let all: Vec<&str> = callables().collect();
                    d = match did_you_mean(&name.text, all.iter().copied()) {
                        Some(f) => d.help(format!("did you mean `{f}`?")),
                        None => d.help(format!("functions are: {}", all.join(", "))),
                    };
                    return Err(d);
                }
            },
        };
        self.pos += 1; // `(`
        let mut args = Vec::new();
        if !self.eat(&TokenKind::RParen) {
            loop {
                args.push(self.expr_at(depth + 1)?);
                if self.eat(&TokenKind::RParen) {
                    break;
                }
                if func == Some(Func::Shift) && args.len() == 1 {
                    self.keyword(&["BY"], "write `SHIFT(pose BY dx, dy, dz)` (mm)")?;
                    continue;
                }
                self.expect(TokenKind::Comma, "separate values with `,` and close with `)`")?;
            }
        }
        let span = name.span.start..self.toks[self.pos - 1].span.end;
        let Some(func) = func else {
            let args = Box::new(args.into_boxed_slice());
            let kind = if name.key == "J" { ExprKind::Joints(args) } else { ExprKind::World(args) };
            return Ok(Expr { kind, span });
        };
        let want = func.params().len();
        if args.len() != want {
            return Err(Diagnostic::error(
                Code::E0531,
                format!(
                    "{} takes {want} argument{}, found {}",
                    func.name(),
                    if want == 1 { "" } else { "s" },
                    args.len()
                ),
            )
            .at(span)
            .label(format!("expected {want}"))
            .help(format!("write {}", func.usage())));
        }
        Ok(Expr { kind: ExprKind::Call { func, args: Box::new(args.into_boxed_slice()) }, span })
    }

    /// `cond = and { OR and }`.
    fn cond(&mut self, depth: usize) -> PResult<Cond> {
        let mut lhs = self.cond_and(depth)?;
        while self.at_kw("OR") {
            self.operator()?;
            self.pos += 1;
            let rhs = self.cond_and(depth)?;
            lhs = Cond::Or(Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn cond_and(&mut self, depth: usize) -> PResult<Cond> {
        let mut lhs = self.cond_not(depth)?;
        while self.at_kw("AND") {
            self.operator()?;
            self.pos += 1;
            let rhs = self.cond_not(depth)?;
            lhs = Cond::And(Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    /// `NOT c`, `( cond )` or a comparison `expr op expr`; a `(` is read
    /// as the start of a comparison first (`(a + 1) > b`), then as a
    /// parenthesised condition.
    fn cond_not(&mut self, depth: usize) -> PResult<Cond> {
        self.too_deep(depth)?;
        if self.at_kw("NOT") {
            self.operator()?;
            self.pos += 1;
            return Ok(Cond::Not(Box::new(self.cond_not(depth + 1)?)));
        }
        if self.peek().is_some_and(|t| t.kind == TokenKind::LParen) {
            let saved = (self.pos, self.operators);
            match self.comparison(depth) {
                Ok(c) => return Ok(c),
                Err(first) => {
                    (self.pos, self.operators) = saved;
                    self.pos += 1;
                    let inner = self.cond(depth + 1);
                    let closed = inner.and_then(|c| {
                        self.expect(TokenKind::RParen, "close the parenthesis with `)`")?;
                        Ok(c)
                    });
                    return closed.map_err(|_| first);
                }
            }
        }
        self.comparison(depth)
    }

    fn comparison(&mut self, depth: usize) -> PResult<Cond> {
        let a = self.expr_at(depth + 1)?;
        let op = match self.peek().map(|t| &t.kind) {
            Some(TokenKind::Eq) => CmpOp::Eq,
            Some(TokenKind::Ne) => CmpOp::Ne,
            Some(TokenKind::Lt) => CmpOp::Lt,
            Some(TokenKind::Le) => CmpOp::Le,
            Some(TokenKind::Gt) => CmpOp::Gt,
            Some(TokenKind::Ge) => CmpOp::Ge,
            _ => {
                return Err(self.error(
                    "a comparison `=`, `<>`, `<`, `<=`, `>` or `>=`",
                    "a condition compares numbers, e.g. `i < 4`, joined by AND, OR, NOT",
                ))
            }
        };
        self.operator()?;
        self.pos += 1;
        let b = self.expr_at(depth + 1)?;
        Ok(Cond::Cmp(op, a, b))
    }
}

/// `J3` -> 3 (case-insensitive); None for anything else.
fn joint_number(s: &str) -> Option<u8> {
    let rest = s.strip_prefix(['J', 'j'])?;
    rest.parse::<u8>().ok().filter(|n| (1..=99).contains(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &str) -> StmtKind {
        let (p, d) = parse(text);
        assert!(d.is_empty(), "{d:?}");
        p.body.into_iter().next().expect("a statement").kind
    }

    #[test]
    fn the_compound_binds_loosest_and_is_left_associative() {
        let StmtKind::Set { value, .. } = one("SET p = a : b : TRANS(1 + 2 * 3, 0, 0, 0, 0, 0)\n") else { panic!() };
        let ExprKind::Bin(BinOp::Compound, operands) = value.kind else { panic!("{value:?}") };
        let [left, right] = *operands;
        assert!(matches!(left.kind, ExprKind::Bin(BinOp::Compound, ..)));
        let ExprKind::Call { func: Func::Trans, args } = right.kind else { panic!() };
        let ExprKind::Bin(BinOp::Add, sum) = &args[0].kind else { panic!() };
        assert!(matches!(sum[1].kind, ExprKind::Bin(BinOp::Mul, ..)));
    }

    #[test]
    fn a_target_has_no_top_level_arithmetic() {
        // `APPRO p -50`: the target is `p`, the distance -50, as before.
        let StmtKind::Appro { target, distance, .. } = one("APPRO p -50\n") else { panic!() };
        assert!(matches!(target.kind, ExprKind::Var(_)));
        // A negative literal is one number (not a boxed negation).
        assert!(matches!(distance.kind, ExprKind::Num(d) if d == -50.0));
        let StmtKind::Appro { target, .. } = one("APPRO SHIFT(P[1] BY 0, 0, 20) : q 50\n") else { panic!() };
        assert!(matches!(target.kind, ExprKind::Bin(BinOp::Compound, ..)));
    }

    #[test]
    fn conditions_group_not_and_or() {
        let StmtKind::IfCond { cond, .. } = one("IF NOT a = 1 OR (b < 2) AND (c + 1) >= 3 THEN\nEND\n") else {
            panic!()
        };
        let Cond::Or(l, r) = *cond else { panic!("{cond:?}") };
        assert!(matches!(*l, Cond::Not(_)));
        let Cond::And(a, b) = *r else { panic!() };
        assert!(matches!(*a, Cond::Cmp(CmpOp::Lt, ..)));
        assert!(matches!(*b, Cond::Cmp(CmpOp::Ge, ..)));
        assert!(matches!(one("IF IN 2 ON THEN\nEND\n"), StmtKind::If { .. }));
        assert!(matches!(one("WHILE x <> 0\nEND\n"), StmtKind::While { .. }));
    }

    #[test]
    fn function_calls_are_checked_for_name_and_arity() {
        let (_, d) = parse("SET x = COS(1, 2)\nSET y = SINE(3)\nMOVEL SHIFT(p, 1, 2, 3)\n");
        let codes: Vec<_> = d.iter().map(|d| (d.code, d.span.clone())).collect();
        assert_eq!(codes, [(Code::E0531, Some(8..17)), (Code::E0530, Some(26..30)), (Code::E0504, Some(47..48))]);
        assert_eq!(d[1].help.as_deref(), Some("did you mean `SIN`?"));
    }
}
