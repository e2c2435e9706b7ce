//! `thbipc run`: bundle playback.

use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct RunArgs {
    pub bundle: PathBuf,
}

pub fn run(_args: RunArgs) -> u8 {
    eprintln!("thbipc run: not built yet");
    super::EXIT_USAGE
}
