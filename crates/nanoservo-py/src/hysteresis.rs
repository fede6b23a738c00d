//! afc_core's inverse Coleman-Hodgdon compensator (eqs. (14)/(17) of the hysteresis paper) on
//! numpy arrays, in `f32` or `f64`.

use crate::arrays::{map_samples, parse_dtype, value_error, Float};
use afc_core::{ChCoefficients, CompensatorStatus, HysteresisCompensatorState};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The compensator in the arithmetic chosen at construction.
enum Compensator {
    F32(
        afc_core::HysteresisCompensator<f32>,
        HysteresisCompensatorState<f32>,
    ),
    F64(
        afc_core::HysteresisCompensator<f64>,
        HysteresisCompensatorState<f64>,
    ),
}

/// Inverse Coleman-Hodgdon hysteresis compensator (hysteresis paper, eqs. (14)/(17)), one
/// tick per sample: input the reference `r` (µm), output the actuator command
/// `u_h = (r − ŵ_h)/c` (V). ŵ_h (µm) follows eq. (17) over each increment of `r`
/// (Bogacki–Shampine RK3), so only the path of `r` matters, not the sample rate.
///
/// `(alpha, beta, gamma)` of eq. (1) (`ẇ = β u̇ − α w |u̇| + γ |u̇| u`; α in 1/V, β in µm/V,
/// γ in µm/V²) must satisfy α > 0, β > 0, β < γ/α ≤ 2β; they are validated and reformulated
/// (eq. (4): a = α, b = (γ − αβ)/α, c = γ/α) in f64, then rounded once to f32 for a
/// float32 block (and validated again). `r0`: the reference (µm) the block starts at, at
/// rest (ŵ_h = 0). A NaN/inf reference counts as "no motion"; the output is always finite.
///
/// Raises ValueError with the library's message for an inadmissible set.
#[pyclass(module = "nanoservo")]
pub struct HysteresisCompensator {
    comp: Compensator,
    r0: f64,
    float: Float,
}

pub fn status_text(s: CompensatorStatus) -> String {
    match s {
        CompensatorStatus::Initial => "initial".into(),
        CompensatorStatus::Accepted => "accepted".into(),
        CompensatorStatus::HoldingLastValid { rule } => format!("holding last valid: {rule}"),
        // `CompensatorStatus` is non-exhaustive
        _ => format!("{s:?}"),
    }
}

impl HysteresisCompensator {
    fn build(coeffs: ChCoefficients<f64>, r0: f64, float: Float) -> PyResult<Compensator> {
        Ok(match float {
            Float::F64 => Compensator::F64(
                afc_core::HysteresisCompensator::new(coeffs),
                HysteresisCompensatorState::new(r0),
            ),
            Float::F32 => {
                let k = ChCoefficients::<f32>::new(
                    coeffs.a() as f32,
                    coeffs.b() as f32,
                    coeffs.c() as f32,
                )
                .map_err(value_error)?;
                Compensator::F32(
                    afc_core::HysteresisCompensator::new(k),
                    HysteresisCompensatorState::new(r0 as f32),
                )
            }
        })
    }

    /// `(a, b, c, β, γ)` in use, as f64 (for a float32 block, its f32 values).
    fn coefficients64(&self) -> [f64; 5] {
        match &self.comp {
            Compensator::F64(c, _) => {
                let k = c.coefficients();
                [k.a(), k.b(), k.c(), k.beta(), k.gamma()]
            }
            Compensator::F32(c, _) => {
                let k = c.coefficients();
                [k.a(), k.b(), k.c(), k.beta(), k.gamma()].map(f64::from)
            }
        }
    }
}

#[pymethods]
impl HysteresisCompensator {
    #[new]
    #[pyo3(signature = (alpha, beta, gamma, r0 = 0.0, dtype = None))]
    fn new(
        py: Python<'_>,
        alpha: f64,
        beta: f64,
        gamma: f64,
        r0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let coeffs = ChCoefficients::from_ch(alpha, beta, gamma).map_err(value_error)?;
        Ok(Self {
            comp: Self::build(coeffs, r0, float)?,
            r0,
            float,
        })
    }

    /// Runs one tick per sample of the reference `r` (1-D, µm, converted to the block's
    /// dtype) and returns the commands `u_h` (V, the block's dtype); the state (ŵ_h, the
    /// previous reference) carries over between calls.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &mut self.comp {
            Compensator::F32(c, s) => {
                map_samples::<f32>(py, r, |r, u| c.process_block(s, r, u))?.into_any()
            }
            Compensator::F64(c, s) => {
                map_samples::<f64>(py, r, |r, u| c.process_block(s, r, u))?.into_any()
            }
        })
    }

    /// One tick: reference `r` (µm) in, command `u_h` (V) out.
    fn tick(&mut self, r: f64) -> f64 {
        match &mut self.comp {
            Compensator::F32(c, s) => f64::from(c.process(s, r as f32)),
            Compensator::F64(c, s) => c.process(s, r),
        }
    }

    /// Back to rest with the coefficients in use: ŵ_h = 0, previous reference r0, status
    /// "initial", refusal count 0.
    fn reset(&mut self) {
        self.comp = match &self.comp {
            Compensator::F32(c, _) => Compensator::F32(
                afc_core::HysteresisCompensator::new(c.coefficients()),
                HysteresisCompensatorState::new(self.r0 as f32),
            ),
            Compensator::F64(c, _) => Compensator::F64(
                afc_core::HysteresisCompensator::new(c.coefficients()),
                HysteresisCompensatorState::new(self.r0),
            ),
        };
    }

    /// Proposes a new `(alpha, beta, gamma)` between ticks (e.g. from online RLS): an
    /// admissible set replaces the one in use (ŵ_h clamped into its [−b/a, b/a]) and True
    /// is returned; an inadmissible one is refused (False; `status` names the violated rule)
    /// and the last valid set is kept.
    fn propose(&mut self, alpha: f64, beta: f64, gamma: f64) -> bool {
        let s = match &mut self.comp {
            Compensator::F32(c, s) => c.propose(s, alpha as f32, beta as f32, gamma as f32),
            Compensator::F64(c, s) => c.propose(s, alpha, beta, gamma),
        };
        s == CompensatorStatus::Accepted
    }

    /// What the last proposal did: "initial", "accepted" or "holding last valid: <rule>".
    #[getter]
    fn status(&self) -> String {
        status_text(match &self.comp {
            Compensator::F32(c, _) => c.status(),
            Compensator::F64(c, _) => c.status(),
        })
    }

    /// Proposals refused since construction (or the last reset).
    #[getter]
    fn rejected_count(&self) -> u32 {
        match &self.comp {
            Compensator::F32(c, _) => c.rejected_count(),
            Compensator::F64(c, _) => c.rejected_count(),
        }
    }

    /// The estimate ŵ_h (µm) after the last tick.
    #[getter]
    fn w_h(&self) -> f64 {
        match &self.comp {
            Compensator::F32(_, s) => f64::from(s.w_h()),
            Compensator::F64(_, s) => s.w_h(),
        }
    }

    /// The coefficients in use, eq. (4): `{"a": 1/V, "b": µm/V, "c": µm/V, "alpha", "beta",
    /// "gamma"}` (as float64; the f32 values for a float32 block).
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let [a, b, c, beta, gamma] = self.coefficients64();
        let d = PyDict::new(py);
        for (name, v) in [
            ("a", a),
            ("b", b),
            ("c", c),
            ("alpha", a),
            ("beta", beta),
            ("gamma", gamma),
        ] {
            d.set_item(name, v)?;
        }
        Ok(d)
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}
