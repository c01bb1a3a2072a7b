//! Expressions, parsed with the `.spot` grammar's `expr` rule: bare in `.spot`
//! (`size = 5 * dim`), inside strings in TOML (`size = "5 * dim"`).

use super::spot::{Rule, SpotParser};
use super::tree::Span;
use crate::diagnostic::{self as d, Diag};
use crate::expr::{BinOp, Expr, Func};
use pest::Parser;
use pest::iterators::Pair;

/// Parses `text`, which starts at byte `offset` of the source (spans in diagnostics point
/// into the source, not into the string).
pub fn parse(text: &str, offset: usize) -> Result<Expr, Diag> {
    // The grammar skips `#` comments between tokens, which is right in a `.spot` file but
    // would silently cut a TOML string short ("4#00" is not 4).
    if let Some(at) = text.find('#') {
        return Err(d::expression_syntax(
            Span::new(offset + at, offset + at + 1),
            "`#` cannot appear in an expression".into(),
        ));
    }
    size_limits(text, offset)?;
    let pairs = SpotParser::parse(Rule::expr_only, text)
        .map_err(|e| super::spot::syntax_error(e, offset, d::expression_syntax))?;
    let expr = pairs
        .into_iter()
        .next()
        .and_then(|p| p.into_inner().next())
        .ok_or_else(|| {
            d::expression_syntax(
                Span::new(offset, offset + text.len()),
                "empty expression".into(),
            )
        })?;
    lower(expr, offset)
}

/// Refuses an expression too big to handle safely, before it is parsed: parsing, evaluating,
/// printing and dropping an expression all recurse over its tree, whose depth the operators
/// and the nesting of parentheses and calls bound (`expr::MAX_EXPR_OPERATORS`, `MAX_EXPR_NESTING`).
fn size_limits(text: &str, offset: usize) -> Result<(), Diag> {
    use crate::expr::{MAX_EXPR_NESTING, MAX_EXPR_OPERATORS};
    let (mut operators, mut depth) = (0usize, 0usize);
    for (i, c) in text.char_indices() {
        match c {
            '+' | '-' | '*' | '/' | '^' | ',' => operators += 1,
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ => continue,
        }
        let what = if operators > MAX_EXPR_OPERATORS {
            ("operators in an expression", operators, MAX_EXPR_OPERATORS)
        } else if depth > MAX_EXPR_NESTING {
            ("nesting of an expression", depth, MAX_EXPR_NESTING)
        } else {
            continue;
        };
        return Err(d::limit_exceeded(
            what.0,
            what.1 as f64,
            &format!("at most {}", what.2),
            Span::new(offset + i, offset + i + c.len_utf8()),
        ));
    }
    Ok(())
}

fn span_of(pair: &Pair<'_, Rule>, offset: usize) -> Span {
    let s = pair.as_span();
    Span::new(s.start() + offset, s.end() + offset)
}

/// Lowers an `expr` pair (or any of its sub-rules) into an [`Expr`].
pub(crate) fn lower(pair: Pair<'_, Rule>, offset: usize) -> Result<Expr, Diag> {
    let span = span_of(&pair, offset);
    match pair.as_rule() {
        Rule::expr | Rule::term => {
            let mut inner = pair.into_inner();
            let first = inner.next().ok_or_else(|| bug(span))?;
            let mut acc = lower(first, offset)?;
            while let Some(op) = inner.next() {
                let rhs = inner.next().ok_or_else(|| bug(span))?;
                let op = match op.as_str() {
                    "+" => BinOp::Add,
                    "-" => BinOp::Sub,
                    "*" => BinOp::Mul,
                    _ => BinOp::Div,
                };
                acc = Expr::Bin(op, Box::new(acc), Box::new(lower(rhs, offset)?));
            }
            Ok(acc)
        }
        Rule::factor => {
            let mut inner = pair.into_inner();
            let first = inner.next().ok_or_else(|| bug(span))?;
            if first.as_rule() == Rule::neg {
                let operand = inner.next().ok_or_else(|| bug(span))?;
                Ok(Expr::Neg(Box::new(lower(operand, offset)?)))
            } else {
                lower(first, offset)
            }
        }
        Rule::power => {
            let mut inner = pair.into_inner();
            let base = lower(inner.next().ok_or_else(|| bug(span))?, offset)?;
            match (inner.next(), inner.next()) {
                (Some(_op), Some(exp)) => Ok(Expr::Bin(
                    BinOp::Pow,
                    Box::new(base),
                    Box::new(lower(exp, offset)?),
                )),
                _ => Ok(base),
            }
        }
        Rule::atom => lower(pair.into_inner().next().ok_or_else(|| bug(span))?, offset),
        Rule::number => pair.as_str().parse::<f64>().map(Expr::Num).map_err(|_| {
            d::expression_syntax(span, format!("`{}` is not a number", pair.as_str()))
        }),
        Rule::ident => Ok(Expr::Var(pair.as_str().to_string())),
        Rule::call => {
            let mut inner = pair.into_inner();
            let name = inner.next().ok_or_else(|| bug(span))?;
            let name_span = span_of(&name, offset);
            let func = Func::parse(name.as_str())
                .ok_or_else(|| d::unknown_function(name.as_str(), name_span))?;
            let args = inner
                .map(|a| lower(a, offset))
                .collect::<Result<Vec<_>, _>>()?;
            let (lo, hi) = func.arity();
            if args.len() < lo || hi.is_some_and(|h| args.len() > h) {
                return Err(d::expression_syntax(
                    span,
                    format!(
                        "`{}` takes {}, got {}",
                        func.name(),
                        arity_words(lo, hi),
                        args.len()
                    ),
                ));
            }
            Ok(Expr::Call(func, args))
        }
        _ => Err(bug(span)),
    }
}

fn arity_words(lo: usize, hi: Option<usize>) -> String {
    match hi {
        Some(1) if lo == 1 => "one argument".into(),
        Some(h) if h == lo => format!("{lo} arguments"),
        Some(h) => format!("{lo} to {h} arguments"),
        None => format!("at least {lo} argument{}", if lo == 1 { "" } else { "s" }),
    }
}

fn bug(span: Span) -> Diag {
    d::internal_bug(span, "the expression grammar produced an unexpected tree")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_and_display() {
        let e = parse("round(max(0.3 * minsplit, 1))", 0).unwrap();
        assert_eq!(e.to_string(), "round(max(0.3 * minsplit, 1))");
        let e = parse("-2^2 + 3 * dim - 1", 0).unwrap();
        assert_eq!(e.eval(&|_| Some(2.0)).unwrap(), -4.0 + 6.0 - 1.0);
        let e = parse("2^3^2", 0).unwrap();
        assert_eq!(e.eval(&|_| None).unwrap(), 512.0);
        let e = parse("8 / 2 / 2", 0).unwrap();
        assert_eq!(e.eval(&|_| None).unwrap(), 2.0);
        assert_eq!(parse("1e-4*10", 0).unwrap().eval(&|_| None).unwrap(), 1e-3);
    }

    #[test]
    fn errors_point_into_the_source() {
        let err = parse("5 * ", 10).unwrap_err();
        assert_eq!(err.code, crate::diagnostic::Code::SyntaxExpression);
        assert!(err.labels[0].span.start >= 10);
        let err = parse("rnd(x)", 3).unwrap_err();
        assert_eq!(err.code, crate::diagnostic::Code::UnknownFunction);
        assert_eq!(err.labels[0].span, Span::new(3, 6));
        assert_eq!(
            parse("4#00 * dim", 0).unwrap_err().labels[0].span,
            Span::new(1, 2)
        );
        assert_eq!(
            parse("round(1, 2)", 0).unwrap_err().code,
            crate::diagnostic::Code::SyntaxExpression
        );
    }
}
