//! Filtered regressors of eqs. (18)–(20) (Appendix A): `z̄ = s W_p(s) x`, `φ̄ = W_p(s) φ`,
//! `φ = (−w|u̇|, u̇, |u̇| u)`, `W_p` a first-order low-pass with a 2.5 kHz cut-off. Run-time code:
//! `no_std`, generic float, fixed size, O(1) per tick.
//!
//! # Discretization (decision; the paper does not state it)
//! - `W_p` is discretized by Tustin with the cut-off pre-warped ([`FirstOrderLowpass`]), realized
//!   as an [`afc_core::Biquad`] first-order section (the crate's non-finite policy applies).
//! - `s W_p` is realized as `W_p(z)` applied to the step quotient `(x(k) − x(k−1))/T`, which is
//!   exactly the mean of `ẋ` over the step; the regressor is evaluated at mid-step
//!   (`u̇ = Δu/T` is constant over the step because the input is linearly interpolated,
//!   `u`, `x` at the step mid-point by averaging the end points). Both paths go through the same
//!   filter, so `z̄ = θᵀφ̄` holds up to the midpoint rule's O(T²), with no numerical
//!   differentiation of the measurement beyond the step quotient `sW_p` requires anyway.
//!   With white sensor noise the mid-point average keeps the noise in `z̄` and in `φ̄₁`
//!   uncorrelated (the errors-in-variables bias of `α` is then second order in the noise).

use afc_core::{Biquad, Df2tState, FilterError};
use num_traits::{Float, FloatConst};

/// Tustin discretization of `W_p(s) = ω_c/(s + ω_c)` with pre-warping at `f_c`:
/// `H(z) = g (1 + z^-1)/(1 + a1 z^-1)`, `g = ω_c/(k + ω_c)`, `a1 = (ω_c − k)/(k + ω_c)`,
/// `k = ω_c / tan(ω_c T/2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderLowpass<F> {
    section: Biquad<F>,
}

impl<F: Float + FloatConst> FirstOrderLowpass<F> {
    /// Cut-off `fc_hz` (Hz) at sample time `ts` (s). Requires `0 < fc_hz < 1/(2 ts)`.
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
        Ok(Self {
            section: Biquad::first_order([g, g], [F::one(), a1])?,
        })
    }
    /// The first-order section.
    pub fn section(&self) -> Biquad<F> {
        self.section
    }
    /// One sample through the filter with state `state`.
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
/// pair per tick (see the module docs for the discretization).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilteredRegressor<F> {
    lp: FirstOrderLowpass<F>,
    ts: F,
    states: [Df2tState<F>; 4],
    u_prev: F,
    x_prev: F,
}

impl<F: Float + FloatConst> FilteredRegressor<F> {
    /// A regressor filter with cut-off `fc_hz` (2.5 kHz in the paper) at sample time `ts`,
    /// starting at rest (`u = 0`, `x = 0`).
    ///
    /// ```
    /// use hysteresis::FilteredRegressor;
    /// let mut f = FilteredRegressor::new(2500.0_f64, 2e-5).unwrap();
    /// let out = f.tick(0.0, 0.0);
    /// assert_eq!(out.z, 0.0);
    /// ```
    pub fn new(fc_hz: F, ts: F) -> Result<Self, FilterError> {
        Ok(Self {
            lp: FirstOrderLowpass::new(fc_hz, ts)?,
            ts,
            states: [Df2tState::default(); 4],
            u_prev: F::zero(),
            x_prev: F::zero(),
        })
    }
    /// One tick: `u` is the input that has been applied over the last step (linearly from the
    /// previous `u`), `x` the displacement measured at its end. Non-finite `u` or `x` are
    /// replaced by their previous values (no motion this step).
    pub fn tick(&mut self, u: F, x: F) -> Filtered<F> {
        let u = if u.is_finite() { u } else { self.u_prev };
        let x = if x.is_finite() { x } else { self.x_prev };
        let two = F::one() + F::one();
        let udot = (u - self.u_prev) / self.ts;
        let um = (u + self.u_prev) / two;
        let xm = (x + self.x_prev) / two;
        let zq = (x - self.x_prev) / self.ts;
        self.u_prev = u;
        self.x_prev = x;
        let raw = [zq, -xm * udot.abs(), udot, udot.abs() * um];
        let mut out = [F::zero(); 4];
        for ((o, s), r) in out.iter_mut().zip(self.states.iter_mut()).zip(raw) {
            *o = self.lp.process(s, r);
        }
        let [z, p1, p2, p3] = out;
        Filtered {
            z,
            phi: [p1, p2, p3],
        }
    }
}
