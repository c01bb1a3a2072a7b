//! Semantic checks of a parsed spec against its objective's schema (issue 2).
