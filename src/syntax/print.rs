//! Canonical printing of a [`Doc`] in either syntax: what `spotlang fmt` writes.
//!
//! Entries keep their declaration order and their comments. TOML cannot hold comments inside
//! inline tables, and `.spot` puts a tuned variable on one line, so comments of such nested
//! entries move to the line above their parent.

use super::spot::{Rule, SpotParser, number_literal, sub_block_word};
use super::tree::{Doc, Entry, Node, NodeKind, Table};
use pest::Parser;
use std::fmt::Write;

/// Why a document cannot be printed in the asked-for form.
pub type PrintError = String;

// ---- TOML ---------------------------------------------------------------------------------

pub fn to_toml(doc: &Doc) -> Result<String, PrintError> {
    let mut out = String::new();
    comments(&mut out, &doc.header, "");
    if !doc.header.is_empty() {
        out.push('\n');
    }
    let mut first = true;
    for e in &doc.root.entries {
        let NodeKind::Table(t) = &e.value.kind else {
            return Err(format!("top-level key `{}` is not a table", e.key));
        };
        if !first {
            out.push('\n');
        }
        first = false;
        comments(&mut out, &e.comments, "");
        if e.key == "tunevars" {
            for (i, v) in t.entries.iter().enumerate() {
                if i > 0 {
                    out.push('\n');
                }
                let NodeKind::Table(vt) = &v.value.kind else {
                    return Err(format!("tuned variable `{}` is not a table", v.key));
                };
                comments(&mut out, &v.comments, "");
                let _ = write!(out, "[tunevars.{}]", toml_key(&v.key));
                trailing(&mut out, v.trailing.as_ref());
                toml_body(&mut out, vt)?;
            }
        } else {
            let _ = write!(out, "[{}]", toml_key(&e.key));
            trailing(&mut out, e.trailing.as_ref());
            toml_body(&mut out, t)?;
        }
        // A `.spot` block's closing comment has no brace to sit on: after the table.
        if e.key != "experiment" {
            comments(&mut out, e.closing.as_slice(), "");
        }
    }
    if let Some(e) = doc.root.entry("experiment") {
        comments(&mut out, e.closing.as_slice(), "");
    }
    Ok(out)
}

fn toml_body(out: &mut String, t: &Table) -> Result<(), PrintError> {
    for e in &t.entries {
        let mut lead = e.comments.clone();
        nested_comments(&e.value, &mut lead);
        comments(out, &lead, "");
        let _ = write!(out, "{} = {}", toml_key(&e.key), toml_value(&e.value)?);
        trailing(out, e.trailing.as_ref());
    }
    Ok(())
}

fn toml_value(n: &Node) -> Result<String, PrintError> {
    Ok(match &n.kind {
        NodeKind::Str(s) => toml_string(s),
        NodeKind::Int(i) => i.to_string(),
        NodeKind::Float(x) => float(*x),
        NodeKind::Bool(b) => b.to_string(),
        NodeKind::Array(items) => {
            let items: Result<Vec<_>, _> = items.iter().map(toml_value).collect();
            format!("[{}]", items?.join(", "))
        }
        NodeKind::Table(t) => {
            if t.entries.is_empty() {
                "{}".to_string()
            } else {
                let items: Result<Vec<_>, PrintError> = t
                    .entries
                    .iter()
                    .map(|e| Ok(format!("{} = {}", toml_key(&e.key), toml_value(&e.value)?)))
                    .collect();
                format!("{{ {} }}", items?.join(", "))
            }
        }
    })
}

fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        toml_string(k)
    }
}

fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A float both syntaxes read back as the same value, always with `.` or an exponent.
fn float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:?}")
    }
}

fn comments(out: &mut String, lines: &[String], indent: &str) {
    for c in lines {
        if c.is_empty() {
            let _ = writeln!(out, "{indent}#");
        } else {
            let _ = writeln!(out, "{indent}# {c}");
        }
    }
}

fn trailing(out: &mut String, t: Option<&String>) {
    if let Some(c) = t {
        let _ = write!(out, "  # {c}");
    }
    out.push('\n');
}

/// Comments of entries nested in `n`, which the target form cannot place (hoisted).
fn nested_comments(n: &Node, into: &mut Vec<String>) {
    if let NodeKind::Table(t) = &n.kind {
        for e in &t.entries {
            into.extend(e.comments.iter().cloned());
            into.extend(e.trailing.iter().cloned());
            nested_comments(&e.value, into);
        }
    }
}

// ---- .spot --------------------------------------------------------------------------------

pub fn to_spot(doc: &Doc) -> Result<String, PrintError> {
    let mut out = String::new();
    comments(&mut out, &doc.header, "");
    let root = &doc.root;
    let exp = root.entry("experiment");
    let exp_table = exp.and_then(|e| e.value.as_table());
    let name = exp_table
        .and_then(|t| t.get("name"))
        .and_then(Node::as_str)
        .ok_or("the spec has no experiment name")?;
    if let Some(e) = exp {
        comments(&mut out, &e.comments, "");
    }
    let name_entry = exp_table.and_then(|t| t.entry("name"));
    if let Some(e) = name_entry {
        comments(&mut out, &e.comments, "");
    }
    let _ = write!(out, "experiment {} {{", spot_name(name));
    trailing(
        &mut out,
        exp.and_then(|e| e.trailing.as_ref())
            .or(name_entry.and_then(|e| e.trailing.as_ref())),
    );
    let ind = "  ";
    let mut group = 0usize;
    let mut sep = |out: &mut String, g: usize| {
        if group != 0 && group != g {
            out.push('\n');
        }
        group = g;
    };
    for e in &root.entries {
        match e.key.as_str() {
            "experiment" => {
                for x in exp_table.map(|t| t.entries.as_slice()).unwrap_or_default() {
                    if x.key == "name" {
                        continue;
                    }
                    sep(&mut out, 1);
                    comments(&mut out, &x.comments, ind);
                    if x.key == "objective" {
                        let obj = x.value.as_str().ok_or("the objective is not a name")?;
                        let table = root.entry("objective");
                        if let Some(cmd) = table.and_then(|t| t.value.as_table()) {
                            // The block's entries print their own comments; only the table's
                            // (above `[objective]`, or at the end of that line) go here.
                            let mut lead = table.map(|t| t.comments.clone()).unwrap_or_default();
                            lead.extend(table.and_then(|t| t.trailing.clone()));
                            comments(&mut out, &lead, ind);
                            let _ = write!(out, "{ind}objective {obj} {{");
                            trailing(&mut out, x.trailing.as_ref());
                            for c in &cmd.entries {
                                let key = if c.key == "command" {
                                    "run"
                                } else {
                                    c.key.as_str()
                                };
                                let quote_all = c.key == "command" || c.key == "env";
                                spot_entry(&mut out, key, c, "    ", quote_all)?;
                            }
                            let _ = write!(out, "{ind}}}");
                            trailing(&mut out, table.and_then(|t| t.closing.as_ref()));
                        } else {
                            let _ = write!(out, "{ind}objective {}", spot_word_or_quote(obj));
                            trailing(&mut out, x.trailing.as_ref());
                        }
                    } else {
                        spot_entry(&mut out, &x.key, x, ind, false)?;
                    }
                }
            }
            "objective" => {}
            "tunevars" => {
                sep(&mut out, 2);
                comments(&mut out, &e.comments, ind);
                for v in &e.value.as_table().ok_or("tunevars is not a table")?.entries {
                    tune_line(&mut out, v)?;
                }
            }
            "fixvars" | "relvars" => {
                sep(&mut out, 3);
                comments(&mut out, &e.comments, ind);
                let kw = if e.key == "fixvars" { "fix" } else { "rel" };
                for v in &e.value.as_table().ok_or("not a table")?.entries {
                    comments(&mut out, &v.comments, ind);
                    let value = if kw == "rel" {
                        v.value
                            .as_str()
                            .map(str::to_string)
                            .ok_or("a relative variable is not an expression")?
                    } else {
                        spot_value(&v.value, false)?
                    };
                    let _ = write!(out, "{ind}{kw} {} = {value}", v.key);
                    trailing(&mut out, v.trailing.as_ref());
                }
            }
            "control" | "validation" => {
                sep(&mut out, if e.key == "control" { 4 } else { 5 });
                comments(&mut out, &e.comments, ind);
                let kw = if e.key == "control" {
                    "control"
                } else {
                    "validate"
                };
                let _ = write!(out, "{ind}{kw} {{");
                trailing(&mut out, e.trailing.as_ref());
                spot_block(
                    &mut out,
                    e.value.as_table().ok_or("not a table")?,
                    "    ",
                    &e.key,
                )?;
                let _ = write!(out, "{ind}}}");
                trailing(&mut out, e.closing.as_ref());
            }
            other => return Err(format!("top-level key `{other}` has no .spot form")),
        }
    }
    out.push('}');
    trailing(&mut out, exp.and_then(|e| e.closing.as_ref()));
    Ok(out)
}

fn tune_line(out: &mut String, v: &Entry) -> Result<(), PrintError> {
    let t = v
        .value
        .as_table()
        .ok_or("a tuned variable is not a table")?;
    let mut lead = v.comments.clone();
    nested_comments(&v.value, &mut lead);
    comments(out, &lead, "  ");
    let ty = t
        .get("type")
        .and_then(Node::as_str)
        .ok_or("a tuned variable has no type")?;
    let _ = write!(out, "  tune {} : {ty}", v.key);
    if ty == "factor" {
        if let Some(NodeKind::Array(items)) = t.get("levels").map(|n| &n.kind) {
            let items: Result<Vec<_>, _> = items.iter().map(|i| spot_value(i, false)).collect();
            let _ = write!(out, " {{{}}}", items?.join(", "));
        }
    } else if let (Some(lo), Some(hi)) = (t.get("lower"), t.get("upper")) {
        let _ = write!(
            out,
            " [{}, {}]",
            spot_value(lo, false)?,
            spot_value(hi, false)?
        );
    }
    if ty != "factor"
        && let Some(tr) = t.get("transform").and_then(Node::as_str)
    {
        let word = !tr.is_empty()
            && tr
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "^-_().*".contains(c));
        let _ = write!(
            out,
            " via {}",
            if word { tr.to_string() } else { quote(tr) }
        );
    }
    if let Some(d) = t.get("default") {
        let _ = write!(out, " default {}", spot_value(d, false)?);
    }
    trailing(out, v.trailing.as_ref());
    Ok(())
}

fn spot_block(out: &mut String, t: &Table, ind: &str, owner: &str) -> Result<(), PrintError> {
    for e in &t.entries {
        if e.key == "fixvars" && owner == "validation" {
            comments(out, &e.comments, ind);
            for f in &e
                .value
                .as_table()
                .ok_or("validation fixvars is not a table")?
                .entries
            {
                comments(out, &f.comments, ind);
                let _ = write!(out, "{ind}fix {} = {}", f.key, spot_value(&f.value, false)?);
                trailing(out, f.trailing.as_ref());
            }
        } else {
            spot_entry(out, &e.key, e, ind, false)?;
        }
    }
    Ok(())
}

/// One `key = value` line, or a sub-block `key WORD { … }` for a table.
fn spot_entry(
    out: &mut String,
    key: &str,
    e: &Entry,
    ind: &str,
    quote_all: bool,
) -> Result<(), PrintError> {
    comments(out, &e.comments, ind);
    match &e.value.kind {
        NodeKind::Table(t) => {
            let word_key = sub_block_word(key);
            let word = t
                .entries
                .first()
                .filter(|w| w.key == word_key)
                .and_then(|w| w.value.as_str())
                .filter(|w| is_ident(w));
            let rest: Vec<&Entry> = t.entries.iter().skip(usize::from(word.is_some())).collect();
            let mut lead = Vec::new();
            nested_comments(&e.value, &mut lead);
            comments(out, &lead, ind);
            let head = match word {
                Some(w) => format!("{ind}{key} {w} {{"),
                None => format!("{ind}{key} {{"),
            };
            let inner: Result<Vec<String>, PrintError> = rest
                .iter()
                .map(|x| match &x.value.kind {
                    NodeKind::Table(_) => {
                        Err(format!("`{key}.{}` nests too deep for one line", x.key))
                    }
                    _ => Ok(format!(
                        "{} = {}",
                        spot_key(&x.key),
                        spot_value(&x.value, quote_all)?
                    )),
                })
                .collect();
            let inner = inner?;
            if inner.is_empty() {
                let _ = write!(out, "{head} }}");
            } else {
                let _ = write!(out, "{head} {} }}", inner.join(", "));
            }
            trailing(out, e.trailing.as_ref());
        }
        _ => {
            let _ = write!(
                out,
                "{ind}{} = {}",
                spot_key(key),
                spot_value(&e.value, quote_all)?
            );
            trailing(out, e.trailing.as_ref());
        }
    }
    Ok(())
}

fn spot_value(n: &Node, quote_all: bool) -> Result<String, PrintError> {
    Ok(match &n.kind {
        NodeKind::Str(s) if quote_all => quote(s),
        NodeKind::Str(s) => spot_word_or_quote(s),
        NodeKind::Int(i) => i.to_string(),
        NodeKind::Float(x) if x.is_finite() => float(*x),
        NodeKind::Float(_) => return Err("`.spot` has no literal for inf or nan".into()),
        NodeKind::Bool(b) => b.to_string(),
        NodeKind::Array(items) => {
            let items: Result<Vec<_>, _> = items.iter().map(|i| spot_value(i, quote_all)).collect();
            format!("[{}]", items?.join(", "))
        }
        NodeKind::Table(_) => return Err("`.spot` has no inline tables in this position".into()),
    })
}

fn spot_key(k: &str) -> String {
    if is_ident(k) { k.to_string() } else { quote(k) }
}

fn is_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A string is written bare when `.spot` reads the bare text back as the same string: a word
/// or an expression that is not a plain number or boolean.
fn spot_word_or_quote(s: &str) -> String {
    let bare = s == s.trim()
        && !s.is_empty()
        && s != "true"
        && s != "false"
        && number_literal(s).is_none()
        && !s.contains('#')
        && SpotParser::parse(Rule::expr_only, s).is_ok();
    if bare { s.to_string() } else { quote(s) }
}

fn spot_name(s: &str) -> String {
    let mut chars = s.chars();
    let ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok { s.to_string() } else { quote(s) }
}

fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
