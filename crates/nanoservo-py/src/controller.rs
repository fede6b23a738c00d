//! The N-actuator controller (`afc_core::MisoController`, the one the firmware and
//! `nanoservo run` run) of an `[[actuator]]` scenario file, on numpy arrays.

use crate::arrays::{array1, parse_dtype, value_error, Float};
use crate::scenarios::{path_arg, set_pairs};
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim_harness::run::{SimController, SimState};
use std::path::{Path, PathBuf};

/// The designed controller and its state, in the arithmetic chosen at construction.
enum Ctl {
    F32(Box<SimController<f32>>, Box<SimState<f32>>),
    F64(Box<SimController<f64>>, Box<SimState<f64>>),
}

/// Runs `ctl` over the errors `e`, the commands of actuator `i` at tick `k` in
/// `out[k * n + i]` (`n` actuators).
fn run<F: afc_core::Sample>(
    ctl: &SimController<F>,
    state: &mut SimState<F>,
    e: &[F],
    n: usize,
    out: &mut [F],
) {
    for (&e, row) in e.iter().zip(out.chunks_exact_mut(n.max(1))) {
        let o = ctl.process(state, e);
        for (r, &c) in row.iter_mut().zip(&o.commands) {
            *r = c;
        }
    }
}

/// The N-actuator controller of a scenario file's `[[actuator]]` stage: afc_core's
/// MisoController as designed by `nanoservo run` (what is `auto` designed, every chain's main
/// controller, notch cascade, command limit and AFC bank, the shared bank), in the firmware's
/// float32 or in float64 (the design is f64, rounded once for float32, as `--float f32`).
///
/// One tick takes the error `e = r − y` (µm, negative feedback: y the sum of the actuators'
/// outputs) and returns every actuator's command (V, after its limit). The state (filter
/// registers, learned AFC coefficients) persists between calls; `reset()` puts it at rest.
#[pyclass(module = "nanoservo")]
pub struct MisoController {
    ctl: Ctl,
    names: Vec<String>,
    float: Float,
}

#[pymethods]
impl MisoController {
    /// The controller of the scenario at `path` with `overrides` (as run_scenario's), in
    /// `dtype` (numpy.float32 or numpy.float64, default). Raises ValueError with the CLI's
    /// message for a bad file or override, or a file without an `[[actuator]]` stage.
    #[staticmethod]
    #[pyo3(signature = (path, overrides = None, dtype = None))]
    fn from_scenario(
        py: Python<'_>,
        path: PathBuf,
        overrides: Option<&Bound<'_, PyDict>>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let name = path_arg(path)?;
        let sets = set_pairs(overrides)?;
        let design = py.detach(|| {
            let (sc, src) = nanoservo_cli::commands::load_scenario(Path::new(&name), &sets)
                .map_err(|e| e.to_string())?;
            if sc.actuator.as_ref().is_none_or(|a| a.get_ref().is_empty()) {
                return Err(format!(
                    "{name}: no [[actuator]] stage: MisoController runs [[actuator]] scenarios"
                ));
            }
            sim_harness::run::design(&sc, &name, &src.text).map_err(|e| src.relocate(e).to_string())
        });
        let d = design.map_err(|m| PyValueError::new_err(m.replace('\n', " ")))?;
        let names = d.actuators.iter().map(|a| a.name.clone()).collect();
        let ctl = match float {
            Float::F64 => {
                let state = Box::new(d.controller.new_state());
                Ctl::F64(d.controller, state)
            }
            Float::F32 => {
                let c: SimController<f32> = d.controller.cast().ok_or_else(|| {
                    PyValueError::new_err("a coefficient of the design does not fit f32")
                })?;
                let state = Box::new(c.new_state());
                Ctl::F32(Box::new(c), state)
            }
        };
        Ok(Self { ctl, names, float })
    }

    /// A controller from host-designed coefficients (no scenario file): `chains`, one dict
    /// per actuator (at most 4), in command-column order, with keys
    /// - `"controller"`: `(num, den)` of the main controller `C(z)` (ascending powers of z^-1,
    ///   realized as at most 8 sections by diso_plant::iir, as Iir);
    /// - `"notches"` (optional): list of `(b, a)` second-order sections of the notch cascade
    ///   `N` (at most 8; Biquad's convention);
    /// - `"limit"` (optional): the symmetric command limit (V, > 0);
    /// - `"bank"` (optional): the chain's own AFC bank `{"freqs_hz", "lambdas",
    ///   "thetas_deg"}` (as AfcBank's, at `fs_hz`), entering at `"injection"`:
    ///   `"before_notch"` (default: `u = N (C e + a)`) or `"controller_input"` (`u = N C (e + a)`);
    /// - `"anti_windup"` (optional, default True).
    ///
    /// `shared_bank` (optional): a bank whose output enters every chain at
    /// `shared_injection` (default `"controller_input"`, the AFC-DISO previous scheme).
    /// `fs_hz`: the sample rate of the banks (Hz). The chains are built in f64 and rounded once
    /// for float32. Raises ValueError with the library's message for any invalid part.
    #[staticmethod]
    #[pyo3(signature = (chains, fs_hz = None, shared_bank = None, shared_injection = "controller_input", dtype = None))]
    fn from_chains(
        py: Python<'_>,
        chains: Vec<Bound<'_, PyDict>>,
        fs_hz: Option<f64>,
        shared_bank: Option<Bound<'_, PyDict>>,
        shared_injection: &str,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let built = chains
            .iter()
            .enumerate()
            .map(|(i, c)| {
                crate::raw_chain::chain(py, c, fs_hz)
                    .map_err(|e| PyValueError::new_err(format!("chain {i}: {}", e.value(py))))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let shared = match &shared_bank {
            Some(b) => crate::raw_chain::bank(py, b, fs_hz)
                .map_err(|e| PyValueError::new_err(format!("shared_bank: {}", e.value(py))))?,
            None => afc_core::AfcBank::empty(),
        };
        let inj = crate::raw_chain::injection(shared_injection)?;
        let ctl = SimController::<f64>::new(&built, shared, inj).map_err(value_error)?;
        let names = (0..built.len()).map(|i| format!("actuator {i}")).collect();
        let ctl = match float {
            Float::F64 => Ctl::F64(Box::new(ctl), Box::new(ctl.new_state())),
            Float::F32 => {
                let c: SimController<f32> = ctl.cast().ok_or_else(|| {
                    PyValueError::new_err("a coefficient of the controller does not fit f32")
                })?;
                let state = Box::new(c.new_state());
                Ctl::F32(Box::new(c), state)
            }
        };
        Ok(Self { ctl, names, float })
    }

    /// Runs one tick per error sample of `e` (1-D, µm, converted to the block's dtype) and
    /// returns the commands, shape (len(e), n_actuators), V, the block's dtype.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.names.len();
        Ok(match &mut self.ctl {
            Ctl::F32(c, s) => {
                let a = array1::<f32>(py, e, "e")?;
                let ro = a.try_readonly()?;
                let e = ro
                    .as_slice()
                    .map_err(|x| PyValueError::new_err(format!("e: {x}")))?;
                let mut out = vec![0f32; e.len() * n];
                py.detach(|| run(c, s, e, n, &mut out));
                out.into_pyarray(py).reshape([e.len(), n])?.into_any()
            }
            Ctl::F64(c, s) => {
                let a = array1::<f64>(py, e, "e")?;
                let ro = a.try_readonly()?;
                let e = ro
                    .as_slice()
                    .map_err(|x| PyValueError::new_err(format!("e: {x}")))?;
                let mut out = vec![0f64; e.len() * n];
                py.detach(|| run(c, s, e, n, &mut out));
                out.into_pyarray(py).reshape([e.len(), n])?.into_any()
            }
        })
    }

    /// One tick: the error `e` (µm) in, every actuator's command (V) out, as a list.
    fn tick(&mut self, e: f64) -> Vec<f64> {
        let n = self.names.len();
        match &mut self.ctl {
            Ctl::F32(c, s) => {
                let o = c.process(s, e as f32);
                o.commands.iter().take(n).map(|&v| f64::from(v)).collect()
            }
            Ctl::F64(c, s) => {
                let o = c.process(s, e);
                o.commands.iter().take(n).copied().collect()
            }
        }
    }

    /// Filter registers and learned AFC coefficients back at rest.
    fn reset(&mut self) {
        match &mut self.ctl {
            Ctl::F32(c, s) => **s = c.new_state(),
            Ctl::F64(c, s) => **s = c.new_state(),
        }
    }

    /// The actuators' names, in the order of the command columns.
    #[getter]
    fn actuators(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}
