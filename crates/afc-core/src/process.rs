//! One shape for every tick: [`dsp_process::SplitProcess`] (the trait `idsp` and stabilizer-
//! style firmware compose with): the block's coefficients are `&self`, its state is a separate
//! `&mut S`, one sample in, one out; `block(&self, &mut S, &[x], &mut [y])` runs a DMA buffer.
//!
//! Every run-time block of this crate has that shape as its inherent tick, named `process`
//! everywhere (`process(&self, &mut S, x) -> y`, the checked tick: the documented non-finite
//! policy, a NaN/inf sample is processed as 0, the state never left non-finite), and
//! implements the trait with it. A block that maps one sample to one sample also has
//! `process_block(&self, &mut S, &[x], &mut [y])` (`min(len)` samples, exactly the ticks one
//! by one). Where a block offers its tick without the policy, for blocks built on top that
//! check once for all their parts, it is called `process_unchecked`.
//!
//! | block | state `S` | `x → y` | inherent tick | block form |
//! |---|---|---|---|---|
//! | [`Biquad`] | [`Df2tState`] | `F → F` | [`Biquad::process`] | [`Biquad::process_block`] (checked once per block) |
//! | [`SosCascade`] (= [`Iir`](crate::Iir)) | [`SosState`] | `F → F` | [`SosCascade::process`] | [`SosCascade::process_block`] (checked once per block) |
//! | [`Fir`] | [`FirState`] | `F → F` | [`Fir::process`] | [`Fir::process_block`] |
//! | [`AfcChannel`] | [`AfcChannelState`] | `e → u` | [`AfcChannel::process`] | [`AfcChannel::process_block`] |
//! | [`AfcBank`] | [`AfcBankState`] | `e → u` | [`AfcBank::process`] | [`AfcBank::process_block`] |
//! | [`MisoController`] | [`MisoState`] | `e → MisoOutput` | [`MisoController::process`] | — |
//! | [`Saturation`] | `()` | `F → F` | [`Saturation::process`] | [`Saturation::process_block`] |
//! | [`HysteresisCompensator`] | [`HysteresisCompensatorState`] | `r → u_h` | [`HysteresisCompensator::process`] | [`HysteresisCompensator::process_block`] |
//! | [`Ptos`] | `()` | `(e, v) → u` | [`Ptos::process`] | — |
//! | [`Playback`] | [`PlaybackState`] | `() → r` | [`Playback::process`] | — |
//!
//! Blocks then compose generically, e.g. the tuple `(notch, fir)` is the series connection
//! with state `(Df2tState, FirState)` (`dsp_process`'s composition), and a simulator or a
//! Python binding needs no controller trait of its own.
//!
//! ```
//! use afc_core::{Biquad, Df2tState, Fir, FirState};
//! use dsp_process::SplitProcess;
//! # fn main() -> Result<(), afc_core::FilterError> {
//! let notch = Biquad::new([0.9_f32, -1.6, 0.9], [1.0, -1.6, 0.8])?;
//! let average = Fir::new([0.25_f32; 4])?;
//! let chain = (notch, average);
//! let mut state = (Df2tState::default(), FirState::default());
//! let (x, mut y) = ([1.0_f32; 64], [0.0_f32; 64]);
//! chain.block(&mut state, &x, &mut y); // one DMA buffer through both
//! assert!(y.iter().all(|v| v.is_finite()));
//! # Ok(()) }
//! ```

use crate::afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState};
use crate::hysteresis_compensator::{HysteresisCompensator, HysteresisCompensatorState};
use crate::kernel::Sample;
use crate::miso::{MisoController, MisoOutput, MisoState};
use crate::playback::{Playback, PlaybackState};
use crate::ptos::Ptos;
use crate::{Biquad, Df2tState, Fir, FirState, Saturation, SosCascade, SosState};
use dsp_process::{SplitInplace, SplitProcess};

impl<F: Sample> SplitProcess<F, F, Df2tState<F>> for Biquad<F> {
    #[inline(always)]
    fn process(&self, state: &mut Df2tState<F>, x: F) -> F {
        Biquad::process(self, state, x)
    }

    fn block(&self, state: &mut Df2tState<F>, x: &[F], y: &mut [F]) {
        self.process_block(state, x, y);
    }
}

impl<F: Sample, const N: usize> SplitProcess<F, F, SosState<F, N>> for SosCascade<F, N> {
    #[inline(always)]
    fn process(&self, state: &mut SosState<F, N>, x: F) -> F {
        SosCascade::process(self, state, x)
    }

    fn block(&self, state: &mut SosState<F, N>, x: &[F], y: &mut [F]) {
        self.process_block(state, x, y);
    }
}

/// The block form of a block whose checked tick has no per-block shortcut: the ticks one by
/// one, as an inherent `process_block` (the same for every such block) and as the trait's
/// `block`.
macro_rules! sample_by_sample {
    ($($block:ty, $state:ty, [$($g:tt)*];)*) => {$(
        impl<F: Sample $($g)*> $block {
            /// Runs `input` into `output` (`min(len)` samples), exactly
            /// [`process`](Self::process) sample by sample (e.g. a DMA buffer).
            pub fn process_block(&self, state: &mut $state, input: &[F], output: &mut [F]) {
                for (y, &x) in output.iter_mut().zip(input) {
                    *y = self.process(state, x);
                }
            }
        }

        impl<F: Sample $($g)*> SplitProcess<F, F, $state> for $block {
            #[inline(always)]
            fn process(&self, state: &mut $state, x: F) -> F {
                <$block>::process(self, state, x)
            }

            fn block(&self, state: &mut $state, x: &[F], y: &mut [F]) {
                self.process_block(state, x, y);
            }
        }
    )*};
}

sample_by_sample! {
    Fir<F, N>, FirState<F, N>, [, const N: usize];
    AfcChannel<F>, AfcChannelState<F>, [];
    AfcBank<F, N>, AfcBankState<F, N>, [, const N: usize];
    Saturation<F>, (), [];
    HysteresisCompensator<F>, HysteresisCompensatorState<F>, [];
}

impl<
        F: Sample,
        const A: usize,
        const C: usize,
        const NN: usize,
        const B: usize,
        const S: usize,
    > SplitProcess<F, MisoOutput<F, A>, MisoState<F, A, C, NN, B, S>>
    for MisoController<F, A, C, NN, B, S>
{
    #[inline(always)]
    fn process(&self, state: &mut MisoState<F, A, C, NN, B, S>, e: F) -> MisoOutput<F, A> {
        MisoController::process(self, state, e)
    }
}

impl<F: Sample> SplitProcess<(F, F), F> for Ptos<F> {
    #[inline(always)]
    fn process(&self, state: &mut (), x: (F, F)) -> F {
        Ptos::process(self, state, x)
    }
}

impl<F: Sample, const N: usize> SplitProcess<(), F, PlaybackState> for Playback<F, N> {
    #[inline(always)]
    fn process(&self, state: &mut PlaybackState, x: ()) -> F {
        Playback::process(self, state, x)
    }
}

/// In-place blocks (`SplitInplace`, what `dsp_process` needs to chain a block after another):
/// the default per-sample loop over the checked tick.
macro_rules! in_place {
    ($($block:ty, $state:ty, [$($g:tt)*];)*) => {$(
        impl<F: Sample $($g)*> SplitInplace<F, $state> for $block {}
    )*};
}

in_place! {
    Biquad<F>, Df2tState<F>, [];
    SosCascade<F, N>, SosState<F, N>, [, const N: usize];
    Fir<F, N>, FirState<F, N>, [, const N: usize];
    AfcChannel<F>, AfcChannelState<F>, [];
    AfcBank<F, N>, AfcBankState<F, N>, [, const N: usize];
    Saturation<F>, (), [];
    HysteresisCompensator<F>, HysteresisCompensatorState<F>, [];
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// A test signal with NaN/inf bursts (the checked ticks' policy must hold through
    /// `block`).
    fn signal(n: usize) -> Vec<f32> {
        (0..n)
            .map(|k| match k {
                17 => f32::NAN,
                40 => f32::INFINITY,
                _ => ((k * 7919) % 2001) as f32 / 1000.0 - 1.0,
            })
            .collect()
    }

    /// `block` through the trait gives the same bits as the inherent tick sample by sample.
    fn block_equals_ticks<P, S: Default>(p: &P, tick: impl Fn(&P, &mut S, f32) -> f32)
    where
        P: SplitProcess<f32, f32, S>,
    {
        let x = signal(300);
        let mut y = std::vec![0.0; x.len()];
        p.block(&mut S::default(), &x, &mut y);
        let mut s = S::default();
        for (k, (&xk, &yk)) in x.iter().zip(&y).enumerate() {
            assert_eq!(tick(p, &mut s, xk).to_bits(), yk.to_bits(), "sample {k}");
        }
        assert!(y.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn every_block_through_the_trait_equals_its_own_tick() {
        let bq = Biquad::new([0.9_f32, -1.6, 0.9], [1.0, -1.6, 0.8]).unwrap();
        block_equals_ticks(&bq, |b, s, x| b.process(s, x));
        let sos = SosCascade::new(2.0_f32, [bq; 3]).unwrap();
        block_equals_ticks(&sos, |b, s: &mut SosState<f32, 3>, x| b.process(s, x));
        let fir = Fir::new([0.1_f32, 0.2, 0.3, 0.2, 0.1, -0.05, 0.02]).unwrap();
        block_equals_ticks(&fir, |b, s: &mut FirState<f32, 7>, x| b.process(s, x));
        let ch = AfcChannel::from_period(3, 200, 2.0e-3_f32, -1.0e-3).unwrap();
        block_equals_ticks(&ch, |b, s, x| b.process(s, x));
        let bank =
            AfcBank::<f32, 2>::new(&[AfcChannel::from_period(1, 200, 2.0e-3, 1.0e-3).unwrap(), ch])
                .unwrap();
        block_equals_ticks(&bank, |b, s: &mut AfcBankState<f32, 2>, x| b.process(s, x));
        let sat = Saturation::new(-0.5_f32, 0.5).unwrap();
        block_equals_ticks(&sat, |b, s: &mut (), x| b.process(s, x));
        let ch = crate::ChCoefficients::from_ch(2.10e-2_f32, 1.47e-1, 4.29e-3).unwrap();
        block_equals_ticks(&HysteresisCompensator::new(ch), |b, s, x| b.process(s, x));
    }

    /// A tuple is the series connection: the same bits as feeding one block's output to the
    /// next by hand.
    #[test]
    fn a_tuple_of_blocks_is_their_series_connection() {
        let bq = Biquad::new([0.9_f32, -1.6, 0.9], [1.0, -1.6, 0.8]).unwrap();
        let fir = Fir::new([0.25_f32; 4]).unwrap();
        let chain = (bq, fir);
        let x = signal(200);
        let mut y = std::vec![0.0_f32; x.len()];
        chain.block(&mut (Df2tState::default(), FirState::default()), &x, &mut y);
        let (mut s1, mut s2) = (Df2tState::default(), FirState::default());
        for (&xk, &yk) in x.iter().zip(&y) {
            let v = bq.process(&mut s1, xk);
            assert_eq!(fir.process(&mut s2, v).to_bits(), yk.to_bits());
        }
    }
}
