//! Modified least squares with forgetting factor, covariance bound and normalization
//! (Appendix A, eqs. (A1)–(A8)), and the online gain estimator of eq. (12). Run-time code:
//! `no_std`, generic float, fixed size `N`, O(N²) per tick, no allocation, no panics.
//!
//! Continuous-time law (Ioannou & Sun, as in the paper):
//!
//! ```text
//! ε = (z − θ̂ᵀφ)/m²,   m² = 1 + φᵀPφ                              (A2), (A3), (A7)
//! dθ̂/dt = P ε φ                                                   (A5)
//! dP/dt = λP − Pφφᵀ P / m²  if ‖P‖ ≤ R0,  else 0                  (A6)
//! ```
//!
//! # Discretization and choices (decisions; the paper does not state them)
//! - Forward Euler at the tick `dt` (2e-5 s at 50 kHz). The normalization bounds the effective
//!   gain `Pφφᵀ/m²` below 1/s in every direction, so the Euler step is far inside its stability
//!   region (`dt · 1 ≪ 2`).
//! - `‖P‖` is the Frobenius norm. Once it exceeds `R0` the covariance is frozen for good (the
//!   literal (A6): `Ṗ = 0` keeps it above the bound). In the normalized regime
//!   `d(log det P⁻¹)/dt = −Nλ + n_s²/m²`, so for `λ ≥ 1/N` the covariance grows until it hits
//!   `R0` and freezes; for smaller λ it settles where `n_s²/m² = Nλ`.
//! - Non-finite `z` or `φ`: the tick is skipped. An update that would leave a non-finite `θ̂` or
//!   `P` is discarded (state unchanged).
//!
//! # The tick (what it costs and why)
//! - `P` is symmetric (P(0) is diagonal and (A6) keeps it symmetric), so only its upper
//!   triangle (`j ≥ i`) is read and updated; [`RlsState::covariance`] mirrors it.
//! - One division per tick, `1/m²` (the normalization changes every tick, so it cannot be
//!   cached); `ε` and the `P` update multiply by it.
//! - `‖P‖ ≤ R0` is tested as `‖P‖² ≤ R0²` (no square root) on the updated `P`, which is the
//!   `P` the next tick tests: the same sequence of frozen/updated ticks as testing at the start
//!   of each tick.
//! - `θ̂` is accumulated with compensated (Kahan) summation: the increment `P ε φ dt` falls
//!   below half an ulp of `θ̂` once `P` has shrunk (in `f32`, β̂ ≈ 0.147 has an ulp of 1.5e-8),
//!   and plain addition would drop it (the estimate stalls at a relative error of a few 1e-3).
//!   The rounding error of each addition is kept in a second register and fed into the next.
//! - The non-finite policy is one check: the sum of the new `θ̂`, its compensation, `P` and `ε`
//!   (a NaN/±inf input makes `ε` non-finite, so that tick is discarded with the same check).
//!   A finite update whose sum overflows is discarded too (only within a factor `~N²` of the
//!   float's maximum).

use core::fmt;

/// Why an [`Rls`] could not be constructed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RlsError {
    /// A setting or initial value is NaN/inf (`what` names it).
    NonFinite {
        /// `"lambda"`, `"r0"`, `"dt"`, `"theta0"`, `"p0"`
        what: &'static str,
    },
    /// `λ > 0` is violated (A4).
    LambdaNotPositive {
        /// the offending λ, 1/s
        lambda: f64,
    },
    /// The step `dt` (s) is not positive.
    StepNotPositive {
        /// the offending step
        dt: f64,
    },
    /// `P(0) = Q0⁻¹ > 0` is violated: diagonal entry `index` is not positive.
    CovarianceNotPositive {
        /// index of the diagonal entry
        index: usize,
        /// its value
        value: f64,
    },
    /// `‖P(0)‖ ≤ R0` is violated.
    CovarianceAboveBound {
        /// `‖P(0)‖` (Frobenius)
        norm: f64,
        /// `R0`
        r0: f64,
    },
}

impl fmt::Display for RlsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what } => write!(f, "RLS setting {what} is not finite"),
            Self::LambdaNotPositive { lambda } => {
                write!(f, "forgetting factor lambda = {lambda} violates lambda > 0")
            }
            Self::StepNotPositive { dt } => write!(f, "step dt = {dt} s violates dt > 0"),
            Self::CovarianceNotPositive { index, value } => write!(
                f,
                "P(0)[{index}][{index}] = {value} violates P(0) > 0 (positive definite)"
            ),
            Self::CovarianceAboveBound { norm, r0 } => {
                write!(f, "||P(0)|| = {norm} violates ||P(0)|| <= R0 = {r0}")
            }
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for RlsError {}

/// Settings of the estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsConfig<F> {
    /// Forgetting factor λ, 1/s (A4).
    pub lambda: F,
    /// Covariance bound `R0` on the Frobenius norm (A6).
    pub r0: F,
    /// Integration step, s (the tick).
    pub dt: F,
}

fn f64of<F: afc_core::Sample>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

/// Modified least squares with forgetting factor (Appendix A) for `z = θᵀφ`, `θ ∈ R^N`: the
/// settings and the validated initial values `θ̂(0)`, `P(0)`. What a tick updates (`θ̂`, `P`)
/// is an [`RlsState`]: `process(&self, &mut state, (φ, z)) -> ε`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rls<F, const N: usize> {
    cfg: RlsConfig<F>,
    theta0: [F; N],
    /// `diag(P(0))`
    p0: [F; N],
}

/// The estimate and covariance an [`Rls`] tick updates; [`Rls::initial_state`] gives
/// `θ̂(0)`, `P(0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RlsState<F, const N: usize> {
    theta: [F; N],
    /// Kahan compensation of `theta`: the low-order part its last additions lost, negated
    theta_lo: [F; N],
    /// `P`, upper triangle (`j ≥ i`); the strictly lower entries stay zero and are never read
    p: [[F; N]; N],
    frozen: bool,
}

impl<F: afc_core::Sample, const N: usize> RlsState<F, N> {
    /// The estimate `θ̂`.
    pub fn theta(&self) -> [F; N] {
        self.theta
    }
    /// The covariance `P` (symmetric: the stored upper triangle, mirrored).
    pub fn covariance(&self) -> [[F; N]; N] {
        core::array::from_fn(|i| core::array::from_fn(|j| upper(&self.p, i, j)))
    }
    /// Whether `‖P‖` has exceeded `R0` and `P` is frozen (A6).
    pub fn is_frozen(&self) -> bool {
        self.frozen
    }
}

impl<F: afc_core::Sample, const N: usize> Rls<F, N> {
    /// Estimator with `θ̂(0) = theta0` and `P(0) = diag(p0)` (`= Q0⁻¹`).
    ///
    /// ```
    /// use hysteresis::{Rls, RlsConfig};
    /// let cfg = RlsConfig { lambda: 0.1, r0: 10.0, dt: 2e-5 };
    /// let rls = Rls::new([0.0_f64; 2], [1.0, 1.0], cfg).unwrap();
    /// assert_eq!(rls.initial_state().theta(), [0.0, 0.0]);
    /// assert!(Rls::new([0.0_f64; 2], [1.0, -1.0], cfg).is_err());
    /// ```
    pub fn new(theta0: [F; N], p0: [F; N], cfg: RlsConfig<F>) -> Result<Self, RlsError> {
        for (what, v) in [("lambda", cfg.lambda), ("r0", cfg.r0), ("dt", cfg.dt)] {
            if !v.is_finite() {
                return Err(RlsError::NonFinite { what });
            }
        }
        if theta0.iter().any(|v| !v.is_finite()) {
            return Err(RlsError::NonFinite { what: "theta0" });
        }
        if cfg.lambda <= F::zero() {
            return Err(RlsError::LambdaNotPositive {
                lambda: f64of(cfg.lambda),
            });
        }
        if cfg.dt <= F::zero() {
            return Err(RlsError::StepNotPositive { dt: f64of(cfg.dt) });
        }
        for (index, &v) in p0.iter().enumerate() {
            if !v.is_finite() {
                return Err(RlsError::NonFinite { what: "p0" });
            }
            if v <= F::zero() {
                return Err(RlsError::CovarianceNotPositive {
                    index,
                    value: f64of(v),
                });
            }
        }
        let rls = Self { cfg, theta0, p0 };
        let norm = frobenius2(&rls.initial_state().p).sqrt();
        if norm > cfg.r0 {
            return Err(RlsError::CovarianceAboveBound {
                norm: f64of(norm),
                r0: f64of(cfg.r0),
            });
        }
        Ok(rls)
    }

    /// `θ̂(0)`, `P(0)`, not frozen: the state to start (or restart) from.
    pub fn initial_state(&self) -> RlsState<F, N> {
        let mut p = [[F::zero(); N]; N];
        for (index, (row, &v)) in p.iter_mut().zip(&self.p0).enumerate() {
            if let Some(d) = row.get_mut(index) {
                *d = v;
            }
        }
        RlsState {
            theta: self.theta0,
            theta_lo: [F::zero(); N],
            p,
            frozen: false,
        }
    }

    /// Back to [`initial_state`](Self::initial_state).
    pub fn reset(&self, state: &mut RlsState<F, N>) {
        *state = self.initial_state();
    }

    /// The settings.
    pub fn config(&self) -> RlsConfig<F> {
        self.cfg
    }

    /// One Euler step of (A5)–(A6) with regressor `φ` and measurement `z`; returns the
    /// normalized estimation error `ε` of (A3) (0 for a skipped tick).
    #[inline(always)]
    pub fn process(&self, state: &mut RlsState<F, N>, (phi, z): ([F; N], F)) -> F {
        let RlsConfig { lambda, r0, dt } = self.cfg;
        let at = |v: &[F; N], i: usize| v.get(i).copied().unwrap_or(F::zero());
        // g = Pφ from the upper triangle (summed over j in order, as a full row would be)
        let g: [F; N] =
            core::array::from_fn(|i| sum_of(N, |j| upper(&state.p, i, j) * at(&phi, j)));
        let ns2 = sum_of(N, |j| at(&phi, j) * at(&g, j));
        let inv_m2 = (F::one() + ns2).recip();
        let eps = (z - sum_of(N, |j| at(&state.theta, j) * at(&phi, j))) * inv_m2;
        // (A5), Kahan-compensated: θ̂ += dt ε g
        let k = dt * eps;
        let mut theta = state.theta;
        let mut lo = state.theta_lo;
        let mut sum = eps;
        for ((t, c), gi) in theta.iter_mut().zip(lo.iter_mut()).zip(g) {
            let y = gi * k - *c;
            let next = *t + y;
            *c = (next - *t) - y;
            *t = next;
            sum = sum + next + *c;
        }
        // (A6) on the upper triangle: P += dt λ P − (dt/m²) g gᵀ
        let mut p = state.p;
        let mut frozen = state.frozen;
        if !frozen {
            let dl = dt * lambda;
            let s = dt * inv_m2;
            // −0 is the exact identity of `+` (so the first addition folds away)
            let mut norm2 = F::neg_zero();
            for i in 0..N {
                let hi = s * at(&g, i);
                for j in i..N {
                    if let Some(pij) = p.get_mut(i).and_then(|row| row.get_mut(j)) {
                        *pij = *pij + (dl * *pij - hi * at(&g, j));
                        sum = sum + *pij;
                        let sq = *pij * *pij;
                        norm2 = norm2 + if j == i { sq } else { sq + sq };
                    }
                }
            }
            // the next tick updates P only if ‖P‖ ≤ R0 (A6)
            frozen = norm2 > r0 * r0;
        }
        if sum.is_finite() {
            state.theta = theta;
            state.theta_lo = lo;
            state.p = p;
            state.frozen = frozen;
            eps
        } else {
            F::zero()
        }
    }
}

/// `Σ_{j<n} term(j)`, summed in order from the first term (no `0 +`).
#[inline(always)]
fn sum_of<F: afc_core::Sample>(n: usize, term: impl Fn(usize) -> F) -> F {
    (1..n).fold(if n > 0 { term(0) } else { F::zero() }, |s, j| s + term(j))
}

/// `P[i][j]` of a symmetric matrix stored as its upper triangle.
#[inline(always)]
fn upper<F: afc_core::Sample, const N: usize>(p: &[[F; N]; N], i: usize, j: usize) -> F {
    p.get(i.min(j))
        .and_then(|row| row.get(i.max(j)))
        .copied()
        .unwrap_or(F::zero())
}

/// `‖P‖²` (Frobenius) of a symmetric matrix stored as its upper triangle.
fn frobenius2<F: afc_core::Sample, const N: usize>(p: &[[F; N]; N]) -> F {
    (0..N).fold(F::zero(), |s, i| {
        (0..N).fold(s, |s, j| {
            let v = upper(p, i, j);
            s + v * v
        })
    })
}

/// The online linear gain estimator of eq. (12): [`Rls`] with `N = 1`, `z = x` (µm),
/// `φ = u` (V), `θ = K` (µm/V). Its state is an [`RlsState<F, 1>`] whose `θ̂` is `[K̂]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainEstimator<F> {
    rls: Rls<F, 1>,
}

impl<F: afc_core::Sample> GainEstimator<F> {
    /// Starts at `K̂(0) = k0` with `P(0) = p0`.
    ///
    /// ```
    /// use hysteresis::{GainEstimator, RlsConfig};
    /// // N = 1: the covariance settles where n_s²/m² = λ, so λ = 0.5 adapts at ~0.5/s
    /// let cfg = RlsConfig { lambda: 0.5, r0: 1.0, dt: 2e-5 };
    /// let est = GainEstimator::new(0.1_f64, 1e-3, cfg).unwrap();
    /// let mut state = est.initial_state();
    /// let mut k_hat = 0.1;
    /// for k in 0..1_000_000 {
    ///     let u = 30.0 * (k as f64 * 2e-5 * 31.4).sin();
    ///     k_hat = est.process(&mut state, (u, 0.155 * u)); // 20 s of x = K u at 50 kHz
    /// }
    /// assert!((k_hat - 0.155).abs() < 1e-4);
    /// assert_eq!(GainEstimator::gain(&state), k_hat);
    /// ```
    pub fn new(k0: F, p0: F, cfg: RlsConfig<F>) -> Result<Self, RlsError> {
        Ok(Self {
            rls: Rls::new([k0], [p0], cfg)?,
        })
    }
    /// `K̂(0)`, `P(0)`: the state to start (or restart) from.
    pub fn initial_state(&self) -> RlsState<F, 1> {
        self.rls.initial_state()
    }
    /// One tick with input `u` (V) and measured displacement `x` (µm); returns `K̂`.
    pub fn process(&self, state: &mut RlsState<F, 1>, (u, x): (F, F)) -> F {
        self.rls.process(state, ([u], x));
        Self::gain(state)
    }
    /// `K̂` of `state`, µm/V.
    pub fn gain(state: &RlsState<F, 1>) -> F {
        let [k] = state.theta();
        k
    }
}
