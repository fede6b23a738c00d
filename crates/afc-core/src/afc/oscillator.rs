//! Drift-free oscillator `(cos ωTk, sin ωTk)` from a wrapped integer phase accumulator.
//!
//! The phase is kept as an integer count `c(k) ∈ [0, M)` of `1/M` turns and advanced by an
//! integer step `s` each tick, `c(k+1) = (c(k) + s) mod M`. Integer addition is exact, so
//! `c(k) = (s·k) mod M` for every `k`: the phase never drifts and its period is exactly that of
//! the quantized frequency `s/M` cycles/sample. `cos`/`sin` are evaluated each tick from the
//! *wrapped* count, mapped to an angle in `[−π, π)` rad, with `F`'s `sin_cos` (libm). The
//! per-tick error is therefore that of one conversion, one multiply and one libm call on an
//! angle `≤ π` — about `1e-6` rad in `f32`, `1e-15` rad in `f64` — and does **not** grow with `k`.
//!
//! Two ways to set the frequency:
//! - [`Oscillator::from_period`]: `harmonic` cycles in `period_samples` samples, `M = period`,
//!   `s = harmonic`: exact, no frequency quantization. This is the natural choice for
//!   repetitive motion (a 10 Hz reference at 2 kHz has a 200-sample period; its harmonics are
//!   `harmonic = 1, 3, 5, …`).
//! - [`Oscillator::from_hz`]: `M = 2^32` ([`HZ_PHASE_MODULUS`]), `s = round(f/fs · 2^32)`. The
//!   frequency is quantized to `fs / 2^32` Hz (`4.66e-7` Hz at `fs = 2` kHz); the error is at
//!   most half of that, `|f_q − f| ≤ fs / 2^33` (`2.3e-7` Hz at 2 kHz), reported by
//!   [`Oscillator::frequency_hz`]. This is a (tiny, constant) frequency offset, not drift: the
//!   oscillator is exact for `f_q`, and an AFC channel tracks the resulting slow phase rotation
//!   of the disturbance through its learned `(p, q)`.
//!
//! Cost per tick: one 64-bit add/compare, one `i32 → F` conversion, one multiply, one `sin_cos`.

use super::{from_f64, to_f64, AfcError};
use num_traits::Float;

/// Phase counts per turn used by [`Oscillator::from_hz`]: `2^32`.
///
/// ```
/// assert_eq!(afc_core::afc::HZ_PHASE_MODULUS, 4_294_967_296);
/// ```
pub const HZ_PHASE_MODULUS: u64 = 1 << 32;

/// Oscillator parameters: phase step `s` counts/sample out of a modulus of `M` counts/turn,
/// so `ωT = 2π s / M` rad/sample. State is an [`OscillatorState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator<F> {
    step: u64,
    modulus: u64,
    /// `2π / M` in rad/count
    rad_per_count: F,
    /// `ωT = 2π s / M` in rad/sample, computed in `f64`
    omega_t: f64,
}

/// Oscillator state: the wrapped phase count `c(k) = (s·k) mod M`, `c ∈ [0, M)`.
///
/// `Default` is phase 0 (`cos = 1`, `sin = 0`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OscillatorState {
    count: u64,
}

impl OscillatorState {
    /// Phase 0.
    ///
    /// ```
    /// assert_eq!(afc_core::afc::OscillatorState::new().count(), 0);
    /// ```
    pub const fn new() -> Self {
        Self { count: 0 }
    }

    /// The wrapped phase count `c(k) ∈ [0, M)` (units: `1/M` turn).
    pub const fn count(&self) -> u64 {
        self.count
    }
}

impl<F: Float> Oscillator<F> {
    /// `harmonic` cycles every `period_samples` samples: `ωT = 2π·harmonic/period_samples`
    /// rad/sample, exactly (no frequency quantization). Requires `0 < 2·harmonic < period`.
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// // 30 Hz = 3rd harmonic of a 10 Hz reference at 2 kHz (200-sample period)
    /// let osc = Oscillator::<f32>::from_period(3, 200).unwrap();
    /// assert!((osc.omega_t() - 2.0 * core::f64::consts::PI * 3.0 / 200.0).abs() < 1e-15);
    /// assert_eq!((osc.step(), osc.modulus()), (3, 200));
    /// assert!(Oscillator::<f32>::from_period(100, 200).is_err()); // Nyquist
    /// ```
    pub fn from_period(harmonic: u32, period_samples: u32) -> Result<Self, AfcError> {
        let (s, m) = (u64::from(harmonic), u64::from(period_samples));
        if s == 0 || 2 * s >= m {
            return Err(AfcError::HarmonicOutOfRange {
                harmonic,
                period_samples,
            });
        }
        Self::from_counts(s, m)
    }

    /// `freq_hz` at sample rate `fs_hz`, quantized to `fs/2^32` Hz (see the module docs).
    /// Requires finite values, `fs > 0` and `0 < f < fs/2` (also after quantization).
    ///
    /// ```
    /// use afc_core::afc::Oscillator;
    /// let osc = Oscillator::<f32>::from_hz(10.0, 2000.0).unwrap();
    /// assert_eq!(osc.step(), 21_474_836); // round(10/2000 · 2^32)
    /// let err_hz = osc.frequency_hz(2000.0) - 10.0;
    /// assert!(err_hz.abs() <= 2000.0 / 2f64.powi(33));
    /// assert!(Oscillator::<f32>::from_hz(1000.0, 2000.0).is_err());
    /// ```
    pub fn from_hz(freq_hz: F, fs_hz: F) -> Result<Self, AfcError> {
        let f = to_f64(super::finite(freq_hz, "freq_hz")?, "freq_hz")?;
        let fs = to_f64(super::finite(fs_hz, "fs_hz")?, "fs_hz")?;
        if fs <= 0.0 {
            return Err(AfcError::NonPositiveSampleRate { fs_hz: fs });
        }
        if f <= 0.0 || 2.0 * f >= fs {
            return Err(AfcError::FrequencyOutOfRange {
                freq_hz: f,
                fs_hz: fs,
            });
        }
        // f/fs ∈ (0, 1/2), so the product is in (0, 2^31) and the conversion cannot fail.
        let m = HZ_PHASE_MODULUS;
        let step = num_traits::ToPrimitive::to_u64(&Float::round(f / fs * 4_294_967_296.0))
            .ok_or(AfcError::NotRepresentable { what: "phase step" })?;
        if step == 0 {
            return Err(AfcError::FrequencyBelowResolution {
                freq_hz: f,
                resolution_hz: fs / 4_294_967_296.0,
            });
        }
        if 2 * step >= m {
            return Err(AfcError::FrequencyOutOfRange {
                freq_hz: f,
                fs_hz: fs,
            });
        }
        Self::from_counts(step, m)
    }

    fn from_counts(step: u64, modulus: u64) -> Result<Self, AfcError> {
        // u64 → f64 is exact for modulus ≤ 2^32.
        let m = modulus as f64;
        Ok(Self {
            step,
            modulus,
            rad_per_count: from_f64(core::f64::consts::TAU / m, "2π/M")?,
            omega_t: core::f64::consts::TAU * (step as f64) / m,
        })
    }

    /// Phase step `s` in counts/sample.
    pub const fn step(&self) -> u64 {
        self.step
    }

    /// Modulus `M` in counts/turn.
    pub const fn modulus(&self) -> u64 {
        self.modulus
    }

    /// The (quantized) `ωT = 2π s / M` in rad/sample, as `f64`.
    pub const fn omega_t(&self) -> f64 {
        self.omega_t
    }

    /// The (quantized) frequency `fs · s / M` in Hz at sample rate `fs_hz` (Hz).
    pub fn frequency_hz(&self, fs_hz: f64) -> f64 {
        fs_hz * (self.step as f64) / (self.modulus as f64)
    }

    /// `(cos ωTk, sin ωTk)` at the state's tick `k`. Error bounded independently of `k`.
    #[inline]
    pub fn cos_sin(&self, state: &OscillatorState) -> (F, F) {
        let c = state.count;
        // Centre the wrapped count: [0, M) → [−⌊M/2⌋, ⌈M/2⌉), which fits i32 for M ≤ 2^32.
        let signed = if c < self.modulus - self.modulus / 2 {
            i64::try_from(c).unwrap_or(0)
        } else {
            i64::try_from(c).unwrap_or(0) - i64::try_from(self.modulus).unwrap_or(0)
        };
        // Integer → IEEE float conversion (NumCast) never fails for f32/f64; a float type
        // that could not represent it degrades to phase 0 rather than panicking.
        let n = F::from(i32::try_from(signed).unwrap_or(0)).unwrap_or_else(F::zero);
        let (s, co) = (n * self.rad_per_count).sin_cos();
        (co, s)
    }

    /// `k → k + 1`: `c ← (c + s) mod M`, exactly.
    #[inline]
    pub fn advance(&self, state: &mut OscillatorState) {
        let next = state.count + self.step; // both < 2^32: no overflow
        state.count = if next >= self.modulus {
            next - self.modulus
        } else {
            next
        };
    }
}
