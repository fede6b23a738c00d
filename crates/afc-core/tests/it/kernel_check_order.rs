//! The Arm cascade kernel (`src/kernel/arm.rs`) orders the non-finite policy differently from
//! the portable tick: it tests the input once at entry (a non-finite one goes to the portable
//! tick with the state untouched), stores each section's new state as it goes, and tests the
//! sum of the new registers once at the end (a failure resets the state and outputs 0). The
//! portable tick keeps the new state until its one test of the sum passes and otherwise reruns
//! from the old state with the input made finite. This test is the argument that the two are
//! the same function, run on the host over many sequences: a Rust model of the kernel's order
//! against `afc_core::kernel::portable::cascade_tick`, outputs and every register by their
//! bits. (The kernel's instructions against the portable Rust are compared on the core by the
//! firmware's `kernel_check` lines.)

use super::reliability_runtime::sample32;
use afc_core::kernel::portable;
use afc_core::{Biquad, Df2tState, SosCascade, SosState};
use proptest::prelude::*;

/// The kernel's order, in Rust, on its own copy `states` of the cascade state; `same_state`
/// is a `SosState` equal to `states` (the test checks that every tick), which the entry
/// branch hands to the portable tick.
fn kernel_order<const N: usize>(
    cascade: &SosCascade<f32, N>,
    states: &mut [Df2tState<f32>; N],
    mut same_state: SosState<f32, N>,
    x: f32,
) -> f32 {
    if !x.is_finite() {
        // the kernel's entry branch: the portable tick from the untouched state
        let y = portable::cascade_tick(cascade, &mut same_state, x);
        for (st, p) in states.iter_mut().zip(same_state.sections()) {
            *st = *p;
        }
        return y;
    }
    let mut y = x;
    let mut sum: Option<f32> = None;
    for (section, st) in cascade.sections().iter().zip(states.iter_mut()) {
        let (out, new) = portable::df2t(section, *st, y);
        *st = new; // stored as it goes
        y = out;
        let [s1, s2] = new.registers();
        sum = Some(match sum {
            None => s1 + s2,
            Some(c) => c + (s1 + s2),
        });
    }
    if sum.unwrap_or(y).is_finite() {
        y
    } else {
        *states = [Df2tState::default(); N];
        0.0
    }
}

/// A section with poles inside the unit circle, or an integrator, or a large gain: random
/// but always a valid `Biquad`.
fn section() -> impl Strategy<Value = Biquad<f32>> {
    (
        0.0..0.99_f32,
        0.0..3.1_f32,
        -2.0..2.0_f32,
        -2.0..2.0_f32,
        0..4_u8,
    )
        .prop_map(|(r, w, b1, b2, kind)| {
            let stable = Biquad::new([1.0, b1, b2], [1.0, -2.0 * r * w.cos(), r * r]);
            match kind {
                0 => Biquad::first_order([1.0, 0.0], [1.0, -1.0]),
                1 => Biquad::new([1.0e20, b1, b2], [1.0, -2.0 * r * w.cos(), r * r]),
                _ => stable,
            }
            .unwrap_or_default()
        })
}

fn check<const N: usize>(sections: &[Biquad<f32>], xs: &[f32]) -> Result<(), TestCaseError> {
    let Ok(cascade) = SosCascade::<f32, N>::from_sections(1.0, sections.get(..N).unwrap_or(&[]))
    else {
        return Ok(());
    };
    let mut portable_state = SosState::default();
    let mut kernel_states = [Df2tState::default(); N];
    for (k, &x) in xs.iter().enumerate() {
        let before = portable_state;
        let want = portable::cascade_tick(&cascade, &mut portable_state, x);
        let got = kernel_order(&cascade, &mut kernel_states, before, x);
        prop_assert_eq!(got.to_bits(), want.to_bits(), "tick {}, x = {}", k, x);
        for (a, b) in kernel_states.iter().zip(portable_state.sections()) {
            let (ra, rb) = (a.registers(), b.registers());
            prop_assert_eq!(ra.map(f32::to_bits), rb.map(f32::to_bits), "tick {}", k);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_kernels_order_of_checks_gives_the_portable_ticks_bits(
        sections in prop::collection::vec(section(), 4),
        xs in prop::collection::vec(sample32(), 1..80),
    ) {
        check::<1>(&sections, &xs)?;
        check::<2>(&sections, &xs)?;
        check::<3>(&sections, &xs)?;
        check::<4>(&sections, &xs)?;
    }
}
