//! Item 2 of the reliability issue, for the run-time blocks of `afc-core`: any input sequence
//! mixing finite, huge, NaN and ±inf samples leaves every state finite and every output finite
//! (or per the block's documented rule), and after the documented recovery the block behaves
//! bit for bit like a fresh one.
//!
//! The documented rules checked here (crate README, "Non-finite samples", and each block's
//! docs):
//! - filters (`Biquad`, `SosCascade`, `Iir`, `Fir`): a non-finite sample is processed as 0; an
//!   overflow resets the state to zero and outputs 0. So a sequence gives bit-identical outputs
//!   to the same sequence with NaN/±inf replaced by 0; recovery: `state.reset()` (or the
//!   automatic overflow reset);
//! - `Saturation`: NaN → the limit-clamped 0, ±inf → the limits; output always in `[min, max]`;
//! - `AfcChannel`/`AfcBank`: NaN/±inf `e` is `e = 0`; an update that overflows resets the
//!   learned `p`, `q`; `p`, `q`, `u` always finite; recovery: `reset()` / `Default`;
//! - `MisoController`: NaN/±inf `e` is `e = 0` (`error_was_finite = false`); commands within
//!   their limits; recovery: `MisoState::reset()`;
//! - `HysteresisCompensator`: NaN/±inf `r` is "no motion" (`r = r(k−1)`); `ŵ_h` within
//!   `[−b/a, b/a]`; the output finite; an inadmissible proposal keeps the last valid set;
//! - `Ptos`: stateless; NaN/±inf → 0; `|u| ≤ ū`;
//! - `Playback`: `load` refuses a non-finite table and keeps the old one.
//!
//! Case counts are kept at 256 so the whole suite stays fast in release on 2 cores.

use afc_core::afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState};
use afc_core::hysteresis_compensator::{
    ChCoefficients, CompensatorStatus, HysteresisCompensator, HysteresisCompensatorState,
};
use afc_core::miso::{ActuatorChain, Injection, MisoController, MisoState};
use afc_core::playback::{Playback, PlaybackState};
use afc_core::ptos::Ptos;
use afc_core::{Biquad, Df2tState, Fir, FirState, Iir, IirState, Saturation, SosCascade, SosState};
use proptest::prelude::*;

/// One sample: mostly ordinary values, often huge ones (which overflow products and squares),
/// NaN and ±inf.
fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0..10.0_f64,
        2 => prop_oneof![1e150..1e300_f64, -1e300..-1e150_f64],
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// The same in `f32` (huge: 1e30 … f32::MAX), and −0 and a subnormal.
pub(super) fn sample32() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -10.0..10.0_f32,
        2 => prop_oneof![1e30..3e38_f32, -3e38..-1e30_f32],
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(-0.0_f32),
        1 => Just(1.0e-40_f32),
    ]
}

fn bad_then_good() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(sample(), 1..64),
        prop::collection::vec(-10.0..10.0_f64, 1..64),
    )
}

fn zeroed(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// A lightly damped resonator (poles at radius √0.95), the stiffest case for overflow.
fn resonator() -> Biquad<f64> {
    Biquad::new([0.1, 0.2, 0.1], [1.0, -1.9, 0.95]).unwrap()
}

/// C_mlp of the AFC-DISO paper, eq. (4), as the sections its design leaves after the exact
/// `(1 − z^-1)` cancellation (`diso_plant::iir`): `1.86 (1 + z^-1)/(1 − 0.52 z^-1) ·
/// (1 − 0.6129 z^-1)/(1 − z^-1)`, an exact integrator.
fn c_mlp() -> Iir<f64, 4> {
    let lag = Biquad::first_order([1.0, 1.0], [1.0, -0.52]).unwrap();
    let int = Biquad::first_order([1.0, -1.14 / 1.86], [1.0, -1.0]).unwrap();
    Iir::from_sections(1.86, &[lag, int]).unwrap()
}

/// Channel at harmonic `h` of 200 samples, `λ`, `θ` (constants computed in f64, as a design).
fn channel(h: u32, lambda: f64, theta: f64) -> AfcChannel<f64> {
    AfcChannel::from_period(h, 200, lambda * theta.cos(), lambda * theta.sin()).unwrap()
}

fn ch_5um() -> ChCoefficients<f64> {
    ChCoefficients::from_ch(2.10e-2, 1.47e-1, 4.29e-3).unwrap()
}

type Miso = MisoController<f64, 2, 4, 4, 1, 2>;

/// Two actuators (`C_mlp`, identity notches, limits ±10 and ±1) with the AFC-DISO paper's
/// previous scheme (a shared bank at the controller inputs) or the proposed one (a bank per
/// actuator before its notches).
fn miso(proposed: bool) -> Miso {
    let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    let (a, b) = (channel(1, 2.5e-3, 0.2), channel(3, 2.5e-3, -0.4));
    let chain = |lim: f64, ch: AfcChannel<f64>| {
        let c =
            ActuatorChain::new(c_mlp(), n).with_limit(Some(Saturation::new(-lim, lim).unwrap()));
        if proposed {
            c.with_bank(AfcBank::new(&[ch]).unwrap(), Injection::BeforeNotch)
        } else {
            c
        }
    };
    let shared = if proposed {
        AfcBank::empty()
    } else {
        AfcBank::new(&[a, b]).unwrap()
    };
    Miso::new(
        &[chain(10.0, a), chain(1.0, b)],
        shared,
        Injection::ControllerInput,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn biquad_non_finite_is_zero_state_finite_and_reset_is_fresh((bad, good) in bad_then_good()) {
        let bq = resonator();
        let (mut s, mut z) = (Df2tState::default(), Df2tState::default());
        for &x in &bad {
            let y = bq.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
            prop_assert_eq!(y.to_bits(), bq.process(&mut z, zeroed(x)).to_bits());
        }
        s.reset();
        let mut fresh = Df2tState::default();
        for &x in &good {
            prop_assert_eq!(bq.process(&mut s, x).to_bits(), bq.process(&mut fresh, x).to_bits());
        }
    }

    #[test]
    fn biquad_f32_state_and_output_stay_finite(xs in prop::collection::vec(sample32(), 1..64)) {
        let bq: Biquad<f32> = resonator().cast().unwrap();
        let mut s = Df2tState::default();
        for &x in &xs {
            let y = bq.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
        }
    }

    #[test]
    fn sos_cascade_non_finite_is_zero_state_finite_and_reset_is_fresh((bad, good) in bad_then_good()) {
        let sos = SosCascade::new(2.0, [resonator(), resonator(), Biquad::identity()]).unwrap();
        let (mut s, mut z) = (SosState::default(), SosState::default());
        for &x in &bad {
            let y = sos.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
            prop_assert_eq!(y.to_bits(), sos.process(&mut z, zeroed(x)).to_bits());
        }
        s.reset();
        let mut fresh = SosState::default();
        for &x in &good {
            prop_assert_eq!(sos.process(&mut s, x).to_bits(), sos.process(&mut fresh, x).to_bits());
        }
    }

    #[test]
    fn iir_c_mlp_non_finite_is_zero_state_finite_and_reset_is_fresh((bad, good) in bad_then_good()) {
        let c = c_mlp();
        let (mut s, mut z): (IirState<f64, 4>, IirState<f64, 4>) = Default::default();
        for &x in &bad {
            let y = c.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
            prop_assert_eq!(y.to_bits(), c.process(&mut z, zeroed(x)).to_bits());
        }
        s.reset();
        let mut fresh = IirState::default();
        for &x in &good {
            prop_assert_eq!(c.process(&mut s, x).to_bits(), c.process(&mut fresh, x).to_bits());
        }
    }

    #[test]
    fn fir_non_finite_is_zero_state_finite_and_reset_is_fresh((bad, good) in bad_then_good()) {
        let f = Fir::new([0.5, -1.0, 2.0, 0.25, 1e3]).unwrap();
        let (mut s, mut z) = (FirState::default(), FirState::default());
        for &x in &bad {
            let y = f.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
            prop_assert_eq!(y.to_bits(), f.process(&mut z, zeroed(x)).to_bits());
        }
        s.reset();
        let mut fresh = FirState::default();
        for &x in &good {
            prop_assert_eq!(f.process(&mut s, x).to_bits(), f.process(&mut fresh, x).to_bits());
        }
    }

    #[test]
    fn saturation_output_is_within_limits_nan_to_clamped_zero(x in sample()) {
        for (lo, hi) in [(-2.0, 3.0), (0.5, 3.0), (-3.0, -0.5)] {
            let s = Saturation::new(lo, hi).unwrap();
            let y = s.process(&mut (), x);
            prop_assert!((lo..=hi).contains(&y));
            let want = if x.is_nan() { 0.0_f64.max(lo).min(hi) } else { x.max(lo).min(hi) };
            prop_assert_eq!(y.to_bits(), want.to_bits());
            prop_assert_eq!(s.apply_flagged(x).1, x.is_nan() || x != y);
        }
    }

    #[test]
    fn afc_channel_non_finite_is_zero_pq_finite_and_reset_is_fresh(
        (bad, good) in bad_then_good(),
        limited in any::<bool>(),
    ) {
        let mut ch = channel(3, 2.5e-3, 0.7);
        if limited {
            ch = ch.with_learning(ch.learning().with_max_amplitude(50.0).unwrap());
        }
        let (mut s, mut z) = (AfcChannelState::new(), AfcChannelState::new());
        for &e in &bad {
            let u = ch.process(&mut s, e);
            prop_assert!(u.is_finite() && s.p().is_finite() && s.q().is_finite());
            if limited {
                prop_assert!(s.amplitude() <= 50.0 * (1.0 + 1e-12));
            }
            prop_assert_eq!(u.to_bits(), ch.process(&mut z, zeroed(e)).to_bits());
        }
        s = AfcChannelState::default();
        let mut fresh = AfcChannelState::new();
        for &e in &good {
            prop_assert_eq!(ch.process(&mut s, e).to_bits(), ch.process(&mut fresh, e).to_bits());
        }
        prop_assert_eq!(s, fresh);
    }

    #[test]
    fn afc_bank_non_finite_is_zero_pq_finite_and_reset_is_fresh((bad, good) in bad_then_good()) {
        let bank = AfcBank::<f64, 3>::new(&[
            channel(1, 2.5e-3, 0.1),
            channel(3, 2.5e-3, 1.1),
            channel(5, 2.5e-3, -2.0),
        ]).unwrap();
        let (mut s, mut z) = (AfcBankState::new(), AfcBankState::new());
        for &e in &bad {
            let u = bank.process(&mut s, e);
            prop_assert!(u.is_finite());
            prop_assert!(s.is_finite());
            prop_assert_eq!(u.to_bits(), bank.process(&mut z, zeroed(e)).to_bits());
        }
        s = AfcBankState::default();
        let mut fresh = AfcBankState::new();
        for &e in &good {
            prop_assert_eq!(bank.process(&mut s, e).to_bits(), bank.process(&mut fresh, e).to_bits());
        }
    }

    #[test]
    fn miso_controller_commands_within_limits_and_reset_is_fresh(
        (bad, good) in bad_then_good(),
        proposed in any::<bool>(),
    ) {
        let ctl = miso(proposed);
        let (mut s, mut z) = (MisoState::new(), MisoState::new());
        for &e in &bad {
            let o = ctl.process(&mut s, e);
            let [u_lp, u_up, ..] = o.commands;
            prop_assert!((-10.0..=10.0).contains(&u_lp) && (-1.0..=1.0).contains(&u_up));
            prop_assert!(o.afc.iter().all(|a| a.is_finite()));
            prop_assert_eq!(o.error_was_finite, e.is_finite());
            prop_assert!(s.is_finite());
            let oz = ctl.process(&mut z, zeroed(e));
            prop_assert_eq!(o.commands.map(f64::to_bits), oz.commands.map(f64::to_bits));
        }
        s.reset();
        let mut fresh = MisoState::new();
        for &e in &good {
            prop_assert_eq!(ctl.process(&mut s, e), ctl.process(&mut fresh, e));
        }
        prop_assert_eq!(s, fresh);
    }

    #[test]
    fn hysteresis_compensator_non_finite_is_no_motion_and_state_bounded(
        rs in prop::collection::vec(sample(), 1..64),
    ) {
        let k = ch_5um();
        let bound = k.w_h_bound();
        let c = HysteresisCompensator::new(k);
        let mut s = HysteresisCompensatorState::new(0.0);
        let mut held = HysteresisCompensatorState::new(0.0);
        let mut last = 0.0;
        for &r in &rs {
            let u = c.process(&mut s, r);
            prop_assert!(u.is_finite());
            prop_assert!(s.w_h().is_finite() && s.w_h().abs() <= bound);
            if r.is_finite() {
                last = r;
            }
            prop_assert_eq!(u.to_bits(), c.process(&mut held, last).to_bits());
        }
    }

    #[test]
    fn hysteresis_compensator_refuses_non_finite_proposals_and_keeps_last_valid(
        a in sample(), b in sample(), g in sample(),
    ) {
        let mut c = HysteresisCompensator::new(ch_5um());
        let mut s = HysteresisCompensatorState::new(0.0);
        let before = c.coefficients();
        let st = c.propose(&mut s, a, b, g);
        if !(a.is_finite() && b.is_finite() && g.is_finite()) {
            let refused = matches!(st, CompensatorStatus::HoldingLastValid { .. });
            prop_assert!(refused);
            prop_assert_eq!(c.coefficients(), before);
        }
        prop_assert!(c.process(&mut s, 1.0).is_finite());
    }

    #[test]
    fn ptos_output_is_finite_within_limit_non_finite_gives_zero(e in sample(), v in sample(), g in sample()) {
        let p = Ptos::new(4.0e3, 60.0, 2.0e5, 3.0).unwrap();
        for u in [p.process(&mut (), (e, v)), p.output_with_feedthrough(e, v, g)] {
            prop_assert!(u.is_finite() && u.abs() <= 3.0);
            if !(e.is_finite() && v.is_finite()) {
                prop_assert_eq!(u, 0.0);
            }
        }
        prop_assert!(p.target_velocity(e).is_finite());
    }

    #[test]
    fn playback_refuses_non_finite_tables_and_keeps_the_last_valid(
        tables in prop::collection::vec(prop::collection::vec(sample(), 0..12), 1..8),
    ) {
        let mut p = Playback::<f64, 8>::new(&[1.0, 2.0]).unwrap();
        let mut valid: Vec<f64> = vec![1.0, 2.0];
        for t in &tables {
            let ok = !t.is_empty() && t.len() <= 8 && t.iter().all(|v| v.is_finite());
            prop_assert_eq!(p.load(t).is_ok(), ok);
            if ok {
                valid = t.clone();
            }
            let mut s = PlaybackState::default();
            for i in 0..2 * valid.len() {
                let y = p.process(&mut s, ());
                prop_assert!(y.is_finite());
                prop_assert_eq!(y.to_bits(), valid[i % valid.len()].to_bits());
            }
        }
    }
}

/// Found by the property above: `c·|e|` overflowed for `e = f64::MAX`, so `f(e)` was `+inf`
/// (the command was still clipped to `ū`). Fixed in `Ptos::target_velocity`.
#[test]
fn ptos_target_velocity_is_finite_at_f64_max() {
    let p = Ptos::new(4.0e3, 60.0, 2.0e5, 3.0).unwrap();
    for e in [f64::MAX, -f64::MAX, 1e300] {
        let f = p.target_velocity(e);
        assert!(f.is_finite() && f.signum() == e.signum(), "f({e}) = {f}");
    }
    assert!(p.target_velocity(1e300) > p.target_velocity(1e299));
}

/// Found by the `afc_channel` fuzz target: with `p`, `q` near `f32::MAX` (errors of ~3e38),
/// `u = p c + q s` overflowed although `p` and `q` were finite. Fixed in `AfcChannel` (an update
/// whose output is not finite resets `p`, `q`).
#[test]
fn afc_channel_output_stays_finite_with_coefficients_near_f32_max() {
    let ch = AfcChannel::<f32>::from_period(1, 4, 0.90386367 * 0.6, -0.90386367 * 0.8).unwrap();
    let mut s = AfcChannelState::new();
    for e in [
        -2.6199872e20_f32,
        -5.208492e20,
        -3.0290759e38,
        f32::NAN,
        3.8518597e-34,
        f32::NAN,
        -1.7014636e38,
        2.21e-43,
    ] {
        let u = ch.process(&mut s, e);
        assert!(
            u.is_finite() && s.p().is_finite() && s.q().is_finite(),
            "{u} {s:?}"
        );
    }
}

/// Found by hysteresis' `lowpass_non_finite_is_zero_and_reset_is_fresh` property: after inputs
/// of `f64::MAX` the registers of a low-pass are finite but their sum overflows, and the cold
/// path of `process` (taken for a NaN input) checked a stricter sum than the fast path (taken
/// for 0), so NaN was not processed as 0. Both paths now check the same sum.
#[test]
fn non_finite_input_is_zero_with_registers_near_f64_max() {
    let lp = Biquad::first_order([0.5, 0.5], [1.0, -0.9]).unwrap();
    let sos = SosCascade::new(1.0, [lp, lp]).unwrap();
    let (mut s, mut z) = (Df2tState::default(), Df2tState::default());
    let (mut c, mut cz) = (SosState::default(), SosState::default());
    let m = f64::MAX;
    for x in [m, m, m, m, f64::NAN, f64::INFINITY, 1.0] {
        let x0 = if x.is_finite() { x } else { 0.0 };
        let (y, y0) = (lp.process(&mut s, x), lp.process(&mut z, x0));
        assert_eq!(y.to_bits(), y0.to_bits(), "biquad, x = {x}");
        assert!(y.is_finite() && s.is_finite());
        let (y, y0) = (sos.process(&mut c, x), sos.process(&mut cz, x0));
        assert_eq!(y.to_bits(), y0.to_bits(), "cascade, x = {x}");
        assert!(y.is_finite() && c.is_finite());
    }
}
