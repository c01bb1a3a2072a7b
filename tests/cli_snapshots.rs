//! The CLI's output pinned as snapshots: `check`, `plan` and `explain` exactly as a user sees
//! them (exit code, stdout, stderr). Each runs in a temporary folder holding copies of the spec
//! files it names, so file names in the output are short and no path of the machine appears.

use crate::support::spotlang_in;
use std::path::Path;

/// Runs `spotlang args` in a fresh folder holding copies of `files` (repository paths) and
/// returns the transcript.
fn transcript(args: &[&str], files: &[&str]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("tempdir");
    for f in files {
        let name = Path::new(f).file_name().expect("a file name");
        std::fs::copy(root.join(f), dir.path().join(name)).expect("the spec is copied");
    }
    let out = spotlang_in(dir.path(), args);
    format!(
        "$ spotlang {}\nexit: {}\n--- stdout\n{}--- stderr\n{}",
        args.join(" "),
        out.status.code().map_or("signal".into(), |c| c.to_string()),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn check_output() {
    insta::assert_snapshot!(
        "check_clean",
        transcript(&["check", "branin.toml"], &["specs/branin.toml"])
    );
    insta::assert_snapshot!(
        "check_errors",
        transcript(
            &["check", "bounds-inverted.toml", "bounds-inverted.spot"],
            &[
                "tests/bad-specs/bounds-inverted.toml",
                "tests/bad-specs/bounds-inverted.spot"
            ]
        )
    );
    insta::assert_snapshot!(
        "check_json",
        transcript(
            &["check", "--format", "json", "bounds-inverted.toml"],
            &["tests/bad-specs/bounds-inverted.toml"]
        )
    );
    insta::assert_snapshot!(
        "check_missing_file",
        transcript(&["check", "nosuch.toml"], &[])
    );
}

#[test]
fn plan_output() {
    insta::assert_snapshot!(
        "plan_text",
        transcript(
            &["plan", "rpart-relvars.spot"],
            &["specs/rpart-relvars.spot"]
        )
    );
    insta::assert_snapshot!(
        "plan_json",
        transcript(
            &["plan", "--format", "json", "branin.toml"],
            &["specs/branin.toml"]
        )
    );
    // A noise-free spec that names no profile: the default profile's choices, each listed
    // among the deviations.
    insta::assert_snapshot!(
        "plan_default_profile",
        transcript(
            &["plan", "branin-default.toml"],
            &["tests/fixtures/profiles/branin-default.toml"]
        )
    );
    insta::assert_snapshot!(
        "plan_errors",
        transcript(
            &["plan", "bounds-inverted.toml"],
            &["tests/bad-specs/bounds-inverted.toml"]
        )
    );
}

#[test]
fn explain_output() {
    insta::assert_snapshot!(
        "explain_code",
        transcript(&["explain", "bounds::inverted"], &[])
    );
    insta::assert_snapshot!("explain_list", transcript(&["explain", "--list"], &[]));
    insta::assert_snapshot!(
        "explain_unknown",
        transcript(&["explain", "nosuch::code"], &[])
    );
}
