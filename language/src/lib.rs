//! The `.walk` mission language. It knows nothing of robots: it parses, resolves names and
//! modules, checks units and ranges, and hands a [`ir::Program`] of SI values to the compiler.

pub mod diagnostic;
pub mod ir;
pub mod source;
pub mod stdlib;

pub use diagnostic::{Diagnostic, Label, Severity};
pub use source::{FileId, SourceDb, SourceFile, Span};
