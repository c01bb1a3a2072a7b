//! One SPOT iteration's proposal: fit the surrogate, search its infill criterion, repair.
//!
//! Every random draw comes from the tuner's generator, in a fixed order, so re-running these
//! decisions against the journalled results reproduces them exactly (that is how a run
//! resumes). Several points per iteration (`control.batch` > 1) use the constant liar: after
//! each proposal the model is refitted with the proposal added at the best mean observed so
//! far, which pushes the next search away from it.

use super::archive::{Archive, same};
use crate::design;
use crate::optim::{self, DeConfig, SPOT_RETRIES};
use crate::plan::{OptimizerKind, Plan, Target, VarType};
use crate::surrogate::{Kriging, KrigingConfig};
use rand::Rng;

/// Proposals tried before giving up on finding a non-duplicate random replacement (D9).
const REPLACEMENT_TRIES: usize = 100;

/// A point, repaired (rounded and clamped, D3/D4), as the plan stores and compares them.
fn repaired(plan: &Plan, x: &[f64]) -> Vec<f64> {
    let mut v = x.to_vec();
    plan.repair(&mut v);
    v
}

/// One uniform random point of the tuning box, repaired.
pub fn random_point<R: Rng + ?Sized>(plan: &Plan, rng: &mut R) -> Vec<f64> {
    let (lower, upper) = plan.bounds();
    let types: Vec<VarType> = plan.dimensions.iter().map(|d| d.var_type).collect();
    let p = design::uniform(rng, &lower, &upper, &types, 1)
        .pop()
        .expect("design::uniform returns `size` points and size is 1");
    repaired(plan, &p)
}

/// The infill criterion of the next proposal: the plan's target, except that the last
/// `model.exploit_last` evaluations of the budget go to the model's predicted minimum (target
/// `y`): exploration late in a run buys information that no later step can use, while a
/// step to the predicted minimum refines the best region found.
fn target_for(plan: &Plan, evaluated: usize) -> Target {
    let left = plan.control.fun_evals.saturating_sub(evaluated);
    if left <= plan.control.model.exploit_last {
        Target::Y
    } else {
        plan.control.model.target
    }
}

/// The minimizer of `target` over the search box: the best of `restarts` (at least one)
/// independent searches, ties keeping the earlier one, refined by Nelder–Mead when
/// `optimizer.polish` > 0.
fn search<R: Rng + ?Sized>(plan: &Plan, model: &Kriging, target: Target, rng: &mut R) -> Vec<f64> {
    let oc = &plan.control.optimizer;
    let (l, u) = plan.bounds();
    let types: Vec<VarType> = plan.dimensions.iter().map(|d| d.var_type).collect();
    let (lower, upper) = optim::search_bounds(&l, &u, &types);
    // Batch evaluation lets the model predict a whole DE generation at once (in parallel
    // for large ones); points are repaired first, as the candidate will be.
    let mut f = |pts: &[Vec<f64>], out: &mut [f64]| {
        let fixed: Vec<Vec<f64>> = pts.iter().map(|p| repaired(plan, p)).collect();
        for (o, v) in out.iter_mut().zip(model.infill_many(target, &fixed)) {
            *o = if v.is_nan() { f64::INFINITY } else { v };
        }
    };
    let mut best: Option<(Vec<f64>, f64)> = None;
    for _ in 0..oc.restarts.max(1) {
        let r = match oc.kind {
            OptimizerKind::De => optim::de_batch(
                &mut f,
                &lower,
                &upper,
                &DeConfig::from_optimizer(oc, plan.dim()),
                rng,
            ),
            // SPOT's optimLHD: the best point of one maximin LHD of `fun_evals` points.
            OptimizerKind::Lhd => {
                optim::lhd_search_batch(&mut f, &lower, &upper, oc.fun_evals, SPOT_RETRIES, rng)
            }
        };
        let (x, y) = (r.x, r.y);
        if best.as_ref().is_none_or(|(_, b)| y < *b) {
            best = Some((x, y));
        }
    }
    let (mut x, y) = best.expect("at least one search runs");
    if oc.polish > 0 {
        x = optim::nelder_mead(&mut f, &x, y, &lower, &upper, oc.polish).x;
    }
    repaired(plan, &x)
}

/// The `plan.control.batch` points of one iteration (at least one), repaired, before the
/// duplicate and replicate handling. Without successful data (every evaluation failed) the
/// points are uniform random.
pub fn propose<R: Rng + ?Sized>(plan: &Plan, archive: &Archive, rng: &mut R) -> Vec<Vec<f64>> {
    let q = plan.control.batch.max(1);
    let Some(mut y) = archive.model_y(&plan.control.imputation) else {
        return (0..q).map(|_| random_point(plan, rng)).collect();
    };
    let mut x = archive.x.clone();
    let cfg = KrigingConfig::from_plan(plan);
    // The constant liar's lie: the best mean over unique points of the model data.
    let lie = (q > 1)
        .then(|| {
            let mut lied = archive.clone();
            lied.y = y.iter().map(|v| Some(*v)).collect();
            lied.best_mean().map(|b| b.mean)
        })
        .flatten();
    // Evaluations each earlier point of the batch will take.
    let per = plan.control.evaluations_per_new_point();
    let mut out = Vec::with_capacity(q);
    for k in 0..q {
        let p = match Kriging::fit(&x, &y, &cfg, rng) {
            Ok(model) => search(plan, &model, target_for(plan, archive.len() + k * per), rng),
            Err(_) => random_point(plan, rng),
        };
        if k + 1 < q {
            x.push(p.clone());
            y.push(lie.unwrap_or(0.0));
        }
        out.push(p);
    }
    out
}

/// With noise off, a proposal equal to an archived point or an earlier point of the same
/// batch is replaced by a uniform random point, redrawn until it is new (D9; SPOT draws once
/// and does not check). After [`REPLACEMENT_TRIES`] draws the last one is kept.
pub fn replace_duplicates<R: Rng + ?Sized>(
    plan: &Plan,
    archive: &Archive,
    points: Vec<Vec<f64>>,
    rng: &mut R,
) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(points.len());
    let seen = |p: &[f64], out: &[Vec<f64>]| archive.contains(p) || out.iter().any(|o| same(o, p));
    for p in points {
        let mut p = p;
        let mut tries = 0;
        while seen(&p, &out) && tries < REPLACEMENT_TRIES {
            p = random_point(plan, rng);
            tries += 1;
        }
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// From the same tuner state, the polished proposal's criterion is never worse than the
    /// search's own, and on a smooth model usually strictly better.
    #[test]
    fn polish_never_worsens_the_criterion() {
        let mut plan = super::super::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 30);
        plan.control.optimizer.fun_evals = 200;
        let mut gen_rng = ChaCha8Rng::seed_from_u64(5);
        let xs: Vec<Vec<f64>> = (0..12).map(|_| random_point(&plan, &mut gen_rng)).collect();
        let ys: Vec<f64> = xs
            .iter()
            .map(|x| crate::objective::functions::branin(x[0], x[1]))
            .collect();
        let cfg = KrigingConfig::from_plan(&plan);
        let model = Kriging::fit(&xs, &ys, &cfg, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        let mut better = 0;
        for seed in 0..8 {
            for target in [Target::Ei, Target::Y] {
                let plain = search(&plan, &model, target, &mut ChaCha8Rng::seed_from_u64(seed));
                let mut polished_plan = plan.clone();
                polished_plan.control.optimizer.polish = 100;
                let polished = search(
                    &polished_plan,
                    &model,
                    target,
                    &mut ChaCha8Rng::seed_from_u64(seed),
                );
                let (a, b) = (
                    model.infill(target, &plain),
                    model.infill(target, &polished),
                );
                assert!(b <= a, "seed {seed} {target:?}: {b} > {a}");
                if b < a - 1e-9 * a.abs().max(1.0) {
                    better += 1;
                }
            }
        }
        assert!(better >= 8, "polish improved only {better} of 16 searches");
    }
}
