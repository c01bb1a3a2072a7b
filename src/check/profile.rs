//! `control.profile`: which tuner supplies the defaults of the controls a spec does not set.
//!
//! The controls are first read with SPOT's defaults (`controls.rs`); under the `default`
//! profile, [`apply`] then replaces the value of every key the spec left unset by the
//! measured-best setting (docs/engine.md, "The default profile"). A key the spec sets always
//! wins, so `profile = "spot"` and `profile = "default"` differ only where a spec is silent.

use super::Cx;
use crate::diagnostic as d;
use crate::plan::{
    DesignControl, ModelControl, ModelKind, OptimizerControl, OptimizerKind, Profile, Target,
};
use crate::syntax::{NodeKind, Table};

/// The profile a spec names; `default` when it names none. `None` only on an error.
pub(super) fn read(cx: &mut Cx, t: &Table) -> Option<Profile> {
    let Some(n) = t.get("profile") else {
        return Some(Profile::Default);
    };
    match cx.string("profile", n)? {
        "spot" => Some(Profile::Spot),
        "default" => Some(Profile::Default),
        other => {
            cx.push(d::unknown_choice(
                "profile",
                n.span,
                other,
                &["spot", "default"],
            ));
            None
        }
    }
}

/// Whether the spec sets `key` of the control sub-table `sub` (`design`, `model`,
/// `optimizer`); the shorthand `model = "kriging"` sets only `type`.
fn is_set(t: &Table, sub: &str, key: &str) -> bool {
    match t.get(sub).map(|n| &n.kind) {
        Some(NodeKind::Table(st)) => st.get(key).is_some(),
        Some(NodeKind::Str(_)) => key == "type",
        _ => false,
    }
}

/// Initial design size of the default profile, in distinct configurations. With
/// `model.type = "gp"`: 10 (Optuna's GPSampler starts with 10 random trials). With Kriging:
/// a fifth of the budget's distinct points, at least 10 and at most 3·k + 2 in k dimensions
/// (Branin 50 → 10, Hartmann-6 100 → 20, YAHPO lcbench 7-D 50 → 10: small designs leave the
/// model-guided search the evaluations, which on lcbench's corners mattered more than the
/// design's coverage; docs/engine.md has the figures). At most half the budget.
pub fn default_design_size(
    dim: usize,
    fun_evals: usize,
    replicates: usize,
    defaults: bool,
    model: ModelKind,
) -> usize {
    let points = fun_evals / replicates.max(1);
    let wanted = match model {
        ModelKind::Gp => 10,
        ModelKind::Kriging => (points / 5)
            .min(dim.saturating_mul(3).saturating_add(2))
            .max(10),
    };
    let half = (points / 2).saturating_sub(usize::from(defaults));
    wanted.min(half).max(1)
}

/// The default profile's `model.warm_fit`: a full likelihood search whenever the rows have
/// grown by a fifth since the last.
pub const WARM_FIT: f64 = 0.2;

/// The default profile's DE budget per dimension for Kriging without noise
/// (`optimizer.fun_evals`; the second search gets as many): on Hartmann-6 it decided whether
/// the global basin was found (4 of 10 seeds at 400 · dim, docs/engine.md). The default
/// models noise-free data with the GP, so this is the budget of a spec that names Kriging.
pub const KRIGING_SEARCH_PER_DIM: usize = 2000;

/// Kriging under noise, the default's model there: the GP's search budget per dimension
/// (below) instead of [`KRIGING_SEARCH_PER_DIM`], a likelihood search of
/// [`NOISY_LIKELIHOOD_BUDGET`] evaluations per hyperparameter (SPOT: 200) and a full one only
/// when the rows have grown by half ([`NOISY_WARM_FIT`]). On the suite's noisy 6-D Rosenbrock
/// (10 seeds, AMD EPYC on its AVX2 path, one session) the 2000 · dim search with SPOT's
/// budget and warm fits at a fifth gave a median of 20.15 at 20.4 ms of tuner CPU a proposal;
/// these three 16.7 at 5.3 ms (Optuna's GP: 26.3 at 88 ms), docs/engine.md.
pub const NOISY_KRIGING_SEARCH_PER_DIM: usize = 200;
/// See [`NOISY_KRIGING_SEARCH_PER_DIM`].
pub const NOISY_LIKELIHOOD_BUDGET: usize = 100;
/// See [`NOISY_KRIGING_SEARCH_PER_DIM`].
pub const NOISY_WARM_FIT: f64 = 0.5;

/// The same for the GP. Over the whole suite (the GP under this profile, same machine and
/// peers) a tenth of Kriging's budget proposed as well as the full one: at least as good as
/// Optuna's GP on 72 of 96 BBOB cases (500 · dim: 70, 2000 · dim: 68) and 10 of 12 YAHPO
/// cases (all three), Hartmann-6 in the global basin on 28 of seeds 1–30 (26, 27), at a
/// quarter of the tuner's time of 2000 · dim (docs/engine.md). Half of it (100 · dim), tried
/// later beside a build at 200 · dim that gave 70, gave 64 BBOB cases for a tenth less tuner
/// time (both suite runs in one session, AMD EPYC on its AVX2 path); 150 · dim gave 65.
pub const GP_SEARCH_PER_DIM: usize = 200;

/// The GP's second search (`optimizer.multistart`) and polish (`optimizer.polish`) budgets
/// per dimension: half of the DE budget and of Kriging's polish. They cut the tuner's time at
/// D = 10 by about a quarter (10-D Rosenbrock, 120 evaluations, AMD EPYC on its AVX2 path,
/// both budgets alternated in one session: 0.76 → 0.55 s of user time, medians of three)
/// while the suite's win counts stayed where they were (docs/engine.md; the second search at
/// the full 200 · dim, the polish at 100 · dim before).
pub const GP_SECOND_SEARCH_PER_DIM: usize = 100;
/// See [`GP_SECOND_SEARCH_PER_DIM`].
pub const GP_POLISH_PER_DIM: usize = 50;
/// Kriging's polish budget per dimension.
pub const POLISH_PER_DIM: usize = 100;

/// The default profile's `model.exploit_jitter` (the GP without noise): the noise variance, of
/// standardized y, of the last iterations' fits, small enough that the posterior mean
/// resolves the best basin's floor, which the GP's usual 1e-6 blurs.
pub const EXPLOIT_JITTER: f64 = 1e-10;

/// Fills the keys the spec does not set with the profile's values. `spot` changes nothing:
/// the values read are SPOT's defaults already. `run` is (fun_evals, noise, replicates).
pub(super) fn apply(
    profile: Profile,
    t: &Table,
    dim: usize,
    (fun_evals, noise, replicates): (usize, bool, usize),
    design: Option<&mut DesignControl>,
    mut model: Option<&mut ModelControl>,
    mut optimizer: Option<&mut OptimizerControl>,
) {
    // The GP always had its second search (its corners come from it); a spec that names
    // `gp` under either profile keeps it unless it sets `optimizer.multistart`.
    if let (Some(m), Some(o)) = (model.as_deref(), optimizer.as_deref_mut())
        && m.kind == ModelKind::Gp
        && !is_set(t, "optimizer", "multistart")
    {
        o.multistart = o.fun_evals;
    }
    if profile == Profile::Spot {
        return;
    }
    let k = dim.max(1);
    let mut initial = None;
    // Without noise the model is the GP (with an interpolating end game, below): over the
    // suite's BBOB and YAHPO cases it is ahead of Kriging most where Kriging stalls, in two
    // dimensions and on lcbench's corners. Under noise it stays Kriging, whose grouped
    // replicates did better on the noisy cases measured (docs/engine.md).
    if let Some(m) = model.as_deref_mut()
        && !noise
        && !is_set(t, "model", "type")
    {
        m.kind = ModelKind::Gp;
    }
    let kind = model.as_ref().map_or(ModelKind::Kriging, |m| m.kind);
    if let Some(des) = design {
        // Under noise a design point gets the replicates every later configuration gets: one
        // evaluated once can win the best-by-mean ranking on a single lucky draw (the winner's
        // curse), and the chapter's R call gives its design the same 5 replicates.
        if noise && replicates > 1 && !is_set(t, "design", "replicates") {
            des.replicates = replicates;
        }
        if !is_set(t, "design", "size") {
            des.size =
                default_design_size(dim, fun_evals, des.replicates, des.include_defaults, kind);
        }
        // Saturating: sizes beyond the checker's limits are refused there, not here.
        initial = Some(
            (des.size.saturating_add(usize::from(des.include_defaults)))
                .saturating_mul(des.replicates),
        );
    }
    if let Some(m) = model {
        let set = |key| is_set(t, "model", key);
        if !set("target") {
            m.target = Target::Ei;
        }
        if noise {
            if !set("reinterpolate") {
                m.reinterpolate = false;
            }
            // Replicates as one row each: the same likelihood, a fifth of the rows at 5
            // replicates (docs/engine.md).
            if !set("group_replicates") {
                m.group_replicates = true;
            }
        } else if !set("use_lambda") && !set("lambda_lower") && !set("lambda_upper") {
            // A tiny fitted nugget keeps Ψ conditioned when proposals cluster.
            m.use_lambda = true;
            m.log10_lambda = (-10.0, -6.0);
        }
        // Kriging's likelihood searched locally from the previous fit between full searches:
        // a tenth of the fitting cost (docs/engine.md).
        if !set("warm_fit") && m.kind == ModelKind::Kriging {
            m.warm_fit = if noise { NOISY_WARM_FIT } else { WARM_FIT };
        }
        if noise && !set("budget_per_parameter") && m.kind == ModelKind::Kriging {
            m.budget_per_parameter = NOISY_LIKELIHOOD_BUDGET;
        }
        // Without noise, the model sees y with its upper tail compressed: outliers orders of
        // magnitude above the rest no longer send EI to the box's corners (docs/engine.md).
        if !noise && !set("compress_tail") {
            m.compress_tail = true;
        }
        if !set("escape") && m.target == Target::Ei {
            m.escape = 1e-3;
        }
        // The GP's last steps fit it with a 1e-10 jitter instead of 1e-6: the posterior mean
        // then interpolates and resolves the best basin's floor, which the larger jitter
        // blurs (docs/engine.md).
        if m.kind == ModelKind::Gp && !noise && !set("exploit_jitter") {
            m.exploit_jitter = EXPLOIT_JITTER;
        }
        if !set("exploit_last") {
            let sequential = initial.map_or(0, |i| fun_evals.saturating_sub(i));
            let wanted = if noise {
                replicates.max(1).saturating_mul(2)
            } else {
                8
            };
            m.exploit_last = wanted.min(sequential / 4);
        }
    }
    if let Some(o) = optimizer {
        let set = |key| is_set(t, "optimizer", key);
        if !set("type") {
            o.kind = OptimizerKind::De;
        }
        if o.kind == OptimizerKind::De && !set("fun_evals") {
            o.fun_evals = k.saturating_mul(match kind {
                ModelKind::Gp => GP_SEARCH_PER_DIM,
                ModelKind::Kriging if noise => NOISY_KRIGING_SEARCH_PER_DIM,
                ModelKind::Kriging => KRIGING_SEARCH_PER_DIM,
            });
        }
        if !set("population") {
            o.population = k.saturating_mul(10).max(4);
        }
        if !set("polish") {
            o.polish = k.saturating_mul(match kind {
                ModelKind::Gp => GP_POLISH_PER_DIM,
                ModelKind::Kriging => POLISH_PER_DIM,
            });
        }
        if !set("multistart") {
            o.multistart = match kind {
                ModelKind::Gp => k.saturating_mul(GP_SECOND_SEARCH_PER_DIM),
                ModelKind::Kriging => o.fun_evals,
            };
        }
    }
}
