//! Item 2 of the reliability issue, for the run-time blocks of `hysteresis`: [`Rls`],
//! [`GainEstimator`], [`FirstOrderLowpass`], [`FilteredRegressor`]. Any input sequence mixing
//! finite, huge, NaN and ±inf samples leaves the state finite; the documented rules:
//! - `Rls::process`: a tick with a non-finite `z` or `φ` is skipped; an update that would leave a
//!   non-finite `θ̂` or `P` is discarded. So non-finite ticks are *automatically* forgotten: the
//!   estimator equals one that never saw them (bit for bit). Huge finite samples are data; the
//!   state stays finite. Recovery to a fresh estimator: `Rls::reset` of the state;
//! - `FirstOrderLowpass`: the `afc-core` biquad policy (non-finite → 0, overflow → reset);
//! - `FilteredRegressor::process`: non-finite `u` or `x` are replaced by their previous values
//!   (no motion that step): bit-identical to the sequence with those values held;
//! - `AdaptiveCompensator::process` (the paper's on-line tick): the command is always finite, the
//!   estimate and `ŵ_h` stay finite; a non-finite `r` or `x` is the tick with `r` or `x` held.

use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use hysteresis::{
    AdaptiveCompensator, FilteredRegressor, FilteredRegressorState, FirstOrderLowpass,
    GainEstimator, Identifier, Rls, RlsConfig, RlsState,
};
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

const CFG: RlsConfig<f64> = RlsConfig {
    lambda: 0.2,
    r0: 1.7e-3,
    dt: 2e-5,
};

fn rls() -> Rls<f64, 3> {
    Rls::new([1e-2, 1e-1, 1.5e-3], [1e-4; 3], CFG).unwrap()
}

fn finite_rls(r: &RlsState<f64, 3>) -> bool {
    r.theta().iter().all(|v| v.is_finite())
        && r.covariance().iter().flatten().all(|v| v.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn rls_state_finite_and_non_finite_ticks_are_forgotten(
        ticks in prop::collection::vec((prop::array::uniform3(sample()), sample()), 1..64),
    ) {
        let rls = rls();
        let (mut a, mut b) = (rls.initial_state(), rls.initial_state());
        for &(phi, z) in &ticks {
            let eps = rls.process(&mut a, (phi, z));
            prop_assert!(eps.is_finite() && finite_rls(&a));
            if z.is_finite() && phi.iter().all(|v| v.is_finite()) {
                rls.process(&mut b, (phi, z));
            } else {
                prop_assert_eq!(eps, 0.0);
            }
            prop_assert_eq!(a, b);
        }
    }

    #[test]
    fn rls_reconstructed_behaves_as_fresh(
        bad in prop::collection::vec((prop::array::uniform3(sample()), sample()), 1..32),
        good in prop::collection::vec((prop::array::uniform3(-5.0..5.0_f64), -5.0..5.0_f64), 1..32),
    ) {
        let rls = rls();
        let mut a = rls.initial_state();
        for &(phi, z) in &bad {
            rls.process(&mut a, (phi, z));
        }
        prop_assert!(finite_rls(&a));
        // the documented recovery: the state reset to the estimator's initial values
        rls.reset(&mut a);
        let mut fresh = rls.initial_state();
        for &(phi, z) in &good {
            prop_assert_eq!(
                rls.process(&mut a, (phi, z)).to_bits(),
                rls.process(&mut fresh, (phi, z)).to_bits()
            );
        }
        prop_assert_eq!(a, fresh);
    }

    #[test]
    fn gain_estimator_stays_finite(ticks in prop::collection::vec((sample(), sample()), 1..64)) {
        let g = GainEstimator::new(0.1, 1e-3, RlsConfig { lambda: 0.5, r0: 1.0, dt: 2e-5 }).unwrap();
        let mut s = g.initial_state();
        for &(u, x) in &ticks {
            prop_assert!(g.process(&mut s, (u, x)).is_finite());
        }
    }

    #[test]
    fn lowpass_non_finite_is_zero_and_reset_is_fresh(
        bad in prop::collection::vec(sample(), 1..64),
        good in prop::collection::vec(-10.0..10.0_f64, 1..32),
    ) {
        let lp = FirstOrderLowpass::new(2500.0, 2e-5).unwrap();
        let (mut s, mut z) = (afc_core::Df2tState::default(), afc_core::Df2tState::default());
        for &x in &bad {
            let y = lp.process(&mut s, x);
            prop_assert!(y.is_finite() && s.is_finite());
            let x0 = if x.is_finite() { x } else { 0.0 };
            prop_assert_eq!(y.to_bits(), lp.process(&mut z, x0).to_bits());
        }
        s.reset();
        let mut fresh = afc_core::Df2tState::default();
        for &x in &good {
            prop_assert_eq!(lp.process(&mut s, x).to_bits(), lp.process(&mut fresh, x).to_bits());
        }
    }

    #[test]
    fn filtered_regressor_holds_previous_values_for_non_finite_and_stays_finite(
        ticks in prop::collection::vec((sample(), sample()), 1..64),
    ) {
        let reg = FilteredRegressor::new(2500.0, 2e-5).unwrap();
        let (mut a, mut b) = (FilteredRegressorState::default(), FilteredRegressorState::default());
        let (mut u_prev, mut x_prev) = (0.0, 0.0);
        for &(u, x) in &ticks {
            let fa = reg.process(&mut a, (u, x));
            prop_assert!(fa.z.is_finite() && fa.phi.iter().all(|v| v.is_finite()));
            if u.is_finite() {
                u_prev = u;
            }
            if x.is_finite() {
                x_prev = x;
            }
            let fb = reg.process(&mut b, (u_prev, x_prev));
            prop_assert_eq!(fa, fb);
        }
    }

    #[test]
    fn adaptive_compensator_command_finite_and_non_finite_samples_are_held(
        ticks in prop::collection::vec((sample(), sample()), 1..64),
        every in 1..5_u32,
    ) {
        let theta0 = [1e-2, 1e-1, 1.5e-3];
        let comp = HysteresisCompensator::new(
            ChCoefficients::from_ch(theta0[0], theta0[1], theta0[2]).unwrap(),
        );
        let id = Identifier::new(FilteredRegressor::new(2500.0, 2e-5).unwrap(), rls());
        let ad = AdaptiveCompensator::new(comp, id, every).unwrap();
        let (mut a, mut b) = (ad.initial_state(0.0), ad.initial_state(0.0));
        let (mut r_held, mut x_held) = (0.0, 0.0);
        for &(r, x) in &ticks {
            let u = ad.process(&mut a, (r, x));
            prop_assert!(u.is_finite());
            prop_assert!(a.theta().iter().all(|v| v.is_finite()) && a.compensator_state().w_h().is_finite());
            if r.is_finite() {
                r_held = r;
            }
            if x.is_finite() {
                x_held = x;
            }
            prop_assert_eq!(u.to_bits(), ad.process(&mut b, (r_held, x_held)).to_bits());
            prop_assert_eq!(a, b);
        }
    }
}
