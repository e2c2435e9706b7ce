//! The runtime's frame schedule is a mirror of the compiler's bus budget
//! (`compiler::verify::bus::CycleSchedule`): same worst-case bits per cycle, same periodic traffic,
//! same load. The compiler cannot depend on the runtime, so this test keeps the two in step.

mod common;

use common::robot;
use compiler::verify::bus::CycleSchedule;
use runtime::protocol::{self, frame_bits_worst};

#[test]
fn frame_length_formula_agrees() {
    for dlc in 0..=8u8 {
        assert_eq!(frame_bits_worst(dlc), compiler::verify::bus::frame_bits_worst(dlc as u32));
    }
}

#[test]
fn thbip2_cycle_fits_the_budget_at_200_hz() {
    let (robot, layout) = robot();
    // SYNC, 3 full + 1 half setpoint frames, 14 one-joint feedback frames, 6 DSP frames.
    assert_eq!(protocol::bits_per_cycle(&layout), 115 + 3 * 135 + 95 + 14 * 95 + 6 * 115);
    let load = protocol::bus_load(&layout, robot.bus.bitrate, robot.control_period);
    assert!(load <= 0.70, "{load}");
    assert!((load - (2635.0 / 0.005 + 16.0 * 65.0 * 10.0) / 1e6).abs() < 1e-12, "{load}");
}

#[test]
fn runtime_schedule_mirrors_the_compiler_bus_budget() {
    let (robot, layout) = robot();
    let model = compiler::robot::Model::thbip2().unwrap();
    let c = CycleSchedule::from_config(&model.config);
    let runtime_bits = protocol::bits_per_cycle(&layout);
    let runtime_load = protocol::bus_load(&layout, robot.bus.bitrate, robot.control_period);
    assert_eq!(
        c.bits_per_cycle_worst(),
        runtime_bits,
        "compiler::verify::bus budgets {} bits per cycle, the runtime sends {runtime_bits}: see /work/notes/bus-schedule-runtime.md \
         and runtime/PROTOCOL.md for the frame list",
        c.bits_per_cycle_worst()
    );
    assert!((c.load() - runtime_load).abs() < 1e-9, "compiler load {} vs runtime {runtime_load}", c.load());
}
