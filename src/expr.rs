//! Small arithmetic expressions: relative variables (`minbucket = round(max(0.3 * minsplit, 1))`)
//! and controls written over `dim` (`size = 5 * dim`).
//!
//! The syntax front ends parse into [`Expr`]; this module only evaluates. An expression is
//! plain data and part of the plan, so the same expression prints the same in both syntaxes.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Operators in one expression, and nesting depth of its parentheses and calls (the parser,
/// `syntax::expr`, refuses more; `check::limits` lists them with the other limits).
pub const MAX_EXPR_OPERATORS: usize = 256;
pub const MAX_EXPR_NESTING: usize = 32;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Expr {
    Num(f64),
    /// A variable (tuned, fixed or relative) or, in controls, `dim`.
    Var(String),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// The functions an expression may call, with their arities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Func {
    Round,
    Floor,
    Ceil,
    Abs,
    Sqrt,
    Log,
    Log10,
    Log2,
    Exp,
    Min,
    Max,
}

impl Func {
    pub const ALL: &'static [Func] = &[
        Func::Round,
        Func::Floor,
        Func::Ceil,
        Func::Abs,
        Func::Sqrt,
        Func::Log,
        Func::Log10,
        Func::Log2,
        Func::Exp,
        Func::Min,
        Func::Max,
    ];

    pub fn parse(name: &str) -> Option<Func> {
        Func::ALL.iter().copied().find(|f| f.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Func::Round => "round",
            Func::Floor => "floor",
            Func::Ceil => "ceil",
            Func::Abs => "abs",
            Func::Sqrt => "sqrt",
            Func::Log => "log",
            Func::Log10 => "log10",
            Func::Log2 => "log2",
            Func::Exp => "exp",
            Func::Min => "min",
            Func::Max => "max",
        }
    }

    /// (minimum, maximum) number of arguments; `None` means no upper limit.
    pub fn arity(self) -> (usize, Option<usize>) {
        match self {
            Func::Min | Func::Max => (1, None),
            _ => (1, Some(1)),
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("unknown name `{0}`")]
    UnknownName(String),
    #[error("`{func}` takes {expected} argument(s), got {got}")]
    Arity {
        func: &'static str,
        expected: String,
        got: usize,
    },
    #[error("the expression is not a finite number ({0})")]
    NotFinite(f64),
}

impl Expr {
    /// Evaluates with `lookup` resolving names. Non-finite results are an error, so a relative
    /// variable can never hand NaN to an objective unnoticed.
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        let v = self.eval_inner(lookup)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(EvalError::NotFinite(v))
        }
    }

    fn eval_inner(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        Ok(match self {
            Expr::Num(x) => *x,
            Expr::Var(name) => lookup(name).ok_or_else(|| EvalError::UnknownName(name.clone()))?,
            Expr::Neg(e) => -e.eval_inner(lookup)?,
            Expr::Bin(op, a, b) => {
                let (a, b) = (a.eval_inner(lookup)?, b.eval_inner(lookup)?);
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => a.powf(b),
                }
            }
            Expr::Call(func, args) => {
                let (lo, hi) = func.arity();
                if args.len() < lo || hi.is_some_and(|h| args.len() > h) {
                    let expected = match hi {
                        Some(h) if h == lo => format!("{lo}"),
                        Some(h) => format!("{lo} to {h}"),
                        None => format!("at least {lo}"),
                    };
                    return Err(EvalError::Arity {
                        func: func.name(),
                        expected,
                        got: args.len(),
                    });
                }
                let vals = args
                    .iter()
                    .map(|a| a.eval_inner(lookup))
                    .collect::<Result<Vec<_>, _>>()?;
                let x = vals[0];
                match func {
                    // R's round() rounds half to even; SPOTMisc's relative variables use it.
                    Func::Round => x.round_ties_even(),
                    Func::Floor => x.floor(),
                    Func::Ceil => x.ceil(),
                    Func::Abs => x.abs(),
                    Func::Sqrt => x.sqrt(),
                    Func::Log => x.ln(),
                    Func::Log10 => x.log10(),
                    Func::Log2 => x.log2(),
                    Func::Exp => x.exp(),
                    Func::Min => vals.iter().copied().fold(f64::INFINITY, f64::min),
                    Func::Max => vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                }
            }
        })
    }

    /// Every variable name the expression mentions, in order of appearance (with repeats).
    pub fn names(&self) -> Vec<&str> {
        let mut out = Vec::new();
        self.collect_names(&mut out);
        out
    }

    fn collect_names<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Expr::Num(_) => {}
            Expr::Var(n) => out.push(n),
            Expr::Neg(e) => e.collect_names(out),
            Expr::Bin(_, a, b) => {
                a.collect_names(out);
                b.collect_names(out);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.collect_names(out)),
        }
    }

    fn precedence(&self) -> u8 {
        match self {
            Expr::Bin(BinOp::Add | BinOp::Sub, ..) => 1,
            Expr::Bin(BinOp::Mul | BinOp::Div, ..) => 2,
            Expr::Neg(_) => 3,
            Expr::Bin(BinOp::Pow, ..) => 4,
            _ => 5,
        }
    }
}

/// Canonical source form, the same in TOML strings and `.spot` files.
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Num(x) => write!(f, "{x}"),
            Expr::Var(n) => f.write_str(n),
            Expr::Neg(e) => {
                if e.precedence() < 3 {
                    write!(f, "-({e})")
                } else {
                    write!(f, "-{e}")
                }
            }
            Expr::Bin(op, a, b) => {
                let p = self.precedence();
                let sym = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                };
                // Left-associative except `^`; parenthesize the side that would re-associate.
                let (lp, rp) = if *op == BinOp::Pow {
                    (p + 1, p)
                } else {
                    (p, p + 1)
                };
                let side = |e: &Expr, min: u8, f: &mut fmt::Formatter<'_>| {
                    if e.precedence() < min {
                        write!(f, "({e})")
                    } else {
                        write!(f, "{e}")
                    }
                };
                side(a, lp, f)?;
                write!(f, " {sym} ")?;
                side(b, rp, f)
            }
            Expr::Call(func, args) => {
                write!(f, "{}(", func.name())?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(n: &str) -> Box<Expr> {
        Box::new(Expr::Var(n.into()))
    }

    #[test]
    fn evaluates_relative_variable() {
        // round(max(0.3 * minsplit, 1))
        let e = Expr::Call(
            Func::Round,
            vec![Expr::Call(
                Func::Max,
                vec![
                    Expr::Bin(BinOp::Mul, Box::new(Expr::Num(0.3)), var("minsplit")),
                    Expr::Num(1.0),
                ],
            )],
        );
        let at = |v: f64| e.eval(&|n| (n == "minsplit").then_some(v)).unwrap();
        assert_eq!(at(20.0), 6.0);
        assert_eq!(at(1.0), 1.0);
        assert_eq!(e.names(), vec!["minsplit"]);
        assert_eq!(e.to_string(), "round(max(0.3 * minsplit, 1))");
    }

    #[test]
    fn errors_are_reported() {
        let e = Expr::Bin(BinOp::Div, Box::new(Expr::Num(1.0)), var("dim"));
        assert_eq!(
            e.eval(&|_| Some(0.0)),
            Err(EvalError::NotFinite(f64::INFINITY))
        );
        assert_eq!(e.eval(&|_| None), Err(EvalError::UnknownName("dim".into())));
    }

    #[test]
    fn display_parenthesizes() {
        let e = Expr::Bin(
            BinOp::Mul,
            Box::new(Expr::Bin(BinOp::Add, var("a"), var("b"))),
            Box::new(Expr::Bin(BinOp::Sub, var("c"), var("d"))),
        );
        assert_eq!(e.to_string(), "(a + b) * (c - d)");
        let e = Expr::Bin(
            BinOp::Sub,
            var("a"),
            Box::new(Expr::Bin(BinOp::Sub, var("b"), var("c"))),
        );
        assert_eq!(e.to_string(), "a - (b - c)");
    }
}
