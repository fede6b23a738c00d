//! Adaptive feedforward cancellation (AFC), section IV of the AFC-DISO paper.
//!
//! One [`AfcChannel`] cancels one sinusoidal component of the error at `ω` (rad/s):
//!
//! ```text
//! u(k) = p(k) cos(ωTk) + q(k) sin(ωTk)                          eq. (11)
//! p(k) = p(k-1) + λ e(k) cos(ωTk + θ)                           eq. (12), recursive form
//! q(k) = q(k-1) + λ e(k) sin(ωTk + θ)                           eq. (13), recursive form
//! ```
//!
//! and its input/output map `e → u` is exactly the LTI filter of eq. (14)
//!
//! ```text
//!                cos θ − cos(ωT + θ) z^-1
//! F_ai(z) = λ · --------------------------
//!                 1 − 2 cos(ωT) z^-1 + z^-2
//! ```
//!
//! **Ordering (resolved here, the paper only gives the sums).** At tick `k` the channel first
//! learns from `e(k)` (p, q then hold the sums of eqs. (12)–(13) *including* `m = k`) and then
//! outputs `u(k)` of eq. (11) from these updated coefficients. Expanding,
//! `u(k) = λ Σ_{m≤k} e(m) cos(ωT(k−m) − θ)`, an impulse response `h(n) = λ cos(ωTn − θ)`,
//! `n ≥ 0`, whose z-transform is eq. (14) — including its direct feedthrough `h(0) = λ cos θ`.
//! The other ordering (output from `p(k−1)`, `q(k−1)`) would be `F_ai(z) − λ cos θ`, not eq. (14).
//! The equality is checked sample by sample in the tests
//! (`time_varying_channel_equals_eq14_filter_sample_by_sample_f64`). Because the map depends
//! only on `k − m`, the absolute start phase of the oscillator does not matter: a fresh state
//! starts at `ωTk = 0` (the paper's sums start at `m = 1`; with `p = q = 0` initially this is
//! the same filter).
//!
//! Where `u` enters the loop (added to the error at the controller input, or after the main
//! controller) is the caller's choice; this module only maps `e(k)` (the error sample, in the
//! error's units, e.g. µm) to `u(k)` (in the same units: `λ` is dimensionless).
//!
//! The oscillator `ωTk` is never computed from a growing `k`: see [`Oscillator`].
//!
//! [`AfcBank`] sums `N` channels (the paper's `Σ_i F_ai`) and adds the switches an engineer
//! needs around actuator saturation (enable/disable, freeze, reset, leakage, clamping).

mod bank;
mod channel;
pub mod design;
mod oscillator;

pub use bank::{AfcBank, AfcBankState};
pub use channel::{AfcChannel, AfcChannelState};
pub use oscillator::{Oscillator, OscillatorState, HZ_PHASE_MODULUS};

use crate::error::FilterError;
use core::fmt;
use num_traits::Float;

/// Why an AFC channel, bank or setting could not be constructed or applied.
///
/// Values are reported as `f64` (NaN if the float type could not be converted).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum AfcError {
    /// A parameter is NaN or ±inf.
    NonFinite {
        /// which parameter, e.g. `"freq_hz"`, `"lambda"`, `"theta_rad"`
        what: &'static str,
        /// its value
        value: f64,
    },
    /// The sample rate `fs_hz` must be `> 0` Hz.
    NonPositiveSampleRate {
        /// the rejected sample rate in Hz
        fs_hz: f64,
    },
    /// The channel frequency must lie strictly inside `(0, fs/2)` (after quantization).
    FrequencyOutOfRange {
        /// the rejected frequency in Hz
        freq_hz: f64,
        /// the sample rate in Hz
        fs_hz: f64,
    },
    /// The frequency is positive but rounds to a zero phase step (below `fs / 2^32`).
    FrequencyBelowResolution {
        /// the rejected frequency in Hz
        freq_hz: f64,
        /// the oscillator's frequency resolution `fs / 2^32` in Hz
        resolution_hz: f64,
    },
    /// `harmonic / period_samples` must lie strictly inside `(0, 1/2)` cycles/sample.
    HarmonicOutOfRange {
        /// number of cycles per period
        harmonic: u32,
        /// period in samples
        period_samples: u32,
    },
    /// The step size `λ` must be `> 0`.
    NonPositiveStepSize {
        /// the rejected `λ`
        lambda: f64,
    },
    /// The leakage `σ` must satisfy `0 ≤ σ < 1`.
    LeakageOutOfRange {
        /// the rejected `σ`
        sigma: f64,
    },
    /// The amplitude limit of `|(p, q)|` must be `> 0` (in the units of `u`).
    NonPositiveAmplitude {
        /// the rejected limit
        max_amplitude: f64,
    },
    /// A channel index is not `< N`.
    ChannelOutOfRange {
        /// the rejected index
        index: usize,
        /// the number of channels `N`
        len: usize,
    },
    /// A design constant is not representable in the float type `F`.
    NotRepresentable {
        /// which constant
        what: &'static str,
    },
    /// The LTI equivalent of eq. (14) was rejected by [`crate::Biquad::new`].
    Lti(FilterError),
}

impl fmt::Display for AfcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, value } => {
                write!(f, "AFC parameter {what} = {value} is not finite")
            }
            Self::NonPositiveSampleRate { fs_hz } => {
                write!(f, "AFC sample rate fs = {fs_hz} Hz must be > 0")
            }
            Self::FrequencyOutOfRange { freq_hz, fs_hz } => write!(
                f,
                "AFC frequency {freq_hz} Hz must lie strictly inside (0, fs/2) = (0, {}) Hz",
                fs_hz / 2.0
            ),
            Self::FrequencyBelowResolution {
                freq_hz,
                resolution_hz,
            } => write!(
                f,
                "AFC frequency {freq_hz} Hz is below the oscillator resolution fs/2^32 = {resolution_hz} Hz"
            ),
            Self::HarmonicOutOfRange {
                harmonic,
                period_samples,
            } => write!(
                f,
                "AFC harmonic {harmonic} of a {period_samples}-sample period must satisfy 0 < 2·harmonic < period"
            ),
            Self::NonPositiveStepSize { lambda } => {
                write!(f, "AFC step size λ = {lambda} must be > 0")
            }
            Self::LeakageOutOfRange { sigma } => {
                write!(f, "AFC leakage σ = {sigma} must satisfy 0 ≤ σ < 1")
            }
            Self::NonPositiveAmplitude { max_amplitude } => {
                write!(f, "AFC amplitude limit {max_amplitude} must be > 0")
            }
            Self::ChannelOutOfRange { index, len } => {
                write!(f, "AFC channel index {index} must be < {len}")
            }
            Self::NotRepresentable { what } => {
                write!(f, "AFC design constant {what} is not representable in the float type")
            }
            Self::Lti(e) => write!(f, "AFC eq. (14) LTI equivalent rejected: {e}"),
        }
    }
}

impl From<FilterError> for AfcError {
    fn from(e: FilterError) -> Self {
        Self::Lti(e)
    }
}

/// `x` as `f64` for error reports (NaN if not convertible).
fn report<F: Float>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

/// `x` as `f64` for design computations; a parameter that has no `f64` value is an error.
fn to_f64<F: Float>(x: F, what: &'static str) -> Result<f64, AfcError> {
    x.to_f64().ok_or(AfcError::NotRepresentable { what })
}

/// An `f64` design constant as `F`.
fn from_f64<F: Float>(x: f64, what: &'static str) -> Result<F, AfcError> {
    F::from(x).ok_or(AfcError::NotRepresentable { what })
}

/// Rejects NaN/±inf.
fn finite<F: Float>(x: F, what: &'static str) -> Result<F, AfcError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(AfcError::NonFinite {
            what,
            value: report(x),
        })
    }
}

#[cfg(test)]
mod tests;
