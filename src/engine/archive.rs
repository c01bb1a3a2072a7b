//! Everything evaluated so far, in the tuning scale: the data the surrogate is fitted on, the
//! source of per-evaluation seeds and of the duplicate test, and the best configurations.

use crate::moments::mean_sd;
use crate::plan::{Imputation, ImputeMethod};

/// The evaluated rows in evaluation order (replicates included, as SPOT's `x`/`y`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Archive {
    /// The evaluated points, tuning scale, one row per evaluation.
    pub x: Vec<Vec<f64>>,
    /// `None` for a failed evaluation.
    pub y: Vec<Option<f64>>,
}

/// The best configuration by its mean over replicates (D7).
#[derive(Debug, Clone, PartialEq)]
pub struct BestMean {
    /// The configuration, tuning scale.
    pub x: Vec<f64>,
    /// Successful evaluations the mean is over.
    pub n: usize,
    /// Failed evaluations of this configuration.
    pub n_failed: usize,
    /// Mean of the successful evaluations.
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for a single evaluation.
    pub sd: f64,
}

/// What ranks a configuration by mean: whether it failed on some seed, whether the budget cut
/// it short of its intended evaluations, its mean over the successful evaluations, and when it
/// was first evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanRank {
    /// Whether any evaluation of the configuration failed.
    pub failed: bool,
    /// Whether it got fewer evaluations than it was meant to
    /// ([`crate::plan::Control::intended_evaluations`]): the budget ended inside its replicates.
    pub short: bool,
    /// Mean over the successful evaluations.
    pub mean: f64,
    /// Index of the configuration's first evaluation (the tie-break).
    pub first: usize,
}

/// The one ranking rule of "the best configuration by mean" (D7), used by the engine's outcome,
/// `report.txt`, `summary.json` and the validation alike: the smaller mean wins, but a
/// configuration that failed on some seed ranks after every configuration that never failed
/// (a mean over the seeds that happened to work would flatter it), and one the budget cut short
/// of its replicates after every complete one (a mean over one or two lucky seeds would win
/// for the same reason: the winner's curse); ties go to the earlier one.
pub fn by_mean(a: MeanRank, b: MeanRank) -> std::cmp::Ordering {
    a.failed
        .cmp(&b.failed)
        .then(a.short.cmp(&b.short))
        .then(a.mean.total_cmp(&b.mean))
        .then(a.first.cmp(&b.first))
}

/// Exact equality of tuning-scale points (SPOT's `identical`; points are repaired before they
/// are compared, D3, so integer coordinates are already rounded).
pub fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| p.to_bits() == q.to_bits() || p == q)
}

impl Archive {
    /// Evaluations archived, failures included.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether nothing was evaluated yet.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one evaluation (`None`: it failed).
    pub fn push(&mut self, x: Vec<f64>, y: Option<f64>) {
        self.x.push(x);
        self.y.push(y);
    }

    /// How many archived rows equal `x`.
    pub fn count(&self, x: &[f64]) -> usize {
        self.x.iter().filter(|r| same(r, x)).count()
    }

    /// Whether `x` was evaluated before (the duplicate test).
    pub fn contains(&self, x: &[f64]) -> bool {
        self.x.iter().any(|r| same(r, x))
    }

    /// The values the surrogate sees: failures imputed as SPOT's handleNAsMax / handleNAsMean
    /// (D5), recomputed over the whole archive on every call, without SPOT's jitter. `None`
    /// when nothing succeeded yet (there is nothing to impute from).
    pub fn model_y(&self, imputation: &Imputation) -> Option<Vec<f64>> {
        let ok: Vec<f64> = self.y.iter().flatten().copied().collect();
        if ok.is_empty() {
            return None;
        }
        let (mean, sd) = mean_sd(&ok);
        let base = match imputation.method {
            ImputeMethod::Max => ok.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ImputeMethod::Mean => mean,
        };
        let fill = base + imputation.penalty * sd;
        Some(self.y.iter().map(|v| v.unwrap_or(fill)).collect())
    }

    /// SPOT's `xbest`/`ybest`: the best single successful evaluation (the first on ties).
    pub fn best_single(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, y) in self.y.iter().enumerate() {
            if let Some(y) = *y
                && best.is_none_or(|(_, b)| y < b)
            {
                best = Some((i, y));
            }
        }
        best
    }

    /// The unique points with the mean and count of their successful evaluations, in order of
    /// first appearance; points with no successful evaluation are left out.
    pub fn groups(&self) -> Vec<BestMean> {
        self.indexed_groups()
            .into_iter()
            .map(|(_, _, g)| g)
            .collect()
    }

    /// [`Archive::groups`] with each group's first row and its evaluations, failed ones included.
    fn indexed_groups(&self) -> Vec<(usize, usize, BestMean)> {
        // (point, successful values, failures, first row)
        let mut keys: Vec<(Vec<f64>, Vec<f64>, usize, usize)> = Vec::new();
        for (row, (x, y)) in self.x.iter().zip(&self.y).enumerate() {
            let pos = keys.iter().position(|(k, ..)| same(k, x));
            let i = match pos {
                Some(i) => i,
                None => {
                    keys.push((x.clone(), Vec::new(), 0, row));
                    keys.len() - 1
                }
            };
            match y {
                Some(y) => keys[i].1.push(*y),
                None => keys[i].2 += 1,
            }
        }
        keys.into_iter()
            .filter(|(_, ys, ..)| !ys.is_empty())
            .map(|(x, ys, n_failed, first)| {
                let (mean, sd) = mean_sd(&ys);
                let evaluations = ys.len() + n_failed;
                let g = BestMean {
                    x,
                    n: ys.len(),
                    n_failed,
                    mean,
                    sd,
                };
                (first, evaluations, g)
            })
            .collect()
    }

    /// The best configuration by mean over its successful replicates ([`by_mean`]), every
    /// configuration counted as complete: the incumbent of the search's own bookkeeping.
    pub fn best_mean(&self) -> Option<BestMean> {
        self.ranked_best(|_, _| false)
    }

    /// The run's result: the best configuration by mean ([`by_mean`]) where a configuration
    /// with fewer evaluations than `control` meant it to get ranks after the complete ones. The
    /// archive's first `design_rows` rows are the initial design's.
    pub fn best_complete_mean(
        &self,
        design_rows: usize,
        control: &crate::plan::Control,
    ) -> Option<BestMean> {
        self.ranked_best(|first, evaluations| {
            evaluations < control.intended_evaluations(first < design_rows)
        })
    }

    fn ranked_best(&self, short: impl Fn(usize, usize) -> bool) -> Option<BestMean> {
        self.indexed_groups()
            .into_iter()
            .map(|(first, evaluations, g)| {
                let rank = MeanRank {
                    failed: g.n_failed > 0,
                    short: short(first, evaluations),
                    mean: g.mean,
                    first,
                };
                (rank, g)
            })
            .min_by(|(a, _), (b, _)| by_mean(*a, *b))
            .map(|(_, g)| g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn archive() -> Archive {
        let mut a = Archive::default();
        a.push(vec![1.0, 2.0], Some(3.0));
        a.push(vec![0.0, 1.0], None);
        a.push(vec![1.0, 2.0], Some(5.0));
        a.push(vec![2.0, 2.0], Some(3.5));
        a
    }

    #[test]
    fn imputes_max_plus_three_sd() {
        let a = archive();
        let imp = Imputation {
            method: ImputeMethod::Max,
            penalty: 3.0,
        };
        let y = a.model_y(&imp).unwrap();
        // ok = 3, 5, 3.5: mean 3.8333, sd (n-1) = 1.040833
        let sd = ((0.8333333333333333f64.powi(2)
            + 1.1666666666666667f64.powi(2)
            + 0.3333333333333333f64.powi(2))
            / 2.0)
            .sqrt();
        assert!((y[1] - (5.0 + 3.0 * sd)).abs() < 1e-12);
        assert_eq!((y[0], y[2], y[3]), (3.0, 5.0, 3.5));
        let mean = Imputation {
            method: ImputeMethod::Mean,
            penalty: 3.0,
        };
        assert!((a.model_y(&mean).unwrap()[1] - (11.5 / 3.0 + 3.0 * sd)).abs() < 1e-12);
        assert!(Archive::default().model_y(&imp).is_none());
    }

    #[test]
    fn best_single_and_best_mean_differ() {
        let a = archive();
        assert_eq!(a.best_single(), Some((0, 3.0)));
        let b = a.best_mean().unwrap();
        assert_eq!(b.x, vec![2.0, 2.0]);
        assert_eq!((b.n, b.n_failed, b.mean, b.sd), (1, 0, 3.5, 0.0));
        assert_eq!(a.count(&[1.0, 2.0]), 2);
        let g = a.groups();
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].n, g[0].mean), (2, 4.0));
        assert!((g[0].sd - 2f64.sqrt()).abs() < 1e-15);
    }

    /// The budget ended after one of a new point's three replicates: its single lucky value
    /// must not make it the result, though it stays the search's incumbent.
    #[test]
    fn a_configuration_cut_short_ranks_after_complete_ones() {
        let mut c = super::super::box_plan::box_plan("f", &[0.0], &[3.0], 10).control;
        c.noise = true;
        c.replicates = 3;
        c.design.replicates = 2;
        let mut a = Archive::default();
        // Two design points of 2 replicates, a complete later point, one cut short.
        for (x, y) in [(0.0, 5.0), (1.0, 4.0), (0.0, 5.2), (1.0, 4.2)] {
            a.push(vec![x], Some(y));
        }
        for y in [3.0, 3.4, 3.2] {
            a.push(vec![2.0], Some(y));
        }
        a.push(vec![3.0], Some(1.0));
        assert_eq!(a.best_mean().map(|b| b.x), Some(vec![3.0]));
        let b = a.best_complete_mean(4, &c).unwrap();
        assert_eq!((b.x, b.n), (vec![2.0], 3));
        // Only short configurations: the best of them.
        let mut only = Archive::default();
        only.push(vec![0.0], Some(2.0));
        only.push(vec![1.0], Some(1.0));
        assert_eq!(only.best_complete_mean(0, &c).map(|b| b.x), Some(vec![1.0]));
        // A design point with its design replicates is complete, though fewer than `replicates`.
        let b = a.best_complete_mean(
            4,
            &crate::plan::Control {
                replicates: 9,
                ..c.clone()
            },
        );
        assert_eq!(b.map(|b| b.x), Some(vec![1.0]));
        // Without noise every point is meant to be evaluated once.
        c.noise = false;
        c.design.replicates = 1;
        assert_eq!(a.best_complete_mean(4, &c).map(|b| b.x), Some(vec![3.0]));
    }
}
