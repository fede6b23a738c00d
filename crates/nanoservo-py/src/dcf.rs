//! The DCF paper's 2-DOF design (`dcf::design::TwoDofDesign`, design time, f64) and the PTOS
//! law of eqs. (38)–(41) (`afc_core::Ptos`, run time, f32/f64), numpy in and out.

use crate::arrays::{map_samples, parse_dtype, value_error, Float};
use crate::design::margins_dict;
use afc_core::ptos::Ptos as PtosLaw;
use dcf::design::{
    DisoPlant, TwoDofDesign, PAPER_A, PAPER_B, PAPER_BETA, PAPER_ETA, PAPER_F1, PAPER_F2,
    PAPER_GAMMA, PAPER_K1, PAPER_K2, PAPER_L, PAPER_U_MAX,
};
use diso_plant::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A float64 numpy matrix.
type Matrix<'py> = Bound<'py, PyArray2<f64>>;

/// A state space `(A, B, C, D)` as four numpy matrices.
type Abcd<'py> = (Matrix<'py>, Matrix<'py>, Matrix<'py>, Matrix<'py>);

/// A matrix as a float64 numpy array of its shape.
fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, c) = m.shape();
    let flat: Vec<f64> = (0..r)
        .flat_map(|i| (0..c).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect();
    flat.into_pyarray(py).reshape([r, c])
}

/// Rows of a fixed-size array as a float64 numpy array.
fn rows<'py, const C: usize>(
    py: Python<'py>,
    m: &[[f64; C]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    flat.into_pyarray(py).reshape([m.len(), C])
}

fn complexes<'py>(py: Python<'py>, v: &[Complex<f64>]) -> Bound<'py, PyArray1<Complex64>> {
    v.iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

fn state_space<'py>(py: Python<'py>, s: &StateSpace) -> PyResult<Abcd<'py>> {
    Ok((
        matrix(py, s.a())?,
        matrix(py, s.b())?,
        matrix(py, s.c())?,
        matrix(py, s.d())?,
    ))
}

/// The DCF paper's 2-DOF design of the dual-stage actuator (Section III-B;
/// dcf::design::TwoDofDesign): plant `G₁ = k₁/s²` (LM), `G₂ = k₂/(s² + a s + b)` (PA),
/// `y = y₁ + y₂` (µm; inputs V), the doubly coprime factorization of eq. (7) from the
/// block state-feedback gains `F = diag(F₁, F₂)` (eq. (20); `F₁ = [V/µm, V/(µm/s)]`) and the
/// observer gain `L` (4, eq. (20)), the R design (eqs. 21–24) with `η` (s, > 0) and `β ∈ [0, 1]`
/// (the PA's share of the disturbance rejection), the Q design (eqs. 30–31) with `γ ∈ [0, 1]`
/// (the PA's share of the step response). Every default is the paper's value
/// (`k₁ = 1.5e7`, `k₂ = 3e6` µm/(s²·V), `a = 1810` 1/s, `b = 1e6` 1/s², `F₁ = [0.0024, 2.2e-5]`,
/// `F₂ = −[0.286, 3.7e-4]`, `L = [3037, 3.8e6, 243, −3.6e5]`, `η = 6.4e-4`, `β = 0.8`, `γ = 0.5`).
///
/// Sign convention: the paper's **positive feedback** `u = K₁ r + K₂ y` (eq. (8)); margins
/// are those of the negative-feedback loop `L = −G K₂`. Frequencies in Hz, poles in rad/s.
///
/// Raises ValueError with the library's message (e.g. an `F` whose `A − BF` is not Hurwitz,
/// naming the eigenvalue).
#[pyclass(module = "nanoservo")]
pub struct DcfDesign {
    design: TwoDofDesign,
}

#[pymethods]
impl DcfDesign {
    #[new]
    #[pyo3(signature = (
        k1 = PAPER_K1, k2 = PAPER_K2, a = PAPER_A, b = PAPER_B, f1 = PAPER_F1, f2 = PAPER_F2,
        l = PAPER_L, eta = PAPER_ETA, beta = PAPER_BETA, gamma = PAPER_GAMMA
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        k1: f64,
        k2: f64,
        a: f64,
        b: f64,
        f1: [f64; 2],
        f2: [f64; 2],
        l: [f64; 4],
        eta: f64,
        beta: f64,
        gamma: f64,
    ) -> PyResult<Self> {
        let plant = DisoPlant { k1, k2, a, b };
        let design = py
            .detach(|| TwoDofDesign::new(plant, f1, f2, l, eta, beta, gamma))
            .map_err(value_error)?;
        Ok(Self { design })
    }

    /// The plant's state space of eq. (6), state `[y₁, ẏ₁, y₂, ẏ₂]` (µm, µm/s), inputs
    /// `[u₁, u₂]` (V), output `y = y₁ + y₂` (µm): `(A, B, C, D)` float64 arrays.
    fn plant_state_space<'py>(&self, py: Python<'py>) -> PyResult<Abcd<'py>> {
        let s = self.design.plant().state_space().map_err(value_error)?;
        state_space(py, &s)
    }

    /// Eigenvalues of `A − BF` (rad/s, complex): the state-feedback poles of eq. (7).
    fn state_feedback_poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        complexes(py, &self.design.dcf().state_feedback_poles())
    }

    /// Eigenvalues of `A − LC` (rad/s, complex): the observer poles of eq. (7).
    fn observer_poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        complexes(py, &self.design.dcf().observer_poles())
    }

    /// The continuous state space `(A, B, C, D)` of the observer-based 2-DOF controller (12
    /// states: observer x̂, LM model ξ, ζ = X ε, two lags of R). Inputs `[r, y, u₁ᵃ, u₂ᵃ]`
    /// (µm, µm, V, V: the *applied* inputs, after saturation), outputs `[u₁, u₂]` (V); with
    /// `uᵃ = u` it is `u = K₁ r + K₂ y` of eqs. (9)–(10) (positive feedback of y).
    fn controller_state_space<'py>(&self, py: Python<'py>) -> PyResult<Abcd<'py>> {
        let s = self.design.controller_state_space().map_err(value_error)?;
        state_space(py, &s)
    }

    /// The run-time coefficients: the controller discretized by Tustin at `ts` (s), in the
    /// split form of dcf's run-time controller: a dict of float64 arrays `phi` (12×12),
    /// `gamma` (12×4, columns `[r, y, u₁ᵃ, u₂ᵃ]`), `c` (2×12), `e` (2×4, `C Γ + D`), `c_y` (4),
    /// `u_max` (`[ū₁, ū₂]`, V; default the paper's `[1, 5]`), `ptos` (`[h₁, h₂, k₁, ū₁]`;
    /// `ptos_h` default `F₁`).
    #[pyo3(signature = (ts, u_max = PAPER_U_MAX, ptos_h = None))]
    fn runtime_coefficients<'py>(
        &self,
        py: Python<'py>,
        ts: f64,
        u_max: [f64; 2],
        ptos_h: Option<[f64; 2]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = self.design.f();
        let h = ptos_h.unwrap_or([f[(0, 0)], f[(0, 1)]]);
        let raw = self
            .design
            .runtime_coefficients_with(ts, u_max, h)
            .map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("phi", rows(py, &raw.phi)?)?;
        d.set_item("gamma", rows(py, &raw.gamma)?)?;
        d.set_item("c", rows(py, &raw.c)?)?;
        d.set_item("e", rows(py, &raw.e)?)?;
        d.set_item("c_y", raw.c_y.to_vec().into_pyarray(py))?;
        d.set_item("u_max", raw.u_max.to_vec().into_pyarray(py))?;
        d.set_item("ptos", raw.ptos.to_vec().into_pyarray(py))?;
        Ok(d)
    }

    /// Margins of the continuous loops, each a dict as `margins()` returns: `"dsa"` (the
    /// dual-stage loop `L = −G K₂`, eq. (26)), `"lm"` (the LM-only loop `−G₁ K₂₁`), `"gamma"`
    /// (`Γ = OL₁/OL₂`, eq. (27), read as a loop: the PQ-method phase margin).
    fn margins<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (dsa, lm, g) = py.detach(|| {
            (
                self.design.dsa_margins(),
                self.design.lm_margins(),
                self.design.gamma_margins(),
            )
        });
        let d = PyDict::new(py);
        d.set_item("dsa", margins_dict(py, &dsa)?)?;
        d.set_item("lm", margins_dict(py, &lm)?)?;
        d.set_item("gamma", margins_dict(py, &g)?)?;
        Ok(d)
    }

    /// `‖T_yr‖∞` of eq. (35) (`T_yr = N Q`, reference to output), `(peak, at_hz)` over
    /// 0.1 Hz – 10 kHz.
    fn tyr_peak(&self, py: Python<'_>) -> (f64, f64) {
        py.detach(|| self.design.tyr_peak())
    }

    /// `T_yr(jω)` of eq. (35) at `freqs_hz` (Hz), complex.
    fn tyr<'py>(&self, py: Python<'py>, freqs_hz: Vec<f64>) -> Bound<'py, PyArray1<Complex64>> {
        let v: Vec<Complex<f64>> = freqs_hz
            .iter()
            .map(|&f| self.design.tyr_eq35(dcf::design::jw(f)))
            .collect();
        complexes(py, &v)
    }

    /// The loop gains at `freqs_hz` (Hz), complex arrays in a dict: `ol` (`G K₂`, eq. (26);
    /// positive feedback), `ol1`, `ol2` (the LM's and PA's parts), `gamma` (`OL₁/OL₂`, eq.
    /// (27)), `tyr` (eq. (35)), `tyd` (`(X − NR) Ñ W`, eq. (13)).
    fn loops<'py>(&self, py: Python<'py>, freqs_hz: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
        let l: Vec<dcf::design::Loops> = freqs_hz
            .iter()
            .map(|&f| self.design.loops(dcf::design::jw(f)))
            .collect();
        let d = PyDict::new(py);
        let pick = |f: fn(&dcf::design::Loops) -> Complex<f64>| -> Vec<Complex<f64>> {
            l.iter().map(f).collect()
        };
        d.set_item("ol", complexes(py, &pick(|l| l.ol)))?;
        d.set_item("ol1", complexes(py, &pick(|l| l.ol1)))?;
        d.set_item("ol2", complexes(py, &pick(|l| l.ol2)))?;
        d.set_item("gamma", complexes(py, &pick(|l| l.gamma)))?;
        d.set_item("tyr", complexes(py, &pick(|l| l.tyr)))?;
        d.set_item("tyd", complexes(py, &pick(|l| l.tyd)))?;
        Ok(d)
    }

    /// The largest `γ ∈ [0, 1]` with `‖T_yr‖∞ ≤ tyr_max` and peak `|u₂| ≤ u2_max` V for a
    /// step of `step_um` µm (eqs. (36)–(37)); None if even γ = 0 is infeasible.
    #[pyo3(signature = (tyr_max, u2_max, step_um = 15.0))]
    fn gamma_search(
        &self,
        py: Python<'_>,
        tyr_max: f64,
        u2_max: f64,
        step_um: f64,
    ) -> PyResult<Option<f64>> {
        py.detach(|| self.design.gamma_search(tyr_max, u2_max, step_um))
            .map_err(value_error)
    }

    /// The run-time DSA controller of the paper's Fig. 7 (dcf::runtime::DsaController): the
    /// 2-DOF controller Tustin-discretized at `ts` (s) with the input limits `u_max` (V) and
    /// the PTOS (gains `F₁`, saturation `ū₁`) for errors beyond the PA range, switching to
    /// the 2-DOF mode when `|r − y| ≤ enter_um` and back when `> leave_um` (µm).
    /// `single_stage`: the Section IV baseline (PA off, PTOS on the LM always). `dtype`:
    /// numpy.float32 (the firmware's arithmetic: the coefficients rounded once) or float64.
    #[pyo3(signature = (ts, enter_um = 15.0, leave_um = 20.0, single_stage = false, dtype = None))]
    fn controller(
        &self,
        py: Python<'_>,
        ts: f64,
        enter_um: f64,
        leave_um: f64,
        single_stage: bool,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<DsaController> {
        let float = parse_dtype(py, dtype)?;
        let raw = self.design.runtime_coefficients(ts).map_err(value_error)?;
        let run = match float {
            Float::F64 => {
                let c = dcf::DsaController::<f64>::new(&raw, enter_um, leave_um)
                    .map_err(value_error)?;
                let c = if single_stage { c.single_stage() } else { c };
                Dsa::F64(Box::new((c, Default::default())))
            }
            Float::F32 => {
                let c = dcf::DsaController::<f32>::new(&raw, enter_um as f32, leave_um as f32)
                    .map_err(value_error)?;
                let c = if single_stage { c.single_stage() } else { c };
                Dsa::F32(Box::new((c, Default::default())))
            }
        };
        Ok(DsaController { run, float })
    }

    /// `(η, β, γ)` of the design.
    #[getter]
    fn parameters(&self) -> (f64, f64, f64) {
        (self.design.eta(), self.design.beta(), self.design.gamma())
    }

    /// `F = diag(F₁, F₂)` (2×4) and `L` (4×1), float64.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<(Matrix<'py>, Matrix<'py>)> {
        Ok((matrix(py, self.design.f())?, matrix(py, self.design.l())?))
    }
}

enum Law {
    F32(PtosLaw<f32>),
    F64(PtosLaw<f64>),
}

/// The proximate time-optimal servo of eqs. (38)–(41) of the DCF paper (afc_core's Ptos;
/// no state) for a double-integrator actuator `ÿ = k₁ u`, `|u| ≤ ū`:
///
/// `u = sat_ū[h₂ (f(e) − v)]`, `f(e) = (h₁/h₂) e` for `|e| ≤ y_l`, else
/// `sgn(e) (√(2 ū k₁ α |e|) − ū/h₂)`, `α = 2 h₁/(k₁ h₂²)`, `y_l = ū/h₁`.
///
/// Units: `e = r − y` (µm), `v` the actuator velocity (µm/s), `u`, `ū` (V), `k₁`
/// (µm/(s²·V)), `h₁` (V/µm), `h₂` (V/(µm/s)). `dtype`: numpy.float32 (the firmware's
/// arithmetic) or numpy.float64. A NaN/inf input gives `u = 0`.
///
/// Raises ValueError with the library's message for a parameter not finite and > 0.
#[pyclass(module = "nanoservo")]
pub struct Ptos {
    law: Law,
    alpha: f64,
    float: Float,
}

#[pymethods]
impl Ptos {
    #[new]
    #[pyo3(signature = (h1, h2, k1, u_max, dtype = None))]
    fn new(
        py: Python<'_>,
        h1: f64,
        h2: f64,
        k1: f64,
        u_max: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let law64 = PtosLaw::new(h1, h2, k1, u_max).map_err(value_error)?;
        let law = match float {
            Float::F64 => Law::F64(law64),
            Float::F32 => Law::F32(
                PtosLaw::new(h1 as f32, h2 as f32, k1 as f32, u_max as f32).map_err(value_error)?,
            ),
        };
        Ok(Self {
            law,
            alpha: afc_core::ptos::alpha(h1, h2, k1),
            float,
        })
    }

    /// `u` (V, the block's dtype) of eq. (38) for the errors `e` (µm) and velocities `v`
    /// (µm/s): 1-D arrays of the same length (or `v` a scalar).
    fn output<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let np = py.import("numpy")?;
        let e = crate::arrays::array1::<f64>(py, &np.getattr("atleast_1d")?.call1((e,))?, "e")?;
        let v = np
            .getattr("broadcast_to")?
            .call1((v, e.getattr("shape")?))
            .map_err(|err| PyValueError::new_err(format!("e and v: {err}")))?;
        let v = np.getattr("ascontiguousarray")?.call1((v,))?;
        Ok(match &self.law {
            Law::F32(p) => {
                let vs = crate::arrays::array1::<f32>(py, &v, "v")?;
                let vs = vs.try_readonly()?.as_slice()?.to_vec();
                map_samples::<f32>(py, &e, |e, u| {
                    for ((u, &e), &v) in u.iter_mut().zip(e).zip(&vs) {
                        *u = p.process(&mut (), (e, v));
                    }
                })?
                .into_any()
            }
            Law::F64(p) => {
                let vs = crate::arrays::array1::<f64>(py, &v, "v")?;
                let vs = vs.try_readonly()?.as_slice()?.to_vec();
                map_samples::<f64>(py, &e, |e, u| {
                    for ((u, &e), &v) in u.iter_mut().zip(e).zip(&vs) {
                        *u = p.process(&mut (), (e, v));
                    }
                })?
                .into_any()
            }
        })
    }

    /// The target velocity `f(e)` of eq. (39) (µm/s, the block's dtype) for the errors `e`
    /// (µm).
    fn target_velocity<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.law {
            Law::F32(p) => map_samples::<f32>(py, e, |e, f| {
                for (f, &e) in f.iter_mut().zip(e) {
                    *f = p.target_velocity(e);
                }
            })?
            .into_any(),
            Law::F64(p) => map_samples::<f64>(py, e, |e, f| {
                for (f, &e) in f.iter_mut().zip(e) {
                    *f = p.target_velocity(e);
                }
            })?
            .into_any(),
        })
    }

    /// The linear region `y_l = ū/h₁` (µm) of eq. (41).
    #[getter]
    fn linear_region(&self) -> f64 {
        match &self.law {
            Law::F32(p) => f64::from(p.linear_region()),
            Law::F64(p) => p.linear_region(),
        }
    }

    /// The acceleration discount factor `α = 2 h₁/(k₁ h₂²)` of eq. (41) (dimensionless, f64).
    #[getter]
    fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}

enum Dsa {
    F32(Box<(dcf::DsaController<f32>, dcf::DsaState<f32>)>),
    F64(Box<(dcf::DsaController<f64>, dcf::DsaState<f64>)>),
}

fn mode_name(m: dcf::Mode) -> &'static str {
    match m {
        dcf::Mode::Ptos => "ptos",
        dcf::Mode::TwoDof => "two_dof",
    }
}

/// The DCF paper's run-time dual-stage controller (Fig. 7; from DcfDesign.controller): one
/// 5 kHz tick takes the reference `r` and the measured `y = y₁ + y₂` (µm) and returns the
/// applied inputs `u₁` (LM, within ±ū₁) and `u₂` (PA, within ±ū₂; 0 in PTOS mode), V.
/// Non-finite inputs hold the last reference / use the observer's prediction.
#[pyclass(module = "nanoservo")]
pub struct DsaController {
    run: Dsa,
    float: Float,
}

#[pymethods]
impl DsaController {
    /// One tick: returns `(u1, u2, mode)` with mode "ptos" or "two_dof".
    fn tick(&mut self, r: f64, y: f64) -> (f64, f64, &'static str) {
        match &mut self.run {
            Dsa::F32(b) => {
                let (c, s) = &mut **b;
                let o = c.process(s, (r as f32, y as f32));
                (f64::from(o.u1), f64::from(o.u2), mode_name(o.mode))
            }
            Dsa::F64(b) => {
                let (c, s) = &mut **b;
                let o = c.process(s, (r, y));
                (o.u1, o.u2, mode_name(o.mode))
            }
        }
    }

    /// Back at rest: PTOS mode, zero state.
    fn reset(&mut self) {
        match &mut self.run {
            Dsa::F32(b) => b.1 = Default::default(),
            Dsa::F64(b) => b.1 = Default::default(),
        }
    }

    /// The current mode, "ptos" or "two_dof".
    #[getter]
    fn mode(&self) -> &'static str {
        match &self.run {
            Dsa::F32(b) => mode_name(b.1.mode()),
            Dsa::F64(b) => mode_name(b.1.mode()),
        }
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}
