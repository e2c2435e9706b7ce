//! `thbipc robot show [ROBOT]`: what the compiler believes about a robot — mass, CoM in the
//! standing pose, leg length, joint limits and the controller map.

use super::{EXIT_OK, EXIT_USAGE};
use crate::RobotCommand;
use compiler::robot::{Data, Foot, JOINT_NAMES, Model, center_of_mass, foot_body, forward_kinematics};
use std::fmt::Write;

pub fn run(command: RobotCommand) -> u8 {
    match command {
        RobotCommand::Show { robot } => match Model::load(&robot) {
            Ok(model) => {
                print!("{}", show(&model));
                EXIT_OK
            }
            Err(e) => {
                eprintln!("{e}");
                EXIT_USAGE
            }
        },
    }
}

/// The report as text (deterministic: no clock, no maps).
pub fn show(m: &Model) -> String {
    let c = &m.config;
    let mut d = Data::new(m);
    let standing = m.standing_config();
    // Print −0.0000 as 0.0000.
    let tidy = |x: f64| if x.abs() < 5e-5 { 0.0 } else { x };
    let com = center_of_mass(m, &mut d, &standing).map(tidy);
    forward_kinematics(m, &mut d, &standing);
    let (al, ar) = (d.pos[foot_body(Foot::Left)].map(tidy), d.pos[foot_body(Foot::Right)].map(tidy));
    let leg = m.leg(Foot::Left);
    let mut o = String::new();
    let _ = writeln!(o, "robot {} ({} bodies, {} joints)", m.name, m.bodies.len(), m.joints.len());
    let _ = writeln!(o, "  description sha256  {}", m.description_sha256());
    let _ = writeln!(o, "  mass                {:.3} kg", m.total_mass);
    let _ = writeln!(
        o,
        "  leg length          {:.3} m (thigh {:.3} + shank {:.3}); hip centre to sole {:.3} m straight",
        m.leg_length(Foot::Left),
        leg.thigh,
        leg.shank,
        m.leg_length(Foot::Left) + c.sole.ankle_height
    );
    let _ = writeln!(
        o,
        "  standing pose       pelvis {:.4} m above the floor, level; ankles at ({:+.4}, {:+.4}) and ({:+.4}, {:+.4}) m",
        c.standing.pelvis_height, al.x, al.y, ar.x, ar.y
    );
    let _ = writeln!(
        o,
        "  CoM (standing)      ({:+.4}, {:+.4}, {:.4}) m, world frame, pelvis over the origin",
        com.x, com.y, com.z
    );
    let s = &c.sole;
    let _ = writeln!(
        o,
        "  sole                {:.3} x {:.3} m: heel {:.3}, toe {:.3}, inner {:.3}, outer {:.3}; ankle {:.3} m above the sole",
        s.length, s.width, s.heel, s.toe, s.inner, s.outer, s.ankle_height
    );
    let _ = writeln!(o, "  friction            {}", c.contact.friction);
    let r = &c.reach;
    let _ = writeln!(
        o,
        "  reach               step length {:.3}, width {:.3}..{:.3}, height {:.3}, step over {:.3} m",
        r.max_step_length, r.min_foot_separation, r.max_step_width, r.step_height, r.step_over_height
    );
    let _ = writeln!(
        o,
        "  control             period {} s ({:.0} Hz); CAN {} bit/s, max load {:.0} %",
        c.control_period,
        1.0 / c.control_period,
        c.bus.bitrate,
        c.bus.max_load * 100.0
    );
    let sensor = |s: &compiler::robot::config::SensorMount| {
        format!("{} ({:+.3}, {:+.3}, {:+.3})", s.link, s.xyz[0], s.xyz[1], s.xyz[2])
    };
    let _ = writeln!(
        o,
        "  sensors             F/T {} and {}; IMU {}",
        sensor(&c.sensors.left_ft),
        sensor(&c.sensors.right_ft),
        sensor(&c.sensors.imu)
    );
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "  {:<18} {:>8} {:>8} {:>7} {:>7}   {:>4} {:>7} {:>6} {:>4} {:>8}",
        "joint", "lower", "upper", "vel", "effort", "node", "counts", "gear", "sign", "offset"
    );
    let _ = writeln!(
        o,
        "  {:<18} {:>8} {:>8} {:>7} {:>7}   {:>4} {:>7} {:>6} {:>4} {:>8}",
        "", "rad", "rad", "rad/s", "N·m", "CAN", "/rev", "", "", "rad"
    );
    for (j, name) in m.joints.iter().zip(JOINT_NAMES) {
        let Some(k) = c.joint(name) else { continue };
        let _ = writeln!(
            o,
            "  {:<18} {:>8.3} {:>8.3} {:>7.2} {:>7.1}   {:>4} {:>7} {:>6.1} {:>+4} {:>8.4}",
            name,
            j.lower,
            j.upper,
            j.velocity,
            j.effort,
            k.can_node,
            k.encoder_counts,
            k.gear_ratio,
            k.sign,
            k.zero_offset
        );
    }
    o
}
