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

use crate::ast::{self, Item, ModuleKind, NavOpt, Side, StmtKind, UseTarget, Value, WalkDir};
use crate::diagnostic::Diagnostic;
use crate::ir::{self, Gait, Pose2};
use crate::source::{FileId, SourceDb, Span};
use crate::units::{self, Dim};
use crate::{parser, stdlib, suggest};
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

    // ---- lowering -----------------------------------------------------------------------------------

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

    // ---- values -------------------------------------------------------------------------------------

    // The error path carries a whole diagnostic; it is not hot, so it is not boxed.
    #[allow(clippy::result_large_err)]
    fn eval(&self, v: &Value, want: Kind, env: &Env) -> Result<Val, Diagnostic> {
        match v {
            Value::Name(id) => {
                if let Some(b) = env.get(&id.name) {
                    // A parameter of an unknown type (already reported) fits anywhere.
                    if b.kind == Kind::Word(&[]) {
                        return Ok(Val::Sym);
                    }
                    let ok = b.kind == want
                        || (want == Kind::TimeOrPercent
                            && matches!(b.kind, Kind::Quantity(Dim::Time) | Kind::Quantity(Dim::Percent)))
                        || (want == Kind::Point && b.kind == Kind::Pose);
                    if !ok {
                        return Err(Diagnostic::error(
                            "E0202",
                            format!("expected {}, found the {} parameter `{}`", want.describe(), b.type_name, id.name),
                            id.span,
                            format!("this is a `{}`", b.type_name),
                        )
                        .with_related(b.decl, "parameter declared here"));
                    }
                    return Ok(b.value.clone());
                }
                if let Kind::Word(words) = want {
                    if words.contains(&id.name.as_str()) {
                        return Ok(Val::Word(id.name.clone()));
                    }
                    let mut d = Diagnostic::error(
                        "E0207",
                        format!("`{}` is not {}", id.name, want.describe()),
                        id.span,
                        "not a valid choice",
                    );
                    if let Some(s) = suggest::closest(&id.name, words.iter().copied()) {
                        d = d.with_help(format!("did you mean `{s}`?"));
                    }
                    return Err(d);
                }
                let mut d = Diagnostic::error("E0106", format!("unknown name `{}`", id.name), id.span, "not defined");
                d = match suggest::closest(&id.name, env.keys().map(String::as_str)) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!("expected {} here", want.describe())),
                };
                Err(d)
            }
            Value::Quantity { number, text, unit, span } => {
                self.eval_quantity(*number, text, unit.as_ref(), *span, want)
            }
            Value::Pose { x, y, facing, span } => {
                if !matches!(want, Kind::Pose | Kind::Point) {
                    return Err(mismatch(want, "a pose", *span));
                }
                let xv = self.eval(x, Kind::Quantity(Dim::Length), env)?;
                let yv = self.eval(y, Kind::Quantity(Dim::Length), env)?;
                let yaw = match facing {
                    Some(f) if want == Kind::Point => {
                        return Err(Diagnostic::error("E0202", "a point has no facing", f.span(), "remove this")
                            .with_help("write just `(x, y)` here"));
                    }
                    Some(f) => self.eval(f, Kind::Quantity(Dim::Angle), env)?,
                    None => Val::Num(0.0),
                };
                match (xv, yv, yaw) {
                    (Val::Num(x), Val::Num(y), Val::Num(yaw)) => Ok(Val::Pose(Pose2 { x, y, yaw })),
                    _ => Ok(Val::Sym),
                }
            }
            Value::Str { span, .. } => Err(mismatch(want, "a string", *span)),
            Value::Switch { on, span } => {
                if want == Kind::Switch {
                    Ok(Val::Switch(*on))
                } else {
                    Err(mismatch(want, "a switch", *span))
                }
            }
        }
    }

    #[allow(clippy::result_large_err)]
    fn eval_quantity(
        &self,
        number: f64,
        text: &str,
        unit: Option<&ast::Ident>,
        span: Span,
        want: Kind,
    ) -> Result<Val, Diagnostic> {
        if !number.is_finite() {
            return Err(Diagnostic::error("E0204", format!("the number `{text}` is too large"), span, "out of range"));
        }
        let dims: &[Dim] = match want {
            Kind::Quantity(d) => one_dim(d),
            Kind::TimeOrPercent => &[Dim::Time, Dim::Percent],
            Kind::Count => {
                if let Some(u) = unit {
                    return Err(Diagnostic::error(
                        "E0206",
                        format!("a count has no unit, found `{}`", u.name),
                        u.span,
                        "remove the unit",
                    )
                    .with_help(format!("write `{text}`")));
                }
                if number < 0.0 || number.fract() != 0.0 || number > u32::MAX as f64 {
                    return Err(Diagnostic::error(
                        "E0206",
                        format!("`{text}` is not a whole count"),
                        span,
                        "expected 0, 1, 2, …",
                    ));
                }
                return Ok(Val::Count(number as u32));
            }
            Kind::Word(_) | Kind::Switch | Kind::Pose | Kind::Point => {
                return Err(mismatch(want, "a number", span));
            }
        };
        let Some(u) = unit else {
            let d = dims[0];
            return Err(Diagnostic::error(
                "E0201",
                format!("this number needs a unit: expected {}", want.describe()),
                span,
                "bare number",
            )
            .with_help(format!("did you mean `{text} {}`?", d.default_unit())));
        };
        let Some((dim, factor)) = units::lookup(&u.name) else {
            let mut d = Diagnostic::error("E0203", format!("unknown unit `{}`", u.name), u.span, "unknown unit");
            d = match units::suggest(&u.name) {
                Some(s) => d.with_help(format!("did you mean `{text} {s}`?")),
                None => d.with_help("units are m, cm, mm, deg, rad, s, ms, %, m/s, cm/s, deg/s and rad/s"),
            };
            return Err(d);
        };
        if !dims.contains(&dim) {
            return Err(Diagnostic::error(
                "E0202",
                format!("expected {}, found {} `{text} {}`", want.describe(), dim.article_name(), u.name),
                span,
                format!("this is {}", dim.article_name()),
            )
            .with_help(format!("write {} such as `{text} {}`", want.describe(), dims[0].default_unit())));
        }
        let si = number * factor;
        Ok(if dim == Dim::Percent { Val::Frac(si) } else { Val::Num(si) })
    }

    /// Evaluate, report on error, and return `None` when it failed.
    fn value(&mut self, v: &Value, want: Kind, env: &Env) -> Option<Val> {
        match self.eval(v, want, env) {
            Ok(x) => Some(x),
            Err(d) => {
                self.diags.push(d);
                None
            }
        }
    }

    /// Range check (skipped for symbolic values): `ok(x)` must hold.
    fn range(&mut self, val: &Val, span: Span, ok: impl Fn(f64) -> bool, what: &str) -> bool {
        self.range_lazy(val, span, ok, || what.to_string())
    }

    /// [`Self::range`] with the message built only when the value is out of range (hot paths).
    fn range_lazy(&mut self, val: &Val, span: Span, ok: impl Fn(f64) -> bool, what: impl FnOnce() -> String) -> bool {
        let Some(x) = val.num() else { return true };
        if ok(x) {
            return true;
        }
        let what = what();
        let snippet = self.db.snippet(span).to_string();
        self.diags.push(Diagnostic::error("E0204", format!("{what}, found `{snippet}`"), span, "out of range"));
        false
    }

    // ---- gaits --------------------------------------------------------------------------------------

    fn preset(&mut self, low: &mut Lowering<'_>, name: &str, chain: &mut Vec<String>) -> Option<Preset> {
        if let Some(p) = low.presets.get(name) {
            return p.clone();
        }
        let def = *low.defs.gaits.get(name)?;
        if chain.iter().any(|c| c == name) {
            self.diags.push(
                Diagnostic::error("E0111", format!("gait `{name}` extends itself"), def.name.span, "part of a cycle")
                    .with_help("a gait may extend another gait, but not one that extends it back"),
            );
            low.presets.insert(name.to_string(), None);
            return None;
        }
        chain.push(name.to_string());
        let mut values = BTreeMap::new();
        let mut ok = true;
        if let Some(base) = &def.extends {
            match self.preset(low, &base.name, chain) {
                Some(p) => values = p.values,
                None => {
                    ok = false;
                    if !low.defs.gaits.contains_key(&base.name) {
                        let mut d = Diagnostic::error(
                            "E0106",
                            format!("unknown gait `{}`", base.name),
                            base.span,
                            "not defined",
                        );
                        if let Some(s) = suggest::closest(&base.name, low.defs.gaits.keys().map(String::as_str)) {
                            d = d.with_help(format!("did you mean `{s}`?"));
                        }
                        self.diags.push(d);
                    }
                }
            }
        }
        chain.pop();
        let mut own: BTreeMap<&'static str, Span> = BTreeMap::new();
        for p in &def.params {
            let Some((key, kind)) = self.gait_param(&p.name) else {
                ok = false;
                continue;
            };
            if let Some(prev) = own.get(key) {
                self.duplicate("gait parameter", &p.name, *prev);
                continue;
            }
            own.insert(key, p.name.span);
            match self.value(&p.value, kind, &Env::new()) {
                Some(v) => {
                    values.insert(key, (v, p.value.span()));
                }
                None => ok = false,
            }
        }
        let mut preset = Preset { name: name.to_string(), span: def.name.span, values };
        apply_derived(&mut preset.values);
        if ok && def.extends.is_none() {
            let missing: Vec<&str> = GAIT_PARAMS
                .iter()
                .map(|(n, _)| *n)
                .filter(|n| !DERIVED_PARAMS.contains(n) && !preset.values.contains_key(n))
                .collect();
            if !missing.is_empty() {
                self.diags.push(
                    Diagnostic::error(
                        "E0107",
                        format!("gait `{name}` does not set {}", quote_list(&missing)),
                        def.name.span,
                        "incomplete gait",
                    )
                    .with_help(
                        "a gait without `extends` must set every parameter; or write `gait NAME extends natural { … }`",
                    ),
                );
                ok = false;
            }
        }
        if ok {
            ok = self.build_gait(&preset, &[]).is_some();
        }
        let result = if ok { Some(preset) } else { None };
        low.presets.insert(name.to_string(), result.clone());
        result
    }

    fn gait_param(&mut self, name: &ast::Ident) -> Option<(&'static str, Kind)> {
        if let Some((n, k)) = GAIT_PARAMS.iter().find(|(n, _)| *n == name.name) {
            return Some((n, *k));
        }
        let mut d = Diagnostic::error(
            "E0102",
            format!("unknown gait parameter `{}`", name.name),
            name.span,
            "unknown parameter",
        );
        d = match suggest::closest(&name.name, GAIT_PARAMS.iter().map(|(n, _)| *n)) {
            Some(s) => d.with_help(format!("did you mean `{s}`?")),
            None => d.with_help(format!(
                "gait parameters are {}",
                quote_list(&GAIT_PARAMS.iter().map(|(n, _)| *n).collect::<Vec<_>>())
            )),
        };
        self.diags.push(d);
        None
    }

    /// The gait of a preset with overrides, range-checked. `None` (with diagnostics) if invalid.
    fn build_gait(&mut self, preset: &Preset, overrides: &[(&'static str, Val, Span)]) -> Option<Gait> {
        let mut values = preset.values.clone();
        let mut last_span = preset.span;
        for (k, v, s) in overrides {
            values.insert(k, (v.clone(), *s));
            last_span = *s;
        }
        if overrides.iter().any(|(k, _, _)| DERIVED_PARAMS.contains(k)) {
            apply_derived(&mut values);
        }
        if values.values().any(|(v, _)| *v == Val::Sym) {
            return None;
        }
        let num = |k: &str| values.get(k).and_then(|(v, _)| v.num()).unwrap_or(f64::NAN);
        let span_of = |k: &str| values.get(k).map_or(preset.span, |(_, s)| *s);
        let mut ok = true;
        let checks: [GaitCheck; 7] = [
            ("step_length", |x| x > 0.0 && x <= 1.0, "the step length must be more than 0 m and at most 1 m"),
            ("step_width", |x| x > 0.0 && x <= 1.0, "the step width must be more than 0 m and at most 1 m"),
            ("cycle", |x| x > 0.0 && x <= 60.0, "the cycle must be more than 0 s and at most 60 s"),
            ("foot_lift", |x| (0.0..=0.5).contains(&x), "the foot lift must be between 0 m and 0.5 m"),
            ("zmp_margin", |x| (0.0..=0.2).contains(&x), "the ZMP margin must be between 0 m and 0.2 m"),
            (
                "max_turn_per_step",
                |x| x > 0.0 && x <= PI / 2.0,
                "the turn per step must be more than 0 deg and at most 90 deg",
            ),
            ("cycle", |x| x.is_finite(), "the cycle must be finite"),
        ];
        for (k, f, what) in checks {
            let v = Val::Num(num(k));
            ok &= self.range(&v, span_of(k), f, what);
        }
        let cycle = num("cycle");
        let support = |k: &str, this: &mut Self| -> Option<f64> {
            let (v, s) = values.get(k)?;
            match v {
                Val::Frac(f) => {
                    if this.range_lazy(
                        v,
                        *s,
                        |x| x > 0.0 && x < 1.0,
                        || format!("{} must be more than 0 % and less than 100 % of the cycle", k.replace('_', " ")),
                    ) {
                        Some(f * cycle)
                    } else {
                        None
                    }
                }
                Val::Num(t) => {
                    if this.range_lazy(
                        v,
                        *s,
                        |x| x > 0.0,
                        || format!("{} must be longer than 0 s", k.replace('_', " ")),
                    ) {
                        Some(*t)
                    } else {
                        None
                    }
                }
                _ => None,
            }
        };
        let single = support("single_support", self);
        let double = support("double_support", self);
        let (Some(single), Some(double)) = (single, double) else { return None };
        if !ok {
            return None;
        }
        if (single + double - cycle).abs() > 1e-6 {
            let (ss, ds, cs) = (span_of("single_support"), span_of("double_support"), span_of("cycle"));
            // Label the most recently written of the three as the primary.
            let mut spans = [(ss, "single support"), (ds, "double support"), (cs, "cycle")];
            // The most recent override is the primary; else the last written in the preset.
            let rank = |s: Span| overrides.iter().rposition(|(_, _, o)| *o == s).map_or(0, |i| i + 1);
            spans.sort_by_key(|(s, _)| (rank(*s), s.file, s.start));
            let (primary, pname) = spans[2];
            let mut d = Diagnostic::error(
                "E0205",
                format!(
                    "single support {} s + double support {} s is {} s, but the cycle is {} s",
                    fmt_num(single),
                    fmt_num(double),
                    fmt_num(single + double),
                    fmt_num(cycle)
                ),
                primary,
                format!("{pname} set here"),
            );
            for (s, n) in &spans[..2] {
                d = d.with_related(*s, format!("{n} set here"));
            }
            let fix = (cycle - single).max(0.0);
            self.diags.push(d.with_help(format!(
                "one cycle is one single plus one double support; with this cycle and single support, double support would be {} s",
                fmt_num(fix)
            )));
            return None;
        }
        let word = |k: &str| match values.get(k) {
            Some((Val::Word(w), _)) => w.clone(),
            _ => String::new(),
        };
        let sole_mode = if word("sole") == "level" { ir::SoleMode::Level } else { ir::SoleMode::HeelToe };
        let arm_swing = matches!(values.get("arm_swing"), Some((Val::Switch(true), _)));
        Some(Gait {
            preset: preset.name.clone(),
            step_length: num("step_length"),
            step_width: num("step_width"),
            cycle,
            single_support: single,
            double_support: double,
            foot_lift: num("foot_lift"),
            sole_mode,
            zmp_margin: num("zmp_margin"),
            max_turn_per_step: num("max_turn_per_step"),
            arm_swing,
            span: last_span,
        })
    }

    /// Parse a parameter list (`set`, `with`) into overrides.
    fn overrides(&mut self, params: &[ast::Param], env: &Env) -> Vec<(&'static str, Val, Span)> {
        let mut out: Vec<(&'static str, Val, Span)> = Vec::new();
        let mut seen: BTreeMap<&'static str, Span> = BTreeMap::new();
        for p in params {
            let Some((key, kind)) = self.gait_param(&p.name) else { continue };
            if let Some(prev) = seen.get(key) {
                self.duplicate("gait parameter", &p.name, *prev);
                continue;
            }
            seen.insert(key, p.name.span);
            if let Some(v) = self.value(&p.value, kind, env) {
                out.push((key, v, p.value.span()));
            }
        }
        out
    }

    fn set_gait(&mut self, state: &mut GaitState) {
        state.current = match &state.preset {
            Some(p) => self.build_gait(p, &state.overrides),
            None => None,
        };
    }

    // ---- maps ---------------------------------------------------------------------------------------

    fn map(&mut self, low: &mut Lowering<'_>, name: &str) -> Option<ir::MapDecl> {
        if let Some(m) = low.maps.get(name) {
            return m.clone();
        }
        let def = *low.defs.maps.get(name)?;
        let decl = self.map_decl(def);
        low.maps.insert(name.to_string(), decl.clone());
        decl
    }

    fn map_decl(&mut self, def: &ast::MapDef) -> Option<ir::MapDecl> {
        let env = Env::new();
        let len = Kind::Quantity(Dim::Length);
        let mut ok = true;
        let mut origin = [0.0, 0.0];
        if let Some(o) = &def.origin {
            match self.value(o, Kind::Point, &env) {
                Some(Val::Pose(p)) => origin = [p.x, p.y],
                _ => ok = false,
            }
        }
        let (size, resolution, file) = match &def.source {
            ast::MapSource::Size { x, y, resolution } => {
                let xs = self.value(x, len, &env);
                let ys = self.value(y, len, &env);
                let rs = self.value(resolution, len, &env);
                let (Some(xs), Some(ys), Some(rs)) = (xs, ys, rs) else { return None };
                let pos = |x: f64| x > 0.0 && x <= 1000.0;
                ok &= self.range(&xs, x.span(), pos, "a map side must be more than 0 m and at most 1000 m");
                ok &= self.range(&ys, y.span(), pos, "a map side must be more than 0 m and at most 1000 m");
                ok &= self.range(&rs, resolution.span(), |r| r >= 0.001, "the resolution must be at least 1 mm");
                let (xs, ys, rs) = (xs.num()?, ys.num()?, rs.num()?);
                if ok && ((xs / rs).ceil() * (ys / rs).ceil() > 1e8) {
                    self.diags.push(
                        Diagnostic::error(
                            "E0204",
                            "the map has more than 100 million cells",
                            resolution.span(),
                            "too fine",
                        )
                        .with_help("use a coarser resolution (the paper's maps are 5 m × 5 m at 1 cm)"),
                    );
                    ok = false;
                }
                ([xs, ys], rs, None)
            }
            ast::MapSource::File { yaml, heights, max_height, span } => {
                let Value::Str { text: yaml_rel, span: yspan } = yaml else { return None };
                let max_h = match max_height {
                    Some(v) => {
                        let x = self.value(v, len, &env)?;
                        ok &= self.range(
                            &x,
                            v.span(),
                            |h| h > 0.0 && h <= 10.0,
                            "the height must be more than 0 m and at most 10 m",
                        );
                        x.num()?
                    }
                    None => 1.0,
                };
                let file_name = self.db.file(def.name.span.file).name.clone();
                let yaml_path = sibling(&file_name, yaml_rel);
                let info = self.read_map_yaml(&yaml_path, *yspan)?;
                if origin == [0.0, 0.0] && def.origin.is_none() {
                    origin = info.origin;
                }
                let heights_path = match heights {
                    Some(Value::Str { text, span: hspan }) => {
                        let p = sibling(&file_name, text);
                        match self.fs.read_bytes(&p).map_err(|e| e.to_string()).and_then(|b| pgm_size(&b)) {
                            Ok(dims) if dims == info.pixels => {}
                            Ok(dims) => {
                                self.diags.push(Diagnostic::error(
                                    "E0112",
                                    format!(
                                        "the height layer is {}×{} pixels but the map is {}×{}",
                                        dims.0, dims.1, info.pixels.0, info.pixels.1
                                    ),
                                    *hspan,
                                    "size differs from the map",
                                ));
                                ok = false;
                            }
                            Err(e) => {
                                self.diags.push(Diagnostic::error(
                                    "E0112",
                                    format!("cannot read the height layer `{}`: {e}", display_path(&p)),
                                    *hspan,
                                    "height layer",
                                ));
                                ok = false;
                            }
                        }
                        Some(absolute(&p))
                    }
                    _ => None,
                };
                let size = [info.pixels.0 as f64 * info.resolution, info.pixels.1 as f64 * info.resolution];
                let file =
                    ir::MapFile { yaml: absolute(&yaml_path), heights: heights_path, max_height: max_h, span: *span };
                (size, info.resolution, Some(file))
            }
        };
        let mut features = Vec::new();
        for f in &def.features {
            match self.feature(f, origin, size) {
                Some(x) => features.push(x),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        Some(ir::MapDecl { name: def.name.name.clone(), size, resolution, origin, features, file, span: def.name.span })
    }

    fn read_map_yaml(&mut self, path: &Path, span: Span) -> Option<MapInfo> {
        let shown = display_path(path);
        let text = match self.fs.read(path) {
            Ok(t) => t,
            Err(e) => {
                self.diags.push(
                    Diagnostic::error("E0110", format!("cannot read `{shown}`: {e}"), span, "map file")
                        .with_help("the path is relative to the file that names it"),
                );
                return None;
            }
        };
        let info = parse_map_yaml(&text).and_then(|(image, resolution, origin)| {
            let img = path.parent().unwrap_or(Path::new("")).join(&image);
            let bytes =
                self.fs.read_bytes(&img).map_err(|e| format!("cannot read image `{}`: {e}", display_path(&img)))?;
            let pixels = pgm_size(&bytes).map_err(|e| format!("image `{}`: {e}", display_path(&img)))?;
            Ok(MapInfo { resolution, origin, pixels })
        });
        match info {
            Ok(i) => Some(i),
            Err(e) => {
                self.diags.push(
                    Diagnostic::error(
                        "E0112",
                        format!("`{shown}` is not a usable map_server map: {e}"),
                        span,
                        "map file",
                    )
                    .with_help(
                        "a map_server YAML names `image`, `resolution` and `origin: [x, y, yaw]`; the image is a PGM",
                    ),
                );
                None
            }
        }
    }

    fn feature(&mut self, f: &ast::FeatureDef, origin: [f64; 2], size: [f64; 2]) -> Option<ir::Feature> {
        let env = Env::new();
        let kind = f.kind.name.as_str();
        let props: &[(&str, Kind, bool)] = match kind {
            "box" | "strip" | "platform" => &[
                ("at", Kind::Point, true),
                ("size", Kind::Point, true),
                ("height", Kind::Quantity(Dim::Length), true),
                ("yaw", Kind::Quantity(Dim::Angle), false),
            ],
            "stairs" => &[
                ("at", Kind::Point, true),
                ("facing", Kind::Quantity(Dim::Angle), true),
                ("steps", Kind::Count, true),
                ("rise", Kind::Quantity(Dim::Length), true),
                ("tread", Kind::Quantity(Dim::Length), true),
                ("width", Kind::Quantity(Dim::Length), false),
            ],
            "polygon" => &[("height", Kind::Quantity(Dim::Length), true)],
            _ => {
                let mut d =
                    Diagnostic::error("E0101", format!("unknown map feature `{kind}`"), f.kind.span, "not a feature");
                d = match suggest::closest(kind, FEATURES.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!("map features are {}", quote_list(FEATURES))),
                };
                self.diags.push(d);
                return None;
            }
        };
        let mut vals: BTreeMap<&str, (Val, Span)> = BTreeMap::new();
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        let mut ok = true;
        for p in &f.props {
            let Some((key, pk, _)) = props.iter().find(|(n, _, _)| *n == p.key.name) else {
                let names: Vec<&str> = props.iter().map(|(n, _, _)| *n).collect();
                let mut d = Diagnostic::error(
                    "E0102",
                    format!("a {kind} has no property `{}`", p.key.name),
                    p.key.span,
                    "unknown property",
                );
                d = d.with_help(format!("a {kind} takes {}", quote_list(&names)));
                self.diags.push(d);
                ok = false;
                continue;
            };
            if let Some(prev) = seen.get(key) {
                self.duplicate("property", &p.key, *prev);
                ok = false;
                continue;
            }
            seen.insert(key, p.key.span);
            match self.value(&p.value, *pk, &env) {
                Some(v) => {
                    vals.insert(key, (v, p.value.span()));
                }
                None => ok = false,
            }
        }
        let mut points = Vec::new();
        if kind == "polygon" {
            for v in &f.points {
                match self.value(v, Kind::Point, &env) {
                    Some(Val::Pose(p)) => points.push(([p.x, p.y], v.span())),
                    _ => ok = false,
                }
            }
        } else if let Some(v) = f.points.first() {
            self.diags.push(
                Diagnostic::error(
                    "E0102",
                    format!("a {kind} takes named properties only"),
                    v.span(),
                    "value without a property name",
                )
                .with_help(format!("write `{kind} at (x, y) …`")),
            );
            ok = false;
        }
        if !ok {
            return None;
        }
        let missing: Vec<&str> =
            props.iter().filter(|(n, _, req)| *req && !vals.contains_key(n)).map(|(n, _, _)| *n).collect();
        if !missing.is_empty() {
            self.diags.push(
                Diagnostic::error(
                    "E0107",
                    format!("this {kind} needs {}", quote_list(&missing)),
                    f.kind.span,
                    "incomplete feature",
                )
                .with_help(format!(
                    "add {}",
                    missing.iter().map(|m| format!("`{m} …`")).collect::<Vec<_>>().join(", ")
                )),
            );
            return None;
        }
        let num = |k: &str| vals.get(k).and_then(|(v, _)| v.num()).unwrap_or(0.0);
        let pt = |k: &str| match vals.get(k) {
            Some((Val::Pose(p), s)) => ([p.x, p.y], *s),
            _ => ([0.0, 0.0], f.span),
        };
        let inside = |p: [f64; 2]| {
            p[0] >= origin[0] - 1e-9
                && p[1] >= origin[1] - 1e-9
                && p[0] <= origin[0] + size[0] + 1e-9
                && p[1] <= origin[1] + size[1] + 1e-9
        };
        let outside = |this: &mut Self, p: [f64; 2], s: Span| {
            if !inside(p) {
                this.diags.push(
                    Diagnostic::error(
                        "E0208",
                        format!("({} m, {} m) is outside the map", fmt_num(p[0]), fmt_num(p[1])),
                        s,
                        "outside the map",
                    )
                    .with_help(format!(
                        "the map covers x {} m … {} m and y {} m … {} m",
                        fmt_num(origin[0]),
                        fmt_num(origin[0] + size[0]),
                        fmt_num(origin[1]),
                        fmt_num(origin[1] + size[1])
                    )),
                );
                false
            } else {
                true
            }
        };
        let height_ok = |this: &mut Self| -> bool {
            match vals.get("height") {
                Some((v, s)) => {
                    this.range(v, *s, |h| h > 0.0 && h <= 10.0, "a height must be more than 0 m and at most 10 m")
                }
                None => true,
            }
        };
        let kind_ir = match kind {
            "stairs" => {
                let (at, at_span) = pt("at");
                let mut good = outside(self, at, at_span);
                for k in ["rise", "tread", "width"] {
                    if let Some((v, s)) = vals.get(k) {
                        good &= self.range(v, *s, |x| x > 0.0 && x <= 10.0, &format!("the {k} must be more than 0 m"));
                    }
                }
                let steps = match vals.get("steps") {
                    Some((Val::Count(n), s)) => {
                        if *n == 0 || *n > 1000 {
                            self.diags.push(Diagnostic::error(
                                "E0204",
                                "a flight has 1 to 1000 steps",
                                *s,
                                "out of range",
                            ));
                            good = false;
                        }
                        *n
                    }
                    _ => 1,
                };
                if !good {
                    return None;
                }
                let width = vals.get("width").and_then(|(v, _)| v.num()).unwrap_or(0.6);
                ir::FeatureKind::Stairs {
                    at,
                    facing: num("facing"),
                    steps,
                    rise: num("rise"),
                    tread: num("tread"),
                    width,
                }
            }
            "polygon" => {
                if !height_ok(self) {
                    return None;
                }
                if points.len() < 3 {
                    self.diags.push(
                        Diagnostic::error(
                            "E0107",
                            format!("a polygon needs at least 3 points, found {}", points.len()),
                            f.kind.span,
                            "too few points",
                        )
                        .with_help("write `polygon (x1, y1) (x2, y2) (x3, y3) height …`"),
                    );
                    return None;
                }
                let mut good = true;
                for (p, s) in &points {
                    good &= outside(self, *p, *s);
                }
                if !good {
                    return None;
                }
                let mut pts: Vec<[f64; 2]> = points.iter().map(|(p, _)| *p).collect();
                let area2: f64 = (0..pts.len())
                    .map(|i| {
                        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                        a[0] * b[1] - b[0] * a[1]
                    })
                    .sum();
                if area2.abs() < 1e-12 {
                    self.diags.push(Diagnostic::error(
                        "E0204",
                        "the polygon has no area",
                        f.span,
                        "degenerate polygon",
                    ));
                    return None;
                }
                if area2 < 0.0 {
                    pts.reverse();
                }
                ir::FeatureKind::Polygon { points: pts, height: num("height") }
            }
            _ => {
                let (at, at_span) = pt("at");
                let (sz, sz_span) = pt("size");
                let mut good = outside(self, at, at_span) & height_ok(self);
                if sz[0] <= 0.0 || sz[1] <= 0.0 {
                    self.diags.push(Diagnostic::error(
                        "E0204",
                        "a size must be more than 0 m on both sides",
                        sz_span,
                        "out of range",
                    ));
                    good = false;
                }
                if !good {
                    return None;
                }
                let yaw = num("yaw");
                let height = num("height");
                match kind {
                    "box" => ir::FeatureKind::Box { center: at, size: sz, yaw, height },
                    "strip" => ir::FeatureKind::Strip { center: at, size: sz, yaw, height },
                    _ => ir::FeatureKind::Platform { center: at, size: sz, yaw, height },
                }
            }
        };
        Some(ir::Feature { kind: kind_ir, span: f.span })
    }

    // ---- routines -----------------------------------------------------------------------------------

    fn routine_signature(&mut self, low: &mut Lowering<'_>, name: &str) {
        let Some(def) = low.defs.routines.get(name).copied() else { return };
        let mut sig = Vec::new();
        let mut seen: BTreeMap<String, Span> = BTreeMap::new();
        for p in &def.params {
            if let Some(prev) = seen.get(&p.name.name) {
                self.duplicate("parameter", &p.name, *prev);
                continue;
            }
            seen.insert(p.name.name.clone(), p.name.span);
            let Some((_, kind)) = TYPES.iter().find(|(n, _)| *n == p.ty.name) else {
                let mut d =
                    Diagnostic::error("E0106", format!("unknown type `{}`", p.ty.name), p.ty.span, "not a type");
                d = match suggest::closest(&p.ty.name, TYPES.iter().map(|(n, _)| *n)) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!(
                        "types are {}",
                        quote_list(&TYPES.iter().map(|(n, _)| *n).collect::<Vec<_>>())
                    )),
                };
                self.diags.push(d);
                sig.push((p.name.name.clone(), Kind::Word(&[]), p.ty.name.clone(), p.span, Some(Val::Sym)));
                continue;
            };
            let default = p.default.as_ref().and_then(|v| self.value(v, *kind, &Env::new()));
            let default = if p.default.is_some() && default.is_none() { Some(Val::Sym) } else { default };
            sig.push((p.name.name.clone(), *kind, p.ty.name.clone(), p.span, default));
        }
        low.routine_kinds.insert(name.to_string(), sig);
    }

    fn symbolic_env(&self, low: &Lowering<'_>, routine: &str) -> Env {
        let mut env = Env::new();
        for (n, k, t, s, _) in low.routine_kinds.get(routine).into_iter().flatten() {
            env.insert(n.clone(), Binding { kind: *k, type_name: t.clone(), decl: *s, value: Val::Sym });
        }
        env
    }

    // ---- missions and statements ----------------------------------------------------------------------

    fn mission(
        &mut self,
        low: &mut Lowering<'_>,
        m: &ast::MissionDef,
        robot: (String, Span),
        default_gait: Option<&ast::Ident>,
    ) -> Option<ir::Mission> {
        let env = Env::new();
        let mut ok = true;
        let map = match &m.map {
            Some(n) => match self.map(low, &n.name) {
                Some(decl) => Some(decl),
                None => {
                    if !low.defs.maps.contains_key(&n.name) {
                        let mut d =
                            Diagnostic::error("E0106", format!("unknown map `{}`", n.name), n.span, "not defined");
                        d = match suggest::closest(&n.name, low.defs.maps.keys().map(String::as_str)) {
                            Some(s) => d.with_help(format!("did you mean `{s}`?")),
                            None => d.with_help(
                                "define it with `map NAME 5 m x 5 m resolution 1 cm { … }` or `use map NAME`",
                            ),
                        };
                        self.diags.push(d);
                    }
                    ok = false;
                    None
                }
            },
            None => None,
        };
        let start = match &m.start {
            Some(v) => match self.value(v, Kind::Pose, &env) {
                Some(Val::Pose(p)) => {
                    if let Some(decl) = &map {
                        ok &= self.inside_map(decl, p, v.span(), "the start");
                    }
                    p
                }
                _ => {
                    ok = false;
                    Pose2::default()
                }
            },
            None => Pose2::default(),
        };
        let gait_name = m.gait.as_ref().or(default_gait);
        let (preset_name, preset_span) = match gait_name {
            Some(g) => (g.name.clone(), g.span),
            None => ("natural".to_string(), m.name.span),
        };
        let preset = self.preset(low, &preset_name, &mut Vec::new());
        if preset.is_none() && !low.defs.gaits.contains_key(&preset_name) {
            if gait_name.is_none_or(|g| !self.module_missing(g.span)) && !self.gait_use_failed {
                let mut d =
                    Diagnostic::error("E0106", format!("unknown gait `{preset_name}`"), preset_span, "not defined");
                if let Some(s) = suggest::closest(&preset_name, low.defs.gaits.keys().map(String::as_str)) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.diags.push(d);
            }
            ok = false;
        }
        let mut state = GaitState { preset, overrides: Vec::new(), current: None };
        self.set_gait(&mut state);
        let initial = state.current.clone();
        let mut out = Vec::new();
        let mut ctx = Expand {
            out: Some(&mut out),
            trace: Vec::new(),
            calls: Vec::new(),
            has_map: Some(map.as_ref().map(|d| (d.clone(), m.name.span))),
            overflow: false,
        };
        self.block(low, &m.body, &env, &mut state, &mut ctx);
        let gait = initial?;
        if !ok {
            return None;
        }
        Some(ir::Mission {
            name: m.name.name.clone(),
            robot: robot.0,
            robot_span: robot.1,
            map,
            start,
            gait,
            statements: out,
            span: m.span,
        })
    }

    fn inside_map(&mut self, decl: &ir::MapDecl, p: Pose2, span: Span, what: &str) -> bool {
        let [ox, oy] = decl.origin;
        let [sx, sy] = decl.size;
        let eps = 1e-9;
        if p.x >= ox - eps && p.y >= oy - eps && p.x <= ox + sx + eps && p.y <= oy + sy + eps {
            return true;
        }
        self.diags.push(
            Diagnostic::error(
                "E0208",
                format!("{what} ({} m, {} m) is outside map `{}`", fmt_num(p.x), fmt_num(p.y), decl.name),
                span,
                "outside the map",
            )
            .with_related(decl.span, "map declared here")
            .with_help(format!(
                "the map covers x {} m … {} m and y {} m … {} m",
                fmt_num(ox),
                fmt_num(ox + sx),
                fmt_num(oy),
                fmt_num(oy + sy)
            )),
        );
        false
    }

    fn block(
        &mut self,
        low: &mut Lowering<'_>,
        stmts: &[ast::Stmt],
        env: &Env,
        state: &mut GaitState,
        ctx: &mut Expand<'_>,
    ) {
        for s in stmts {
            if ctx.overflow {
                return;
            }
            self.stmt(low, s, env, state, ctx);
        }
    }

    fn needs_map(&mut self, ctx: &Expand<'_>, s: &ast::Stmt, what: &str) -> Option<Option<ir::MapDecl>> {
        match &ctx.has_map {
            Some(Some((decl, _))) => Some(Some(decl.clone())),
            Some(None) => {
                self.diags.push(
                    Diagnostic::error(
                        "E0114",
                        format!("`{what}` needs a map, but the mission has none"),
                        s.span,
                        "needs a map",
                    )
                    .with_help("give the mission a map: `mission NAME on MAP start (…) { … }`"),
                );
                None
            }
            // Routine bodies checked on their own: the caller's mission decides.
            None => Some(None),
        }
    }

    fn stmt(&mut self, low: &mut Lowering<'_>, s: &ast::Stmt, env: &Env, state: &mut GaitState, ctx: &mut Expand<'_>) {
        let len = Kind::Quantity(Dim::Length);
        let ang = Kind::Quantity(Dim::Angle);
        let time = Kind::Quantity(Dim::Time);
        let motion = match &s.kind {
            StmtKind::Stand { duration } => {
                let Some(d) = self.value(duration, time, env) else { return };
                if !self.range(&d, duration.span(), |t| (0.0..=3600.0).contains(&t), "a stand lasts 0 s to 1 hour") {
                    return;
                }
                ir::Motion::Stand { duration: d.num().unwrap_or(0.0) }
            }
            StmtKind::Walk { distance, dir } => {
                let Some(d) = self.value(distance, len, env) else { return };
                if !self.range(
                    &d,
                    distance.span(),
                    |x| x > 0.0 && x <= 1000.0,
                    "a walk distance must be more than 0 m and at most 1000 m",
                ) {
                    if d.num().is_some_and(|x| x < 0.0)
                        && let Some(last) = self.diags.last_mut()
                    {
                        last.help = Some("to walk backwards write `walk 1 m backward`".to_string());
                    }
                    return;
                }
                let direction = match dir {
                    None | Some((WalkDir::Forward, _)) => 0.0,
                    Some((WalkDir::Backward, _)) => PI,
                    Some((WalkDir::Left, _)) => PI / 2.0,
                    Some((WalkDir::Right, _)) => -PI / 2.0,
                    Some((WalkDir::Angle(v), _)) => match self.value(v, ang, env) {
                        Some(a) => a.num().unwrap_or(0.0),
                        None => return,
                    },
                };
                ir::Motion::Walk { distance: d.num().unwrap_or(0.0), direction }
            }
            StmtKind::Turn { side, angle } => {
                let Some(a) = self.value(angle, ang, env) else { return };
                let limit = 4.0 * PI + 1e-9;
                let angle_rad = match side {
                    Some((side, _)) => {
                        if !self.range(
                            &a,
                            angle.span(),
                            |x| x > 0.0 && x <= limit,
                            "with `left` or `right`, the angle must be more than 0 deg and at most 720 deg",
                        ) {
                            return;
                        }
                        let x = a.num().unwrap_or(0.0);
                        if *side == Side::Left { x } else { -x }
                    }
                    None => {
                        if !self.range(
                            &a,
                            angle.span(),
                            |x| x != 0.0 && x.abs() <= limit,
                            "a turn must be non-zero and at most 720 deg",
                        ) {
                            return;
                        }
                        a.num().unwrap_or(0.0)
                    }
                };
                ir::Motion::Turn { angle: angle_rad }
            }
            StmtKind::Sidestep { side, distance } => {
                let Some(d) = self.value(distance, len, env) else { return };
                if !self.range(
                    &d,
                    distance.span(),
                    |x| x > 0.0 && x <= 100.0,
                    "a sidestep must be more than 0 m and at most 100 m",
                ) {
                    return;
                }
                let x = d.num().unwrap_or(0.0);
                ir::Motion::Sidestep { distance: if side.0 == Side::Left { x } else { -x } }
            }
            StmtKind::Stairs { up, count } => {
                let Some(n) = self.value(count, Kind::Count, env) else { return };
                if let Val::Count(c) = n
                    && !(1..=1000).contains(&c)
                {
                    self.diags.push(Diagnostic::error("E0204", "climb 1 to 1000 stairs", count.span(), "out of range"));
                    return;
                }
                if self.needs_map(ctx, s, "climb stairs").is_none() {
                    return;
                }
                ir::Motion::Stairs { up: *up, steps: if let Val::Count(c) = n { c } else { 1 } }
            }
            StmtKind::Platform { up } => {
                if self.needs_map(ctx, s, if *up { "step onto platform" } else { "step off platform" }).is_none() {
                    return;
                }
                ir::Motion::Platform { up: *up }
            }
            StmtKind::Kick { foot, strength, toward } => {
                let st = match strength {
                    Some(v) => {
                        let Some(x) = self.value(v, Kind::Quantity(Dim::Percent), env) else { return };
                        if !self.range(
                            &x,
                            v.span(),
                            |f| f > 0.0 && f <= 1.0,
                            "a kick's strength is more than 0 % and at most 100 %",
                        ) {
                            return;
                        }
                        x.num().unwrap_or(1.0)
                    }
                    None => 1.0,
                };
                let Some(dir) = self.value(toward, ang, env) else { return };
                let foot = if foot.0 == Side::Left { ir::Foot::Left } else { ir::Foot::Right };
                ir::Motion::Kick { foot, strength: st, direction: dir.num().unwrap_or(0.0) }
            }
            StmtKind::Navigate { goal, opts } => {
                let Some(g) = self.value(goal, Kind::Pose, env) else { return };
                let mut planner = ir::PlannerChoice::Auto;
                let mut deadline = None;
                let (mut seen_p, mut seen_d): (Option<Span>, Option<Span>) = (None, None);
                for (opt, ospan) in opts {
                    match opt {
                        NavOpt::Planner(p) => {
                            if let Some(prev) = seen_p {
                                self.duplicate("option", &ast::Ident { name: "planner".into(), span: *ospan }, prev);
                                continue;
                            }
                            seen_p = Some(*ospan);
                            match self.eval(&Value::Name(p.clone()), Kind::Word(PLANNERS), &Env::new()) {
                                Ok(Val::Word(w)) => {
                                    planner = match w.as_str() {
                                        "astar" => ir::PlannerChoice::AStar,
                                        "rrt" => ir::PlannerChoice::Rrt,
                                        _ => ir::PlannerChoice::Auto,
                                    }
                                }
                                Ok(_) => {}
                                Err(d) => {
                                    self.diags.push(d);
                                    return;
                                }
                            }
                        }
                        NavOpt::Deadline(v) => {
                            if let Some(prev) = seen_d {
                                self.duplicate("option", &ast::Ident { name: "deadline".into(), span: *ospan }, prev);
                                continue;
                            }
                            seen_d = Some(*ospan);
                            let Some(t) = self.value(v, time, env) else { return };
                            if !self.range(
                                &t,
                                v.span(),
                                |x| x > 0.0 && x <= 3600.0,
                                "a deadline must be more than 0 s and at most 1 hour",
                            ) {
                                return;
                            }
                            deadline = t.num();
                        }
                    }
                }
                let Some(map) = self.needs_map(ctx, s, "navigate") else { return };
                // A symbolic goal (a routine body checked on its own) has nothing more to check.
                let Val::Pose(goal_pose) = g else { return };
                if let Some(map) = map
                    && !self.inside_map(&map, goal_pose, goal.span(), "the goal")
                {
                    return;
                }
                ir::Motion::Navigate { goal: goal_pose, planner, deadline }
            }
            StmtKind::Repeat { count, body, .. } => {
                let Some(n) = self.value(count, Kind::Count, env) else { return };
                let mut inner = state.clone();
                match (&mut ctx.out, n) {
                    (Some(_), Val::Count(n)) => {
                        ctx.trace.push(s.span);
                        for i in 0..n {
                            let before = ctx.out.as_ref().map_or(0, |o| o.len());
                            let mut inner = state.clone();
                            self.block(low, body, env, &mut inner, ctx);
                            let after = ctx.out.as_ref().map_or(0, |o| o.len());
                            if ctx.overflow || (i == 0 && after == before) {
                                break;
                            }
                        }
                        ctx.trace.pop();
                    }
                    _ => {
                        ctx.trace.push(s.span);
                        self.block(low, body, env, &mut inner, ctx);
                        ctx.trace.pop();
                    }
                }
                return;
            }
            StmtKind::GaitSwitch { name } => {
                match self.preset(low, &name.name, &mut Vec::new()) {
                    Some(p) => {
                        state.preset = Some(p);
                        state.overrides.clear();
                        self.set_gait(state);
                    }
                    None => {
                        if !low.defs.gaits.contains_key(&name.name) {
                            let mut d = Diagnostic::error(
                                "E0106",
                                format!("unknown gait `{}`", name.name),
                                name.span,
                                "not defined",
                            );
                            d = match suggest::closest(&name.name, low.defs.gaits.keys().map(String::as_str)) {
                                Some(x) => d.with_help(format!("did you mean `{x}`?")),
                                None => d.with_help(format!("use a gait module first, e.g. `use gait {}`", name.name)),
                            };
                            self.diags.push(d);
                        }
                    }
                }
                return;
            }
            StmtKind::Set { params } => {
                let ov = self.overrides(params, env);
                state.overrides.extend(ov);
                self.set_gait(state);
                return;
            }
            StmtKind::Call { name, args } => {
                self.call(low, s, name, args, env, state, ctx);
                return;
            }
            StmtKind::Unknown { name, .. } => {
                let mut cands: Vec<&str> = COMMANDS.to_vec();
                cands.extend(low.defs.routines.keys().map(String::as_str));
                let mut d =
                    Diagnostic::error("E0101", format!("unknown command `{}`", name.name), name.span, "not a command");
                d = if let Some(x) = suggest::closest(&name.name, cands) {
                    d.with_help(format!("did you mean `{x}`?"))
                } else if FEATURES.contains(&name.name.as_str()) {
                    d.with_help("map features belong inside a `map NAME … { }` block")
                } else {
                    d.with_help(format!("commands are {}", quote_list(COMMANDS)))
                };
                self.diags.push(d);
                return;
            }
        };
        // A motion: work out its gait and emit it.
        let gait = if s.with.is_empty() {
            state.current.clone()
        } else {
            let ov = self.overrides(&s.with, env);
            let mut all = state.overrides.clone();
            all.extend(ov);
            match &state.preset {
                Some(p) => self.build_gait(p, &all),
                None => None,
            }
        };
        if let (Some(out), Some(gait)) = (ctx.out.as_deref_mut(), gait) {
            if out.len() >= self.options.max_statements {
                let outer = ctx.trace.first().copied().unwrap_or(s.span);
                self.diags.push(
                    Diagnostic::error(
                        "E0209",
                        format!("the mission expands to more than {} statements", self.options.max_statements),
                        outer,
                        "expanded from here",
                    )
                    .with_help("lower the repeat counts or split the mission"),
                );
                ctx.overflow = true;
                return;
            }
            out.push(ir::Statement { motion, gait, span: s.span, trace: ctx.trace.clone() });
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn call(
        &mut self,
        low: &mut Lowering<'_>,
        s: &ast::Stmt,
        name: &ast::Ident,
        args: &[ast::Arg],
        env: &Env,
        state: &mut GaitState,
        ctx: &mut Expand<'_>,
    ) {
        let Some(def) = low.defs.routines.get(&name.name).copied() else {
            let mut cands: Vec<&str> = low.defs.routines.keys().map(String::as_str).collect();
            cands.extend(COMMANDS.iter().copied());
            let mut d =
                Diagnostic::error("E0101", format!("unknown routine `{}`", name.name), name.span, "not defined");
            d = match suggest::closest(&name.name, cands) {
                Some(x) => d.with_help(format!("did you mean `{x}`?")),
                None => d.with_help("define it with `routine NAME(…) { … }` or `use` a module that does"),
            };
            self.diags.push(d);
            return;
        };
        if ctx.calls.contains(&name.name) {
            self.diags.push(
                Diagnostic::error(
                    "E0111",
                    format!("routine `{}` calls itself", name.name),
                    name.span,
                    "recursive call",
                )
                .with_related(def.name.span, "routine defined here")
                .with_help("routines are expanded in place, so they cannot recurse; use `repeat N { … }`"),
            );
            return;
        }
        let sig = low.routine_kinds.get(&name.name).cloned().unwrap_or_default();
        let mut bound: Vec<Option<(Val, Span)>> = vec![None; sig.len()];
        let mut ok = true;
        let mut positional = 0;
        for a in args {
            let idx = match &a.name {
                None => {
                    let i = positional;
                    positional += 1;
                    if i >= sig.len() {
                        self.diags.push(
                            Diagnostic::error(
                                "E0107",
                                format!(
                                    "routine `{}` takes {} argument{}, but {} were given",
                                    name.name,
                                    sig.len(),
                                    plural(sig.len()),
                                    args.len()
                                ),
                                a.span,
                                "extra argument",
                            )
                            .with_related(def.header, format!("`{}` defined here", name.name)),
                        );
                        ok = false;
                        continue;
                    }
                    i
                }
                Some(n) => match sig.iter().position(|p| p.0 == n.name) {
                    Some(i) => i,
                    None => {
                        let mut d = Diagnostic::error(
                            "E0102",
                            format!("routine `{}` has no parameter `{}`", name.name, n.name),
                            n.span,
                            "unknown parameter",
                        )
                        .with_related(def.header, format!("`{}` defined here", name.name));
                        if let Some(x) = suggest::closest(&n.name, sig.iter().map(|p| p.0.as_str())) {
                            d = d.with_help(format!("did you mean `{x}`?"));
                        }
                        self.diags.push(d);
                        ok = false;
                        continue;
                    }
                },
            };
            if let Some((_, prev)) = &bound[idx] {
                self.diags.push(
                    Diagnostic::error(
                        "E0105",
                        format!("argument `{}` is given twice", sig[idx].0),
                        a.span,
                        "given again here",
                    )
                    .with_related(*prev, "first given here"),
                );
                ok = false;
                continue;
            }
            let (_, kind, _, decl, _) = &sig[idx];
            match self.eval(&a.value, *kind, env) {
                Ok(v) => bound[idx] = Some((v, a.span)),
                Err(d) => {
                    self.diags.push(d.with_related(*decl, "parameter declared here"));
                    ok = false;
                }
            }
        }
        let mut callee_env = Env::new();
        for (i, (pname, kind, tname, decl, default)) in sig.iter().enumerate() {
            let value = match (&bound[i], default) {
                (Some((v, _)), _) => v.clone(),
                (None, Some(d)) => d.clone(),
                (None, None) => {
                    if ok {
                        self.diags.push(
                            Diagnostic::error(
                                "E0107",
                                format!("missing argument `{pname}` in the call of `{}`", name.name),
                                s.span,
                                format!("`{pname}` not given"),
                            )
                            .with_related(*decl, "parameter declared here")
                            .with_help(format!("pass it: `{}({pname}: …)`", name.name)),
                        );
                    }
                    ok = false;
                    Val::Sym
                }
            };
            callee_env.insert(pname.clone(), Binding { kind: *kind, type_name: tname.clone(), decl: *decl, value });
        }
        if !ok || ctx.out.is_none() {
            return;
        }
        ctx.calls.push(name.name.clone());
        ctx.trace.push(s.span);
        let mut inner = state.clone();
        self.block(low, &def.body, &callee_env, &mut inner, ctx);
        ctx.trace.pop();
        ctx.calls.pop();
    }
}

/// Where expanded statements go, and the call sites on the way.
struct Expand<'o> {
    /// `None` while a routine body is checked on its own.
    out: Option<&'o mut Vec<ir::Statement>>,
    trace: Vec<Span>,
    calls: Vec<String>,
    /// The mission's map: `None` in a routine checked on its own; `Some(None)` for a mission without one.
    has_map: Option<Option<(ir::MapDecl, Span)>>,
    overflow: bool,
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

/// `speed` and `turn_rate` set `step_length` and `max_turn_per_step` (one step per cycle).
fn apply_derived(values: &mut BTreeMap<&'static str, (Val, Span)>) {
    let cycle = values.get("cycle").and_then(|(v, _)| v.num());
    if let (Some((Val::Num(v), s)), Some(c)) = (values.get("speed").cloned(), cycle) {
        values.insert("step_length", (Val::Num(v * c), s));
    }
    if let (Some((Val::Num(v), s)), Some(c)) = (values.get("turn_rate").cloned(), cycle) {
        values.insert("max_turn_per_step", (Val::Num(v * c), s));
    }
    values.remove("speed");
    values.remove("turn_rate");
}

fn mismatch(want: Kind, found: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E0202", format!("expected {}, found {found}", want.describe()), span, format!("this is {found}"))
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

struct MapInfo {
    resolution: f64,
    origin: [f64; 2],
    pixels: (u32, u32),
}

/// The keys of a map_server YAML the language needs: `image`, `resolution`, `origin`.
fn parse_map_yaml(text: &str) -> Result<(String, f64, [f64; 2]), String> {
    let (mut image, mut res, mut origin) = (None, None, None);
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("");
        let Some((k, v)) = line.split_once(':') else { continue };
        let v = v.trim();
        match k.trim() {
            "image" => image = Some(v.trim_matches(|c| c == '"' || c == '\'').to_string()),
            "resolution" => res = Some(v.parse::<f64>().map_err(|_| format!("resolution `{v}` is not a number"))?),
            "origin" => {
                let inner = v.trim_start_matches('[').trim_end_matches(']');
                let nums: Result<Vec<f64>, _> = inner.split(',').map(|x| x.trim().parse::<f64>()).collect();
                match nums {
                    Ok(n) if n.len() == 3 && n.iter().all(|x| x.is_finite()) => origin = Some([n[0], n[1]]),
                    _ => return Err(format!("origin `{v}` is not `[x, y, yaw]`")),
                }
            }
            _ => {}
        }
    }
    let image = image.ok_or("no `image`")?;
    let res = res.ok_or("no `resolution`")?;
    if !(res.is_finite() && res > 0.0) {
        return Err(format!("resolution {res} must be more than 0"));
    }
    Ok((image, res, origin.ok_or("no `origin`")?))
}

/// Width and height from a PGM (P5 binary or P2 text) header.
fn pgm_size(bytes: &[u8]) -> Result<(u32, u32), String> {
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 && i < bytes.len() {
        match bytes[i] {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
                    i += 1;
                }
                fields.push(String::from_utf8_lossy(&bytes[start..i]).to_string());
            }
        }
    }
    if fields.len() < 4 || !(fields[0] == "P5" || fields[0] == "P2") {
        return Err("not a PGM image (P5 or P2)".to_string());
    }
    let w: u32 = fields[1].parse().map_err(|_| "bad PGM width".to_string())?;
    let h: u32 = fields[2].parse().map_err(|_| "bad PGM height".to_string())?;
    if w == 0 || h == 0 || w > 100_000 || h > 100_000 {
        return Err(format!("PGM size {w}×{h} is out of range"));
    }
    Ok((w, h))
}

/// A one-element slice for a dimension (static, so no allocation per value).
fn one_dim(d: Dim) -> &'static [Dim] {
    match d {
        Dim::Length => &[Dim::Length],
        Dim::Angle => &[Dim::Angle],
        Dim::Time => &[Dim::Time],
        Dim::Percent => &[Dim::Percent],
        Dim::Speed => &[Dim::Speed],
        Dim::TurnRate => &[Dim::TurnRate],
    }
}

#[cfg(test)]
mod tests {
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
        let (_, c) = check_with(&[("m.walk", include_str!("../../examples/design_illustration.walk"))]);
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
        let local = include_str!("../../stdlib/gait/natural.walk").replace("0.16 m", "0.1 m");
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
}
