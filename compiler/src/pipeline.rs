//! The whole compiler behind `thbipc check/build/export`: map → footstep plan → gait → verify →
//! bundle. Pure apart from reading the map files a mission names; deterministic.

use crate::bundle::{
    Bundle, FootstepRecord, Header, PhaseRecord, Provenance, Samples, SourceRef, StatementSummary, sha256_hex,
};
use crate::gait::timeline::{self, PhaseKind, SoleGeometry, SwingRecord, Timeline, TimingErrorKind};
use crate::gait::whole_body::{self, Motion, WholeBodyOptions};
use crate::plan::{AvoidedStep, Foot, MotionPlan};
use crate::robot::{JOINT_NAMES, Model};
use crate::verify::{self, Report, bus::CycleSchedule, codes};
use crate::world::GridMap;
use language::ir::{Gait, Mission, Motion as IrMotion};
use language::{Diagnostic, SourceDb, Span};
use std::path::Path;

/// What the caller tells the compiler beyond the mission.
#[derive(Clone, Debug)]
pub struct CompileOptions {
    /// Written into the bundle's provenance.
    pub thbipc_version: String,
}

impl Default for CompileOptions {
    fn default() -> CompileOptions {
        CompileOptions { thbipc_version: env!("CARGO_PKG_VERSION").to_string() }
    }
}

/// A compiled, verified mission.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub bundle: Bundle,
    pub plan: MotionPlan,
    pub timeline: Timeline,
    pub motion: Motion,
    pub report: Report,
    /// Warnings (errors reject the mission instead).
    pub warnings: Vec<Diagnostic>,
}

/// Compiles `mission` (loaded from `db`): plans footsteps, generates and verifies the gait, and
/// builds the bundle. Rejection returns every error found (and the warnings).
pub fn compile(db: &SourceDb, mission: &Mission, options: &CompileOptions) -> Result<Compiled, Vec<Diagnostic>> {
    let model = Model::load(&mission.robot).map_err(|e| vec![e.to_diagnostic(mission.robot_span)])?;
    let map = match &mission.map {
        Some(decl) => GridMap::from_decl(decl, &|p: &Path| std::fs::read(p)).map_err(|d| vec![d])?,
        None => GridMap::flat(),
    };
    let params = crate::footstep::FootstepParams::from_model(&model);
    let terrain = |x: f64, y: f64| map.height_at(x, y);
    // The planner's transition model only bounds what the legs can do; where the gait or the
    // verifier rejects a `navigate`'s swing, plan again without it (and without every swing
    // that asks more of the legs), at most MAX_REPLANS times.
    let mut plan_options = crate::footstep::PlanOptions::default();
    let mut rejected: Option<Vec<Diagnostic>> = None;
    for replans in 0.. {
        let plan = match crate::footstep::plan_mission(mission, &map, &params, &plan_options) {
            Ok(plan) => plan,
            // No plan without the swings the gait rejected: the gait's diagnostics say why.
            Err(diags) => return Err(rejected.map_or(diags, |d| gave_up(d, replans, "no other plan was found"))),
        };
        match compile_plan_detailed(db, &model, mission, &plan, &terrain, options) {
            Ok(c) => return Ok(c),
            Err(r) if !r.swings.is_empty() && replans < MAX_REPLANS => {
                plan_options.avoid.extend(r.swings);
                rejected = Some(r.diagnostics);
            }
            Err(r) if replans == 0 => return Err(r.diagnostics),
            Err(r) => return Err(gave_up(r.diagnostics, replans, "the new plans failed too")),
        }
    }
    unreachable!("the loop returns")
}

/// The errors another footstep can cure: a leg that cannot reach (E0501) or leaves its joint
/// range (E0503), a sole in the floor or the other foot (E0508), a swing that does not clear
/// the map (E0509). Timing, speed, torque and balance errors come from the gait's parameters as
/// much as from the steps; planning again would not cure them.
const STEP_CODES: [&str; 4] = [codes::IK_UNREACHABLE, codes::JOINT_POSITION, codes::COLLISION, codes::CLEARANCE];

/// How many times a mission is planned again without the `navigate` swings the gait rejected
/// before its diagnostics stand.
pub const MAX_REPLANS: usize = 6;

/// The gait's diagnostics, with a note on the `replans` plans tried without its rejected swings.
fn gave_up(diags: Vec<Diagnostic>, replans: usize, why: &str) -> Vec<Diagnostic> {
    let note = format!("planned {replans} more time(s) without the swings the gait could not walk; {why}");
    diags
        .into_iter()
        .map(|mut d| {
            if d.is_error() {
                d.help = Some(d.help.map_or(note.clone(), |h| format!("{h} ({note})")));
            }
            d
        })
        .collect()
}

/// Why the gait or the verifier rejected a plan: the diagnostics, and the `navigate` swings at
/// the times of the errors, which a new plan may leave out.
struct Rejection {
    diagnostics: Vec<Diagnostic>,
    swings: Vec<AvoidedStep>,
}

/// The `navigate` swings behind a failure at time `t` (s): the swing in the air at `t`, or both
/// whose double support it is, and the swing before each, which set up the stance it starts from
/// (a trailing leg folds or overstretches just after lift-off because of where the step before
/// put the stance foot).
fn navigate_swings_at(mission: &Mission, tl: &Timeline, t: f64) -> Vec<AvoidedStep> {
    let at_t = |s: &&SwingRecord| s.t_window_start <= t && t <= s.t_window_end;
    let Some(first) = tl.swings.iter().position(|s| at_t(&s)) else { return Vec::new() };
    let last = tl.swings.iter().rposition(|s| at_t(&s)).unwrap_or(first);
    tl.swings[first.saturating_sub(1)..=last]
        .iter()
        .filter(|s| s.from != s.to) // not a kick
        .filter(|s| {
            mission.statements.get(s.statement).is_some_and(|st| matches!(st.motion, IrMotion::Navigate { .. }))
        })
        .map(|s| AvoidedStep { statement: s.statement, from: s.from, stance: s.stance, to: s.to })
        .collect()
}

/// What to do about a kick that crosses the support foot or that the leg cannot reach.
const KICK_HELP: &str =
    "turn first so the kick points ahead of the robot or out to the kicking foot's side, or kick with the other foot";

/// The diagnostic of a timeline error, on the statement whose phase it is in.
fn timing_diagnostic(mission: &Mission, e: timeline::TimingError) -> Diagnostic {
    let span = statement_span(mission, e.statement);
    match e.kind {
        TimingErrorKind::Timing => {
            let gait_span = mission.statements.get(e.statement).map_or(mission.gait.span, |s| s.gait.span);
            Diagnostic::error(codes::GAIT_TIMING, e.message, span, "in this motion")
                .with_related(gait_span, "gait timing set here")
                .with_help("set single_support + double_support = cycle (Tab. 1: 1.4 s + 0.6 s = 2 s)")
        }
        TimingErrorKind::KickDirection => {
            Diagnostic::error(codes::KICK_DIRECTION, e.message, span, "this kick crosses the support foot")
                .with_help(KICK_HELP)
        }
    }
}

/// The gait, verification and bundle stages for a given footstep plan. `terrain(x, y)` is the
/// map height (m).
pub fn compile_plan(
    db: &SourceDb,
    model: &Model,
    mission: &Mission,
    plan: &MotionPlan,
    terrain: &(dyn Fn(f64, f64) -> f64 + Sync),
    options: &CompileOptions,
) -> Result<Compiled, Vec<Diagnostic>> {
    compile_plan_detailed(db, model, mission, plan, terrain, options).map_err(|r| r.diagnostics)
}

fn compile_plan_detailed(
    db: &SourceDb,
    model: &Model,
    mission: &Mission,
    plan: &MotionPlan,
    terrain: &(dyn Fn(f64, f64) -> f64 + Sync),
    options: &CompileOptions,
) -> Result<Compiled, Rejection> {
    let (timeline, motion) = generate_detailed(model, mission, plan, 0)?;
    let schedule = CycleSchedule::from_config(&model.config);
    let (report, diags) = verify::verify(model, mission, &timeline, &motion, &schedule, terrain);
    let (errors, warnings): (Vec<Diagnostic>, Vec<Diagnostic>) = diags.into_iter().partition(|d| d.is_error());
    if !errors.is_empty() {
        let mut swings: Vec<AvoidedStep> = Vec::new();
        for &(_, t) in report.errors.iter().filter(|(code, _)| STEP_CODES.contains(code)) {
            for s in navigate_swings_at(mission, &timeline, t) {
                if !swings.contains(&s) {
                    swings.push(s);
                }
            }
        }
        let mut all = errors;
        all.extend(warnings);
        return Err(Rejection { diagnostics: all, swings });
    }
    let bundle = make_bundle(db, model, mission, &timeline, &motion, &report, options);
    Ok(Compiled { bundle, plan: plan.clone(), timeline, motion, report, warnings })
}

/// Sole geometry of the robot config.
pub fn sole_geometry(model: &Model) -> SoleGeometry {
    let s = &model.config.sole;
    SoleGeometry { heel: s.heel, toe: s.toe, inner: s.inner, outer: s.outer, ankle_height: s.ankle_height }
}

fn statement_span(mission: &Mission, st: usize) -> Span {
    mission.statements.get(st).map_or(mission.span, |s| s.span)
}

/// Timeline and whole-body motion (no verification).
pub fn generate(model: &Model, mission: &Mission, plan: &MotionPlan) -> Result<(Timeline, Motion), Vec<Diagnostic>> {
    generate_with_threads(model, mission, plan, 0)
}

/// [`generate`] on `threads` worker threads (0: the machine's parallelism, at most 2); the result
/// is the same for every thread count.
pub fn generate_with_threads(
    model: &Model,
    mission: &Mission,
    plan: &MotionPlan,
    threads: usize,
) -> Result<(Timeline, Motion), Vec<Diagnostic>> {
    generate_detailed(model, mission, plan, threads).map_err(|r| r.diagnostics)
}

fn generate_detailed(
    model: &Model,
    mission: &Mission,
    plan: &MotionPlan,
    threads: usize,
) -> Result<(Timeline, Motion), Rejection> {
    let gaits: Vec<&Gait> = if mission.statements.is_empty() {
        vec![&mission.gait]
    } else {
        mission.statements.iter().map(|s| &s.gait).collect()
    };
    let dt = model.config.control_period;
    let sole = sole_geometry(model);
    let tl = timeline::build(plan, &gaits, &sole, dt).map_err(|errs| Rejection {
        diagnostics: errs.into_iter().map(|e| timing_diagnostic(mission, e)).collect(),
        swings: Vec::new(),
    })?;
    let arm = |k: usize| {
        let st = tl.phases[tl.phase_at(k as f64 * dt)].statement;
        gaits.get(st).or(gaits.first()).is_none_or(|g| g.arm_swing)
    };
    let motion = whole_body::generate(model, &tl, &WholeBodyOptions { arm_swing: &arm, threads }).map_err(|f| {
        let phase = &tl.phases[tl.phase_at(f.sample as f64 * dt)];
        let st = phase.statement;
        let kick = matches!(
            phase.kind,
            PhaseKind::KickLift
                | PhaseKind::KickWindUp
                | PhaseKind::KickStrike
                | PhaseKind::KickRetract
                | PhaseKind::KickLower
        );
        let statement = mission.statements.get(st);
        let level = statement.is_some_and(|s| s.gait.sole_mode == language::ir::SoleMode::Level);
        let help = match statement.map(|s| &s.motion) {
            _ if kick => KICK_HELP,
            // The treads or the platform's edge set these steps, not `step_length`.
            Some(IrMotion::Stairs { .. } | IrMotion::Platform { .. }) if level => {
                "these treads ask for steps or rises beyond the legs with level soles: climb with heel-toe soles \
                 (`with sole heel_toe`), or use shallower treads or smaller rises"
            }
            Some(IrMotion::Stairs { .. } | IrMotion::Platform { .. }) => {
                "these treads ask for steps or rises beyond the legs: use shallower treads, smaller rises, or a \
                 longer double support"
            }
            Some(IrMotion::Navigate { .. }) => {
                "route the navigate around the rise with an intermediate goal, or use a longer double support"
            }
            _ => "use shorter steps (step_length), a smaller rise, or a longer double support",
        };
        let mut d = Diagnostic::error(
            codes::IK_UNREACHABLE,
            format!(
                "the {:?} leg cannot reach its foot at t = {:.3} s: ankle {:.1} mm from the hip, leg reach {:.1} mm ({})",
                f.foot,
                f.sample as f64 * dt,
                f.distance * 1000.0,
                f.reach * 1000.0,
                f.message
            ),
            statement_span(mission, st),
            "this motion asks too much of the leg",
        )
        .with_help(help);
        if let Some(s) = mission.statements.get(st) {
            for tr in &s.trace {
                d = d.with_related(*tr, "expanded from here");
            }
        }
        Rejection { diagnostics: vec![d], swings: navigate_swings_at(mission, &tl, f.sample as f64 * dt) }
    })?;
    Ok((tl, motion))
}

fn source_ref(db: &SourceDb, span: Span) -> SourceRef {
    let (line, column) = db.line_col(span);
    SourceRef {
        file: db.file(span.file).name.clone(),
        start: span.start,
        end: span.end,
        line: line as u32,
        column: column as u32,
    }
}

fn foot_char(f: Foot) -> char {
    match f {
        Foot::Left => 'L',
        Foot::Right => 'R',
    }
}

/// SHA-256 of every stdlib file (path, NUL, contents, NUL), sorted by path. The stdlib is embedded
/// in the binary, so it is hashed once per process.
pub fn stdlib_sha256() -> String {
    static HASH: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HASH.get_or_init(hash_stdlib).clone()
}

fn hash_stdlib() -> String {
    let files = language::stdlib::files();
    let mut parts: Vec<&[u8]> = Vec::with_capacity(files.len() * 4);
    for (p, c) in &files {
        parts.push(p.as_bytes());
        parts.push(b"\0");
        parts.push(c);
        parts.push(b"\0");
    }
    sha256_hex(&parts)
}

/// URDF joint names in URDF document order for a stdlib robot (for the CSV columns).
pub fn urdf_joint_order(robot: &str) -> Option<Vec<String>> {
    let text = language::stdlib::file(&format!("robots/{robot}/{robot}.urdf"))?;
    let urdf = urdf_rs::read_from_string(text).ok()?;
    Some(urdf.joints.iter().filter(|j| JOINT_NAMES.contains(&j.name.as_str())).map(|j| j.name.clone()).collect())
}

fn make_bundle(
    db: &SourceDb,
    model: &Model,
    mission: &Mission,
    tl: &Timeline,
    m: &Motion,
    report: &Report,
    options: &CompileOptions,
) -> Bundle {
    let root = db.file(mission.span.file);
    let provenance = Provenance {
        thbipc_version: options.thbipc_version.clone(),
        mission_name: mission.name.clone(),
        mission_sha256: sha256_hex(&[root.text.as_bytes()]),
        robot_sha256: model.description_sha256().to_string(),
        stdlib_sha256: stdlib_sha256(),
    };
    let footsteps = tl
        .footsteps
        .iter()
        .enumerate()
        .map(|(i, f)| FootstepRecord {
            index: i as u32,
            foot: foot_char(f.foothold.foot),
            x: f.foothold.x,
            y: f.foothold.y,
            z: f.foothold.z,
            yaw: f.foothold.yaw,
            t_touchdown: f.t_touchdown,
            t_liftoff: f.t_liftoff,
        })
        .collect();
    let phases = tl
        .phases
        .iter()
        .map(|p| PhaseRecord {
            kind: p.kind.name().to_string(),
            t_start: p.t0,
            t_end: p.t1,
            support: p.support,
            statement: p.statement as u32,
            source: source_ref(db, statement_span(mission, p.statement)),
        })
        .collect();
    let summary = report
        .statements
        .iter()
        .map(|r| StatementSummary {
            statement: r.statement as u32,
            source: source_ref(db, statement_span(mission, r.statement)),
            min_zmp_margin: r.min_zmp_margin,
            peak_torque_ratio: r.peak_torque_ratio,
            peak_velocity_ratio: r.peak_velocity_ratio,
            bus_load: r.bus_load,
        })
        .collect();
    let n = m.len();
    let mut samples = Samples {
        support: Vec::with_capacity(n),
        base: Vec::with_capacity(n),
        joints: Vec::with_capacity(n * JOINT_NAMES.len()),
        com: Vec::with_capacity(n),
        zmp: Vec::with_capacity(n),
        zmp_ref: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * m.dt;
        samples.support.push(tl.phases[tl.phase_at(t)].support);
        let b = &m.base[k];
        let (roll, pitch, yaw) = b.rotation.euler_angles();
        let p = b.translation.vector;
        samples.base.push([p.x as f32, p.y as f32, p.z as f32, roll as f32, pitch as f32, yaw as f32]);
        samples.joints.extend(m.q[k].iter().map(|&v| v as f32));
        samples.com.push([m.com[k].x as f32, m.com[k].y as f32, m.com[k].z as f32]);
        samples.zmp.push([m.zmp[k][0] as f32, m.zmp[k][1] as f32]);
        samples.zmp_ref.push([m.zmp_ref[k][0] as f32, m.zmp_ref[k][1] as f32]);
    }
    Bundle {
        header: Header {
            provenance,
            robot: mission.robot.clone(),
            control_period: m.dt,
            sample_count: n as u64,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            footsteps,
            phases,
            summary,
        },
        samples,
    }
}
