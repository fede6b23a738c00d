//! Cascade of second-order sections (an overall gain folded into the first), and its state.

use crate::biquad::{Biquad, Df2tState};
use crate::error::FilterError;
use crate::frequency::FrequencyResponse;
use crate::kernel::{portable, Block, Sample};
use crate::sample::finite_or_zero;
use num_complex::Complex;

/// `H(z) = ∏_i H_i(z)`, `H_i` the [`Biquad`] sections in the order they are run.
///
/// Holds up to `N` sections (compile-time capacity) of which [`len`](Self::len) are designed;
/// the rest of the capacity holds identity sections (`y = x`), so the tick always runs `N`
/// sections with no branch on the length. A firmware type has exactly as many as it runs
/// (`N = len`), a simulator one capacity for any file. An overall gain given to a
/// constructor is folded into the first section's numerator (the tick reads only the
/// sections' five coefficients each). Same sign convention as [`Biquad`]; state in
/// [`SosState`]. A controller with poles anywhere (integrators included) is a cascade too
/// ([`crate::Iir`]); a design crate computes its sections (`diso_plant::iir`), this type only
/// runs them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_array::CascadeFields<F, N>",
        into = "crate::serde_array::CascadeFields<F, N>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + serde::Deserialize<'de>"
        )
    )
)]
#[repr(C)]
pub struct SosCascade<F, const N: usize> {
    // `#[repr(C)]`: the sections first, where the Arm kernel reads them
    sections: [Biquad<F>; N],
    len: usize,
}

/// State of an `N`-section cascade: one [`Df2tState`] per section. `Default` is rest.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct SosState<F, const N: usize> {
    sections: [Df2tState<F>; N],
}

impl<F: Sample, const N: usize> Default for SosState<F, N> {
    fn default() -> Self {
        Self {
            sections: [Df2tState::default(); N],
        }
    }
}

impl<F: Sample, const N: usize> SosState<F, N> {
    /// Back to the zero (rest) state.
    #[inline]
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The per-section states, in processing order (all `N`; unused ones stay at rest).
    pub fn sections(&self) -> &[Df2tState<F>] {
        &self.sections
    }

    /// Largest register magnitude over all sections (NaN-propagating).
    pub fn max_abs(&self) -> F {
        self.sections
            .iter()
            .map(Df2tState::max_abs)
            .fold(F::zero(), |m, p| if p.is_nan() || p > m { p } else { m })
    }

    /// `true` if every register is finite.
    pub fn is_finite(&self) -> bool {
        self.sections.iter().all(Df2tState::is_finite)
    }
}

impl<F: Sample, const N: usize> SosCascade<F, N> {
    /// A cascade `gain · sections[0] · sections[1] · ...` using all `N` sections (the gain
    /// folded into `sections[0]`).
    ///
    /// Errors: those of [`from_sections`](Self::from_sections).
    ///
    /// ```
    /// use afc_core::{Biquad, SosCascade};
    /// let lp = Biquad::first_order([0.5, 0.0], [1.0, -0.5]).unwrap(); // DC gain 1
    /// let sos = SosCascade::new(3.0, [lp, lp]).unwrap();
    /// assert_eq!(sos.sections()[0].b(), [1.5, 0.0, 0.0]);
    /// assert_eq!(sos.sections().len(), 2);
    /// assert!(SosCascade::new(f64::NAN, [lp]).is_err());
    /// ```
    pub fn new(gain: F, sections: [Biquad<F>; N]) -> Result<Self, FilterError> {
        Self::from_sections(gain, &sections)
    }

    /// A cascade `gain · ∏ sections` of the given sections (at most `N`; the rest of the
    /// capacity runs as identity): how sections computed on the host (`diso_plant::iir`, a
    /// notch design, an exported file) become a run-time block. No root finding, no
    /// allocation. The gain (dimensionless) is folded into the first section's numerator;
    /// with no section, a gain other than 1 becomes the section `y = gain · x`.
    ///
    /// Errors: [`FilterError::NonFinite`] (`what = "gain"`) for a NaN/inf gain or one that
    /// makes the first numerator overflow, [`FilterError::TooManySections`] (a gain ≠ 1 with
    /// no section counts as one).
    ///
    /// ```
    /// use afc_core::{Biquad, SosCascade};
    /// let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    /// let c = SosCascade::<f32, 4>::from_sections(1.86, &[int]).unwrap();
    /// assert_eq!((c.len(), c.sections()[0].b()), (1, [1.86, 0.0, 0.0]));
    /// assert!(SosCascade::<f32, 1>::from_sections(1.0, &[int, int]).is_err());
    /// let k = SosCascade::<f32, 1>::from_sections(2.5, &[]).unwrap();
    /// assert_eq!(k.len(), 1);
    /// assert!(SosCascade::<f32, 0>::from_sections(2.5, &[]).is_err());
    /// ```
    pub fn from_sections(gain: F, sections: &[Biquad<F>]) -> Result<Self, FilterError> {
        let bad_gain = FilterError::NonFinite {
            what: "gain",
            index: 0,
        };
        if !gain.is_finite() {
            return Err(bad_gain);
        }
        let pure_gain = [Biquad::identity().scaled(gain).ok_or(bad_gain)?];
        // the gain goes into the first given section, or is a section of its own
        let fold = gain != F::one() && !sections.is_empty();
        let sections = match (sections.is_empty(), gain == F::one()) {
            (true, false) => &pure_gain[..],
            _ => sections,
        };
        if sections.len() > N {
            return Err(FilterError::TooManySections {
                sections: sections.len(),
                capacity: N,
            });
        }
        let mut all = [Biquad::identity(); N];
        for (slot, s) in all.iter_mut().zip(sections) {
            *slot = *s;
        }
        if let Some(first) = all.first_mut().filter(|_| fold) {
            *first = first.scaled(gain).ok_or(bad_gain)?;
        }
        Ok(Self {
            sections: all,
            len: sections.len(),
        })
    }

    /// As [`from_sections`](Self::from_sections), and every section's poles strictly inside
    /// the unit circle (`|p| < 1`): for blocks that must be stable, e.g. notch cascades.
    ///
    /// Errors: those of `from_sections`, [`FilterError::UnstablePole`] (the first offending
    /// section and its pole magnitude).
    ///
    /// ```
    /// use afc_core::{Biquad, SosCascade};
    /// let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    /// assert!(SosCascade::<f64, 2>::from_stable_sections(1.0, &[int]).is_err());
    /// ```
    pub fn from_stable_sections(gain: F, sections: &[Biquad<F>]) -> Result<Self, FilterError> {
        if let Some((section, s)) = sections.iter().enumerate().find(|(_, s)| !s.is_stable()) {
            return Err(FilterError::UnstablePole {
                section,
                magnitude: s.max_pole_magnitude().to_f64().unwrap_or(f64::NAN),
            });
        }
        Self::from_sections(gain, sections)
    }

    /// The pass-through cascade (no designed section).
    pub fn identity() -> Self {
        Self {
            sections: [Biquad::identity(); N],
            len: 0,
        }
    }

    /// The designed sections, in processing order (the gain folded into the first).
    pub fn sections(&self) -> &[Biquad<F>] {
        self.sections.get(..self.len).unwrap_or(&[])
    }

    /// Number of designed sections (`≤ N`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` if no section is designed (the cascade passes its input through).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Largest pole magnitude over the designed sections (0 without sections).
    pub fn max_pole_magnitude(&self) -> F {
        self.sections()
            .iter()
            .map(Biquad::max_pole_magnitude)
            .fold(F::zero(), |m, p| if p.is_nan() || p > m { p } else { m })
    }

    /// The same cascade in another float type and capacity `M ≥ len`; `None` if a coefficient
    /// does not fit `G` or the sections do not fit `M`.
    pub fn cast<G: Sample, const M: usize>(&self) -> Option<SosCascade<G, M>> {
        let mut sections = [Biquad::identity(); M];
        if self.len > M {
            return None;
        }
        for (slot, s) in sections.iter_mut().zip(self.sections()) {
            *slot = s.cast()?;
        }
        Some(SosCascade {
            sections,
            len: self.len,
        })
    }
    /// Filters one sample through the `N` sections; returns the last section's output.
    ///
    /// Non-finite samples (crate policy), checked **once for the cascade** (one sum of the new
    /// registers, one predicted branch): a NaN/±inf `x` is treated as 0; if the update would
    /// leave a non-finite value in any section's state or the output (overflow), the whole
    /// state is reset to zero and 0 is returned for this tick. The new state stays in
    /// registers until the check passes, so the input needs no test of its own, and the
    /// output needs none either: a non-finite output of a section always makes its new
    /// registers non-finite (`s1 ← s2 + b1 x − a1 y` holds `a1 · y`, NaN even for `a1 = 0`).
    ///
    /// In `f32` on a Cortex-M4F/M7 the tick is the assembly kernel of [`crate::kernel`]
    /// (the same bits): it checks the input once at entry instead, so that it can store each
    /// section's new state as it goes; an overflow from a finite input then resets the state
    /// and returns 0, exactly as here.
    ///
    /// ```
    /// use afc_core::{sos::SosState, Biquad, SosCascade};
    /// let delay = Biquad::new([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
    /// let sos = SosCascade::new(2.0, [delay, delay]).unwrap();
    /// let mut s = SosState::default();
    /// let y: Vec<f64> = [1.0, 0.0, 0.0].iter().map(|&x| sos.process(&mut s, x)).collect();
    /// assert_eq!(y, [0.0, 0.0, 2.0]);
    /// ```
    #[inline]
    pub fn process(&self, state: &mut SosState<F, N>, x: F) -> F {
        F::cascade_tick(self, state, x)
    }

    /// [`process`](Self::process) in plain Rust ([`crate::kernel::portable::cascade_tick`]).
    #[inline(always)]
    pub(crate) fn process_portable(&self, state: &mut SosState<F, N>, x: F) -> F {
        let (y, sum, next) = run_sections(&self.sections, &state.sections, x, None);
        // Without any section the output is the only value to check.
        if (if N == 0 { y } else { sum }).is_finite() {
            state.sections = next;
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
    fn recover(&self, mut state: SosState<F, N>, x: F) -> (F, SosState<F, N>) {
        let x = finite_or_zero(x);
        let (y, sum, next) = run_sections(&self.sections, &state.sections, x, None);
        state.sections = next;
        // The fast path's check, so that a non-finite `x` is processed exactly as 0 would be.
        if (if N == 0 { y } else { sum }).is_finite() {
            (y, state)
        } else {
            state.reset();
            (F::zero(), state)
        }
    }

    /// One tick **without** the non-finite policy: `(y, Σ new registers)` (`Σ = 0` for
    /// `N = 0`), the state updated in place. The second value is what a block that runs
    /// several cascades (a controller) adds to its one finiteness check; it is non-finite
    /// whenever `x`, `y` or a new register is (for `N ≥ 1`), or on overflow of the sum.
    #[inline(always)]
    pub fn process_unchecked(&self, state: &mut SosState<F, N>, x: F) -> (F, F) {
        let (y, sum, next) = run_sections(&self.sections, &state.sections, x, None);
        state.sections = next;
        (y, sum)
    }

    /// [`process_unchecked`](Self::process_unchecked) with the registers added to a running `sum`: `(y, sum + Σ new
    /// registers)`, one add per register (what a controller's one check accumulates).
    #[inline(always)]
    pub fn process_unchecked_summing(&self, state: &mut SosState<F, N>, x: F, sum: F) -> (F, F) {
        F::cascade_summing(self, state, x, sum)
    }

    /// [`process_unchecked_summing`](Self::process_unchecked_summing) from the state `old`,
    /// which it leaves as it is, the new state written to `new` (a controller that may keep
    /// the old one: the anti-windup's deferred commit).
    #[inline(always)]
    pub fn process_unchecked_summing_into(
        &self,
        old: &SosState<F, N>,
        new: &mut SosState<F, N>,
        x: F,
        sum: F,
    ) -> (F, F) {
        F::cascade_summing_into(self, old, new, x, sum)
    }

    /// `(y, sum + Σ new registers, new state)` from `old` (the portable kernel).
    #[inline(always)]
    pub(crate) fn run_summing(&self, old: &SosState<F, N>, x: F, sum: F) -> (F, F, SosState<F, N>) {
        let (y, sum, sections) = run_sections(&self.sections, &old.sections, x, Some(sum));
        (y, sum, SosState { sections })
    }

    /// The output the cascade would give for `x = 0` from `state`, without changing it (its
    /// zero-input response one tick ahead; used by the controllers' anti-windup).
    pub fn zero_input_output(&self, state: &SosState<F, N>) -> F {
        run_sections(&self.sections, &state.sections, F::zero(), None).0
    }

    /// Filters `input` into `output` (`min(len)` samples), exactly as
    /// [`process`](Self::process) sample by sample, with the non-finite policy checked once
    /// per block. Two sections at a time over the whole block (their coefficients and states
    /// stay in registers, so each sample is loaded and stored once per pair — CMSIS-DSP's
    /// `arm_biquad_cascade_df2T_f32` runs one stage at a time); nothing is added per sample: a
    /// non-finite value
    /// anywhere in the block stays in the state of its section and of every later one to the
    /// end ([`Biquad::process_block`]), so the final states vouch for the block. If they are
    /// not finite, the block is run again from the saved initial state sample by sample with
    /// the per-sample policy (rare).
    ///
    /// One exception to "exactly": [`process`](Self::process) also resets when the registers
    /// are finite but their sum overflows (registers within a factor 2 of `F::MAX`); the
    /// block only sees that if it lasts to the block's end. Outputs and state stay finite
    /// either way.
    ///
    /// ```
    /// use afc_core::{sos::SosState, Biquad, SosCascade};
    /// let lp = Biquad::first_order([0.5, 0.0], [1.0, -0.5]).unwrap();
    /// let sos = SosCascade::new(2.0, [lp, lp]).unwrap();
    /// let x = [1.0_f32, f32::INFINITY, 1.0, 1.0, -3.0];
    /// let mut y = [0.0; 5];
    /// sos.process_block(&mut SosState::default(), &x, &mut y);
    /// let mut s = SosState::default();
    /// assert_eq!(y, x.map(|v| sos.process(&mut s, v)));
    /// ```
    pub fn process_block(&self, state: &mut SosState<F, N>, input: &[F], output: &mut [F]) {
        let n = input.len().min(output.len());
        let (Some(input), Some(output)) = (input.get(..n), output.get_mut(..n)) else {
            return;
        };
        let saved = *state;
        let mut check = F::zero();
        let (pairs, single) = self.sections.as_chunks::<2>();
        let (state_pairs, state_single) = state.sections.as_chunks_mut::<2>();
        let mut from_input = true;
        for (sec, st) in pairs.iter().zip(state_pairs.iter_mut()) {
            if from_input {
                pair_block::<F, true>(sec, st, input, output);
            } else {
                pair_block::<F, false>(sec, st, &[], output);
            }
            from_input = false;
            check = check + st[0].sum() + st[1].sum();
        }
        for (sec, st) in single.iter().zip(state_single.iter_mut()) {
            if from_input {
                F::df2t_block(sec, st, Block::From(input, output));
            } else {
                F::df2t_block(sec, st, Block::InPlace(output));
            }
            check = check + st.sum();
        }
        if N == 0 {
            output.copy_from_slice(input);
            check = output.iter().fold(check, |c, &y| c + y);
        }
        if !check.is_finite() {
            *state = saved;
            for (y, &x) in output.iter_mut().zip(input) {
                *y = self.process(state, x);
            }
        }
    }
}

/// Two sections over a block for [`SosCascade::process_block`], sample by sample (the same
/// operations in the same order as [`SosCascade::process`]): from `input` into `output`
/// (`FROM_INPUT`, equal lengths) or in place over `output`.
#[inline(always)]
fn pair_block<F: Sample, const FROM_INPUT: bool>(
    sec: &[Biquad<F>; 2],
    st: &mut [Df2tState<F>; 2],
    input: &[F],
    output: &mut [F],
) {
    let [a, b] = sec;
    let [mut sa, mut sb] = *st;
    // the portable step on every target: the two states stay in registers over the block
    let mut two = |x: F| {
        let (v, next_a) = portable::df2t(a, sa, x);
        let (y, next_b) = portable::df2t(b, sb, v);
        (sa, sb) = (next_a, next_b);
        y
    };
    if FROM_INPUT {
        for (y, &x) in output.iter_mut().zip(input) {
            *y = two(x);
        }
    } else {
        for y in output.iter_mut() {
            *y = two(*y);
        }
    }
    *st = [sa, sb];
}

impl<F: Sample, const N: usize> FrequencyResponse<F> for SosCascade<F, N> {
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        self.sections()
            .iter()
            .fold(Complex::new(F::one(), F::zero()), |acc, s| {
                acc * s.freq_response(omega_t)
            })
    }
}

/// Runs `x` through `sections` from the states `old` (paired by position, not written)
/// without the non-finite policy; returns `(y_last, sum + Σ new registers, new states)`
/// (`sum` 0 if `None`; the first register starts the sum when there is none, saving an add).
#[inline(always)]
fn run_sections<F: Sample, const N: usize>(
    sections: &[Biquad<F>; N],
    old: &[Df2tState<F>; N],
    x: F,
    sum: Option<F>,
) -> (F, F, [Df2tState<F>; N]) {
    // every entry is overwritten below (the stores of the zeros are dead)
    let mut next = [Df2tState::default(); N];
    let mut y = x;
    let mut check = sum;
    for ((section, state), slot) in sections.iter().zip(old).zip(next.iter_mut()) {
        let (out, new) = portable::df2t(section, *state, y);
        *slot = new;
        y = out;
        check = Some(match check {
            Some(c) => c + new.sum(),
            None => new.sum(),
        });
    }
    (y, check.unwrap_or_else(F::zero), next)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests;
