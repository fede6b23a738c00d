//! Python bindings of nanoservo (module `nanoservo`, built by maturin; see the README).
//!
//! Thin wrappers: every number comes from the library's own functions (`afc-core` blocks,
//! `diso-plant` design and analysis, the `sim-harness` commands); this crate converts numpy
//! arrays and Python objects in and out, and turns the library's errors into `ValueError`s
//! with the same one-line messages. Shapes and lengths are checked before any library call,
//! so no Rust panic reaches Python.

mod afc;
mod arrays;
mod blocks;
mod controller;
mod design;
mod hysteresis;
mod scenarios;

use pyo3::prelude::*;

/// The `nanoservo` Python module.
#[pymodule]
#[pyo3(name = "nanoservo")]
fn nanoservo_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<blocks::Biquad>()?;
    m.add_class::<blocks::SosCascade>()?;
    m.add_class::<blocks::Fir>()?;
    m.add_class::<hysteresis::HysteresisCompensator>()?;
    m.add_class::<controller::MisoController>()?;
    m.add_class::<afc::AfcBank>()?;
    m.add_function(wrap_pyfunction!(design::design_notch, m)?)?;
    m.add_function(wrap_pyfunction!(design::c2d, m)?)?;
    m.add_function(wrap_pyfunction!(design::freqresp, m)?)?;
    m.add_function(wrap_pyfunction!(design::nyquist, m)?)?;
    m.add_function(wrap_pyfunction!(design::margins, m)?)?;
    m.add_function(wrap_pyfunction!(design::sensitivity_peak, m)?)?;
    m.add_function(wrap_pyfunction!(design::analyze_c2d, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::reproduction_names, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::export, m)?)?;
    Ok(())
}
