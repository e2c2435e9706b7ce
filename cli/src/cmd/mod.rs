//! One module per subcommand. Each returns the process exit code.

pub mod build;
pub mod check;
pub mod explain;
pub mod export;
pub mod fmt;
pub mod inspect;
pub mod plot;
pub mod robot;
pub mod run;

use crate::Command;

pub const EXIT_OK: u8 = 0;
pub const EXIT_REJECTED: u8 = 1;
pub const EXIT_USAGE: u8 = 2;

pub fn dispatch(command: Command) -> u8 {
    match command {
        Command::Run(args) => run::run(args),
        Command::Robot { command } => robot::run(command),
        Command::Check { files, report, diag } => check::run(&files, diag.format, report),
        Command::Fmt { files, check } => fmt::run(&files, check),
        Command::Build { file, output, diag } => build::run(&file, &output, diag.format),
        Command::Inspect { bundle } => inspect::inspect(&bundle),
        Command::Export { input, csv, footsteps, diag } => {
            export::export(&input, csv.as_deref(), footsteps.as_deref(), diag.format)
        }
        Command::Explain { code } => explain::run(&code),
        Command::Plot { file, output, diag } => plot::run(&file, &output, diag.format),
    }
}
