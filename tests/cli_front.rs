//! The front-end commands through the real binary: exit codes (0 clean or warnings, 1 errors,
//! 2 usage/IO) and what they print.

use crate::support::spotlang;
use std::path::Path;
use std::process::Output;

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited normally")
}

#[test]
fn check_exit_codes() {
    assert_eq!(
        code(&spotlang(&[
            "check",
            "specs/ch11-ddpg-pendulum.toml",
            "specs/ch11-ddpg-pendulum.spot"
        ])),
        0
    );
    let warn = spotlang(&["check", "tests/bad-specs/budget-no_sequential.toml"]);
    assert_eq!(code(&warn), 0);
    assert!(String::from_utf8_lossy(&warn.stderr).contains("spotlang::budget::no_sequential"));
    let bad = spotlang(&[
        "check",
        "specs/branin.toml",
        "tests/bad-specs/bounds-inverted.toml",
    ]);
    assert_eq!(code(&bad), 1);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("spotlang::bounds::inverted"), "{err}");
    assert!(
        err.contains("bounds-inverted.toml:"),
        "names the file and line: {err}"
    );
    assert!(
        !err.contains('\u{1b}'),
        "no colour when stderr is not a terminal"
    );
    assert_eq!(code(&spotlang(&["check", "specs/does-not-exist.toml"])), 2);
    assert_eq!(code(&spotlang(&["check", "Cargo.lock"])), 2);
    assert_eq!(code(&spotlang(&["check"])), 2, "no file is a usage error");
}

#[test]
fn plan_json_is_identical_for_twins() {
    let a = spotlang(&["plan", "--format", "json", "specs/ch11-ddpg-pendulum.toml"]);
    let b = spotlang(&["plan", "--format", "json", "specs/ch11-ddpg-pendulum.spot"]);
    assert_eq!((code(&a), code(&b)), (0, 0));
    assert_eq!(a.stdout, b.stdout);
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).expect("valid JSON");
    assert_eq!(v["budget"]["initial_evaluations"], 150);
    let text = spotlang(&["plan", "specs/ch11-ddpg-pendulum.toml"]);
    assert_eq!(code(&text), 0);
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(out.contains("natural lower") && out.contains("1-10^x") && out.contains("0.498813"));
    assert_eq!(
        code(&spotlang(&["plan", "tests/bad-specs/var-none.toml"])),
        1
    );
    assert_eq!(code(&spotlang(&["plan", "nope.spot"])), 2);
}

#[test]
fn fmt_converts_and_refuses_syntax_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ch11.spot");
    let out_s = out.to_str().unwrap();
    let r = spotlang(&[
        "fmt",
        "specs/ch11-ddpg-pendulum.toml",
        "--to",
        "spot",
        "-o",
        out_s,
    ]);
    assert_eq!(code(&r), 0, "{}", String::from_utf8_lossy(&r.stderr));
    let a = spotlang(&["plan", "--format", "json", out_s]);
    let b = spotlang(&["plan", "--format", "json", "specs/ch11-ddpg-pendulum.toml"]);
    assert_eq!(a.stdout, b.stdout);
    let r = spotlang(&["fmt", "specs/rpart-relvars.spot", "--to", "toml"]);
    assert_eq!(code(&r), 0);
    assert!(
        String::from_utf8_lossy(&r.stdout)
            .contains("minbucket = \"round(max(0.3 * minsplit, 1))\"")
    );
    // A syntax error stops the formatter; a semantic one does not (fixing it is what the
    // formatted file is for).
    assert_eq!(
        code(&spotlang(&["fmt", "tests/bad-specs/syntax-toml.toml"])),
        1
    );
    assert_eq!(
        code(&spotlang(&["fmt", "tests/bad-specs/key-unknown.toml"])),
        0
    );
    assert!(Path::new(out_s).exists());
}

#[test]
fn explain_and_schema() {
    let r = spotlang(&["explain", "spotlang::bounds::inverted"]);
    assert_eq!(code(&r), 0);
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("Wrong:") && text.contains("Fixed:"));
    assert_eq!(code(&spotlang(&["explain", "bounds::inverted"])), 0);
    let r = spotlang(&["explain", "bounds::invertd"]);
    assert_eq!(code(&r), 2);
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("did you mean `spotlang::bounds::inverted`")
    );
    let list = spotlang(&["explain", "--list"]);
    assert_eq!(code(&list), 0);
    assert!(String::from_utf8_lossy(&list.stdout).lines().count() >= 40);
    let s = spotlang(&["schema"]);
    assert_eq!(code(&s), 0);
    let v: serde_json::Value = serde_json::from_slice(&s.stdout).expect("schema is JSON");
    assert_eq!(
        v["properties"]["control"]["properties"]["model"]["anyOf"][1]["properties"]["target"]["enum"]
            [2],
        "ei"
    );
}

/// `--version` names the kernel path this CPU takes, and `SPOTLANG_KERNEL` moves it down.
#[test]
fn version_prints_the_kernel_path() {
    let run = |kernel: Option<&str>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_spotlang"));
        c.arg("--version").current_dir(std::env::temp_dir());
        match kernel {
            Some(k) => c.env("SPOTLANG_KERNEL", k),
            None => c.env_remove("SPOTLANG_KERNEL"),
        };
        let o = c.output().expect("the binary runs");
        assert_eq!(code(&o), 0);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let plain = run(None);
    assert!(plain.starts_with(&format!("spotlang {}", env!("CARGO_PKG_VERSION"))));
    let path = spotlang::simd::choose(None).name();
    assert!(
        plain.contains(&format!("kernel path: {path} (CPU: ")),
        "{plain}"
    );
    let portable = run(Some("portable"));
    assert!(
        portable.contains("kernel path: portable (CPU: "),
        "{portable}"
    );
    if path != "portable" {
        assert!(portable.contains("chosen by SPOTLANG_KERNEL"), "{portable}");
    }
    let unknown = run(Some("sse9"));
    assert!(
        unknown.contains(&format!("kernel path: {path} ")),
        "{unknown}"
    );
    assert!(unknown.contains("names no path, ignored"), "{unknown}");
}
