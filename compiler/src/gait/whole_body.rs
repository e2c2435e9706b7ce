//! Steps 2 and 3 of the paper: the hip (pelvis) trajectory by ZMP preview control on the
//! cart-table model, corrected with the full multibody ZMP, and every joint by the leg IK.
//!
//! 1. The cart-table preview controller tracks the ZMP reference → a CoM plan.
//! 2. The pelvis is placed so the CoM follows the plan (standing CoM offset in the pelvis frame,
//!    divided by the measured CoM-per-pelvis gain); its height follows the ground; its yaw is the
//!    mean of the feet's yaws; it stays upright.
//! 3. Legs by IK to the feet of the timeline, arms swing against the legs.
//! 4. Velocities and accelerations by central differences of the sampled motion (so they are
//!    exactly those of the motion the robot will play), then the full Newton–Euler ZMP.
//! 5. The ZMP error `reference − multibody` goes through the same preview controller (a second
//!    preview pass, Kajita 2003 §IV) and the result is added to the pelvis; steps 3–5 repeat until
//!    the multibody ZMP tracks the reference within [`TRACKING_TOLERANCE`].

use super::preview::{AxisTrajectory, PreviewGains, track};
use super::spline::Pva;
use super::timeline::{Contact, FootState, Timeline, unwrap_near};
use crate::robot::dynamics::{ContactError, SupportDynamics};
use crate::robot::{self, Acceleration, Config, Data, Foot, Model, NQ, Velocity};
use language::ir::SoleMode;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Stop iterating when the multibody ZMP is within this of the reference everywhere (m).
pub const TRACKING_TOLERANCE: f64 = 0.001;
/// Largest number of multibody correction passes.
pub const MAX_CORRECTIONS: usize = 8;
/// Sample stride of the coarse correction passes (4 × 5 ms = 20 ms).
pub const COARSE_STRIDE: usize = 4;
/// Coarse tracking error (m) below which the coarse passes take their differences at the control
/// rate (IK at each coarse sample's two neighbours too).
pub const COARSE_EXACT_BELOW: f64 = 0.05;
/// Coarse tracking error (m) below which one more correction goes straight to the full-rate passes.
pub const COARSE_HANDOFF: f64 = 0.002;
/// Preview horizon (s).
pub const PREVIEW_TIME: f64 = 1.6;
/// Arm swing gain (rad of shoulder pitch per m of fore-aft foot separation in the pelvis frame).
pub const ARM_SWING_GAIN: f64 = 1.5;

/// A sampled whole-body motion. Index `k` is time `k · dt`. Joint order: [`robot::JOINT_NAMES`].
#[derive(Clone, Debug, Default)]
pub struct Motion {
    pub dt: f64,
    pub base: Vec<Isometry3<f64>>,
    pub q: Vec<[f64; NQ]>,
    pub base_vel: Vec<[Vector3<f64>; 2]>,
    pub base_acc: Vec<[Vector3<f64>; 2]>,
    pub qd: Vec<[f64; NQ]>,
    pub qdd: Vec<[f64; NQ]>,
    pub com: Vec<Vector3<f64>>,
    /// Full-multibody ZMP on the support surface (m).
    pub zmp: Vec<[f64; 2]>,
    pub zmp_ref: Vec<[f64; 2]>,
    /// Feet of the timeline per sample (left, right).
    pub feet: Vec<[FootState; 2]>,
    /// Max |multibody − reference| after each full-rate pass (m), after the coarse passes.
    pub tracking_history: Vec<f64>,
    /// Max |multibody − reference| at the coarse samples after each coarse pass (m), first entry:
    /// no correction.
    pub coarse_history: Vec<f64>,
    /// Per sample, the full Newton–Euler joint torques and contact wrenches of this motion
    /// ([`robot::support_wrenches`] after [`robot::rnea`]), from the same pass as `zmp`, so the
    /// verifier does not recompute them. Whoever edits `q`, `qd` or `qdd` must clear it (the
    /// verifier then recomputes every sample).
    pub dynamics: Vec<Result<SupportDynamics, ContactError>>,
}

impl Motion {
    pub fn len(&self) -> usize {
        self.q.len()
    }

    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    pub fn config(&self, k: usize) -> Config {
        Config { base: self.base[k], q: self.q[k] }
    }

    pub fn velocity(&self, k: usize) -> Velocity {
        Velocity { linear: self.base_vel[k][0], angular: self.base_vel[k][1], qd: self.qd[k] }
    }

    pub fn acceleration(&self, k: usize) -> Acceleration {
        Acceleration { linear: self.base_acc[k][0], angular: self.base_acc[k][1], qdd: self.qdd[k] }
    }

    /// Largest ZMP tracking error of the final motion (m).
    pub fn max_tracking_error(&self) -> f64 {
        self.zmp.iter().zip(&self.zmp_ref).map(|(z, r)| (z[0] - r[0]).hypot(z[1] - r[1])).fold(0.0, f64::max)
    }
}

/// Why a motion could not be generated: the leg IK failed at `time` for `foot`.
#[derive(Clone, Debug, PartialEq)]
pub struct IkFailure {
    pub sample: usize,
    pub foot: Foot,
    pub message: String,
    /// Ankle distance from the hip centre that was asked for, and the leg's reach (m).
    pub distance: f64,
    pub reach: f64,
}

/// Options of the whole-body generator; per-sample gait options come from the phase statements.
pub struct WholeBodyOptions<'a> {
    /// Arm swing on/off per sample's statement.
    pub arm_swing: &'a dyn Fn(usize) -> bool,
    /// Worker threads for the per-sample IK and dynamics (contiguous chunks of samples, merged in
    /// order: the result does not depend on it). 0: the machine's parallelism, at most 2.
    pub threads: usize,
}

/// Threads to use for `requested` (0: available parallelism, capped at 2).
pub fn worker_threads(requested: usize) -> usize {
    if requested > 0 { requested } else { std::thread::available_parallelism().map_or(1, |p| p.get().min(2)) }
}

/// `(0..n).map(f).collect()`, the second half on a second thread when there is one.
fn par_collect<T: Send>(n: usize, threads: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    if threads < 2 || n < 2 {
        return (0..n).map(f).collect();
    }
    let mid = n / 2;
    std::thread::scope(|s| {
        let back = s.spawn(|| (mid..n).map(f).collect::<Vec<T>>());
        let mut out: Vec<T> = Vec::with_capacity(n);
        out.extend((0..mid).map(f));
        out.extend(back.join().expect("sampling does not panic"));
        out
    })
}

/// Fills `out[k] = f(k, data)` for every sample (see [`par_each`]).
fn par_fill<T: Send, E: Send>(
    model: &Model,
    out: &mut [T],
    threads: usize,
    f: &(dyn Fn(usize, &mut Data) -> Result<T, E> + Sync),
) -> Result<(), E> {
    par_each(model, out, threads, &|k, o, data| {
        *o = f(k, data)?;
        Ok(())
    })
}

/// Runs `f(k, &mut out[k], data)` for every sample, on `threads` threads over contiguous chunks,
/// each with its own [`Data`]. Samples are independent, so the output is the same for any thread
/// count; an error is the one of the first failing sample.
fn par_each<T: Send, E: Send>(
    model: &Model,
    out: &mut [T],
    threads: usize,
    f: &(dyn Fn(usize, &mut T, &mut Data) -> Result<(), E> + Sync),
) -> Result<(), E> {
    let run = |start: usize, out: &mut [T]| -> Result<(), E> {
        let mut data = Data::new(model);
        for (i, o) in out.iter_mut().enumerate() {
            f(start + i, o, &mut data)?;
        }
        Ok(())
    };
    if threads <= 1 || out.len() < 64 {
        return run(0, out);
    }
    let chunk = out.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let run = &run;
        let handles: Vec<_> =
            out.chunks_mut(chunk).enumerate().map(|(c, o)| scope.spawn(move || run(c * chunk, o))).collect();
        // Joined in chunk order: the first error is that of the earliest sample.
        let mut result = Ok(());
        for h in handles {
            let r = h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
            if result.is_ok() {
                result = r;
            }
        }
        result
    })
}

/// Central differences with the ends clamped (`x_{-1} = x_0`, `x_n = x_{n-1}`):
/// `v_k = (x_{k+1} − x_{k−1}) / 2dt`, `a_k = (x_{k+1} − 2x_k + x_{k−1}) / dt²`.
pub fn central_difference(x: &[f64], dt: f64, k: usize) -> (f64, f64) {
    let n = x.len();
    let prev = x[k.saturating_sub(1)];
    let next = x[(k + 1).min(n - 1)];
    ((next - prev) / (2.0 * dt), (next - 2.0 * x[k] + prev) / (dt * dt))
}

/// Generates the whole-body motion for a timeline.
pub fn generate(model: &Model, tl: &Timeline, options: &WholeBodyOptions) -> Result<Motion, IkFailure> {
    let n = tl.sample_count;
    let dt = tl.dt;
    let mut data = Data::new(model);
    // Standing posture: CoM offset from the pelvis, and the CoM height the cart-table uses.
    let standing = model.standing_config();
    robot::forward_kinematics(model, &mut data, &standing);
    let com0 = data.com_total;
    let pelvis0 = standing.base.translation.vector;
    let com_offset = com0 - pelvis0;
    let z_c = com0.z;
    let gains = PreviewGains::standard(dt, z_c, PREVIEW_TIME);
    let gain = com_per_pelvis_gain(model, &mut data, &standing).unwrap_or(1.0).clamp(0.3, 1.0);

    let mut rx = Vec::with_capacity(n);
    let mut ry = Vec::with_capacity(n);
    tl.zmp_reference(&mut rx, &mut ry);
    let mut ground: Vec<Pva> = Vec::with_capacity(n);
    tl.ground_height(&mut ground);
    let mut cx = AxisTrajectory::default();
    let mut cy = AxisTrajectory::default();
    let threads = worker_threads(options.threads);
    track_both(&gains, [&rx, &ry], [&mut cx, &mut cy], threads);

    let mut feet: Vec<[FootState; 2]> = par_collect(n, threads, &|k| tl.feet(tl.time(k)));
    let mut m = Motion {
        dt,
        base: vec![Isometry3::identity(); n],
        q: vec![[0.0; NQ]; n],
        base_vel: vec![[Vector3::zeros(); 2]; n],
        base_acc: vec![[Vector3::zeros(); 2]; n],
        qd: vec![[0.0; NQ]; n],
        qdd: vec![[0.0; NQ]; n],
        com: vec![Vector3::zeros(); n],
        zmp: vec![[0.0; 2]; n],
        zmp_ref: rx.iter().zip(&ry).map(|(&x, &y)| [x, y]).collect(),
        // Filled at the end; the passes read `feet`.
        feet: Vec::new(),
        tracking_history: Vec::new(),
        coarse_history: Vec::new(),
        dynamics: vec![Err(ContactError::NoVerticalLoad { fz: 0.0 }); n],
    };
    // Per-sample constants hoisted out of the passes.
    let arms: Vec<bool> = (0..n).map(|k| (options.arm_swing)(k)).collect();
    // Support of each sample, as the verifier takes it (the phase at `k · dt`).
    let supports: Vec<crate::bundle::Support> = (0..n).map(|k| tl.phases[tl.phase_at(k as f64 * dt)].support).collect();
    // Pelvis yaw: mean of the feet's yaws, unwrapped along the motion.
    let mut yaw = Vec::with_capacity(n);
    let mut prev = 0.0;
    for (k, f) in feet.iter().enumerate() {
        let l = if k == 0 { f[0].yaw } else { unwrap_near(prev, f[0].yaw) };
        let r = unwrap_near(l, f[1].yaw);
        let y = (l + r) / 2.0;
        prev = y;
        yaw.push(y);
    }
    // Walking crouch: lower the pelvis where, and only as far as, the legs need it.
    let mut crouch: Vec<Pva> = Vec::with_capacity(n);
    let planned: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let off = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw[k]) * com_offset;
            [cx.pos[k] - off.x, cy.pos[k] - off.y]
        })
        .collect();
    {
        let nominal: Vec<f64> = ground.iter().map(|g| pelvis0.z + g.p).collect();
        let mut needed = Vec::with_capacity(n);
        crouch_needed(model, &feet, &planned, &yaw, &nominal, &mut needed);
        Timeline::sample_scalar(&crouch_knots(tl, &needed), dt, n, &mut crouch);
    }
    // The pelvis of the plan, before the multibody correction moves it by millimetres.
    let planned_pelvis = |k: usize| {
        let base = Isometry3::from_parts(
            Translation3::new(planned[k][0], planned[k][1], pelvis0.z + ground[k].p - crouch[k].p),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw[k]),
        );
        robot::Frame::of(&base)
    };
    lean_swing_soles(model, tl, &mut feet, &planned_pelvis);
    // Correction added to the CoM plan (m), per axis.
    let mut corr_x = vec![0.0; n];
    let mut corr_y = vec![0.0; n];
    let mut ex = vec![0.0; n];
    let mut ey = vec![0.0; n];
    let mut dx = AxisTrajectory::default();
    let mut dy = AxisTrajectory::default();
    // The pelvis and joints of sample `k` for the current correction.
    let pose_at = |k: usize, corr_x: &[f64], corr_y: &[f64]| -> Result<(Isometry3<f64>, [f64; NQ]), IkFailure> {
        let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw[k]);
        let off = rot * com_offset;
        // Pelvis at the planned CoM minus the standing offset; the corrections are in ZMP terms and
        // the pelvis moves the CoM by only `gain` per metre (the stance leg stays put).
        let bx = cx.pos[k] - off.x + corr_x[k] / gain;
        let by = cy.pos[k] - off.y + corr_y[k] / gain;
        let bz = pelvis0.z + ground[k].p - crouch[k].p;
        let base = Isometry3::from_parts(Translation3::new(bx, by, bz), rot);
        let feet = &feet[k];
        let q = whole_body_ik(model, &base, feet, arms[k]).map_err(|(foot, message)| {
            let leg = model.leg(foot);
            let hip = base * nalgebra::Point3::from(leg.hip);
            let a = feet[foot_slot(foot)].ankle;
            IkFailure {
                sample: k,
                foot,
                message,
                distance: (Vector3::new(a[0], a[1], a[2]) - hip.coords).norm(),
                reach: leg.thigh + leg.shank,
            }
        })?;
        Ok((base, q))
    };

    // Coarse passes: the same correction on every COARSE_STRIDE-th sample (IK there, velocities and
    // accelerations by central differences on that grid, multibody ZMP by Newton–Euler), the error
    // interpolated linearly in between. They bring the correction most of the way at a fraction of
    // the cost; the full-rate passes below then start from it, and only those make the motion.
    let coarse: Vec<usize> = (0..n).step_by(COARSE_STRIDE).collect();
    if n >= 8 * COARSE_STRIDE {
        let mut poses = vec![[(Isometry3::identity(), [0.0; NQ]); 3]; coarse.len()];
        let mut zmps = vec![[0.0; 2]; coarse.len()];
        let mut best = f64::INFINITY;
        let mut saved = (corr_x.clone(), corr_y.clone());
        for _ in 0..MAX_CORRECTIONS {
            // Once the error is down to a few millimetres, each coarse sample is computed with its
            // two neighbours at the control rate, so its velocities, accelerations and ZMP are
            // exactly those of a full-rate pass (before, differences over the coarse grid are
            // close enough, at a third of the IK).
            let exact = best < COARSE_EXACT_BELOW;
            {
                let (cxr, cyr) = (&corr_x, &corr_y);
                par_fill(model, &mut poses, threads, &|j, _| {
                    let k = coarse[j];
                    let mid = pose_at(k, cxr, cyr)?;
                    if !exact {
                        return Ok([mid, mid, mid]);
                    }
                    Ok([pose_at(k.saturating_sub(1), cxr, cyr)?, mid, pose_at((k + 1).min(n - 1), cxr, cyr)?])
                })?;
            }
            let (poses_r, feet) = (&poses, &feet);
            let last = coarse.len() - 1;
            par_fill(model, &mut zmps, threads, &|j, data| -> Result<_, ()> {
                let k = coarse[j];
                let (p, y, h) = if exact {
                    let q = &poses_r[j];
                    ([&q[0], &q[1], &q[2]], [yaw[k.saturating_sub(1)], yaw[k], yaw[(k + 1).min(n - 1)]], dt)
                } else {
                    let (jp, jn) = (j.saturating_sub(1), (j + 1).min(last));
                    (
                        [&poses_r[jp][1], &poses_r[j][1], &poses_r[jn][1]],
                        [yaw[coarse[jp]], yaw[k], yaw[coarse[jn]]],
                        COARSE_STRIDE as f64 * dt,
                    )
                };
                let (cfg, v, a) = differentiate_sample(p, y, h);
                Ok(multibody_zmp(model, data, &cfg, &v, &a, &feet[k]).0)
            })
            .expect("infallible");
            let mut worst: f64 = 0.0;
            for (j, &k) in coarse.iter().enumerate() {
                let e = [m.zmp_ref[k][0] - zmps[j][0], m.zmp_ref[k][1] - zmps[j][1]];
                worst = worst.max(e[0].hypot(e[1]));
                // Linear in between coarse samples, held after the last one.
                let end = coarse.get(j + 1).copied().unwrap_or(n);
                for i in k..end {
                    let (ex1, ey1) = match coarse.get(j + 1) {
                        Some(&k1) => {
                            let r = m.zmp_ref[k1];
                            let s = (i - k) as f64 / (k1 - k) as f64;
                            let e1 = [r[0] - zmps[j + 1][0], r[1] - zmps[j + 1][1]];
                            (e[0] + s * (e1[0] - e[0]), e[1] + s * (e1[1] - e[1]))
                        }
                        None => (e[0], e[1]),
                    };
                    ex[i] = ex1;
                    ey[i] = ey1;
                }
            }
            m.coarse_history.push(worst);
            if worst > best {
                // Worse: back to the previous correction, and on to the full-rate passes.
                (corr_x, corr_y) = saved;
                break;
            }
            let plateau = worst > 0.8 * best;
            best = worst;
            if worst <= TRACKING_TOLERANCE || plateau {
                break;
            }
            saved.0.clone_from(&corr_x);
            saved.1.clone_from(&corr_y);
            apply_correction(&gains, threads, dt, &mut ex, &mut ey, &mut dx, &mut dy, &mut corr_x, &mut corr_y);
            // Close enough that this correction should bring it within tolerance: the full-rate
            // pass measures that instead of one more coarse pass.
            if worst <= COARSE_HANDOFF {
                break;
            }
        }
    }

    let mut best = f64::INFINITY;
    // The best motion so far (restored if a pass makes things worse, instead of regenerating it).
    let mut snapshot: Option<Motion> = None;
    for pass in 0..=MAX_CORRECTIONS {
        {
            // Written in place: the pose of each sample straight into the motion's streams.
            let (cxr, cyr) = (&corr_x, &corr_y);
            let mut poses: Vec<_> = m.base.iter_mut().zip(m.q.iter_mut()).collect();
            par_each(model, &mut poses, threads, &|k, (base, q), _| {
                (**base, **q) = pose_at(k, cxr, cyr)?;
                Ok(())
            })?;
        }
        differentiate(&mut m, &yaw);
        let mut worst: f64 = 0.0;
        {
            // The dynamics streams are taken out while the pass reads the motion, and written in place.
            let (mut zmp, mut com, mut dynamics) =
                (std::mem::take(&mut m.zmp), std::mem::take(&mut m.com), std::mem::take(&mut m.dynamics));
            let mut out: Vec<_> = zmp.iter_mut().zip(com.iter_mut()).zip(dynamics.iter_mut()).collect();
            let mm = &m;
            par_each(model, &mut out, threads, &|k, ((zmp, com), dynamics), data| -> Result<_, ()> {
                robot::rnea(model, data, &mm.config(k), &mm.velocity(k), &mm.acceleration(k));
                let surface = support_surface(&feet[k]);
                let c = data.com_total;
                // No vertical load cannot happen while walking (|a_z| ≪ g); fall back to the CoM projection.
                **zmp =
                    robot::zmp_of_wrench(model, &data.wrenches.external, surface).map_or([c.x, c.y], |p| [p.x, p.y]);
                **com = c;
                **dynamics = robot::support_wrenches(model, data, supports[k], surface).copied();
                Ok(())
            })
            .expect("infallible");
            drop(out);
            (m.zmp, m.com, m.dynamics) = (zmp, com, dynamics);
        }
        for k in 0..n {
            let zmp = m.zmp[k];
            ex[k] = m.zmp_ref[k][0] - zmp[0];
            ey[k] = m.zmp_ref[k][1] - zmp[1];
            worst = worst.max(ex[k].hypot(ey[k]));
        }
        m.tracking_history.push(worst);
        if worst > best {
            // The last correction made things worse: keep the previous motion and stop.
            if let Some(prev) = snapshot.take() {
                let history = std::mem::take(&mut m.tracking_history);
                let coarse_history = std::mem::take(&mut m.coarse_history);
                m = prev;
                m.tracking_history = history;
                m.coarse_history = coarse_history;
            }
            break;
        }
        // Stop when within tolerance, or when a pass no longer gains a fifth (a plateau set by the
        // clamped ends and the sampling, which further passes only shuffle).
        let plateau = worst > 0.8 * best;
        best = worst;
        if worst <= TRACKING_TOLERANCE || pass == MAX_CORRECTIONS || plateau {
            break;
        }
        match snapshot.as_mut() {
            Some(s) => s.clone_from(&m),
            None => snapshot = Some(m.clone()),
        }
        apply_correction(&gains, threads, dt, &mut ex, &mut ey, &mut dx, &mut dy, &mut corr_x, &mut corr_y);
    }
    m.feet = feet;
    Ok(m)
}

/// Margin (rad) a leaned swing sole keeps from the ankle's dorsiflexion limit: the multibody
/// correction still moves the pelvis by millimetres, and the ankle's roll couples a little.
const ANKLE_FOLD_MARGIN: f64 = 0.05;
/// Largest extra toe-down pitch (rad) a swing sole takes; a leg that needs more is left to the
/// IK's diagnostic.
const MAX_SWING_LEAN: f64 = 0.6;
/// How close (rad) to [`ANKLE_FOLD_MARGIN`] the ankle of a swing, sampled every
/// [`LEAN_SCREEN_STRIDE`]-th sample, must come before every sample of it is measured (it moves
/// by ~0.005 rad per sample in a fold).
const LEAN_SCREEN: f64 = 0.15;
const LEAN_SCREEN_STRIDE: usize = 8;
/// The ankle pitch among a leg's six joints (hip yaw, roll, pitch, knee, ankle pitch, roll).
const ANKLE_PITCH: usize = 4;

/// Pitches each swing sole further toe-down, by a smooth bump over its flight, wherever the leg
/// would otherwise bend its ankle past dorsiflexion with the pelvis at `pelvis(k)` (world
/// frame, per sample): a trailing foot lifted high behind the hip, over a stair edge beside it
/// or onto a step, folds the knee until the shank lies nearly flat, and a sole held near level
/// then asks the ankle for more than it has (a sideways route along a staircase: −1.03 rad
/// against the −1.0 rad limit). In the air the sole's pitch is free; the bump is a pair of
/// minimum-jerk segments at rest at lift-off, at its peak and at touchdown (C², like the
/// timeline's own curves), and the verifier checks the leaned sole's clearance like any other.
/// Level soles (the gait option) stay level, and kicks keep their own sole motion.
pub fn lean_swing_soles(
    model: &Model,
    tl: &Timeline,
    feet: &mut [[FootState; 2]],
    pelvis: &dyn Fn(usize) -> robot::Frame,
) {
    use super::spline::Quintic;
    let n = feet.len();
    let dt = tl.dt;
    for s in tl.swings.iter().filter(|s| !s.kick && s.sole_mode != SoleMode::Level) {
        let slot = foot_slot(s.foot);
        let lower = model.joints[robot::leg_joints(s.foot).start + ANKLE_PITCH].lower + ANKLE_FOLD_MARGIN;
        let k0 = ((s.t_liftoff / dt).ceil() as usize).min(n);
        let k1 = ((s.t_touchdown / dt).floor() as usize + 1).min(n);
        // How far past the margin the ankle would bend at sample k (negative: within it).
        let need = |k: usize, feet: &[[FootState; 2]]| {
            let f = &feet[k][slot];
            if f.contact != Contact::Air {
                return f64::NEG_INFINITY;
            }
            robot::leg_angles(model, s.foot, &pelvis(k), &ankle_frame(f))
                .map_or(f64::NEG_INFINITY, |q| lower - q[ANKLE_PITCH])
        };
        if (k0..k1).step_by(LEAN_SCREEN_STRIDE).all(|k| need(k, feet) < -LEAN_SCREEN) {
            continue;
        }
        let needs: Vec<f64> = (k0..k1).map(|k| need(k, feet)).collect();
        let Some((peak, &most)) = needs.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else { continue };
        if most <= 0.0 {
            continue;
        }
        let (t0, t1) = (s.t_liftoff, s.t_touchdown);
        let t_peak = ((k0 + peak) as f64 * dt).clamp(t0 + 0.1 * (t1 - t0), t1 - 0.1 * (t1 - t0));
        let (rise, fall) = (Quintic::rest_to_rest(t0, 0.0, t_peak, 1.0), Quintic::rest_to_rest(t_peak, 1.0, t1, 0.0));
        let bump = |t: f64| if t <= t_peak { rise.eval(t).p } else { fall.eval(t).p };
        let lean = needs
            .iter()
            .enumerate()
            .filter(|(_, need)| **need > 0.0)
            .map(|(i, need)| need / bump((k0 + i) as f64 * dt).max(1e-9))
            .fold(0.0, f64::max);
        if lean > MAX_SWING_LEAN {
            continue;
        }
        for (k, f) in feet.iter_mut().enumerate().take(k1).skip(k0) {
            f[slot].pitch += lean * bump(k as f64 * dt);
        }
    }
}

/// Fraction of the leg's reach (hip centre → ankle) the crouch keeps every leg within: the rest
/// is room for the multibody correction's pelvis shifts and for the IK.
pub const CROUCH_REACH: f64 = 0.96;

/// Per sample, how far (m) the pelvis must come down from its nominal height (standing height
/// above the ground profile) so that both legs stay within [`CROUCH_REACH`] of their reach, with
/// the hips where the planned CoM puts them (`pelvis_xy`, `yaw`: the pelvis of the cart-table plan
/// before the multibody correction, which moves it by millimetres) and the ankles where the
/// timeline puts them. Zero where the nominal height already fits.
pub fn crouch_needed(
    model: &Model,
    feet: &[[FootState; 2]],
    pelvis_xy: &[[f64; 2]],
    yaw: &[f64],
    nominal_z: &[f64],
    out: &mut Vec<f64>,
) {
    out.clear();
    for k in 0..feet.len() {
        let (s, c) = yaw[k].sin_cos();
        let mut lowest = f64::INFINITY;
        for foot in [Foot::Left, Foot::Right] {
            let leg = model.leg(foot);
            let r = CROUCH_REACH * (leg.thigh + leg.shank);
            let hx = pelvis_xy[k][0] + c * leg.hip.x - s * leg.hip.y;
            let hy = pelvis_xy[k][1] + s * leg.hip.x + c * leg.hip.y;
            let a = feet[k][foot_slot(foot)].ankle;
            let d2 = (a[0] - hx).powi(2) + (a[1] - hy).powi(2);
            // Highest pelvis with this ankle within reach (the hip centre sits `hip.z` below it).
            let top = a[2] + (r * r - d2).max(0.0).sqrt() - leg.hip.z;
            lowest = lowest.min(top);
        }
        out.push((nominal_z[k] - lowest).max(0.0));
    }
}

/// Knots `(t, m below the nominal pelvis height)` of the walking crouch from the per-sample need
/// (`needed`, [`crouch_needed`]): a knot at every phase boundary and at the thirds of every single
/// support and the halves of every other phase (≈ 0.3–0.47 s apart in Tab. 1). Between knots the crouch
/// is a minimum-jerk segment (C², at rest at every knot: a weighted mean `A (1 − s) + B s` of its
/// two knots with `s` rising from 0 to 1), so raising a knot never lowers the curve anywhere. Each
/// knot starts at the need at its time and the knots of each segment are raised (the earlier, the
/// later or both, whichever raises least) until the segment covers the need, which leaves the
/// crouch at least the need everywhere and within one segment of it: the pelvis comes down only around the steps that need it (long steps, steps up and down)
/// and only as far and as long as they need it, so a flat walk before a flight of stairs is not
/// crouched for the stairs and the trailing leg is not left folded after a step down. Zero at both
/// ends (the robot stands).
pub fn crouch_knots(tl: &Timeline, needed: &[f64]) -> Vec<(f64, f64)> {
    use super::spline::Quintic;
    let dt = tl.dt;
    let n = needed.len();
    if n == 0 {
        return vec![(0.0, 0.0)];
    }
    let mut times = vec![0.0];
    for p in &tl.phases {
        let parts = if p.kind == super::timeline::PhaseKind::SingleSupport { 3 } else { 2 };
        for i in 1..=parts {
            times.push(p.t0 + (p.t1 - p.t0) * i as f64 / parts as f64);
        }
    }
    times.dedup_by(|b, a| *b <= *a + 1e-9);
    let index = |t: f64| ((t / dt).round().max(0.0) as usize).min(n - 1);
    let last = times.len() - 1;
    let mut value: Vec<f64> =
        times.iter().enumerate().map(|(i, &t)| if i == 0 || i == last { 0.0 } else { needed[index(t)] }).collect();
    for i in 0..last {
        let (t0, t1) = (times[i], times[i + 1]);
        let q = Quintic::rest_to_rest(t0, value[i], t1, value[i + 1]);
        // Shortfall f and the weight w of the later knot at each sample of the segment: raising
        // the knots by (δa, δb) raises the curve there by δa (1 − w) + δb w. Of raising only the
        // earlier knot, only the later one, or both equally, the least total raise that covers
        // every shortfall: after a peak of the need that is the earlier knot (the peak's own), so
        // the crouch does not linger into the next segment.
        let (mut both, mut only_a, mut only_b) = (0.0_f64, 0.0_f64, 0.0_f64);
        let first = index(t0);
        for (off, &need) in needed[first..=index(t1)].iter().enumerate() {
            let t = (first + off) as f64 * dt;
            let f = need - q.eval(t).p;
            if f <= 0.0 {
                continue;
            }
            let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
            let w = w * w * w * (10.0 - 15.0 * w + 6.0 * w * w);
            both = both.max(f);
            only_a = if w < 1.0 - 1e-6 { only_a.max(f / (1.0 - w)) } else { f64::INFINITY };
            only_b = if w > 1e-6 { only_b.max(f / w) } else { f64::INFINITY };
        }
        if both > 0.0 {
            if only_a <= only_b && only_a <= 2.0 * both {
                value[i] += only_a;
            } else if only_b <= 2.0 * both {
                value[i + 1] += only_b;
            } else {
                value[i] += both;
                value[i + 1] += both;
            }
        }
    }
    times.into_iter().zip(value).collect()
}

/// One multibody correction: the ZMP error `ex`, `ey` (per sample, m) through the preview
/// controller, added to the correction `corr_x`, `corr_y`.
#[allow(clippy::too_many_arguments)]
fn apply_correction(
    gains: &PreviewGains,
    threads: usize,
    dt: f64,
    ex: &mut [f64],
    ey: &mut [f64],
    dx: &mut AxisTrajectory,
    dy: &mut AxisTrajectory,
    corr_x: &mut [f64],
    corr_y: &mut [f64],
) {
    let n = ex.len();
    // Near the ends the robot stands still and the preview cannot act before t = 0: errors
    // there (clamped differences, the correction's own start) are not corrected; the error
    // is held at its value half a second in (a static offset, removed by a shift).
    let edge = ((0.5 / dt) as usize).min(n / 2);
    for k in 0..edge {
        ex[k] = ex[edge];
        ey[k] = ey[edge];
        ex[n - 1 - k] = ex[n - 1 - edge];
        ey[n - 1 - k] = ey[n - 1 - edge];
    }
    // The correction starts at rest at the initial (static) error: the robot stands still at
    // t = 0, so a static offset is removed by a shift, not by a transient it cannot make.
    track_both(gains, [ex, ey], [dx, dy], threads);
    // The robot stands still before t = 0 and after the end: blend the correction into its end
    // values with a C² smoothstep so the motion starts and ends exactly at rest.
    let blend = ((0.5 / dt) as usize).min(n / 2);
    for axis in [&mut dx.pos, &mut dy.pos] {
        let (first, last) = (axis[0], axis[n - 1]);
        for k in 0..blend {
            let s = k as f64 / blend as f64;
            let w = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            axis[k] = first + w * (axis[k] - first);
            axis[n - 1 - k] = last + w * (axis[n - 1 - k] - last);
        }
    }
    for k in 0..n {
        corr_x[k] += dx.pos[k];
        corr_y[k] += dy.pos[k];
    }
}

/// The preview controller on the x and y references (each starting at rest at its first value),
/// the two axes side by side when there is a second worker thread: they are independent.
fn track_both(gains: &PreviewGains, refs: [&[f64]; 2], out: [&mut AxisTrajectory; 2], threads: usize) {
    let [ox, oy] = out;
    if threads < 2 {
        track(gains, refs[0], refs[0][0], ox);
        track(gains, refs[1], refs[1][0], oy);
        return;
    }
    std::thread::scope(|s| {
        s.spawn(|| track(gains, refs[1], refs[1][0], oy));
        track(gains, refs[0], refs[0][0], ox);
    });
}

/// Configuration, velocity and acceleration of the middle of three poses `h` seconds apart, by
/// central differences (as [`differentiate`] does at the control rate).
/// `yaw`: their pelvis yaws, unwrapped.
fn differentiate_sample(
    p: [&(Isometry3<f64>, [f64; NQ]); 3],
    yaw: [f64; 3],
    h: f64,
) -> (Config, Velocity, Acceleration) {
    let (bp, bc, bn) = (p[0].0.translation.vector, p[1].0.translation.vector, p[2].0.translation.vector);
    let [yp, yc, yn] = yaw;
    let mut v = Velocity {
        linear: (bn - bp) / (2.0 * h),
        angular: Vector3::new(0.0, 0.0, (yn - yp) / (2.0 * h)),
        qd: [0.0; NQ],
    };
    let mut a = Acceleration {
        linear: (bn - 2.0 * bc + bp) / (h * h),
        angular: Vector3::new(0.0, 0.0, (yn - 2.0 * yc + yp) / (h * h)),
        qdd: [0.0; NQ],
    };
    for j in 0..NQ {
        v.qd[j] = (p[2].1[j] - p[0].1[j]) / (2.0 * h);
        a.qdd[j] = (p[2].1[j] - 2.0 * p[1].1[j] + p[0].1[j]) / (h * h);
    }
    (Config { base: p[1].0, q: p[1].1 }, v, a)
}

fn foot_slot(f: Foot) -> usize {
    match f {
        Foot::Left => 0,
        Foot::Right => 1,
    }
}

/// Ankle frame of a foot state: at the ankle, yaw, then pitch (toe down positive), then roll:
/// the rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn ankle_frame(f: &FootState) -> robot::Frame {
    use crate::robot::fastmath::sin_cos;
    let ((sr, cr), (sp, cp), (sy, cy)) = (sin_cos(f.roll), sin_cos(f.pitch), sin_cos(f.yaw));
    let rot = nalgebra::Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    );
    robot::Frame { rot, pos: Vector3::new(f.ankle[0], f.ankle[1], f.ankle[2]) }
}

/// Indices of the shoulder pitch joints in [`robot::JOINT_NAMES`].
const SHOULDERS: [usize; 2] = [12, 13];

/// Joint angles for a pelvis pose and both feet; arms swing against the legs.
pub fn whole_body_ik(
    model: &Model,
    base: &Isometry3<f64>,
    feet: &[FootState; 2],
    arm_swing: bool,
) -> Result<[f64; NQ], (Foot, String)> {
    let mut q = model.config.standing.q;
    let pelvis = robot::Frame::of(base);
    for foot in [Foot::Left, Foot::Right] {
        let target = ankle_frame(&feet[foot_slot(foot)]);
        let leg = match robot::leg_ik_frames(model, foot, &pelvis, &target) {
            Ok(leg) => leg,
            // The robot IK's Newton stage measures rotation error through acos, which cannot go
            // below ~1e-8; refine from the closed-form-free start with a precise error instead.
            Err(robot::IkError::NotConverged { .. }) => refine_leg(model, foot, base, &target.isometry(), &q)
                .ok_or_else(|| (foot, "leg IK did not converge".to_string()))?,
            Err(e) => return Err((foot, e.to_string())),
        };
        q[robot::leg_joints(foot)].copy_from_slice(&leg);
    }
    if arm_swing {
        // Fore-aft separation of the ankles in the pelvis frame: left foot ahead → left arm back.
        let ahead = |a: [f64; 3]| pelvis.rot.column(0).dot(&(Vector3::new(a[0], a[1], a[2]) - pelvis.pos));
        let d = ahead(feet[0].ankle) - ahead(feet[1].ankle);
        q[SHOULDERS[0]] += ARM_SWING_GAIN * d;
        q[SHOULDERS[1]] -= ARM_SWING_GAIN * d;
    }
    Ok(q)
}

/// Fills velocities and accelerations from the sampled positions (central differences).
/// `yaw` is the pelvis yaw per sample, unwrapped (that of `m.base`).
fn differentiate(m: &mut Motion, yaw: &[f64]) {
    let n = m.len();
    let dt = m.dt;
    let idx = |k: isize| k.clamp(0, n as isize - 1) as usize;
    for k in 0..n {
        let (p, c, nx) = (idx(k as isize - 1), k, idx(k as isize + 1));
        let (bp, bc, bn) = (m.base[p].translation.vector, m.base[c].translation.vector, m.base[nx].translation.vector);
        m.base_vel[k][0] = (bn - bp) / (2.0 * dt);
        m.base_acc[k][0] = (bn - 2.0 * bc + bp) / (dt * dt);
        // Upright pelvis: the angular motion is the yaw rate about world z.
        let (yp, yc, yn) = (yaw[p], yaw[c], yaw[nx]);
        m.base_vel[k][1] = Vector3::new(0.0, 0.0, (yn - yp) / (2.0 * dt));
        m.base_acc[k][1] = Vector3::new(0.0, 0.0, (yn - 2.0 * yc + yp) / (dt * dt));
        for j in 0..NQ {
            let (qp, qc, qn) = (m.q[p][j], m.q[c][j], m.q[nx][j]);
            m.qd[k][j] = (qn - qp) / (2.0 * dt);
            m.qdd[k][j] = (qn - 2.0 * qc + qp) / (dt * dt);
        }
    }
}

pub fn yaw_of(iso: &Isometry3<f64>) -> f64 {
    iso.rotation.euler_angles().2
}

/// How far the whole-body CoM moves per metre of pelvis motion with the feet held (standing).
fn com_per_pelvis_gain(model: &Model, data: &mut Data, standing: &Config) -> Option<f64> {
    let f = |base: &Isometry3<f64>, data: &mut Data| -> Option<f64> {
        let feet = standing_feet(model, data, standing);
        let mut q = standing.q;
        for foot in [Foot::Left, Foot::Right] {
            let leg = robot::leg_ik(model, foot, base, &feet[foot_slot(foot)]).ok()?;
            q[robot::leg_joints(foot)].copy_from_slice(&leg);
        }
        robot::forward_kinematics(model, data, &Config { base: *base, q });
        Some(data.com_total.x)
    };
    let h = 0.01;
    let b0 = standing.base;
    let b1 = Isometry3::from_parts(Translation3::new(h, 0.0, 0.0) * b0.translation, b0.rotation);
    let c0 = f(&b0, data)?;
    let c1 = f(&b1, data)?;
    Some((c1 - c0) / h)
}

fn standing_feet(model: &Model, data: &mut Data, standing: &Config) -> [Isometry3<f64>; 2] {
    robot::forward_kinematics(model, data, standing);
    let l = robot::foot_body(Foot::Left);
    let r = robot::foot_body(Foot::Right);
    let pose = |b: usize, d: &Data| {
        Isometry3::from_parts(Translation3::from(d.pos[b]), UnitQuaternion::from_matrix(&d.rot[b]))
    };
    [pose(l, data), pose(r, data)]
}

/// Multibody ZMP on the support surface and the whole-body CoM of one sample.
pub fn multibody_zmp(
    model: &Model,
    data: &mut Data,
    cfg: &Config,
    v: &Velocity,
    a: &Acceleration,
    feet: &[FootState; 2],
) -> ([f64; 2], Vector3<f64>) {
    // The support surface: the height of the feet in contact (their mean in double support).
    let surface = support_surface(feet);
    let w = robot::dynamics::external_wrench(model, data, cfg, v, a);
    // No vertical load cannot happen while walking (|a_z| ≪ g); fall back to the CoM projection.
    let zmp =
        robot::dynamics::zmp_of_wrench(model, &w, surface).map_or([data.com_total.x, data.com_total.y], |p| [p.x, p.y]);
    (zmp, data.com_total)
}

/// Height of the ground plane the ZMP is taken on: the contact feet's surfaces.
pub fn support_surface(feet: &[FootState; 2]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0.0;
    for f in feet {
        if f.contact != Contact::Air {
            sum += f.foothold.z;
            count += 1.0;
        }
    }
    if count > 0.0 { sum / count } else { feet[0].foothold.z.min(feet[1].foothold.z) }
}

/// Damped Newton on the leg's ankle pose from the standing leg angles in `q`, with the rotation
/// error taken from the skew part of `R_target R_fkᵀ` (precise near zero) and a finite-difference
/// Jacobian of [`robot::leg_fk`]. Returns angles within the joint limits, or `None`.
fn refine_leg(
    model: &Model,
    foot: Foot,
    base: &Isometry3<f64>,
    target: &Isometry3<f64>,
    q: &[f64; NQ],
) -> Option<[f64; 6]> {
    let range = robot::leg_joints(foot);
    let mut x = [0.0; 6];
    x.copy_from_slice(&q[range.clone()]);
    let err = |x: &[f64; 6]| {
        let fk = robot::leg_fk(model, foot, base, x);
        let ep = target.translation.vector - fk.translation.vector;
        let r = (target.rotation * fk.rotation.inverse()).to_rotation_matrix();
        let m = r.matrix();
        let er = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5;
        nalgebra::Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
    };
    for _ in 0..60 {
        let e = err(&x);
        if e.norm() < 1e-11 {
            let ok = range.clone().enumerate().all(|(i, j)| {
                let jm = &model.joints[j];
                x[i] >= jm.lower - 1e-9 && x[i] <= jm.upper + 1e-9
            }) && x[3] >= robot::STRETCHED_KNEE_MARGIN;
            return ok.then_some(x);
        }
        let mut jac = nalgebra::Matrix6::zeros();
        let h = 1e-7;
        for i in 0..6 {
            let mut xp = x;
            xp[i] += h;
            let mut xm = x;
            xm[i] -= h;
            // err = target − fk, so d fk = −d err.
            let col = (err(&xm) - err(&xp)) / (2.0 * h);
            jac.set_column(i, &col);
        }
        let dx = jac.lu().solve(&e)?;
        let scale = if dx.norm() > 0.3 { 0.3 / dx.norm() } else { 1.0 };
        for i in 0..6 {
            x[i] += scale * dx[i];
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::timeline::{self, SoleGeometry};
    use crate::plan::{Action, Foothold, MotionPlan, PlannedAction};

    fn timeline_of(steps: usize) -> Timeline {
        let gait = crate::footstep::scenarios::default_gait();
        let foot = |foot: Foot, x: f64| Foothold {
            foot,
            x,
            y: if foot == Foot::Left { 0.05 } else { -0.05 },
            z: 0.0,
            yaw: 0.0,
        };
        let actions = (0..steps)
            .map(|i| {
                let f = if i % 2 == 0 { Foot::Left } else { Foot::Right };
                PlannedAction {
                    action: Action::Step {
                        to: foot(f, 0.16 * (i + 1) as f64),
                        obstacle_height: 0.0,
                        edge_near_lift_off: false,
                    },
                    statement: 0,
                }
            })
            .collect();
        let plan = MotionPlan { start: [foot(Foot::Left, 0.0), foot(Foot::Right, 0.0)], actions, navigation: vec![] };
        let sole = SoleGeometry { heel: 0.045, toe: 0.085, inner: 0.03, outer: 0.045, ankle_height: 0.035 };
        timeline::build(&plan, &[&gait], &sole, 0.005).expect("timeline")
    }

    #[test]
    fn shoulders_are_the_shoulder_pitch_joints() {
        assert_eq!(SHOULDERS.map(|j| robot::JOINT_NAMES[j]), ["l_shoulder_pitch", "r_shoulder_pitch"]);
    }

    #[test]
    fn ankle_frame_is_the_euler_pose() {
        let mut f = timeline_of(4).feet(1.0)[0];
        (f.ankle, f.roll, f.pitch, f.yaw) = ([0.1, -0.2, 0.05], 0.07, -0.31, 2.2);
        let q = UnitQuaternion::from_euler_angles(f.roll, f.pitch, f.yaw);
        let frame = ankle_frame(&f);
        assert!((frame.rot - q.to_rotation_matrix().matrix()).norm() < 1e-15);
        assert_eq!(frame.pos, Vector3::new(0.1, -0.2, 0.05));
    }

    #[test]
    fn a_swing_sole_leans_toe_down_where_the_folded_leg_would_pass_the_ankle_limit() {
        let model = Model::thbip2().expect("model");
        let tl = timeline_of(6);
        let before: Vec<[FootState; 2]> = (0..tl.sample_count).map(|k| tl.feet(tl.time(k))).collect();
        // A pelvis crouched 8 cm below standing height over the feet's midpoint: the foot lifted
        // behind the hip folds its leg past the ankle's dorsiflexion.
        let standing = model.standing_config().base;
        let pelvis = |k: usize| {
            let f = &before[k];
            let mut base = standing;
            base.translation.x = (f[0].ankle[0] + f[1].ankle[0]) / 2.0;
            base.translation.z -= 0.08;
            robot::Frame::of(&base)
        };
        let ankle_pitch = |feet: &[FootState; 2], k: usize, foot: Foot| {
            robot::leg_angles(&model, foot, &pelvis(k), &ankle_frame(&feet[foot_slot(foot)])).expect("reachable")
                [ANKLE_PITCH]
        };
        let lower = |foot: Foot| model.joints[robot::leg_joints(foot).start + ANKLE_PITCH].lower;
        let air = |feet: &[FootState; 2], foot: Foot| feet[foot_slot(foot)].contact == Contact::Air;
        let worst = (0..tl.sample_count)
            .flat_map(|k| [Foot::Left, Foot::Right].map(|foot| (k, foot)))
            .filter(|&(k, foot)| air(&before[k], foot))
            .map(|(k, foot)| ankle_pitch(&before[k], k, foot) - lower(foot))
            .fold(f64::INFINITY, f64::min);
        assert!(worst < 0.0, "the case must pass the limit before leaning: {worst}");

        let mut after = before.clone();
        lean_swing_soles(&model, &tl, &mut after, &pelvis);
        let mut leaned = 0;
        for k in 0..tl.sample_count {
            for foot in [Foot::Left, Foot::Right] {
                let (b, a) = (&before[k][foot_slot(foot)], &after[k][foot_slot(foot)]);
                let extra = a.pitch - b.pitch;
                if !air(&before[k], foot) {
                    assert_eq!(extra, 0.0, "a sole in contact keeps its pitch (sample {k})");
                    continue;
                }
                assert!((-1e-12..=MAX_SWING_LEAN).contains(&extra), "extra {extra} at sample {k}");
                leaned += usize::from(extra > 0.0);
                let q = ankle_pitch(&after[k], k, foot);
                assert!(q >= lower(foot) + ANKLE_FOLD_MARGIN - 1e-3, "ankle {q} at sample {k}");
            }
        }
        assert!(leaned > 0);
        // C²: the extra pitch starts and ends at rest, and its second difference stays bounded.
        for slot in 0..2 {
            let extra: Vec<f64> = (0..tl.sample_count).map(|k| after[k][slot].pitch - before[k][slot].pitch).collect();
            for k in 1..extra.len() - 1 {
                let acc = (extra[k + 1] - 2.0 * extra[k] + extra[k - 1]) / (tl.dt * tl.dt);
                assert!(acc.abs() < 20.0, "extra pitch acceleration {acc} rad/s² at sample {k}");
            }
        }
    }

    #[test]
    fn crouch_covers_any_need_and_rests_at_both_ends() {
        let tl = timeline_of(6);
        let n = tl.sample_count;
        let dt = tl.dt;
        // Smooth bumps, a square wave with jumps and isolated spikes, zero while standing at the ends.
        let needed: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                if t < 1.0 || t > tl.duration() - 1.0 {
                    return 0.0;
                }
                let bump = 0.03 * (t * 2.3).sin().max(0.0).powi(3);
                let square = if (k / 97) % 5 == 0 { 0.02 } else { 0.0 };
                let spike = if k % 613 == 0 { 0.05 } else { 0.0 };
                bump + square + spike
            })
            .collect();
        let knots = crouch_knots(&tl, &needed);
        let mut c = Vec::new();
        Timeline::sample_scalar(&knots, dt, n, &mut c);
        for k in 0..n {
            assert!(c[k].p >= needed[k] - 1e-12, "crouch {} below the need {} at sample {k}", c[k].p, needed[k]);
        }
        let max_need = needed.iter().copied().fold(0.0, f64::max);
        let max_crouch = c.iter().map(|p| p.p).fold(0.0, f64::max);
        assert!(max_crouch <= 2.0 * max_need, "crouch {max_crouch} vs need {max_need}");
        for end in [c[0], c[n - 1]] {
            assert!(end.p.abs() < 1e-12 && end.v.abs() < 1e-12 && end.a.abs() < 1e-9, "not at rest: {end:?}");
        }
        // No need, no crouch.
        let none = crouch_knots(&tl, &vec![0.0; n]);
        assert!(none.iter().all(|k| k.1 == 0.0));
    }

    #[test]
    fn crouch_need_is_zero_standing_and_grows_with_the_feet_apart() {
        let model = Model::thbip2().expect("robot");
        let tl = timeline_of(2);
        let standing = model.standing_config();
        let pelvis = standing.base.translation.vector;
        let mut data = Data::new(&model);
        robot::forward_kinematics(&model, &mut data, &standing);
        // Standing posture over its own feet: no crouch needed.
        let feet = tl.feet(0.0);
        let mut out = Vec::new();
        crouch_needed(&model, &[feet], &[[pelvis.x, pelvis.y]], &[0.0], &[pelvis.z], &mut out);
        assert_eq!(out, vec![0.0]);
        // The same feet with the pelvis 15 cm ahead: the legs must reach back, the pelvis comes down
        // by what puts the hip exactly CROUCH_REACH of the leg from the farther ankle.
        crouch_needed(&model, &[feet], &[[pelvis.x + 0.15, pelvis.y]], &[0.0], &[pelvis.z], &mut out);
        let leg = model.leg(Foot::Left);
        let r = CROUCH_REACH * (leg.thigh + leg.shank);
        let a = feet[0].ankle;
        let hip = [pelvis.x + 0.15 + leg.hip.x, pelvis.y + leg.hip.y];
        let d2 = (a[0] - hip[0]).powi(2) + (a[1] - hip[1]).powi(2);
        let expected = pelvis.z - (a[2] + (r * r - d2).sqrt() - leg.hip.z);
        assert!(out[0] > 0.005 && (out[0] - expected).abs() < 1e-12, "need {} vs {expected}", out[0]);
    }
}
