//! The examples of `docs/errors/` (what `thbipc explain` prints) do what they say: every
//! ```` ```walk ```` block holding a mission under `## Example` in `EXXXX.md` is checked and
//! compiled and its diagnostics include `EXXXX`; one under `## How to fix` checks and compiles
//! without errors. Blocks that
//! show part of a program (a module, a map file, a robot config) use a plain fence.

use compiler::pipeline::{CompileOptions, compile};
use language::{RealFs, SourceDb, check_source};
use std::path::Path;

/// The ```` ```walk ```` blocks of a Markdown text, each with the `## ` section it is in.
fn walk_blocks(md: &str) -> Vec<(String, String)> {
    let mut blocks = Vec::new();
    let mut section = String::new();
    let mut current: Option<String> = None;
    for line in md.lines() {
        match (&mut current, line.trim_end()) {
            (None, l) if l.starts_with("## ") => section = l[3..].to_string(),
            (None, "```walk") => current = Some(String::new()),
            (Some(_), "```") => blocks.extend(current.take().map(|b| (section.clone(), b))),
            (Some(b), l) => {
                b.push_str(l);
                b.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

/// Every error code the example produces, front end and compiler.
fn codes_of(example: &str) -> Vec<&'static str> {
    let mut db = SourceDb::new();
    let root = db.add("example.walk", example);
    let checked = check_source(&mut db, root, &RealFs);
    let mut codes: Vec<&'static str> = checked.diagnostics.iter().filter(|d| d.is_error()).map(|d| d.code).collect();
    for m in checked.program.iter().flat_map(|p| &p.missions) {
        if let Err(ds) = compile(&db, m, &CompileOptions::default()) {
            codes.extend(ds.iter().filter(|d| d.is_error()).map(|d| d.code));
        }
    }
    codes
}

#[test]
fn every_walk_example_shows_its_code() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/errors");
    let mut entries: Vec<_> = std::fs::read_dir(&dir).expect("docs/errors").filter_map(|e| e.ok()).collect();
    entries.sort_by_key(|e| e.file_name());
    let (mut checked, mut failures) = (0, Vec::new());
    for e in entries {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(code) = name.strip_suffix(".md") else { continue };
        let md = std::fs::read_to_string(e.path()).expect("readable");
        for (section, block) in walk_blocks(&md).into_iter().filter(|(_, b)| b.contains("mission")) {
            // The example shows the error; the fix, when it is a whole mission, compiles.
            let is_example = match section.as_str() {
                "Example" => true,
                "How to fix" => false,
                _ => continue,
            };
            let codes = codes_of(&block);
            let shown = if is_example { codes.contains(&code) } else { codes.is_empty() };
            checked += 1;
            if !shown {
                failures.push(format!("{name} ({section}): got {codes:?} from\n{block}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(checked >= 20, "only {checked} examples found");
}
