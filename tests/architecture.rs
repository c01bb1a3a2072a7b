//! The layering ARCHITECTURE.md states, checked: every `crate::X` path in `src/` (a `use` or
//! an inline path) is an edge from the top-level module of its file to module `X`, and an
//! edge may only point to a lower layer. Comments and `#[cfg(test)]` items are not read:
//! documentation may link anywhere, and unit tests may drive the whole front end.

use std::path::Path;

/// The top-level modules of `src/lib.rs`, lowest layer first. A module may use only modules of
/// lower layers; the modules of one layer are independent of each other.
const LAYERS: &[&[&str]] = &[
    &[
        "span",
        "simd",
        "numfmt",
        "moments",
        "fsio",
        "value",
        "transform",
        "expr",
    ],
    &["diagnostic"],
    &["syntax"],
    &["executor"],
    &["plan"],
    &["objective"],
    &["check"],
    &["frontend"],
    &["exec"],
    &["design"],
    &["optim"],
    &["surrogate"],
    &["journal"],
    &["engine"],
    &["analysis"],
    &["report"],
    &["cli"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// `text` without line comments and without the items marked `#[cfg(test)]` (the attribute up
/// to the end of the item's `;` or of its braces, counted naively: the test modules' string
/// literals hold balanced braces).
fn strip(text: &str) -> String {
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut out = String::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let item = &rest[i..];
        let end = match (item.find('{'), item.find(';')) {
            (Some(b), Some(s)) if s < b => s + 1,
            (Some(b), _) => {
                let mut depth = 0usize;
                let mut end = item.len();
                for (j, c) in item[b..].char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = b + j + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                end
            }
            (None, Some(s)) => s + 1,
            (None, None) => item.len(),
        };
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The top-level modules `code` names through `crate::` (`crate::a::b`, `crate::{a, b::c}`),
/// with the line of each.
fn targets(code: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (n, line) in code.lines().enumerate() {
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().next_back();
            rest = &rest[i + "crate::".len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue; // `mycrate::`, not `crate::`
            }
            if let Some(group) = rest.strip_prefix('{') {
                let inner = group.split('}').next().unwrap_or("");
                for part in inner.split(',') {
                    let name: String = part
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    if !name.is_empty() {
                        out.push((name, n + 1));
                    }
                }
            } else {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                out.push((name, n + 1));
            }
        }
    }
    out
}

/// Every edge of `file` (a path below `src/`) that does not point to a lower layer.
fn violations(file: &str, text: &str) -> Vec<String> {
    let from = file
        .split('/')
        .next()
        .unwrap_or(file)
        .trim_end_matches(".rs");
    let Some(here) = layer_of(from) else {
        return vec![format!("src/{file}: module `{from}` is in no layer")];
    };
    targets(&strip(text))
        .into_iter()
        .filter(|(to, _)| to != from)
        .filter_map(|(to, line)| {
            let there = layer_of(&to)?; // a root item such as `crate::Plan`, not a module
            (there >= here).then(|| {
                format!("src/{file}:{line}: `{from}` (layer {here}) uses `{to}` (layer {there})")
            })
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src/ is readable")
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

fn src() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn every_import_points_down_the_layers() {
    let root = src();
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    let mut bad = Vec::new();
    let mut edges = 0;
    for p in &files {
        let rel = p
            .strip_prefix(&root)
            .expect("below src/")
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "lib.rs" || rel == "main.rs" {
            continue;
        }
        let text = std::fs::read_to_string(p).expect("a source file is readable");
        edges += targets(&strip(&text)).len();
        bad.extend(violations(&rel, &text));
    }
    assert!(
        files.len() > 50 && edges > 150,
        "{} files, {edges} edges",
        files.len()
    );
    assert!(
        bad.is_empty(),
        "imports against the layering:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_layers_name_every_module_of_the_library() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).expect("src/lib.rs");
    let mut declared: Vec<&str> = lib
        .lines()
        .filter_map(|l| {
            let l = l
                .strip_prefix("pub mod ")
                .or_else(|| l.strip_prefix("pub(crate) mod "))
                .or_else(|| l.strip_prefix("mod "))?;
            l.strip_suffix(';')
        })
        .collect();
    declared.sort_unstable();
    let mut listed: Vec<&str> = LAYERS.iter().flat_map(|l| l.iter().copied()).collect();
    listed.sort_unstable();
    assert_eq!(declared, listed);
}

#[test]
fn architecture_md_states_these_layers() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
            .expect("ARCHITECTURE.md");
    let expected: String = LAYERS
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{:>2}  {}\n", i, l.join(", ")))
        .collect();
    assert!(
        doc.contains(&expected),
        "ARCHITECTURE.md should list the layers as\n{expected}"
    );
}

#[test]
fn a_backward_import_is_caught() {
    let src = "use crate::value::Value;\nuse crate::engine::run;\n";
    let bad = violations("plan/mod.rs", src);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].contains("src/plan/mod.rs:2: `plan`"), "{bad:?}");
    // Grouped imports and inline paths count; so does an edge within one layer.
    assert_eq!(
        violations("syntax/x.rs", "use crate::{span::Span, check};").len(),
        1
    );
    assert_eq!(
        violations("design/x.rs", "let n = crate::surrogate::fit(x);").len(),
        1
    );
    assert_eq!(violations("numfmt.rs", "use crate::span::Span;").len(), 1);
    // A module unknown to the layers is reported.
    assert_eq!(violations("newthing.rs", "").len(), 1);
}

#[test]
fn comments_and_unit_tests_are_not_edges() {
    let src = "//! Links [`crate::engine`].\nuse crate::value::Value;\n\
               #[cfg(test)]\nmod tests {\n    use crate::frontend::compile_str;\n    fn f() { let s = \"{ a }\"; }\n}\n\
               fn g() { crate::expr::eval(); }\n";
    assert!(violations("plan/mod.rs", src).is_empty());
    let names: Vec<String> = targets(&strip(src)).into_iter().map(|t| t.0).collect();
    assert_eq!(names, ["value", "expr"]);
}
