//! The run-time loop in `f32` (as on the Cortex-M4F) closes the loop on the eq. (24) stage as
//! well as the same loop in `f64`.

use afc_core::playback::Playback;
use afc_core::Fir;
use diso_plant::presets::miic::{CoupledStage, CoupledStageSim, PRIMARY, TS};
use ilc::design::feedback::controller_iir;
use ilc::{CoupledLoop, CoupledLoopState, DecouplerForm};

/// Trajectory period, samples (a 25 Hz triangle at 10 kHz).
const P: usize = 400;

/// `[r_x, r_y]` over one period, µm: `r_x = 0`, `r_y` a 20 µm p-p triangle (Table 1's case).
fn reference() -> [Vec<f64>; 2] {
    let tri = |k: usize| {
        let ph = k as f64 / P as f64;
        10.0 * if ph < 0.25 {
            4.0 * ph
        } else if ph < 0.75 {
            2.0 - 4.0 * ph
        } else {
            4.0 * ph - 4.0
        }
    };
    [vec![0.0; P], (0..P).map(tri).collect()]
}

/// 1 s of the closed loop with the block in `F`: both axes' feedback, the references as the
/// loop references (MIIC iteration 0), crude period-preview decouplers (each axis' DC
/// coupling `κ`, `M/2` late, as a designed DFDC is). Measured outputs, µm.
fn run<F: afc_core::Sample>() -> Vec<[f64; 2]> {
    let stage = CoupledStage::new(PRIMARY, TS).unwrap();
    let mut sim = CoupledStageSim::new(stage);
    let c = controller_iir::<F>(TS).unwrap();
    let crude = |kappa: f64| {
        let mut taps = [F::zero(); 60];
        taps[30] = F::from(kappa).unwrap();
        Fir::new(taps).unwrap()
    };
    let table = |r: &[f64]| {
        let r: Vec<F> = r.iter().map(|&v| F::from(v).unwrap()).collect();
        Playback::<F, P>::new(&r).unwrap()
    };
    let [rx, ry] = reference();
    let lp = CoupledLoop::<F, 60, P, P>::new(
        [c, c],
        [crude(PRIMARY.xy.kappa), crude(PRIMARY.yx.kappa)],
        DecouplerForm::PeriodPreview,
        [table(&rx), table(&ry)],
    )
    .unwrap();
    let mut s = CoupledLoopState::default();
    let mut out = Vec::new();
    for _ in 0..10_000 {
        let y = sim.output();
        out.push(y);
        let u = lp.process(&mut s, y.map(|v| F::from(v).unwrap()));
        sim.update(u.map(|v| v.to_f64().unwrap()));
    }
    out
}

/// Bound: f32 rounding of the command (ε·|u| ≈ 6e-8 · 12 V ≈ 7e-7 V per tick) reaches the
/// output through |S·P| ≲ 2 µm/V and accumulates over the ~40-sample closed-loop memory
/// (40 Hz bandwidth): √40 · 1.4e-6 µm ≈ 1e-5 µm = 0.01 nm; the decouplers add terms of
/// relative size κ < 1 % to the command. We allow 0.1 nm (10× margin).
#[test]
fn f32_coupled_loop_tracks_like_f64_within_0_1_nm() {
    let (a, b) = (run::<f64>(), run::<f32>());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max);
    // the loop moved: y tracks the 20 µm p-p triangle, x only through the coupling
    let span = |i: usize| a.iter().map(|y| y[i]).fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(span(1) > 5.0 && span(0) > 0.0, "{} {}", span(0), span(1));
    println!("worst f32 - f64: {} nm", worst * 1e3);
    assert!(worst < 1e-4, "{} nm", worst * 1e3);
}
