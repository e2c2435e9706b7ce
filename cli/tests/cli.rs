//! The `thbipc` binary end to end: exit codes, files written (or not), and the interface contracts
//! of DESIGN.md that other tools read (CSV columns, JSON diagnostics).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn thbipc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_thbipc")).args(args).current_dir(root()).env("NO_COLOR", "1").output().unwrap()
}

fn code(out: &Output) -> i32 {
    out.status.code().expect("thbipc exits with a code, never by a signal")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("thbipc-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn exit_codes_separate_accepted_rejected_and_unreadable() {
    assert_eq!(code(&thbipc(&["check", "examples/straight_walk.walk"])), 0);
    assert_eq!(code(&thbipc(&["check", "tests/golden/errors/e0201_bare_length.walk"])), 1);
    assert_eq!(code(&thbipc(&["check", "no/such/mission.walk"])), 2);
    assert_eq!(code(&thbipc(&["frobnicate"])), 2);
    let explain = thbipc(&["explain", "E0201"]);
    assert_eq!(code(&explain), 0);
    assert!(String::from_utf8_lossy(&explain.stdout).contains("E0201"));
    assert_eq!(code(&thbipc(&["explain", "E9999"])), 2);
}

#[test]
fn json_diagnostics_are_one_object_per_line_with_code_and_position() {
    let out = thbipc(&["check", "--format", "json", "tests/golden/errors/e0201_bare_length.walk"]);
    assert_eq!(code(&out), 1);
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with('{')).collect();
    assert!(!lines.is_empty(), "no JSON lines in {text}");
    for line in lines {
        for key in ["\"code\":\"E0201\"", "\"line\":", "\"column\":", "\"help\":"] {
            assert!(line.contains(key), "{key} missing from {line}");
        }
    }
}

#[test]
fn build_writes_a_verified_bundle_that_plays_and_a_tampered_one_is_refused() {
    let dir = scratch("build");
    let bundle = dir.join("walk.thb");
    let b = bundle.to_str().unwrap();
    assert_eq!(code(&thbipc(&["build", "examples/straight_walk.walk", "-o", b])), 0);
    assert_eq!(code(&thbipc(&["inspect", b])), 0);
    assert_eq!(code(&thbipc(&["run", b, "--dry-run"])), 0);
    assert_eq!(code(&thbipc(&["run", b, "--sim", "--no-sleep"])), 0);

    let mut bytes = std::fs::read(&bundle).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x40;
    let tampered = dir.join("tampered.thb");
    std::fs::write(&tampered, bytes).unwrap();
    let t = tampered.to_str().unwrap();
    assert_eq!(code(&thbipc(&["inspect", t])), 1);
    let run = thbipc(&["run", t, "--sim", "--no-sleep"]);
    assert_eq!(code(&run), 1);
    assert!(String::from_utf8_lossy(&run.stderr).contains("E0601"));
}

#[test]
fn a_rejected_build_writes_nothing() {
    let dir = scratch("rejected");
    let bundle = dir.join("too_fast.thb");
    // Rejected late, by the verifier, after the whole motion was generated.
    let out = thbipc(&["build", "cli/tests/fixtures/too_fast.walk", "-o", bundle.to_str().unwrap()]);
    assert_eq!(code(&out), 1);
    assert!(String::from_utf8_lossy(&out.stderr).contains("E0502"), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none(), "a rejected build left files behind");
}

#[test]
fn export_writes_exactly_the_design_columns() {
    let dir = scratch("export");
    let csv = dir.join("walk.csv");
    let steps = dir.join("steps.csv");
    let out = thbipc(&[
        "export",
        "examples/turn_in_place.walk",
        "--csv",
        csv.to_str().unwrap(),
        "--footsteps",
        steps.to_str().unwrap(),
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    // One column per URDF joint, in the URDF's document order.
    let urdf = std::fs::read_to_string(root().join("stdlib/robots/thbip2/thbip2.urdf")).unwrap();
    let joints: Vec<&str> = urdf
        .split("<joint name=\"")
        .skip(1)
        .filter(|rest| rest.contains("type=\"revolute\"") && rest.find("type=") < rest.find('>'))
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect();
    assert_eq!(joints.len(), 14);
    let mut expect = vec!["t", "support", "base_x", "base_y", "base_z", "base_roll", "base_pitch", "base_yaw"];
    expect.extend(joints);
    expect.extend(["com_x", "com_y", "com_z", "zmp_x", "zmp_y", "zmp_ref_x", "zmp_ref_y"]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').map(str::trim).collect();
    assert_eq!(header, expect);
    let steps = std::fs::read_to_string(&steps).unwrap();
    let header: Vec<&str> = steps.lines().next().unwrap().split(',').map(str::trim).collect();
    assert_eq!(header, ["index", "foot", "x", "y", "z", "yaw", "t_touchdown", "t_liftoff"]);
    assert!(steps.lines().count() > 2, "a turn in place has footsteps");
}

#[test]
fn plot_writes_the_footstep_and_gait_figures() {
    let dir = scratch("plot");
    let out = thbipc(&["plot", "examples/straight_walk.walk", "-o", dir.to_str().unwrap()]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    for name in ["footsteps", "gait_stick_figure", "gait_hip_position", "gait_joint_angle", "gait_zmp_top"] {
        let svg = std::fs::read_to_string(dir.join(format!("straight-{name}.svg"))).unwrap();
        assert!(svg.trim_start().starts_with("<svg") || svg.starts_with("<?xml"), "{name} is not an SVG");
        assert!(svg.trim_end().ends_with("</svg>"), "{name} is cut short");
    }
}

#[test]
fn check_report_names_each_navigate_with_its_bound_and_budget() {
    let out = thbipc(&["check", "--report", "cli/tests/fixtures/short_navigate.walk"]);
    assert_eq!(code(&out), 0);
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.trim_start().starts_with("navigate ")).expect("a navigate line");
    assert!(line.contains("short_navigate.walk:11:3: A*"), "{line}");
    let number = |after: &str| -> f64 {
        let i = line.find(after).unwrap_or_else(|| panic!("{after} missing from {line}"));
        line[i + after.len()..].split(|c: char| !(c.is_ascii_digit() || c == '.')).next().unwrap().parse().unwrap()
    };
    let field = |before: &str| -> f64 {
        let i = line.find(before).unwrap_or_else(|| panic!("{before} missing from {line}"));
        line[..i].trim_end().rsplit(' ').next().unwrap().parse().unwrap()
    };
    let (eps, expansions, steps, cost) = (number("ε ≤ "), field(" expansions"), field(" steps"), number("cost "));
    assert!(eps >= 1.0, "{line}");
    // The deterministic budget of a 50 ms deadline bounds the expansions.
    let budget = match compiler::footstep::PlanOptions::default().budget {
        compiler::footstep::Budget::Expansions { rate, .. } => 0.05 * rate,
        compiler::footstep::Budget::WallClock => f64::INFINITY,
    };
    assert!(expansions >= 1.0 && expansions <= budget.ceil(), "{line}");
    // 1.3 m in steps no longer than the model's longest stride, each paying the step cost.
    let step_cost = compiler::footstep::PlanOptions::default().costs.step as f64;
    assert!(steps >= (1.3 / 0.45f64).ceil() && cost >= steps * step_cost, "{line}");
}
