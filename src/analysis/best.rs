//! The best configuration of a tuning run, in both of SPOT's senses: the best single evaluation
//! (R's `xbest`/`ybest`) and the best configuration by mean over its replicates (what
//! spotpython reports, and what the validation re-evaluates; D7).
//!
//! Configurations are identified by their tuning-scale coordinates, bit for bit: the engine
//! repairs (rounds) integer and factor coordinates before evaluating (D3), so two replicates
//! of one configuration carry identical `x`.

use crate::journal::{Phase, Record, Status};
use crate::value::Params;
use serde::Serialize;

/// All tuning evaluations of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    pub x: Vec<f64>,
    /// Natural-scale parameters of its first evaluation.
    pub params: Params,
    /// Values of the successful evaluations, in evaluation order.
    pub ys: Vec<f64>,
    pub n_failed: usize,
    /// Evaluation indices (tune phase), in order.
    pub evals: Vec<usize>,
    /// Whether its first evaluation was one of the initial design's (iteration 0).
    pub design_point: bool,
}

impl Configuration {
    pub fn mean(&self) -> Option<f64> {
        (!self.ys.is_empty()).then(|| crate::moments::mean(&self.ys))
    }

    /// Sample standard deviation; `None` below two successful evaluations.
    pub fn sd(&self) -> Option<f64> {
        (self.ys.len() >= 2).then(|| super::stats::sd(&self.ys))
    }
}

fn key(x: &[f64]) -> Vec<u64> {
    // -0.0 and 0.0 are the same configuration.
    x.iter().map(|v| (v + 0.0).to_bits()).collect()
}

/// The distinct configurations of the tuning phase, in order of first evaluation.
pub fn configurations(records: &[Record]) -> Vec<Configuration> {
    let mut out: Vec<Configuration> = Vec::new();
    let mut index: std::collections::HashMap<Vec<u64>, usize> = Default::default();
    let mut tune: Vec<&Record> = records.iter().filter(|r| r.phase == Phase::Tune).collect();
    tune.sort_by_key(|r| r.eval);
    for r in tune {
        let i = *index.entry(key(&r.x)).or_insert_with(|| {
            out.push(Configuration {
                x: r.x.clone(),
                params: r.params.clone(),
                ys: Vec::new(),
                n_failed: 0,
                evals: Vec::new(),
                design_point: r.iteration == 0,
            });
            out.len() - 1
        });
        let c = &mut out[i];
        c.evals.push(r.eval);
        match (r.status, r.y) {
            (Status::Ok, Some(y)) if y.is_finite() => c.ys.push(y),
            _ => c.n_failed += 1,
        }
    }
    out
}

/// SPOT's `xbest`/`ybest`: the smallest single successful tuning evaluation (the earliest on
/// ties).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestSingle {
    pub eval: usize,
    pub x: Vec<f64>,
    pub params: Params,
    pub y: f64,
    pub seed: u64,
}

pub fn best_single(records: &[Record]) -> Option<BestSingle> {
    records
        .iter()
        .filter(|r| r.phase == Phase::Tune && r.status == Status::Ok)
        .filter_map(|r| r.y.filter(|y| y.is_finite()).map(|y| (r, y)))
        .min_by(|(a, ya), (b, yb)| ya.total_cmp(yb).then(a.eval.cmp(&b.eval)))
        .map(|(r, y)| BestSingle {
            eval: r.eval,
            x: r.x.clone(),
            params: r.params.clone(),
            y,
            seed: r.seed,
        })
}

/// The best configuration by mean over its successful replicates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestMean {
    pub x: Vec<f64>,
    pub params: Params,
    /// Successful evaluations the mean is over.
    pub n: usize,
    pub n_failed: usize,
    pub mean: f64,
    pub sd: Option<f64>,
}

/// The configuration with the smallest mean over its successful evaluations, ranked by the
/// engine's one rule ([`crate::engine::by_mean`]: a configuration that failed on some
/// seed after every one that never failed, one with fewer evaluations than `control` meant it
/// to get after every complete one; ties to the earlier configuration).
pub fn best_by_mean(records: &[Record], control: &crate::plan::Control) -> Option<BestMean> {
    use crate::engine::{MeanRank, by_mean};
    let rank = |c: &Configuration, mean: f64| MeanRank {
        failed: c.n_failed > 0,
        short: c.ys.len() + c.n_failed < control.intended_evaluations(c.design_point),
        mean,
        first: c.evals[0],
    };
    configurations(records)
        .into_iter()
        .filter_map(|c| c.mean().map(|m| (c, m)))
        .min_by(|(a, ma), (b, mb)| by_mean(rank(a, *ma), rank(b, *mb)))
        .map(|(c, mean)| BestMean {
            sd: c.sd(),
            n: c.ys.len(),
            n_failed: c.n_failed,
            x: c.x,
            params: c.params,
            mean,
        })
}
