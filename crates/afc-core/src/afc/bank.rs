//! A bank of AFC channels at harmonics of one period, summed (the paper's `Σ_i F_ai`).

use super::channel::{eq14_response, AfcChannel};
use super::learning::{output, AfcLearning};
use super::oscillator::{advance, phasor, rad_per_quarter_count, Oscillator};
use super::AfcError;
use crate::frequency::FrequencyResponse;
use crate::kernel::Sample;
use crate::sample::finite_or_zero;
use core::num::NonZeroU32;
use num_complex::Complex;

/// Parameters of up to `N` AFC channels at harmonics `h_0 < h_1 < …` of one period of `M`
/// samples, fed by the same error `e(k)`; the output is `u(k) = Σ_i u_i(k)` (eq. (11) per
/// channel). State: [`AfcBankState`].
///
/// # One oscillator, rotations
/// Per tick the bank evaluates one exact phasor `e^{j b ωT k}` from its integer phase count
/// — `b = h_0`, or a base below it that reaches `h_0` in at most 8 rotations (e.g. the
/// fundamental for the 11th…19th harmonics) — and, when the harmonics' spacing `g` is neither
/// `b` nor `2 b`, a second one for `e^{j g ωT k}`; then it reaches each channel by complex
/// rotation (`(c, s) ← (c c_g − s s_g, s c_g + c s_g)`, four multiply-adds): the odd
/// harmonics of the papers' banks cost one rotation each. Both phasors are recomputed exactly
/// every tick, so rounding never accumulates from tick to tick (no drift); within a tick the
/// rotations add `≈ n·2^-24` (`f32`) after `n` rotations. A bank whose harmonics would need
/// more than [`MAX_ROTATIONS`](Self::MAX_ROTATIONS) rotations per tick is refused. A single
/// channel at an arbitrary frequency is an [`AfcChannel`].
///
/// # Saturation and wind-up: what is offered and when to use it
/// - **Freeze** ([`AfcBankState::set_learning`]`(false)`): every channel holds `p`, `q`
///   exactly and keeps outputting its sinusoid. The controllers of [`crate::miso`] freeze a
///   bank for the tick after its actuator clipped (anti-windup).
/// - **Disable a channel** ([`AfcBankState::set_enabled`]): it outputs 0 and does not learn;
///   its `p`, `q` are **kept** (re-enabling resumes in phase: the phases run on).
/// - **Reset** ([`AfcBankState::reset`]): all `p`, `q` ← 0 (phases, enables and the learning
///   switch are kept).
/// - **Amplitude clamp** ([`AfcLearning::with_max_amplitude`], [`Self::with_max_amplitude`]):
///   `√(p² + q²) ≤ max` per channel.
/// - **Leakage** ([`AfcLearning::with_leakage`], [`Self::with_leakage`]): `p ← (1−σ)p` before
///   each update.
///
/// Banks of plain channels (no leakage, no clamp) with every channel enabled run the shortest
/// loop; the others a loop with those tests (the same results for plain channels).
///
/// The [`FrequencyResponse`] is the LTI equivalent `Σ_i F_ai` of eq. (14); it describes the
/// bank exactly only with leakage 0, no clamp active, every channel enabled and learning on.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_array::AfcBankFields<F, N>",
        into = "crate::serde_array::AfcBankFields<F, N>",
        bound(
            serialize = "F: Sample + serde::Serialize",
            deserialize = "F: Sample + Default + serde::Deserialize<'de>"
        )
    )
)]
pub struct AfcBank<F, const N: usize> {
    learning: [AfcLearning<F>; N],
    /// rotations by the gap phasor before channel `i` (`rotations[0]`: from the base phasor)
    rotations: [u16; N],
    len: usize,
    period: NonZeroU32,
    rad_per_quarter_count: F,
    /// harmonic `b` of the evaluated phasor (channel 0's, or below it: see `rotations[0]`)
    base: u32,
    /// harmonic spacing `g` of the rotation grid (0 for fewer than two channels)
    gap: u32,
    gap_phasor: GapPhasor,
    /// every `rotations[1..len]` is 1
    uniform: bool,
    /// every channel [`AfcLearning::is_plain`]
    plain: bool,
    /// `uniform && plain` (the shortest kernel's test, one load)
    uniform_plain: bool,
}

/// How the bank obtains the gap phasor `e^{j g ωT k}` each tick ([`RotationPlan`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GapPhasor {
    /// `g = b`: the base phasor itself (or no gap at all)
    Base,
    /// `g = 2 b`: the base phasor squared, `(c² − s², (c + c) s)` (three multiply-adds)
    BaseSquared,
    /// its own exact evaluation from its own phase count, at harmonic `g`
    Own,
}

/// The order of work of [`AfcBank::process`]: from which exact phasors it starts and how many
/// gap rotations take it to each channel (type docs, "One oscillator, rotations"). A code
/// generator that reproduces the tick outside Rust (`nanoservo export --format c-module`)
/// follows this plan to get the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RotationPlan<'a> {
    /// harmonic `b` of the base phasor `e^{j b ωT k}` (its phase step per tick, in `1/M`
    /// turns of the period)
    pub base: u32,
    /// harmonic `g` of the gap phasor, the step between rotated channels (0: one channel)
    pub gap: u32,
    /// how the gap phasor is obtained
    pub gap_phasor: GapPhasor,
    /// per channel, the gap rotations applied to the running phasor before the channel (the
    /// first entry: from the base up to the first channel)
    pub rotations: &'a [u16],
}

/// Learned state of an [`AfcBank`]: each channel's `p`, `q`, the phase counts of the bank's
/// oscillators, the per-channel enable flags and the bank-wide learning switch.
///
/// [`new`](Self::new)/`Default`: all `p = q = 0`, phase 0, every channel enabled, learning on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AfcBankState<F, const N: usize> {
    pub(super) pq: [[F; 2]; N],
    pub(super) base_count: u32,
    pub(super) gap_count: u32,
    enabled: [bool; N],
    all_enabled: bool,
    learning: bool,
}

impl<F: Sample, const N: usize> Default for AfcBankState<F, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Sample, const N: usize> AfcBankState<F, N> {
    /// Fresh state: `p = q = 0`, phase 0, all channels enabled, learning on.
    ///
    /// ```
    /// let s = afc_core::afc::AfcBankState::<f32, 3>::new();
    /// assert!(s.is_learning() && s.is_enabled(2) == Some(true) && s.is_enabled(3).is_none());
    /// ```
    pub fn new() -> Self {
        Self {
            pq: [[F::zero(); 2]; N],
            base_count: 0,
            gap_count: 0,
            enabled: [true; N],
            all_enabled: true,
            learning: true,
        }
    }

    /// Clears every channel's `p`, `q` to 0; phases, enable flags and the learning switch are
    /// kept.
    pub fn reset(&mut self) {
        self.pq = [[F::zero(); 2]; N];
    }

    /// Clears channel `index`'s `p`, `q` (error if `index ≥ N`).
    pub fn reset_channel(&mut self, index: usize) -> Result<(), AfcError> {
        *self
            .pq
            .get_mut(index)
            .ok_or(AfcError::ChannelOutOfRange { index, len: N })? = [F::zero(); 2];
        Ok(())
    }

    /// Enables or disables channel `index` (error if `index ≥ N`). A disabled channel outputs
    /// 0 and does not learn; it keeps its `p`, `q`; its phase keeps running.
    pub fn set_enabled(&mut self, index: usize, enabled: bool) -> Result<(), AfcError> {
        *self
            .enabled
            .get_mut(index)
            .ok_or(AfcError::ChannelOutOfRange { index, len: N })? = enabled;
        self.all_enabled = self.enabled.iter().all(|&e| e);
        Ok(())
    }

    /// Whether channel `index` is enabled (`None` if `index ≥ N`).
    pub fn is_enabled(&self, index: usize) -> Option<bool> {
        self.enabled.get(index).copied()
    }

    /// Learning switch for all channels: `false` freezes every `p`, `q` exactly (no update,
    /// no leakage) while the outputs continue.
    pub fn set_learning(&mut self, learning: bool) {
        self.learning = learning;
    }

    /// Whether the bank learns (see [`set_learning`](Self::set_learning)).
    pub fn is_learning(&self) -> bool {
        self.learning
    }

    /// Channel `index`'s learned `(p, q)` (units of `u`; `None` if `index ≥ N`).
    pub fn coefficients(&self, index: usize) -> Option<(F, F)> {
        self.pq.get(index).map(|&[p, q]| (p, q))
    }

    /// Channel `index`'s amplitude `√(p² + q²)` (units of `u`; `None` if `index ≥ N`).
    pub fn amplitude(&self, index: usize) -> Option<F> {
        self.pq.get(index).map(|&[p, q]| p.hypot(q))
    }

    /// The base phase count.
    #[inline(always)]
    pub(crate) fn phase_count(&self) -> u32 {
        self.base_count
    }

    /// The base phase count if every channel is enabled (a walk's precondition), else `None`.
    #[inline(always)]
    pub(crate) fn walk_count(&self) -> Option<u32> {
        self.all_enabled.then_some(self.base_count)
    }

    /// Sets the base phase count (a walk's advance: every bank of a walk shares it; the gap
    /// phasor of a walked bank is never its own, so there is no gap count to keep).
    #[inline(always)]
    pub(crate) fn set_phase(&mut self, base_count: u32) {
        self.base_count = base_count;
    }

    /// Every channel's `[p, q]` (a walk's kernel reads and writes them).
    #[inline(always)]
    pub(crate) fn pq_mut(&mut self) -> &mut [[F; 2]; N] {
        &mut self.pq
    }

    /// `true` if every `p`, `q` is finite.
    pub fn is_finite(&self) -> bool {
        self.pq.iter().flatten().all(|v| v.is_finite())
    }
}

impl<F: Sample, const N: usize> AfcBank<F, N> {
    /// Most phasor rotations a bank may need per tick (the sum over its channels of the gaps
    /// between consecutive harmonics, in units of the grid spacing).
    pub const MAX_ROTATIONS: u32 = 1024;

    /// A bank of `channels` (at most `N`), which must share one period and be in strictly
    /// ascending harmonic order; the rotation plan is derived here once (module docs).
    ///
    /// Errors: [`AfcError::TooManyChannels`], [`AfcError::MixedPeriods`],
    /// [`AfcError::HarmonicsNotAscending`], [`AfcError::TooManyRotations`].
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcBankState, AfcChannel};
    /// # fn main() -> Result<(), afc_core::afc::AfcError> {
    /// // 10 Hz and 30 Hz of a 10 Hz reference at 2 kHz (200-sample period), λ cos θ, λ sin θ
    /// let bank = AfcBank::<f32, 2>::new(&[
    ///     AfcChannel::from_period(1, 200, 2.452e-3, -4.869e-4)?,
    ///     AfcChannel::from_period(3, 200, 1.821e-3, -1.713e-3)?,
    /// ])?;
    /// let mut state = AfcBankState::new();
    /// let u = bank.process(&mut state, 1.0); // e(0) = 1 µm: u(0) = Σ λ cos θ
    /// assert!((u - (2.452e-3 + 1.821e-3)).abs() < 1e-9);
    /// assert!(AfcBank::<f32, 2>::new(&[AfcChannel::from_period(3, 200, 1e-3, 0.0)?, AfcChannel::from_period(1, 200, 1e-3, 0.0)?]).is_err());
    /// # Ok(()) }
    /// ```
    pub fn new(channels: &[AfcChannel<F>]) -> Result<Self, AfcError> {
        if channels.len() > N {
            return Err(AfcError::TooManyChannels {
                channels: channels.len(),
                capacity: N,
            });
        }
        let Some(first_channel) = channels.first() else {
            return Ok(Self::empty());
        };
        let osc0 = *first_channel.oscillator();
        let period = osc0.period();
        let mut prev = 0u32;
        for (index, ch) in channels.iter().enumerate() {
            let o = ch.oscillator();
            if o.period() != period {
                return Err(AfcError::MixedPeriods {
                    index,
                    period_samples: o.period(),
                    bank_period_samples: period,
                });
            }
            if index > 0 && o.harmonic() <= prev {
                return Err(AfcError::HarmonicsNotAscending {
                    index,
                    harmonic: o.harmonic(),
                });
            }
            prev = o.harmonic();
        }
        let first = osc0.harmonic();
        let gap = channels
            .windows(2)
            .map(|w| match w {
                [a, b] => b.oscillator().harmonic() - a.oscillator().harmonic(),
                _ => 0,
            })
            .fold(0, gcd);
        let (base, gap_phasor, pre) = rotation_plan(first, gap);
        let mut rotations = [0u16; N];
        let mut total = pre;
        if let Some(r) = rotations.first_mut() {
            *r = u16::try_from(pre).map_err(|_| AfcError::TooManyRotations { rotations: pre })?;
        }
        for (i, w) in channels.windows(2).enumerate() {
            if let ([a, b], Some(r)) = (w, rotations.get_mut(i + 1)) {
                let n = (b.oscillator().harmonic() - a.oscillator().harmonic()) / gap.max(1);
                total = total.saturating_add(n);
                if total > Self::MAX_ROTATIONS {
                    return Err(AfcError::TooManyRotations { rotations: total });
                }
                *r = u16::try_from(n).map_err(|_| AfcError::TooManyRotations { rotations: n })?;
            }
        }
        let mut learning = [*first_channel.learning(); N];
        for (slot, ch) in learning.iter_mut().zip(channels) {
            *slot = *ch.learning();
        }
        let mut bank = Self {
            learning,
            rotations,
            len: channels.len(),
            period: NonZeroU32::new(period).ok_or(AfcError::PeriodOutOfRange {
                period_samples: period,
            })?,
            rad_per_quarter_count: rad_per_quarter_count(period)?,
            base,
            gap,
            gap_phasor,
            uniform: rotations
                .iter()
                .take(channels.len())
                .skip(1)
                .all(|&r| r == 1),
            plain: true,
            uniform_plain: true,
        };
        bank.set_plain();
        Ok(bank)
    }

    /// The plan the tick follows to reach each channel's phasor.
    pub fn rotation_plan(&self) -> RotationPlan<'_> {
        RotationPlan {
            base: self.base,
            gap: self.gap,
            gap_phasor: self.gap_phasor,
            rotations: self.rotations.get(..self.len).unwrap_or(&[]),
        }
    }

    /// The bank without channels (outputs 0): for a controller slot with no bank.
    pub fn empty() -> Self {
        Self {
            learning: [AfcLearning::placeholder(); N],
            rotations: [0; N],
            len: 0,
            period: NonZeroU32::MIN,
            rad_per_quarter_count: F::zero(),
            base: 0,
            gap: 0,
            gap_phasor: GapPhasor::Base,
            uniform: true,
            plain: true,
            uniform_plain: true,
        }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` without channels.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The period `M` in samples (1 for an empty bank).
    pub fn period(&self) -> u32 {
        self.period.get()
    }

    /// The channels' learning constants, in harmonic order.
    pub fn channels_learning(&self) -> &[AfcLearning<F>] {
        self.learning.get(..self.len).unwrap_or(&[])
    }

    /// The channels' harmonics `h_i` (cycles per period), in order.
    pub fn harmonics(&self) -> impl Iterator<Item = u32> + '_ {
        let mut h = self.base;
        self.rotations.iter().take(self.len).map(move |&r| {
            h += u32::from(r) * self.gap;
            h
        })
    }

    /// Channel `index` as a standalone [`AfcChannel`] (`None` if `index ≥ len`).
    pub fn channel(&self, index: usize) -> Option<AfcChannel<F>> {
        let h = self.harmonics().nth(index)?;
        let osc = Oscillator::new(h, self.period.get()).ok()?;
        Some(AfcChannel::new(osc, *self.learning.get(index)?))
    }

    /// The same bank with channel `index`'s learning constants replaced (e.g. a designed `θ`).
    pub fn with_channel_learning(
        mut self,
        index: usize,
        learning: AfcLearning<F>,
    ) -> Result<Self, AfcError> {
        if index >= self.len {
            return Err(AfcError::ChannelOutOfRange {
                index,
                len: self.len,
            });
        }
        if let Some(slot) = self.learning.get_mut(index) {
            *slot = learning;
        }
        self.set_plain();
        Ok(self)
    }

    /// The same bank with leakage `σ` on every channel ([`AfcLearning::with_leakage`]).
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcChannel};
    /// let bank = AfcBank::<f32, 1>::new(&[AfcChannel::from_period(1, 200, 0.01, 0.0).unwrap()]).unwrap();
    /// assert!(bank.with_leakage(1e-5).is_ok() && bank.with_leakage(1.0).is_err());
    /// ```
    pub fn with_leakage(mut self, sigma: F) -> Result<Self, AfcError> {
        for l in self.learning.iter_mut().take(self.len) {
            *l = l.with_leakage(sigma)?;
        }
        self.set_plain();
        Ok(self)
    }

    /// The same bank with every channel's `√(p² + q²)` clamped to `max_amplitude` (units of
    /// `u`, `> 0`), so `|u| ≤ len·max_amplitude` ([`AfcLearning::with_max_amplitude`]).
    ///
    /// ```
    /// use afc_core::afc::{AfcBank, AfcChannel};
    /// let bank = AfcBank::<f32, 1>::new(&[AfcChannel::from_period(1, 200, 0.01, 0.0).unwrap()]).unwrap();
    /// assert!(bank.with_max_amplitude(5.0).is_ok() && bank.with_max_amplitude(-5.0).is_err());
    /// ```
    pub fn with_max_amplitude(mut self, max_amplitude: F) -> Result<Self, AfcError> {
        for l in self.learning.iter_mut().take(self.len) {
            *l = l.with_max_amplitude(max_amplitude)?;
        }
        self.set_plain();
        Ok(self)
    }

    /// The same bank in another float type and capacity `M ≥ len` (`None` if a constant does
    /// not fit).
    pub fn cast<G: Sample, const M: usize>(&self) -> Option<AfcBank<G, M>> {
        let mut channels =
            [AfcChannel::new(Oscillator::new(1, 3).ok()?, AfcLearning::placeholder()); M];
        if self.len > M {
            return None;
        }
        for (slot, i) in channels.iter_mut().zip(0..self.len) {
            *slot = self.channel(i)?.cast()?;
        }
        AfcBank::new(channels.get(..self.len)?).ok()
    }

    /// One tick: `e(k)` (error units) in, `u(k) = Σ_i u_i(k)` (units of `u`) out. Enabled
    /// channels learn (unless learning is off: then they only output); disabled channels
    /// output 0; every phase advances. O(len), never panics.
    ///
    /// Non-finite samples: a NaN/±inf `e` is treated as 0. If the output is not finite (an
    /// overflow of some `p`, `q` or of their sum, from huge finite errors), every `p`, `q` is
    /// reset to 0 and the tick outputs 0.
    #[inline]
    pub fn process(&self, state: &mut AfcBankState<F, N>, e: F) -> F {
        let learn = state.learning;
        let u = self.process_unchecked(state, finite_or_zero(e), learn);
        if u.is_finite() {
            u
        } else {
            state.reset();
            F::zero()
        }
    }

    /// One tick without the non-finite policy, learning iff `learn` (whatever the state's
    /// switch says: the caller combines it with e.g. an anti-windup freeze). `e` must be
    /// finite; a non-finite result means an overflow the caller must handle (a controller
    /// checks all its blocks at once).
    #[inline(always)]
    pub fn process_unchecked(&self, state: &mut AfcBankState<F, N>, e: F, learn: bool) -> F {
        if self.uniform_plain & state.all_enabled {
            if learn {
                self.run_uniform::<true>(state, e)
            } else {
                self.run_uniform::<false>(state, e)
            }
        } else if self.plain & state.all_enabled {
            if learn {
                self.run_plan::<true>(state, e)
            } else {
                self.run_plan::<false>(state, e)
            }
        } else {
            self.run_general(state, e, learn)
        }
    }

    /// The papers' banks: every channel plain and enabled, each one rotation after the
    /// previous. The same phasors and arithmetic as [`run_plan`](Self::run_plan).
    #[inline(always)]
    fn run_uniform<const LEARN: bool>(&self, state: &mut AfcBankState<F, N>, e: F) -> F {
        let (mut phasor, gap) = self.phasors(state);
        for _ in 0..self.rotations.first().copied().unwrap_or(0) {
            phasor = rotate(phasor, gap);
        }
        let (u, _) = self.segment::<LEARN>(state, 0, self.len, e, phasor, gap, F::zero());
        self.advance(state);
        u
    }

    /// Plain, enabled channels at any rotation plan (e.g. a jump from the 9th to the 21st
    /// harmonic). Out of line: inlined, the compiler unrolls the channels and their rotation
    /// loops into several kilobytes per call site.
    #[inline(never)]
    fn run_plan<const LEARN: bool>(&self, state: &mut AfcBankState<F, N>, e: F) -> F {
        let (mut phasor, gap) = self.phasors(state);
        let mut u = F::zero();
        let channels = self
            .learning
            .iter()
            .zip(state.pq.iter_mut())
            .zip(&self.rotations)
            .take(self.len);
        for ((l, pq), &rot) in channels {
            for _ in 0..rot {
                phasor = rotate(phasor, gap);
            }
            let (c, s) = phasor;
            u = if LEARN {
                l.learn::<true>(pq, e, c, s, u)
            } else {
                output(pq, c, s, u)
            };
        }
        self.advance(state);
        u
    }

    /// Channels `start..end` (plain, enabled) from `phasor`, one gap rotation after each:
    /// returns `acc + Σ u_i` (added in channel order) and the phasor after the last rotation.
    /// The unit of [`run_uniform`](Self::run_uniform), [`run_plan`](Self::run_plan) and of a
    /// controller's walk over several banks on one grid ([`crate::miso`]).
    #[allow(clippy::too_many_arguments)] // the phasors are the tick's registers
    #[inline(always)]
    pub(crate) fn segment<const LEARN: bool>(
        &self,
        state: &mut AfcBankState<F, N>,
        start: usize,
        end: usize,
        e: F,
        phasor: (F, F),
        gap: (F, F),
        acc: F,
    ) -> (F, (F, F)) {
        let learning = self.learning.get(start..end).unwrap_or(&[]);
        let pq = state.pq.get_mut(start..end).unwrap_or(&mut []);
        F::afc_segment::<LEARN>(learning, pq, e, phasor, gap, acc)
    }

    /// Any bank (leakage, clamps, disabled channels): the same phasors as
    /// [`run_plan`](Self::run_plan), each channel's own learning rule.
    #[inline(never)]
    fn run_general(&self, state: &mut AfcBankState<F, N>, e: F, learn: bool) -> F {
        let ((mut c, mut s), (cg, sg)) = self.phasors(state);
        let mut u = F::zero();
        let channels = self
            .learning
            .iter()
            .zip(state.pq.iter_mut())
            .zip(self.rotations.iter().zip(state.enabled.iter()))
            .take(self.len);
        for ((l, pq), (&rot, &enabled)) in channels {
            for _ in 0..rot {
                (c, s) = rotate((c, s), (cg, sg));
            }
            if !enabled {
                continue;
            }
            u = if !learn {
                output(pq, c, s, u)
            } else if l.is_plain() {
                l.learn::<true>(pq, e, c, s, u)
            } else {
                l.learn::<false>(pq, e, c, s, u)
            };
        }
        self.advance(state);
        u
    }

    /// Every channel slot's learning constants (a walk's kernel reads them).
    #[inline(always)]
    pub(crate) fn learning_slots(&self) -> &[AfcLearning<F>; N] {
        &self.learning
    }

    /// The grid a controller's walk over several banks needs to share with this bank
    /// (`None` for an empty bank, one with leakage or clamps, or one with a gap phasor of its
    /// own): period, base harmonic, gap and how the gap phasor is obtained. Banks with equal
    /// grids reach each harmonic by the same rotations of the same phasors, so one walk over
    /// them gives each bank's own bits.
    pub(crate) fn grid(&self) -> Option<(u32, u32, u32, GapPhasor)> {
        let one_phase = self.gap_phasor != GapPhasor::Own;
        (self.len > 0 && self.plain && self.gap > 0 && one_phase).then_some((
            self.period.get(),
            self.base,
            self.gap,
            self.gap_phasor,
        ))
    }

    /// `plain` (and `uniform_plain`) from the channels' learning constants.
    fn set_plain(&mut self) {
        self.plain = self.channels_learning().iter().all(AfcLearning::is_plain);
        self.uniform_plain = self.uniform && self.plain;
    }

    /// This tick's base phasor `e^{j b ωT k}` and gap phasor `e^{j g ωT k}` (type docs).
    #[inline(always)]
    pub(crate) fn phasors(&self, state: &AfcBankState<F, N>) -> ((F, F), (F, F)) {
        let (cb, sb) = phasor(state.base_count, self.period, self.rad_per_quarter_count);
        let gap = match self.gap_phasor {
            GapPhasor::Base => (cb, sb),
            GapPhasor::BaseSquared => square((cb, sb)),
            GapPhasor::Own => phasor(state.gap_count, self.period, self.rad_per_quarter_count),
        };
        ((cb, sb), gap)
    }

    /// The grid of this bank's phasors for a walk ([`grid`](Self::grid): its gap phasor is
    /// the base phasor or its square).
    pub(crate) fn walk_phase(&self) -> Option<crate::kernel::WalkPhase<F>> {
        crate::kernel::WalkPhase::new(
            self.base,
            self.period,
            self.rad_per_quarter_count,
            self.gap_phasor == GapPhasor::BaseSquared,
        )
        .ok()
    }

    /// Both phase counts one tick on.
    #[inline(always)]
    pub(crate) fn advance(&self, state: &mut AfcBankState<F, N>) {
        advance(&mut state.base_count, self.base, self.period.get());
        if self.gap_phasor == GapPhasor::Own {
            advance(&mut state.gap_count, self.gap, self.period.get());
        }
    }
}

/// The phasor `(c, s)` squared: `(c² − s², (c + c) s)` (a bank's gap phasor when `g = 2b`).
#[inline(always)]
pub(crate) fn square<F: Sample>((c, s): (F, F)) -> (F, F) {
    (c * c - s * s, (c + c) * s)
}

/// The phasor `(c, s)` rotated by the gap phasor `(cg, sg)`: `(c cg − s sg, s cg + c sg)`.
#[inline(always)]
pub(crate) fn rotate<F: Sample>((c, s): (F, F), (cg, sg): (F, F)) -> (F, F) {
    (c * cg - s * sg, s * cg + c * sg)
}

/// Gap rotations worth one polynomial evaluation of a phasor (≈ 45 M4F instructions, a
/// rotation ≈ 5): the most a bank rotates up from a base phasor below its first channel.
const MAX_PRE_ROTATIONS: u32 = 8;

/// `(base harmonic b, how the gap phasor is obtained, rotations from b to h_0)` for a bank
/// whose first channel is at `h0` and whose harmonics are spaced by multiples of `gap`: one
/// phasor evaluation per tick where a base below `h0` reaches it in a few rotations (e.g.
/// the 11th…19th harmonics from the fundamental, squared for the gap of 2), else two.
fn rotation_plan(h0: u32, gap: u32) -> (u32, GapPhasor, u32) {
    if gap == 0 || gap == h0 {
        (h0, GapPhasor::Base, 0)
    } else if gap == 2 * h0 {
        (h0, GapPhasor::BaseSquared, 0)
    } else if h0.is_multiple_of(gap) && h0 / gap - 1 <= MAX_PRE_ROTATIONS {
        (gap, GapPhasor::Base, h0 / gap - 1)
    } else if gap.is_multiple_of(2) && h0 % gap == gap / 2 && h0 / gap <= MAX_PRE_ROTATIONS {
        (gap / 2, GapPhasor::BaseSquared, h0 / gap)
    } else {
        (h0, GapPhasor::Own, 0)
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl<F: Sample, const N: usize> FrequencyResponse<F> for AfcBank<F, N> {
    /// `Σ_i F_ai(e^{jωT})`, eq. (14) per channel, at `omega_t` rad/sample. Host-side analysis
    /// (computes each channel's `cos ωT`, `sin ωT` in `F`). Exact for the time-varying bank
    /// only with leakage 0, no clamp, all channels enabled, learning on.
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let m = f64::from(self.period.get());
        self.channels_learning().iter().zip(self.harmonics()).fold(
            Complex::new(F::zero(), F::zero()),
            |acc, (l, h)| {
                acc + eq14_response(l, core::f64::consts::TAU * f64::from(h) / m, omega_t)
            },
        )
    }
}
