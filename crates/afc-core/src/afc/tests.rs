//! Tests of the AFC module: eq. (14) equivalence, the harmonic bank's rotations against
//! independent channels, drift-free phases, convergence, bank switches, non-finite policy,
//! construction errors; f32 and f64.

extern crate std;

use super::*;
use crate::frequency::FrequencyResponse;
use crate::kernel::Sample;
use core::f64::consts::TAU;
use core::fmt::Debug;
use std::{eprintln, vec::Vec};

use crate::testing::afc_diso_paper::{LAMBDA_TABLE5, TABLE5, TABLE6_LOWER, TABLE6_UPPER};

/// xorshift64* in [-1, 1): a reproducible error sequence without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (x as f64) / ((1u64 << 52) as f64) - 1.0
    }
}

fn c<F: Sample>(x: f64) -> F {
    F::from(x).unwrap()
}

/// The learning constants of `λ`, `θ` (rad), computed in `f64` as a host design would.
fn learning<F: Sample>(lambda: f64, theta: f64) -> AfcLearning<F> {
    AfcLearning::new(c(lambda * theta.cos()), c(lambda * theta.sin())).unwrap()
}

fn channel<F: Sample>(h: u32, m: u32, lambda: f64, theta: f64) -> AfcChannel<F> {
    AfcChannel::new(Oscillator::new(h, m).unwrap(), learning(lambda, theta))
}

fn table<F: Sample>(t: &[(u32, f64)], lambda: f64) -> Vec<AfcChannel<F>> {
    t.iter()
        .map(|&(h, deg)| channel(h, 200, lambda, deg.to_radians()))
        .collect()
}

fn table5<F: Sample>() -> AfcBank<F, 11> {
    AfcBank::new(&table(&TABLE5, LAMBDA_TABLE5)).unwrap()
}

/// Direct form I of eq. (14), coefficients computed in `f64` independently of the channel:
/// `b = λ [cos θ, −cos(ωT + θ), 0]`, `a = [1, −2 cos ωT, 1]`.
struct Eq14 {
    b: [f64; 2],
    a1: f64,
    x1: f64,
    y: [f64; 2],
}
impl Eq14 {
    fn new(h: u32, m: u32, lambda: f64, theta: f64) -> Self {
        let wt = TAU * f64::from(h) / f64::from(m);
        Self {
            b: [lambda * theta.cos(), -lambda * (wt + theta).cos()],
            a1: -2.0 * wt.cos(),
            x1: 0.0,
            y: [0.0; 2],
        }
    }
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x1 - self.a1 * self.y[0] - self.y[1];
        self.x1 = x;
        self.y = [y, self.y[0]];
        y
    }
}

// ---------------------------------------------------------------------------------------------
// Eq. (14): the time-varying algorithm equals the LTI filter sample by sample
// ---------------------------------------------------------------------------------------------

fn cases() -> Vec<(u32, u32, f64, f64)> {
    let mut v: Vec<_> = TABLE5
        .iter()
        .map(|&(h, deg)| (h, 200, LAMBDA_TABLE5, deg.to_radians()))
        .collect();
    // large λ, θ in every quadrant, long and odd periods
    v.push((173, 20_000, 0.05, 2.5));
    v.push((7, 97, 0.3, -2.9));
    v.push((1, 2000, 1e-3, 1.2));
    v
}

/// Max |u − u_eq14| / max |u| of a channel on a random error.
fn eq14_mismatch<F: Sample>(h: u32, m: u32, lambda: f64, theta: f64, seed: u64) -> f64 {
    let ch = channel::<F>(h, m, lambda, theta);
    let mut st = AfcChannelState::new();
    let mut lti = Eq14::new(h, m, lambda, theta);
    let mut rng = Rng(seed);
    let (mut max_diff, mut max_u) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let e = rng.next();
        let u_tv = ch.process(&mut st, c(e)).to_f64().unwrap();
        let u_lti = lti.step(e);
        max_diff = max_diff.max((u_tv - u_lti).abs());
        max_u = max_u.max(u_lti.abs());
    }
    max_diff / max_u
}

#[test]
fn time_varying_channel_equals_eq14_filter_sample_by_sample_f64() {
    for (i, (h, m, l, t)) in cases().into_iter().enumerate() {
        let rel = eq14_mismatch::<f64>(h, m, l, t, 0x1234_5678 + i as u64);
        assert!(rel < 1e-9, "channel {i}: relative mismatch {rel:e}");
    }
}

#[test]
fn time_varying_channel_equals_eq14_filter_sample_by_sample_f32() {
    // f32 channel against eq. (14) in f64: the channel's oscillator is exact in frequency,
    // so the difference is the f32 rounding of the learning and output (≤ 1e-4 relative
    // over 10^4 samples of a unit random error).
    for (i, (h, m, l, t)) in cases().into_iter().enumerate() {
        let rel = eq14_mismatch::<f32>(h, m, l, t, 0xBEEF + i as u64);
        eprintln!("f32 channel {i}: max |u − u_eq14| / max |u| = {rel:.2e}");
        assert!(rel < 1e-4, "channel {i}: relative mismatch {rel:e}");
    }
}

#[test]
fn bank_equals_sum_of_eq14_filters_table5_f64() {
    let bank = table5::<f64>();
    let mut st = AfcBankState::new();
    let mut ltis: Vec<Eq14> = TABLE5
        .iter()
        .map(|&(h, d)| Eq14::new(h, 200, LAMBDA_TABLE5, d.to_radians()))
        .collect();
    let mut rng = Rng(42);
    let (mut max_diff, mut max_u) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let e = rng.next();
        let u = bank.process(&mut st, e);
        let u_lti: f64 = ltis.iter_mut().map(|f| f.step(e)).sum();
        max_diff = max_diff.max((u - u_lti).abs());
        max_u = max_u.max(u_lti.abs());
    }
    assert!(max_diff / max_u < 1e-9, "{:e}", max_diff / max_u);
}

/// A bank reaches its harmonics by rotation; the same channels run independently (each its
/// own exact oscillator) give the same output within the rotations' rounding: in f32 about
/// `n·2^-24` after `n` rotations, in f64 `n·2^-53`. Cases: uniform odd harmonics (Table 5,
/// the gap phasor is the first one squared), Table 6 lower (a jump of six rotations), Table 6
/// upper (first 11, gap 2: its own exact gap phasor), a spread set on a long period.
fn check_bank_equals_independent_channels<F: Sample + Debug>(tol: f64) {
    let spread: Vec<AfcChannel<F>> = [100u32, 173, 246, 465]
        .iter()
        .map(|&h| channel(h, 20_000, 0.02, 0.3 * f64::from(h)))
        .collect();
    let banks: [(&str, Vec<AfcChannel<F>>); 4] = [
        ("Table 5", table(&TABLE5, LAMBDA_TABLE5)),
        ("Table 6 lower", table(&TABLE6_LOWER, 3.3e-3)),
        ("Table 6 upper", table(&TABLE6_UPPER, 2.4e-3)),
        ("spread", spread),
    ];
    for (name, channels) in banks {
        let bank = AfcBank::<F, 11>::new(&channels).unwrap();
        let mut st = AfcBankState::new();
        let mut ind: Vec<AfcChannelState<F>> =
            channels.iter().map(|_| Default::default()).collect();
        let mut rng = Rng(99);
        let (mut max_diff, mut max_u) = (0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let e: F = c(rng.next());
            let u = bank.process(&mut st, e).to_f64().unwrap();
            let want: f64 = channels
                .iter()
                .zip(ind.iter_mut())
                .map(|(ch, s)| ch.process(s, e).to_f64().unwrap())
                .sum();
            max_diff = max_diff.max((u - want).abs());
            max_u = max_u.max(want.abs());
        }
        eprintln!(
            "{name}: bank vs independent channels {:.2e} of max |u|",
            max_diff / max_u
        );
        assert!(max_diff <= tol * max_u, "{name}: {:e}", max_diff / max_u);
        let hs: Vec<u32> = bank.harmonics().collect();
        let want: Vec<u32> = channels.iter().map(|c| c.oscillator().harmonic()).collect();
        assert_eq!(hs, want, "{name}");
    }
}

#[test]
fn bank_rotations_equal_independent_channels_f64() {
    check_bank_equals_independent_channels::<f64>(1e-12);
}

#[test]
fn bank_rotations_equal_independent_channels_f32() {
    check_bank_equals_independent_channels::<f32>(2e-5);
}

/// Ordering: p(k), q(k) include e(k), so the impulse response is h(n) = λ cos(ωTn − θ) for
/// n ≥ 0 with direct feedthrough h(0) = λ cos θ — the closed form whose z-transform is eq. (14).
fn check_impulse_response_closed_form<F: Sample + Debug>(tol: f64) {
    let (lambda, theta) = (0.07, -1.1);
    let ch = channel::<F>(7, 97, lambda, theta);
    let wt = TAU * 7.0 / 97.0;
    let mut st = AfcChannelState::new();
    for n in 0..500 {
        let u = ch.process(&mut st, c(if n == 0 { 1.0 } else { 0.0 }));
        let h = lambda * (wt * n as f64 - theta).cos();
        assert!(
            (u.to_f64().unwrap() - h).abs() < tol,
            "n = {n}: {u:?} vs {h}"
        );
    }
}

#[test]
fn impulse_response_is_lambda_cos_omega_t_n_minus_theta_with_feedthrough_f64() {
    check_impulse_response_closed_form::<f64>(1e-14);
}

#[test]
fn impulse_response_is_lambda_cos_omega_t_n_minus_theta_with_feedthrough_f32() {
    check_impulse_response_closed_form::<f32>(1e-7);
}

#[test]
fn channel_and_bank_frequency_response_match_eq14_closed_form() {
    let (lambda, theta) = (2.5e-3, (-70.19f64).to_radians());
    let ch = channel::<f64>(11, 200, lambda, theta);
    let wt = ch.oscillator().omega_t();
    let eq14 = |w: f64, wt: f64, lambda: f64, theta: f64| {
        let zi = crate::Complex::from_polar(1.0, -w);
        (crate::Complex::new(theta.cos(), 0.0) - zi * (wt + theta).cos()) * lambda
            / (crate::Complex::new(1.0, 0.0) - zi * (2.0 * wt.cos()) + zi * zi)
    };
    for w in [0.01, 0.2, 1.0, 2.5] {
        let want = eq14(w, wt, lambda, theta);
        assert!((ch.freq_response(w) - want).norm() < 1e-12 * want.norm());
    }
    let bank = table5::<f64>();
    let sum: crate::Complex<f64> = TABLE5
        .iter()
        .map(|&(h, d)| {
            eq14(
                0.3,
                TAU * f64::from(h) / 200.0,
                LAMBDA_TABLE5,
                d.to_radians(),
            )
        })
        .sum();
    assert!((bank.freq_response(0.3) - sum).norm() < 1e-14 * sum.norm());
}

// ---------------------------------------------------------------------------------------------
// Drift-free phases
// ---------------------------------------------------------------------------------------------

/// Max over `0..ticks` of the angle between a bank channel's f32 phasor (reached by rotation)
/// and the exact phase `2π((h k) mod M)/M` (exact integer arithmetic, then f64): read off the
/// bank's output with unit `p`, zero `q` and learning off.
fn bank_phase_error<const N: usize>(t: &[(u32, f64); N], h_index: usize, ticks: u64) -> f64 {
    let chans = table::<f32>(t, LAMBDA_TABLE5);
    let bank = AfcBank::<f32, N>::new(&chans).unwrap();
    let mut st = AfcBankState::<f32, N>::new();
    st.set_learning(false);
    for i in 0..N {
        st.set_enabled(i, i == h_index).unwrap();
    }
    let h = u64::from(t[h_index].0);
    // p = 1, q = 0 gives u = cos; p = 0, q = 1 gives u = sin: two states in lockstep
    let mut cos_st = st;
    let mut sin_st = st;
    cos_st.pq[h_index] = [1.0, 0.0];
    sin_st.pq[h_index] = [0.0, 1.0];
    let mut max_err = 0.0f64;
    for k in 0..ticks {
        let co = f64::from(bank.process(&mut cos_st, 0.0));
        let si = f64::from(bank.process(&mut sin_st, 0.0));
        let (es, ec) = (TAU * ((h * k) % 200) as f64 / 200.0).sin_cos();
        let err = (si * ec - co * es).atan2(co * ec + si * es).abs();
        max_err = max_err.max(err);
    }
    max_err
}

#[test]
fn bank_phase_error_at_f32_rounding_and_not_growing_after_1e6_ticks() {
    for i in [0usize, 5, 10] {
        let e1 = bank_phase_error(&TABLE5, i, 10_000);
        let e2 = bank_phase_error(&TABLE5, i, 1_000_000);
        eprintln!(
            "Table 5 harmonic {}: max phase error 1e4 ticks {e1:.2e}, 1e6 ticks {e2:.2e} rad",
            TABLE5[i].0
        );
        // 10 rotations of ≈ 2^-24 each plus the exact phasor's 2.5e-7: ≤ 2e-6 rad, and the
        // same after 100× more ticks (the phases are recomputed exactly every tick)
        assert!(e2 < 2e-6 && e2 <= e1 * 1.5 + 1e-7, "{e1:e} {e2:e}");
    }
}

/// The same bound for the rotation plans of Table 6: the upper bank (11th…19th harmonics)
/// rotates 5 times up from the fundamental before its first channel (9 before its last), the
/// lower one jumps 6 rotations from the 9th to the 21st harmonic (10 in all).
#[test]
fn bank_phase_error_at_f32_rounding_with_pre_rotations_and_jumps() {
    for (name, i, e) in [
        ("upper", 0, bank_phase_error(&TABLE6_UPPER, 0, 200_000)),
        ("upper", 4, bank_phase_error(&TABLE6_UPPER, 4, 200_000)),
        ("lower", 5, bank_phase_error(&TABLE6_LOWER, 5, 200_000)),
    ] {
        eprintln!("Table 6 {name} channel {i}: max phase error {e:.2e} rad");
        assert!(e < 2e-6, "{name} {i}: {e:e}");
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "10^8 ticks: run with --release")]
fn channel_phase_count_is_exact_after_1e8_ticks() {
    let ch = channel::<f32>(7, 1_000_003, 2.5e-3, 0.3);
    let mut st = AfcChannelState::new();
    for _ in 0..100_000_000u64 {
        ch.skip(&mut st);
    }
    assert_eq!(u64::from(st.phase_count()), 7 * 100_000_000u64 % 1_000_003);
}

// ---------------------------------------------------------------------------------------------
// Convergence
// ---------------------------------------------------------------------------------------------

/// Loop: e(k) = d(k) − y(k), y(k) = u(k−1) (unit gain, one-sample delay), d(k) =
/// D cos(ωTk + φ), θ = 0. From eq. (14): 1 + z^-1 F_ai(z) = 0 ⇔ z² − (2cos ωT − λ) z +
/// (1 − λ cos ωT) = 0, a complex pair with |z|² = 1 − λ cos ωT, so the error envelope reaches
/// 1 % of D after k₁ = ln 100 / (−½ ln(1 − λ cos ωT)) ticks.
fn check_convergence<F: Sample + Debug>(lambda: f64, harmonic: u32, period: u32) {
    let ch = channel::<F>(harmonic, period, lambda, 0.0);
    let wt = TAU * harmonic as f64 / period as f64;
    let k1 = (100f64.ln() / (-0.5 * (1.0 - lambda * wt.cos()).ln())).ceil() as usize;
    let (amp, phi) = (5.0, 0.7); // µm, rad
    let mut st = AfcChannelState::new();
    let mut u_prev = F::zero();
    let n = 2 * k1 + period as usize;
    let mut e_abs = Vec::with_capacity(n);
    for k in 0..n {
        let d = amp * (wt * k as f64 + phi).cos();
        let e = c::<F>(d) - u_prev;
        e_abs.push(e.to_f64().unwrap().abs());
        u_prev = ch.process(&mut st, e);
    }
    let window_max = |from: usize| {
        e_abs
            .iter()
            .skip(from)
            .take(period as usize)
            .fold(0.0f64, |m, &x| m.max(x))
    };
    let (early, late) = (window_max(k1 * 3 / 4), window_max(k1 * 5 / 4));
    assert!(late < 0.01 * amp, "not converged by 1.25 k₁: {late}");
    assert!(early > 0.01 * amp, "derived k₁ not tight: {early}");
    assert!((st.amplitude().to_f64().unwrap() - amp).abs() < 0.01 * amp);
}

#[test]
fn afc_cancels_sinusoid_with_unit_gain_plant_theta_zero_within_derived_time_f64() {
    check_convergence::<f64>(0.01, 1, 40); // 50 Hz at 2 kHz
}

#[test]
fn afc_cancels_sinusoid_with_unit_gain_plant_theta_zero_within_derived_time_f32() {
    check_convergence::<f32>(LAMBDA_TABLE5, 1, 200); // 10 Hz at 2 kHz, λ of Table 5
}

// ---------------------------------------------------------------------------------------------
// Bank switches
// ---------------------------------------------------------------------------------------------

fn learn_bank<F: Sample, const N: usize>(bank: &AfcBank<F, N>, st: &mut AfcBankState<F, N>) {
    let mut rng = Rng(7);
    for _ in 0..500 {
        bank.process(st, c(rng.next()));
    }
}

fn check_bank_disable<F: Sample + Debug>() {
    let chans = [channel::<F>(1, 200, 0.01, 0.2), channel(3, 200, 0.01, -0.4)];
    let bank = AfcBank::<F, 2>::new(&chans).unwrap();
    let only0 = AfcBank::<F, 1>::new(&chans[..1]).unwrap();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    let held = st.coefficients(1).unwrap();
    // channel 0 alone from the same state
    let mut st0 = AfcBankState::<F, 1>::new();
    st0.pq[0] = st.pq[0];
    st0.base_count = st.base_count;
    st.set_enabled(1, false).unwrap();
    assert_eq!(st.is_enabled(1), Some(false));
    for _ in 0..123 {
        // a disabled channel outputs 0 and does not learn
        assert_eq!(
            bank.process(&mut st, c(0.5)),
            only0.process(&mut st0, c(0.5))
        );
    }
    assert_eq!(st.coefficients(1).unwrap(), held);
    // re-enabled, it resumes with its kept p, q, in phase (its phase ran on)
    st.set_enabled(1, true).unwrap();
    st.set_learning(false);
    let mut ind = AfcChannelState::new();
    ind.pq = [held.0, held.1];
    for _ in 0..(123 + 500) {
        chans[1].skip(&mut ind);
    }
    st0.set_learning(false);
    let u = bank.process(&mut st, F::zero());
    let want = only0.process(&mut st0, F::zero()) + chans[1].tick_frozen(&mut ind);
    assert!((u - want).abs() <= c::<F>(1e-6) * u.abs().max(F::one()));
    assert!(held.0.abs() + held.1.abs() > F::zero());
    assert!(st.set_enabled(2, true).is_err());
    assert_eq!(st.is_enabled(2), None);
}

#[test]
fn bank_disabled_channel_outputs_zero_keeps_pq_and_resumes_in_phase_f32() {
    check_bank_disable::<f32>();
}

#[test]
fn bank_disabled_channel_outputs_zero_keeps_pq_and_resumes_in_phase_f64() {
    check_bank_disable::<f64>();
}

fn check_bank_reset<F: Sample + Debug>() {
    let bank = table5::<F>();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    assert!((0..11).all(|i| st.amplitude(i).unwrap() > F::zero()));
    st.reset_channel(3).unwrap();
    assert_eq!(st.amplitude(3).unwrap(), F::zero());
    assert!(st.amplitude(4).unwrap() > F::zero());
    assert!(st.reset_channel(11).is_err());
    st.set_enabled(5, false).unwrap();
    let phase = (st.base_count, st.gap_count);
    st.reset();
    assert!((0..11).all(|i| st.amplitude(i).unwrap() == F::zero()));
    assert_eq!((st.base_count, st.gap_count), phase);
    assert_eq!(st.is_enabled(5), Some(false));
    assert_eq!(bank.process(&mut st, F::zero()), F::zero());
}

#[test]
fn bank_reset_clears_all_pq_keeps_phase_and_enables_f32() {
    check_bank_reset::<f32>();
}

#[test]
fn bank_reset_clears_all_pq_keeps_phase_and_enables_f64() {
    check_bank_reset::<f64>();
}

fn check_bank_freeze<F: Sample + Debug>() {
    let bank = table5::<F>().with_leakage(c(1e-3)).unwrap();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    st.set_learning(false);
    assert!(!st.is_learning());
    let before = st;
    let mut max_u = F::zero();
    for _ in 0..400 {
        max_u = max_u.max(bank.process(&mut st, c(3.0)).abs());
    }
    // p, q held exactly (no learning, no leakage) while the output continues
    assert_eq!(st.pq, before.pq);
    assert!(max_u > F::zero());
    // frozen output over a period (200 ticks) repeats what it was
    let mut st2 = st;
    let u0: Vec<F> = (0..200)
        .map(|_| bank.process(&mut st2, F::zero()))
        .collect();
    let u1: Vec<F> = (0..200)
        .map(|_| bank.process(&mut st2, F::zero()))
        .collect();
    for (a, b) in u0.iter().zip(&u1) {
        assert!((*a - *b).abs() <= c::<F>(1e-6) * max_u);
    }
}

#[test]
fn bank_freeze_holds_pq_exactly_and_output_continues_f32() {
    check_bank_freeze::<f32>();
}

#[test]
fn bank_freeze_holds_pq_exactly_and_output_continues_f64() {
    check_bank_freeze::<f64>();
}

fn check_clamp<F: Sample + Debug>() {
    let max = 0.8;
    let bank = table5::<F>().with_max_amplitude(c(max)).unwrap();
    let unclamped = table5::<F>();
    let (mut st, mut st_u) = (AfcBankState::new(), AfcBankState::new());
    let mut max_u = 0.0f64;
    // a saturated actuator: a large error for a long time winds an unclamped bank up
    for k in 0..20_000 {
        let e = c::<F>(if (k / 100) % 2 == 0 { 100.0 } else { -100.0 });
        max_u = max_u.max(bank.process(&mut st, e).to_f64().unwrap().abs());
        unclamped.process(&mut st_u, e);
        for i in 0..11 {
            assert!(st.amplitude(i).unwrap().to_f64().unwrap() <= max * (1.0 + 1e-6));
        }
    }
    assert!(max_u <= 11.0 * max * (1.0 + 1e-5));
    assert!((st.amplitude(0).unwrap().to_f64().unwrap() - max).abs() < 1e-4);
    assert!(st_u.amplitude(0).unwrap().to_f64().unwrap() > 100.0 * max);
}

#[test]
fn bank_clamp_bounds_each_channel_amplitude_under_saturation_f32() {
    check_clamp::<f32>();
}

#[test]
fn bank_clamp_bounds_each_channel_amplitude_under_saturation_f64() {
    check_clamp::<f64>();
}

fn check_leakage<F: Sample + Debug>() {
    let sigma = 1e-3;
    let bank = table5::<F>().with_leakage(c(sigma)).unwrap();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    let before = st;
    let n = 1000;
    for _ in 0..n {
        bank.process(&mut st, F::zero());
    }
    let factor = (1.0 - sigma).powi(n);
    for (a, b) in st.pq.iter().zip(&before.pq) {
        for (x, y) in a.iter().zip(b) {
            let (x, y) = (x.to_f64().unwrap(), y.to_f64().unwrap());
            assert!((x - factor * y).abs() <= 1e-5 * y.abs().max(1e-3));
        }
    }
    // leakage bounds wind-up: |(p, q)| ≤ λ max|e| / σ under a constant saturated error
    let mut st = AfcBankState::new();
    for _ in 0..50_000 {
        bank.process(&mut st, c(100.0));
    }
    for i in 0..11 {
        let a = st.amplitude(i).unwrap().to_f64().unwrap();
        assert!(a <= LAMBDA_TABLE5 * 100.0 / sigma * 1.0001);
    }
}

#[test]
fn bank_leakage_decays_pq_by_one_minus_sigma_per_tick_and_bounds_windup_f32() {
    check_leakage::<f32>();
}

#[test]
fn bank_leakage_decays_pq_by_one_minus_sigma_per_tick_and_bounds_windup_f64() {
    check_leakage::<f64>();
}

// ---------------------------------------------------------------------------------------------
// Non-finite error samples
// ---------------------------------------------------------------------------------------------

fn check_non_finite_policy<F: Sample + Debug>() {
    let ch = channel::<F>(3, 200, 0.01, 0.5);
    let mut st = AfcChannelState::new();
    for k in 0..37 {
        ch.process(&mut st, c((k as f64 * 0.3).sin()));
    }
    for bad in [F::nan(), F::infinity(), F::neg_infinity()] {
        let before = st;
        let mut frozen = st;
        let u = ch.process(&mut st, bad);
        // treated as e = 0: no learning, output as if frozen
        assert_eq!((st.p(), st.q()), (before.p(), before.q()));
        assert_eq!(u, ch.tick_frozen(&mut frozen));
        assert!(u.is_finite());
    }
    // a huge finite e that overflows p, q: the channel is reset and outputs 0
    let big = channel::<F>(3, 200, 4.0, 0.0);
    let mut st = AfcChannelState::new();
    big.process(&mut st, c(1.0));
    let u = big.process(&mut st, F::max_value());
    assert_eq!((u, st.p(), st.q()), (F::zero(), F::zero(), F::zero()));
    // with leakage, a NaN sample is an e = 0 tick: p, q decay by (1 − σ)
    let leaky = ch.with_learning(ch.learning().with_leakage(c(0.5)).unwrap());
    let mut st = AfcChannelState::new();
    leaky.process(&mut st, F::one());
    let p0 = st.p();
    leaky.process(&mut st, F::nan());
    assert_eq!(st.p(), p0 * c(0.5));
    // a bank never lets NaN through, and an overflow resets it
    let bank = table5::<F>();
    let mut bst = AfcBankState::new();
    learn_bank(&bank, &mut bst);
    assert!(bank.process(&mut bst, F::nan()).is_finite() && bst.is_finite());
    for _ in 0..3 {
        assert!(bank.process(&mut bst, F::max_value()).is_finite() && bst.is_finite());
    }
}

#[test]
fn non_finite_error_sample_does_not_enter_pq_f32() {
    check_non_finite_policy::<f32>();
}

#[test]
fn non_finite_error_sample_does_not_enter_pq_f64() {
    check_non_finite_policy::<f64>();
}

// ---------------------------------------------------------------------------------------------
// Construction errors
// ---------------------------------------------------------------------------------------------

#[test]
fn learning_rejects_non_finite_zero_gain_leakage_and_limit_out_of_range() {
    assert!(matches!(
        AfcLearning::<f32>::new(f32::NAN, 0.0),
        Err(AfcError::NonFinite {
            what: "lambda_cos_theta",
            ..
        })
    ));
    assert_eq!(
        AfcLearning::<f64>::new(0.0, 0.0),
        Err(AfcError::NonPositiveStepSize { lambda: 0.0 })
    );
    let l = AfcLearning::<f64>::new(1e-3, 0.0).unwrap();
    assert_eq!(
        l.with_leakage(-0.1),
        Err(AfcError::LeakageOutOfRange { sigma: -0.1 })
    );
    assert_eq!(
        l.with_max_amplitude(0.0),
        Err(AfcError::NonPositiveAmplitude { max_amplitude: 0.0 })
    );
    assert!(l.is_plain() && !l.with_leakage(1e-6).unwrap().is_plain());
}

#[test]
fn bank_rejects_too_many_mixed_unordered_and_too_spread_channels() {
    let a = channel::<f32>(1, 200, 1e-3, 0.0);
    let b = channel::<f32>(3, 200, 1e-3, 0.0);
    assert_eq!(
        AfcBank::<f32, 1>::new(&[a, b]),
        Err(AfcError::TooManyChannels {
            channels: 2,
            capacity: 1
        })
    );
    assert_eq!(
        AfcBank::<f32, 2>::new(&[a, channel(3, 199, 1e-3, 0.0)]),
        Err(AfcError::MixedPeriods {
            index: 1,
            period_samples: 199,
            bank_period_samples: 200
        })
    );
    assert_eq!(
        AfcBank::<f32, 2>::new(&[b, a]),
        Err(AfcError::HarmonicsNotAscending {
            index: 1,
            harmonic: 1
        })
    );
    let m = 1_000_000;
    let spread = [
        channel::<f32>(2, m, 1e-3, 0.0),
        channel(3, m, 1e-3, 0.0),
        channel(5000, m, 1e-3, 0.0),
    ];
    // 1 rotation from the base (the fundamental) to the 2nd harmonic, 1 to the 3rd, 4997
    assert_eq!(
        AfcBank::<f32, 3>::new(&spread),
        Err(AfcError::TooManyRotations { rotations: 4999 })
    );
    assert!(AfcBank::<f32, 0>::new(&[]).unwrap().is_empty());
}

#[test]
fn error_messages_name_the_value_and_the_rule() {
    use std::string::ToString;
    let e = AfcError::HarmonicOutOfRange {
        harmonic: 100,
        period_samples: 200,
    };
    assert_eq!(
        e.to_string(),
        "AFC harmonic 100 of a 200-sample period must satisfy 0 < 2·harmonic < period"
    );
    assert!(AfcError::TooManyRotations { rotations: 4998 }
        .to_string()
        .contains("4998"));
}

/// The published rotation plan is the one the bank follows, for each way of obtaining the
/// gap phasor (and the plan `export --format c-module` generates C from).
#[test]
fn rotation_plan_covers_each_gap_phasor_case() {
    let plan = |hs: &[u32]| {
        let chs: Vec<AfcChannel<f64>> = hs.iter().map(|&h| channel(h, 200, 1e-3, 0.3)).collect();
        let bank = AfcBank::<f64, 4>::new(&chs).unwrap();
        let p = bank.rotation_plan();
        (p.base, p.gap, p.gap_phasor, p.rotations.to_vec())
    };
    // gap 4 = 2·h0: the base squared, no pre-rotation
    assert_eq!(
        plan(&[2, 6, 10]),
        (2, 4, GapPhasor::BaseSquared, [0, 1, 1].to_vec())
    );
    // 6, 8: base 2 rotated twice up to 6
    assert_eq!(plan(&[6, 8]), (2, 2, GapPhasor::Base, [2, 1].to_vec()));
    // 3, 5, 9: base 1, gap its square, one pre-rotation; 9 is three gaps above 3
    assert_eq!(
        plan(&[3, 5, 9]),
        (1, 2, GapPhasor::BaseSquared, [1, 1, 2].to_vec())
    );
    // 3, 7: no relation, a gap oscillator of its own
    assert_eq!(plan(&[3, 7]), (3, 4, GapPhasor::Own, [0, 1].to_vec()));
    // one channel: no gap
    assert_eq!(plan(&[5]), (5, 0, GapPhasor::Base, [0].to_vec()));
    // the empty bank has no rotations
    assert!(AfcBank::<f64, 4>::empty()
        .rotation_plan()
        .rotations
        .is_empty());
}
