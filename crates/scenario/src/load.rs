//! Reading scenarios: shipped names, files, and `--set key.path=value` overrides, with errors
//! that name the file, the line, the key and what to do about it.
//!
//! The text is parsed once into a tree that remembers where every key and value was written
//! (the file, or one of the `--set` arguments), overrides are applied to that tree, and the
//! [`Scenario`] is read from it by a deserializer of our own (`load/tree.rs`) whose errors are
//! structured and located. After each error the offending node is taken out and the scenario
//! read again, so that one pass reports every unknown key and every wrong type at once; the
//! physical checks of [`crate::validate`] follow when the structure is sound. Nothing here
//! panics on any input: the property test and the fuzz target (`fuzz/`) hold it to that.

use std::fmt;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;

use crate::diagnostic::{toml_float, Diagnostic, Severity};
use crate::scenario::Scenario;
use crate::shipped;
use crate::validate::validate;

mod schema;
mod tree;

pub use schema::{keys as known_keys, KeyDoc};
use tree::{child_path, De, DeError, Entry, Ids, Kind, Lit, Node, Src, Val};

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

/// The largest char boundary at or before `i`.
fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let before = &source[..floor_boundary(source, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Render one diagnostic against its source, rustc-style: `error: FILE:LINE:COL: `key`: message`,
/// then the source line with the span underlined, then the notes.
pub fn render(origin: &str, source: &str, d: &Diagnostic) -> String {
    let level = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let key = if d.key.is_empty() { String::new() } else { format!("`{}`: ", d.key) };
    let mut lines = d.message.lines();
    let msg = lines.next().unwrap_or("");
    let notes: Vec<&str> = lines.collect();
    let set_text;
    let (where_, src) = match &d.set {
        Some(arg) => {
            set_text = format!("--set {arg}");
            (format!("{origin}: in `{set_text}`"), set_text.as_str())
        }
        None => (origin.to_string(), source),
    };
    let mut out = String::new();
    let span = d.span.clone().filter(|s| s.start <= src.len());
    let gutter;
    match span {
        Some(span) => {
            let (line, col) = line_col(src, span.start);
            let text = src.lines().nth(line - 1).unwrap_or("");
            let start = floor_boundary(src, span.start);
            let end = floor_boundary(src, span.end.max(span.start));
            let underlined = src.get(start..end).and_then(|s| s.lines().next()).unwrap_or("");
            let width = underlined.chars().count().max(1);
            let avail = text.chars().count().saturating_sub(col - 1).max(1);
            let label = if d.set.is_some() { String::new() } else { line.to_string() };
            gutter = " ".repeat(label.len());
            let pad: String = text.chars().take(col - 1).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
            let at = if d.set.is_some() { where_ } else { format!("{where_}:{line}:{col}") };
            out.push_str(&format!(
                "{level}: {at}: {key}{msg}\n{gutter} |\n{label} | {text}\n{gutter} | {pad}{marks}",
                marks = "^".repeat(width.min(avail)),
            ));
        }
        None => {
            gutter = String::new();
            out.push_str(&format!("{level}: {where_}: {key}{msg}"));
        }
    }
    for n in notes {
        out.push_str(&format!("\n{gutter} = {n}"));
    }
    out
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
    /// Warnings (the scenario runs anyway); render them with [`render`] against `source`.
    pub warnings: Vec<Diagnostic>,
    /// Where it came from.
    pub origin: String,
    /// Its text, as given (overrides are not written into it; a warning about an overridden
    /// key points into its `--set` argument instead).
    pub source: String,
}

/// Most findings reported for one scenario; past that, the rest is summarised in one line.
pub const MAX_DIAGNOSTICS: usize = 100;

/// Parse, override, resolve and validate a scenario text. Every finding is returned at once:
/// syntax errors (the first), unknown keys, wrong types, non-finite numbers, bad overrides,
/// then, if the structure is sound, the physical and geometric checks of [`validate()`].
pub fn from_str(text: &str, origin: &str, overrides: &[String]) -> Result<Loaded, ScenarioError> {
    let fail = |diagnostics: Vec<Diagnostic>| ScenarioError {
        origin: origin.to_string(),
        source: text.to_string(),
        diagnostics: finish(diagnostics),
    };
    let doc = match toml_edit::Document::parse(text) {
        Ok(doc) => doc,
        Err(e) => return Err(fail(vec![syntax_error(text, &e)])),
    };
    let mut ids = Ids::default();
    let mut root = Node::table(String::new(), None, Src::File, &mut ids);
    if let Some(Node { val: Val::Table(t), .. }) = Node::from_item(doc.as_item(), String::new(), Src::File, 0, &mut ids)
    {
        root.val = Val::Table(t);
    }
    let mut diags = Vec::new();
    for (i, o) in overrides.iter().enumerate() {
        if let Err(d) = apply_set(&mut root, i, o, &mut ids) {
            diags.push(d);
        }
    }
    let set_of = |src: Src| match src {
        Src::File => None,
        Src::Set(i) => overrides.get(i).cloned(),
    };

    // Numbers TOML accepts but no parameter can be: nan, inf.
    root.walk(&mut |n| {
        if let Val::Float(f) = n.val {
            if !f.is_finite() {
                diags.push(
                    Diagnostic::error(&n.path, format!("must be a finite number, got {}", toml_float(f)))
                        .at(n.span.clone(), set_of(n.src)),
                );
            }
        }
    });

    // Read the scenario, taking out what fails and trying again, to report every structural error.
    let mut removed: Vec<(usize, String)> = Vec::new();
    let mut only_unknown_keys = true;
    let mut scenario = None;
    for _ in 0..=MAX_DIAGNOSTICS {
        match Scenario::deserialize(De(&root)) {
            Ok(s) => {
                scenario = Some(s);
                break;
            }
            Err(e) => {
                let Some(at) = e.at.clone() else {
                    diags.push(Diagnostic::error("", e.to_string()));
                    break;
                };
                let consequence = matches!(&e.kind, Kind::MissingField(f)
                    if removed.iter().any(|(id, k)| *id == at.id && k == f));
                if !consequence {
                    if !matches!(e.kind, Kind::UnknownField { .. }) {
                        only_unknown_keys = false;
                    }
                    diags.push(structural(&root, &e).at(at.span.clone(), set_of(at.src)));
                }
                let Some(target) = repair_target(&root, &e) else { break };
                if let Some(parent) = root.parent_of(target) {
                    if let Val::Table(t) = &parent.val {
                        if let Some(en) = t.iter().find(|en| en.node.id == target) {
                            removed.push((parent.id, en.key.clone()));
                        }
                    }
                }
                if !root.remove(target) {
                    break;
                }
            }
        }
    }
    let Some(scenario) = scenario else { return Err(fail(diags)) };
    if !only_unknown_keys {
        return Err(fail(diags));
    }
    let scenario = scenario.resolve();
    let reported: Vec<String> = diags.iter().map(|d| d.key.clone()).collect();
    for d in validate(&scenario) {
        // A non-finite number was already reported at its key.
        if reported.iter().any(|k| !k.is_empty() && (d.key == *k || k.starts_with(&format!("{}.", d.key)))) {
            continue;
        }
        let (mut span, mut src) = locate_key(&root, &d.key);
        if span.is_none() {
            // A geometric finding names the obstacle's key in parentheses: when the robot's key
            // is not written, show the obstacle's line instead.
            if let Some(k) = d.message.split('(').nth(1).and_then(|r| r.split(')').next()) {
                if k.starts_with("obstacles[") {
                    (span, src) = locate_key(&root, k);
                }
            }
        }
        let set = src.and_then(set_of);
        diags.push(d.at(span, set));
    }
    if diags.iter().any(|d| d.severity == Severity::Error) {
        return Err(fail(diags));
    }
    Ok(Loaded { scenario, warnings: diags, origin: origin.to_string(), source: text.to_string() })
}

/// Errors first, at most [`MAX_DIAGNOSTICS`] of them.
fn finish(mut diags: Vec<Diagnostic>) -> Vec<Diagnostic> {
    diags.sort_by_key(|d| d.severity != Severity::Error);
    if diags.len() > MAX_DIAGNOSTICS {
        let more = diags.len() - MAX_DIAGNOSTICS;
        diags.truncate(MAX_DIAGNOSTICS);
        diags.push(Diagnostic::error("", format!("... and {more} more findings; fix the ones above first")));
    }
    diags
}

fn syntax_error(text: &str, e: &toml_edit::TomlError) -> Diagnostic {
    let raw = e.message().trim().to_string();
    let span = e.span();
    let at = span.as_ref().map_or(0, |s| floor_boundary(text, s.start));
    let rest = text.get(at..).unwrap_or("");
    let line_start = text.get(..at).and_then(|t| t.rfind('\n')).map_or(0, |i| i + 1);
    let line = text.get(line_start..).and_then(|t| t.lines().next()).unwrap_or("");
    let before = text.get(line_start..at).unwrap_or("").trim_end();
    let token: String =
        rest.chars().take_while(|c| !c.is_whitespace() && !matches!(c, ',' | ']' | '}' | '#')).collect();
    let mut msg = format!("TOML syntax error: {raw}");
    if before.ends_with('=')
        && rest.lines().next().is_none_or(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        msg = "TOML syntax error: a value is missing after `=`\nwrite e.g. `mass = 10.0`".into();
    } else if raw.contains("must be quoted") {
        msg.push_str(&format!("\nwrite strings in double quotes: \"{}\"", token.trim_matches('\'')));
    } else if raw.contains("basic string") || raw.contains("literal string") {
        msg.push_str("\nthe string is not closed: end it with a `\"` on the same line");
    } else if raw.contains("duplicate key") {
        if line.trim_start().starts_with('[') {
            msg.push_str(&format!("\nthe table `{}` appears twice; merge the two into one", line.trim()));
        } else {
            msg.push_str("\neach key may appear once per table; remove one of the two");
        }
    } else if raw.contains("float") || raw.contains("integer") {
        msg.push_str("\nnumbers are written like `10`, `-0.5`, `1e-3`");
    } else if raw.contains("unclosed table") {
        msg.push_str("\nclose the header with `]` on the same line: `[robot]`");
    } else if raw.contains("unclosed array") {
        msg.push_str("\nclose the array with `]`: `[1.0, 2.0]`");
    } else if raw.contains("key") || raw.contains("`=`") {
        msg.push_str("\neach line is `key = value` (e.g. `mass = 10.0`), a `[table]` header, or a `# comment`");
    }
    Diagnostic::error("", msg).at(span, None)
}

/// The nearest of `candidates` to `word`, if it is near enough to be what was meant.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = word.to_ascii_lowercase();
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        let lev = strsim::levenshtein(&lower, c);
        let jw = strsim::jaro_winkler(&lower, c);
        let near = lev <= 2.max(c.chars().count() / 3) || jw >= 0.85;
        if !near {
            continue;
        }
        let score = jw - 0.1 * lev as f64;
        if best.is_none_or(|(_, s)| score > s) {
            best = Some((c, score));
        }
    }
    best.map(|(c, _)| c)
}

fn list(items: &[&str]) -> String {
    items.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ")
}

/// `[robot]`, `obstacles[0]`, or "the top level".
fn table_name(path: &str) -> String {
    if path.is_empty() {
        "the top level".into()
    } else if path.ends_with(']') {
        format!("`{path}`")
    } else {
        format!("`[{path}]`")
    }
}

/// The schema's name of a path: indices become `[]`.
fn generic_path(path: &str) -> String {
    let mut out = String::new();
    let mut in_idx = false;
    for c in path.chars() {
        match c {
            '[' => {
                in_idx = true;
                out.push_str("[]");
            }
            ']' => in_idx = false,
            c if !in_idx => out.push(c),
            _ => {}
        }
    }
    out
}

/// The `kind = "..."` of a table node, if any.
fn kind_of(node: &Node) -> Option<&str> {
    match node.entry("kind").map(|e| &e.node.val) {
        Some(Val::Str(s)) => Some(s.as_str()),
        _ => None,
    }
}

/// The message of a structural (deserialization) error.
fn structural(root: &Node, e: &DeError) -> Diagnostic {
    let Some(at) = &e.at else { return Diagnostic::error("", e.to_string()) };
    let node = root.find(at.id);
    let parent = root.parent_of(at.id);
    let parent_path = parent.map_or(String::new(), |p| p.path.clone());
    match &e.kind {
        Kind::UnknownField { field, expected } => {
            let mut msg = format!("unknown key `{field}` in {}", table_name(&parent_path));
            let variant = parent.and_then(kind_of);
            if let Some(s) = did_you_mean(field, expected.iter().copied()) {
                msg.push_str(&format!("; did you mean `{s}`?"));
            } else if let Some(elsewhere) = elsewhere(field, &parent_path) {
                msg.push_str(&format!("; `{field}` belongs in {elsewhere}"));
                if elsewhere.contains("the top level") {
                    msg.push_str(" (top-level keys go before the first `[table]` header)");
                }
            }
            match variant {
                Some(v) => msg.push_str(&format!("\nthe keys of a `{v}` are: `kind`, {}", list(expected))),
                None => msg.push_str(&format!("\nthe keys of {} are: {}", table_name(&parent_path), list(expected))),
            }
            Diagnostic::error(&at.path, msg)
        }
        Kind::UnknownVariant { variant, expected } => {
            let is_kind = node.is_some_and(|n| n.path.ends_with(".kind") || n.path == "kind");
            let what = if is_kind { "kind" } else { "value" };
            let mut msg = format!("unknown {what} `{variant}`");
            if let Some(s) = did_you_mean(variant, expected.iter().copied()) {
                msg.push_str(&format!("; did you mean `{s}`?"));
            }
            let of = if is_kind { format!(" of {}", table_name(&generic_path(&parent_path))) } else { String::new() };
            msg.push_str(&format!("\nthe {what}s{of} are: {}", list(expected)));
            Diagnostic::error(&at.path, msg)
        }
        Kind::MissingField(f) => {
            let mut msg = format!("missing key `{f}` in {}", table_name(&at.path));
            if *f == "kind" {
                let kinds = known_keys()
                    .iter()
                    .find(|k| k.path == child_path(&generic_path(&at.path), "kind"))
                    .map(|k| list(&k.values))
                    .unwrap_or_default();
                msg.push_str(&format!("\nsay which kind it is, e.g. `kind = \"...\"`; the kinds are: {kinds}"));
            } else if let Some(v) = node.and_then(kind_of) {
                msg.push_str(&format!("\na `{v}` needs `{f}`"));
            }
            Diagnostic::error(&at.path, msg)
        }
        Kind::InvalidType { unexp, exp } | Kind::InvalidValue { unexp, exp } => {
            let found = node.map_or_else(|| describe_lit(unexp), Node::describe);
            let want = schema::humanize_expected(exp);
            let mut msg = format!("expected {want}, found {found}");
            if let (Some(Val::Str(s)), true) = (node.map(|n| &n.val), want.contains("number")) {
                if s.trim().parse::<f64>().is_ok() {
                    msg.push_str(&format!("\nwrite numbers without quotes: {}", s.trim()));
                }
            }
            let values = known_keys().iter().find(|k| k.path == generic_path(&at.path)).map(|k| &k.values);
            if let Some(values) = values.filter(|v| !v.is_empty()) {
                msg.push_str(&format!("\nthe values are: {}", list(values)));
            }
            if matches!((node.map(|n| &n.val), exp.as_str()), (Some(Val::Float(_)), e) if e.starts_with('u') || e.starts_with('i'))
            {
                msg.push_str("\nthis key takes a whole number, without a decimal point");
            }
            Diagnostic::error(&at.path, msg)
        }
        Kind::InvalidLength { len, exp } => {
            let want = known_keys()
                .iter()
                .find(|k| k.path == generic_path(&at.path))
                .map_or_else(|| schema::humanize_expected(exp), |k| format!("an {}", k.expected));
            let s = if *len == 1 { "" } else { "s" };
            Diagnostic::error(&at.path, format!("expected {want}, found an array of {len} element{s}"))
        }
        Kind::Custom(m) => Diagnostic::error(&at.path, m.clone()),
    }
}

fn describe_lit(l: &Lit) -> String {
    match l {
        Lit::Bool(b) => format!("`{b}`"),
        Lit::Int(i) => format!("the integer {i}"),
        Lit::Float(f) => format!("the number {f}"),
        Lit::Str(s) => format!("the string {s:?}"),
        Lit::Seq => "an array".into(),
        Lit::Map => "a table".into(),
        Lit::Other(o) => o.clone(),
    }
}

/// Where else a key (or table) of this name is valid, as `[table]` (for "belongs in").
fn elsewhere(field: &str, here: &str) -> Option<String> {
    let here = generic_path(here);
    let mut hits: Vec<String> = Vec::new();
    for k in known_keys() {
        // Every prefix of a known path is a (parent, name) pair: `obstacles[].kind` gives
        // ("", "obstacles") and ("obstacles[]", "kind").
        let mut parent = String::new();
        for seg in k.path.split('.') {
            let name = seg.trim_end_matches("[]");
            if name == field && parent != here {
                let t = table_name(&parent);
                if !hits.contains(&t) {
                    hits.push(t);
                }
            }
            parent = child_path(&parent, name);
            if seg.ends_with("[]") {
                parent.push_str("[]");
            }
        }
    }
    if hits.is_empty() {
        None
    } else {
        Some(hits.join(" or "))
    }
}

/// The node to take out after an error, so that reading can go on.
fn repair_target(root: &Node, e: &DeError) -> Option<usize> {
    let at = e.at.as_ref()?;
    let node = root.find(at.id)?;
    match &e.kind {
        Kind::UnknownField { .. } => Some(at.id),
        Kind::UnknownVariant { .. } => {
            // An unknown `kind` makes the whole table unreadable.
            let parent = root.parent_of(at.id);
            match parent {
                Some(p) if p.entry("kind").is_some_and(|en| en.node.id == at.id) && p.id != root.id => Some(p.id),
                _ => Some(at.id),
            }
        }
        Kind::MissingField(_) => (node.id != root.id).then_some(node.id),
        _ => {
            // A bad value: take out the whole key, not just one element of an array of numbers.
            let mut id = at.id;
            while let Some(p) = root.parent_of(id) {
                let elem_is_table = root.find(id).is_some_and(|n| matches!(n.val, Val::Table(_)));
                if matches!(p.val, Val::Array(_)) && !elem_is_table && p.id != root.id {
                    id = p.id;
                } else {
                    break;
                }
            }
            (id != root.id).then_some(id)
        }
    }
}

/// The span and source of the value at a dotted key path, or of its nearest written parent.
fn locate_key(root: &Node, key: &str) -> (Option<Range<usize>>, Option<Src>) {
    let Ok(parts) = split_path(key) else { return (None, None) };
    let mut cur = root;
    let mut best: (Option<Range<usize>>, Option<Src>) = (None, None);
    for (name, idx) in &parts {
        let Some(e) = cur.entry(name) else { break };
        let span = e.node.span.clone().or(e.key_span.clone());
        if span.is_some() {
            best = (span, Some(e.node.src));
        }
        cur = &e.node;
        if let Some(j) = idx {
            match &cur.val {
                Val::Array(a) => match a.get(*j) {
                    Some(n) => {
                        if n.span.is_some() {
                            best = (n.span.clone(), Some(n.src));
                        }
                        cur = n;
                    }
                    None => break,
                },
                _ => break,
            }
        }
    }
    best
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
        let mut msg = format!("no shipped scenario named `{name_or_path}` and no such file");
        if let Some(s) = did_you_mean(name_or_path, shipped::names()) {
            msg.push_str(&format!("; did you mean `{s}`?"));
        }
        msg.push_str(&format!("\nshipped scenarios: {}", shipped::names().join(", ")));
        return Err(ScenarioError {
            origin: name_or_path.to_string(),
            source: String::new(),
            diagnostics: vec![Diagnostic::error("", msg)],
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        origin: name_or_path.to_string(),
        source: String::new(),
        diagnostics: vec![Diagnostic::error("", format!("cannot read the file: {e}"))],
    })?;
    from_str(&text, name_or_path, overrides)
}

/// Deepest `--set` key path accepted (the deepest scenario key has four parts).
const MAX_SET_DEPTH: usize = 32;

/// Apply one `--set key.path=value` (the `i`-th) to the tree. The value is read as a TOML value
/// (`1.5`, `true`, `[1, 2]`, `"text"`, `{ kind = "circle", ... }`); anything that is not one
/// is taken as a string, so `--set controller.law=pd` works without quotes.
fn apply_set(root: &mut Node, i: usize, arg: &str, ids: &mut Ids) -> Result<(), Diagnostic> {
    const PREFIX: usize = "--set ".len();
    let set = Some(arg.to_string());
    let Some((key_raw, value_raw)) = arg.split_once('=') else {
        return Err(Diagnostic::error("", "expected `--set key.path=value`, e.g. `--set robot.mass=12`")
            .at(Some(PREFIX..PREFIX + arg.len()), set));
    };
    let key_start = PREFIX + (key_raw.len() - key_raw.trim_start().len());
    let key = key_raw.trim();
    let value = value_raw.trim();
    let value_start = PREFIX + key_raw.len() + 1 + (value_raw.len() - value_raw.trim_start().len());
    if key.split('.').count() > MAX_SET_DEPTH {
        return Err(Diagnostic::error(
            "",
            format!("the key path has more than {MAX_SET_DEPTH} parts; no scenario key is that deep"),
        )
        .at(Some(key_start..key_start + key.len()), set));
    }
    // Segments with their spans in `--set <arg>`.
    let mut segs = Vec::new();
    let mut off = key_start;
    for part in key.split('.') {
        let span = off..off + part.len();
        off += part.len() + 1;
        let (name, idx) = match part.split_once('[') {
            Some((name, rest)) => {
                let idx = rest.strip_suffix(']').and_then(|s| s.trim().parse::<usize>().ok());
                match idx {
                    Some(j) => (name.trim(), Some(j)),
                    None => {
                        return Err(Diagnostic::error(
                            key,
                            format!("bad index in `{part}`; write e.g. `obstacles[0].radius` (indices start at 0)"),
                        )
                        .at(Some(span), set))
                    }
                }
            }
            None => (part.trim(), None),
        };
        if name.is_empty() {
            return Err(Diagnostic::error(key, "empty key segment; write e.g. `robot.mass`").at(Some(span), set));
        }
        segs.push((name.to_string(), idx, span));
    }
    // The value, with spans into `--set <arg>`.
    let wrapped = format!("v = {value}");
    let parsed = toml_edit::Document::parse(wrapped.as_str()).ok().and_then(|doc| {
        let t = doc.as_table();
        if t.len() != 1 {
            return None;
        }
        let item = t.get("v")?;
        (!matches!(item, toml_edit::Item::Table(_) | toml_edit::Item::ArrayOfTables(_)))
            .then(|| Node::from_item(item, String::new(), Src::Set(i), value_start.saturating_sub(4), ids))
            .flatten()
    });
    let mut value_node = parsed.unwrap_or_else(|| Node {
        val: Val::Str(value.to_string()),
        span: Some(value_start..value_start + value.len()),
        src: Src::Set(i),
        path: String::new(),
        id: ids.next(),
    });
    if value.is_empty() {
        return Err(Diagnostic::error(key, format!("no value after `=`; write e.g. `--set {key}=1.0`"))
            .at(Some(value_start..value_start), set));
    }

    let mut cur = root;
    let n = segs.len();
    for (k, (name, idx, span)) in segs.into_iter().enumerate() {
        let last = k + 1 == n;
        let path = child_path(&cur.path, &name);
        let cur_path = cur.path.clone();
        let Val::Table(entries) = &mut cur.val else {
            return Err(Diagnostic::error(
                &cur_path,
                format!("`{cur_path}` is a value, not a table, so it has no `{name}`"),
            )
            .at(Some(span), set));
        };
        let mut found = entries.iter().position(|e| e.key == name);
        if found.is_none() && !(last && idx.is_none()) {
            // Not written: start from the default, so that `--set reference.speed=0.3` or
            // `--set obstacles[0].radius=0.4` changes one value of it rather than replacing it.
            if let Some(node) = default_node(&path, ids) {
                entries.push(Entry { key: name.clone(), key_span: None, key_src: Src::File, node });
                found = Some(entries.len() - 1);
            }
        }
        let pos = match found {
            Some(p) => p,
            None => {
                if idx.is_some() {
                    return Err(Diagnostic::error(
                        &path,
                        format!(
                            "`{path}` is not written in the scenario, so it has no elements to change; \
                             set the whole list instead, e.g. `--set '{path}=[...]'`"
                        ),
                    )
                    .at(Some(span), set));
                }
                if !last {
                    if let Some(k) = known_keys().iter().find(|k| k.path == generic_path(&path)) {
                        if !k.expected.is_empty() {
                            return Err(Diagnostic::error(
                                &path,
                                format!(
                                    "`{path}` is a value ({}), not a table, so it has no keys below it",
                                    k.expected
                                ),
                            )
                            .at(Some(span), set));
                        }
                    }
                }
                let node = if last {
                    relabel(&mut value_node, &path);
                    std::mem::replace(&mut value_node, Node::table(String::new(), None, Src::Set(i), ids))
                } else {
                    Node::table(path.clone(), Some(span.clone()), Src::Set(i), ids)
                };
                entries.push(Entry { key: name.clone(), key_span: Some(span.clone()), key_src: Src::Set(i), node });
                if last {
                    return Ok(());
                }
                entries.len() - 1
            }
        };
        let entry = &mut entries[pos];
        let target: &mut Node = match idx {
            None => &mut entry.node,
            Some(j) => {
                let Val::Array(a) = &mut entry.node.val else {
                    return Err(Diagnostic::error(
                        &path,
                        format!("`{path}` is not a list, so `[{j}]` cannot index it"),
                    )
                    .at(Some(span), set));
                };
                let len = a.len();
                match a.get_mut(j) {
                    Some(el) => el,
                    None => {
                        return Err(Diagnostic::error(
                            &path,
                            format!(
                                "`{path}` has {len} element{}, so index {j} is out of range (indices start at 0)",
                                if len == 1 { "" } else { "s" }
                            ),
                        )
                        .at(Some(span), set))
                    }
                }
            }
        };
        if last {
            let p = target.path.clone();
            relabel(&mut value_node, &p);
            *target = value_node;
            return Ok(());
        }
        cur = target;
    }
    Ok(())
}

/// The default scenario's value at `path` (a written path, e.g. `reference` or `obstacles`),
/// as a tree node that is marked as not written anywhere.
fn default_node(path: &str, ids: &mut Ids) -> Option<Node> {
    let text = toml::to_string(&Scenario::default()).ok()?;
    let doc = toml_edit::Document::parse(text.as_str()).ok()?;
    let root = Node::from_item(doc.as_item(), String::new(), Src::File, 0, ids)?;
    let mut cur = &root;
    for (name, idx) in split_path(path).ok()? {
        cur = &cur.entry(&name)?.node;
        if let Some(j) = idx {
            match &cur.val {
                Val::Array(a) => cur = a.get(j)?,
                _ => return None,
            }
        }
    }
    let mut node = cur.clone();
    fn unspan(n: &mut Node, ids: &mut Ids) {
        n.span = None;
        n.id = ids.next();
        match &mut n.val {
            Val::Array(a) => a.iter_mut().for_each(|c| unspan(c, ids)),
            Val::Table(t) => t.iter_mut().for_each(|e| {
                e.key_span = None;
                unspan(&mut e.node, ids)
            }),
            _ => {}
        }
    }
    unspan(&mut node, ids);
    relabel(&mut node, path);
    Some(node)
}

/// Give a value node built for `--set` its place: `path` for it and its children.
fn relabel(node: &mut Node, path: &str) {
    node.path = path.to_string();
    match &mut node.val {
        Val::Array(a) => {
            for (j, el) in a.iter_mut().enumerate() {
                relabel(el, &format!("{path}[{j}]"));
            }
        }
        Val::Table(t) => {
            for e in t.iter_mut() {
                let p = child_path(path, &e.key);
                relabel(&mut e.node, &p);
            }
        }
        _ => {}
    }
}

/// Apply `key.path=value` overrides to a TOML text and return the new text (for tools that
/// want to show it; [`from_str`] applies overrides to its own tree, so that messages point at
/// the file's lines and the `--set` arguments). The value is parsed as a TOML value; a bare
/// word that is not valid TOML is taken as a string.
pub fn apply_overrides(text: &str, overrides: &[String]) -> Result<String, Vec<Diagnostic>> {
    let mut doc: toml_edit::DocumentMut =
        text.parse().map_err(|e: toml_edit::TomlError| vec![syntax_error(text, &e)])?;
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
        let Some(item) = cur.get_mut(name) else { return Err(format!("`{name}` cannot be set")) };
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
    let doc = toml_edit::Document::parse(source).ok()?;
    let mut ids = Ids::default();
    let root = Node::from_item(doc.as_item(), String::new(), Src::File, 0, &mut ids)?;
    locate_key(&root, key).0
}
