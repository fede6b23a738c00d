//! One AFC channel with its own oscillator, eqs. (11)–(14) of the AFC-DISO paper: parameters
//! [`AfcChannel`], learned state [`AfcChannelState`].

use super::learning::{output, AfcLearning};
use super::oscillator::Oscillator;
use super::AfcError;
use crate::frequency::FrequencyResponse;
use crate::kernel::Sample;
use crate::sample::finite_or_zero;
use num_complex::Complex;

/// One AFC channel (eqs. (11)–(13)): a drift-free [`Oscillator`] (harmonic `h` of a period of
/// `M` samples) and the channel's [`AfcLearning`] constants. Immutable, shareable, swappable
/// between ticks; 28 bytes in `f32`. The learned `(p, q)` and the phase count live in
/// [`AfcChannelState`].
///
/// Built from host-computed constants (`diso_plant::afc::channel` turns `λ`, `θ` or a
/// frequency in Hz into them); the tick does no trigonometry but the oscillator's short
/// polynomial. Several channels at harmonics of one period are cheaper as an
/// [`super::AfcBank`] (one oscillator, rotations).
///
/// **Non-finite error samples.** A NaN/±inf `e(k)` is treated as `e(k) = 0` (no learning
/// that tick; leakage, if configured, still applies). If an update overflows (a non-finite
/// `p`, `q` or output from huge finite errors), the learned `p`, `q` are reset to 0 and the
/// tick outputs 0. So `p`, `q` and `u` are always finite.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_array::AfcChannelFields<F>",
        into = "crate::serde_array::AfcChannelFields<F>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + serde::Deserialize<'de>"
        )
    )
)]
pub struct AfcChannel<F> {
    osc: Oscillator<F>,
    learning: AfcLearning<F>,
}

/// Learned state of one AFC channel: the coefficients `p`, `q` of eqs. (12)–(13) (units of
/// `u`) and the oscillator's phase count `(h·k) mod M`.
///
/// `Default`/[`new`](Self::new) is `p = q = 0` at phase 0. A reset of the learning is
/// [`reset`](Self::reset) (keeps the phase) or `state = Default::default()`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AfcChannelState<F> {
    pub(super) pq: [F; 2],
    count: u32,
}

impl<F: Sample> Default for AfcChannelState<F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Sample> AfcChannelState<F> {
    /// `p = q = 0`, phase 0.
    ///
    /// ```
    /// let s = afc_core::afc::AfcChannelState::<f32>::new();
    /// assert_eq!((s.p(), s.q()), (0.0, 0.0));
    /// ```
    pub fn new() -> Self {
        Self {
            pq: [F::zero(); 2],
            count: 0,
        }
    }

    /// Learned cosine coefficient `p(k)` of eq. (12) (units of `u`).
    pub fn p(&self) -> F {
        self.pq[0]
    }

    /// Learned sine coefficient `q(k)` of eq. (13) (units of `u`).
    pub fn q(&self) -> F {
        self.pq[1]
    }

    /// Amplitude `√(p² + q²)` of the channel's output sinusoid (units of `u`).
    pub fn amplitude(&self) -> F {
        self.p().hypot(self.q())
    }

    /// Clears the learned `p`, `q` to 0; the phase is kept.
    pub fn reset(&mut self) {
        self.pq = [F::zero(); 2];
    }

    /// The phase count `(h·k) mod M` (for diagnostics and tests).
    pub fn phase_count(&self) -> u32 {
        self.count
    }
}

impl<F: Sample> AfcChannel<F> {
    /// A channel from its oscillator and learning constants (both validated already).
    ///
    /// ```
    /// use afc_core::afc::{AfcChannel, AfcLearning, Oscillator};
    /// // 30 Hz at 2 kHz = 3rd harmonic of the 200-sample period of a 10 Hz reference
    /// let ch = AfcChannel::new(Oscillator::<f32>::new(3, 200).unwrap(), AfcLearning::new(2.5e-3, 0.0).unwrap());
    /// assert_eq!(ch.oscillator().harmonic(), 3);
    /// ```
    pub fn new(oscillator: Oscillator<F>, learning: AfcLearning<F>) -> Self {
        Self {
            osc: oscillator,
            learning,
        }
    }

    /// Harmonic `harmonic` of a period of `period_samples` samples with learning constants
    /// `λ cos θ`, `λ sin θ` (the tick constants, computed on the host).
    ///
    /// Errors: those of [`Oscillator::new`] and [`AfcLearning::new`].
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// let ch = AfcChannel::<f64>::from_period(3, 200, 1.82e-3, -1.71e-3).unwrap();
    /// assert!((ch.oscillator().omega_t() - 2.0 * core::f64::consts::PI * 3.0 / 200.0).abs() < 1e-15);
    /// assert!(AfcChannel::<f64>::from_period(0, 200, 2.5e-3, 0.0).is_err());
    /// ```
    pub fn from_period(
        harmonic: u32,
        period_samples: u32,
        lambda_cos_theta: F,
        lambda_sin_theta: F,
    ) -> Result<Self, AfcError> {
        Ok(Self::new(
            Oscillator::new(harmonic, period_samples)?,
            AfcLearning::new(lambda_cos_theta, lambda_sin_theta)?,
        ))
    }

    /// The same channel with other learning constants (e.g. with leakage or a limit).
    pub fn with_learning(self, learning: AfcLearning<F>) -> Self {
        Self { learning, ..self }
    }

    /// The drift-free oscillator.
    pub fn oscillator(&self) -> &Oscillator<F> {
        &self.osc
    }

    /// The learning constants.
    pub fn learning(&self) -> &AfcLearning<F> {
        &self.learning
    }

    /// The same channel in another float type (`None` if a constant does not fit).
    pub fn cast<G: Sample>(&self) -> Option<AfcChannel<G>> {
        Some(AfcChannel {
            osc: self.osc.cast()?,
            learning: self.learning.cast()?,
        })
    }

    /// `(cos ωTk, sin ωTk)` at the state's current tick `k`.
    #[inline]
    pub fn cos_sin(&self, state: &AfcChannelState<F>) -> (F, F) {
        self.osc.phasor(state.count)
    }

    /// One tick with learning: takes `e(k)` (error units), returns `u(k)` (units of `u`).
    /// Order: learn from `e(k)`, then output from the updated `p(k)`, `q(k)`, then advance
    /// `k` (module docs). O(1), never panics; non-finite `e` is treated as 0.
    #[inline]
    pub fn process(&self, state: &mut AfcChannelState<F>, e: F) -> F {
        let (c, s) = self.cos_sin(state);
        let u = if self.learning.is_plain() {
            self.learning
                .learn::<true>(&mut state.pq, finite_or_zero(e), c, s, F::zero())
        } else {
            self.learning
                .learn::<false>(&mut state.pq, finite_or_zero(e), c, s, F::zero())
        };
        self.osc.advance(&mut state.count);
        if u.is_finite() {
            u
        } else {
            state.reset();
            F::zero()
        }
    }

    /// One tick with learning frozen: `p`, `q` are held exactly (no update, no leakage); the
    /// output `u(k) = p c + q s` continues and the oscillator advances. Use while the actuator
    /// is saturated and the error does not reflect the AFC's action.
    #[inline]
    pub fn tick_frozen(&self, state: &mut AfcChannelState<F>) -> F {
        let (c, s) = self.cos_sin(state);
        self.osc.advance(&mut state.count);
        output(&state.pq, c, s, F::zero())
    }

    /// Advances the oscillator one tick without output or learning (a disabled channel), so
    /// it stays in phase with the disturbance.
    #[inline]
    pub fn skip(&self, state: &mut AfcChannelState<F>) {
        self.osc.advance(&mut state.count);
    }
}

impl<F: Sample> FrequencyResponse<F> for AfcChannel<F> {
    /// `F_ai(e^{jωT})` of eq. (14) at `omega_t` rad/sample (infinite at the channel's own
    /// `ωT`). Host-side analysis: computes `cos`/`sin` of the channel's `ωT` in `F`.
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        eq14_response(&self.learning, self.osc.omega_t(), omega_t)
    }
}

/// `F_ai(e^{jω})` of eq. (14) for a channel at `w0 = ωT` (rad/sample) with `learning`:
/// `(λcosθ − λcos(ω₀+θ) e^{−jω}) / (1 − 2cos ω₀ e^{−jω} + e^{−2jω})`, with
/// `λcos(ω₀+θ) = (λcosθ) cos ω₀ − (λsinθ) sin ω₀`.
pub(super) fn eq14_response<F: Sample>(
    learning: &AfcLearning<F>,
    w0: f64,
    omega_t: F,
) -> Complex<F> {
    let w0 = F::from(w0).unwrap_or_else(F::zero);
    let (s0, c0) = w0.sin_cos();
    let (lc, ls) = (learning.lambda_cos_theta(), learning.lambda_sin_theta());
    let b = [lc, -(lc * c0 - ls * s0)];
    let two = F::one() + F::one();
    let a = [F::one(), -two * c0, F::one()];
    crate::frequency::poly_z_inv(&b, omega_t) / crate::frequency::poly_z_inv(&a, omega_t)
}
