//! Comments, kept so `spotlang fmt` can carry them across: both syntaxes use `#` to the end of
//! the line. The parsers drop comments; this module finds them in the source and attaches each
//! to the entry it most likely describes (whole-line comments to the next entry, end-of-line
//! comments to the entry on that line, the comment after a block's closing `}` to the entry
//! that opened the block).

use super::tree::{Doc, Table};

#[derive(Debug, Clone, PartialEq)]
struct Comment {
    line: usize,
    text: String,
    /// Nothing but whitespace before the `#` on its line.
    whole_line: bool,
}

/// A `}` that is the first code on its line, and the line of its `{`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Close {
    line: usize,
    open_line: usize,
}

/// Finds `#` comments outside string literals (TOML's four string forms; `.spot` strings are a
/// subset of TOML's basic strings), and the closing braces that start their lines.
fn scan_all(src: &str) -> (Vec<Comment>, Vec<Close>) {
    let bytes = src.as_bytes();
    let mut out = Vec::new();
    let mut closes = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    let mut i = 0;
    let mut line = 0;
    let mut line_has_code = false;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'\n' => {
                line += 1;
                line_has_code = false;
                i += 1;
            }
            b'#' => {
                let end = src[i..].find('\n').map_or(src.len(), |n| i + n);
                let text = src[i + 1..end].trim_end().to_string();
                let text = text.strip_prefix(' ').map(str::to_string).unwrap_or(text);
                out.push(Comment {
                    line,
                    text,
                    whole_line: !line_has_code,
                });
                i = end;
            }
            b'"' | b'\'' => {
                line_has_code = true;
                let triple = bytes.get(i + 1) == Some(&c) && bytes.get(i + 2) == Some(&c);
                if triple {
                    i += 3;
                    while i < bytes.len() {
                        if bytes[i] == b'\n' {
                            line += 1;
                        }
                        if c == b'"' && bytes[i] == b'\\' {
                            i += 2;
                            continue;
                        }
                        if bytes[i] == c
                            && bytes.get(i + 1) == Some(&c)
                            && bytes.get(i + 2) == Some(&c)
                        {
                            i += 3;
                            break;
                        }
                        i += 1;
                    }
                } else {
                    i += 1;
                    while i < bytes.len() && bytes[i] != b'\n' {
                        if c == b'"' && bytes[i] == b'\\' {
                            i += 2;
                            continue;
                        }
                        if bytes[i] == c {
                            i += 1;
                            break;
                        }
                        i += 1;
                    }
                }
            }
            b' ' | b'\t' | b'\r' => i += 1,
            _ => {
                if c == b'{' {
                    open.push(line);
                } else if c == b'}'
                    && let Some(open_line) = open.pop()
                    && !line_has_code
                {
                    closes.push(Close { line, open_line });
                }
                line_has_code = true;
                i += 1;
            }
        }
    }
    (out, closes)
}

/// Attaches the comments of `src` to the entries of `doc` (outer entries first, in source
/// order); comments no entry claims go to `doc.header`.
pub fn attach(doc: &mut Doc, src: &str) {
    let (comments, closes) = scan_all(src);
    if comments.is_empty() {
        return;
    }
    let line_starts: Vec<usize> = std::iter::once(0)
        .chain(src.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let line_of = |offset: usize| {
        line_starts
            .partition_point(|&s| s <= offset)
            .saturating_sub(1)
    };
    let mut claimed = vec![false; comments.len()];
    walk(&mut doc.root, &comments, &mut claimed, &line_of);
    // `}  # …`: the comment of the block opened on the `{` line, i.e. of the first table
    // entry (in source order, outer first) whose key is on that line.
    for (i, c) in comments.iter().enumerate() {
        if claimed[i] || c.whole_line {
            continue;
        }
        let Some(close) = closes
            .iter()
            .find(|b| b.line == c.line && b.open_line != c.line)
        else {
            continue;
        };
        if let Some(e) = opener(&mut doc.root, close.open_line, &line_of) {
            e.closing = Some(c.text.clone());
            claimed[i] = true;
        }
    }
    doc.header = comments
        .iter()
        .zip(&claimed)
        .filter(|(_, c)| !**c)
        .map(|(c, _)| c.text.clone())
        .collect();
}

/// The first table-valued entry, outer entries first, whose key is on `line`.
fn opener<'a>(
    table: &'a mut Table,
    line: usize,
    line_of: &dyn Fn(usize) -> usize,
) -> Option<&'a mut super::tree::Entry> {
    let at = table.entries.iter().position(|e| {
        line_of(e.key_span.start) == line && matches!(e.value.kind, super::tree::NodeKind::Table(_))
    });
    if let Some(i) = at {
        return table.entries.get_mut(i);
    }
    for e in &mut table.entries {
        if let super::tree::NodeKind::Table(t) = &mut e.value.kind
            && let Some(found) = opener(t, line, line_of)
        {
            return Some(found);
        }
    }
    None
}

fn walk(
    table: &mut Table,
    comments: &[Comment],
    claimed: &mut [bool],
    line_of: &dyn Fn(usize) -> usize,
) {
    for entry in &mut table.entries {
        let line = line_of(entry.key_span.start);
        // `[tunevars.x]` (or the first `tune x …` line) names the outer table and its first
        // variable on one line: the end-of-line comment there is the variable's.
        let header_of_child = match &entry.value.kind {
            super::tree::NodeKind::Table(t) => t.entries.iter().any(|c| {
                line_of(c.key_span.start) == line
                    && matches!(c.value.kind, super::tree::NodeKind::Table(_))
            }),
            _ => false,
        };
        for (i, c) in comments.iter().enumerate() {
            if claimed[i] {
                continue;
            }
            if c.whole_line && c.line < line {
                entry.comments.push(c.text.clone());
                claimed[i] = true;
            } else if !c.whole_line
                && c.line == line
                && entry.trailing.is_none()
                && !header_of_child
            {
                entry.trailing = Some(c.text.clone());
                claimed[i] = true;
            }
        }
        if let super::tree::NodeKind::Table(t) = &mut entry.value.kind {
            walk(t, comments, claimed, line_of);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_outside_strings_only() {
        let src = "# head\na = \"x # not\" # tail\nb = 'y#' \n  # next\nc = \"\"\"\n#no\n\"\"\"\n";
        let (c, _) = scan_all(src);
        let texts: Vec<_> = c
            .iter()
            .map(|c| (c.line, c.text.as_str(), c.whole_line))
            .collect();
        assert_eq!(
            texts,
            vec![(0, "head", true), (1, "tail", false), (3, "next", true)]
        );
    }
}
