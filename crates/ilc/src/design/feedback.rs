//! The baseline feedback of eq. (25), its run-time block, and the closed-loop bandwidth
//! (Fig. 7: "the closed-loop bandwidth is 40.3 Hz").

use super::DesignError;
use afc_core::{FrequencyResponse, Iir};
use diso_plant::presets::miic;
use num_complex::Complex;

/// `C(z)` of eq. (25) (ZOH at `ts`, V/µm) as the run-time [`afc_core::Iir`] of a
/// [`CoupledLoop`](crate::CoupledLoop) axis, realized on the host by [`diso_plant::iir`]: the integrator
/// pole is snapped to exactly `z = 1` (it is within rounding of 1 after the ZOH).
///
/// ```
/// use afc_core::FrequencyResponse;
/// let c = ilc::design::feedback::controller_iir::<f32>(1e-4)?;
/// assert_eq!(c.sections().len(), 2); // order 3: an exact integrator and a pole pair
/// assert!(c.freq_response(1e-5).norm() > 1e3); // integrator: 176.25/(jω) ≈ 1763 V/µm here
/// # Ok::<(), ilc::design::DesignError>(())
/// ```
pub fn controller_iir<F: afc_core::Sample>(ts: f64) -> Result<Iir<F, 2>, DesignError> {
    let c = miic::feedback_controller_zoh(ts)?;
    Ok(diso_plant::iir::realize(c.num(), c.den())?)
}

/// Complementary sensitivity `T = L/(1 + L)` of a loop gain `L` (eq. 6).
#[derive(Clone, Copy, Debug)]
pub struct Complementary<L>(pub L);

impl<L: FrequencyResponse<f64>> FrequencyResponse<f64> for Complementary<L> {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        let l = self.0.freq_response(omega_t);
        l / (l + 1.0)
    }
}

/// The −3 dB bandwidth of a closed loop `t` sampled at `fs_hz`: the lowest frequency (Hz)
/// where `|T| = |T(f_ref)|/√2`, `f_ref = 1e-3·fs/2` standing in for DC (a loop with an
/// integrator has `T(0) = 1`; `T(0)` itself may be 0/0 numerically). Scans upward in steps
/// of 0.1 Hz, then bisects to 1e-6 Hz. `None` if `|T|` stays above the level below Nyquist.
///
/// ```
/// use afc_core::{Biquad, FrequencyResponse};
/// use ilc::design::feedback::bandwidth_hz;
/// // first-order low-pass y = 0.9 y + 0.1 x at 1 kHz: −3 dB near 16.8 Hz
/// let lp = Biquad::<f64>::new([0.1, 0.0, 0.0], [1.0, -0.9, 0.0]).unwrap();
/// let f = bandwidth_hz(&lp, 1000.0).unwrap();
/// assert!((f - 16.79).abs() < 0.05);
/// ```
pub fn bandwidth_hz(t: &impl FrequencyResponse<f64>, fs_hz: f64) -> Option<f64> {
    let nyq = fs_hz / 2.0;
    let mag = |f: f64| t.freq_response_hz(f, fs_hz).norm();
    let level = mag(1e-3 * nyq) / core::f64::consts::SQRT_2;
    let step = 0.1;
    let mut lo = 1e-3 * nyq;
    while lo + step < nyq {
        let hi = lo + step;
        if mag(hi) < level {
            let (mut a, mut b) = (lo, hi);
            while b - a > 1e-6 {
                let m = 0.5 * (a + b);
                if mag(m) < level {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        lo = hi;
    }
    None
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use afc_core::frequency::Series;
    use diso_plant::analysis::margins;
    use diso_plant::presets::miic::{pxx, PartialFractionZoh, TS};

    /// Fig. 7: closed-loop bandwidth 40.3 Hz. The issue asks for 5 % (the paper's Bode plot
    /// is of the *measured* decoupled loop; ours is eq. (24)–(25) with exact ZOH; an
    /// independent computation gives 41.7 Hz).
    #[test]
    fn fig7_closed_loop_bandwidth_within_5_percent_of_40_3_hz() {
        let p = PartialFractionZoh::new(&pxx(), TS).unwrap();
        let c = controller_iir::<f64>(TS).unwrap();
        let bw = bandwidth_hz(&Complementary(Series(&p, &c)), 1.0 / TS).unwrap();
        assert!((bw - 40.3).abs() < 0.05 * 40.3, "bandwidth {bw} Hz");
        // the loop is stable with a sound phase margin (issue: PM ≈ 60°)
        let m = margins(&Series(&p, &c), 1.0 / TS);
        let pm = m.phase_margin_deg;
        assert!((pm - 60.0).abs() < 5.0, "PM {pm}");
    }

    /// The run-time controller (`Iir`, cancellation-safe SOS) has the response of the ZOH
    /// TF it was built from, in f64 to 1e-9 and in f32 to 1e-4 relative.
    #[test]
    fn controller_iir_matches_zoh_tf() {
        let tf = miic::feedback_controller_zoh(TS).unwrap();
        let c64 = controller_iir::<f64>(TS).unwrap();
        let c32 = controller_iir::<f32>(TS).unwrap();
        for f in [0.5, 5.0, 40.0, 211.3, 1000.0, 4000.0] {
            let w = core::f64::consts::TAU * f * TS;
            let h = tf.freq_response(w);
            assert!((c64.freq_response(w) - h).norm() < 1e-9 * h.norm());
            let h32 = c32.freq_response(w as f32);
            let d = Complex::new(f64::from(h32.re), f64::from(h32.im)) - h;
            assert!(d.norm() < 1e-4 * h.norm(), "{f} Hz");
        }
    }
}
