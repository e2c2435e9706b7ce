//! `thbip-simctl`: the emulated THBIP-II motion controllers and sensor DSP answering on a real CAN
//! interface (vcan0 in the VM end-to-end test), plus a fixture-bundle writer.
//!
//! ```text
//! thbip-simctl fixture-bundle OUT.thb [--duration 3]
//! thbip-simctl serve --can vcan0 [--idle-exit 2] [--sync-timeout-ms 20] [--lag-ms 4]
//!                    [--bundle B.thb] [--inject SPEC]...
//! ```
//! Exit codes: 0 ok, 2 usage or I/O (e.g. no CAN interface).

use clap::{Parser, Subcommand};
use runtime::inject;
use runtime::protocol::Layout;
use runtime::robot::RobotSetup;
use runtime::sim::{DspReference, Firmware, FirmwareConfig};
use runtime::transport::socketcan::SocketCanTransport;
use runtime::transport::{RxItem, Transport};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Parser)]
#[command(name = "thbip-simctl", about = "Emulated THBIP-II motion controllers and DSP on a CAN interface")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Write a knee-bend bundle for the embedded thbip2 robot (made without the gait generator).
    FixtureBundle {
        output: PathBuf,
        /// Seconds of motion.
        #[arg(long, default_value_t = 3.0)]
        duration: f64,
    },
    /// Answer on a CAN interface like the robot's controllers.
    Serve {
        #[arg(long)]
        can: String,
        /// Exit 0 after this many seconds without SYNC, once SYNC has been seen.
        #[arg(long, default_value_t = 2.0)]
        idle_exit: f64,
        /// Give up (exit 2) if no SYNC arrives within this many seconds.
        #[arg(long, default_value_t = 60.0)]
        startup_timeout: f64,
        /// The firmware's SYNC watchdog (ms).
        #[arg(long, default_value_t = 20.0)]
        sync_timeout_ms: f64,
        /// Position-loop time constant (ms).
        #[arg(long, default_value_t = 4.0)]
        lag_ms: f64,
        /// Power up in this bundle's first posture and report the forces it implies.
        #[arg(long)]
        bundle: Option<PathBuf>,
        /// Firmware faults, e.g. `lost-feedback:l_knee@1.0` (time from the first SYNC).
        #[arg(long = "inject")]
        inject: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thbip-simctl: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(cmd: Cmd) -> Result<(), String> {
    let robot = RobotSetup::thbip2().map_err(|e| e.to_string())?;
    let layout = Layout::new(&robot).map_err(|e| e.to_string())?;
    match cmd {
        Cmd::FixtureBundle { output, duration } => {
            if !(duration > 0.0 && duration < 3600.0) {
                return Err("--duration must be in (0, 3600) s".into());
            }
            let b = runtime::fixture::squat_bundle(&robot, duration, 0.25, 0.5)?;
            b.write_atomic(&output).map_err(|e| format!("cannot write {}: {e}", output.display()))?;
            println!("wrote {} ({} samples, {:.3} s)", output.display(), b.sample_count(), duration);
            Ok(())
        }
        Cmd::Serve { can, idle_exit, startup_timeout, sync_timeout_ms, lag_ms, bundle, inject } => {
            let cfg = FirmwareConfig {
                lag: lag_ms / 1e3,
                sync_timeout: sync_timeout_ms / 1e3,
                reply_latency: Duration::ZERO,
                ..FirmwareConfig::default()
            };
            let mut initial = robot.standing.clone();
            let mut dsp = None;
            if let Some(path) = bundle {
                let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                let p = runtime::load::load(&bytes, &robot, &layout).map_err(|e| e.to_string())?;
                initial.copy_from_slice(p.q_at(0));
                dsp = Some(DspReference::from_bundle(&p.bundle, robot.total_mass));
            }
            let mut fw = Firmware::new(layout.clone(), robot.joints.clone(), &initial, cfg);
            if let Some(d) = dsp {
                fw = fw.with_dsp(d);
            }
            let mut injections = Vec::new();
            for spec in &inject {
                injections.push(inject::parse(spec, &robot, &layout).map_err(|e| e.to_string())?);
            }
            let mut bus = SocketCanTransport::open(&can)?;
            serve(&mut bus, fw, injections, idle_exit, startup_timeout)
        }
    }
}

/// Firmware time runs from the process start; injections are relative to the first SYNC.
fn serve(
    bus: &mut SocketCanTransport,
    mut fw: Firmware,
    injections: Vec<inject::Injection>,
    idle_exit: f64,
    startup: f64,
) -> Result<(), String> {
    let start = Instant::now();
    let mut first_sync: Option<Duration> = None;
    let mut last_sync = Duration::ZERO;
    let mut pending = injections;
    let (mut rx, mut tx) = (0u64, 0u64);
    loop {
        let now = start.elapsed();
        if let Some(f0) = first_sync {
            for inj in pending.drain(..) {
                let mut i = inj;
                i.at += f0;
                i.until = i.until.map(|u| u + f0);
                fw.inject(i);
            }
            if (now - last_sync).as_secs_f64() > idle_exit {
                eprintln!(
                    "thbip-simctl: idle for {idle_exit} s after the last SYNC; {rx} frames received, {tx} sent; exiting"
                );
                return Ok(());
            }
        } else if now.as_secs_f64() > startup {
            return Err(format!("no SYNC within {startup} s"));
        }
        match bus.recv_timeout(Duration::from_micros(500))? {
            Some(RxItem::Frame(f)) => {
                rx += 1;
                let now = start.elapsed();
                if f.id == runtime::protocol::ID_SYNC {
                    first_sync.get_or_insert(now);
                    last_sync = now;
                }
                fw.handle(&f, now);
            }
            Some(RxItem::Error { .. }) | None => {}
        }
        let now = start.elapsed();
        fw.tick(now);
        while let Some((_, f)) = fw.pop_due(now) {
            // A full queue on vcan is transient: retry briefly, then drop the frame like a busy bus.
            for _ in 0..10 {
                match bus.send(&f, now) {
                    Ok(()) => {
                        tx += 1;
                        break;
                    }
                    Err(runtime::transport::TxError::QueueFull) => std::thread::sleep(Duration::from_micros(50)),
                    Err(e) => return Err(e.to_string()),
                }
            }
        }
    }
}
