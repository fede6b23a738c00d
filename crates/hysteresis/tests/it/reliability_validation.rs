//! Item 1 of the reliability issue, `hysteresis` rows of the construction-time validation table
//! (`docs/validation.md`): one test per row, named after the row.

use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use afc_core::FilterError;
use hysteresis::{
    AdaptiveCompensator, AdaptiveError, ChParamError, ChParams, FilteredRegressor,
    FirstOrderLowpass, GainEstimator, Identifier, Rls, RlsConfig, RlsError,
};

macro_rules! rejects {
    ($call:expr, $pat:pat, [$($s:expr),* $(,)?]) => {{
        let e = match $call {
            Ok(_) => panic!("accepted: {}", stringify!($call)),
            Err(e) => e,
        };
        assert!(matches!(e, $pat), "{e:?}");
        let msg = e.to_string();
        $( assert!(msg.contains($s), "{msg:?} lacks {:?}", $s); )*
        println!("{msg}");
    }};
}

const CFG: RlsConfig<f64> = RlsConfig {
    lambda: 0.1,
    r0: 1.0,
    dt: 2e-5,
};

#[test]
fn ch_params_new_rejects_thermodynamic_constraint_violation() {
    rejects!(
        ChParams::new(2.1e-2, 0.147, 0.5 * 2.1e-2 * 0.147),
        ChParamError::RatioNotAboveBeta { .. },
        ["gamma/alpha", "> beta = 0.147"]
    );
}

#[test]
fn first_order_lowpass_new_rejects_cutoff_at_or_above_nyquist() {
    // Display reads "range [fc, fs/2] is invalid: min must be <= max" (the variant is shared
    // with `Saturation`; see docs/validation.md)
    rejects!(
        FirstOrderLowpass::new(30_000.0, 2e-5),
        FilterError::InvalidRange { .. },
        ["30000", "24999.99"]
    );
}

#[test]
fn first_order_lowpass_new_rejects_non_positive_step() {
    rejects!(
        FirstOrderLowpass::new(2500.0, 0.0),
        FilterError::InvalidRange { .. },
        ["2500"]
    );
}

#[test]
fn filtered_regressor_new_rejects_cutoff_at_or_above_nyquist() {
    rejects!(
        FilteredRegressor::new(25_000.0, 2e-5),
        FilterError::InvalidRange { .. },
        ["25000"]
    );
}

#[test]
fn first_order_lowpass_from_coefficients_rejects_non_finite() {
    rejects!(
        FirstOrderLowpass::from_coefficients(f64::NAN, -0.7),
        FilterError::NonFinite { what: "g", .. },
        ["g[0]", "not finite"]
    );
}

#[test]
fn first_order_lowpass_from_coefficients_rejects_pole_on_or_outside_unit_circle() {
    rejects!(
        FirstOrderLowpass::from_coefficients(0.5, -1.0),
        FilterError::UnstablePole { .. },
        ["1"]
    );
}

#[test]
fn filtered_regressor_from_lowpass_rejects_non_positive_step() {
    let lp = FirstOrderLowpass::new(2500.0, 2e-5).unwrap();
    rejects!(
        FilteredRegressor::from_lowpass(lp, -2e-5),
        FilterError::InvalidRange { .. },
        ["[0, -24999.99"]
    );
    rejects!(
        FilteredRegressor::from_lowpass(lp, 0.0),
        FilterError::InvalidRange { .. },
        ["[0, inf"]
    );
}

#[test]
fn adaptive_compensator_new_rejects_propose_every_zero() {
    let theta0 = [1e-2, 1e-1, 1.5e-3];
    let comp = HysteresisCompensator::new(
        ChCoefficients::from_ch(theta0[0], theta0[1], theta0[2]).unwrap(),
    );
    let id = Identifier::new(
        FilteredRegressor::new(2500.0, 2e-5).unwrap(),
        Rls::new(theta0, [1e-4; 3], CFG).unwrap(),
    );
    rejects!(
        AdaptiveCompensator::new(comp, id, 0),
        AdaptiveError::ProposeEveryZero,
        ["propose_every = 0", "propose_every >= 1"]
    );
}

#[test]
fn rls_new_rejects_lambda_not_positive() {
    rejects!(
        Rls::new([0.0; 2], [1.0; 2], RlsConfig { lambda: 0.0, ..CFG }),
        RlsError::LambdaNotPositive { .. },
        ["lambda = 0", "lambda > 0"]
    );
}

#[test]
fn rls_new_rejects_non_finite_setting() {
    rejects!(
        Rls::new(
            [0.0; 2],
            [1.0; 2],
            RlsConfig {
                dt: f64::NAN,
                ..CFG
            }
        ),
        RlsError::NonFinite { what: "dt" },
        ["dt", "not finite"]
    );
    rejects!(
        Rls::new([f64::INFINITY, 0.0], [1.0; 2], CFG),
        RlsError::NonFinite { what: "theta0" },
        ["theta0"]
    );
}

#[test]
fn rls_new_rejects_non_positive_step() {
    rejects!(
        Rls::new([0.0; 2], [1.0; 2], RlsConfig { dt: -2e-5, ..CFG }),
        RlsError::StepNotPositive { .. },
        ["-0.00002", "dt > 0"]
    );
}

#[test]
fn rls_new_rejects_covariance_not_positive_definite() {
    rejects!(
        Rls::new([0.0; 2], [1.0, -1.0], CFG),
        RlsError::CovarianceNotPositive { index: 1, .. },
        ["P(0)[1][1] = -1", "positive definite"]
    );
}

#[test]
fn rls_new_rejects_covariance_above_bound() {
    rejects!(
        Rls::new([0.0; 2], [1.0, 1.0], RlsConfig { r0: 1.0, ..CFG }),
        RlsError::CovarianceAboveBound { .. },
        ["R0 = 1"]
    );
}

#[test]
fn gain_estimator_new_rejects_lambda_not_positive() {
    rejects!(
        GainEstimator::new(
            0.1,
            1e-3,
            RlsConfig {
                lambda: -0.5,
                ..CFG
            }
        ),
        RlsError::LambdaNotPositive { .. },
        ["-0.5"]
    );
}
