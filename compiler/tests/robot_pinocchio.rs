//! Independent cross-check against Pinocchio (C++, via the `pin` Python package) on the same URDF:
//! free-floating RNEA torques and base wrench, CoM, centroidal momentum on random states.
//! Skipped LOUDLY when Python or Pinocchio is missing (set THBIPC_REQUIRE_PINOCCHIO=1 to fail
//! instead). Python: $THBIPC_REF_PYTHON, else /work/.venv-ref/bin/python, else python3.

mod robot_common;

use compiler::robot::*;
use nalgebra::{Isometry3, Vector3};
use robot_common::Rng;
use std::io::Write;
use std::process::{Command, Stdio};

fn python() -> Option<String> {
    let mut candidates = Vec::new();
    if let Ok(p) = std::env::var("THBIPC_REF_PYTHON") {
        candidates.push(p);
    }
    candidates.push("/work/.venv-ref/bin/python".into());
    candidates.push("python3".into());
    candidates.into_iter().find(|p| {
        Command::new(p).args(["-c", "import pinocchio"]).output().map(|o| o.status.success()).unwrap_or(false)
    })
}

#[test]
fn rnea_com_and_momentum_match_pinocchio() {
    let Some(py) = python() else {
        eprintln!("\n*** SKIPPED rnea_com_and_momentum_match_pinocchio: no Python with Pinocchio found.");
        eprintln!("*** Install: python3 -m venv /work/.venv-ref && /work/.venv-ref/bin/pip install pin\n");
        if std::env::var_os("THBIPC_REQUIRE_PINOCCHIO").is_some() {
            panic!("Pinocchio is required (THBIPC_REQUIRE_PINOCCHIO is set)");
        }
        return;
    };
    let root = env!("CARGO_MANIFEST_DIR");
    let m = Model::thbip2().unwrap();
    let mut rng = Rng(31337);
    let mut states = Vec::new();
    let mut input = format!("names {}\n", JOINT_NAMES.join(" "));
    for _ in 0..25 {
        let mut s = State::at_rest(Config {
            base: Isometry3::new(
                Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.3, 0.6)),
                Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-3.0, 3.0)),
            ),
            q: [0.0; NQ],
        });
        for i in 0..NQ {
            let j = &m.joints[i];
            s.config.q[i] = rng.range(j.lower, j.upper);
            s.velocity.qd[i] = rng.range(-3.0, 3.0);
            s.acceleration.qdd[i] = rng.range(-20.0, 20.0);
        }
        let mut r3 = || Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        s.velocity.linear = r3();
        s.velocity.angular = r3();
        s.acceleration.linear = r3() * 3.0;
        s.acceleration.angular = r3() * 3.0;
        let t = s.config.base.translation.vector;
        let qu = s.config.base.rotation.coords; // x y z w
        let mut nums: Vec<f64> = vec![t.x, t.y, t.z, qu.x, qu.y, qu.z, qu.w];
        for v in [s.velocity.linear, s.velocity.angular, s.acceleration.linear, s.acceleration.angular] {
            nums.extend_from_slice(v.as_slice());
        }
        nums.extend_from_slice(&s.config.q);
        nums.extend_from_slice(&s.velocity.qd);
        nums.extend_from_slice(&s.acceleration.qdd);
        input += &nums.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ");
        input.push('\n');
        states.push(s);
    }
    let mut child = Command::new(&py)
        .arg(format!("{root}/../tests/reference/pinocchio_check.py"))
        .arg(format!("{root}/../stdlib/robots/thbip2/thbip2.urdf"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python starts");
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "pinocchio_check.py failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), states.len());
    let mut d = Data::new(&m);
    let mut worst = 0.0f64;
    for (s, row) in states.iter().zip(&rows) {
        let w = *rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration);
        let v3 = |k: usize| Vector3::new(row[k], row[k + 1], row[k + 2]);
        for i in 0..NQ {
            let e = (w.tau[i] - row[i]).abs() / (1.0 + row[i].abs());
            worst = worst.max(e);
            assert!(e < 1e-9, "{}: ours {} vs Pinocchio {}", JOINT_NAMES[i], w.tau[i], row[i]);
        }
        let p = s.config.base.translation.vector;
        let n_pelvis = w.external.torque - p.cross(&w.external.force);
        for (ours, theirs, what) in [(w.external.force, v3(14), "base force"), (n_pelvis, v3(17), "base moment")] {
            let e = (ours - theirs).norm() / (1.0 + theirs.norm());
            worst = worst.max(e);
            assert!(e < 1e-9, "{what}: ours {ours} vs Pinocchio {theirs}");
        }
        let h = momentum(&m, &mut d, &s.config, &s.velocity);
        for (ours, theirs, what) in [
            (h.com, v3(20), "CoM"),
            (h.linear, v3(23), "linear momentum"),
            (h.angular_about_com, v3(26), "angular momentum"),
        ] {
            let e = (ours - theirs).norm() / (1.0 + theirs.norm());
            worst = worst.max(e);
            assert!(e < 1e-9, "{what}: ours {ours} vs Pinocchio {theirs}");
        }
    }
    eprintln!("Pinocchio cross-check: {} states, worst relative difference {worst:.2e}", states.len());
}
