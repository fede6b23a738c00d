//! Closed form of the stationary loop of the Coleman-Hodgdon model under a symmetric periodic
//! input between `−U` and `U` (V) that is monotone between the two extrema (a triangle, a
//! smoothed triangle, a sinusoid: the model is rate-independent, so only `U` matters).
//!
//! From the branch solutions (B12)/(B14): on the ascending branch
//! `w_h⁺(u) = −b/a + C e^{−a u}`; point symmetry of the stationary loop,
//! `w_h⁺(U) = −w_h⁺(−U)`, gives `C = b / (a cosh(aU))`, hence
//!
//! ```text
//! w⁺(u) = c u − b/a + b e^{−a u} / (a cosh aU),   w⁻(u) = −w⁺(−u)
//! W = w⁺(U) = c U − (b/a) tanh(aU)                (loop peak, µm)
//! w⁻(0) − w⁺(0) = 2 (b/a)(1 − sech aU)            (loop width at u = 0, µm)
//! ```
//!
//! These are the test oracle of the simulator and of the linear feed-forward errors.

use afc_core::hysteresis_compensator::ChCoefficients;

/// The stationary loop of `coeffs` for input amplitude `u_amp` (V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StationaryLoop<F> {
    coeffs: ChCoefficients<F>,
    u_amp: F,
}

impl<F: afc_core::Sample> StationaryLoop<F> {
    /// The loop for `|u| ≤ u_amp` (V).
    ///
    /// ```
    /// use hysteresis::{StationaryLoop, TABLE_I};
    /// let l = StationaryLoop::new(TABLE_I[2].params().unwrap().coefficients(), 32.0);
    /// assert!((l.ascending(32.0) - l.peak()).abs() < 1e-12);
    /// assert!((l.descending(-32.0) + l.peak()).abs() < 1e-12);
    /// ```
    pub fn new(coeffs: ChCoefficients<F>, u_amp: F) -> Self {
        Self {
            coeffs,
            u_amp: u_amp.abs(),
        }
    }
    /// `W = c U − (b/a) tanh(aU)`, µm.
    pub fn peak(&self) -> F {
        stationary_peak(self.coeffs, self.u_amp)
    }
    /// `w⁺(u)`, µm, on the ascending branch.
    pub fn ascending(&self, u: F) -> F {
        let (a, b, c) = (self.coeffs.a(), self.coeffs.b(), self.coeffs.c());
        c * u - b / a + b * (-a * u).exp() / (a * (a * self.u_amp).cosh())
    }
    /// `w⁻(u) = −w⁺(−u)`, µm, on the descending branch.
    pub fn descending(&self, u: F) -> F {
        -self.ascending(-u)
    }
    /// Half of the loop width at `u = 0`: `(b/a)(1 − sech aU)`, µm.
    pub fn half_width_at_zero(&self) -> F {
        let (a, b) = (self.coeffs.a(), self.coeffs.b());
        b / a * (F::one() - F::one() / (a * self.u_amp).cosh())
    }
}

/// `W(U) = c U − (b/a) tanh(aU)` (µm): the stationary output at the input extremum `U` (V).
///
/// ```
/// use hysteresis::{stationary_peak, TABLE_I};
/// let k = TABLE_I[2].params().unwrap().coefficients();
/// assert!(stationary_peak(k, 0.0) == 0.0);
/// ```
pub fn stationary_peak<F: afc_core::Sample>(coeffs: ChCoefficients<F>, u_amp: F) -> F {
    let (a, b, c) = (coeffs.a(), coeffs.b(), coeffs.c());
    c * u_amp - b / a * (a * u_amp).tanh()
}

/// The gain `K = A / U` (µm/V) that maps the reference extremum `A` (µm) onto the stationary
/// output extremum: the `U` solving `W(U) = A` (bisection; `W` is strictly increasing because
/// `dW/dU = c − b sech²(aU) ≥ β > 0`). `None` if `A ≤ 0` or not finite.
///
/// ```
/// use hysteresis::{extremal_gain, TABLE_I};
/// let s = &TABLE_I[2];
/// let k = extremal_gain(s.params().unwrap().coefficients(), 5.0).unwrap();
/// assert!((k - s.k).abs() / s.k < 0.02);
/// ```
pub fn extremal_gain<F: afc_core::Sample>(coeffs: ChCoefficients<F>, amplitude: F) -> Option<F> {
    if !(amplitude.is_finite() && amplitude > F::zero()) {
        return None;
    }
    // W(U) ≥ β U, and W(U) ≤ c U: the root lies in [A/c, A/β].
    let (mut lo, mut hi) = (amplitude / coeffs.c(), amplitude / coeffs.beta());
    for _ in 0..200 {
        let mid = (lo + hi) / (F::one() + F::one());
        if stationary_peak(coeffs, mid) < amplitude {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= F::epsilon() * hi {
            break;
        }
    }
    Some(amplitude / ((lo + hi) / (F::one() + F::one())))
}

/// Maximum stationary error `max |K u − w(u)|` (µm) of linear feed-forward (eq. (11),
/// `u = r/K`) over the loop of amplitude `u_amp` (V): the largest of the ascending branch's
/// end points and its interior stationary point `e'(u) = 0`, `e^{−a u*} = (c − K)/(a C)`
/// (the descending branch is its mirror image).
///
/// ```
/// use hysteresis::{extremal_gain, linear_ff_max_error, TABLE_I};
/// let k = TABLE_I[0].params().unwrap().coefficients();
/// let kk = extremal_gain(k, 2.5).unwrap();
/// let e = linear_ff_max_error(k, kk, 2.5 / kk);
/// assert!(e > 0.15 && e < 0.25); // Table II: 0.20 µm
/// ```
pub fn linear_ff_max_error<F: afc_core::Sample>(coeffs: ChCoefficients<F>, k: F, u_amp: F) -> F {
    let l = StationaryLoop::new(coeffs, u_amp);
    let u_amp = u_amp.abs();
    let e = |u: F| (k * u - l.ascending(u)).abs();
    let mut m = e(-u_amp).max(e(u_amp));
    let (a, b, c) = (coeffs.a(), coeffs.b(), coeffs.c());
    let cc = b / (a * (a * u_amp).cosh());
    let ratio = (c - k) / (a * cc);
    if ratio > F::zero() {
        let u_star = -ratio.ln() / a;
        if u_star.abs() <= u_amp {
            m = m.max(e(u_star));
        }
    }
    m
}
