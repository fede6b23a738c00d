//! Metrics computed from simulation traces and from closed-loop models.
//!
//! # Spectra: single-bin DFT at exact frequencies
//! [`dft_bin`] evaluates `X(f) = Σ_n x(n) e^{−j2πf n/fs}` at one frequency. Over a window of
//! an **integer number of periods** of `f` (e.g. the last 1 s = 2000 samples of a 10 Hz
//! square-wave response: 10 periods, and an integer number of periods of every harmonic
//! `10·h` Hz) the complex exponentials of distinct harmonics are exactly orthogonal: there is
//! no leakage and no window is needed. [`harmonic_amplitude`] is the single-sided amplitude
//! `2|X(f)|/N`: the amplitude of the sinusoid at `f` in the units of `x` (µm for the error).
//!
//! # Convergence time
//! [`convergence_time`]: the harmonics are evaluated over a sliding window (its length a whole
//! number of periods, e.g. 1 s) advanced by a step (e.g. one period); the convergence time is
//! the **end time** of the earliest window such that it and every later window have all
//! harmonics below the threshold. (The end, not the start: it is the first moment at which an
//! observer of the last second could declare convergence.)

use afc_core::Complex;

/// `X(f) = Σ_n x(n) e^{−j2π f n / fs}` (no normalization), `n` counted from the slice start.
///
/// ```
/// use sim_harness::metrics::dft_bin;
/// let x: Vec<f64> = (0..200).map(|n| (std::f64::consts::TAU * 10.0 * n as f64 / 2000.0).cos()).collect();
/// assert!((dft_bin(&x, 10.0, 2000.0).re - 100.0).abs() < 1e-9); // N/2 for a unit cosine
/// ```
pub fn dft_bin(x: &[f64], f_hz: f64, fs_hz: f64) -> Complex<f64> {
    let w = core::f64::consts::TAU * f_hz / fs_hz;
    // Rotation recurrence re-anchored every 256 samples (exact phase from n·w) to bound drift.
    let mut acc = Complex::new(0.0, 0.0);
    let step = Complex::from_polar(1.0, -w);
    let mut rot = Complex::new(1.0, 0.0);
    for (n, &v) in x.iter().enumerate() {
        if n % 256 == 0 {
            rot = Complex::from_polar(1.0, -w * n as f64);
        }
        acc += rot * v;
        rot *= step;
    }
    acc
}

/// Single-sided amplitude `2|X(f)|/N` of the component of `x` at `f` (units of `x`). Exact
/// (no leakage) when `x` spans an integer number of periods of `f` and of every other
/// component present.
///
/// ```
/// use sim_harness::metrics::harmonic_amplitude;
/// let x: Vec<f64> = (0..2000).map(|n| 0.3 * (std::f64::consts::TAU * 30.0 * n as f64 / 2000.0).sin()
///     + 5.0 * (std::f64::consts::TAU * 10.0 * n as f64 / 2000.0).cos()).collect();
/// assert!((harmonic_amplitude(&x, 30.0, 2000.0) - 0.3).abs() < 1e-12);
/// assert!(harmonic_amplitude(&x, 50.0, 2000.0) < 1e-12);
/// ```
pub fn harmonic_amplitude(x: &[f64], f_hz: f64, fs_hz: f64) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    2.0 * dft_bin(x, f_hz, fs_hz).norm() / x.len() as f64
}

/// Population standard deviation `sqrt(mean((x − mean x)²))` (units of `x`; 0 if empty).
///
/// ```
/// assert_eq!(sim_harness::metrics::std_dev(&[5.0, -5.0, 5.0, -5.0]), 5.0);
/// ```
pub fn std_dev(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// Largest harmonic amplitude of `x` over `freqs_hz` (see [`harmonic_amplitude`]).
pub fn max_harmonic(x: &[f64], freqs_hz: &[f64], fs_hz: f64) -> f64 {
    freqs_hz
        .iter()
        .map(|&f| harmonic_amplitude(x, f, fs_hz))
        .fold(0.0, f64::max)
}

/// Convergence time (s) of `x` (see the module docs): windows of `window` samples ending at
/// `window, window + step, …`; the result is the end time `k_end / fs` of the earliest window
/// from which on every window has all harmonics at `freqs_hz` below `threshold`. `None` if the
/// last window is not below the threshold (not converged), or `x` is shorter than one window.
///
/// ```
/// use sim_harness::metrics::convergence_time;
/// // a 10 Hz sinusoid whose amplitude drops from 1 to 0.1 at t = 2 s (fs = 2 kHz)
/// let x: Vec<f64> = (0..10_000).map(|n| {
///     let a = if n < 4000 { 1.0 } else { 0.1 };
///     a * (std::f64::consts::TAU * 10.0 * n as f64 / 2000.0).sin()
/// }).collect();
/// let t = convergence_time(&x, 2000.0, &[10.0], 0.3, 2000, 200).unwrap();
/// // the window ending at 2.8 s holds 400 samples of amplitude 1 and 1600 of 0.1:
/// // (400 + 160)/2000 = 0.28 < 0.3; the one ending at 2.7 s gives 0.37. So 2.8 s.
/// assert!((t - 2.8).abs() < 1e-9, "{t}");
/// ```
pub fn convergence_time(
    x: &[f64],
    fs_hz: f64,
    freqs_hz: &[f64],
    threshold: f64,
    window: usize,
    step: usize,
) -> Option<f64> {
    if window == 0 || step == 0 || x.len() < window {
        return None;
    }
    let mut converged_from: Option<usize> = None;
    let mut end = window;
    while end <= x.len() {
        let below = max_harmonic(&x[end - window..end], freqs_hz, fs_hz) < threshold;
        match (below, converged_from) {
            (true, None) => converged_from = Some(end),
            (false, Some(_)) => converged_from = None,
            _ => {}
        }
        end += step;
    }
    converged_from.map(|k| k as f64 / fs_hz)
}

/// The smallest `μ` in `[lo, hi]` at which `unstable(μ)` first becomes true, scanning a grid of
/// `n_grid` equal steps and refining the first unstable cell by bisection to `tol`. `None` if
/// every grid point is stable. If `lo` itself is unstable, `Some(lo)`.
///
/// ```
/// use sim_harness::metrics::first_instability;
/// let mu = first_instability(|mu| mu > 0.8123, 0.0, 1.5, 30, 1e-6).unwrap();
/// assert!((mu - 0.8123).abs() < 1e-6);
/// assert!(first_instability(|_| false, 0.0, 1.5, 30, 1e-6).is_none());
/// ```
pub fn first_instability(
    mut unstable: impl FnMut(f64) -> bool,
    lo: f64,
    hi: f64,
    n_grid: usize,
    tol: f64,
) -> Option<f64> {
    if unstable(lo) {
        return Some(lo);
    }
    let n = n_grid.max(1);
    let mut prev = lo;
    for i in 1..=n {
        let mu = lo + (hi - lo) * i as f64 / n as f64;
        if unstable(mu) {
            let (mut a, mut b) = (prev, mu);
            while b - a > tol {
                let m = 0.5 * (a + b);
                if unstable(m) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(b);
        }
        prev = mu;
    }
    None
}

/// `20 log10 |X_out(f) / X_in(f)|` from two records of the same length (eq. (22) of the
/// AFC-DISO paper with single-bin DFTs at `f`), dB.
pub fn gain_db(input: &[f64], output: &[f64], f_hz: f64, fs_hz: f64) -> f64 {
    let ratio = dft_bin(output, f_hz, fs_hz) / dft_bin(input, f_hz, fs_hz);
    20.0 * ratio.norm().log10()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square wave of ±5 over 10 whole periods: the odd harmonics are 4·5/(π h), the even
    /// ones vanish to rounding (exact orthogonality over whole periods, no leakage).
    #[test]
    fn square_wave_harmonics_are_exact_over_whole_periods() {
        let x: Vec<f64> = (0..2000)
            .map(|k| if k % 200 < 100 { 5.0 } else { -5.0 })
            .collect();
        // A sampled square wave's harmonic amplitudes differ from 20/(πh) by the sampling:
        // exact discrete value 2·5/(N_p) · |Σ_{n<100} e^{-j2πhn/200}| · 2 / ... computed here.
        for h in 1..=21 {
            let a = harmonic_amplitude(&x, 10.0 * h as f64, 2000.0);
            if h % 2 == 0 {
                assert!(a < 1e-10, "{h}: {a}");
            } else {
                let w = core::f64::consts::TAU * h as f64 / 200.0;
                let exact = 2.0 * 10.0 / 200.0 * (0.5 * 100.0 * w).sin().abs() / (0.5 * w).sin();
                assert!((a - exact).abs() < 1e-9, "{h}: {a} vs {exact}");
            }
        }
    }
}
