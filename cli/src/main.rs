//! `thbipc`: a thin command line over the pure `language` and `compiler` crates and the
//! `runtime`. Exit codes: 0 accepted, 1 rejected with diagnostics, 2 usage/I/O/internal error.

mod cmd;

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "thbipc",
    version,
    about = "Compile THBIP-II .walk missions into verified motion and play them on the robot"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Rendered diagnostics for people.
    #[default]
    Human,
    /// One JSON object per diagnostic, one per line.
    Json,
}

#[derive(Args)]
pub struct DiagArgs {
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
}

#[derive(Subcommand)]
pub enum Command {
    /// Parse, resolve, plan, generate the gait and verify every sample; print diagnostics.
    Check {
        /// Mission files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print the verification summary per statement.
        #[arg(long)]
        report: bool,
        #[command(flatten)]
        diag: DiagArgs,
    },
    /// Check a mission and write its verified trajectory bundle.
    Build {
        file: PathBuf,
        /// Output bundle path.
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        diag: DiagArgs,
    },
    /// Play a bundle on the robot (SocketCAN), on simulated controllers, or as a dry run.
    Run(cmd::run::RunArgs),
    /// Rewrite mission files in the canonical layout.
    Fmt {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Do not write; exit 1 if a file is not formatted.
        #[arg(long)]
        check: bool,
    },
    /// Print the long explanation of a diagnostic code, e.g. `thbipc explain E0103`.
    Explain { code: String },
    /// What the compiler believes about a robot.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// Write SVG figures of a mission (map, footsteps, gait curves) into a folder.
    Plot {
        file: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        diag: DiagArgs,
    },
    /// Export a mission's or bundle's samples and footsteps as CSV.
    Export {
        /// A `.walk` mission or a `.thb` bundle.
        input: PathBuf,
        /// Per-sample CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Footstep CSV.
        #[arg(long)]
        footsteps: Option<PathBuf>,
        #[command(flatten)]
        diag: DiagArgs,
    },
    /// A human summary of a bundle.
    Inspect { bundle: PathBuf },
}

#[derive(Subcommand)]
pub enum RobotCommand {
    /// Mass, CoM in the standing pose, leg length, joint limits and the controller map.
    Show {
        /// Robot name in the stdlib.
        #[arg(default_value = "thbip2")]
        robot: String,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    ExitCode::from(cmd::dispatch(cli.command))
}
