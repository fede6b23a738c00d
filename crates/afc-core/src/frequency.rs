//! The one frequency-response trait of nanoservo, and combinators over it.
//!
//! Every LTI block implements [`FrequencyResponse`]; design and analysis code (margins,
//! sensitivity peaks, AFC phase design) is written against this trait only.

use num_complex::Complex;
use num_traits::Float;

/// Frequency response of a discrete-time LTI block.
///
/// `omega_t` is the normalized angular frequency `ω·T` in rad/sample (ω in rad/s, T the sample
/// time in s), so `H(e^{jωT})` is evaluated on the unit circle. Nyquist is `ω·T = π`.
pub trait FrequencyResponse<F: Float> {
    /// `H(e^{j·omega_t})`, `omega_t` in rad/sample.
    fn freq_response(&self, omega_t: F) -> Complex<F>;

    /// `H` at `f_hz` (Hz) for a block sampled at `fs_hz` (Hz).
    fn freq_response_hz(&self, f_hz: F, fs_hz: F) -> Complex<F> {
        let two_pi = F::from(core::f64::consts::TAU).unwrap_or_else(F::zero);
        self.freq_response(two_pi * f_hz / fs_hz)
    }
}

impl<F: Float, T: FrequencyResponse<F> + ?Sized> FrequencyResponse<F> for &T {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        (**self).freq_response(omega_t)
    }
}

/// Series connection `H = A·B` of two blocks.
#[derive(Clone, Copy, Debug)]
pub struct Series<A, B>(pub A, pub B);

impl<F: Float, A: FrequencyResponse<F>, B: FrequencyResponse<F>> FrequencyResponse<F>
    for Series<A, B>
{
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        self.0.freq_response(omega_t) * self.1.freq_response(omega_t)
    }
}

/// Parallel connection `H = A + B` of two blocks.
#[derive(Clone, Copy, Debug)]
pub struct Parallel<A, B>(pub A, pub B);

impl<F: Float, A: FrequencyResponse<F>, B: FrequencyResponse<F>> FrequencyResponse<F>
    for Parallel<A, B>
{
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        self.0.freq_response(omega_t) + self.1.freq_response(omega_t)
    }
}

/// A frequency response given by a closure `omega_t ↦ H(e^{j·omega_t})`.
#[derive(Clone, Copy, Debug)]
pub struct FnResponse<C>(pub C);

impl<F: Float, C: Fn(F) -> Complex<F>> FrequencyResponse<F> for FnResponse<C> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        (self.0)(omega_t)
    }
}

/// Evaluates a polynomial in `z^-1`, `p[0] + p[1] z^-1 + ...`, at `z = e^{j·omega_t}`.
///
/// Horner's scheme in `w = z^-1 = e^{-j·omega_t}`.
pub fn poly_z_inv<F: Float>(p: &[F], omega_t: F) -> Complex<F> {
    let w = Complex::new(omega_t.cos(), -omega_t.sin());
    p.iter()
        .rev()
        .fold(Complex::new(F::zero(), F::zero()), |acc, &c| acc * w + c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poly_z_inv_matches_direct_sum() {
        let p = [1.0_f64, -0.5, 0.25];
        let wt = 0.7_f64;
        let direct = Complex::new(1.0, 0.0)
            + Complex::from_polar(-0.5, -wt)
            + Complex::from_polar(0.25, -2.0 * wt);
        let h = poly_z_inv(&p, wt);
        assert!((h - direct).norm() < 1e-15);
    }

    #[test]
    fn series_and_parallel_compose() {
        let a = FnResponse(|_w: f64| Complex::new(2.0, 0.0));
        let b = FnResponse(|_w: f64| Complex::new(0.0, 1.0));
        assert_eq!(Series(a, b).freq_response(0.1), Complex::new(0.0, 2.0));
        assert_eq!(Parallel(a, b).freq_response(0.1), Complex::new(2.0, 1.0));
    }
}
