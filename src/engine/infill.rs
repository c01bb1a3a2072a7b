//! One SPOT iteration's proposal: fit the surrogate, search its infill criterion, repair.
//!
//! Every random draw comes from the tuner's generator, in a fixed order, so re-running these
//! decisions against the journalled results reproduces them exactly (that is how a run
//! resumes). Several points per iteration (`control.batch` > 1) use the constant liar: after
//! each proposal the model is refitted with the proposal added at the best mean observed so
//! far, which pushes the next search away from it.

use super::archive::{Archive, BestMean, same};
use crate::design;
use crate::optim::{self, DeConfig, SPOT_RETRIES};
use crate::plan::{OptimizerKind, Plan, Target, VarType};
use crate::surrogate::{Surrogate, WarmStart};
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
    let types = plan.types();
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
    if exploiting(plan, evaluated) {
        Target::Y
    } else {
        plan.control.model.target
    }
}

/// Whether a proposal after `evaluated` evaluations is one of the last `model.exploit_last`.
fn exploiting(plan: &Plan, evaluated: usize) -> bool {
    plan.control.fun_evals.saturating_sub(evaluated) <= plan.control.model.exploit_last
}

/// The minimizer of `target` over the search box: the best of `restarts` (at least one)
/// independent searches, ties keeping the earlier one, refined by Nelder–Mead when
/// `optimizer.polish` > 0.
fn search<R: Rng + ?Sized>(
    plan: &Plan,
    model: &Surrogate,
    target: Target,
    rng: &mut R,
) -> Vec<f64> {
    search_in(plan, model, target, &[], rng).0
}

/// Kernel correlation with a set-aside basin's best point from which on a point counts as
/// inside that basin. Measured on Hartmann-6 (`cargo bench --bench quality`, refined
/// configuration, seeds 1–10), runs ending in the global basin: 8 of 10 at 0.5, whose zone
/// leaves the basin's shoulders outside so the next phase can settle on them again; 10 of 10
/// at 0.05 (worst −3.3099) and at 0.01 (worst −3.3200, seeds 11–20: worst −3.3082).
pub const ESCAPE_CORRELATION: f64 = 0.01;

/// [`ESCAPE_CORRELATION`] for a zone the GP set aside. The GP's length scales, fitted under
/// their priors to a Matérn kernel, are longer than Kriging's on the same data, so its
/// Gaussian neighbourhood at 0.01 spans most of the box: on Hartmann-6 no threshold from
/// 0.01 down to 1e-12 changed a single proposal (the search outside the zone found no
/// candidate and fell back to the unrestricted one, back in the basin just set aside).
/// Measured on Hartmann-6 (default profile with the GP, seeds 1–10, runs ending in the
/// global basin): 6 of 10 at 0.01, 8 of 10 at 0.05 and at 0.5, 10 of 10 at 0.2 (those with
/// a Kriging end game; with the default's own end game at 0.2: seeds 1–10 10 of 10, 11–20
/// 9, 21–30 8, where the Kriging default gives 10, 10 and 9).
pub const ESCAPE_CORRELATION_GP: f64 = 0.2;

/// Basins one proposal may set aside before it falls back to SPOT's search: each costs a
/// model fit and a search, and several at once mean the data are exhausted anyway.
const ESCAPES_PER_ITERATION: usize = 4;

/// A basin set aside: the kernel's correlation neighbourhood of a converged best point, with
/// the length scales of the model that converged there (kept, so the zone does not move as
/// later fits change θ).
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    center: Vec<f64>,
    weights: Vec<f64>,
    /// The correlation from which on a point is inside: [`ESCAPE_CORRELATION`], or
    /// [`ESCAPE_CORRELATION_GP`] for the GP's length scales.
    threshold: f64,
}

impl Zone {
    /// The best point the zone is centred on (tuning scale).
    pub fn center(&self) -> &[f64] {
        &self.center
    }

    fn around(model: &Surrogate, center: &[f64]) -> Zone {
        Zone {
            center: center.to_vec(),
            weights: model.kernel_weights(),
            threshold: match model {
                Surrogate::Kriging(_) => ESCAPE_CORRELATION,
                Surrogate::Gp(_) => ESCAPE_CORRELATION_GP,
            },
        }
    }

    /// The kernel correlation of `p` with the centre, under the zone's θ.
    pub fn correlation(&self, types: &[VarType], p: &[f64]) -> f64 {
        let mut s = 0.0;
        for (l, (w, c)) in self.weights.iter().zip(&self.center).enumerate() {
            let ty = types.get(l).copied().unwrap_or(VarType::Numeric);
            let (mut u, mut v) = (p.get(l).copied().unwrap_or(f64::NAN), *c);
            if ty != VarType::Numeric {
                u = u.round_ties_even();
                v = v.round_ties_even();
            }
            s += w * match ty {
                VarType::Factor => f64::from(u != v),
                _ => (u - v) * (u - v),
            };
        }
        (-s).exp()
    }

    /// Whether `p` lies in the basin: correlation at least the zone's threshold.
    pub fn contains(&self, types: &[VarType], p: &[f64]) -> bool {
        self.correlation(types, p) >= self.threshold
    }
}

/// A basin `search_escaping` set aside, for the record of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Escaped {
    /// The region of the box that later searches avoid.
    pub zone: Zone,
    /// Evaluations done when it was set aside.
    pub evaluations: usize,
    /// The best mean of y inside it then.
    pub best: f64,
}

/// [`search`] outside `zones` (a point inside one scores +∞); returns the repaired point and
/// its criterion value.
fn search_in<R: Rng + ?Sized>(
    plan: &Plan,
    model: &Surrogate,
    target: Target,
    zones: &[&Zone],
    rng: &mut R,
) -> (Vec<f64>, f64) {
    let oc = &plan.control.optimizer;
    let (l, u) = plan.bounds();
    let types = plan.types();
    let (lower, upper) = optim::search_bounds(&l, &u, &types);
    // Batch evaluation lets the model predict a whole DE generation at once (in parallel
    // for large ones); points are repaired first, as the candidate will be.
    let mut f = |pts: &[Vec<f64>], out: &mut [f64]| {
        let fixed: Vec<Vec<f64>> = pts.iter().map(|p| repaired(plan, p)).collect();
        for ((o, v), p) in out
            .iter_mut()
            .zip(model.infill_many(target, &fixed))
            .zip(&fixed)
        {
            let excluded = zones.iter().any(|z| z.contains(&types, p));
            *o = if v.is_nan() || excluded {
                f64::INFINITY
            } else {
                v
            };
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
    let (mut x, mut y) = best.expect("at least one search runs");
    if oc.multistart > 0 {
        // The second search: candidates around the incumbents and across the box, then
        // projected descents from the best few, which reach faces and corners (module docs
        // of `optim::multistart`).
        let step_one: Vec<bool> = types.iter().map(|t| *t == VarType::Integer).collect();
        let skip: Vec<bool> = types.iter().map(|t| *t == VarType::Factor).collect();
        let r = optim::multistart::multistart(
            &mut f,
            &lower,
            &upper,
            model.incumbents(),
            &step_one,
            &skip,
            oc.multistart,
            rng,
        );
        if r.y < y {
            (x, y) = (r.x, r.y);
        }
    }
    if oc.polish > 0 {
        let p = optim::nelder_mead(&mut f, &x, y, &lower, &upper, oc.polish);
        (x, y) = (p.x, p.y);
    }
    (repaired(plan, &x), y)
}

/// The unique point with the smallest mean of `y` (first on ties), as the archive ranks
/// configurations.
fn best_by_mean(x: &[Vec<f64>], y: &[f64]) -> Option<BestMean> {
    let mut a = Archive::default();
    for (p, v) in x.iter().zip(y) {
        a.push(p.clone(), Some(*v));
    }
    a.best_mean()
}

/// The EI search of `model.escape` (docs/engine.md, "Leaving a converged basin"). A search
/// whose best expected improvement is below `escape` × the observed range of y has
/// converged as far as the model can tell; SPOT would go on and spend the rest of the budget
/// on the box's corners, where the variance is largest (seen on Hartmann-6). Instead, the
/// neighbourhood of the best point is set aside as a [`Zone`], and the search is repeated on
/// a model of the data outside every zone, restricted to outside them, so EI compares
/// against the best found elsewhere and the run explores the next basin with all it knows
/// of it. The final `exploit_last` steps use the model of all data again.
#[allow(clippy::too_many_arguments)]
fn search_escaping<R: Rng + ?Sized>(
    plan: &Plan,
    model: &Surrogate,
    x: &[Vec<f64>],
    y: &[f64],
    evaluated: usize,
    escapes: &mut Vec<Escaped>,
    warm: Option<&WarmStart>,
    rng: &mut R,
) -> Vec<f64> {
    let types = plan.types();
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let threshold = plan.control.model.escape * (hi - lo);
    for _ in 0..=ESCAPES_PER_ITERATION {
        let zones: Vec<&Zone> = escapes.iter().map(|e| &e.zone).collect();
        let outside: Vec<usize> = (0..x.len())
            .filter(|&i| !zones.iter().any(|z| z.contains(&types, &x[i])))
            .collect();
        let ox: Vec<Vec<f64>> = outside.iter().map(|&i| x[i].clone()).collect();
        let oy: Vec<f64> = outside.iter().map(|&i| y[i]).collect();
        let local;
        let m = if zones.is_empty() {
            model
        } else if ox.len() > plan.dim() + 1 {
            // The warm start for data outside the zones is the full model's, not kept.
            let mut scratch = warm.cloned();
            match Surrogate::fit(plan, &ox, &oy, &mut scratch, rng) {
                Ok(fitted) => {
                    local = fitted;
                    &local
                }
                Err(_) => break,
            }
        } else {
            // Too little data outside the zones to model it: nowhere left to escape to.
            break;
        };
        let (p, v) = search_in(plan, m, Target::Ei, &zones, rng);
        // v = −log10(EI + tiny); infinite where every candidate lies in a zone.
        if !v.is_finite() {
            break;
        }
        if 10f64.powf(-v) >= threshold {
            return p;
        }
        // The basin's centre is evaluated data, never a constant liar's pending point.
        let real = outside.partition_point(|&i| i < evaluated);
        let Some(b) = best_by_mean(&ox[..real], &oy[..real]) else {
            break;
        };
        escapes.push(Escaped {
            zone: Zone::around(m, &b.x),
            evaluations: evaluated,
            best: b.mean,
        });
    }
    search(plan, model, Target::Ei, rng)
}

/// The model a proposal searches: the plan's, except that the GP's exploitation steps fit it
/// with the jitter `model.exploit_jitter` when that is set. Such a fit starts from the warm
/// start and leaves it alone, so a run's other proposals are those it would make without
/// the end game; where it fails (a Cholesky the smaller jitter cannot condition) the plan's
/// own fit stands in.
fn fit_for<R: Rng + ?Sized>(
    plan: &Plan,
    exploit: bool,
    x: &[Vec<f64>],
    y: &[f64],
    warm: &mut Option<WarmStart>,
    rng: &mut R,
) -> Result<Surrogate, crate::surrogate::FitError> {
    let m = &plan.control.model;
    if exploit
        && m.kind == crate::plan::ModelKind::Gp
        && m.exploit_jitter > 0.0
        && let Ok(g) = Surrogate::fit_gp(plan, x, y, warm.as_ref(), m.exploit_jitter)
    {
        return Ok(Surrogate::Gp(g));
    }
    Surrogate::fit(plan, x, y, warm, rng)
}

/// The `plan.control.batch` points of one iteration (at least one), repaired, before the
/// duplicate and replicate handling. Without successful data (every evaluation failed) the
/// points are uniform random.
/// `warm` carries the fitted hyperparameters from one proposal to the next (the GP's MAP fit
/// and Kriging's warm fits start from them); a resumed run rebuilds it by replaying the
/// proposals.
pub fn propose<R: Rng + ?Sized>(
    plan: &Plan,
    archive: &Archive,
    escapes: &mut Vec<Escaped>,
    warm: &mut Option<WarmStart>,
    rng: &mut R,
) -> Vec<Vec<f64>> {
    let q = plan.control.batch.max(1);
    let Some(mut y) = archive.model_y(&plan.control.imputation) else {
        return (0..q).map(|_| random_point(plan, rng)).collect();
    };
    // The model (and the constant liar's lie, the escape threshold and EI's reference
    // below) sees y with its upper tail compressed: a monotone map, so the best stays best.
    if plan.control.model.compress_tail {
        y = crate::surrogate::warp::compress_tail(&y);
    }
    let mut x = archive.x.clone();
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
        let evaluated = archive.len() + k * per;
        let p = match fit_for(plan, exploiting(plan, evaluated), &x, &y, warm, rng) {
            Ok(model) => {
                let mut by = |t: Target, rng: &mut R| match t {
                    Target::Ei if plan.control.model.escape > 0.0 => {
                        let w = warm.clone();
                        search_escaping(
                            plan,
                            &model,
                            &x,
                            &y,
                            archive.len(),
                            escapes,
                            w.as_ref(),
                            rng,
                        )
                    }
                    t => search(plan, &model, t, rng),
                };
                let target = target_for(plan, evaluated);
                let p = by(target, rng);
                // The end game's predicted minimum may be a configuration already evaluated
                // (an incumbent in a corner, or a point a rounding transform maps onto one).
                // Without noise its value is known: the step goes to the plan's own target,
                // and if that too is a known configuration, to a new random one (the
                // duplicate rule compares points bit for bit, which a rounding defeats).
                let known = |p: &[f64]| x.iter().any(|e| plan.same_configuration(e, p));
                if target == Target::Y
                    && plan.control.model.target != Target::Y
                    && !plan.control.noise
                    && known(&p)
                {
                    let q = by(plan.control.model.target, rng);
                    redraw_while(plan, q, rng, known)
                } else {
                    p
                }
            }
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
    for p in points {
        let p = redraw_while(plan, p, rng, |p| {
            archive.contains(p) || out.iter().any(|o| same(o, p))
        });
        out.push(p);
    }
    out
}

/// `p`, or while `seen` holds for it, a uniform random point in its place, redrawn at most
/// [`REPLACEMENT_TRIES`] times (the last draw is kept).
fn redraw_while<R: Rng + ?Sized>(
    plan: &Plan,
    mut p: Vec<f64>,
    rng: &mut R,
    seen: impl Fn(&[f64]) -> bool,
) -> Vec<f64> {
    let mut tries = 0;
    while seen(&p) && tries < REPLACEMENT_TRIES {
        p = random_point(plan, rng);
        tries += 1;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The basin a noisy run sets aside is the best configuration by mean, not the luckiest
    /// replicate.
    #[test]
    fn best_by_mean_groups_replicates() {
        let (a, b) = (vec![0.0, 1.0], vec![2.0, 3.0]);
        let x = vec![a.clone(), a.clone(), b.clone(), a];
        let best = |y: &[f64]| best_by_mean(&x, y).map(|g| (g.x, g.mean));
        assert_eq!(best(&[0.0, 10.0, 4.0, 5.0]), Some((b, 4.0)));
        assert_eq!(best(&[0.0, 1.0, 4.0, 2.0]), Some((vec![0.0, 1.0], 1.0)));
        assert!(best_by_mean(&[], &[]).is_none());
    }

    /// A zone is the kernel's correlation under the θ it was made with: 1 at its centre,
    /// exp(−w d²) along a numeric axis, exp(−w) for any other level of a factor.
    #[test]
    fn zone_correlation_is_the_kernel() {
        let z = Zone {
            center: vec![0.5, 2.0],
            weights: vec![4.0, 0.7],
            threshold: ESCAPE_CORRELATION,
        };
        let types = [VarType::Numeric, VarType::Factor];
        assert_eq!(z.correlation(&types, &[0.5, 2.0]), 1.0);
        assert!((z.correlation(&types, &[1.0, 2.0]) - (-1.0f64).exp()).abs() < 1e-15);
        assert!((z.correlation(&types, &[0.5, 3.0]) - (-0.7f64).exp()).abs() < 1e-15);
        // Factor codes are compared after rounding, as the model does.
        assert_eq!(z.correlation(&types, &[0.5, 2.4]), 1.0);
        assert!(z.correlation(&types, &[1.5, 2.0]) < z.correlation(&types, &[1.0, 2.0]));
    }

    /// Twelve uniform points of `plan`'s box drawn from `rng`, with their Branin values.
    fn branin_rows<R: Rng>(plan: &Plan, rng: &mut R) -> (Vec<Vec<f64>>, Vec<f64>) {
        let xs: Vec<Vec<f64>> = (0..12).map(|_| random_point(plan, rng)).collect();
        let ys = xs
            .iter()
            .map(|x| crate::objective::functions::branin(x[0], x[1]))
            .collect();
        (xs, ys)
    }

    /// A zone set aside by the GP counts a point as inside from correlation
    /// [`ESCAPE_CORRELATION_GP`] on, one set aside by Kriging from [`ESCAPE_CORRELATION`]: a
    /// point at correlation 0.1 is inside Kriging's zone and outside the GP's.
    #[test]
    fn zone_threshold_follows_the_model() {
        let plan = super::super::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 30);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (xs, ys) = branin_rows(&plan, &mut rng);
        let mut gp_plan = plan.clone();
        gp_plan.control.model.kind = crate::plan::ModelKind::Gp;
        let types = plan.types();
        for (p, inside) in [(&plan, true), (&gp_plan, false)] {
            let model = Surrogate::fit(p, &xs, &ys, &mut None, &mut rng).unwrap();
            let zone = Zone::around(&model, &xs[0]);
            // Along x1 from the centre, at the distance where the correlation is 0.1.
            let d = (0.1f64.ln() / -zone.weights[0]).sqrt();
            let at = [xs[0][0] + d, xs[0][1]];
            assert!((zone.correlation(&types, &at) - 0.1).abs() < 1e-9);
            assert_eq!(
                zone.contains(&types, &at),
                inside,
                "{:?}",
                p.control.model.kind
            );
        }
    }

    /// From the same tuner state, the polished proposal's criterion is never worse than the
    /// search's own, and on a smooth model usually strictly better.
    #[test]
    fn polish_never_worsens_the_criterion() {
        let mut plan = super::super::box_plan("branin", &[-5.0, 0.0], &[10.0, 15.0], 30);
        plan.control.optimizer.fun_evals = 200;
        let (xs, ys) = branin_rows(&plan, &mut ChaCha8Rng::seed_from_u64(5));
        let cfg = crate::surrogate::KrigingConfig::from_plan(&plan);
        let model = Surrogate::Kriging(
            crate::surrogate::Kriging::fit(&xs, &ys, &cfg, &mut ChaCha8Rng::seed_from_u64(1))
                .unwrap(),
        );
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
