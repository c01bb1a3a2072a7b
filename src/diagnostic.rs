//! Diagnostics: codes, spans, help lines, rendering (issue 2).
