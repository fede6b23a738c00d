//! Closed-loop stability verdicts, by two independent criteria.
//!
//! A discrete closed loop is classified by its poles `z` against the unit circle, with a
//! band of [`MARGINAL_BAND`] around it: **unstable** if a pole has `|z| > 1 + band`,
//! **marginal** if none does but one has `|z| ≥ 1 − band` (a pole that rounding cannot
//! place on either side: e.g. the hidden mode left by two AFC channels on the same harmonic,
//! exactly on the circle), else **stable**. Each criterion gives the two counts
//! ([`PoleCount`]) this needs:
//!
//! 1. the eigenvalues of the closed-loop state matrix, balanced first
//!    ([`DiscreteSs::eigenvalues`](crate::DiscreteSs::eigenvalues));
//! 2. the **argument principle** ([`zeros_outside`]) on the closed-loop characteristic
//!    function `χ(z)`, a polynomial in `z^-1` evaluated pointwise from the blocks' own
//!    numerators and denominators, never from the assembled matrix
//!    ([`crate::miso::characteristic`]).
//!
//! They share no computation after the blocks' coefficients, so a verdict both give is
//! trusted; when they disagree (or the second cannot resolve its contour) the verdict is
//! [`Verdict::Unresolved`] rather than either one ([`ClosedLoopStability::verdict`]).
//!
//! # The argument principle on a circle
//! For `f(z) = Σ_{k=0}^{n} c_k z^{-k}` with real `c_k`, `z^n f(z)` is a polynomial of degree
//! `n` whose zeros are those of `f`; on `|z| = ρ` (counter-clockwise) its winding number is
//! the number of zeros inside, so the number **outside** is `−W(f)`, where `W(f)` is the
//! winding of `f` itself (`z^n` winds `n` times). Real coefficients make `f(z̄) = conj f(z)`:
//! the upper half circle `θ ∈ [0, π]` carries exactly half the winding and starts and ends
//! on the real axis, so `−W = −Δarg_{[0,π]} f / π`, an integer.
//!
//! `Δarg` is summed over an adaptive partition of `[0, π]`. An interval `[a, b]` with
//! midpoint `m` is accepted when
//! - each of `arg(f_m/f_a)`, `arg(f_b/f_m)` is at most π/8 in magnitude, and
//! - `|f_m − (f_a + f_b)/2| ≤ ¼ min(|f_a|, |f_m|, |f_b|)` (`f` is nearly linear on it and
//!   stays far from 0 relative to its size),
//!
//! else it is halved. A zero of `f` at distance `δ` from the circle makes `f` vanish to
//! `O(δ)` near it, so the second test refines down to intervals of `O(δ)` around it: a
//! single zero turns the argument by up to π within `O(δ)` (caught by the first test), and a
//! pair of zeros on the same side, `(θ − θ₀)²`-shaped, always fails the second (its midpoint
//! deviation is `h²/4` against a minimum `≤ h²/16`), so two rotations cannot hide in one
//! interval. The sum is then a multiple of π up to rounding; anything else, an interval
//! narrower than [`MIN_INTERVAL`] or more than [`MAX_EVALUATIONS`] evaluations is an error
//! ([`ArgumentError`]) — reported, not guessed.

use num_complex::Complex;

/// Half-width of the band around the unit circle in which a pole is "marginal".
///
/// ```
/// assert_eq!(diso_plant::stability::MARGINAL_BAND, 1e-6);
/// ```
pub const MARGINAL_BAND: f64 = 1e-6;

/// Initial uniform intervals of the half circle.
pub const INITIAL_INTERVALS: usize = 256;

/// Narrowest interval (rad) the argument principle refines to.
pub const MIN_INTERVAL: f64 = 1e-12;

/// Most evaluations of `f` per contour.
pub const MAX_EVALUATIONS: usize = 4_000_000;

/// Numbers of closed-loop poles beyond the two circles of the marginal band.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PoleCount {
    /// poles with `|z| > 1 − MARGINAL_BAND`
    pub beyond_inner: usize,
    /// poles with `|z| > 1 + MARGINAL_BAND`
    pub beyond_outer: usize,
}

impl PoleCount {
    /// The counts of a list of poles.
    ///
    /// ```
    /// use diso_plant::stability::{PoleCount, Stability};
    /// use num_complex::Complex;
    /// let c = PoleCount::of(&[Complex::new(0.5, 0.0), Complex::new(0.0, 1.0)]);
    /// assert_eq!((c.beyond_inner, c.beyond_outer), (1, 0));
    /// assert_eq!(c.stability(), Stability::Marginal);
    /// ```
    pub fn of(poles: &[Complex<f64>]) -> Self {
        // A NaN pole (no answer from the eigen-solver) counts as beyond both circles.
        let count = |r: f64| {
            poles
                .iter()
                .filter(|z| z.norm() > r || z.norm().is_nan())
                .count()
        };
        Self {
            beyond_inner: count(1.0 - MARGINAL_BAND),
            beyond_outer: count(1.0 + MARGINAL_BAND),
        }
    }

    /// Unstable if a pole is beyond `1 + band`, marginal if one is beyond `1 − band`, else
    /// stable.
    pub fn stability(&self) -> Stability {
        if self.beyond_outer > 0 {
            Stability::Unstable
        } else if self.beyond_inner > 0 {
            Stability::Marginal
        } else {
            Stability::Stable
        }
    }
}

/// Where the poles of one criterion lie (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stability {
    /// every pole `|z| < 1 − band`
    Stable,
    /// none beyond `1 + band`, some within the band
    Marginal,
    /// some pole `|z| > 1 + band`
    Unstable,
}

impl Stability {
    /// `"stable"`, `"marginal"`, `"unstable"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stable => "stable",
            Self::Marginal => "marginal",
            Self::Unstable => "unstable",
        }
    }
}

/// The verdict of both criteria together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// both criteria count the same poles, and this is where they are
    Agreed(Stability),
    /// the criteria count different poles, or the argument principle failed
    Unresolved,
}

impl Verdict {
    /// `"stable"`, `"marginal"`, `"unstable"` or `"unresolved"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Agreed(s) => s.name(),
            Self::Unresolved => "unresolved",
        }
    }
    /// `true` only for an agreed stable loop.
    pub fn is_stable(self) -> bool {
        self == Self::Agreed(Stability::Stable)
    }
}

/// Why the argument principle gave no count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgumentError {
    /// `f` is 0 or not finite at `z = ρ e^{jθ}`
    NotFinite {
        /// the angle, rad
        theta: f64,
    },
    /// an interval around `theta` (rad) did not resolve down to [`MIN_INTERVAL`]
    Unresolved {
        /// where, rad
        theta: f64,
    },
    /// more than [`MAX_EVALUATIONS`] evaluations
    TooManyEvaluations,
    /// `Δarg/π` = `turns` is not an integer ≤ 0 (f is not a polynomial in `z^-1`)
    NotAWinding {
        /// `Δarg_{[0,π]} f / π`
        turns: f64,
    },
}

impl core::fmt::Display for ArgumentError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotFinite { theta } => write!(
                f,
                "the characteristic function is 0 or not finite at angle {theta} rad"
            ),
            Self::Unresolved { theta } => write!(
                f,
                "the argument did not resolve near angle {theta} rad (a pole on the contour)"
            ),
            Self::TooManyEvaluations => {
                write!(f, "more than {MAX_EVALUATIONS} evaluations on one contour")
            }
            Self::NotAWinding { turns } => write!(
                f,
                "the argument turned {turns} half-turns, not a non-positive integer"
            ),
        }
    }
}

impl std::error::Error for ArgumentError {}

/// The number of zeros outside `|z| = radius` of `f`, a polynomial in `z^-1` with real
/// coefficients given as a function (module docs: `−Δarg_{[0,π]} f / π` on an adaptive
/// partition).
///
/// ```
/// use diso_plant::stability::zeros_outside;
/// use num_complex::Complex;
/// // (1 − 1.2 z^-1)(1 − 0.5 z^-1)(1 + 0.25 z^-2): zeros 1.2, 0.5, ±0.5j
/// let f = |z: Complex<f64>| {
///     let w = z.inv();
///     (1.0 - 1.2 * w) * (1.0 - 0.5 * w) * (1.0 + 0.25 * w * w)
/// };
/// assert_eq!(zeros_outside(f, 1.0), Ok(1));
/// assert_eq!(zeros_outside(f, 0.4), Ok(4));
/// assert_eq!(zeros_outside(f, 1.3), Ok(0));
/// ```
pub fn zeros_outside(
    f: impl Fn(Complex<f64>) -> Complex<f64>,
    radius: f64,
) -> Result<usize, ArgumentError> {
    let mut evaluations = 0_usize;
    let mut eval = |theta: f64| -> Result<Complex<f64>, ArgumentError> {
        evaluations += 1;
        if evaluations > MAX_EVALUATIONS {
            return Err(ArgumentError::TooManyEvaluations);
        }
        let v = f(Complex::from_polar(radius, theta));
        if v.is_finite() && v.norm() > 0.0 {
            Ok(v)
        } else {
            Err(ArgumentError::NotFinite { theta })
        }
    };
    let pi = core::f64::consts::PI;
    let angle = |from: Complex<f64>, to: Complex<f64>| (to / from).arg();
    let mut total = 0.0;
    let nodes: Vec<f64> = (0..=INITIAL_INTERVALS)
        .map(|i| pi * i as f64 / INITIAL_INTERVALS as f64)
        .collect();
    let mut values = Vec::with_capacity(nodes.len());
    for &t in &nodes {
        values.push(eval(t)?);
    }
    let mut stack: Vec<(f64, Complex<f64>, f64, Complex<f64>)> = nodes
        .windows(2)
        .zip(values.windows(2))
        .rev()
        .map(|(t, v)| (t[0], v[0], t[1], v[1]))
        .collect();
    while let Some((a, fa, b, fb)) = stack.pop() {
        let m = 0.5 * (a + b);
        let fm = eval(m)?;
        let (d1, d2) = (angle(fa, fm), angle(fm, fb));
        let limit = pi / 8.0;
        let smallest = fa.norm().min(fb.norm()).min(fm.norm());
        let linear = (fm - 0.5 * (fa + fb)).norm() <= 0.25 * smallest;
        if d1.abs() <= limit && d2.abs() <= limit && linear {
            total += d1 + d2;
        } else if b - a < MIN_INTERVAL {
            return Err(ArgumentError::Unresolved { theta: m });
        } else {
            stack.push((m, fm, b, fb));
            stack.push((a, fa, m, fm));
        }
    }
    let turns = total / pi;
    let n = (-turns).round();
    if (turns + n).abs() > 0.01 || n < 0.0 {
        return Err(ArgumentError::NotAWinding { turns });
    }
    Ok(n as usize)
}

/// The two counts by the argument principle: [`zeros_outside`] on `|z| = 1 ∓ MARGINAL_BAND`.
pub fn argument_principle_count(
    f: impl Fn(Complex<f64>) -> Complex<f64>,
) -> Result<PoleCount, ArgumentError> {
    Ok(PoleCount {
        beyond_inner: zeros_outside(&f, 1.0 - MARGINAL_BAND)?,
        beyond_outer: zeros_outside(&f, 1.0 + MARGINAL_BAND)?,
    })
}

/// A closed loop's stability by both criteria (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoopStability {
    /// the eigenvalue of largest magnitude (0 for a loop without states)
    pub max_pole: Complex<f64>,
    /// counts by the eigenvalues of the balanced closed-loop matrix
    pub eigenvalues: PoleCount,
    /// counts by the argument principle on the characteristic function
    pub argument_principle: Result<PoleCount, ArgumentError>,
}

impl ClosedLoopStability {
    /// From the closed-loop eigenvalues and the argument principle's counts.
    ///
    /// ```
    /// use diso_plant::stability::{ClosedLoopStability, PoleCount, Stability, Verdict};
    /// use num_complex::Complex;
    /// let eig = [Complex::new(0.3, 0.4), Complex::new(0.9, 0.0)];
    /// let s = ClosedLoopStability::new(&eig, Ok(PoleCount::of(&eig)));
    /// assert_eq!(s.verdict(), Verdict::Agreed(Stability::Stable));
    /// assert_eq!(s.max_pole, Complex::new(0.9, 0.0));
    /// let disputed = ClosedLoopStability::new(&eig, Ok(PoleCount { beyond_inner: 1, beyond_outer: 1 }));
    /// assert_eq!(disputed.verdict(), Verdict::Unresolved);
    /// ```
    pub fn new(
        eigenvalues: &[Complex<f64>],
        argument_principle: Result<PoleCount, ArgumentError>,
    ) -> Self {
        let max_pole = eigenvalues
            .iter()
            .copied()
            .fold(Complex::new(0.0_f64, 0.0), |m, z| {
                // A NaN pole wins, so an eigen-solver without answer is never reported as 0.
                if m.norm().is_nan() {
                    m
                } else if z.norm().is_nan()
                    || z.norm() > m.norm()
                    || (z.norm() == m.norm() && z.im > m.im)
                {
                    z
                } else {
                    m
                }
            });
        Self {
            max_pole,
            eigenvalues: PoleCount::of(eigenvalues),
            argument_principle,
        }
    }

    /// `|z|` of the largest pole.
    pub fn max_pole_magnitude(&self) -> f64 {
        self.max_pole.norm()
    }

    /// `|∠z|` of the largest pole, rad/sample (its frequency is `|∠z|·fs/2π`).
    pub fn max_pole_angle(&self) -> f64 {
        self.max_pole.arg().abs()
    }

    /// Agreed when both criteria give the same counts; otherwise unresolved.
    pub fn verdict(&self) -> Verdict {
        match self.argument_principle {
            Ok(c) if c == self.eigenvalues => Verdict::Agreed(c.stability()),
            _ => Verdict::Unresolved,
        }
    }
}

#[cfg(test)]
mod tests;
