//! Item 2 of the reliability issue, for the run-time blocks of `ilc`: [`FirDecoupler`] (causal
//! and period preview) and [`CoupledLoop`]. Documented rules: the decoupler stores a non-finite
//! `v` as 0 and its FIR resets itself on overflow (the `afc-core` filter policy), so a sequence
//! gives bit-identical outputs to the same sequence with NaN/±inf replaced by 0. The coupled
//! loop checks once per tick: a non-finite measured output `y_i` is processed as `e_i = 0` (so
//! a sequence gives bit-identical commands to the same sequence with `y_i = u_ff,i` there); an
//! overflow returns the safe command `[0, 0]` and resets everything but the feed-forward index;
//! commands and state are always finite. Recovery: `DecouplerState::reset()` /
//! `CoupledLoopState::reset()`, after which both behave bit for bit like fresh ones.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use afc_core::playback::Playback;
use afc_core::{Fir, Iir};
use ilc::{CoupledLoop, CoupledLoopState, DecouplerForm, DecouplerState, FirDecoupler};
use proptest::prelude::*;

fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0..10.0_f64,
        2 => prop_oneof![1e150..1e300_f64, -1e300..-1e150_f64],
        1 => Just(f64::MAX),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

fn zeroed(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

fn taps() -> [f64; 6] {
    [0.01, -0.2, 0.5, 0.3, -0.05, 2.0]
}

/// The same in `f32` (huge: 1e30 … f32::MAX).
fn sample32() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -10.0..10.0_f32,
        2 => prop_oneof![1e30..3e38_f32, -3e38..-1e30_f32],
        1 => Just(f32::MAX),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
    ]
}

/// Mostly ordinary measurements, NaN and ±inf (no huge finite ones: those may overflow).
fn measurement() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0..10.0_f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// The loop reference of both axes, one period of 10 samples, µm.
const TABLE: [[f64; 10]; 2] = [
    [0.0, 1.0, 3.0, 5.0, 6.0, 5.0, 3.0, 1.0, -1.0, -2.0],
    [4.0, -4.0, 2.0, 0.5, -0.5, 1.0, 0.0, 3.0, -3.0, 2.5],
];

/// A coupled loop: per axis a PI-like controller with an exact integrator (`1 − z^-1` in the
/// denominator, order 3), a 6-tap decoupler, the 10-sample references of [`TABLE`].
fn coupled<F: afc_core::Sample>(form: DecouplerForm) -> CoupledLoop<F, 6, 16, 10> {
    let c = diso_plant::iir::realize(&[0.5, -0.45, 0.01], &[1.0, -1.8, 0.81]).unwrap();
    let d = Fir::new(taps().map(|t| F::from(t).unwrap())).unwrap();
    let table = |t: &[f64; 10]| Playback::new(&t.map(|v| F::from(v).unwrap())).unwrap();
    CoupledLoop::new([c, c], [d, d], form, [table(&TABLE[0]), table(&TABLE[1])]).unwrap()
}

fn form(preview: bool) -> DecouplerForm {
    if preview {
        DecouplerForm::PeriodPreview
    } else {
        DecouplerForm::Causal
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn fir_decoupler_non_finite_is_zero_and_reset_is_fresh(
        bad in prop::collection::vec(sample(), 1..64),
        good in prop::collection::vec(-10.0..10.0_f64, 1..64),
        preview in any::<bool>(),
    ) {
        let d = if preview {
            FirDecoupler::<f64, 6, 16>::period_preview(taps(), 10).unwrap()
        } else {
            FirDecoupler::<f64, 6, 16>::causal(taps()).unwrap()
        };
        let (mut s, mut z) = (DecouplerState::default(), DecouplerState::default());
        for &v in &bad {
            let y = d.process(&mut s, v);
            prop_assert!(y.is_finite());
            prop_assert_eq!(y.to_bits(), d.process(&mut z, zeroed(v)).to_bits());
        }
        s.reset();
        let mut fresh = DecouplerState::default();
        for &v in &good {
            prop_assert_eq!(d.process(&mut s, v).to_bits(), d.process(&mut fresh, v).to_bits());
        }
        prop_assert_eq!(s, fresh);
    }

    #[test]
    fn coupled_loop_non_finite_measurement_is_zero_error(
        ys in prop::collection::vec((measurement(), measurement()), 1..64),
        preview in any::<bool>(),
    ) {
        let lp = coupled::<f64>(form(preview));
        let (mut s, mut z) = (CoupledLoopState::default(), CoupledLoopState::default());
        for (k, &(yx, yy)) in ys.iter().enumerate() {
            // e = u_ff − u_ff = 0 exactly where the measurement is not finite
            let held = |y: f64, axis: usize| if y.is_finite() { y } else { TABLE[axis][k % 10] };
            let u = lp.process(&mut s, [yx, yy]);
            let want = lp.process(&mut z, [held(yx, 0), held(yy, 1)]);
            prop_assert_eq!(u.map(f64::to_bits), want.map(f64::to_bits));
        }
        prop_assert_eq!(s, z);
    }

    #[test]
    fn coupled_loop_command_and_state_finite_and_reset_is_fresh(
        bad in prop::collection::vec((sample(), sample()), 1..64),
        good in prop::collection::vec((-10.0..10.0_f64, -10.0..10.0_f64), 1..64),
        preview in any::<bool>(),
    ) {
        let lp = coupled::<f64>(form(preview));
        let mut s = CoupledLoopState::default();
        for &(yx, yy) in &bad {
            let u = lp.process(&mut s, [yx, yy]);
            prop_assert!(u.iter().all(|v| v.is_finite()) && s.is_finite(), "{:?}", u);
        }
        s.reset();
        let mut fresh = CoupledLoopState::default();
        for &(yx, yy) in &good {
            prop_assert_eq!(lp.process(&mut s, [yx, yy]), lp.process(&mut fresh, [yx, yy]));
        }
        prop_assert_eq!(s, fresh);
    }

    #[test]
    fn coupled_loop_f32_command_and_state_finite(
        bad in prop::collection::vec((sample32(), sample32()), 1..64),
        preview in any::<bool>(),
    ) {
        let lp = coupled::<f32>(form(preview));
        let mut s = CoupledLoopState::default();
        for &(yx, yy) in &bad {
            let u = lp.process(&mut s, [yx, yy]);
            prop_assert!(u.iter().all(|v| v.is_finite()) && s.is_finite(), "{:?}", u);
        }
    }
}

/// An overflow (a huge finite measurement through a huge controller gain) gives the safe
/// command `[0, 0]` and resets controllers, FIR delay lines and the period ring, but not the
/// feed-forward index: the loop then runs exactly like a fresh one at that index.
#[test]
fn coupled_loop_overflow_gives_the_safe_command_and_keeps_the_period() {
    let k = Iir::<f64, 2>::from_sections(1e10, &[]).unwrap();
    let d = Fir::new(taps()).unwrap();
    let table = |t: &[f64; 10]| Playback::new(t).unwrap();
    let ff = [table(&TABLE[0]), table(&TABLE[1])];
    let lp = CoupledLoop::<f64, 6, 16, 10>::new([k, k], [d, d], DecouplerForm::PeriodPreview, ff)
        .unwrap();
    let y = |k: usize| [(k as f64 * 0.7).sin(), 0.3 * (k as f64).cos()];
    let mut s = CoupledLoopState::default();
    for k in 0..23 {
        assert!(lp.process(&mut s, y(k)).iter().all(|u| u.is_finite()));
    }
    // e_x = u_ff + f64::MAX is finite, 1e10 · e_x is not
    assert_eq!(lp.process(&mut s, [-f64::MAX, 0.0]), [0.0, 0.0]);
    assert!(s.is_finite());
    assert_eq!(s.period_index(), 24 % 10);
    // fresh at the same index: measurements equal to the references (e = 0) leave it at rest
    let mut fresh = CoupledLoopState::default();
    for (&rx, &ry) in TABLE[0].iter().zip(&TABLE[1]).take(4) {
        lp.process(&mut fresh, [rx, ry]);
    }
    let mut nonzero = 0;
    for k in 0..40 {
        let u = lp.process(&mut s, y(k));
        assert_eq!(u, lp.process(&mut fresh, y(k)), "tick {k}");
        nonzero += usize::from(u != [0.0; 2]);
    }
    assert!(nonzero > 30, "{nonzero}");
}

/// The `SplitProcess` shape of the loop and of its decoupler is their tick: the same bits.
#[test]
fn split_process_is_the_tick() {
    use dsp_process::SplitProcess;
    let l = coupled::<f32>(form(true));
    let (mut a, mut b) = (Default::default(), Default::default());
    for k in 0..300_u16 {
        let y = [f32::from(k % 13) * 0.1, -f32::from(k % 7) * 0.2];
        assert_eq!(
            SplitProcess::process(&l, &mut a, y),
            l.process(&mut b, y),
            "tick {k}"
        );
    }
    let d = FirDecoupler::<f64, 6, 16>::period_preview(taps(), 10).unwrap();
    let (mut a, mut b) = (DecouplerState::default(), DecouplerState::default());
    let v: Vec<f64> = (0..100).map(|k| f64::from(k % 9) - 4.0).collect();
    let mut block = vec![0.0; v.len()];
    d.block(&mut a, &v, &mut block);
    for (k, (&vk, &u)) in v.iter().zip(&block).enumerate() {
        assert_eq!(u.to_bits(), d.process(&mut b, vk).to_bits(), "sample {k}");
    }
}
