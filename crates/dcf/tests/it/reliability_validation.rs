//! Item 1 of the reliability issue, `dcf` rows of the construction-time validation table
//! (`docs/validation.md`): one test per row, named after the row.
#![allow(clippy::unwrap_used)]

use dcf::design::{
    Dcf, DcfError, DisoPlant, TwoDofDesign, PAPER_BETA, PAPER_ETA, PAPER_F1, PAPER_F2, PAPER_GAMMA,
    PAPER_L,
};
use dcf::{DsaController, RuntimeError};
use nalgebra::DMatrix;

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

fn design(eta: f64, beta: f64, gamma: f64) -> Result<TwoDofDesign, DcfError> {
    TwoDofDesign::new(
        DisoPlant::paper(),
        PAPER_F1,
        PAPER_F2,
        PAPER_L,
        eta,
        beta,
        gamma,
    )
}

#[test]
fn two_dof_design_new_rejects_eta_not_positive() {
    rejects!(
        design(0.0, PAPER_BETA, PAPER_GAMMA),
        DcfError::InvalidParameter {
            what: "eta > 0",
            ..
        },
        ["eta > 0"]
    );
}

#[test]
fn two_dof_design_new_rejects_beta_outside_0_1() {
    rejects!(
        design(PAPER_ETA, 1.5, PAPER_GAMMA),
        DcfError::InvalidParameter { .. },
        ["1.5", "beta in [0, 1]"]
    );
}

#[test]
fn two_dof_design_with_gamma_rejects_gamma_outside_0_1() {
    let d = TwoDofDesign::paper().unwrap();
    rejects!(
        d.with_gamma(-0.1),
        DcfError::InvalidParameter { .. },
        ["-0.1", "gamma in [0, 1]"]
    );
}

#[test]
fn dcf_new_rejects_state_feedback_that_does_not_stabilize() {
    let g = DisoPlant::paper().state_space().unwrap();
    let d = TwoDofDesign::paper().unwrap();
    rejects!(
        Dcf::new(&g, &DMatrix::zeros(2, 4), d.l()),
        DcfError::StateFeedbackNotHurwitz { .. },
        ["A - BF"]
    );
}

#[test]
fn dcf_new_rejects_observer_gain_that_does_not_stabilize() {
    let g = DisoPlant::paper().state_space().unwrap();
    let d = TwoDofDesign::paper().unwrap();
    rejects!(
        Dcf::new(&g, d.f(), &(-d.l())),
        DcfError::ObserverNotHurwitz { .. },
        ["A - LC"]
    );
}

#[test]
fn dcf_new_rejects_mismatched_dimensions() {
    let g = DisoPlant::paper().state_space().unwrap();
    let d = TwoDofDesign::paper().unwrap();
    rejects!(
        Dcf::new(&g, &DMatrix::zeros(2, 3), d.l()),
        DcfError::DimensionMismatch { what: "F", .. },
        ["F", "(2, 4)", "(2, 3)"]
    );
}

#[test]
fn disoplant_with_payload_rejects_non_positive_mass() {
    rejects!(
        DisoPlant::paper().with_payload(0.0, 1.0),
        DcfError::InvalidParameter { .. },
        ["m0 > 0"]
    );
}

fn raw() -> dcf::RawCoefficients {
    TwoDofDesign::paper()
        .unwrap()
        .runtime_coefficients(2e-4)
        .unwrap()
}

#[test]
fn dsa_controller_new_rejects_non_finite_coefficient() {
    let mut r = raw();
    r.phi[3][5] = f64::NAN;
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::NonFinite {
            what: "phi",
            row: 3,
            col: 5
        },
        ["phi[3][5]", "not finite"]
    );
}

#[test]
fn dsa_controller_new_rejects_non_positive_input_limit() {
    let mut r = raw();
    r.u_max[1] = 0.0;
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::InvalidParameter { .. },
        ["0 violates u_max > 0"]
    );
}

#[test]
fn dsa_controller_new_rejects_applied_input_feedthrough_not_contracting() {
    let mut r = raw();
    r.e[0][2] = 1.0;
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::AlgebraicLoop { .. },
        ["must be < 1"]
    );
}

#[test]
fn dsa_controller_new_rejects_leave_below_enter_threshold() {
    rejects!(
        DsaController::<f64>::new(&raw(), 15.0, 10.0),
        RuntimeError::InvalidParameter { .. },
        ["10 violates leave threshold >= enter threshold"]
    );
}

#[test]
fn dsa_controller_new_rejects_non_positive_enter_threshold() {
    rejects!(
        DsaController::<f64>::new(&raw(), -1.0, 10.0),
        RuntimeError::InvalidParameter { .. },
        ["-1 violates enter threshold > 0"]
    );
}

#[test]
fn dsa_controller_new_rejects_coefficient_outside_block_structure() {
    let mut r = raw();
    r.phi[1][7] = 1e-3; // the observer driven by ζ
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::OutsideStructure {
            what: "phi",
            row: 1,
            col: 7,
            ..
        },
        ["phi[1][7] = 0.001", "must be 0", "block structure"]
    );
    let mut r = raw();
    r.gamma[0][0] = 0.1; // the reference driving the observer
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::OutsideStructure {
            what: "gamma",
            row: 0,
            col: 0,
            ..
        },
        ["gamma[0][0]"]
    );
}

#[test]
fn dsa_controller_new_rejects_unstable_phi_block() {
    // the LM model's block [[1, 1.9e-4], [-7, 0.94]] with Φ[4][4] = 1.2: det ≈ 1.13 > 1
    let mut r = raw();
    r.phi[4][4] = 1.2;
    rejects!(
        DsaController::<f64>::new(&r, 15.0, 20.0),
        RuntimeError::Unstable { block: "LM model" },
        ["LM model", "|z| >= 1"]
    );
    // the observer block scaled by 1.5: its eigenvalues (|z| ≈ 0.76, 0.79) move outside
    let mut r = raw();
    for row in r.phi.iter_mut().take(4) {
        for v in row.iter_mut().take(4) {
            *v *= 1.5;
        }
    }
    rejects!(
        DsaController::<f32>::new(&r, 15.0, 20.0),
        RuntimeError::Unstable { block: "observer" },
        ["observer"]
    );
}
