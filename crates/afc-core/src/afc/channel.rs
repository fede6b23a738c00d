//! One AFC channel, eqs. (11)–(14) of the AFC-DISO paper: parameters [`AfcChannel`], learned
//! state [`AfcChannelState`].

use super::oscillator::{Oscillator, OscillatorState};
use super::{finite, from_f64, report, to_f64, AfcError};
use crate::biquad::Biquad;
use crate::frequency::FrequencyResponse;
use num_complex::Complex;
use num_traits::Float;

/// Parameters of one AFC channel (eqs. (11)–(13)); immutable, shareable, swappable between
/// ticks. The learned `(p, q)` and the oscillator phase live in [`AfcChannelState`].
///
/// Holds `ωT` (rad/sample, quantized, see [`Oscillator`]), the step size `λ` (dimensionless),
/// the phase `θ` (rad), precomputed `λ cos θ`, `λ sin θ`, `cos ωT`, `sin ωT`, the optional
/// leakage `σ` and amplitude limit, and the eq. (14) equivalent as a [`Biquad`].
///
/// Per tick ([`AfcChannel::tick`]), in this order (see the [module docs](super) for why):
/// 1. `(c, s) = (cos ωTk, sin ωTk)` from the drift-free oscillator;
///    `cos(ωTk + θ) = c cos θ − s sin θ`, `sin(ωTk + θ) = s cos θ + c sin θ` (angle addition);
/// 2. learn: `p ← (1−σ) p + λ e(k) cos(ωTk + θ)`, `q ← (1−σ) q + λ e(k) sin(ωTk + θ)`
///    (eqs. (12)–(13) in recursive form; `σ = 0` unless [`with_leakage`](Self::with_leakage)),
///    then, if [`with_max_amplitude`](Self::with_max_amplitude) is set, scale `(p, q)` so
///    `√(p² + q²) ≤ max`;
/// 3. output `u(k) = p(k) c + q(k) s` (eq. (11)) — `p(k)`, `q(k)` **include** `e(k)`;
/// 4. advance the oscillator to `k + 1`.
///
/// With `σ = 0` and no amplitude limit the map `e → u` equals eq. (14), [`Self::lti_equivalent`].
///
/// **Non-finite error samples.** A NaN/±inf `e(k)` is treated as `e(k) = 0` (no learning that
/// tick; leakage, if configured, still applies). If a huge finite `e(k)` would make `|p| + |q|`
/// non-finite, the whole update of that tick is skipped (`p`, `q` keep their values). So `p`,
/// `q` and `u = p c + q s` (`|u| ≤ |p| + |q|`) are always finite.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AfcChannel<F> {
    osc: Oscillator<F>,
    omega_t: F,
    cos_omega_t: F,
    sin_omega_t: F,
    lambda: F,
    theta: F,
    cos_theta: F,
    sin_theta: F,
    lambda_cos_theta: F,
    lambda_sin_theta: F,
    sigma: F,
    one_minus_sigma: F,
    max_amplitude: Option<F>,
    lti: Biquad<F>,
}

/// Learned state of one AFC channel: the coefficients `p`, `q` of eqs. (12)–(13) (units of
/// `u`) and the oscillator phase (tick `k` modulo the period).
///
/// `Default`/[`new`](Self::new) is `p = q = 0` at phase 0. A reset of the learning is
/// [`reset`](Self::reset) (keeps the phase) or `state = Default::default()`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AfcChannelState<F> {
    p: F,
    q: F,
    phase: OscillatorState,
}

impl<F: Float> Default for AfcChannelState<F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Float> AfcChannelState<F> {
    /// `p = q = 0`, oscillator at phase 0.
    ///
    /// ```
    /// let s = afc_core::afc::AfcChannelState::<f32>::new();
    /// assert_eq!((s.p(), s.q()), (0.0, 0.0));
    /// ```
    pub fn new() -> Self {
        Self {
            p: F::zero(),
            q: F::zero(),
            phase: OscillatorState::new(),
        }
    }

    /// Learned cosine coefficient `p(k)` of eq. (12) (units of `u`).
    pub fn p(&self) -> F {
        self.p
    }

    /// Learned sine coefficient `q(k)` of eq. (13) (units of `u`).
    pub fn q(&self) -> F {
        self.q
    }

    /// Amplitude `√(p² + q²)` of the channel's output sinusoid (units of `u`).
    pub fn amplitude(&self) -> F {
        self.p.hypot(self.q)
    }

    /// Clears the learned `p`, `q` to 0; the oscillator phase is kept.
    pub fn reset(&mut self) {
        self.p = F::zero();
        self.q = F::zero();
    }

    /// The oscillator phase (for diagnostics and tests).
    pub fn oscillator(&self) -> &OscillatorState {
        &self.phase
    }
}

impl<F: Float> AfcChannel<F> {
    /// Channel at `freq_hz` (Hz) for sample rate `fs_hz` (Hz), step size `lambda` (`λ > 0`,
    /// dimensionless) and phase `theta_rad` (rad, any finite value). The frequency is quantized
    /// to `fs/2^32` Hz ([`Oscillator::from_hz`]); prefer [`from_period`](Self::from_period) for
    /// harmonics of a periodic reference.
    ///
    /// Errors: non-finite inputs, `fs ≤ 0`, `freq ∉ (0, fs/2)`, `λ ≤ 0`.
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// // Table 5, i = 1: ω = 10·2π rad/s, θ = −11.23°, λ = 2.5e-3, at 2 kHz
    /// let ch = AfcChannel::<f32>::new(10.0, 2000.0, 2.5e-3, (-11.23f32).to_radians()).unwrap();
    /// assert!((ch.omega_t() - 0.031_415_93).abs() < 1e-7);
    /// assert!(AfcChannel::<f32>::new(1000.0, 2000.0, 2.5e-3, 0.0).is_err());
    /// ```
    pub fn new(freq_hz: F, fs_hz: F, lambda: F, theta_rad: F) -> Result<Self, AfcError> {
        Self::with_oscillator(Oscillator::from_hz(freq_hz, fs_hz)?, lambda, theta_rad)
    }

    /// Channel at `harmonic` cycles per `period_samples` samples (`ωT = 2π·harmonic/period`
    /// rad/sample exactly, no quantization), step size `lambda` (`λ > 0`) and phase
    /// `theta_rad` (rad).
    ///
    /// Errors: `harmonic = 0` or `2·harmonic ≥ period`, `λ ≤ 0`, non-finite `λ` or `θ`.
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// // 30 Hz at 2 kHz = 3rd harmonic of the 200-sample period of a 10 Hz reference
    /// let ch = AfcChannel::<f64>::from_period(3, 200, 2.5e-3, (-43.26f64).to_radians()).unwrap();
    /// assert!((ch.omega_t() - 2.0 * core::f64::consts::PI * 3.0 / 200.0).abs() < 1e-15);
    /// assert!(AfcChannel::<f64>::from_period(0, 200, 2.5e-3, 0.0).is_err());
    /// ```
    pub fn from_period(
        harmonic: u32,
        period_samples: u32,
        lambda: F,
        theta_rad: F,
    ) -> Result<Self, AfcError> {
        Self::with_oscillator(
            Oscillator::from_period(harmonic, period_samples)?,
            lambda,
            theta_rad,
        )
    }

    /// Channel from an [`Oscillator`], step size `lambda` (`λ > 0`) and phase `theta_rad` (rad).
    ///
    /// ```
    /// use afc_core::afc::{AfcChannel, Oscillator};
    /// let ch = AfcChannel::with_oscillator(Oscillator::<f32>::from_period(1, 200).unwrap(), 0.01, 0.0).unwrap();
    /// assert_eq!(ch.lambda(), 0.01);
    /// ```
    pub fn with_oscillator(osc: Oscillator<F>, lambda: F, theta_rad: F) -> Result<Self, AfcError> {
        let lambda = finite(lambda, "lambda")?;
        let theta = finite(theta_rad, "theta_rad")?;
        if lambda <= F::zero() {
            return Err(AfcError::NonPositiveStepSize {
                lambda: report(lambda),
            });
        }
        // Design constants in f64 (libm), then rounded once to F.
        let wt = osc.omega_t();
        let l64 = to_f64(lambda, "lambda")?;
        let th64 = to_f64(theta, "theta_rad")?;
        let (s_th, c_th) = Float::sin_cos(th64);
        let (s_w, c_w) = Float::sin_cos(wt);
        let c_wth = Float::cos(wt + th64);
        let one = F::one();
        let zero = F::zero();
        // Eq. (14): b = λ [cos θ, −cos(ωT + θ), 0], a = [1, −2 cos ωT, 1] (a1, a2 added).
        let lti = Biquad::new(
            [
                from_f64(l64 * c_th, "λ cos θ")?,
                from_f64(-l64 * c_wth, "−λ cos(ωT + θ)")?,
                zero,
            ],
            [one, from_f64(-2.0 * c_w, "−2 cos ωT")?, one],
        )?;
        Ok(Self {
            osc,
            omega_t: from_f64(wt, "ωT")?,
            cos_omega_t: from_f64(c_w, "cos ωT")?,
            sin_omega_t: from_f64(s_w, "sin ωT")?,
            lambda,
            theta,
            cos_theta: from_f64(c_th, "cos θ")?,
            sin_theta: from_f64(s_th, "sin θ")?,
            lambda_cos_theta: from_f64(l64 * c_th, "λ cos θ")?,
            lambda_sin_theta: from_f64(l64 * s_th, "λ sin θ")?,
            sigma: zero,
            one_minus_sigma: one,
            max_amplitude: None,
            lti,
        })
    }

    /// The same channel with leakage `σ` (`0 ≤ σ < 1`, per tick): `p ← (1−σ)p`, `q ← (1−σ)q`
    /// before each update. Bounds `|(p, q)|` by `λ max|e| / σ` and makes the learned
    /// compensation fade (time constant `1/σ` ticks) when the error stops carrying the
    /// harmonic — at the price of a residual error at `ω` (the notch of `1/(1+F)` is no
    /// longer infinitely deep). `σ = 0` disables it. Use a small `σ` (e.g. `1e-5`) when an
    /// actuator may saturate for long periods.
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// let ch = AfcChannel::<f32>::from_period(1, 200, 0.01, 0.0).unwrap().with_leakage(1e-4).unwrap();
    /// assert_eq!(ch.leakage(), 1e-4);
    /// assert!(ch.with_leakage(-1e-4).is_err());
    /// ```
    pub fn with_leakage(self, sigma: F) -> Result<Self, AfcError> {
        let sigma = finite(sigma, "sigma")?;
        if sigma < F::zero() || sigma >= F::one() {
            return Err(AfcError::LeakageOutOfRange {
                sigma: report(sigma),
            });
        }
        Ok(Self {
            sigma,
            one_minus_sigma: F::one() - sigma,
            ..self
        })
    }

    /// The same channel with `√(p² + q²)` clamped to `max_amplitude` (`> 0`, units of `u`)
    /// after each update: the channel's output sinusoid never exceeds it. Use it to keep the
    /// AFC within the actuator's stroke, so a saturated actuator cannot wind the AFC up
    /// without bound. `None` via [`without_max_amplitude`](Self::without_max_amplitude).
    /// Costs one `hypot` per tick. While the clamp is active the channel is no longer the LTI
    /// filter of eq. (14).
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// let ch = AfcChannel::<f32>::from_period(1, 200, 0.01, 0.0).unwrap().with_max_amplitude(20.0).unwrap();
    /// assert_eq!(ch.max_amplitude(), Some(20.0));
    /// assert!(ch.with_max_amplitude(0.0).is_err());
    /// ```
    pub fn with_max_amplitude(self, max_amplitude: F) -> Result<Self, AfcError> {
        let a = finite(max_amplitude, "max_amplitude")?;
        if a <= F::zero() {
            return Err(AfcError::NonPositiveAmplitude {
                max_amplitude: report(a),
            });
        }
        Ok(Self {
            max_amplitude: Some(a),
            ..self
        })
    }

    /// The same channel without an amplitude limit.
    pub fn without_max_amplitude(self) -> Self {
        Self {
            max_amplitude: None,
            ..self
        }
    }

    /// `ωT` in rad/sample (the quantized value the oscillator runs at).
    pub fn omega_t(&self) -> F {
        self.omega_t
    }

    /// `cos ωT` (dimensionless).
    pub fn cos_omega_t(&self) -> F {
        self.cos_omega_t
    }

    /// `sin ωT` (dimensionless).
    pub fn sin_omega_t(&self) -> F {
        self.sin_omega_t
    }

    /// Step size `λ` (dimensionless).
    pub fn lambda(&self) -> F {
        self.lambda
    }

    /// Phase `θ` in rad.
    pub fn theta(&self) -> F {
        self.theta
    }

    /// `cos θ`.
    pub fn cos_theta(&self) -> F {
        self.cos_theta
    }

    /// `sin θ`.
    pub fn sin_theta(&self) -> F {
        self.sin_theta
    }

    /// Leakage `σ` per tick (0 = none).
    pub fn leakage(&self) -> F {
        self.sigma
    }

    /// Amplitude limit on `√(p² + q²)` (units of `u`), if any.
    pub fn max_amplitude(&self) -> Option<F> {
        self.max_amplitude
    }

    /// The drift-free oscillator.
    pub fn oscillator(&self) -> &Oscillator<F> {
        &self.osc
    }

    /// The LTI equivalent eq. (14),
    /// `F_ai(z) = λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos(ωT) z^-1 + z^-2)`, as a [`Biquad`]
    /// (`b = [λ cos θ, −λ cos(ωT+θ), 0]`, `a = [1, −2 cos ωT, 1]`, a1, a2 added). Exact for the
    /// time-varying channel when leakage is 0 and there is no amplitude limit, from zero state.
    /// Its poles are on the unit circle at `e^{±jωT}`. Coefficients are computed in `f64` and
    /// rounded once to `F`; in `f32` the rounding of `−2 cos ωT` moves the pole frequency by
    /// about `6e-8 / sin ωT` rad/sample (2e-6 at 10 Hz, 2 kHz), so for simulation prefer the
    /// time-varying channel, whose oscillator is exact in frequency.
    ///
    /// ```
    /// use afc_core::afc::AfcChannel;
    /// let ch = AfcChannel::<f64>::from_period(1, 4, 0.5, 0.0).unwrap(); // ωT = π/2
    /// let bq = ch.lti_equivalent();
    /// assert!((bq.b()[0] - 0.5).abs() < 1e-15 && bq.b()[1].abs() < 1e-15);
    /// assert!(bq.a()[1].abs() < 1e-15 && bq.a()[2] == 1.0);
    /// ```
    pub fn lti_equivalent(&self) -> Biquad<F> {
        self.lti
    }

    /// `(cos ωTk, sin ωTk)` at the state's current tick `k`.
    #[inline]
    pub fn cos_sin(&self, state: &AfcChannelState<F>) -> (F, F) {
        self.osc.cos_sin(&state.phase)
    }

    /// One tick with learning: takes `e(k)` (error units), returns `u(k)` (same units).
    /// Order: learn from `e(k)`, then output from the updated `p(k)`, `q(k)`, then advance
    /// `k` (see the type docs). O(1), never panics; non-finite `e` is treated as 0.
    #[inline]
    pub fn tick(&self, state: &mut AfcChannelState<F>, e: F) -> F {
        let (c, s) = self.cos_sin(state);
        self.learn(state, e, c, s);
        let u = state.p * c + state.q * s;
        self.osc.advance(&mut state.phase);
        u
    }

    /// One tick with learning frozen: `p`, `q` are held exactly (no update, no leakage); the
    /// output `u(k) = p c + q s` continues and the oscillator advances. Use while the actuator
    /// is saturated and the error does not reflect the AFC's action.
    #[inline]
    pub fn tick_frozen(&self, state: &mut AfcChannelState<F>) -> F {
        let (c, s) = self.cos_sin(state);
        let u = state.p * c + state.q * s;
        self.osc.advance(&mut state.phase);
        u
    }

    /// Advances the oscillator one tick without output or learning (a disabled channel), so
    /// it stays in phase with the disturbance.
    #[inline]
    pub fn skip(&self, state: &mut AfcChannelState<F>) {
        self.osc.advance(&mut state.phase);
    }

    /// Eqs. (12)–(13) update with leakage, non-finite policy and clamp.
    #[inline]
    fn learn(&self, state: &mut AfcChannelState<F>, e: F, c: F, s: F) {
        let e = if e.is_finite() { e } else { F::zero() };
        // λ cos(ωTk + θ) and λ sin(ωTk + θ) by angle addition.
        let lc = self.lambda_cos_theta * c - self.lambda_sin_theta * s;
        let ls = self.lambda_cos_theta * s + self.lambda_sin_theta * c;
        let mut p = self.one_minus_sigma * state.p + e * lc;
        let mut q = self.one_minus_sigma * state.q + e * ls;
        // |u| = |p c + q s| ≤ |p| + |q|: keeping that sum finite keeps u finite too
        if !(p.abs() + q.abs()).is_finite() {
            return;
        }
        if let Some(max) = self.max_amplitude {
            let r = p.hypot(q);
            if r > max {
                let k = max / r;
                p = p * k;
                q = q * k;
            }
        }
        state.p = p;
        state.q = q;
    }
}

impl<F: Float> FrequencyResponse<F> for AfcChannel<F> {
    /// `F_ai(e^{jωT})` of eq. (14) at `omega_t` rad/sample (infinite at the channel's own `ωT`).
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        self.lti.freq_response(omega_t)
    }
}
