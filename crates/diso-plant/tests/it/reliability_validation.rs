//! Item 1 of the reliability issue, `diso-plant` rows of the construction-time validation table
//! (`docs/validation.md`): one test per row, named after the row; each checks the typed error
//! variant and that its `Display` names the value and the rule.
#![allow(clippy::unwrap_used)]

use diso_plant::notch::matched_notch;
use diso_plant::{DiscreteTf, ModalSum, ModalZohPlant, Mode, PlantError, Tf};

macro_rules! rejects {
    ($call:expr, $pat:pat, [$($s:expr),* $(,)?]) => {{
        let e = match $call {
            Ok(_) => panic!("accepted: {}", stringify!($call)),
            Err(e) => e,
        };
        assert!(matches!(e, $pat), "{e:?}");
        let msg = e.to_string();
        $( assert!(msg.contains($s), "{msg:?} lacks {:?}", $s); )*
        println!("{msg}");
    }};
}

#[test]
fn matched_notch_rejects_non_finite() {
    rejects!(
        matched_notch(2000.0, f64::NAN, 0.02, 0.4),
        PlantError::NonFinite { what: "f0_hz", .. },
        ["f0_hz", "not finite"]
    );
}

#[test]
fn matched_notch_rejects_non_positive_sample_rate() {
    rejects!(
        matched_notch(0.0, 100.0, 0.02, 0.4),
        PlantError::NonPositiveFrequency { .. },
        ["fs_hz", "0"]
    );
}

#[test]
fn matched_notch_rejects_frequency_at_or_above_nyquist() {
    rejects!(
        matched_notch(2000.0, 1000.0, 0.02, 0.4),
        PlantError::AboveNyquist { .. },
        ["1000", "Nyquist"]
    );
}

#[test]
fn matched_notch_rejects_zeta_not_positive() {
    rejects!(
        matched_notch(2000.0, 100.0, 0.02, 0.0),
        PlantError::NonPositiveDamping { index: 1, .. },
        ["zeta[1] = 0", "> 0"]
    );
}

#[test]
fn modal_sum_new_rejects_empty() {
    rejects!(
        ModalSum::new(vec![]),
        PlantError::EmptyModel { what: "ModalSum" },
        ["ModalSum"]
    );
}

#[test]
fn modal_sum_new_rejects_zeta_not_positive() {
    rejects!(
        ModalSum::new(vec![
            Mode::new(1.0, 0.01, 100.0),
            Mode::new(1.0, -0.01, 200.0)
        ]),
        PlantError::NonPositiveDamping { index: 1, .. },
        ["zeta[1] = -0.01", "> 0"]
    );
}

#[test]
fn modal_sum_new_rejects_non_positive_frequency() {
    rejects!(
        ModalSum::new(vec![Mode::new(1.0, 0.01, -100.0)]),
        PlantError::NonPositiveFrequency { .. },
        ["omega", "-100"]
    );
}

#[test]
fn modal_sum_new_rejects_non_finite() {
    rejects!(
        ModalSum::new(vec![Mode::new(f64::INFINITY, 0.01, 100.0)]),
        PlantError::NonFinite { what: "alpha", .. },
        ["alpha", "not finite"]
    );
}

#[test]
fn modal_sum_mass_loaded_rejects_negative_ratio() {
    let g = ModalSum::new(vec![Mode::new(1.0, 0.01, 100.0)]).unwrap();
    rejects!(
        g.mass_loaded(-0.1),
        PlantError::NegativeMassRatio { .. },
        ["-0.1"]
    );
}

#[test]
fn tf_new_rejects_improper() {
    rejects!(
        Tf::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0]),
        PlantError::ImproperTransferFunction { .. },
        ["2", "1"]
    );
}

#[test]
fn tf_new_rejects_zero_denominator() {
    rejects!(
        Tf::new(vec![1.0], vec![0.0]),
        PlantError::ZeroDenominator,
        ["denominator"]
    );
}

#[test]
fn discrete_tf_new_rejects_non_positive_sample_time() {
    rejects!(
        DiscreteTf::new(vec![1.0], vec![1.0, -0.5], 0.0),
        PlantError::NonPositiveSampleTime { .. },
        ["0"]
    );
}

#[test]
fn discrete_tf_check_stable_rejects_pole_on_or_outside_unit_circle() {
    let h = DiscreteTf::new(vec![1.0], vec![1.0, -1.0], 5e-4).unwrap();
    rejects!(
        h.check_stable(),
        PlantError::UnstableDiscretePole { .. },
        ["1"]
    );
    let h = DiscreteTf::new(vec![1.0], vec![1.0, -1.2], 5e-4).unwrap();
    rejects!(
        h.check_stable(),
        PlantError::UnstableDiscretePole { .. },
        ["1.2"]
    );
}

#[test]
fn modal_zoh_plant_new_rejects_non_positive_sample_time() {
    let g = ModalSum::new(vec![Mode::new(1.0, 0.01, 100.0)]).unwrap();
    rejects!(
        ModalZohPlant::<f64>::new(&g, -5e-4),
        PlantError::NonPositiveSampleTime { .. },
        ["-0.0005"]
    );
}

#[test]
fn c2d_zoh_rejects_non_positive_sample_time() {
    let g = ModalSum::new(vec![Mode::new(1.0, 0.01, 100.0)]).unwrap();
    rejects!(
        g.c2d_zoh(0.0),
        PlantError::NonPositiveSampleTime { .. },
        ["0"]
    );
}

/// Found by the `design_notch` fuzz target: `ζ·ω·T` below `f64` resolution rounds the
/// section's poles onto `|z| = 1` although the ZPK poles passed the check.
#[test]
fn matched_notch_rejects_poles_rounded_onto_unit_circle() {
    rejects!(
        matched_notch(
            3.256019741878845,
            1.398064122440238e-76,
            2.5789346702567697e-57,
            2.66183156227965e-310
        ),
        PlantError::UnstableDiscretePole { .. },
        ["1"]
    );
}

// ---- diso_plant::iir (the host-side realization of an afc_core::Iir)

use afc_core::FilterError;
use diso_plant::iir::{realize, IirDesign, MAX_ORDER};

#[test]
fn iir_design_rejects_empty_numerator() {
    rejects!(
        IirDesign::new(&[], &[1.0]),
        FilterError::EmptyNumerator,
        ["numerator", "empty"]
    );
}

#[test]
fn iir_design_rejects_empty_denominator() {
    rejects!(
        IirDesign::new(&[1.0], &[]),
        FilterError::EmptyDenominator,
        ["denominator", "empty"]
    );
}

#[test]
fn iir_design_rejects_non_finite_coefficient() {
    rejects!(
        IirDesign::new(&[1.0], &[1.0, f64::NAN]),
        FilterError::NonFinite {
            what: "den",
            index: 1
        },
        ["den[1]", "not finite"]
    );
}

#[test]
fn iir_design_rejects_zero_leading_denominator() {
    rejects!(
        IirDesign::new(&[1.0], &[0.0, 1.0]),
        FilterError::ZeroLeadingDenominator,
        ["a0"]
    );
}

#[test]
fn iir_design_rejects_order_above_max_order() {
    let mut den = vec![0.0; MAX_ORDER + 2];
    den[0] = 1.0;
    den[MAX_ORDER + 1] = 0.5;
    rejects!(
        IirDesign::new(&[1.0], &den),
        FilterError::OrderTooHigh {
            order: 33,
            capacity: 32
        },
        ["order 33", "capacity N = 32"]
    );
}

#[test]
fn iir_realize_rejects_more_sections_than_capacity() {
    rejects!(
        realize::<f64, 1>(&[1.0], &[1.0, -0.5, 0.1, 0.01]),
        FilterError::TooManySections {
            sections: 2,
            capacity: 1
        },
        ["2 sections", "capacity N = 1"]
    );
}

#[test]
fn iir_realize_rejects_coefficient_not_representable_in_f32() {
    rejects!(
        realize::<f32, 2>(&[1e300], &[1.0]),
        FilterError::NotRepresentable { .. },
        ["10000000000", "not representable"]
    );
}

// ---- diso_plant::afc (channel constants from λ, θ and frequencies)

use afc_core::AfcError;
use diso_plant::afc::{channel, learning, period_of};

#[test]
fn afc_learning_rejects_non_positive_lambda() {
    rejects!(
        learning(0.0, 0.0),
        AfcError::NonPositiveStepSize { .. },
        ["λ = 0", "> 0"]
    );
}

#[test]
fn afc_learning_rejects_non_finite_theta() {
    rejects!(
        learning(2.5e-3, f64::NAN),
        AfcError::NonFinite {
            what: "theta_rad",
            ..
        },
        ["theta_rad", "not finite"]
    );
}

#[test]
fn afc_channel_rejects_harmonic_at_or_above_nyquist() {
    rejects!(
        channel(100, 200, 2.5e-3, 0.0),
        AfcError::HarmonicOutOfRange {
            harmonic: 100,
            period_samples: 200
        },
        ["100", "200"]
    );
}

#[test]
fn afc_period_of_rejects_frequency_at_nyquist() {
    rejects!(
        period_of(&[1000.0], 2000.0),
        AfcError::FrequencyOutOfRange { .. },
        ["1000 Hz", "(0, fs/2)"]
    );
}

#[test]
fn afc_period_of_rejects_non_positive_sample_rate() {
    rejects!(
        period_of(&[10.0], -2000.0),
        AfcError::NonPositiveSampleRate { .. },
        ["-2000", "> 0"]
    );
}

#[test]
fn afc_period_of_rejects_frequencies_without_a_common_period() {
    rejects!(
        period_of(&[2f64.sqrt(), 3f64.sqrt()], 2000.0),
        AfcError::NoCommonPeriod { .. },
        ["1.732", "whole harmonic"]
    );
}
