//! Second-order section (biquad) coefficients and their transposed direct form II state.

use crate::error::FilterError;
use crate::frequency::{poly_z_inv, FrequencyResponse};
use num_complex::Complex;
use num_traits::Float;

/// Coefficients of `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
///
/// The papers' convention: `a1`, `a2` are **added** in the denominator, so the difference
/// equation is `y = b0 x + b1 x[-1] + b2 x[-2] - a1 y[-1] - a2 y[-2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad<F> {
    b: [F; 3],
    a: [F; 2],
}

impl<F: Float> Biquad<F> {
    /// Coefficients from `b = [b0, b1, b2]` and `a = [a0, a1, a2]`; everything is divided by `a0`.
    pub fn new(b: [F; 3], a: [F; 3]) -> Result<Self, FilterError> {
        for (index, v) in b.iter().enumerate() {
            if !v.is_finite() {
                return Err(FilterError::NonFinite { what: "b", index });
            }
        }
        for (index, v) in a.iter().enumerate() {
            if !v.is_finite() {
                return Err(FilterError::NonFinite { what: "a", index });
            }
        }
        let [a0, a1, a2] = a;
        if a0 == F::zero() {
            return Err(FilterError::ZeroLeadingDenominator);
        }
        Ok(Self {
            b: [b[0] / a0, b[1] / a0, b[2] / a0],
            a: [a1 / a0, a2 / a0],
        })
    }

    /// Numerator `[b0, b1, b2]`.
    pub fn b(&self) -> [F; 3] {
        self.b
    }

    /// Denominator `[1, a1, a2]`.
    pub fn a(&self) -> [F; 3] {
        [F::one(), self.a[0], self.a[1]]
    }
}

impl<F: Float> FrequencyResponse<F> for Biquad<F> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        poly_z_inv(&self.b, omega_t) / poly_z_inv(&self.a(), omega_t)
    }
}
