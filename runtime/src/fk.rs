//! A small forward-kinematics model built straight from the URDF with urdf-rs, for the dry-run
//! checker. Deliberately shares no code with `compiler::robot` (the gait generator's kinematics):
//! the point of the dry run is an independent second opinion on the decoded frames.
//!
//! Frames: the world is z up; the base pose is the pelvis origin (m) and roll-pitch-yaw (rad,
//! `R = Rz(yaw) Ry(pitch) Rx(roll)`). A foot frame is the child link of `{l,r}_ankle_roll`.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// One step of a root-to-foot chain: the joint origin in the parent link, then the rotation.
#[derive(Clone, Debug)]
struct Step {
    origin: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    /// Index into the joint stream; `None` for fixed joints (or joints not in the stream).
    joint: Option<usize>,
}

/// Root-to-foot chains of both legs. Immutable; [`Kinematics::foot_poses`] does not allocate.
#[derive(Clone, Debug)]
pub struct Kinematics {
    chains: [Vec<Step>; 2],
    pub root: String,
    pub foot_links: [String; 2],
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), rot)
}

/// The base pose from a bundle sample's `[x, y, z, roll, pitch, yaw]`.
pub fn base_pose(b: &[f32; 6]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(b[0] as f64, b[1] as f64, b[2] as f64),
        UnitQuaternion::from_euler_angles(b[3] as f64, b[4] as f64, b[5] as f64),
    )
}

impl Kinematics {
    /// `joint_names`: the stream order of the joint vector passed to [`Kinematics::foot_poses`].
    pub fn from_urdf(urdf: &str, joint_names: &[String]) -> Result<Kinematics, String> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| format!("URDF: {e}"))?;
        let child_of = |link: &str| robot.joints.iter().find(|j| j.child.link == link);
        let foot = |side: &str| -> Result<String, String> {
            let name = format!("{side}_ankle_roll");
            robot
                .joints
                .iter()
                .find(|j| j.name == name)
                .map(|j| j.child.link.clone())
                .ok_or_else(|| format!("URDF has no joint `{name}`"))
        };
        let foot_links = [foot("l")?, foot("r")?];
        let mut chains: [Vec<Step>; 2] = [Vec::new(), Vec::new()];
        let mut root = String::new();
        for (side, link) in foot_links.iter().enumerate() {
            let mut steps = Vec::new();
            let mut at = link.clone();
            while let Some(j) = child_of(&at) {
                if steps.len() > robot.joints.len() {
                    return Err("URDF joint tree has a cycle".into());
                }
                let moving = matches!(j.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous);
                if !moving && !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                    return Err(format!("joint {} is neither revolute nor fixed", j.name));
                }
                let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let axis = Unit::try_new(axis, 1e-9).ok_or_else(|| format!("joint {} has a zero axis", j.name))?;
                let joint = if moving { joint_names.iter().position(|n| *n == j.name) } else { None };
                steps.push(Step { origin: pose(&j.origin), axis, joint });
                at = j.parent.link.clone();
            }
            steps.reverse();
            if side == 0 {
                root = at;
            } else if at != root {
                return Err(format!("the feet hang from different roots ({root}, {at})"));
            }
            chains[side] = steps;
        }
        Ok(Kinematics { chains, root, foot_links })
    }

    /// World poses of the left and right foot frames for base pose `base` and joints `q` (rad).
    pub fn foot_poses(&self, base: &Isometry3<f64>, q: &[f64]) -> [Isometry3<f64>; 2] {
        let mut out = [*base; 2];
        for (side, chain) in self.chains.iter().enumerate() {
            let mut t = *base;
            for s in chain {
                t *= s.origin;
                if let Some(j) = s.joint {
                    t *= UnitQuaternion::from_axis_angle(&s.axis, q.get(j).copied().unwrap_or(0.0));
                }
            }
            out[side] = t;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINK: &str = r#"<robot name="t">
      <link name="pelvis"/><link name="a"/><link name="l_foot"/><link name="r_foot"/>
      <joint name="l_knee" type="revolute"><parent link="pelvis"/><child link="a"/>
        <origin xyz="0 0.1 -0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="l_ankle_roll" type="fixed"><parent link="a"/><child link="l_foot"/><origin xyz="0 0 -0.3"/></joint>
      <joint name="r_ankle_roll" type="revolute"><parent link="pelvis"/><child link="r_foot"/>
        <origin xyz="0 -0.1 -0.5"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;

    #[test]
    fn chains_compose_origins_and_rotations() {
        let k = Kinematics::from_urdf(TWO_LINK, &["l_knee".into(), "r_ankle_roll".into()]).unwrap();
        assert_eq!(k.root, "pelvis");
        let base = Isometry3::translation(1.0, 0.0, 0.6);
        // Knee at +90° about y: the 0.3 m shank (along −z) swings to −x.
        let [l, r] = k.foot_poses(&base, &[std::f64::consts::FRAC_PI_2, 0.0]);
        let p = l.translation.vector;
        assert!((p - Vector3::new(1.0 - 0.3, 0.1, 0.4)).norm() < 1e-12, "{p}");
        assert!((r.translation.vector - Vector3::new(1.0, -0.1, 0.1)).norm() < 1e-12);
    }
}
