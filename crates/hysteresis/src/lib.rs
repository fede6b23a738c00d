#![no_std]
#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod adaptive;
pub mod closed_form;
pub mod filters;
pub mod model;
pub mod rls;

pub use adaptive::{
    AdaptiveCompensator, AdaptiveError, AdaptiveState, Identifier, IdentifierState,
    DEFAULT_PROPOSE_EVERY,
};
pub use afc_core::hysteresis_compensator::{check_ch_params, ChCoefficients, ChParamError};
pub use closed_form::{extremal_gain, linear_ff_max_error, stationary_peak, StationaryLoop};
pub use filters::{Filtered, FilteredRegressor, FilteredRegressorState, FirstOrderLowpass};
pub use model::{fit_gain, ChParams, ChPlant, ChReformulatedPlant, TableISet, TABLE_I};
pub use rls::{GainEstimator, Rls, RlsConfig, RlsError, RlsState};

/// Bogacki–Shampine RK3 step of `dy/ds = f(y, s)` over `ds` from `(y, s0)`: stages at `ds/2`
/// and `3ds/4`, weights 2/9, 1/3, 4/9 (the third-order solution of the embedded 3(2) pair).
#[inline(always)]
pub(crate) fn rk3<F: num_traits::Float>(y: F, s0: F, ds: F, f: impl Fn(F, F) -> F) -> F {
    let one = F::one();
    let two = one + one;
    let three = two + one;
    let four = two + two;
    let nine = three * three;
    let k1 = f(y, s0);
    let k2 = f(y + ds / two * k1, s0 + ds / two);
    let k3 = f(y + three * ds / four * k2, s0 + three * ds / four);
    y + ds * (two / nine * k1 + k2 / three + four / nine * k3)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests;
