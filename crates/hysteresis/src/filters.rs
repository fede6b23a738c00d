//! Filtered regressors of eqs. (18)–(20) (Appendix A): `z̄ = s W_p(s) x`, `φ̄ = W_p(s) φ`,
//! `φ = (−w|u̇|, u̇, |u̇| u)`, `W_p` a first-order low-pass with a 2.5 kHz cut-off. Run-time code:
//! `no_std`, generic float, fixed size, O(1) per tick.
//!
//! # Discretization (decision; the paper does not state it)
//! - `W_p` is discretized by Tustin with the cut-off pre-warped ([`FirstOrderLowpass::new`], the
//!   design function: it evaluates `tan`, so call it on the host and ship `(g, a1)` to
//!   [`FirstOrderLowpass::from_coefficients`]).
//! - `s W_p` is realized as `W_p(z)` applied to the step quotient `(x(k) − x(k−1))/T`, which is
//!   exactly the mean of `ẋ` over the step; the regressor is evaluated at mid-step
//!   (`u̇ = Δu/T` is constant over the step because the input is linearly interpolated,
//!   `u`, `x` at the step mid-point by averaging the end points). Both paths go through the same
//!   filter, so `z̄ = θᵀφ̄` holds up to the midpoint rule's O(T²), with no numerical
//!   differentiation of the measurement beyond the step quotient `sW_p` requires anyway.
//!   With white sensor noise the mid-point average keeps the noise in `z̄` and in `φ̄₁`
//!   uncorrelated (the errors-in-variables bias of `α` is then second order in the noise).
//!
//! # The run-time form ([`FilteredRegressor`])
//! All four filter inputs are proportional to `1/T` (`Δx/T`, `−x_m|Δu|/T`, `Δu/T`,
//! `|Δu| u_m/T`), so the filters run on `Δx`, `−x_m|Δu|`, `Δu`, `|Δu| u_m` with the gain `g/T`:
//! no division and no multiplication by `1/T` per tick. The four filters share their two
//! coefficients and run as one four-lane transposed direct form II (`y = (g/T) v + s`,
//! `s ← (g/T) v − a1 y`, the [`afc_core::Biquad`] recursion of a first-order section).

use afc_core::{Biquad, Df2tState, FilterError};
use num_traits::FloatConst;

/// `W_p(z) = g (1 + z^-1)/(1 + a1 z^-1)`: Tustin discretization of `W_p(s) = ω_c/(s + ω_c)`,
/// as a first-order [`Biquad`] section (unit DC gain when `g = (1 + a1)/2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderLowpass<F> {
    section: Biquad<F>,
}

impl<F: afc_core::Sample + FloatConst> FirstOrderLowpass<F> {
    /// Design: cut-off `fc_hz` (Hz) pre-warped at sample time `ts` (s), `g = ω_c/(k + ω_c)`,
    /// `a1 = (ω_c − k)/(k + ω_c)`, `k = ω_c / tan(ω_c T/2)`. Requires `0 < fc_hz < 1/(2 ts)`.
    /// Evaluates `tan`: design-time code (run it on the host, see [`Self::from_coefficients`]).
    ///
    /// ```
    /// use hysteresis::FirstOrderLowpass;
    /// let lp = FirstOrderLowpass::new(2500.0_f64, 1.0 / 50_000.0).unwrap();
    /// assert!((lp.section().dc_gain() - 1.0).abs() < 1e-12);
    /// assert!(FirstOrderLowpass::new(30_000.0_f64, 1.0 / 50_000.0).is_err());
    /// ```
    pub fn new(fc_hz: F, ts: F) -> Result<Self, FilterError> {
        let two = F::one() + F::one();
        let nyq = F::one() / (two * ts);
        if !(fc_hz.is_finite() && ts.is_finite() && fc_hz > F::zero() && ts > F::zero())
            || fc_hz >= nyq
        {
            return Err(FilterError::InvalidRange {
                min: fc_hz.to_f64().unwrap_or(f64::NAN),
                max: nyq.to_f64().unwrap_or(f64::NAN),
            });
        }
        let wc = two * F::PI() * fc_hz;
        let k = wc / (wc * ts / two).tan();
        let g = wc / (k + wc);
        let a1 = (wc - k) / (k + wc);
        Self::from_coefficients(g, a1)
    }
}

impl<F: afc_core::Sample> FirstOrderLowpass<F> {
    /// The run-time constructor from host-computed coefficients: `g` and `a1` finite, the pole
    /// `−a1` inside the unit circle (`|a1| < 1`). No trigonometry, no division.
    ///
    /// ```
    /// use hysteresis::FirstOrderLowpass;
    /// let lp = FirstOrderLowpass::new(2500.0_f32, 2e-5).unwrap();
    /// let [g, _, _] = lp.section().b();
    /// let [_, a1, _] = lp.section().a();
    /// assert_eq!(FirstOrderLowpass::from_coefficients(g, a1), Ok(lp));
    /// assert!(FirstOrderLowpass::from_coefficients(0.5_f32, -1.0).is_err()); // pole at z = 1
    /// ```
    pub fn from_coefficients(g: F, a1: F) -> Result<Self, FilterError> {
        for (what, v) in [("g", g), ("a1", a1)] {
            if !v.is_finite() {
                return Err(FilterError::NonFinite { what, index: 0 });
            }
        }
        if a1.abs() >= F::one() {
            return Err(FilterError::UnstablePole {
                section: 0,
                magnitude: a1.abs().to_f64().unwrap_or(f64::NAN),
            });
        }
        Ok(Self {
            section: Biquad::first_order([g, g], [F::one(), a1])?,
        })
    }
    /// The first-order section.
    pub fn section(&self) -> Biquad<F> {
        self.section
    }
    /// `g`, the numerator coefficient (dimensionless).
    pub fn g(&self) -> F {
        let [g, _, _] = self.section.b();
        g
    }
    /// `a1`, the denominator coefficient (papers' convention: added, pole at `z = −a1`).
    pub fn a1(&self) -> F {
        let [_, a1, _] = self.section.a();
        a1
    }
    /// One sample through the filter with state `state` (the `afc-core` biquad policy: a
    /// non-finite sample counts as 0, an overflow resets the state).
    pub fn process(&self, state: &mut Df2tState<F>, x: F) -> F {
        self.section.process(state, x)
    }
}

/// The filtered output and regressor `(z̄, φ̄)` of eqs. (18)–(20) at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Filtered<F> {
    /// `z̄ = s W_p x`, µm/s.
    pub z: F,
    /// `φ̄ = W_p (−w|u̇|, u̇, |u̇| u)`, in µm·V/s, V/s, V²/s.
    pub phi: [F; 3],
}

/// Builds `(z̄, φ̄)` from the plant input `u` (V) and the measured displacement `x` (µm), one
/// pair per tick (see the module docs for the discretization and the run-time form). Holds
/// the coefficients the tick reads: the gain `g/T` (1/s) and `a1`; the four filter states and
/// the previous `u`, `x` are a [`FilteredRegressorState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilteredRegressor<F> {
    /// `g/T`, 1/s
    gain: F,
    a1: F,
}

/// What a [`FilteredRegressor`] tick updates; `Default` is at rest (`u = 0`, `x = 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilteredRegressorState<F> {
    /// transposed direct form II state of the filters of `z̄, φ̄₁, φ̄₂, φ̄₃`
    states: [F; 4],
    u_prev: F,
    x_prev: F,
}

impl<F: afc_core::Sample> Default for FilteredRegressorState<F> {
    fn default() -> Self {
        Self {
            states: [F::zero(); 4],
            u_prev: F::zero(),
            x_prev: F::zero(),
        }
    }
}

impl<F: afc_core::Sample> FilteredRegressorState<F> {
    /// Back to rest (`Default`).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

impl<F: afc_core::Sample + FloatConst> FilteredRegressor<F> {
    /// Design and construction in one: [`FirstOrderLowpass::new`] at cut-off `fc_hz` (2.5 kHz
    /// in the paper) and sample time `ts`, then [`Self::from_lowpass`].
    ///
    /// ```
    /// use hysteresis::FilteredRegressor;
    /// let f = FilteredRegressor::new(2500.0_f64, 2e-5).unwrap();
    /// let out = f.process(&mut Default::default(), (0.0, 0.0));
    /// assert_eq!(out.z, 0.0);
    /// ```
    pub fn new(fc_hz: F, ts: F) -> Result<Self, FilterError> {
        Self::from_lowpass(FirstOrderLowpass::new(fc_hz, ts)?, ts)
    }
}

impl<F: afc_core::Sample> FilteredRegressor<F> {
    /// The run-time constructor: the filters `lowpass` (designed for sample time `ts`) at
    /// sample time `ts` (s). Requires `0 < ts < ∞` and `g/ts` finite,
    /// else [`FilterError::InvalidRange`] with the Nyquist range `[0, 1/(2 ts)]` (as
    /// [`FirstOrderLowpass::new`] reports it) or [`FilterError::NonFinite`] (`what = "g/ts"`).
    /// One division, here.
    ///
    /// ```
    /// use hysteresis::{FilteredRegressor, FirstOrderLowpass};
    /// let lp = FirstOrderLowpass::from_coefficients(0.1367_f32, -0.7265).unwrap();
    /// assert!(FilteredRegressor::from_lowpass(lp, 2e-5).is_ok());
    /// assert!(FilteredRegressor::from_lowpass(lp, -2e-5).is_err());
    /// ```
    pub fn from_lowpass(lowpass: FirstOrderLowpass<F>, ts: F) -> Result<Self, FilterError> {
        if ts.is_nan() || ts <= F::zero() || ts.is_infinite() {
            let two = F::one() + F::one();
            return Err(FilterError::InvalidRange {
                min: 0.0,
                max: (F::one() / (two * ts)).to_f64().unwrap_or(f64::NAN),
            });
        }
        let gain = lowpass.g() / ts;
        if !gain.is_finite() {
            return Err(FilterError::NonFinite {
                what: "g/ts",
                index: 0,
            });
        }
        Ok(Self {
            gain,
            a1: lowpass.a1(),
        })
    }

    /// One tick: `u` is the input that has been applied over the last step (linearly from the
    /// previous `u`), `x` the displacement measured at its end. Non-finite `u` or `x` are
    /// replaced by their previous values (no motion this step). If a step is so large that a
    /// filter would overflow (checked once, on the sum of the four outputs and states), the
    /// four filters are reset to rest and this tick's outputs are 0.
    #[inline]
    pub fn process(&self, state: &mut FilteredRegressorState<F>, (u, x): (F, F)) -> Filtered<F> {
        let u = if u.is_finite() { u } else { state.u_prev };
        let x = if x.is_finite() { x } else { state.x_prev };
        let half = (F::one() + F::one()).recip();
        let du = u - state.u_prev;
        let adu = du.abs();
        let um = (u + state.u_prev) * half;
        let xm = (x + state.x_prev) * half;
        let dx = x - state.x_prev;
        state.u_prev = u;
        state.x_prev = x;
        // T times the filter inputs (ẋ, −x|u̇|, u̇, |u̇| u) at mid-step; g/T restores the 1/T.
        let raw = [dx, -xm * adu, du, adu * um];
        let mut y = [F::zero(); 4];
        let mut s = state.states;
        // −0 is the exact identity of `+` (so the first addition folds away)
        let mut sum = F::neg_zero();
        for ((yi, si), v) in y.iter_mut().zip(s.iter_mut()).zip(raw) {
            let gv = self.gain * v;
            *yi = *si + gv;
            *si = gv - self.a1 * *yi;
            sum = sum + *yi + *si;
        }
        if sum.is_finite() {
            state.states = s;
            let [z, p1, p2, p3] = y;
            Filtered {
                z,
                phi: [p1, p2, p3],
            }
        } else {
            reset_filters(state)
        }
    }
}

/// The overflow branch of [`FilteredRegressor::process`].
#[cold]
#[inline(never)]
fn reset_filters<F: afc_core::Sample>(state: &mut FilteredRegressorState<F>) -> Filtered<F> {
    state.states = [F::zero(); 4];
    Filtered {
        z: F::zero(),
        phi: [F::zero(); 3],
    }
}
