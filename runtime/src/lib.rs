//! Bundle playback: the CAN protocol, transports (SocketCAN, simulated controllers, dry run) and
//! the safety state machine. The only crate that talks to hardware.
