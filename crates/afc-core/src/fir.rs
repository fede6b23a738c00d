//! Finite impulse response filter with a double-length delay line.

use crate::error::FilterError;
use crate::frequency::{poly_z_inv, FrequencyResponse};
use crate::kernel::Sample;
use crate::sample::finite_or_zero;
use num_complex::Complex;

/// `H(z) = h0 + h1 z^-1 + ... + h_{N-1} z^-(N-1)`: `N` taps, `y[k] = Σ_i h_i x[k-i]`.
///
/// Cost per sample: two stores and `N` multiply-adds over two contiguous arrays: the delay
/// line in [`FirState`] holds every sample twice, so the newest `N` samples are always one
/// contiguous window (no wrap inside the dot product, no branch per tap).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "crate::serde_array::TapsFields<F, N>",
        into = "crate::serde_array::TapsFields<F, N>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + serde::Deserialize<'de>"
        )
    )
)]
pub struct Fir<F, const N: usize> {
    taps: [F; N],
}

/// Delay line of an `N`-tap [`Fir`]: the last `N` (finite) input samples, each stored twice
/// (at `i` and `i + N` of the flattened `[[F; N]; 2]`), the newest at index `pos`, so
/// `flat[pos..pos + N]` is the history newest first. `Default` is rest (all zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirState<F, const N: usize> {
    buf: [[F; N]; 2],
    pos: usize,
}

impl<F: Sample, const N: usize> Default for FirState<F, N> {
    fn default() -> Self {
        Self {
            buf: [[F::zero(); N]; 2],
            pos: 0,
        }
    }
}

impl<F: Sample, const N: usize> FirState<F, N> {
    /// Back to the zero (rest) state.
    #[inline]
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The stored inputs, newest (the last `process`ed sample) first.
    pub fn history(&self) -> impl Iterator<Item = F> + '_ {
        self.window().iter().copied()
    }

    /// `true` if every stored sample is finite (always the case under the crate policy).
    pub fn is_finite(&self) -> bool {
        self.buf.as_flattened().iter().all(|v| v.is_finite())
    }

    /// The newest `N` samples as one contiguous slice, newest first.
    #[inline(always)]
    fn window(&self) -> &[F] {
        let flat = self.buf.as_flattened();
        flat.get(self.pos..self.pos + N).unwrap_or(&[])
    }

    /// The slot the next sample goes to: one below the newest, wrapping (`< N` for any
    /// `pos`, so the indexing below needs no check).
    #[inline(always)]
    fn next_pos(&self) -> usize {
        self.pos.wrapping_sub(1).min(N.saturating_sub(1))
    }

    /// Writes `x` at `next` in both halves and makes it the newest sample.
    #[inline(always)]
    fn push_at(&mut self, next: usize, x: F) {
        let [lo, hi] = &mut self.buf;
        if let (Some(a), Some(b)) = (lo.get_mut(next), hi.get_mut(next)) {
            *a = x;
            *b = x;
        }
        self.pos = next;
    }
}

impl<F: Sample, const N: usize> Fir<F, N> {
    /// Taps `h_0 … h_{N-1}` (dimensionless; `h_0` multiplies the newest sample).
    ///
    /// Errors: [`FilterError::NonFinite`] (`what = "taps"`) for a NaN/inf tap.
    ///
    /// ```
    /// use afc_core::Fir;
    /// let fir = Fir::new([0.25_f32; 4]).unwrap(); // moving average
    /// assert_eq!(fir.taps()[0], 0.25);
    /// assert!(Fir::new([1.0, f64::NAN]).is_err());
    /// ```
    pub fn new(taps: [F; N]) -> Result<Self, FilterError> {
        match taps.iter().position(|t| !t.is_finite()) {
            Some(index) => Err(FilterError::NonFinite {
                what: "taps",
                index,
            }),
            None => Ok(Self { taps }),
        }
    }

    /// The taps, `h_0` first.
    pub fn taps(&self) -> &[F; N] {
        &self.taps
    }
    /// Filters one sample. A NaN/±inf `x` is stored as 0 (crate policy); if the sum
    /// overflows, the delay line is reset and 0 is returned. The dot product runs newest
    /// sample first with one accumulator (`y = ((h_0 x_k + h_1 x_{k-1}) + …)`), unrolled by four,
    /// with `x` from its register; `x` is stored only once `y` is found finite (a non-finite
    /// `x` always makes `y` non-finite, `0 · inf` being NaN), so the input needs no test.
    /// In `f32` on a Cortex-M4F/M7 the output is the assembly kernel of [`crate::kernel`]
    /// (seven taps per pair of `vldm`, the same bits).
    ///
    /// ```
    /// use afc_core::{fir::FirState, Fir};
    /// let fir = Fir::new([1.0, 0.5, 0.25]).unwrap();
    /// let mut s = FirState::default();
    /// let y: Vec<f64> = [1.0, 0.0, 0.0, 0.0].iter().map(|&x| fir.process(&mut s, x)).collect();
    /// assert_eq!(y, [1.0, 0.5, 0.25, 0.0]);
    /// ```
    #[inline]
    pub fn process(&self, state: &mut FirState<F, N>, x: F) -> F {
        let next = state.next_pos();
        let y = self.output(state, next, x);
        if y.is_finite() {
            state.push_at(next, x);
            y
        } else {
            self.recover(state, x)
        }
    }

    /// One tick **without** the non-finite policy: stores `x`, returns `y`. A non-finite `x`
    /// or an overflow makes `y` non-finite (`0 · inf` is NaN); a block that runs several
    /// filters checks their outputs once and resets the states it cannot vouch for (e.g. the
    /// coupled loop of the `ilc` crate).
    #[inline(always)]
    pub fn process_unchecked(&self, state: &mut FirState<F, N>, x: F) -> F {
        let next = state.next_pos();
        let y = self.output(state, next, x);
        state.push_at(next, x);
        y
    }

    /// `h_0 x + Σ_{i≥1} h_i w_i` over the samples kept when `x` goes to `next`.
    #[inline(always)]
    fn output(&self, state: &FirState<F, N>, next: usize, x: F) -> F {
        F::fir_output(&self.taps, &state.buf, next, x)
    }

    /// [`process`](Self::process) after its fast path saw a non-finite output.
    #[cold]
    #[inline(never)]
    fn recover(&self, state: &mut FirState<F, N>, x: F) -> F {
        let x = finite_or_zero(x);
        let next = state.next_pos();
        let y = self.output(state, next, x);
        if y.is_finite() {
            state.push_at(next, x);
            y
        } else {
            state.reset();
            F::zero()
        }
    }
}

impl<F: Sample, const N: usize> FrequencyResponse<F> for Fir<F, N> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        poly_z_inv(&self.taps, omega_t)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use crate::testing::{dft_of_impulse_response, isclose};
    use std::vec::Vec;

    /// The two-slice dot product is the same sum, in the same order, as `Σ h_i x[k−i]` over
    /// `history()` (newest first): exactly equal for every ring position (7 taps, 40 samples,
    /// so the write position wraps several times), f32 and f64.
    #[test]
    fn double_length_window_sum_is_bit_identical_to_the_fold_over_history() {
        fn check<F: Sample + core::fmt::Debug>() {
            let taps: [F; 7] =
                core::array::from_fn(|i| F::from(0.37 / (1.0 + i as f64) - 0.05).unwrap());
            let fir = Fir::new(taps).unwrap();
            let mut s = FirState::default();
            for k in 0..40 {
                let x = F::from(((k * 7919) % 201) as f64 / 100.0 - 1.0).unwrap();
                let y = fir.process(&mut s, x);
                let want = taps
                    .iter()
                    .zip(s.history())
                    .fold(F::zero(), |acc, (&h, v)| acc + h * v);
                // exact equality (no tolerance): the same operations in the same order
                assert_eq!(y, want, "tick {k}");
            }
        }
        check::<f32>();
        check::<f64>();
    }

    fn taps60() -> [f64; 60] {
        core::array::from_fn(|i| {
            let t = i as f64 - 29.5;
            (0.3 * t).sin() / t * (0.54 - 0.46 * (core::f64::consts::TAU * i as f64 / 59.0).cos())
        })
    }

    #[test]
    fn fir_output_equals_direct_convolution_over_many_wraps() {
        let taps = taps60();
        let fir = Fir::new(taps).unwrap();
        let mut st = FirState::default();
        let x: Vec<f64> = (0..500).map(|k| (k as f64 * 0.77).sin() + 0.1).collect();
        for k in 0..x.len() {
            let y_ref: f64 = (0..60)
                .filter(|&i| i <= k)
                .map(|i| taps[i] * x[k - i])
                .sum();
            assert!(isclose(fir.process(&mut st, x[k]), y_ref, 1e-13, 1e-14));
        }
    }

    #[test]
    fn fir_impulse_response_is_the_taps_and_response_matches_dft() {
        let fir = Fir::new(taps60()).unwrap();
        let mut st = FirState::default();
        let h: Vec<f64> = (0..80)
            .map(|k| fir.process(&mut st, if k == 0 { 1.0 } else { 0.0 }))
            .collect();
        assert_eq!(&h[..60], &taps60()[..]);
        assert!(h[60..].iter().all(|&v| v == 0.0));
        for i in 0..50 {
            let w = i as f64 * 0.06;
            assert!((fir.freq_response(w) - dft_of_impulse_response(&h, w)).norm() < 1e-12);
        }
    }

    #[test]
    fn fir_single_and_zero_taps_are_panic_free() {
        let one = Fir::new([2.0_f32]).unwrap();
        let mut s1 = FirState::default();
        assert_eq!(one.process(&mut s1, 3.0), 6.0);
        assert_eq!(one.process(&mut s1, -1.0), -2.0);
        let none = Fir::<f32, 0>::new([]).unwrap();
        let mut s0 = FirState::default();
        assert_eq!(none.process(&mut s0, 3.0), 0.0);
    }

    #[test]
    fn fir_history_lists_newest_first() {
        let fir = Fir::new([1.0; 3]).unwrap();
        let mut st = FirState::default();
        for x in [1.0, 2.0, 3.0, 4.0] {
            fir.process(&mut st, x);
        }
        let h: Vec<f64> = st.history().collect();
        assert_eq!(h, [4.0, 3.0, 2.0]);
    }

    fn check_policy<F: Sample + core::fmt::Debug>(huge: F) {
        let taps: [F; 60] = taps60().map(|t| F::from(t).unwrap());
        let fir = Fir::new(taps).unwrap();
        let input = |k: usize| F::from((k as f64 * 0.31).cos()).unwrap();
        let (mut st, mut st_ref) = (FirState::default(), FirState::default());
        for k in 0..200 {
            let (x, x_ref) = match k {
                70 => (F::nan(), F::zero()),
                71 => (F::infinity(), F::zero()),
                72 => (F::neg_infinity(), F::zero()),
                _ => (input(k), input(k)),
            };
            assert_eq!(fir.process(&mut st, x), fir.process(&mut st_ref, x_ref));
            assert!(st.is_finite());
        }
        // huge finite samples stay finite; once they leave the delay line the output is
        // exactly that of a fresh filter
        let mut st = FirState::default();
        let mut fresh = FirState::default();
        for k in 0..200 {
            let y = fir.process(&mut st, if k < 5 { huge } else { input(k) });
            let y_fresh = fir.process(&mut fresh, if k < 5 { F::zero() } else { input(k) });
            assert!(st.is_finite() && y.is_finite());
            if k >= 65 {
                assert_eq!(y, y_fresh);
            }
        }
        // overflow of the sum resets the delay line
        let big = Fir::new([F::max_value(); 4]).unwrap();
        let mut s = FirState::default();
        assert_eq!(big.process(&mut s, F::from(4.0).unwrap()), F::zero());
        assert_eq!(s, FirState::default());
    }

    #[test]
    fn fir_non_finite_input_is_zero_and_overflow_resets_f64() {
        check_policy(1e300_f64);
    }

    #[test]
    fn fir_non_finite_input_is_zero_and_overflow_resets_f32() {
        check_policy(1e38_f32);
    }
}
