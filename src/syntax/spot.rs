//! The `.spot` front end: the pest grammar in `grammar/spot.pest`, lowered into the shared
//! [`Doc`] exactly as the TOML form of the same experiment would be.

use super::tree::{Doc, Entry, Node, NodeKind, Span, Table};
use crate::diagnostic::{self as d, Diag};
use pest::Parser;
use pest::iterators::Pair;

#[derive(pest_derive::Parser)]
#[grammar = "grammar/spot.pest"]
pub(crate) struct SpotParser;

/// Brackets deeper than this are refused before parsing, so a hostile file cannot exhaust the
/// parser's stack (real specs nest three or four levels).
const MAX_NESTING: usize = 64;

pub fn parse(src: &str) -> (Option<Doc>, Vec<Diag>) {
    if let Some(at) = too_deep(src) {
        return (
            None,
            vec![d::spot_syntax(
                Span::new(at, at + 1),
                format!("brackets nested deeper than {MAX_NESTING} levels"),
            )],
        );
    }
    let file = match SpotParser::parse(Rule::file, src) {
        Ok(mut pairs) => match pairs.next() {
            Some(p) => p,
            None => return (None, vec![d::internal_bug(Span::default(), "empty parse")]),
        },
        Err(e) => return (None, vec![syntax_error(e, 0, d::spot_syntax)]),
    };
    let mut lw = Lowering {
        root: Table::default(),
        diags: Vec::new(),
        tuned: std::collections::HashMap::new(),
    };
    for p in file.into_inner() {
        if p.as_rule() == Rule::experiment {
            lw.experiment(p);
        }
    }
    let mut doc = Doc {
        root: lw.root,
        header: Vec::new(),
    };
    super::comments::attach(&mut doc, src);
    (Some(doc), lw.diags)
}

fn too_deep(src: &str) -> Option<usize> {
    let mut depth = 0usize;
    let mut in_str = false;
    let mut escaped = false;
    for (i, c) in src.char_indices() {
        if in_str {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' | '\n' => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_str = true,
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(i);
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Converts a pest error into a diagnostic built by `make`, with spans shifted by `offset`.
pub(crate) fn syntax_error(
    e: pest::error::Error<Rule>,
    offset: usize,
    make: fn(Span, String) -> Diag,
) -> Diag {
    let span = match e.location {
        pest::error::InputLocation::Pos(p) => Span::new(p + offset, p + offset + 1),
        pest::error::InputLocation::Span((a, b)) => Span::new(a + offset, b + offset),
    };
    let message = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            let mut words: Vec<&str> = positives.iter().map(|r| rule_words(*r)).collect();
            words.sort_unstable();
            words.dedup();
            match words.len() {
                0 => "unexpected input".to_string(),
                1 => format!("expected {}", words[0]),
                _ => {
                    let last = words.pop().unwrap_or_default();
                    format!("expected {} or {}", words.join(", "), last)
                }
            }
        }
        pest::error::ErrorVariant::CustomError { message } => message.clone(),
    };
    make(span, message)
}

fn rule_words(r: Rule) -> &'static str {
    match r {
        Rule::EOI => "end of input",
        Rule::experiment | Rule::kw_experiment => "`experiment NAME { … }`",
        Rule::exp_name | Rule::name => "an experiment name",
        Rule::objective_stmt | Rule::kw_objective => "`objective`",
        Rule::tune_stmt | Rule::kw_tune => "`tune`",
        Rule::fix_stmt | Rule::kw_fix => "`fix`",
        Rule::rel_stmt | Rule::kw_rel => "`rel`",
        Rule::control_block | Rule::kw_control => "`control`",
        Rule::validate_block | Rule::kw_validate => "`validate`",
        Rule::via_clause | Rule::kw_via => "`via TRANSFORM`",
        Rule::default_clause | Rule::kw_default => "`default VALUE`",
        Rule::range => "bounds `[lower, upper]`",
        Rule::levels => "levels `{a, b, …}`",
        Rule::transform_name | Rule::transform_word => "a transform name",
        Rule::block => "a block `{ … }`",
        Rule::sub_block => "a sub-block",
        Rule::assign => "`key = value`",
        Rule::ident => "a name",
        Rule::key => "a key",
        Rule::value => "a value",
        Rule::array => "an array",
        Rule::boolean => "`true` or `false`",
        Rule::string | Rule::str_inner => "a string",
        Rule::expr | Rule::expr_only | Rule::term | Rule::factor | Rule::power | Rule::atom => {
            "an expression"
        }
        Rule::call => "a function call",
        Rule::number => "a number",
        Rule::add_op | Rule::mul_op | Rule::pow_op | Rule::neg => "an operator",
        Rule::file => "a spec",
        Rule::item | Rule::block_item => "a statement",
        Rule::ident_char => "a letter, digit or `_`",
        Rule::WHITESPACE | Rule::COMMENT => "whitespace",
    }
}

fn span_of(p: &Pair<'_, Rule>) -> Span {
    Span::new(p.as_span().start(), p.as_span().end())
}

/// The text and span of an expression without the whitespace and comments pest's implicit
/// skipping leaves in it (an expression itself never contains `#`, so everything from a `#`
/// to the end of its line is a comment).
fn expr_text(p: &Pair<'_, Rule>) -> (String, Span) {
    let raw = p.as_str();
    let base = p.as_span().start();
    let mut parts = Vec::new();
    let mut end = 0;
    let mut offset = 0;
    for line in raw.split('\n') {
        let code = line.find('#').map_or(line, |i| &line[..i]);
        if !code.trim().is_empty() {
            end = offset + code.trim_end().len();
        }
        parts.push(code);
        offset += line.len() + 1;
    }
    let start = raw.len() - raw.trim_start().len();
    let text = parts.join("\n").trim().to_string();
    (text, Span::new(base + start, base + end.max(start)))
}

struct Lowering {
    root: Table,
    diags: Vec<Diag>,
    /// Where each tuned variable was declared: a duplicate is found by lookup, not by a scan
    /// of every earlier variable (which made lowering quadratic in their number).
    tuned: std::collections::HashMap<String, Span>,
}

fn entry(key: &str, key_span: Span, value: Node) -> Entry {
    Entry {
        key: key.to_string(),
        key_span,
        value,
        comments: Vec::new(),
        trailing: None,
        closing: None,
    }
}

/// Inserts an entry, reporting a duplicate key instead of overwriting.
fn insert(table: &mut Table, e: Entry, diags: &mut Vec<Diag>) {
    if let Some(prev) = table.entry(&e.key) {
        diags.push(d::duplicate_key(&e.key, e.key_span, prev.key_span));
    } else {
        table.entries.push(e);
    }
}

/// The sub-table `key` of `table`, created (with `key_span`) if absent. A non-table value of
/// that name is reported as a duplicate and replaced by nothing (a fresh detached table).
fn subtable<'t>(
    table: &'t mut Table,
    key: &str,
    key_span: Span,
    diags: &mut Vec<Diag>,
) -> &'t mut Table {
    let pos = table.entries.iter().position(|e| e.key == key);
    let pos = match pos {
        Some(i) if matches!(table.entries[i].value.kind, NodeKind::Table(_)) => i,
        Some(i) => {
            diags.push(d::duplicate_key(key, key_span, table.entries[i].key_span));
            table.entries[i].value = Node::new(NodeKind::Table(Table::default()), key_span);
            i
        }
        None => {
            table.entries.push(entry(
                key,
                key_span,
                Node::new(NodeKind::Table(Table::default()), key_span),
            ));
            table.entries.len() - 1
        }
    };
    match &mut table.entries[pos].value.kind {
        NodeKind::Table(t) => t,
        _ => unreachable!("the entry was made a table just above"),
    }
}

impl Lowering {
    fn experiment(&mut self, p: Pair<'_, Rule>) {
        let mut inner = p.into_inner();
        let (Some(kw), Some(name)) = (inner.next(), inner.next()) else {
            return;
        };
        let kw_span = span_of(&kw);
        let name_node = match name.into_inner().next() {
            Some(n) if n.as_rule() == Rule::string => string_node(n),
            Some(n) => Node::new(NodeKind::Str(n.as_str().to_string()), span_of(&n)),
            None => return,
        };
        let name_span = name_node.span;
        let exp = subtable(&mut self.root, "experiment", kw_span, &mut self.diags);
        exp.entries.push(entry("name", name_span, name_node));
        for item in inner {
            self.item(item);
        }
    }

    fn item(&mut self, p: Pair<'_, Rule>) {
        let span = span_of(&p);
        match p.as_rule() {
            Rule::objective_stmt => {
                let mut inner = p.into_inner();
                let (Some(kw), Some(name)) = (inner.next(), inner.next()) else {
                    return;
                };
                let node = Node::new(NodeKind::Str(name.as_str().to_string()), span_of(&name));
                let exp = subtable(&mut self.root, "experiment", span_of(&kw), &mut self.diags);
                insert(exp, entry("objective", span_of(&kw), node), &mut self.diags);
                if let Some(block) = inner.next() {
                    let mut t = self.block(block);
                    // `run` reads better than `command` inside `objective command { … }`.
                    if let Some(e) = t.entry_mut("run") {
                        e.key = "command".into();
                    }
                    let node = Node::new(NodeKind::Table(t), span);
                    insert(
                        &mut self.root,
                        entry("objective", span_of(&kw), node),
                        &mut self.diags,
                    );
                }
            }
            Rule::tune_stmt => self.tune(p),
            Rule::fix_stmt => {
                let (key_span, name, value) = self.fix(p);
                let t = subtable(&mut self.root, "fixvars", key_span, &mut self.diags);
                insert(t, entry(&name, key_span, value), &mut self.diags);
            }
            Rule::rel_stmt => {
                let mut inner = p.into_inner();
                let (Some(kw), Some(name), Some(expr)) = (inner.next(), inner.next(), inner.next())
                else {
                    return;
                };
                let (text, span) = expr_text(&expr);
                let node = Node::new(NodeKind::Str(text), span);
                let t = subtable(&mut self.root, "relvars", span_of(&kw), &mut self.diags);
                insert(
                    t,
                    entry(name.as_str(), span_of(&name), node),
                    &mut self.diags,
                );
            }
            Rule::control_block | Rule::validate_block => {
                let key = if p.as_rule() == Rule::control_block {
                    "control"
                } else {
                    "validation"
                };
                let mut inner = p.into_inner();
                let (Some(kw), Some(block)) = (inner.next(), inner.next()) else {
                    return;
                };
                let t = self.block(block);
                insert(
                    &mut self.root,
                    entry(key, span_of(&kw), Node::new(NodeKind::Table(t), span)),
                    &mut self.diags,
                );
            }
            Rule::assign => {
                let (key, key_span, value) = self.assign(p);
                let exp = subtable(&mut self.root, "experiment", key_span, &mut self.diags);
                insert(exp, entry(&key, key_span, value), &mut self.diags);
            }
            _ => {}
        }
    }

    fn tune(&mut self, p: Pair<'_, Rule>) {
        let mut inner = p.into_inner();
        let (Some(kw), Some(name), Some(ty)) = (inner.next(), inner.next(), inner.next()) else {
            return;
        };
        let mut t = Table::default();
        let ty_span = span_of(&ty);
        t.entries.push(entry(
            "type",
            ty_span,
            Node::new(NodeKind::Str(ty.as_str().to_string()), ty_span),
        ));
        for part in inner {
            match part.as_rule() {
                Rule::range => {
                    let mut vals = part.into_inner();
                    for key in ["lower", "upper"] {
                        if let Some(v) = vals.next() {
                            let node = self.value(v);
                            t.entries.push(entry(key, node.span, node));
                        }
                    }
                }
                Rule::levels => {
                    let span = span_of(&part);
                    let items = part.into_inner().map(|v| self.value(v)).collect();
                    t.entries.push(entry(
                        "levels",
                        span,
                        Node::new(NodeKind::Array(items), span),
                    ));
                }
                Rule::via_clause => {
                    let mut parts = part.into_inner();
                    let (Some(kw), Some(name)) = (parts.next(), parts.next()) else {
                        continue;
                    };
                    let node = match name.into_inner().next() {
                        Some(s) if s.as_rule() == Rule::string => string_node(s),
                        Some(w) => Node::new(NodeKind::Str(w.as_str().to_string()), span_of(&w)),
                        None => continue,
                    };
                    t.entries.push(entry("transform", span_of(&kw), node));
                }
                Rule::default_clause => {
                    let mut parts = part.into_inner();
                    let (Some(kw), Some(v)) = (parts.next(), parts.next()) else {
                        continue;
                    };
                    let node = self.value(v);
                    t.entries.push(entry("default", span_of(&kw), node));
                }
                _ => {}
            }
        }
        let name_span = span_of(&name);
        let node = Node::new(NodeKind::Table(t), name_span);
        let tv = subtable(&mut self.root, "tunevars", span_of(&kw), &mut self.diags);
        match self.tuned.get(name.as_str()) {
            Some(prev) => self
                .diags
                .push(d::duplicate_key(name.as_str(), name_span, *prev)),
            None => {
                self.tuned.insert(name.as_str().to_string(), name_span);
                tv.entries.push(entry(name.as_str(), name_span, node));
            }
        }
    }

    fn fix(&mut self, p: Pair<'_, Rule>) -> (Span, String, Node) {
        let mut inner = p.into_inner();
        let _kw = inner.next();
        let name = inner.next();
        let value = inner.next();
        match (name, value) {
            (Some(n), Some(v)) => (span_of(&n), n.as_str().to_string(), self.value(v)),
            _ => (
                Span::default(),
                String::new(),
                Node::new(NodeKind::Bool(false), Span::default()),
            ),
        }
    }

    fn assign(&mut self, p: Pair<'_, Rule>) -> (String, Span, Node) {
        let mut inner = p.into_inner();
        match (inner.next(), inner.next()) {
            (Some(k), Some(v)) => {
                let key = match k.clone().into_inner().next() {
                    Some(s) if s.as_rule() == Rule::string => string_node(s),
                    _ => Node::new(NodeKind::Str(k.as_str().to_string()), span_of(&k)),
                };
                let name = key.as_str().unwrap_or_default().to_string();
                (name, key.span, self.value(v))
            }
            _ => (
                String::new(),
                Span::default(),
                Node::new(NodeKind::Bool(false), Span::default()),
            ),
        }
    }

    fn block(&mut self, p: Pair<'_, Rule>) -> Table {
        let mut t = Table::default();
        for item in p.into_inner() {
            match item.as_rule() {
                Rule::fix_stmt => {
                    let (key_span, name, value) = self.fix(item);
                    let f = subtable(&mut t, "fixvars", key_span, &mut self.diags);
                    insert(f, entry(&name, key_span, value), &mut self.diags);
                }
                Rule::sub_block => {
                    let span = span_of(&item);
                    let parts: Vec<_> = item.into_inner().collect();
                    let Some(key) = parts.first() else { continue };
                    let mut sub = Table::default();
                    let word_key = sub_block_word(key.as_str());
                    for part in &parts[1..] {
                        if part.as_rule() == Rule::ident {
                            let s = span_of(part);
                            sub.entries.push(entry(
                                word_key,
                                s,
                                Node::new(NodeKind::Str(part.as_str().to_string()), s),
                            ));
                        } else {
                            let inner = self.block(part.clone());
                            for e in inner.entries {
                                insert(&mut sub, e, &mut self.diags);
                            }
                        }
                    }
                    let e = entry(
                        key.as_str(),
                        span_of(key),
                        Node::new(NodeKind::Table(sub), span),
                    );
                    insert(&mut t, e, &mut self.diags);
                }
                Rule::assign => {
                    let (key, key_span, value) = self.assign(item);
                    insert(&mut t, entry(&key, key_span, value), &mut self.diags);
                }
                _ => {}
            }
        }
        t
    }

    fn value(&mut self, p: Pair<'_, Rule>) -> Node {
        let span = span_of(&p);
        let inner = match p.as_rule() {
            Rule::value => match p.into_inner().next() {
                Some(i) => i,
                None => return Node::new(NodeKind::Str(String::new()), span),
            },
            _ => p,
        };
        match inner.as_rule() {
            Rule::array => {
                let items = inner.into_inner().map(|v| self.value(v)).collect();
                Node::new(NodeKind::Array(items), span)
            }
            Rule::string => string_node(inner),
            Rule::boolean => Node::new(NodeKind::Bool(inner.as_str() == "true"), span),
            _ => {
                let (text, span) = expr_text(&inner);
                number_literal(&text).map_or_else(
                    || Node::new(NodeKind::Str(text), span),
                    |k| Node::new(k, span),
                )
            }
        }
    }
}

/// The key the word of a sub-block stands for: `design lhd { … }` is `design.type = "lhd"`,
/// `imputation mean { … }` is `imputation.method = "mean"`.
pub(crate) fn sub_block_word(block: &str) -> &'static str {
    if block == "imputation" {
        "method"
    } else {
        "type"
    }
}

/// A bare value that is just a (signed) number literal becomes a number, as in TOML; any other
/// expression stays text for the checker.
pub(crate) fn number_literal(text: &str) -> Option<NodeKind> {
    let body = text.strip_prefix('-').map_or(text, str::trim_start);
    if body.is_empty()
        || !body
            .chars()
            .all(|c| c.is_ascii_digit() || "._eE+-".contains(c))
    {
        return None;
    }
    if !body.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
        return None;
    }
    let neg = text.starts_with('-');
    if body.chars().all(|c| c.is_ascii_digit()) {
        match body.parse::<i64>() {
            Ok(v) => Some(NodeKind::Int(if neg { -v } else { v })),
            // Beyond i64, as TOML's front end does: a float, so range checks can name it.
            Err(_) => {
                let v: f64 = body.parse().ok()?;
                Some(NodeKind::Float(if neg { -v } else { v }))
            }
        }
    } else {
        let v: f64 = body.parse().ok()?;
        Some(NodeKind::Float(if neg { -v } else { v }))
    }
}

fn string_node(p: Pair<'_, Rule>) -> Node {
    let span = span_of(&p);
    let raw = p.into_inner().next().map_or("", |i| i.as_str());
    let mut out = String::with_capacity(raw.len());
    let mut chars = raw.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => out.push('\n'),
                Some('t') => out.push('\t'),
                Some(other) => out.push(other),
                None => out.push('\\'),
            }
        } else {
            out.push(c);
        }
    }
    Node::new(NodeKind::Str(out), span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expressions_lose_comments_and_keep_tight_spans() {
        let src = "experiment e {\n  control { design { size = 5 *  # five per variable\n    dim   # k\n  } }\n}\n";
        let (doc, diags) = parse(src);
        assert!(diags.is_empty(), "{diags:?}");
        let doc = doc.unwrap();
        let size = doc
            .root
            .get("control")
            .and_then(|c| c.as_table())
            .and_then(|c| c.get("design"))
            .and_then(|d| d.as_table())
            .and_then(|d| d.get("size"))
            .unwrap();
        assert_eq!(size.as_str(), Some("5 *  \n    dim"));
        assert_eq!(
            &src[size.span.start..size.span.end],
            "5 *  # five per variable\n    dim"
        );
        let e = crate::syntax::expr::parse(size.as_str().unwrap(), 0).unwrap();
        assert_eq!(e.to_string(), "5 * dim");
    }

    #[test]
    fn numbers_stay_numbers() {
        assert_eq!(number_literal("-0.3"), Some(NodeKind::Float(-0.3)));
        assert_eq!(number_literal("256"), Some(NodeKind::Int(256)));
        assert_eq!(number_literal("1e-4"), Some(NodeKind::Float(1e-4)));
        assert_eq!(number_literal("5 * dim"), None);
        assert_eq!(number_literal("dim"), None);
    }
}
