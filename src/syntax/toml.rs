//! The TOML front end: `toml`'s spanned document parser, lowered into the shared [`Doc`] in
//! declaration order (the parser's maps are sorted by key, so entries are re-sorted by span).

use super::tree::{Doc, Entry, Node, NodeKind, Span, Table};
use crate::diagnostic::{self as d, Diag};
use toml::de::{DeTable, DeValue};

pub fn parse(src: &str) -> (Option<Doc>, Vec<Diag>) {
    let (table, errors) = DeTable::parse_recoverable(src);
    // The parser recovers and goes on, but after the first error its later ones are mostly
    // consequences (an unclosed array swallows every line after it): report the first alone.
    let diags: Vec<Diag> = errors
        .iter()
        .take(1)
        .map(|e| {
            let span = e
                .span()
                .map(|r| Span::new(r.start, r.end))
                .unwrap_or_default();
            let diag = d::toml_syntax(span, e.message().trim().to_string());
            // An unclosed `[` or `{` is reported where the parser gave up (often the next
            // line): point at the bracket too.
            match unclosed_bracket(src, span.start) {
                Some((at, c)) => {
                    diag.label(Span::new(at, at + 1), format!("this `{c}` is never closed"))
                }
                None => diag,
            }
        })
        .collect();
    if !diags.is_empty() {
        return (None, diags);
    }
    let mut doc = Doc {
        root: lower_table(table.get_ref()),
        header: Vec::new(),
    };
    super::comments::attach(&mut doc, src);
    (Some(doc), diags)
}

/// The outermost `[` or `{` still open at byte `upto` (outside strings and comments; table
/// headers close on their own line), with its offset: where the unclosed value begins.
fn unclosed_bracket(src: &str, upto: usize) -> Option<(usize, char)> {
    let bytes = src.as_bytes();
    let upto = upto.min(bytes.len());
    let mut open: Vec<(usize, char)> = Vec::new();
    let mut i = 0;
    while i < upto {
        match bytes[i] {
            b'#' => {
                while i < upto && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            q @ (b'"' | b'\'') => {
                let triple = bytes.get(i + 1) == Some(&q) && bytes.get(i + 2) == Some(&q);
                i += if triple { 3 } else { 1 };
                while i < upto {
                    if q == b'"' && bytes[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if !triple && bytes[i] == b'\n' {
                        break;
                    }
                    if bytes[i] == q
                        && (!triple
                            || (bytes.get(i + 1) == Some(&q) && bytes.get(i + 2) == Some(&q)))
                    {
                        i += if triple { 2 } else { 0 };
                        break;
                    }
                    i += 1;
                }
            }
            b'[' => open.push((i, '[')),
            b'{' => open.push((i, '{')),
            b']' | b'}' => {
                open.pop();
            }
            _ => {}
        }
        i += 1;
    }
    open.first().copied()
}

fn lower_table(t: &DeTable<'_>) -> Table {
    let mut entries: Vec<Entry> = t
        .iter()
        .map(|(k, v)| Entry {
            key: k.get_ref().to_string(),
            key_span: Span::new(k.span().start, k.span().end),
            value: lower_value(v.get_ref(), Span::new(v.span().start, v.span().end)),
            comments: Vec::new(),
            trailing: None,
            closing: None,
        })
        .collect();
    entries.sort_by_key(|e| e.key_span.start);
    Table { entries }
}

fn lower_value(v: &DeValue<'_>, span: Span) -> Node {
    let kind = match v {
        DeValue::String(s) => NodeKind::Str(s.to_string()),
        DeValue::Integer(i) => {
            match i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()) {
                Ok(n) => NodeKind::Int(n),
                // Out of i64 range: keep it as a float so the checker reports the range.
                Err(_) => NodeKind::Float(i.as_str().parse().unwrap_or(f64::INFINITY)),
            }
        }
        DeValue::Float(f) => {
            NodeKind::Float(f.as_str().replace('_', "").parse().unwrap_or(f64::NAN))
        }
        DeValue::Boolean(b) => NodeKind::Bool(*b),
        DeValue::Datetime(dt) => NodeKind::Str(dt.to_string()),
        DeValue::Array(a) => NodeKind::Array(
            a.iter()
                .map(|x| lower_value(x.get_ref(), Span::new(x.span().start, x.span().end)))
                .collect(),
        ),
        DeValue::Table(t) => NodeKind::Table(lower_table(t)),
    };
    Node::new(kind, span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_declaration_order_and_spans() {
        let src = "[tunevars.zeta]\ntype = \"numeric\"\n[tunevars.alpha]\nlower = 1\n";
        let (doc, diags) = parse(src);
        assert!(diags.is_empty());
        let doc = doc.unwrap();
        let tv = doc.root.get("tunevars").unwrap().as_table().unwrap();
        let keys: Vec<_> = tv.entries.iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["zeta", "alpha"]);
        let alpha = tv.entry("alpha").unwrap();
        assert_eq!(&src[alpha.key_span.start..alpha.key_span.end], "alpha");
        let lower = alpha.value.as_table().unwrap().get("lower").unwrap();
        assert_eq!(&src[lower.span.start..lower.span.end], "1");
    }

    #[test]
    fn an_unclosed_array_is_labelled_at_its_bracket() {
        let src = "[experiment]\nname = \"q\"  # [ in a comment\nlevels = [\"a]\", 'b'\n\n[control]\nfun_evals = 4\n";
        let (_, diags) = parse(src);
        assert_eq!(diags.len(), 1, "{diags:#?}");
        let bracket = src.find("= [").expect("array") + 2;
        assert!(
            diags[0]
                .labels
                .iter()
                .any(|l| l.span.start == bracket && l.span.end == bracket + 1),
            "{:#?}",
            diags[0].labels
        );
        // A closed array and a header: no extra label.
        assert_eq!(unclosed_bracket("[a]\nx = [1, 2]\ny = ", 18), None);
    }

    #[test]
    fn syntax_errors_have_spans() {
        let (doc, diags) = parse("[control]\nfun_evals = = 3\n");
        assert!(doc.is_none());
        assert_eq!(diags[0].code, crate::diagnostic::Code::SyntaxToml);
        assert!(diags[0].labels[0].span.start >= 10);
    }
}
