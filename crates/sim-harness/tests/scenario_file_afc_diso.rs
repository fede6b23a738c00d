//! `scenarios/afc_diso.toml` describes the same stage as `nanoservo reproduce afc-diso`: its
//! numbers are the presets', and `run` gives the reproduction's base-loop margins, closed-loop
//! poles and (for the proposed scheme, Table 6 before the notches) the same simulated error.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use diso_plant::presets::afc_diso as preset;
use sim_harness::run::run_scenario;
use sim_harness::scenario_file::{parse_file, PlantKind};
use sim_harness::scenarios::afc_diso::{self, closed_loop};
use std::path::Path;

fn file() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/afc_diso.toml")
}

/// The file's data is the preset's (Tables 1-4a, 6, eqs. (4)/(6)) exactly: the decimal
/// literals are the same, so they parse to the same `f64`.
#[test]
fn afc_diso_toml_matches_the_paper_presets() {
    let (s, _) = parse_file(&file()).unwrap();
    assert_eq!(*s.sample_rate_hz.get_ref(), 1.0 / preset::TS);
    let acts = s.actuator.as_ref().unwrap().get_ref();
    let tables: [&[(f64, f64, f64)]; 2] =
        [&preset::LOWER_PIEZO_TABLE1, &preset::UPPER_PIEZO_TABLE2];
    let ctl = [
        (&preset::C_MLP_NUM, &preset::C_MLP_DEN),
        (&preset::C_MUP_NUM, &preset::C_MUP_DEN),
    ];
    let notches = [preset::LOWER_NOTCHES_TABLE3A, preset::UPPER_NOTCHES_TABLE4A];
    let afc: [&[(u32, f64)]; 2] = [&preset::TABLE6_LOWER, &preset::TABLE6_UPPER];
    for i in 0..2 {
        let p = acts[i].plant.get_ref();
        assert_eq!(p.kind, PlantKind::Modal);
        let modes: Vec<(f64, f64, f64)> = p
            .modes
            .as_ref()
            .unwrap()
            .iter()
            .map(|m| (m.f0_hz, m.alpha, m.zeta))
            .collect();
        assert_eq!(modes, tables[i].to_vec());
        let c = acts[i].controller.as_ref().unwrap().get_ref();
        assert_eq!(
            (c.num.as_slice(), c.den.as_slice()),
            (&ctl[i].0[..], &ctl[i].1[..])
        );
        let n: Vec<(f64, f64, f64)> = acts[i]
            .notch
            .iter()
            .map(|n| {
                let n = n.get_ref();
                (n.f0_hz.unwrap(), n.zeta_num.unwrap(), n.zeta_den.unwrap())
            })
            .collect();
        assert_eq!(n, notches[i].to_vec());
        let a = acts[i].afc.as_ref().unwrap().get_ref();
        let h: Vec<f64> = afc[i].iter().map(|&(h, _)| 10.0 * f64::from(h)).collect();
        assert_eq!(a.harmonics_hz, h);
    }
}

/// Same blocks, same analysis code: the base-loop margins, crossovers, max |S| (100-500 Hz) and
/// closed-loop max pole equal the reproduction's to rounding (1e-9 relative: the controller
/// realization is built from the same `Iir` sections, only the storage capacity differs).
#[test]
fn run_afc_diso_toml_reproduces_the_base_loop_of_reproduce_afc_diso() {
    let path = file();
    let (s, src) = parse_file(&path).unwrap();
    let mut s0 = s.clone();
    s0.duration_s = 0.0;
    let ours = run_scenario(&s0, "afc_diso.toml", &src).unwrap().report;
    let theirs = afc_diso::reproduce_base().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let b = &ours.base_loop;
    assert!(close(b.gain_margin_db, theirs.gain_margin_db), "{b:?}");
    assert!(close(b.phase_margin_deg, theirs.phase_margin_deg), "{b:?}");
    assert!(close(
        b.gain_crossover_hz.unwrap(),
        theirs.gain_crossover_hz.unwrap()
    ));
    assert!(close(
        b.phase_crossover_hz.unwrap(),
        theirs.phase_crossover_hz.unwrap()
    ));
    assert!(close(
        b.max_sensitivity_db,
        theirs.max_sensitivity_db_100_500hz
    ));
    assert!(close(
        b.closed_loop_max_pole_magnitude,
        theirs.closed_loop_max_pole_magnitude
    ));
    assert!(b.stable);
    // the proposed scheme (Table 6 before the notches): same closed-loop eigenvalues
    let ctl = closed_loop::controller(closed_loop::Scheme::Proposed).unwrap();
    let pole = closed_loop::closed_loop_max_pole(&ctl, 0.0).unwrap();
    let a = ours.afc_loop.as_ref().unwrap();
    assert!(
        close(a.closed_loop_max_pole_magnitude, pole),
        "{} vs {pole}",
        a.closed_loop_max_pole_magnitude
    );
}

/// The 60 s square-wave run of the file and the reproduction's proposed-scheme run (its own
/// `DisoController`) give the same error trace to 1e-9 µm (both are exact ZOH modal plants and
/// the same run-time blocks; `period_samples = 200` gives the
/// same exactly periodic oscillators as `AfcChannel::from_period`), hence the same harmonic residuals.
#[test]
fn run_afc_diso_toml_simulates_the_proposed_scheme_like_the_reproduction() {
    let path = file();
    let (s, src) = parse_file(&path).unwrap();
    let out = run_scenario(&s, "afc_diso.toml", &src).unwrap();
    let ours = out.trace.unwrap();
    let ctl = closed_loop::controller(closed_loop::Scheme::Proposed).unwrap();
    let (theirs, _) = closed_loop::run_square_wave(ctl).unwrap();
    assert_eq!(ours.len(), theirs.len());
    let d = ours.e[0]
        .iter()
        .zip(&theirs.e[0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-9, "max |e_ours - e_reproduction| = {d} µm");
}
