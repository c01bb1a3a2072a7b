//! The crate's public surface links and the shared types behave.

use spotlang::transform::Transform;

#[test]
fn transform_names_are_public() {
    assert_eq!(
        Transform::parse("trans_1minus10pow"),
        Some(Transform::OneMinusPow10)
    );
}
