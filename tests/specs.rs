//! Every spec in `specs/` compiles; its plan (JSON-shaped YAML and the text form) is pinned by
//! a snapshot; TOML/`.spot` twins compile to equal plans and byte-identical JSON; `fmt`
//! round trips keep the plan.

use spotlang::cli::fmt::format_source;
use spotlang::cli::plan::{to_json, to_text};
use spotlang::frontend::compile_str;
use spotlang::plan::Plan;
use spotlang::syntax::Format;
use std::path::{Path, PathBuf};

fn specs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("specs")
}

fn plan_of_text(name: &str, src: &str, format: Format) -> Plan {
    let out = compile_str(src, format);
    assert!(
        !out.has_errors(),
        "{name} has errors:\n{}",
        spotlang::diagnostic::render(&out.diags, name, src, false)
    );
    out.plan.expect("no errors, so a plan")
}

fn plan_of(path: &Path) -> Plan {
    let src = std::fs::read_to_string(path).expect("spec file is readable");
    let format = Format::from_path(path).expect("spec has a known extension");
    plan_of_text(&path.display().to_string(), &src, format)
}

#[test]
fn plan_snapshots() {
    insta::glob!("../specs", "*.{toml,spot}", |path| {
        let plan = plan_of(path);
        insta::assert_yaml_snapshot!("plan", plan);
        insta::assert_snapshot!("text", to_text(&plan));
    });
}

#[test]
fn every_spec_is_warning_free() {
    for entry in std::fs::read_dir(specs_dir()).expect("specs/ exists") {
        let path = entry.expect("dir entry").path();
        let src = std::fs::read_to_string(&path).expect("readable");
        let out = compile_str(&src, Format::from_path(&path).expect("extension"));
        assert!(out.diags.is_empty(), "{}: {:?}", path.display(), out.diags);
    }
}

#[test]
fn twins_compile_to_identical_plans() {
    let mut twins = 0;
    for entry in std::fs::read_dir(specs_dir()).expect("specs/ exists") {
        let spot = entry.expect("dir entry").path();
        if spot.extension().and_then(|e| e.to_str()) != Some("spot") {
            continue;
        }
        let toml = spot.with_extension("toml");
        let (a, b) = (plan_of(&toml), plan_of(&spot));
        assert_eq!(a, b, "{}", spot.display());
        assert_eq!(to_json(&a).unwrap(), to_json(&b).unwrap());
        twins += 1;
    }
    assert!(twins >= 2, "the ch11 and relvars specs have twins");
}

#[test]
fn twins_parse_to_equal_asts() {
    for name in ["ch11-ddpg-pendulum", "rpart-relvars"] {
        let read =
            |ext: &str| std::fs::read_to_string(specs_dir().join(format!("{name}.{ext}"))).unwrap();
        let (t, _) = spotlang::syntax::parse(&read("toml"), Format::Toml);
        let (s, _) = spotlang::syntax::parse(&read("spot"), Format::Spot);
        let (t, s) = (t.unwrap(), s.unwrap());
        // Entry order inside tables can differ (a `.spot` block puts its type word first), so
        // compare table by table, order-insensitively at the top.
        for e in &t.root.entries {
            let other = s
                .root
                .get(&e.key)
                .unwrap_or_else(|| panic!("{name}: .spot lacks {}", e.key));
            assert_eq!(&e.value, other, "{name}: {}", e.key);
        }
        assert_eq!(t.root.entries.len(), s.root.entries.len());
    }
}

#[test]
fn fmt_round_trips_keep_the_plan() {
    for entry in std::fs::read_dir(specs_dir()).expect("specs/ exists") {
        let path = entry.expect("dir entry").path();
        let name = path.display().to_string();
        let src = std::fs::read_to_string(&path).unwrap();
        let from = Format::from_path(&path).unwrap();
        let original = plan_of(&path);
        let spot = format_source(&name, &src, from, Format::Spot, false).unwrap();
        assert_eq!(
            plan_of_text(&name, &spot, Format::Spot),
            original,
            "{name} → spot"
        );
        let toml = format_source(&name, &spot, Format::Spot, Format::Toml, false).unwrap();
        assert_eq!(
            plan_of_text(&name, &toml, Format::Toml),
            original,
            "{name} → spot → toml"
        );
        // Canonical form is a fixed point, and comments survive both conversions.
        let again = format_source(&name, &toml, Format::Toml, Format::Toml, false).unwrap();
        assert_eq!(again, toml, "{name}: fmt is idempotent");
        let again = format_source(&name, &spot, Format::Spot, Format::Spot, false).unwrap();
        assert_eq!(again, spot, "{name}: fmt is idempotent on .spot");
        let comments = src
            .lines()
            .filter(|l| l.trim_start().starts_with('#'))
            .count();
        let kept = toml.lines().filter(|l| l.contains('#')).count();
        assert!(
            kept >= comments,
            "{name}: {kept} of {comments} comment lines kept"
        );
    }
}

#[test]
fn ch11_plan_matches_the_chapter() {
    let p = plan_of(&specs_dir().join("ch11-ddpg-pendulum.toml"));
    assert_eq!(p.dim(), 6);
    let gamma = &p.dimensions[3];
    assert_eq!(gamma.name, "gamma");
    assert!((gamma.natural_lower - (1.0 - 10f64.powf(-0.3))).abs() < 1e-12);
    assert!((gamma.natural_upper - 0.9999).abs() < 1e-12);
    assert!(gamma.natural_lower < 0.93668 && 0.93668 < gamma.natural_upper);
    assert_eq!(p.control.design.size, 30);
    assert_eq!(p.control.optimizer.fun_evals, 2400);
    assert_eq!(p.control.optimizer.population, 60);
    assert_eq!(p.budget.initial_evaluations, 150);
    assert_eq!(p.budget.max_iterations, 30);
    let v = p.validation.as_ref().unwrap();
    assert_eq!(v.seed_start, 301);
    assert_eq!(p.budget.validation_evaluations, 20);
    assert_eq!(v.severity.delta, Some(40.0));
    // The tuned values the book reports lie inside the bounds (tuning scale).
    let inside = |i: usize, natural: f64| {
        let d = &p.dimensions[i];
        let t = d.transform.invert(natural).unwrap();
        d.lower <= t && t <= d.upper
    };
    assert!(inside(2, 0.00074) && inside(4, 0.01481) && inside(3, 0.93668));
    let x = p.default_x().unwrap();
    let params = p.params(&x, None).unwrap();
    assert_eq!(params["num_hidden"], spotlang::value::Value::Int(256));
    assert_eq!(
        params["activation"],
        spotlang::value::Value::Str("relu".into())
    );
    assert!((params["critic_lr"].as_f64().unwrap() - 0.002).abs() < 1e-15);
}

#[test]
fn quick_spec_fits_its_budget() {
    let p = plan_of(&specs_dir().join("ch11-quick.toml"));
    // The default profile: a design of 10 points, each with the run's 3 replicates.
    assert_eq!(p.control.profile, spotlang::plan::Profile::Default);
    assert_eq!(p.budget.fun_evals, 90);
    assert_eq!(p.budget.initial_evaluations, 30);
    assert_eq!(p.budget.max_iterations, 20);
    // No configuration's replicates straddle the end of the budget.
    assert_eq!(
        (p.budget.fun_evals - p.budget.initial_evaluations) % p.control.replicates,
        0
    );
    assert_eq!(p.fixed["max_episodes"], spotlang::value::Value::Int(30));
    assert_eq!(p.fixed["num_hidden"], spotlang::value::Value::Int(64));
    let v = p.validation.as_ref().unwrap();
    assert_eq!(v.replicates, 8);
    // Validated at the horizon it was tuned for.
    assert!(v.fixed.is_empty(), "{:?}", v.fixed);
    assert!(
        p.default_x().is_some(),
        "every variable has a default inside its bounds"
    );
}

#[test]
fn relvars_are_ordered_and_evaluated() {
    let p = plan_of(&specs_dir().join("rpart-relvars.toml"));
    assert_eq!(p.relative.len(), 1);
    assert!(p.relative[0].integer);
    let x = p.default_x().unwrap();
    let params = p.params(&x, None).unwrap();
    assert_eq!(params["minbucket"], spotlang::value::Value::Int(6));
    assert_eq!(p.budget.initial_configs, 13);
    let cmd = p.experiment.command.as_ref().unwrap();
    assert_eq!(cmd.argv, ["python3", "rpart_objective.py"]);
    assert_eq!(cmd.timeout, Some(60.0));
}

#[test]
fn load_is_the_contract_run_uses() {
    use spotlang::frontend::load;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ok = load(&root.join("specs/ch11-ddpg-pendulum.spot")).expect("compiles");
    assert!(ok.warnings.is_empty());
    assert!(ok.source.starts_with("# Chapter 11"));
    assert_eq!(
        ok.plan,
        plan_of(&root.join("specs/ch11-ddpg-pendulum.toml"))
    );
    let warn =
        load(&root.join("tests/bad-specs/budget-no_sequential.toml")).expect("warnings only");
    assert!(warn.warnings.contains("spotlang::budget::no_sequential"));
    let bad = load(&root.join("tests/bad-specs/relvar-cycle.spot")).unwrap_err();
    assert!(!bad.io && bad.rendered.contains("spotlang::relvar::cycle"));
    let missing = load(&root.join("specs/missing.toml")).unwrap_err();
    assert!(missing.io && missing.rendered.contains("spotlang::file::unreadable"));
    let ext = load(&root.join("Cargo.toml.bak")).unwrap_err();
    assert!(ext.io && ext.rendered.contains("spotlang::file::unknown_extension"));
}

/// TOML 1.0 (what Python's `tomllib`, and most tools, read) has no newline inside an inline
/// table; the `toml` crate also reads TOML 1.1, so the shipped TOML specs are checked here.
#[test]
fn shipped_toml_specs_are_toml_1_0() {
    fn walk(
        v: &toml::de::DeValue<'_>,
        span: std::ops::Range<usize>,
        src: &str,
        bad: &mut Vec<String>,
    ) {
        match v {
            toml::de::DeValue::Table(t) => {
                let text = &src[span.clone()];
                if text.starts_with('{') && text.contains('\n') {
                    bad.push(text.lines().next().unwrap_or("").to_string());
                }
                for (_, x) in t {
                    walk(x.get_ref(), x.span(), src, bad);
                }
            }
            toml::de::DeValue::Array(a) => {
                for x in a {
                    walk(x.get_ref(), x.span(), src, bad);
                }
            }
            _ => {}
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut seen = 0;
    for dir in ["specs", "examples/python"] {
        for entry in std::fs::read_dir(root.join(dir)).expect("folder exists") {
            let path = entry.expect("dir entry").path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let src = std::fs::read_to_string(&path).expect("readable");
            let table = toml::de::DeTable::parse(&src).expect("parses");
            let mut bad = Vec::new();
            for (_, v) in table.get_ref() {
                walk(v.get_ref(), v.span(), &src, &mut bad);
            }
            assert!(
                bad.is_empty(),
                "{}: multi-line inline tables {bad:?}",
                path.display()
            );
            seen += 1;
        }
    }
    assert!(seen >= 6, "found {seen} TOML specs");
}

/// The default profile gives the design the run's replicates under noise and says so; where a
/// spec sets the design's replicates apart from the run's, the plan does not claim they match.
#[test]
fn design_replicates_deviation_says_only_what_holds() {
    let spec = |design: &str| {
        format!(
            "[experiment]\nname = \"t\"\nobjective = \"sphere_noisy\"\n\
             [tunevars.x1]\ntype = \"numeric\"\nlower = -1\nupper = 1\n\
             [control]\nfun_evals = 60\nnoise = true\nreplicates = 5\n{design}"
        )
    };
    let line = |src: &str| {
        let out = compile_str(src, Format::Toml);
        let plan = out.plan.expect("valid spec");
        let lines: Vec<String> = plan
            .deviations
            .iter()
            .filter(|d| d.starts_with("Initial design replicates"))
            .cloned()
            .collect();
        (plan.control.design.replicates, lines)
    };
    let (reps, lines) = line(&spec(""));
    assert_eq!(reps, 5);
    assert_eq!(
        lines,
        [
            "Initial design replicates: 5 per point, as every later configuration gets; SPOT's default is 1."
        ]
    );
    let (reps, lines) = line(&spec("design = { replicates = 2 }\n"));
    assert_eq!(reps, 2);
    assert_eq!(
        lines,
        ["Initial design replicates: 2 per point; SPOT's default is 1."]
    );
}

/// The committed default-profile run of Chapter 11 (`docs/ch11/default-profile/`) predates
/// the default's warm fits and its noisy budgets; `docs/ch11/README.md` names the keys that
/// give its plan with today's binary. This holds them to it: the chapter's default spec plus
/// those keys compiles to the committed `plan.json`.
#[test]
fn the_committed_default_profile_run_is_reproducible_with_the_named_keys() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let spec = std::fs::read_to_string(specs_dir().join("ch11-ddpg-pendulum-default.toml"))
        .expect("spec is readable");
    let keys = "model = { warm_fit = 0, budget_per_parameter = 200 }\n\
                optimizer = { fun_evals = 12000, multistart = 12000 }\n";
    let readme = std::fs::read_to_string(root.join("docs/ch11/README.md")).expect("readme");
    for line in keys.lines() {
        assert!(readme.contains(line), "docs/ch11/README.md names `{line}`");
    }
    let src = spec.replacen("[control]\n", &format!("[control]\n{keys}"), 1);
    assert_ne!(src, spec, "the spec has a [control] table");
    let plan = plan_of_text("ch11 default + keys", &src, Format::Toml);
    let ours: serde_json::Value =
        serde_json::from_str(&to_json(&plan).expect("plan serializes")).expect("json");
    let committed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("docs/ch11/default-profile/plan.json"))
            .expect("committed plan"),
    )
    .expect("committed plan is JSON");
    assert_eq!(ours, committed);
}
