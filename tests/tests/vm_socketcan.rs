//! The real SocketCAN path end to end: `thbipc run BUNDLE --can vcan0` against the simulated-controller
//! process `thbip-simctl serve` on vcan0, inside a small emulated VM (this machine's kernel has no CAN).
//! The work is done by `tests/vm/run-vcan-e2e.sh` (downloads and caches the kernel and busybox, builds
//! the static binaries, boots qemu); this test runs it and turns its exit status into a verdict.
//!
//! Runs only with `THBIPC_VM_TESTS=1` (CI sets it); otherwise it says loudly that it was skipped.

use std::io::Write;
use std::path::Path;
use std::process::Command;

/// Exit statuses of run-vcan-e2e.sh (see its header).
const EXIT_FAIL: i32 = 1;
const EXIT_NO_VM: i32 = 3;
const EXIT_BUILD: i32 = 4;

/// Written past libtest's output capture so that a skip is visible even when the test "passes".
fn shout(message: &str) {
    let mut stderr = std::io::stderr().lock();
    let _ = writeln!(stderr, "\n{}\n{message}\n{}\n", "*".repeat(100), "*".repeat(100));
}

#[test]
fn thbipc_run_plays_a_bundle_over_socketcan_in_a_vm() {
    if std::env::var("THBIPC_VM_TESTS").as_deref() != Ok("1") {
        shout(
            "SKIPPED vm_socketcan: the SocketCAN end-to-end test in a VM did NOT run.\n\
             Set THBIPC_VM_TESTS=1 to run it (needs qemu-system-x86 and network for the first download).",
        );
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("vm/run-vcan-e2e.sh");
    let output =
        Command::new("bash").arg(&script).output().unwrap_or_else(|e| panic!("cannot run {}: {e}", script.display()));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    // Shown by libtest when the test fails.
    println!("{stdout}");
    eprintln!("{stderr}");

    match output.status.code() {
        Some(0) => {
            let timing = stdout.lines().filter(|l| l.contains("timing:") || l.starts_with("run-vcan-e2e: CASE"));
            shout(&format!("vm_socketcan: PASSED\n{}", timing.collect::<Vec<_>>().join("\n")));
        }
        Some(EXIT_NO_VM) => panic!(
            "VM could not start, so the SocketCAN end-to-end test did not run (THBIPC_VM_TESTS=1 asks for it): {}",
            stderr.lines().find(|l| l.contains("VM could not start")).unwrap_or("see the output above")
        ),
        Some(EXIT_BUILD) => panic!("the static build of thbipc / thbip-simctl for the VM failed; see the output above"),
        Some(EXIT_FAIL) => panic!(
            "SocketCAN end to end failed inside the VM:\n{}",
            stdout
                .lines()
                .filter(|l| l.starts_with("run-vcan-e2e: CASE") && l.contains("FAIL"))
                .collect::<Vec<_>>()
                .join("\n")
        ),
        other => panic!("{} ended with {other:?}; see the output above", script.display()),
    }
}
