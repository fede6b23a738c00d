//! Generated data of the DCF paper (the dcf crate's paper design constants), from its scenario
//! file.
//!
//! `scenarios/dcf.toml` is the single source of the paper's setup; the dcf crate keeps Rust
//! constants of it (for `DisoPlant::paper()`, `TwoDofDesign::paper()`, its doc examples, unit
//! tests, benches and the firmware's generated coefficients), written here into
//! [`PAPER_DATA`], which `crates/dcf/src/design.rs` `include!`s. The values are those of the
//! validated section ([`sim_harness::scenario_file::dual_stage::DualStageSetup`]); the paper's
//! reported results (Table 1, the margins) are not setup and stay in Rust.

use super::{lit, lit_array, SourcegenError, HEADER};
use crate::dcf::PAPER_FILE;
use crate::ReproductionError;
use std::fmt::Write as _;

/// The generated file (workspace-relative path).
pub const PAPER_DATA: &str = "crates/dcf/src/paper_data.rs";

/// The text of [`PAPER_DATA`].
pub fn generate_paper_data() -> Result<String, SourcegenError> {
    let st = crate::dcf::load_design(&[])?.setup;
    let ex = st
        .experiments
        .as_ref()
        .ok_or(ReproductionError::DcfExpected("[dual_stage.experiments]"))?;
    let (payload, moving_mass) = st
        .payload
        .ok_or(ReproductionError::DcfExpected("[dual_stage.payload]"))?;
    let mut o = String::from(HEADER);
    let _ = writeln!(
        o,
        "// The DCF paper's setup from scenarios/{PAPER_FILE}, `include!`d by crates/dcf/src/design.rs.\n"
    );
    let mut item = |doc: &str, decl: String| super::item(&mut o, &[doc], &decl);
    item(
        "LM gain `k₁` of `G₁ = k₁/s²`, µm/(s²·V) (eq. (17)).",
        format!("pub const PAPER_K1: f64 = {};", lit(st.k1)),
    );
    item(
        "PA gain `k₂` of `G₂ = k₂/(s² + a s + b)`, µm/(s²·V) (eq. (18)).",
        format!("pub const PAPER_K2: f64 = {};", lit(st.k2)),
    );
    item(
        "PA damping coefficient `a`, 1/s (eq. (18)).",
        format!("pub const PAPER_A: f64 = {};", lit(st.a)),
    );
    item(
        "PA stiffness coefficient `b`, 1/s² (eq. (18)).",
        format!("pub const PAPER_B: f64 = {};", lit(st.b)),
    );
    item(
        "Input limits `[ū₁, ū₂]`, V (Section III-A); `ū₁` is also the PTOS saturation level.",
        format!(
            "pub const PAPER_U_MAX: [f64; 2] = {};",
            lit_array(&st.u_max)
        ),
    );
    item(
        "PA travel range: `|y₂| ≤` this, µm (Section III-A).",
        format!(
            "pub const PAPER_PA_STROKE_UM: f64 = {};",
            lit(st.pa_stroke_um)
        ),
    );
    item(
        "State-feedback gain `F₁` of the LM block, eq. (20) (30 Hz pole pair).",
        format!("pub const PAPER_F1: [f64; 2] = {};", lit_array(&st.f1)),
    );
    item(
        "State-feedback gain `F₂ = −[0.286 3.7e-4]` of the PA block, eq. (20), as printed (60 Hz).",
        format!("pub const PAPER_F2: [f64; 2] = {};", lit_array(&st.f2)),
    );
    item(
        "Observer gain `L = [L₁; L₂]`, eq. (20).",
        format!("pub const PAPER_L: [f64; 4] = {};", lit_array(&st.l)),
    );
    item(
        "`η` of the lag `(ηs + 1)⁻²` in `R`, s (Section III-B, step 2).",
        format!("pub const PAPER_ETA: f64 = {};", lit(st.eta_s)),
    );
    item(
        "`β`, the PA's share of the disturbance rejection (Section III-B, step 2).",
        format!("pub const PAPER_BETA: f64 = {};", lit(st.beta)),
    );
    item(
        "`γ`, the PA's share of the step response (Section III-B, step 3).",
        format!("pub const PAPER_GAMMA: f64 = {};", lit(st.gamma)),
    );
    item(
        "PTOS gains `[h₁, h₂]` (Section III-C: equal to `F₁`).",
        format!(
            "pub const PAPER_PTOS_H: [f64; 2] = {};",
            lit_array(&st.ptos_h)
        ),
    );
    item(
        "Controller sample time, s (Section IV: 5 kHz).",
        format!("pub const PAPER_TS_S: f64 = {};", lit(st.ts)),
    );
    item(
        "Enter the 2-DOF mode when `|r − y| ≤` this, µm (Fig. 7: the PA range).",
        format!("pub const PAPER_ENTER_UM: f64 = {};", lit(st.enter_um)),
    );
    item(
        "Fall back to the PTOS when `|r − y| >` this, µm (our hysteresis; not in the paper).",
        format!("pub const PAPER_LEAVE_UM: f64 = {};", lit(st.leave_um)),
    );
    item(
        "Gain of the shock filter `W = gain/(τ s + 1)`, V (Section III-A).",
        format!("pub const SHOCK_GAIN: f64 = {};", lit(st.shock_filter_gain)),
    );
    item(
        "Time constant `τ` of the shock filter `W`, s (Section III-A).",
        format!(
            "pub const SHOCK_TAU_S: f64 = {};",
            lit(st.shock_filter_tau_s)
        ),
    );
    item(
        "Angular frequency of the half-sine shock `d = sin(ω (t − t₀))`, rad/s (Section III-A).",
        format!(
            "pub const SHOCK_OMEGA_RAD_S: f64 = {};",
            lit(st.shock_omega_rad_s)
        ),
    );
    item(
        "Duration of the half-sine shock, s (Section III-A).",
        format!(
            "pub const SHOCK_DURATION_S: f64 = {};",
            lit(st.shock_duration_s)
        ),
    );
    item(
        "Exact-plant sub-steps per controller tick of the reproduction (simulation setting).",
        format!(
            "pub const PAPER_PLANT_SUBSTEPS: usize = {};",
            st.plant_substeps
        ),
    );
    item(
        "Assumed LM moving mass `m₀` of the payload case, kg (not in the paper).",
        format!(
            "pub const PAPER_LM_MOVING_MASS_KG: f64 = {};",
            lit(moving_mass)
        ),
    );
    item(
        "Payload of Table 1 (\"w/ load\"), kg.",
        format!("pub const PAPER_PAYLOAD_KG: f64 = {};", lit(payload)),
    );
    item(
        "Reference steps of Table 1, µm.",
        format!(
            "pub const PAPER_TABLE1_STEPS_UM: [f64; {}] = {};",
            ex.table1_steps_um.len(),
            lit_array(&ex.table1_steps_um)
        ),
    );
    item(
        "Shock onset `t₀` of the shock run (Fig. 9), s.",
        format!("pub const PAPER_SHOCK_T0_S: f64 = {};", lit(ex.shock_t0_s)),
    );
    item(
        "Reference step of the shock run (Fig. 9), µm.",
        format!(
            "pub const PAPER_SHOCK_STEP_UM: f64 = {};",
            lit(ex.shock_step_um)
        ),
    );
    while o.ends_with("\n\n") {
        o.pop();
    }
    Ok(o)
}

/// Every generated file of this paper: `(workspace-relative path, text)`.
pub fn generated_files() -> Result<Vec<(&'static str, String)>, SourcegenError> {
    Ok(vec![(PAPER_DATA, generate_paper_data()?)])
}
