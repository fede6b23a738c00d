//! [`CoupledLoop`] is the composition of its parts: the same operations in the same order as
//! `Playback::process`, `e = u_ff − y`, `Iir::process`, `FirDecoupler::process` on the other
//! axis' command and `u = v − u_df` run by hand, so its commands are bit-identical to theirs
//! (the parts' own checks never fire on these inputs, and a non-finite measurement is `e = 0`
//! in both: the controller's `process` treats a non-finite input as 0).
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use afc_core::playback::{Playback, PlaybackState};
use afc_core::{Fir, Iir, IirState};
use diso_plant::presets::miic::TS;
use ilc::design::feedback::controller_iir;
use ilc::{CoupledLoop, CoupledLoopError, CoupledLoopState, DecouplerForm, DecouplerState};
use ilc::{DecouplerError, FirDecoupler};

const M: usize = 60;
const P: usize = 137;
const L: usize = 128;

fn f<F: afc_core::Sample>(x: f64) -> F {
    F::from(x).unwrap()
}

/// A 60-tap windowed sinc shifted by M/2 (the shape of a designed DFDC), scaled per axis.
fn taps<F: afc_core::Sample>(scale: f64) -> [F; M] {
    core::array::from_fn(|i| {
        let t = i as f64 - 29.5;
        let w = 0.5 - 0.5 * (core::f64::consts::TAU * i as f64 / M as f64).cos();
        f(scale * (0.3 * t).sin() / t * w)
    })
}

/// One period of each axis' loop reference, µm.
fn tables<F: afc_core::Sample>() -> [Vec<F>; 2] {
    let ph = |k: usize| core::f64::consts::TAU * k as f64 / P as f64;
    [
        (0..P).map(|k| f(10.0 * ph(k).sin())).collect(),
        (0..P).map(|k| f(5.0 * (2.0 * ph(k)).cos())).collect(),
    ]
}

/// Measured outputs near the references, with NaN/±inf mixed in on both axes.
fn measured<F: afc_core::Sample>(k: usize) -> [F; 2] {
    let bad = |k: usize| match k % 97 {
        13 => Some(F::nan()),
        14 => Some(F::infinity()),
        50 => Some(F::neg_infinity()),
        _ => None,
    };
    let a = k as f64 * 0.37;
    [
        bad(k).unwrap_or_else(|| f(9.0 * a.sin())),
        bad(k + 40).unwrap_or_else(|| f(4.0 * a.cos() + 0.3)),
    ]
}

fn check<F: afc_core::Sample + core::fmt::Debug>(form: DecouplerForm) {
    let c = controller_iir::<F>(TS).unwrap();
    let (tx, ty) = (taps::<F>(8.5e-3), taps::<F>(-5.1e-3));
    let [rx, ry] = tables::<F>();
    let ff = [
        Playback::<F, P>::new(&rx).unwrap(),
        Playback::new(&ry).unwrap(),
    ];
    let lp = CoupledLoop::<F, M, L, P>::new(
        [c, c],
        [Fir::new(tx).unwrap(), Fir::new(ty).unwrap()],
        form,
        ff,
    )
    .unwrap();
    let delay = match form {
        DecouplerForm::Causal => 0,
        DecouplerForm::PeriodPreview => P - M / 2,
    };
    assert_eq!(lp.delay(), delay);
    let dec = [
        FirDecoupler::<F, M, L>::with_delay(tx, delay).unwrap(),
        FirDecoupler::<F, M, L>::with_delay(ty, delay).unwrap(),
    ];
    let mut s = CoupledLoopState::default();
    let (mut pb, mut cs) = ([PlaybackState::default(); 2], [IirState::default(); 2]);
    let mut ds = [DecouplerState::default(); 2];
    let mut nonzero_df = 0;
    for k in 0..5 * P {
        let y = measured::<F>(k);
        let v: [F; 2] =
            core::array::from_fn(|i| c.process(&mut cs[i], ff[i].process(&mut pb[i], ()) - y[i]));
        let df = [
            dec[0].process(&mut ds[0], v[1]),
            dec[1].process(&mut ds[1], v[0]),
        ];
        nonzero_df += usize::from(df[0] != F::zero());
        let want = [v[0] - df[0], v[1] - df[1]];
        let got = lp.process(&mut s, y);
        // exact equality (no tolerance): the same operations in the same order
        assert_eq!(got, want, "{form:?} tick {k}");
        assert_eq!(s.period_index(), pb[0].index());
    }
    // the decoupler took part (the preview form outputs zeros during the first period only)
    assert!(nonzero_df > 4 * P - 2, "{nonzero_df}");
    assert!(s.is_finite());
}

#[test]
fn coupled_loop_is_bit_identical_to_its_parts_run_by_hand_f64() {
    check::<f64>(DecouplerForm::Causal);
    check::<f64>(DecouplerForm::PeriodPreview);
}

#[test]
fn coupled_loop_is_bit_identical_to_its_parts_run_by_hand_f32() {
    check::<f32>(DecouplerForm::Causal);
    check::<f32>(DecouplerForm::PeriodPreview);
}

/// Without decoupler (`M = 0`) the command is the controllers' output exactly.
#[test]
fn coupled_loop_without_taps_is_the_feedback_alone() {
    let c = controller_iir::<f64>(TS).unwrap();
    let [rx, ry] = tables::<f64>();
    let ff = [
        Playback::<f64, P>::new(&rx).unwrap(),
        Playback::new(&ry).unwrap(),
    ];
    let none = Fir::<f64, 0>::new([]).unwrap();
    let lp =
        CoupledLoop::<f64, 0, 0, P>::new([c, c], [none, none], DecouplerForm::Causal, ff).unwrap();
    let mut s = CoupledLoopState::default();
    let (mut pb, mut cs) = ([PlaybackState::default(); 2], [IirState::default(); 2]);
    for k in 0..2 * P {
        let y = measured::<f64>(k);
        let v: [f64; 2] =
            core::array::from_fn(|i| c.process(&mut cs[i], ff[i].process(&mut pb[i], ()) - y[i]));
        assert_eq!(lp.process(&mut s, y), v, "tick {k}");
    }
}

/// `set_feedforward` swaps the tables between trials, keeps the running index and refuses a
/// different period (the loop unchanged).
#[test]
fn set_feedforward_keeps_the_period_and_the_index() {
    let k = Iir::<f64, 2>::from_sections(1.0, &[]).unwrap();
    let d = Fir::new([0.0; 4]).unwrap();
    let ff = Playback::<f64, 8>::new(&[1.0, 2.0, 3.0]).unwrap();
    let mut lp =
        CoupledLoop::<f64, 4, 8, 8>::new([k, k], [d, d], DecouplerForm::PeriodPreview, [ff, ff])
            .unwrap();
    assert_eq!((lp.period(), lp.delay()), (3, 1));
    let mut s = CoupledLoopState::default();
    assert_eq!(lp.process(&mut s, [0.0; 2]), [1.0; 2]);
    let next = Playback::new(&[10.0, 20.0, 30.0]).unwrap();
    lp.set_feedforward([next, next]).unwrap();
    assert_eq!(lp.process(&mut s, [0.0; 2]), [20.0; 2]);
    let long = Playback::new(&[0.0; 4]).unwrap();
    assert_eq!(
        lp.set_feedforward([next, long]),
        Err(CoupledLoopError::PeriodChanged {
            period: 3,
            x: 3,
            y: 4
        })
    );
    assert_eq!(lp.feedforward()[1], next);
}

/// The preview delay rules are those of `FirDecoupler::period_preview`.
#[test]
fn period_preview_needs_a_period_above_half_window_that_fits_the_ring() {
    let k = Iir::<f64, 2>::from_sections(1.0, &[]).unwrap();
    let d = Fir::new([0.0; 6]).unwrap();
    let make = |n: usize| {
        let ff = Playback::<f64, 32>::new(&vec![0.0; n]).unwrap();
        CoupledLoop::<f64, 6, 16, 32>::new([k, k], [d, d], DecouplerForm::PeriodPreview, [ff, ff])
    };
    assert_eq!(
        make(3).unwrap_err(),
        CoupledLoopError::Decoupler(DecouplerError::PeriodTooShort { period: 3, min: 4 })
    );
    assert_eq!(make(19).unwrap().delay(), 16);
    assert_eq!(
        make(20).unwrap_err(),
        CoupledLoopError::Decoupler(DecouplerError::DelayTooLong {
            delay: 17,
            capacity: 16
        })
    );
}
