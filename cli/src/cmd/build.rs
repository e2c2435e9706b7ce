//! `thbipc build MISSION.walk -o OUT.thb`: check, plan, generate, verify, then write the bundle
//! atomically. A rejected mission writes nothing.

use super::check::{check_one, print_diagnostics};
use super::{EXIT_OK, EXIT_REJECTED, EXIT_USAGE};
use crate::Format;
use compiler::bundle::Bundle;
use compiler::pipeline::{CompileOptions, compile};
use language::Diagnostic;
use std::path::Path;

/// Front end + compiler for one mission file; prints diagnostics. `Err(exit code)` on rejection.
pub fn compile_file(path: &Path, format: Format) -> Result<Bundle, u8> {
    let (db, program, diags) = match check_one(path) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("thbipc: cannot read {}: {e}", path.display());
            return Err(EXIT_USAGE);
        }
    };
    if diags.iter().any(Diagnostic::is_error) {
        print_diagnostics(&db, &diags, format);
        return Err(EXIT_REJECTED);
    }
    let Some(mission) = program.as_ref().and_then(|p| p.missions.first()) else {
        print_diagnostics(&db, &diags, format);
        eprintln!("thbipc: {} declares no mission", path.display());
        return Err(EXIT_REJECTED);
    };
    let options = CompileOptions { thbipc_version: env!("CARGO_PKG_VERSION").to_string() };
    match compile(&db, mission, &options) {
        Ok(c) => {
            let mut all = diags;
            all.extend(c.warnings.iter().cloned());
            print_diagnostics(&db, &all, format);
            Ok(c.bundle)
        }
        Err(errs) => {
            let mut all = diags;
            all.extend(errs);
            print_diagnostics(&db, &all, format);
            Err(EXIT_REJECTED)
        }
    }
}

pub fn run(file: &Path, output: &Path, format: Format) -> u8 {
    let bundle = match compile_file(file, format) {
        Ok(b) => b,
        Err(code) => return code,
    };
    match bundle.write_atomic(output) {
        Ok(()) => EXIT_OK,
        Err(e) => {
            eprintln!("thbipc build: cannot write {}: {e}", output.display());
            EXIT_USAGE
        }
    }
}
