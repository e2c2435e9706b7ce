//! Errors of the robot description (URDF) and robot configuration (TOML), codes E03xx.
//!
//! Loading happens before any mission span is known, so a [`RobotError`] names the file and the
//! offending key; [`RobotError::to_diagnostic`] turns it into a [`Diagnostic`] pointing at the
//! mission's `use robot …` line.

use language::{Diagnostic, Span};
use std::fmt;

/// The URDF could not be parsed as XML/URDF.
pub const E_URDF_PARSE: &str = "E0301";
/// The URDF parses but does not have the THBIP-II structure (names, joint types, tree).
pub const E_URDF_STRUCTURE: &str = "E0302";
/// A link's mass, inertia, a joint axis or limit is physically impossible.
pub const E_URDF_PHYSICS: &str = "E0303";
/// The robot config is not valid TOML.
pub const E_CONFIG_SYNTAX: &str = "E0304";
/// A key of the robot config is missing, unknown or has the wrong type.
pub const E_CONFIG_KEY: &str = "E0305";
/// A value of the robot config is out of range or inconsistent with the URDF.
pub const E_CONFIG_VALUE: &str = "E0306";
/// No robot of that name in the standard library.
pub const E_UNKNOWN_ROBOT: &str = "E0307";

/// A problem with a robot description, naming the file and key (`sole.heel`, `joint[3].sign`,
/// `joint l_knee`…) it concerns.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotError {
    pub code: &'static str,
    /// `thbip2.urdf`, `thbip2.toml` or the robot name.
    pub file: String,
    /// Dotted key path or element name the error is about.
    pub key: String,
    pub message: String,
}

impl RobotError {
    pub fn new(code: &'static str, file: &str, key: impl Into<String>, message: impl Into<String>) -> RobotError {
        RobotError { code, file: file.to_string(), key: key.into(), message: message.into() }
    }

    /// A diagnostic whose primary label is `span` (typically the mission's `use robot` clause).
    pub fn to_diagnostic(&self, span: Span) -> Diagnostic {
        Diagnostic::error(
            self.code,
            format!("{}: `{}`: {}", self.file, self.key, self.message),
            span,
            "robot used here",
        )
        .with_help(help(self.code))
    }
}

fn help(code: &str) -> &'static str {
    match code {
        E_URDF_PARSE => "fix the XML of the robot description; `check_urdf FILE` shows the first error",
        E_URDF_STRUCTURE => "the robot needs root link `pelvis` and the 14 named revolute joints of DESIGN.md",
        E_URDF_PHYSICS => "masses must be positive, inertia tensors positive definite, axes non-zero, lower <= upper",
        E_CONFIG_SYNTAX => "fix the TOML syntax of the robot config",
        E_CONFIG_KEY => "see stdlib/robots/thbip2/thbip2.toml for the expected keys and types",
        E_CONFIG_VALUE => "see stdlib/robots/thbip2/README.md for the meaning and range of each value",
        _ => "robots in the standard library: thbip2",
    }
}

impl fmt::Display for RobotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error[{}]: {}: `{}`: {}", self.code, self.file, self.key, self.message)
    }
}

impl std::error::Error for RobotError {}
