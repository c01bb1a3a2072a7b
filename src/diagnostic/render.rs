//! Rendering diagnostics for the terminal with miette's graphical handler, and keeping what a
//! spec or a program wrote from steering the terminal ([`sanitize`]).

use super::{Diag, Label, Level};
use crate::span::Span;
use std::fmt;

/// Renders diagnostics (sorted by position) with miette's graphical handler: unicode, colour
/// only when asked, fixed width, so tests can snapshot the text.
pub fn render(diags: &[Diag], name: &str, src: &str, color: bool) -> String {
    let mut sorted: Vec<&Diag> = diags.iter().collect();
    sorted.sort_by_key(|d| (d.sort_key(), !d.is_error()));
    let theme = if color {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme).with_width(80);
    let name = sanitize(name);
    let mut out = String::new();
    for d in sorted {
        let shown = Shown::of(d, src);
        let view = View {
            diag: &shown.diag,
            source: &miette::NamedSource::new(name.as_ref(), shown.source),
        };
        if handler.render_report(&mut out, &view).is_err() {
            out.push_str(&format!("{}: {}\n", d.code, sanitize(&d.message)));
        }
    }
    out
}

/// Longest source line shown whole in a diagnostic; a longer line is shown as a window
/// around its first label (miette cannot place a label beyond column 65,535, and a
/// megabyte-long line helps no reader).
const SHOWN_LINE_BYTES: usize = 400;
/// How much of a long line is shown before its label.
const SHOWN_BEFORE_LABEL: usize = 60;

/// `s` with every control character other than newline and tab (escape sequences, carriage
/// returns, bidirectional overrides) written as a visible `\u{..}` escape, so nothing a
/// spec or a program prints can drive the terminal that shows it.
pub fn sanitize(s: &str) -> std::borrow::Cow<'_, str> {
    if !s.chars().any(unsafe_char) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if unsafe_char(c) {
            out.push_str(&c.escape_unicode().to_string());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

fn unsafe_char(c: char) -> bool {
    (c.is_control() && c != '\n' && c != '\t')
        || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// A diagnostic as it is shown: its texts sanitized, and the source cut to what a terminal
/// can show (long lines windowed, control characters escaped) with the labels moved along.
struct Shown {
    diag: Diag,
    source: String,
}

impl Shown {
    fn of(d: &Diag, src: &str) -> Shown {
        let len = src.len();
        let floor = |mut i: usize| {
            i = i.min(len);
            while !src.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let ceil = |mut i: usize| {
            i = i.min(len);
            while !src.is_char_boundary(i) {
                i += 1;
            }
            i
        };
        let spans: Vec<(usize, usize)> = d
            .labels
            .iter()
            .map(|l| {
                let start = floor(l.span.start);
                (start, ceil(l.span.end.max(start)))
            })
            .collect();
        // new[i]: where byte i of `src` lands in the shown source (bytes cut away land on
        // the nearest kept position).
        let mut new: Vec<usize> = vec![0; len + 1];
        let mut out = String::with_capacity(len.min(1 << 16));
        let mut line_start = 0;
        while line_start <= len {
            let line_end = src[line_start..].find('\n').map_or(len, |i| line_start + i);
            let (from, to) = if line_end - line_start <= SHOWN_LINE_BYTES {
                (line_start, line_end)
            } else {
                let anchor = spans
                    .iter()
                    .map(|s| s.0)
                    .filter(|&s| s >= line_start && s <= line_end)
                    .min()
                    .unwrap_or(line_start);
                let from = floor(anchor.saturating_sub(SHOWN_BEFORE_LABEL).max(line_start));
                (from, ceil((from + SHOWN_LINE_BYTES).min(line_end)))
            };
            for slot in &mut new[line_start..from] {
                *slot = out.len();
            }
            if from > line_start {
                out.push('…');
            }
            let mut i = from;
            for c in src[from..to].chars() {
                new[i] = out.len();
                if unsafe_char(c) {
                    out.push('\u{fffd}');
                } else {
                    out.push(c);
                }
                for slot in &mut new[i + 1..i + c.len_utf8()] {
                    *slot = out.len();
                }
                i += c.len_utf8();
            }
            if to < line_end {
                out.push('…');
            }
            for slot in &mut new[to..line_end] {
                *slot = out.len();
            }
            new[line_end] = out.len();
            if line_end < len {
                out.push('\n');
            }
            line_start = line_end + 1;
        }
        let labels = d
            .labels
            .iter()
            .zip(&spans)
            .map(|(l, &(a, b))| Label {
                span: Span::new(new[a], new[b].max(new[a])),
                text: sanitize(&l.text).into_owned(),
            })
            .collect();
        Shown {
            diag: Diag {
                code: d.code,
                message: sanitize(&d.message).into_owned(),
                labels,
                help: d.help.as_deref().map(|h| sanitize(h).into_owned()),
            },
            source: out,
        }
    }
}

struct View<'a> {
    diag: &'a Diag,
    source: &'a miette::NamedSource<String>,
}

impl fmt::Debug for View<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl fmt::Display for View<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for View<'_> {}

impl miette::Diagnostic for View<'_> {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.diag.code.as_str()))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.code.level() {
            Level::Error => miette::Severity::Error,
            Level::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h.as_str()) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        if self.diag.labels.is_empty() {
            None
        } else {
            Some(self.source)
        }
    }

    /// The labels of a [`Shown`] diagnostic: already on character boundaries of its source.
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        if self.diag.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.diag.labels.iter().enumerate().map(
            move |(i, l)| {
                let span = miette::SourceSpan::from((l.span.start, l.span.end - l.span.start));
                let text = (!l.text.is_empty()).then(|| l.text.clone());
                if i == 0 {
                    miette::LabeledSpan::new_primary_with_span(text, span)
                } else {
                    miette::LabeledSpan::new_with_span(text, span)
                }
            },
        )))
    }
}
