//! Construction-time errors of the run-time blocks.
//!
//! Constructors validate everything once, so the per-sample `process` functions never fail.
//! The same type reports why a design function (e.g. `diso_plant::iir`) could not realize a
//! filter.

use core::fmt;

/// Why a filter could not be constructed. Returned by every constructor in this crate.
///
/// Values are reported as `f64` whatever the block's float type. Like every error type of
/// the run-time crates it implements `core::error::Error`, so `?` takes it into a
/// `Box<dyn Error>`:
///
/// ```
/// use afc_core::Biquad;
/// fn notch() -> Result<Biquad<f32>, Box<dyn std::error::Error>> {
///     Ok(Biquad::new([1.0, 0.0, 0.0], [0.0, 0.5, 0.0])?) // a0 = 0
/// }
/// let e = notch().unwrap_err();
/// assert!(e.to_string().contains("a0"), "{e}");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum FilterError {
    /// A coefficient is NaN or infinite. `what` names the coefficient, `index` its position.
    NonFinite {
        /// name of the coefficient group, e.g. `"b"`, `"a"`, `"taps"`
        what: &'static str,
        /// position in the group
        index: usize,
    },
    /// The leading denominator coefficient `a0` is zero, so `H(z)` is not causal/defined.
    ZeroLeadingDenominator,
    /// The numerator polynomial has no coefficients (`num = []`).
    EmptyNumerator,
    /// The denominator polynomial has no coefficients (`den = []`).
    EmptyDenominator,
    /// The filter order (highest power of `z^-1` with a nonzero coefficient) exceeds the
    /// block's compile-time capacity `N`.
    OrderTooHigh {
        /// order of the requested filter
        order: usize,
        /// capacity `N` of the block
        capacity: usize,
    },
    /// A range `[min, max]` with `min > max`.
    InvalidRange {
        /// requested lower limit
        min: f64,
        /// requested upper limit
        max: f64,
    },
    /// A pole of section `section` has magnitude `magnitude`, at or beyond the allowed limit.
    UnstablePole {
        /// index of the second-order section holding the pole
        section: usize,
        /// largest pole magnitude `|z|` of that section
        magnitude: f64,
    },
    /// A designed coefficient (finite in `f64`) overflows the block's float type, e.g. `f32`.
    NotRepresentable {
        /// the `f64` value that does not fit
        value: f64,
    },
    /// The polynomial root finder did not reach the required backward accuracy.
    RootsNotConverged {
        /// degree of the polynomial whose roots were sought
        degree: usize,
    },
    /// More sections were given than the block's compile-time capacity `N` holds.
    TooManySections {
        /// number of sections given
        sections: usize,
        /// capacity `N` of the block
        capacity: usize,
    },
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, index } => {
                write!(f, "coefficient {what}[{index}] is not finite (NaN or ±inf)")
            }
            Self::ZeroLeadingDenominator => {
                write!(f, "leading denominator coefficient a0 is zero")
            }
            Self::EmptyNumerator => write!(f, "numerator polynomial is empty"),
            Self::EmptyDenominator => write!(f, "denominator polynomial is empty"),
            Self::OrderTooHigh { order, capacity } => {
                write!(
                    f,
                    "filter order {order} exceeds the capacity N = {capacity}"
                )
            }
            Self::InvalidRange { min, max } => {
                write!(f, "range [{min}, {max}] is invalid: min must be <= max")
            }
            Self::UnstablePole { section, magnitude } => write!(
                f,
                "section {section} has a pole of magnitude {magnitude}, at or beyond the limit"
            ),
            Self::NotRepresentable { value } => write!(
                f,
                "coefficient {value} is not representable (finite) in the target float type"
            ),
            Self::RootsNotConverged { degree } => write!(
                f,
                "root finding of a degree-{degree} polynomial did not converge"
            ),
            Self::TooManySections { sections, capacity } => {
                write!(f, "{sections} sections exceed the capacity N = {capacity}")
            }
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for FilterError {}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn display_names_the_value_and_the_rule() {
        let e = FilterError::OrderTooHigh {
            order: 7,
            capacity: 4,
        };
        assert_eq!(e.to_string(), "filter order 7 exceeds the capacity N = 4");
        let e = FilterError::InvalidRange { min: 2.0, max: 1.0 };
        assert_eq!(e.to_string(), "range [2, 1] is invalid: min must be <= max");
        let e = FilterError::NonFinite {
            what: "taps",
            index: 3,
        };
        assert!(e.to_string().contains("taps[3]"));
    }
}
