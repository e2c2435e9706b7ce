//! A recorded `candump -L` log of a simulated run decodes with cantools (python-can's log reader)
//! against the stdlib DBC, and the decoded setpoints equal the bundle's samples.
//!
//! Needs Python with `cantools` and `python-can` (CI: `pip install cantools python-can`); the
//! interpreter is `$THBIPC_PYTHON` or `python3`. Without them the test SKIPS LOUDLY (on stderr),
//! unless `THBIPC_REQUIRE_CANTOOLS` is set, when it fails.

mod common;

use common::{Options, play, robot, squat};
use std::fmt::Write as _;
use std::process::Command;

fn python() -> String {
    std::env::var("THBIPC_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn have_cantools(py: &str) -> Result<(), String> {
    let out =
        Command::new(py).args(["-c", "import cantools, can"]).output().map_err(|e| format!("cannot run {py}: {e}"))?;
    if out.status.success() { Ok(()) } else { Err(String::from_utf8_lossy(&out.stderr).trim().to_string()) }
}

#[test]
fn recorded_log_decodes_with_cantools_and_matches_the_bundle() {
    let py = python();
    if let Err(why) = have_cantools(&py) {
        // CI installs the packages and sets THBIPC_REQUIRE_CANTOOLS=1 so that this cannot pass silently.
        assert!(
            std::env::var_os("THBIPC_REQUIRE_CANTOOLS").is_none(),
            "THBIPC_REQUIRE_CANTOOLS is set but {py} lacks cantools/python-can: {why}"
        );
        eprintln!("\n!!!!!!!! SKIPPED recorded_log_decodes_with_cantools_and_matches_the_bundle !!!!!!!!");
        eprintln!("!!!!!!!! {py} lacks cantools/python-can ({why}); pip install cantools python-can !!!!!!!!\n");
        return;
    }
    let (robot, layout) = robot();
    let p = squat(&robot, &layout);
    let run = play(&robot, &layout, &p, Options::default());
    assert_eq!(run.summary.ending.exit_code(), 0, "{}", run.summary);

    let dir = std::env::temp_dir().join(format!("thbipc-cantools-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("run.log");
    std::fs::write(&log, &run.log_text).unwrap();
    let mut csv = String::from("sample");
    for j in &robot.joints {
        let _ = write!(csv, ",{}", j.name);
    }
    csv.push('\n');
    for k in 0..p.sample_count() {
        let _ = write!(csv, "{k}");
        for v in p.q_at(k) {
            let _ = write!(csv, ",{v:.9}");
        }
        csv.push('\n');
    }
    let expected = dir.join("expected.csv");
    std::fs::write(&expected, csv).unwrap();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = Command::new(&py)
        .arg(format!("{root}/tests/reference/cantools_check.py"))
        .arg(format!("{root}/stdlib/robots/thbip2/thbip2.dbc"))
        .arg(&log)
        .arg(&expected)
        .args(["--mass", &format!("{}", robot.total_mass)])
        .output()
        .expect("run cantools_check.py");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "cantools check failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(&format!("\"samples_checked\": {}", p.sample_count())), "{stdout}");
    assert!(stdout.contains("\"problem_count\": 0"), "{stdout}");
}
