//! Neither front end panics, whatever it is fed: arbitrary text, and real specs with bytes
//! inserted, deleted or replaced (bounded case counts, so CI stays fast). Whatever compiles
//! can also be formatted in both syntaxes without panicking.

use proptest::prelude::*;
use spotlang::cli::fmt::format_source;
use spotlang::frontend::compile_str;
use spotlang::syntax::Format;

const SEEDS: &[(&str, Format)] = &[
    (
        include_str!("../specs/ch11-ddpg-pendulum.toml"),
        Format::Toml,
    ),
    (
        include_str!("../specs/ch11-ddpg-pendulum.spot"),
        Format::Spot,
    ),
    (include_str!("../specs/rpart-relvars.spot"), Format::Spot),
    (include_str!("../specs/rpart-relvars.toml"), Format::Toml),
    (include_str!("../specs/branin.toml"), Format::Toml),
    (include_str!("../specs/ch11-quick.toml"), Format::Toml),
];

/// Pieces that make mutations land on interesting syntax.
const TOKENS: &[&str] = &[
    "[",
    "]",
    "{",
    "}",
    "(",
    ")",
    "=",
    ",",
    "\"",
    "#",
    "\n",
    "-",
    "^",
    "*",
    "dim",
    "1e400",
    "tune",
    "fix",
    "rel",
    "via",
    "default",
    ":",
    "0",
    "-0.3",
    "[tunevars.x]",
    "[control]",
    "design",
    "round(",
    "nan",
    "inf",
    "\u{feff}",
    "é",
    "9999999999999999999999",
];

fn exercise(src: &str, format: Format) {
    let out = compile_str(src, format);
    let _ = spotlang::diagnostic::render(&out.diags, "fuzz", src, false);
    // `fmt` formats whatever parses, checked or not: it may refuse, never panic.
    if out.plan.is_none() {
        for to in [Format::Toml, Format::Spot] {
            let _ = format_source("fuzz", src, format, to, false);
        }
    }
    // Whatever compiles converts to both forms, and the conversion keeps the plan.
    if let Some(plan) = out.plan {
        for to in [Format::Toml, Format::Spot] {
            let text = format_source("fuzz", src, format, to, false)
                .unwrap_or_else(|e| panic!("cannot format {src:?} as {to:?}: {e}"));
            let back = compile_str(&text, to);
            assert_eq!(back.plan.as_ref(), Some(&plan), "{src:?} → {to:?}:\n{text}");
        }
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, usize),
    Delete(usize, usize),
    Replace(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Edit::Insert(a, t)),
        (any::<usize>(), 1usize..12).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Edit::Replace(a, t)),
    ]
}

fn apply(src: &str, edits: &[Edit]) -> String {
    let mut s: Vec<char> = src.chars().collect();
    for e in edits {
        let len = s.len().max(1);
        match *e {
            Edit::Insert(at, t) => {
                let at = at % (s.len() + 1);
                s.splice(at..at, TOKENS[t].chars());
            }
            Edit::Delete(at, n) => {
                let at = at % len;
                let end = (at + n).min(s.len());
                if at < end {
                    s.drain(at..end);
                }
            }
            Edit::Replace(at, t) => {
                if !s.is_empty() {
                    let at = at % s.len();
                    s.splice(at..=at, TOKENS[t].chars());
                }
            }
        }
    }
    s.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(src in "\\PC{0,300}") {
        exercise(&src, Format::Toml);
        exercise(&src, Format::Spot);
    }

    #[test]
    fn token_soup_never_panics(parts in proptest::collection::vec(0..TOKENS.len(), 0..60)) {
        let src: String = parts.iter().map(|&i| TOKENS[i]).collect::<Vec<_>>().join(" ");
        exercise(&src, Format::Toml);
        exercise(&src, Format::Spot);
    }

    #[test]
    fn mutated_specs_never_panic(seed in 0..SEEDS.len(), edits in proptest::collection::vec(edit(), 1..6)) {
        let (src, format) = SEEDS[seed];
        exercise(&apply(src, &edits), format);
    }
}

/// A Branin spec with the sizes the checker limits set from the fuzzer's numbers.
fn sized_spec(sizes: &Sizes) -> String {
    format!(
        "[experiment]\nname = \"s\"\nobjective = \"branin\"\n\n\
         [tunevars.x1]\ntype = \"numeric\"\nlower = -{b:e}\nupper = {b:e}\n\n\
         [tunevars.x2]\ntype = \"numeric\"\nlower = 0\nupper = 15\n\n\
         [control]\nfun_evals = \"{fe}{ops}\"\nnoise = true\nreplicates = {r}\nbatch = {bt}\n\
         design = {{ type = \"lhd\", size = {ds}, replicates = {dr} }}\n\
         optimizer = {{ type = \"de\", population = {pop} }}\n\n\
         [validation]\nreplicates = {vr}\n",
        b = sizes.bound,
        fe = sizes.fun_evals,
        ops = " + 0".repeat(sizes.terms),
        r = sizes.replicates,
        bt = sizes.batch,
        ds = sizes.design,
        dr = sizes.design_replicates,
        pop = sizes.population,
        vr = sizes.validation,
    )
}

#[derive(Debug, Clone)]
struct Sizes {
    bound: f64,
    fun_evals: u64,
    terms: usize,
    replicates: u64,
    batch: u64,
    design: u64,
    design_replicates: u64,
    population: u64,
    validation: u64,
}

/// Counts spread over many orders of magnitude, so both sides of every limit are hit.
fn count() -> impl Strategy<Value = u64> {
    (0u32..=13, 1u64..10).prop_map(|(e, m)| m * 10u64.pow(e))
}

fn sizes() -> impl Strategy<Value = Sizes> {
    (
        (0i32..=308, count(), 0usize..400, count(), count()),
        (count(), count(), count(), count()),
    )
        .prop_map(|((e, fe, terms, r, bt), (ds, dr, pop, vr))| Sizes {
            bound: 10f64.powi(e),
            fun_evals: fe,
            terms,
            replicates: r,
            batch: bt,
            design: ds,
            design_replicates: dr,
            population: pop,
            validation: vr,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Whatever sizes a spec asks for, checking it never panics or allocates them, and a spec
    /// that compiles stays within every limit the checker enforces.
    #[test]
    fn sizes_are_checked_not_allocated(s in sizes()) {
        use spotlang::check::limits as l;
        let src = sized_spec(&s);
        let out = compile_str(&src, Format::Toml);
        let _ = spotlang::diagnostic::render(&out.diags, "sizes", &src, false);
        if let Some(p) = out.plan {
            let c = &p.control;
            prop_assert!(c.fun_evals <= l::MAX_FUN_EVALS);
            prop_assert!(c.replicates <= l::MAX_REPEATS && c.batch <= l::MAX_REPEATS);
            prop_assert!(c.design.size <= l::MAX_FUN_EVALS);
            prop_assert!(c.design.replicates <= l::MAX_REPEATS);
            prop_assert!(c.optimizer.population <= l::MAX_POPULATION);
            prop_assert!(p.validation.as_ref().is_some_and(|v| v.replicates <= l::MAX_REPEATS));
            prop_assert!(p.dimensions.iter().all(|d| d.lower.abs() <= l::MAX_BOUND
                && d.upper.abs() <= l::MAX_BOUND && (d.upper - d.lower).is_finite()));
            prop_assert!(s.terms <= l::MAX_EXPR_OPERATORS);
        }
    }
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let deep = format!(
        "experiment e {{ rel a = {}1{} }}",
        "(".repeat(5000),
        ")".repeat(5000)
    );
    let out = compile_str(&deep, Format::Spot);
    assert!(out.has_errors());
    let deep_toml = format!("a = {}1{}", "[".repeat(5000), "]".repeat(5000));
    let out = compile_str(&deep_toml, Format::Toml);
    assert!(out.has_errors());
    let deep_expr = format!(
        "[relvars]\na = \"{}1{}\"",
        "(".repeat(5000),
        ")".repeat(5000)
    );
    let _ = compile_str(&deep_expr, Format::Toml);
}

#[test]
fn spans_inside_multibyte_text_render() {
    for src in [
        "experiment é {",
        "[control]\nfun_evals = é\n",
        "experiment e { tune x : numeric [0, é] }",
    ] {
        for f in [Format::Toml, Format::Spot] {
            let out = compile_str(src, f);
            assert!(out.has_errors());
            let text = spotlang::diagnostic::render(&out.diags, "m", src, false);
            assert!(text.contains("spotlang::"), "{text}");
        }
    }
}
