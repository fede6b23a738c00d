//! A bank of `N` AFC channels whose outputs are summed (the paper's `Σ_i F_ai`).

use super::channel::{AfcChannel, AfcChannelState};
use super::AfcError;
use crate::biquad::Biquad;
use crate::frequency::FrequencyResponse;
use num_complex::Complex;
use num_traits::Float;

/// Parameters of `N` AFC channels fed by the same error `e(k)`; the output is
/// `u(k) = Σ_i u_i(k)` (eq. (11) per channel). State: [`AfcBankState`].
///
/// # Saturation and wind-up: what is offered and when to use it
///
/// When an actuator saturates, the error no longer responds to `u`, and a learning AFC keeps
/// integrating (`p`, `q` grow without bound: wind-up). Offered, from the bluntest to the
/// gentlest:
///
/// - **Freeze** ([`AfcBankState::set_learning`]`(false)`): every channel holds `p`, `q`
///   exactly and keeps outputting its sinusoid. Use while the actuator is known to be
///   saturated (e.g. the saturation block reports clipping), then resume; the learned
///   compensation is not lost.
/// - **Disable a channel** ([`AfcBankState::set_enabled`]): it outputs 0 and does not learn;
///   its `p`, `q` are **kept** (re-enabling resumes the learned compensation, in phase,
///   because its oscillator keeps running). Clear them with [`AfcBankState::reset_channel`].
///   Use to take a harmonic out of the loop (e.g. one that destabilizes after a plant change).
/// - **Reset** ([`AfcBankState::reset`]): all `p`, `q` ← 0 (phases, enables and the learning
///   switch are kept). Use after a fault or a change of reference.
/// - **Amplitude clamp** ([`AfcBank::with_max_amplitude`], per channel
///   [`AfcChannel::with_max_amplitude`]): `√(p² + q²) ≤ max` per channel, so `|u| ≤ N·max`.
///   Use with `max` below the actuator's stroke so the AFC alone cannot saturate it.
/// - **Leakage** ([`AfcBank::with_leakage`], per channel [`AfcChannel::with_leakage`]):
///   `p ← (1−σ)p` before each update; bounded `p`, `q` in every case, at the price of a finite
///   notch depth at each `ω`. Use as a safety net with a small `σ`.
///
/// The [`FrequencyResponse`] (and [`lti_equivalents`](Self::lti_equivalents)) is the LTI
/// equivalent `Σ_i F_ai` of eq. (14); it describes the bank exactly only with leakage 0, no
/// clamp active, every channel enabled and learning on.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "F: serde::Serialize + Copy",
        deserialize = "F: serde::Deserialize<'de> + Copy"
    ))
)]
pub struct AfcBank<F, const N: usize> {
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_array"))]
    channels: [AfcChannel<F>; N],
}

/// Learned state of an [`AfcBank`]: each channel's `p`, `q` and oscillator phase, the
/// per-channel enable flags and the bank-wide learning switch.
///
/// [`new`](Self::new)/`Default`: all `p = q = 0`, all phases 0, every channel enabled,
/// learning on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AfcBankState<F, const N: usize> {
    channels: [AfcChannelState<F>; N],
    enabled: [bool; N],
    learning: bool,
}

impl<F: Float, const N: usize> Default for AfcBankState<F, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Float, const N: usize> AfcBankState<F, N> {
    /// Fresh state: `p = q = 0`, phase 0, all channels enabled, learning on.
    ///
    /// ```
    /// let s = afc_core::afc::AfcBankState::<f32, 3>::new();
    /// assert!(s.is_learning() && s.is_enabled(2) == Some(true) && s.is_enabled(3).is_none());
    /// ```
    pub fn new() -> Self {
        Self {
            channels: [AfcChannelState::new(); N],
            enabled: [true; N],
            learning: true,
        }
    }

    /// Clears every channel's `p`, `q` to 0. Phases, enable flags and the learning switch
    /// are kept.
    pub fn reset(&mut self) {
        self.channels.iter_mut().for_each(AfcChannelState::reset);
    }

    /// Clears channel `index`'s `p`, `q` to 0.
    pub fn reset_channel(&mut self, index: usize) -> Result<(), AfcError> {
        self.channels
            .get_mut(index)
            .map(AfcChannelState::reset)
            .ok_or(AfcError::ChannelOutOfRange { index, len: N })
    }

    /// Enables or disables channel `index`. A disabled channel outputs 0, does not learn and
    /// keeps its `p`, `q`; its oscillator keeps running.
    pub fn set_enabled(&mut self, index: usize, enabled: bool) -> Result<(), AfcError> {
        let flag = self
            .enabled
            .get_mut(index)
            .ok_or(AfcError::ChannelOutOfRange { index, len: N })?;
        *flag = enabled;
        Ok(())
    }

    /// Whether channel `index` is enabled (`None` if `index ≥ N`).
    pub fn is_enabled(&self, index: usize) -> Option<bool> {
        self.enabled.get(index).copied()
    }

    /// Learning switch for all channels: `false` freezes every `p`, `q` exactly (no update,
    /// no leakage) while the outputs continue.
    pub fn set_learning(&mut self, learning: bool) {
        self.learning = learning;
    }

    /// Whether the bank learns (see [`set_learning`](Self::set_learning)).
    pub fn is_learning(&self) -> bool {
        self.learning
    }

    /// Channel `index`'s state (`None` if `index ≥ N`).
    pub fn channel(&self, index: usize) -> Option<&AfcChannelState<F>> {
        self.channels.get(index)
    }

    /// All channel states.
    pub fn channels(&self) -> &[AfcChannelState<F>; N] {
        &self.channels
    }
}

impl<F: Float, const N: usize> AfcBank<F, N> {
    /// Bank of the given channels.
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcBankState, AfcChannel};
    /// # fn main() -> Result<(), afc_core::afc::AfcError> {
    /// // 10 Hz and 30 Hz of a 10 Hz reference at 2 kHz (200-sample period)
    /// let bank = AfcBank::new([
    ///     AfcChannel::<f32>::from_period(1, 200, 2.5e-3, (-11.23f32).to_radians())?,
    ///     AfcChannel::<f32>::from_period(3, 200, 2.5e-3, (-43.26f32).to_radians())?,
    /// ]);
    /// let mut state = AfcBankState::new();
    /// let u = bank.tick(&mut state, 1.0); // e(0) = 1 µm
    /// assert!((u - 2.5e-3 * ((-11.23f32).to_radians().cos() + (-43.26f32).to_radians().cos())).abs() < 1e-7);
    /// # Ok(()) }
    /// ```
    pub const fn new(channels: [AfcChannel<F>; N]) -> Self {
        Self { channels }
    }

    /// The same bank with leakage `σ` on every channel ([`AfcChannel::with_leakage`]).
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcChannel};
    /// let bank = AfcBank::new([AfcChannel::<f32>::from_period(1, 200, 0.01, 0.0).unwrap()]);
    /// assert!(bank.with_leakage(1e-5).is_ok() && bank.with_leakage(1.0).is_err());
    /// ```
    pub fn with_leakage(self, sigma: F) -> Result<Self, AfcError> {
        let mut channels = self.channels;
        for ch in channels.iter_mut() {
            *ch = ch.with_leakage(sigma)?;
        }
        Ok(Self { channels })
    }

    /// The same bank with every channel's `√(p² + q²)` clamped to `max_amplitude` (units of
    /// `u`, `> 0`), so `|u| ≤ N·max_amplitude` ([`AfcChannel::with_max_amplitude`]).
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcChannel};
    /// let bank = AfcBank::new([AfcChannel::<f32>::from_period(1, 200, 0.01, 0.0).unwrap()]);
    /// assert!(bank.with_max_amplitude(5.0).is_ok() && bank.with_max_amplitude(-5.0).is_err());
    /// ```
    pub fn with_max_amplitude(self, max_amplitude: F) -> Result<Self, AfcError> {
        let mut channels = self.channels;
        for ch in channels.iter_mut() {
            *ch = ch.with_max_amplitude(max_amplitude)?;
        }
        Ok(Self { channels })
    }

    /// The channels' parameters.
    pub fn channels(&self) -> &[AfcChannel<F>; N] {
        &self.channels
    }

    /// Channel `index`'s parameters (`None` if `index ≥ N`).
    pub fn channel(&self, index: usize) -> Option<&AfcChannel<F>> {
        self.channels.get(index)
    }

    /// Each channel's eq. (14) `F_ai` as a [`Biquad`].
    pub fn lti_equivalents(&self) -> [Biquad<F>; N] {
        self.channels.map(|ch| ch.lti_equivalent())
    }

    /// One tick: `e(k)` (error units) in, `u(k) = Σ_i u_i(k)` (same units) out. Enabled
    /// channels [`tick`](AfcChannel::tick) (or [`tick_frozen`](AfcChannel::tick_frozen) when
    /// learning is off); disabled channels only advance their oscillator. O(N), never panics.
    pub fn tick(&self, state: &mut AfcBankState<F, N>, e: F) -> F {
        let learning = state.learning;
        self.channels
            .iter()
            .zip(state.channels.iter_mut())
            .zip(state.enabled.iter())
            .fold(F::zero(), |acc, ((ch, st), &enabled)| {
                if !enabled {
                    ch.skip(st);
                    acc
                } else if learning {
                    acc + ch.tick(st, e)
                } else {
                    acc + ch.tick_frozen(st)
                }
            })
    }
}

impl<F: Float, const N: usize> FrequencyResponse<F> for AfcBank<F, N> {
    /// `Σ_i F_ai(e^{jωT})`, eq. (14) per channel, at `omega_t` rad/sample. Exact for the
    /// time-varying bank only with leakage 0, no clamp, all channels enabled, learning on.
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        self.channels
            .iter()
            .fold(Complex::new(F::zero(), F::zero()), |acc, ch| {
                acc + ch.freq_response(omega_t)
            })
    }
}
