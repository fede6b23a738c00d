//! Inverse Coleman-Hodgdon hysteresis compensator, eqs. (14)/(17) of the hysteresis paper
//! (Eielsen, Gravdahl, Pettersen, Rev. Sci. Instrum. 83, 085001, 2012), and the thermodynamic
//! parameter constraints of eq. (1) that both this block and the `hysteresis` crate check.
//!
//! # The model and its reformulation
//! Eq. (1): `ẇ = β u̇ − α w |u̇| + γ |u̇| u` (input `u` in V, output `w` in µm). Eqs. (2)–(4):
//! `w = c u + w_h`, `ẇ_h = −b u̇ − a w_h |u̇|` with `a = α`, `b = (γ − αβ)/α`, `c = γ/α`.
//! The parameters must satisfy `α > 0`, `β > 0`, `β < γ/α ≤ 2β` (Section II.A), which is
//! `a > 0`, `0 < b ≤ c − b` in the reformulated form (so `c − b = β > 0`).
//!
//! # The compensator
//! Eq. (14): `u_h = (K/c) u − ŵ_h / c`. With the linear feed-forward `u = r/K` of eq. (11),
//! `K` cancels: `u_h = (r − ŵ_h)/c`, so this block takes the reference `r` (µm) directly and
//! needs no gain. Eq. (17) becomes, with `K du = dr`, a rate-independent ODE in `r`:
//!
//! ```text
//! dŵ_h/dr = (−a ŵ_h − b)/(−a ŵ_h − b + c)   if Δr ≥ 0
//! dŵ_h/dr = ( a ŵ_h − b)/( a ŵ_h − b + c)   if Δr < 0
//! ```
//!
//! integrated once per tick over the increment `Δr = r(k) − r(k−1)` with the Bogacki–Shampine
//! RK3 scheme (stages at `Δr/2` and `3Δr/4`, weights 2/9, 1/3, 4/9): no numerical
//! differentiation, and exact for any sample rate in the sense that only the path of `r`
//! matters. Initial value `ŵ_h(0) = 0` (system at rest, Section III.B).
//!
//! # Parameter updates between ticks
//! [`HysteresisCompensator::propose`] accepts a new `(α, β, γ)` (e.g. from the online RLS of the
//! `hysteresis` crate) and checks it with [`check_ch_params`]. A set that violates a constraint
//! is refused: the block keeps the last valid set and reports
//! [`CompensatorStatus::HoldingLastValid`] with the violated rule. On acceptance `ŵ_h` is clamped
//! into `[−b/a, b/a]` of the new set, the interval every trajectory of eq. (3) started inside
//! stays in (decision: an estimate from the old set may lie outside the new interval, where the
//! denominators of eq. (17) can vanish).
//!
//! # Non-finite samples
//! A NaN/±inf reference is treated as "no motion" (`Δr = 0`, `r` keeps its previous value); an
//! integration step that would leave a non-finite `ŵ_h` is skipped (`ŵ_h` is held). The output
//! is therefore always finite (a non-finite command, e.g. from `1/c` overflowing, is output as 0).
//!
//! # What a tick costs
//! The block holds what its tick reads: `a`, `b`, `c`, the cached `1/c` and `b/a` (both
//! recomputed only when a set is accepted); its state ([`HysteresisCompensatorState`]) holds
//! `ŵ_h` and the previous reference. The three slope
//! evaluations of eq. (17) divide by `n + c`, which depends on the state: those three divisions
//! are inherent to integrating the rational right-hand side (its exact solution
//! `v + c ln|v| = −a r + const`, `v = ∓a ŵ_h − b`, is implicit and costs more). The hot path
//! checks finiteness once (the new `ŵ_h` and the command together).

use crate::kernel::Sample;
use core::fmt;

/// Why a Coleman-Hodgdon parameter set `(α, β, γ)` is not admissible (eq. (1), Section II.A).
///
/// Values are reported as `f64` whatever the float type.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ChParamError {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// `"alpha"`, `"beta"`, `"gamma"` (from [`check_ch_params`]) or `"a"`, `"b"`, `"c"`
        /// (from [`ChCoefficients::new`])
        name: &'static str,
        /// its value
        value: f64,
    },
    /// `α > 0` is violated (α in 1/V).
    AlphaNotPositive {
        /// the offending α
        alpha: f64,
    },
    /// `β > 0` is violated (β in µm/V).
    BetaNotPositive {
        /// the offending β
        beta: f64,
    },
    /// `γ/α > β` is violated (the hysteretic term would have the wrong sign, `b ≤ 0`).
    RatioNotAboveBeta {
        /// `γ/α` (µm/V)
        ratio: f64,
        /// `β` (µm/V)
        beta: f64,
    },
    /// `γ/α ≤ 2β` is violated (the output could move against the input).
    RatioAboveTwoBeta {
        /// `γ/α` (µm/V)
        ratio: f64,
        /// `β` (µm/V)
        beta: f64,
    },
}

impl fmt::Display for ChParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { name, value } => {
                write!(
                    f,
                    "Coleman-Hodgdon parameter {name} = {value} is not finite"
                )
            }
            Self::AlphaNotPositive { alpha } => {
                write!(f, "alpha = {alpha} violates alpha > 0")
            }
            Self::BetaNotPositive { beta } => write!(f, "beta = {beta} violates beta > 0"),
            Self::RatioNotAboveBeta { ratio, beta } => {
                write!(
                    f,
                    "gamma/alpha = {ratio} violates gamma/alpha > beta = {beta}"
                )
            }
            Self::RatioAboveTwoBeta { ratio, beta } => write!(
                f,
                "gamma/alpha = {ratio} violates gamma/alpha <= 2 beta = {}",
                2.0 * beta
            ),
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for ChParamError {}

fn to64<F: Sample>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

/// Checks the thermodynamic constraints of eq. (1): `α > 0`, `β > 0`, `β < γ/α ≤ 2β`, in that
/// order (the first violated rule is reported). Units: α in 1/V, β in µm/V, γ in µm/V².
///
/// ```
/// use afc_core::hysteresis_compensator::{check_ch_params, ChParamError};
/// // Table I, 5.0 µm @ 5.0 Hz
/// assert!(check_ch_params(2.10e-2, 1.47e-1, 4.29e-3).is_ok());
/// assert!(matches!(
///     check_ch_params(2.10e-2, 1.47e-1, 1.0e-2),
///     Err(ChParamError::RatioAboveTwoBeta { .. })
/// ));
/// ```
pub fn check_ch_params<F: Sample>(alpha: F, beta: F, gamma: F) -> Result<(), ChParamError> {
    for (name, v) in [("alpha", alpha), ("beta", beta), ("gamma", gamma)] {
        if !v.is_finite() {
            return Err(ChParamError::NonFinite {
                name,
                value: to64(v),
            });
        }
    }
    if alpha <= F::zero() {
        return Err(ChParamError::AlphaNotPositive { alpha: to64(alpha) });
    }
    if beta <= F::zero() {
        return Err(ChParamError::BetaNotPositive { beta: to64(beta) });
    }
    let ratio = gamma / alpha;
    if !ratio.is_finite() || ratio <= beta {
        return Err(ChParamError::RatioNotAboveBeta {
            ratio: to64(ratio),
            beta: to64(beta),
        });
    }
    if ratio > beta + beta {
        return Err(ChParamError::RatioAboveTwoBeta {
            ratio: to64(ratio),
            beta: to64(beta),
        });
    }
    Ok(())
}

/// The reformulated Coleman-Hodgdon coefficients `(a, b, c)` of eqs. (2)–(4), built only from
/// an admissible `(α, β, γ)`: `a = α` (1/V), `b = (γ − αβ)/α` (µm/V), `c = γ/α` (µm/V).
///
/// With the `serde` feature it (de)serializes as `{ "a": …, "b": …, "c": … }`; deserializing
/// goes through [`ChCoefficients::new`], so a file cannot bypass the constraints.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "RawChCoefficients<F>",
        bound(deserialize = "F: Sample + serde::Deserialize<'de>")
    )
)]
pub struct ChCoefficients<F> {
    a: F,
    b: F,
    c: F,
}

/// The unvalidated `(a, b, c)` a serialized [`ChCoefficients`] is read into.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct RawChCoefficients<F> {
    a: F,
    b: F,
    c: F,
}

#[cfg(feature = "serde")]
impl<F: Sample> TryFrom<RawChCoefficients<F>> for ChCoefficients<F> {
    type Error = ChParamError;
    fn try_from(r: RawChCoefficients<F>) -> Result<Self, ChParamError> {
        Self::new(r.a, r.b, r.c)
    }
}

impl<F: Sample> ChCoefficients<F> {
    /// Host-computed reformulated coefficients `a` (1/V), `b`, `c` (µm/V), validated against
    /// the same constraints as [`check_ch_params`] in their eq. (4) form: finite, `α = a > 0`,
    /// `β = c − b > 0`, `γ/α = c > β` (i.e. `b > 0`) and `c ≤ 2β` (i.e. `b ≤ c − b`). No
    /// division: this is the constructor for coefficients designed off the MCU.
    ///
    /// ```
    /// use afc_core::hysteresis_compensator::{ChCoefficients, ChParamError};
    /// let k = ChCoefficients::from_ch(2.10e-2_f64, 1.47e-1, 4.29e-3).unwrap();
    /// assert_eq!(ChCoefficients::new(k.a(), k.b(), k.c()), Ok(k));
    /// // b > c − b: γ/α > 2β
    /// assert!(matches!(
    ///     ChCoefficients::new(2.1e-2_f64, 0.15, 0.2),
    ///     Err(ChParamError::RatioAboveTwoBeta { .. })
    /// ));
    /// ```
    pub fn new(a: F, b: F, c: F) -> Result<Self, ChParamError> {
        for (name, v) in [("a", a), ("b", b), ("c", c)] {
            if !v.is_finite() {
                return Err(ChParamError::NonFinite {
                    name,
                    value: to64(v),
                });
            }
        }
        let beta = c - b;
        if a <= F::zero() {
            return Err(ChParamError::AlphaNotPositive { alpha: to64(a) });
        }
        if beta <= F::zero() {
            return Err(ChParamError::BetaNotPositive { beta: to64(beta) });
        }
        if b <= F::zero() {
            return Err(ChParamError::RatioNotAboveBeta {
                ratio: to64(c),
                beta: to64(beta),
            });
        }
        if b > beta {
            return Err(ChParamError::RatioAboveTwoBeta {
                ratio: to64(c),
                beta: to64(beta),
            });
        }
        Ok(Self { a, b, c })
    }

    /// Eq. (4) from `(α, β, γ)`, after [`check_ch_params`].
    ///
    /// ```
    /// use afc_core::hysteresis_compensator::ChCoefficients;
    /// let k = ChCoefficients::from_ch(2.10e-2_f64, 1.47e-1, 4.29e-3).unwrap();
    /// assert!((k.c() - 4.29e-3 / 2.10e-2).abs() < 1e-15);
    /// assert!((k.b() - (k.c() - 1.47e-1)).abs() < 1e-15);
    /// assert!(ChCoefficients::from_ch(-1.0_f64, 1.0, 1.0).is_err());
    /// ```
    pub fn from_ch(alpha: F, beta: F, gamma: F) -> Result<Self, ChParamError> {
        check_ch_params(alpha, beta, gamma)?;
        let c = gamma / alpha;
        Ok(Self {
            a: alpha,
            b: c - beta,
            c,
        })
    }
    /// `a = α`, 1/V.
    pub fn a(&self) -> F {
        self.a
    }
    /// `b = (γ − αβ)/α`, µm/V.
    pub fn b(&self) -> F {
        self.b
    }
    /// `c = γ/α`, µm/V.
    pub fn c(&self) -> F {
        self.c
    }
    /// `β = c − b`, µm/V.
    pub fn beta(&self) -> F {
        self.c - self.b
    }
    /// `γ = a c`, µm/V².
    pub fn gamma(&self) -> F {
        self.a * self.c
    }
    /// `b/a` (µm): the bound of the hysteretic state, `|w_h| ≤ b/a` on every trajectory that
    /// starts inside it.
    pub fn w_h_bound(&self) -> F {
        self.b / self.a
    }
}

/// What the last [`HysteresisCompensator::propose`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum CompensatorStatus {
    /// Running with the set given at construction; no proposal yet.
    Initial,
    /// The last proposed set was admissible and is in use.
    Accepted,
    /// The last proposed set violated `rule`; the last valid set is still in use.
    HoldingLastValid {
        /// the violated constraint
        rule: ChParamError,
    },
}

/// `w` clamped into `[−bound, bound]` with plain comparisons (no `fmaxf`/`fminf` call; a NaN
/// `w` is returned unchanged).
#[inline(always)]
fn clamp_w_h<F: Sample>(w: F, bound: F) -> F {
    if w > bound {
        bound
    } else if w < -bound {
        -bound
    } else {
        w
    }
}

/// The last proposal, stored compactly: a refused set is kept as proposed and its violated
/// rule recomputed by [`HysteresisCompensator::status`] (the tick never reads it).
#[derive(Clone, Copy, Debug, PartialEq)]
enum LastProposal<F> {
    None,
    Accepted,
    Refused([F; 3]),
}

/// The inverse hysteresis compensator of eqs. (14)/(17), one tick per sample (50 kHz in the
/// paper): its coefficients (and the record of the last proposal). Input: reference `r` (µm);
/// output: actuator command `u_h` (V). The integration state lives apart, in a
/// [`HysteresisCompensatorState`]: `process(&self, &mut state, r) -> u_h`, the shape of every
/// run-time block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HysteresisCompensator<F> {
    coeffs: ChCoefficients<F>,
    /// `1/c` of `coeffs` (V/µm), cached when a set is accepted: the tick divides only in eq. (17)
    inv_c: F,
    /// `b/a` of `coeffs` (µm), cached when a set is accepted: the clamp of `ŵ_h`
    w_h_bound: F,
    last: LastProposal<F>,
    rejected: u32,
}

/// What a [`HysteresisCompensator`] tick updates: the estimate `ŵ_h` (µm) and the previous
/// reference `r(k−1)` (µm). `Default` is at rest at `r = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HysteresisCompensatorState<F> {
    w_h: F,
    r_prev: F,
}

impl<F: Sample> Default for HysteresisCompensatorState<F> {
    fn default() -> Self {
        Self::new(F::zero())
    }
}

impl<F: Sample> HysteresisCompensatorState<F> {
    /// At rest (`ŵ_h = 0`), previous reference `r0` (µm; a non-finite `r0` counts as 0).
    pub fn new(r0: F) -> Self {
        Self {
            w_h: F::zero(),
            r_prev: if r0.is_finite() { r0 } else { F::zero() },
        }
    }

    /// The estimate `ŵ_h` (µm) after the last tick.
    pub fn w_h(&self) -> F {
        self.w_h
    }

    /// Back to rest at `r = 0` (`Default`).
    pub fn reset(&mut self) {
        *self = Self::new(F::zero());
    }
}

impl<F: Sample> HysteresisCompensator<F> {
    /// A compensator with `coeffs` (its state: [`HysteresisCompensatorState::new`]).
    ///
    /// ```
    /// use afc_core::hysteresis_compensator::{
    ///     ChCoefficients, HysteresisCompensator, HysteresisCompensatorState,
    /// };
    /// let k = ChCoefficients::from_ch(2.10e-2_f64, 1.47e-1, 4.29e-3).unwrap();
    /// let comp = HysteresisCompensator::new(k);
    /// let mut state = HysteresisCompensatorState::new(0.0);
    /// let u = comp.process(&mut state, 0.0);
    /// assert_eq!(u, 0.0);
    /// // moving up: ŵ_h goes negative (eq. (17)), so u_h = (r − ŵ_h)/c exceeds r/c
    /// let u = comp.process(&mut state, 0.01);
    /// assert!(u > 0.01 / k.c());
    /// ```
    pub fn new(coeffs: ChCoefficients<F>) -> Self {
        Self {
            coeffs,
            inv_c: coeffs.c.recip(),
            w_h_bound: coeffs.w_h_bound(),
            last: LastProposal::None,
            rejected: 0,
        }
    }

    /// The coefficients in use.
    pub fn coefficients(&self) -> ChCoefficients<F> {
        self.coeffs
    }

    /// What the last proposal did (a refused set's rule is recomputed here, off the tick).
    pub fn status(&self) -> CompensatorStatus {
        match self.last {
            LastProposal::None => CompensatorStatus::Initial,
            LastProposal::Accepted => CompensatorStatus::Accepted,
            LastProposal::Refused([a, b, g]) => match check_ch_params(a, b, g) {
                Err(rule) => CompensatorStatus::HoldingLastValid { rule },
                // unreachable: a set is stored as refused only after failing this check
                Ok(()) => CompensatorStatus::Accepted,
            },
        }
    }

    /// How many proposals have been refused since construction (saturates at `u32::MAX`).
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// Proposes a new `(α, β, γ)` (call between ticks). An admissible set replaces the one in
    /// use (and the `ŵ_h` of `state` is clamped into its `[−b/a, b/a]`); an inadmissible one is
    /// refused and the last valid set is kept. Returns the new status. Cost: the constraint
    /// check and the three divisions `γ/α`, `1/c`, `b/a`.
    pub fn propose(
        &mut self,
        state: &mut HysteresisCompensatorState<F>,
        alpha: F,
        beta: F,
        gamma: F,
    ) -> CompensatorStatus {
        match ChCoefficients::from_ch(alpha, beta, gamma) {
            Ok(c) => {
                self.coeffs = c;
                self.inv_c = c.c.recip();
                self.w_h_bound = c.w_h_bound();
                state.w_h = clamp_w_h(state.w_h, self.w_h_bound);
                self.last = LastProposal::Accepted;
                CompensatorStatus::Accepted
            }
            Err(rule) => {
                self.rejected = self.rejected.saturating_add(1);
                self.last = LastProposal::Refused([alpha, beta, gamma]);
                CompensatorStatus::HoldingLastValid { rule }
            }
        }
    }

    /// One tick: integrates eq. (17) over `Δr = r − r(k−1)` (Bogacki–Shampine RK3) and returns
    /// `u_h = (r − ŵ_h)/c` (V), eq. (14) with `u = r/K`. O(1): three slope evaluations (three
    /// divisions, inherent to eq. (17)), one multiplication by the cached `1/c`.
    #[inline]
    pub fn process(&self, state: &mut HysteresisCompensatorState<F>, r: F) -> F {
        let r = if r.is_finite() { r } else { state.r_prev };
        let dr = r - state.r_prev;
        state.r_prev = r;
        let ChCoefficients { a, b, c } = self.coeffs;
        // Eq. (17): on both branches dŵ_h/dr = n/(n + c), n = ∓a ŵ_h − b (upper sign for
        // Δr ≥ 0); negating `a` is exact, so this is the printed expression bit for bit.
        let sa = if dr >= F::zero() { -a } else { a };
        let slope = |w: F| {
            let n = sa * w - b;
            n / (n + c)
        };
        let one = F::one();
        let two = one + one;
        let three = two + one;
        let four = two + two;
        let nine = three * three;
        // The RK3 weights are constants (folded at compile time): no division by 3 per tick.
        let (w1, w2, w3) = (two / nine, one / three, four / nine);
        let w = state.w_h;
        let k1 = slope(w);
        let k2 = slope(w + dr / two * k1);
        let k3 = slope(w + three * dr / four * k2);
        let w_new = w + dr * (w1 * k1 + w2 * k2 + w3 * k3);
        // A NaN passes the clamp and is caught below, together with a non-finite command: one
        // check on the hot path.
        let clamped = clamp_w_h(w_new, self.w_h_bound);
        let u = (r - clamped) * self.inv_c;
        if (w_new + u).is_finite() {
            state.w_h = clamped;
            u
        } else {
            self.non_finite_tick(state, r, w_new, clamped)
        }
    }

    /// The rare branch of [`Self::process`]: a non-finite `ŵ_h` step is skipped (`ŵ_h` held),
    /// a non-finite command is output as 0.
    #[cold]
    #[inline(never)]
    fn non_finite_tick(
        &self,
        state: &mut HysteresisCompensatorState<F>,
        r: F,
        w_new: F,
        clamped: F,
    ) -> F {
        if w_new.is_finite() {
            state.w_h = clamped;
        }
        let u = (r - state.w_h) * self.inv_c;
        if u.is_finite() {
            u
        } else {
            F::zero()
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    const SET_5UM: (f64, f64, f64) = (2.10e-2, 1.47e-1, 4.29e-3);

    #[test]
    fn table1_sets_are_admissible_and_violations_are_named() {
        for (a, b, g) in [
            (3.26e-2, 1.36e-1, 5.96e-3),
            (1.91e-2, 1.49e-1, 4.05e-3),
            (2.10e-2, 1.47e-1, 4.29e-3),
            (1.59e-2, 1.55e-1, 3.55e-3),
            (3.32e-2, 1.36e-1, 6.15e-3),
        ] {
            check_ch_params(a, b, g).unwrap();
        }
        let e = check_ch_params(0.0, 1.0, 1.0).unwrap_err();
        assert!(e.to_string().contains("alpha > 0"), "{e}");
        let e = check_ch_params(1.0, -1.0, 1.0).unwrap_err();
        assert!(e.to_string().contains("beta > 0"), "{e}");
        let e = check_ch_params(1.0, 1.0, 0.5).unwrap_err();
        assert!(matches!(e, ChParamError::RatioNotAboveBeta { .. }));
        assert!(e.to_string().contains("gamma/alpha = 0.5"), "{e}");
        let e = check_ch_params(1.0, 1.0, 2.5).unwrap_err();
        assert!(matches!(e, ChParamError::RatioAboveTwoBeta { .. }));
        // the boundary γ/α = 2β is admissible (≤)
        check_ch_params(1.0, 1.0, 2.0).unwrap();
        let e = check_ch_params(1.0, f64::NAN, 2.0).unwrap_err();
        assert!(e.to_string().contains("beta"), "{e}");
    }

    /// A refused set keeps the last valid one; the status names the rule.
    #[test]
    fn refused_set_holds_last_valid() {
        let (a, b, g) = SET_5UM;
        let k = ChCoefficients::from_ch(a, b, g).unwrap();
        let mut comp = HysteresisCompensator::new(k);
        let mut st = HysteresisCompensatorState::new(0.0);
        assert_eq!(comp.status(), CompensatorStatus::Initial);
        let s = comp.propose(&mut st, a, b, 3.0 * g);
        assert!(matches!(
            s,
            CompensatorStatus::HoldingLastValid {
                rule: ChParamError::RatioAboveTwoBeta { .. }
            }
        ));
        assert_eq!(comp.coefficients(), k);
        assert_eq!(comp.rejected_count(), 1);
        assert_eq!(
            comp.propose(&mut st, a * 1.01, b, g),
            CompensatorStatus::Accepted
        );
        assert!((comp.coefficients().a() - a * 1.01).abs() < 1e-18);
    }

    /// The ascending stationary branch of eq. (3) under the compensated input: starting at
    /// `ŵ_h = 0` and moving up, ŵ_h decreases monotonically and stays above −b/a.
    #[test]
    fn w_h_stays_in_its_invariant_interval() {
        let (a, b, g) = SET_5UM;
        let k = ChCoefficients::from_ch(a, b, g).unwrap();
        let comp = HysteresisCompensator::new(k);
        let mut st = HysteresisCompensatorState::new(0.0);
        let mut prev = 0.0;
        for i in 1..=100_000 {
            comp.process(&mut st, i as f64 * 1e-3);
            assert!(st.w_h() <= prev && st.w_h() >= -k.w_h_bound());
            prev = st.w_h();
        }
    }

    /// NaN/inf references do not poison the state; the output stays finite and equals the
    /// output for "no motion".
    #[test]
    fn non_finite_reference_is_no_motion() {
        let (a, b, g) = SET_5UM;
        let k = ChCoefficients::from_ch(a, b, g).unwrap();
        let comp = HysteresisCompensator::new(k);
        let mut st = HysteresisCompensatorState::new(0.0);
        let u1 = comp.process(&mut st, 1.0);
        let w = st.w_h();
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let u = comp.process(&mut st, x);
            assert_eq!(u, u1);
            assert_eq!(st.w_h(), w);
        }
        let c32 = HysteresisCompensator::new(
            ChCoefficients::from_ch(a as f32, b as f32, g as f32).unwrap(),
        );
        let mut s32 = HysteresisCompensatorState::new(0.0);
        assert!(c32.process(&mut s32, f32::MAX).is_finite());
        assert!(c32.process(&mut s32, -f32::MAX).is_finite());
    }

    /// The tick against the literal eqs. (14)/(17) (slopes branch by branch, `b/a` and `1/c`
    /// evaluated each tick, the two finiteness checks apart): bit for bit on a walk with jumps,
    /// reversals and non-finite samples.
    #[test]
    fn tick_matches_literal_eq17_bit_for_bit() {
        let (a0, b0, g0) = SET_5UM;
        let k = ChCoefficients::from_ch(a0, b0, g0).unwrap();
        let (a, b, c) = (k.a(), k.b(), k.c());
        let comp = HysteresisCompensator::new(k);
        let mut st = HysteresisCompensatorState::new(0.0);
        let (mut w, mut r_prev) = (0.0_f64, 0.0_f64);
        let mut seed = 0x1234_5678_u64;
        for i in 0..20_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let step = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02;
            let r = match i % 997 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => r_prev + 40.0, // a jump far beyond the hysteresis range
                _ => r_prev + step,
            };
            // literal
            let rr = if r.is_finite() { r } else { r_prev };
            let dr = rr - r_prev;
            let slope = |w: f64| {
                if dr >= 0.0 {
                    let n = -a * w - b;
                    n / (n + c)
                } else {
                    let n = a * w - b;
                    n / (n + c)
                }
            };
            let k1 = slope(w);
            let k2 = slope(w + dr / 2.0 * k1);
            let k3 = slope(w + 3.0 * dr / 4.0 * k2);
            let w_new = w + dr * (2.0 / 9.0 * k1 + 1.0 / 3.0 * k2 + 4.0 / 9.0 * k3);
            if w_new.is_finite() {
                w = w_new.max(-(b / a)).min(b / a);
            }
            r_prev = rr;
            let u = (rr - w) * c.recip();
            let u = if u.is_finite() { u } else { 0.0 };
            assert_eq!(comp.process(&mut st, r).to_bits(), u.to_bits(), "tick {i}");
            assert_eq!(st.w_h().to_bits(), w.to_bits(), "tick {i}");
        }
    }

    /// Deserializing goes through `ChCoefficients::new`: a round trip is exact, a file with
    /// `b > c − b` (γ/α > 2β) is refused with the rule.
    #[cfg(feature = "serde")]
    #[test]
    fn deserialized_coefficients_are_validated() {
        let (a, b, g) = SET_5UM;
        let k = ChCoefficients::from_ch(a, b, g).unwrap();
        let json = serde_json::to_string(&k).unwrap();
        assert_eq!(
            serde_json::from_str::<ChCoefficients<f64>>(&json).unwrap(),
            k
        );
        let e = serde_json::from_str::<ChCoefficients<f64>>(r#"{"a":0.021,"b":0.15,"c":0.2}"#)
            .unwrap_err();
        assert!(e.to_string().contains("2 beta"), "{e}");
    }
}
