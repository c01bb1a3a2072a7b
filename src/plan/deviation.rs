//! The deliberate deviations from R's SPOT a plan relies on, one sentence each, listed in the
//! plan and in every report.

use super::Plan;
use crate::numfmt::fmt_num;

/// One sentence for each deliberate deviation from R's SPOT this plan relies on.
pub fn deviations(plan: &Plan) -> Vec<String> {
    let c = &plan.control;
    let discrete = plan
        .dimensions
        .iter()
        .any(|d| d.var_type != crate::plan::VarType::Numeric);
    let mut out = Vec::new();
    out.push(if c.noise {
        format!(
            "Seeds (D2): SPOT's seedFun defaults to NA (unseeded) and counts repetitions after transformFun, so a re-proposed transformed point restarts at seedFun; spotlang uses seed_fun = {} and gives the r-th evaluation of a configuration seed seed_fun + r - 1, counted in the tuning scale.",
            c.seed_fun
        )
    } else {
        format!(
            "Seeds (D2): SPOT does not seed a noise-free objective; spotlang evaluates every configuration with seed_fun = {}.",
            c.seed_fun
        )
    });
    if discrete {
        out.push("Rounding (D3): SPOT tests proposals for duplicates before rounding integer and factor coordinates; spotlang rounds (half to even) first, then tests.".into());
        out.push("Surrogate search (D4): SPOT searches integer and factor dimensions over [lower, upper], giving edge levels half the mass; spotlang widens those bounds by 0.5 on each side, then rounds and clamps the candidate.".into());
    }
    out.push(format!(
        "Failures (D5): SPOT stops on a failed evaluation unless imputation is configured; spotlang journals it as failed and imputes {}(y_ok) + {} sd(y_ok) for the model, recomputed every iteration.",
        match c.imputation.method {
            crate::plan::ImputeMethod::Max => "max",
            crate::plan::ImputeMethod::Mean => "mean",
        },
        fmt_num(c.imputation.penalty)
    ));
    if let Some(t) = c.max_time {
        out.push(format!(
            "Time limit (D6): max_time = {} minutes is measured from the start of the sequential phase and checked between iterations, as in SPOT.",
            fmt_num(t)
        ));
    }
    out.push("Results (D7): SPOT reports the best single evaluation; spotlang reports it and the best configuration by mean over its replicates (n, mean, sd), and validates the latter.".into());
    if let Some(v) = &plan.validation {
        out.push(format!(
            "Validation seeds (D8): replicate i of the tuned and of the default configuration both use seed {} + i (common random numbers), above every tuning seed.",
            v.seed_start
        ));
    }
    if c.model.target == crate::plan::Target::Ei {
        out.push("Expected improvement (D11): SPOT's closed form loses every digit where the model expects no improvement (z < -8) and is clamped to 0 further out; spotlang computes -log10(EI) in log space below z = -5, SPOT's values above.".into());
    }
    if !c.noise {
        out.push("Duplicates (D9): SPOT replaces a duplicate proposal by one uniform random point without testing it again; spotlang redraws (up to 100 times) until the point is new.".into());
    }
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
        if m.target != crate::plan::Target::Y {
            out.push("Infill criterion: expected improvement; SPOT's default target is the predicted mean y.".into());
        }
        if o.kind == crate::plan::OptimizerKind::De {
            out.push(format!(
                "Surrogate search: Differential Evolution with {} surrogate evaluations; SPOT's default is one LHD of 100 points.",
                o.fun_evals
            ));
        }
        if !c.noise && m.use_lambda && m.log10_lambda != (-6.0, 0.0) {
            out.push(format!(
                "Nugget: log10 lambda searched in [{}, {}], a tiny nugget that keeps the correlation matrix conditioned without smoothing noise-free data; SPOT searches [-6, 0].",
                fmt_num(m.log10_lambda.0),
                fmt_num(m.log10_lambda.1)
            ));
        }
        if c.noise && !m.reinterpolate {
            out.push("Re-interpolation: off, EI uses the noisy model as fitted; SPOT's default re-interpolates.".into());
        }
    }
    if o.polish > 0 {
        out.push(format!(
            "Polish (not in SPOT): the surrogate search's best point is refined by a Nelder-Mead simplex of {} surrogate evaluations.",
            o.polish
        ));
    }
    if m.escape > 0.0 {
        out.push(format!(
            "Escape (not in SPOT): when the best EI of a search falls below {} times the observed range of y, that basin is set aside and the next search looks outside it.",
            fmt_num(m.escape)
        ));
    }
    if m.exploit_last > 0 {
        out.push(format!(
            "Exploitation (not in SPOT): the iterations with at most {} evaluations of the budget left propose the model's predicted minimum instead of the infill criterion.",
            m.exploit_last
        ));
    }
}
