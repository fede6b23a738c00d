//! `scenarios/afc_diso.toml` drives `nanoservo reproduce afc-diso`: the reproduction reads its
//! whole setup from the file (`Setup`), `nanoservo run` of the file gives the reproduction's
//! base-loop margins, closed-loop poles and, for each scheme the file describes
//! (`afc_scheme = "none" | "shared" | "per_actuator"`), the same simulated error; and an
//! override of the file changes the reproduction.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use papers::afc_diso::closed_loop::{self, Scheme, PERIOD, R_AMPLITUDE_UM};
use papers::afc_diso::setup::Setup;
use papers::afc_diso::{self, TS};
use papers::paper_files;
use sim_harness::run::{self, run_scenario, FloatType};
use sim_harness::scenario_file::{parse_file, AfcScheme};
use std::path::Path;

fn file() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/afc_diso.toml")
}

fn ov(path: &str, v: impl Into<toml::Value>) -> (String, toml::Value) {
    (path.to_string(), v.into())
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

/// The file as written runs the proposed scheme (`afc_scheme = "per_actuator"`), and the
/// reproduction's setup is the file's: sample time, run length, reference, harmonics, strokes.
#[test]
fn the_file_runs_the_proposed_scheme_and_is_the_reproductions_setup() {
    let (s, _) = parse_file(&file()).unwrap();
    assert_eq!(
        s.afc_scheme.as_ref().map(|x| *x.get_ref()),
        Some(AfcScheme::PerActuator)
    );
    let setup = Setup::paper().unwrap();
    assert_eq!(setup.ts, TS);
    assert_eq!(setup.period, PERIOD);
    assert_eq!(setup.n_ticks, closed_loop::N_TICKS);
    assert_eq!(setup.harmonics_hz, closed_loop::HARMONICS_HZ.to_vec());
    assert_eq!(setup.evaluate_ticks, 2000);
    assert_eq!(setup.reference.len(), setup.n_ticks);
    for (k, &r) in setup.reference.iter().enumerate() {
        assert_eq!(r, closed_loop::square_wave(k), "tick {k}");
    }
    assert_eq!(setup.reference_amplitude_um, R_AMPLITUDE_UM);
    assert_eq!(
        (setup.lower.stroke_um, setup.upper.stroke_um),
        (
            Some(diso_plant::presets::afc_diso::LOWER_STROKE_UM),
            Some(diso_plant::presets::afc_diso::UPPER_STROKE_UM)
        )
    );
    // every bank of the file is designed (the reproduction loads it with afc_scheme = "all")
    assert_eq!(setup.design.shared_afc.len(), 11);
    assert_eq!(setup.design.actuators[0].afc.len(), 6);
    assert_eq!(setup.design.actuators[1].afc.len(), 5);
}

/// `afc_scheme` selects the banks `run` designs; a scheme whose banks the file lacks is an
/// error located at the key.
#[test]
fn afc_scheme_selects_the_banks() {
    let banks = |scheme: &str| {
        let (s, src) = paper_files::load("afc_diso.toml", &[ov("afc_scheme", scheme)]).unwrap();
        let d = run::design(&s, "afc_diso.toml", &src).unwrap();
        (
            d.shared_afc.len(),
            d.actuators.iter().map(|a| a.afc.len()).collect::<Vec<_>>(),
        )
    };
    assert_eq!(banks("all"), (11, vec![6, 5]));
    assert_eq!(banks("shared"), (11, vec![0, 0]));
    assert_eq!(banks("per_actuator"), (0, vec![6, 5]));
    assert_eq!(banks("none"), (0, vec![0, 0]));
    let src = std::fs::read_to_string(file()).unwrap();
    let no_shared = &src[..src.find("\n[afc]").unwrap()];
    let s = sim_harness::scenario_file::parse(
        &no_shared.replace("afc_scheme = \"per_actuator\"", "afc_scheme = \"shared\""),
        "x.toml",
        Path::new("."),
    )
    .unwrap();
    let e = run::design(&s, "x.toml", no_shared).unwrap_err();
    assert!(e.message.contains("needs a shared [afc]"), "{e}");
    assert!(e.at.is_some());
    assert!(paper_files::load("afc_diso.toml", &[ov("afc_scheme", "both")]).is_err());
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
    let ours = run_scenario(&s0, "afc_diso.toml", &src, FloatType::F64)
        .unwrap()
        .report;
    let theirs = afc_diso::reproduce_base().unwrap();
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
    let ctl = closed_loop::controller(Scheme::Proposed).unwrap();
    let pole = Setup::paper()
        .unwrap()
        .closed_loop_max_pole(&ctl, 0.0)
        .unwrap();
    let a = ours.afc_loop.as_ref().unwrap();
    assert!(
        close(a.closed_loop_max_pole_magnitude, pole),
        "{} vs {pole}",
        a.closed_loop_max_pole_magnitude
    );
}

/// For each scheme `run` describes, the 60 s square-wave run of the file with that
/// `afc_scheme` and the reproduction's run of the scheme (its own `DisoController`) give the
/// same error trace to 1e-9 µm (both are exact ZOH modal plants and the same run-time blocks;
/// `period_samples = 200` gives the same exactly periodic oscillators as
/// `AfcChannel::from_period`), hence the same harmonic residuals; and the same closed-loop
/// eigenvalues with the banks' LTI equivalents.
#[test]
fn run_afc_diso_toml_simulates_every_scheme_like_the_reproduction() {
    let setup = Setup::paper().unwrap();
    for scheme in [Scheme::None, Scheme::Previous, Scheme::Proposed] {
        let key = scheme.afc_scheme().unwrap();
        let (s, src) = paper_files::load("afc_diso.toml", &[ov("afc_scheme", key)]).unwrap();
        let out = run_scenario(&s, "afc_diso.toml", &src, FloatType::F64).unwrap();
        let ours = out.trace.unwrap();
        let ctl = setup.controller(scheme).unwrap();
        let (theirs, _) = setup.run_reference(ctl.clone()).unwrap();
        assert_eq!(ours.len(), theirs.len());
        let d = ours.e[0]
            .iter()
            .zip(&theirs.e[0])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-9, "{key}: max |e_run - e_reproduction| = {d} µm");
        let pole = setup.closed_loop_max_pole(&ctl, 0.0).unwrap();
        let run_pole = out
            .report
            .afc_loop
            .as_ref()
            .map_or(out.report.base_loop.closed_loop_max_pole_magnitude, |l| {
                l.closed_loop_max_pole_magnitude
            });
        assert!(close(run_pole, pole), "{key}: {run_pole} vs {pole}");
        assert_eq!(out.report.afc_loop.is_some(), scheme != Scheme::None);
    }
}

/// An override of the file changes the reproduction, so the file drives it: a mode of the
/// upper piezo moves the base-loop margins (and nothing else in the Section III setup), the
/// shared bank's λ changes the previous scheme's learning (not the proposed one), and the
/// reference amplitude scales the error of the (linear, unsaturated) loop exactly.
#[test]
fn an_override_of_the_file_changes_the_reproduction() {
    let paper = Setup::paper().unwrap();
    let base = afc_diso::reproduce_base_from(paper).unwrap();

    // plant: the 225 Hz mode of the upper piezo at 200 Hz
    let moved = Setup::load(&[ov("actuator[1].plant.modes[1].f0_hz", 200.0)]).unwrap();
    let r = afc_diso::reproduce_base_from(&moved).unwrap();
    assert!(
        (r.gain_margin_db - base.gain_margin_db).abs() > 1e-3
            || (r.phase_margin_deg - base.phase_margin_deg).abs() > 1e-3,
        "{} / {} vs {} / {}",
        r.gain_margin_db,
        r.phase_margin_deg,
        base.gain_margin_db,
        base.phase_margin_deg
    );
    assert_eq!(r.notches, base.notches); // the notches are not the plant

    // the shared bank's λ: the previous scheme learns differently, the proposed does not change
    let faster = Setup::load(&[ov("afc.lambda", 5e-3)]).unwrap();
    let run = |s: &Setup, scheme| s.run_reference(s.controller(scheme).unwrap()).unwrap().0;
    let (a, b) = (run(paper, Scheme::Previous), run(&faster, Scheme::Previous));
    let d = a.e[0]
        .iter()
        .zip(&b.e[0])
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        d > 1e-3,
        "λ override did not change the previous scheme: {d}"
    );
    assert_eq!(
        run(paper, Scheme::Proposed).e[0],
        run(&faster, Scheme::Proposed).e[0]
    );
    assert!(
        paper.theta_eq15_deg(closed_loop::PlantModel::Zoh).unwrap()
            == faster.theta_eq15_deg(closed_loop::PlantModel::Zoh).unwrap()
    );

    // ... and so the JSON of the whole reproduction on the overridden file
    let (rp, rf) = (
        afc_diso::reproduce().unwrap(),
        afc_diso::reproduce_from(&faster).unwrap(),
    );
    // (the previous scheme is converged after 60 s either way: its residual changes by
    // orders of magnitude near zero, its convergence time moves)
    let prev = |r: &afc_diso::AfcDisoReport| r.max_residual_harmonic_um["previous"];
    assert!(
        (prev(&rp) / prev(&rf)).ln().abs() > 0.1,
        "{} vs {}",
        prev(&rp),
        prev(&rf)
    );
    let conv = |r: &afc_diso::AfcDisoReport| r.convergence_time_s["previous"].unwrap();
    assert!(conv(&rf) < conv(&rp), "{} vs {}", conv(&rf), conv(&rp));
    assert_eq!(
        rp.max_residual_harmonic_um["proposed"],
        rf.max_residual_harmonic_um["proposed"]
    );
    assert_eq!(rp.gain_margin_db, rf.gain_margin_db);

    // the reference: half the amplitude, half the error (linear loop, limits never bind)
    let half = Setup::load(&[ov("reference.amplitude", 2.5), ov("duration_s", 2.0)]).unwrap();
    assert_eq!(half.n_ticks, 4000);
    let (e1, e2) = (
        run(paper, Scheme::Proposed).e[0][..4000].to_vec(),
        run(&half, Scheme::Proposed).e[0].clone(),
    );
    assert_eq!(e2.len(), 4000);
    for (k, (x, y)) in e1.iter().zip(&e2).enumerate() {
        assert!((0.5 * x - y).abs() <= 1e-9, "tick {k}: {x} vs {y}");
    }
}
