//! Adaptive feedforward cancellation (AFC), section IV of the AFC-DISO paper (Yabui,
//! Murakami, Atsumi, Uchiyama, "Adaptive Feedforward Cancellation for Precise Repetitive Motion
//! in Coarse-Fine Control System", IEEE Access 2024): the run-time blocks.
//!
//! One channel cancels one sinusoidal component of the error at `ωT` rad/sample:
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
//! The other ordering (output from `p(k−1)`, `q(k−1)`) would be `F_ai(z) − λ cos θ`. Because
//! the map depends only on `k − m`, the absolute start phase does not matter: a fresh state
//! starts at `ωTk = 0`.
//!
//! **What the tick reads.** `λ` and `θ` enter eqs. (12)–(13) only through
//! `λ cos(ωTk + θ) = (λ cos θ) cos ωTk − (λ sin θ) sin ωTk` (and the same for the sine), so a
//! channel holds the two learning constants `λ cos θ`, `λ sin θ` ([`AfcLearning`]), computed
//! on the host in `f64` (`diso_plant::afc`), plus its optional leakage and amplitude limit;
//! the oscillator holds an integer phase step and period ([`Oscillator`]). No trigonometry of
//! `λ, θ` or `ωT` runs on the MCU.
//!
//! **Blocks.**
//! - [`AfcChannel`]: one channel with its own drift-free oscillator (28 B in `f32`, state 12 B).
//! - [`AfcBank`]: `N` channels at harmonics of one period (every bank of the paper), summed
//!   (the paper's `Σ_i F_ai`): one exact oscillator per bank evaluated once per tick, the
//!   harmonics by complex rotation of it, then each channel's learning step; enable/disable,
//!   freeze, reset, leakage and clamping for actuator saturation.
//!
//! Where `u` enters the loop (added to the error at the controller input, or after the main
//! controller) is the caller's choice ([`crate::miso`]); this module only maps `e(k)` (the
//! error sample, e.g. µm) to `u(k)` (in the units `λ` gives it).

mod bank;
mod channel;
mod learning;
mod oscillator;

pub(crate) use bank::{rotate, square};
pub use bank::{AfcBank, AfcBankState, GapPhasor, RotationPlan};
pub use channel::{AfcChannel, AfcChannelState};
pub(crate) use learning::output;
pub use learning::AfcLearning;
pub(crate) use oscillator::phasor;
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
pub(crate) use oscillator::F32_COEFFS;
pub use oscillator::{Oscillator, MAX_PERIOD};

use crate::kernel::Sample;
use core::fmt;

/// Why an AFC channel, bank or setting could not be constructed or applied.
///
/// Values are reported as `f64` (NaN if the float type could not be converted).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum AfcError {
    /// A parameter is NaN or ±inf.
    NonFinite {
        /// which parameter, e.g. `"freq_hz"`, `"lambda"`, `"lambda_cos_theta"`
        what: &'static str,
        /// its value
        value: f64,
    },
    /// The sample rate `fs_hz` must be `> 0` Hz.
    NonPositiveSampleRate {
        /// the rejected sample rate in Hz
        fs_hz: f64,
    },
    /// The channel frequency must lie strictly inside `(0, fs/2)`.
    FrequencyOutOfRange {
        /// the rejected frequency in Hz
        freq_hz: f64,
        /// the sample rate in Hz
        fs_hz: f64,
    },
    /// No period of at most [`MAX_PERIOD`] samples holds the frequencies as whole harmonics.
    NoCommonPeriod {
        /// a frequency (Hz) that does not fit the period found for the others
        freq_hz: f64,
        /// the sample rate in Hz
        fs_hz: f64,
    },
    /// `harmonic / period_samples` must lie strictly inside `(0, 1/2)` cycles/sample.
    HarmonicOutOfRange {
        /// number of cycles per period
        harmonic: u32,
        /// period in samples
        period_samples: u32,
    },
    /// The period must be `3 ≤ period ≤ MAX_PERIOD` samples.
    PeriodOutOfRange {
        /// the rejected period in samples
        period_samples: u32,
    },
    /// The step size `λ` must be `> 0` (the learning constants `λ cos θ`, `λ sin θ` may not
    /// both be 0).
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
    /// A channel index is not `< len`.
    ChannelOutOfRange {
        /// the rejected index
        index: usize,
        /// the number of channels
        len: usize,
    },
    /// More channels than the bank's capacity `N`.
    TooManyChannels {
        /// channels given
        channels: usize,
        /// capacity `N`
        capacity: usize,
    },
    /// The channels of a bank must share one period.
    MixedPeriods {
        /// index of the first channel with another period
        index: usize,
        /// its period, samples
        period_samples: u32,
        /// the bank's period (channel 0), samples
        bank_period_samples: u32,
    },
    /// The channels of a bank must be in strictly ascending harmonic order.
    HarmonicsNotAscending {
        /// index of the first channel whose harmonic is not above the previous one
        index: usize,
        /// its harmonic
        harmonic: u32,
    },
    /// The harmonics are so far apart on the bank's rotation grid that reaching them would
    /// take more rotations per tick than [`AfcBank::MAX_ROTATIONS`] (split the bank).
    TooManyRotations {
        /// rotations per tick the channels would need
        rotations: u32,
    },
    /// A design constant is not representable in the float type `F`.
    NotRepresentable {
        /// which constant
        what: &'static str,
    },
    /// A walk over several banks ([`crate::kernel::WalkPlan`]) with a run that does not fit:
    /// no channel, beyond its bank's slots, a bank index out of range, or too many runs.
    InvalidWalk {
        /// the run (for a wrong number of runs: how many were given)
        index: usize,
        /// what is wrong with it
        reason: &'static str,
    },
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
            Self::NoCommonPeriod { freq_hz, fs_hz } => write!(
                f,
                "AFC frequency {freq_hz} Hz at fs = {fs_hz} Hz is not a whole harmonic of a period of at most {MAX_PERIOD} samples shared with the other channels"
            ),
            Self::HarmonicOutOfRange {
                harmonic,
                period_samples,
            } => write!(
                f,
                "AFC harmonic {harmonic} of a {period_samples}-sample period must satisfy 0 < 2·harmonic < period"
            ),
            Self::PeriodOutOfRange { period_samples } => write!(
                f,
                "AFC period {period_samples} samples must satisfy 3 <= period <= {MAX_PERIOD}"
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
            Self::TooManyChannels { channels, capacity } => write!(
                f,
                "AFC bank of {channels} channels exceeds the capacity N = {capacity}"
            ),
            Self::MixedPeriods {
                index,
                period_samples,
                bank_period_samples,
            } => write!(
                f,
                "AFC bank channel {index} has a {period_samples}-sample period; the bank's (channel 0) is {bank_period_samples}"
            ),
            Self::HarmonicsNotAscending { index, harmonic } => write!(
                f,
                "AFC bank channel {index} (harmonic {harmonic}) must be above the previous channel's harmonic"
            ),
            Self::TooManyRotations { rotations } => write!(
                f,
                "AFC bank harmonics need {rotations} phasor rotations per tick, more than {}: split the bank",
                AfcBank::<f32, 0>::MAX_ROTATIONS
            ),
            Self::NotRepresentable { what } => {
                write!(f, "AFC design constant {what} is not representable in the float type")
            }
            Self::InvalidWalk { index, reason } => {
                write!(f, "AFC walk run {index}: {reason}")
            }
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for AfcError {}

/// `x` as `f64` for error reports (NaN if not convertible).
fn report<F: Sample>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

/// Rejects NaN/±inf.
fn finite<F: Sample>(x: F, what: &'static str) -> Result<F, AfcError> {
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
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests;
