//! The Coleman-Hodgdon model of the hysteresis paper in both forms, its Table I parameter sets,
//! and the plant simulator.
//!
//! - Eq. (1): `ẇ = β u̇ − α w |u̇| + γ |u̇| u` ([`ChPlant`]);
//! - eqs. (2)–(4): `w = c u + w_h`, `ẇ_h = −b u̇ − a w_h |u̇|` ([`ChReformulatedPlant`]).
//!
//! Units: `u` in V, `w` (= displacement `x`, eq. (9)) in µm; α in 1/V, β in µm/V, γ in µm/V².
//!
//! # Integration
//! The plant input is linearly interpolated within a sample step (`u̇ = Δu/h` constant), and
//! each step is one fixed-step Bogacki–Shampine RK3 step (stages at `h/2` and `3h/4`, weights
//! 2/9, 1/3, 4/9). Because the model is rate-independent (`|u̇|` factors out), that time step is
//! *identical* to the same RK3 step taken in the variable `u` over `Δu`, which is what the code
//! does: `dw/du = β − α w s + γ s u`, `s = sign(Δu)`. No derivative of any signal is formed; the
//! sample time does not enter.

use crate::rk3;
use afc_core::hysteresis_compensator::{ChCoefficients, ChParamError};

/// An admissible parameter set `(α, β, γ)` of eq. (1) (checked by
/// [`afc_core::hysteresis_compensator::check_ch_params`]) with its `(a, b, c)` of eq. (4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChParams<F> {
    alpha: F,
    beta: F,
    gamma: F,
    coeffs: ChCoefficients<F>,
}

impl<F: afc_core::Sample> ChParams<F> {
    /// Validates `α > 0`, `β > 0`, `β < γ/α ≤ 2β` (Section II.A).
    ///
    /// ```
    /// use hysteresis::{ChParams, ChParamError};
    /// let p = ChParams::new(3.26e-2_f64, 1.36e-1, 5.96e-3).unwrap(); // Table I, 2.5 µm @ 5 Hz
    /// assert!((p.coefficients().c() - 5.96e-3 / 3.26e-2).abs() < 1e-15);
    /// assert!(matches!(ChParams::new(3.26e-2, 1.36e-1, 1e-3), Err(ChParamError::RatioNotAboveBeta { .. })));
    /// ```
    pub fn new(alpha: F, beta: F, gamma: F) -> Result<Self, ChParamError> {
        let coeffs = ChCoefficients::from_ch(alpha, beta, gamma)?;
        Ok(Self {
            alpha,
            beta,
            gamma,
            coeffs,
        })
    }
    /// α, 1/V.
    pub fn alpha(&self) -> F {
        self.alpha
    }
    /// β, µm/V.
    pub fn beta(&self) -> F {
        self.beta
    }
    /// γ, µm/V².
    pub fn gamma(&self) -> F {
        self.gamma
    }
    /// `θ = (α, β, γ)` of eq. (19).
    pub fn theta(&self) -> [F; 3] {
        [self.alpha, self.beta, self.gamma]
    }
    /// The reformulated `(a, b, c)` of eq. (4).
    pub fn coefficients(&self) -> ChCoefficients<F> {
        self.coeffs
    }
    /// `max_i |θ̂_i − θ_i| / |θ_i|` of an estimate `θ̂ = (α̂, β̂, γ̂)`.
    pub fn max_rel_error(&self, theta_hat: [F; 3]) -> F {
        let th = self.theta();
        let mut m = F::zero();
        for (h, t) in theta_hat.iter().zip(th.iter()) {
            m = m.max(((*h - *t) / *t).abs());
        }
        m
    }
}

/// One row of Table I: the reference the parameters were identified for, `(α, β, γ)`, and the
/// linear gain `K` (µm/V) of eq. (8). The rows are [`TABLE_I`], generated from the paper's
/// scenario file `scenarios/hysteresis.toml`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableISet {
    /// The row label as printed.
    pub name: &'static str,
    /// Triangle amplitude, µm (5.0 for the PRBS: its ±5 µm range).
    pub amplitude_um: f64,
    /// Triangle frequency, Hz (`None` for the filtered PRBS).
    pub frequency_hz: Option<f64>,
    /// α (1/V), β (µm/V), γ (µm/V²) as printed.
    pub theta: [f64; 3],
    /// `K`, µm/V, as printed.
    pub k: f64,
}

impl TableISet {
    /// The validated parameters (every Table I row is admissible; tested).
    pub fn params(&self) -> Result<ChParams<f64>, ChParamError> {
        let [a, b, g] = self.theta;
        ChParams::new(a, b, g)
    }
}

// `TABLE_I`: generated from `scenarios/hysteresis.toml` (its `[[hysteresis.set]]` entries) by
// the `papers` crate (`src/sourcegen/hysteresis.rs`); `cargo run -p papers --bin sourcegen`
// rewrites it, and the test `sourcegen_hysteresis` fails when it is out of date.
include!("table_i.rs");

/// The plant of eq. (1) (with `x = w`, eq. (9)): state `w` (µm) and the last input `u` (V).
///
/// Non-finite inputs are treated as "input held" (no motion); a step whose result is not
/// finite is skipped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChPlant<F> {
    params: ChParams<F>,
    w: F,
    u: F,
}

impl<F: afc_core::Sample> ChPlant<F> {
    /// At rest at `u = 0`, `w = 0` (the paper's initial condition, Section III.B).
    ///
    /// ```
    /// use hysteresis::{ChPlant, TABLE_I};
    /// let mut p = ChPlant::new(TABLE_I[2].params().unwrap());
    /// let w = p.step(1.0); // first loading from rest: dw/du = β at u = 0
    /// assert!((w - 0.147).abs() < 0.01);
    /// ```
    pub fn new(params: ChParams<F>) -> Self {
        Self {
            params,
            w: F::zero(),
            u: F::zero(),
        }
    }
    /// The parameters in use.
    pub fn params(&self) -> ChParams<F> {
        self.params
    }
    /// Replaces the parameters, keeping the state (a plant whose response changes mid-run).
    pub fn set_params(&mut self, params: ChParams<F>) {
        self.params = params;
    }
    /// The output `w = x`, µm.
    pub fn output(&self) -> F {
        self.w
    }
    /// The last input, V.
    pub fn input(&self) -> F {
        self.u
    }
    /// Moves the input linearly from its last value to `u` (V) in one RK3 step; returns `w`.
    pub fn step(&mut self, u: F) -> F {
        if !u.is_finite() {
            return self.w;
        }
        let du = u - self.u;
        let s = if du >= F::zero() { F::one() } else { -F::one() };
        let (a, b, g) = (self.params.alpha, self.params.beta, self.params.gamma);
        let w = rk3(self.w, self.u, du, |w, u| b - a * w * s + g * s * u);
        if w.is_finite() {
            self.w = w;
            self.u = u;
        }
        self.w
    }
}

/// The plant in the reformulated form (2)–(3): state `w_h` (µm), output `w = c u + w_h`.
/// Same integration and non-finite policy as [`ChPlant`]; the two agree to round-off for the
/// same `(α, β, γ)` (tested).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChReformulatedPlant<F> {
    coeffs: ChCoefficients<F>,
    w_h: F,
    u: F,
}

impl<F: afc_core::Sample> ChReformulatedPlant<F> {
    /// At rest at `u = 0`, `w_h = 0`.
    ///
    /// ```
    /// use hysteresis::{ChReformulatedPlant, TABLE_I};
    /// let mut p = ChReformulatedPlant::new(TABLE_I[2].params().unwrap().coefficients());
    /// assert!((p.step(1.0) - 0.147).abs() < 0.01);
    /// ```
    pub fn new(coeffs: ChCoefficients<F>) -> Self {
        Self {
            coeffs,
            w_h: F::zero(),
            u: F::zero(),
        }
    }
    /// `w_h`, µm.
    pub fn w_h(&self) -> F {
        self.w_h
    }
    /// `w = c u + w_h`, µm.
    pub fn output(&self) -> F {
        self.coeffs.c() * self.u + self.w_h
    }
    /// Moves the input linearly to `u` (V) in one RK3 step of eq. (3); returns `w`.
    pub fn step(&mut self, u: F) -> F {
        if !u.is_finite() {
            return self.output();
        }
        let du = u - self.u;
        let s = if du >= F::zero() { F::one() } else { -F::one() };
        let (a, b) = (self.coeffs.a(), self.coeffs.b());
        let wh = rk3(self.w_h, self.u, du, |wh, _| -b - a * wh * s);
        if wh.is_finite() {
            self.w_h = wh;
            self.u = u;
        }
        self.output()
    }
}

/// Least-squares gain of eq. (8) over a record: `K̂ = Σ x u / Σ u²` (µm/V), the non-recursive
/// solution of eq. (12) (Appendix A with λ = 0, Q0 = 0). `None` if `Σ u² = 0` or the lengths
/// differ.
///
/// ```
/// assert_eq!(hysteresis::fit_gain(&[1.0, -2.0], &[0.5, -1.0]), Some(0.5));
/// ```
pub fn fit_gain<F: afc_core::Sample>(u: &[F], x: &[F]) -> Option<F> {
    if u.len() != x.len() {
        return None;
    }
    let (mut sxu, mut suu) = (F::zero(), F::zero());
    for (ui, xi) in u.iter().zip(x) {
        sxu = sxu + *xi * *ui;
        suu = suu + *ui * *ui;
    }
    if suu > F::zero() {
        Some(sxu / suu)
    } else {
        None
    }
}
