//! Design-time code of the MIIC paper (`std`, `f64`): the baseline feedback of eq. (25)
//! ([`feedback`]), the PRBS of the two-run experiment ([`prbs`]), the ETFE and the
//! windowed FIR decoupler of eqs. (14)–(23) ([`dfdc`]), and the MIIC update of eqs.
//! (12)–(13) ([`miic`]). The DFT is `rustfft`'s (forward `X(k) = Σ x(n) e^{−j2πkn/N}`,
//! eqs. 17–18; the inverse is scaled by `1/N` here, eq. 19).
//!
//! (Design-time code validates its inputs and indexes within the checked lengths.)
#![allow(clippy::indexing_slicing)]

use num_complex::Complex;
use rustfft::FftPlanner;
use std::fmt;
use std::vec::Vec;

pub mod dfdc;
pub mod feedback;
pub mod miic;
pub mod prbs;

/// Why a design step failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DesignError {
    /// Two records that must have the same length do not.
    LengthMismatch {
        /// what was compared
        what: &'static str,
        /// the first length
        left: usize,
        /// the second length
        right: usize,
    },
    /// A record is shorter than the algorithm needs.
    TooShort {
        /// which record
        what: &'static str,
        /// its length
        len: usize,
        /// the minimum
        min: usize,
    },
    /// A DFT bin used as a divisor is zero (the excitation has no energy there).
    ZeroBin {
        /// which spectrum
        what: &'static str,
        /// the bin index
        index: usize,
    },
    /// A parameter or sample is NaN/inf or outside its range.
    InvalidParameter {
        /// which parameter
        what: &'static str,
        /// its value
        value: f64,
        /// the rule it breaks
        rule: &'static str,
    },
    /// The plant or controller design failed.
    Plant(diso_plant::PlantError),
    /// A run-time block rejected the designed coefficients.
    Filter(afc_core::FilterError),
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LengthMismatch { what, left, right } => {
                write!(f, "{what}: lengths {left} and {right} must be equal")
            }
            Self::TooShort { what, len, min } => {
                write!(f, "{what} has {len} samples, needs at least {min}")
            }
            Self::ZeroBin { what, index } => {
                write!(f, "{what} is zero at DFT bin {index}: cannot divide by it")
            }
            Self::InvalidParameter { what, value, rule } => {
                write!(f, "{what} = {value} is invalid: {rule}")
            }
            Self::Plant(e) => write!(f, "plant design: {e}"),
            Self::Filter(e) => write!(f, "run-time block: {e}"),
        }
    }
}

impl std::error::Error for DesignError {}

impl From<diso_plant::PlantError> for DesignError {
    fn from(e: diso_plant::PlantError) -> Self {
        Self::Plant(e)
    }
}

impl From<afc_core::FilterError> for DesignError {
    fn from(e: afc_core::FilterError) -> Self {
        Self::Filter(e)
    }
}

/// Forward DFT `X(k) = Σ_n x(n) e^{−j2πkn/N}` of a real record (eqs. 17–18).
///
/// ```
/// let x = ilc::design::dft(&[1.0, 0.0, 0.0, 0.0]);
/// assert!(x.iter().all(|v| (v.re - 1.0).abs() < 1e-15 && v.im.abs() < 1e-15));
/// ```
pub fn dft(x: &[f64]) -> Vec<Complex<f64>> {
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    if !buf.is_empty() {
        FftPlanner::new()
            .plan_fft_forward(buf.len())
            .process(&mut buf);
    }
    buf
}

/// Inverse DFT `x(n) = (1/N) Σ_k X(k) e^{j2πkn/N}` (eq. 19), real part (the spectra here
/// are conjugate-symmetric).
///
/// ```
/// use ilc::design::{dft, idft_real};
/// let x = [0.5, -1.0, 2.0, 0.25, 3.0];
/// let y = idft_real(&dft(&x));
/// assert!(x.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-14));
/// ```
pub fn idft_real(spectrum: &[Complex<f64>]) -> Vec<f64> {
    let mut buf = spectrum.to_vec();
    let n = buf.len();
    if n == 0 {
        return Vec::new();
    }
    FftPlanner::new().plan_fft_inverse(n).process(&mut buf);
    buf.iter().map(|v| v.re / n as f64).collect()
}

/// Periodic Hann window of length `m`: `w(n) = ½(1 − cos(2πn/m))`, `n = 0 … m−1`, maximum
/// `w(m/2) = 1` (the "Hanning window" of the paper; the periodic form puts the peak exactly
/// at the `M/2` shift of eq. 23).
///
/// ```
/// let w = ilc::design::hann_periodic(4);
/// assert!((w[0] - 0.0).abs() < 1e-15 && (w[2] - 1.0).abs() < 1e-15 && (w[1] - 0.5).abs() < 1e-15);
/// ```
pub fn hann_periodic(m: usize) -> Vec<f64> {
    (0..m)
        .map(|n| 0.5 * (1.0 - (core::f64::consts::TAU * n as f64 / m as f64).cos()))
        .collect()
}
