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

/// The compiler stage of `thbipc check`: every mission of a front-end-clean program through
/// planning, gait and verification. Returns the diagnostics; with `report`, prints the
/// verification summary per statement to stdout.
pub fn check_missions(db: &language::SourceDb, program: &language::ir::Program, report: bool) -> Vec<Diagnostic> {
    let options = CompileOptions { thbipc_version: env!("CARGO_PKG_VERSION").to_string() };
    let mut out = Vec::new();
    for mission in &program.missions {
        match compile(db, mission, &options) {
            Ok(c) => {
                if report {
                    print!("{}", report_text(db, mission, &c));
                }
                out.extend(c.warnings);
            }
            Err(d) => out.extend(d),
        }
    }
    out
}

/// `check --report`: per statement, the minimum ZMP margin, peak torque and velocity ratios and
/// the bus load; per `navigate`, the planner, its ε bound, expansions, steps, cost and time.
pub fn report_text(
    db: &language::SourceDb,
    mission: &language::ir::Mission,
    c: &compiler::pipeline::Compiled,
) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "mission {}: {} samples, {:.2} s, max ZMP tracking error {:.2} mm, bus load {:.1} %",
        mission.name,
        c.motion.len(),
        c.timeline.duration(),
        c.report.max_tracking_error * 1000.0,
        c.report.bus_load * 100.0
    );
    let rows: Vec<(String, &str)> = c
        .report
        .statements
        .iter()
        .map(|r| {
            let span = mission.statements.get(r.statement).map_or(mission.span, |st| st.span);
            let (line, col) = db.line_col(span);
            let text = db.snippet(span).lines().next().unwrap_or("").trim();
            (format!("{}:{line}:{col}", db.file(span.file).name), text)
        })
        .collect();
    let width = rows.iter().map(|(place, _)| place.len()).max().unwrap_or(0).max(4);
    let _ = writeln!(
        s,
        "  {:<width$} {:>11} {:>8} {:>9} {:>7}  statement",
        "line", "ZMP margin", "torque", "velocity", "bus"
    );
    for (r, (place, text)) in c.report.statements.iter().zip(&rows) {
        let _ = writeln!(
            s,
            "  {:<width$} {:>8.1} mm {:>7.0}% {:>8.0}% {:>6.1}%  {}",
            place,
            r.min_zmp_margin * 1000.0,
            r.peak_torque_ratio * 100.0,
            r.peak_velocity_ratio * 100.0,
            r.bus_load * 100.0,
            text
        );
    }
    // How each `navigate` was planned: which planner, its ε bound, expansions and time.
    for n in &c.plan.navigation {
        let span = mission.statements.get(n.statement).map_or(mission.span, |st| st.span);
        let (line, col) = db.line_col(span);
        let eps = if n.epsilon.is_finite() { format!("ε ≤ {:.2}", n.epsilon) } else { "ε unbounded".into() };
        let avoided = match n.avoided {
            0 => String::new(),
            k => format!(", without {k} swing(s) the gait could not walk"),
        };
        let capped = if n.memory_capped { ", ended at the search's memory budget" } else { "" };
        let _ = writeln!(
            s,
            "  navigate {}:{line}:{col}: {}, {eps}, {} expansions, {} steps, cost {:.0}, {:.0} ms{avoided}{capped}",
            db.file(span.file).name,
            n.planner,
            n.expansions,
            n.steps,
            n.cost,
            n.seconds * 1000.0
        );
    }
    s
}
