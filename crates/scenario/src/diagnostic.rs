//! A finding about a scenario: which key, how serious, what to do about it, and where in the
//! text it was written.

use std::ops::Range;

/// How serious a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The scenario cannot run.
    Error,
    /// It can run, but probably not as the user meant.
    Warning,
}

/// One finding about a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Dotted key path, e.g. `robot.mass` or `obstacles[2].radius` (empty for the whole file).
    pub key: String,
    /// What is wrong and, where possible, how to fix it. The first line is the message; any
    /// further lines are notes (valid keys, how to raise a limit), shown below the source line.
    pub message: String,
    /// Byte range in the source text (or, when `set` is given, in `--set <set>`), when known.
    pub span: Option<Range<usize>>,
    /// The `--set` argument (without `--set `) the finding is about, when it came from one.
    pub set: Option<String>,
}

impl Diagnostic {
    /// An error at `key`.
    pub fn error(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { severity: Severity::Error, key: key.into(), message: message.into(), span: None, set: None }
    }

    /// A warning at `key`.
    pub fn warning(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { severity: Severity::Warning, key: key.into(), message: message.into(), span: None, set: None }
    }

    pub(crate) fn at(mut self, span: Option<Range<usize>>, set: Option<String>) -> Self {
        self.span = span;
        self.set = set;
        self
    }
}

/// A float as TOML writes it (`nan`, `inf`, `-inf`).
pub fn toml_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        f.to_string()
    }
}
