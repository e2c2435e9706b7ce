//! A self-made bundle for tests, benchmarks and the VM harness: the robot stands on both feet and
//! bends its knees and swings its arms sinusoidally, with the pelvis placed by this crate's own
//! forward kinematics so that both feet stay flat on the floor. Independent of the gait generator.

use crate::fk::{Kinematics, base_pose};
use crate::robot::RobotSetup;
use compiler::bundle::{
    Bundle, FootstepRecord, Header, PhaseRecord, Provenance, Samples, SourceRef, StatementSummary, Support, sha256_hex,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// `duration` s of knee bends (amplitude `amplitude` rad on the knee) at `frequency` Hz.
pub fn squat_bundle(robot: &RobotSetup, duration: f64, amplitude: f64, frequency: f64) -> Result<Bundle, String> {
    let names: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    let kin = Kinematics::from_urdf(&robot.urdf, &names)?;
    let idx = |n: &str| robot.joint_index(n).ok_or_else(|| format!("robot has no joint {n}"));
    let legs = [
        [idx("l_hip_pitch")?, idx("l_knee")?, idx("l_ankle_pitch")?],
        [idx("r_hip_pitch")?, idx("r_knee")?, idx("r_ankle_pitch")?],
    ];
    let arms = [idx("l_shoulder_pitch")?, idx("r_shoulder_pitch")?];
    let period = robot.control_period;
    let n = ((duration / period).round() as usize).max(2);
    let standing = robot.standing.clone();
    // Where the left foot stands (from the standing posture with the pelvis at the origin).
    let stand_base = Isometry3::identity();
    let [l0, r0] = kin.foot_poses(&stand_base, &standing);
    let left_world = Isometry3::from_parts(
        Translation3::new(0.0, l0.translation.y, robot.sole.ankle_height),
        UnitQuaternion::identity(),
    );
    let mut s = Samples::default();
    for k in 0..n {
        let t = k as f64 * period;
        let phase = 0.5 * (1.0 - (std::f64::consts::TAU * frequency * t).cos());
        let mut q = standing.clone();
        for leg in legs {
            // Knee bends by `a`, hip and ankle pitch share it so the shank-thigh stays symmetric and
            // the sole keeps its orientation (hip + knee + ankle pitch unchanged).
            let a = amplitude * phase;
            q[leg[1]] += a;
            q[leg[0]] -= a / 2.0;
            q[leg[2]] -= a / 2.0;
        }
        q[arms[0]] += 0.3 * (std::f64::consts::TAU * frequency * t).sin();
        q[arms[1]] -= 0.3 * (std::f64::consts::TAU * frequency * t).sin();
        for (j, ch) in robot.joints.iter().enumerate() {
            if q[j] < ch.lower || q[j] > ch.upper {
                return Err(format!("fixture joint {} = {} outside its limits", ch.name, q[j]));
            }
        }
        // Pelvis such that the left foot frame sits at `left_world`: base = left_world · inv(FK).
        let [lf, _] = kin.foot_poses(&Isometry3::identity(), &q);
        let base = left_world * lf.inverse();
        let (roll, pitch, yaw) = base.rotation.euler_angles();
        let b = [
            base.translation.x as f32,
            base.translation.y as f32,
            base.translation.z as f32,
            roll as f32,
            pitch as f32,
            yaw as f32,
        ];
        s.support.push(Support::Double);
        s.base.push(b);
        s.joints.extend(q.iter().map(|&v| v as f32));
        // CoM: between the feet, following the pelvis height (only the DSP emulation uses it).
        let p = base_pose(&b);
        s.com.push([p.translation.x as f32, 0.0, (p.translation.z - 0.05) as f32]);
        s.zmp.push([p.translation.x as f32, 0.0]);
        s.zmp_ref.push([p.translation.x as f32, 0.0]);
    }
    let right_y = r0.translation.y;
    let end = n as f64 * period;
    let src = SourceRef { file: "fixture.walk".into(), start: 0, end: 0, line: 1, column: 1 };
    let step = |index: u32, foot: char, y: f64| FootstepRecord {
        index,
        foot,
        x: 0.0,
        y,
        z: 0.0,
        yaw: 0.0,
        t_touchdown: 0.0,
        t_liftoff: end,
    };
    Ok(Bundle {
        header: Header {
            provenance: Provenance {
                thbipc_version: env!("CARGO_PKG_VERSION").into(),
                mission_name: "runtime-fixture-squat".into(),
                mission_sha256: sha256_hex(&[b"runtime fixture"]),
                robot_sha256: robot.description_sha256.clone(),
                stdlib_sha256: sha256_hex(&[b"runtime fixture"]),
            },
            robot: robot.name.clone(),
            control_period: period,
            sample_count: n as u64,
            joint_names: names,
            footsteps: vec![step(0, 'L', l0.translation.y), step(1, 'R', right_y)],
            phases: vec![PhaseRecord {
                kind: "stand".into(),
                t_start: 0.0,
                t_end: end,
                support: Support::Double,
                statement: 0,
                source: src.clone(),
            }],
            summary: vec![StatementSummary {
                statement: 0,
                source: src,
                min_zmp_margin: 0.02,
                peak_torque_ratio: 0.0,
                peak_velocity_ratio: 0.0,
                bus_load: 0.0,
            }],
        },
        samples: s,
    })
}
