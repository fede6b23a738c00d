//! The data-based feed-forward decoupling controller (DFDC), eqs. (14)–(23) of the MIIC
//! paper: the ETFE of the decoupler from the two-run PRBS experiment of Fig. 3, and its
//! Hann-windowed FIR.
//!
//! Two-run experiment (Fig. 3; run by the simulator, which owns the one simulation loop):
//! run 1 injects the PRBS into `x` and 0 into `y`, run 2 the reverse; `x_out1`, `x_out2`
//! are the x-axis outputs. With the same PRBS in both runs (`x_in1 = y_in2`) eq. (16)
//! `D̂_x(k) = x_out2(k)/x_out1(k)` equals `P̂_xy(k)/P̂_xx(k)` of eqs. (14)–(15)
//! ([`decoupler_etfe`] implements the general ratio of the two ETFEs, which reduces to eq.
//! (16) for equal inputs). The paper calls the y-input-to-x-output estimate `P̂_yx` in eq.
//! (15); it is the `P_xy` of eq. (2). The y-axis decoupler uses `y_out1/y_out2` the same way.
//!
//! **DFT length vs window length.** The paper writes both eq. (17)'s DFT length and the
//! window length as `M`; the DFT length must be the record length (the PRBS period, e.g.
//! 4095 samples: every bin then carries PRBS energy), and `M = 60` is only the length of the
//! window and of the FIR. [`windowed_fir`]: `d_i(n)` = IDFT of `D̂` (eq. 19) over the whole
//! record, circularly shifted by `M/2` (eq. 23: "delayed by M/2 step", so the anticausal part
//! of the unstable `D = P_xy/P_xx` is kept), then multiplied by the periodic Hann window of
//! length `M` (eqs. 21–22). The FIR therefore approximates `z^{−M/2}·D` (see
//! [`crate::FirDecoupler`] for how it is run).

use super::{dft, hann_periodic, idft_real, DesignError};
use num_complex::Complex;
use std::vec;
use std::vec::Vec;

/// Averages `periods` consecutive periods of `record` after skipping `skip` periods
/// (synchronous averaging of a periodic excitation's response: the noise power per period
/// drops by `1/periods`, the steady-state response is unchanged).
///
/// ```
/// let r = [9.0, 9.0, 1.0, 2.0, 3.0, 4.0];
/// let a = ilc::design::dfdc::synchronous_average(&r, 2, 1, 2)?;
/// assert_eq!(a, [2.0, 3.0]);
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn synchronous_average(
    record: &[f64],
    period: usize,
    skip: usize,
    periods: usize,
) -> Result<Vec<f64>, DesignError> {
    let need = period * (skip + periods);
    if period == 0 || periods == 0 || record.len() < need {
        return Err(DesignError::TooShort {
            what: "record",
            len: record.len(),
            min: need.max(1),
        });
    }
    let mut avg = vec![0.0; period];
    for chunk in record[period * skip..need].chunks_exact(period) {
        for (a, v) in avg.iter_mut().zip(chunk) {
            *a += v;
        }
    }
    for a in avg.iter_mut() {
        *a /= periods as f64;
    }
    Ok(avg)
}

/// ETFE `P̂(k) = out(k)/in(k)` of eqs. (14)–(15), `k = 0 … N−1`, `N` = record length.
/// Errors: unequal lengths, an empty record, an input bin that is exactly zero.
///
/// ```
/// use ilc::design::dfdc::etfe;
/// // out = 2·in delayed by one sample (circular): P̂(k) = 2 e^{−j2πk/N}
/// let input = [1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0];
/// let out: Vec<f64> = (0..7).map(|n| 2.0 * input[(n + 6) % 7]).collect();
/// let p = etfe(&out, &input)?;
/// assert!((p[1] - num_complex::Complex::from_polar(2.0, -std::f64::consts::TAU / 7.0)).norm() < 1e-12);
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn etfe(out: &[f64], input: &[f64]) -> Result<Vec<Complex<f64>>, DesignError> {
    if out.len() != input.len() {
        return Err(DesignError::LengthMismatch {
            what: "ETFE output and input",
            left: out.len(),
            right: input.len(),
        });
    }
    if out.is_empty() {
        return Err(DesignError::TooShort {
            what: "ETFE record",
            len: 0,
            min: 1,
        });
    }
    let (o, i) = (dft(out), dft(input));
    o.iter()
        .zip(&i)
        .enumerate()
        .map(|(k, (&ok, &ik))| {
            if ik.norm() == 0.0 {
                Err(DesignError::ZeroBin {
                    what: "ETFE input spectrum",
                    index: k,
                })
            } else {
                Ok(ok / ik)
            }
        })
        .collect()
}

/// The decoupler ETFE `D̂(k) = P̂_cross(k)/P̂_direct(k)` (eq. 16 for equal PRBS inputs):
/// `direct_out`/`direct_in` from the run exciting this axis, `cross_out`/`cross_in` from the
/// run exciting the other axis (both outputs measured on this axis).
pub fn decoupler_etfe(
    direct_out: &[f64],
    direct_in: &[f64],
    cross_out: &[f64],
    cross_in: &[f64],
) -> Result<Vec<Complex<f64>>, DesignError> {
    let pd = etfe(direct_out, direct_in)?;
    let pc = etfe(cross_out, cross_in)?;
    if pd.len() != pc.len() {
        return Err(DesignError::LengthMismatch {
            what: "direct and cross records",
            left: pd.len(),
            right: pc.len(),
        });
    }
    pc.iter()
        .zip(&pd)
        .enumerate()
        .map(|(k, (&c, &d))| {
            if d.norm() == 0.0 {
                Err(DesignError::ZeroBin {
                    what: "direct-path ETFE",
                    index: k,
                })
            } else {
                Ok(c / d)
            }
        })
        .collect()
}

/// The `M`-tap DFDC of eqs. (19)–(23): `h(n) = w(n)·d_i((n − M/2) mod N)`, `n = 0 … M−1`,
/// `d_i` = IDFT of `d_hat` (eq. 19), `w` the periodic Hann window of length `M`
/// ([`hann_periodic`]). Approximates `z^{−M/2}·D`. Errors: `N < M`, non-finite values.
/// [`windowed_fir_taps`] is the same with `M` chosen at run time.
///
/// ```
/// use ilc::design::dfdc::windowed_fir;
/// // D = 1 (flat): the FIR is a window-weighted delay of M/2 = 2 samples
/// let h = windowed_fir::<4>(&vec![num_complex::Complex::new(1.0, 0.0); 16])?;
/// assert!((h[2] - 1.0).abs() < 1e-12 && h[0].abs() < 1e-12 && h[1].abs() < 1e-12);
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn windowed_fir<const M: usize>(d_hat: &[Complex<f64>]) -> Result<[f64; M], DesignError> {
    let v = windowed_fir_taps(d_hat, M)?;
    let mut h = [0.0; M];
    h.copy_from_slice(&v);
    Ok(h)
}

/// [`windowed_fir`] with the FIR length `m` given at run time (`m ≥ 1`, `N ≥ m`).
///
/// ```
/// use ilc::design::dfdc::{windowed_fir, windowed_fir_taps};
/// let d = vec![num_complex::Complex::new(0.5, 0.0); 32];
/// assert_eq!(windowed_fir_taps(&d, 8)?, windowed_fir::<8>(&d)?);
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn windowed_fir_taps(d_hat: &[Complex<f64>], m: usize) -> Result<Vec<f64>, DesignError> {
    let n = d_hat.len();
    if n < m || m == 0 {
        return Err(DesignError::TooShort {
            what: "decoupler ETFE (DFT length must be >= the window length M)",
            len: n,
            min: m.max(1),
        });
    }
    if let Some(k) = d_hat
        .iter()
        .position(|v| !(v.re.is_finite() && v.im.is_finite()))
    {
        return Err(DesignError::InvalidParameter {
            what: "decoupler ETFE bin",
            value: k as f64,
            rule: "every bin must be finite",
        });
    }
    let di = idft_real(d_hat);
    let w = hann_periodic(m);
    let half = m / 2;
    Ok(w.iter()
        .enumerate()
        .map(|(i, wi)| wi * di[(i + n - half) % n])
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use afc_core::{Fir, FrequencyResponse};
    use diso_plant::presets::miic::{CoupledStage, PRIMARY, TS};

    /// Eqs. (19)–(23) on the exact (noise-free, periodic steady-state) ETFE
    /// `D̂(k) = P_xy(e^{jω_k})/P_xx(e^{jω_k})` of the primary preset over 4095 bins: the
    /// 60-tap FIR times `z^{M/2}` matches the continuous `D(jω)` within 1 dB over 1–500 Hz
    /// (the issue's bound for the noisy experiment is 4 dB; without noise only the window's
    /// truncation of D's impulse response — time constants 0.4 ms and 0.14 ms, 3–0.5 % of the
    /// 30-sample half window — and the ZOH ratio remain).
    #[test]
    fn eq19_23_fir_from_exact_etfe_matches_true_decoupler() {
        let st = CoupledStage::new(PRIMARY, TS).unwrap();
        let n = 4095;
        let d_hat: Vec<Complex<f64>> = (0..n)
            .map(|k| {
                let w = core::f64::consts::TAU * k as f64 / n as f64;
                st.xy.freq_response(w) / st.xx.freq_response(w)
            })
            .collect();
        let h = windowed_fir::<60>(&d_hat).unwrap();
        let fir = Fir::new(h).unwrap();
        for i in 0..100 {
            let f = 10f64.powf(i as f64 / 99.0 * 500f64.log10());
            let w = core::f64::consts::TAU * f;
            let hf = fir.freq_response(w * TS) * Complex::from_polar(1.0, w * TS * 30.0);
            let err = 20.0 * (hf / PRIMARY.xy.decoupler_jw(w)).norm().log10();
            assert!(err.abs() < 1.0, "{f} Hz: {err} dB");
        }
    }

    /// Eq. (16) = eqs. (14)/(15) ratio for equal inputs; a zero input bin is rejected.
    #[test]
    fn eq16_equals_ratio_of_etfes_and_zero_bins_are_errors() {
        let s = crate::design::prbs::mls(8, 1.0).unwrap();
        let o1: Vec<f64> = (0..s.len())
            .map(|n| 0.9 * s[n] + 0.1 * s[(n + 254) % 255])
            .collect();
        let o2: Vec<f64> = (0..s.len()).map(|n| 0.01 * s[(n + 253) % 255]).collect();
        let d = decoupler_etfe(&o1, &s, &o2, &s).unwrap();
        let x1 = crate::design::dft(&o1);
        let x2 = crate::design::dft(&o2);
        for k in 0..255 {
            assert!((d[k] - x2[k] / x1[k]).norm() < 1e-12 * d[k].norm().max(1e-3));
        }
        assert!(matches!(
            etfe(&o1, &[0.0; 255]),
            Err(DesignError::ZeroBin { index: 0, .. })
        ));
    }
}
