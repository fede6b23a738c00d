//! The arithmetic under the filters' ticks, one implementation per sample type.
//!
//! Every run-time block is generic over its sample type, and the three loops that dominate
//! a tick (the transposed-direct-form-II section, a section over a block, the FIR dot
//! product) are the [`Sample`] trait's methods, so that a type can run them its own way:
//!
//! - `f64` everywhere, and `f32` on every target but one, run the portable Rust of
//!   [`portable`];
//! - `f32` on a 32-bit Arm core with a hard-float FPU (`thumbv7em-none-eabihf`: Cortex-M4F,
//!   M7) runs inline assembly (module `arm`, the one place of the workspace that may use
//!   `unsafe`) whose only difference is that it loads coefficients, states and samples with
//!   multi-register `vldm`/`vstm`, which LLVM does not form for these cores: the same
//!   operations in the same order, so **the same bits** (`vmla`/`vmls` round the product
//!   before the add, exactly as Rust's `a * b + c`, which never contracts to a fused
//!   multiply-add). The firmware (`firmware/cortex-m4`) checks that equality on the core
//!   against [`portable`], input by input, NaN and infinities included, and fails otherwise.
//!
//! The trait is sealed: it exists to pick a kernel, not to be implemented elsewhere.

use crate::biquad::{Biquad, Df2tState};
use crate::sos::{SosCascade, SosState};
use num_traits::Float;

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
mod arm;

mod sealed {
    /// Only the sample types this crate has kernels for.
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// Where a block kernel reads its input: another slice, or the output slice itself.
#[derive(Debug)]
pub enum Block<'a, F> {
    /// `input[i]` in, `output[i]` out, over `min(len)` samples.
    From(&'a [F], &'a mut [F]),
    /// Each sample replaced by its output.
    InPlace(&'a mut [F]),
}

/// A sample type of the run-time blocks: `f32` or `f64` (sealed).
///
/// The methods are the kernels of the standalone ticks; their defaults are [`portable`]'s,
/// and a type overrides them only with the same arithmetic, bit for bit (module docs).
/// Inside a controller the sections run inline ([`portable::df2t`]) with the rest of the
/// tick, on every target.
pub trait Sample: Float + sealed::Sealed {
    /// [`Biquad::process`]: one checked tick of a standalone section.
    #[inline(always)]
    fn biquad_tick(section: &Biquad<Self>, state: &mut Df2tState<Self>, x: Self) -> Self {
        portable::biquad_tick(section, state, x)
    }

    /// [`SosCascade::process`]: one checked tick of a standalone cascade.
    #[inline(always)]
    fn cascade_tick<const N: usize>(
        cascade: &SosCascade<Self, N>,
        state: &mut SosState<Self, N>,
        x: Self,
    ) -> Self {
        portable::cascade_tick(cascade, state, x)
    }

    /// The output of an `N`-tap FIR ([`portable::fir_output`]).
    #[inline(always)]
    fn fir_output<const N: usize>(
        taps: &[Self; N],
        line: &[[Self; N]; 2],
        next: usize,
        x: Self,
    ) -> Self {
        portable::fir_output(taps, line, next, x)
    }

    /// [`portable::df2t`] over a block of samples, `state` updated to the block's end
    /// ([`portable::df2t_block`]).
    #[inline(always)]
    fn df2t_block(section: &Biquad<Self>, state: &mut Df2tState<Self>, block: Block<'_, Self>) {
        portable::df2t_block(section, state, block);
    }
}

impl Sample for f64 {}

#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
impl Sample for f32 {}

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
impl Sample for f32 {
    #[inline(always)]
    fn biquad_tick(section: &Biquad<f32>, state: &mut Df2tState<f32>, x: f32) -> f32 {
        arm::biquad_tick(section, state, x)
    }

    #[inline(always)]
    fn cascade_tick<const N: usize>(
        cascade: &SosCascade<f32, N>,
        state: &mut SosState<f32, N>,
        x: f32,
    ) -> f32 {
        if N == 0 {
            portable::cascade_tick(cascade, state, x)
        } else {
            arm::cascade_tick(cascade, state, x)
        }
    }

    #[inline(always)]
    fn fir_output<const N: usize>(
        taps: &[f32; N],
        line: &[[f32; N]; 2],
        next: usize,
        x: f32,
    ) -> f32 {
        if N < 2 {
            portable::fir_output(taps, line, next, x)
        } else {
            arm::fir_output(taps, line, next, x)
        }
    }

    #[inline(always)]
    fn df2t_block(section: &Biquad<f32>, state: &mut Df2tState<f32>, block: Block<'_, f32>) {
        arm::df2t_block(section, state, block);
    }
}

/// The kernels in plain Rust: what every type runs unless it has its own, and the reference
/// the firmware checks the Arm kernels against.
pub mod portable {
    use super::{Biquad, Block, Df2tState, Float, Sample, SosCascade, SosState};

    /// [`Biquad::process`] in plain Rust.
    #[inline(always)]
    pub fn biquad_tick<F: Sample>(section: &Biquad<F>, state: &mut Df2tState<F>, x: F) -> F {
        section.process_portable(state, x)
    }

    /// [`SosCascade::process`] in plain Rust.
    #[inline(always)]
    pub fn cascade_tick<F: Sample, const N: usize>(
        cascade: &SosCascade<F, N>,
        state: &mut SosState<F, N>,
        x: F,
    ) -> F {
        cascade.process_portable(state, x)
    }

    /// `h_0 x + Σ_{i≥1} h_i w_i` of an `N`-tap FIR whose double-length delay line is `line`
    /// (flattened) and whose next sample goes to `next` (`< N`; clamped to `N − 1`): the window
    /// `w = line[next + 1 .. next + N]` holds the kept samples, newest first. One accumulator,
    /// in tap order. 0 for `N = 0`.
    #[inline(always)]
    pub fn fir_output<F: Float, const N: usize>(
        taps: &[F; N],
        line: &[[F; N]; 2],
        next: usize,
        x: F,
    ) -> F {
        let next = next.min(N.saturating_sub(1));
        let kept = line.as_flattened().get(next + 1..next + N).unwrap_or(&[]);
        match taps.split_first() {
            Some((&h0, rest)) => dot(h0 * x, rest, kept),
            None => F::zero(),
        }
    }

    /// One transposed-direct-form-II step: `y = s1 + b0 x`, `s1 ← (s2 + b1 x) − a1 y`,
    /// `s2 ← b2 x − a2 y`; returns `(y, [s1, s2])`.
    ///
    /// Association matters for speed: the terms that do not depend on `y` are summed first,
    /// so the loop-carried chain per sample is one add, one multiply, one subtract.
    #[inline(always)]
    pub fn df2t<F: Float>(section: &Biquad<F>, state: Df2tState<F>, x: F) -> (F, Df2tState<F>) {
        let [b0, b1, b2] = section.b;
        let [a1, a2] = section.a;
        let y = state.s1 + b0 * x;
        let s1 = (state.s2 + b1 * x) - a1 * y;
        let s2 = b2 * x - a2 * y;
        (y, Df2tState { s1, s2 })
    }

    /// [`df2t`] sample by sample over `block`, the state in registers.
    #[inline(always)]
    pub fn df2t_block<F: Float>(
        section: &Biquad<F>,
        state: &mut Df2tState<F>,
        block: Block<'_, F>,
    ) {
        let mut s = *state;
        let mut step = |x: F| {
            let (y, next) = df2t(section, s, x);
            s = next;
            y
        };
        match block {
            Block::From(input, output) => {
                for (y, &x) in output.iter_mut().zip(input) {
                    *y = step(x);
                }
            }
            Block::InPlace(samples) => {
                for y in samples.iter_mut() {
                    *y = step(*y);
                }
            }
        }
        *state = s;
    }

    /// `acc + Σ_i h_i w_i` over `min(len)` terms, in index order with one accumulator
    /// (`((acc + h_0 w_0) + h_1 w_1) + …`), four terms per loop iteration.
    #[inline(always)]
    pub fn dot<F: Float>(acc: F, h: &[F], w: &[F]) -> F {
        let n = h.len().min(w.len());
        let (h, w) = (h.get(..n).unwrap_or(&[]), w.get(..n).unwrap_or(&[]));
        let (h4, h_rest) = h.as_chunks::<4>();
        let (w4, w_rest) = w.as_chunks::<4>();
        let acc = h4.iter().zip(w4).fold(acc, |acc, (h, w)| {
            let [h0, h1, h2, h3] = *h;
            let [w0, w1, w2, w3] = *w;
            acc + h0 * w0 + h1 * w1 + h2 * w2 + h3 * w3
        });
        h_rest
            .iter()
            .zip(w_rest)
            .fold(acc, |acc, (&h, &w)| acc + h * w)
    }
}
