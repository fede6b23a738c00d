//! Tests of the AFC module: eq. (14) equivalence, drift-free oscillator, convergence, bank
//! switches, non-finite policy, construction errors; f32 and f64.

extern crate std;

use super::*;
use crate::frequency::FrequencyResponse;
use core::f64::consts::{PI, TAU};
use core::fmt::Debug;
use std::{eprintln, format, vec::Vec};

use crate::testing::afc_diso_paper::{LAMBDA_TABLE5 as TABLE5_LAMBDA, TABLE5};

const FS: f64 = 2000.0;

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

fn c<F: Float>(x: f64) -> F {
    F::from(x).unwrap()
}

/// Direct form I difference equation of a biquad, written independently of `Biquad`'s own
/// processing: `y = b0 x + b1 x1 + b2 x2 − a1 y1 − a2 y2` (a1, a2 added in the denominator).
struct Df1 {
    b: [f64; 3],
    a: [f64; 3],
    x: [f64; 2],
    y: [f64; 2],
}
impl Df1 {
    fn new<F: Float>(bq: &crate::Biquad<F>) -> Self {
        let b = bq.b().map(|v| v.to_f64().unwrap());
        let a = bq.a().map(|v| v.to_f64().unwrap());
        assert_eq!(a[0], 1.0);
        Self {
            b,
            a,
            x: [0.0; 2],
            y: [0.0; 2],
        }
    }
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[1] * self.y[0]
            - self.a[2] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

fn table5_channels<F: Float>() -> [AfcChannel<F>; 11] {
    TABLE5.map(|(h, deg)| {
        AfcChannel::from_period(h, 200, c(TABLE5_LAMBDA), c(deg.to_radians())).unwrap()
    })
}

// ---------------------------------------------------------------------------------------------
// Eq. (14): the time-varying algorithm equals the LTI filter sample by sample
// ---------------------------------------------------------------------------------------------

/// Runs `ch` and its eq. (14) biquad on the same random error; returns the max |difference|
/// relative to max |u|.
fn eq14_mismatch<F: Float>(
    ch: &AfcChannel<F>,
    lti: &crate::Biquad<f64>,
    n: usize,
    seed: u64,
) -> f64 {
    let mut st = AfcChannelState::new();
    let mut lti = Df1::new(lti);
    let mut rng = Rng(seed);
    let (mut max_diff, mut max_u) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let e = rng.next();
        let u_tv = ch.tick(&mut st, c(e)).to_f64().unwrap();
        let u_lti = lti.step(e);
        max_diff = max_diff.max((u_tv - u_lti).abs());
        max_u = max_u.max(u_lti.abs());
    }
    max_diff / max_u
}

#[test]
fn time_varying_channel_equals_eq14_filter_sample_by_sample_f64() {
    let mut chans: Vec<AfcChannel<f64>> = table5_channels::<f64>().to_vec();
    // from_hz (quantized frequency), large λ, θ in all quadrants
    chans.push(AfcChannel::new(123.456, FS, 0.05, 2.5).unwrap());
    chans.push(AfcChannel::new(777.0, FS, 0.3, -2.9).unwrap());
    chans.push(AfcChannel::new(1.0, FS, 1e-3, 1.2).unwrap());
    for (i, ch) in chans.iter().enumerate() {
        let rel = eq14_mismatch(ch, &ch.lti_equivalent(), 10_000, 0x1234_5678 + i as u64);
        assert!(rel < 1e-9, "channel {i}: relative mismatch {rel:e}");
    }
}

#[test]
fn time_varying_channel_equals_eq14_filter_sample_by_sample_f32() {
    // f32 channel against eq. (14) with f64 coefficients. (Not against its own f32-rounded
    // biquad: rounding −2cos ωT to f32 moves the pole frequency by ~6e-8/sin ωT rad/sample,
    // 2e-6 at 10 Hz, i.e. 0.02 rad of phase after 10^4 samples; the f32 channel, whose
    // oscillator is exact in frequency, is the more accurate of the two.)
    let reference = table5_channels::<f64>();
    for (i, (ch, r)) in table5_channels::<f32>().iter().zip(&reference).enumerate() {
        let rel = eq14_mismatch(ch, &r.lti_equivalent(), 10_000, 0xBEEF + i as u64);
        eprintln!("f32 channel {i}: max |u − u_eq14| / max |u| = {rel:.2e}");
        assert!(rel < 1e-4, "channel {i}: relative mismatch {rel:e}");
    }
}

#[test]
fn bank_equals_sum_of_eq14_filters_table5_f64() {
    let bank = AfcBank::new(table5_channels::<f64>());
    let mut st = AfcBankState::new();
    let mut ltis = bank.lti_equivalents().map(|b| Df1::new(&b));
    let mut rng = Rng(42);
    let (mut max_diff, mut max_u) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let e = rng.next();
        let u = bank.tick(&mut st, e);
        let u_lti: f64 = ltis.iter_mut().map(|f| f.step(e)).sum();
        max_diff = max_diff.max((u - u_lti).abs());
        max_u = max_u.max(u_lti.abs());
    }
    assert!(max_diff / max_u < 1e-9, "{:e}", max_diff / max_u);
}

/// Ordering: p(k), q(k) include e(k), so the impulse response is h(n) = λ cos(ωTn − θ) for
/// n ≥ 0 with direct feedthrough h(0) = λ cos θ — the closed form whose z-transform is eq. (14).
/// (Output from p(k−1), q(k−1) would give h(0) = 0.)
fn check_impulse_response_closed_form<F: Float + Debug>(tol: f64) {
    let (lambda, theta) = (0.07, -1.1);
    let ch = AfcChannel::<F>::from_period(7, 97, c(lambda), c(theta)).unwrap();
    let wt = TAU * 7.0 / 97.0;
    let mut st = AfcChannelState::new();
    for n in 0..500 {
        let u = ch.tick(&mut st, c(if n == 0 { 1.0 } else { 0.0 }));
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
fn channel_frequency_response_matches_eq14_closed_form() {
    let (lambda, theta) = (2.5e-3, (-70.19f64).to_radians());
    let ch = AfcChannel::<f64>::new(110.0, FS, lambda, theta).unwrap();
    let wt = ch.omega_t();
    for w in [0.01, 0.2, 1.0, 2.5] {
        let zi = crate::Complex::from_polar(1.0, -w);
        let want = (crate::Complex::new(theta.cos(), 0.0) - zi * (wt + theta).cos()) * lambda
            / (crate::Complex::new(1.0, 0.0) - zi * (2.0 * wt.cos()) + zi * zi);
        assert!((ch.freq_response(w) - want).norm() < 1e-12 * want.norm());
    }
    let bank = AfcBank::new(table5_channels::<f64>());
    let sum: crate::Complex<f64> = bank
        .channels()
        .iter()
        .map(|ch| ch.lti_equivalent().freq_response(0.3))
        .sum();
    assert!((bank.freq_response(0.3) - sum).norm() < 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Drift-free oscillator
// ---------------------------------------------------------------------------------------------

/// Max over all ticks `0..ticks` of the angle between the channel's f32 oscillator and the
/// exact phase `2π·((step·k) mod M)/M` computed in exact u64 integer arithmetic and f64.
/// Also returns the final-tick error.
fn oscillator_phase_error(ch: &AfcChannel<f32>, ticks: u64) -> (f64, f64) {
    let osc = ch.oscillator();
    let (step, m) = (osc.step(), osc.modulus());
    let mut st = AfcChannelState::<f32>::new();
    let (mut max_err, mut last) = (0.0f64, 0.0f64);
    for k in 0..=ticks {
        let (co, si) = ch.cos_sin(&st);
        let exact = TAU * (((step * k) % m) as f64) / (m as f64);
        let (es, ec) = exact.sin_cos();
        let (co, si) = (f64::from(co), f64::from(si));
        // angle of (co + j si)·conj(ec + j es)
        let err = (si * ec - co * es).atan2(co * ec + si * es).abs();
        max_err = max_err.max(err);
        last = err;
        // the integer phase itself must be exact
        if k % 1_000_003 == 0 {
            assert_eq!(st.oscillator().count(), (step * k) % m);
        }
        ch.skip(&mut st);
    }
    (max_err, last)
}

/// Naive f32 rotation `z ← z·e^{jωT}` without renormalization, for contrast (drifts).
fn naive_rotation_phase_error(step: u64, m: u64, ticks: u64) -> f64 {
    let wt = TAU * step as f64 / m as f64;
    let (rc, rs) = (wt.cos() as f32, wt.sin() as f32);
    let (mut zc, mut zs) = (1.0f32, 0.0f32);
    for _ in 0..ticks {
        (zc, zs) = (zc * rc - zs * rs, zc * rs + zs * rc);
    }
    let exact = TAU * (((step * ticks) % m) as f64) / (m as f64);
    let (es, ec) = exact.sin_cos();
    let (zc, zs) = (f64::from(zc), f64::from(zs));
    (zs * ec - zc * es).atan2(zc * ec + zs * es).abs()
}

fn oscillator_cases() -> [(&'static str, AfcChannel<f32>); 4] {
    [
        // exact-period: ωT = 2π·m/n
        (
            "from_period(21, 200) (210 Hz at 2 kHz)",
            AfcChannel::from_period(21, 200, 2.5e-3, 0.3).unwrap(),
        ),
        (
            "from_period(7, 1_000_003)",
            AfcChannel::from_period(7, 1_000_003, 2.5e-3, 0.3).unwrap(),
        ),
        // quantized-frequency: exact reference is the quantized phase (step·k mod 2^32)/2^32
        (
            "new(10 Hz, 2 kHz)",
            AfcChannel::new(10.0, 2000.0, 2.5e-3, 0.3).unwrap(),
        ),
        (
            "new(210.123 Hz, 2 kHz)",
            AfcChannel::new(210.123, 2000.0, 2.5e-3, 0.3).unwrap(),
        ),
    ]
}

fn check_oscillator_drift(ticks: u64, check_naive: bool) {
    for (name, ch) in oscillator_cases() {
        let (max_err, last) = oscillator_phase_error(&ch, ticks);
        let osc = ch.oscillator();
        eprintln!(
            "{name}: step {} / M {}: max phase error over {ticks} ticks {max_err:.3e} rad, \
             at the last tick {last:.3e} rad",
            osc.step(),
            osc.modulus()
        );
        assert!(max_err < 1e-3, "{name}: {max_err:e} rad");
        // in fact the error is at the f32 rounding level and does not grow with k
        assert!(max_err < 2e-6, "{name}: {max_err:e} rad");
        if check_naive {
            let naive = naive_rotation_phase_error(osc.step(), osc.modulus(), ticks);
            // and the phase computed from the growing k in f32, as the issue warns against
            let wt = (TAU * osc.step() as f64 / osc.modulus() as f64) as f32;
            let from_k = f64::from((ticks as f32) * wt);
            let exact =
                TAU * (((osc.step() * ticks) % osc.modulus()) as f64) / (osc.modulus() as f64);
            let d = (from_k - exact).rem_euclid(TAU);
            let naive_k = d.min(TAU - d);
            eprintln!(
                "  for contrast after {ticks} ticks: naive f32 rotation (no renormalization) \
                 {naive:.3e} rad, f32 phase ωT·k {naive_k:.3e} rad"
            );
        }
    }
}

#[test]
fn oscillator_phase_error_below_1e_3_rad_after_1e6_ticks_f32() {
    check_oscillator_drift(1_000_000, true);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "10^8 ticks: run with --release")]
fn oscillator_phase_error_below_1e_3_rad_after_1e8_ticks_f32() {
    check_oscillator_drift(100_000_000, true);
}

#[test]
fn hz_constructor_frequency_quantization_error_below_fs_over_2_pow_33() {
    for f in [10.0, 30.0, 110.0, 210.0, 210.123, 999.9] {
        // the f32 input itself (210.123 and 999.9 are not exact in f32)
        let f_in = f64::from(f as f32);
        let ch = AfcChannel::<f32>::new(f as f32, FS as f32, 2.5e-3, 0.0).unwrap();
        let fq = ch.oscillator().frequency_hz(FS);
        let err = (fq - f_in).abs();
        eprintln!("f = {f_in} Hz: quantized to {fq:.12} Hz, error {err:.3e} Hz");
        assert!(err <= FS / 2f64.powi(33), "{f}: {err:e}");
    }
    // from_period is exact
    let ch = AfcChannel::<f32>::from_period(3, 200, 2.5e-3, 0.0).unwrap();
    assert_eq!(ch.oscillator().frequency_hz(FS), 30.0);
}

// ---------------------------------------------------------------------------------------------
// Convergence
// ---------------------------------------------------------------------------------------------

/// Loop: e(k) = d(k) − y(k), y(k) = u(k−1) (unit gain; the one-sample delay is the minimum
/// of a sampled loop, since u(k) depends on e(k) through λ cos θ), d(k) = D cos(ωTk + φ),
/// θ = 0. From eq. (14): 1 + z^-1 F_ai(z) = 0 ⇔ z² − (2cos ωT − λ) z + (1 − λ cos ωT) = 0
/// (θ = 0), a complex pair with |z|² = 1 − λ cos ωT. The error envelope decays as |z|^k, so
/// it reaches 1 % of D after k₁ = ln 100 / (−½ ln(1 − λ cos ωT)) ≈ 9.2/(λ cos ωT) ticks.
fn check_convergence<F: Float + Debug>(lambda: f64, harmonic: u32, period: u32) {
    let ch = AfcChannel::<F>::from_period(harmonic, period, c(lambda), F::zero()).unwrap();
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
        u_prev = ch.tick(&mut st, e);
    }
    let window_max = |from: usize| {
        e_abs
            .iter()
            .skip(from)
            .take(period as usize)
            .fold(0.0f64, |m, &x| m.max(x))
    };
    let early = window_max(k1 * 3 / 4);
    let late = window_max(k1 * 5 / 4);
    eprintln!(
        "λ = {lambda}, ωT = {wt:.4}: k₁ = {k1} ticks; max|e|/D at 0.75 k₁: {:.4}, at 1.25 k₁: {:.5}",
        early / amp,
        late / amp
    );
    assert!(late < 0.01 * amp, "not converged by 1.25 k₁: {late}");
    assert!(early > 0.01 * amp, "derived k₁ not tight: {early}");
    // the learned amplitude matches the disturbance
    assert!((st.amplitude().to_f64().unwrap() - amp).abs() < 0.01 * amp);
}

#[test]
fn afc_cancels_sinusoid_with_unit_gain_plant_theta_zero_within_derived_time_f64() {
    check_convergence::<f64>(0.01, 1, 40); // 50 Hz at 2 kHz
}

#[test]
fn afc_cancels_sinusoid_with_unit_gain_plant_theta_zero_within_derived_time_f32() {
    check_convergence::<f32>(TABLE5_LAMBDA, 1, 200); // 10 Hz at 2 kHz, λ of Table 5
}

// ---------------------------------------------------------------------------------------------
// Bank switches
// ---------------------------------------------------------------------------------------------

fn learn_bank<F: Float, const N: usize>(bank: &AfcBank<F, N>, st: &mut AfcBankState<F, N>) {
    let mut rng = Rng(7);
    for _ in 0..500 {
        bank.tick(st, c(rng.next()));
    }
}

fn check_bank_disable<F: Float + Debug>() {
    let bank = AfcBank::new([
        AfcChannel::<F>::from_period(1, 200, c(0.01), c(0.2)).unwrap(),
        AfcChannel::<F>::from_period(3, 200, c(0.01), c(-0.4)).unwrap(),
    ]);
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    let held = *st.channel(1).unwrap();
    // reference: channel 1 alone, frozen for the same time (its phase keeps running)
    let mut reference = held;
    st.set_enabled(1, false).unwrap();
    assert_eq!(st.is_enabled(1), Some(false));
    let mut only0 = *st.channel(0).unwrap();
    for _ in 0..123 {
        let u = bank.tick(&mut st, c(0.5));
        // a disabled channel outputs 0: the bank output is channel 0's alone
        assert_eq!(u, bank.channel(0).unwrap().tick(&mut only0, c(0.5)));
        bank.channel(1).unwrap().tick_frozen(&mut reference);
    }
    // ... and does not learn, keeping p, q
    let ch1 = st.channel(1).unwrap();
    assert_eq!((ch1.p(), ch1.q()), (held.p(), held.q()));
    assert_eq!(ch1.oscillator(), reference.oscillator());
    // re-enabled, it resumes with its kept p, q, in phase
    st.set_enabled(1, true).unwrap();
    st.set_learning(false);
    let u = bank.tick(&mut st, F::zero());
    let want = bank.channel(0).unwrap().tick_frozen(&mut only0)
        + bank.channel(1).unwrap().tick_frozen(&mut reference);
    assert!((u - want).abs() <= F::epsilon());
    assert!(held.amplitude() > F::zero());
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

fn check_bank_reset<F: Float + Debug>() {
    let bank = AfcBank::new(table5_channels::<F>());
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    assert!(st.channels().iter().all(|s| s.amplitude() > F::zero()));
    st.reset_channel(3).unwrap();
    assert_eq!(st.channel(3).unwrap().amplitude(), F::zero());
    assert!(st.channel(4).unwrap().amplitude() > F::zero());
    assert!(st.reset_channel(11).is_err());
    st.set_enabled(5, false).unwrap();
    let phases: Vec<u64> = st
        .channels()
        .iter()
        .map(|s| s.oscillator().count())
        .collect();
    st.reset();
    assert!(st
        .channels()
        .iter()
        .all(|s| s.p() == F::zero() && s.q() == F::zero()));
    // phases and enables kept
    let after: Vec<u64> = st
        .channels()
        .iter()
        .map(|s| s.oscillator().count())
        .collect();
    assert_eq!(phases, after);
    assert_eq!(st.is_enabled(5), Some(false));
    assert_eq!(bank.tick(&mut st, F::zero()), F::zero());
}

#[test]
fn bank_reset_clears_all_pq_keeps_phase_and_enables_f32() {
    check_bank_reset::<f32>();
}

#[test]
fn bank_reset_clears_all_pq_keeps_phase_and_enables_f64() {
    check_bank_reset::<f64>();
}

fn check_bank_freeze<F: Float + Debug>() {
    let bank = AfcBank::new(table5_channels::<F>())
        .with_leakage(c(1e-3))
        .unwrap();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    st.set_learning(false);
    assert!(!st.is_learning());
    let before = st;
    let mut max_u = F::zero();
    for _ in 0..400 {
        let u = bank.tick(&mut st, c(3.0));
        max_u = max_u.max(u.abs());
    }
    // p, q held exactly (no learning, no leakage) while the output continues
    for (a, b) in st.channels().iter().zip(before.channels()) {
        assert_eq!((a.p(), a.q()), (b.p(), b.q()));
    }
    assert!(max_u > F::zero());
    // frozen output over a period (200 ticks) repeats exactly what it was
    let mut st2 = st;
    let u0: Vec<F> = (0..200).map(|_| bank.tick(&mut st2, F::zero())).collect();
    let u1: Vec<F> = (0..200).map(|_| bank.tick(&mut st2, F::zero())).collect();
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

fn check_clamp<F: Float + Debug>() {
    let max = 0.8;
    let bank = AfcBank::new(table5_channels::<F>())
        .with_max_amplitude(c(max))
        .unwrap();
    let mut st = AfcBankState::new();
    // a saturated actuator: constant large error for a long time winds an unclamped bank up
    let unclamped = AfcBank::new(table5_channels::<F>());
    let mut st_u = AfcBankState::new();
    let mut max_u = 0.0f64;
    for k in 0..20_000 {
        let e = c::<F>(if (k / 100) % 2 == 0 { 100.0 } else { -100.0 });
        max_u = max_u.max(bank.tick(&mut st, e).to_f64().unwrap().abs());
        unclamped.tick(&mut st_u, e);
        for s in st.channels() {
            assert!(s.amplitude().to_f64().unwrap() <= max * (1.0 + 1e-6));
        }
    }
    assert!(max_u <= 11.0 * max * (1.0 + 1e-6));
    // the 10 Hz channel is at the limit; without the clamp it is far beyond
    assert!((st.channel(0).unwrap().amplitude().to_f64().unwrap() - max).abs() < 1e-4);
    assert!(st_u.channel(0).unwrap().amplitude().to_f64().unwrap() > 100.0 * max);
}

#[test]
fn bank_clamp_bounds_each_channel_amplitude_under_saturation_f32() {
    check_clamp::<f32>();
}

#[test]
fn bank_clamp_bounds_each_channel_amplitude_under_saturation_f64() {
    check_clamp::<f64>();
}

fn check_leakage<F: Float + Debug>() {
    let sigma = 1e-3;
    let bank = AfcBank::new(table5_channels::<F>())
        .with_leakage(c(sigma))
        .unwrap();
    let mut st = AfcBankState::new();
    learn_bank(&bank, &mut st);
    let before = st;
    let n = 1000;
    for _ in 0..n {
        bank.tick(&mut st, F::zero());
    }
    let factor = (1.0 - sigma).powi(n);
    for (a, b) in st.channels().iter().zip(before.channels()) {
        let (pa, pb) = (a.p().to_f64().unwrap(), b.p().to_f64().unwrap());
        let (qa, qb) = (a.q().to_f64().unwrap(), b.q().to_f64().unwrap());
        assert!((pa - factor * pb).abs() <= 1e-5 * pb.abs().max(1e-3));
        assert!((qa - factor * qb).abs() <= 1e-5 * qb.abs().max(1e-3));
    }
    // leakage bounds wind-up: |(p, q)| ≤ λ max|e| / σ under a constant saturated error
    let mut st = AfcBankState::new();
    for _ in 0..50_000 {
        bank.tick(&mut st, c(100.0));
    }
    for s in st.channels() {
        assert!(s.amplitude().to_f64().unwrap() <= TABLE5_LAMBDA * 100.0 / sigma * 1.0001);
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

fn check_non_finite_policy<F: Float + Debug>() {
    let ch = AfcChannel::<F>::from_period(3, 200, c(0.01), c(0.5)).unwrap();
    let mut st = AfcChannelState::new();
    for k in 0..37 {
        ch.tick(&mut st, c((k as f64 * 0.3).sin()));
    }
    for bad in [F::nan(), F::infinity(), F::neg_infinity()] {
        let before = st;
        let mut frozen = st;
        let u = ch.tick(&mut st, bad);
        // treated as e = 0: no learning, output as if frozen
        assert_eq!((st.p(), st.q()), (before.p(), before.q()));
        assert_eq!(u, ch.tick_frozen(&mut frozen));
        assert!(u.is_finite());
    }
    // a huge finite e that would overflow p, q: the update is skipped
    let big = AfcChannel::<F>::from_period(3, 200, c(4.0), F::zero()).unwrap();
    let mut st = AfcChannelState::new();
    big.tick(&mut st, c(1.0));
    let before = st;
    let u = big.tick(&mut st, F::max_value());
    assert_eq!((st.p(), st.q()), (before.p(), before.q()));
    assert!(u.is_finite());
    // with leakage, a NaN sample is an e = 0 tick: p, q decay by (1 − σ)
    let leaky = ch.with_leakage(c(0.5)).unwrap();
    let mut st = AfcChannelState::new();
    leaky.tick(&mut st, F::one());
    let p0 = st.p();
    leaky.tick(&mut st, F::nan());
    assert_eq!(st.p(), p0 * c(0.5));
    // and a bank never lets NaN through
    let bank = AfcBank::new(table5_channels::<F>());
    let mut bst = AfcBankState::new();
    learn_bank(&bank, &mut bst);
    assert!(bank.tick(&mut bst, F::nan()).is_finite());
    assert!(bst
        .channels()
        .iter()
        .all(|s| s.p().is_finite() && s.q().is_finite()));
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
// Construction errors (one test each)
// ---------------------------------------------------------------------------------------------

#[test]
fn new_rejects_nan_frequency() {
    let e = AfcChannel::<f32>::new(f32::NAN, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(
        e,
        AfcError::NonFinite {
            what: "freq_hz",
            ..
        }
    ));
    assert!(format!("{e}").contains("freq_hz"));
}

#[test]
fn new_rejects_infinite_sample_rate() {
    let e = AfcChannel::<f64>::new(10.0, f64::INFINITY, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::NonFinite { what: "fs_hz", .. }));
}

#[test]
fn new_rejects_non_positive_sample_rate() {
    let e = AfcChannel::<f64>::new(10.0, 0.0, 0.01, 0.0).unwrap_err();
    assert_eq!(e, AfcError::NonPositiveSampleRate { fs_hz: 0.0 });
    assert!(AfcChannel::<f64>::new(10.0, -2000.0, 0.01, 0.0).is_err());
}

#[test]
fn new_rejects_zero_frequency() {
    let e = AfcChannel::<f32>::new(0.0, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::FrequencyOutOfRange { .. }));
}

#[test]
fn new_rejects_negative_frequency() {
    let e = AfcChannel::<f32>::new(-10.0, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::FrequencyOutOfRange { .. }));
    assert!(format!("{e}").contains("-10 Hz"));
}

#[test]
fn new_rejects_nyquist_frequency() {
    let e = AfcChannel::<f64>::new(1000.0, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::FrequencyOutOfRange { .. }));
    // just below Nyquist, rounding to the Nyquist step, is rejected too
    assert!(AfcChannel::<f64>::new(1000.0 - 1e-9, 2000.0, 0.01, 0.0).is_err());
}

#[test]
fn new_rejects_frequency_above_nyquist() {
    let e = AfcChannel::<f64>::new(1500.0, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::FrequencyOutOfRange { .. }));
}

#[test]
fn new_rejects_frequency_below_resolution() {
    let e = AfcChannel::<f64>::new(1e-7, 2000.0, 0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::FrequencyBelowResolution { .. }));
}

#[test]
fn new_rejects_zero_step_size() {
    let e = AfcChannel::<f32>::new(10.0, 2000.0, 0.0, 0.0).unwrap_err();
    assert_eq!(e, AfcError::NonPositiveStepSize { lambda: 0.0 });
    assert!(format!("{e}").contains("λ = 0"));
}

#[test]
fn new_rejects_negative_step_size() {
    let e = AfcChannel::<f32>::new(10.0, 2000.0, -0.01, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::NonPositiveStepSize { .. }));
}

#[test]
fn new_rejects_nan_step_size() {
    let e = AfcChannel::<f32>::new(10.0, 2000.0, f32::NAN, 0.0).unwrap_err();
    assert!(matches!(e, AfcError::NonFinite { what: "lambda", .. }));
}

#[test]
fn new_rejects_non_finite_theta() {
    let e = AfcChannel::<f64>::new(10.0, 2000.0, 0.01, f64::INFINITY).unwrap_err();
    assert!(matches!(
        e,
        AfcError::NonFinite {
            what: "theta_rad",
            ..
        }
    ));
}

#[test]
fn from_period_rejects_zero_harmonic() {
    let e = AfcChannel::<f32>::from_period(0, 200, 0.01, 0.0).unwrap_err();
    assert_eq!(
        e,
        AfcError::HarmonicOutOfRange {
            harmonic: 0,
            period_samples: 200
        }
    );
}

#[test]
fn from_period_rejects_harmonic_at_or_above_nyquist() {
    assert!(AfcChannel::<f32>::from_period(100, 200, 0.01, 0.0).is_err());
    assert!(AfcChannel::<f32>::from_period(150, 200, 0.01, 0.0).is_err());
    assert!(AfcChannel::<f32>::from_period(99, 200, 0.01, 0.0).is_ok());
}

#[test]
fn from_period_rejects_zero_period() {
    assert!(AfcChannel::<f32>::from_period(1, 0, 0.01, 0.0).is_err());
}

#[test]
fn with_leakage_rejects_out_of_range_sigma() {
    let ch = AfcChannel::<f32>::from_period(1, 200, 0.01, 0.0).unwrap();
    assert!(matches!(
        ch.with_leakage(-1e-6).unwrap_err(),
        AfcError::LeakageOutOfRange { .. }
    ));
    assert!(ch.with_leakage(1.0).is_err());
    assert!(ch.with_leakage(f32::NAN).is_err());
    assert_eq!(ch.with_leakage(0.0).unwrap(), ch);
}

#[test]
fn with_max_amplitude_rejects_non_positive_or_non_finite() {
    let ch = AfcChannel::<f64>::from_period(1, 200, 0.01, 0.0).unwrap();
    assert!(matches!(
        ch.with_max_amplitude(0.0).unwrap_err(),
        AfcError::NonPositiveAmplitude { .. }
    ));
    assert!(ch.with_max_amplitude(-1.0).is_err());
    assert!(ch.with_max_amplitude(f64::INFINITY).is_err());
    assert_eq!(
        ch.with_max_amplitude(1.0).unwrap().without_max_amplitude(),
        ch
    );
}

#[test]
fn table5_channel_design_constants() {
    for (ch, (h, deg)) in table5_channels::<f64>().iter().zip(TABLE5) {
        let wt = TAU * 10.0 * h as f64 / FS;
        assert!((ch.omega_t() - wt).abs() < 1e-15);
        assert!((ch.cos_omega_t() - wt.cos()).abs() < 1e-15);
        assert!((ch.sin_omega_t() - wt.sin()).abs() < 1e-15);
        assert!((ch.theta() - deg.to_radians()).abs() < 1e-15);
        assert!((ch.cos_theta() - deg.to_radians().cos()).abs() < 1e-15);
        assert!((ch.sin_theta() - deg.to_radians().sin()).abs() < 1e-15);
        assert_eq!(ch.lambda(), TABLE5_LAMBDA);
        assert!(ch.omega_t() < PI);
    }
}

#[test]
fn afc_error_display_names_the_value_and_the_rule() {
    let cases = [
        (
            AfcError::FrequencyOutOfRange {
                freq_hz: 1500.0,
                fs_hz: 2000.0,
            },
            ["1500 Hz", "(0, 1000) Hz"],
        ),
        (
            AfcError::NonPositiveStepSize { lambda: -0.5 },
            ["-0.5", "> 0"],
        ),
        (
            AfcError::LeakageOutOfRange { sigma: 2.0 },
            ["σ = 2", "0 ≤ σ < 1"],
        ),
        (
            AfcError::NonPositiveAmplitude { max_amplitude: 0.0 },
            ["limit 0", "> 0"],
        ),
        (
            AfcError::HarmonicOutOfRange {
                harmonic: 100,
                period_samples: 200,
            },
            ["harmonic 100", "0 < 2·harmonic < period"],
        ),
        (
            AfcError::ChannelOutOfRange { index: 11, len: 11 },
            ["index 11", "< 11"],
        ),
        (
            AfcError::NonFinite {
                what: "lambda",
                value: f64::NAN,
            },
            ["lambda = NaN", "not finite"],
        ),
    ];
    for (e, parts) in cases {
        let msg = format!("{e}");
        for part in parts {
            assert!(msg.contains(part), "{msg:?} lacks {part:?}");
        }
    }
}

/// Envelope decay of e in the loop e(k) = d(k) − u(k−1) (unit gain, one-sample delay) for a
/// channel with phase `theta`: returns ½·ln of max|e| over a late period divided by an early one,
/// per tick, i.e. an estimate of ln|z| of the closed-loop pair.
fn measured_log_root(theta: f64, lambda: f64, harmonic: u32, period: u32) -> f64 {
    let ch = AfcChannel::<f64>::from_period(harmonic, period, lambda, theta).unwrap();
    let wt = TAU * harmonic as f64 / period as f64;
    let mut st = AfcChannelState::new();
    let mut u_prev = 0.0;
    let (k_a, k_b, p) = (1000usize, 3000usize, period as usize);
    let (mut max_a, mut max_b) = (0.0f64, 0.0f64);
    for k in 0..k_b + p {
        let e = (wt * k as f64 + 0.3).cos() - u_prev;
        if (k_a..k_a + p).contains(&k) {
            max_a = max_a.max(e.abs());
        }
        if k >= k_b {
            max_b = max_b.max(e.abs());
        }
        u_prev = ch.tick(&mut st, e);
    }
    (max_b / max_a).ln() / (k_b - k_a) as f64
}

/// The sign convention of θ, for the phase design (eq. (15)): with the loop "plant" P = z^-1
/// from u to −e, eq. (15) read as printed, θ = −∠P(e^{−jωT}) = −ωT, puts both closed-loop
/// roots at |z|² = 1 − λ cos(ωT + θ) = 1 − λ (the fastest), while the opposite sign θ = +ωT
/// gives 1 − λ cos 2ωT (slower) — the characteristic polynomial
/// z² − (2cos ωT − λ cos θ) z + (1 − λ cos(ωT + θ)) of 1 + z^-1 F_ai(z) = 0.
#[test]
fn eq15_sign_theta_minus_omega_t_is_fastest_for_one_sample_delay_plant() {
    let (lambda, h, n) = (0.01, 1, 20); // 100 Hz at 2 kHz, ωT = 0.314
    let wt = TAU * h as f64 / n as f64;
    for theta in [-wt, 0.0, wt] {
        let want = 0.5 * (1.0 - lambda * (wt + theta).cos()).ln();
        let got = measured_log_root(theta, lambda, h, n);
        eprintln!("θ = {theta:+.3} rad: ln|z| measured {got:.6e}, predicted {want:.6e}");
        assert!(
            (got - want).abs() < 0.02 * want.abs(),
            "θ = {theta}: {got} vs {want}"
        );
    }
    assert!(measured_log_root(-wt, lambda, h, n) < measured_log_root(wt, lambda, h, n));
}

/// Table 5 bank (λ = 2.5e-3, θ = 0 instead of the paper's θ since the loop here is the unit
/// gain with one-sample delay) cancels a disturbance made of the 11 odd harmonics 10–210 Hz
/// of a 10 Hz square wave (amplitudes 4/(πh)·5 µm). Slowest channel (210 Hz): |z|² =
/// 1 − λ cos ωT, k₁ = ln 100 / (−½ ln(1 − λ cos 0.66)) ≈ 4700 ticks; run 4 k₁.
fn check_bank_cancels_square_wave_harmonics<F: Float + Debug>() {
    let chans = TABLE5
        .map(|(h, _)| AfcChannel::<F>::from_period(h, 200, c(TABLE5_LAMBDA), F::zero()).unwrap());
    let bank = AfcBank::new(chans);
    let mut st = AfcBankState::new();
    let d = |k: usize| -> f64 {
        TABLE5
            .iter()
            .map(|&(h, _)| {
                let h = h as f64;
                5.0 * 4.0 / (PI * h) * (TAU * h * k as f64 / 200.0).sin()
            })
            .sum()
    };
    let slowest = TAU * 21.0 / 200.0;
    let k1 = (100f64.ln() / (-0.5 * (1.0 - TABLE5_LAMBDA * slowest.cos()).ln())) as usize;
    let n = 4 * k1;
    let mut u_prev = F::zero();
    let (mut first, mut last) = (0.0f64, 0.0f64);
    for k in 0..n + 200 {
        let e = c::<F>(d(k)) - u_prev;
        let ea = e.to_f64().unwrap().abs();
        if k < 200 {
            first = first.max(ea);
        }
        if k >= n {
            last = last.max(ea);
        }
        u_prev = bank.tick(&mut st, e);
    }
    eprintln!(
        "square-wave harmonics: max|e| first period {first:.3} µm, after {n} ticks {last:.2e} µm"
    );
    assert!(last < 0.01 * first, "{last} vs {first}");
}

#[test]
fn table5_bank_cancels_square_wave_harmonics_10_to_210_hz_f32() {
    check_bank_cancels_square_wave_harmonics::<f32>();
}

#[test]
fn table5_bank_cancels_square_wave_harmonics_10_to_210_hz_f64() {
    check_bank_cancels_square_wave_harmonics::<f64>();
}
