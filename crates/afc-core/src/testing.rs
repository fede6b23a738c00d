//! Test helpers: tolerant comparison and independent references.

extern crate std;

use num_complex::Complex;

pub mod afc_diso_paper;

/// `|a - b| <= max(rtol * max(|a|, |b|), atol)`.
pub fn isclose(a: f64, b: f64, rtol: f64, atol: f64) -> bool {
    (a - b).abs() <= (rtol * a.abs().max(b.abs())).max(atol)
}

/// DTFT `Σ h[k] e^{-j ω k}` of a (long, decayed) impulse response at `omega_t` rad/sample.
pub fn dft_of_impulse_response(h: &[f64], omega_t: f64) -> Complex<f64> {
    h.iter()
        .enumerate()
        .map(|(k, &v)| Complex::from_polar(v, -omega_t * k as f64))
        .sum()
}
