//! A TOML document as a tree that remembers where every key and value was written (the file or
//! a `--set` argument), and a serde deserializer over it whose errors say which node failed.
//!
//! `toml::from_str` stops at the first error and, inside internally tagged enums such as
//! `[[obstacles]]`, can only point at the whole table. Deserializing from this tree instead
//! gives structured errors (the unknown key and the list of valid ones, the unexpected value
//! and the expected type) located at a node, so that [`super`] can report each one at its line,
//! suggest the nearest valid key, remove the offending node and try again: every error at once.

use std::fmt;
use std::ops::Range;

use serde::de::{self, DeserializeSeed, Expected, Unexpected, Visitor};

/// Where a node was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Src {
    /// In the scenario text.
    File,
    /// In the `--set` argument with this index.
    Set(usize),
}

/// One value of the document.
#[derive(Clone, Debug)]
pub(crate) struct Node {
    /// The value.
    pub val: Val,
    /// Byte range of the value (of the header for a `[table]`), in the text of `src`.
    pub span: Option<Range<usize>>,
    /// Where it was written.
    pub src: Src,
    /// Dotted path as the user would write it, e.g. `obstacles[1].radius`.
    pub path: String,
    /// Unique within a tree.
    pub id: usize,
}

/// The kinds of TOML values.
#[derive(Clone, Debug)]
pub(crate) enum Val {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Datetime(String),
    Array(Vec<Node>),
    Table(Vec<Entry>),
}

/// A key of a table and its value.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    pub key: String,
    /// Byte range of the key, in the text of `key_src`.
    pub key_span: Option<Range<usize>>,
    pub key_src: Src,
    pub node: Node,
}

/// `parent.key`, quoting the key when it is not a bare TOML key.
pub(crate) fn child_path(parent: &str, key: &str) -> String {
    let bare = !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let key = if bare { key.to_string() } else { format!("{key:?}") };
    if parent.is_empty() {
        key
    } else {
        format!("{parent}.{key}")
    }
}

/// Hands out node ids.
#[derive(Default)]
pub(crate) struct Ids(usize);

impl Ids {
    pub fn next(&mut self) -> usize {
        self.0 += 1;
        self.0
    }
}

impl Node {
    /// An empty table.
    pub fn table(path: String, span: Option<Range<usize>>, src: Src, ids: &mut Ids) -> Self {
        Node { val: Val::Table(Vec::new()), span, src, path, id: ids.next() }
    }

    /// Build from a parsed toml_edit item (`None` for `Item::None`). `shift` is added to every span.
    pub fn from_item(item: &toml_edit::Item, path: String, src: Src, shift: usize, ids: &mut Ids) -> Option<Self> {
        use toml_edit::Item;
        let sp = |s: Option<Range<usize>>| s.map(|r| r.start + shift..r.end + shift);
        Some(match item {
            Item::None => return None,
            Item::Value(v) => Self::from_value(v, path, src, shift, ids),
            Item::Table(t) => {
                let entries = Self::entries(t, &path, src, shift, ids);
                Node { val: Val::Table(entries), span: sp(t.span()), src, path, id: ids.next() }
            }
            Item::ArrayOfTables(a) => {
                let elems = a
                    .iter()
                    .enumerate()
                    .map(|(i, t)| {
                        let p = format!("{path}[{i}]");
                        let entries = Self::entries(t, &p, src, shift, ids);
                        Node { val: Val::Table(entries), span: sp(t.span()), src, path: p, id: ids.next() }
                    })
                    .collect();
                Node { val: Val::Array(elems), span: sp(a.span()), src, path, id: ids.next() }
            }
        })
    }

    fn entries(t: &dyn toml_edit::TableLike, path: &str, src: Src, shift: usize, ids: &mut Ids) -> Vec<Entry> {
        let mut out = Vec::new();
        for (k, item) in t.iter() {
            let key_span = t.get_key_value(k).and_then(|(key, _)| key.span()).map(|r| r.start + shift..r.end + shift);
            if let Some(node) = Self::from_item(item, child_path(path, k), src, shift, ids) {
                out.push(Entry { key: k.to_string(), key_span, key_src: src, node });
            }
        }
        out
    }

    fn from_value(v: &toml_edit::Value, path: String, src: Src, shift: usize, ids: &mut Ids) -> Self {
        use toml_edit::Value;
        let span = v.span().map(|r| r.start + shift..r.end + shift);
        let val = match v {
            Value::String(s) => Val::Str(s.value().clone()),
            Value::Integer(i) => Val::Int(*i.value()),
            Value::Float(f) => Val::Float(*f.value()),
            Value::Boolean(b) => Val::Bool(*b.value()),
            Value::Datetime(d) => Val::Datetime(d.value().to_string()),
            Value::Array(a) => Val::Array(
                a.iter()
                    .enumerate()
                    .map(|(i, e)| Self::from_value(e, format!("{path}[{i}]"), src, shift, ids))
                    .collect(),
            ),
            Value::InlineTable(t) => Val::Table(Self::entries(t, &path, src, shift, ids)),
        };
        Node { val, span, src, path, id: ids.next() }
    }

    /// The node with this id, anywhere below (or at) `self`.
    pub fn find(&self, id: usize) -> Option<&Node> {
        if self.id == id {
            return Some(self);
        }
        self.children().find_map(|c| c.find(id))
    }

    /// Direct children.
    pub fn children(&self) -> Box<dyn Iterator<Item = &Node> + '_> {
        match &self.val {
            Val::Array(a) => Box::new(a.iter()),
            Val::Table(t) => Box::new(t.iter().map(|e| &e.node)),
            _ => Box::new(std::iter::empty()),
        }
    }

    /// The entry `key` of a table node.
    pub fn entry(&self, key: &str) -> Option<&Entry> {
        match &self.val {
            Val::Table(t) => t.iter().find(|e| e.key == key),
            _ => None,
        }
    }

    /// Remove the node `id` from below `self`: its table entry, or its array element.
    /// Returns whether it was found.
    pub fn remove(&mut self, id: usize) -> bool {
        match &mut self.val {
            Val::Array(a) => {
                if let Some(i) = a.iter().position(|n| n.id == id) {
                    a.remove(i);
                    return true;
                }
                a.iter_mut().any(|n| n.remove(id))
            }
            Val::Table(t) => {
                if let Some(i) = t.iter().position(|e| e.node.id == id) {
                    t.remove(i);
                    return true;
                }
                t.iter_mut().any(|e| e.node.remove(id))
            }
            _ => false,
        }
    }

    /// The id of the parent of node `id`, if it is below `self`.
    pub fn parent_of(&self, id: usize) -> Option<&Node> {
        if self.children().any(|c| c.id == id) {
            return Some(self);
        }
        self.children().find_map(|c| c.parent_of(id))
    }

    /// Every node below and at `self`, depth first.
    pub fn walk<'a>(&'a self, f: &mut dyn FnMut(&'a Node)) {
        f(self);
        for c in self.children() {
            c.walk(f);
        }
    }

    /// A short description of the value, for messages.
    pub fn describe(&self) -> String {
        match &self.val {
            Val::Str(s) => format!("the string {s:?}"),
            Val::Int(i) => format!("the integer {i}"),
            Val::Float(f) => format!("the number {f}"),
            Val::Bool(b) => format!("`{b}`"),
            Val::Datetime(d) => format!("the date-time {d}"),
            Val::Array(_) => "an array".into(),
            Val::Table(_) => "a table".into(),
        }
    }
}

/// An unexpected value, as serde reports it, owned.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Lit {
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    Seq,
    Map,
    Other(String),
}

impl Lit {
    fn from(u: Unexpected<'_>) -> Self {
        match u {
            Unexpected::Bool(b) => Lit::Bool(b),
            Unexpected::Unsigned(u) => Lit::Int(u as i128),
            Unexpected::Signed(i) => Lit::Int(i as i128),
            Unexpected::Float(f) => Lit::Float(f),
            Unexpected::Char(c) => Lit::Str(c.to_string()),
            Unexpected::Str(s) => Lit::Str(s.to_string()),
            Unexpected::Seq => Lit::Seq,
            Unexpected::Map => Lit::Map,
            other => Lit::Other(other.to_string()),
        }
    }

    /// Whether `node` holds this value.
    fn matches(&self, node: &Node) -> bool {
        match (self, &node.val) {
            (Lit::Bool(a), Val::Bool(b)) => a == b,
            (Lit::Int(a), Val::Int(b)) => *a == *b as i128,
            (Lit::Float(a), Val::Float(b)) => a.to_bits() == b.to_bits(),
            (Lit::Str(a), Val::Str(b)) => a == b,
            (Lit::Str(a), Val::Datetime(b)) => a == b,
            (Lit::Seq, Val::Array(_)) => true,
            (Lit::Map, Val::Table(_)) => true,
            _ => false,
        }
    }
}

/// What went wrong, structured.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Kind {
    UnknownField { field: String, expected: &'static [&'static str] },
    UnknownVariant { variant: String, expected: &'static [&'static str] },
    MissingField(&'static str),
    InvalidType { unexp: Lit, exp: String },
    InvalidValue { unexp: Lit, exp: String },
    InvalidLength { len: usize, exp: String },
    Custom(String),
}

/// Where an error is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct At {
    /// Dotted key path.
    pub path: String,
    /// The node the error is about (for an unknown key: the key's value).
    pub id: usize,
    /// Span of what to underline (the key for an unknown key, else the value), in `src`'s text.
    pub span: Option<Range<usize>>,
    pub src: Src,
}

/// A deserialization error and, once known, the node it is about.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DeError {
    pub kind: Kind,
    pub at: Option<At>,
}

impl DeError {
    fn new(kind: Kind) -> Self {
        DeError { kind, at: None }
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            Kind::UnknownField { field, .. } => write!(f, "unknown field `{field}`"),
            Kind::UnknownVariant { variant, .. } => write!(f, "unknown variant `{variant}`"),
            Kind::MissingField(m) => write!(f, "missing field `{m}`"),
            Kind::InvalidType { unexp, exp } => write!(f, "invalid type: {unexp:?}, expected {exp}"),
            Kind::InvalidValue { unexp, exp } => write!(f, "invalid value: {unexp:?}, expected {exp}"),
            Kind::InvalidLength { len, exp } => write!(f, "invalid length {len}, expected {exp}"),
            Kind::Custom(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::new(Kind::Custom(msg.to_string()))
    }
    fn invalid_type(unexp: Unexpected<'_>, exp: &dyn Expected) -> Self {
        DeError::new(Kind::InvalidType { unexp: Lit::from(unexp), exp: exp.to_string() })
    }
    fn invalid_value(unexp: Unexpected<'_>, exp: &dyn Expected) -> Self {
        DeError::new(Kind::InvalidValue { unexp: Lit::from(unexp), exp: exp.to_string() })
    }
    fn invalid_length(len: usize, exp: &dyn Expected) -> Self {
        DeError::new(Kind::InvalidLength { len, exp: exp.to_string() })
    }
    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(Kind::UnknownVariant { variant: variant.to_string(), expected })
    }
    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(Kind::UnknownField { field: field.to_string(), expected })
    }
    fn missing_field(field: &'static str) -> Self {
        DeError::new(Kind::MissingField(field))
    }
}

fn at_node(n: &Node) -> At {
    At { path: n.path.clone(), id: n.id, span: n.span.clone(), src: n.src }
}

fn at_key(e: &Entry) -> At {
    At { path: e.node.path.clone(), id: e.node.id, span: e.key_span.clone().or(e.node.span.clone()), src: e.key_src }
}

/// Give an error that surfaced at `node` without a location one: the most precise node below
/// `node` that it can be about (serde buffers internally tagged enums, so errors from inside
/// `[[obstacles]]` arrive here without one), else `node` itself. Among several candidates the
/// deepest is taken: errors arise at leaves.
fn locate(node: &Node, mut e: DeError) -> DeError {
    if e.at.is_some() {
        return e;
    }
    let is: Box<dyn Fn(&Node) -> bool + '_> = match &e.kind {
        Kind::UnknownField { field, .. } => {
            if let Some(en) = node.entry(field) {
                e.at = Some(at_key(en));
                return e;
            }
            Box::new(|_| false)
        }
        Kind::InvalidType { unexp, .. } | Kind::InvalidValue { unexp, .. } => Box::new(move |n| unexp.matches(n)),
        Kind::InvalidLength { len, .. } => Box::new(move |n| matches!(&n.val, Val::Array(a) if a.len() == *len)),
        // A string with that value, or a one-key table `{ variant = ... }`.
        Kind::UnknownVariant { variant, .. } => Box::new(move |n| match &n.val {
            Val::Str(s) => s == variant,
            Val::Table(t) => t.len() == 1 && t[0].key == *variant,
            _ => false,
        }),
        _ => Box::new(|_| false),
    };
    let mut best: Option<(usize, &Node)> = None;
    fn deepest<'a>(n: &'a Node, depth: usize, is: &dyn Fn(&Node) -> bool, best: &mut Option<(usize, &'a Node)>) {
        if is(n) && best.is_none_or(|(d, _)| depth > d) {
            *best = Some((depth, n));
        }
        for c in n.children() {
            deepest(c, depth + 1, is, best);
        }
    }
    for c in node.children() {
        deepest(c, 1, &*is, &mut best);
    }
    let found = best.map(|(_, n)| at_node(n));
    drop(is);
    e.at = Some(found.unwrap_or_else(|| at_node(node)));
    e
}

/// Deserializes one node.
pub(crate) struct De<'a>(pub &'a Node);

impl<'de> de::Deserializer<'de> for De<'de> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        let node = self.0;
        let exp = (&visitor as &dyn Expected).to_string();
        let r = match &node.val {
            Val::Str(s) => visitor.visit_borrowed_str(s),
            Val::Int(i) => visitor.visit_i64(*i),
            Val::Float(f) => visitor.visit_f64(*f),
            Val::Bool(b) => visitor.visit_bool(*b),
            Val::Datetime(_) => Err(de::Error::invalid_type(Unexpected::Other("a date-time"), &visitor)),
            Val::Array(a) => {
                let mut seq = SeqAcc { it: a.iter() };
                match visitor.visit_seq(&mut seq) {
                    Ok(_) if seq.it.len() > 0 => Err(DeError::new(Kind::InvalidLength { len: a.len(), exp })),
                    r => r,
                }
            }
            Val::Table(t) => visitor.visit_map(MapAcc { it: t.iter(), cur: None }),
        };
        r.map_err(|e| locate(node, e))
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        let node = self.0;
        visitor.visit_some(self).map_err(|e| locate(node, e))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(self, _: &'static str, visitor: V) -> Result<V::Value, DeError> {
        let node = self.0;
        visitor.visit_newtype_struct(self).map_err(|e| locate(node, e))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        let node = self.0;
        match &node.val {
            Val::Str(_) => visitor.visit_enum(UnitEnum(node)).map_err(|e| locate(node, e)),
            _ => self.deserialize_any(visitor),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct identifier
    }
}

struct SeqAcc<'a> {
    it: std::slice::Iter<'a, Node>,
}

impl<'de> de::SeqAccess<'de> for &mut SeqAcc<'de> {
    type Error = DeError;
    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, DeError> {
        match self.it.next() {
            Some(n) => seed.deserialize(De(n)).map(Some).map_err(|e| locate(n, e)),
            None => Ok(None),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.it.len())
    }
}

struct MapAcc<'a> {
    it: std::slice::Iter<'a, Entry>,
    cur: Option<&'a Entry>,
}

impl<'de> de::MapAccess<'de> for MapAcc<'de> {
    type Error = DeError;
    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, DeError> {
        match self.it.next() {
            Some(e) => {
                self.cur = Some(e);
                let key = de::value::BorrowedStrDeserializer::<DeError>::new(e.key.as_str());
                seed.deserialize(key).map(Some).map_err(|mut err| {
                    if err.at.is_none() {
                        err.at = Some(at_key(e));
                    }
                    err
                })
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, DeError> {
        match self.cur.take() {
            Some(e) => seed.deserialize(De(&e.node)).map_err(|err| locate(&e.node, err)),
            None => Err(de::Error::custom("a value was asked for before its key")),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.it.len())
    }
}

struct UnitEnum<'a>(&'a Node);

impl<'de> de::EnumAccess<'de> for UnitEnum<'de> {
    type Error = DeError;
    type Variant = Self;
    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Self), DeError> {
        let Val::Str(s) = &self.0.val else {
            return Err(de::Error::invalid_type(Unexpected::Other(&self.0.describe()), &"a string"));
        };
        let key = de::value::BorrowedStrDeserializer::<DeError>::new(s.as_str());
        let v = seed.deserialize(key)?;
        Ok((v, self))
    }
}

impl<'de> de::VariantAccess<'de> for UnitEnum<'de> {
    type Error = DeError;
    fn unit_variant(self) -> Result<(), DeError> {
        Ok(())
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, _: T) -> Result<T::Value, DeError> {
        Err(de::Error::invalid_type(Unexpected::UnitVariant, &"a table"))
    }
    fn tuple_variant<V: Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value, DeError> {
        Err(de::Error::invalid_type(Unexpected::UnitVariant, &"an array"))
    }
    fn struct_variant<V: Visitor<'de>>(self, _: &'static [&'static str], _: V) -> Result<V::Value, DeError> {
        Err(de::Error::invalid_type(Unexpected::UnitVariant, &"a table"))
    }
}
