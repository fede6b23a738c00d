//! The run-time blocks in `f32` (as on the Cortex-M4F) close the loop on the eq. (24) stage
//! as well as the same blocks in `f64`.

use diso_plant::presets::miic::{CoupledStage, CoupledStageSim, PRIMARY, TS};
use ilc::design::feedback::controller_iir;
use ilc::{AxisLoop, FirDecoupler};

/// C2-style loop on both axes plus a causal decoupler, 1 s of a 20 µm p-p 25 Hz triangle on
/// y. Bound: f32 rounding of the command (ε·|u| ≈ 6e-8 · 12 V ≈ 7e-7 V per tick) reaches the
/// output through |S·P| ≲ 2 µm/V and accumulates over the ~40-sample closed-loop memory
/// (40 Hz bandwidth): √40 · 1.4e-6 µm ≈ 1e-5 µm = 0.01 nm. We allow 0.1 nm (10× margin).
#[test]
fn f32_run_time_blocks_track_like_f64_within_0_1_nm() {
    let stage = CoupledStage::new(PRIMARY, TS).unwrap();
    let mut taps = [0.0; 60];
    taps[30] = PRIMARY.xy.kappa; // a crude decoupler: the DC gain, M/2 late
    let run = |f32_blocks: bool| -> Vec<[f64; 2]> {
        let mut sim = CoupledStageSim::new(stage.clone());
        let mut out = Vec::new();
        let (c64, c32) = (
            controller_iir::<f64>(TS).unwrap(),
            controller_iir::<f32>(TS).unwrap(),
        );
        let (a64, a32) = (AxisLoop::new(c64), AxisLoop::new(c32));
        let d64 = FirDecoupler::<f64, 60, 0>::causal(taps).unwrap();
        let d32 = FirDecoupler::<f32, 60, 0>::causal(taps.map(|t| t as f32)).unwrap();
        let (mut s64, mut s32) = ([Default::default(); 2], [Default::default(); 2]);
        let (mut ds64, mut ds32) = (Default::default(), Default::default());
        for k in 0..10_000 {
            let y = sim.output();
            out.push(y);
            let ph = (k % 400) as f64 / 400.0;
            let ry = 10.0
                * if ph < 0.25 {
                    4.0 * ph
                } else if ph < 0.75 {
                    2.0 - 4.0 * ph
                } else {
                    4.0 * ph - 4.0
                };
            let r = [0.0, ry];
            let u = if f32_blocks {
                let v: [f32; 2] = core::array::from_fn(|i| {
                    a32.tick(&mut s32[i], r[i] as f32, y[i] as f32, 0.0).v
                });
                let df = d32.process(&mut ds32, v[1]);
                [f64::from(v[0] - df), f64::from(v[1])]
            } else {
                let v: [f64; 2] =
                    core::array::from_fn(|i| a64.tick(&mut s64[i], r[i], y[i], 0.0).v);
                let df = d64.process(&mut ds64, v[1]);
                [v[0] - df, v[1]]
            };
            sim.update(u);
        }
        out
    };
    let (a, b) = (run(false), run(true));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "{} nm", worst * 1e3);
}

/// A NaN/inf decoupling term is treated as 0 by `AxisLoop::tick`.
#[test]
fn axis_loop_treats_non_finite_decoupling_term_as_zero() {
    let ax = AxisLoop::new(controller_iir::<f64>(TS).unwrap());
    let (mut s1, mut s2) = (Default::default(), Default::default());
    let a = ax.tick(&mut s1, 1.0, 0.5, f64::NAN);
    let b = ax.tick(&mut s2, 1.0, 0.5, 0.0);
    assert_eq!(a, b);
    assert!(ax.tick(&mut s1, 1.0, 0.5, f64::INFINITY).u.is_finite());
}
