//! The firmware example's `no_std` `f32` loop (`firmware/cortex-m4/src/closed_loop.rs`, with
//! its coefficients from `firmware/cortex-m4/host/coefficients.rs`) is the AFC-DISO closed loop
//! of `papers::afc_diso::closed_loop` (previous scheme, Table 5, nominal plant,
//! 10 Hz square wave): the firmware checks itself against the host's `f32` run of the same code
//! (its `build.rs`); these tests tie that code to the simulation of the reproduction.

#[path = "../../../../firmware/cortex-m4/src/closed_loop.rs"]
#[allow(dead_code)]
mod closed_loop;
#[path = "../../../../firmware/cortex-m4/host/coefficients.rs"]
#[allow(dead_code)]
mod coefficients;

use diso_plant::presets::afc_diso as preset;
use diso_plant::ModalZohPlant;
use papers::afc_diso::closed_loop::{controller, run_with, square_wave, Scheme, HARMONICS_HZ};
use papers::afc_diso::FS_HZ;
use sim_harness::metrics::harmonic_amplitude;

/// Ticks of the firmware's run (4 s).
const N_TICKS: usize = 8000;

/// The fixed-size `f32` plant stepper of the firmware does exactly what
/// `diso_plant::ModalZohPlant<f32>` does (same operations in the same order): bit-identical
/// outputs over 1000 ticks of a non-trivial input, for both piezos.
#[test]
fn firmware_plant_stepper_is_bit_identical_to_modal_zoh_plant() {
    let c = coefficients::loop_coefficients().unwrap();
    let lp = ModalZohPlant::<f32>::new(&preset::lower_piezo(), preset::TS).unwrap();
    let up = ModalZohPlant::<f32>::new(&preset::upper_piezo(), preset::TS).unwrap();
    let (mut sl, mut su) = (lp.zero_state(), up.zero_state());
    let mut xl = [[0.0_f32; 2]; closed_loop::LOWER_MODES];
    let mut xu = [[0.0_f32; 2]; closed_loop::UPPER_MODES];
    for k in 0..1000 {
        let u = ((k as f32) * 0.37).sin() * 100.0;
        assert_eq!(c.plant_lp.output(&xl).to_bits(), lp.output(&sl).to_bits());
        assert_eq!(c.plant_up.output(&xu).to_bits(), up.output(&su).to_bits());
        c.plant_lp.update(&mut xl, u);
        c.plant_up.update(&mut xu, u);
        lp.step(&mut sl, u);
        up.step(&mut su, u);
    }
}

/// The firmware's notch sections are sim-harness's (matched-z, Tables 3a/4a) rounded to `f32`:
/// each coefficient within half an `f32` ulp (`2^-24` relative) of the `f64` one.
#[test]
fn firmware_notches_are_the_reproductions_rounded_to_f32() {
    let c = coefficients::loop_coefficients().unwrap();
    let ctl = controller(Scheme::Previous).unwrap();
    for (fw, chain) in [&c.lower, &c.upper].into_iter().zip(ctl.chains()) {
        for (s32, s64) in fw.notch.iter().zip(chain.notch().sections()) {
            let (b, a) = (s64.b(), s64.a());
            let want = [b[0], b[1], b[2], a[1], a[2]];
            for (&g, &w) in s32.iter().zip(&want) {
                assert!(
                    (f64::from(g) - w).abs() <= w.abs() * 2f64.powi(-24),
                    "{g} vs {w}"
                );
            }
        }
    }
}

/// The `f32` firmware loop and sim-harness's `f64` simulation of the same loop give the same
/// error harmonics over the last second of a 4 s run (10–210 Hz), within `1e-3` of the largest
/// harmonic. Why that bound (fixed before running): the two differ by `f32` rounding only —
/// coefficients (`2^-24` relative; the lightest plant mode and the `C_m` poles are at least
/// ~0.01 from the unit circle, so the response moves by `≲ 2^-24/0.01 ≈ 6e-6` relative) and
/// arithmetic, whose errors the AFC's integrators accumulate like a random walk over 8000 ticks
/// (`√8000 · 6e-8 ≈ 5e-6` relative): `1e-3` is more than 100 times either estimate.
#[test]
fn firmware_f32_loop_matches_the_f64_simulation() {
    let c = coefficients::loop_coefficients().unwrap();
    let ctl32 = closed_loop::controller(&c).unwrap();
    let got = closed_loop::run(&c, &ctl32, N_TICKS as u32);
    let (tr, saturated) = run_with(
        controller(Scheme::Previous).unwrap(),
        0.0,
        N_TICKS,
        |k, r| r[0] = square_wave(k),
    )
    .unwrap();
    assert_eq!(got.saturated_ticks as usize, saturated);
    let window = &tr.e[0][N_TICKS - closed_loop::WINDOW as usize..];
    let want: Vec<f64> = HARMONICS_HZ
        .iter()
        .map(|&f| harmonic_amplitude(window, f, FS_HZ))
        .collect();
    let scale = want.iter().fold(0.0_f64, |m, &h| m.max(h));
    let tol = 1e-3 * scale;
    let mut worst = 0.0_f64;
    for ((f, &g), &w) in HARMONICS_HZ.iter().zip(&got.harmonics_um).zip(&want) {
        let d = (f64::from(g) - w).abs();
        worst = worst.max(d);
        println!(
            "{f:>5} Hz  f32 firmware loop {g:.6e} µm  f64 sim-harness {w:.6e} µm  |Δ| {d:.2e}"
        );
        assert!(d <= tol, "{f} Hz: {g} vs {w} (tol {tol})");
    }
    println!("max |Δ| = {worst:.2e} µm, tolerance {tol:.2e} µm");
    let max_e = window.iter().fold(0.0_f64, |m, &e| m.max(e.abs()));
    assert!((f64::from(got.max_abs_error_um) - max_e).abs() <= 1e-3 * max_e);
}

/// The firmware's controller (`closed_loop::controller`: fixed capacities, 2 actuators, 11
/// channels) and the controller `nanoservo run --float f32` simulates (the same design's
/// `SimController<f64>` cast to `f32` at the simulator's capacities) are the same code on the
/// same coefficients: over 8000 ticks of the same non-trivial error sequence their commands
/// agree bit for bit.
#[test]
fn firmware_controller_is_the_simulated_f32_controller_bit_for_bit() {
    let c = coefficients::loop_coefficients().unwrap();
    let fw = closed_loop::controller(&c).unwrap();
    let sim: sim_harness::run::SimController<f32> =
        controller(Scheme::Previous).unwrap().cast().unwrap();
    let (mut s_fw, mut s_sim) = (fw.new_state(), sim.new_state());
    let mut moved = 0usize;
    for k in 0..N_TICKS {
        let t = k as f32 / FS_HZ as f32;
        let e = 0.3 * (62.83 * t).sin() + 0.05 * (2.0 * 62.83 * t + 0.4).cos();
        let (a, b) = (fw.process(&mut s_fw, e), sim.process(&mut s_sim, e));
        for (x, y) in a.commands.iter().zip(&b.commands[..2]) {
            assert_eq!(x.to_bits(), y.to_bits(), "tick {k}: {x} vs {y}");
        }
        moved += usize::from(a.commands[0] != 0.0);
    }
    assert!(moved > N_TICKS / 2, "commands moved on {moved} ticks");
}
