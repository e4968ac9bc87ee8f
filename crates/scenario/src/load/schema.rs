//! Every key a scenario file can hold, discovered from the `Scenario` type itself.
//!
//! No list of keys is kept by hand: the serde derive of [`Scenario`] knows them, and tells
//! them when asked to read a probe. A table holding only an impossible key makes a struct
//! answer "unknown field, expected one of ..."; a table without `kind` makes an internally
//! tagged enum answer "missing field `kind`", and an impossible `kind` lists its variants.
//! Walking down with such probes enumerates every key of every variant, so that a key that
//! another engineer adds tomorrow is documented-or-failing (`docs/scenario.md`'s test) and
//! can be suggested in "did you mean" messages.

use std::sync::OnceLock;

use serde::Deserialize;

use super::tree::{child_path, De, DeError, Entry, Ids, Kind, Node, Src, Val};
use crate::scenario::Scenario;

/// One key of the scenario format.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyDoc {
    /// Dotted path with `[]` for "any element of the list", e.g. `robot.mass` or `obstacles[].radius`.
    pub path: String,
    /// The TOML type expected: `number`, `integer`, `string`, `boolean`, `array of 2 numbers`, ...
    pub expected: String,
    /// For a key whose value is one of a fixed set of strings (`kind`, `controller.law`): that set.
    pub values: Vec<&'static str>,
    /// For a key that only some `kind`s have: those kinds (empty: every element has it).
    pub kinds: Vec<&'static str>,
}

const PROBE: &str = "\u{1}probe";

#[derive(Clone, Debug)]
enum Seg {
    /// Descend into the table entry with this key.
    Key(&'static str),
    /// Descend into the single element of an array.
    Elem,
    /// The current table also has `tag = variant`.
    Tag(&'static str, &'static str),
}

/// Build `{ seg0 = { seg1 = ... leaf } }`; returns the tree and the id of the leaf.
fn build(segs: &[Seg], leaf: Val, ids: &mut Ids) -> (Node, usize) {
    fn go(segs: &[Seg], path: String, leaf: Val, ids: &mut Ids, leaf_id: &mut usize) -> Node {
        let Some((first, rest)) = segs.split_first() else {
            let n = Node { val: leaf, span: None, src: Src::File, path, id: ids.next() };
            *leaf_id = n.id;
            return n;
        };
        match first {
            Seg::Key(k) => {
                let p = child_path(&path, k);
                let child = go(rest, p, leaf, ids, leaf_id);
                let entry = Entry { key: k.to_string(), key_span: None, key_src: Src::File, node: child };
                Node { val: Val::Table(vec![entry]), span: None, src: Src::File, path, id: ids.next() }
            }
            Seg::Elem => {
                let p = format!("{path}[0]");
                let child = go(rest, p, leaf, ids, leaf_id);
                Node { val: Val::Array(vec![child]), span: None, src: Src::File, path, id: ids.next() }
            }
            Seg::Tag(tag, variant) => {
                let mut n = go(rest, path.clone(), leaf, ids, leaf_id);
                let tag_node = Node {
                    val: Val::Str(variant.to_string()),
                    span: None,
                    src: Src::File,
                    path: child_path(&path, tag),
                    id: ids.next(),
                };
                let tag_entry = Entry { key: tag.to_string(), key_span: None, key_src: Src::File, node: tag_node };
                match &mut n.val {
                    Val::Table(t) => t.insert(0, tag_entry),
                    _ => n.val = Val::Table(vec![tag_entry]),
                }
                n
            }
        }
    }
    let mut leaf_id = 0;
    let root = go(segs, String::new(), leaf, ids, &mut leaf_id);
    (root, leaf_id)
}

/// Deserialize a probe; the error and whether it is about the probed node.
fn probe(segs: &[Seg], leaf: Val) -> Option<(DeError, bool)> {
    let mut ids = Ids::default();
    let (root, leaf_id) = build(segs, leaf, &mut ids);
    let err = Scenario::deserialize(De(&root)).err()?;
    let leaf = root.find(leaf_id);
    let here = match (&err.at, leaf) {
        (Some(at), Some(leaf)) => {
            at.id == leaf_id || leaf.children().any(|c| c.id == at.id || c.children().any(|g| g.id == at.id))
        }
        _ => false,
    };
    Some((err, here))
}

fn probe_table() -> Val {
    let n = Node { val: Val::Int(0), span: None, src: Src::File, path: String::new(), id: usize::MAX };
    Val::Table(vec![Entry { key: PROBE.into(), key_span: None, key_src: Src::File, node: n }])
}

fn probe_array(elem: Val) -> Val {
    Val::Array(vec![Node { val: elem, span: None, src: Src::File, path: String::new(), id: usize::MAX - 1 }])
}

fn display(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) => s = child_path(&s, k),
            Seg::Elem => s.push_str("[]"),
            Seg::Tag(..) => {}
        }
    }
    s
}

/// The user-facing name of a serde expectation.
pub(crate) fn humanize_expected(exp: &str) -> String {
    match exp {
        "f64" | "f32" => "a number".into(),
        "u64" | "u32" | "u16" | "u8" | "usize" => "a whole number (0 or more)".into(),
        "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".into(),
        "a boolean" => "`true` or `false`".into(),
        "a string" => "a string in quotes".into(),
        "a sequence" => "an array `[...]`".into(),
        e if e.starts_with("struct ") => "a table".into(),
        e if e.starts_with("internally tagged enum") => "a table with a `kind` key".into(),
        e if e.starts_with("enum ") || e.starts_with("variant identifier") => "a string".into(),
        e if e.starts_with("an array of length ") => format!("an array of {} numbers", &e[19..]),
        e => e.to_string(),
    }
}

fn short_type(exp: &str) -> String {
    match exp {
        "f64" | "f32" => "number".into(),
        "u64" | "u32" | "u16" | "u8" | "usize" => "integer >= 0".into(),
        "i64" | "i32" => "integer".into(),
        "a boolean" => "boolean".into(),
        "a string" => "string".into(),
        e if e.starts_with("enum ") => "string".into(),
        e => e.to_string(),
    }
}

fn explore(segs: &mut Vec<Seg>, kinds: &[&'static str], out: &mut Vec<KeyDoc>, depth: usize) {
    let push = |out: &mut Vec<KeyDoc>, path: String, expected: String, values: Vec<&'static str>| {
        if let Some(k) = out.iter_mut().find(|k| k.path == path) {
            for v in kinds {
                if !k.kinds.contains(v) {
                    k.kinds.push(v);
                }
            }
            for v in values {
                if !k.values.contains(&v) {
                    k.values.push(v);
                }
            }
        } else {
            out.push(KeyDoc { path, expected, values, kinds: kinds.to_vec() });
        }
    };
    if depth > 12 {
        return;
    }
    let Some((err, here)) = probe(segs, probe_table()) else { return };
    if !here {
        return;
    }
    match err.kind {
        Kind::UnknownField { expected, .. } => {
            for f in expected {
                segs.push(Seg::Key(f));
                explore(segs, kinds, out, depth + 1);
                segs.pop();
            }
        }
        Kind::MissingField(tag) => {
            // An internally tagged enum: list its kinds, then each kind's keys.
            segs.push(Seg::Tag(tag, PROBE));
            let variants = match probe(segs, probe_table()) {
                Some((DeError { kind: Kind::UnknownVariant { expected, .. }, .. }, _)) => expected,
                _ => &[],
            };
            segs.pop();
            let mut tag_path = display(segs);
            tag_path = child_path(&tag_path, tag);
            push(out, tag_path, "string".into(), variants.to_vec());
            for v in variants {
                segs.push(Seg::Tag(tag, v));
                if let Some((DeError { kind: Kind::UnknownField { expected, .. }, .. }, _)) = probe(segs, probe_table())
                {
                    for f in expected {
                        segs.push(Seg::Key(f));
                        explore(segs, &[v], out, depth + 1);
                        segs.pop();
                    }
                }
                segs.pop();
            }
        }
        Kind::UnknownVariant { expected, .. } => {
            // A unit enum read from a table as `{ variant = ... }`: a string with these values.
            push(out, display(segs), "string".into(), expected.to_vec());
        }
        Kind::InvalidType { exp, .. } => {
            // A value: an array (of tables, or of values), a unit enum, or a plain value.
            if exp == "a sequence" || exp.starts_with("an array") || exp.starts_with("a tuple") {
                let Some((inner, _)) = probe(segs, probe_array(probe_table())) else { return };
                match inner.kind {
                    Kind::UnknownField { .. } | Kind::MissingField(_) => {
                        segs.push(Seg::Elem);
                        explore(segs, kinds, out, depth + 1);
                        segs.pop();
                    }
                    Kind::InvalidType { exp: inner_exp, .. } => {
                        let values = match probe(segs, probe_array(Val::Str(PROBE.into()))) {
                            Some((DeError { kind: Kind::UnknownVariant { expected, .. }, .. }, _)) => expected.to_vec(),
                            _ => Vec::new(),
                        };
                        let what = match (
                            exp.strip_prefix("an array of length "),
                            inner_exp.strip_prefix("an array of length "),
                        ) {
                            (Some(n), _) => format!("array of {n} {}s", short_type(&inner_exp)),
                            (None, Some(n)) => format!("array of arrays of {n} numbers"),
                            (None, None) => format!("array of {}s", short_type(&inner_exp)),
                        };
                        push(out, display(segs), what, values);
                    }
                    _ => push(out, display(segs), "array".into(), Vec::new()),
                }
            } else {
                let values = match probe(segs, Val::Str(PROBE.into())) {
                    Some((DeError { kind: Kind::UnknownVariant { expected, .. }, .. }, true)) => expected.to_vec(),
                    _ => Vec::new(),
                };
                push(out, display(segs), short_type(&exp), values);
            }
        }
        _ => {}
    }
}

/// Every key of the scenario format, in the order of the `Scenario` type, every `kind` of
/// every list included.
pub fn keys() -> &'static [KeyDoc] {
    static KEYS: OnceLock<Vec<KeyDoc>> = OnceLock::new();
    KEYS.get_or_init(|| {
        let mut out = Vec::new();
        explore(&mut Vec::new(), &[], &mut out, 0);
        out
    })
}
