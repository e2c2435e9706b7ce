//! Bundle playback: the CAN protocol, transports (SocketCAN, simulated controllers, dry run) and
//! the safety state machine. The only crate that talks to hardware. See `runtime/PROTOCOL.md` and
//! `/work/notes/ARCH-runtime.md`.

pub mod candump;
pub mod clock;
pub mod dbc;
pub mod dryrun;
pub mod fixture;
pub mod fk;
pub mod inject;
pub mod load;
pub mod player;
pub mod protocol;
pub mod robot;
pub mod sim;
pub mod transport;
