//! The unscaled tet scaled Jacobian (for optimisation loops) agrees with Verdict's.

use hmorph_topo::quality::{tet_scaled_jacobian, tet_scaled_jacobian_unscaled};
use hmorph_topo::DVec3;
use proptest::prelude::*;

fn point() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// At any scale from 1e-6 to 1e6, inverted or not.
    #[test]
    fn agrees_with_verdict(a in point(), b in point(), c in point(), d in point(), e in -6i32..=6) {
        let s = 10f64.powi(e);
        let p = [a * s, b * s, c * s, d * s];
        let v = tet_scaled_jacobian(&p);
        let u = tet_scaled_jacobian_unscaled(&p);
        prop_assert!((u - v).abs() <= 1e-12, "{u} vs {v}");
    }
}

#[test]
fn known_values() {
    let right = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    assert!((tet_scaled_jacobian_unscaled(&right) - std::f64::consts::SQRT_2 / 2.0).abs() < 1e-15);
    let mirrored = [DVec3::ZERO, DVec3::Y, DVec3::X, DVec3::Z];
    assert!((tet_scaled_jacobian_unscaled(&mirrored) + std::f64::consts::SQRT_2 / 2.0).abs() < 1e-15);
    let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
    assert_eq!(tet_scaled_jacobian_unscaled(&flat), 0.0);
    let collapsed = [DVec3::ZERO, DVec3::ZERO, DVec3::X, DVec3::X];
    assert_eq!(tet_scaled_jacobian_unscaled(&collapsed), 0.0);
}
