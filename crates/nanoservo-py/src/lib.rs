//! Python bindings of nanoservo (module `nanoservo`, built by maturin; see the README).
//!
//! Thin wrappers: every number comes from the library's own functions (`afc-core` blocks,
//! `diso-plant` design and analysis, the `sim-harness` commands); this crate converts numpy
//! arrays and Python objects in and out, and turns the library's errors into `ValueError`s
//! with the same one-line messages. Shapes and lengths are checked before any library call,
//! so no Rust panic reaches Python.

mod afc;
mod afc_design;
mod arrays;
mod blocks;
mod controller;
mod dcf;
mod design;
mod hysteresis;
mod hysteresis_design;
mod ilc_design;
mod raw_chain;
mod scenarios;

use pyo3::prelude::*;

/// The `nanoservo` Python module.
#[pymodule]
#[pyo3(name = "nanoservo")]
fn nanoservo_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<blocks::Biquad>()?;
    m.add_class::<blocks::SosCascade>()?;
    m.add_class::<blocks::Iir>()?;
    m.add_class::<blocks::Fir>()?;
    m.add_class::<hysteresis_design::HysteresisIdentifier>()?;
    m.add_class::<hysteresis_design::AdaptiveHysteresisCompensator>()?;
    m.add_class::<dcf::DcfDesign>()?;
    m.add_class::<dcf::Ptos>()?;
    m.add_class::<dcf::DsaController>()?;
    m.add_class::<hysteresis::HysteresisCompensator>()?;
    m.add_class::<controller::MisoController>()?;
    m.add_class::<afc::AfcBank>()?;
    m.add_class::<afc::AfcChannel>()?;
    m.add_function(wrap_pyfunction!(design::design_notch, m)?)?;
    m.add_function(wrap_pyfunction!(design::c2d, m)?)?;
    m.add_function(wrap_pyfunction!(design::freqresp, m)?)?;
    m.add_function(wrap_pyfunction!(design::nyquist, m)?)?;
    m.add_function(wrap_pyfunction!(design::margins, m)?)?;
    m.add_function(wrap_pyfunction!(design::sensitivity_peak, m)?)?;
    m.add_function(wrap_pyfunction!(design::analyze_c2d, m)?)?;
    m.add_function(wrap_pyfunction!(design::closed_loop_stability, m)?)?;
    m.add_function(wrap_pyfunction!(afc_design::afc_theta_eq15, m)?)?;
    m.add_function(wrap_pyfunction!(afc_design::afc_theta_eq20, m)?)?;
    m.add_function(wrap_pyfunction!(afc_design::afc_theta_for_path, m)?)?;
    m.add_function(wrap_pyfunction!(afc_design::afc_phase_mismatch, m)?)?;
    m.add_function(wrap_pyfunction!(afc_design::afc_period, m)?)?;
    m.add_function(wrap_pyfunction!(hysteresis_design::ch_stationary_loop, m)?)?;
    m.add_function(wrap_pyfunction!(hysteresis_design::ch_extremal_gain, m)?)?;
    m.add_function(wrap_pyfunction!(
        hysteresis_design::ch_linear_ff_max_error,
        m
    )?)?;
    m.add_function(wrap_pyfunction!(ilc_design::etfe, m)?)?;
    m.add_function(wrap_pyfunction!(ilc_design::decoupler_etfe, m)?)?;
    m.add_function(wrap_pyfunction!(ilc_design::decoupler_fir, m)?)?;
    m.add_function(wrap_pyfunction!(ilc_design::synchronous_average, m)?)?;
    m.add_function(wrap_pyfunction!(ilc_design::miic_update, m)?)?;
    m.add_function(wrap_pyfunction!(ilc_design::prbs, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::reproduction_names, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::export, m)?)?;
    Ok(())
}
