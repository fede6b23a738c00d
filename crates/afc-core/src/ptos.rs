//! Proximate time-optimal servo (PTOS) for a double-integrator actuator, eqs. (38)–(41) of the
//! DCF paper (Zheng, Su, Fu, IEEE/ASME Trans. Mechatronics 2010; PTOS after Franklin, Powell,
//! Emami-Naeini).
//!
//! Plant: `ÿ₁ = k₁ u` (eq. (17) of the DCF paper, `G₁ = k₁/s²`), `|u| ≤ ū`. Law:
//!
//! ```text
//! u = sat_ū[ h₂ (f(e) − v) ]                                              (38)
//! f(e) = (h₁/h₂) e                              for |e| ≤ y_l             (39)
//!      = sgn(e) (√(2 ū k₁ α |e|) − ū/h₂)        for |e| > y_l
//! e = r − y                                                                (40)
//! α = 2 h₁ / (k₁ h₂²),   y_l = ū / h₁                                      (41)
//! ```
//!
//! Units (those of the DCF paper): `e`, `y_l` in µm, `v` in µm/s, `u`, `ū` in V,
//! `k₁` in µm/(s²·V), `h₁` in V/µm, `h₂` in V/(µm/s); `α` is dimensionless.
//!
//! **Reading of eq. (38).** The paper prints `h₂ (f(e₁) − y)`; the `y` there is the actuator
//! *velocity* `v` (an estimate, e.g. from an observer), not the position: `f(e)` is a target
//! velocity and the PTOS drives the velocity onto it. With `[h₁ h₂]` equal to a state-feedback
//! gain, the linear region `|e| ≤ y_l` is exactly that state feedback `u = h₁ e − h₂ v`.
//!
//! **Continuity.** Eq. (41) makes `f` and `f′` continuous at `|e| = y_l` (both branches give
//! `f = ū/h₂` and `f′ = h₁/h₂` there), so `u` is continuous in `(e, v)`; a test checks it.
//!
//! **Non-finite inputs.** The block has no state. A NaN/±inf `e` or `v` gives `u = 0` (no
//! drive), the crate's "admissible value closest to 0".

use crate::kernel::Sample;
use core::fmt;

/// Why a [`Ptos`] could not be built. Values are reported as `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum PtosError {
    /// A parameter is NaN, infinite, zero or negative; every PTOS parameter must be finite
    /// and `> 0`. `what` is `"h1"`, `"h2"`, `"k1"` or `"u_max"`.
    NotPositive {
        /// which parameter
        what: &'static str,
        /// its value
        value: f64,
    },
    /// A derived constant (`α`, `y_l`, `ū/h₂`) overflows the block's float type.
    NotRepresentable {
        /// which constant
        what: &'static str,
    },
}

impl fmt::Display for PtosError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositive { what, value } => write!(
                f,
                "PTOS parameter {what} = {value} is invalid: it must be finite and > 0"
            ),
            Self::NotRepresentable { what } => write!(
                f,
                "PTOS constant {what} is not finite in the target float type"
            ),
        }
    }
}

impl core::error::Error for PtosError {}

/// Acceleration discount factor `α = 2 h₁/(k₁ h₂²)` of eq. (41) (dimensionless) for the gains
/// `h₁` (V/µm), `h₂` (V/(µm/s)) and the actuator gain `k₁` (µm/(s²·V)). A design figure: the
/// tick reads only the braking constant `2 ū k₁ α` that [`Ptos::new`] derives from it.
///
/// ```
/// // DCF paper, Section III-C: [h1 h2] = [0.0024, 2.2e-5], k1 = 1.5e7
/// let a = afc_core::ptos::alpha(0.0024_f64, 2.2e-5, 1.5e7);
/// assert!((a - 0.661).abs() < 5e-4); // printed 0.661
/// ```
pub fn alpha<F: Sample>(h1: F, h2: F, k1: F) -> F {
    (F::one() + F::one()) * h1 / (k1 * h2 * h2)
}

/// The PTOS law of eqs. (38)–(41) (see the module docs for units and the reading of eq. (38)).
/// It holds exactly what the tick reads: the slope `h₁/h₂`, `h₂`, `ū`, `y_l`, the braking
/// constant `2 ū k₁ α` and the offset `ū/h₂`; `α` itself is [`alpha`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ptos<F> {
    /// `h₁/h₂`, 1/s: the linear region's target velocity per µm of error.
    slope: F,
    /// `h₂`, V/(µm/s).
    h2: F,
    /// `ū`, V.
    u_max: F,
    /// `y_l = ū/h₁`, µm.
    y_l: F,
    /// `2 ū k₁ α`, µm/s² (so that `√(c |e|)` is a velocity in µm/s).
    c: F,
    /// `ū / h₂`, µm/s.
    v_offset: F,
}

impl<F: Sample> Ptos<F> {
    /// Builds the law from the linear-region gains `h₁` (V/µm), `h₂` (V/(µm/s)), the actuator
    /// gain `k₁` (µm/(s²·V)) and the input limit `ū` (V); `α` and `y_l` follow from eq. (41).
    /// Cheap (four divisions), so firmware can call it at start-up.
    ///
    /// Errors: [`PtosError::NotPositive`] if any parameter is not finite and `> 0`,
    /// [`PtosError::NotRepresentable`] if a derived constant overflows `F`.
    ///
    /// ```
    /// use afc_core::ptos::Ptos;
    /// // DCF paper, Section III-C: [h1 h2] = [0.0024, 2.2e-5], k1 = 1.5e7, ū = 1 V
    /// let p = Ptos::<f64>::new(0.0024, 2.2e-5, 1.5e7, 1.0)?;
    /// assert!((p.linear_region() - 416.67).abs() < 0.01); // printed 416 µm
    /// assert_eq!(p.process(&mut (), (2000.0, 0.0)), 1.0);             // far from target: saturated
    /// # Ok::<(), afc_core::ptos::PtosError>(())
    /// ```
    pub fn new(h1: F, h2: F, k1: F, u_max: F) -> Result<Self, PtosError> {
        for (what, v) in [("h1", h1), ("h2", h2), ("k1", k1), ("u_max", u_max)] {
            if !(v.is_finite() && v > F::zero()) {
                return Err(PtosError::NotPositive {
                    what,
                    value: v.to_f64().unwrap_or(f64::NAN),
                });
            }
        }
        let two = F::one() + F::one();
        let a = alpha(h1, h2, k1);
        let y_l = u_max / h1;
        let c = two * u_max * k1 * a;
        let v_offset = u_max / h2;
        let slope = h1 / h2;
        for (what, v) in [
            ("alpha", a),
            ("y_l", y_l),
            ("2 u k1 alpha", c),
            ("u/h2", v_offset),
            ("h1/h2", slope),
        ] {
            if !v.is_finite() {
                return Err(PtosError::NotRepresentable { what });
            }
        }
        Ok(Self {
            slope,
            h2,
            u_max,
            y_l,
            c,
            v_offset,
        })
    }

    /// Size of the linear region `y_l = ū/h₁` of eq. (41), µm.
    pub fn linear_region(&self) -> F {
        self.y_l
    }

    /// Target velocity `f(e)` of eq. (39), µm/s, for the error `e` (µm). Non-finite `e` → 0.
    ///
    /// ```
    /// use afc_core::ptos::Ptos;
    /// let p = Ptos::<f64>::new(0.0024, 2.2e-5, 1.5e7, 1.0)?;
    /// // linear region: (h1/h2) e
    /// assert!((p.target_velocity(10.0) - 0.0024 / 2.2e-5 * 10.0).abs() < 1e-9);
    /// assert_eq!(p.target_velocity(-3.0), -p.target_velocity(3.0));
    /// # Ok::<(), afc_core::ptos::PtosError>(())
    /// ```
    pub fn target_velocity(&self, e: F) -> F {
        if !e.is_finite() {
            return F::zero();
        }
        let mag = e.abs();
        let f = if mag <= self.y_l {
            self.slope * mag
        } else {
            // `c·|e|` overflows for huge finite `e`: then √c·√|e| (finite) instead
            let v = (self.c * mag).sqrt();
            let v = if v.is_finite() {
                v
            } else {
                self.c.sqrt() * mag.sqrt()
            };
            v - self.v_offset
        };
        if e < F::zero() {
            -f
        } else {
            f
        }
    }

    /// `u = sat_ū[h₂ (f(e) − v)]`, eq. (38), V, for the error `e` (µm) and the actuator
    /// velocity (estimate) `v` (µm/s). Non-finite `e` or `v` → 0.
    ///
    /// ```
    /// use afc_core::ptos::Ptos;
    /// let p = Ptos::new(0.0024_f32, 2.2e-5, 1.5e7, 1.0)?;
    /// assert!((p.process(&mut (), (10.0, 100.0)) - (0.0024 * 10.0 - 2.2e-5 * 100.0)).abs() < 1e-6);
    /// assert_eq!(p.process(&mut (), (f32::NAN, 0.0)), 0.0);
    /// # Ok::<(), afc_core::ptos::PtosError>(())
    /// ```
    pub fn process(&self, _state: &mut (), (e, v): (F, F)) -> F {
        self.output_with_feedthrough(e, v, F::zero())
    }

    /// Eq. (38) when the velocity estimate itself depends on this tick's command:
    /// `v = v₀ + g u` (`g ≥ 0`, µm/s per V), as for an observer discretized by Tustin, whose
    /// current estimate contains `T/2` of the current input. Solves `u = sat(h₂(f(e) − v₀ − g u))`
    /// exactly: the right side is non-increasing in `u`, so the unique solution is
    /// `u = sat(h₂ (f(e) − v₀) / (1 + h₂ g))`. A negative or non-finite `g` is treated as 0.
    /// Non-finite `e` or `v₀` → 0.
    ///
    /// ```
    /// use afc_core::ptos::Ptos;
    /// let p = Ptos::<f64>::new(0.0024, 2.2e-5, 1.5e7, 1.0)?;
    /// let (e, v0, g) = (10.0, 50.0, 1500.0);
    /// let u = p.output_with_feedthrough(e, v0, g);
    /// assert!((u - p.process(&mut (), (e, v0 + g * u))).abs() < 1e-12); // consistent with v = v0 + g u
    /// # Ok::<(), afc_core::ptos::PtosError>(())
    /// ```
    pub fn output_with_feedthrough(&self, e: F, v0: F, g: F) -> F {
        if !(e.is_finite() && v0.is_finite()) {
            return F::zero();
        }
        let g = if g.is_finite() && g > F::zero() {
            g
        } else {
            F::zero()
        };
        let u = self.h2 * (self.target_velocity(e) - v0) / (F::one() + self.h2 * g);
        if u.is_nan() {
            F::zero()
        } else {
            u.max(-self.u_max).min(self.u_max)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    fn paper() -> Ptos<f64> {
        Ptos::new(0.0024, 2.2e-5, 1.5e7, 1.0).unwrap()
    }

    /// Eq. (41) with the printed gains: α = 0.661 (printed to 3 digits, so ±5e-4) and
    /// y_l = 1/0.0024 = 416.7 µm (printed "416", truncated).
    #[test]
    fn eq41_alpha_and_linear_region_match_paper() {
        let p = paper();
        let a: f64 = alpha(0.0024, 2.2e-5, 1.5e7);
        assert!((a - 0.661).abs() < 5e-4, "{a}");
        assert!((p.linear_region() - 416.0).abs() < 1.0);
    }

    /// f and f′ are continuous at ±y_l: the jump across y_l ± 1e-6 µm is below the slope
    /// h1/h2 times 2e-6 µm plus rounding, and the one-sided slopes agree to 1e-4 relative
    /// (finite differences over 1e-3 µm; the curvature of the square root there is
    /// f″ = −f′/(2 y_l), which moves the slope by 1e-6 relative over 1e-3 µm).
    #[test]
    fn eq41_makes_f_and_its_slope_continuous_at_y_l() {
        let p = paper();
        let yl = p.linear_region();
        let slope = 0.0024 / 2.2e-5;
        for s in [1.0, -1.0] {
            let below = p.target_velocity(s * (yl - 1e-6));
            let above = p.target_velocity(s * (yl + 1e-6));
            assert!((above - below).abs() < slope * 2e-6 * 1.01 + 1e-9);
            let h = 1e-3;
            let d_in = s * (p.target_velocity(s * yl) - p.target_velocity(s * (yl - h))) / h;
            let d_out = s * (p.target_velocity(s * (yl + h)) - p.target_velocity(s * yl)) / h;
            assert!((d_in / slope - 1.0).abs() < 1e-4 && (d_out / slope - 1.0).abs() < 1e-4);
        }
    }

    /// Inside the linear region the law is the state feedback u = h1 e − h2 v exactly.
    #[test]
    fn linear_region_is_state_feedback() {
        let p = paper();
        for (e, v) in [(10.0, 0.0), (-200.0, 3000.0), (400.0, 40_000.0)] {
            let lin: f64 = 0.0024 * e - 2.2e-5 * v;
            assert!((p.process(&mut (), (e, v)) - lin.clamp(-1.0, 1.0)).abs() < 1e-12);
        }
    }

    /// Outside: the target velocity is the braking curve √(2 ū k1 α |e|) − ū/h2, and the
    /// output saturates at ±ū.
    #[test]
    fn far_region_saturates_and_follows_braking_curve() {
        let p = paper();
        let e: f64 = 1000.0;
        let f = (2.0 * 1.5e7 * alpha(0.0024, 2.2e-5, 1.5e7) * e).sqrt() - 1.0 / 2.2e-5;
        assert!((p.target_velocity(e) - f).abs() < 1e-9 * f);
        assert_eq!(p.process(&mut (), (e, 0.0)), 1.0);
        assert_eq!(p.process(&mut (), (-e, 0.0)), -1.0);
        assert_eq!(p.process(&mut (), (e, 1e7)), -1.0);
    }

    /// The block keeps the six constants its tick reads (slope, h2, ū, y_l, braking constant,
    /// offset) and none of the design parameters (h1, k1, α).
    #[test]
    fn holds_only_the_tick_constants() {
        assert_eq!(core::mem::size_of::<Ptos<f32>>(), 6 * 4);
        let p = paper();
        assert_eq!(p.linear_region(), 1.0 / 0.0024);
    }

    #[test]
    fn non_finite_inputs_give_zero() {
        let p = paper();
        assert_eq!(p.process(&mut (), (f64::NAN, 0.0)), 0.0);
        assert_eq!(p.process(&mut (), (1.0, f64::INFINITY)), 0.0);
        assert_eq!(p.target_velocity(f64::NEG_INFINITY), 0.0);
        assert_eq!(
            p.output_with_feedthrough(1.0, 0.0, f64::NAN),
            p.process(&mut (), (1.0, 0.0))
        );
    }

    #[test]
    fn rejects_non_positive_parameters_naming_them() {
        let e = Ptos::new(0.0024, -1.0, 1.5e7, 1.0).unwrap_err();
        assert_eq!(
            e,
            PtosError::NotPositive {
                what: "h2",
                value: -1.0
            }
        );
        assert!(e.to_string().contains("h2 = -1"));
        assert!(Ptos::new(f64::NAN, 1.0, 1.0, 1.0).is_err());
        assert!(Ptos::new(1.0, 1.0, 1.0, 0.0).is_err());
    }
}
