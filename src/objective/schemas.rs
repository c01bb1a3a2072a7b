//! What each built-in objective accepts: names, kinds, natural domains, defaults, levels.
//!
//! PLACEHOLDER: filled in with the spec front end (issue 2). Kept apart from the
//! implementations so the checker never needs to construct an objective.

use super::Schema;

pub fn schema(name: &str) -> Option<Schema> {
    let _ = name;
    None
}
