//! Output limiter `[min, max]`.

use crate::error::FilterError;
use crate::kernel::Sample;

/// Clamps a signal to `[min, max]` (same unit as the signal, e.g. V of actuator drive).
///
/// Non-finite samples: NaN maps to the value of `[min, max]` closest to 0, `+inf` to `max`,
/// `-inf` to `min`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_array::LimitFields<F>",
        into = "crate::serde_array::LimitFields<F>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + serde::Deserialize<'de>"
        )
    )
)]
pub struct Saturation<F> {
    min: F,
    max: F,
    nan_value: F,
}

impl<F: Sample> Saturation<F> {
    /// A limiter to `[min, max]`; `min == max` is allowed (constant output).
    ///
    /// Errors: [`FilterError::NonFinite`] (`what = "min"` / `"max"`) for NaN/inf limits,
    /// [`FilterError::InvalidRange`] for `min > max`.
    ///
    /// ```
    /// use afc_core::Saturation;
    /// let sat = Saturation::new(-1.0, 2.0).unwrap();
    /// assert_eq!(sat.limits(), (-1.0, 2.0));
    /// assert_eq!(sat.process(&mut (), 5.0), 2.0);
    /// assert!(Saturation::new(1.0, -1.0).is_err());
    /// ```
    pub fn new(min: F, max: F) -> Result<Self, FilterError> {
        if !min.is_finite() {
            return Err(FilterError::NonFinite {
                what: "min",
                index: 0,
            });
        }
        if !max.is_finite() {
            return Err(FilterError::NonFinite {
                what: "max",
                index: 0,
            });
        }
        if min > max {
            return Err(FilterError::InvalidRange {
                min: min.to_f64().unwrap_or(f64::NAN),
                max: max.to_f64().unwrap_or(f64::NAN),
            });
        }
        let nan_value = F::zero().max(min).min(max);
        Ok(Self {
            min,
            max,
            nan_value,
        })
    }

    /// `(min, max)`.
    pub fn limits(&self) -> (F, F) {
        (self.min, self.max)
    }

    /// The tick: `x` clamped to `[min, max]` (NaN → the limit-clamped 0). A limiter has no
    /// state: `S = ()`, the shape of every other block's tick.
    ///
    /// ```
    /// use afc_core::Saturation;
    /// let sat = Saturation::new(0.5_f32, 2.0).unwrap();
    /// assert_eq!(sat.process(&mut (), 1.0), 1.0);
    /// assert_eq!(sat.process(&mut (), -3.0), 0.5);
    /// assert_eq!(sat.process(&mut (), f32::NAN), 0.5);
    /// assert_eq!(sat.process(&mut (), f32::INFINITY), 2.0);
    /// ```
    #[inline]
    pub fn process(&self, _state: &mut (), x: F) -> F {
        self.apply_flagged(x).0
    }

    /// `(process(x), saturated)` where `saturated` is `true` iff the output differs from `x`
    /// (`x` outside `[min, max]`, or NaN).
    ///
    /// ```
    /// use afc_core::Saturation;
    /// let sat = Saturation::new(-1.0, 1.0).unwrap();
    /// assert_eq!(sat.apply_flagged(0.3), (0.3, false));
    /// assert_eq!(sat.apply_flagged(-7.0), (-1.0, true));
    /// ```
    #[inline]
    pub fn apply_flagged(&self, x: F) -> (F, bool) {
        let y = if x.is_nan() {
            self.nan_value
        } else if x < self.min {
            self.min
        } else if x > self.max {
            self.max
        } else {
            x
        };
        (y, y != x)
    }

    /// `[−F::MAX, F::MAX]`: no limit for any finite value (a block's "no limit", tested
    /// without a branch on an `Option`).
    pub(crate) fn unlimited() -> Self {
        Self {
            min: -F::max_value(),
            max: F::max_value(),
            nan_value: F::zero(),
        }
    }

    /// `true` for [`unlimited`](Self::unlimited).
    pub(crate) fn is_unlimited(&self) -> bool {
        self.min == -F::max_value() && self.max == F::max_value()
    }

    /// `min ≤ x ≤ max` (`false` for NaN): `process(x) == x` exactly then.
    #[inline(always)]
    pub(crate) fn contains(&self, x: F) -> bool {
        x >= self.min && x <= self.max
    }

    /// `true` if `process(x)` would change `x` (outside `[min, max]`, or NaN).
    #[inline]
    pub fn is_saturated(&self, x: F) -> bool {
        self.apply_flagged(x).1
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn saturation_clamps_and_flags() {
        let sat = Saturation::new(-2.0, 3.0).unwrap();
        assert_eq!(sat.apply_flagged(-2.0), (-2.0, false));
        assert_eq!(sat.apply_flagged(3.0), (3.0, false));
        assert_eq!(sat.apply_flagged(3.5), (3.0, true));
        assert_eq!(sat.apply_flagged(-1e300), (-2.0, true));
        assert!(!sat.is_saturated(0.0));
    }

    #[test]
    fn saturation_nan_maps_to_value_closest_to_zero_and_inf_to_limits() {
        for (lo, hi, nan_out) in [(-2.0, 3.0, 0.0), (0.5, 3.0, 0.5), (-4.0, -1.0, -1.0)] {
            let sat = Saturation::new(lo, hi).unwrap();
            assert_eq!(sat.apply_flagged(f64::NAN), (nan_out, true));
            assert_eq!(sat.process(&mut (), f64::INFINITY), hi);
            assert_eq!(sat.process(&mut (), f64::NEG_INFINITY), lo);
        }
        let sat32 = Saturation::new(-1.0_f32, 1.0).unwrap();
        assert_eq!(sat32.process(&mut (), f32::NAN), 0.0);
        assert_eq!(sat32.process(&mut (), 1e38), 1.0);
    }

    #[test]
    fn saturation_rejects_non_finite_limits_and_inverted_range() {
        assert_eq!(
            Saturation::new(f64::NAN, 1.0),
            Err(FilterError::NonFinite {
                what: "min",
                index: 0
            })
        );
        assert_eq!(
            Saturation::new(0.0, f64::INFINITY),
            Err(FilterError::NonFinite {
                what: "max",
                index: 0
            })
        );
        assert_eq!(
            Saturation::new(1.0_f32, 0.5),
            Err(FilterError::InvalidRange { min: 1.0, max: 0.5 })
        );
        assert!(Saturation::new(1.0, 1.0).is_ok());
    }
}
