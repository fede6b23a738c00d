//! An actuator chain of a MisoController from host-designed coefficients given as Python
//! objects (MisoController.from_chains): main controller, notches, limit, AFC bank.

use crate::arrays::{value_error, vec_f64};
use afc_core::miso::Injection;
use afc_core::{AfcBank, Biquad, Saturation, SosCascade};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use sim_harness::run::{SimChain, BANK_CAPACITY, CONTROLLER_CAPACITY, NOTCH_CAPACITY};

/// `"before_notch"` or `"controller_input"`.
pub fn injection(name: &str) -> PyResult<Injection> {
    match name {
        "before_notch" => Ok(Injection::BeforeNotch),
        "controller_input" => Ok(Injection::ControllerInput),
        other => Err(PyValueError::new_err(format!(
            "injection must be \"before_notch\" or \"controller_input\", got \"{other}\""
        ))),
    }
}

/// A bank `{"freqs_hz", "lambdas", "thetas_deg"}` at `fs_hz` (diso_plant::afc::bank_hz).
pub fn bank(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    fs_hz: Option<f64>,
) -> PyResult<AfcBank<f64, BANK_CAPACITY>> {
    let fs_hz = fs_hz.ok_or_else(|| PyValueError::new_err("an AFC bank needs fs_hz"))?;
    let get = |k: &str| -> PyResult<Vec<f64>> {
        let v = d
            .get_item(k)?
            .ok_or_else(|| PyValueError::new_err(format!("missing key \"{k}\"")))?;
        vec_f64(py, &v, k)
    };
    let (f, l) = (get("freqs_hz")?, get("lambdas")?);
    let t: Vec<f64> = get("thetas_deg")?.iter().map(|d| d.to_radians()).collect();
    if l.len() != f.len() || t.len() != f.len() || f.len() > BANK_CAPACITY {
        return Err(PyValueError::new_err(format!(
            "freqs_hz, lambdas and thetas_deg must have one length ≤ {BANK_CAPACITY}, got {}, {}, {}",
            f.len(),
            l.len(),
            t.len()
        )));
    }
    diso_plant::afc::bank_hz(&f, fs_hz, &l, &t).map_err(value_error)
}

/// One chain from its dict (keys: MisoController.from_chains).
pub fn chain(py: Python<'_>, d: &Bound<'_, PyDict>, fs_hz: Option<f64>) -> PyResult<SimChain<f64>> {
    let (num, den): (Bound<'_, PyAny>, Bound<'_, PyAny>) = d
        .get_item("controller")?
        .ok_or_else(|| PyValueError::new_err("missing key \"controller\": (num, den)"))?
        .extract()?;
    let design =
        diso_plant::iir::IirDesign::new(&vec_f64(py, &num, "num")?, &vec_f64(py, &den, "den")?)
            .map_err(value_error)?;
    let controller = design
        .realize::<f64, CONTROLLER_CAPACITY>()
        .map_err(value_error)?;
    let mut sections = Vec::new();
    if let Some(n) = d.get_item("notches")? {
        for (i, ba) in n.try_iter()?.enumerate() {
            let (b, a): (Bound<'_, PyAny>, Bound<'_, PyAny>) = ba?.extract()?;
            let bq = Biquad::new(pad3(&vec_f64(py, &b, "b")?)?, pad3(&vec_f64(py, &a, "a")?)?)
                .map_err(|e| PyValueError::new_err(format!("notch {i}: {e}")))?;
            sections.push(bq);
        }
    }
    let notch =
        SosCascade::<f64, NOTCH_CAPACITY>::from_sections(1.0, &sections).map_err(value_error)?;
    let mut c = SimChain::<f64>::new(controller, notch);
    if let Some(l) = d.get_item("limit")? {
        if !l.is_none() {
            let l: f64 = l.extract()?;
            if !(l.is_finite() && l > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "limit must be finite and > 0 V, got {l}"
                )));
            }
            c = c.with_limit(Some(Saturation::new(-l, l).map_err(value_error)?));
        }
    }
    if let Some(b) = d.get_item("bank")? {
        if !b.is_none() {
            let inj = match d.get_item("injection")? {
                Some(i) => injection(&i.extract::<String>()?)?,
                None => Injection::BeforeNotch,
            };
            c = c.with_bank(bank(py, b.cast()?, fs_hz)?, inj);
        }
    }
    if let Some(a) = d.get_item("anti_windup")? {
        c = c.with_anti_windup(a.extract()?);
    }
    Ok(c)
}

/// 1 to 3 coefficients padded with zeros to 3.
fn pad3(c: &[f64]) -> PyResult<[f64; 3]> {
    if c.is_empty() || c.len() > 3 {
        return Err(PyValueError::new_err(format!(
            "a section needs 1 to 3 coefficients, got {}",
            c.len()
        )));
    }
    let mut out = [0.0; 3];
    out.iter_mut().zip(c).for_each(|(o, &v)| *o = v);
    Ok(out)
}
