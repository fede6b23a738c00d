//! numpy in and out: the float type a block runs in, 1-D array conversion, error mapping.

use numpy::{Element, IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The arithmetic a run-time block runs in: the firmware's `f32` or `f64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Float {
    /// single precision (the Cortex-M4F firmware's arithmetic)
    F32,
    /// double precision
    F64,
}

impl Float {
    /// The numpy dtype name, `"float32"` / `"float64"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "float32",
            Self::F64 => "float64",
        }
    }
}

/// `dtype` as given by Python: `None` (float64), `np.float32`/`np.float64`, a numpy dtype,
/// or a string numpy understands (`"float32"`, `"f4"`) or `"f32"`/`"f64"`.
pub fn parse_dtype(py: Python<'_>, dtype: Option<&Bound<'_, PyAny>>) -> PyResult<Float> {
    let Some(dtype) = dtype else {
        return Ok(Float::F64);
    };
    if dtype.is_none() {
        return Ok(Float::F64);
    }
    if let Ok(s) = dtype.extract::<String>() {
        match s.as_str() {
            "f32" => return Ok(Float::F32),
            "f64" => return Ok(Float::F64),
            _ => {}
        }
    }
    let np = py.import("numpy")?;
    let bad = || {
        PyValueError::new_err(format!(
            "dtype {} is not supported: use numpy.float32 or numpy.float64",
            dtype
                .repr()
                .map_or_else(|_| "?".to_string(), |r| r.to_string())
        ))
    };
    let d = np.getattr("dtype")?.call1((dtype,)).map_err(|_| bad())?;
    if d.eq(np.getattr("float32")?)? {
        Ok(Float::F32)
    } else if d.eq(np.getattr("float64")?)? {
        Ok(Float::F64)
    } else {
        Err(bad())
    }
}

/// `x` as a contiguous 1-D array of `F` (converted by `numpy.ascontiguousarray`, so a list or
/// an array of another dtype is accepted); `ValueError` naming `what` for any other shape.
pub fn array1<'py, F: Element>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArray1<F>>> {
    let np = py.import("numpy")?;
    let a = np
        .getattr("ascontiguousarray")?
        .call1((x, numpy::dtype::<F>(py)))
        .map_err(|e| PyValueError::new_err(format!("{what} is not an array of numbers: {e}")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} must be 1-D, got shape {shape:?}"
        )));
    }
    Ok(a.cast_into::<PyArray1<F>>()?)
}

/// Runs `f` on the samples of `x` (1-D, converted to `F`) with the GIL released, and returns
/// its output as a new numpy array of the same length.
pub fn map_samples<'py, F: Element + Copy + Default + Send + Sync>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    f: impl FnOnce(&[F], &mut [F]) + Send,
) -> PyResult<Bound<'py, PyArray1<F>>> {
    let a = array1::<F>(py, x, "x")?;
    let ro = a.try_readonly()?;
    let xs = ro
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("x: {e}")))?;
    debug_assert_eq!(xs.len(), ro.len());
    let mut y = vec![F::default(); xs.len()];
    py.detach(|| f(xs, &mut y));
    Ok(y.into_pyarray(py))
}

/// A sequence of numbers (list, tuple, 1-D array) as `Vec<f64>`; `ValueError` naming `what`.
pub fn vec_f64(py: Python<'_>, x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let a = array1::<f64>(py, x, what)?;
    let v = a.try_readonly()?.as_slice().map(<[f64]>::to_vec);
    v.map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// Any `Display` error as a `ValueError` with the same one-line message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string().replace('\n', " "))
}
