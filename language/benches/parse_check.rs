//! Parse + check of generated missions of 1k, 10k and 100k statements (target: ≤ 50 ms for 10k,
//! linear in size). Run: `cargo bench -p language --bench parse_check`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use language::{FileSystem, SourceDb};
use std::hint::black_box;
use std::path::Path;

struct NoFiles;

impl FileSystem for NoFiles {
    fn read(&self, _path: &Path) -> std::io::Result<String> {
        Err(std::io::Error::new(std::io::ErrorKind::NotFound, "no files in the benchmark"))
    }
}

/// A mission of `n` statements cycling through every kind of motion, with comments and overrides.
pub fn mission(n: usize) -> String {
    let mut s = String::from(
        "use robot thbip2\nuse gait natural\n\nmap arena 5 m x 5 m resolution 1 cm {\n  \
         strip at (1.20 m, 2.00 m) size (0.60 m, 0.05 m) height 3 cm\n  \
         box at (2.50 m, 1.00 m) size (0.40 m, 0.40 m) height 50 cm\n  \
         stairs at (3.40 m, 3.00 m) facing 90 deg steps 3 rise 4 cm tread 25 cm\n}\n\n\
         mission big on arena start (0.50 m, 0.50 m) facing 0 deg {\n",
    );
    const LINES: [&str; 10] = [
        "  walk 0.32 m",
        "  turn left 30 deg  # a comment",
        "  stand 500 ms",
        "  walk 0.48 m with step_length 0.12 m, cycle 2 s",
        "  sidestep right 5 cm",
        "  navigate to (2.00 m, 2.00 m) facing 90 deg planner astar deadline 200 ms",
        "  turn right 30 deg",
        "  kick right strength 80 % toward 0 deg",
        "  climb stairs up 3",
        "  walk 1 m backward with single_support 70 %, double_support 30 %",
    ];
    for i in 0..n {
        s.push_str(LINES[i % LINES.len()]);
        s.push('\n');
    }
    s.push_str("}\n");
    s
}

fn parse_check(c: &mut Criterion) {
    let mut group = c.benchmark_group("parse_check");
    group.sample_size(10);
    for n in [1_000usize, 10_000, 100_000] {
        let text = mission(n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, text| {
            b.iter(|| {
                let mut db = SourceDb::new();
                let root = db.add("big.walk", text.as_str());
                let checked = language::check_source(&mut db, root, &NoFiles);
                assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics.first());
                black_box(checked.program.map(|p| p.missions[0].statements.len()))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, parse_check);

/// `PARSE_CHECK_ONCE=N` parses and checks one mission of `N` statements and exits, for instruction
/// counts under `valgrind --tool=callgrind` (criterion's warm-up would dominate them).
fn main() {
    if let Some(n) = std::env::var("PARSE_CHECK_ONCE").ok().and_then(|v| v.parse::<usize>().ok()) {
        let text = mission(n);
        let mut db = SourceDb::new();
        let root = db.add("big.walk", text.as_str());
        let checked = language::check_source(&mut db, root, &NoFiles);
        assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics.first());
        println!("{} statements", checked.program.map_or(0, |p| p.missions[0].statements.len()));
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
