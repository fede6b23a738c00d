//! `nanoservo run FILE.toml`: design what is `auto`, analyse the loop, simulate it with
//! [`crate::sim::simulate`] and summarize it as data ([`RunReport`], [`RunOutput`]); the text
//! report, figures and traces are written by `run_report`.
//!
//! # The loop a scenario describes
//! Actuator `i` has a ZOH-discretized plant `P_i`, a main controller `C_i`, a notch cascade
//! `N_i` (product of sections) and an optional command limit. The measured displacement is
//! `y = Σ y_i + d + n` (disturbances `d`, noise `n`), the error `e = r − y`, and
//! - without AFC: `u_i = N_i C_i e`, loop gain `L = Σ P_i C_i N_i` (the AFC-DISO paper's
//!   `L_tp`, Section III);
//! - with a per-actuator bank `F_i` (injection after `C_i`, before `N_i`):
//!   `u_i = N_i (C_i e + F_i e)`, `L = Σ P_i N_i (C_i + F_i)`;
//! - with a shared bank `F` at the controller inputs: `u_i = N_i C_i (e + F e)`,
//!   `L = (1 + F) Σ P_i C_i N_i`.
//!
//! **The controller that ships.** The design is one [`afc_core::MisoController`] — the
//! run-time block firmware links — of the simulator's capacities ([`SimController`]); the
//! analysis ([`diso_plant::miso`]: margins, `max |S|`, the closed-loop eigenvalues) is made on
//! it, and the simulation runs it, in `f64` or, with `--float f32`, in the firmware's `f32`
//! ([`FloatType`]; the plants stay `f64`). `F` is each bank's LTI equivalent (eq. (14)).
//!
//! θ `auto`: a shared bank uses eq. (15) (`θ_i = ∠[L/(1+L)](e^{jω_iT})`,
//! [`diso_plant::afc::theta_eq15`]); a per-actuator bank uses the angle of its injection path
//! `G_i = P_i N_i / (1 + L_base)` ([`diso_plant::miso::afc_path`], the before-notch form of
//! eqs. (20)/(21)).

mod reference;
mod report;
mod simulate;

pub use reference::{blended_triangle, check_reference_keys, reference_samples};
pub use report::{
    bank_frequencies_hz, loop_report, warnings, ActuatorSummary, BankReport, LoopReport,
    PoleCounts, RunReport, SimSummary, StabilityCheck, UNSTABLE_CONTROLLER_POLE,
};
/// The design `run` simulates: the `scenario-file` crate's ([`scenario_file::design`]).
pub use scenario_file::design::{
    design, ActuatorDesign, Design, DiscretePlant, DoesNotFitF32, FloatType, SimBank, SimChain,
    SimController, SimState, BANK_CAPACITY, CONTROLLER_CAPACITY, MAX_ACTUATORS, NOTCH_CAPACITY,
};
pub use simulate::{ControllerLoop, Rng, SsPlant};

/// Why a designed loop could not be analysed or simulated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoopError {
    /// A plant's discretization or the closed loop's state space.
    #[error(transparent)]
    Plant(#[from] diso_plant::PlantError),
    /// `--float f32` of a design with a coefficient out of `f32` range.
    #[error(transparent)]
    NotF32(#[from] DoesNotFitF32),
}

use crate::scenario_file::{self as sf, Scenario, ScenarioError};
use crate::sim::Trace;

use report::{bank_reports, loop_reports, sim_summary};
use simulate::simulate_design;

/// Everything `run` produced.
pub struct RunOutput {
    /// the report
    pub report: RunReport,
    /// the design
    pub design: Design,
    /// the trace (empty without simulation)
    pub trace: Option<Trace>,
}

/// Designs, analyses and simulates a parsed scenario; the controller runs in `float`.
pub fn run_scenario(
    s: &Scenario,
    file: &str,
    src: &str,
    float: FloatType,
) -> Result<RunOutput, ScenarioError> {
    let d = design(s, file, src)?;
    check_reference_keys(s, file, src)?;
    let fs = d.fs_hz;
    let fail = |e: LoopError| sf::unlocated(file, e.to_string());
    let (base_loop, afc_loop) = loop_reports(s, &d).map_err(fail)?;
    let n = (s.duration_s.max(0.0) * fs).round() as usize;
    let (simulation, trace) = if n == 0 {
        (None, None)
    } else {
        let r = reference_samples(s, file, src, n)?;
        let (tr, saturated) = simulate_design(s, &d, &r, float).map_err(fail)?;
        (Some(sim_summary(s, &d, &tr, &saturated, float)), Some(tr))
    };
    let warnings = warnings(&d, simulation.as_ref());
    Ok(RunOutput {
        report: RunReport {
            name: s.name.clone(),
            sample_rate_hz: fs,
            base_loop,
            afc_loop,
            afc_banks: bank_reports(&d),
            simulation,
            warnings,
        },
        design: d,
        trace,
    })
}
