//! The run-time data-based feed-forward decoupler (DFDC, eqs. 10, 19–23 of the MIIC paper):
//! an `M`-tap FIR `D_fir(z^-1)` fed with the other axis' command, in two forms.
//!
//! The design ([`crate::design::dfdc`]) gives taps that approximate `z^{-M/2}·D`, with
//! `D = P_xy/P_xx` the (unstable, because of the NMP zero of eq. 24) model-based decoupler:
//! the IDFT of the ETFE is shifted by `M/2` before the Hann window (eq. 23). Therefore:
//!
//! * **causal** (`delay = 0`): `u_df(k) = Σ_i h_i v(k − i)` — what eq. (23) literally
//!   gives. It is `D` *delayed by M/2 samples* (3 ms at 10 kHz, M = 60), which at 25–50 Hz
//!   is 27–54° of phase: it cancels little and can make the coupling worse.
//! * **period preview** (`delay = P − M/2`, `P` the trajectory period in samples): the FIR
//!   runs on the other axis' command *one period earlier, advanced by M/2 samples*,
//!   `u_df(k) = Σ_i h_i v(k − P + M/2 − i)`. For a `P`-periodic motion
//!   `v(k − P + M/2 − i) = v(k + M/2 − i)`, so the block applies `z^{M/2} D_fir ≈ D`, with
//!   no delay. Until one period has passed the delay line holds zeros.
//!
//! The decoupler input is the other axis' command `v` *before* its own decoupling term (see
//! [`crate::CoupledLoop`], which runs two of these with the feedback and the feed-forward of
//! both axes and one non-finite check per tick): the exact `u_other` would make an algebraic loop in the causal form
//! (`h_0 ≠ 0`). The difference is `D_x D_y u_x`, second order in the coupling (~1e-5 for the
//! primary preset).
//!
//! Cost per tick: one ring-buffer read and write plus `M` multiply-adds; no allocation.

use crate::delay::{checked_delay, preview_delay, DelayLine};
use afc_core::{Fir, FirState};
use core::fmt;

/// The FIR length of the paper: "the Hanning window with length M = 60".
///
/// ```
/// assert_eq!(ilc::DFDC_TAPS, 60);
/// ```
pub const DFDC_TAPS: usize = 60;

/// Why a [`FirDecoupler`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DecouplerError {
    /// The requested delay (samples) exceeds the delay-line capacity `L`.
    DelayTooLong {
        /// requested delay, samples
        delay: usize,
        /// capacity `L`, samples
        capacity: usize,
    },
    /// A period-preview decoupler needs a period longer than `M/2` samples.
    PeriodTooShort {
        /// the period, samples
        period: usize,
        /// the minimum, `M/2 + 1` samples
        min: usize,
    },
    /// A tap is NaN or infinite.
    NonFiniteTap {
        /// index of the tap
        index: usize,
    },
}

impl fmt::Display for DecouplerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::DelayTooLong { delay, capacity } => write!(
                f,
                "decoupler delay {delay} samples exceeds the delay-line capacity L = {capacity}"
            ),
            Self::PeriodTooShort { period, min } => write!(
                f,
                "period {period} samples is too short for period preview: must be >= {min} (M/2 + 1)"
            ),
            Self::NonFiniteTap { index } => {
                write!(f, "decoupler tap h[{index}] is not finite (NaN or ±inf)")
            }
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for DecouplerError {}

/// An `M`-tap FIR decoupler behind a delay line of run-time length `delay ≤ L` (see the
/// module docs for the causal and the period-preview form).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "DecouplerFields<F, M>",
        into = "DecouplerFields<F, M>",
        bound(
            serialize = "F: afc_core::Sample + serde::Serialize",
            deserialize = "F: afc_core::Sample + serde::Deserialize<'de>"
        )
    )
)]
pub struct FirDecoupler<F, const M: usize, const L: usize> {
    fir: Fir<F, M>,
    delay: usize,
}

/// The serialized form of a [`FirDecoupler`] (`{"fir": {"taps": [...]}, "delay": d}`),
/// validated by [`FirDecoupler::with_delay`] on the way in.
#[cfg(feature = "serde")]
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "F: afc_core::Sample + serde::Serialize",
    deserialize = "F: afc_core::Sample + serde::Deserialize<'de>"
))]
pub struct DecouplerFields<F, const M: usize> {
    /// the FIR taps
    pub fir: Fir<F, M>,
    /// the delay in samples
    pub delay: usize,
}

#[cfg(feature = "serde")]
impl<F: afc_core::Sample, const M: usize, const L: usize> TryFrom<DecouplerFields<F, M>>
    for FirDecoupler<F, M, L>
{
    type Error = DecouplerError;
    fn try_from(f: DecouplerFields<F, M>) -> Result<Self, DecouplerError> {
        Self::with_delay(*f.fir.taps(), f.delay)
    }
}

#[cfg(feature = "serde")]
impl<F: afc_core::Sample, const M: usize, const L: usize> From<FirDecoupler<F, M, L>>
    for DecouplerFields<F, M>
{
    fn from(d: FirDecoupler<F, M, L>) -> Self {
        Self {
            fir: d.fir,
            delay: d.delay,
        }
    }
}

/// State of a [`FirDecoupler`]: the FIR delay line and the period ring buffer.
/// `Default` is rest (all zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecouplerState<F, const M: usize, const L: usize> {
    fir: FirState<F, M>,
    ring: DelayLine<F, 1, L>,
}

impl<F: afc_core::Sample, const M: usize, const L: usize> Default for DecouplerState<F, M, L> {
    fn default() -> Self {
        Self {
            fir: FirState::default(),
            ring: DelayLine::default(),
        }
    }
}

impl<F: afc_core::Sample, const M: usize, const L: usize> DecouplerState<F, M, L> {
    /// Back to rest.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

impl<F: afc_core::Sample, const M: usize, const L: usize> FirDecoupler<F, M, L> {
    /// The causal form: `u_df = D_fir v` (delay 0).
    ///
    /// ```
    /// use ilc::FirDecoupler;
    /// let d = FirDecoupler::<f32, 3, 0>::causal([0.0, 1.0, 0.0]).unwrap();
    /// let mut s = Default::default();
    /// let y: Vec<f32> = [1.0, 2.0, 3.0].iter().map(|&v| d.process(&mut s, v)).collect();
    /// assert_eq!(y, [0.0, 1.0, 2.0]);
    /// ```
    pub fn causal(taps: [F; M]) -> Result<Self, DecouplerError> {
        Self::with_delay(taps, 0)
    }

    /// The period-preview form for a trajectory of `period` samples: delay `period − M/2`.
    /// Errors: `period ≤ M/2`, or `period − M/2 > L`.
    ///
    /// ```
    /// use ilc::FirDecoupler;
    /// // taps = z^-1 (M = 2, M/2 = 1), period 4: the output is v one period earlier
    /// let d = FirDecoupler::<f64, 2, 8>::period_preview([0.0, 1.0], 4).unwrap();
    /// assert_eq!(d.delay(), 3);
    /// let mut s = Default::default();
    /// let v = [1.0, 2.0, 3.0, 4.0];
    /// let y: Vec<f64> = (0..8).map(|k| d.process(&mut s, v[k % 4])).collect();
    /// assert_eq!(&y[4..], &v); // periodic: u_df(k) = v(k)
    /// assert!(FirDecoupler::<f64, 2, 8>::period_preview([0.0, 1.0], 20).is_err());
    /// ```
    pub fn period_preview(taps: [F; M], period: usize) -> Result<Self, DecouplerError> {
        Self::with_delay(taps, preview_delay(M, L, period)?)
    }

    /// FIR `taps` behind a delay line of `delay` samples (`≤ L`).
    pub fn with_delay(taps: [F; M], delay: usize) -> Result<Self, DecouplerError> {
        let delay = checked_delay(L, delay)?;
        let fir = Fir::new(taps).map_err(|_| DecouplerError::NonFiniteTap {
            index: taps.iter().position(|t| !t.is_finite()).unwrap_or(0),
        })?;
        Ok(Self { fir, delay })
    }

    /// The taps `h_0 … h_{M−1}`.
    pub fn taps(&self) -> &[F; M] {
        self.fir.taps()
    }

    /// The delay line length, samples (0: causal).
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// One tick: pushes the other axis' command `v(k)` (V) and returns `u_df(k)` (V).
    /// A non-finite `v` is stored as 0 (crate policy of `afc-core`); the FIR resets itself
    /// on overflow.
    #[inline]
    pub fn process(&self, state: &mut DecouplerState<F, M, L>, v: F) -> F {
        let v = if v.is_finite() { v } else { F::zero() };
        let [x] = state.ring.push(self.delay, [v]);
        self.fir.process(&mut state.fir, x)
    }

    /// Runs `input` into `output` (`min(len)` samples), exactly [`process`](Self::process)
    /// sample by sample (e.g. a DMA buffer).
    pub fn process_block(
        &self,
        state: &mut DecouplerState<F, M, L>,
        input: &[F],
        output: &mut [F],
    ) {
        for (u, &v) in output.iter_mut().zip(input) {
            *u = self.process(state, v);
        }
    }
}

/// The tick in the shape of every run-time block ([`afc_core::process`]): the other axis'
/// command `v` (V) in, `u_df` (V) out.
impl<F: afc_core::Sample, const M: usize, const L: usize>
    dsp_process::SplitProcess<F, F, DecouplerState<F, M, L>> for FirDecoupler<F, M, L>
{
    #[inline(always)]
    fn process(&self, state: &mut DecouplerState<F, M, L>, v: F) -> F {
        FirDecoupler::process(self, state, v)
    }

    fn block(&self, state: &mut DecouplerState<F, M, L>, v: &[F], u: &mut [F]) {
        self.process_block(state, v, u);
    }
}

impl<F: afc_core::Sample, const M: usize, const L: usize>
    dsp_process::SplitInplace<F, DecouplerState<F, M, L>> for FirDecoupler<F, M, L>
{
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    /// Period preview applies z^{M/2}·D_fir to a periodic input: with taps = a pure delay of
    /// M/2 samples, the output equals the input exactly once one period has passed.
    #[test]
    fn period_preview_cancels_the_half_window_delay_for_periodic_input() {
        let mut taps = [0.0_f64; DFDC_TAPS];
        taps[DFDC_TAPS / 2] = 1.0;
        let period = 137;
        let d = FirDecoupler::<f64, DFDC_TAPS, 256>::period_preview(taps, period).unwrap();
        let mut s = DecouplerState::default();
        let v = |k: usize| ((k % period) as f64 * 0.1).sin();
        for k in 0..5 * period {
            let y = d.process(&mut s, v(k));
            if k >= period {
                assert_eq!(y, v(k), "k = {k}");
            }
        }
    }

    /// Causal form delays by M/2 with the same taps.
    #[test]
    fn causal_form_is_the_fir_itself() {
        let mut taps = [0.0_f32; DFDC_TAPS];
        taps[30] = 2.0;
        let d = FirDecoupler::<f32, DFDC_TAPS, 0>::causal(taps).unwrap();
        let mut s = DecouplerState::default();
        let y: [f32; 40] =
            core::array::from_fn(|k| d.process(&mut s, if k == 0 { 1.0 } else { 0.0 }));
        assert_eq!(y[30], 2.0);
        assert_eq!(y.iter().filter(|&&v| v != 0.0).count(), 1);
    }

    /// NaN/inf inputs are stored as zero in the ring and the FIR.
    #[test]
    fn non_finite_input_is_treated_as_zero() {
        let d = FirDecoupler::<f64, 2, 4>::with_delay([1.0, 1.0], 3).unwrap();
        let (mut s, mut s_ref) = (DecouplerState::default(), DecouplerState::default());
        for k in 0..20 {
            let (x, x_ref) = if k == 5 {
                (f64::NAN, 0.0)
            } else if k == 6 {
                (f64::INFINITY, 0.0)
            } else {
                (k as f64, k as f64)
            };
            assert_eq!(d.process(&mut s, x), d.process(&mut s_ref, x_ref));
        }
    }

    #[test]
    fn errors_name_the_value_and_the_rule() {
        extern crate std;
        use std::string::ToString;
        let e = FirDecoupler::<f64, 2, 4>::with_delay([1.0, 1.0], 5).unwrap_err();
        assert_eq!(
            e,
            DecouplerError::DelayTooLong {
                delay: 5,
                capacity: 4
            }
        );
        assert!(e.to_string().contains("5") && e.to_string().contains("L = 4"));
        let e = FirDecoupler::<f64, 2, 4>::causal([1.0, f64::NAN]).unwrap_err();
        assert_eq!(e, DecouplerError::NonFiniteTap { index: 1 });
    }
}
