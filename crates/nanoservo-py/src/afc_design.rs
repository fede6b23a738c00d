//! AFC phase design (AFC-DISO paper, eqs. (15), (20), (21); `diso_plant::afc`), numpy in and
//! out: `θ` of each channel from the discrete frequency responses of the loop.

use crate::arrays::{value_error, vec_f64};
use crate::design::discrete_tf;
use afc_core::FrequencyResponse;
use diso_plant::afc;
use diso_plant::{ContinuousResponse, DiscreteTf, Tf};
use num_complex::Complex;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// One factor of a [`Loop`]: a discrete `num(z^-1)/den(z^-1)`, or a continuous
/// `num(s)/den(s)` evaluated at `s = jω`, `ω = ωT·fs` (a plant without the ZOH half-sample
/// delay, as the papers README evaluates Table 5).
enum Factor {
    Z(DiscreteTf),
    S(Tf, f64),
}

/// A response given as `(num, den)` (ascending powers of z^-1) or as a sum of products
/// `[[factor, ...], ...]`: `Σ_branches Π_factors`, each factor `(num, den)` in z^-1 or
/// `("s", num, den)` in descending powers of s (rad/s), evaluated factor by factor (a
/// high-order loop multiplied out into one polynomial loses its accuracy near the unit
/// circle: the AFC-DISO loop has order 40).
struct Loop(Vec<Vec<Factor>>);

impl FrequencyResponse<f64> for Loop {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        self.0
            .iter()
            .map(|branch| {
                branch.iter().fold(Complex::new(1.0, 0.0), |p, f| {
                    p * match f {
                        Factor::Z(h) => h.freq_response(omega_t),
                        // ω signed: at −ωT this is the conjugate, as for the discrete factors
                        Factor::S(g, fs) => g.response_jw(omega_t * fs),
                    }
                })
            })
            .sum()
    }
}

/// One factor: `(num, den)` in z^-1 or `("s", num, den)` in s.
fn factor(py: Python<'_>, x: &Bound<'_, PyAny>, fs_hz: f64) -> PyResult<Factor> {
    if let Ok((tag, num, den)) = x.extract::<(String, Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
        if tag != "s" {
            return Err(PyValueError::new_err(format!(
                "a continuous factor is (\"s\", num, den), got tag {tag:?}"
            )));
        }
        let g = Tf::new(vec_f64(py, &num, "num")?, vec_f64(py, &den, "den")?)
            .map_err(|e| value_error(format!("invalid model: {e}")))?;
        return Ok(Factor::S(g, fs_hz));
    }
    let (num, den): (Bound<'_, PyAny>, Bound<'_, PyAny>) = x.extract().map_err(|_| {
        PyValueError::new_err("a factor must be (num, den) in z^-1 or (\"s\", num, den) in s")
    })?;
    Ok(Factor::Z(discrete_tf(py, &num, &den, fs_hz)?))
}

/// `what` as a [`Loop`] at `fs_hz` (see there for the two forms).
fn loop_of(py: Python<'_>, what: &str, x: &Bound<'_, PyAny>, fs_hz: f64) -> PyResult<Loop> {
    if let Ok((num, den)) = x.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
        if vec_f64(py, &num, "num").is_ok() && vec_f64(py, &den, "den").is_ok() {
            return Ok(Loop(vec![vec![Factor::Z(discrete_tf(
                py, &num, &den, fs_hz,
            )?)]]));
        }
    }
    let branches: Vec<Vec<Bound<'_, PyAny>>> = x.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what} must be (num, den) or a list of branches [[factor, ...], ...]"
        ))
    })?;
    let mut out = Vec::with_capacity(branches.len());
    for b in &branches {
        out.push(
            b.iter()
                .map(|f| factor(py, f, fs_hz))
                .collect::<PyResult<Vec<_>>>()?,
        );
    }
    Ok(Loop(out))
}

/// `ωT = 2π f / fs` (rad/sample) of every frequency in `freqs_hz` (finite, in [0, fs/2]).
fn omegas(py: Python<'_>, freqs_hz: &Bound<'_, PyAny>, fs_hz: f64) -> PyResult<Vec<f64>> {
    let f = vec_f64(py, freqs_hz, "freqs_hz")?;
    if let Some(v) = f
        .iter()
        .find(|v| !v.is_finite() || **v < 0.0 || **v > fs_hz / 2.0)
    {
        return Err(PyValueError::new_err(format!(
            "freqs_hz must be finite and in [0, fs_hz/2] = [0, {}], got {v}",
            fs_hz / 2.0
        )));
    }
    Ok(f.iter()
        .map(|f| core::f64::consts::TAU * f / fs_hz)
        .collect())
}

fn degrees<'py>(py: Python<'py>, rad: impl Iterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    rad.map(f64::to_degrees)
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// Eq. (15) as printed (previous scheme, one bank at the common controller input):
/// `θ_i = −∠[L_tp/(1 + L_tp)](e^{−jω_i T})`, which equals `∠T(e^{jω_i T})`,
/// `T = L_tp/(1 + L_tp)` the complementary sensitivity (and the optimal θ of that injection
/// point). `l_tp`: the total open loop `L_tp = L_lp + L_up` (negative feedback) at `fs_hz`
/// (Hz), as `(num, den)` in ascending powers of z^-1 or as branches of factors
/// `[[factor, ...], ...]` (`Σ Π`, e.g. `[[C_mlp, N_lp, P_lp], [C_mup, N_up, P_up]]`), each
/// factor `(num, den)` in z^-1 or `("s", num, den)` in descending powers of s (rad/s,
/// evaluated at `s = j2πf`: a continuous plant without the ZOH delay);
/// `freqs_hz`: the channels' frequencies (Hz, in [0, fs/2]). Returns θ in **degrees**, in
/// (−180, 180], one per frequency (a phase lag is negative, as in Table 5).
#[pyfunction]
#[pyo3(signature = (l_tp, fs_hz, freqs_hz))]
pub fn afc_theta_eq15<'py>(
    py: Python<'py>,
    l_tp: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let l = loop_of(py, "l_tp", l_tp, fs_hz)?;
    let w = omegas(py, freqs_hz, fs_hz)?;
    Ok(degrees(py, w.iter().map(|&w| afc::theta_eq15(&l, w))))
}

/// Eqs. (20)/(21) as printed (proposed scheme, one bank per actuator):
/// `θ_i = −∠[P_d/(1 + L_own)](e^{−jω_i T})` = `∠[P_d/(1 + L_own)](e^{jω_i T})`, with
/// `plant` the actuator's discretized plant `P_dlp` (or `P_dup`) and `l_own` its own open
/// loop `L_lp` (or `L_up`) at `fs_hz`, each `(num, den)` (ascending powers of z^-1) or
/// branches of factors as in afc_theta_eq15. Returns θ in degrees, one per frequency of
/// `freqs_hz` (Hz).
///
/// Note (diso_plant::afc): this is not the path of either injection point of the MISO loop;
/// use afc_theta_for_path with the path your injection point calls for.
#[pyfunction]
#[pyo3(signature = (plant, l_own, fs_hz, freqs_hz))]
pub fn afc_theta_eq20<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyAny>,
    l_own: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = loop_of(py, "plant", plant, fs_hz)?;
    let l = loop_of(py, "l_own", l_own, fs_hz)?;
    let w = omegas(py, freqs_hz, fs_hz)?;
    Ok(degrees(py, w.iter().map(|&w| afc::theta_eq20(&p, &l, w))))
}

/// The optimal phase `θ_i = ∠G(e^{jω_i T})` (degrees, in (−180, 180]) of a channel whose
/// output reaches `−e` through the path `G` (at `fs_hz`; `(num, den)` in ascending powers
/// of z^-1 or branches of factors as in afc_theta_eq15): the channel converges for small λ iff `cos(θ − ∠G) > 0`, best damped at
/// `θ = ∠G` (derivation in diso_plant::afc).
#[pyfunction]
#[pyo3(signature = (path, fs_hz, freqs_hz))]
pub fn afc_theta_for_path<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let g = loop_of(py, "path", path, fs_hz)?;
    let w = omegas(py, freqs_hz, fs_hz)?;
    Ok(degrees(py, w.iter().map(|&w| afc::theta_for_path(&g, w))))
}

/// `θ − ∠G(e^{jω_i T})` wrapped to [−180, 180) degrees for the channels at `freqs_hz` (Hz)
/// with phases `thetas_deg` (degrees) and path `G` (as afc_theta_for_path's): a channel converges (small λ) iff `|mismatch| < 90°`.
#[pyfunction]
#[pyo3(signature = (path, fs_hz, freqs_hz, thetas_deg))]
pub fn afc_phase_mismatch<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    fs_hz: f64,
    freqs_hz: &Bound<'py, PyAny>,
    thetas_deg: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let g = loop_of(py, "path", path, fs_hz)?;
    let w = omegas(py, freqs_hz, fs_hz)?;
    let t = vec_f64(py, thetas_deg, "thetas_deg")?;
    if t.len() != w.len() {
        return Err(PyValueError::new_err(format!(
            "freqs_hz and thetas_deg must have the same length, got {} and {}",
            w.len(),
            t.len()
        )));
    }
    Ok(degrees(
        py,
        w.iter()
            .zip(&t)
            .map(|(&w, t)| afc::phase_mismatch(&g, w, t.to_radians())),
    ))
}

/// The period `M` (samples) of which every frequency of `freqs_hz` (Hz, in (0, fs/2)) is a
/// whole harmonic at `fs_hz`, and the harmonics: `(M, [h_i])` with `f_i = h_i·fs/M`
/// (diso_plant::afc::period_of: the smallest `M ≤ 2^28`, integers within 1e-9 relative).
/// Raises ValueError if there is no such period.
#[pyfunction]
#[pyo3(signature = (freqs_hz, fs_hz))]
pub fn afc_period(
    py: Python<'_>,
    freqs_hz: &Bound<'_, PyAny>,
    fs_hz: f64,
) -> PyResult<(u32, Vec<u32>)> {
    let f = vec_f64(py, freqs_hz, "freqs_hz")?;
    afc::period_of(&f, fs_hz).map_err(value_error)
}
