//! Resolution and checking: `use` loading (stdlib and local files, cycle detection), name
//! resolution with suggestions, units and dimensions, ranges, routine and `repeat` expansion, and
//! lowering to the [`ir::Program`] the compiler consumes.
//!
//! Module rules (the language's only shadowing rule): `use gait NAME`, `use map NAME` and
//! `use routines NAME` first look for a file `NAME.walk` beside the using file and, if there is none,
//! take the stdlib module `stdlib/<kind>/NAME.walk` (`gait/`, `maps/`, `routines/`). `use robot NAME`
//! never looks locally: robots come from the stdlib (`stdlib/robots/NAME/`). `use "path.walk"` is
//! always a local file, relative to the using file. All definitions of all loaded files share one
//! namespace; defining a name twice is an error. Missions are taken from the checked (root) file only.
//!
//! Code map: this file holds the entry points, the checker's state, `use` loading and the
//! lowering of a program; `values` evaluates what is written against the kind a position expects,
//! `gaits` merges presets and overrides, `maps` lowers maps and their files, `missions` checks and
//! expands statements and routine calls.

mod gaits;
mod maps;
mod missions;
mod values;

use crate::ast::{self, Item, ModuleKind, NavOpt, Side, StmtKind, UseTarget, Value, WalkDir};
use crate::diagnostic::Diagnostic;
use crate::ir::{self, Gait, Pose2};
use crate::source::{FileId, SourceDb, Span};
use crate::units::{self, Dim};
use crate::{parser, stdlib, suggest};
use missions::Expand;
use std::collections::{BTreeMap, HashSet};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Where `use` finds local files. The CLI passes [`RealFs`]; tests and the fuzzer pass in-memory ones.
pub trait FileSystem {
    fn read(&self, path: &Path) -> std::io::Result<String>;
    /// Binary files (PGM images). The default reads text.
    fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.read(path).map(String::into_bytes)
    }
}

/// The real file system.
pub struct RealFs;

impl FileSystem for RealFs {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
    fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        std::fs::read(path)
    }
}

/// The result of checking: the program if there was no error, and every diagnostic (sorted by file
/// and position, deduplicated).
#[derive(Clone, Debug)]
pub struct Checked {
    pub program: Option<ir::Program>,
    pub diagnostics: Vec<Diagnostic>,
}

/// Most statements a mission may expand to (routine calls and `repeat`s included).
pub const MAX_STATEMENTS: usize = 1_000_000;

const STDLIB_PREFIX: &str = "<stdlib>/";

/// Limits of one check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Most statements a mission may expand to (`E0209` beyond).
    pub max_statements: usize,
}

impl Default for Options {
    fn default() -> Options {
        Options { max_statements: MAX_STATEMENTS }
    }
}

/// Check the file `root` of `db` (already added), loading what it `use`s into `db`.
pub fn check_source(db: &mut SourceDb, root: FileId, fs: &dyn FileSystem) -> Checked {
    check_source_with(db, root, fs, Options::default())
}

/// [`check_source`] with explicit [`Options`] (the fuzzer uses a lower expansion limit).
pub fn check_source_with(db: &mut SourceDb, root: FileId, fs: &dyn FileSystem, options: Options) -> Checked {
    let mut c = Checker {
        options,
        db,
        fs,
        diags: Vec::new(),
        files: Vec::new(),
        loaded: BTreeMap::new(),
        gait_use_failed: false,
    };
    let program = c.run(root);
    let mut diagnostics = std::mem::take(&mut c.diags);
    let mut seen = HashSet::new();
    diagnostics.retain(|d| seen.insert((d.code, d.primary.span, d.message.clone())));
    diagnostics.sort_by_key(|d| (d.primary.span.file, d.primary.span.start, d.primary.span.end));
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Checked { program: if ok { program } else { None }, diagnostics }
}

/// Read `path` from disk and check it. A root file that cannot be read is an `Err` (exit 2 in the
/// CLI); everything after that, including unreadable `use`d files, is a diagnostic.
pub fn check_file(path: &Path) -> std::io::Result<(SourceDb, Checked)> {
    let text = std::fs::read_to_string(path)?;
    let mut db = SourceDb::new();
    let root = db.add(display_path(path), text);
    let checked = check_source(&mut db, root, &RealFs);
    Ok((db, checked))
}

/// A path as diagnostics print it: relative as given, `./` removed, `/` separators.
pub fn display_path(path: &Path) -> String {
    let s = path.to_string_lossy().replace('\\', "/");
    s.strip_prefix("./").unwrap_or(&s).to_string()
}

// ---- value kinds ----------------------------------------------------------------------------------

/// What a position in the language expects.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Quantity(Dim),
    /// A duration or a percentage of the cycle (single/double support).
    TimeOrPercent,
    Count,
    Pose,
    Point,
    Word(&'static [&'static str]),
    Switch,
}

impl Kind {
    fn describe(self) -> String {
        match self {
            Kind::Quantity(d) => d.article_name().to_string(),
            Kind::TimeOrPercent => "a duration or a percentage of the cycle".to_string(),
            Kind::Count => "a count".to_string(),
            Kind::Pose => "a pose `(x, y) facing θ`".to_string(),
            Kind::Point => "a point `(x, y)`".to_string(),
            Kind::Word(w) => format!("one of {}", quote_list(w)),
            Kind::Switch => "`on` or `off`".to_string(),
        }
    }
}

/// Routine parameter types.
const TYPES: &[(&str, Kind)] = &[
    ("length", Kind::Quantity(Dim::Length)),
    ("angle", Kind::Quantity(Dim::Angle)),
    ("duration", Kind::Quantity(Dim::Time)),
    ("time", Kind::Quantity(Dim::Time)),
    ("percent", Kind::Quantity(Dim::Percent)),
    ("speed", Kind::Quantity(Dim::Speed)),
    ("turn_rate", Kind::Quantity(Dim::TurnRate)),
    ("count", Kind::Count),
    ("pose", Kind::Pose),
    ("point", Kind::Point),
];

const SOLES: &[&str] = &["heel_toe", "level"];
const PLANNERS: &[&str] = &["astar", "rrt", "auto"];

/// Gait parameters. `speed` and `turn_rate` are derived: they set `step_length` and
/// `max_turn_per_step` from the cycle (one step per cycle).
const GAIT_PARAMS: &[(&str, Kind)] = &[
    ("step_length", Kind::Quantity(Dim::Length)),
    ("step_width", Kind::Quantity(Dim::Length)),
    ("cycle", Kind::Quantity(Dim::Time)),
    ("single_support", Kind::TimeOrPercent),
    ("double_support", Kind::TimeOrPercent),
    ("foot_lift", Kind::Quantity(Dim::Length)),
    ("sole", Kind::Word(SOLES)),
    ("zmp_margin", Kind::Quantity(Dim::Length)),
    ("max_turn_per_step", Kind::Quantity(Dim::Angle)),
    ("arm_swing", Kind::Switch),
    ("speed", Kind::Quantity(Dim::Speed)),
    ("turn_rate", Kind::Quantity(Dim::TurnRate)),
];
const DERIVED_PARAMS: &[&str] = &["speed", "turn_rate"];

const COMMANDS: &[&str] =
    &["stand", "walk", "turn", "sidestep", "climb", "step", "kick", "navigate", "repeat", "gait", "set"];
const FEATURES: &[&str] = &["box", "strip", "platform", "stairs", "polygon"];

/// An evaluated value (SI).
#[derive(Clone, Debug, PartialEq)]
enum Val {
    Num(f64),
    /// A percentage as a fraction (50 % → 0.5).
    Frac(f64),
    Count(u32),
    Pose(Pose2),
    Word(String),
    Switch(bool),
    /// A routine parameter while its body is checked without arguments.
    Sym,
}

impl Val {
    fn num(&self) -> Option<f64> {
        match self {
            Val::Num(x) | Val::Frac(x) => Some(*x),
            _ => None,
        }
    }
}

/// A routine parameter in scope: its declaration and, when expanding a call, its value.
#[derive(Clone, Debug)]
struct Binding {
    kind: Kind,
    type_name: String,
    decl: Span,
    value: Val,
}

type Env = BTreeMap<String, Binding>;

/// One routine parameter: name, kind, type name as written, declaration, default value.
type Signature = (String, Kind, String, Span, Option<Val>);

/// A range check on a gait parameter: name, predicate, message.
type GaitCheck = (&'static str, fn(f64) -> bool, &'static str);

// ---- gait state -----------------------------------------------------------------------------------

/// A gait preset with its parameter values merged along `extends`.
#[derive(Clone, Debug)]
struct Preset {
    name: String,
    span: Span,
    values: BTreeMap<&'static str, (Val, Span)>,
}

/// The gait in effect: a preset plus the overrides written since.
#[derive(Clone, Debug)]
struct GaitState {
    preset: Option<Preset>,
    overrides: Vec<(&'static str, Val, Span)>,
    current: Option<Gait>,
}

// ---- the checker ----------------------------------------------------------------------------------

struct LoadedFile {
    id: FileId,
    ast: ast::File,
}

struct Checker<'a> {
    options: Options,
    db: &'a mut SourceDb,
    fs: &'a dyn FileSystem,
    diags: Vec<Diagnostic>,
    files: Vec<LoadedFile>,
    /// Module key → file (for diamonds and cycle detection).
    loaded: BTreeMap<String, FileId>,
    /// The root's `use gait` could not be loaded (already reported; do not report the gait again).
    gait_use_failed: bool,
}

/// Definitions visible to missions (all loaded files).
#[derive(Default)]
struct Defs<'f> {
    gaits: BTreeMap<String, &'f ast::GaitDef>,
    maps: BTreeMap<String, &'f ast::MapDef>,
    routines: BTreeMap<String, &'f ast::RoutineDef>,
}

struct Lowering<'f> {
    defs: Defs<'f>,
    presets: BTreeMap<String, Option<Preset>>,
    maps: BTreeMap<String, Option<ir::MapDecl>>,
    routine_kinds: BTreeMap<String, Vec<Signature>>,
}

impl<'a> Checker<'a> {
    fn run(&mut self, root: FileId) -> Option<ir::Program> {
        let root_key = self.db.file(root).name.clone();
        self.loaded.insert(root_key.clone(), root);
        let mut stack = vec![(root_key, None)];
        self.load(root, &mut stack);

        // A mission without `use gait` walks with the stdlib's `natural`.
        let root_ast_has_missions =
            self.files.first().is_some_and(|f| f.ast.items.iter().any(|i| matches!(i, Item::Mission(_))));
        let any_gait_use = self.files.first().is_some_and(|f| {
            f.ast.items.iter().any(|i| {
                matches!(i, Item::Use(ast::UseDecl { target: UseTarget::Module { kind: ModuleKind::Gait, .. }, .. }))
            })
        });
        if root_ast_has_missions && !any_gait_use {
            let key = format!("{STDLIB_PREFIX}gait/natural.walk");
            if !self.loaded.contains_key(&key)
                && let Some(text) = stdlib::file("gait/natural.walk")
            {
                let id = self.db.add(key.clone(), text);
                self.loaded.insert(key.clone(), id);
                let mut stack = vec![(key, None)];
                self.load(id, &mut stack);
            }
        }

        let files = std::mem::take(&mut self.files);
        let program = self.lower(&files, root);
        self.files = files;
        program
    }

    /// Parse file `id` and load what it uses, depth first. `stack` holds the module keys being
    /// loaded with the `use` that led to each (for cycle reports).
    fn load(&mut self, id: FileId, stack: &mut Vec<(String, Option<Span>)>) {
        let text = self.db.file(id).text.clone();
        let parsed = parser::parse(id, &text);
        self.diags.extend(parsed.diagnostics);
        let uses: Vec<ast::UseDecl> = parsed
            .file
            .items
            .iter()
            .filter_map(|i| if let Item::Use(u) = i { Some(u.clone()) } else { None })
            .collect();
        self.files.push(LoadedFile { id, ast: parsed.file });
        for u in uses {
            self.use_decl(id, &u, stack);
        }
    }

    fn use_decl(&mut self, from: FileId, u: &ast::UseDecl, stack: &mut Vec<(String, Option<Span>)>) {
        let from_name = self.db.file(from).name.clone();
        let (key, text) = match &u.target {
            UseTarget::Module { kind: ModuleKind::Robot, name } => {
                let dir = format!("robots/{}", name.name);
                if !stdlib::has_dir(&dir) {
                    let robots = stdlib::subdirs("robots");
                    let mut d = Diagnostic::error(
                        "E0109",
                        format!("there is no robot `{}` in the stdlib", name.name),
                        name.span,
                        "unknown robot",
                    );
                    d = match suggest::closest(&name.name, robots.iter().copied()) {
                        Some(s) => d.with_help(format!("did you mean `{s}`?")),
                        None => d.with_help(format!("the stdlib has: {}", quote_list(&robots))),
                    };
                    self.diags.push(d);
                }
                return;
            }
            UseTarget::Module { kind, name } => {
                let dir = match kind {
                    ModuleKind::Gait => "gait",
                    ModuleKind::Map => "maps",
                    _ => "routines",
                };
                // A local file beside the using file shadows the stdlib module.
                let local = sibling(&from_name, &format!("{}.walk", name.name));
                let local_text = if from_name.starts_with(STDLIB_PREFIX) { None } else { self.fs.read(&local).ok() };
                match local_text {
                    Some(t) => (display_path(&local), Ok(t)),
                    None => {
                        let path = format!("{dir}/{}.walk", name.name);
                        match stdlib::file(&path) {
                            Some(t) => (format!("{STDLIB_PREFIX}{path}"), Ok(t.to_string())),
                            None => {
                                let names = stdlib::modules(dir);
                                let mut d = Diagnostic::error(
                                    "E0103",
                                    format!("there is no module `{} {}`", kind.keyword(), name.name),
                                    name.span,
                                    "not found",
                                );
                                d = match suggest::closest(&name.name, names.iter().copied()) {
                                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                                    None => d.with_help(format!(
                                        "looked for `{}` and the stdlib `{dir}/` ({})",
                                        display_path(&local),
                                        quote_list(&names)
                                    )),
                                };
                                self.diags.push(d);
                                return;
                            }
                        }
                    }
                }
            }
            UseTarget::File { path, span } => {
                if let Some(inner) = from_name.strip_prefix(STDLIB_PREFIX) {
                    let p = sibling(inner, path);
                    let p = display_path(&p);
                    match stdlib::file(&p) {
                        Some(t) => (format!("{STDLIB_PREFIX}{p}"), Ok(t.to_string())),
                        None => (format!("{STDLIB_PREFIX}{p}"), Err((*span, "not in the stdlib".to_string()))),
                    }
                } else {
                    let p = sibling(&from_name, path);
                    match self.fs.read(&p) {
                        Ok(t) => (display_path(&p), Ok(t)),
                        Err(e) => (display_path(&p), Err((*span, e.to_string()))),
                    }
                }
            }
        };
        let text = match text {
            Ok(t) => t,
            Err((span, why)) => {
                self.diags.push(
                    Diagnostic::error("E0110", format!("cannot read `{key}`: {why}"), span, "used here")
                        .with_help("paths in `use \"…\"` are relative to the file that uses them"),
                );
                return;
            }
        };
        if let Some(pos) = stack.iter().position(|(k, _)| *k == key) {
            let mut d = Diagnostic::error(
                "E0104",
                format!("`{key}` uses itself through a cycle of `use`s"),
                u.span,
                "this `use` closes the cycle",
            );
            for (k, span) in stack[pos + 1..].iter() {
                if let Some(s) = span {
                    d = d.with_related(*s, format!("`{k}` is used here"));
                }
            }
            self.diags.push(d.with_help("move the shared definitions into a module that both can use"));
            return;
        }
        if self.loaded.contains_key(&key) {
            return;
        }
        let id = self.db.add(key.clone(), text);
        self.loaded.insert(key.clone(), id);
        stack.push((key, Some(u.span)));
        self.load(id, stack);
        stack.pop();
    }

    fn lower(&mut self, files: &[LoadedFile], root: FileId) -> Option<ir::Program> {
        let mut defs = Defs::default();
        let mut mission_names: BTreeMap<String, Span> = BTreeMap::new();
        let mut missions = Vec::new();
        let mut robot: Option<(String, Span)> = None;
        for f in files {
            for item in &f.ast.items {
                match item {
                    Item::Gait(g) => self.define(&mut defs.gaits, "gait", &g.name, g),
                    Item::Map(m) => self.define(&mut defs.maps, "map", &m.name, m),
                    Item::Routine(r) => self.define(&mut defs.routines, "routine", &r.name, r),
                    Item::Mission(m) if f.id == root => {
                        if let Some(prev) = mission_names.get(&m.name.name) {
                            self.duplicate("mission", &m.name, *prev);
                        } else {
                            mission_names.insert(m.name.name.clone(), m.name.span);
                            missions.push(m);
                        }
                    }
                    Item::Mission(m) => self.diags.push(
                        Diagnostic::error(
                            "E0108",
                            format!("mission `{}` is in a used module", m.name.name),
                            m.name.span,
                            "missions are only taken from the checked file",
                        )
                        .with_help("move the mission into the file you check, or check this file itself"),
                    ),
                    Item::Use(ast::UseDecl { target: UseTarget::Module { kind: ModuleKind::Robot, name }, span })
                        if f.id == root =>
                    {
                        match &robot {
                            Some((prev, prev_span)) if *prev != name.name => self.diags.push(
                                Diagnostic::error(
                                    "E0113",
                                    format!("a second robot `{}` is used", name.name),
                                    name.span,
                                    "second robot",
                                )
                                .with_related(*prev_span, format!("the mission already uses `{prev}` here"))
                                .with_help("a file drives one robot; remove one of the `use robot` lines"),
                            ),
                            Some(_) => {}
                            None => robot = Some((name.name.clone(), name.span.cover(*span))),
                        }
                    }
                    Item::Use(_) => {}
                }
            }
        }
        // The gait named by the root's last `use gait`, else `natural`.
        let default_gait = files
            .first()
            .and_then(|f| {
                f.ast.items.iter().rev().find_map(|i| match i {
                    Item::Use(ast::UseDecl { target: UseTarget::Module { kind: ModuleKind::Gait, name }, .. }) => {
                        Some(name.clone())
                    }
                    _ => None,
                })
            })
            .filter(|n| {
                let ok = defs.gaits.contains_key(&n.name) || !self.module_missing(n.span);
                self.gait_use_failed |= !ok;
                ok
            });

        // `use gait X` / `use map X` must bring a definition of X.
        for f in files {
            for item in &f.ast.items {
                if let Item::Use(ast::UseDecl { target: UseTarget::Module { kind, name }, .. }) = item {
                    let defined = match kind {
                        ModuleKind::Gait => defs.gaits.contains_key(&name.name),
                        ModuleKind::Map => defs.maps.contains_key(&name.name),
                        _ => true,
                    };
                    if !defined && !self.module_missing(name.span) {
                        self.diags.push(
                            Diagnostic::error(
                                "E0106",
                                format!(
                                    "module `{} {}` does not define {} `{}`",
                                    kind.keyword(),
                                    name.name,
                                    kind.keyword(),
                                    name.name
                                ),
                                name.span,
                                "used here",
                            )
                            .with_help(format!(
                                "the module should contain `{} {} …`",
                                kind.keyword(),
                                name.name
                            )),
                        );
                    }
                }
            }
        }

        let mut low =
            Lowering { defs, presets: BTreeMap::new(), maps: BTreeMap::new(), routine_kinds: BTreeMap::new() };
        // Presets, maps and routine bodies are checked even when no mission uses them.
        let gait_names: Vec<String> = low.defs.gaits.keys().cloned().collect();
        for g in gait_names {
            self.preset(&mut low, &g, &mut Vec::new());
        }
        let map_names: Vec<String> = low.defs.maps.keys().cloned().collect();
        for m in map_names {
            self.map(&mut low, &m);
        }
        let routine_names: Vec<String> = low.defs.routines.keys().cloned().collect();
        for r in &routine_names {
            self.routine_signature(&mut low, r);
        }
        for r in &routine_names {
            let Some(def) = low.defs.routines.get(r).copied() else { continue };
            let env = self.symbolic_env(&low, r);
            let mut state = GaitState { preset: None, overrides: Vec::new(), current: None };
            let mut ctx =
                Expand { out: None, trace: Vec::new(), calls: vec![r.clone()], has_map: None, overflow: false };
            self.block(&mut low, &def.body, &env, &mut state, &mut ctx);
        }

        let mut out = ir::Program::default();
        for m in missions {
            let robot = robot.clone().unwrap_or_else(|| ("thbip2".to_string(), m.name.span));
            if let Some(mission) = self.mission(&mut low, m, robot, default_gait.as_ref()) {
                out.missions.push(mission);
            }
        }
        Some(out)
    }

    /// Whether a module-not-found error was already reported at this `use` name.
    fn module_missing(&self, span: Span) -> bool {
        self.diags.iter().any(|d| matches!(d.code, "E0103" | "E0110") && d.primary.span == span)
    }

    fn define<'f, T>(&mut self, table: &mut BTreeMap<String, &'f T>, what: &str, name: &ast::Ident, def: &'f T)
    where
        T: HasName,
    {
        if let Some(prev) = table.get(&name.name) {
            let prev_span = prev.name_span();
            // Point at the user's file rather than the stdlib when one of the two is there.
            let in_stdlib = |s: Span| self.db.file(s.file).name.starts_with(STDLIB_PREFIX);
            if in_stdlib(name.span) && !in_stdlib(prev_span) {
                let prev_ident = ast::Ident { name: name.name.clone(), span: prev_span };
                self.duplicate(what, &prev_ident, name.span);
            } else {
                self.duplicate(what, name, prev_span);
            }
        } else {
            table.insert(name.name.clone(), def);
        }
    }

    fn duplicate(&mut self, what: &str, name: &ast::Ident, prev: Span) {
        self.diags.push(
            Diagnostic::error(
                "E0105",
                format!("{what} `{}` is defined twice", name.name),
                name.span,
                "defined again here",
            )
            .with_related(prev, "first defined here")
            .with_help("rename one of the two, or remove one"),
        );
    }
}

trait HasName {
    fn name_span(&self) -> Span;
}
impl HasName for ast::GaitDef {
    fn name_span(&self) -> Span {
        self.name.span
    }
}
impl HasName for ast::MapDef {
    fn name_span(&self) -> Span {
        self.name.span
    }
}
impl HasName for ast::RoutineDef {
    fn name_span(&self) -> Span {
        self.name.span
    }
}

fn quote_list(items: &[&str]) -> String {
    let q: Vec<String> = items.iter().map(|s| format!("`{s}`")).collect();
    match q.len() {
        0 => "nothing".to_string(),
        1 => q[0].clone(),
        n => format!("{} and {}", q[..n - 1].join(", "), q[n - 1]),
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// A number for messages: up to 6 decimals, trailing zeros removed.
pub(crate) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_string() } else { s.to_string() }
}

/// `rel` relative to the folder of the file named `from`.
fn sibling(from: &str, rel: &str) -> PathBuf {
    let from = from.strip_prefix(STDLIB_PREFIX).unwrap_or(from);
    let dir = Path::new(from).parent().unwrap_or(Path::new(""));
    let joined = dir.join(rel);
    // Drop `.` components so names stay tidy.
    joined.components().filter(|c| !matches!(c, std::path::Component::CurDir)).collect()
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
#[cfg(test)]
mod tests;
