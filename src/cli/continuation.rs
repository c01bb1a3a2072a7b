//! `spotlang run` into a run folder whose spec differs from it only by a larger budget:
//! the raise is recorded and the run continues (docs/engine.md, "More budget").

use crate::engine::continuation::{self, Limits, Raise};
use crate::engine::run_dir::{self, State};
use crate::journal::{self, Phase};
use crate::plan::Plan;
use crate::syntax::Format;
use std::path::Path;

/// The run folder's budget and the spec's, when they are all that differs and the spec's
/// is smaller in some limit: refused, since a journal cannot be shortened.
#[derive(Debug, thiserror::Error)]
pub enum ContinueError {
    #[error(
        "{dir} holds a run with {} and this spec asks for {}; a run's budget can be raised, \
         never lowered (its journal already holds what the larger budget bought). Raise the \
         spec's budget back, or use another --out folder for the smaller experiment.",
        .folder.describe(), .spec.describe()
    )]
    Lowered {
        dir: String,
        folder: Limits,
        spec: Limits,
    },
    #[error(transparent)]
    RunDir(#[from] run_dir::RunDirError),
    #[error("{0}")]
    Io(String),
}

/// The budget raise `plan` makes on the run folder `dir`, carried out: returns a line for the
/// user when the folder held the same experiment with a smaller budget, `None` when the folder
/// is new, holds this very plan, or differs in more than the budget (then
/// [`run_dir::prepare`] refuses it with the differing keys).
pub fn raise_if_budget_only(
    dir: &Path,
    plan: &Plan,
    source: Option<(&str, &str)>,
) -> Result<Option<String>, ContinueError> {
    let Some((src, ext)) = source else {
        return Ok(None);
    };
    let Ok(text) = std::fs::read_to_string(dir.join(run_dir::PLAN_FILE)) else {
        return Ok(None);
    };
    let Ok(old) = serde_json::from_str::<Plan>(&text) else {
        return Ok(None);
    };
    let (was, now) = (Limits::of(&old), Limits::of(plan));
    if run_dir::fingerprint(&old) == run_dir::fingerprint(plan) || was == now {
        return Ok(None);
    }
    let format = if ext == "spot" {
        Format::Spot
    } else {
        Format::Toml
    };
    let Some(mut same) =
        crate::frontend::rebudget::with_limits(src, format, was.fun_evals, was.max_time)
    else {
        return Ok(None);
    };
    let (seed, seed_fun) = (plan.control.seed_spot, plan.control.seed_fun);
    super::run::apply_seeds(&mut same, Some(seed), Some(seed_fun));
    if run_dir::fingerprint(&same) != run_dir::fingerprint(&old) {
        return Ok(None);
    }
    if !now.covers(&was) {
        return Err(ContinueError::Lowered {
            dir: dir.display().to_string(),
            folder: was,
            spec: now,
        });
    }
    let fingerprint = run_dir::fingerprint(plan);
    let raises = continuation::read(dir)?;
    // A raise cut off before plan.json was rewritten is finished, not recorded twice.
    let recorded = raises
        .last()
        .is_some_and(|r| r.fingerprint == fingerprint && r.plan == old);
    let journal_path = dir.join(run_dir::JOURNAL_FILE);
    let records = journal::read(&journal_path)
        .map_err(|e| ContinueError::Io(format!("{}: {e}", journal_path.display())))?;
    let at = records
        .iter()
        .filter(|r| r.phase == Phase::Tune)
        .map(|r| r.eval + 1)
        .max()
        .unwrap_or(0);
    let state = State::read(dir)?;
    if !recorded {
        continuation::append(
            dir,
            &Raise {
                time: continuation::now_utc(),
                at_evaluations: at,
                from: was,
                to: now,
                fingerprint: fingerprint.clone(),
                plan: old.clone(),
            },
        )?;
    }
    set_validation_aside(dir, &journal_path)?;
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        run_dir::write_file(&p, text.as_bytes())
            .map_err(|e| ContinueError::Io(format!("{}: {e}", p.display())))
    };
    write(&format!("spec.{ext}"), src)?;
    let json = serde_json::to_string_pretty(plan).expect("a Plan always serializes");
    write(run_dir::PLAN_FILE, &(json + "\n"))?;
    let mut note = format!(
        "spotlang: budget raised ({} → {}) after {at} evaluations; continuing {}",
        was.describe(),
        now.describe(),
        dir.display()
    );
    if let Some(mut st) = state {
        let timed_out = st.termination == Some(run_dir::Termination::TimeLimit);
        if timed_out && was.max_time == now.max_time {
            note.push_str(&format!(
                "\nspotlang: note: the run ended on its time limit (max_time {} min); with \
                 max_time unchanged it stops again at once. Raise control.max_time to go on.",
                was.max_time.unwrap_or_default()
            ));
        }
        // How the old budget ended no longer ends the run: the new limits decide.
        st.fingerprint = fingerprint;
        st.termination = None;
        if st.status == run_dir::RunStatus::Finished {
            st.status = run_dir::RunStatus::Interrupted;
        }
        st.write(dir)?;
    }
    Ok(Some(note))
}

/// Moves the validation records out of the journal into `validation-superseded.jsonl`: the
/// validation follows the tuning's result, and its seeds follow the budget (D8), so it is
/// run again after the continued tuning.
fn set_validation_aside(dir: &Path, journal_path: &Path) -> Result<(), ContinueError> {
    let io = |p: &Path| {
        let p = p.display().to_string();
        move |e: std::io::Error| ContinueError::Io(format!("{p}: {e}"))
    };
    let text = match std::fs::read_to_string(journal_path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(journal_path)(e)),
    };
    let (mut keep, mut aside) = (String::new(), String::new());
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let validate =
            serde_json::from_str::<journal::Record>(line).is_ok_and(|r| r.phase == Phase::Validate);
        let to = if validate { &mut aside } else { &mut keep };
        to.push_str(line);
        to.push('\n');
    }
    if aside.is_empty() {
        return Ok(());
    }
    let side = dir.join("validation-superseded.jsonl");
    let mut old = std::fs::read_to_string(&side).unwrap_or_default();
    old.push_str(&aside);
    run_dir::write_file(&side, old.as_bytes()).map_err(io(&side))?;
    run_dir::write_file(journal_path, keep.as_bytes()).map_err(io(journal_path))
}
