//! Parsing: the TOML and `.spot` front ends, one AST (issue 2).
