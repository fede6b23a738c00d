//! Construction-time errors of the run-time blocks.

use core::fmt;

/// Why a filter could not be constructed. Returned by every constructor in this crate.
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
        }
    }
}
