//! The arithmetic under the filters' ticks, one implementation per sample type.
//!
//! Every run-time block is generic over its sample type, and the loops that dominate a tick
//! are the [`Sample`] trait's methods, so that a type can run them its own way: the
//! transposed-direct-form-II section (a standalone biquad or cascade with its non-finite
//! policy, a section over a block, a controller's sections without checks), the FIR dot
//! product, a run of AFC channels one rotation apart, and a controller's walk over several AFC banks on one grid ([`WalkPlan`]):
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

use crate::afc::{AfcError, AfcLearning};
use crate::biquad::{Biquad, Df2tState};
use crate::sos::{SosCascade, SosState};
use core::num::NonZeroU32;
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

/// One run of a controller's walk over several AFC banks ([`WalkPlan`]): `len ≥ 1` channels
/// of bank `bank` from channel `start`, reached after `extra` gap rotations beyond the one
/// that follows every channel (for the first run: the rotations from the base phasor).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct WalkSegment {
    pub(crate) bank: u16,
    pub(crate) start: u16,
    pub(crate) len: u16,
    pub(crate) extra: u16,
}

impl WalkSegment {
    /// `len` channels of bank `bank` from channel `start`, after `extra` rotations (type docs).
    pub const fn new(bank: u16, start: u16, len: u16, extra: u16) -> Self {
        Self {
            bank,
            start,
            len,
            extra,
        }
    }
}

/// The grid a walk's phasors come from ([`WalkPlan`]): the base phasor's harmonic `step`
/// (its phase count advances by it each tick), the period `M` (`0 < step < M`), `π/(2M)` in
/// the sample type, and whether the gap phasor is the base phasor squared (`g = 2b`) or the
/// base phasor itself (`g = b`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct WalkPhase<F> {
    pub(crate) step: u32,
    pub(crate) period: NonZeroU32,
    pub(crate) rad_per_quarter_count: F,
    pub(crate) squared: bool,
}

impl<F> WalkPhase<F> {
    /// The grid of harmonic `step` of a period of `period` samples, `π/(2M)` rad in `F`, gap
    /// phasor squared or not (type docs). Errors: [`AfcError::HarmonicOutOfRange`] unless
    /// `0 < 2·step < period` (a bank's base harmonic always is).
    pub fn new(
        step: u32,
        period: NonZeroU32,
        rad_per_quarter_count: F,
        squared: bool,
    ) -> Result<Self, AfcError> {
        if step == 0 || 2 * u64::from(step) >= u64::from(period.get()) {
            return Err(AfcError::HarmonicOutOfRange {
                harmonic: step,
                period_samples: period.get(),
            });
        }
        Ok(Self {
            step,
            period,
            rad_per_quarter_count,
            squared,
        })
    }

    /// A phase count `count < M` one tick on: `(count + step) mod M`.
    #[inline(always)]
    pub fn advance(&self, count: u32) -> u32 {
        let next = count.wrapping_add(self.step);
        if next >= self.period.get() {
            next.wrapping_sub(self.period.get())
        } else {
            next
        }
    }
}

/// Most runs a [`WalkPlan`] holds (the AFC-DISO paper's proposed scheme needs 3).
pub const MAX_WALK_SEGMENTS: usize = 4;

/// The runs of a walk over banks of `B` channel slots each and the grid of their phasors,
/// checked once when made: every run has a channel, fits its bank's `B` slots and names a
/// bank below [`banks`](Self::banks) (what the kernels may then rely on). Planned by a
/// controller (`crate::miso`). `#[repr(C)]`: the Arm kernel reads it by offset.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct WalkPlan<F, const B: usize> {
    segments: [WalkSegment; MAX_WALK_SEGMENTS],
    len: u32,
    banks: u32,
    phase: WalkPhase<F>,
}

impl<F: Copy, const B: usize> WalkPlan<F, B> {
    /// The plan of `segments` over `banks` banks on the grid `phase`. Errors:
    /// [`AfcError::InvalidWalk`] if there is no run or more than [`MAX_WALK_SEGMENTS`], or a
    /// run has no channel, does not fit its bank's `B` slots or names a bank `≥ banks`.
    ///
    /// ```
    /// use afc_core::kernel::{WalkPhase, WalkPlan, WalkSegment};
    /// use core::num::NonZeroU32;
    /// let m = NonZeroU32::new(200).unwrap();
    /// let phase = WalkPhase::new(1, m, core::f32::consts::FRAC_PI_2 / 200.0, true).unwrap();
    /// // Table 6: lower 1…9, upper 11…19, lower 21
    /// let runs = [WalkSegment::new(0, 0, 5, 0), WalkSegment::new(1, 0, 5, 0), WalkSegment::new(0, 5, 1, 0)];
    /// assert!(WalkPlan::<f32, 6>::new(&runs, 2, phase).is_ok());
    /// assert!(WalkPlan::<f32, 5>::new(&runs, 2, phase).is_err()); // channel 5 of 5 slots
    /// ```
    pub fn new(
        segments: &[WalkSegment],
        banks: usize,
        phase: WalkPhase<F>,
    ) -> Result<Self, AfcError> {
        let wrong = |index, reason| Err(AfcError::InvalidWalk { index, reason });
        if segments.is_empty() || segments.len() > MAX_WALK_SEGMENTS {
            return wrong(segments.len(), "a walk has 1 to MAX_WALK_SEGMENTS = 4 runs");
        }
        for (index, s) in segments.iter().enumerate() {
            if s.len == 0 {
                return wrong(index, "has no channel");
            }
            if usize::from(s.bank) >= banks {
                return wrong(index, "names a bank beyond the walk's banks");
            }
            if usize::from(s.start) + usize::from(s.len) > B {
                return wrong(index, "reaches beyond its bank's channel slots");
            }
        }
        let mut all = [WalkSegment::new(0, 0, 0, 0); MAX_WALK_SEGMENTS];
        all.iter_mut()
            .zip(segments)
            .for_each(|(slot, s)| *slot = *s);
        let count = |n: usize| {
            u32::try_from(n).map_err(|_| AfcError::InvalidWalk {
                index: n,
                reason: "too many banks",
            })
        };
        Ok(Self {
            segments: all,
            len: count(segments.len())?,
            banks: count(banks)?,
            phase,
        })
    }

    /// The runs, in walk order (at least one).
    pub fn segments(&self) -> &[WalkSegment] {
        self.segments.get(..self.len as usize).unwrap_or(&[])
    }

    /// Every run's bank is below this.
    pub fn banks(&self) -> usize {
        self.banks as usize
    }

    /// The grid of the walk's phasors.
    pub fn phase(&self) -> WalkPhase<F> {
        self.phase
    }
}

/// A sample type of the run-time blocks: `f32` or `f64` (sealed).
///
/// The methods are the kernels of the ticks; their defaults are [`portable`]'s, and a type
/// overrides them only with the same arithmetic, bit for bit (module docs). What a
/// controller adds around them (its one non-finite check, the anti-windup, the clamps) is
/// Rust on every target.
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

    /// [`SosCascade::process_unchecked_summing`]: the sections without checks, in place.
    #[inline(always)]
    fn cascade_summing<const N: usize>(
        cascade: &SosCascade<Self, N>,
        state: &mut SosState<Self, N>,
        x: Self,
        sum: Self,
    ) -> (Self, Self) {
        let (y, sum, new) = portable::cascade_summing(cascade, state, x, sum);
        *state = new;
        (y, sum)
    }

    /// [`SosCascade::process_unchecked_summing_into`]: the sections without checks, from
    /// `old` into `new`.
    #[inline(always)]
    fn cascade_summing_into<const N: usize>(
        cascade: &SosCascade<Self, N>,
        old: &SosState<Self, N>,
        new: &mut SosState<Self, N>,
        x: Self,
        sum: Self,
    ) -> (Self, Self) {
        let (y, sum, next) = portable::cascade_summing(cascade, old, x, sum);
        *new = next;
        (y, sum)
    }

    /// A controller chain's two cascades without checks ([`portable::chain_summing`]).
    #[allow(clippy::too_many_arguments)] // a chain's two cascades, its input, AFC addend, sum
    #[inline(always)]
    fn chain_summing<const C: usize, const NN: usize>(
        controller: &SosCascade<Self, C>,
        old: &SosState<Self, C>,
        new: &mut SosState<Self, C>,
        notch: &SosCascade<Self, NN>,
        notch_state: &mut SosState<Self, NN>,
        x: Self,
        a: Self,
        sum: Self,
    ) -> (Self, Self) {
        portable::chain_summing(controller, old, new, notch, notch_state, x, a, sum)
    }

    /// Plain AFC channels one gap rotation apart ([`portable::afc_segment`]).
    #[inline(always)]
    fn afc_segment<const LEARN: bool>(
        learning: &[AfcLearning<Self>],
        pq: &mut [[Self; 2]],
        e: Self,
        phasor: (Self, Self),
        gap: (Self, Self),
        acc: Self,
    ) -> (Self, (Self, Self)) {
        portable::afc_segment::<Self, LEARN>(learning, pq, e, phasor, gap, acc)
    }

    /// A walk of learning, plain channels over several banks along `plan` at the base phase
    /// count `*count` (advanced one tick on return; [`portable::walk`]).
    #[inline(always)]
    fn afc_walk<const B: usize>(
        plan: &WalkPlan<Self, B>,
        learning: &[&[AfcLearning<Self>; B]],
        pq: &mut [&mut [[Self; 2]; B]],
        e: Self,
        count: &mut u32,
        accs: &mut [Self],
    ) {
        portable::walk(plan, learning, pq, e, count, accs);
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

    #[inline(always)]
    fn cascade_summing<const N: usize>(
        cascade: &SosCascade<f32, N>,
        state: &mut SosState<f32, N>,
        x: f32,
        sum: f32,
    ) -> (f32, f32) {
        if N == 0 {
            (x, sum)
        } else {
            arm::cascade_summing(cascade, state, x, sum)
        }
    }

    #[inline(always)]
    fn cascade_summing_into<const N: usize>(
        cascade: &SosCascade<f32, N>,
        old: &SosState<f32, N>,
        new: &mut SosState<f32, N>,
        x: f32,
        sum: f32,
    ) -> (f32, f32) {
        if N == 0 {
            (x, sum)
        } else {
            arm::cascade_summing_into(cascade, old, new, x, sum)
        }
    }

    #[inline(always)]
    fn chain_summing<const C: usize, const NN: usize>(
        controller: &SosCascade<f32, C>,
        old: &SosState<f32, C>,
        new: &mut SosState<f32, C>,
        notch: &SosCascade<f32, NN>,
        notch_state: &mut SosState<f32, NN>,
        x: f32,
        a: f32,
        sum: f32,
    ) -> (f32, f32) {
        if C == 0 || NN == 0 {
            let (v, sum) = Self::cascade_summing_into(controller, old, new, x, sum);
            Self::cascade_summing(notch, notch_state, v + a, sum)
        } else {
            arm::chain_summing(controller, old, new, notch, notch_state, x, a, sum)
        }
    }

    #[inline(always)]
    fn afc_walk<const B: usize>(
        plan: &WalkPlan<f32, B>,
        learning: &[&[AfcLearning<f32>; B]],
        pq: &mut [&mut [[f32; 2]; B]],
        e: f32,
        count: &mut u32,
        accs: &mut [f32],
    ) {
        arm::afc_walk(plan, learning, pq, e, count, accs);
    }

    #[inline(always)]
    fn afc_segment<const LEARN: bool>(
        learning: &[AfcLearning<f32>],
        pq: &mut [[f32; 2]],
        e: f32,
        phasor: (f32, f32),
        gap: (f32, f32),
        acc: f32,
    ) -> (f32, (f32, f32)) {
        if LEARN {
            arm::afc_segment_learn(learning, pq, e, phasor, gap, acc)
        } else {
            portable::afc_segment::<f32, LEARN>(learning, pq, e, phasor, gap, acc)
        }
    }
}

/// The kernels in plain Rust: what every type runs unless it has its own, and the reference
/// the firmware checks the Arm kernels against.
pub mod portable {
    use super::{
        AfcLearning, Biquad, Block, Df2tState, Float, Sample, SosCascade, SosState, WalkPhase,
        WalkPlan, WalkSegment,
    };
    use crate::afc::{output, phasor as oscillator_phasor, rotate, square};
    use core::num::NonZeroU32;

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

    /// The sections of `cascade` without checks from `old`: `(y, sum + Σ (s1 + s2) of each
    /// new section state, in order, new states)` ([`SosCascade::process_unchecked_summing`]).
    #[inline(always)]
    pub fn cascade_summing<F: Sample, const N: usize>(
        cascade: &SosCascade<F, N>,
        old: &SosState<F, N>,
        x: F,
        sum: F,
    ) -> (F, F, SosState<F, N>) {
        cascade.run_summing(old, x, sum)
    }

    /// Plain AFC channels (no leakage, no clamp, all enabled) at the phasors `phasor`,
    /// `phasor·gap`, `phasor·gap²`, … (one gap rotation after each channel, the last one
    /// included): each learns from `e` (if `LEARN`; else only outputs) and adds its output
    /// `u_i = p c + q s` to `acc` in channel order. Returns the sum and the phasor after the
    /// last rotation. `learning` and `pq` are paired by position over `min(len)` channels.
    #[inline(always)]
    pub fn afc_segment<F: Sample, const LEARN: bool>(
        learning: &[AfcLearning<F>],
        pq: &mut [[F; 2]],
        e: F,
        phasor: (F, F),
        gap: (F, F),
        acc: F,
    ) -> (F, (F, F)) {
        let (mut u, mut p) = (acc, phasor);
        for (l, pq) in learning.iter().zip(pq.iter_mut()) {
            let (c, s) = p;
            u = if LEARN {
                l.learn::<true>(pq, e, c, s, u)
            } else {
                output(pq, c, s, u)
            };
            p = rotate(p, gap);
        }
        (u, p)
    }

    /// The segments in order from `phasors = (base phasor, gap phasor)`: before each, its
    /// `extra` gap rotations; then its channels `start .. start + len` of bank `bank`
    /// (`learning[bank]`, `pq[bank]`) learn from `e` and add their outputs to `accs[bank]`
    /// ([`afc_segment`], the phasor carried on). A segment that does not fit the arrays is
    /// skipped.
    #[inline(always)]
    pub fn afc_walk<F: Sample, const B: usize>(
        segments: &[WalkSegment],
        learning: &[&[AfcLearning<F>; B]],
        pq: &mut [&mut [[F; 2]; B]],
        e: F,
        (mut phasor, gap): ((F, F), (F, F)),
        accs: &mut [F],
    ) {
        for seg in segments {
            for _ in 0..seg.extra {
                phasor = rotate(phasor, gap);
            }
            let k = usize::from(seg.bank);
            let range = usize::from(seg.start)..usize::from(seg.start) + usize::from(seg.len);
            let channels = learning.get(k).and_then(|l| l.get(range.clone()));
            let states = pq.get_mut(k).and_then(|p| p.get_mut(range));
            if let (Some(l), Some(p), Some(acc)) = (channels, states, accs.get_mut(k)) {
                (*acc, phasor) = afc_segment::<F, true>(l, p, e, phasor, gap, *acc);
            }
        }
    }

    /// `(cos, sin)` of `2π count/period` (`count < period`): the oscillator's exact integer
    /// quadrant reduction and short polynomials ([`crate::afc::Oscillator`]'s module docs).
    #[inline(always)]
    pub fn phasor<F: Sample>(count: u32, period: NonZeroU32, rad_per_quarter_count: F) -> (F, F) {
        oscillator_phasor(count, period, rad_per_quarter_count)
    }

    /// A walk's `(base phasor, gap phasor)` on the grid `phase` at base phase count `count`
    /// (as a bank's tick obtains them: the gap phasor squared as `(c² − s², (c + c) s)`).
    #[inline(always)]
    pub fn walk_phasors<F: Sample>(phase: WalkPhase<F>, count: u32) -> ((F, F), (F, F)) {
        let (c, s) = phasor(count, phase.period, phase.rad_per_quarter_count);
        let gap = if phase.squared {
            square((c, s))
        } else {
            (c, s)
        };
        ((c, s), gap)
    }

    /// [`afc_walk`] along `plan` from the phasors at `*count` ([`walk_phasors`]), the count
    /// then advanced one tick.
    #[inline(always)]
    pub fn walk<F: Sample, const B: usize>(
        plan: &WalkPlan<F, B>,
        learning: &[&[AfcLearning<F>; B]],
        pq: &mut [&mut [[F; 2]; B]],
        e: F,
        count: &mut u32,
        accs: &mut [F],
    ) {
        let phasors = walk_phasors(plan.phase(), *count);
        afc_walk(plan.segments(), learning, pq, e, phasors, accs);
        *count = plan.phase().advance(*count);
    }

    /// A controller chain's cascades: `controller` from `old` (the new state into `new`) on
    /// `x`, its output plus `a`, through `notch` (its state in place); returns the notch
    /// output and `sum` plus every new register ([`cascade_summing`], the controller's first).
    #[allow(clippy::too_many_arguments)] // a chain's two cascades, its input, AFC addend, sum
    #[inline(always)]
    pub fn chain_summing<F: Sample, const C: usize, const NN: usize>(
        controller: &SosCascade<F, C>,
        old: &SosState<F, C>,
        new: &mut SosState<F, C>,
        notch: &SosCascade<F, NN>,
        notch_state: &mut SosState<F, NN>,
        x: F,
        a: F,
        sum: F,
    ) -> (F, F) {
        let (v, sum, next) = cascade_summing(controller, old, x, sum);
        *new = next;
        let (y, sum, notched) = cascade_summing(notch, notch_state, v + a, sum);
        *notch_state = notched;
        (y, sum)
    }
}
