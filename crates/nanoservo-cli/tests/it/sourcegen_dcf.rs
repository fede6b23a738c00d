//! The dcf crate's paper constants (`dcf::design::PAPER_*`, `SHOCK_*`, `DisoPlant::paper()`)
//! are generated from `scenarios/dcf.toml` (`papers::sourcegen::dcf`): the checked-in
//! `crates/dcf/src/paper_data.rs` must be what the generator writes now.
//! `cargo run -p papers --bin sourcegen` rewrites it.
#![allow(clippy::unwrap_used)]

use dcf::design::{self as d, DisoPlant, TwoDofDesign};
use papers::dcf::load_design;
use papers::sourcegen::{self, dcf as gen};

#[test]
fn generated_dcf_paper_data_is_up_to_date() {
    for (path, text) in gen::generated_files().unwrap() {
        assert!(text.starts_with(sourcegen::HEADER), "{path}");
        sourcegen::check(path, &text).unwrap();
    }
}

/// The compiled-in constants are the parsed file's numbers (checks the checked-in copy
/// against the file, not only against the generator's text), and the paper design built from
/// them is the design `reproduce dcf` builds from the file.
#[test]
fn generated_constants_equal_the_parsed_file() {
    let dd = load_design(&[]).unwrap();
    let st = &dd.setup;
    assert_eq!(
        (d::PAPER_K1, d::PAPER_K2, d::PAPER_A, d::PAPER_B),
        (st.k1, st.k2, st.a, st.b)
    );
    assert_eq!(DisoPlant::paper(), dd.plant);
    assert_eq!((d::PAPER_F1, d::PAPER_F2, d::PAPER_L), (st.f1, st.f2, st.l));
    assert_eq!(
        (d::PAPER_ETA, d::PAPER_BETA, d::PAPER_GAMMA),
        (st.eta_s, st.beta, st.gamma)
    );
    assert_eq!(
        (d::PAPER_U_MAX, d::PAPER_PTOS_H, d::PAPER_PA_STROKE_UM),
        (st.u_max, st.ptos_h, st.pa_stroke_um)
    );
    assert_eq!(
        (d::PAPER_TS_S, d::PAPER_ENTER_UM, d::PAPER_LEAVE_UM),
        (st.ts, st.enter_um, st.leave_um)
    );
    assert_eq!(
        (
            d::SHOCK_GAIN,
            d::SHOCK_TAU_S,
            d::SHOCK_OMEGA_RAD_S,
            d::SHOCK_DURATION_S
        ),
        (
            st.shock_filter_gain,
            st.shock_filter_tau_s,
            st.shock_omega_rad_s,
            st.shock_duration_s
        )
    );
    assert_eq!(d::PAPER_PLANT_SUBSTEPS, st.plant_substeps);
    assert_eq!(
        Some((d::PAPER_PAYLOAD_KG, d::PAPER_LM_MOVING_MASS_KG)),
        st.payload
    );
    let ex = st.experiments.as_ref().unwrap();
    assert_eq!(d::PAPER_TABLE1_STEPS_UM.to_vec(), ex.table1_steps_um);
    assert_eq!(
        (d::PAPER_SHOCK_T0_S, d::PAPER_SHOCK_STEP_UM),
        (ex.shock_t0_s, ex.shock_step_um)
    );
    // the library's paper design and run-time coefficients = the file's, bit for bit
    let paper = TwoDofDesign::paper().unwrap();
    assert_eq!(paper, dd.design);
    assert_eq!(paper.runtime_coefficients(d::PAPER_TS_S).unwrap(), dd.raw);
}
