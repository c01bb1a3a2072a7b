//! The `spot` profile changes no result: the specs in `tests/fixtures/golden/` were run with
//! the binary of the commit before `control.profile` existed (`make_golden.sh`), and running
//! them now with `profile = "spot"` must give the same tuning journal, bit for bit, timing
//! fields aside.

use std::path::Path;
use std::process::Command;

/// The journal's lines as JSON values with the timing field removed.
fn records(text: &str) -> Vec<serde_json::Value> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("journal line is JSON");
            if let Some(o) = v.as_object_mut() {
                o.remove("seconds");
            }
            v
        })
        .collect()
}

fn golden(name: &str) {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/golden");
    let spec = std::fs::read_to_string(fixtures.join(format!("{name}.toml"))).unwrap();
    assert!(!spec.contains("profile"), "golden specs name no profile");
    let pinned = spec.replacen("[control]\n", "[control]\nprofile = \"spot\"\n", 1);
    assert_ne!(pinned, spec, "{name}.toml has a [control] table");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("spec.toml"), pinned).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_spotlang"))
        .args(["run", "spec.toml", "--out", "run", "--quiet"])
        .current_dir(dir.path())
        .output()
        .expect("spotlang runs");
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got = std::fs::read_to_string(dir.path().join("run/journal.jsonl")).unwrap();
    let want = std::fs::read_to_string(fixtures.join(format!("{name}.journal.jsonl"))).unwrap();
    let (got, want) = (records(&got), records(&want));
    assert_eq!(got.len(), want.len(), "{name}: number of evaluations");
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "{name}: journal line {i} differs");
    }
}

#[test]
fn spot_profile_reproduces_branin_noise_free() {
    golden("branin");
}

#[test]
fn spot_profile_reproduces_noisy_replicates() {
    golden("noisy");
}

#[test]
fn spot_profile_reproduces_integer_and_factor_spec() {
    golden("factor");
}

#[test]
fn spot_profile_reproduces_batches() {
    golden("batch");
}
