//! Golden tests of the language front end.
//!
//! - `tests/golden/errors/NAME.walk` beside `NAME.stderr`: the rendered diagnostics (no colour,
//!   width 100, paths relative to `tests/golden/errors/`). Every case must be rejected.
//! - `tests/golden/fmt/NAME.walk` beside `NAME.fmt`: the canonical layout; formatting it again
//!   must not change it.
//!
//! Re-bless with `BLESS=1 cargo test -p thbipc-tests --test golden_language`.

use language::render::{self, Style};
use language::{Diagnostic, FileSystem, SourceDb};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn golden_dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(sub)
}

/// Files relative to one folder, so diagnostics print short, machine-independent paths.
struct RootedFs(PathBuf);

impl FileSystem for RootedFs {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(self.0.join(path))
    }
    fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        std::fs::read(self.0.join(path))
    }
}

fn check_case(dir: &Path, name: &str, text: &str) -> (SourceDb, Vec<Diagnostic>) {
    let mut db = SourceDb::new();
    let root = db.add(name, text);
    let checked = language::check_source(&mut db, root, &RootedFs(dir.to_path_buf()));
    (db, checked.diagnostics)
}

/// Compare `actual` with the file `expect`, or write it when `BLESS` is set.
fn check(actual: &str, expect: &Path) -> Result<(), String> {
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(expect, actual).map_err(|e| format!("{}: {e}", expect.display()))?;
        return Ok(());
    }
    let want = std::fs::read_to_string(expect).unwrap_or_default();
    if want == actual {
        Ok(())
    } else {
        Err(format!(
            "{} differs (re-bless with BLESS=1):\n--- expected\n{want}\n--- actual\n{actual}",
            expect.display()
        ))
    }
}

fn cases(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("golden folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "walk"))
        .collect();
    v.sort();
    v
}

#[test]
fn error_cases_render_as_blessed() {
    let dir = golden_dir("errors");
    let mut failures = Vec::new();
    for path in cases(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let (db, diags) = check_case(&dir, &name, &text);
        if !diags.iter().any(Diagnostic::is_error) {
            failures.push(format!("{name}: expected to be rejected, but it was accepted"));
            continue;
        }
        let rendered = render::human_all(&db, &diags, Style::PLAIN);
        if let Err(e) = check(&rendered, &path.with_extension("stderr")) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn error_cases_cover_every_language_code_and_codes_are_documented() {
    let dir = golden_dir("errors");
    let mut covered = BTreeSet::new();
    for path in cases(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let (_, diags) = check_case(&dir, &name, &text);
        covered.extend(diags.iter().map(|d| d.code.to_string()));
        // A case named after a code must produce it.
        let want = name[..5].to_ascii_uppercase();
        assert!(diags.iter().any(|d| d.code == want), "{name} does not produce {want}");
    }
    let used = codes_in_language_sources();
    assert!(used.len() >= 25, "found only {} codes in the sources", used.len());
    let docs = golden_dir("../../docs/errors");
    for code in &used {
        assert!(covered.contains(code), "no golden case produces {code}");
        let doc = std::fs::read_to_string(docs.join(format!("{code}.md")))
            .unwrap_or_else(|_| panic!("docs/errors/{code}.md is missing"));
        assert!(doc.starts_with(&format!("# {code}: ")), "docs/errors/{code}.md must start with `# {code}: <title>`");
    }
    assert!(cases(&dir).len() >= 40, "at least 40 error cases");
}

/// Every `"E0xxx"` string literal in `language/src`.
fn codes_in_language_sources() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut dirs = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("../language/src")];
    while let Some(dir) = dirs.pop() {
        for path in std::fs::read_dir(dir).unwrap().filter_map(Result::ok).map(|e| e.path()) {
            if path.is_dir() {
                dirs.push(path);
                continue;
            }
            // Skip unit tests: they build sample diagnostics with arbitrary codes.
            if path.extension().is_none_or(|x| x != "rs") || path.file_name().is_some_and(|n| n == "tests.rs") {
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&path) else { continue };
            let text = text.split("#[cfg(test)]").next().unwrap_or("");
            for (i, _) in text.match_indices("\"E0") {
                let code = &text[i + 1..(i + 6).min(text.len())];
                if code.len() == 5 && code[1..].chars().all(|c| c.is_ascii_digit()) && text[i + 6..].starts_with('"') {
                    out.insert(code.to_string());
                }
            }
        }
    }
    out
}

#[test]
fn fmt_cases_format_as_blessed_and_idempotently() {
    let dir = golden_dir("fmt");
    let mut failures = Vec::new();
    for path in cases(&dir) {
        let text = std::fs::read_to_string(&path).unwrap();
        let formatted = match language::fmt::format(&text) {
            Ok(f) => f,
            Err(d) => {
                failures.push(format!("{}: does not parse: {d:?}", path.display()));
                continue;
            }
        };
        if let Err(e) = check(&formatted, &path.with_extension("fmt")) {
            failures.push(e);
        }
        assert_eq!(language::fmt::format(&formatted).as_ref(), Ok(&formatted), "{}: not idempotent", path.display());
        // Formatting never changes what the mission means.
        let dir_fs = RootedFs(dir.clone());
        let mut a = SourceDb::new();
        let ra = a.add("x.walk", text.as_str());
        let mut b = SourceDb::new();
        let rb = b.add("x.walk", formatted.as_str());
        let pa = language::check_source(&mut a, ra, &dir_fs).program;
        let pb = language::check_source(&mut b, rb, &dir_fs).program;
        let strip = |p: Option<language::ir::Program>| {
            p.map(|p| {
                p.missions
                    .iter()
                    .map(|m| m.statements.iter().map(|s| format!("{:?}", s.motion)).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
        };
        assert_eq!(strip(pa), strip(pb), "{}: formatting changed the meaning", path.display());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn every_example_is_accepted() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let examples = cases(&dir);
    assert!(examples.len() >= 11);
    for path in examples {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut db = SourceDb::new();
        let root = db.add(name.as_str(), text);
        let checked = language::check_source(&mut db, root, &RootedFs(dir.clone()));
        assert!(
            checked.diagnostics.is_empty(),
            "{name}:\n{}",
            render::human_all(&db, &checked.diagnostics, Style::PLAIN)
        );
        let program = checked.program.expect("accepted");
        assert!(!program.missions.is_empty() && program.missions.iter().all(|m| !m.statements.is_empty()), "{name}");
    }
}

#[test]
fn turtlebot3_example_reads_the_real_map() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let text = std::fs::read_to_string(dir.join("navigate_turtlebot3.walk")).unwrap();
    let mut db = SourceDb::new();
    let root = db.add("navigate_turtlebot3.walk", text);
    let program = language::check_source(&mut db, root, &RootedFs(dir)).program.expect("accepted");
    let map = program.missions[0].map.as_ref().expect("a map");
    assert_eq!(map.resolution, 0.05);
    assert_eq!(map.origin, [-10.0, -10.0]);
    assert!((map.size[0] - 384.0 * 0.05).abs() < 1e-9 && (map.size[1] - 384.0 * 0.05).abs() < 1e-9);
    assert_eq!(map.file.as_ref().map(|f| f.max_height), Some(1.0));
}
