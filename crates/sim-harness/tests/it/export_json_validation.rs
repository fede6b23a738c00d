//! Issue 14 §4: the exported JSON is read back only through the run-time blocks' validating
//! constructors, and every number in it is one the tick reads.
//!
//! The run-time AFC channel holds its tick constants `λ cos θ` and `λ sin θ` (issue 13 §1: the
//! run-time struct holds exactly what the tick reads), so the JSON has no derived field: the
//! phase `θ` *is* the angle of the pair, and editing the pair is editing `θ`. The tests edit
//! θ that way (a rotation of the pair by 90°) and check the loaded controller changes its
//! output; and they feed each constraint the constructors enforce (command limit `min > max`,
//! `a0 = 0`, a harmonic at Nyquist, leakage outside `[0, 1)`, a zero step) and check it is
//! refused with a message naming the field.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use sim_harness::export::{render, Convention, Exported, Format};
use sim_harness::run::design;
use sim_harness::scenario_file::parse_file;
use std::path::Path;

/// The AFC-DISO scenario's export as a JSON value (two actuators, banks with channels,
/// command limits).
fn exported_json() -> serde_json::Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/afc_diso.toml");
    let (s, src) = parse_file(&p).unwrap();
    let e = Exported::from_design(&design(&s, "afc_diso.toml", &src).unwrap());
    serde_json::from_str(&render(&e, "afc-diso", Format::Json, Convention::Papers).unwrap())
        .unwrap()
}

/// The first actuator's bank driven by a 5 µm error at its first channel's harmonic for two
/// periods (learning on): the bank outputs, bit patterns.
fn bank_output(e: &Exported) -> Vec<u64> {
    let bank = &e.actuators[0].afc;
    let m = f64::from(bank.period());
    let h = f64::from(bank.harmonics().next().unwrap());
    let mut state = afc_core::afc::AfcBankState::new();
    (0..2 * bank.period())
        .map(|k| {
            let err = 5.0 * (2.0 * std::f64::consts::PI * h * f64::from(k) / m).sin();
            bank.process(&mut state, err).to_bits()
        })
        .collect()
}

#[test]
fn a_json_edit_of_the_afc_phase_changes_the_output() {
    let v = exported_json();
    let original: Exported = serde_json::from_value(v.clone()).unwrap();
    let mut edited = v;
    let ch = &mut edited["actuators"][0]["afc"]["channels"][0];
    let (c, s) = (
        ch["lambda_cos_theta"].as_f64().unwrap(),
        ch["lambda_sin_theta"].as_f64().unwrap(),
    );
    // θ → θ + 90°: (λ cos θ, λ sin θ) → (−λ sin θ, λ cos θ), λ unchanged
    ch["lambda_cos_theta"] = (-s).into();
    ch["lambda_sin_theta"] = c.into();
    let edited: Exported = serde_json::from_value(edited).unwrap();
    let (a, b) = (bank_output(&original), bank_output(&edited));
    assert_eq!(a.len(), b.len());
    let changed = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    // every tick after the first learns with the rotated phase
    assert!(
        changed >= a.len() - 1,
        "{changed} of {} ticks changed",
        a.len()
    );
    // and the unedited JSON loads to the same bits
    let again: Exported = serde_json::from_value(exported_json()).unwrap();
    assert_eq!(bank_output(&again), a);
}

/// `edit` applied to the export must be refused with a message containing every `words`.
fn refused(edit: impl FnOnce(&mut serde_json::Value), words: &[&str]) {
    let mut v = exported_json();
    edit(&mut v);
    let e = serde_json::from_value::<Exported>(v)
        .unwrap_err()
        .to_string();
    for w in words {
        assert!(e.contains(w), "{e:?} lacks {w:?}");
    }
}

#[test]
fn exported_json_is_read_back_through_the_validating_constructors() {
    refused(
        |v| v["actuators"][0]["command_limit"]["min"] = 2000.0.into(),
        &["min", "max"],
    );
    refused(
        |v| v["actuators"][0]["notches"][0]["a"][0] = 0.0.into(),
        &["a0", "zero"],
    );
    refused(
        |v| v["actuators"][0]["afc"]["channels"][0]["harmonic"] = 100.into(),
        &["harmonic", "100"],
    );
    refused(
        |v| v["actuators"][1]["afc"]["channels"][0]["leakage"] = 1.5.into(),
        &["leakage"],
    );
    refused(
        |v| {
            let ch = &mut v["shared_afc"];
            ch["period"] = 200.into();
            ch["channels"] = serde_json::json!([{
                "harmonic": 1, "lambda_cos_theta": 0.0, "lambda_sin_theta": 0.0,
                "leakage": 0.0, "max_amplitude": null
            }]);
        },
        &["step"],
    );
}
