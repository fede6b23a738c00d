//! Item 2 of the reliability issue, for the run-time DSA controller (`dcf::runtime`): any
//! `(r, y)` sequence mixing finite, huge, NaN and ±inf samples leaves the state finite and the
//! applied inputs finite and within `±ū₁`, `±ū₂` (module docs, "Non-finite samples": a
//! non-finite `r` is replaced by the last finite one, a non-finite `y` by the observer's
//! prediction; an update that would overflow resets the state and outputs `u = 0`). The
//! documented reset is `DsaState::default()`, after which the controller behaves bit for bit
//! like a fresh one; the non-finite-`r` rule is checked as an equivalence with the held
//! sequence.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use dcf::design::TwoDofDesign;
use dcf::{DsaController, DsaState};
use proptest::prelude::*;
use std::sync::OnceLock;

const TS: f64 = 2e-4;

/// The paper's design at 5 kHz and its input limits `[ū₁, ū₂]` (V).
fn controller() -> (DsaController<f64>, [f64; 2]) {
    static C: OnceLock<(DsaController<f64>, [f64; 2])> = OnceLock::new();
    *C.get_or_init(|| {
        let raw = TwoDofDesign::paper()
            .unwrap()
            .runtime_coefficients(TS)
            .unwrap();
        (DsaController::new(&raw, 15.0, 20.0).unwrap(), raw.u_max)
    })
}

fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -40.0..40.0_f64,
        2 => prop_oneof![1e150..1e300_f64, -1e300..-1e150_f64],
        1 => Just(f64::MAX),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn dsa_controller_state_finite_inputs_within_limits_and_reset_is_fresh(
        bad in prop::collection::vec((sample(), sample()), 1..64),
        good in prop::collection::vec((-20.0..20.0_f64, -20.0..20.0_f64), 1..64),
    ) {
        let (c, [u1max, u2max]) = controller();
        let mut st = DsaState::default();
        for &(r, y) in &bad {
            let o = c.process(&mut st, (r, y));
            prop_assert!(o.u1.is_finite() && o.u1.abs() <= u1max);
            prop_assert!(o.u2.is_finite() && o.u2.abs() <= u2max);
            prop_assert!(o.lm_velocity.is_finite());
            prop_assert!(st.pre_state().iter().all(|v| v.is_finite()));
        }
        st = DsaState::default();
        let mut fresh = DsaState::default();
        for &(r, y) in &good {
            prop_assert_eq!(c.process(&mut st, (r, y)), c.process(&mut fresh, (r, y)));
        }
        prop_assert_eq!(st, fresh);
    }

    #[test]
    fn dsa_controller_non_finite_reference_is_the_last_finite_one(
        ticks in prop::collection::vec((sample(), -20.0..20.0_f64), 1..64),
    ) {
        let (c, _) = controller();
        let (mut a, mut b) = (DsaState::default(), DsaState::default());
        let mut last = 0.0;
        for &(r, y) in &ticks {
            if r.is_finite() {
                last = r;
            }
            prop_assert_eq!(c.process(&mut a, (r, y)), c.process(&mut b, (last, y)));
        }
    }
}
