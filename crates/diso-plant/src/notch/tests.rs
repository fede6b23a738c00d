use super::*;
use crate::presets::afc_diso::{
    LOWER_NOTCHES_TABLE3A, LOWER_NOTCHES_TABLE3B as TABLE3B, TS, UPPER_NOTCHES_TABLE4A,
    UPPER_NOTCHES_TABLE4B as TABLE4B,
};

const TOL: f64 = 0.005;

fn coefficients(f0: f64, zn: f64, zd: f64) -> [f64; 5] {
    let n = matched_notch(1.0 / TS, f0, zn, zd).unwrap();
    let (b, a) = (n.b(), n.a());
    [b[0], b[1], b[2], a[1], a[2]]
}

#[test]
fn table3b_lower_notch_coefficients_match_paper() {
    for (i, (&(f0, zn, zd), paper)) in LOWER_NOTCHES_TABLE3A.iter().zip(&TABLE3B).enumerate() {
        let c = coefficients(f0, zn, zd);
        for (j, (&got, &want)) in c.iter().zip(paper).enumerate() {
            assert!(
                (got - want).abs() < TOL,
                "N_lp{} coefficient {j}: {got} vs paper {want}",
                i + 1
            );
        }
    }
}

/// All of Table 4b within 0.005, except the known outlier: N_up2 `n_a` is printed 0.600 but
/// the matched-z rule with unit DC gain gives 0.596. We assert 0.596 (±0.005) and also that
/// the computed value is *not* within 0.003 of the printed 0.600, so the claim of
/// `papers/README.md` is itself tested.
#[test]
fn table4b_upper_notch_coefficients_match_paper() {
    for (i, (&(f0, zn, zd), paper)) in UPPER_NOTCHES_TABLE4A.iter().zip(&TABLE4B).enumerate() {
        let c = coefficients(f0, zn, zd);
        for (j, (&got, &want)) in c.iter().zip(paper).enumerate() {
            if (i, j) == (1, 0) {
                assert!(
                    (got - 0.596).abs() < TOL,
                    "N_up2 n_a = {got}, expected 0.596"
                );
                assert!(
                    (got - 0.600).abs() >= 0.003,
                    "N_up2 n_a = {got} is within 0.003 of the printed 0.600"
                );
                continue;
            }
            assert!(
                (got - want).abs() < TOL,
                "N_up{} coefficient {j}: {got} vs paper {want}",
                i + 1
            );
        }
    }
}

#[test]
fn notch_has_unit_dc_gain_and_deep_notch_at_f0() {
    use afc_core::FrequencyResponse;
    let n = matched_notch(2000.0, 225.0, 0.005, 0.5).unwrap();
    assert!((n.freq_response(0.0).re - 1.0).abs() < 1e-14);
    let at_f0 = n.freq_response_hz(225.0, 2000.0).norm();
    assert!(at_f0 < 0.02, "|N(f0)| = {at_f0}");
}

#[test]
fn notch_rejects_f0_at_or_above_nyquist() {
    assert_eq!(
        matched_notch(2000.0, 1000.0, 0.02, 0.5),
        Err(PlantError::AboveNyquist {
            freq_hz: 1000.0,
            nyquist_hz: 1000.0
        })
    );
    assert!(matches!(
        matched_notch(2000.0, 1500.0, 0.02, 0.5),
        Err(PlantError::AboveNyquist { .. })
    ));
}

#[test]
fn notch_rejects_non_positive_damping() {
    assert_eq!(
        matched_notch(2000.0, 100.0, 0.0, 0.5),
        Err(PlantError::NonPositiveDamping {
            index: 0,
            zeta: 0.0
        })
    );
    assert_eq!(
        matched_notch(2000.0, 100.0, 0.02, -0.5),
        Err(PlantError::NonPositiveDamping {
            index: 1,
            zeta: -0.5
        })
    );
}

#[test]
fn notch_rejects_non_finite_and_non_positive_rates() {
    assert!(matches!(
        matched_notch(2000.0, f64::NAN, 0.02, 0.5),
        Err(PlantError::NonFinite { what: "f0_hz", .. })
    ));
    assert!(matches!(
        matched_notch(f64::INFINITY, 100.0, 0.02, 0.5),
        Err(PlantError::NonFinite { what: "fs_hz", .. })
    ));
    assert!(matches!(
        matched_notch(0.0, 100.0, 0.02, 0.5),
        Err(PlantError::NonPositiveFrequency { .. })
    ));
    assert!(matches!(
        matched_notch(2000.0, -5.0, 0.02, 0.5),
        Err(PlantError::NonPositiveFrequency { .. })
    ));
}

#[test]
fn overdamped_notch_denominator_still_works() {
    let n = matched_notch(2000.0, 100.0, 0.1, 1.5).unwrap();
    use afc_core::FrequencyResponse;
    assert!((n.freq_response(0.0).re - 1.0).abs() < 1e-14);
}
