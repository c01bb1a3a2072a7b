//! Optimizers on the surrogate and in the likelihood fit: Differential Evolution (issue 3).
