//! `thbipc export MISSION.walk|BUNDLE.thb --csv OUT.csv --footsteps STEPS.csv`.
//!
//! Columns exactly as in DESIGN.md: `t, support, base_x, base_y, base_z, base_roll, base_pitch,
//! base_yaw`, one column per URDF joint in URDF order, `com_x, com_y, com_z, zmp_x, zmp_y,
//! zmp_ref_x, zmp_ref_y`; footsteps `index, foot, x, y, z, yaw, t_touchdown, t_liftoff`.

use crate::Format;
use compiler::bundle::Bundle;
use std::fmt::Write as _;
use std::path::Path;

pub fn export(input: &Path, csv: Option<&Path>, footsteps: Option<&Path>, format: Format) -> u8 {
    if csv.is_none() && footsteps.is_none() {
        eprintln!("thbipc export: nothing to do: give --csv OUT.csv and/or --footsteps STEPS.csv");
        return super::EXIT_USAGE;
    }
    let is_bundle = input.extension().is_some_and(|e| e == "thb");
    let bundle = if is_bundle {
        match Bundle::read(input) {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => {
                eprintln!("thbipc export: {}: {e}", input.display());
                return super::EXIT_REJECTED;
            }
            Err(e) => {
                eprintln!("thbipc export: {}: {e}", input.display());
                return super::EXIT_USAGE;
            }
        }
    } else {
        match super::build::compile_file(input, format) {
            Ok(b) => b,
            Err(code) => return code,
        }
    };
    let urdf_order = match compiler::pipeline::urdf_joint_order(&bundle.header.robot) {
        Some(o) => o,
        None => {
            eprintln!("thbipc export: unknown robot `{}`", bundle.header.robot);
            return super::EXIT_USAGE;
        }
    };
    if let Some(path) = csv {
        let text = match samples_csv(&bundle, &urdf_order) {
            Ok(t) => t,
            Err(why) => {
                eprintln!("thbipc export: {why}");
                return super::EXIT_USAGE;
            }
        };
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("thbipc export: {}: {e}", path.display());
            return super::EXIT_USAGE;
        }
    }
    if let Some(path) = footsteps
        && let Err(e) = std::fs::write(path, footsteps_csv(&bundle))
    {
        eprintln!("thbipc export: {}: {e}", path.display());
        return super::EXIT_USAGE;
    }
    super::EXIT_OK
}

/// One row per sample; joint columns in `urdf_order`.
pub fn samples_csv(b: &Bundle, urdf_order: &[String]) -> Result<String, String> {
    let h = &b.header;
    let cols: Vec<usize> = urdf_order
        .iter()
        .map(|name| {
            h.joint_names.iter().position(|n| n == name).ok_or_else(|| format!("bundle has no stream for joint {name}"))
        })
        .collect::<Result<_, _>>()?;
    let mut s = String::with_capacity(b.sample_count() * 220);
    s.push_str("t,support,base_x,base_y,base_z,base_roll,base_pitch,base_yaw");
    for name in urdf_order {
        s.push(',');
        s.push_str(name);
    }
    s.push_str(",com_x,com_y,com_z,zmp_x,zmp_y,zmp_ref_x,zmp_ref_y\n");
    for k in 0..b.sample_count() {
        let t = k as f64 * h.control_period;
        let _ = write!(s, "{t:.3},{}", b.samples.support[k].as_char());
        for v in b.samples.base[k] {
            let _ = write!(s, ",{v}");
        }
        let q = b.joints_at(k);
        for &c in &cols {
            let _ = write!(s, ",{}", q[c]);
        }
        for v in b.samples.com[k].iter().chain(&b.samples.zmp[k]).chain(&b.samples.zmp_ref[k]) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    Ok(s)
}

pub fn footsteps_csv(b: &Bundle) -> String {
    let mut s = String::from("index,foot,x,y,z,yaw,t_touchdown,t_liftoff\n");
    for f in &b.header.footsteps {
        let _ =
            writeln!(s, "{},{},{},{},{},{},{},{}", f.index, f.foot, f.x, f.y, f.z, f.yaw, f.t_touchdown, f.t_liftoff);
    }
    s
}
