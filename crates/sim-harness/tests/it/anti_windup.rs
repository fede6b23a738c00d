//! Anti-windup of the run-time `afc_core::miso::MisoController` that `nanoservo run` simulates: the AFC banks freeze while their
//! actuator's command is clipped and the main controller stops integrating into the limit.

use afc_core::miso::MisoController;
use sim_harness::run::{self, run_scenario, ControllerLoop, DiscretePlant, FloatType};
use sim_harness::scenario_file::{self as sf, overrides};
use sim_harness::sim::{self, ModalPlant};
use std::path::Path;

const TWO_MODE: &str = include_str!("../../../../scenarios/piezo_two_mode.toml");
const FS: f64 = 10_000.0;

fn scenario(sets: &[(&str, &str)]) -> (sf::Scenario, String) {
    let o: Vec<(String, toml::Value)> = sets
        .iter()
        .map(|(p, v)| (p.to_string(), overrides::parse_value(v)))
        .collect();
    let src = overrides::apply(TWO_MODE, "piezo_two_mode.toml", &o).unwrap();
    (
        sf::parse(&src, "piezo_two_mode.toml", Path::new(".")).unwrap(),
        src,
    )
}

/// A 2 Hz square wave between +15 µm and −1 µm: with the ±100 V limit and the plant's DC
/// gain of 0.11 µm/V the stage reaches at most 11 µm, so the command is clipped for the whole
/// upper half period (0.25 s); the lower level is reachable. (The file's triangle `blend`
/// is set to 0: a square wave has none, and a key its kind does not use is an error.)
const SATURATING: [(&str, &str); 6] = [
    ("duration_s", "1.0"),
    ("reference.kind", "square"),
    ("reference.blend", "0"),
    ("reference.amplitude", "8.0"),
    ("reference.offset", "7.0"),
    ("reference.frequency_hz", "2.0"),
];

/// The error trace of the scenario's loop (the plant and controller `run` builds), with the
/// anti-windup on or off.
fn error_trace(s: &sf::Scenario, src: &str, anti_windup: bool) -> Vec<f64> {
    let d = run::design(s, "f", src).unwrap();
    let n = (s.duration_s * FS).round() as usize;
    let r = run::reference_samples(s, "f", src, n).unwrap();
    let plants: Vec<ModalPlant> = d
        .actuators
        .iter()
        .map(|a| match &a.plant {
            DiscretePlant::Modal { model, .. } => {
                ModalPlant::new(diso_plant::ModalZohPlant::new(model, 1.0 / FS).unwrap())
            }
            DiscretePlant::Ss(_) => panic!("modal plant expected"),
        })
        .collect();
    let chains: Vec<_> = d
        .controller
        .chains()
        .iter()
        .map(|c| c.with_anti_windup(anti_windup))
        .collect();
    let shared = d.controller.shared_bank();
    let controller = MisoController::new(&chains, *shared, d.controller.shared_injection());
    let mut ctl = ControllerLoop::new(
        Box::new(controller.unwrap()),
        s.disturbance.clone(),
        s.noise,
        FS,
    );
    let tr = sim::simulate(
        &mut sim::Diagonal(plants),
        1,
        |r, y, e, u| ctl.process(r, y, e, u),
        1,
        |k, rr| rr[0] = r[k],
        n,
        1.0 / FS,
    );
    tr.e[0].clone()
}

/// Time from `k0` until `|e|` stays below `tol` up to `k1`, s.
fn settling_s(e: &[f64], k0: usize, k1: usize, tol: f64) -> f64 {
    let last_out = (k0..k1).rev().find(|&k| e[k].abs() > tol);
    last_out.map_or(0.0, |k| (k + 1 - k0) as f64 / FS)
}

/// After the clipped half period ends (t = 0.75 s, the reference steps from 15 to −1 µm)
/// the error is within 0.05 µm, and stays there, within 0.12 s (measured: 0.082 s; the same
/// reference without any limit, a 16 µm step instead of 12 µm, takes 0.094 s). Without the
/// anti-windup the integrator has wound up by about 0.57 · 4 µm per tick during the 0.25 s
/// at the limit and the error takes longer than 0.15 s (measured: 0.184 s).
#[test]
fn a_saturated_run_recovers_after_the_saturation_ends() {
    let (s, src) = scenario(&SATURATING);
    let out = run_scenario(&s, "f", &src, FloatType::F64).unwrap();
    let sim = out.report.simulation.unwrap();
    assert!(sim.actuators[0].saturated_fraction > 0.4, "{sim:?}");
    let e = out.trace.unwrap().e[0].clone();
    // the run's trace is the anti-windup trace
    assert_eq!(e, error_trace(&s, &src, true));
    let (k0, k1) = (7500, 10_000);
    let with = settling_s(&e, k0, k1, 0.05);
    let without = settling_s(&error_trace(&s, &src, false), k0, k1, 0.05);
    let mut sets = SATURATING.to_vec();
    sets.push(("actuator[0].command_limit", "[-1e9, 1e9]"));
    let (s_free, src_free) = scenario(&sets);
    let nominal = settling_s(
        &run_scenario(&s_free, "f", &src_free, FloatType::F64)
            .unwrap()
            .trace
            .unwrap()
            .e[0],
        k0,
        k1,
        0.05,
    );
    println!("settling after the saturation: {with} s (anti-windup), {without} s (none), {nominal} s (no limit)");
    assert!(with <= 0.12, "{with} s");
    assert!(without > 0.15, "{without} s");
    assert!(nominal <= 0.15, "{nominal} s");
}

/// Without clipping the mechanism does nothing: the scenario's own run (the limit is never
/// reached) equals, bit for bit, the run with a limit too far away to matter, the run with
/// no limit at all, and the run with the anti-windup switched off.
#[test]
fn without_saturation_results_are_bit_identical() {
    let (s, src) = scenario(&[("duration_s", "0.5")]);
    let out = run_scenario(&s, "f", &src, FloatType::F64).unwrap();
    assert_eq!(
        out.report.simulation.as_ref().unwrap().actuators[0].saturated_fraction,
        0.0
    );
    let e = out.trace.unwrap().e[0].clone();
    let (s_far, src_far) = scenario(&[
        ("duration_s", "0.5"),
        ("actuator[0].command_limit", "[-1e9, 1e9]"),
    ]);
    let far = run_scenario(&s_far, "f", &src_far, FloatType::F64)
        .unwrap()
        .trace
        .unwrap()
        .e[0]
        .clone();
    let mut s_none = s.clone();
    s_none.actuator.as_mut().unwrap().get_mut()[0].command_limit = None;
    let none = run_scenario(&s_none, "f", &src, FloatType::F64)
        .unwrap()
        .trace
        .unwrap()
        .e[0]
        .clone();
    let off = error_trace(&s, &src, false);
    for (name, other) in [
        ("far limit", &far),
        ("no limit", &none),
        ("anti-windup off", &off),
    ] {
        assert_eq!(e.len(), other.len());
        assert!(
            e.iter()
                .zip(other.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{name}"
        );
    }
}
