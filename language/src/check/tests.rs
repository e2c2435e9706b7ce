use super::*;

/// An in-memory file system for tests.
pub struct MemFs(pub BTreeMap<String, String>);

impl FileSystem for MemFs {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        let key = display_path(path);
        self.0.get(&key).cloned().ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "not found"))
    }
}

fn check_with(files: &[(&str, &str)]) -> (SourceDb, Checked) {
    let fs = MemFs(files.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
    let mut db = SourceDb::new();
    let root = db.add(files[0].0, files[0].1);
    let c = check_source(&mut db, root, &fs);
    (db, c)
}

fn codes(c: &Checked) -> Vec<&'static str> {
    c.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn design_illustration_lowers_to_si() {
    let (_, c) = check_with(&[("m.walk", include_str!("../../../examples/design_illustration.walk"))]);
    assert!(c.diagnostics.is_empty(), "{:#?}", c.diagnostics);
    let p = c.program.expect("program");
    let m = &p.missions[0];
    assert_eq!(m.robot, "thbip2");
    assert_eq!(m.gait.step_length, 0.16);
    assert_eq!(m.gait.cycle, 2.0);
    assert_eq!(m.gait.single_support, 1.4);
    assert!((m.gait.double_support - 0.6).abs() < 1e-12);
    assert_eq!(m.gait.sole_mode, ir::SoleMode::HeelToe);
    assert_eq!(m.start, Pose2 { x: 0.5, y: 0.5, yaw: 0.0 });
    // walk, turn, navigate + stand (from the routine), stairs, kick
    assert_eq!(m.statements.len(), 6);
    assert_eq!(m.statements[0].motion, ir::Motion::Walk { distance: 0.64, direction: 0.0 });
    assert_eq!(m.statements[1].motion, ir::Motion::Turn { angle: PI / 2.0 });
    let ir::Motion::Navigate { goal, planner, deadline } = m.statements[2].motion else { panic!() };
    assert_eq!((goal.x, goal.y), (3.4, 2.4));
    assert!((goal.yaw - PI / 2.0).abs() < 1e-12);
    assert_eq!(planner, ir::PlannerChoice::Auto);
    assert_eq!(deadline, Some(0.2));
    assert_eq!(m.statements[2].trace.len(), 1, "expanded through the routine call");
    assert_eq!(m.statements[4].motion, ir::Motion::Stairs { up: true, steps: 3 });
    let ir::Motion::Kick { foot, strength, direction } = m.statements[5].motion else { panic!() };
    assert_eq!((foot, strength, direction), (ir::Foot::Right, 0.8, 0.0));
    let map = m.map.as_ref().unwrap();
    assert_eq!((map.size, map.resolution), ([5.0, 5.0], 0.01));
    assert_eq!(map.features.len(), 3);
}

#[test]
fn repeat_and_overrides() {
    let src = "use gait level\nmission m {\n  set cycle 3 s, single_support 70 %, double_support 30 %\n  repeat 3 { walk 1 m with speed 0.1 m/s }\n  walk 1 m\n}\n";
    let (_, c) = check_with(&[("m.walk", src)]);
    assert!(c.diagnostics.is_empty(), "{:#?}", c.diagnostics);
    let m = &c.program.unwrap().missions[0];
    assert_eq!(m.statements.len(), 4);
    let g = &m.statements[0].gait;
    assert_eq!(g.preset, "level");
    assert_eq!(g.sole_mode, ir::SoleMode::Level);
    assert!((g.step_length - 0.3).abs() < 1e-12, "speed × cycle");
    assert!((g.single_support - 2.1).abs() < 1e-12);
    assert!((m.statements[3].gait.step_length - 0.16).abs() < 1e-12, "`with` applies to one statement");
    assert_eq!(m.statements[3].gait.cycle, 3.0, "`set` stays");
    assert_eq!(m.statements[0].trace.len(), 1);
}

#[test]
fn unit_errors_suggest_fixes() {
    let (_, c) = check_with(&[("m.walk", "mission m {\n  walk 0.16\n  turn left 90 m\n  stand 2 sec\n}\n")]);
    assert_eq!(codes(&c), vec!["E0201", "E0202", "E0203"]);
    assert_eq!(c.diagnostics[0].help.as_deref(), Some("did you mean `0.16 m`?"));
    assert!(c.program.is_none());
}

#[test]
fn support_sum_and_ranges() {
    let (_, c) = check_with(&[("m.walk", "mission m {\n  set double_support 400 %\n  walk 1 m\n}\n")]);
    assert_eq!(codes(&c), vec!["E0204"]);
    let (_, c) = check_with(&[("m.walk", "mission m {\n  walk 1 m with single_support 1.2 s\n}\n")]);
    assert_eq!(codes(&c), vec!["E0205"]);
    assert_eq!(c.diagnostics[0].related.len(), 2);
}

#[test]
fn modules_cycles_and_shadowing() {
    let (_, c) = check_with(&[("a.walk", "use \"b.walk\"\n"), ("b.walk", "use \"a.walk\"\n")]);
    assert_eq!(codes(&c), vec!["E0104"]);
    let (_, c) = check_with(&[("a.walk", "use gait natrual\n")]);
    assert_eq!(codes(&c), vec!["E0103"]);
    assert_eq!(c.diagnostics[0].help.as_deref(), Some("did you mean `natural`?"));
    // A local natural.walk shadows the stdlib one.
    let local = include_str!("../../../stdlib/gait/natural.walk").replace("0.16 m", "0.1 m");
    let (db, c) =
        check_with(&[("dir/m.walk", "use gait natural\nmission m { walk 1 m }\n"), ("dir/natural.walk", &local)]);
    assert!(c.diagnostics.is_empty(), "{:#?}", c.diagnostics);
    assert_eq!(c.program.unwrap().missions[0].gait.step_length, 0.1);
    assert!(db.find("dir/natural.walk").is_some());
}

#[test]
fn routines_arguments_and_recursion() {
    let src = "routine r(d: length, n: count = 2) {\n  repeat n { walk d }\n}\nmission m {\n  r(1 m)\n  r(d: 2 m, n: 1)\n  r()\n  r(1 m, 2, 3)\n  r(90 deg)\n}\n";
    let (_, c) = check_with(&[("m.walk", src)]);
    assert_eq!(codes(&c), vec!["E0107", "E0107", "E0202"]);
    let (_, c) = check_with(&[("m.walk", "routine r() { r() }\nmission m { r() }\n")]);
    assert_eq!(codes(&c), vec!["E0111"]);
}

#[test]
fn huge_repeats_are_bounded() {
    let (_, c) = check_with(&[("m.walk", "mission m { repeat 4000000000 { repeat 4000000000 { walk 1 m } } }")]);
    assert_eq!(codes(&c), vec!["E0209"]);
    let (_, c) = check_with(&[("m.walk", "mission m { repeat 4000000000 { } }")]);
    assert!(c.diagnostics.is_empty());
}
