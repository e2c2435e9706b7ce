//! A fast path for the commonest statement lines, `KEYWORD [SIDE] NUMBER [UNIT] … [with NAME QUANTITY, …]`:
//! `walk 0.32 m`, `turn left 30 deg  # …`, `stand 500 ms`, `sidestep right 5 cm`, `climb stairs up 3`,
//! `walk 1 m backward with cycle 2 s`, `kick right strength 80 % toward 0 deg`,
//! `navigate to (2 m, 2 m) facing 90 deg planner astar deadline 200 ms`.
//!
//! The pest grammar stays the parser of record: this recogniser accepts only lines whose parse by
//! the grammar is obvious, builds exactly the tree the pest path builds (same spans, same text), and
//! declines (returns `None`) on anything else, which then goes to pest. The parser tests run both
//! paths over every example, golden input and fuzz seed and require identical trees.

use crate::ast::{Ident, NavOpt, Param, Side, Stmt, StmtKind, Value, WalkDir};
use crate::source::{FileId, Span};

/// The units the grammar's `unit` rule lists by name (any other word goes to pest).
const UNITS: [&str; 12] = ["m/s", "cm/s", "deg/s", "rad/s", "%", "mm", "ms", "m", "cm", "deg", "rad", "s"];

/// Try the fast path on the statement starting at `pos` (the first byte of its keyword). Returns the
/// statement and the position pest's line rule would stop at (after a `;`, before a newline or `}`).
pub(super) fn stmt(id: FileId, text: &str, pos: usize) -> Option<(Stmt, usize)> {
    let mut c = Cursor { b: text.as_bytes(), i: pos };
    let kw = c.word();
    let kind = match kw {
        "stand" => StmtKind::Stand { duration: c.spaced_quantity(id, text)? },
        "walk" => {
            let distance = c.spaced_quantity(id, text)?;
            let save = c.i;
            let dir = if c.spaces().is_some() {
                let start = c.i;
                let dir = match c.word() {
                    "forward" => Some(WalkDir::Forward),
                    "backward" => Some(WalkDir::Backward),
                    "left" => Some(WalkDir::Left),
                    "right" => Some(WalkDir::Right),
                    _ => None,
                };
                dir.map(|d| (d, Span::new(id, start, c.i)))
            } else {
                None
            };
            if dir.is_none() {
                c.i = save;
            }
            StmtKind::Walk { distance, dir }
        }
        "turn" => {
            c.spaces()?;
            let save = c.i;
            let side = c.side(id);
            if side.is_none() {
                c.i = save;
                StmtKind::Turn { side: None, angle: c.quantity(id, text)? }
            } else {
                StmtKind::Turn { side, angle: c.spaced_quantity(id, text)? }
            }
        }
        "sidestep" => {
            c.spaces()?;
            let side = c.side(id)?;
            StmtKind::Sidestep { side, distance: c.spaced_quantity(id, text)? }
        }
        "climb" => {
            c.spaces()?;
            if c.word() != "stairs" {
                return None;
            }
            c.spaces()?;
            let up = match c.word() {
                "up" => true,
                "down" => false,
                _ => return None,
            };
            StmtKind::Stairs { up, count: c.spaced_quantity(id, text)? }
        }
        "kick" => {
            c.spaces()?;
            let foot = c.side(id)?;
            c.spaces()?;
            let strength = match c.word() {
                "strength" => {
                    let v = c.spaced_quantity(id, text)?;
                    c.spaces()?;
                    if c.word() != "toward" {
                        return None;
                    }
                    Some(v)
                }
                "toward" => None,
                _ => return None,
            };
            StmtKind::Kick { foot, strength, toward: c.spaced_quantity(id, text)? }
        }
        "navigate" => {
            c.spaces()?;
            if c.word() != "to" {
                return None;
            }
            c.spaces()?;
            let goal = c.pose(id, text)?;
            let mut opts = Vec::new();
            loop {
                let save = c.i;
                if c.spaces().is_none() {
                    break;
                }
                let start = c.i;
                match c.word() {
                    "planner" => {
                        c.spaces()?;
                        let nstart = c.i;
                        if !c.peek().is_some_and(|&b| b.is_ascii_alphabetic() || b == b'_') {
                            return None;
                        }
                        let name = c.word();
                        if !ends_token(c.peek()) {
                            return None;
                        }
                        let name = Ident { name: name.to_string(), span: Span::new(id, nstart, c.i) };
                        opts.push((NavOpt::Planner(name), Span::new(id, start, c.i)));
                    }
                    "deadline" => {
                        let v = c.spaced_quantity(id, text)?;
                        opts.push((NavOpt::Deadline(v), Span::new(id, start, c.i)));
                    }
                    _ => {
                        c.i = save;
                        break;
                    }
                }
            }
            StmtKind::Navigate { goal, opts }
        }
        _ => return None,
    };
    let with = c.with_clause(id, text)?;
    let end = c.i;
    let consumed = c.line_end()?;
    Some((Stmt { kind, with, span: Span::new(id, pos, end) }, consumed))
}

struct Cursor<'b> {
    b: &'b [u8],
    i: usize,
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Bytes that may follow a token on a fast-path line: whitespace, a comment, or a line's end.
fn ends_token(b: Option<&u8>) -> bool {
    matches!(b, None | Some(b' ' | b'\t' | b'\r' | b'\n' | b'#' | b';' | b'}' | b',' | b')'))
}

impl<'b> Cursor<'b> {
    fn peek(&self) -> Option<&u8> {
        self.b.get(self.i)
    }

    /// A word of letters, digits and `_` (empty if none), as text.
    fn word(&mut self) -> &'b str {
        let start = self.i;
        while self.peek().is_some_and(|&b| is_ident(b)) {
            self.i += 1;
        }
        // Only ASCII bytes were consumed, so this is a char boundary.
        std::str::from_utf8(&self.b[start..self.i]).unwrap_or("")
    }

    /// One or more spaces or tabs (the only separators the fast path accepts between tokens).
    fn spaces(&mut self) -> Option<()> {
        let start = self.i;
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.i += 1;
        }
        (self.i > start).then_some(())
    }

    /// `left` or `right` as a whole word.
    fn side(&mut self, id: FileId) -> Option<(Side, Span)> {
        let start = self.i;
        let side = match self.word() {
            "left" => Side::Left,
            "right" => Side::Right,
            _ => return None,
        };
        Some((side, Span::new(id, start, self.i)))
    }

    fn spaced_quantity(&mut self, id: FileId, text: &str) -> Option<Value> {
        self.spaces()?;
        self.quantity(id, text)
    }

    /// `NUMBER` or `NUMBER UNIT` (unit one of [`UNITS`], after at least one space), ending the line's
    /// content or followed by whitespace.
    fn quantity(&mut self, id: FileId, text: &str) -> Option<Value> {
        let start = self.i;
        if matches!(self.peek(), Some(b'-' | b'+')) {
            self.i += 1;
        }
        self.digits()?;
        if self.peek() == Some(&b'.') {
            self.i += 1;
            self.digits()?;
        }
        let num_end = self.i;
        if !ends_token(self.peek()) {
            return None;
        }
        let num_text = &text[start..num_end];
        let number = num_text.parse::<f64>().unwrap_or(f64::NAN);
        let save = self.i;
        let unit = if self.spaces().is_some() && self.peek().is_some_and(|b| !ends_token(Some(b))) {
            let ustart = self.i;
            while !ends_token(self.peek()) {
                self.i += 1;
            }
            let u = &text[ustart..self.i];
            if !UNITS.contains(&u) {
                return None;
            }
            Some(Ident { name: u.to_string(), span: Span::new(id, ustart, self.i) })
        } else {
            self.i = save;
            None
        };
        let end = self.i;
        Some(Value::Quantity { number, text: num_text.to_string(), unit, span: Span::new(id, start, end) })
    }

    /// An optional ` with NAME QUANTITY (, NAME QUANTITY)*`; `None` if it starts but is not of that form.
    fn with_clause(&mut self, id: FileId, text: &str) -> Option<Vec<Param>> {
        let save = self.i;
        if self.spaces().is_none() || self.word() != "with" {
            self.i = save;
            return Some(Vec::new());
        }
        let mut params = Vec::new();
        loop {
            self.spaces()?;
            let start = self.i;
            if !self.peek().is_some_and(|&b| b.is_ascii_alphabetic() || b == b'_') {
                return None;
            }
            let name = self.word();
            let name = Ident { name: name.to_string(), span: Span::new(id, start, self.i) };
            let value = self.spaced_quantity(id, text)?;
            params.push(Param { name, value, span: Span::new(id, start, self.i) });
            let after = self.i;
            while matches!(self.peek(), Some(b' ' | b'\t')) {
                self.i += 1;
            }
            if self.peek() == Some(&b',') {
                self.i += 1;
                // `spaces` above needs one; a comma may be followed directly by the next name.
                if !matches!(self.peek(), Some(b' ' | b'\t')) {
                    return None;
                }
            } else {
                self.i = after;
                return Some(params);
            }
        }
    }

    /// Spaces or tabs, possibly none.
    fn blanks(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.i += 1;
        }
    }

    /// `(QUANTITY, QUANTITY)` with an optional ` facing QUANTITY`.
    fn pose(&mut self, id: FileId, text: &str) -> Option<Value> {
        let start = self.i;
        if self.peek() != Some(&b'(') {
            return None;
        }
        self.i += 1;
        self.blanks();
        let x = self.quantity(id, text)?;
        self.blanks();
        if self.peek() != Some(&b',') {
            return None;
        }
        self.i += 1;
        self.blanks();
        let y = self.quantity(id, text)?;
        self.blanks();
        if self.peek() != Some(&b')') {
            return None;
        }
        self.i += 1;
        let save = self.i;
        let facing = if self.spaces().is_some() && self.word() == "facing" {
            Some(Box::new(self.spaced_quantity(id, text)?))
        } else {
            self.i = save;
            None
        };
        Some(Value::Pose { x: Box::new(x), y: Box::new(y), facing, span: Span::new(id, start, self.i) })
    }

    fn digits(&mut self) -> Option<()> {
        let start = self.i;
        while self.peek().is_some_and(u8::is_ascii_digit) {
            self.i += 1;
        }
        (self.i > start).then_some(())
    }

    /// Trailing whitespace and an optional comment, then the line's end: returns where pest's line
    /// rule stops (after `;`, at a newline, `}` or the end of the input), or `None` if more follows.
    fn line_end(&mut self) -> Option<usize> {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\r')) {
            self.i += 1;
        }
        if self.peek() == Some(&b'#') {
            while self.peek().is_some_and(|&b| b != b'\n') {
                self.i += 1;
            }
        }
        match self.peek() {
            None | Some(b'\n' | b'}') => Some(self.i),
            Some(b';') => Some(self.i + 1),
            Some(_) => None,
        }
    }
}
