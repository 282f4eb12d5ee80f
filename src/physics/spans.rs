//! physics/spans: where each key of a TOML model file was written.
//!
//! Owns: the index from key paths (`strings.k`, `struts.pairs[2][1]`) to byte spans, built by
//! deserializing the text once more into a tree of `toml::Spanned` nodes, so validation errors
//! can point at the exact value. Data only; no physics.

use crate::source::{FileId, Span};
use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use toml::Spanned;

/// A key path and the span of its value.
#[derive(Clone, Debug)]
pub struct SpanIndex {
    entries: Vec<(String, Span)>,
    whole: Span,
}

impl SpanIndex {
    /// Indexes `text` (already known to be valid TOML) in file `file`.
    pub fn build(file: FileId, text: &str) -> SpanIndex {
        let whole = Span::new(file, 0, text.len());
        let mut entries = Vec::new();
        if let Ok(Node::Table(items)) = toml::from_str::<Node>(text) {
            for (key, v) in items {
                walk(file, key, v, &mut entries);
            }
        }
        SpanIndex { entries, whole }
    }

    /// The span of `path`, or of its nearest written ancestor, or the file start.
    pub fn lookup(&self, path: &str) -> Span {
        let mut p = path.to_string();
        loop {
            if let Some((_, s)) = self.entries.iter().find(|(k, _)| *k == p) {
                return *s;
            }
            match parent(&p) {
                Some(q) => p = q,
                None => return Span::new(self.whole.file, 0, 0),
            }
        }
    }
}

/// The parent of a key path: `a.b[3]` → `a.b`, `a.b` → `a`, `a` → none.
pub fn parent(path: &str) -> Option<String> {
    let cut = path.rfind(['.', '['])?;
    Some(path[..cut].to_string())
}

/// Whether `a` equals `b` or is an ancestor of it.
pub fn is_prefix(a: &str, b: &str) -> bool {
    b == a || (b.starts_with(a) && matches!(b.as_bytes().get(a.len()), Some(b'.') | Some(b'[')))
}

fn walk(file: FileId, path: String, v: Spanned<Node>, out: &mut Vec<(String, Span)>) {
    let r = v.span();
    out.push((path.clone(), Span::new(file, r.start, r.end)));
    match v.into_inner() {
        Node::Leaf => {}
        Node::Array(items) => {
            for (i, x) in items.into_iter().enumerate() {
                walk(file, format!("{path}[{i}]"), x, out);
            }
        }
        Node::Table(items) => {
            for (k, x) in items {
                walk(file, format!("{path}.{k}"), x, out);
            }
        }
    }
}

enum Node {
    Leaf,
    Array(Vec<Spanned<Node>>),
    Table(Vec<(String, Spanned<Node>)>),
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any TOML value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<Node, E> {
        Ok(Node::Leaf)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Node, E> {
        Ok(Node::Leaf)
    }
    fn visit_str<E>(self, _: &str) -> Result<Node, E> {
        Ok(Node::Leaf)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(x) = seq.next_element::<Spanned<Node>>()? {
            items.push(x);
        }
        Ok(Node::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            let v = map.next_value::<Spanned<Node>>()?;
            items.push((k, v));
        }
        Ok(Node::Table(items))
    }
}
