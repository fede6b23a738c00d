//! Design and analysis (`f64`, design time): the notch of `nanoservo design notch`, the
//! discretizations of `diso_plant::c2d`, frequency response, margins and sensitivity peak
//! from `diso_plant::analysis`, and `nanoservo analyze c2d`.

use crate::arrays::{value_error, vec_f64};
use afc_core::FrequencyResponse;
use diso_plant::stability::{argument_principle_count, ClosedLoopStability, PoleCount};
use diso_plant::{analysis, c2d as dc2d, DiscreteSs, DiscreteTf, PlantError, Tf};
use num_complex::Complex;
use numpy::{Complex64, IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A plant error with the CLI's prefix (`nanoservo: error: invalid model: …`).
fn model_error(e: PlantError) -> PyErr {
    value_error(format!("invalid model: {e}"))
}

fn positive(what: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be positive and finite, got {v}"
        )))
    }
}

/// The discrete transfer function `num(z^-1) / den(z^-1)` (ascending powers of z^-1) at
/// `fs_hz`.
pub fn discrete_tf(
    py: Python<'_>,
    num: &Bound<'_, PyAny>,
    den: &Bound<'_, PyAny>,
    fs_hz: f64,
) -> PyResult<DiscreteTf> {
    let fs_hz = positive("fs_hz", fs_hz)?;
    DiscreteTf::new(
        vec_f64(py, num, "num")?,
        vec_f64(py, den, "den")?,
        1.0 / fs_hz,
    )
    .map_err(model_error)
}

/// Two float64 arrays: `(b, a)`, `(num, den)`, `(mag_db, phase_deg)`.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn pair<'py>(py: Python<'py>, a: Vec<f64>, b: Vec<f64>) -> ArrayPair<'py> {
    (a.into_pyarray(py), b.into_pyarray(py))
}

/// Matched-z notch `(s² + 2 ζ_num ω0 s + ω0²) / (s² + 2 ζ_den ω0 s + ω0²)`, `ω0 = 2π f0`,
/// discretized at `fs_hz` with the DC gain matched to 1: the numbers of
/// `nanoservo design notch --json`.
///
/// Returns `(b, a)`: `b = [b0, b1, b2]`, `a = [1, a1, a2]` of
/// `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)` (a1, a2 added: the convention
/// of scipy.signal.lfilter). `fs_hz`, `f0_hz` in Hz; ζ dimensionless.
///
/// Raises ValueError with the CLI's message for f0 ≥ fs/2, ζ ≤ 0, non-finite values.
#[pyfunction]
#[pyo3(signature = (fs_hz, f0_hz, zeta_num, zeta_den))]
pub fn design_notch<'py>(
    py: Python<'py>,
    fs_hz: f64,
    f0_hz: f64,
    zeta_num: f64,
    zeta_den: f64,
) -> PyResult<ArrayPair<'py>> {
    // Through the command line's parser and validation (numbers written exactly, `{:?}`),
    // so that the errors are the CLI's messages; the JSON carries every bit
    // (serde_json's float_roundtrip).
    let args = vec![
        "design".to_string(),
        "notch".into(),
        format!("--fs={fs_hz:?}"),
        format!("--f0={f0_hz:?}"),
        format!("--zeta-num={zeta_num:?}"),
        format!("--zeta-den={zeta_den:?}"),
        "--json".into(),
    ];
    let j = crate::scenarios::cli_json(py, args)?;
    let b: Vec<f64> = j.get_item("b")?.extract()?;
    let a: Vec<f64> = j.get_item("a")?.extract()?;
    Ok(pair(py, b, a))
}

/// Discretizes the continuous `G(s) = num(s) / den(s)` (descending powers of s, s in rad/s,
/// proper) at `fs_hz` (diso_plant::c2d).
///
/// - `"zoh"`: exact zero-order hold of the (balanced) controllable realization, then its
///   transfer function (Faddeev–LeVerrier);
/// - `"matched"`: matched pole-zero (`z = e^{sT}`, zeros at s = ∞ to z = −1, the
///   low-frequency gain matched);
/// - `"tustin"`: bilinear `s = K (1 − z^-1)/(1 + z^-1)`, `K = 2 fs`, or pre-warped at
///   `prewarp_hz` (`K = ω_p / tan(ω_p T / 2)`).
///
/// Returns `(num_d, den_d)` in **ascending powers of z^-1**, `den_d[0] = 1` (equal to
/// scipy.signal.cont2discrete's descending powers of z when both have the same length).
/// Raises ValueError for an improper or non-finite model, a bad method, a matched complex
/// pole/zero above Nyquist.
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz, method = "zoh", prewarp_hz = None))]
pub fn c2d<'py>(
    py: Python<'py>,
    num: &Bound<'py, PyAny>,
    den: &Bound<'py, PyAny>,
    fs_hz: f64,
    method: &str,
    prewarp_hz: Option<f64>,
) -> PyResult<ArrayPair<'py>> {
    let fs_hz = positive("fs_hz", fs_hz)?;
    let g = Tf::new(vec_f64(py, num, "num")?, vec_f64(py, den, "den")?).map_err(model_error)?;
    let ts = 1.0 / fs_hz;
    if prewarp_hz.is_some() && method != "tustin" {
        return Err(PyValueError::new_err(format!(
            "prewarp_hz applies to method \"tustin\" only, not \"{method}\""
        )));
    }
    let d = match method {
        "zoh" => dc2d::zoh_balanced(&g.to_state_space(), ts).and_then(|d| d.to_tf()),
        "matched" => g.to_zpk().and_then(|z| dc2d::matched(&z, ts)),
        "tustin" => dc2d::tustin_tf(&g, ts, prewarp_hz),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown method '{other}' (expected zoh, matched or tustin)"
            )))
        }
    }
    .map_err(model_error)?;
    Ok(pair(py, d.num().to_vec(), d.den().to_vec()))
}

/// Frequency response of the discrete `H(z) = num(z^-1) / den(z^-1)` (ascending powers of
/// z^-1) sampled at `fs_hz`, at `freqs_hz` (Hz, any order, 0 ≤ f ≤ fs/2 is the useful
/// range): `(mag_db, phase_deg)`, `20 log10 |H|` in dB and ∠H in degrees, the phase
/// unwrapped from 0 Hz (diso_plant::analysis::bode).
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz, freqs_hz))]
pub fn freqresp<'py>(
    py: Python<'py>,
    num: &Bound<'py, PyAny>,
    den: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<ArrayPair<'py>> {
    let h = discrete_tf(py, num, den, fs_hz)?;
    let f = frequencies(py, freqs_hz)?;
    let b = analysis::bode(&h, fs_hz, &f);
    Ok(pair(py, b.mag_db, b.phase_deg))
}

fn frequencies(py: Python<'_>, freqs_hz: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let f = vec_f64(py, freqs_hz, "freqs_hz")?;
    if let Some(v) = f.iter().find(|v| !v.is_finite() || **v < 0.0) {
        return Err(PyValueError::new_err(format!(
            "freqs_hz must be finite and ≥ 0, got {v}"
        )));
    }
    Ok(f)
}

/// Gain and phase margins of the negative-feedback loop `L(z) = num(z^-1) / den(z^-1)`
/// (ascending powers of z^-1) sampled at `fs_hz` (diso_plant::analysis::margins: a
/// 40 000-point log grid from 1e-5·fs/2 to Nyquist, crossings refined by bisection).
///
/// Returns a dict: `gain_margin_db` (−20 log10 |L| at the phase crossover of smallest |GM|,
/// inf if none), `phase_crossover_hz` (None if none), `phase_margin_deg` (180° + ∠L at the
/// gain crossover of smallest |PM|, in (−180, 180], inf if none), `gain_crossover_hz`,
/// and `phase_crossovers` / `gain_crossovers`: every crossing as `(freq_hz, margin)`.
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz))]
pub fn margins<'py>(
    py: Python<'py>,
    num: &Bound<'py, PyAny>,
    den: &Bound<'py, PyAny>,
    fs_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let l = discrete_tf(py, num, den, fs_hz)?;
    let m = py.detach(|| analysis::margins(&l, fs_hz));
    margins_dict(py, &m)
}

/// The dict of [`margins`] for the library's `Margins`.
pub fn margins_dict<'py>(py: Python<'py>, m: &analysis::Margins) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("gain_margin_db", m.gain_margin_db)?;
    d.set_item("phase_crossover_hz", m.phase_crossover_hz)?;
    d.set_item("phase_margin_deg", m.phase_margin_deg)?;
    d.set_item("gain_crossover_hz", m.gain_crossover_hz)?;
    let list = |c: &[analysis::Crossing]| -> Vec<(f64, f64)> {
        c.iter().map(|c| (c.freq_hz, c.margin)).collect()
    };
    d.set_item("phase_crossovers", list(&m.phase_crossovers))?;
    d.set_item("gain_crossovers", list(&m.gain_crossovers))?;
    Ok(d)
}

/// Peak of the sensitivity `|S| = |1 / (1 + L)|` of the loop `L(z) = num(z^-1) / den(z^-1)`
/// (ascending powers of z^-1, negative feedback) sampled at `fs_hz`, over
/// `[f_lo_hz, f_hi_hz]` (Hz; default 1 Hz to 0.99·fs/2, the band `nanoservo run` uses):
/// `(peak_db, at_hz)` (diso_plant::analysis::sensitivity_peak: a 20 001-point linear grid,
/// refined by golden-section search).
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz, f_lo_hz = 1.0, f_hi_hz = None))]
pub fn sensitivity_peak(
    py: Python<'_>,
    num: &Bound<'_, PyAny>,
    den: &Bound<'_, PyAny>,
    fs_hz: f64,
    f_lo_hz: f64,
    f_hi_hz: Option<f64>,
) -> PyResult<(f64, f64)> {
    let l = discrete_tf(py, num, den, fs_hz)?;
    let hi = f_hi_hz.unwrap_or(0.99 * fs_hz / 2.0);
    for (what, v) in [("f_lo_hz", f_lo_hz), ("f_hi_hz", hi)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "{what} must be finite and ≥ 0, got {v}"
            )));
        }
    }
    Ok(py.detach(|| analysis::sensitivity_peak(&l, fs_hz, f_lo_hz, hi)))
}

/// `H(e^{jωT})` of the discrete `num(z^-1) / den(z^-1)` at `freqs_hz`, complex (no
/// unwrapping): the same evaluation as freqresp, for Nyquist plots.
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz, freqs_hz))]
pub fn nyquist<'py>(
    py: Python<'py>,
    num: &Bound<'py, PyAny>,
    den: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let h = discrete_tf(py, num, den, fs_hz)?;
    let f = frequencies(py, freqs_hz)?;
    let v: Vec<Complex64> = f
        .iter()
        .map(|&f| {
            let c = h.freq_response_hz(f, fs_hz);
            Complex64::new(c.re, c.im)
        })
        .collect();
    Ok(v.into_pyarray(py))
}

/// `nanoservo analyze c2d --json`: discretizes the modal sum `Σ α / (s² + 2 ζ ω0 s + ω0²)`,
/// `ω0 = 2π f0`, at `fs_hz` with `method` (`"zoh"` exact per mode, `"matched"`, `"tustin"`)
/// and returns the CLI's dict `{"freq_hz": [...], "mag_db": [...], "phase_deg": [...]}`
/// (dB, degrees unwrapped from 0 Hz) at `freqs_hz` (Hz).
///
/// `modes`: sequence of `(alpha, zeta, f0_hz)`: α the residue (output unit · s⁻² per
/// input unit), ζ dimensionless, f0 in Hz (the CLI's `--modal A:Z:F0`). The arguments go
/// through the command line's own parser (numbers written exactly), so the validation and
/// the numbers are the CLI's.
#[pyfunction]
#[pyo3(signature = (fs_hz, method, modes, freqs_hz))]
pub fn analyze_c2d<'py>(
    py: Python<'py>,
    fs_hz: f64,
    method: &str,
    modes: Vec<(f64, f64, f64)>,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let modal: Vec<String> = modes
        .iter()
        .map(|(a, z, f)| format!("{a:?}:{z:?}:{f:?}"))
        .collect();
    let freqs: Vec<String> = vec_f64(py, freqs_hz, "freqs_hz")?
        .iter()
        .map(|f| format!("{f:?}"))
        .collect();
    let args = vec![
        "analyze".to_string(),
        "c2d".into(),
        format!("--fs={fs_hz:?}"),
        format!("--method={method}"),
        format!("--modal={}", modal.join(",")),
        format!("--freqs={}", freqs.join(",")),
        "--json".into(),
    ];
    crate::scenarios::cli_json(py, args)
}

/// Closed-loop stability of the negative-feedback loop `L(z) = num(z^-1) / den(z^-1)`
/// (ascending powers of z^-1) sampled at `fs_hz`, by the library's two independent criteria
/// (diso_plant::stability):
/// 1. the eigenvalues of the closed-loop state matrix (the controllable realization of L
///    under unity negative feedback, balanced);
/// 2. the argument principle on the characteristic polynomial `den(z^-1) + num(z^-1)`,
///    evaluated pointwise on the circles `|z| = 1 ∓ 1e-6`.
///
/// Poles within `1e-6` of the unit circle are "marginal". Returns a dict: `verdict`
/// ("stable", "marginal", "unstable", or "unresolved" when the criteria disagree or the
/// contour cannot be resolved), `max_pole` (complex `z` of the largest closed-loop
/// eigenvalue, 0 for a loop without states), `max_pole_magnitude` (`|z|`),
/// `max_pole_hz` (`|∠z|·fs/2π`, Hz), `eigenvalues` (all closed-loop eigenvalues, complex
/// array), `eigenvalue_counts` and `argument_principle_counts` (`(beyond_inner,
/// beyond_outer)`: poles with `|z| > 1 − 1e-6` and `> 1 + 1e-6`; the latter None when the
/// argument principle failed) and `argument_principle_error` (its message, or None).
///
/// Raises ValueError for non-finite coefficients, `den[0] = 0`, or an algebraic loop
/// (`1 + L(∞) = 0`, i.e. `den[0] + num[0] = 0`).
#[pyfunction]
#[pyo3(signature = (num, den, fs_hz))]
pub fn closed_loop_stability<'py>(
    py: Python<'py>,
    num: &Bound<'py, PyAny>,
    den: &Bound<'py, PyAny>,
    fs_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let l = discrete_tf(py, num, den, fs_hz)?;
    let (n, d) = (l.num().to_vec(), l.den().to_vec());
    let (eig, s) = py
        .detach(
            || -> Result<(Vec<Complex<f64>>, ClosedLoopStability), PlantError> {
                let eig = DiscreteSs::from_tf(&l).unity_feedback()?.eigenvalues();
                let chi = move |z: Complex<f64>| {
                    let w = z.inv();
                    let poly = |p: &[f64]| {
                        p.iter()
                            .rev()
                            .fold(Complex::new(0.0, 0.0), |a, &c| a * w + c)
                    };
                    poly(&d) + poly(&n)
                };
                let s = ClosedLoopStability::new(&eig, argument_principle_count(chi));
                Ok((eig, s))
            },
        )
        .map_err(model_error)?;
    let out = PyDict::new(py);
    out.set_item("verdict", s.verdict().name())?;
    out.set_item(
        "max_pole",
        pyo3::types::PyComplex::from_doubles(py, s.max_pole.re, s.max_pole.im),
    )?;
    out.set_item("max_pole_magnitude", s.max_pole_magnitude())?;
    out.set_item(
        "max_pole_hz",
        s.max_pole_angle() * fs_hz / core::f64::consts::TAU,
    )?;
    let eig: Vec<Complex64> = eig.iter().map(|z| Complex64::new(z.re, z.im)).collect();
    out.set_item("eigenvalues", eig.into_pyarray(py))?;
    let counts = |c: &PoleCount| (c.beyond_inner, c.beyond_outer);
    out.set_item("eigenvalue_counts", counts(&s.eigenvalues))?;
    match &s.argument_principle {
        Ok(c) => {
            out.set_item("argument_principle_counts", counts(c))?;
            out.set_item("argument_principle_error", py.None())?;
        }
        Err(e) => {
            out.set_item("argument_principle_counts", py.None())?;
            out.set_item("argument_principle_error", e.to_string())?;
        }
    }
    Ok(out)
}
