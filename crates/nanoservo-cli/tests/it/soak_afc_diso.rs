//! Item 4 of the reliability issue: 24 hours of simulated time of the AFC-DISO closed loop with
//! the controller in `f32` at 2 kHz (172.8 million ticks), through the one simulation loop
//! ([`sim_harness::sim::simulate`], called once per simulated minute with the plant and
//! controller state carried over, so nothing is recorded beyond one minute).
//!
//! Runs in release only (`cargo test --workspace --release`, the CI command); ignored in debug
//! builds, where it would take hours.

use crate::reliability_support::{harmonics, to_f32, Loop};
use papers::afc_diso::closed_loop::{controller, plant, square_wave, Scheme};
use papers::afc_diso::TS;
use sim_harness::sim::simulate;
use std::time::Instant;

/// Ticks per simulated minute at 2 kHz (a multiple of the 200-tick reference period, so every
/// minute ends at the same phase of the reference and of every AFC oscillator).
const MINUTE: usize = 120_000;
/// 24 h.
const MINUTES: usize = 24 * 60;
/// The reference minute: the end of minute 2 (the previous scheme converges in ~1.5 s).
const REFERENCE_MINUTE: usize = 2;

/// Tolerance on every error harmonic and on every AFC coefficient `(p, q)` between the end of
/// minute 2 and the end of hour 24, µm. Why (fixed before running): in steady state the loop is
/// asymptotically stable (largest closed-loop pole < 1, reproduction) and periodic, so `f32`
/// rounding (`2^-24` relative per operation) enters as bounded noise and stays bounded: it is
/// forgotten with the loop's slowest time constant instead of accumulating. The slowest one is
/// the AFC's, `2/(λ|T|) ≈ 800` ticks; a random walk of `2^-24·|p|` per tick over 800 ticks
/// moves a coefficient by `√800 · 6e-8 · |p| ≈ 2e-6 |p|`, and `|p| ≲ 6.4 µm` (the 10 Hz line of
/// a ±5 µm square wave is `4·5/π`), i.e. `≈ 1e-5 µm`. The oscillators cannot drift in phase
/// (integer phase index, `AfcChannel::from_period`). `1e-4 µm` is ten times that estimate and
/// 1/3000 of the paper's 0.3 µm criterion: a drift of phase or a creeping state over 86 400 s
/// would exceed it long before the end.
const DRIFT_TOL_UM: f64 = 1e-4;

#[test]
#[cfg_attr(debug_assertions, ignore = "release only: 172.8 M ticks")]
fn afc_diso_f32_24h_at_2khz_harmonics_and_afc_coefficients_do_not_drift() {
    let t0 = Instant::now();
    let mut p = plant(0.0).unwrap();
    let mut c = Loop::new(to_f32(&controller(Scheme::Previous).unwrap()));
    let mut at_ref = None;
    let mut at_hour = Vec::new();
    let mut worst_abs_e: f64 = 0.0;
    for m in 1..=MINUTES {
        let tr = simulate(
            &mut p,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |k, r| r[0] = square_wave(k),
            MINUTE,
            TS,
        );
        let e = &tr.e[0];
        assert!(
            e.iter().all(|v| v.is_finite()),
            "non-finite error in minute {m}"
        );
        let last1s = &e[MINUTE - 2000..];
        if m > REFERENCE_MINUTE {
            worst_abs_e = worst_abs_e.max(last1s.iter().fold(0.0, |a: f64, v| a.max(v.abs())));
        }
        if m == REFERENCE_MINUTE || m % 60 == 0 {
            let snap = (harmonics(last1s), c.coefficients());
            if m == REFERENCE_MINUTE {
                at_ref = Some(snap);
            } else {
                at_hour.push((m / 60, snap));
            }
        }
    }
    let (h_ref, pq_ref) = at_ref.unwrap();
    let mut worst_h: f64 = 0.0;
    let mut worst_pq: f64 = 0.0;
    for (hour, (h, pq)) in &at_hour {
        let dh = h
            .iter()
            .zip(&h_ref)
            .fold(0.0, |a: f64, (x, y)| a.max((x - y).abs()));
        let dpq = pq.iter().zip(&pq_ref).fold(0.0, |a: f64, (x, y)| {
            a.max((x.0 - y.0).abs()).max((x.1 - y.1).abs())
        });
        if *hour == 1 || *hour % 6 == 0 {
            println!("hour {hour:>2}: max |Δ harmonic| {dh:.3e} µm, max |Δ(p, q)| {dpq:.3e} µm");
        }
        worst_h = worst_h.max(dh);
        worst_pq = worst_pq.max(dpq);
    }
    let max_h_ref = h_ref.iter().fold(0.0, |a: f64, v| a.max(*v));
    println!(
        "f32 AFC-DISO (previous scheme), {MINUTES} min = {} ticks in {:.1} s wall: harmonics at \
         minute {REFERENCE_MINUTE} max {max_h_ref:.3e} µm; drift to hour 24: harmonics \
         {worst_h:.3e} µm, (p, q) {worst_pq:.3e} µm; max |e| over the last second of every \
         minute after minute {REFERENCE_MINUTE}: {worst_abs_e:.4} µm; saturated ticks {}",
        MINUTES * MINUTE,
        t0.elapsed().as_secs_f64(),
        c.saturated_ticks()
    );
    assert!(
        max_h_ref < 0.3,
        "not converged at minute {REFERENCE_MINUTE}"
    );
    assert!(worst_h <= DRIFT_TOL_UM, "harmonic drift {worst_h} µm");
    assert!(
        worst_pq <= DRIFT_TOL_UM,
        "AFC coefficient drift {worst_pq} µm"
    );
    assert_eq!(c.saturated_ticks(), 0);
}
