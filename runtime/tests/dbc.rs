//! The stdlib DBC is exactly what `runtime::dbc::render` produces for THBIP-II.
//! `BLESS=1 cargo test -p runtime --test dbc` rewrites it after a protocol change.

use runtime::protocol::Layout;
use runtime::robot::RobotSetup;

#[test]
fn stdlib_dbc_matches_the_protocol() {
    let robot = RobotSetup::thbip2().expect("thbip2 robot");
    let layout = Layout::new(&robot).expect("layout");
    let rendered = runtime::dbc::render(&robot, &layout);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../stdlib/robots/thbip2/thbip2.dbc");
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(path, &rendered).expect("write DBC");
        return;
    }
    let on_disk = std::fs::read_to_string(path).expect("stdlib/robots/thbip2/thbip2.dbc exists (bless with BLESS=1)");
    assert!(on_disk == rendered, "thbip2.dbc is out of date with runtime/src/protocol.rs: rerun with BLESS=1");
    // Every frame of the control cycle is described.
    for f in runtime::protocol::cycle_schedule(&layout) {
        assert!(rendered.contains(&format!("BO_ {} {}: {} ", f.id, f.name, f.dlc)), "{} missing from the DBC", f.name);
    }
}
