//! Matched-z notch sections: eqs. (7)–(10) and Tables 3–4 of the AFC-DISO paper.
//!
//! `N(s) = (s² + 2ζ_n ω s + ω²)/(s² + 2ζ_d ω s + ω²)`, `ω = 2π f0`, discretized by
//! [`c2d::matched`] with DC gain 1. The paper prints eqs. (7)–(10) as a
//! sum of sections; they are a **cascade** (product) — see `papers/README.md`.

use crate::c2d;
use crate::discrete::check_poles_stable;
use crate::error::{finite, sample_time, PlantError};
use crate::poly;
use crate::zpk::Zpk;
use afc_core::Biquad;

/// Matched-z notch biquad at sample rate `fs_hz` (Hz), centre `f0_hz` (Hz), numerator damping
/// `zeta_num` (depth/width of the notch) and denominator damping `zeta_den`.
///
/// Each root pair `s = −ζω ± jω√(1−ζ²)` (ζ < 1) maps to `z = e^{sT}`, giving the monic
/// quadratics `n̂(z^-1) = 1 − 2 r_n cos(ω√(1−ζ_n²) T) z^-1 + r_n² z^-2` and likewise `a(z^-1)`
/// with `r = e^{−ζωT}`. The section is `b = K·n̂`, `K = a(1)/n̂(1)`, so the DC gain is exactly
/// 1 and `b0 = K` is the "scale factor" `n_a` of Tables 3b/4b. (ζ ≥ 1 gives two real roots,
/// handled by the same rule.)
///
/// Rejects `f0_hz ≥ fs_hz/2` (`AboveNyquist`), ζ ≤ 0 (`NonPositiveDamping`, index 0 for the
/// numerator and 1 for the denominator), `f0_hz ≤ 0`, `fs_hz ≤ 0` and non-finite values.
/// Stability of the section is required and checked (`UnstableDiscretePole`).
///
/// ```
/// use diso_plant::notch::matched_notch;
/// // Table 3a/3b, N_lp1: 112 Hz, ζ_n = 0.02, ζ_d = 0.40 at 2 kHz
/// let n = matched_notch(2000.0, 112.0, 0.02, 0.40)?;
/// let (b, a) = (n.b(), n.a());
/// assert!((b[0] - 0.878).abs() < 0.005 && (a[2] - 0.755).abs() < 0.005);
/// # Ok::<(), diso_plant::PlantError>(())
/// ```
pub fn matched_notch(
    fs_hz: f64,
    f0_hz: f64,
    zeta_num: f64,
    zeta_den: f64,
) -> Result<Biquad<f64>, PlantError> {
    finite("fs_hz", fs_hz)?;
    finite("f0_hz", f0_hz)?;
    finite("zeta_num", zeta_num)?;
    finite("zeta_den", zeta_den)?;
    if fs_hz <= 0.0 {
        return Err(PlantError::NonPositiveFrequency {
            what: "fs_hz [Hz]",
            value: fs_hz,
        });
    }
    let ts = sample_time(1.0 / fs_hz)?;
    if f0_hz <= 0.0 {
        return Err(PlantError::NonPositiveFrequency {
            what: "f0_hz [Hz]",
            value: f0_hz,
        });
    }
    if f0_hz >= fs_hz / 2.0 {
        return Err(PlantError::AboveNyquist {
            freq_hz: f0_hz,
            nyquist_hz: fs_hz / 2.0,
        });
    }
    for (index, zeta) in [(0, zeta_num), (1, zeta_den)] {
        if zeta <= 0.0 {
            return Err(PlantError::NonPositiveDamping { index, zeta });
        }
    }
    let w = core::f64::consts::TAU * f0_hz;
    let g = Zpk::new(
        poly::quadratic_roots(zeta_num, w).to_vec(),
        poly::quadratic_roots(zeta_den, w).to_vec(),
        1.0,
    )?;
    let h = c2d::matched(&g, ts)?;
    check_poles_stable(&h.poles())?;
    let bq = h.to_biquad()?;
    // extreme inputs (ζ·ω·T below f64 resolution) round the section's poles onto |z| = 1
    let magnitude = bq.max_pole_magnitude();
    if magnitude.is_nan() || magnitude >= 1.0 {
        return Err(PlantError::UnstableDiscretePole {
            index: 0,
            magnitude,
        });
    }
    Ok(bq)
}

#[cfg(test)]
mod tests;
