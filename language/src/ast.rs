//! The syntax tree of one `.walk` file. Every node keeps its byte span; values are kept as written
//! (number text, unit word) so the formatter can reprint them and the checker can quote them.

use crate::source::{FileId, Span};

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A value as written. Dimensions are checked by the checker, not the grammar.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `0.16 m`, `3`, `80 %`. `text` is the number as written.
    Quantity { number: f64, text: String, unit: Option<Ident>, span: Span },
    /// `(x, y)` or `(x, y) facing θ`.
    Pose { x: Box<Value>, y: Box<Value>, facing: Option<Box<Value>>, span: Span },
    /// `"maps/world.yaml"` (without the quotes).
    Str { text: String, span: Span },
    /// A name: a routine parameter or an enumerated word such as `level`.
    Name(Ident),
    /// `on` / `off` (gait switches such as `arm_swing on`).
    Switch { on: bool, span: Span },
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Quantity { span, .. } | Value::Pose { span, .. } | Value::Str { span, .. } => *span,
            Value::Switch { span, .. } => *span,
            Value::Name(id) => id.span,
        }
    }
}

/// `name value`: a gait parameter (in a gait body, `set`, or `with`).
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Ident,
    pub value: Value,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModuleKind {
    Robot,
    Gait,
    Map,
    Routines,
}

impl ModuleKind {
    pub fn keyword(self) -> &'static str {
        match self {
            ModuleKind::Robot => "robot",
            ModuleKind::Gait => "gait",
            ModuleKind::Map => "map",
            ModuleKind::Routines => "routines",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum UseTarget {
    /// `use gait natural`
    Module { kind: ModuleKind, name: Ident },
    /// `use "lib/moves.walk"`: a local file, relative to the using file.
    File { path: String, span: Span },
}

#[derive(Clone, Debug, PartialEq)]
pub struct UseDecl {
    pub target: UseTarget,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MapSource {
    /// `5 m x 5 m resolution 1 cm`
    Size { x: Value, y: Value, resolution: Value },
    /// `from "map.yaml" heights "h.pgm" max_height 10 cm`
    File { yaml: Value, heights: Option<Value>, max_height: Option<Value>, span: Span },
}

#[derive(Clone, Debug, PartialEq)]
pub struct FeatureProp {
    pub key: Ident,
    pub value: Value,
}

/// One map feature line: `box at (…) size (…) height 50 cm`.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureDef {
    pub kind: Ident,
    /// Positional values (polygon vertices).
    pub points: Vec<Value>,
    pub props: Vec<FeatureProp>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MapDef {
    pub name: Ident,
    pub source: MapSource,
    pub origin: Option<Value>,
    pub features: Vec<FeatureDef>,
    /// The header line (`map … {`).
    pub header: Span,
    pub has_body: bool,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GaitDef {
    pub name: Ident,
    pub extends: Option<Ident>,
    pub params: Vec<Param>,
    pub header: Span,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    pub name: Ident,
    pub ty: Ident,
    pub default: Option<Value>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RoutineDef {
    pub name: Ident,
    pub params: Vec<ParamDecl>,
    pub body: Vec<Stmt>,
    pub header: Span,
    pub close: Span,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MissionDef {
    pub name: Ident,
    pub map: Option<Ident>,
    pub start: Option<Value>,
    pub gait: Option<Ident>,
    pub body: Vec<Stmt>,
    pub header: Span,
    pub close: Span,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

#[derive(Clone, Debug, PartialEq)]
pub enum WalkDir {
    Forward,
    Backward,
    Left,
    Right,
    Angle(Value),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: Value,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum NavOpt {
    Planner(Ident),
    Deadline(Value),
}

#[derive(Clone, Debug, PartialEq)]
pub enum StmtKind {
    Stand {
        duration: Value,
    },
    Walk {
        distance: Value,
        dir: Option<(WalkDir, Span)>,
    },
    Turn {
        side: Option<(Side, Span)>,
        angle: Value,
    },
    Sidestep {
        side: (Side, Span),
        distance: Value,
    },
    Stairs {
        up: bool,
        count: Value,
    },
    Platform {
        up: bool,
    },
    Kick {
        foot: (Side, Span),
        strength: Option<Value>,
        toward: Value,
    },
    Navigate {
        goal: Value,
        opts: Vec<(NavOpt, Span)>,
    },
    Repeat {
        count: Value,
        body: Vec<Stmt>,
        close: Span,
    },
    GaitSwitch {
        name: Ident,
    },
    Set {
        params: Vec<Param>,
    },
    Call {
        name: Ident,
        args: Vec<Arg>,
    },
    /// A line starting with a word that is no command; reported by the checker.
    Unknown {
        name: Ident,
        /// The rest of the line as written (kept by the formatter).
        rest: String,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Stmt {
    pub kind: StmtKind,
    /// `with step_length 0.12 m, …` overrides for this statement only.
    pub with: Vec<Param>,
    /// The statement (for `repeat`, its header line).
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Use(UseDecl),
    Map(MapDef),
    Gait(GaitDef),
    Routine(RoutineDef),
    Mission(MissionDef),
}

impl Item {
    pub fn span(&self) -> Span {
        match self {
            Item::Use(u) => u.span,
            Item::Map(m) => m.span,
            Item::Gait(g) => g.span,
            Item::Routine(r) => r.span,
            Item::Mission(m) => m.span,
        }
    }
}

/// A parsed file: its items in order and its comments (for the formatter).
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    pub id: FileId,
    pub items: Vec<Item>,
    /// Every `# …` comment, in order.
    pub comments: Vec<Span>,
}
