//! Rendering diagnostics: miette's graphical report for people, JSON lines for tools.
//!
//! Labels in the primary label's file are drawn in its snippet; labels in other files are drawn as
//! related reports, each over its own file. Colour is used only when stderr is a terminal and neither
//! `NO_COLOR` nor `CI` is set; otherwise the output is plain Unicode at a fixed width.

use crate::diagnostic::{Diagnostic, Label, Severity};
use crate::source::{SourceDb, Span};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceSpan};
use std::fmt;
use std::io::IsTerminal;

/// How to draw human output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Style {
    pub color: bool,
    /// Wrap width in columns.
    pub width: usize,
}

impl Style {
    /// No colour, 100 columns: what golden tests and CI logs get.
    pub const PLAIN: Style = Style { color: false, width: 100 };

    /// The style for stderr: colour only on a terminal without `NO_COLOR`/`CI`.
    pub fn for_stderr() -> Style {
        let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
        let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty());
        if std::io::stderr().is_terminal() && !no_color && !ci {
            Style { color: true, width: 120 }
        } else {
            Style::PLAIN
        }
    }
}

/// One diagnostic as miette's graphical report (ends with a newline).
pub fn human(db: &SourceDb, d: &Diagnostic, style: Style) -> String {
    let theme = if style.color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
    let handler = GraphicalReportHandler::new_themed(theme).with_width(style.width).with_links(false);
    let report = Report::build(db, d);
    let mut out = String::new();
    if handler.render_report(&mut out, &report).is_err() {
        // Rendering into a String only fails on a formatting bug; fall back to one line.
        out = one_line(db, d);
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out
}

/// All diagnostics, rendered, separated by blank lines.
pub fn human_all(db: &SourceDb, diags: &[Diagnostic], style: Style) -> String {
    diags.iter().map(|d| human(db, d, style)).collect::<Vec<_>>().join("\n")
}

/// `file:line:col: error[E0001]: message` — a compact form.
pub fn one_line(db: &SourceDb, d: &Diagnostic) -> String {
    let (line, col) = line_col(db, d.primary.span);
    format!("{}:{line}:{col}: {}[{}]: {}", file_name(db, d.primary.span), severity(d.severity), d.code, d.message)
}

/// One JSON object (no newline) with code, severity, message, file, line, column, end_line,
/// end_column, label, related[] (file, line, column, end_line, end_column, label) and help.
pub fn json(db: &SourceDb, d: &Diagnostic) -> String {
    let mut obj = location(db, &d.primary);
    obj.insert("code".into(), d.code.into());
    obj.insert("severity".into(), severity(d.severity).into());
    obj.insert("message".into(), d.message.clone().into());
    let related: Vec<serde_json::Value> =
        d.related.iter().map(|l| serde_json::Value::Object(location(db, l))).collect();
    obj.insert("related".into(), related.into());
    obj.insert("help".into(), d.help.clone().map_or(serde_json::Value::Null, serde_json::Value::from));
    serde_json::Value::Object(obj).to_string()
}

/// Every diagnostic as one JSON line each (each line ends with a newline).
pub fn json_lines(db: &SourceDb, diags: &[Diagnostic]) -> String {
    diags.iter().map(|d| json(db, d) + "\n").collect()
}

fn location(db: &SourceDb, l: &Label) -> serde_json::Map<String, serde_json::Value> {
    let span = clamp(db, l.span);
    let (line, column) = line_col(db, span);
    let (end_line, end_column) = line_col(db, Span { start: span.end, ..span });
    let mut m = serde_json::Map::new();
    m.insert("file".into(), file_name(db, span).into());
    m.insert("line".into(), line.into());
    m.insert("column".into(), column.into());
    m.insert("end_line".into(), end_line.into());
    m.insert("end_column".into(), end_column.into());
    m.insert("label".into(), l.message.clone().into());
    m
}

fn line_col(db: &SourceDb, span: Span) -> (usize, usize) {
    if (span.file.0 as usize) < db.files().count() { db.line_col(span) } else { (1, 1) }
}

fn severity(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

fn file_name(db: &SourceDb, span: Span) -> String {
    if (span.file.0 as usize) < db.files().count() { db.file(span.file).name.clone() } else { "<unknown>".to_string() }
}

/// A span made safe for any renderer: inside its file and on character boundaries.
fn clamp(db: &SourceDb, span: Span) -> Span {
    if (span.file.0 as usize) >= db.files().count() {
        return Span { start: 0, end: 0, ..span };
    }
    let text = &db.file(span.file).text;
    let fix = |mut i: usize| {
        i = i.min(text.len());
        while i > 0 && !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let start = fix(span.start as usize);
    let end = fix(span.end as usize).max(start);
    Span::new(span.file, start, end)
}

/// A diagnostic in miette's terms, over one file.
#[derive(Debug)]
struct Report {
    code: Option<String>,
    message: String,
    severity: miette::Severity,
    help: Option<String>,
    src: NamedSource<String>,
    labels: Vec<LabeledSpan>,
    related: Vec<Report>,
}

impl Report {
    fn build(db: &SourceDb, d: &Diagnostic) -> Report {
        let primary = clamp(db, d.primary.span);
        let src = source(db, primary);
        let mut labels =
            vec![LabeledSpan::new_primary_with_span(Some(d.primary.message.clone()), source_span(primary))];
        let mut related = Vec::new();
        for l in &d.related {
            let s = clamp(db, l.span);
            if s.file == primary.file {
                labels.push(LabeledSpan::new_with_span(Some(l.message.clone()), source_span(s)));
            } else {
                let (line, col) = line_col(db, s);
                related.push(Report {
                    code: None,
                    message: format!("{} ({}:{line}:{col})", l.message, file_name(db, s)),
                    severity: miette::Severity::Advice,
                    help: None,
                    src: source(db, s),
                    labels: vec![LabeledSpan::new_primary_with_span(Some(l.message.clone()), source_span(s))],
                    related: Vec::new(),
                });
            }
        }
        Report {
            code: Some(d.code.to_string()),
            message: d.message.clone(),
            severity: match d.severity {
                Severity::Error => miette::Severity::Error,
                Severity::Warning => miette::Severity::Warning,
            },
            help: d.help.clone(),
            src,
            labels,
            related,
        }
    }
}

fn source(db: &SourceDb, span: Span) -> NamedSource<String> {
    if (span.file.0 as usize) >= db.files().count() {
        return NamedSource::new("<unknown>", String::new());
    }
    let f = db.file(span.file);
    NamedSource::new(f.name.clone(), f.text.clone())
}

fn source_span(s: Span) -> SourceSpan {
    SourceSpan::new((s.start as usize).into(), (s.end - s.start) as usize)
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Report {}

impl miette::Diagnostic for Report {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.code.as_ref().map(|c| Box::new(c) as Box<dyn fmt::Display>)
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(self.severity)
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.src)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }
    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(self.related.iter().map(|r| r as &dyn miette::Diagnostic)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::FileId;

    fn sample() -> (SourceDb, Diagnostic) {
        let mut db = SourceDb::new();
        let a = db.add("a.walk", "mission m {\n  walk 0.16\n}\n");
        let b = db.add("<stdlib>/gait/natural.walk", "gait natural {\n}\n");
        let d = Diagnostic::error("E0201", "needs a unit", Span::new(a, 19, 23), "bare number")
            .with_related(Span::new(b, 5, 12), "gait here")
            .with_help("did you mean `0.16 m`?");
        (db, d)
    }

    #[test]
    fn json_has_every_field_with_one_based_positions() {
        let (db, d) = sample();
        let v: serde_json::Value = serde_json::from_str(&json(&db, &d)).unwrap();
        assert_eq!(v["code"], "E0201");
        assert_eq!(v["severity"], "error");
        assert_eq!(v["file"], "a.walk");
        assert_eq!((v["line"].as_u64(), v["column"].as_u64()), (Some(2), Some(8)));
        assert_eq!((v["end_line"].as_u64(), v["end_column"].as_u64()), (Some(2), Some(12)));
        assert_eq!(v["label"], "bare number");
        assert_eq!(v["related"][0]["file"], "<stdlib>/gait/natural.walk");
        assert_eq!(v["help"], "did you mean `0.16 m`?");
    }

    #[test]
    fn plain_human_output_has_no_escape_codes_and_shows_both_files() {
        let (db, d) = sample();
        let out = human(&db, &d, Style::PLAIN);
        assert!(!out.contains('\u{1b}'), "{out}");
        assert!(out.contains("E0201") && out.contains("a.walk:2:8") && out.contains("natural.walk"), "{out}");
        assert!(out.contains("did you mean `0.16 m`?"));
    }

    #[test]
    fn out_of_range_spans_do_not_panic() {
        let mut db = SourceDb::new();
        let a = db.add("é.walk", "é");
        for span in [Span::new(a, 1, 1), Span::new(a, 0, 99), Span::new(FileId(7), 0, 1)] {
            let d = Diagnostic::error("E0001", "x", span, "y");
            let _ = human(&db, &d, Style::PLAIN);
            let _ = json(&db, &d);
        }
    }
}
