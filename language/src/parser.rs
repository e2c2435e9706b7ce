//! The parser: pest grammar (`walk.pest`) driven one line at a time, with a block stack.
//!
//! A `.walk` file is a sequence of lines (a line ends at a newline, `;` or `}`); block headers end in
//! `{`. The driver picks the grammar rule from the enclosing block (top level, map, gait, mission or
//! routine body), parses one construct, and on a syntax error reports it, skips to the end of the
//! line and carries on — so one run reports every bad line. Parsing never panics and always returns
//! a tree (possibly missing the bad lines) plus diagnostics.

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};
use crate::suggest;
use pest::Parser as _;
use pest::iterators::Pair;

mod fast;

#[derive(pest_derive::Parser)]
#[grammar = "walk.pest"]
struct WalkParser;

/// A parsed file and the syntax errors found in it.
#[derive(Clone, Debug)]
pub struct Parsed {
    pub file: File,
    pub diagnostics: Vec<Diagnostic>,
}

/// Parse one file. Never panics; syntax errors become `E00xx` diagnostics.
pub fn parse(id: FileId, text: &str) -> Parsed {
    parse_with(id, text, true)
}

/// [`parse`], with the hand-written fast path for simple statement lines on or off (off: every line
/// goes through the pest grammar; the tests compare both).
fn parse_with(id: FileId, text: &str, fast_path: bool) -> Parsed {
    let mut p = Driver { id, text, fast_path, items: Vec::new(), stack: Vec::new(), diags: Vec::new() };
    p.run();
    let comments = scan_comments(id, text);
    Parsed { file: File { id, items: p.items, comments }, diagnostics: p.diags }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ctx {
    Top,
    Map,
    Gait,
    Stmts,
    /// Inside a block whose header could not be parsed and whose kind is unknown: skip quietly.
    Opaque,
}

enum Frame {
    Map(MapDef),
    Gait(GaitDef),
    Routine(RoutineDef),
    Mission(MissionDef),
    Repeat {
        count: Value,
        header: Span,
        body: Vec<Stmt>,
    },
    /// A block whose header failed to parse: its lines are parsed (in `ctx`) but dropped.
    Skip {
        ctx: Ctx,
        open: Span,
    },
}

impl Frame {
    fn ctx(&self) -> Ctx {
        match self {
            Frame::Map(_) => Ctx::Map,
            Frame::Gait(_) => Ctx::Gait,
            Frame::Routine(_) | Frame::Mission(_) | Frame::Repeat { .. } => Ctx::Stmts,
            Frame::Skip { ctx, .. } => *ctx,
        }
    }

    fn header(&self) -> Span {
        match self {
            Frame::Map(m) => m.header,
            Frame::Gait(g) => g.header,
            Frame::Routine(r) => r.header,
            Frame::Mission(m) => m.header,
            Frame::Repeat { header, .. } => *header,
            Frame::Skip { open, .. } => *open,
        }
    }
}

struct Driver<'t> {
    id: FileId,
    text: &'t str,
    fast_path: bool,
    items: Vec<Item>,
    stack: Vec<Frame>,
    diags: Vec<Diagnostic>,
}

/// Deepest block nesting accepted (mission → repeat → repeat …).
pub const MAX_DEPTH: usize = 32;

type PestResult<'i> = Result<pest::iterators::Pairs<'i, Rule>, Box<pest::error::Error<Rule>>>;

impl<'t> Driver<'t> {
    fn ctx(&self) -> Ctx {
        self.stack.last().map_or(Ctx::Top, Frame::ctx)
    }

    fn run(&mut self) {
        let text = self.text;
        let mut pos = 0;
        loop {
            pos = skip_trivia(text, pos);
            if pos >= text.len() {
                break;
            }
            let ctx = self.ctx();
            if ctx == Ctx::Opaque {
                pos = self.skip_line(pos, Ctx::Opaque);
                continue;
            }
            if ctx == Ctx::Stmts
                && self.fast_path
                && let Some((stmt, end)) = fast::stmt(self.id, text, pos)
            {
                self.push_stmt(stmt);
                pos = end;
                continue;
            }
            let rest = &text[pos..];
            match parse_rule(ctx, rest, first_word(rest)) {
                Ok(mut pairs) => {
                    let Some(line) = pairs.next() else { break };
                    let consumed = line.as_span().end();
                    self.line(pos, line);
                    if consumed == 0 {
                        // Cannot happen with the grammar's rules (each consumes a token), but never loop.
                        pos = self.skip_line(pos, ctx);
                    } else {
                        pos += consumed;
                    }
                }
                Err(err) => {
                    self.syntax_error(ctx, pos, &err);
                    pos = self.skip_line(pos, ctx);
                }
            }
        }
        // Unclosed blocks at the end of the file.
        while let Some(frame) = self.stack.pop() {
            let header = frame.header();
            if !matches!(frame, Frame::Skip { .. }) {
                let end = Span::new(self.id, text.len(), text.len());
                self.diags.push(
                    Diagnostic::error("E0002", "this block is never closed", header, "block opened here")
                        .with_related(end, "the file ends here")
                        .with_help("add a `}` to close the block"),
                );
            }
            self.finish(frame, Span::new(self.id, text.len(), text.len()));
        }
    }

    /// Skip to the end of the current line after an error, keeping the block stack in step with any
    /// braces on it. Returns the new position.
    fn skip_line(&mut self, pos: usize, ctx: Ctx) -> usize {
        let bytes = self.text.as_bytes();
        let mut i = pos;
        let mut in_str = false;
        let first_word: String =
            self.text[pos..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        while i < bytes.len() && bytes[i] != b'\n' {
            match bytes[i] {
                b'"' => in_str = !in_str,
                b'#' if !in_str => {
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                    break;
                }
                b'{' if !in_str => {
                    let inner = match (ctx, first_word.as_str()) {
                        (Ctx::Top, "mission" | "routine") => Ctx::Stmts,
                        (Ctx::Top, "map") => Ctx::Map,
                        (Ctx::Top, "gait") => Ctx::Gait,
                        (Ctx::Top, _) | (Ctx::Opaque, _) => Ctx::Opaque,
                        (c, _) => c,
                    };
                    self.stack.push(Frame::Skip { ctx: inner, open: Span::new(self.id, i, i + 1) });
                }
                b'}' if !in_str => {
                    let close = Span::new(self.id, i, i + 1);
                    self.close(close);
                }
                _ => {}
            }
            i += 1;
        }
        i
    }

    fn syntax_error(&mut self, ctx: Ctx, pos: usize, err: &pest::error::Error<Rule>) {
        let at = match err.location {
            pest::error::InputLocation::Pos(p) => pos + p,
            pest::error::InputLocation::Span((s, _)) => pos + s,
        }
        .min(self.text.len());
        let (found, found_end) = found_token(self.text, at);
        let span = Span::new(self.id, at, found_end);
        let line_start = pos;
        let line_end = self.text[pos..].find('\n').map_or(self.text.len(), |n| pos + n);
        let line_text = &self.text[line_start..line_end];

        // A command written where it does not belong (e.g. `walk` at top level or in a map).
        if matches!(ctx, Ctx::Top | Ctx::Map | Ctx::Gait)
            && let Ok(mut pairs) = WalkParser::parse(Rule::stmt_line, line_text)
            && let Some(stmt) = pairs.next().and_then(|l| l.into_inner().next())
            && stmt.as_rule() != Rule::close
            && stmt.clone().into_inner().next().is_some_and(|s| s.as_rule() != Rule::unknown_stmt)
        {
            let word_end =
                line_text.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(line_text.len());
            let word = &line_text[..word_end];
            let (place, help) = match ctx {
                Ctx::Top => ("at the top level", "commands go inside a `mission` or `routine` block"),
                Ctx::Map => ("inside a map", "a map lists features (`box`, `strip`, `platform`, `stairs`, `polygon`)"),
                _ => ("inside a gait", "a gait lists parameters such as `step_length 0.16 m`"),
            };
            self.diags.push(
                Diagnostic::error(
                    "E0004",
                    format!("the command `{word}` cannot appear {place}"),
                    Span::new(self.id, line_start, line_start + word_end),
                    "not allowed here",
                )
                .with_help(help),
            );
            return;
        }

        let expected = expected_list(err);
        let message = if expected.is_empty() {
            format!("unexpected {found}")
        } else {
            format!("expected {expected}, found {found}")
        };
        let mut d = Diagnostic::error("E0001", message, span, "unexpected here");
        if at == line_start && ctx == Ctx::Top {
            let word = found.trim_matches('`');
            if let Some(s) = suggest::closest(word, ["use", "map", "gait", "routine", "mission"]) {
                d = d.with_help(format!("did you mean `{s}`?"));
            } else {
                d = d.with_help("a file holds `use`, `map`, `gait`, `routine` and `mission` declarations");
            }
        } else if let Some(h) = unterminated_string(self.text, line_start, line_end) {
            d = Diagnostic::error(
                "E0005",
                "unterminated string",
                Span::new(self.id, h, line_end),
                "this string has no closing `\"`",
            )
            .with_help("strings end on the same line with `\"`");
        }
        self.diags.push(d);
    }

    fn close(&mut self, close: Span) {
        match self.stack.pop() {
            Some(frame) => self.finish(frame, close),
            None => self.diags.push(
                Diagnostic::error("E0003", "unmatched closing brace", close, "no block is open here")
                    .with_help("remove this `}` or add the block header it closes"),
            ),
        }
    }

    /// A block ends (at `close`): attach it to its parent.
    fn finish(&mut self, frame: Frame, close: Span) {
        match frame {
            Frame::Map(mut m) => {
                m.span = m.header.cover(close);
                self.items.push(Item::Map(m));
            }
            Frame::Gait(mut g) => {
                g.span = g.header.cover(close);
                self.items.push(Item::Gait(g));
            }
            Frame::Routine(mut r) => {
                r.span = r.header.cover(close);
                r.close = close;
                self.items.push(Item::Routine(r));
            }
            Frame::Mission(mut m) => {
                m.span = m.header.cover(close);
                m.close = close;
                self.items.push(Item::Mission(m));
            }
            Frame::Repeat { count, header, body } => {
                let stmt = Stmt { kind: StmtKind::Repeat { count, body, close }, with: Vec::new(), span: header };
                self.push_stmt(stmt);
            }
            Frame::Skip { .. } => {}
        }
    }

    fn push_stmt(&mut self, stmt: Stmt) {
        match self.stack.last_mut() {
            Some(Frame::Routine(r)) => r.body.push(stmt),
            Some(Frame::Mission(m)) => m.body.push(stmt),
            Some(Frame::Repeat { body, .. }) => body.push(stmt),
            _ => {}
        }
    }

    /// Refuse blocks nested deeper than [`MAX_DEPTH`] (keeps every later pass's recursion bounded).
    fn too_deep(&mut self, header: Span) -> bool {
        if self.stack.len() < MAX_DEPTH {
            return false;
        }
        self.diags.push(
            Diagnostic::error(
                "E0006",
                "blocks are nested too deeply",
                header,
                format!("block number {} opened here", self.stack.len() + 1),
            )
            .with_help(format!("at most {MAX_DEPTH} blocks may be nested; move the inner part into a routine")),
        );
        self.stack.push(Frame::Skip { ctx: Ctx::Opaque, open: header });
        true
    }

    /// Handle one successfully parsed line (`base` is its offset in the file).
    fn line(&mut self, base: usize, line: Pair<'_, Rule>) {
        let Some(inner) = line.into_inner().find(|p| p.as_rule() != Rule::EOI) else { return };
        self.construct(base, inner);
    }

    /// Handle one construct (a line's content) whose spans are relative to `base`.
    fn construct(&mut self, base: usize, inner: Pair<'_, Rule>) {
        let b = Builder { id: self.id, base, text: &self.text[base..] };
        match inner.as_rule() {
            Rule::close => self.close(b.span(inner.as_span())),
            Rule::use_decl => self.items.push(Item::Use(b.use_decl(inner))),
            Rule::map_open => {
                let (m, open) = b.map_open(inner);
                if open {
                    self.stack.push(Frame::Map(m));
                } else {
                    self.items.push(Item::Map(m));
                }
            }
            Rule::gait_open => self.stack.push(Frame::Gait(b.gait_open(inner))),
            Rule::routine_open => self.stack.push(Frame::Routine(b.routine_open(inner))),
            Rule::mission_open => self.stack.push(Frame::Mission(b.mission_open(inner))),
            Rule::feature => {
                let f = b.feature(inner);
                if let Some(Frame::Map(m)) = self.stack.last_mut() {
                    m.features.push(f);
                }
            }
            Rule::param_list => {
                let params = b.param_list(inner);
                if let Some(Frame::Gait(g)) = self.stack.last_mut() {
                    g.params.extend(params);
                }
            }
            Rule::repeat_open => {
                let header = b.span(inner.as_span());
                if self.too_deep(header) {
                    return;
                }
                let count = inner.into_inner().find(|p| p.as_rule() == Rule::value).map(|v| b.value(v));
                if let Some(count) = count {
                    self.stack.push(Frame::Repeat { count, header, body: Vec::new() });
                }
            }
            Rule::stmt => {
                if let Some(s) = inner.into_inner().next().and_then(|s| b.stmt(s)) {
                    self.push_stmt(s);
                }
            }
            Rule::stand
            | Rule::walk
            | Rule::turn
            | Rule::sidestep
            | Rule::climb
            | Rule::step_platform
            | Rule::kick
            | Rule::navigate => {
                if let Some(s) = b.stmt(inner) {
                    self.push_stmt(s);
                }
            }
            _ => {}
        }
    }
}

fn parse_rule<'i>(ctx: Ctx, input: &'i str, word: &str) -> PestResult<'i> {
    let rule = match ctx {
        Ctx::Top | Ctx::Opaque => Rule::top_line,
        Ctx::Map => Rule::map_line,
        Ctx::Gait => Rule::gait_line,
        Ctx::Stmts => match word {
            "stand" => Rule::stand_line,
            "walk" => Rule::walk_line,
            "turn" => Rule::turn_line,
            "sidestep" => Rule::sidestep_line,
            "climb" => Rule::climb_line,
            "step" => Rule::step_line,
            "kick" => Rule::kick_line,
            "navigate" => Rule::navigate_line,
            _ => Rule::stmt_line,
        },
    };
    WalkParser::parse(rule, input).map_err(Box::new)
}

/// The word a line starts with (letters, digits, `_`).
fn first_word(s: &str) -> &str {
    let end = s.bytes().position(|b| !(b.is_ascii_alphanumeric() || b == b'_')).unwrap_or(s.len());
    &s[..end]
}

/// Skip whitespace, newlines, `;` and comments.
fn skip_trivia(text: &str, mut pos: usize) -> usize {
    let bytes = text.as_bytes();
    while pos < bytes.len() {
        match bytes[pos] {
            b' ' | b'\t' | b'\r' | b'\n' | b';' => pos += 1,
            b'#' => {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
            }
            _ => break,
        }
    }
    pos
}

/// Every comment (outside strings), in order.
pub fn scan_comments(id: FileId, text: &str) -> Vec<Span> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_str = false;
    while i < bytes.len() {
        match bytes[i] {
            b'"' => in_str = !in_str,
            b'\n' => in_str = false,
            b'#' if !in_str => {
                let start = i;
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                let end = text[start..i].trim_end().len() + start;
                out.push(Span::new(id, start, end));
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Length of `s` without a trailing comment and trailing whitespace (`#` inside strings kept).
fn trimmed_len(s: &str) -> usize {
    let mut in_str = false;
    let mut end = s.len();
    for (i, b) in s.bytes().enumerate() {
        match b {
            b'"' => in_str = !in_str,
            b'#' if !in_str => {
                end = i;
                break;
            }
            _ => {}
        }
    }
    s[..end].trim_end().len()
}

/// Offset of a `"` on the line that is never closed.
fn unterminated_string(text: &str, start: usize, end: usize) -> Option<usize> {
    let mut open = None;
    for (i, c) in text[start..end].char_indices() {
        match c {
            '"' => open = if open.is_some() { None } else { Some(start + i) },
            '#' if open.is_none() => break,
            _ => {}
        }
    }
    open
}

/// The token at `at`, quoted, and where it ends.
fn found_token(text: &str, at: usize) -> (String, usize) {
    let rest = &text[at..];
    match rest.chars().next() {
        None => ("end of file".to_string(), at),
        Some('\n') | Some('\r') => ("end of line".to_string(), at),
        Some(c) if c.is_alphanumeric() || c == '_' || c == '.' => {
            let len = rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.')).unwrap_or(rest.len());
            (format!("`{}`", &rest[..len]), at + len)
        }
        Some(c) => (format!("`{c}`"), at + c.len_utf8()),
    }
}

fn rule_name(rule: Rule) -> Option<String> {
    let s = match rule {
        Rule::value | Rule::pose | Rule::quantity => "a value",
        Rule::number => "a number",
        Rule::unit => "a unit",
        Rule::ident | Rule::name => "a name",
        Rule::string => "a string",
        Rule::open => "`{`",
        Rule::close => "`}`",
        Rule::EOI => "end of line",
        Rule::use_decl => "`use`",
        Rule::map_open => "`map`",
        Rule::gait_open => "`gait`",
        Rule::routine_open => "`routine`",
        Rule::mission_open => "`mission`",
        Rule::module_kind => "`robot`, `gait`, `map` or `routines`",
        Rule::stmt | Rule::unknown_stmt => "a command",
        Rule::repeat_open => "`repeat`",
        Rule::param | Rule::param_list => "a parameter",
        Rule::switch => "`on` or `off`",
        Rule::feature | Rule::feature_item => "a map feature",
        Rule::feature_prop | Rule::prop_kw => "a feature property",
        Rule::side => "`left` or `right`",
        Rule::updown => "`up` or `down`",
        Rule::walk_dir => "a direction",
        Rule::with_clause => "`with`",
        Rule::nav_opt => "`planner` or `deadline`",
        Rule::arg => "an argument",
        Rule::param_decl => "a parameter declaration",
        Rule::map_size => "a map size",
        Rule::map_from => "`from`",
        Rule::map_origin => "`origin`",
        _ => {
            let dbg = format!("{rule:?}");
            return dbg.strip_prefix("kw_").map(|k| format!("`{k}`"));
        }
    };
    Some(s.to_string())
}

fn expected_list(err: &pest::error::Error<Rule>) -> String {
    let pest::error::ErrorVariant::ParsingError { positives, .. } = &err.variant else { return String::new() };
    let mut names: Vec<String> = positives.iter().filter_map(|r| rule_name(*r)).collect();
    names.sort();
    names.dedup();
    match names.len() {
        0 => String::new(),
        1 => names.remove(0),
        n => {
            let last = names.pop().unwrap_or_default();
            let _ = n;
            format!("{} or {}", names.join(", "), last)
        }
    }
}

/// Turns pest pairs (spans relative to `base`) into AST nodes.
struct Builder<'t> {
    id: FileId,
    base: usize,
    /// The text being parsed (from `base`).
    text: &'t str,
}

impl Builder<'_> {
    /// The span of a pair, without the whitespace and comment pest's implicit skipping leaves at
    /// the end of a rule that ends in an optional part.
    fn span(&self, s: pest::Span<'_>) -> Span {
        let len = trimmed_len(s.as_str());
        Span::new(self.id, self.base + s.start(), self.base + s.start() + len)
    }

    fn ident(&self, p: Pair<'_, Rule>) -> Ident {
        Ident { name: p.as_str().to_string(), span: self.span(p.as_span()) }
    }

    fn value(&self, p: Pair<'_, Rule>) -> Value {
        let span = self.span(p.as_span());
        let Some(inner) = p.into_inner().next() else {
            return Value::Str { text: String::new(), span };
        };
        match inner.as_rule() {
            Rule::quantity => {
                let mut it = inner.into_inner();
                let num = it.next();
                let text = num.as_ref().map_or("0", |n| n.as_str()).to_string();
                let number = text.parse::<f64>().unwrap_or(f64::NAN);
                let unit = it.next().map(|u| self.ident(u));
                Value::Quantity { number, text, unit, span }
            }
            Rule::pose => {
                let mut vals = inner.into_inner().filter(|p| p.as_rule() == Rule::value).map(|v| self.value(v));
                let x = vals.next().unwrap_or(Value::Str { text: String::new(), span });
                let y = vals.next().unwrap_or(Value::Str { text: String::new(), span });
                let facing = vals.next().map(Box::new);
                Value::Pose { x: Box::new(x), y: Box::new(y), facing, span }
            }
            Rule::string => {
                let text = inner.into_inner().next().map_or("", |b| b.as_str()).to_string();
                Value::Str { text, span }
            }
            Rule::switch => Value::Switch { on: inner.as_str().starts_with("on"), span },
            _ => Value::Name(self.ident(inner)),
        }
    }

    fn param_value(&self, p: Pair<'_, Rule>) -> Value {
        if p.as_rule() == Rule::switch {
            Value::Switch { on: p.as_str() == "on", span: self.span(p.as_span()) }
        } else {
            self.value(p)
        }
    }

    fn param_list(&self, p: Pair<'_, Rule>) -> Vec<Param> {
        p.into_inner()
            .filter(|q| q.as_rule() == Rule::param)
            .filter_map(|q| {
                let span = self.span(q.as_span());
                let mut it = q.into_inner();
                let name = self.ident(it.next()?);
                let value = self.param_value(it.next()?);
                Some(Param { name, value, span })
            })
            .collect()
    }

    fn use_decl(&self, p: Pair<'_, Rule>) -> UseDecl {
        let span = self.span(p.as_span());
        let mut kind = None;
        let mut target = None;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::string => {
                    let text = q.clone().into_inner().next().map_or("", |b| b.as_str()).to_string();
                    target = Some(UseTarget::File { path: text, span: self.span(q.as_span()) });
                }
                Rule::module_kind => {
                    kind = Some(match q.as_str() {
                        "robot" => ModuleKind::Robot,
                        "gait" => ModuleKind::Gait,
                        "map" => ModuleKind::Map,
                        _ => ModuleKind::Routines,
                    })
                }
                Rule::name => {
                    target = Some(UseTarget::Module { kind: kind.unwrap_or(ModuleKind::Routines), name: self.ident(q) })
                }
                _ => {}
            }
        }
        UseDecl { target: target.unwrap_or(UseTarget::File { path: String::new(), span }), span }
    }

    fn map_open(&self, p: Pair<'_, Rule>) -> (MapDef, bool) {
        let header = self.span(p.as_span());
        let mut name = Ident { name: String::new(), span: header };
        let mut source = None;
        let mut origin = None;
        let mut open = false;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => name = self.ident(q),
                Rule::map_size => {
                    let mut v = q.into_inner().filter(|r| r.as_rule() == Rule::value).map(|r| self.value(r));
                    let (Some(x), Some(y), Some(resolution)) = (v.next(), v.next(), v.next()) else { continue };
                    source = Some(MapSource::Size { x, y, resolution });
                }
                Rule::map_from => {
                    let span = self.span(q.as_span());
                    let (mut yaml, mut heights, mut max_height) = (None, None, None);
                    let mut after = Rule::kw_from;
                    for r in q.into_inner() {
                        match r.as_rule() {
                            Rule::kw_from | Rule::kw_heights | Rule::kw_max_height => after = r.as_rule(),
                            Rule::string => {
                                let text = r.clone().into_inner().next().map_or("", |b| b.as_str()).to_string();
                                let v = Value::Str { text, span: self.span(r.as_span()) };
                                if after == Rule::kw_from { yaml = Some(v) } else { heights = Some(v) }
                            }
                            Rule::value => max_height = Some(self.value(r)),
                            _ => {}
                        }
                    }
                    let yaml = yaml.unwrap_or(Value::Str { text: String::new(), span });
                    source = Some(MapSource::File { yaml, heights, max_height, span });
                }
                Rule::map_origin => origin = q.into_inner().find(|r| r.as_rule() == Rule::value).map(|r| self.value(r)),
                Rule::open => open = true,
                _ => {}
            }
        }
        let source = source.unwrap_or(MapSource::File {
            yaml: Value::Str { text: String::new(), span: header },
            heights: None,
            max_height: None,
            span: header,
        });
        let m = MapDef { name, source, origin, features: Vec::new(), header, has_body: open, span: header };
        (m, open)
    }

    fn gait_open(&self, p: Pair<'_, Rule>) -> GaitDef {
        let header = self.span(p.as_span());
        let mut names = p.into_inner().filter(|q| q.as_rule() == Rule::name).map(|q| self.ident(q));
        let name = names.next().unwrap_or(Ident { name: String::new(), span: header });
        let extends = names.next();
        GaitDef { name, extends, params: Vec::new(), header, span: header }
    }

    fn routine_open(&self, p: Pair<'_, Rule>) -> RoutineDef {
        let header = self.span(p.as_span());
        let mut name = Ident { name: String::new(), span: header };
        let mut params = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => name = self.ident(q),
                Rule::param_decl => {
                    let span = self.span(q.as_span());
                    let mut it = q.into_inner();
                    let (Some(n), Some(t)) = (it.next(), it.next()) else { continue };
                    let default = it.next().map(|v| self.value(v));
                    params.push(ParamDecl { name: self.ident(n), ty: self.ident(t), default, span });
                }
                _ => {}
            }
        }
        RoutineDef { name, params, body: Vec::new(), header, close: header, span: header }
    }

    fn mission_open(&self, p: Pair<'_, Rule>) -> MissionDef {
        let header = self.span(p.as_span());
        let mut name = Ident { name: String::new(), span: header };
        let (mut map, mut start, mut gait) = (None, None, None);
        let mut after = Rule::kw_mission;
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::kw_mission | Rule::kw_on | Rule::kw_start | Rule::kw_gait => after = q.as_rule(),
                Rule::name => match after {
                    Rule::kw_on => map = Some(self.ident(q)),
                    Rule::kw_gait => gait = Some(self.ident(q)),
                    _ => name = self.ident(q),
                },
                Rule::value => start = Some(self.value(q)),
                _ => {}
            }
        }
        MissionDef { name, map, start, gait, body: Vec::new(), header, close: header, span: header }
    }

    fn feature(&self, p: Pair<'_, Rule>) -> FeatureDef {
        let span = self.span(p.as_span());
        let mut kind = Ident { name: String::new(), span };
        let mut points = Vec::new();
        let mut props = Vec::new();
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::name => kind = self.ident(q),
                Rule::feature_item => {
                    let Some(r) = q.into_inner().next() else { continue };
                    if r.as_rule() == Rule::feature_prop {
                        let mut it = r.into_inner();
                        let (Some(k), Some(v)) = (it.next(), it.next()) else { continue };
                        let key = self.ident(k);
                        // `at (x, y) facing 90 deg`: the `facing` belongs to the feature, not the point.
                        let facing_kw = v
                            .clone()
                            .into_inner()
                            .next()
                            .filter(|p| p.as_rule() == Rule::pose)
                            .and_then(|p| p.into_inner().find(|q| q.as_rule() == Rule::kw_facing))
                            .map(|q| self.span(q.as_span()));
                        match (self.value(v), facing_kw) {
                            (Value::Pose { x, y, facing: Some(f), span }, Some(kw)) => {
                                let before = &self.text[span.start as usize - self.base..kw.start as usize - self.base];
                                let pend = span.start as usize + before.trim_end().len();
                                let pspan = Span::new(span.file, span.start as usize, pend);
                                props.push(FeatureProp { key, value: Value::Pose { x, y, facing: None, span: pspan } });
                                props.push(FeatureProp {
                                    key: Ident { name: "facing".to_string(), span: kw },
                                    value: *f,
                                });
                            }
                            (value, _) => props.push(FeatureProp { key, value }),
                        }
                    } else {
                        points.push(self.value(r));
                    }
                }
                _ => {}
            }
        }
        FeatureDef { kind, points, props, span }
    }

    fn side(&self, p: &Pair<'_, Rule>) -> (Side, Span) {
        let side = if p.as_str().starts_with("left") { Side::Left } else { Side::Right };
        (side, self.span(p.as_span()))
    }

    /// A statement from the pair of one `stmt` alternative (`walk`, `call`, …).
    fn stmt(&self, s: Pair<'_, Rule>) -> Option<Stmt> {
        let span = self.span(s.as_span());
        let rule = s.as_rule();
        let parts: Vec<Pair<'_, Rule>> = s.into_inner().collect();
        let mut with = Vec::new();
        let mut values = Vec::new();
        for q in &parts {
            match q.as_rule() {
                Rule::with_clause => {
                    if let Some(list) = q.clone().into_inner().find(|r| r.as_rule() == Rule::param_list) {
                        with = self.param_list(list);
                    }
                }
                Rule::value => values.push(self.value(q.clone())),
                _ => {}
            }
        }
        let first_value = || values.first().cloned();
        let kind = match rule {
            Rule::stand => StmtKind::Stand { duration: first_value()? },
            Rule::walk => {
                let dir = parts.iter().find(|q| q.as_rule() == Rule::walk_dir).map(|d| {
                    let dspan = self.span(d.as_span());
                    let text = d.as_str();
                    let w = if text.starts_with("forward") {
                        WalkDir::Forward
                    } else if text.starts_with("backward") {
                        WalkDir::Backward
                    } else if text.starts_with("left") {
                        WalkDir::Left
                    } else if text.starts_with("right") {
                        WalkDir::Right
                    } else {
                        let v = d.clone().into_inner().find(|r| r.as_rule() == Rule::value).map(|r| self.value(r));
                        WalkDir::Angle(v.unwrap_or(Value::Str { text: String::new(), span: dspan }))
                    };
                    (w, dspan)
                });
                StmtKind::Walk { distance: first_value()?, dir }
            }
            Rule::turn => {
                let side = parts.iter().find(|q| q.as_rule() == Rule::side).map(|q| self.side(q));
                StmtKind::Turn { side, angle: first_value()? }
            }
            Rule::sidestep => {
                let side = parts.iter().find(|q| q.as_rule() == Rule::side).map(|q| self.side(q))?;
                StmtKind::Sidestep { side, distance: first_value()? }
            }
            Rule::climb => {
                let up = parts.iter().find(|q| q.as_rule() == Rule::updown).is_some_and(|q| q.as_str() == "up");
                StmtKind::Stairs { up, count: first_value()? }
            }
            Rule::step_platform => StmtKind::Platform { up: parts.iter().any(|q| q.as_rule() == Rule::kw_onto) },
            Rule::kick => {
                let foot = parts.iter().find(|q| q.as_rule() == Rule::side).map(|q| self.side(q))?;
                let has_strength = parts.iter().any(|q| q.as_rule() == Rule::kw_strength);
                let (strength, toward) = if has_strength {
                    (values.first().cloned(), values.get(1).cloned()?)
                } else {
                    (None, values.first().cloned()?)
                };
                StmtKind::Kick { foot, strength, toward }
            }
            Rule::navigate => {
                let mut opts = Vec::new();
                for q in parts.iter().filter(|q| q.as_rule() == Rule::nav_opt) {
                    let ospan = self.span(q.as_span());
                    let mut it = q.clone().into_inner();
                    let kw = it.next()?;
                    let arg = it.next()?;
                    if kw.as_rule() == Rule::kw_planner {
                        opts.push((NavOpt::Planner(self.ident(arg)), ospan));
                    } else {
                        opts.push((NavOpt::Deadline(self.value(arg)), ospan));
                    }
                }
                StmtKind::Navigate { goal: first_value()?, opts }
            }
            Rule::gait_switch => {
                let n = parts.iter().find(|q| q.as_rule() == Rule::name)?;
                StmtKind::GaitSwitch { name: self.ident(n.clone()) }
            }
            Rule::set_stmt => {
                let list = parts.iter().find(|q| q.as_rule() == Rule::param_list)?;
                StmtKind::Set { params: self.param_list(list.clone()) }
            }
            Rule::call => {
                let name = self.ident(parts.iter().find(|q| q.as_rule() == Rule::ident)?.clone());
                let args = parts
                    .iter()
                    .filter(|q| q.as_rule() == Rule::arg)
                    .filter_map(|q| {
                        let aspan = self.span(q.as_span());
                        let mut it = q.clone().into_inner().peekable();
                        let name = if it.peek().is_some_and(|r| r.as_rule() == Rule::name) {
                            it.next().map(|r| self.ident(r))
                        } else {
                            None
                        };
                        let value = self.value(it.next()?);
                        Some(Arg { name, value, span: aspan })
                    })
                    .collect();
                StmtKind::Call { name, args }
            }
            Rule::unknown_stmt => {
                let n = parts.iter().find(|q| q.as_rule() == Rule::ident)?;
                let rest = parts.iter().find(|q| q.as_rule() == Rule::rest_of_line).map_or("", |r| r.as_str().trim());
                StmtKind::Unknown { name: self.ident(n.clone()), rest: rest.to_string() }
            }
            _ => return None,
        };
        Some(Stmt { kind, with, span })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Parsed {
        parse(FileId(0), text)
    }

    #[test]
    fn design_example_parses_without_errors() {
        let text = include_str!("../../examples/design_illustration.walk");
        let p = parse_str(text);
        assert!(p.diagnostics.is_empty(), "{:#?}", p.diagnostics);
        assert_eq!(p.file.items.len(), 5);
        let Item::Mission(m) = &p.file.items[4] else { panic!("expected a mission") };
        assert_eq!(m.body.len(), 5);
        assert_eq!(m.map.as_ref().map(|i| i.name.as_str()), Some("arena"));
    }

    #[test]
    fn spans_point_at_the_source_text() {
        let text = "mission m {\n  walk 0.64 m with step_length 0.16 m\n}\n";
        let p = parse_str(text);
        let Item::Mission(m) = &p.file.items[0] else { panic!() };
        let s = &m.body[0];
        assert_eq!(&text[s.span.range()], "walk 0.64 m with step_length 0.16 m");
        let StmtKind::Walk { distance, .. } = &s.kind else { panic!() };
        assert_eq!(&text[distance.span().range()], "0.64 m");
        assert_eq!(&text[s.with[0].value.span().range()], "0.16 m");
    }

    #[test]
    fn recovers_at_statement_level_and_reports_every_bad_line() {
        let text = "mission m {\n  walk\n  turn left 90 deg\n  kick up\n  stand 1 s\n}\n";
        let p = parse_str(text);
        assert_eq!(p.diagnostics.len(), 2, "{:#?}", p.diagnostics);
        assert!(p.diagnostics.iter().all(|d| d.code == "E0001"));
        let Item::Mission(m) = &p.file.items[0] else { panic!() };
        assert_eq!(m.body.len(), 2, "the two good statements survive");
    }

    #[test]
    fn unclosed_and_unmatched_braces() {
        let p = parse_str("mission m {\n  walk 1 m\n");
        assert_eq!(p.diagnostics[0].code, "E0002");
        let p = parse_str("}\n");
        assert_eq!(p.diagnostics[0].code, "E0003");
    }

    #[test]
    fn one_line_blocks_and_semicolons() {
        let p = parse_str("mission m { repeat 2 { walk 1 m; turn left 90 deg } }");
        assert!(p.diagnostics.is_empty(), "{:#?}", p.diagnostics);
        let Item::Mission(m) = &p.file.items[0] else { panic!() };
        let StmtKind::Repeat { body, .. } = &m.body[0].kind else { panic!() };
        assert_eq!(body.len(), 2);
    }

    #[test]
    fn never_panics_on_garbage() {
        for text in ["{{{{", "}}}}", "mission", "\"", "map m 5 x", "é€ 5 m", "mission m { walk 1e9999 m }", "\u{0}"]
        {
            let _ = parse_str(text);
        }
    }

    #[test]
    fn spans_exclude_trailing_whitespace_and_comments() {
        // Found by the fuzzer: a rule ending in an optional part kept the skipped comment.
        let text = "map a 5 m x 5 m resolution 1 cm {\n  box at (1 m, 1 m) size (2 m, 2 m)   # c\n}\nmission m {\n  walk 1 m   # d\n}\n";
        let p = parse_str(text);
        let Item::Map(m) = &p.file.items[0] else { panic!() };
        assert_eq!(&text[m.features[0].span.range()], "box at (1 m, 1 m) size (2 m, 2 m)");
        assert_eq!(&text[m.features[0].props[1].value.span().range()], "(2 m, 2 m)");
        let Item::Mission(mi) = &p.file.items[1] else { panic!() };
        assert_eq!(&text[mi.body[0].span.range()], "walk 1 m");
    }

    #[test]
    fn comments_are_collected() {
        let text = "# head\nuse robot thbip2 # trailing\n";
        let p = parse_str(text);
        let c: Vec<&str> = p.file.comments.iter().map(|s| &text[s.range()]).collect();
        assert_eq!(c, vec!["# head", "# trailing"]);
    }
}

/// The fast path (`fast.rs`) must build exactly the tree and diagnostics of the pest grammar.
#[cfg(test)]
mod fast_path_tests {
    use super::*;
    use std::path::{Path, PathBuf};

    fn both(text: &str) {
        let fast = parse_with(FileId(0), text, true);
        let pest = parse_with(FileId(0), text, false);
        assert_eq!(fast.file, pest.file, "tree differs for:\n{text}");
        assert_eq!(
            format!("{:?}", fast.diagnostics),
            format!("{:?}", pest.diagnostics),
            "diagnostics differ for:\n{text}"
        );
    }

    fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                files_under(&p, out);
            } else {
                out.push(p);
            }
        }
    }

    #[test]
    fn fast_path_agrees_with_pest_on_examples_goldens_stdlib_and_fuzz_corpus() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut files = Vec::new();
        for dir in ["examples", "stdlib", "tests/golden", "fuzz/corpus", "fuzz/seeds", "fuzz/artifacts"] {
            files_under(&root.join(dir), &mut files);
        }
        files.sort();
        let mut walk_files = 0;
        let mut fast_lines = 0;
        for f in &files {
            let Ok(bytes) = std::fs::read(f) else { continue };
            // The fuzz target reads its input as lossy UTF-8; do the same.
            let text = String::from_utf8_lossy(&bytes);
            both(&text);
            if f.extension().is_some_and(|e| e == "walk") {
                walk_files += 1;
            }
            fast_lines += text.lines().filter(|l| fast::stmt(FileId(0), l.trim_start(), 0).is_some()).count();
        }
        assert!(walk_files >= 70, "only {walk_files} .walk files found");
        assert!(fast_lines >= 50, "only {fast_lines} lines took the fast path");
    }

    #[test]
    fn fast_path_agrees_with_pest_on_edge_cases() {
        let lines = [
            "walk 0.32 m",
            "walk 0.32m",
            "walk 1.",
            "walk 1.5.3 m",
            "walk .5 m",
            "walk -1 m",
            "walk +2 cm",
            "walk 1 m/s",
            "walk 1 cm/s",
            "walk 1 meters",
            "walk 1 mm # c",
            "walk 1 m#c",
            "walk 1 m;walk 2 m; stand 1 s",
            "walk 1 m}",
            "walk 1 m }",
            "walk\t1\tm\t",
            "walk 1 m\r",
            "walk\r1 m",
            "walk 1 m forward",
            "walk 1 m with step_length 0.1 m",
            "walk 1",
            "walk",
            "walk m",
            "walk 1 at",
            "walk 1 m m",
            "walk 1 é",
            "walk 1 m é",
            "walker 1 m",
            "walk_1 1 m",
            "stand 500 ms",
            "stand 2 s",
            "stand 2 %",
            "stand 5 deg/s",
            "turn left 30 deg  # a comment",
            "turn right 30 deg",
            "turn 30 deg",
            "turn left30 deg",
            "turn left, 30 deg",
            "turn leftish 30 deg",
            "turn up 30 deg",
            "turn left 30 rad/s",
            "sidestep right 5 cm",
            "sidestep 5 cm",
            "sidestep left 5",
            "climb stairs up 3",
            "climb stairs down 3",
            "climb stairs down 3 steps",
            "climb stairs sideways 3",
            "climb stair up 3",
            "climb stairs up 3#x",
            "climb stairs up -3",
            "climb stairs up 3 m",
            "kick right strength 80 % toward 0 deg",
            "navigate to (2.00 m, 2.00 m) facing 90 deg planner astar deadline 200 ms",
            "walk 0.48 m with step_length 0.12 m, cycle 2 s",
            "walk 0.48 m with step_length 0.12 m,cycle 2 s",
            "walk 0.48 m with step_length 0.12 m , cycle 2 s",
            "walk 0.48 m with step_length 0.12 m,",
            "walk 0.48 m with step_length 0.12 m cycle 2 s",
            "walk 0.48 m with",
            "walk 0.48 m with 5 m",
            "walk 0.48 m with with 5 m",
            "walk 0.48 m with sole level",
            "walk 0.48 m with foot_lift 3 cm # c",
            "walk 0.48 m withx 3 cm",
            "walk 1 m backward with single_support 70 %, double_support 30 %",
            "walk 1 m backward",
            "walk 1 m forward;",
            "walk 1 m left",
            "walk 1 m right }",
            "walk 1 m direction 30 deg",
            "walk 1 m backwards",
            "walk 1 m backward forward",
            "stand 1 s with zmp_margin 1 cm",
            "turn left 30 deg with cycle 1 s",
            "climb stairs up 3 with foot_lift 5 cm",
            "sidestep left 5 cm with step_length 5 cm",
            "kick right toward 0 deg",
            "kick left strength 80 % toward 10 deg",
            "kick left strength 80 % toward 10 deg with cycle 2 s",
            "kick left strength 80 %toward 10 deg",
            "kick left strength 80 % towards 10 deg",
            "kick left toward",
            "kick toward 0 deg",
            "kick left strength toward 0 deg",
            "kick left toward 0 deg strength 80 %",
            "navigate to (2.00 m, 2.00 m)",
            "navigate to (2.00 m,2.00 m)facing 90 deg",
            "navigate to ( 2 m , 2 m ) facing 90 deg planner rrt",
            "navigate to (2 m, 2 m) facing 90 deg planner astar deadline 200 ms with cycle 2 s",
            "navigate to (2 m, 2 m) deadline 200 ms planner auto # c",
            "navigate to (2 m, 2 m) planner 3",
            "navigate to (2 m, 2 m) planner a* deadline 1 s",
            "navigate to (2 m, 2 m) planner",
            "navigate to (2 m, 2 m) deadline",
            "navigate to (2 m, 2 m) facing",
            "navigate to (2 m, 2 m) facing north",
            "navigate to (2 m, 2 m, 3 m)",
            "navigate to (2 m)",
            "navigate to (2 m, 2 m",
            "navigate to 2 m",
            "navigate to home",
            "navigate (2 m, 2 m)",
            "navigate to(2 m, 2 m)",
            "navigate to (2 m, 2 m)facing 9 deg",
            "navigate to (2 m, 2 m) planner astar planner rrt",
            "navigate to ((2 m, 2 m), 1 m)",
            "navigate to (2 m, 2 m) facing 90 deg planner astar deadline 200 ms;stand 1 s",
            "navigate to (2 m, 2 m) planner with cycle 2 s",
            "navigate to (2 m, 2 m) planner with with cycle 2 s",
            "walk 1 m)",
            "walk (1 m, 2 m)",
        ];
        for line in lines {
            both(&format!("mission m {{\n  {line}\n}}\n"));
            both(&format!("mission m {{ {line} }}"));
            both(&format!("mission m {{\n{line}"));
            both(&format!("routine r() {{\n  repeat 2 {{\n    {line}\n  }}\n}}\nmission m {{\n  r()\n}}\n"));
            // Outside a statement block the fast path must not be used at all.
            both(&format!("{line}\n"));
            both(&format!("map a 5 m x 5 m resolution 1 cm {{\n  {line}\n}}\n"));
        }
        let all = lines.join("\n  ");
        both(&format!("mission m {{\n  {all}\n}}\n"));
    }

    #[test]
    fn fast_path_takes_the_simple_forms_and_declines_the_rest() {
        for line in ["walk 0.32 m", "turn left 30 deg  # c", "stand 500 ms", "sidestep right 5 cm", "climb stairs up 3"]
        {
            assert!(fast::stmt(FileId(0), line, 0).is_some(), "{line}");
        }
        for line in [
            "walk 1 m with step_length 0.12 m, cycle 2 s",
            "walk 1 m backward",
            "kick left toward 0 deg",
            "navigate to (2.00 m, 2.00 m) facing 90 deg planner astar deadline 200 ms",
        ] {
            assert!(fast::stmt(FileId(0), line, 0).is_some(), "{line}");
        }
        for line in
            ["walk 1 m direction 9 deg", "walk 1 meters", "walk 1 m with sole level", "walk 1m", "turn left30 deg"]
        {
            assert!(fast::stmt(FileId(0), line, 0).is_none(), "{line}");
        }
    }
}
