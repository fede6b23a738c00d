//! Tests of the MISO controller: the block diagram against a manual composition of its parts
//! for every injection point and 1–3 actuators, the anti-windup (bank freeze, conditional
//! integration), the non-finite policy once per tick, casting between float types.

extern crate std;

use super::*;
use crate::afc::{AfcChannel, AfcLearning, Oscillator};
use crate::biquad::Biquad;
use std::vec::Vec;

/// `1.86 (1 + z^-1)/(1 − 0.52 z^-1) · (1 − 0.6129 z^-1)/(1 − z^-1)`: the shape of the
/// AFC-DISO paper's `C_mlp` after its cancellation (an integrator, a lag).
fn integrating_controller<const C: usize>(gain: f64) -> SosCascade<f64, C> {
    let lag = Biquad::first_order([1.0, 1.0], [1.0, -0.52]).unwrap();
    let int = Biquad::first_order([1.0, -1.14 / 1.86], [1.0, -1.0]).unwrap();
    SosCascade::from_sections(gain, &[lag, int]).unwrap()
}

fn notch<const N: usize>(w: f64) -> SosCascade<f64, N> {
    let r = 0.95_f64;
    let s = Biquad::new(
        [0.9, -2.0 * 0.9 * w.cos(), 0.9],
        [1.0, -2.0 * r * w.cos(), r * r],
    )
    .unwrap();
    SosCascade::from_sections(1.0, &[s, s]).unwrap()
}

fn bank<const N: usize>(harmonics: &[u32], lambda: f64) -> AfcBank<f64, N> {
    let ch: Vec<AfcChannel<f64>> = harmonics
        .iter()
        .map(|&h| {
            let theta = -0.3 * f64::from(h);
            AfcChannel::new(
                Oscillator::new(h, 200).unwrap(),
                AfcLearning::new(lambda * theta.cos(), lambda * theta.sin()).unwrap(),
            )
        })
        .collect();
    AfcBank::new(&ch).unwrap()
}

fn error(k: usize) -> f64 {
    (k as f64 * 0.031).sin() + 0.3 * (k as f64 * 0.47).cos()
}

type Ctl = MisoController<f64, 3, 2, 2, 3, 4>;

/// The controller against its parts run by hand (each block's own checked `process`/`tick`):
/// shared bank at the controller inputs or before the notches, own banks at either point,
/// one to three actuators. Bit-identical.
#[test]
fn tick_equals_the_block_diagram_composed_by_hand() {
    for (n_act, shared_at, own_at) in [
        (2, Injection::ControllerInput, Injection::BeforeNotch),
        (2, Injection::BeforeNotch, Injection::ControllerInput),
        (1, Injection::ControllerInput, Injection::ControllerInput),
        (3, Injection::BeforeNotch, Injection::BeforeNotch),
    ] {
        let chains: Vec<ActuatorChain<f64, 2, 2, 3>> = (0..n_act)
            .map(|i| {
                ActuatorChain::new(
                    integrating_controller(1.0 + i as f64),
                    notch(0.4 + 0.3 * i as f64),
                )
                .with_bank(bank(&[1, 3, 7][..=i.min(2)], 2e-3), own_at)
            })
            .collect();
        let shared = bank::<4>(&[1, 3, 5, 7], 2.5e-3);
        let ctl = Ctl::new(&chains, shared, shared_at).unwrap();
        let mut st = ctl.new_state();
        // the parts
        let mut s_shared = crate::afc::AfcBankState::new();
        let mut parts: Vec<_> = chains
            .iter()
            .map(|_| {
                (
                    SosState::default(),
                    SosState::default(),
                    crate::afc::AfcBankState::new(),
                )
            })
            .collect();
        for k in 0..3000 {
            let e = error(k);
            let out = ctl.process(&mut st, e);
            let a_s = shared.process(&mut s_shared, e);
            for (i, (chain, (sc, sn, sb))) in chains.iter().zip(parts.iter_mut()).enumerate() {
                let a_i = chain.bank().process(sb, e);
                let at =
                    |inj: Injection, a: f64, want: Injection| if inj == want { a } else { 0.0 };
                // the tick adds both banks' addends first, then to the signal
                let x = e
                    + (at(shared_at, a_s, Injection::ControllerInput)
                        + at(own_at, a_i, Injection::ControllerInput));
                let v = chain.controller().process(sc, x)
                    + (at(shared_at, a_s, Injection::BeforeNotch)
                        + at(own_at, a_i, Injection::BeforeNotch));
                let u = chain.notch().process(sn, v);
                assert_eq!(out.commands[i].to_bits(), u.to_bits(), "k {k} actuator {i}");
                assert_eq!(out.afc[i], a_s + a_i);
            }
            assert!(out.error_was_finite && !out.saturated.iter().any(|&s| s));
        }
    }
}

/// A bank that drives a clipped actuator does not learn in the next tick: the shared bank
/// when any actuator clipped, an own bank when its own actuator did; the others learn.
#[test]
fn banks_freeze_for_the_tick_after_their_actuator_clipped() {
    let lim = Saturation::new(-0.5, 0.5).unwrap();
    let a = ActuatorChain::new(integrating_controller::<2>(1.0), notch::<2>(0.4))
        .with_bank(bank(&[1], 2e-3), Injection::BeforeNotch)
        .with_limit(Some(lim))
        .with_anti_windup(false);
    let b = ActuatorChain::new(integrating_controller(0.01), notch(0.7))
        .with_bank(bank(&[3], 2e-3), Injection::BeforeNotch);
    let ctl = Ctl::new(&[a, b], bank(&[5], 2e-3), Injection::ControllerInput).unwrap();
    let mut st = ctl.new_state();
    let mut clipped_seen = false;
    for k in 0..2000 {
        let e = 3.0 * error(k);
        let was = [st.saturated(0).unwrap(), st.saturated(1).unwrap()];
        let before = st;
        let out = ctl.process(&mut st, e);
        let moved = |x: Option<(f64, f64)>, y: Option<(f64, f64)>| x != y;
        let own0 = moved(
            st.chain(0).unwrap().bank().coefficients(0),
            before.chain(0).unwrap().bank().coefficients(0),
        );
        let own1 = moved(
            st.chain(1).unwrap().bank().coefficients(0),
            before.chain(1).unwrap().bank().coefficients(0),
        );
        let shared = moved(
            st.shared_bank().coefficients(0),
            before.shared_bank().coefficients(0),
        );
        assert_eq!(own0, !was[0], "k {k}");
        assert_eq!(own1, !was[1], "k {k}");
        assert_eq!(shared, !(was[0] || was[1]), "k {k}");
        assert!(out.commands[0].abs() <= 0.5);
        clipped_seen |= out.saturated[0];
    }
    assert!(clipped_seen);
}

/// Conditional integration: under a constant error an integrating controller's command sits
/// at the limit and its state stops growing; without it the state winds up and the command
/// stays clipped long after the error reverses. A run that never clips is bit-identical with
/// and without the mechanism.
#[test]
fn conditional_integration_stops_the_integrator_at_the_limit() {
    let lim = Saturation::new(-2.0, 2.0).unwrap();
    let make = |aw: bool| {
        let ch = ActuatorChain::new(
            integrating_controller::<2>(0.5),
            SosCascade::<f64, 2>::identity(),
        )
        .with_limit(Some(lim))
        .with_anti_windup(aw);
        MisoController::<f64, 1, 2, 2, 0, 0>::new(
            &[ch],
            AfcBank::empty(),
            Injection::ControllerInput,
        )
        .unwrap()
    };
    let (on, off) = (make(true), make(false));
    let (mut s_on, mut s_off) = (on.new_state(), off.new_state());
    for _ in 0..500 {
        on.process(&mut s_on, 1.0);
        off.process(&mut s_off, 1.0);
    }
    let reg = |s: &MisoState<f64, 1, 2, 2, 0, 0>| s.chain(0).unwrap().controller().max_abs();
    assert!(reg(&s_on) < 10.0, "{}", reg(&s_on));
    assert!(reg(&s_off) > 100.0, "{}", reg(&s_off));
    // reverse the error: the clamped loop leaves the limit at once, the wound-up one does not
    let (mut k_on, mut k_off) = (None, None);
    for k in 0..500 {
        if on.process(&mut s_on, -1.0).commands[0] < 2.0 && k_on.is_none() {
            k_on = Some(k);
        }
        if off.process(&mut s_off, -1.0).commands[0] < 2.0 && k_off.is_none() {
            k_off = Some(k);
        }
    }
    assert!(
        k_on.unwrap() <= 2 && k_off.unwrap() > 50,
        "{k_on:?} {k_off:?}"
    );
    // never clipped: identical
    let (mut a, mut b) = (on.new_state(), off.new_state());
    for k in 0..2000 {
        let e = 0.01 * error(k);
        assert_eq!(on.process(&mut a, e), off.process(&mut b, e));
    }
}

/// A NaN/±inf error is processed as 0 and flagged; an overflow clears every state and the
/// tick commands the limit-clamped 0; state and commands always finite.
#[test]
fn non_finite_error_is_zero_and_overflow_clears_the_state() {
    let a = ActuatorChain::new(integrating_controller::<2>(1.0), notch::<2>(0.4))
        .with_bank(bank(&[1, 3], 2e-3), Injection::BeforeNotch)
        .with_limit(Some(Saturation::new(0.25, 3.0).unwrap()));
    let b = ActuatorChain::new(integrating_controller(2.0), notch(0.7));
    let ctl = Ctl::new(&[a, b], bank(&[1, 5], 2e-3), Injection::ControllerInput).unwrap();
    let (mut st, mut zeroed) = (ctl.new_state(), ctl.new_state());
    for k in 0..400 {
        let e = match k % 50 {
            7 => f64::NAN,
            8 => f64::INFINITY,
            9 => f64::NEG_INFINITY,
            _ => error(k),
        };
        let out = ctl.process(&mut st, e);
        let want = ctl.process(&mut zeroed, if e.is_finite() { e } else { 0.0 });
        assert_eq!(out.commands, want.commands);
        assert_eq!(out.error_was_finite, e.is_finite());
    }
    let mut st = ctl.new_state();
    for _ in 0..5 {
        let out = ctl.process(&mut st, f64::MAX);
        assert!(st.is_finite() && out.commands.iter().all(|u| u.is_finite()));
    }
    // the overflow tick: cleared, the clamped zero (0.25 for the first actuator's [0.25, 3])
    let mut st = ctl.new_state();
    let mut overflowed = false;
    for _ in 0..50 {
        let out = ctl.process(&mut st, 1e306);
        if out.afc == [0.0; 3] && out.commands[0] == 0.25 && out.commands[1] == 0.0 {
            overflowed = true;
            assert_eq!(st.chain(1).unwrap().controller(), &SosState::default());
            break;
        }
    }
    assert!(overflowed);
}

/// A design in f64 cast to the firmware's f32 gives the same commands within f32 rounding:
/// the integrator sums one rounding of ≈ 2^-24 relative per tick, so after 5000 ticks the
/// commands may differ by ≈ 5000 · 6e-8 = 3e-4 of their scale; asserted below 1e-3.
#[test]
fn cast_to_f32_gives_the_same_commands_within_f32_rounding() {
    let a = ActuatorChain::new(integrating_controller::<2>(1.0), notch::<2>(0.4));
    let b = ActuatorChain::new(integrating_controller(2.0), notch(0.7));
    let ctl = MisoController::<f64, 2, 2, 2, 0, 4>::new(
        &[a, b],
        bank(&[1, 3, 5, 7], 2.5e-3),
        Injection::ControllerInput,
    )
    .unwrap();
    let c32: MisoController<f32, 2, 2, 2, 0, 4> = ctl.cast().unwrap();
    let (mut s64, mut s32) = (ctl.new_state(), c32.new_state());
    let mut max_rel = 0.0f64;
    for k in 0..5000 {
        let e = error(k);
        let (o64, o32) = (ctl.process(&mut s64, e), c32.process(&mut s32, e as f32));
        for (x, y) in o64.commands.iter().zip(o32.commands) {
            max_rel = max_rel.max((x - f64::from(y)).abs() / x.abs().max(1.0));
        }
    }
    assert!(max_rel < 1e-3, "{max_rel:e}");
    assert!(ctl.cast::<f32, 1, 2, 2, 0, 4>().is_none());
}

#[test]
fn construction_errors_name_the_value_and_the_rule() {
    use std::string::ToString;
    let a = ActuatorChain::new(integrating_controller::<2>(1.0), notch::<2>(0.4));
    let e = MisoController::<f64, 1, 2, 2, 0, 0>::new(
        &[a, a],
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .unwrap_err();
    assert_eq!(
        e,
        MisoError::ActuatorCount {
            actuators: 2,
            capacity: 1
        }
    );
    assert_eq!(
        e.to_string(),
        "a controller needs 1 to 1 actuators, 2 given"
    );
    assert!(MisoController::<f64, 1, 2, 2, 0, 0>::new(
        &[],
        AfcBank::empty(),
        Injection::ControllerInput
    )
    .is_err());
    assert_eq!(
        a.with_stroke(-1.0, 0.05),
        Err(MisoError::NonPositiveStroke { stroke_um: -1.0 })
    );
    assert!(matches!(
        a.with_stroke(f64::NAN, 0.05),
        Err(MisoError::NonFinite {
            what: "stroke_um",
            ..
        })
    ));
    assert!(matches!(
        a.with_stroke(1e308, 1e-308),
        Err(MisoError::LimitNotRepresentable { .. })
    ));
}
