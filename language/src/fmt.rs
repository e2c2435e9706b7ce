//! The canonical layout (`thbipc fmt`): one construct per line, two-space indentation, single spaces
//! between words, a space between a number and its unit, `, ` between list items, at most one blank
//! line where the source had blank lines, comments kept (own-line comments at the indentation of
//! what follows them, trailing comments two spaces after their line). Idempotent.

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::parser;
use crate::source::FileId;

/// Format `text`, or return its syntax errors (a file that does not parse is left alone).
pub fn format(text: &str) -> Result<String, Vec<Diagnostic>> {
    let parsed = parser::parse(FileId(0), text);
    if !parsed.diagnostics.is_empty() {
        return Err(parsed.diagnostics);
    }
    Ok(format_file(&parsed.file, text))
}

struct Line {
    indent: usize,
    text: String,
    start: usize,
    end: usize,
    is_close: bool,
    trailing: Vec<String>,
}

/// Format a parsed file; `text` is its source (for comments and blank lines).
pub fn format_file(file: &File, text: &str) -> String {
    let mut lines = Vec::new();
    for item in &file.items {
        item_lines(item, &mut lines);
    }
    lines.sort_by_key(|l| l.start);

    // Entries in source order: constructs and own-line comments.
    enum Entry {
        Line(usize),
        Comment { text: String, start: usize, end: usize },
    }
    let mut comments: Vec<(usize, usize)> = Vec::new();
    for c in &file.comments {
        let (cs, ce) = (c.start as usize, c.end as usize);
        // Trailing if it follows a construct on the same source line.
        let host = lines.iter().rposition(|l| l.end <= cs);
        match host {
            Some(h) if !text[lines[h].end..cs].contains('\n') => {
                lines[h].trailing.push(text[cs..ce].to_string());
            }
            _ => comments.push((cs, ce)),
        }
    }
    let mut entries: Vec<(usize, Entry)> = lines.iter().enumerate().map(|(i, l)| (l.start, Entry::Line(i))).collect();
    for (cs, ce) in comments {
        entries.push((cs, Entry::Comment { text: text[cs..ce].to_string(), start: cs, end: ce }));
    }
    entries.sort_by_key(|(s, _)| *s);

    let mut out = String::new();
    let mut prev_end: Option<usize> = None;
    for idx in 0..entries.len() {
        let (start, end) = match &entries[idx].1 {
            Entry::Line(i) => (lines[*i].start, lines[*i].end),
            Entry::Comment { start, end, .. } => (*start, *end),
        };
        if let Some(pe) = prev_end
            && pe <= start
            && has_blank_line(&text[pe..start])
        {
            out.push('\n');
        }
        match &entries[idx].1 {
            Entry::Line(i) => {
                let l = &lines[*i];
                push_indent(&mut out, l.indent);
                out.push_str(&l.text);
                for t in &l.trailing {
                    out.push_str("  ");
                    out.push_str(t);
                }
                out.push('\n');
            }
            Entry::Comment { text: c, .. } => {
                // The indentation of the next construct (inside a block when it is the closing brace).
                let indent = entries[idx + 1..]
                    .iter()
                    .find_map(|(_, e)| match e {
                        Entry::Line(i) => Some(lines[*i].indent + usize::from(lines[*i].is_close)),
                        _ => None,
                    })
                    .unwrap_or(0);
                push_indent(&mut out, indent);
                out.push_str(c);
                out.push('\n');
            }
        }
        prev_end = Some(end);
    }
    out
}

fn has_blank_line(between: &str) -> bool {
    let parts: Vec<&str> = between.split('\n').collect();
    parts.len() > 2 && parts[1..parts.len() - 1].iter().any(|p| p.trim().is_empty())
}

fn push_indent(out: &mut String, n: usize) {
    for _ in 0..n {
        out.push_str("  ");
    }
}

fn line(lines: &mut Vec<Line>, indent: usize, text: String, start: u32, end: u32) {
    lines.push(Line { indent, text, start: start as usize, end: end as usize, is_close: false, trailing: Vec::new() });
}

fn close(lines: &mut Vec<Line>, indent: usize, at: u32) {
    lines.push(Line {
        indent,
        text: "}".to_string(),
        start: at as usize,
        end: at as usize + 1,
        is_close: true,
        trailing: Vec::new(),
    });
}

fn item_lines(item: &Item, lines: &mut Vec<Line>) {
    match item {
        Item::Use(u) => {
            let t = match &u.target {
                UseTarget::Module { kind, name } => format!("use {} {}", kind.keyword(), name.name),
                UseTarget::File { path, .. } => format!("use \"{path}\""),
            };
            line(lines, 0, t, u.span.start, u.span.end);
        }
        Item::Map(m) => {
            let mut t = format!("map {}", m.name.name);
            match &m.source {
                MapSource::Size { x, y, resolution } => {
                    t += &format!(" {} x {} resolution {}", value(x), value(y), value(resolution));
                }
                MapSource::File { yaml, heights, max_height, .. } => {
                    t += &format!(" from {}", value(yaml));
                    if let Some(h) = heights {
                        t += &format!(" heights {}", value(h));
                    }
                    if let Some(h) = max_height {
                        t += &format!(" max_height {}", value(h));
                    }
                }
            }
            if let Some(o) = &m.origin {
                t += &format!(" origin {}", value(o));
            }
            if m.has_body {
                t += " {";
            }
            line(lines, 0, t, m.header.start, m.header.end);
            for f in &m.features {
                let mut t = f.kind.name.clone();
                for p in &f.points {
                    t += " ";
                    t += &value(p);
                }
                for p in &f.props {
                    t += &format!(" {} {}", p.key.name, value(&p.value));
                }
                line(lines, 1, t, f.span.start, f.span.end);
            }
            if m.has_body {
                close(lines, 0, m.span.end.saturating_sub(1));
            }
        }
        Item::Gait(g) => {
            let mut t = format!("gait {}", g.name.name);
            if let Some(b) = &g.extends {
                t += &format!(" extends {}", b.name);
            }
            line(lines, 0, t + " {", g.header.start, g.header.end);
            for p in &g.params {
                line(lines, 1, param(p), p.span.start, p.span.end);
            }
            close(lines, 0, g.span.end.saturating_sub(1));
        }
        Item::Routine(r) => {
            let params: Vec<String> = r
                .params
                .iter()
                .map(|p| match &p.default {
                    Some(d) => format!("{}: {} = {}", p.name.name, p.ty.name, value(d)),
                    None => format!("{}: {}", p.name.name, p.ty.name),
                })
                .collect();
            line(lines, 0, format!("routine {}({}) {{", r.name.name, params.join(", ")), r.header.start, r.header.end);
            stmts(&r.body, 1, lines);
            close(lines, 0, r.close.start);
        }
        Item::Mission(m) => {
            let mut t = format!("mission {}", m.name.name);
            if let Some(map) = &m.map {
                t += &format!(" on {}", map.name);
            }
            if let Some(s) = &m.start {
                t += &format!(" start {}", value(s));
            }
            if let Some(g) = &m.gait {
                t += &format!(" gait {}", g.name);
            }
            line(lines, 0, t + " {", m.header.start, m.header.end);
            stmts(&m.body, 1, lines);
            close(lines, 0, m.close.start);
        }
    }
}

fn stmts(body: &[Stmt], indent: usize, lines: &mut Vec<Line>) {
    for s in body {
        if let StmtKind::Repeat { count, body, close: c } = &s.kind {
            line(lines, indent, format!("repeat {} {{", value(count)), s.span.start, s.span.end);
            stmts(body, indent + 1, lines);
            close(lines, indent, c.start);
            continue;
        }
        let mut t = stmt_text(&s.kind);
        if !s.with.is_empty() {
            t += " with ";
            t += &s.with.iter().map(param).collect::<Vec<_>>().join(", ");
        }
        line(lines, indent, t, s.span.start, s.span.end);
    }
}

fn side(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
    }
}

fn stmt_text(k: &StmtKind) -> String {
    match k {
        StmtKind::Stand { duration } => format!("stand {}", value(duration)),
        StmtKind::Walk { distance, dir } => {
            let d = match dir {
                None => String::new(),
                Some((WalkDir::Forward, _)) => " forward".into(),
                Some((WalkDir::Backward, _)) => " backward".into(),
                Some((WalkDir::Left, _)) => " left".into(),
                Some((WalkDir::Right, _)) => " right".into(),
                Some((WalkDir::Angle(v), _)) => format!(" direction {}", value(v)),
            };
            format!("walk {}{d}", value(distance))
        }
        StmtKind::Turn { side: s, angle } => match s {
            Some((s, _)) => format!("turn {} {}", side(*s), value(angle)),
            None => format!("turn {}", value(angle)),
        },
        StmtKind::Sidestep { side: s, distance } => format!("sidestep {} {}", side(s.0), value(distance)),
        StmtKind::Stairs { up, count } => format!("climb stairs {} {}", if *up { "up" } else { "down" }, value(count)),
        StmtKind::Platform { up } => format!("step {} platform", if *up { "onto" } else { "off" }),
        StmtKind::Kick { foot, strength, toward } => {
            let st = strength.as_ref().map(|v| format!(" strength {}", value(v))).unwrap_or_default();
            format!("kick {}{st} toward {}", side(foot.0), value(toward))
        }
        StmtKind::Navigate { goal, opts } => {
            let mut t = format!("navigate to {}", value(goal));
            for (o, _) in opts {
                match o {
                    NavOpt::Planner(p) => t += &format!(" planner {}", p.name),
                    NavOpt::Deadline(d) => t += &format!(" deadline {}", value(d)),
                }
            }
            t
        }
        StmtKind::Repeat { count, .. } => format!("repeat {} {{", value(count)),
        StmtKind::GaitSwitch { name } => format!("gait {}", name.name),
        StmtKind::Set { params } => format!("set {}", params.iter().map(param).collect::<Vec<_>>().join(", ")),
        StmtKind::Call { name, args } => {
            let a: Vec<String> = args
                .iter()
                .map(|a| match &a.name {
                    Some(n) => format!("{}: {}", n.name, value(&a.value)),
                    None => value(&a.value),
                })
                .collect();
            format!("{}({})", name.name, a.join(", "))
        }
        // Unknown commands never reach the formatter (they are check errors, not syntax errors), but
        // keep the word so nothing is lost.
        StmtKind::Unknown { name, rest } if rest.is_empty() => name.name.clone(),
        StmtKind::Unknown { name, rest } => format!("{} {rest}", name.name),
    }
}

fn param(p: &Param) -> String {
    format!("{} {}", p.name.name, value(&p.value))
}

fn value(v: &Value) -> String {
    match v {
        Value::Quantity { text, unit, .. } => match unit {
            Some(u) => format!("{text} {}", u.name),
            None => text.clone(),
        },
        Value::Pose { x, y, facing, .. } => {
            let mut t = format!("({}, {})", value(x), value(y));
            if let Some(f) = facing {
                t += &format!(" facing {}", value(f));
            }
            t
        }
        Value::Str { text, .. } => format!("\"{text}\""),
        Value::Name(id) => id.name.clone(),
        Value::Switch { on, .. } => if *on { "on" } else { "off" }.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_layout_keeps_comments_and_is_idempotent() {
        let src = "# head\nuse robot   thbip2\n\n\n\nmission m   on a start (1m,2m) facing 90deg{   # trailing\n# inside\nwalk 1m;turn left 90 deg\n    repeat 2 { stand 1s }\n  # before close\n}\n";
        let out = format(src).unwrap();
        let expect = "# head\nuse robot thbip2\n\nmission m on a start (1 m, 2 m) facing 90 deg {  # trailing\n  # inside\n  walk 1 m\n  turn left 90 deg\n  repeat 2 {\n    stand 1 s\n  }\n  # before close\n}\n";
        assert_eq!(out, expect);
        assert_eq!(format(&out).unwrap(), out);
    }

    #[test]
    fn unknown_commands_survive_formatting() {
        // `wlak 1 m` is a check error, not a syntax error: fmt must not drop its text silently.
        let out = format("mission m {\n  wlak 1 m\n}\n").unwrap();
        assert_eq!(out, "mission m {\n  wlak 1 m\n}\n");
    }

    #[test]
    fn refuses_files_with_syntax_errors() {
        assert!(format("mission m {\n  walk\n}\n").is_err());
    }
}
