//! Tests of `SosCascade`: composition, frequency response, the non-finite policy once per
//! cascade (fixed and run-time length), blocks equal to samples.

extern crate std;
use super::*;
use crate::kernel::Sample;
use crate::testing::{dft_of_impulse_response, isclose};
use std::vec::Vec;

fn sections() -> [Biquad<f64>; 2] {
    let r1: f64 = 0.9;
    let r2: f64 = 0.7;
    [
        Biquad::new([1.0, 2.0, 1.0], [1.0, -2.0 * r1 * 0.5_f64.cos(), r1 * r1]).unwrap(),
        Biquad::new([0.3, -0.1, 0.05], [1.0, -2.0 * r2 * 1.5_f64.cos(), r2 * r2]).unwrap(),
    ]
}

#[test]
fn sos_output_equals_sections_run_one_after_another_times_gain() {
    let [s0, s1] = sections();
    let sos = SosCascade::new(0.5, [s0, s1]).unwrap();
    let mut st = SosState::default();
    let (mut a, mut b) = (Df2tState::default(), Df2tState::default());
    for k in 0..300 {
        let x = (k as f64 * 0.13).sin() + 0.2;
        let y_ref = 0.5 * s1.process(&mut b, s0.process(&mut a, x));
        assert!(isclose(sos.process(&mut st, x), y_ref, 1e-15, 1e-15));
    }
}

#[test]
fn sos_frequency_response_matches_impulse_response_dft() {
    let sos = SosCascade::new(0.5, sections()).unwrap();
    let mut st = SosState::default();
    let h: Vec<f64> = (0..3000)
        .map(|k| sos.process(&mut st, if k == 0 { 1.0 } else { 0.0 }))
        .collect();
    for i in 0..64 {
        let w = i as f64 * 0.049;
        let hw = sos.freq_response(w);
        assert!((dft_of_impulse_response(&h, w) - hw).norm() <= 1e-10 * hw.norm().max(1e-3));
    }
}

#[test]
fn sos_max_pole_magnitude_is_worst_section() {
    let sos = SosCascade::new(1.0, sections()).unwrap();
    assert!(isclose(sos.max_pole_magnitude(), 0.9, 1e-14, 0.0));
    let empty = SosCascade::<f64, 0>::new(1.0, []).unwrap();
    assert_eq!(empty.max_pole_magnitude(), 0.0);
}

fn check_policy<F: Sample + core::fmt::Debug>(sos: SosCascade<F, 2>, huge: F) {
    let input = |k: usize| F::from((k as f64 * 0.29).sin()).unwrap();
    let (mut st, mut st_ref) = (SosState::default(), SosState::default());
    for k in 0..100 {
        let bad = [F::nan(), F::infinity(), F::neg_infinity()];
        let (x, x_ref) = match k {
            10..=12 => (bad[k - 10], F::zero()),
            _ => (input(k), input(k)),
        };
        assert_eq!(sos.process(&mut st, x), sos.process(&mut st_ref, x_ref));
    }
    let mut st = SosState::default();
    for _ in 0..500 {
        sos.process(&mut st, huge);
        assert!(st.is_finite());
    }
    let mut st = SosState::default();
    let mut reset = false;
    for _ in 0..500 {
        sos.process(&mut st, F::max_value());
        assert!(st.is_finite());
        if st == SosState::default() {
            reset = true;
            break;
        }
    }
    assert!(reset);
    let mut fresh = SosState::default();
    for k in 0..50 {
        assert_eq!(
            sos.process(&mut st, input(k)),
            sos.process(&mut fresh, input(k))
        );
    }
}

#[test]
fn sos_non_finite_input_is_zero_and_overflow_resets_f64() {
    check_policy(SosCascade::new(0.5, sections()).unwrap(), 1e300);
}

#[test]
fn sos_non_finite_input_is_zero_and_overflow_resets_f32() {
    let [a, b] = sections();
    let sos = SosCascade::new(0.5_f32, [a.cast().unwrap(), b.cast().unwrap()]).unwrap();
    check_policy(sos, 1e38);
}

/// A cascade using fewer sections than its capacity runs the in-place path; it gives exactly
/// the outputs of the full-capacity type on the same sections, NaN and overflow included.
#[test]
fn sos_partial_capacity_equals_full_capacity_bit_for_bit() {
    let [a, b] = sections();
    let full = SosCascade::new(0.5, [a, b]).unwrap();
    let part = SosCascade::<f64, 5>::from_sections(0.5, &[a, b]).unwrap();
    let (mut sf, mut sp) = (SosState::default(), SosState::default());
    for k in 0..400 {
        let x = match k % 97 {
            0 => f64::NAN,
            1 => f64::NEG_INFINITY,
            2 => f64::MAX,
            _ => (k as f64 * 0.37).sin(),
        };
        assert_eq!(
            full.process(&mut sf, x).to_bits(),
            part.process(&mut sp, x).to_bits()
        );
        assert_eq!(sf.sections(), &sp.sections()[..2]);
    }
    assert_eq!(part.len(), 2);
    assert!(SosCascade::<f64, 1>::from_sections(1.0, &[a, b]).is_err());
}

/// `process_block` equals `process` sample by sample, bit for bit, for cascades whose last
/// section has feedback (final states checked only) and not (outputs summed), unit and
/// non-unit gain, no section at all, and blocks carrying NaN, ±inf and overflowing samples.
#[test]
fn sos_block_equals_sample_by_sample_including_non_finite_samples() {
    let [a, b] = sections();
    let fir = Biquad::new([0.5, 0.25, 0.125], [1.0, 0.0, 0.0]).unwrap();
    let cascades: [SosCascade<f64, 3>; 5] = [
        SosCascade::from_sections(1.0, &[a, b]).unwrap(),
        SosCascade::from_sections(2.5, &[a, b, a]).unwrap(),
        SosCascade::from_sections(0.5, &[a, fir]).unwrap(),
        SosCascade::from_sections(1.0, &[b]).unwrap(),
        SosCascade::from_sections(3.0, &[]).unwrap(),
    ];
    for (ci, sos) in cascades.iter().enumerate() {
        let (mut s_block, mut s_ref) = (SosState::default(), SosState::default());
        let mut k = 0usize;
        for len in [1usize, 2, 5, 64, 63] {
            let x: Vec<f64> = (0..len)
                .map(|_| {
                    k += 1;
                    match (k * 7919) % 53 {
                        0 => f64::NAN,
                        1 => f64::INFINITY,
                        2 => 1e300,
                        _ => ((k as f64) * 0.3).sin(),
                    }
                })
                .collect();
            let mut y = std::vec![0.0; len];
            sos.process_block(&mut s_block, &x, &mut y);
            let y_ref: Vec<f64> = x.iter().map(|&v| sos.process(&mut s_ref, v)).collect();
            assert_eq!(
                y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                y_ref.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "cascade {ci}, block of {len}"
            );
            assert_eq!(s_block, s_ref, "cascade {ci}");
        }
    }
}

#[test]
fn sos_step_reports_the_register_sum_and_zero_input_output_leaves_state() {
    let sos = SosCascade::new(2.0, sections()).unwrap();
    let mut s = SosState::default();
    let (y, check) = sos.process_unchecked(&mut s, 1.0);
    let sum: f64 = s
        .sections()
        .iter()
        .map(|r| r.registers().iter().sum::<f64>())
        .sum();
    assert_eq!(check, sum);
    assert_eq!(y, 2.0 * 0.3); // b0 of both sections times the gain, from rest
    let before = s;
    let z = sos.zero_input_output(&s);
    assert_eq!(s, before);
    let mut t = s;
    assert_eq!(z, sos.process_unchecked(&mut t, 0.0).0);
}

#[test]
fn sos_stable_constructor_rejects_unit_circle_poles_and_cast_keeps_sections() {
    let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    assert_eq!(
        SosCascade::<f64, 2>::from_stable_sections(1.0, &[sections()[0], int]),
        Err(FilterError::UnstablePole {
            section: 1,
            magnitude: 1.0
        })
    );
    let sos = SosCascade::new(0.5, sections()).unwrap();
    let wide: SosCascade<f32, 8> = sos.cast().unwrap();
    assert_eq!(wide.len(), 2);
    assert!(sos.cast::<f32, 1>().is_none());
}
