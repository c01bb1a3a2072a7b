//! Surrogate models: Kriging with nugget, prediction, expected improvement (issue 3).
