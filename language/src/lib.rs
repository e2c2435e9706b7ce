//! The `.walk` mission language. It knows nothing of robots: it parses, resolves names and
//! modules, checks units and ranges, and hands a [`ir::Program`] of SI values to the compiler.
//!
//! Entry points: [`check_source`] (pure, over a [`SourceDb`] and a [`FileSystem`]) and
//! [`check_file`] (reads from disk). [`parser::parse`] never fails: it returns a tree and
//! diagnostics. [`fmt::format`] prints the canonical layout; [`render`] turns diagnostics into text.

pub mod ast;
pub mod check;
pub mod diagnostic;
pub mod fmt;
pub mod ir;
pub mod parser;
pub mod render;
pub mod source;
pub mod stdlib;
pub mod suggest;
pub mod units;

pub use check::{Checked, FileSystem, Options, RealFs, check_file, check_source, check_source_with};
pub use diagnostic::{Diagnostic, Label, Severity};
pub use source::{FileId, SourceDb, SourceFile, Span};
