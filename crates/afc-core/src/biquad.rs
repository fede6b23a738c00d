//! Second-order section (biquad) coefficients and their transposed direct form II state.
//!
//! Coefficients ([`Biquad`]) and state ([`Df2tState`]) are separate values: one coefficient
//! set can drive many channels and a reset is `state = Df2tState::default()`.
//!
//! Three ways to run a section:
//! - [`Biquad::process`]: one sample, with the crate's non-finite policy (a standalone filter);
//! - [`Biquad::process_block`]: a block of samples (a DMA buffer), the policy checked once per
//!   block, the same outputs as `process` sample by sample;
//! - [`Biquad::process_unchecked`]: one sample, no policy: the building block of [`crate::SosCascade`] and
//!   the controllers, which apply the policy once for the whole block.

use crate::error::FilterError;
use crate::frequency::{poly_z_inv, FrequencyResponse};
use crate::kernel::{portable, Block, Sample};
use crate::sample::finite_or_zero;
use num_complex::Complex;

/// Coefficients of `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
///
/// The papers' convention: `a1`, `a2` are **added** in the denominator, so the difference
/// equation is `y = b0 x + b1 x[-1] + b2 x[-2] - a1 y[-1] - a2 y[-2]`. All five coefficients
/// are finite (checked by the constructors and on deserialization). Signals are in whatever
/// unit the input has; the coefficients are dimensionless. `size_of::<Biquad<f32>>()` is 20 B:
/// exactly what a tick reads.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "BiquadFields<F>",
        into = "BiquadFields<F>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + serde::Deserialize<'de>"
        )
    )
)]
pub struct Biquad<F> {
    // `#[repr(C)]`: `b0 b1 b2 a1 a2` in this order, one `vldm` for the Arm kernel
    pub(crate) b: [F; 3],
    pub(crate) a: [F; 2],
}

/// The serialized form of a [`Biquad`] (`{"b": [b0, b1, b2], "a": [1, a1, a2]}`, the shape
/// of `nanoservo design notch --json` and of scipy's `sos` rows), validated by [`Biquad::new`]
/// on the way in (which normalizes by `a0`).
#[cfg(feature = "serde")]
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct BiquadFields<F> {
    /// `[b0, b1, b2]`
    pub b: [F; 3],
    /// `[a0, a1, a2]`; serialized with `a0 = 1`
    pub a: [F; 3],
}

#[cfg(feature = "serde")]
impl<F: Sample> TryFrom<BiquadFields<F>> for Biquad<F> {
    type Error = FilterError;
    fn try_from(f: BiquadFields<F>) -> Result<Self, FilterError> {
        Self::new(f.b, f.a)
    }
}

#[cfg(feature = "serde")]
impl<F: Sample> From<Biquad<F>> for BiquadFields<F> {
    fn from(bq: Biquad<F>) -> Self {
        let [a1, a2] = bq.a;
        Self {
            b: bq.b,
            a: [F::one(), a1, a2],
        }
    }
}

/// State of a [`Biquad`] in transposed direct form II: the two delay registers `s1`, `s2`.
///
/// With `x` the input and `y` the output of a tick:
/// `y = b0 x + s1`, `s1 ← b1 x − a1 y + s2`, `s2 ← b2 x − a2 y`.
/// `Default` is the zero (rest) state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Df2tState<F> {
    pub(crate) s1: F,
    pub(crate) s2: F,
}

impl<F: Sample> Default for Df2tState<F> {
    fn default() -> Self {
        Self {
            s1: F::zero(),
            s2: F::zero(),
        }
    }
}

impl<F: Sample> Df2tState<F> {
    /// Back to the zero (rest) state; the same as `*self = Df2tState::default()`.
    #[inline]
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The delay registers `[s1, s2]` (same unit as the filter output).
    #[inline]
    pub fn registers(&self) -> [F; 2] {
        [self.s1, self.s2]
    }

    /// Largest register magnitude `max(|s1|, |s2|)` (NaN-propagating: NaN if any is NaN).
    #[inline]
    pub fn max_abs(&self) -> F {
        let (a, b) = (self.s1.abs(), self.s2.abs());
        if a.is_nan() || b.is_nan() {
            F::nan()
        } else {
            a.max(b)
        }
    }

    /// `true` if both registers are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.s1.is_finite() & self.s2.is_finite()
    }

    /// `s1 + s2`: non-finite iff a register is (or the sum overflows): what the blocks add to
    /// their one finiteness check.
    #[inline(always)]
    pub(crate) fn sum(&self) -> F {
        self.s1 + self.s2
    }
}

impl<F: Sample> Biquad<F> {
    /// Coefficients from `b = [b0, b1, b2]` and `a = [a0, a1, a2]`; everything is divided by `a0`.
    ///
    /// Errors: [`FilterError::NonFinite`] for a NaN/inf coefficient (also after the division
    /// by `a0`, `what = "b/a0"` or `"a/a0"`), [`FilterError::ZeroLeadingDenominator`] for `a0 = 0`.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let bq = Biquad::new([2.0, 1.0, 0.0], [2.0, -1.0, 0.5]).unwrap();
    /// assert_eq!(bq.b(), [1.0, 0.5, 0.0]);
    /// assert_eq!(bq.a(), [1.0, -0.5, 0.25]);
    /// assert!(Biquad::new([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]).is_err());
    /// ```
    pub fn new(b: [F; 3], a: [F; 3]) -> Result<Self, FilterError> {
        check_finite("b", &b)?;
        check_finite("a", &a)?;
        let [a0, a1, a2] = a;
        if a0 == F::zero() {
            return Err(FilterError::ZeroLeadingDenominator);
        }
        let [b0, b1, b2] = b;
        let bn = [b0 / a0, b1 / a0, b2 / a0];
        let an = [a1 / a0, a2 / a0];
        check_finite("b/a0", &bn)?;
        check_finite("a/a0", &an)?;
        Ok(Self { b: bn, a: an })
    }

    /// First-order section `H(z) = (b0 + b1 z^-1) / (a0 + a1 z^-1)`, normalized by `a0`.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// // integrator y[k] = y[k-1] + x[k]
    /// let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    /// assert_eq!(int.b(), [1.0, 0.0, 0.0]);
    /// assert_eq!(int.a(), [1.0, -1.0, 0.0]);
    /// ```
    pub fn first_order(b: [F; 2], a: [F; 2]) -> Result<Self, FilterError> {
        let [b0, b1] = b;
        let [a0, a1] = a;
        Self::new([b0, b1, F::zero()], [a0, a1, F::zero()])
    }

    /// The pass-through section `H(z) = 1`.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let id = Biquad::<f32>::identity();
    /// assert_eq!(id.b(), [1.0, 0.0, 0.0]);
    /// assert_eq!(id.a(), [1.0, 0.0, 0.0]);
    /// ```
    pub fn identity() -> Self {
        Self {
            b: [F::one(), F::zero(), F::zero()],
            a: [F::zero(), F::zero()],
        }
    }

    /// Numerator `[b0, b1, b2]`.
    pub fn b(&self) -> [F; 3] {
        self.b
    }

    /// Denominator `[1, a1, a2]`.
    pub fn a(&self) -> [F; 3] {
        let [a1, a2] = self.a;
        [F::one(), a1, a2]
    }

    /// The same section with its numerator multiplied by `k` (dimensionless): how a cascade
    /// gain is folded into a section. `None` if a product is not finite.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let bq = Biquad::new([1.0, 0.5, 0.0], [1.0, -0.5, 0.0]).unwrap();
    /// assert_eq!(bq.scaled(2.0).unwrap().b(), [2.0, 1.0, 0.0]);
    /// ```
    pub fn scaled(&self, k: F) -> Option<Self> {
        let b = self.b.map(|c| c * k);
        b.iter()
            .all(|c| c.is_finite())
            .then_some(Self { b, a: self.a })
    }

    /// `H(z = 1) = (b0 + b1 + b2) / (1 + a1 + a2)`; `±inf` or NaN if there is a pole at `z = 1`.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let lp = Biquad::first_order([0.5, 0.0], [1.0, -0.5]).unwrap();
    /// assert_eq!(lp.dc_gain(), 1.0);
    /// ```
    pub fn dc_gain(&self) -> F {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        (b0 + b1 + b2) / (F::one() + a1 + a2)
    }

    /// Largest pole magnitude `max |p|` over the roots of `z^2 + a1 z + a2`, closed form.
    ///
    /// Complex pair (`a1^2 < 4 a2`): `sqrt(a2)`; real roots: `(|a1| + sqrt(a1^2 − 4 a2)) / 2`.
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let bq = Biquad::new([1.0, 0.0, 0.0], [1.0, 0.0, 0.81]).unwrap(); // p = ±0.9j
    /// assert!((bq.max_pole_magnitude() - 0.9_f64).abs() < 1e-15);
    /// ```
    pub fn max_pole_magnitude(&self) -> F {
        let [a1, a2] = self.a;
        let two = F::one() + F::one();
        let four = two + two;
        let disc = a1 * a1 - four * a2;
        if disc < F::zero() {
            a2.sqrt()
        } else {
            (a1.abs() + disc.sqrt()) / two
        }
    }

    /// `true` if both poles are strictly inside the unit circle (`max_pole_magnitude() < 1`).
    pub fn is_stable(&self) -> bool {
        self.max_pole_magnitude() < F::one()
    }

    /// `true` if the section feeds its output back (`a1 ≠ 0` or `a2 ≠ 0`). In such a section a
    /// non-finite value, once in the state, stays there (NaN/±inf is absorbing through the
    /// feedback), which lets [`crate::SosCascade::process_block`] check the state once per
    /// block instead of every output.
    pub fn has_feedback(&self) -> bool {
        let [a1, a2] = self.a;
        a1 != F::zero() || a2 != F::zero()
    }

    /// The same coefficients in another float type; `None` if one does not fit (not finite).
    ///
    /// ```
    /// use afc_core::Biquad;
    /// let bq = Biquad::new([1.0_f64, 0.5, 0.25], [1.0, -0.5, 0.0]).unwrap();
    /// let bq32: Biquad<f32> = bq.cast().unwrap();
    /// assert_eq!(bq32.b(), [1.0_f32, 0.5, 0.25]);
    /// let big = Biquad::new([1e300_f64, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
    /// assert!(big.cast::<f32>().is_none());
    /// ```
    pub fn cast<G: Sample>(&self) -> Option<Biquad<G>> {
        let c = |v: F| G::from(v).filter(|g| g.is_finite());
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        Some(Biquad {
            b: [c(b0)?, c(b1)?, c(b2)?],
            a: [c(a1)?, c(a2)?],
        })
    }
    /// One tick of transposed direct form II **without** the non-finite policy: `x` in, `y`
    /// out, the state updated in place (see [`Df2tState`]). A NaN/±inf `x` or an overflow
    /// leaves a non-finite state: this is the section step of a block ([`crate::SosCascade`],
    /// the controllers) that checks once for all its sections; a standalone filter uses
    /// [`process`](Self::process).
    ///
    /// ```
    /// use afc_core::{biquad::Df2tState, Biquad};
    /// let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    /// let mut s = Df2tState::default();
    /// assert_eq!((int.process_unchecked(&mut s, 1.0), int.process_unchecked(&mut s, 2.0)), (1.0, 3.0));
    /// ```
    #[inline(always)]
    pub fn process_unchecked(&self, state: &mut Df2tState<F>, x: F) -> F {
        let (y, next) = portable::df2t(self, *state, x);
        *state = next;
        y
    }

    /// Filters one sample `x`, returns `y` (transposed direct form II, see [`Df2tState`]).
    ///
    /// Non-finite samples (crate policy): a NaN/±inf `x` is treated as 0; if the update
    /// would leave a non-finite value in `state` or the output (overflow), the state is reset
    /// to zero and 0 is returned for this tick.
    ///
    /// Cost: the section step, one add (`s1 + s2`; a non-finite output always makes `s1`
    /// non-finite) and one predicted branch. The new state is written only after the check,
    /// so the rare recovery (cold path) still sees the old state and the input needs no test
    /// of its own. In `f32` on a Cortex-M4F/M7 this is the assembly kernel of
    /// [`crate::kernel`] (15 instructions, the same bits).
    ///
    /// ```
    /// use afc_core::{biquad::Df2tState, Biquad};
    /// let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    /// let mut s = Df2tState::default();
    /// assert_eq!(int.process(&mut s, 1.0), 1.0);
    /// assert_eq!(int.process(&mut s, f64::NAN), 1.0); // NaN counts as 0
    /// assert_eq!(int.process(&mut s, 2.0), 3.0);
    /// ```
    #[inline]
    pub fn process(&self, state: &mut Df2tState<F>, x: F) -> F {
        F::biquad_tick(self, state, x)
    }

    /// [`process`](Self::process) in plain Rust ([`crate::kernel::portable::biquad_tick`]).
    #[inline(always)]
    pub(crate) fn process_portable(&self, state: &mut Df2tState<F>, x: F) -> F {
        let (y, next) = portable::df2t(self, *state, x);
        // A non-finite `y` always makes `s1` non-finite (`a1 · y` is NaN even for `a1 = 0`).
        if next.sum().is_finite() {
            *state = next;
            y
        } else {
            // By value, so that the caller's state never escapes to the cold path and stays in
            // registers across a loop of ticks.
            let (y, recovered) = self.recover(*state, x);
            *state = recovered;
            y
        }
    }

    /// The checked tick from the old `state` with the input made finite: the result of
    /// [`process`](Self::process) when its fast path saw a non-finite value.
    #[cold]
    #[inline(never)]
    fn recover(&self, state: Df2tState<F>, x: F) -> (F, Df2tState<F>) {
        let (y, next) = portable::df2t(self, state, finite_or_zero(x));
        // The fast path's check, so that a non-finite `x` is processed exactly as 0 would be.
        if next.sum().is_finite() {
            (y, next)
        } else {
            (F::zero(), Df2tState::default())
        }
    }

    /// Filters `input` into `output` (`min(len)` samples), exactly as [`process`](Self::process)
    /// sample by sample, with the non-finite policy checked once per block: the state stays in
    /// registers and nothing is added per sample. A non-finite
    /// value anywhere in the block (input, overflow) stays in the state to the end (`a1 · y`
    /// and `a2 · y` are NaN for a non-finite `y`, even with `a1 = a2 = 0`), so the final state
    /// vouches for the whole block; if it is not finite, the block is run again from the saved
    /// initial state with the per-sample policy (rare). Use it for a DMA buffer.
    ///
    /// One exception to "exactly": [`process`](Self::process) also resets when the registers
    /// are finite but their sum overflows (registers within a factor 2 of `F::MAX`); the
    /// block only sees that if it lasts to the block's end. Outputs and state stay finite
    /// either way.
    ///
    /// ```
    /// use afc_core::{biquad::Df2tState, Biquad};
    /// let lp = Biquad::first_order([0.5, 0.0], [1.0, -0.5]).unwrap();
    /// let x = [1.0, f32::NAN, 1.0, 1.0];
    /// let mut y = [0.0; 4];
    /// lp.process_block(&mut Df2tState::default(), &x, &mut y);
    /// let mut s = Df2tState::default();
    /// assert_eq!(y, x.map(|v| lp.process(&mut s, v)));
    /// ```
    pub fn process_block(&self, state: &mut Df2tState<F>, input: &[F], output: &mut [F]) {
        let n = input.len().min(output.len());
        let (Some(input), Some(output)) = (input.get(..n), output.get_mut(..n)) else {
            return;
        };
        let start = *state;
        let mut s = start;
        F::df2t_block(self, &mut s, Block::From(input, output));
        if s.sum().is_finite() {
            *state = s;
        } else {
            *state = start;
            for (y, &x) in output.iter_mut().zip(input) {
                *y = self.process(state, x);
            }
        }
    }
}

impl<F: Sample> Default for Biquad<F> {
    /// The pass-through section ([`Biquad::identity`]).
    fn default() -> Self {
        Self::identity()
    }
}

impl<F: Sample> FrequencyResponse<F> for Biquad<F> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        poly_z_inv(&self.b, omega_t) / poly_z_inv(&self.a(), omega_t)
    }
}

fn check_finite<F: Sample>(what: &'static str, v: &[F]) -> Result<(), FilterError> {
    match v.iter().position(|c| !c.is_finite()) {
        Some(index) => Err(FilterError::NonFinite { what, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use crate::testing::{dft_of_impulse_response, isclose};
    use std::vec::Vec;

    fn resonator() -> Biquad<f64> {
        // poles 0.95 e^{±j0.3}, zeros at -1 and 0.5
        let r: f64 = 0.95;
        Biquad::new([0.2, 0.1, -0.1], [1.0, -2.0 * r * 0.3_f64.cos(), r * r]).unwrap()
    }

    #[test]
    fn biquad_difference_equation_uses_added_denominator_convention() {
        let bq = resonator();
        let [b0, b1, b2] = bq.b();
        let [_, a1, a2] = bq.a();
        let x = [1.0, -0.3, 0.7, 2.0, 0.0, -1.1, 0.4];
        let mut st = Df2tState::default();
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        for &xi in &x {
            let y_ref = b0 * xi + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            let y = bq.process(&mut st, xi);
            assert!(isclose(y, y_ref, 1e-14, 1e-15), "{y} vs {y_ref}");
            (x2, x1, y2, y1) = (x1, xi, y1, y_ref);
        }
    }

    #[test]
    fn biquad_frequency_response_matches_impulse_response_dft() {
        let bq = resonator();
        let mut st = Df2tState::default();
        let h: Vec<f64> = (0..4000)
            .map(|k| bq.process(&mut st, if k == 0 { 1.0 } else { 0.0 }))
            .collect();
        for i in 1..60 {
            let w = i as f64 * 0.05;
            let dft = dft_of_impulse_response(&h, w);
            let hw = bq.freq_response(w);
            assert!((dft - hw).norm() <= 1e-10 * hw.norm(), "w={w}");
        }
    }

    #[test]
    fn biquad_f32_frequency_response_matches_f64() {
        let bq = resonator();
        let bq32: Biquad<f32> = bq.cast().unwrap();
        for i in 1..30 {
            let w = i as f64 * 0.1;
            let h64 = bq.freq_response(w);
            let h32 = bq32.freq_response(w as f32);
            let d = Complex::new(h32.re as f64, h32.im as f64) - h64;
            assert!(d.norm() <= 1e-4 * h64.norm());
        }
    }

    #[test]
    fn biquad_dc_gain_and_pole_magnitude_closed_forms() {
        let bq = resonator();
        assert!(isclose(bq.max_pole_magnitude(), 0.95, 1e-14, 0.0));
        assert!(bq.is_stable() && bq.has_feedback());
        let dc = bq.freq_response(0.0);
        assert!(isclose(bq.dc_gain(), dc.re, 1e-14, 0.0));
        // real poles 0.9 and -0.5: a = [1, -0.4, -0.45]
        let real = Biquad::new([1.0, 0.0, 0.0], [1.0, -0.4, -0.45]).unwrap();
        assert!(isclose(real.max_pole_magnitude(), 0.9, 1e-14, 0.0));
        // marginal: poles ±1
        let marg = Biquad::new([1.0, 0.0, 0.0], [1.0, 0.0, -1.0]).unwrap();
        assert_eq!(marg.max_pole_magnitude(), 1.0);
        assert!(!marg.is_stable());
        let int = Biquad::<f64>::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
        assert!(!int.dc_gain().is_finite());
        assert!(!Biquad::new([1.0, 2.0, 1.0], [1.0, 0.0, 0.0])
            .unwrap()
            .has_feedback());
    }

    #[test]
    fn biquad_new_rejects_non_finite_and_zero_a0() {
        assert_eq!(
            Biquad::new([1.0, f64::NAN, 0.0], [1.0, 0.0, 0.0]),
            Err(FilterError::NonFinite {
                what: "b",
                index: 1
            })
        );
        assert_eq!(
            Biquad::new([1.0, 0.0, 0.0], [1.0, 0.0, f64::INFINITY]),
            Err(FilterError::NonFinite {
                what: "a",
                index: 2
            })
        );
        assert_eq!(
            Biquad::new([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            Err(FilterError::ZeroLeadingDenominator)
        );
        assert_eq!(
            Biquad::new([1e300, 0.0, 0.0], [1e-300, 0.0, 0.0]),
            Err(FilterError::NonFinite {
                what: "b/a0",
                index: 0
            })
        );
    }

    #[test]
    fn biquad_identity_passes_input_through() {
        let id = Biquad::<f32>::identity();
        let mut st = Df2tState::default();
        for x in [1.0_f32, -2.5, 3.25] {
            assert_eq!(id.process(&mut st, x), x);
        }
        assert_eq!(id.freq_response(0.7), Complex::new(1.0, 0.0));
    }

    fn check_non_finite_policy<F: Sample + core::fmt::Debug>(bq: Biquad<F>, huge: F) {
        let input = |k: usize| F::from((k as f64 * 0.37).sin()).unwrap();
        // NaN / ±inf count as zero: compare with a run that sees zeros there.
        let mut st = Df2tState::default();
        let mut st_ref = Df2tState::default();
        for k in 0..200 {
            let (x, x_ref) = match k {
                50 => (F::nan(), F::zero()),
                51 => (F::infinity(), F::zero()),
                52 => (F::neg_infinity(), F::zero()),
                _ => (input(k), input(k)),
            };
            let y = bq.process(&mut st, x);
            let y_ref = bq.process(&mut st_ref, x_ref);
            assert_eq!(y, y_ref);
            assert!(st.is_finite());
        }
        // Huge finite inputs (1e300 / 1e38) never leave a non-finite state.
        let mut st = Df2tState::default();
        for _ in 0..2000 {
            assert!(bq.process(&mut st, huge).is_finite());
            assert!(st.is_finite());
        }
        // Overflowing inputs reset the state, after which the block is fresh.
        let mut st = Df2tState::default();
        let mut reset_seen = false;
        for _ in 0..2000 {
            bq.process(&mut st, F::max_value());
            assert!(st.is_finite());
            if st == Df2tState::default() {
                reset_seen = true;
                break;
            }
        }
        assert!(reset_seen, "huge input never overflowed");
        let mut fresh = Df2tState::default();
        for k in 0..100 {
            assert_eq!(
                bq.process(&mut st, input(k)),
                bq.process(&mut fresh, input(k))
            );
        }
    }

    #[test]
    fn biquad_non_finite_input_is_zero_and_overflow_resets_f64() {
        check_non_finite_policy(resonator(), 1e300);
    }

    #[test]
    fn biquad_non_finite_input_is_zero_and_overflow_resets_f32() {
        check_non_finite_policy(resonator().cast::<f32>().unwrap(), 1e38);
    }

    #[test]
    fn biquad_huge_finite_input_is_processed_linearly() {
        // Scaling by a power of two is exact, so a huge but non-overflowing input must give
        // exactly the scaled output of the small input.
        let bq = resonator();
        let scale = 2.0_f64.powi(990);
        let (mut s1, mut s2) = (Df2tState::default(), Df2tState::default());
        for k in 0..300 {
            let x = (k as f64 * 0.21).cos();
            let y1 = bq.process(&mut s1, x);
            let y2 = bq.process(&mut s2, x * scale);
            assert_eq!(y2, y1 * scale);
        }
    }

    /// Blocks of every length, with NaN, ±inf and overflowing samples anywhere, give exactly
    /// the outputs and the final state of `process` sample by sample (also for a section
    /// without feedback, where a NaN leaves the state after two samples).
    #[test]
    fn biquad_block_equals_sample_by_sample_including_non_finite_samples() {
        let fir = Biquad::new([0.5, 0.25, 0.125], [1.0, 0.0, 0.0]).unwrap();
        for bq in [resonator(), fir] {
            let mut s_block = Df2tState::default();
            let mut s_ref = Df2tState::default();
            let mut k = 0usize;
            for len in [1usize, 2, 3, 7, 64, 65] {
                let x: Vec<f64> = (0..len)
                    .map(|_| {
                        k += 1;
                        match (k * 7919) % 41 {
                            0 => f64::NAN,
                            1 => f64::INFINITY,
                            2 => f64::MAX,
                            _ => ((k as f64) * 0.3).sin(),
                        }
                    })
                    .collect();
                let mut y = std::vec![0.0; len];
                bq.process_block(&mut s_block, &x, &mut y);
                let y_ref: Vec<f64> = x.iter().map(|&v| bq.process(&mut s_ref, v)).collect();
                assert_eq!(
                    y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    y_ref.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
                assert_eq!(s_block, s_ref);
            }
        }
    }
}
