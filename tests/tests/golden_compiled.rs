//! `tests/golden/compiled/NAME.summary` holds the outcome of compiling each example: for an accepted
//! mission a rounded summary (footsteps, phase table, verification margins); for a rejected one the
//! `rejected` marker and its error diagnostics (code, line, message), so a change of outcome in either
//! direction shows up in review.
//!
//! Re-bless with `BLESS=1 cargo test -p thbipc-tests --test golden_compiled`.

use compiler::pipeline::{CompileOptions, compile};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Rounded so that harmless floating-point changes do not churn the golden files: positions to
/// 1 mm, angles to 0.1°, times to 1 ms (footsteps as `inspect` prints them), margins to 1 mm, ratios to 1 %.
fn summary(name: &str) -> Result<String, String> {
    let path = root().join("examples").join(name);
    let (db, checked) = language::check_file(&path).map_err(|e| format!("{name}: {e}"))?;
    if let Some(d) = checked.diagnostics.iter().find(|d| d.is_error()) {
        return Err(format!("{name}: front end rejected: {} {}", d.code, d.message));
    }
    let program = checked.program.ok_or_else(|| format!("{name}: no program"))?;
    let mut s = String::new();
    for mission in &program.missions {
        let c = compile(&db, mission, &CompileOptions { thbipc_version: "golden".into() }).map_err(|ds| {
            let lines: Vec<String> = ds
                .iter()
                .filter(|d| d.is_error())
                .map(|d| format!("  {} line {}: {}", d.code, db.line_col(d.primary.span).0, d.message))
                .collect();
            format!("mission {} rejected\n{}\n", mission.name, lines.join("\n"))
        });
        let c = match c {
            Ok(c) => c,
            Err(rejection) => {
                s.push_str(&rejection);
                continue;
            }
        };
        let h = &c.bundle.header;
        let _ =
            writeln!(s, "mission {} samples {} duration {:.3} s", mission.name, h.sample_count, c.timeline.duration());
        let _ = writeln!(s, "footsteps {}", h.footsteps.len());
        for f in &h.footsteps {
            let _ = writeln!(s, "  {f}");
        }
        let _ = writeln!(s, "phases {}", h.phases.len());
        for p in &h.phases {
            let _ = writeln!(
                s,
                "  {:<16} {:>8.3} {:>8.3} {} line {}",
                p.kind,
                p.t_start,
                p.t_end,
                p.support.as_char(),
                p.source.line
            );
        }
        let _ = writeln!(s, "verification");
        for r in &h.summary {
            let _ = writeln!(
                s,
                "  line {:>3} zmp_margin {:>5.0} mm torque {:>4.0} % velocity {:>4.0} % bus {:>5.1} %",
                r.source.line,
                r.min_zmp_margin * 1000.0,
                r.peak_torque_ratio * 100.0,
                r.peak_velocity_ratio * 100.0,
                r.bus_load * 100.0
            );
        }
        let _ = writeln!(s, "max ZMP tracking error {:.0} mm", c.report.max_tracking_error * 1000.0);
    }
    Ok(s)
}

#[test]
fn every_example_matches_its_golden_outcome() {
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .expect("examples/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".walk"))
        .collect();
    names.sort();
    assert!(!names.is_empty());
    let mut failures = Vec::new();
    for name in &names {
        let golden = root().join("tests/golden/compiled").join(name.replace(".walk", ".summary"));
        match summary(name) {
            Ok(actual) => {
                if std::env::var_os("BLESS").is_some() {
                    std::fs::write(&golden, &actual).expect("write golden");
                } else {
                    match std::fs::read_to_string(&golden) {
                        Ok(expect) if expect == actual => {}
                        Ok(_) => failures.push(format!("{name}: summary differs from {}", golden.display())),
                        Err(_) => {
                            failures.push(format!("{name}: no golden file {} (run with BLESS=1)", golden.display()))
                        }
                    }
                }
            }
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
