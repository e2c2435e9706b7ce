//! `thbipc check FILE…`: run the front end (parse, resolve, units, ranges) on each file and print
//! its diagnostics. The compiler's stages plug in after [`check_one`]: they take the program and
//! add their diagnostics to the same list, so one printer serves every stage.

use super::{EXIT_OK, EXIT_REJECTED, EXIT_USAGE};
use crate::Format;
use language::ir::Program;
use language::render::{self, Style};
use language::{Diagnostic, SourceDb};
use std::io::Write;
use std::path::Path;

/// Check one file. `Err` only when the file itself cannot be read (exit 2).
pub fn check_one(path: &Path) -> std::io::Result<(SourceDb, Option<Program>, Vec<Diagnostic>)> {
    let (db, checked) = language::check_file(path)?;
    Ok((db, checked.program, checked.diagnostics))
}

/// Print diagnostics to stderr in the chosen format.
pub fn print_diagnostics(db: &SourceDb, diags: &[Diagnostic], format: Format) {
    let text = match format {
        Format::Human => render::human_all(db, diags, Style::for_stderr()),
        Format::Json => render::json_lines(db, diags),
    };
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes());
}

pub fn run(files: &[std::path::PathBuf], format: Format, report: bool) -> u8 {
    let mut code = EXIT_OK;
    for path in files {
        match check_one(path) {
            Ok((db, program, mut diags)) => {
                // The compiler stages (planning, gait, verification) after a clean front end.
                if let Some(program) = program.as_ref().filter(|_| !diags.iter().any(Diagnostic::is_error)) {
                    diags.extend(super::build::check_missions(&db, program, report));
                }
                print_diagnostics(&db, &diags, format);
                if diags.iter().any(Diagnostic::is_error) && code == EXIT_OK {
                    code = EXIT_REJECTED;
                }
            }
            Err(e) => {
                eprintln!("thbipc: cannot read {}: {e}", path.display());
                code = EXIT_USAGE;
            }
        }
    }
    code
}
