//! `thbipc inspect BUNDLE.thb`: a human summary of a bundle (verifies its hash first).

use compiler::bundle::Bundle;
use std::fmt::Write as _;
use std::path::Path;

pub fn inspect(path: &Path) -> u8 {
    let bundle = match Bundle::read(path) {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => {
            eprintln!("thbipc inspect: {}: {e}", path.display());
            return super::EXIT_REJECTED;
        }
        Err(e) => {
            eprintln!("thbipc inspect: {}: {e}", path.display());
            return super::EXIT_USAGE;
        }
    };
    print!("{}", summary(&bundle, &path.display().to_string()));
    super::EXIT_OK
}

/// The text `inspect` prints (deterministic; no wall-clock).
pub fn summary(b: &Bundle, name: &str) -> String {
    let h = &b.header;
    let p = &h.provenance;
    let n = b.sample_count();
    let duration = if n > 0 { (n - 1) as f64 * h.control_period } else { 0.0 };
    let mut s = String::new();
    let _ = writeln!(s, "bundle      {name} (format {}, content hash verified)", compiler::bundle::FORMAT_VERSION);
    let _ = writeln!(s, "mission     {}", p.mission_name);
    let _ = writeln!(s, "robot       {}", h.robot);
    let _ = writeln!(s, "thbipc      {}", p.thbipc_version);
    let _ = writeln!(s, "sha256      mission {}", p.mission_sha256);
    let _ = writeln!(s, "            robot   {}", p.robot_sha256);
    let _ = writeln!(s, "            stdlib  {}", p.stdlib_sha256);
    let _ = writeln!(
        s,
        "samples     {n} at {:.1} Hz ({:.3} s period), {duration:.3} s, {} joint streams",
        1.0 / h.control_period,
        h.control_period,
        b.joint_count()
    );
    let _ = writeln!(s, "joints      {}", h.joint_names.join(", "));
    let _ = writeln!(s, "footsteps   {}", h.footsteps.len());
    for f in &h.footsteps {
        let _ = writeln!(s, "  {f}");
    }
    let _ = writeln!(s, "phases      {}", h.phases.len());
    let mut counts: Vec<(&str, usize, f64)> = Vec::new();
    for ph in &h.phases {
        match counts.iter_mut().find(|c| c.0 == ph.kind) {
            Some(c) => {
                c.1 += 1;
                c.2 += ph.t_end - ph.t_start;
            }
            None => counts.push((&ph.kind, 1, ph.t_end - ph.t_start)),
        }
    }
    for (kind, count, total) in counts {
        let _ = writeln!(s, "  {kind:<16} ×{count:<4} {total:8.3} s total");
    }
    let _ = writeln!(s, "verification (per statement)");
    let _ = writeln!(s, "  {:<22} {:>12} {:>8} {:>8} {:>8}", "statement", "ZMP margin", "torque", "velocity", "bus");
    for st in &h.summary {
        let _ = writeln!(
            s,
            "  {:<22} {:>9.1} mm {:>7.0}% {:>7.0}% {:>7.1}%",
            format!("{}:{}:{}", st.source.file, st.source.line, st.source.column),
            st.min_zmp_margin * 1000.0,
            st.peak_torque_ratio * 100.0,
            st.peak_velocity_ratio * 100.0,
            st.bus_load * 100.0
        );
    }
    if n > 0 {
        let err = b
            .samples
            .zmp
            .iter()
            .zip(&b.samples.zmp_ref)
            .map(|(z, r)| (f64::from(z[0] - r[0])).hypot(f64::from(z[1] - r[1])))
            .fold(0.0, f64::max);
        let _ = writeln!(s, "ZMP tracking  max |multibody − reference| {:.2} mm", err * 1000.0);
    }
    s
}
