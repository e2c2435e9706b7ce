//! Physics validation of the kinematics and Newton–Euler dynamics: hand-computed statics, a
//! closed-form two-link pendulum, power balance and momentum rates against finite differences,
//! invariance under base translation and yaw, and the support split.

mod robot_common;

use compiler::bundle::Support;
use compiler::robot::*;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use robot_common::{Rng, TOML, URDF};

const G: f64 = GRAVITY;

fn model() -> Model {
    Model::thbip2().unwrap()
}

fn random_q(m: &Model, rng: &mut Rng) -> [f64; NQ] {
    let mut q = [0.0; NQ];
    for (qi, j) in q.iter_mut().zip(&m.joints) {
        *qi = rng.range(j.lower, j.upper);
    }
    q
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + a.norm().max(b.norm()))
}

fn ry(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::y_axis(), a).matrix()
}

#[test]
fn hanging_leg_hip_torque_is_the_gravity_moment() {
    // Pelvis fixed at rest, left leg straight and swung back by θ about the hip pitch axis.
    let m = model();
    let mut d = Data::new(&m);
    for theta in [-0.8, -0.3, 0.2, 0.45] {
        let mut q = [0.0; NQ];
        q[2] = theta;
        let cfg = Config { base: Isometry3::translation(0.0, 0.0, 1.0), q };
        let tau = rnea(&m, &mut d, &cfg, &Velocity::ZERO, &Acceleration::ZERO).tau;
        // Hand: CoMs of thigh, shank, ankle cross, foot relative to the hip centre in the leg's
        // zero pose (x forward, z down the leg), rotated by Ry(θ); τ = −g Σ m x.
        let (a, b) = (0.170, 0.175);
        let parts = [
            (1.9988, 0.0, -0.069615),
            (0.7794, 0.0, -(a + 0.078033)),
            (0.08, 0.0, -(a + b)),
            (0.1666, 0.012395, -(a + b + 0.0175)),
        ];
        let moment: f64 = parts
            .iter()
            .map(|(mass, x, z)| {
                let r = ry(theta) * Vector3::new(*x, 0.0, *z);
                mass * r.x
            })
            .sum();
        let expected = -G * moment;
        assert!((tau[2] - expected).abs() < 1e-12, "θ {theta}: {} vs {expected}", tau[2]);
        // Knee: only the shank, ankle and foot below it, about the knee.
        let knee_moment: f64 =
            parts[1..].iter().map(|(mass, x, z)| mass * (ry(theta) * Vector3::new(*x, 0.0, *z + a)).x).sum();
        assert!((tau[3] + G * knee_moment).abs() < 1e-12);
        // Hip roll and yaw carry no moment about their axes in this planar pose.
        assert!(tau[1].abs() < 1e-12 && tau[0].abs() < 1e-12);
    }
}

#[test]
fn static_external_wrench_is_the_weight() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(7);
    for _ in 0..20 {
        let base = Isometry3::new(
            Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(0.2, 1.0)),
            Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-3.0, 3.0)),
        );
        let cfg = Config { base, q: random_q(&m, &mut rng) };
        let w = rnea(&m, &mut d, &cfg, &Velocity::ZERO, &Acceleration::ZERO).external;
        let c = center_of_mass(&m, &mut d, &cfg);
        assert!(close(&w.force, &Vector3::new(0.0, 0.0, 18.0 * G), 1e-14));
        assert!(close(&w.torque, &c.cross(&w.force), 1e-13));
        let state = State::at_rest(cfg);
        let p = zmp(&m, &mut d, &state, rng.range(-0.5, 0.5)).unwrap();
        assert!((p - c.xy()).norm() < 1e-12, "static ZMP {p} = CoM projection {}", c.xy());
    }
}

#[test]
fn standing_double_support_statics_by_hand() {
    let m = model();
    let mut d = Data::new(&m);
    let cfg = m.standing_config();
    rnea(&m, &mut d, &cfg, &Velocity::ZERO, &Acceleration::ZERO);
    let s = *support_wrenches(&m, &mut d, Support::Double, 0.0).unwrap();
    let c = center_of_mass(&m, &mut d, &cfg);
    // Symmetric posture: each foot carries half the weight, CoPs at the CoM's x under the ankles.
    let half = 18.0 * G / 2.0;
    for (foot, y) in [(s.left, 0.055), (s.right, -0.055)] {
        assert!(close(&foot.force, &Vector3::new(0.0, 0.0, half), 1e-12), "{:?}", foot.force);
        assert!((foot.share - 0.5).abs() < 1e-12);
        assert!((foot.cop - Vector3::new(c.x, y, 0.0)).norm() < 1e-12, "{:?}", foot.cop);
        assert!(foot.free_moment.abs() < 1e-12);
    }
    assert!((s.zmp - c.xy()).norm() < 1e-12);
    // Knee by hand: leg planar in x-z, hip −0.3, knee 0.6, ankle −0.3.
    let (a, b, t) = (0.170, 0.175, 0.3f64);
    let hip_x = 0.0;
    let knee_x = hip_x + a * t.sin();
    let ankle_x = knee_x - b * t.sin();
    let below = [(0.7794, knee_x - 0.078033 * t.sin()), (0.08, ankle_x), (0.1666, ankle_x + 0.012395)];
    // Subtree below the knee: gravity moments + the floor's push at the CoP, about the knee (y).
    let grav: f64 = below.iter().map(|(mass, x)| mass * G * (x - knee_x)).sum();
    let push = -(c.x - knee_x) * half;
    let tau_knee = -(grav + push);
    assert!((s.tau[3] - tau_knee).abs() < 1e-10, "left knee {} vs hand {tau_knee}", s.tau[3]);
    assert!((s.tau[9] - tau_knee).abs() < 1e-10, "right knee {} vs hand {tau_knee}", s.tau[9]);
    // Magnitude the README quotes (≈ 3.5 N·m); negative: the extensors hold the bent knee.
    assert!(tau_knee < -3.0 && tau_knee > -4.0, "{tau_knee}");
}

#[test]
fn single_support_torques_equal_the_weight_of_the_rest_of_the_robot() {
    // The paper's view (frame 0 on the support foot): a support-leg joint carries the gravity
    // moment of every body on the pelvis side of it. Independent of the root-down recursion.
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(11);
    for (support, foot) in [(Support::Right, Foot::Right), (Support::Left, Foot::Left)] {
        for _ in 0..20 {
            let cfg = Config {
                base: Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.1, -0.05, 0.7)),
                q: random_q(&m, &mut rng),
            };
            rnea(&m, &mut d, &cfg, &Velocity::ZERO, &Acceleration::ZERO);
            let s = *support_wrenches(&m, &mut d, support, -0.1).unwrap();
            let total = s.foot(foot).force;
            assert!(close(&total, &Vector3::new(0.0, 0.0, 18.0 * G), 1e-13));
            forward_kinematics(&m, &mut d, &cfg);
            for j in leg_joints(foot) {
                let b = j + 1;
                let (o, z) = (d.pos[b], d.axis[b]);
                // Bodies not below joint j: everything but b..=foot_body.
                let rest: Vector3<f64> = (0..NB)
                    .filter(|i| !(b..=foot_body(foot)).contains(i))
                    .map(|i| (d.com[i] - o).cross(&(m.bodies[i].mass * m.gravity)))
                    .sum();
                let expected = z.dot(&rest);
                assert!((s.tau[j] - expected).abs() < 1e-10, "{}: {} vs {expected}", JOINT_NAMES[j], s.tau[j]);
            }
            // The swing leg and the arms are unaffected by the contact.
            let other = if foot == Foot::Left { Foot::Right } else { Foot::Left };
            let free = rnea(&m, &mut d, &cfg, &Velocity::ZERO, &Acceleration::ZERO).tau;
            for j in leg_joints(other).chain(12..14) {
                assert_eq!(s.tau[j], free[j]);
            }
        }
    }
}

/// The two-link pendulum (thigh + shank of the left leg about the hip and knee pitch axes, all
/// other masses removed, pelvis fixed): closed-form Lagrangian torques vs the recursion.
#[test]
fn two_link_pendulum_matches_closed_form() {
    let mut urdf = URDF.to_string();
    for link in ["pelvis", "hip_yaw_link", "hip_roll_link", "ankle_link", "foot", "arm", "thigh", "shank"] {
        // zero every mass except the left thigh and shank
        let names: Vec<String> =
            if link == "pelvis" { vec!["pelvis".into()] } else { vec![format!("l_{link}"), format!("r_{link}")] };
        for name in names {
            if name == "l_thigh" || name == "l_shank" {
                continue;
            }
            let start = urdf.find(&format!("<link name=\"{name}\">")).unwrap();
            let ms = start + urdf[start..].find("<mass value=\"").unwrap() + "<mass value=\"".len();
            let me = ms + urdf[ms..].find('"').unwrap();
            urdf.replace_range(ms..me, "0");
            let is = start + urdf[start..].find("<inertia ").unwrap();
            let ie = is + urdf[is..].find("/>").unwrap();
            urdf.replace_range(is..ie, "<inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"");
        }
    }
    let m = Model::from_strs(&urdf, TOML).unwrap();
    let (m1, m2) = (1.9988, 0.7794);
    assert!((m.total_mass - m1 - m2).abs() < 1e-12);
    let (a, lc1, lc2) = (0.170, 0.069615, 0.078033);
    let (i1, i2) = (m.bodies[3].inertia[(1, 1)], m.bodies[4].inertia[(1, 1)]);
    let mut d = Data::new(&m);
    let mut rng = Rng(3);
    for _ in 0..50 {
        let (t1, t2) = (rng.range(-1.5, 0.5), rng.range(0.0, 2.2));
        let (w1, w2) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let (a1, a2) = (rng.range(-20.0, 20.0), rng.range(-20.0, 20.0));
        let mut cfg = Config { base: Isometry3::translation(0.0, 0.0, 1.0), q: [0.0; NQ] };
        cfg.q[2] = t1;
        cfg.q[3] = t2;
        let mut v = Velocity::ZERO;
        v.qd[2] = w1;
        v.qd[3] = w2;
        let mut acc = Acceleration::ZERO;
        acc.qdd[2] = a1;
        acc.qdd[3] = a2;
        let tau = rnea(&m, &mut d, &cfg, &v, &acc).tau;
        let c2 = t2.cos();
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (a * a + lc2 * lc2 + 2.0 * a * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + a * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let h = m2 * a * lc2 * t2.sin();
        let g1 = G * ((m1 * lc1 + m2 * a) * t1.sin() + m2 * lc2 * (t1 + t2).sin());
        let g2 = G * m2 * lc2 * (t1 + t2).sin();
        let tau1 = m11 * a1 + m12 * a2 - h * (2.0 * w1 * w2 + w2 * w2) + g1;
        let tau2 = m12 * a1 + m22 * a2 + h * w1 * w1 + g2;
        assert!((tau[2] - tau1).abs() < 1e-11 * (1.0 + tau1.abs()), "hip {} vs {tau1}", tau[2]);
        assert!((tau[3] - tau2).abs() < 1e-11 * (1.0 + tau2.abs()), "knee {} vs {tau2}", tau[3]);
    }
}

/// A smooth random whole-body trajectory with analytic derivatives: joints and base position
/// sinusoidal, base orientation `Rz(ψ(t)) · Rx(φ(t)) · R0`.
struct Trajectory {
    q0: [f64; NQ],
    qa: [f64; NQ],
    qw: [f64; NQ],
    qp: [f64; NQ],
    p0: Vector3<f64>,
    pa: Vector3<f64>,
    pw: f64,
    r0: UnitQuaternion<f64>,
    psi: (f64, f64),
    phi: (f64, f64),
}

impl Trajectory {
    fn random(m: &Model, rng: &mut Rng) -> Trajectory {
        let mut t = Trajectory {
            q0: random_q(m, rng),
            qa: [0.0; NQ],
            qw: [0.0; NQ],
            qp: [0.0; NQ],
            p0: Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.3, 0.6)),
            pa: Vector3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)),
            pw: rng.range(1.0, 6.0),
            r0: UnitQuaternion::from_euler_angles(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-3.0, 3.0)),
            psi: (rng.range(-1.0, 1.0), rng.range(1.0, 5.0)),
            phi: (rng.range(-0.5, 0.5), rng.range(1.0, 5.0)),
        };
        for i in 0..NQ {
            t.qa[i] = rng.range(0.1, 0.6);
            t.qw[i] = rng.range(1.0, 8.0);
            t.qp[i] = rng.range(0.0, std::f64::consts::TAU);
        }
        t
    }

    fn state(&self, t: f64) -> State {
        let mut s = State::at_rest(Config { base: Isometry3::identity(), q: [0.0; NQ] });
        for i in 0..NQ {
            let ph = self.qw[i] * t + self.qp[i];
            s.config.q[i] = self.q0[i] + self.qa[i] * ph.sin();
            s.velocity.qd[i] = self.qa[i] * self.qw[i] * ph.cos();
            s.acceleration.qdd[i] = -self.qa[i] * self.qw[i] * self.qw[i] * ph.sin();
        }
        let w = self.pw;
        let pos = self.p0 + self.pa * (w * t).sin();
        s.velocity.linear = self.pa * (w * (w * t).cos());
        s.acceleration.linear = self.pa * (-w * w * (w * t).sin());
        let (psi, psid, psidd) = (self.psi.0 * (self.psi.1 * t).sin(), 0.0, 0.0);
        let psid = psid + self.psi.0 * self.psi.1 * (self.psi.1 * t).cos();
        let psidd = psidd - self.psi.0 * self.psi.1 * self.psi.1 * (self.psi.1 * t).sin();
        let phi = self.phi.0 * (self.phi.1 * t).sin();
        let phid = self.phi.0 * self.phi.1 * (self.phi.1 * t).cos();
        let phidd = -self.phi.0 * self.phi.1 * self.phi.1 * (self.phi.1 * t).sin();
        let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), psi);
        let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), phi);
        let xw = rz * Vector3::x(); // world direction of the x axis after Rz
        s.velocity.angular = Vector3::z() * psid + xw * phid;
        s.acceleration.angular = Vector3::z() * psidd + xw * phidd + Vector3::z().cross(&xw) * (psid * phid);
        s.config.base = Isometry3::from_parts(Translation3::from(pos), rz * rx * self.r0);
        s
    }
}

fn energy(m: &Model, d: &mut Data, s: &State) -> f64 {
    kinetic_energy(m, d, &s.config, &s.velocity) + potential_energy(m, d, &s.config)
}

#[test]
fn trajectory_derivatives_are_consistent() {
    // The test's own analytic base velocity/acceleration must match finite differences.
    let m = model();
    let mut rng = Rng(5);
    let tr = Trajectory::random(&m, &mut rng);
    let h = 1e-6;
    let (a, b, c) = (tr.state(0.3 - h), tr.state(0.3), tr.state(0.3 + h));
    let dr = c.config.base.rotation * a.config.base.rotation.inverse();
    assert!((dr.scaled_axis() / (2.0 * h) - b.velocity.angular).norm() < 1e-6);
    let (ha, hc) = (tr.state(0.3 - h).velocity.angular, tr.state(0.3 + h).velocity.angular);
    assert!(((hc - ha) / (2.0 * h) - b.acceleration.angular).norm() < 1e-6);
}

#[test]
fn power_balance_holds_on_random_trajectories() {
    // τ·q̇ + W·twist = d(T + V)/dt, W the external wrench on the free-floating pelvis.
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(42);
    for _ in 0..30 {
        let tr = Trajectory::random(&m, &mut rng);
        let t = rng.range(0.0, 2.0);
        let s = tr.state(t);
        let w = rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration).external;
        let tau = d_tau(&m, &s);
        let p = s.config.base.translation.vector;
        let n_pelvis = w.torque - p.cross(&w.force);
        let power: f64 = tau.iter().zip(&s.velocity.qd).map(|(t, v)| t * v).sum::<f64>()
            + w.force.dot(&s.velocity.linear)
            + n_pelvis.dot(&s.velocity.angular);
        let h = 1e-5;
        let de = (energy(&m, &mut d, &tr.state(t + h)) - energy(&m, &mut d, &tr.state(t - h))) / (2.0 * h);
        assert!((power - de).abs() < 1e-6 * (1.0 + de.abs()), "power {power} vs dE/dt {de}");
    }
}

fn d_tau(m: &Model, s: &State) -> [f64; NQ] {
    let mut d = Data::new(m);
    rnea(m, &mut d, &s.config, &s.velocity, &s.acceleration).tau
}

#[test]
fn external_wrench_equals_momentum_rate() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(99);
    let mg = m.gravity * m.total_mass;
    for _ in 0..30 {
        let tr = Trajectory::random(&m, &mut rng);
        let t = rng.range(0.0, 2.0);
        let s = tr.state(t);
        let w = rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration).external;
        let c = center_of_mass(&m, &mut d, &s.config);
        let h = 1e-5;
        let (sp, sm) = (tr.state(t + h), tr.state(t - h));
        let (hp, hm) = (momentum(&m, &mut d, &sp.config, &sp.velocity), momentum(&m, &mut d, &sm.config, &sm.velocity));
        let hdot = (hp.linear - hm.linear) / (2.0 * h);
        let ldot = (hp.angular - hm.angular) / (2.0 * h);
        assert!(close(&(w.force + mg), &hdot, 1e-7), "F + Mg {} vs ḣ {hdot}", w.force + mg);
        assert!(close(&(w.torque + c.cross(&mg)), &ldot, 1e-7), "N + c×Mg vs L̇");
        // momentum_rate is the analytic version; external_wrench the cheap path of zmp.
        let r = momentum_rate(&m, &mut d, &s.config, &s.velocity, &s.acceleration);
        assert!(close(&r.force, &hdot, 1e-7) && close(&r.torque, &ldot, 1e-7));
        let e = external_wrench(&m, &mut d, &s.config, &s.velocity, &s.acceleration);
        assert!(close(&e.force, &w.force, 1e-12) && close(&e.torque, &w.torque, 1e-12));
        // Linear momentum is M times the CoM velocity.
        let cv = (center_of_mass(&m, &mut d, &sp.config) - center_of_mass(&m, &mut d, &sm.config)) / (2.0 * h);
        let hm0 = momentum(&m, &mut d, &s.config, &s.velocity);
        assert!(close(&(cv * m.total_mass), &hm0.linear, 1e-7));
        assert!(close(&hm0.angular_about_com, &(hm0.angular - hm0.com.cross(&hm0.linear)), 1e-12));
    }
}

#[test]
fn dynamics_are_invariant_under_base_translation_and_yaw() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(1234);
    for _ in 0..30 {
        let s = Trajectory::random(&m, &mut rng).state(rng.range(0.0, 1.0));
        let shift = Vector3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-0.5, 0.5));
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.range(-3.1, 3.1));
        let mut s2 = s;
        s2.config.base = Isometry3::from_parts(Translation3::from(shift), yaw) * s.config.base;
        s2.velocity.linear = yaw * s.velocity.linear;
        s2.velocity.angular = yaw * s.velocity.angular;
        s2.acceleration.linear = yaw * s.acceleration.linear;
        s2.acceleration.angular = yaw * s.acceleration.angular;
        let w1 = *rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration);
        let w2 = *rnea(&m, &mut d, &s2.config, &s2.velocity, &s2.acceleration);
        for (a, b) in w1.tau.iter().zip(&w2.tau) {
            assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "τ {a} vs {b}");
        }
        let f = yaw * w1.external.force;
        assert!(close(&w2.external.force, &f, 1e-12));
        assert!(close(&w2.external.torque, &(yaw * w1.external.torque + shift.cross(&f)), 1e-11));
        let z1 = zmp(&m, &mut d, &s, 0.0);
        let z2 = zmp(&m, &mut d, &s2, shift.z);
        if let (Some(z1), Some(z2)) = (z1, z2) {
            let moved = (yaw * Vector3::new(z1.x, z1.y, 0.0) + shift).xy();
            assert!((z2 - moved).norm() < 1e-9 * (1.0 + moved.norm()), "ZMP {z2} vs {moved}");
        } else {
            assert_eq!(z1.is_some(), z2.is_some());
        }
    }
}

#[test]
fn zmp_is_where_the_horizontal_moment_vanishes() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(77);
    let mut checked = 0;
    for _ in 0..40 {
        let s = Trajectory::random(&m, &mut rng).state(rng.range(0.0, 1.0));
        let gz = rng.range(-0.2, 0.2);
        let w = rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration).external;
        match zmp(&m, &mut d, &s, gz) {
            Some(p) => {
                let pz = Vector3::new(p.x, p.y, gz);
                let n = w.torque - pz.cross(&w.force);
                assert!(n.x.abs() < 1e-9 && n.y.abs() < 1e-9, "moment about the ZMP {n}");
                checked += 1;
            }
            None => assert!(w.force.z <= 1e-6 * 18.0 * G),
        }
    }
    assert!(checked > 20);
}

#[test]
fn double_support_split_sums_to_the_total_and_follows_the_zmp() {
    let m = model();
    let mut d = Data::new(&m);
    let mut rng = Rng(2024);
    let mut seen_interior = 0;
    for _ in 0..40 {
        let s = Trajectory::random(&m, &mut rng).state(rng.range(0.0, 1.0));
        let w = rnea(&m, &mut d, &s.config, &s.velocity, &s.acceleration).external;
        let free = d_tau(&m, &s);
        let Ok(sd) = support_wrenches(&m, &mut d, Support::Double, 0.0).copied() else {
            assert!(w.force.z <= 1e-6 * 18.0 * G);
            continue;
        };
        let (l, r) = (sd.left, sd.right);
        assert!(((l.share + r.share) - 1.0).abs() < 1e-15);
        assert!(close(&(l.force + r.force), &w.force, 1e-12));
        let moment = |c: &ContactWrench| c.cop.cross(&c.force) + Vector3::z() * c.free_moment;
        assert!(close(&(moment(&l) + moment(&r)), &w.torque, 1e-9), "moments sum to the total");
        // Share = ZMP's position along the ankle segment, clamped.
        forward_kinematics(&m, &mut d, &s.config);
        let (al, ar) = (d.pos[foot_body(Foot::Left)].xy(), d.pos[foot_body(Foot::Right)].xy());
        let t = ((sd.zmp - al).dot(&(ar - al)) / (ar - al).norm_squared()).clamp(0.0, 1.0);
        assert!((r.share - t).abs() < 1e-12);
        if t > 0.0 && t < 1.0 {
            seen_interior += 1;
        }
        // The load-weighted CoP is the ZMP.
        assert!(((l.cop * l.share + r.cop * r.share).xy() - sd.zmp).norm() < 1e-12);
        // Torques: the free-floating torques minus the feet's reaction moments (checked through
        // the residual on the pelvis: with contacts it carries no external wrench).
        let mut residual_check = 0.0f64;
        for foot in [Foot::Left, Foot::Right] {
            let c = sd.foot(foot);
            for j in leg_joints(foot) {
                let b = j + 1;
                let m_about = c.cop.cross(&c.force) + Vector3::z() * c.free_moment - d.pos[b].cross(&c.force);
                residual_check = residual_check.max((free[j] - d.axis[b].dot(&m_about) - sd.tau[j]).abs());
            }
        }
        assert!(residual_check < 1e-9);
        assert_eq!(&sd.tau[12..], &free[12..]);
    }
    assert!(seen_interior > 3);
}

#[test]
fn pulling_on_the_floor_is_reported() {
    let m = model();
    let mut d = Data::new(&m);
    let mut acc = Acceleration::ZERO;
    acc.linear = Vector3::new(0.0, 0.0, -2.0 * G); // falling faster than gravity
    rnea(&m, &mut d, &m.standing_config(), &Velocity::ZERO, &acc);
    let e = support_wrenches(&m, &mut d, Support::Double, 0.0).unwrap_err();
    let ContactError::NoVerticalLoad { fz } = e;
    assert!((fz + 18.0 * G).abs() < 1e-9);
    let s = State { config: m.standing_config(), velocity: Velocity::ZERO, acceleration: acc };
    assert!(zmp(&m, &mut d, &s, 0.0).is_none());
}

#[test]
fn fk_places_the_standing_soles_on_the_floor() {
    let m = model();
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &m.standing_config());
    for (foot, y) in [(Foot::Left, 0.055), (Foot::Right, -0.055)] {
        let b = foot_body(foot);
        // pelvis_height is given to 1 µm in the TOML
        assert!((d.pos[b].z - 0.035).abs() < 1e-6);
        assert!((d.pos[b].y - y).abs() < 1e-12);
        assert!((d.rot[b] - Matrix3::identity()).norm() < 1e-12, "soles level");
        // Foot frame equals leg_fk's ankle frame.
        let q6: [f64; 6] = m.config.standing.q[leg_joints(foot)].try_into().unwrap();
        let a = leg_fk(&m, foot, &m.standing_config().base, &q6);
        assert!((a.translation.vector - d.pos[b]).norm() < 1e-15);
    }
    // Standing CoM is above the support polygon, between the feet.
    let c = d.com_total;
    assert!(c.y.abs() < 1e-12 && c.x > -0.045 && c.x < 0.085, "{c}");
}
