//! `thbipc explain CODE`: print the long explanation of a diagnostic code, compiled in from
//! `docs/errors/*.md`.

use super::{EXIT_OK, EXIT_USAGE};
use include_dir::{Dir, include_dir};

static DOCS: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/../docs/errors");

/// Every documented code, sorted.
pub fn codes() -> Vec<&'static str> {
    let mut v: Vec<&'static str> =
        DOCS.files().filter_map(|f| f.path().file_name()?.to_str()?.strip_suffix(".md")).collect();
    v.sort_unstable();
    v
}

/// The Markdown explanation of `code` (case-insensitive, `E0103` or `0103`).
pub fn explanation(code: &str) -> Option<&'static str> {
    let c = code.trim().to_ascii_uppercase();
    let c = if c.starts_with('E') { c } else { format!("E{c}") };
    DOCS.get_file(format!("{c}.md")).and_then(|f| f.contents_utf8())
}

pub fn run(code: &str) -> u8 {
    match explanation(code) {
        Some(text) => {
            print!("{text}");
            if !text.ends_with('\n') {
                println!();
            }
            EXIT_OK
        }
        None => {
            let all = codes();
            let upper = code.trim().to_ascii_uppercase();
            match language::suggest::closest(&upper, all.iter().copied()) {
                Some(s) => eprintln!("thbipc: no explanation for `{code}`; did you mean `{s}`?"),
                None => {
                    eprintln!("thbipc: no explanation for `{code}`; codes look like E0103 (known: {})", all.join(", "))
                }
            }
            EXIT_USAGE
        }
    }
}
