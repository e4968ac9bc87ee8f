//! Reading scenarios: shipped names, files, and `--set key.path=value` overrides, with errors
//! that name the file, the key and the line.

use std::fmt;
use std::ops::Range;
use std::path::Path;

use crate::scenario::Scenario;
use crate::shipped;
use crate::validate::validate;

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
    /// What is wrong and, where possible, how to fix it.
    pub message: String,
    /// Byte range in the source text, when known.
    pub span: Option<Range<usize>>,
}

impl Diagnostic {
    /// An error at `key`.
    pub fn error(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { severity: Severity::Error, key: key.into(), message: message.into(), span: None }
    }

    /// A warning at `key`.
    pub fn warning(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { severity: Severity::Warning, key: key.into(), message: message.into(), span: None }
    }
}

/// A scenario that cannot be used, with every finding about it.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// Where the text came from (a path, a shipped name, `<stdin>`).
    pub origin: String,
    /// The source text (for showing the offending line).
    pub source: String,
    /// All findings, errors first.
    pub diagnostics: Vec<Diagnostic>,
}

impl std::error::Error for ScenarioError {}

/// 1-based line and column of a byte offset.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Render one diagnostic against its source, rustc-style.
pub fn render(origin: &str, source: &str, d: &Diagnostic) -> String {
    let level = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let key = if d.key.is_empty() { String::new() } else { format!("`{}`: ", d.key) };
    match &d.span {
        Some(span) => {
            let (line, col) = line_col(source, span.start);
            let text = source.lines().nth(line - 1).unwrap_or("");
            let width = source[span.clone()].lines().next().map_or(1, |l| l.chars().count().max(1));
            let gutter = line.to_string().len();
            format!(
                "{level}: {origin}:{line}:{col}: {key}{msg}\n{pad} |\n{line} | {text}\n{pad} | {caret}{marks}",
                msg = d.message,
                pad = " ".repeat(gutter),
                caret = " ".repeat(col - 1),
                marks = "^".repeat(width.min(text.chars().count().saturating_sub(col - 1).max(1))),
            )
        }
        None => format!("{level}: {origin}: {key}{}", d.message),
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
        for d in &self.diagnostics {
            writeln!(f, "{}", render(&self.origin, &self.source, d))?;
        }
        write!(f, "{}: {n} error{} in the scenario", self.origin, if n == 1 { "" } else { "s" })
    }
}

/// A successfully loaded scenario, with the warnings found on the way.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The resolved scenario.
    pub scenario: Scenario,
    /// Warnings (the scenario runs anyway).
    pub warnings: Vec<Diagnostic>,
    /// Where it came from.
    pub origin: String,
    /// Its text (after overrides).
    pub source: String,
}

/// Parse, override, resolve and validate a scenario text.
pub fn from_str(text: &str, origin: &str, overrides: &[String]) -> Result<Loaded, ScenarioError> {
    let err = |diagnostics: Vec<Diagnostic>, source: &str| ScenarioError {
        origin: origin.to_string(),
        source: source.to_string(),
        diagnostics,
    };
    let mut source = text.to_string();
    if !overrides.is_empty() {
        source = apply_overrides(text, overrides).map_err(|d| err(d, text))?;
    }
    let scenario: Scenario = toml::from_str(&source).map_err(|e| {
        let mut d = Diagnostic::error("", e.message().to_string());
        d.span = e.span();
        err(vec![d], &source)
    })?;
    let scenario = scenario.resolve();
    let mut diags = validate(&scenario);
    for d in &mut diags {
        if d.span.is_none() {
            d.span = key_span(&source, &d.key);
        }
    }
    if diags.iter().any(|d| d.severity == Severity::Error) {
        diags.sort_by_key(|d| d.severity != Severity::Error);
        return Err(err(diags, &source));
    }
    Ok(Loaded { scenario, warnings: diags, origin: origin.to_string(), source })
}

/// Load a shipped scenario by name, with no overrides (panics never: shipped files are tested).
pub fn from_shipped(name: &str) -> Result<Scenario, ScenarioError> {
    let s = shipped::find(name).ok_or_else(|| ScenarioError {
        origin: name.to_string(),
        source: String::new(),
        diagnostics: vec![Diagnostic::error("", format!("no shipped scenario named `{name}`"))],
    })?;
    from_str(s.text, name, &[]).map(|l| l.scenario)
}

/// Load `name_or_path`: a shipped name, `-` for standard input text given in `stdin`, or a file.
pub fn load(name_or_path: &str, overrides: &[String], stdin: Option<&str>) -> Result<Loaded, ScenarioError> {
    if let Some(s) = shipped::find(name_or_path) {
        return from_str(s.text, s.name, overrides);
    }
    if name_or_path == "-" {
        return from_str(stdin.unwrap_or(""), "<stdin>", overrides);
    }
    let path = Path::new(name_or_path);
    let looks_like_file = path.extension().is_some() || name_or_path.contains('/') || path.exists();
    if !looks_like_file {
        return Err(ScenarioError {
            origin: name_or_path.to_string(),
            source: String::new(),
            diagnostics: vec![Diagnostic::error(
                "",
                format!(
                    "no shipped scenario named `{name_or_path}` and no such file; shipped scenarios: {}",
                    shipped::names().join(", ")
                ),
            )],
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        origin: name_or_path.to_string(),
        source: String::new(),
        diagnostics: vec![Diagnostic::error("", format!("cannot read the file: {e}"))],
    })?;
    from_str(&text, name_or_path, overrides)
}

/// Apply `key.path=value` overrides to a TOML text. The value is parsed as a TOML value
/// (`1.5`, `true`, `[1, 2]`, `"text"`); a bare word that is not valid TOML is taken as a string.
pub fn apply_overrides(text: &str, overrides: &[String]) -> Result<String, Vec<Diagnostic>> {
    let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
        let mut d = Diagnostic::error("", e.message().to_string());
        d.span = e.span();
        vec![d]
    })?;
    let mut errors = Vec::new();
    for o in overrides {
        let Some((key, value)) = o.split_once('=') else {
            errors.push(Diagnostic::error("", format!("override `{o}` is not of the form key.path=value")));
            continue;
        };
        let key = key.trim();
        let value = value.trim();
        let parsed: toml_edit::Value = match value.parse() {
            Ok(v) => v,
            Err(_) => toml_edit::Value::from(value),
        };
        if let Err(m) = set_path(doc.as_table_mut(), key, parsed) {
            errors.push(Diagnostic::error(key, format!("override --set {o}: {m}")));
        }
    }
    if errors.is_empty() {
        Ok(doc.to_string())
    } else {
        Err(errors)
    }
}

/// One step of a key path: a table key or an array index (`obstacles[1]`).
fn split_path(key: &str) -> Result<Vec<(String, Option<usize>)>, String> {
    key.split('.')
        .map(|part| {
            if let Some((name, idx)) = part.split_once('[') {
                let idx = idx.strip_suffix(']').ok_or_else(|| format!("bad index in `{part}`"))?;
                let i: usize = idx.parse().map_err(|_| format!("bad index in `{part}`"))?;
                Ok((name.to_string(), Some(i)))
            } else if part.is_empty() {
                Err("empty key segment".to_string())
            } else {
                Ok((part.to_string(), None))
            }
        })
        .collect()
}

fn set_path(table: &mut toml_edit::Table, key: &str, value: toml_edit::Value) -> Result<(), String> {
    let parts = split_path(key)?;
    let mut cur: &mut dyn toml_edit::TableLike = table;
    for (i, (name, idx)) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        if last && idx.is_none() {
            cur.insert(name, toml_edit::Item::Value(value));
            return Ok(());
        }
        if cur.get(name).is_none() {
            if idx.is_some() {
                return Err(format!("`{name}` has no element to index"));
            }
            cur.insert(name, toml_edit::Item::Table(toml_edit::Table::new()));
        }
        let item = cur.get_mut(name).expect("inserted above");
        let next: &mut dyn toml_edit::TableLike = match idx {
            Some(j) => {
                let j = *j;
                match item {
                    toml_edit::Item::ArrayOfTables(a) => {
                        let n = a.len();
                        a.get_mut(j).ok_or_else(|| format!("`{name}` has {n} elements; index {j} is out of range"))?
                    }
                    toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                        let n = a.len();
                        if last {
                            let slot = a
                                .get_mut(j)
                                .ok_or_else(|| format!("`{name}` has {n} elements; index {j} is out of range"))?;
                            *slot = value;
                            return Ok(());
                        }
                        match a.get_mut(j) {
                            Some(toml_edit::Value::InlineTable(t)) => t,
                            _ => return Err(format!("`{name}[{j}]` is not a table")),
                        }
                    }
                    _ => return Err(format!("`{name}` is not a list")),
                }
            }
            None => match item {
                toml_edit::Item::Table(t) => t,
                toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => t,
                _ => return Err(format!("`{name}` is a value, not a table")),
            },
        };
        if last {
            return Err("a list element cannot be replaced by a value".to_string());
        }
        cur = next;
    }
    Ok(())
}

/// The byte span of the value at a dotted key path in a TOML text, if the key is written there;
/// else the span of its nearest written parent (so a message points at least at the table).
pub fn key_span(source: &str, key: &str) -> Option<Range<usize>> {
    use toml_edit::{Item, TableLike, Value};
    let doc = toml_edit::Document::parse(source).ok()?;
    let parts = split_path(key).ok()?;
    let mut table: &dyn TableLike = doc.as_table();
    let mut best = None;
    for (name, idx) in &parts {
        let Some((k, item)) = table.get_key_value(name) else { break };
        best = item.span().or_else(|| k.span()).or(best.clone());
        let next: Option<&dyn TableLike> = match (item, idx) {
            (Item::Table(t), None) => Some(t),
            (Item::Value(Value::InlineTable(t)), None) => Some(t),
            (Item::ArrayOfTables(a), Some(j)) => match a.get(*j) {
                Some(t) => {
                    best = t.span().or(best.clone());
                    Some(t as &dyn TableLike)
                }
                None => None,
            },
            (Item::Value(Value::Array(a)), Some(j)) => match a.get(*j) {
                Some(Value::InlineTable(t)) => {
                    best = t.span().or(best.clone());
                    Some(t as &dyn TableLike)
                }
                Some(v) => {
                    best = v.span().or(best.clone());
                    None
                }
                None => None,
            },
            _ => None,
        };
        match next {
            Some(t) => table = t,
            None => break,
        }
    }
    best
}
