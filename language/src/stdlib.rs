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
