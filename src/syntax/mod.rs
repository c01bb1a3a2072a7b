//! Parsing: the TOML and `.spot` front ends, one AST.
//!
//! Both front ends lower their source into the same [`tree::Doc`]: nested tables of spanned
//! values, keyed as in the TOML form. The `.spot` sugar (`tune x : integer [1, 9]`,
//! `design lhd { … }`) becomes the entries the TOML form would hold, so the checker, the
//! formatter and the tests see one shape, and twins compare equal modulo spans.

pub mod comments;
pub mod expr;
pub mod print;
pub mod spot;
pub mod toml;
pub mod tree;

use crate::diagnostic::Diag;
pub use tree::{Doc, Entry, Node, NodeKind, Span, Table};

/// The two source forms of a spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Toml,
    Spot,
}

impl Format {
    /// The format a file name asks for, by extension.
    pub fn from_path(path: &std::path::Path) -> Option<Format> {
        match path.extension()?.to_str()? {
            "toml" => Some(Format::Toml),
            "spot" => Some(Format::Spot),
            _ => None,
        }
    }

    pub fn extension(self) -> &'static str {
        match self {
            Format::Toml => "toml",
            Format::Spot => "spot",
        }
    }
}

/// Parses a source text. Syntax errors come back as diagnostics; a document is returned
/// whenever one could be built (TOML recovers from some errors, `.spot` does not).
pub fn parse(src: &str, format: Format) -> (Option<Doc>, Vec<Diag>) {
    match format {
        Format::Toml => toml::parse(src),
        Format::Spot => spot::parse(src),
    }
}
