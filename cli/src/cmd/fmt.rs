//! `thbipc fmt [--check] FILE…`: rewrite files in the canonical layout (see `language::fmt`).
//! With `--check`, write nothing and exit 1 if any file would change. A file with syntax errors is
//! left untouched and its errors are printed (exit 1).

use super::{EXIT_OK, EXIT_REJECTED, EXIT_USAGE};
use crate::Format;
use language::SourceDb;
use std::path::PathBuf;

pub fn run(files: &[PathBuf], check: bool) -> u8 {
    let mut code = EXIT_OK;
    for path in files {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("thbipc: cannot read {}: {e}", path.display());
                code = EXIT_USAGE;
                continue;
            }
        };
        match language::fmt::format(&text) {
            Ok(formatted) if formatted == text => {}
            Ok(_) if check => {
                eprintln!("{}: not formatted", language::check::display_path(path));
                code = code.max(EXIT_REJECTED);
            }
            Ok(formatted) => {
                if let Err(e) = std::fs::write(path, formatted) {
                    eprintln!("thbipc: cannot write {}: {e}", path.display());
                    code = EXIT_USAGE;
                }
            }
            Err(diags) => {
                let mut db = SourceDb::new();
                // The parser numbered the file 0; add it the same way so spans resolve.
                db.add(language::check::display_path(path), text);
                super::check::print_diagnostics(&db, &diags, Format::Human);
                code = code.max(EXIT_REJECTED);
            }
        }
    }
    code
}
