//! Item 4 of the reliability issue: the hysteresis compensator + RLS (the adaptive loop of the
//! reproduction) in `f32` for 1 h at 50 kHz (180 million ticks) on the Coleman-Hodgdon plant
//! (`f64`, Table I 5 µm set), 5 µm @ 5 Hz triangle; through the one simulation loop, one
//! reference period (0.2 s) per call with the state carried over.
//!
//! Release only (the CI command is `cargo test --workspace --release`).

use crate::reliability_support::{hyst_setup, Adaptive};
use sim_harness::sim::simulate;
use sim_harness::stages::hysteresis::{set_reference, HysteresisPlant};
use std::time::Instant;

const ROW: usize = 2;
/// The reference minute (the f64 identification reaches 1 % within 40 s).
const REFERENCE_MINUTE: usize = 2;
/// Largest relative change of any of α̂, β̂, γ̂ from minute 2 to any later minute. Why (fixed
/// before running): a tenth of the 1 % identification criterion of the reproduction; with
/// persistent excitation and a matched plant the estimate has a fixed point, and `f32`
/// rounding can only dither it by a few ulps of the per-tick increment, far below this; a
/// creeping covariance or a phase-dependent bias would move it past 1e-3 within the hour.
const THETA_DRIFT_REL: f64 = 1e-3;
/// Largest change of `max |e|` over a period (µm) from minute 2 to any later minute: a fifth of
/// the 5 nm rms sensor noise of the reproduction's realistic case (a drift this size would be
/// visible in an experiment; smaller is below the noise).
const ERROR_DRIFT_UM: f64 = 1e-3;

fn per_minute<F: afc_core::Sample + num_traits::FloatConst>(
    minutes: usize,
) -> (Vec<([f64; 3], f64)>, f64) {
    let t0 = Instant::now();
    let setup = hyst_setup();
    let r = set_reference(&setup, ROW).unwrap();
    let params = hysteresis::TABLE_I[ROW].params().unwrap();
    let mut plant = HysteresisPlant::new(params);
    let mut c = Adaptive::<F>::new();
    let per_min = (60.0 / (r.len() as f64 * setup.ts)).round() as usize;
    let mut out = Vec::new();
    for _ in 0..minutes {
        let mut max_e = 0.0_f64;
        for _ in 0..per_min {
            let tr = simulate(
                &mut plant,
                1,
                |r, y, e, u| c.process(r, y, e, u),
                1,
                |k, v| v[0] = r.at(k),
                r.len(),
                setup.ts,
            );
            max_e = tr.e[0].iter().fold(0.0, |a: f64, e| a.max(e.abs()));
        }
        out.push((c.theta(), max_e));
    }
    (out, t0.elapsed().as_secs_f64())
}

#[test]
#[cfg_attr(debug_assertions, ignore = "release only: 180 M ticks")]
fn hysteresis_compensator_and_rls_f32_1h_at_50khz_estimates_do_not_drift() {
    let (m, wall) = per_minute::<f32>(60);
    let truth = hysteresis::TABLE_I[ROW].params().unwrap();
    for (i, (th, e)) in m.iter().enumerate() {
        if i < 3 || (i + 1) % 10 == 0 {
            println!(
                "minute {:>2}: θ̂ = {:?}, rel. error {:.3e}, max |e| last period {:.3e} µm",
                i + 1,
                th,
                truth.max_rel_error(*th),
                e
            );
        }
    }
    let (th_ref, e_ref) = m[REFERENCE_MINUTE - 1];
    let mut d_th: f64 = 0.0;
    let mut d_e: f64 = 0.0;
    for (th, e) in &m[REFERENCE_MINUTE..] {
        for (a, b) in th.iter().zip(&th_ref) {
            d_th = d_th.max((a / b - 1.0).abs());
        }
        d_e = d_e.max((e - e_ref).abs());
    }
    println!(
        "f32 compensator + RLS, 60 min = {} ticks in {wall:.1} s wall: θ̂ drift minute \
         {REFERENCE_MINUTE} → 60 (max relative) {d_th:.3e}, max |e| drift {d_e:.3e} µm",
        60 * 3_000_000
    );
    assert!(d_th <= THETA_DRIFT_REL, "θ̂ drifted by {d_th} (relative)");
    assert!(d_e <= ERROR_DRIFT_UM, "max |e| drifted by {d_e} µm");
    assert!(
        truth.max_rel_error(m[59].0) < 0.01,
        "1 % identification criterion lost"
    );
}
