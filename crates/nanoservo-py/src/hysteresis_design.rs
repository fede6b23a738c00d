//! The Coleman-Hodgdon model's stationary-loop closed form (`hysteresis::closed_form`) and
//! the online identification of `(α, β, γ)` (filtered regressors of eqs. (18)–(20) feeding
//! the RLS of Appendix A, `hysteresis::Identifier`), numpy in and out.

use crate::arrays::{parse_dtype, value_error, vec_f64, Float};
use afc_core::ChCoefficients;
use hysteresis::{
    AdaptiveCompensator, AdaptiveState, FilteredRegressor, Identifier, IdentifierState, Rls,
    RlsConfig, StationaryLoop,
};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn coefficients(alpha: f64, beta: f64, gamma: f64) -> PyResult<ChCoefficients<f64>> {
    ChCoefficients::from_ch(alpha, beta, gamma).map_err(value_error)
}

fn finite(what: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be finite, got {v}"
        )))
    }
}

/// The stationary loop of the Coleman-Hodgdon model (hysteresis paper, eq. (1):
/// `ẇ = β u̇ − α w |u̇| + γ |u̇| u`; α in 1/V, β in µm/V, γ in µm/V², with α > 0, β > 0,
/// β < γ/α ≤ 2β) under a symmetric periodic input between `−u_amp` and `u_amp` (V),
/// monotone between the extrema (rate-independent: only `u_amp` matters), in closed form
/// (hysteresis::closed_form, from the branch solutions (B12)/(B14), eq. (4)'s
/// `a = α, b = (γ − αβ)/α, c = γ/α`):
///
/// `w⁺(u) = c u − b/a + b e^{−a u} / (a cosh a U)` (ascending branch), `w⁻(u) = −w⁺(−u)`
/// (descending), peak `W = c U − (b/a) tanh(aU)`, half width at u = 0
/// `(b/a)(1 − sech aU)`.
///
/// Returns a dict: `ascending`, `descending` (µm, float64 arrays at the inputs `u`, V; only
/// `|u| ≤ u_amp` is on the loop), `peak` (µm), `half_width_at_zero` (µm).
/// Raises ValueError with the library's message for an inadmissible `(α, β, γ)`.
#[pyfunction]
#[pyo3(signature = (alpha, beta, gamma, u_amp, u))]
pub fn ch_stationary_loop<'py>(
    py: Python<'py>,
    alpha: f64,
    beta: f64,
    gamma: f64,
    u_amp: f64,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let k = coefficients(alpha, beta, gamma)?;
    let l = StationaryLoop::new(k, finite("u_amp", u_amp)?);
    let u = vec_f64(py, u, "u")?;
    let d = PyDict::new(py);
    let up: Vec<f64> = u.iter().map(|&u| l.ascending(u)).collect();
    let down: Vec<f64> = u.iter().map(|&u| l.descending(u)).collect();
    d.set_item("ascending", up.into_pyarray(py))?;
    d.set_item("descending", down.into_pyarray(py))?;
    d.set_item("peak", l.peak())?;
    d.set_item("half_width_at_zero", l.half_width_at_zero())?;
    Ok(d)
}

/// The gain `K = A / U` (µm/V) that maps the reference extremum `amplitude` `A` (µm, > 0) onto
/// the stationary output extremum of the Coleman-Hodgdon loop `(alpha, beta, gamma)`: the `U`
/// solving `W(U) = c U − (b/a) tanh(aU) = A` (bisection; W is strictly increasing).
/// Raises ValueError for an inadmissible set or `A ≤ 0`.
#[pyfunction]
#[pyo3(signature = (alpha, beta, gamma, amplitude))]
pub fn ch_extremal_gain(alpha: f64, beta: f64, gamma: f64, amplitude: f64) -> PyResult<f64> {
    hysteresis::extremal_gain(coefficients(alpha, beta, gamma)?, amplitude).ok_or_else(|| {
        PyValueError::new_err(format!(
            "amplitude must be finite and > 0 µm, got {amplitude}"
        ))
    })
}

/// Maximum stationary error `max |K u − w(u)|` (µm) of linear feed-forward `u = r/K`
/// (hysteresis paper, eq. (11)) with gain `k` (µm/V) over the Coleman-Hodgdon loop of input
/// amplitude `u_amp` (V), in closed form (the ascending branch's end points and its interior
/// stationary point). Raises ValueError for an inadmissible set.
#[pyfunction]
#[pyo3(signature = (alpha, beta, gamma, k, u_amp))]
pub fn ch_linear_ff_max_error(
    alpha: f64,
    beta: f64,
    gamma: f64,
    k: f64,
    u_amp: f64,
) -> PyResult<f64> {
    let c = coefficients(alpha, beta, gamma)?;
    Ok(hysteresis::linear_ff_max_error(
        c,
        finite("k", k)?,
        finite("u_amp", u_amp)?,
    ))
}

enum Id {
    F32(Box<Identifier<f32>>, Box<IdentifierState<f32>>),
    F64(Box<Identifier<f64>>, Box<IdentifierState<f64>>),
}

fn identifier<F: afc_core::Sample + num_traits::FloatConst>(
    fc_hz: f64,
    ts: f64,
    theta0: [f64; 3],
    p0: [f64; 3],
    cfg: RlsConfig<f64>,
) -> PyResult<Identifier<F>> {
    let f = |v: f64| F::from(v).unwrap_or_else(F::nan);
    let regressor = FilteredRegressor::new(f(fc_hz), f(ts)).map_err(value_error)?;
    let cfg = RlsConfig {
        lambda: f(cfg.lambda),
        r0: f(cfg.r0),
        dt: f(cfg.dt),
    };
    let rls = Rls::new(theta0.map(f), p0.map(f), cfg).map_err(value_error)?;
    Ok(Identifier::new(regressor, rls))
}

/// Online identification of the Coleman-Hodgdon parameters `θ = (α, β, γ)` (hysteresis
/// paper, Section III.B and Appendix A; hysteresis::Identifier): the filtered regressors of
/// eqs. (18)–(20) (first-order low-pass at `fc_hz`, Hz; 2.5 kHz in the paper) feed the
/// modified least squares with forgetting factor `lambda_` (1/s, > 0), covariance bound `r0`
/// (Frobenius norm; the covariance freezes once it exceeds it) and normalization, forward
/// Euler at the tick `ts` (s; 2e-5 s = 50 kHz in the paper). Initial estimate `theta0`
/// (1/V, µm/V, µm/V²), initial covariance `diag(p0)` (> 0, ‖P(0)‖ ≤ r0).
///
/// One tick per sample pair: `u[k]` the input (V) applied over the last step (moving linearly
/// from `u[k−1]`), `x[k]` the displacement (µm) measured at its end. `dtype`: numpy.float32
/// (the firmware's arithmetic) or numpy.float64. A non-finite sample holds the previous value
/// (no motion); an update that would leave a non-finite estimate is discarded.
///
/// Raises ValueError with the library's message for invalid settings.
#[pyclass(module = "nanoservo")]
pub struct HysteresisIdentifier {
    id: Id,
    float: Float,
}

#[pymethods]
impl HysteresisIdentifier {
    #[new]
    #[pyo3(signature = (theta0, p0, lambda_, r0, ts, fc_hz = 2500.0, dtype = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        theta0: [f64; 3],
        p0: [f64; 3],
        lambda_: f64,
        r0: f64,
        ts: f64,
        fc_hz: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let cfg = RlsConfig {
            lambda: lambda_,
            r0,
            dt: ts,
        };
        let id = match float {
            Float::F32 => {
                let i = identifier::<f32>(fc_hz, ts, theta0, p0, cfg)?;
                Id::F32(Box::new(i), Box::new(i.initial_state()))
            }
            Float::F64 => {
                let i = identifier::<f64>(fc_hz, ts, theta0, p0, cfg)?;
                Id::F64(Box::new(i), Box::new(i.initial_state()))
            }
        };
        Ok(Self { id, float })
    }

    /// One tick per pair `(u[k], x[k])` (1-D, same length; V and µm): returns the normalized
    /// estimation errors `ε` of eq. (A3) (µm per normalization unit), the block's dtype.
    /// The estimate carries over between calls.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (u, x) = (vec_f64(py, u, "u")?, vec_f64(py, x, "x")?);
        if u.len() != x.len() {
            return Err(PyValueError::new_err(format!(
                "u and x must have the same length, got {} and {}",
                u.len(),
                x.len()
            )));
        }
        Ok(match &mut self.id {
            Id::F32(i, s) => {
                let e: Vec<f32> = py.detach(|| {
                    u.iter()
                        .zip(&x)
                        .map(|(&u, &x)| i.process(s, (u as f32, x as f32)))
                        .collect()
                });
                e.into_pyarray(py).into_any()
            }
            Id::F64(i, s) => {
                let e: Vec<f64> = py.detach(|| {
                    u.iter()
                        .zip(&x)
                        .map(|(&u, &x)| i.process(s, (u, x)))
                        .collect()
                });
                e.into_pyarray(py).into_any()
            }
        })
    }

    /// Back to the initial estimate and covariance, filters at rest.
    fn reset(&mut self) {
        match &mut self.id {
            Id::F32(i, s) => **s = i.initial_state(),
            Id::F64(i, s) => **s = i.initial_state(),
        }
    }

    /// The estimate `(α̂, β̂, γ̂)` (1/V, µm/V, µm/V²), as float64.
    #[getter]
    fn theta(&self) -> (f64, f64, f64) {
        let t = match &self.id {
            Id::F32(_, s) => s.theta().map(f64::from),
            Id::F64(_, s) => s.theta(),
        };
        (t[0], t[1], t[2])
    }

    /// The covariance `P` (3×3, symmetric), as float64.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p: Vec<f64> = match &self.id {
            Id::F32(_, s) => s
                .rls()
                .covariance()
                .iter()
                .flatten()
                .map(|&v| f64::from(v))
                .collect(),
            Id::F64(_, s) => s.rls().covariance().iter().flatten().copied().collect(),
        };
        p.into_pyarray(py).reshape([3, 3])
    }

    /// Whether the covariance has frozen (its norm exceeded `r0`, eq. (A6)).
    #[getter]
    fn is_frozen(&self) -> bool {
        match &self.id {
            Id::F32(_, s) => s.rls().is_frozen(),
            Id::F64(_, s) => s.rls().is_frozen(),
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

enum Adaptive {
    /// the block; its state and the state at construction (for `reset`)
    F32(Box<AdaptiveCompensator<f32>>, Box<[AdaptiveState<f32>; 2]>),
    /// the block; its state and the state at construction (for `reset`)
    F64(Box<AdaptiveCompensator<f64>>, Box<[AdaptiveState<f64>; 2]>),
}

fn adaptive<F: afc_core::Sample + num_traits::FloatConst>(
    theta0: [f64; 3],
    p0: [f64; 3],
    cfg: RlsConfig<f64>,
    fc_hz: f64,
    r_start: f64,
    propose_every: u32,
) -> PyResult<(AdaptiveCompensator<F>, AdaptiveState<F>)> {
    let f = |v: f64| F::from(v).unwrap_or_else(F::nan);
    let [a, b, g] = theta0.map(f);
    let coeffs = ChCoefficients::from_ch(a, b, g).map_err(value_error)?;
    let comp = afc_core::HysteresisCompensator::new(coeffs);
    let id = identifier::<F>(fc_hz, cfg.dt, theta0, p0, cfg)?;
    let a = AdaptiveCompensator::new(comp, id, propose_every).map_err(value_error)?;
    Ok((a, a.initial_state(f(r_start))))
}

/// The hysteresis paper's on-line scheme (Section III.B with Appendix A;
/// hysteresis::AdaptiveCompensator): every tick the identifier (as HysteresisIdentifier) runs
/// on the previous command and the measured displacement, every `propose_every`-th tick its
/// estimate θ̂ is proposed to the inverse compensator (as HysteresisCompensator.propose:
/// an inadmissible θ̂ is refused and the last valid set kept), then the compensator turns the
/// reference into the command.
///
/// `theta0 = (α, β, γ)` (1/V, µm/V, µm/V²): the compensator's first set and the RLS's initial
/// estimate; `p0`, `lambda_`, `r0`, `ts`, `fc_hz` as HysteresisIdentifier's; `r_start`: the
/// reference (µm) the compensator starts at. `dtype`: numpy.float32 (the firmware's
/// arithmetic) or numpy.float64.
///
/// Raises ValueError with the library's message for an inadmissible `theta0`, bad RLS
/// settings or `propose_every = 0`.
#[pyclass(module = "nanoservo")]
pub struct AdaptiveHysteresisCompensator {
    run: Adaptive,
    float: Float,
}

#[pymethods]
impl AdaptiveHysteresisCompensator {
    #[new]
    #[pyo3(signature = (
        theta0, p0, lambda_, r0, ts, fc_hz = 2500.0,
        propose_every = hysteresis::DEFAULT_PROPOSE_EVERY, r_start = 0.0, dtype = None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        theta0: [f64; 3],
        p0: [f64; 3],
        lambda_: f64,
        r0: f64,
        ts: f64,
        fc_hz: f64,
        propose_every: u32,
        r_start: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let cfg = RlsConfig {
            lambda: lambda_,
            r0,
            dt: ts,
        };
        let run = match float {
            Float::F32 => {
                let (a, s) = adaptive::<f32>(theta0, p0, cfg, fc_hz, r_start, propose_every)?;
                Adaptive::F32(Box::new(a), Box::new([s, s]))
            }
            Float::F64 => {
                let (a, s) = adaptive::<f64>(theta0, p0, cfg, fc_hz, r_start, propose_every)?;
                Adaptive::F64(Box::new(a), Box::new([s, s]))
            }
        };
        Ok(Self { run, float })
    }

    /// One tick: the reference `r` (µm) and the displacement `x` (µm) measured in response to
    /// the previous command; returns the command `u` (V). Non-finite inputs follow the blocks'
    /// policies (no motion; held measurement), so `u` is always finite.
    fn tick(&mut self, r: f64, x: f64) -> f64 {
        match &mut self.run {
            Adaptive::F32(a, s) => f64::from(a.process(&mut s[0], (r as f32, x as f32))),
            Adaptive::F64(a, s) => a.process(&mut s[0], (r, x)),
        }
    }

    /// Back to the state at construction (θ̂ = theta0, compensator at rest at r_start).
    fn reset(&mut self) {
        match &mut self.run {
            Adaptive::F32(_, s) => s[0] = s[1],
            Adaptive::F64(_, s) => s[0] = s[1],
        }
    }

    /// The identifier's current estimate `(α̂, β̂, γ̂)` (the compensator may still use an
    /// older one), as float64.
    #[getter]
    fn theta(&self) -> (f64, f64, f64) {
        let t = match &self.run {
            Adaptive::F32(_, s) => s[0].theta().map(f64::from),
            Adaptive::F64(_, s) => s[0].theta(),
        };
        (t[0], t[1], t[2])
    }

    /// The compensator's set in use `(α, β, γ)`, as float64.
    #[getter]
    fn theta_in_use(&self) -> (f64, f64, f64) {
        match &self.run {
            Adaptive::F32(_, s) => {
                let k = s[0].compensator().coefficients();
                (f64::from(k.a()), f64::from(k.beta()), f64::from(k.gamma()))
            }
            Adaptive::F64(_, s) => {
                let k = s[0].compensator().coefficients();
                (k.a(), k.beta(), k.gamma())
            }
        }
    }

    /// What the last proposal did: "initial", "accepted" or "holding last valid: <rule>".
    #[getter]
    fn status(&self) -> String {
        crate::hysteresis::status_text(match &self.run {
            Adaptive::F32(_, s) => s[0].compensator().status(),
            Adaptive::F64(_, s) => s[0].compensator().status(),
        })
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}
