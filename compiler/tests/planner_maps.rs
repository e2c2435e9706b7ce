//! Map loading: ROS map_server YAML + PGM (P5 and P2), its trinary semantics, and a real SLAM map.

mod common;

use compiler::footstep::scenarios::mission;
use compiler::footstep::*;
use compiler::world::map_server::{parse_pgm, parse_yaml};
use compiler::world::{CellKind, GridMap};
use language::ir::{MapDecl, MapFile, PlannerChoice, Pose2};
use std::path::{Path, PathBuf};

fn decl_for(yaml: &Path) -> MapDecl {
    MapDecl {
        name: "m".into(),
        size: [0.0, 0.0],
        resolution: 0.05,
        origin: [0.0, 0.0],
        features: vec![],
        file: Some(MapFile { yaml: yaml.to_path_buf(), heights: None, max_height: 0.5, span: Default::default() }),
        span: Default::default(),
    }
}

fn memory(files: Vec<(&'static str, Vec<u8>)>) -> impl Fn(&Path) -> std::io::Result<Vec<u8>> {
    move |p: &Path| {
        files
            .iter()
            .find(|(n, _)| Path::new(n) == p)
            .map(|(_, b)| b.clone())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

#[test]
fn trinary_semantics_negate_and_row_order() {
    // 3×2 image: top row 0 254 205, bottom row 255 100 0.
    let pgm = b"P2\n# comment\n3 2\n255\n0 254 205\n255 100 0\n".to_vec();
    let yaml = b"image: a.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n".to_vec();
    let read = memory(vec![("/m/a.yaml", yaml), ("/m/a.pgm", pgm)]);
    let map = GridMap::from_decl(&decl_for(Path::new("/m/a.yaml")), &read).unwrap();
    assert_eq!((map.nx, map.ny, map.origin, map.resolution), (3, 2, [1.0, 2.0], 0.5));
    // Bottom row (iy = 0) is the image's last row: 255 free, 100 unknown (p = 0.61), 0 occupied.
    assert_eq!(map.kind[..3], [CellKind::Standable, CellKind::Unknown, CellKind::Obstacle]);
    // Top row: 0 occupied, 254 free, 205 unknown (p = 0.196 is not below free_thresh).
    assert_eq!(map.kind[3..], [CellKind::Obstacle, CellKind::Standable, CellKind::Unknown]);
    assert_eq!(map.height_mm[2], 500);
    assert_eq!(map.sample(1.25, 2.25).1, CellKind::Standable);
    // negate: 1 flips occupancy.
    let y = parse_yaml("image: a.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 1\n").unwrap();
    assert!(y.negate);
    // P5 16-bit.
    let p = parse_pgm(b"P5 2 1 65535\n\x00\x01\xff\xff").unwrap();
    assert_eq!(p.pixels, vec![1, 65535]);
    // Malformed inputs are errors, not panics.
    assert!(parse_pgm(b"P5 2 2 255\n\x00").is_err());
    assert!(parse_pgm(b"P6 1 1 255\n\x00\x00\x00").is_err());
    assert!(parse_yaml("resolution: 0.05\norigin: [0, 0, 0]\n").is_err());
    assert!(parse_yaml("image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0.5]\n").is_err());
    let read = memory(vec![]);
    assert_eq!(GridMap::from_decl(&decl_for(Path::new("/none.yaml")), &read).unwrap_err().code, "E0401");
}

fn turtlebot() -> Option<PathBuf> {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    [
        here.join("../examples/maps/turtlebot3_world/map.yaml"),
        here.join("../../shared/data/maps/turtlebot3_world/map.yaml"),
    ]
    .into_iter()
    .find(|p| p.exists())
}

#[test]
fn turtlebot3_world_loads_and_is_navigable_between_the_pillars() {
    let Some(yaml) = turtlebot() else {
        panic!("turtlebot3_world map not found (examples/maps or ../shared/data/maps)");
    };
    let decl = decl_for(&yaml);
    let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
    assert_eq!((map.nx, map.ny), (384, 384));
    assert_eq!(map.origin, [-10.0, -10.0]);
    let count = |k| map.kind.iter().filter(|c| **c == k).count();
    let (free, occ, unk) = (count(CellKind::Standable), count(CellKind::Obstacle), count(CellKind::Unknown));
    assert!(free > 5_000 && occ > 500 && unk > 50_000, "free {free}, occupied {occ}, unknown {unk}");
    // Across the arena between the pillar rows.
    let start = Pose2 { x: -1.6, y: -0.55, yaw: 0.0 };
    let goal = Pose2 { x: 1.6, y: -0.55, yaw: 0.0 };
    let m = mission(Some(decl), start, vec![compiler::footstep::scenarios::nav(goal, PlannerChoice::Auto, 0.4)]);
    let out = plan_mission_detailed(&m, &map, &FootstepParams::default(), &PlanOptions::default());
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    let model = TransitionModel::stdlib("thbip2").unwrap();
    common::check_plan(&map, &FootstepParams::default(), &model, &out.plan, &|_| true).unwrap();
}
