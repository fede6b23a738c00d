//! The learning constants of one AFC channel and its learn-then-output step, eqs. (11)–(13).

use super::{finite, report, AfcError};
use crate::kernel::Sample;

/// What one channel's tick reads besides its phasor: the learning constants `λ cos θ`,
/// `λ sin θ` (dimensionless, `λ` the step size and `θ` the phase of eqs. (12)–(13), computed
/// on the host: `diso_plant::afc::learning`), the retention `1 − σ` of the optional leakage
/// `σ`, and the square of the optional amplitude limit (`+inf`: none). 16 bytes in `f32`.
///
/// Per tick, with `(c, s) = (cos ωTk, sin ωTk)`:
/// 1. `λ cos(ωTk + θ) = (λ cos θ) c − (λ sin θ) s`, `λ sin(ωTk + θ) = (λ cos θ) s + (λ sin θ) c`;
/// 2. learn: `p ← (1−σ) p + e λ cos(ωTk + θ)`, `q ← (1−σ) q + e λ sin(ωTk + θ)`, then, with a
///    limit, scale `(p, q)` so `√(p² + q²) ≤ max`;
/// 3. output `u(k) = p c + q s` (eq. (11)): `p(k)`, `q(k)` **include** `e(k)`.
///
/// With `σ = 0` and no limit the channel is exactly the LTI filter of eq. (14).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)] // the Arm segment kernel reads `λ cos θ`, `λ sin θ` at offsets 0 and 4, 16-byte stride
pub struct AfcLearning<F> {
    lambda_cos_theta: F,
    lambda_sin_theta: F,
    retain: F,
    max_amplitude_sq: F,
}

impl<F: Sample> AfcLearning<F> {
    /// From the host-computed constants `λ cos θ` and `λ sin θ` (finite, not both 0); no
    /// leakage, no amplitude limit.
    ///
    /// ```
    /// use afc_core::afc::AfcLearning;
    /// // Table 5, i = 1: λ = 2.5e-3, θ = −11.23° (cos, sin computed on the host)
    /// let l = AfcLearning::<f32>::new(2.452e-3, -4.869e-4).unwrap();
    /// assert_eq!(l.lambda_cos_theta(), 2.452e-3);
    /// assert!(AfcLearning::<f32>::new(0.0, 0.0).is_err());
    /// ```
    pub fn new(lambda_cos_theta: F, lambda_sin_theta: F) -> Result<Self, AfcError> {
        let c = finite(lambda_cos_theta, "lambda_cos_theta")?;
        let s = finite(lambda_sin_theta, "lambda_sin_theta")?;
        if c == F::zero() && s == F::zero() {
            return Err(AfcError::NonPositiveStepSize { lambda: 0.0 });
        }
        Ok(Self {
            lambda_cos_theta: c,
            lambda_sin_theta: s,
            retain: F::one(),
            max_amplitude_sq: F::infinity(),
        })
    }

    /// `λ cos θ = 1`, `λ sin θ = 0`: the filler of unused channel slots (never run).
    pub(super) fn placeholder() -> Self {
        Self {
            lambda_cos_theta: F::one(),
            lambda_sin_theta: F::zero(),
            retain: F::one(),
            max_amplitude_sq: F::infinity(),
        }
    }

    /// The same constants with leakage `σ` (`0 ≤ σ < 1`, per tick): `p ← (1−σ)p`,
    /// `q ← (1−σ)q` before each update. Bounds `|(p, q)|` by `λ max|e| / σ` and makes the
    /// learned compensation fade (time constant `1/σ` ticks) when the error stops carrying the
    /// harmonic — at the price of a finite notch depth at `ω`. `σ = 0` disables it.
    ///
    /// ```
    /// use afc_core::afc::AfcLearning;
    /// let l = AfcLearning::<f32>::new(0.01, 0.0).unwrap().with_leakage(1e-4).unwrap();
    /// assert!((l.leakage() - 1e-4).abs() < 1e-7); // stored as 1 − σ: half an ulp of 1
    /// assert!(l.with_leakage(1.0).is_err());
    /// ```
    pub fn with_leakage(self, sigma: F) -> Result<Self, AfcError> {
        let sigma = finite(sigma, "sigma")?;
        if sigma < F::zero() || sigma >= F::one() {
            return Err(AfcError::LeakageOutOfRange {
                sigma: report(sigma),
            });
        }
        Ok(Self {
            retain: F::one() - sigma,
            ..self
        })
    }

    /// The same constants with `√(p² + q²)` clamped to `max_amplitude` (`> 0`, units of `u`)
    /// after each update: the channel's output sinusoid never exceeds it, so a saturated
    /// actuator cannot wind the AFC up without bound. While the clamp acts the channel is no
    /// longer the LTI filter of eq. (14).
    ///
    /// ```
    /// use afc_core::afc::AfcLearning;
    /// let l = AfcLearning::<f32>::new(0.01, 0.0).unwrap().with_max_amplitude(20.0).unwrap();
    /// assert_eq!(l.max_amplitude(), Some(20.0));
    /// assert!(l.with_max_amplitude(0.0).is_err());
    /// ```
    pub fn with_max_amplitude(self, max_amplitude: F) -> Result<Self, AfcError> {
        let a = finite(max_amplitude, "max_amplitude")?;
        let sq = a * a;
        if a <= F::zero() || !sq.is_finite() {
            return Err(AfcError::NonPositiveAmplitude {
                max_amplitude: report(a),
            });
        }
        Ok(Self {
            max_amplitude_sq: sq,
            ..self
        })
    }

    /// `λ cos θ` (dimensionless).
    pub fn lambda_cos_theta(&self) -> F {
        self.lambda_cos_theta
    }

    /// `λ sin θ` (dimensionless).
    pub fn lambda_sin_theta(&self) -> F {
        self.lambda_sin_theta
    }

    /// Leakage `σ` per tick (0 = none), recovered as `1 − (1 − σ)` (rounded).
    pub fn leakage(&self) -> F {
        F::one() - self.retain
    }

    /// Amplitude limit on `√(p² + q²)` (units of `u`), if any.
    pub fn max_amplitude(&self) -> Option<F> {
        self.max_amplitude_sq
            .is_finite()
            .then(|| self.max_amplitude_sq.sqrt())
    }

    /// `true` without leakage and without an amplitude limit: the update is the plain
    /// recursion of eqs. (12)–(13) (the banks run such channels on a shorter path).
    pub fn is_plain(&self) -> bool {
        self.retain == F::one() && !self.max_amplitude_sq.is_finite()
    }

    /// The same constants in another float type (`None` if one does not fit).
    pub fn cast<G: Sample>(&self) -> Option<AfcLearning<G>> {
        let c = |v: F| G::from(v).filter(|g| g.is_finite() || v.is_infinite());
        Some(AfcLearning {
            lambda_cos_theta: c(self.lambda_cos_theta)?,
            lambda_sin_theta: c(self.lambda_sin_theta)?,
            retain: c(self.retain)?,
            max_amplitude_sq: c(self.max_amplitude_sq)?,
        })
    }

    /// Learn from `e` at phasor `(c, s)` and return `acc + u` (type docs, steps 1–3; `u = p c
    /// + q s` added term by term, `(acc + p c) + q s`: a bank's running sum), `pq = (p, q)`
    /// updated in place. `PLAIN` skips the leakage multiply and the clamp test (identical
    /// results when [`is_plain`](Self::is_plain)). No non-finite policy: the caller checks the
    /// output (a non-finite `p` or `q` always makes it non-finite).
    #[inline(always)]
    pub(crate) fn learn<const PLAIN: bool>(&self, pq: &mut [F; 2], e: F, c: F, s: F, acc: F) -> F {
        let (lc, ls) = (self.lambda_cos_theta, self.lambda_sin_theta);
        let [mut p, mut q] = *pq;
        if !PLAIN {
            p = self.retain * p;
            q = self.retain * q;
        }
        p = p + e * (lc * c - ls * s);
        q = q + e * (lc * s + ls * c);
        if !PLAIN {
            let r2 = p * p + q * q;
            if r2 > self.max_amplitude_sq {
                let k = (self.max_amplitude_sq / r2).sqrt();
                p = p * k;
                q = q * k;
            }
        }
        *pq = [p, q];
        acc + p * c + q * s
    }
}

/// `acc + u`, `u = p c + q s` of a channel that does not learn this tick (frozen: `p`, `q`
/// held exactly), added as in [`AfcLearning::learn`].
#[inline(always)]
pub(crate) fn output<F: Sample>(pq: &[F; 2], c: F, s: F, acc: F) -> F {
    let [p, q] = *pq;
    acc + p * c + q * s
}
