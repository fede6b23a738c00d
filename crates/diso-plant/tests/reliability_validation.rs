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
