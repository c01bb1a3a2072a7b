//! The shared AST: tables of spanned values, in declaration order.
//!
//! Equality ignores spans and comments, so the TOML and `.spot` forms of one experiment
//! compare equal. Strings hold both quoted strings and `.spot`'s bare words and expressions
//! (`size = 5 * dim` is the string `5 * dim`, as TOML writes `size = "5 * dim"`); the checker
//! parses them as expressions where a key expects one.

pub use crate::span::Span;

#[derive(Debug, Clone)]
pub struct Node {
    pub kind: NodeKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum NodeKind {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Array(Vec<Node>),
    Table(Table),
}

impl PartialEq for Node {
    fn eq(&self, other: &Node) -> bool {
        self.kind == other.kind
    }
}

#[derive(Debug, Clone, Default)]
pub struct Table {
    pub entries: Vec<Entry>,
}

impl PartialEq for Table {
    fn eq(&self, other: &Table) -> bool {
        self.entries == other.entries
    }
}

#[derive(Debug, Clone)]
pub struct Entry {
    pub key: String,
    pub key_span: Span,
    pub value: Node,
    /// Whole-line comments just above the entry, without the `#`.
    pub comments: Vec<String>,
    /// A comment at the end of the entry's line.
    pub trailing: Option<String>,
    /// A comment at the end of the line that closes the entry's `{ … }` block (`.spot`),
    /// printed there again.
    pub closing: Option<String>,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Entry) -> bool {
        self.key == other.key && self.value == other.value
    }
}

impl Table {
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.entry(key).map(|e| &e.value)
    }

    pub fn entry(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == key)
    }

    pub fn entry_mut(&mut self, key: &str) -> Option<&mut Entry> {
        self.entries.iter_mut().find(|e| e.key == key)
    }
}

impl Node {
    pub fn new(kind: NodeKind, span: Span) -> Node {
        Node { kind, span }
    }

    pub fn as_table(&self) -> Option<&Table> {
        match &self.kind {
            NodeKind::Table(t) => Some(t),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match &self.kind {
            NodeKind::Str(s) => Some(s),
            _ => None,
        }
    }

    /// A number literal (integers widen).
    pub fn as_f64(&self) -> Option<f64> {
        match self.kind {
            NodeKind::Int(i) => Some(i as f64),
            NodeKind::Float(x) => Some(x),
            _ => None,
        }
    }

    /// What kind of value this is, in words, for "expected … found …" messages.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            NodeKind::Str(_) => "a string",
            NodeKind::Int(_) => "an integer",
            NodeKind::Float(_) => "a float",
            NodeKind::Bool(_) => "a boolean",
            NodeKind::Array(_) => "an array",
            NodeKind::Table(_) => "a table",
        }
    }
}

/// A parsed spec: the top-level table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Doc {
    pub root: Table,
    /// Comments before the first entry, kept by `fmt`.
    pub header: Vec<String>,
}
