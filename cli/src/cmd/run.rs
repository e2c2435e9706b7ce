//! `thbipc run`: bundle playback on SocketCAN (`--can IFACE`), on simulated controllers (`--sim`),
//! or as a dry run (`--dry-run`). Exit codes: 0 played to the end (or dry run clean), 1 bundle
//! refused or dry-run violation, 2 usage or I/O, 3 a fault stopped the run (controlled stop),
//! 4 interrupted by Ctrl-C.

use clap::{ArgGroup, Args};
use runtime::clock::{Clock, MonotonicClock, VirtualClock};
use runtime::inject::{self, FaultKind, Injection};
use runtime::load::{self, RuntimeError};
use runtime::player::{PlayConfig, Player};
use runtime::protocol::Layout;
use runtime::robot::RobotSetup;
use runtime::sim::FirmwareConfig;
use runtime::transport::Transport;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::atomic::AtomicU32;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

#[derive(Args)]
#[command(group(ArgGroup::new("target").required(true).args(["can", "sim", "dry_run"])))]
pub struct RunArgs {
    /// The verified bundle (`thbipc build … -o B.thb`).
    pub bundle: PathBuf,
    /// Play on this SocketCAN interface (e.g. can0, vcan0).
    #[arg(long, value_name = "IFACE")]
    pub can: Option<String>,
    /// Play on simulated controllers in this process.
    #[arg(long)]
    pub sim: bool,
    /// Encode and decode every frame and re-check the motion kinematically; nothing is sent.
    #[arg(long)]
    pub dry_run: bool,
    /// Record every frame sent and received in `candump -L` format.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Inject a fault (repeatable), e.g. `lost-feedback:l_knee@1.0`, `bus-off@2.0`, `sigint@1.5`.
    /// With --can only `sigint@T` is accepted.
    #[arg(long = "inject", value_name = "SPEC")]
    pub inject: Vec<String>,
    /// Play at this multiple of real time (all timeouts scale with it).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// With --sim: run as fast as possible on a virtual clock.
    #[arg(long)]
    pub no_sleep: bool,
    /// Robot of the standard library.
    #[arg(long, default_value = "thbip2")]
    pub robot: String,
    /// Hold the final posture this long before handing over to the drives (s).
    #[arg(long, default_value_t = 0.5)]
    pub hold: f64,
    /// Master-side following-error limit for every joint (rad).
    #[arg(long, default_value_t = 0.05)]
    pub following_limit: f64,
    /// Precheck: largest distance of a measured joint from the first sample (rad).
    #[arg(long, default_value_t = 0.35)]
    pub start_tolerance: f64,
}

static INTERRUPTS: AtomicU32 = AtomicU32::new(0);

fn fail(e: RuntimeError) -> u8 {
    eprintln!("thbipc run: {e}");
    e.exit
}

pub fn run(args: RunArgs) -> u8 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => fail(e),
    }
}

fn usage(msg: impl Into<String>) -> RuntimeError {
    RuntimeError::new(load::E_TRANSPORT, 2, msg, "")
}

fn run_inner(args: RunArgs) -> Result<u8, RuntimeError> {
    if !(args.speed > 0.0 && args.speed.is_finite() && args.speed <= 1000.0) {
        return Err(usage("--speed must be in (0, 1000]"));
    }
    if args.no_sleep && !args.sim {
        return Err(usage("--no-sleep needs --sim (a real bus runs in real time)"));
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(0.0..=60.0).contains(&args.hold) || !positive(args.following_limit) || !positive(args.start_tolerance) {
        return Err(usage("--hold must be in [0, 60] s; --following-limit and --start-tolerance positive"));
    }
    let robot = RobotSetup::from_stdlib(&args.robot).map_err(|e| usage(e.to_string()))?;
    let layout = Layout::new(&robot).map_err(|e| usage(e.to_string()))?;
    let bytes =
        std::fs::read(&args.bundle).map_err(|e| usage(format!("cannot read {}: {e}", args.bundle.display())))?;
    let playable = load::load(&bytes, &robot, &layout)?;
    let mut injections: Vec<Injection> = Vec::new();
    for spec in &args.inject {
        let i = inject::parse(spec, &robot, &layout)
            .map_err(|e| RuntimeError::new(load::E_INJECT, 2, e.to_string(), "see `thbipc run --help`"))?;
        if args.can.is_some() && i.kind != FaultKind::Sigint {
            return Err(RuntimeError::new(
                load::E_INJECT,
                2,
                format!("`{spec}`: only sigint@T can be injected on a real bus"),
                "inject faults with --sim, or in thbip-simctl serve",
            ));
        }
        injections.push(i);
    }
    let log: Option<Box<dyn Write>> = match &args.log {
        Some(p) => Some(Box::new(BufWriter::new(
            std::fs::File::create(p).map_err(|e| usage(format!("cannot create {}: {e}", p.display())))?,
        ))),
        None => None,
    };

    if args.dry_run {
        let report = runtime::dryrun::check(&playable, &robot, &layout, &Default::default()).map_err(usage)?;
        if let Some(mut out) = log {
            let mut capture = runtime::transport::CaptureTransport::default();
            for k in 0..playable.sample_count() {
                let t = Duration::from_secs_f64(k as f64 * playable.bundle.header.control_period);
                runtime::dryrun::encode_play_cycle(&layout, k, playable.q_at(k), t, &mut capture).map_err(usage)?;
            }
            let mut w = runtime::candump::CandumpWriter::new(&mut out, "dry", Duration::ZERO);
            for (t, f) in &capture.frames {
                w.frame(*t, f).map_err(|e| usage(format!("writing the log: {e}")))?;
            }
            w.flush().map_err(|e| usage(format!("writing the log: {e}")))?;
        }
        let _ = write!(std::io::stdout(), "{report}");
        if !report.ok() {
            let n: usize = report.counts.values().sum();
            eprintln!("thbipc run: error[{}]: dry run found {n} violations", load::E_DRY_RUN);
            return Ok(1);
        }
        return Ok(0);
    }

    let mut cfg = PlayConfig::for_robot(&robot);
    cfg.hold_time = args.hold;
    cfg.start_tolerance = args.start_tolerance;
    cfg.following_limit = vec![args.following_limit; robot.joints.len()];

    // Ctrl-C: the handler (on ctrlc's own thread) only counts presses; the control loop polls the
    // counter once per cycle, so the first press stops in a controlled way and a second disables.
    if let Err(e) = runtime::player::install_ctrlc_handler(&INTERRUPTS) {
        eprintln!("thbipc run: warning: cannot install the Ctrl-C handler: {e}");
    }

    let (mut transport, epoch): (Box<dyn Transport>, Duration) = if let Some(iface) = &args.can {
        let t = runtime::transport::socketcan::SocketCanTransport::open(iface).map_err(usage)?;
        // Real-bus logs carry wall-clock timestamps like candump's.
        (Box::new(t), SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default())
    } else {
        let t = runtime::sim::sim_transport(&robot, &layout, &playable, &injections, FirmwareConfig::default(), None);
        (Box::new(t), Duration::ZERO)
    };
    let mut virtual_clock = VirtualClock::new();
    for i in &injections {
        if let FaultKind::LateWakeup { by } = i.kind {
            virtual_clock.late_wakeup(i.at, by);
        }
    }
    let mut mono = MonotonicClock::new(args.speed);
    let clock: &mut dyn Clock = if args.no_sleep { &mut virtual_clock } else { &mut mono };
    let mut player = Player::new(&robot, &layout, cfg, clock, transport.as_mut(), &INTERRUPTS)
        .with_injections(&injections)
        .on_event(|e| eprintln!("[t={:8.3} s cycle {:6}] {}", e.t, e.cycle, e.text));
    if let Some(out) = log {
        player = player.with_log(out, epoch);
    }
    let summary = player.run(&playable);
    // A closed stdout (e.g. `| head`) must not turn a finished run into a panic.
    let _ = write!(std::io::stdout(), "{summary}");
    let _ = std::io::stdout().flush();
    if let Some(f) = summary.faults.first()
        && matches!(summary.ending, runtime::player::Ending::Fault(_))
    {
        eprintln!("thbipc run: error[{}]: {}: {} ({})", load::E_RUN_FAULT, f.code.name(), f.detail, f.action);
    }
    Ok(summary.ending.exit_code())
}
