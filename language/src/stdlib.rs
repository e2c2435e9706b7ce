//! The standard library, embedded in the binary so `thbipc` works from any folder.

use include_dir::{Dir, include_dir};

static STDLIB: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/../stdlib");

/// A stdlib file by its path inside `stdlib/`, e.g. `robots/thbip2/thbip2.urdf`.
pub fn file(path: &str) -> Option<&'static str> {
    STDLIB.get_file(path).and_then(|f| f.contents_utf8())
}

/// Every stdlib file as `(path, contents)`, sorted by path (for hashing into provenance).
pub fn files() -> Vec<(&'static str, &'static [u8])> {
    let mut out = Vec::new();
    collect(&STDLIB, &mut out);
    out.sort_by_key(|(p, _)| *p);
    out
}

fn collect(dir: &'static Dir<'static>, out: &mut Vec<(&'static str, &'static [u8])>) {
    for f in dir.files() {
        if let Some(p) = f.path().to_str() {
            out.push((p, f.contents()));
        }
    }
    for d in dir.dirs() {
        collect(d, out);
    }
}

/// Whether `path` (e.g. `robots/thbip2`) is a folder of the stdlib.
pub fn has_dir(path: &str) -> bool {
    STDLIB.get_dir(path).is_some()
}

/// Names of the folders directly inside `path`, sorted (e.g. the robots).
pub fn subdirs(path: &str) -> Vec<&'static str> {
    let Some(dir) = STDLIB.get_dir(path) else { return Vec::new() };
    let mut out: Vec<&'static str> = dir.dirs().filter_map(|d| d.path().file_name()?.to_str()).collect();
    out.sort_unstable();
    out
}

/// Names of the `.walk` modules directly inside `path` (e.g. `gait` → `natural`, `level`), sorted.
pub fn modules(path: &str) -> Vec<&'static str> {
    let Some(dir) = STDLIB.get_dir(path) else { return Vec::new() };
    let mut out: Vec<&'static str> =
        dir.files().filter_map(|f| f.path().file_name()?.to_str()?.strip_suffix(".walk")).collect();
    out.sort_unstable();
    out
}
