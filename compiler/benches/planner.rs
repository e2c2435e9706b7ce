//! Footstep planner benchmark: prints a table. Run: `cargo bench -p compiler --bench planner`.
//!
//! Four scenarios of `compiler::footstep::scenarios` (5 m × 5 m at 0.01 m, start and goal 4 m
//! apart) plus 30 m × 15 m maps for scaling. Timing uses the wall clock (`Budget::WallClock`,
//! deadline 2 s) and the median of `RUNS` runs; memory is the peak of heap bytes allocated during
//! a run (a counting global allocator), with the per-map precomputation reported apart.
//! `first exp` is the expansion count at the first plan (deterministic, unlike the times on a
//! shared machine). The A* scenarios run the anytime search for the whole 2 s or until the
//! search's memory budget (`PlanOptions::max_search_bytes`, 40 MB), so their expansions grow
//! with the machine's speed up to that budget.

// The counting allocator must implement the unsafe `GlobalAlloc` trait.
#![allow(unsafe_code)]

use compiler::footstep::approach::ApproachTable;
use compiler::footstep::lower::planning_terrain;
use compiler::footstep::navigate::navigate;
use compiler::footstep::scenarios::{GOAL, SCENARIOS, START, map_decl, scenario};
use compiler::footstep::{Budget, FootstepParams, PlanOptions, TransitionModel};
use compiler::plan::Foothold;
use compiler::world::GridMap;
use language::ir::{Feature, FeatureKind, Foot, PlannerChoice, Pose2};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const RUNS: usize = 3;

/// `PLANNER_RUNS` (runs per row), `PLANNER_ONLY` (comma-separated row-name prefixes; the seed
/// rows are "narrow seeds" and "minimum seeds"), `PLANNER_DEADLINE` (s) and `PLANNER_SEEDS`
/// narrow the table down for profiling; `PLANNER_MAX_MB` sets the search's memory budget (0:
/// none, to run on to ε = 1).
fn env_runs() -> usize {
    std::env::var("PLANNER_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(RUNS).max(1)
}

fn env_deadline() -> f64 {
    std::env::var("PLANNER_DEADLINE").ok().and_then(|v| v.parse().ok()).unwrap_or(2.0)
}

fn env_max_search_bytes() -> usize {
    match std::env::var("PLANNER_MAX_MB").ok().and_then(|v| v.parse::<f64>().ok()) {
        Some(mb) if mb > 0.0 => (mb * 1e6) as usize,
        Some(_) => usize::MAX,
        None => PlanOptions::default().max_search_bytes,
    }
}

fn selected(name: &str) -> bool {
    match std::env::var("PLANNER_ONLY") {
        Ok(v) => v.split(',').any(|p| name.starts_with(p.trim())),
        Err(_) => true,
    }
}

fn reset_peak() -> usize {
    let now = CURRENT.load(Ordering::Relaxed);
    PEAK.store(now, Ordering::Relaxed);
    now
}

fn stance(p: Pose2, w: f64) -> [Foothold; 2] {
    let (s, c) = p.yaw.sin_cos();
    [Foot::Left, Foot::Right].map(|foot| {
        let side = if foot == Foot::Left { 0.5 } else { -0.5 };
        Foothold { foot, x: p.x - s * side * w, y: p.y + c * side * w, z: 0.0, yaw: p.yaw }
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn ms(v: Option<f64>) -> String {
    v.map(|s| format!("{:.1}", s * 1000.0)).unwrap_or_else(|| "—".into())
}

struct Row {
    first: Option<f64>,
    first_expansions: Option<u64>,
    optimal: Option<f64>,
    expansions: u64,
    steps: usize,
    cost: f64,
    eps: f64,
    planner: &'static str,
    peak: usize,
    ok: bool,
}

fn run(
    map: &GridMap,
    approach: &ApproachTable,
    planner: PlannerChoice,
    start: Pose2,
    goal: Pose2,
) -> (Vec<Row>, f64, usize) {
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    let options =
        PlanOptions { budget: Budget::WallClock, max_search_bytes: env_max_search_bytes(), ..PlanOptions::default() };
    let base = reset_peak();
    let t = Instant::now();
    let terrain = planning_terrain(map, &params);
    let pre = t.elapsed().as_secs_f64();
    let pre_mem = PEAK.load(Ordering::Relaxed) - base;
    let mut rows = Vec::new();
    for _ in 0..env_runs() {
        let base = reset_peak();
        let out = navigate(
            &terrain,
            &params,
            &model,
            Some(approach),
            &options,
            stance(start, 0.10),
            goal,
            planner,
            env_deadline(),
            0,
            Default::default(),
        );
        let peak = PEAK.load(Ordering::Relaxed) - base;
        rows.push(Row {
            first: out.first_solution.map(|f| f.1),
            first_expansions: out.first_solution.map(|f| f.0),
            optimal: out.optimal_at.map(|f| f.1),
            expansions: out.report.expansions,
            steps: out.report.steps,
            cost: out.report.cost,
            eps: out.report.epsilon,
            planner: out.report.planner,
            peak,
            ok: out.failure.is_none(),
        });
    }
    (rows, pre, pre_mem)
}

fn print(name: &str, map: &GridMap, approach: &ApproachTable, planner: PlannerChoice, start: Pose2, goal: Pose2) {
    if !selected(name) {
        return;
    }
    let (rows, pre, pre_mem) = run(map, approach, planner, start, goal);
    let r = &rows[0];
    let first = rows.iter().all(|r| r.first.is_some()).then(|| median(rows.iter().map(|r| r.first.unwrap()).collect()));
    let opt =
        rows.iter().all(|r| r.optimal.is_some()).then(|| median(rows.iter().map(|r| r.optimal.unwrap()).collect()));
    let peak = rows.iter().map(|r| r.peak).max().unwrap_or(0);
    let eps = if r.eps.is_finite() { format!("{:.2}", r.eps) } else { "∞".into() };
    println!(
        "| {name:<22} | {:>8} | {:>7.1} | {:>6.1} | {:>8} | {:>9} | {:>8} | {:>11} | {:>5} | {:>5} | {:>8.0} | {:>7.1} | {:>4} |",
        format!("{planner:?}→{}", r.planner),
        pre * 1000.0,
        pre_mem as f64 / 1e6,
        ms(first),
        r.first_expansions.map(|e| e.to_string()).unwrap_or_else(|| "—".into()),
        ms(opt),
        r.expansions,
        eps,
        r.steps,
        r.cost,
        peak as f64 / 1e6,
        if r.ok { "yes" } else { "NO" },
    );
}

/// The RRT draws random targets: one seed's first plan says little. Over `PLANNER_SEEDS` seeds
/// (default 9; `PlanOptions::seed` = 1 + 7919·s), the median and worst time and expansions to
/// the first plan, and how many seeds found none within the deadline (at most 1 s, as the
/// navigate's expansion budget).
fn seed_table(approach: &ApproachTable) {
    let seeds: u64 = std::env::var("PLANNER_SEEDS").ok().and_then(|v| v.parse().ok()).unwrap_or(9);
    let rows: Vec<(&str, PlannerChoice)> = ["narrow", "minimum"]
        .into_iter()
        .flat_map(|n| [(n, PlannerChoice::Auto), (n, PlannerChoice::Rrt)])
        .filter(|(n, _)| selected(&format!("{n} seeds")))
        .collect();
    if rows.is_empty() || seeds == 0 {
        return;
    }
    let deadline = env_deadline().min(1.0);
    println!();
    let Budget::Expansions { rate, .. } = PlanOptions::default().budget else { unreachable!("an expansion budget") };
    println!("First plan over {seeds} seeds (deadline {deadline} s = {:.0} expansions):", deadline * rate);
    println!();
    println!("| scenario | planner | median ms | worst ms | median first exp | worst first exp | no plan |");
    println!("|----------|---------|-----------|----------|------------------|-----------------|---------|");
    let params = FootstepParams::default();
    let model = TransitionModel::stdlib("thbip2").unwrap();
    for (name, planner) in rows {
        let map = GridMap::from_decl(&scenario(name).unwrap(), &|p| std::fs::read(p)).unwrap();
        let terrain = planning_terrain(&map, &params);
        let mut firsts = Vec::new();
        for s in 0..seeds {
            // The navigate's own expansion budget (deadline × rate): a loaded moment cannot
            // cut a seed short, and the expansions are the same on every run.
            let options = PlanOptions { seed: 1 + 7919 * s, ..PlanOptions::default() };
            let stance = stance(START, 0.10);
            let out = navigate(
                &terrain,
                &params,
                &model,
                Some(approach),
                &options,
                stance,
                GOAL,
                planner,
                deadline,
                0,
                Default::default(),
            );
            firsts.extend(out.first_solution);
        }
        let failed = seeds as usize - firsts.len();
        if firsts.is_empty() {
            println!("| {name} | {planner:?} | — | — | — | — | {failed} |");
            continue;
        }
        let worst = firsts.iter().map(|f| f.1).fold(0.0, f64::max);
        // Expansions do not depend on the machine's load, milliseconds do.
        let worst_expansions = firsts.iter().map(|f| f.0).max().unwrap_or(0);
        println!(
            "| {name} | {planner:?} | {} | {} | {:.0} | {worst_expansions} | {failed} |",
            ms(Some(median(firsts.iter().map(|f| f.1).collect()))),
            ms(Some(worst)),
            median(firsts.iter().map(|f| f.0 as f64).collect()),
        );
    }
}

fn main() {
    println!(
        "Footstep planner (FootstepParams::default, stdlib thbip2 transitions, median of {RUNS} runs, wall-clock deadline 2 s)"
    );
    // The free-space approach table depends on the model and the options only: once per run,
    // as `plan_mission` builds it once per mission.
    let t = Instant::now();
    let approach = ApproachTable::for_options(&TransitionModel::stdlib("thbip2").unwrap(), &PlanOptions::default());
    println!(
        "approach table (once per model): {:.1} ms, {:.1} MB",
        t.elapsed().as_secs_f64() * 1000.0,
        approach.memory_bytes() as f64 / 1e6
    );
    println!();
    println!(
        "| scenario               | planner  | pre ms  | pre MB | first ms | first exp | ε=1 ms   | expansions  | ε     | steps | cost     | peak MB | ok   |"
    );
    println!(
        "|------------------------|----------|---------|--------|----------|-----------|----------|-------------|-------|-------|----------|---------|------|"
    );
    for name in SCENARIOS {
        let decl = scenario(name).unwrap();
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let planners: &[PlannerChoice] = match name {
            "strips" | "platforms" => &[PlannerChoice::AStar],
            _ => &[PlannerChoice::Auto, PlannerChoice::AStar, PlannerChoice::Rrt],
        };
        for &p in planners {
            print(name, &map, &approach, p, START, GOAL);
        }
    }
    seed_table(&approach);
    // Scaling: a 30 m × 15 m hall with pillars, across 25 m.
    for res in [0.05, 0.01] {
        let mut features = Vec::new();
        for i in 0..12 {
            for j in 0..5 {
                let (x, y) = (3.0 + 2.0 * i as f64, 2.0 + 2.75 * j as f64);
                features.push(Feature {
                    kind: FeatureKind::Box {
                        center: [x, y + 0.6 * ((i + j) % 2) as f64],
                        size: [0.5, 0.5],
                        yaw: 0.0,
                        height: 0.5,
                    },
                    span: Default::default(),
                });
            }
        }
        let decl = map_decl("hall", [30.0, 15.0], res, features);
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let (start, goal) = (Pose2 { x: 1.0, y: 7.5, yaw: 0.0 }, Pose2 { x: 26.0, y: 7.0, yaw: 0.0 });
        print(&format!("hall 30×15 m @ {res} m"), &map, &approach, PlannerChoice::AStar, start, goal);
    }
}
