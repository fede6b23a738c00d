//! The MIIC paper's data-based design (ilc::design, design time, f64): the ETFE and the
//! feed-forward decoupler (DFDC, eqs. (14)–(23)), and the MIIC iteration (eqs. (12)–(13)).

use crate::arrays::{value_error, vec_f64};
use ilc::design::{dfdc, miic};
use num_complex::Complex;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn to_numpy<'py>(py: Python<'py>, v: &[Complex<f64>]) -> Bound<'py, PyArray1<Complex64>> {
    v.iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// The empirical transfer-function estimate `P̂(k) = OUT(k)/IN(k)` (eqs. (14)–(15) of the
/// MIIC paper), `k = 0 … N−1`, `OUT`, `IN` the N-point DFTs (`X(k) = Σ x(n) e^{−j2πkn/N}`,
/// numpy.fft.fft's convention) of the records `out` and `input` (same length N; units: out
/// per input). Bin k is at `k·fs/N` Hz. Raises ValueError for unequal lengths, an empty
/// record, or an input bin that is exactly zero.
#[pyfunction]
#[pyo3(signature = (out, input))]
pub fn etfe<'py>(
    py: Python<'py>,
    out: &Bound<'py, PyAny>,
    input: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let (o, i) = (vec_f64(py, out, "out")?, vec_f64(py, input, "input")?);
    let p = py.detach(|| dfdc::etfe(&o, &i)).map_err(value_error)?;
    Ok(to_numpy(py, &p))
}

/// The decoupler ETFE `D̂(k) = P̂_cross(k)/P̂_direct(k)` (eq. (16) for equal PRBS inputs):
/// `direct_out`/`direct_in` from the run exciting this axis, `cross_out`/`cross_in` from the
/// run exciting the other axis, both outputs measured on this axis (same length N).
/// Raises ValueError for unequal lengths or a zero bin.
#[pyfunction]
#[pyo3(signature = (direct_out, direct_in, cross_out, cross_in))]
pub fn decoupler_etfe<'py>(
    py: Python<'py>,
    direct_out: &Bound<'py, PyAny>,
    direct_in: &Bound<'py, PyAny>,
    cross_out: &Bound<'py, PyAny>,
    cross_in: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let r = [
        vec_f64(py, direct_out, "direct_out")?,
        vec_f64(py, direct_in, "direct_in")?,
        vec_f64(py, cross_out, "cross_out")?,
        vec_f64(py, cross_in, "cross_in")?,
    ];
    let d = py
        .detach(|| dfdc::decoupler_etfe(&r[0], &r[1], &r[2], &r[3]))
        .map_err(value_error)?;
    Ok(to_numpy(py, &d))
}

/// The `m`-tap DFDC FIR of eqs. (19)–(23): `h(n) = w(n)·d((n − m/2) mod N)`, `n = 0 … m−1`,
/// `d` the inverse DFT of `d_hat` (eq. (19), N bins, conjugate-symmetric), `w` the periodic
/// Hann window of length m, `w(n) = ½(1 − cos 2πn/m)`. Approximates `z^{−m/2}·D` (the
/// anticausal part of D kept by the delay). Default m = 60 (the paper). Raises ValueError for
/// `N < m`, `m = 0`, or a non-finite bin.
#[pyfunction]
#[pyo3(signature = (d_hat, m = 60))]
pub fn decoupler_fir<'py>(
    py: Python<'py>,
    d_hat: &Bound<'py, PyAny>,
    m: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let np = py.import("numpy")?;
    let a = np
        .getattr("ascontiguousarray")?
        .call1((d_hat, np.getattr("complex128")?))
        .map_err(|e| PyValueError::new_err(format!("d_hat is not an array of numbers: {e}")))?;
    let a = a
        .cast_into::<PyArray1<Complex64>>()
        .map_err(|_| PyValueError::new_err("d_hat must be a 1-D array of complex numbers"))?;
    let ro = a.try_readonly()?;
    debug_assert_eq!(ro.len(), ro.as_slice().map_or(0, <[Complex64]>::len));
    let d: Vec<Complex<f64>> = ro
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("d_hat: {e}")))?
        .iter()
        .map(|z| Complex::new(z.re, z.im))
        .collect();
    let h = py
        .detach(|| dfdc::windowed_fir_taps(&d, m))
        .map_err(value_error)?;
    Ok(h.into_pyarray(py))
}

/// Synchronous averaging: the mean of `periods` consecutive periods (`period` samples each) of
/// `record`, after skipping `skip` periods (noise power per period drops by 1/periods, the
/// periodic steady state is unchanged). Raises ValueError if the record is too short.
#[pyfunction]
#[pyo3(signature = (record, period, skip, periods))]
pub fn synchronous_average<'py>(
    py: Python<'py>,
    record: &Bound<'py, PyAny>,
    period: usize,
    skip: usize,
    periods: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let r = vec_f64(py, record, "record")?;
    // checked here: the library computes `period · (skip + periods)` unchecked (it wraps for
    // absurd arguments, and would then allocate `period` samples)
    let need = skip
        .checked_add(periods)
        .and_then(|n| n.checked_mul(period));
    if need.is_none_or(|n| n > r.len()) {
        return Err(PyValueError::new_err(format!(
            "record has {} samples, needs period · (skip + periods) = {period} · ({skip} + {periods})",
            r.len()
        )));
    }
    let a = dfdc::synchronous_average(&r, period, skip, periods).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// One MIIC iteration (eqs. (12)–(13) of the MIIC paper, after Kim & Zou; ilc::design::miic):
/// from the desired trajectory `r` (one period, P samples, µm), the previous trial's input
/// `u_prev` and measured output `out_prev` over its last **two** periods (2P samples each,
/// period-aligned), the next input `u_k` (one period).
///
/// Eq. (12): `u_k(jω) = u_{k−1}(jω)/out_{k−1}(jω) · r(jω)` at every harmonic bin m (the
/// 2P-point DFTs of the Hann-windowed records at the even bin 2m: the exact inverse response
/// at the harmonic m/(P T)) that is below `f_max_hz` (Hz, default 1 kHz) and whose
/// noise-to-signal ratio `noise_rms·√(Σw²)/|R(m)|` is below `nsr_limit` (eq. (13), default
/// 1 − √2/2); every other bin takes the iteration-0 value `α r(jω)`. `fs_hz`: sample rate
/// (Hz); `noise_rms`: the sensor noise rms (µm).
///
/// Returns a dict: `u` (the new input, P samples), `bins_updated`, `bins_total`.
/// The first trial's input is `u_0 = α r` (`alpha` default 1).
/// Raises ValueError with the library's message for bad lengths or settings.
#[pyfunction]
#[pyo3(signature = (r, u_prev, out_prev, fs_hz, noise_rms = 0.0, alpha = 1.0, f_max_hz = 1000.0, nsr_limit = miic::NSR_LIMIT))]
#[allow(clippy::too_many_arguments)]
pub fn miic_update<'py>(
    py: Python<'py>,
    r: &Bound<'py, PyAny>,
    u_prev: &Bound<'py, PyAny>,
    out_prev: &Bound<'py, PyAny>,
    fs_hz: f64,
    noise_rms: f64,
    alpha: f64,
    f_max_hz: f64,
    nsr_limit: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = miic::MiicConfig {
        alpha,
        fs_hz,
        f_max_hz,
        noise_rms,
        nsr_limit,
    };
    let r = vec_f64(py, r, "r")?;
    let u = vec_f64(py, u_prev, "u_prev")?;
    let y = vec_f64(py, out_prev, "out_prev")?;
    let up = py
        .detach(|| miic::update(&cfg, &r, &u, &y))
        .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("u", up.u_ff.into_pyarray(py))?;
    d.set_item("bins_updated", up.bins_updated)?;
    d.set_item("bins_total", up.bins_total)?;
    Ok(d)
}

/// One period (`2^bits − 1` samples) of a ±`amplitude` maximal-length sequence (Fibonacci
/// LFSR, Xilinx XAPP052 taps, all-ones seed; ilc::design::prbs::mls): the white-spectrum PRBS
/// of the two-run ETFE experiment (Fig. 3 of the MIIC paper). Every nonzero DFT bin of one
/// period has the same magnitude, so no ETFE bin is zero. `bits` ∈ {8, 10, 12, 14, 16};
/// `amplitude` > 0 (the input's unit). Raises ValueError otherwise.
#[pyfunction]
#[pyo3(signature = (bits, amplitude = 1.0))]
pub fn prbs<'py>(
    py: Python<'py>,
    bits: u32,
    amplitude: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(ilc::design::prbs::mls(bits, amplitude)
        .map_err(value_error)?
        .into_pyarray(py))
}
