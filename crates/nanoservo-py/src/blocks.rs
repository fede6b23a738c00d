//! The run-time blocks of `afc-core` on numpy arrays, in the firmware's `f32` or in `f64`.
//!
//! Each Python object holds the block's coefficients and its state; `process(x)` runs the
//! library's own tick over the samples of `x` (the state persists between calls) and
//! `reset()` puts the state back at rest. Coefficients are given and validated in `f64`
//! (the library's constructors, their messages as `ValueError`), then rounded once to `f32`
//! for a `float32` block: how the firmware receives host-designed coefficients.

use crate::arrays::{map_samples, parse_dtype, value_error, vec_f64, Float};
use afc_core::{Df2tState, FilterError, FirState, SosState};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A block's state and coefficients behind one interface: `run` filters a block of samples.
trait Run<F>: Send + Sync {
    /// Filters `x` into `y` (same length), the state carried over from the last call.
    fn run(&mut self, x: &[F], y: &mut [F]);
    /// Back to the rest state.
    fn reset(&mut self);
}

/// A block in the arithmetic chosen at construction.
enum Engine {
    F32(Box<dyn Run<f32>>),
    F64(Box<dyn Run<f64>>),
}

impl Engine {
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Self::F32(r) => map_samples::<f32>(py, x, |x, y| r.run(x, y))?.into_any(),
            Self::F64(r) => map_samples::<f64>(py, x, |x, y| r.run(x, y))?.into_any(),
        })
    }

    fn reset(&mut self) {
        match self {
            Self::F32(r) => r.reset(),
            Self::F64(r) => r.reset(),
        }
    }
}

struct BiquadRun<F> {
    coefficients: afc_core::Biquad<F>,
    state: Df2tState<F>,
}

impl<F: afc_core::Sample + Send + Sync> Run<F> for BiquadRun<F> {
    fn run(&mut self, x: &[F], y: &mut [F]) {
        self.coefficients.process_block(&mut self.state, x, y);
    }
    fn reset(&mut self) {
        self.state.reset();
    }
}

struct SosRun<F, const N: usize> {
    cascade: afc_core::SosCascade<F, N>,
    state: SosState<F, N>,
}

impl<F: afc_core::Sample + Send + Sync, const N: usize> Run<F> for SosRun<F, N> {
    fn run(&mut self, x: &[F], y: &mut [F]) {
        self.cascade.process_block(&mut self.state, x, y);
    }
    fn reset(&mut self) {
        self.state.reset();
    }
}

struct FirRun<F, const N: usize> {
    fir: afc_core::Fir<F, N>,
    state: FirState<F, N>,
}

impl<F: afc_core::Sample + Send + Sync, const N: usize> Run<F> for FirRun<F, N> {
    fn run(&mut self, x: &[F], y: &mut [F]) {
        for (y, &x) in y.iter_mut().zip(x) {
            *y = self.fir.process(&mut self.state, x);
        }
    }
    fn reset(&mut self) {
        self.state.reset();
    }
}

/// The first of `values` that does not fit `f32` (finite in `f64`, infinite in `f32`).
fn not_f32(values: impl IntoIterator<Item = f64>) -> FilterError {
    let value = values
        .into_iter()
        .find(|&v| !(v as f32).is_finite())
        .unwrap_or(f64::NAN);
    FilterError::NotRepresentable { value }
}

/// `c` (at most 3 values) padded with zeros to 3; `ValueError` if longer.
fn three(c: &[f64], what: &str, names: &str) -> PyResult<[f64; 3]> {
    if c.is_empty() || c.len() > 3 {
        return Err(PyValueError::new_err(format!(
            "{what} must have 1 to 3 coefficients {names}, got {}",
            c.len()
        )));
    }
    let mut out = [0.0; 3];
    for (o, &v) in out.iter_mut().zip(c) {
        *o = v;
    }
    Ok(out)
}

/// The `#[pymethods]` of a block class (a struct with `engine: Engine` and `float: Float`):
/// `process`, `reset` (documented by `reset: "..."`) and the `dtype` getter, then the
/// class's own methods.
macro_rules! block_methods {
    (impl $ty:ident { reset: $reset:literal; $($methods:tt)* }) => {
        #[pymethods]
        impl $ty {
            $($methods)*

            /// Filters the samples of `x` (1-D, converted to the block's dtype) and returns
            /// `y` (same length, the block's dtype). The state carries over from the
            /// previous call.
            fn process<'py>(
                &mut self,
                py: Python<'py>,
                x: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyAny>> {
                self.engine.process(py, x)
            }

            #[doc = $reset]
            fn reset(&mut self) {
                self.engine.reset();
            }

            /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
            #[getter]
            fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                dtype_object(py, self.float)
            }
        }
    };
}

fn dtype_object<'py>(py: Python<'py>, f: Float) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?.getattr("dtype")?.call1((f.name(),))
}

/// One second-order section `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
///
/// Sign convention of the papers (and of `scipy.signal.lfilter`): a1, a2 are *added* in the
/// denominator, `y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2]`.
/// `b = [b0, b1, b2]`, `a = [a0, a1, a2]` (all divided by a0; shorter lists are padded
/// with zeros), dimensionless; the signal keeps the unit of the input. `dtype` is
/// `numpy.float32` (the firmware's arithmetic: coefficients rounded once to f32 after the
/// division by a0) or `numpy.float64` (default). Runs afc_core's transposed direct form II.
///
/// Non-finite samples (the library's policy): a NaN/inf input counts as 0; if the state
/// would overflow, it is reset and 0 is output for that sample.
///
/// Raises ValueError for a NaN/inf coefficient, a0 = 0, or a coefficient not finite in f32.
#[pyclass(module = "nanoservo")]
pub struct Biquad {
    engine: Engine,
    b: [f64; 3],
    a: [f64; 3],
    float: Float,
}

block_methods! {
impl Biquad {
    reset: "Puts the state back at rest (zero).";
    #[new]
    #[pyo3(signature = (b, a, dtype = None))]
    fn new(
        py: Python<'_>,
        b: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let b = three(&vec_f64(py, b, "b")?, "b", "[b0, b1, b2]")?;
        let a = three(&vec_f64(py, a, "a")?, "a", "[a0, a1, a2]")?;
        let bq = afc_core::Biquad::<f64>::new(b, a).map_err(value_error)?;
        let state = Df2tState::default();
        let (engine, b, a) = match float {
            Float::F64 => (
                Engine::F64(Box::new(BiquadRun {
                    coefficients: bq,
                    state,
                })),
                bq.b(),
                bq.a(),
            ),
            Float::F32 => {
                let c = bq
                    .cast::<f32>()
                    .ok_or_else(|| value_error(not_f32(bq.b().into_iter().chain(bq.a()))))?;
                (
                    Engine::F32(Box::new(BiquadRun {
                        coefficients: c,
                        state: Df2tState::default(),
                    })),
                    c.b().map(f64::from),
                    c.a().map(f64::from),
                )
            }
        };
        Ok(Self {
            engine,
            b,
            a,
            float,
        })
    }

    /// Numerator `[b0, b1, b2]` as run (after the division by a0; rounded to f32 for a
    /// float32 block), as float64.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.b.to_vec().into_pyarray(py)
    }

    /// Denominator `[1, a1, a2]` as run, as float64.
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.a.to_vec().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Biquad(b={:?}, a={:?}, dtype={})",
            self.b,
            self.a,
            self.float.name()
        )
    }
}
}

/// Builds the cascade with capacity `N` (the smallest power of two that holds the sections:
/// the unused capacity runs identity sections, `y = x` exactly).
fn cascade<const N: usize>(
    gain: f64,
    sections: &[afc_core::Biquad<f64>],
    float: Float,
) -> Result<(Engine, Vec<[f64; 6]>), FilterError> {
    let c = afc_core::SosCascade::<f64, N>::from_sections(gain, sections)?;
    let rows = |s: &[afc_core::Biquad<f64>]| -> Vec<[f64; 6]> {
        s.iter()
            .take(c.len())
            .map(|q| {
                let (b, a) = (q.b(), q.a());
                [b[0], b[1], b[2], a[0], a[1], a[2]]
            })
            .collect()
    };
    Ok(match float {
        Float::F64 => (
            Engine::F64(Box::new(SosRun {
                cascade: c,
                state: SosState::default(),
            })),
            rows(c.sections()),
        ),
        Float::F32 => {
            let c32 = c.cast::<f32, N>().ok_or_else(|| {
                not_f32(
                    c.sections()
                        .iter()
                        .flat_map(|q| q.b().into_iter().chain(q.a())),
                )
            })?;
            let widened: Vec<afc_core::Biquad<f64>> = c32
                .sections()
                .iter()
                .filter_map(|q| q.cast::<f64>())
                .collect();
            (
                Engine::F32(Box::new(SosRun {
                    cascade: c32,
                    state: SosState::default(),
                })),
                rows(&widened),
            )
        }
    })
}

/// Sections `[b0, b1, b2, a0, a1, a2]` as a float64 numpy array of shape (n, 6).
fn sos_rows<'py>(py: Python<'py>, sections: &[[f64; 6]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = sections.iter().flatten().copied().collect();
    flat.into_pyarray(py).reshape([sections.len(), 6])
}

/// Largest number of sections of a [`SosCascade`].
pub const MAX_SECTIONS: usize = 32;

/// A cascade of second-order sections, `H(z) = gain · Π_i H_i(z)`, run by afc_core's
/// SosCascade (transposed direct form II per section, the gain folded into the first
/// section's numerator).
///
/// `sos`: array of shape (n, 6), rows `[b0, b1, b2, a0, a1, a2]` in the sign convention of
/// Biquad (the layout of `scipy.signal.sosfilt`), n ≤ 32; `gain` (dimensionless) multiplies
/// the cascade. `dtype`: numpy.float32 (the firmware's arithmetic) or numpy.float64.
/// Non-finite policy as Biquad's, for the cascade as a whole.
///
/// Raises ValueError for a bad shape, a NaN/inf coefficient, a0 = 0, more than 32 sections
/// or a coefficient not finite in f32.
#[pyclass(module = "nanoservo")]
pub struct SosCascade {
    engine: Engine,
    sections: Vec<[f64; 6]>,
    float: Float,
}

block_methods! {
impl SosCascade {
    reset: "Puts every section's state back at rest.";
    #[new]
    #[pyo3(signature = (sos, dtype = None, gain = 1.0))]
    fn new(
        py: Python<'_>,
        sos: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
        gain: f64,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let np = py.import("numpy")?;
        let arr = np
            .getattr("ascontiguousarray")?
            .call1((sos, numpy::dtype::<f64>(py)))
            .map_err(|e| PyValueError::new_err(format!("sos is not an array of numbers: {e}")))?;
        let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
        let rows = match shape.as_slice() {
            [n, 6] => *n,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "sos must have shape (n, 6), rows [b0, b1, b2, a0, a1, a2], got {shape:?}"
                )))
            }
        };
        if rows > MAX_SECTIONS {
            return Err(value_error(FilterError::TooManySections {
                sections: rows,
                capacity: MAX_SECTIONS,
            }));
        }
        let arr = arr.cast_into::<PyArray2<f64>>()?;
        let ro = arr.try_readonly()?;
        debug_assert_eq!(ro.len(), rows * 6);
        let flat = ro
            .as_slice()
            .map_err(|e| PyValueError::new_err(format!("sos: {e}")))?;
        let mut sections = Vec::with_capacity(rows);
        for (i, r) in flat.chunks_exact(6).enumerate() {
            let (b, a) = r.split_at(3);
            let bq = afc_core::Biquad::new(three(b, "b", "")?, three(a, "a", "")?)
                .map_err(|e| PyValueError::new_err(format!("section {i}: {e}")))?;
            sections.push(bq);
        }
        let (engine, sections) = cascade_of(gain, &sections, float).map_err(value_error)?;
        Ok(Self {
            engine,
            sections,
            float,
        })
    }

    /// The sections as run, shape (n, 6), rows `[b0, b1, b2, 1, a1, a2]` (the gain folded
    /// into the first; rounded to f32 for a float32 block), as float64.
    #[getter]
    fn sos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        sos_rows(py, &self.sections)
    }

    fn __repr__(&self) -> String {
        format!(
            "SosCascade(<{} sections>, dtype={})",
            self.sections.len(),
            self.float.name()
        )
    }
}
}

/// Largest number of taps of a [`Fir`].
pub const MAX_TAPS: usize = 1024;

fn fir<const N: usize>(taps: &[f64], float: Float) -> Result<(Engine, Vec<f64>), FilterError> {
    let mut padded = [0.0; N];
    for (p, &t) in padded.iter_mut().zip(taps) {
        *p = t;
    }
    let f = afc_core::Fir::<f64, N>::new(padded)?;
    Ok(match float {
        Float::F64 => (
            Engine::F64(Box::new(FirRun {
                fir: f,
                state: FirState::default(),
            })),
            taps.to_vec(),
        ),
        Float::F32 => {
            if let Some(&value) = taps.iter().find(|&&t| !(t as f32).is_finite()) {
                return Err(FilterError::NotRepresentable { value });
            }
            let t32 = padded.map(|t| t as f32);
            let f32_taps = taps.iter().map(|&t| f64::from(t as f32)).collect();
            (
                Engine::F32(Box::new(FirRun {
                    fir: afc_core::Fir::new(t32)?,
                    state: FirState::default(),
                })),
                f32_taps,
            )
        }
    })
}

/// A finite impulse response filter `H(z) = h0 + h1 z^-1 + … + h_{n-1} z^-(n-1)`, run by
/// afc_core's Fir (`y[k] = Σ_i h_i x[k-i]`, newest sample first).
///
/// `taps`: 1 to 1024 dimensionless taps, `h0` first (the convention of
/// `scipy.signal.lfilter(taps, 1, x)`). `dtype`: numpy.float32 (the firmware's arithmetic)
/// or numpy.float64. A NaN/inf input is stored as 0; an overflowing sum resets the delay line
/// and outputs 0.
///
/// Raises ValueError for no taps, more than 1024, a NaN/inf tap, or a tap not finite in f32.
#[pyclass(module = "nanoservo")]
pub struct Fir {
    engine: Engine,
    taps: Vec<f64>,
    float: Float,
}

block_methods! {
impl Fir {
    reset: "Clears the delay line (all zero).";
    #[new]
    #[pyo3(signature = (taps, dtype = None))]
    fn new(
        py: Python<'_>,
        taps: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let taps = vec_f64(py, taps, "taps")?;
        if taps.is_empty() || taps.len() > MAX_TAPS {
            return Err(PyValueError::new_err(format!(
                "taps must have 1 to {MAX_TAPS} values, got {}",
                taps.len()
            )));
        }
        if let Some(index) = taps.iter().position(|t| !t.is_finite()) {
            return Err(value_error(FilterError::NonFinite {
                what: "taps",
                index,
            }));
        }
        // capacity: the smallest power of two ≥ 4 that holds the taps; the padding taps are
        // zero and come last, so they add exact zeros to the sum.
        let built = match taps.len() {
            0..=4 => fir::<4>(&taps, float),
            5..=8 => fir::<8>(&taps, float),
            9..=16 => fir::<16>(&taps, float),
            17..=32 => fir::<32>(&taps, float),
            33..=64 => fir::<64>(&taps, float),
            65..=128 => fir::<128>(&taps, float),
            129..=256 => fir::<256>(&taps, float),
            257..=512 => fir::<512>(&taps, float),
            _ => fir::<MAX_TAPS>(&taps, float),
        };
        let (engine, taps) = built.map_err(value_error)?;
        Ok(Self {
            engine,
            taps,
            float,
        })
    }

    /// The taps as run (rounded to f32 for a float32 block), `h0` first, as float64.
    #[getter]
    fn taps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.taps.clone().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Fir(<{} taps>, dtype={})",
            self.taps.len(),
            self.float.name()
        )
    }
}
}

/// The cascade of `sections` (gain folded into the first) at the smallest capacity that
/// holds them, in `float`; the sections as run.
fn cascade_of(
    gain: f64,
    sections: &[afc_core::Biquad<f64>],
    float: Float,
) -> Result<(Engine, Vec<[f64; 6]>), FilterError> {
    match sections.len() {
        0..=1 => cascade::<1>(gain, sections, float),
        2 => cascade::<2>(gain, sections, float),
        3..=4 => cascade::<4>(gain, sections, float),
        5..=8 => cascade::<8>(gain, sections, float),
        9..=16 => cascade::<16>(gain, sections, float),
        _ => cascade::<MAX_SECTIONS>(gain, sections, float),
    }
}

/// A general IIR filter or controller `H(z) = num(z^-1) / den(z^-1)`, realized on the host
/// by diso_plant::iir (roots, removal of common pole/zero factors such as a `(1 − z^-1)`
/// shared by num and den, pairing into second-order sections like
/// `scipy.signal.zpk2sos(pairing="nearest")`, integrators as exact `[1, −1, 0]` sections) and
/// run by afc_core's Iir (= SosCascade: transposed direct form II per section, the gain
/// folded into the first section). No root finding at run time.
///
/// `num`, `den`: coefficients in **ascending powers of z^-1** (`den[0] ≠ 0`; the convention
/// of `scipy.signal.lfilter(num, den, x)`), order ≤ 32 after trailing zeros are dropped;
/// dimensionless (the output keeps the input's unit times the filter's gain unit).
/// `dtype`: numpy.float32 (the firmware's arithmetic: the realized sections rounded once to
/// f32) or numpy.float64 (default). Non-finite policy as SosCascade's.
///
/// Raises ValueError with the library's message for empty/non-finite coefficients,
/// `den[0] = 0`, an order above 32, roots that do not converge, or a coefficient not finite in
/// f32.
#[pyclass(module = "nanoservo")]
pub struct Iir {
    engine: Engine,
    sections: Vec<[f64; 6]>,
    design: diso_plant::iir::IirDesign,
    float: Float,
}

block_methods! {
impl Iir {
    reset: "Puts every section's state back at rest.";
    #[new]
    #[pyo3(signature = (num, den, dtype = None))]
    fn new(
        py: Python<'_>,
        num: &Bound<'_, PyAny>,
        den: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let (num, den) = (vec_f64(py, num, "num")?, vec_f64(py, den, "den")?);
        let design = py
            .detach(|| diso_plant::iir::IirDesign::new(&num, &den))
            .map_err(value_error)?;
        let (engine, sections) =
            cascade_of(design.gain(), design.sections(), float).map_err(value_error)?;
        Ok(Self {
            engine,
            sections,
            design,
            float,
        })
    }

    /// The sections as run, shape (n, 6), rows `[b0, b1, b2, 1, a1, a2]` (the gain folded
    /// into the first; rounded to f32 for a float32 block), as float64: `scipy.signal.sosfilt`
    /// of these rows is the same filter.
    #[getter]
    fn sos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        sos_rows(py, &self.sections)
    }

    /// The overall gain `num[first nonzero] / den[0]` of the realization (f64, before it is
    /// folded into the first section).
    #[getter]
    fn gain(&self) -> f64 {
        self.design.gain()
    }

    /// Order of the realized filter, after common pole/zero factors were removed.
    #[getter]
    fn order(&self) -> usize {
        self.design.order()
    }

    /// How many common pole/zero factors were removed (a complex pair counts 2).
    #[getter]
    fn cancelled(&self) -> usize {
        self.design.cancelled()
    }

    /// Largest pole magnitude `|z|` of the realized (reduced) filter, f64 design.
    #[getter]
    fn max_pole_magnitude(&self) -> f64 {
        self.design.max_pole_magnitude()
    }

    fn __repr__(&self) -> String {
        format!(
            "Iir(<order {}, {} sections, {} cancelled>, dtype={})",
            self.design.order(),
            self.sections.len(),
            self.design.cancelled(),
            self.float.name()
        )
    }
}
}
