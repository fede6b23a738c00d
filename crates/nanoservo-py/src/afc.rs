//! An AFC bank (adaptive feedforward cancellation, eqs. (12)/(13) of the AFC-DISO paper) on
//! numpy arrays: channels designed by `diso_plant::afc::bank_hz`, run by `afc_core::AfcBank`.

use crate::arrays::{map_samples, parse_dtype, value_error, vec_f64, Float};
use afc_core::afc::{AfcChannel as Channel, AfcChannelState};
use afc_core::{AfcBank as Bank, AfcBankState};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Most channels of a bank (the simulator's capacity).
pub const MAX_CHANNELS: usize = sim_harness::run::BANK_CAPACITY;

enum Run {
    F32(
        Box<Bank<f32, MAX_CHANNELS>>,
        Box<AfcBankState<f32, MAX_CHANNELS>>,
    ),
    F64(
        Box<Bank<f64, MAX_CHANNELS>>,
        Box<AfcBankState<f64, MAX_CHANNELS>>,
    ),
}

impl Run {
    /// The bank at rest in `float` (rounded once to f32 for float32).
    fn new(bank: Bank<f64, MAX_CHANNELS>, float: Float) -> PyResult<Self> {
        Ok(match float {
            Float::F64 => Self::F64(Box::new(bank), Box::default()),
            Float::F32 => {
                Self::F32(
                    Box::new(bank.cast().ok_or_else(|| {
                        PyValueError::new_err("a channel constant does not fit f32")
                    })?),
                    Box::default(),
                )
            }
        })
    }
}

/// `ValueError` unless the three per-channel lists have the same length, at most
/// [`MAX_CHANNELS`]; `first` names the first list.
fn same_lengths(n: usize, lambdas: usize, thetas: usize, first: &str) -> PyResult<()> {
    if lambdas != n || thetas != n {
        return Err(PyValueError::new_err(format!(
            "{first}, lambdas and thetas_deg must have the same length, got {n}, {lambdas}, {thetas}"
        )));
    }
    if n > MAX_CHANNELS {
        return Err(PyValueError::new_err(format!(
            "at most {MAX_CHANNELS} channels, got {n}"
        )));
    }
    Ok(())
}

/// A bank of AFC channels, one per frequency: each learns its cosine and sine coefficients
/// `p`, `q` from the error (eqs. (12)/(13), tick constants `λ cos θ`, `λ sin θ` computed on
/// the host) and the bank outputs the sum of the channels' `p cos ωk + q sin ωk`. `freqs_hz` (Hz, each a whole
/// harmonic of a common period at `fs_hz`, at most 32), step sizes `lambdas` (> 0,
/// dimensionless per error unit) and phases `thetas_deg` (degrees), one per channel; the
/// phases of the oscillators are integers (exact period). Leakage 0, no amplitude limit.
/// `dtype`: numpy.float32 (the firmware's arithmetic) or numpy.float64. The LTI equivalent of
/// channel i (eq. (14)): `λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos ωT z^-1 + z^-2)`.
///
/// Raises ValueError with the library's message for a frequency without a common period, a
/// non-positive λ, non-finite values or more than 32 channels.
#[pyclass(module = "nanoservo")]
pub struct AfcBank {
    run: Run,
    float: Float,
}

#[pymethods]
impl AfcBank {
    #[new]
    #[pyo3(signature = (freqs_hz, fs_hz, lambdas, thetas_deg, dtype = None))]
    fn new(
        py: Python<'_>,
        freqs_hz: &Bound<'_, PyAny>,
        fs_hz: f64,
        lambdas: &Bound<'_, PyAny>,
        thetas_deg: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let f = vec_f64(py, freqs_hz, "freqs_hz")?;
        let l = vec_f64(py, lambdas, "lambdas")?;
        let t: Vec<f64> = vec_f64(py, thetas_deg, "thetas_deg")?
            .iter()
            .map(|d| d.to_radians())
            .collect();
        same_lengths(f.len(), l.len(), t.len(), "freqs_hz")?;
        let bank =
            diso_plant::afc::bank_hz::<MAX_CHANNELS>(&f, fs_hz, &l, &t).map_err(value_error)?;
        Ok(Self {
            run: Run::new(bank, float)?,
            float,
        })
    }

    /// A bank from each channel's harmonic `h_i` of the common period `period` (samples,
    /// 3 ≤ M ≤ 2^28; channel i runs at `h_i·fs/M`, ωT = 2π h_i/M rad/sample, 1 ≤ h_i < M/2),
    /// step size `lambdas` (> 0) and phase `thetas_deg` (degrees), one per channel
    /// (diso_plant::afc::channel, then afc_core's AfcBank). `dtype` as the constructor's.
    #[staticmethod]
    #[pyo3(signature = (harmonics, period, lambdas, thetas_deg, dtype = None))]
    fn from_harmonics(
        py: Python<'_>,
        harmonics: Vec<u32>,
        period: u32,
        lambdas: &Bound<'_, PyAny>,
        thetas_deg: &Bound<'_, PyAny>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let l = vec_f64(py, lambdas, "lambdas")?;
        let t = vec_f64(py, thetas_deg, "thetas_deg")?;
        same_lengths(harmonics.len(), l.len(), t.len(), "harmonics")?;
        let channels = harmonics
            .iter()
            .zip(l.iter().zip(&t))
            .map(|(&h, (&l, &t))| diso_plant::afc::channel(h, period, l, t.to_radians()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(value_error)?;
        let bank = Bank::<f64, MAX_CHANNELS>::new(&channels).map_err(value_error)?;
        Ok(Self {
            run: Run::new(bank, float)?,
            float,
        })
    }

    /// One tick per sample of the error `e` (1-D, converted to the block's dtype): returns
    /// the bank's output `u` (the block's dtype). Learning and phases carry over between
    /// calls. A NaN/inf error counts as 0.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &mut self.run {
            Run::F32(b, s) => map_samples::<f32>(py, e, |e, u| {
                for (u, &e) in u.iter_mut().zip(e) {
                    *u = b.process(s, e);
                }
            })?
            .into_any(),
            Run::F64(b, s) => map_samples::<f64>(py, e, |e, u| {
                for (u, &e) in u.iter_mut().zip(e) {
                    *u = b.process(s, e);
                }
            })?
            .into_any(),
        })
    }

    /// Learned coefficients and phases back to zero.
    fn reset(&mut self) {
        match &mut self.run {
            Run::F32(_, s) => **s = AfcBankState::default(),
            Run::F64(_, s) => **s = AfcBankState::default(),
        }
    }

    /// The common period M (samples) and each channel's harmonic h (f = h·fs/M).
    #[getter]
    fn period(&self) -> u32 {
        match &self.run {
            Run::F32(b, _) => b.period(),
            Run::F64(b, _) => b.period(),
        }
    }

    /// Each channel's harmonic of the common period.
    #[getter]
    fn harmonics(&self) -> Vec<u32> {
        match &self.run {
            Run::F32(b, _) => b.harmonics().collect(),
            Run::F64(b, _) => b.harmonics().collect(),
        }
    }

    /// The learned `(p, q)` of every channel (units of u), as two float64 arrays.
    #[getter]
    fn coefficients<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let pq: Vec<(f64, f64)> = match &self.run {
            Run::F32(b, s) => (0..b.len())
                .filter_map(|i| s.coefficients(i))
                .map(|(p, q)| (f64::from(p), f64::from(q)))
                .collect(),
            Run::F64(b, s) => (0..b.len()).filter_map(|i| s.coefficients(i)).collect(),
        };
        let (p, q): (Vec<f64>, Vec<f64>) = pq.into_iter().unzip();
        (p.into_pyarray(py), q.into_pyarray(py))
    }

    /// The arithmetic, `numpy.dtype('float32')` or `numpy.dtype('float64')`.
    #[getter]
    fn dtype<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("numpy")?
            .getattr("dtype")?
            .call1((self.float.name(),))
    }
}

/// One AFC channel (eqs. (12)/(13) of the AFC-DISO paper) at `freq_hz` (Hz, inside
/// (0, fs/2), a whole harmonic of a period of at most 2^28 samples at `fs_hz`), step size
/// `lambda_` (> 0) and phase `theta_deg` (degrees): it learns `p`, `q` from the error and
/// outputs `p cos ωk + q sin ωk` (learn, then output). LTI equivalent, eq. (14):
/// `λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos ωT z^-1 + z^-2)`. Leakage 0, no amplitude
/// limit; the phase is an integer count (exact period). `dtype` as `AfcBank`'s.
///
/// Raises ValueError with the library's message for a bad frequency, λ or θ.
#[pyclass(module = "nanoservo")]
pub struct AfcChannel {
    run: ChannelRun,
    float: Float,
}

enum ChannelRun {
    F32(Channel<f32>, AfcChannelState<f32>),
    F64(Channel<f64>, AfcChannelState<f64>),
}

#[pymethods]
impl AfcChannel {
    #[new]
    #[pyo3(signature = (freq_hz, fs_hz, lambda_, theta_deg, dtype = None))]
    fn new(
        py: Python<'_>,
        freq_hz: f64,
        fs_hz: f64,
        lambda_: f64,
        theta_deg: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let float = parse_dtype(py, dtype)?;
        let bank =
            diso_plant::afc::bank_hz::<1>(&[freq_hz], fs_hz, &[lambda_], &[theta_deg.to_radians()])
                .map_err(value_error)?;
        let ch = bank
            .channel(0)
            .ok_or_else(|| PyValueError::new_err("AFC channel: no channel designed"))?;
        let run = match float {
            Float::F64 => ChannelRun::F64(ch, AfcChannelState::new()),
            Float::F32 => ChannelRun::F32(
                ch.cast()
                    .ok_or_else(|| PyValueError::new_err("a channel constant does not fit f32"))?,
                AfcChannelState::new(),
            ),
        };
        Ok(Self { run, float })
    }

    /// One tick per sample of the error `e` (1-D, converted to the block's dtype): returns
    /// the channel's output `u` (the block's dtype). Learning and phase carry over between
    /// calls. A NaN/inf error counts as 0.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &mut self.run {
            ChannelRun::F32(c, s) => map_samples::<f32>(py, e, |e, u| {
                for (u, &e) in u.iter_mut().zip(e) {
                    *u = c.process(s, e);
                }
            })?
            .into_any(),
            ChannelRun::F64(c, s) => map_samples::<f64>(py, e, |e, u| {
                for (u, &e) in u.iter_mut().zip(e) {
                    *u = c.process(s, e);
                }
            })?
            .into_any(),
        })
    }

    /// Learned coefficients and phase back to zero.
    fn reset(&mut self) {
        match &mut self.run {
            ChannelRun::F32(_, s) => *s = AfcChannelState::new(),
            ChannelRun::F64(_, s) => *s = AfcChannelState::new(),
        }
    }

    /// `(harmonic h, period M)`: the channel runs at `h·fs/M` Hz.
    #[getter]
    fn harmonic_of_period(&self) -> (u32, u32) {
        match &self.run {
            ChannelRun::F32(c, _) => (c.oscillator().harmonic(), c.oscillator().period()),
            ChannelRun::F64(c, _) => (c.oscillator().harmonic(), c.oscillator().period()),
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
