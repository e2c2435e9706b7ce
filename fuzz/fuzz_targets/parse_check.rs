//! Parse, check, format and render arbitrary text: nothing may panic, and formatting must be
//! idempotent on whatever it accepts.
#![no_main]

use language::render::{self, Style};
use language::{FileSystem, SourceDb};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// No local files: `use "…"` and map files fail with diagnostics; the stdlib is still there.
struct NoFiles;

impl FileSystem for NoFiles {
    fn read(&self, _path: &Path) -> std::io::Result<String> {
        Err(std::io::Error::new(std::io::ErrorKind::NotFound, "no files while fuzzing"))
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut db = SourceDb::new();
    let root = db.add("fuzz.walk", text);
    // A low expansion limit keeps each run fast; the limit itself is what is being exercised.
    let options = language::Options { max_statements: 2_000 };
    let checked = language::check_source_with(&mut db, root, &NoFiles, options);
    for d in &checked.diagnostics {
        let _ = render::human(&db, d, Style::PLAIN);
        let _ = render::json(&db, d);
    }
    if let Ok(once) = language::fmt::format(text) {
        let twice = language::fmt::format(&once).expect("formatted output must parse");
        assert_eq!(once, twice, "fmt is not idempotent");
    }
});
