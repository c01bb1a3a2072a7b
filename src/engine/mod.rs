//! The SPOT loop over a plan: design, evaluate, fit, infill, repeat (issue 3).
