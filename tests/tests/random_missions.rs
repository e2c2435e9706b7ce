//! Random missions through the whole pipeline: whatever a user writes, `check` and `build` end in
//! a verified bundle or in error diagnostics with a code, a location inside the sources and a
//! message, and never in a panic. Accepted missions give the same bundle bytes twice, and their
//! bundles read back.
//!
//! The missions are drawn from the statement forms of the README's tour, with values inside and
//! beyond the robot's limits, on flat floors and on maps with strips, boxes, platforms and stairs.
//! `RANDOM_MISSIONS=N` (default 12) and `RANDOM_SEED` widen the campaign; a failure prints the
//! mission text.

use compiler::bundle::Bundle;
use compiler::pipeline::{CompileOptions, compile};
use language::{RealFs, Severity, SourceDb, check_source};
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The planner's SplitMix64, drawing what a user would write.
struct Rng(compiler::footstep::rrt::Rng);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0.next_u64() % n
    }
    /// Uniform in `[lo, hi)`, rounded to `digits` decimals (as a user would write it).
    fn value(&mut self, lo: f64, hi: f64, digits: usize) -> String {
        format!("{:.*}", digits, lo + self.0.unit() * (hi - lo))
    }
    fn pick<'a>(&mut self, options: &[&'a str]) -> &'a str {
        options[self.below(options.len() as u64) as usize]
    }
}

const SIZE: f64 = 4.0;

fn map(rng: &mut Rng, text: &mut String) -> bool {
    if rng.below(4) == 0 {
        return false;
    }
    let res = rng.pick(&["1 cm", "2 cm", "5 cm"]);
    let _ = writeln!(text, "map arena {SIZE} m x {SIZE} m resolution {res} {{");
    for _ in 0..rng.below(5) {
        let (x, y) = (rng.value(0.3, SIZE - 0.3, 2), rng.value(0.3, SIZE - 0.3, 2));
        let line = match rng.below(4) {
            0 => {
                let h = rng.value(0.5, 5.0, 1);
                format!("strip at ({x} m, {y} m) size ({} m, 0.05 m) height {h} cm", rng.value(0.2, 1.2, 2))
            }
            1 => {
                let yaw = rng.value(0.0, 90.0, 0);
                format!("box at ({x} m, {y} m) size (0.40 m, 0.30 m) height 50 cm yaw {yaw} deg")
            }
            2 => format!("platform at ({x} m, {y} m) size (0.60 m, 0.60 m) height {} cm", rng.value(1.0, 6.0, 1)),
            _ => format!(
                "stairs at ({x} m, {y} m) facing {} deg steps {} rise {} cm tread {} cm",
                90 * rng.below(4),
                1 + rng.below(4),
                rng.value(2.0, 6.0, 1),
                rng.value(15.0, 30.0, 0)
            ),
        };
        let _ = writeln!(text, "  {line}");
    }
    text.push_str("}\n");
    true
}

fn statement(rng: &mut Rng, depth: usize) -> String {
    let side = |rng: &mut Rng| rng.pick(&["left", "right"]).to_string();
    match rng.below(14) {
        0 => format!("stand {} s", rng.value(0.2, 2.0, 1)),
        1 | 2 => {
            let dir = rng.pick(&["", " forward", " backward", " left", " right"]);
            let with = match rng.below(4) {
                0 => format!(" with step_length {} m", rng.value(0.04, 0.32, 2)),
                1 => format!(" with cycle {} s, single_support 70 %, double_support 30 %", rng.value(0.6, 3.0, 1)),
                _ => String::new(),
            };
            format!("walk {} m{dir}{with}", rng.value(0.05, 1.2, 2))
        }
        3 => format!("turn {} {} deg", side(rng), rng.value(5.0, 200.0, 0)),
        4 => format!("sidestep {} {} m", side(rng), rng.value(0.03, 0.4, 2)),
        5 => format!(
            "kick {} strength {} % toward {} deg",
            side(rng),
            rng.value(5.0, 100.0, 0),
            rng.value(-180.0, 180.0, 0)
        ),
        6 | 7 => format!(
            "navigate to ({} m, {} m) facing {} deg planner {} deadline {} ms",
            rng.value(0.2, SIZE - 0.2, 2),
            rng.value(0.2, SIZE - 0.2, 2),
            rng.value(-180.0, 180.0, 0),
            rng.pick(&["astar", "auto", "rrt"]),
            rng.value(5.0, 40.0, 0)
        ),
        8 => format!("climb stairs {} {}", rng.pick(&["up", "down"]), 1 + rng.below(3)),
        9 => rng.pick(&["step onto platform", "step off platform"]).to_string(),
        10 => match rng.below(4) {
            0 => format!("set step_length {} m", rng.value(0.04, 0.3, 2)),
            1 => format!("set foot_lift {} cm", rng.value(0.5, 6.0, 1)),
            2 => format!("set zmp_margin {} cm", rng.value(0.0, 3.0, 1)),
            _ => "set sole level".to_string(),
        },
        11 => rng.pick(&["gait level", "gait natural"]).to_string(),
        12 if depth == 0 => {
            let body: Vec<String> = (0..1 + rng.below(2)).map(|_| format!("    {}", statement(rng, 1))).collect();
            format!("repeat {} {{\n{}\n  }}", 1 + rng.below(3), body.join("\n"))
        }
        _ => format!("walk {} m", rng.value(0.1, 0.6, 2)),
    }
}

fn mission(rng: &mut Rng) -> String {
    // Both presets loaded for `gait level` / `gait natural` statements; the last is the default.
    let mut text = String::from("use robot thbip2\nuse gait natural\nuse gait level\nuse gait natural\n");
    let on = if map(rng, &mut text) { " on arena" } else { "" };
    let _ = writeln!(
        text,
        "mission m{on} start ({} m, {} m) facing {} deg {{",
        rng.value(0.3, SIZE - 0.3, 2),
        rng.value(0.3, SIZE - 0.3, 2),
        90 * rng.below(4)
    );
    for _ in 0..1 + rng.below(5) {
        let _ = writeln!(text, "  {}", statement(rng, 0));
    }
    text.push_str("}\n");
    text
}

/// Every error names its code, lies inside a loaded file and says something.
fn assert_located(db: &SourceDb, diagnostics: &[language::Diagnostic], text: &str) {
    for d in diagnostics.iter().filter(|d| d.severity == Severity::Error) {
        assert!(
            d.code.len() == 5 && d.code.starts_with('E') && d.code[1..].bytes().all(|b| b.is_ascii_digit()),
            "code {:?} in\n{text}",
            d.code
        );
        assert!(!d.message.trim().is_empty(), "{} without a message in\n{text}", d.code);
        let span = d.primary.span;
        let file = db.file(span.file);
        assert!(
            span.start <= span.end && span.end as usize <= file.text.len(),
            "{} span {span:?} outside {} in\n{text}",
            d.code,
            file.name
        );
    }
}

/// The outcome of one mission: whether the front end accepted it, how many missions built, and
/// the codes of the errors (front end and back end).
fn run(text: &str) -> (bool, usize, Vec<&'static str>) {
    let mut db = SourceDb::new();
    let root = db.add("random.walk", text);
    let checked = check_source(&mut db, root, &RealFs);
    assert_located(&db, &checked.diagnostics, text);
    let errors = |ds: &[language::Diagnostic]| -> Vec<&'static str> {
        ds.iter().filter(|d| d.severity == Severity::Error).map(|d| d.code).collect()
    };
    let Some(program) = checked.program else {
        let codes = errors(&checked.diagnostics);
        assert!(!codes.is_empty(), "no program and no error in\n{text}");
        return (false, 0, codes);
    };
    let mut codes = Vec::new();
    let options = CompileOptions { thbipc_version: "random".into() };
    let mut built = 0;
    for m in &program.missions {
        match compile(&db, m, &options) {
            Ok(c) => {
                let bytes = c.bundle.to_bytes();
                let back = Bundle::from_bytes(&bytes)
                    .unwrap_or_else(|e| panic!("bundle does not read back ({e:?}) for\n{text}"));
                assert_eq!(back.to_bytes(), bytes, "bundle changes on a round trip for\n{text}");
                let again = compile(&db, m, &options).unwrap_or_else(|_| panic!("second build rejected\n{text}"));
                assert!(again.bundle.to_bytes() == bytes, "two builds differ for\n{text}");
                built += 1;
            }
            Err(ds) => {
                assert!(ds.iter().any(|d| d.severity == Severity::Error), "rejected without an error:\n{text}");
                assert_located(&db, &ds, text);
                codes.extend(errors(&ds));
                if let Ok(dump) = std::env::var("RANDOM_DUMP") {
                    for d in ds.iter().filter(|d| dump.split(',').any(|c| c == d.code)) {
                        eprintln!("=== {} {}\n{text}", d.code, d.message);
                    }
                }
            }
        }
    }
    (true, built, codes)
}

/// How many missions a campaign draws (`RANDOM_MISSIONS`, else `default`) and its seed
/// (`RANDOM_SEED`).
fn campaign(default: u64) -> (u64, u64) {
    let var = |name: &str| std::env::var(name).ok().and_then(|v| v.parse().ok());
    (var("RANDOM_MISSIONS").unwrap_or(default), var("RANDOM_SEED").unwrap_or(0x7481_9c2d))
}

#[test]
fn random_missions_end_in_a_bundle_or_located_errors() {
    let (count, seed) = campaign(12);
    let mut rng = Rng(compiler::footstep::rrt::Rng::new(seed));
    let (mut accepted, mut built) = (0, 0);
    let mut codes = std::collections::BTreeMap::<&str, usize>::new();
    for i in 0..count {
        let text = mission(&mut rng);
        let outcome = catch_unwind(AssertUnwindSafe(|| run(&text)));
        match outcome {
            Ok((a, b, c)) => {
                accepted += a as usize;
                built += b;
                for code in c {
                    *codes.entry(code).or_default() += 1;
                }
            }
            Err(_) => panic!("mission {i} panicked:\n{text}"),
        }
    }
    eprintln!("{count} random missions: {accepted} passed the front end, {built} built; errors {codes:?}");
    // The draws must reach the back end, or the test says nothing about it.
    assert!(count < 8 || built > 0, "no random mission built");
}

/// Walking sideways or diagonally (side-step pairs within the lateral reach) verifies end to end;
/// alternating feet used to cross over, or hold a stance wider than the ankle roll allows (E0501).
#[test]
fn sideways_and_diagonal_walks_verify() {
    for walk in ["walk 0.16 m right", "walk 0.3 m left", "walk 1 m direction 30 deg", "walk 0.5 m direction -135 deg"] {
        let text = format!("use robot thbip2\nmission m start (2 m, 2 m) facing 0 deg {{\n  {walk}\n}}\n");
        let (accepted, built, errors) = run(&text);
        assert!(accepted && built == 1, "{walk}: {errors:?}");
    }
}

/// One navigate across a random obstacle map (the same obstacle forms as [`map`]).
fn navigation(rng: &mut Rng) -> String {
    let mut text = String::from("use robot thbip2\nuse gait natural\n");
    while !map(rng, &mut text) {}
    let _ = writeln!(
        text,
        "mission m on arena start ({} m, {} m) facing {} deg {{\n  navigate to ({} m, {} m) facing {} deg planner auto deadline 300 ms\n}}",
        rng.value(0.3, SIZE - 0.3, 2),
        rng.value(0.3, SIZE - 0.3, 2),
        90 * rng.below(4),
        rng.value(0.3, SIZE - 0.3, 2),
        rng.value(0.3, SIZE - 0.3, 2),
        rng.value(-180.0, 180.0, 0),
    );
    text
}

/// Every plan the planner returns for a `navigate` verifies: a random navigation either builds or
/// is refused by the planner (E04xx: start or goal blocked, deadline), never by the gait or the
/// verifier, which plan again around the swings they reject.
#[test]
fn random_navigations_build_or_fail_in_the_planner() {
    let (count, seed) = campaign(6);
    let mut rng = Rng(compiler::footstep::rrt::Rng::new(seed));
    let mut built = 0;
    let mut codes = std::collections::BTreeMap::<&str, usize>::new();
    for _ in 0..count {
        let text = navigation(&mut rng);
        let (accepted, b, errors) = run(&text);
        assert!(accepted, "the front end rejected {errors:?} in\n{text}");
        assert!(errors.iter().all(|c| c.starts_with("E04")), "{errors:?} in\n{text}");
        built += b;
        for code in errors {
            *codes.entry(code).or_default() += 1;
        }
    }
    eprintln!("{count} random navigations: {built} built; planner errors {codes:?}");
    assert!(count < 4 || built > 0, "no random navigation built");
}
