//! Every file in `tests/bad-specs/` is named after the diagnostic code it must produce
//! (`bounds-inverted.spot` → `spotlang::bounds::inverted`); the rendered report (no colour,
//! width 80) is snapshotted. Every code has an explanation, and every code a user can trigger
//! has a bad spec.

use spotlang::diagnostic::{Code, Level, render};
use spotlang::frontend::compile_str;
use spotlang::syntax::Format;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn bad_specs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-specs")
}

fn code_of(path: &Path) -> Code {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .expect("file stem");
    let code = stem.replacen('-', "::", 1);
    Code::parse(&code).unwrap_or_else(|| panic!("{}: no code `{code}`", path.display()))
}

#[test]
fn bad_specs_report_their_code() {
    insta::glob!("bad-specs", "*.{toml,spot}", |path| {
        let src = std::fs::read_to_string(path).expect("readable");
        let format = Format::from_path(path).expect("extension");
        let code = code_of(path);
        let out = compile_str(&src, format);
        assert!(
            out.diags.iter().any(|d| d.code == code),
            "{}: expected {code}, got {:?}",
            path.display(),
            out.diags
                .iter()
                .map(|d| d.code.as_str())
                .collect::<Vec<_>>()
        );
        // Errors stop compilation; a warning-only spec still compiles.
        assert_eq!(out.plan.is_none(), out.has_errors(), "{}", path.display());
        for d in &out.diags {
            assert!(
                !d.labels.is_empty(),
                "{}: {} has no span",
                path.display(),
                d.code
            );
            assert!(d.labels[0].span.end <= src.len());
        }
        let name = format!("bad-specs/{}", path.file_name().unwrap().to_string_lossy());
        insta::assert_snapshot!(render(&out.diags, &name, &src, false));
    });
}

#[test]
fn enough_bad_specs_in_both_syntaxes() {
    let mut toml = 0;
    let mut spot = 0;
    let mut covered = HashSet::new();
    for e in std::fs::read_dir(bad_specs()).unwrap() {
        let path = e.unwrap().path();
        match Format::from_path(&path) {
            Some(Format::Toml) => toml += 1,
            Some(Format::Spot) => spot += 1,
            None => continue,
        }
        covered.insert(code_of(&path));
    }
    assert!(toml + spot >= 25, "{toml} + {spot} bad specs");
    assert!(toml >= 10 && spot >= 10, "{toml} TOML, {spot} .spot");
    // Codes no spec text can trigger: file problems, a command that cannot start (found on
    // the file system, tested in tests/ux.rs) and the internal-bug guard.
    let untriggerable = [
        Code::FileUnknownExtension,
        Code::FileUnreadable,
        Code::CommandUnrunnable,
        Code::InternalBug,
    ];
    for c in Code::ALL {
        // The warm-start codes compare a spec with earlier run folders: tests/growth.rs.
        if !untriggerable.contains(c) && !c.as_str().starts_with("spotlang::warm::") {
            assert!(covered.contains(c), "no bad spec for {c}");
        }
    }
}

#[test]
fn every_code_is_explained_with_examples() {
    let mut seen = HashSet::new();
    for c in Code::ALL {
        assert!(seen.insert(c.as_str()), "{c} is used twice");
        assert!(c.as_str().starts_with("spotlang::"));
        let rest = &c.as_str()["spotlang::".len()..];
        let parts: Vec<&str> = rest.split("::").collect();
        assert_eq!(parts.len(), 2, "{c}: spotlang::<area>::<name>");
        assert!(
            parts
                .iter()
                .all(|p| p.chars().all(|ch| ch.is_ascii_lowercase() || ch == '_')),
            "{c} is snake_case"
        );
        let text = c.explain();
        assert!(text.contains("Wrong:") && text.contains("Fixed:"), "{c}");
        assert_eq!(Code::parse(c.as_str()), Some(*c));
        assert_eq!(Code::parse(rest), Some(*c));
    }
}

#[test]
fn all_errors_in_one_pass() {
    let src = r#"
[experiment]
name = "many"
objective = "ddpg_pendulum"

[tunevars.gamma]
type = "numeric"
lower = -4
upper = 0.5
transform = "1-10^x"

[tunevars.activation]
type = "factor"
levels = ["relu", "relu"]

[fixvars]
max_episode = 50

[control]
funEvals = 300
replicates = 0
"#;
    let out = compile_str(src, Format::Toml);
    let codes: HashSet<&str> = out.diags.iter().map(|d| d.code.as_str()).collect();
    for want in [
        "spotlang::bounds::outside_domain",
        "spotlang::factor::duplicate_level",
        "spotlang::objective::unknown_param",
        "spotlang::key::spot_r_name",
        "spotlang::value::not_positive",
    ] {
        assert!(codes.contains(want), "missing {want} in {codes:?}");
    }
}

#[test]
fn did_you_mean_names_the_right_key() {
    let src = "experiment e {\n  objective ddpg_pendulum\n  tune critc_lr : numeric [-5, -1] via 10^x\n}\n";
    let out = compile_str(src, Format::Spot);
    let d = out
        .diags
        .iter()
        .find(|d| d.code == Code::ObjectiveUnknownParam)
        .expect("unknown parameter reported");
    assert_eq!(d.help.as_deref(), Some("did you mean `critic_lr`?"));
    assert_eq!(
        &src[d.labels[0].span.start..d.labels[0].span.end],
        "critc_lr"
    );
}

#[test]
fn warnings_are_not_errors() {
    let src = std::fs::read_to_string(bad_specs().join("budget-no_sequential.toml")).unwrap();
    let out = compile_str(&src, Format::Toml);
    assert!(out.plan.is_some());
    assert!(out.diags.iter().all(|d| d.code.level() == Level::Warning));
}

/// A one-variable `sphere` spec of 30 evaluations with `control` added to its `[control]`
/// table.
fn sphere_spec(control: &str) -> String {
    format!(
        "[experiment]\nname = \"t\"\nobjective = \"sphere\"\n\
         [tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
         [control]\nfun_evals = 30\n{control}\n"
    )
}

/// The spec text under the first label of the diagnostic `code`, which must reject `src`.
fn rejected_at<'a>(src: &'a str, code: &str) -> &'a str {
    let out = compile_str(src, Format::Toml);
    assert!(out.plan.is_none(), "{src}");
    let d = out
        .diags
        .iter()
        .find(|d| d.code.as_str() == code)
        .unwrap_or_else(|| panic!("{code} for {src}: {:?}", out.diags));
    let span = d.labels.first().expect("a labelled span").span;
    &src[span.start..span.end]
}

/// `model.escape` is a fraction in [0, 1) (0: off); outside it, or not a number, is an error
/// at the value, and with a target other than `ei` a warning that it is ignored.
#[test]
fn escape_is_a_checked_fraction() {
    let spec = |model: &str| {
        format!(
            "[experiment]\nname = \"t\"\nobjective = \"sphere\"\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [control]\nfun_evals = 30\nmodel = {{ type = \"kriging\"{model} }}\n"
        )
    };
    let ok = compile_str(&spec(", target = \"ei\", escape = 1e-3"), Format::Toml);
    assert!(ok.diags.is_empty(), "{:?}", ok.diags);
    assert_eq!(ok.plan.expect("valid spec").control.model.escape, 1e-3);
    let off = compile_str(&spec(", target = \"ei\", escape = 0"), Format::Toml);
    let plan = off.plan.expect("0 switches it off");
    assert_eq!(plan.control.model.escape, 0.0);
    // Off, it leaves the plan's JSON (and so its fingerprint) as it was before the key.
    let json = serde_json::to_string(&plan).unwrap();
    assert!(!json.contains("escape"), "{json}");
    for (model, code, value) in [
        (", escape = -0.1", "spotlang::value::out_of_range", "-0.1"),
        (", escape = 1", "spotlang::value::out_of_range", "1"),
        (", escape = true", "spotlang::value::wrong_type", "true"),
    ] {
        let src = spec(model);
        assert_eq!(rejected_at(&src, code), value, "{src}");
    }
    let src = spec(", target = \"y\", escape = 0.01");
    let out = compile_str(&src, Format::Toml);
    assert!(out.plan.is_some(), "a warning only");
    let codes: Vec<&str> = out.diags.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["spotlang::model::escape_without_ei"]);
    let span = out.diags[0].labels[0].span;
    assert_eq!(&src[span.start..span.end], "0.01");
}

/// `model.warm_fit` is a fraction of growth in [0, 100] and `model.compress_tail` a boolean;
/// the default profile sets 0.2 for Kriging when named without noise and 0.5 under noise (its
/// model there, with a likelihood search of 100 evaluations per hyperparameter instead of
/// SPOT's 200) and compresses the tail without noise, `spot` leaves both off (and out of the
/// plan's JSON), and a spec's own value wins.
#[test]
fn warm_fit_is_a_checked_fraction() {
    let plan = |control: &str| {
        let out = compile_str(&sphere_spec(control), Format::Toml);
        assert!(out.diags.is_empty(), "{:?}", out.diags);
        out.plan.expect("valid spec")
    };
    assert_eq!(plan("model = \"kriging\"").control.model.warm_fit, 0.2);
    let noisy = plan("noise = true\nreplicates = 2");
    assert_eq!(noisy.control.model.warm_fit, 0.5);
    assert_eq!(noisy.control.model.budget_per_parameter, 100);
    assert!(
        noisy
            .deviations
            .iter()
            .any(|d| d.starts_with("Likelihood search: 100 evaluations"))
    );
    assert_eq!(
        plan(
            "noise = true\nreplicates = 2\nmodel = { warm_fit = 0.2, budget_per_parameter = 200 }"
        )
        .control
        .model
        .budget_per_parameter,
        200
    );
    let spot = plan("profile = \"spot\"");
    assert_eq!(spot.control.model.warm_fit, 0.0);
    assert!(!serde_json::to_string(&spot).unwrap().contains("warm_fit"));
    assert_eq!(
        plan("model = { type = \"kriging\", warm_fit = 0.5 }")
            .control
            .model
            .warm_fit,
        0.5
    );
    assert_eq!(
        plan("model = { type = \"kriging\", warm_fit = 0 }")
            .control
            .model
            .warm_fit,
        0.0
    );
    assert_eq!(
        plan("profile = \"spot\"\nmodel = { warm_fit = 1 }")
            .control
            .model
            .warm_fit,
        1.0
    );
    // The GP (the default model without noise) always starts from its previous fit; the
    // key is Kriging's.
    assert_eq!(plan("").control.model.warm_fit, 0.0);
    // The upper tail of y is compressed by default without noise only; a spec's value wins.
    assert!(plan("").control.model.compress_tail);
    assert!(
        !plan("noise = true\nreplicates = 2")
            .control
            .model
            .compress_tail
    );
    assert!(!spot.control.model.compress_tail);
    assert!(
        !serde_json::to_string(&spot)
            .unwrap()
            .contains("compress_tail")
    );
    assert!(
        !plan("model = { compress_tail = false }")
            .control
            .model
            .compress_tail
    );
    assert!(
        plan("profile = \"spot\"\nmodel = { compress_tail = true }")
            .control
            .model
            .compress_tail
    );
    for (model, code, value) in [
        (
            "model = { warm_fit = -0.1 }",
            "spotlang::value::out_of_range",
            "-0.1",
        ),
        (
            "model = { warm_fit = 101 }",
            "spotlang::value::out_of_range",
            "101",
        ),
        (
            "model = { warm_fit = true }",
            "spotlang::value::wrong_type",
            "true",
        ),
        (
            "model = { compress_tail = 1 }",
            "spotlang::value::wrong_type",
            "1",
        ),
    ] {
        let src = sphere_spec(model);
        assert_eq!(rejected_at(&src, code), value, "{src}");
    }
}

/// The refinements SPOT lacks (`optimizer.polish`, `model.exploit_last`) are counts that may
/// be 0 (off) or an expression over `dim`; anything else is a diagnostic with its span.
#[test]
fn polish_and_exploit_last_are_checked_counts() {
    let spec = |model: &str, optimizer: &str| {
        format!(
            "[experiment]\nname = \"t\"\nobjective = \"sphere\"\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [tunevars.x2]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [control]\nfun_evals = 30\n\
             model = {{ type = \"kriging\"{model} }}\noptimizer = {{ type = \"de\"{optimizer} }}\n"
        )
    };
    let ok = compile_str(
        &spec(", exploit_last = 2", ", polish = \"100 * dim\""),
        Format::Toml,
    );
    let plan = ok.plan.expect("valid spec");
    assert_eq!(plan.control.optimizer.polish, 200);
    assert_eq!(plan.control.model.exploit_last, 2);
    let off = compile_str(&spec(", exploit_last = 0", ", polish = 0"), Format::Toml);
    let plan = off.plan.expect("0 switches them off");
    assert_eq!(
        (
            plan.control.optimizer.polish,
            plan.control.model.exploit_last
        ),
        (0, 0)
    );
    for (model, optimizer, code) in [
        ("", ", polish = -5", "spotlang::value::out_of_range"),
        (", exploit_last = 1.5", "", "spotlang::value::not_integer"),
        (", exploit_last = true", "", "spotlang::value::wrong_type"),
    ] {
        let src = spec(model, optimizer);
        let want = if model.is_empty() { "-5" } else { &model[16..] };
        assert_eq!(rejected_at(&src, code), want.trim(), "{src}");
    }
}

/// An unclosed array swallows the rest of the file: the parser's recovery then finds an error
/// on nearly every later line. The first one is the cause, and it comes alone.
#[test]
fn a_syntax_error_comes_first_and_alone() {
    let mut src = String::from(
        "[experiment]\nname = \"q\"\nobjective = \"sphere\"\n\n[tunevars.x1]\ntype = \"factor\"\nlevels = [\"a\", \"b\"\n",
    );
    for i in 2..12 {
        src.push_str(&format!(
            "\n[tunevars.x{i}]\ntype = \"numeric\"\nlower = 0\nupper = 1\ndefault = 0.5\n"
        ));
    }
    src.push_str("\n[control]\nfun_evals = 40\n");
    let out = compile_str(&src, Format::Toml);
    assert_eq!(out.diags.len(), 1, "{:#?}", out.diags);
    let d = &out.diags[0];
    assert_eq!(d.code, Code::SyntaxToml);
    let at = d.labels[0].span.start;
    let line = src[..at].matches('\n').count() + 1;
    assert!(
        line <= 9,
        "points at line {line}, not near the unclosed array on line 7"
    );
    // The opening bracket is labelled too.
    let bracket = src.find("levels = [").expect("array") + "levels = ".len();
    assert!(
        d.labels
            .iter()
            .any(|l| l.span.start == bracket && l.text.contains("never closed")),
        "{:#?}",
        d.labels
    );
    // .spot: a syntax error is reported alone as well.
    let spot = "experiment e {\n  objective sphere\n  tune x1 : numeric [0, 1\n  tune x2 : numeric [0, 1]\n}\n";
    let out = compile_str(spot, Format::Spot);
    assert_eq!(out.diags.len(), 1, "{:#?}", out.diags);
    assert_eq!(out.diags[0].code, Code::SyntaxSpot);
}

/// A misspelt key of a tuned variable is one error, not also a default "out of bounds" that
/// only follows from the transform being ignored.
#[test]
fn a_misspelt_key_does_not_cascade() {
    let src = "[experiment]\nname = \"q\"\nobjective = \"ddpg_pendulum\"\n\n[tunevars.critic_lr]\ntype = \"numeric\"\nlower = -5\nupper = -1\ntranform = \"10^x\"\ndefault = 0.002\n";
    let out = compile_str(src, Format::Toml);
    let codes: Vec<&str> = out.diags.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["spotlang::key::unknown"], "{:#?}", out.diags);
    assert_eq!(
        out.diags[0].help.as_deref(),
        Some("did you mean `transform`?")
    );
}

/// `control.profile`: `spot` or `default` (also when absent); an unknown word is an error at
/// the value with a did-you-mean. The `default` profile fills only the keys a spec leaves
/// unset; `spot` leaves SPOT's defaults.
#[test]
fn profile_is_checked_and_only_fills_unset_keys() {
    let spec = |control: &str| {
        format!(
            "[experiment]\nname = \"t\"\nobjective = \"sphere\"\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [tunevars.x2]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [control]\nfun_evals = 60\n{control}\n"
        )
    };
    use spotlang::plan::{OptimizerKind, Profile, Target};
    let plan = |control: &str| {
        let out = compile_str(&spec(control), Format::Toml);
        assert!(!out.has_errors(), "{:?}", out.diags);
        out.plan.expect("valid spec")
    };
    let spot = plan("profile = \"spot\"");
    assert_eq!(spot.control.profile, Profile::Spot);
    assert_eq!(spot.control.model.target, Target::Y);
    assert_eq!(spot.control.optimizer.kind, OptimizerKind::Lhd);
    assert_eq!(spot.control.optimizer.polish, 0);
    assert_eq!(spot.control.model.escape, 0.0);
    assert!(!spot.deviations.iter().any(|d| d.contains("Profile")));
    let def = plan("");
    assert_eq!(def, plan("profile = \"default\""));
    assert_eq!(def.control.profile, Profile::Default);
    assert_eq!(def.control.model.target, Target::Ei);
    assert_eq!(def.control.optimizer.kind, OptimizerKind::De);
    // The GP's search (no noise): 200 · dim, the second search 100 · dim, the polish 50 · dim;
    // Kriging's 2000 · dim (as many for the second search, polish 100 · dim), under noise
    // 200 · dim.
    assert_eq!(def.control.optimizer.fun_evals, 400);
    assert_eq!(def.control.optimizer.multistart, 200);
    assert_eq!(def.control.optimizer.polish, 100);
    let kriging = plan("model = \"kriging\"");
    assert_eq!(kriging.control.optimizer.fun_evals, 4000);
    assert_eq!(kriging.control.optimizer.multistart, 4000);
    assert_eq!(kriging.control.optimizer.polish, 200);
    let noisy = plan("noise = true\nreplicates = 2");
    assert_eq!(noisy.control.optimizer.fun_evals, 400);
    assert_eq!(noisy.control.optimizer.multistart, 400);
    assert_eq!(def.control.model.escape, 1e-3);
    assert_eq!(def.control.model.exploit_last, 8);
    assert_eq!(def.control.model.log10_lambda, (-10.0, -6.0));
    assert_eq!(def.control.design.size, 10);
    assert!(
        def.deviations
            .iter()
            .any(|d| d.starts_with("Profile (default)"))
    );
    assert!(def.deviations.iter().any(|d| d.starts_with("Polish")));
    let json = serde_json::to_value(&def).unwrap();
    assert_eq!(json["control"]["profile"], "default");
    // Keys the spec sets win over the profile.
    let set = plan(
        "model = { target = \"y\", escape = 0 }\n\
         optimizer = { type = \"lhd\", polish = 0 }\ndesign = { size = 7 }",
    );
    assert_eq!(set.control.model.target, Target::Y);
    assert_eq!(set.control.model.escape, 0.0);
    assert_eq!(set.control.optimizer.kind, OptimizerKind::Lhd);
    assert_eq!(set.control.optimizer.fun_evals, 100);
    assert_eq!(set.control.optimizer.polish, 0);
    assert_eq!(set.control.design.size, 7);
    // A small budget keeps the default design at most half of it.
    let small = compile_str(
        &spec("").replace("fun_evals = 60", "fun_evals = 12"),
        Format::Toml,
    );
    assert_eq!(small.plan.expect("fits").control.design.size, 6);
    let src = spec("profile = \"spto\"");
    assert_eq!(
        rejected_at(&src, "spotlang::value::unknown_choice"),
        "\"spto\""
    );
    let out = compile_str(&src, Format::Toml);
    let help = out.diags[0].help.clone().unwrap_or_default();
    assert!(help.contains("spot"), "{help}");
}

/// `model.type = "gp"` is accepted in both spellings and under both profiles; an unknown
/// type is refused with its span and a help that names both models.
#[test]
fn model_type_gp_is_checked() {
    use spotlang::plan::ModelKind;
    for control in [
        "model = \"gp\"",
        "model = { type = \"gp\", target = \"ei\" }",
        "profile = \"spot\"\nmodel = { type = \"gp\" }",
    ] {
        let out = compile_str(&sphere_spec(control), Format::Toml);
        assert!(!out.has_errors(), "{control}: {:?}", out.diags);
        assert_eq!(out.plan.expect("valid").control.model.kind, ModelKind::Gp);
    }
    let spot = compile_str(&sphere_spec("profile = \"spot\""), Format::Toml);
    assert_eq!(
        spot.plan.expect("valid").control.model.kind,
        ModelKind::Kriging
    );
    // Under the default profile the model is the GP without noise and Kriging under noise,
    // unless named. The GP's design is 10 points; Kriging's a fifth of the budget, between
    // 10 and 3·dim + 2.
    let wide = |fun_evals: usize, control: &str| {
        let mut vars = String::new();
        for i in 1..=5 {
            vars += &format!("[tunevars.x{i}]\ntype = \"numeric\"\nlower = 0\nupper = 1\n");
        }
        let src = format!(
            "[experiment]\nname = \"t\"\nobjective = \"sphere\"\n{vars}\
             [control]\nfun_evals = {fun_evals}\n{control}\n"
        );
        let out = compile_str(&src, Format::Toml);
        assert!(!out.has_errors(), "{:?}", out.diags);
        out.plan.expect("valid").control
    };
    let g = wide(100, "");
    assert_eq!((g.model.kind, g.design.size), (ModelKind::Gp, 10));
    let k = wide(100, "model = \"kriging\"");
    assert_eq!((k.model.kind, k.design.size), (ModelKind::Kriging, 17));
    assert_eq!(wide(70, "model = \"kriging\"").design.size, 14);
    assert_eq!(wide(40, "model = \"kriging\"").design.size, 10);
    let noisy = wide(100, "noise = true\nreplicates = 2");
    assert_eq!(noisy.model.kind, ModelKind::Kriging);
    // The GP's end game interpolates (jitter 1e-10) without noise; Kriging's has none, nor
    // has `spot`'s, and a spec's own value wins.
    assert_eq!(g.model.exploit_jitter, 1e-10);
    assert_eq!(k.model.exploit_jitter, 0.0);
    let spot = wide(100, "profile = \"spot\"\nmodel = \"gp\"");
    assert_eq!(spot.model.exploit_jitter, 0.0);
    let own = wide(100, "model = { exploit_jitter = 1e-8 }");
    assert_eq!(own.model.exploit_jitter, 1e-8);
    let noisy_gp = wide(100, "noise = true\nreplicates = 2\nmodel = \"gp\"");
    assert_eq!(noisy_gp.model.exploit_jitter, 0.0);
    for (value, code) in [
        ("0.5", "spotlang::value::out_of_range"),
        ("-1e-10", "spotlang::value::out_of_range"),
        ("true", "spotlang::value::wrong_type"),
    ] {
        let src = sphere_spec(&format!("model = {{ exploit_jitter = {value} }}"));
        assert_eq!(rejected_at(&src, code), value, "{src}");
    }
    let src = sphere_spec("model = { type = \"gpr\" }");
    assert_eq!(rejected_at(&src, "spotlang::model::unknown"), "\"gpr\"");
    let out = compile_str(&src, Format::Toml);
    let help = out.diags[0].help.clone().unwrap_or_default();
    assert!(help.contains("gp") && help.contains("kriging"), "{help}");
}
