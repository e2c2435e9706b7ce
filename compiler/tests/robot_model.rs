//! THBIP-II description: URDF structure and numbers, TOML validation, check_urdf.

mod robot_common;

use compiler::robot::{JOINT_NAMES, Model, NB, RobotError};
use robot_common::{TOML, URDF};

fn model() -> Model {
    Model::thbip2().expect("stdlib THBIP-II loads")
}

#[test]
fn stdlib_model_matches_the_contract() {
    let m = model();
    assert_eq!(m.name, "thbip2");
    assert_eq!(m.bodies.len(), NB);
    assert_eq!(m.bodies[0].name, "pelvis");
    let names: Vec<&str> = m.joints.iter().map(|j| j.name).collect();
    assert_eq!(names, JOINT_NAMES);
    assert!((m.total_mass - 18.0).abs() < 1e-9, "total mass {}", m.total_mass);
    for b in &m.bodies {
        assert!(b.mass > 0.0, "{} has mass", b.name);
    }
    assert!(m.legs.iter().all(|l| l.closed_form_exact));
    assert!((m.legs[0].thigh - 0.170).abs() < 1e-12 && (m.legs[0].shank - 0.175).abs() < 1e-12);
    assert_eq!(m.config.joints.len(), 14);
    assert_eq!(m.config.control_period, 0.005);
    assert_eq!(m.config.bus.bitrate, 1_000_000);
    for (i, j) in m.config.joints.iter().enumerate() {
        assert_eq!(j.name, JOINT_NAMES[i]);
        assert_eq!(j.can_node as usize, i + 1);
    }
}

#[test]
fn standing_height_is_about_70_cm() {
    // Legs straight: pelvis origin at ankle_height + shank + thigh + 0.07 m; the trunk's visual
    // box ends 0.25 m above the pelvis origin.
    let m = model();
    let pelvis_z0 = m.config.sole.ankle_height + m.leg_length(compiler::robot::Foot::Left) - m.legs[0].hip.z;
    assert!((pelvis_z0 - 0.45).abs() < 1e-12, "{pelvis_z0}");
    assert!(URDF.contains(r#"<origin xyz="0 0 0.09" rpy="0 0 0"/>"#) && URDF.contains(r#"box size="0.10 0.15 0.32""#));
    assert!((pelvis_z0 + 0.09 + 0.32 / 2.0 - 0.70).abs() < 1e-12);
}

#[test]
fn description_hash_is_urdf_then_toml() {
    let m = model();
    assert_eq!(m.description_sha256(), compiler::bundle::sha256_hex(&[URDF.as_bytes(), TOML.as_bytes()]));
    assert_eq!(m.description_sha256().len(), 64);
    let other = Model::from_strs(URDF, &TOML.replace("friction = 0.6", "friction = 0.5")).unwrap();
    assert_ne!(other.description_sha256(), m.description_sha256());
}

#[test]
fn sole_collision_boxes_match_the_toml_sole() {
    let robot = urdf_rs::read_from_string(URDF).unwrap();
    let m = model();
    let s = &m.config.sole;
    for foot in ["l_foot", "r_foot"] {
        let link = robot.links.iter().find(|l| l.name == foot).unwrap();
        assert_eq!(link.collision.len(), 1, "{foot} has one collision box");
        let c = &link.collision[0];
        let urdf_rs::Geometry::Box { size } = &c.geometry else { panic!("{foot} collision is a box") };
        assert!((size[0] - s.length).abs() < 1e-9 && (size[1] - s.width).abs() < 1e-9);
        // Box bottom face = sole underside, ankle_height below the ankle.
        assert!((c.origin.xyz[2] - size[2] / 2.0 + s.ankle_height).abs() < 1e-9);
        // Heel/toe edges.
        assert!((c.origin.xyz[0] - size[0] / 2.0 + s.heel).abs() < 1e-9);
        assert!((c.origin.xyz[0] + size[0] / 2.0 - s.toe).abs() < 1e-9);
        // Outer edge is `outer` from the ankle on the robot's outside.
        let out = if foot == "l_foot" { c.origin.xyz[1] + size[1] / 2.0 } else { -(c.origin.xyz[1] - size[1] / 2.0) };
        assert!((out - s.outer).abs() < 1e-9, "{foot} outer {out}");
    }
}

#[test]
fn unknown_robot_is_e0307() {
    let e = Model::load("nao").unwrap_err();
    assert_eq!(e.code, "E0307");
    assert_eq!(Model::load("../thbip2").unwrap_err().code, "E0307");
}

fn toml_err(from: &str, to: &str) -> RobotError {
    assert!(TOML.contains(from), "fixture text `{from}` is in the TOML");
    Model::from_strs(URDF, &TOML.replacen(from, to, 1)).expect_err("bad config is refused")
}

fn urdf_err(from: &str, to: &str) -> RobotError {
    assert!(URDF.contains(from), "fixture text `{from}` is in the URDF");
    Model::from_strs(&URDF.replacen(from, to, 1), TOML).expect_err("bad URDF is refused")
}

#[test]
fn bad_config_names_the_key() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("friction = 0.6", "friction = -1", "E0306", "contact.friction"),
        ("friction = 0.6", "friction = \"high\"", "E0305", "contact.friction"),
        ("friction = 0.6", "frictoin = 0.6", "E0305", "contact.frictoin"),
        ("heel = 0.045", "heel = 0.05", "E0306", "sole.length"),
        ("ankle_height = 0.035", "ankle_height = 0", "E0306", "sole.ankle_height"),
        ("control_period = 0.005", "control_period = 5", "E0306", "robot.control_period"),
        ("bitrate = 1_000_000", "bitrate = 2_000_000", "E0306", "bus.bitrate"),
        ("max_load = 0.7", "max_load = 1.5", "E0306", "bus.max_load"),
        ("min_foot_separation = 0.08", "min_foot_separation = 0.03", "E0306", "reach.min_foot_separation"),
        ("can_node = 4\n", "can_node = 3\n", "E0306", "joint l_knee.can_node"),
        ("can_node = 4\n", "can_node = 0\n", "E0306", "joint[3].can_node"),
        ("sign = 1\n", "sign = 2\n", "E0306", "joint[0].sign"),
        ("name = \"l_knee\"", "name = \"l_kneee\"", "E0306", "joint[3].name"),
        ("name = \"l_knee\"", "name = \"l_hip_yaw\"", "E0306", "joint[3].name"),
        ("encoder_counts = 2000\n", "encoder_counts = 0\n", "E0306", "joint[0].encoder_counts"),
        ("gear_ratio = 100.0\n", "gear_ratio = -100.0\n", "E0306", "joint[0].gear_ratio"),
        ("l_knee = 0.6", "l_knee = 0.0", "E0306", "standing.joints.l_knee"),
        ("l_knee = 0.6", "l_knee = 3.0", "E0306", "standing.joints.l_knee"),
        ("l_knee = 0.6", "", "E0305", "standing.joints.l_knee"),
        ("pelvis_height = 0.434591", "pelvis_height = 0.444591", "E0306", "standing.pelvis_height"),
        ("link = \"l_foot\"", "link = \"l_toe\"", "E0306", "sensors.left_ft.link"),
        ("xyz = [0.0, 0.0, 0.100]", "xyz = [0.0, 0.100]", "E0305", "sensors.imu.xyz"),
        ("name = \"thbip2\"", "name = \"thbip3\"", "E0306", "robot.name"),
        ("[contact]", "[contakt]", "E0305", "contakt"),
        ("[bus]", "[bus]\nextra = 1", "E0305", "bus.extra"),
        ("[robot]", "[robot", "E0304", "(file)"),
    ];
    for (from, to, code, key) in cases {
        let e = toml_err(from, to);
        assert_eq!((e.code, e.key.as_str()), (*code, *key), "`{from}` -> `{to}`: {e}");
        assert_eq!(e.file, "robot.toml");
    }
}

#[test]
fn missing_joint_entry_is_reported() {
    let start = TOML.find("[[joint]]\nname = \"r_knee\"").unwrap();
    let end = start + TOML[start..].find("zero_offset = 0.0\n").unwrap() + "zero_offset = 0.0\n".len();
    let text = format!("{}{}", &TOML[..start], &TOML[end..]);
    let e = Model::from_strs(URDF, &text).unwrap_err();
    assert_eq!((e.code, e.key.as_str()), ("E0305", "joint"));
    assert!(e.message.contains("r_knee"), "{e}");
}

#[test]
fn bad_urdf_is_refused_with_a_code() {
    let cases: &[(&str, &str, &str, &str)] = &[
        ("<robot name=\"thbip2\">", "<robot name=\"thbip2\"", "E0301", "(file)"),
        (
            "<joint name=\"l_knee\" type=\"revolute\">",
            "<joint name=\"l_knee\" type=\"continuous\">",
            "E0302",
            "joint l_knee",
        ),
        ("<joint name=\"l_knee\"", "<joint name=\"l_kneee\"", "E0302", "joint l_kneee"),
        ("<link name=\"pelvis\">", "<link name=\"base\">", "E0302", "link pelvis"),
        ("<mass value=\"0.7794\"/>", "<mass value=\"-0.7794\"/>", "E0303", "link l_shank inertial"),
        ("ixx=\"5.746380e-02\"", "ixx=\"-5.746380e-02\"", "E0303", "link pelvis inertial"),
        ("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", "E0303", "joint l_hip_yaw axis"),
        ("lower=\"0\" upper=\"2.3\"", "lower=\"2.4\" upper=\"2.3\"", "E0303", "joint l_knee limit"),
    ];
    for (from, to, code, key) in cases {
        let e = urdf_err(from, to);
        assert_eq!((e.code, e.key.as_str()), (*code, *key), "`{from}` -> `{to}`: {e}");
    }
    // The parent of a chain joint must be the child of the previous one.
    let e = urdf_err("<parent link=\"l_thigh\"/>", "<parent link=\"pelvis\"/>");
    assert_eq!(e.code, "E0302");
    assert_eq!(e.key, "joint l_knee");
}

#[test]
fn errors_become_diagnostics_with_code_and_key() {
    let e = toml_err("friction = 0.6", "friction = -1");
    let span = language::Span::new(language::FileId(0), 0, 10);
    let d = e.to_diagnostic(span);
    assert_eq!(d.code, "E0306");
    assert!(d.message.contains("contact.friction"));
    assert_eq!(d.primary.span, span);
    assert!(d.help.is_some());
}

#[test]
fn every_e03_code_is_documented() {
    for code in ["E0301", "E0302", "E0303", "E0304", "E0305", "E0306", "E0307"] {
        let path = format!("{}/../docs/errors/{code}.md", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("{path} exists"));
        assert!(text.starts_with(&format!("# {code}: ")), "{path} starts with its title");
    }
}

/// `check_urdf` (Debian liburdfdom-tools) is the reference URDF parser of DESIGN.md.
#[test]
fn check_urdf_accepts_the_description() {
    let path = format!("{}/../stdlib/robots/thbip2/thbip2.urdf", env!("CARGO_MANIFEST_DIR"));
    match std::process::Command::new("check_urdf").arg(&path).output() {
        Err(e) => {
            eprintln!("\n*** SKIPPED check_urdf_accepts_the_description: `check_urdf` not found ({e}).");
            eprintln!("*** Install it with: apt-get install -y liburdfdom-tools\n");
            if std::env::var_os("CI").is_some() {
                panic!("check_urdf is required in CI (apt-get install -y liburdfdom-tools)");
            }
        }
        Ok(out) => {
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "check_urdf failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
            assert!(stdout.contains("root Link: pelvis has 4 child(ren)"), "{stdout}");
        }
    }
}
