//! The AFC-DISO constants of `diso_plant::presets::afc_diso` and afc-core's test data are
//! generated from `scenarios/afc_diso.toml` (`papers::sourcegen::afc_diso`): the
//! checked-in files must be what the generator writes now.
//! `cargo run -p papers --bin sourcegen` rewrites them.

use papers::afc_diso::setup::Setup;
use papers::sourcegen::{self, afc_diso};

#[test]
fn generated_afc_diso_files_are_up_to_date() {
    for (path, text) in afc_diso::generated_files().unwrap() {
        assert!(text.starts_with(sourcegen::HEADER), "{path}");
        sourcegen::check(path, &text).unwrap();
    }
}

/// The generated constants are the file's numbers (the library crates compile them in, so
/// this also checks the checked-in copy against the parsed file, not only against the
/// generator's text).
#[test]
fn generated_presets_equal_the_parsed_file() {
    use diso_plant::presets::afc_diso as p;
    let s = Setup::load(&[]).unwrap();
    assert_eq!(p::TS, s.ts);
    assert_eq!(1.0 / p::TS, s.fs_hz);
    assert_eq!(p::REFERENCE_HZ, s.reference_hz);
    assert_eq!(p::REFERENCE_AMPLITUDE_UM, s.reference_amplitude_um);
    assert_eq!(p::DURATION_S, s.scenario.duration_s);
    assert_eq!(p::LOWER_PIEZO_TABLE1.to_vec(), s.lower.modes);
    assert_eq!(p::UPPER_PIEZO_TABLE2.to_vec(), s.upper.modes);
    assert_eq!(p::LOWER_NOTCHES_TABLE3A.to_vec(), s.lower.notch_specs);
    assert_eq!(p::UPPER_NOTCHES_TABLE4A.to_vec(), s.upper.notch_specs);
    assert_eq!(
        (p::C_MLP_NUM.to_vec(), p::C_MLP_DEN.to_vec()),
        (
            s.lower.controller_num.clone(),
            s.lower.controller_den.clone()
        )
    );
    assert_eq!(
        (p::C_MUP_NUM.to_vec(), p::C_MUP_DEN.to_vec()),
        (
            s.upper.controller_num.clone(),
            s.upper.controller_den.clone()
        )
    );
    let lb = s.lower_bank().unwrap();
    let ub = s.upper_bank().unwrap();
    assert_eq!(Some(p::TABLE5.to_vec()), s.shared_bank.pairs());
    assert_eq!(Some(p::LAMBDA_TABLE5), s.shared_bank.common_lambda());
    assert_eq!(Some(p::TABLE6_LOWER.to_vec()), lb.pairs());
    assert_eq!(Some(p::LAMBDA_TABLE6_LOWER), lb.common_lambda());
    assert_eq!(Some(p::TABLE6_UPPER.to_vec()), ub.pairs());
    assert_eq!(Some(p::LAMBDA_TABLE6_UPPER), ub.common_lambda());
    // the harmonic numbers are the file's Hz over the reference frequency
    let hz: Vec<f64> = s
        .scenario
        .afc
        .as_ref()
        .unwrap()
        .get_ref()
        .harmonics_hz
        .clone();
    let from_consts: Vec<f64> = p::TABLE5
        .iter()
        .map(|&(h, _)| f64::from(h) * p::REFERENCE_HZ)
        .collect();
    assert_eq!(hz, from_consts);
}

/// A harmonic that is not a multiple of the reference frequency cannot be written as a
/// harmonic number: the generator's input check rejects it.
#[test]
fn non_integer_harmonic_is_rejected() {
    use papers::afc_diso::setup::harmonic_number;
    assert_eq!(harmonic_number(210.0, 10.0), Ok(21));
    assert!(harmonic_number(215.0, 10.0).is_err());
    assert!(harmonic_number(0.0, 10.0).is_err());
    let err = Setup::load(&[(
        "afc.harmonics_hz".to_string(),
        toml::Value::Array(
            [
                15.0, 30.0, 50.0, 70.0, 90.0, 110.0, 130.0, 150.0, 170.0, 190.0, 210.0,
            ]
            .map(toml::Value::from)
            .to_vec(),
        ),
    )])
    .unwrap_err();
    assert!(err.to_string().contains("not a multiple"), "{err}");
}
