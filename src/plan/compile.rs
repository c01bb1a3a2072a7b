//! From a checked spec to a [`super::Plan`] (issue 2).
