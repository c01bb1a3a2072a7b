//! The deliberate deviations from R's SPOT, one [`Deviation`] each: a stable code (`D1`…`D11`),
//! a title, a sentence for the documentation (`docs/engine.md` lists them; a unit test keeps
//! that list and [`Deviation::ALL`] in step) and, where a plan's settings decide whether and how
//! it applies, the sentence the plan and every report print. The refinements SPOT lacks
//! (profile defaults, polish, multistart, escape, exploitation) follow them in a plan, without a code.

use super::Plan;
use crate::numfmt::fmt_num;

/// A deliberate deviation from R's SPOT.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Deviation {
    /// D1: spotlang's own random stream, not R's, drives the design and the searches.
    TunerStream,
    /// D2: how evaluations are seeded.
    Seeds,
    /// D3: how integer and factor coordinates are rounded.
    Rounding,
    /// D4: the box the surrogate search covers for integer and factor dimensions.
    SurrogateBox,
    /// D5: what a failed evaluation does to the run.
    Failures,
    /// D6: where `max_time` is measured from and checked.
    TimeLimit,
    /// D7: which configuration a run reports as best.
    Results,
    /// D8: the seeds of the validation runs.
    ValidationSeeds,
    /// D9: what happens to a re-proposed point.
    Duplicates,
    /// D10: the run folder and resume, where SPOT returns to R's memory.
    RunFolder,
    /// D11: how expected improvement is computed where it underflows.
    ExpectedImprovement,
}

impl Deviation {
    /// Every deviation, in the order of their codes.
    pub const ALL: [Deviation; 11] = [
        Deviation::TunerStream,
        Deviation::Seeds,
        Deviation::Rounding,
        Deviation::SurrogateBox,
        Deviation::Failures,
        Deviation::TimeLimit,
        Deviation::Results,
        Deviation::ValidationSeeds,
        Deviation::Duplicates,
        Deviation::RunFolder,
        Deviation::ExpectedImprovement,
    ];

    /// The order a plan lists them in (kept from the first plans, so plan files stay stable).
    const LISTED: [Deviation; 11] = [
        Deviation::TunerStream,
        Deviation::Seeds,
        Deviation::Rounding,
        Deviation::SurrogateBox,
        Deviation::Failures,
        Deviation::TimeLimit,
        Deviation::Results,
        Deviation::ValidationSeeds,
        Deviation::ExpectedImprovement,
        Deviation::Duplicates,
        Deviation::RunFolder,
    ];

    /// The stable code the documentation and the code comments cite (`D2`).
    pub fn code(self) -> &'static str {
        match self {
            Deviation::TunerStream => "D1",
            Deviation::Seeds => "D2",
            Deviation::Rounding => "D3",
            Deviation::SurrogateBox => "D4",
            Deviation::Failures => "D5",
            Deviation::TimeLimit => "D6",
            Deviation::Results => "D7",
            Deviation::ValidationSeeds => "D8",
            Deviation::Duplicates => "D9",
            Deviation::RunFolder => "D10",
            Deviation::ExpectedImprovement => "D11",
        }
    }

    /// The short heading the plan's sentence and the docs' table start with.
    pub fn title(self) -> &'static str {
        match self {
            Deviation::TunerStream => "Tuner random stream",
            Deviation::Seeds => "Seeds",
            Deviation::Rounding => "Rounding",
            Deviation::SurrogateBox => "Surrogate search",
            Deviation::Failures => "Failures",
            Deviation::TimeLimit => "Time limit",
            Deviation::Results => "Results",
            Deviation::ValidationSeeds => "Validation seeds",
            Deviation::Duplicates => "Duplicates",
            Deviation::RunFolder => "Run folder",
            Deviation::ExpectedImprovement => "Expected improvement",
        }
    }

    /// What spotlang does differently, independent of any plan (the documentation's sentence).
    pub fn summary(self) -> &'static str {
        match self {
            Deviation::TunerStream => {
                "SPOT draws from R's global generator and saves and restores it around each evaluation; spotlang gives the tuner one ChaCha8 stream seeded by seed_spot, which objectives never see."
            }
            Deviation::Seeds => {
                "SPOT leaves seedFun unset by default and counts repetitions after transformFun; spotlang always seeds, and gives the r-th evaluation of a configuration seed seed_fun + r - 1, counted in the tuning scale (noise off: seed_fun for all)."
            }
            Deviation::Rounding => {
                "SPOT tests proposals for duplicates before rounding integer and factor coordinates; spotlang rounds (half to even) first, then tests."
            }
            Deviation::SurrogateBox => {
                "SPOT searches integer and factor dimensions over [lower, upper]; spotlang widens those bounds by 0.5 on each side, then rounds and clamps."
            }
            Deviation::Failures => {
                "SPOT stops on a failed evaluation unless imputation is configured; spotlang journals it as failed and imputes max (or mean) of the successful values plus a penalty times their sd."
            }
            Deviation::TimeLimit => {
                "max_time is measured from the start of the sequential phase and checked between iterations, as in SPOT; spotlang keeps counting it across a resume."
            }
            Deviation::Results => {
                "SPOT reports the best single evaluation; spotlang reports it and the best configuration by mean over its replicates (n, mean, sd), and validates the latter."
            }
            Deviation::ValidationSeeds => {
                "Validation (not in SPOT) evaluates the tuned and the default configuration with common random numbers, seeds above every tuning seed."
            }
            Deviation::Duplicates => {
                "SPOT replaces a duplicate proposal by one uniform random point without testing it again; spotlang redraws (up to 100 times) until the point is new."
            }
            Deviation::RunFolder => {
                "SPOT returns its result in R's memory; spotlang writes a run folder (spec copy, plan.json, journal.jsonl, reports) and resumes a run from its journal."
            }
            Deviation::ExpectedImprovement => {
                "SPOT's closed form of EI loses every digit where the model expects no improvement; spotlang computes -log10(EI) in log space below z = -5, SPOT's values above."
            }
        }
    }

    /// The sentence `plan` lists for this deviation, or `None` where it does not apply or does
    /// not depend on the plan (D1 and D10 concern every run alike and are only documented).
    pub fn sentence(self, plan: &Plan) -> Option<String> {
        let c = &plan.control;
        let body = match self {
            Deviation::TunerStream | Deviation::RunFolder => return None,
            Deviation::Seeds if c.noise => format!(
                "SPOT's seedFun defaults to NA (unseeded) and counts repetitions after transformFun, so a re-proposed transformed point restarts at seedFun; spotlang uses seed_fun = {} and gives the r-th evaluation of a configuration seed seed_fun + r - 1, counted in the tuning scale.",
                c.seed_fun
            ),
            Deviation::Seeds => format!(
                "SPOT does not seed a noise-free objective; spotlang evaluates every configuration with seed_fun = {}.",
                c.seed_fun
            ),
            Deviation::Rounding | Deviation::SurrogateBox
                if plan
                    .dimensions
                    .iter()
                    .all(|d| d.var_type == super::VarType::Numeric) =>
            {
                return None;
            }
            Deviation::Rounding => self.summary().into(),
            Deviation::SurrogateBox => "SPOT searches integer and factor dimensions over [lower, upper], giving edge levels half the mass; spotlang widens those bounds by 0.5 on each side, then rounds and clamps the candidate.".into(),
            Deviation::Failures => format!(
                "SPOT stops on a failed evaluation unless imputation is configured; spotlang journals it as failed and imputes {}(y_ok) + {} sd(y_ok) for the model, recomputed every iteration.",
                c.imputation.method.name(),
                fmt_num(c.imputation.penalty)
            ),
            Deviation::TimeLimit => format!(
                "max_time = {} minutes is measured from the start of the sequential phase and checked between iterations, as in SPOT.",
                fmt_num(c.max_time?)
            ),
            Deviation::Results => self.summary().into(),
            Deviation::ValidationSeeds => format!(
                "replicate i of the tuned and of the default configuration both use seed {} + i (common random numbers), above every tuning seed.",
                plan.validation.as_ref()?.seed_start
            ),
            Deviation::ExpectedImprovement if c.model.target != super::Target::Ei => return None,
            Deviation::ExpectedImprovement => "SPOT's closed form loses every digit where the model expects no improvement (z < -8) and is clamped to 0 further out; spotlang computes -log10(EI) in log space below z = -5, SPOT's values above.".into(),
            Deviation::Duplicates if c.noise => return None,
            Deviation::Duplicates => self.summary().into(),
        };
        Some(format!("{} ({}): {body}", self.title(), self.code()))
    }
}

/// One sentence for each deliberate deviation from R's SPOT this plan relies on, then one for
/// each refinement SPOT lacks that the plan uses.
pub fn deviations(plan: &Plan) -> Vec<String> {
    let mut out: Vec<String> = Deviation::LISTED
        .iter()
        .filter_map(|d| d.sentence(plan))
        .collect();
    refinements(plan, &mut out);
    out
}

/// The deviations of the default profile and of the refinements SPOT lacks, one sentence each.
fn refinements(plan: &Plan, out: &mut Vec<String>) {
    let c = &plan.control;
    let (m, o) = (&c.model, &c.optimizer);
    if m.kind == crate::plan::ModelKind::Gp {
        out.push(format!(
            "Surrogate: a Gaussian process (Matérn-5/2 ARD kernel on inputs scaled to [0, 1] by the box, standardized y, MAP hyperparameters, noise {}), searched by the optimizer and then by candidates plus projected local descents; SPOT's model is Kriging with a Gaussian kernel.",
            if c.noise { "fitted" } else { "fixed at a 1e-6 jitter" }
        ));
    }
    if c.profile == crate::plan::Profile::Default {
        out.push("Profile (default): the controls this spec does not set take spotlang's measured-best values, not SPOT's defaults (profile = \"spot\" restores SPOT's); each setting of this plan that differs from SPOT's defaults follows.".into());
        if c.design.size != 10 {
            out.push(format!(
                "Initial design: {} points; SPOT's default is 10.",
                c.design.size
            ));
        }
        if c.design.replicates != 1 {
            // "As every later configuration gets" only where it is true: a spec may set the
            // design's replicates apart from the run's.
            let same = if c.design.replicates == c.evaluations_per_new_point() {
                ", as every later configuration gets"
            } else {
                ""
            };
            out.push(format!(
                "Initial design replicates: {} per point{same}; SPOT's default is 1.",
                c.design.replicates
            ));
        }
        if m.target != crate::plan::Target::Y {
            out.push("Infill criterion: expected improvement; SPOT's default target is the predicted mean y.".into());
        }
        if o.kind == crate::plan::OptimizerKind::De {
            out.push(format!(
                "Surrogate search: Differential Evolution with {} surrogate evaluations; SPOT's default is one LHD of 100 points.",
                o.fun_evals
            ));
        }
        if !c.noise
            && m.use_lambda
            && m.log10_lambda != (-6.0, 0.0)
            && m.kind == crate::plan::ModelKind::Kriging
        {
            out.push(format!(
                "Nugget: log10 lambda searched in [{}, {}], a tiny nugget that keeps the correlation matrix conditioned without smoothing noise-free data; SPOT searches [-6, 0].",
                fmt_num(m.log10_lambda.0),
                fmt_num(m.log10_lambda.1)
            ));
        }
        let spot_budget = crate::plan::ModelControl::default().budget_per_parameter;
        if m.kind == crate::plan::ModelKind::Kriging && m.budget_per_parameter != spot_budget {
            out.push(format!(
                "Likelihood search: {} evaluations per Kriging hyperparameter in a full search; SPOT's budgetAlgTheta is {spot_budget}.",
                m.budget_per_parameter
            ));
        }
        if c.noise && !m.reinterpolate {
            out.push("Re-interpolation: off, EI uses the noisy model as fitted; SPOT's default re-interpolates.".into());
        }
    }
    if m.warm_fit > 0.0 && m.kind == crate::plan::ModelKind::Kriging {
        out.push(format!(
            "Warm fits (not in SPOT): from {} rows on, between full likelihood searches (DE), the Kriging hyperparameters are searched by Nelder-Mead from the previous fit's; a full search runs again once the rows have grown by {}% since the last; SPOT runs the full search at every fit.",
            crate::plan::WARM_FIT_MIN_ROWS,
            fmt_num(m.warm_fit * 100.0)
        ));
    }
    if m.compress_tail {
        out.push("Tail compressed (not in SPOT): the surrogate is fitted to y with the values above their median compressed logarithmically (identity below), so a few evaluations orders of magnitude worse than the rest do not set the model's variance; SPOT fits y as it is.".into());
    }
    if m.group_replicates && m.kind == crate::plan::ModelKind::Kriging && c.noise {
        out.push(if m.use_lambda {
            "Replicates grouped (not in SPOT): the evaluations of one configuration are one row of the Kriging fit, their mean with nugget lambda / count plus their scatter about it: the likelihood of every evaluation, fitted on the distinct points; SPOT fits every evaluation as a row.".into()
        } else {
            "Replicates grouped: has no effect without the nugget (use_lambda = false), every evaluation is a row as in SPOT.".into()
        });
    }
    if o.polish > 0 {
        out.push(format!(
            "Polish (not in SPOT): the surrogate search's best point is refined by a Nelder-Mead simplex of {} surrogate evaluations.",
            o.polish
        ));
    }
    if o.multistart > 0 {
        out.push(format!(
            "Multistart (not in SPOT): after the surrogate search, {} surrogate evaluations on candidates across the box and around the best evaluated points, then projected descents that reach faces and corners; the better point wins.",
            o.multistart
        ));
    }
    if m.escape > 0.0 {
        out.push(format!(
            "Escape (not in SPOT): when the best EI of a search falls below {} times the observed range of y, that basin is set aside and the next search looks outside it.",
            fmt_num(m.escape)
        ));
    }
    if m.exploit_last > 0 {
        let model = if m.exploit_jitter > 0.0 && m.kind == crate::plan::ModelKind::Gp {
            format!(
                "the predicted minimum of a GP fitted with noise variance {:e} of y's variance (the other fits: 1e-6), which interpolates the data,",
                m.exploit_jitter
            )
        } else {
            "the model's predicted minimum".into()
        };
        out.push(format!(
            "Exploitation (not in SPOT): the iterations with at most {} evaluations of the budget left propose {model} instead of the infill criterion.",
            m.exploit_last
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn docs_engine_md_lists_every_deviation() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/engine.md");
        let doc = std::fs::read_to_string(path).expect("docs/engine.md");
        for d in Deviation::ALL {
            let row = format!("| {} | {} | {} |", d.code(), d.title(), d.summary());
            assert!(doc.contains(&row), "docs/engine.md lacks the row\n{row}");
        }
        let codes: Vec<&str> = Deviation::ALL.iter().map(|d| d.code()).collect();
        let expected: Vec<String> = (1..=11).map(|i| format!("D{i}")).collect();
        assert_eq!(codes, expected);
        let mut listed = Deviation::LISTED.to_vec();
        listed.sort_by_key(|d| Deviation::ALL.iter().position(|a| a == d));
        assert_eq!(listed, Deviation::ALL);
    }
}
