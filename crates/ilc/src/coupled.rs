//! The coupled two-axis loop of Fig. 1 of the MIIC paper as one run-time block: per axis the
//! learned feed-forward `u_ff` (MIIC, eq. 12), the baseline feedback `C` (eq. 25) and the
//! data-based FIR decoupler `D_fir` (DFDC, eq. 23) fed with the other axis' command, driven
//! by the measured outputs of both axes, with the non-finite policy checked once per tick.
//!
//! Per tick `k`, axis `i ∈ {x, y}`, `ī` the other axis (displacements in µm, commands in V):
//!
//! * `u_ff,i(k)` — the learned feed-forward, one period `P` played back from a table
//!   ([`Playback`]); it is the **loop reference**: MIIC acts on the closed loop ("the control
//!   algorithm is implemented on the damped plant, that is, the closed-loop system"), so
//!   iteration 0 (`u_ff = α r`, α = 1) is the feedback-only loop
//!   ([`crate::design::miic`]);
//! * `e_i = u_ff,i − y_i` (µm), `v_i = C_i(z) e_i` (V);
//! * `u_df,i = D_i,fir(z^-1) v_ī(k − d)` (V), `d = 0` ([`DecouplerForm::Causal`], eq. 23 as
//!   printed: `z^{−M/2} D`) or `d = P − M/2` ([`DecouplerForm::PeriodPreview`]: `≈ D` for a
//!   `P`-periodic motion, zeros during the first period; see [`crate::FirDecoupler`]);
//! * `u_i = v_i − u_df,i` (V): the decoupler output is **subtracted**, the sign of eqs. (5),
//!   (8), (9) that cancels `P_xy u_y` with `D_x = P_xy/P_xx` (eq. 10); eq. (4) prints `+`.
//!
//! The decoupler input is the other axis' command `v_ī` before its own decoupling term (the
//! exact `u_ī` would make an algebraic loop in the causal form, `h_0 ≠ 0`; the difference is
//! `D_x D_y u_x`, second order in the coupling).
//!
//! **Why the feed-forward table is part of the block.** In Fig. 1 the learned `u_ff` is one of
//! the controller's three terms (eq. 4; MIIC and the DFDC are the paper's "double
//! feed-forward"), and at run time MIIC is exactly a one-period table read per tick. The
//! period-preview decoupler's delay `P − M/2` is the same trajectory period: one block
//! holds the period once, validates tables and delay against each other at construction
//! ([`CoupledLoop::new`], [`CoupledLoop::set_feedforward`]) and keeps both tables in step.
//! A loop without learning plays back the reference `r` itself (C2 of the paper; MIIC's
//! iteration 0 for α = 1); a loop without decoupling has `M = 0` taps (`u_df = 0` exactly).
//!
//! # Non-finite samples (checked once per tick, for both axes)
//!
//! * A NaN/±inf measured output `y_i` (or one that makes `e_i` overflow) is processed as
//!   `e_i = 0`: the axis' controller holds, the loop keeps running (the one test at entry,
//!   per axis a compare and a select).
//! * Inside, the controllers, the period ring and the FIRs run their unchecked ticks
//!   ([`afc_core::SosCascade::process_unchecked_summing`], [`afc_core::Fir::process_unchecked`]); at exit one
//!   finiteness test of `Σ new controller registers + u_x + u_y` vouches for everything the
//!   tick wrote (a non-finite command `v_i` makes its controller's registers non-finite; a
//!   non-finite decoupler input or an overflowing dot product makes `u_df,i`, hence `u_i`,
//!   non-finite).
//! * If it fails (an overflow: only huge finite measurements or coefficients get there), the
//!   tick returns the **safe command `[0, 0]`** (V, the rest command) and resets the
//!   controllers, the FIR delay lines and the period ring to rest; the feed-forward index
//!   keeps running, so the loop stays in step with its period (the decoupler's preview then
//!   refills over one period, as after start-up). State is never left non-finite.
//!
//! Cost per tick (f32, M = 60, Cortex-M4F): two 60-tap dot products, two 2-section
//! cascades, two table reads and one ring access; `firmware/cortex-m4` reports it as
//! `instr_per_tick miic_tick`.

use crate::decoupler::DecouplerError;
use crate::delay::{preview_delay, DelayLine};
use afc_core::playback::{Playback, PlaybackState};
use afc_core::{Fir, FirState, Iir, IirState};
use core::fmt;

/// Where the decoupler reads the other axis' command (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecouplerForm {
    /// `u_df(k) = Σ_i h_i v(k − i)`: eq. (23) as printed, `D` delayed by `M/2` samples.
    Causal,
    /// `u_df(k) = Σ_i h_i v(k − P + M/2 − i)`: the command one period earlier, advanced by
    /// `M/2` (`≈ D` for `P`-periodic motion; zeros during the first period).
    PeriodPreview,
}

/// Why a [`CoupledLoop`] could not be built, or its feed-forward not replaced.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum CoupledLoopError {
    /// The two axes' feed-forward tables have different lengths (one trajectory period is
    /// shared by both axes).
    PeriodMismatch {
        /// x table, samples
        x: usize,
        /// y table, samples
        y: usize,
    },
    /// New feed-forward tables whose period is not the loop's (its decoupler delay is set
    /// for that period).
    PeriodChanged {
        /// the loop's period, samples
        period: usize,
        /// the new x table, samples
        x: usize,
        /// the new y table, samples
        y: usize,
    },
    /// The period-preview delay `P − M/2` is not possible (period too short or longer than
    /// the delay-line capacity `L`).
    Decoupler(DecouplerError),
}

impl fmt::Display for CoupledLoopError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::PeriodMismatch { x, y } => write!(
                f,
                "feed-forward tables of x {x} and y {y} samples: both axes must play one \
                 period of the same length"
            ),
            Self::PeriodChanged { period, x, y } => write!(
                f,
                "new feed-forward tables of x {x} and y {y} samples: the loop's period is \
                 {period} samples (its decoupler delay is set for it; build a new loop)"
            ),
            Self::Decoupler(e) => write!(f, "coupled loop decoupler: {e}"),
        }
    }
}

/// The decoupler's message is part of the `Display` text, so `source()` is `None` (a report
/// that walks the sources would print it twice).
impl core::error::Error for CoupledLoopError {}

impl From<DecouplerError> for CoupledLoopError {
    fn from(e: DecouplerError) -> Self {
        Self::Decoupler(e)
    }
}

/// The two-axis loop of Fig. 1: feedback `C` (an [`Iir`] of two sections: eq. (25) is order
/// 3), an `M`-tap FIR decoupler behind a period ring of capacity `L`, and a feed-forward
/// table of capacity `N` per axis; index 0 is the x axis, 1 the y axis. State in
/// [`CoupledLoopState`]; see the module docs for the tick and its non-finite policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledLoop<F, const M: usize, const L: usize, const N: usize> {
    feedback: [Iir<F, 2>; 2],
    decoupler: [Fir<F, M>; 2],
    feedforward: [Playback<F, N>; 2],
    delay: usize,
}

/// State of a [`CoupledLoop`]: both controllers, both FIR delay lines, the period ring of the
/// preview form and the feed-forward index. `Default` is rest at the start of the period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledLoopState<F, const M: usize, const L: usize> {
    feedback: [IirState<F, 2>; 2],
    decoupler: [FirState<F, M>; 2],
    ring: DelayLine<F, 2, L>,
    feedforward: [PlaybackState; 2],
}

impl<F: afc_core::Sample, const M: usize, const L: usize> Default for CoupledLoopState<F, M, L> {
    fn default() -> Self {
        Self {
            feedback: [IirState::default(); 2],
            decoupler: [FirState::default(); 2],
            ring: DelayLine::default(),
            feedforward: [PlaybackState::default(); 2],
        }
    }
}

impl<F: afc_core::Sample, const M: usize, const L: usize> CoupledLoopState<F, M, L> {
    /// Back to rest at the start of the period.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// `true` if every register and stored sample is finite (always the case under the
    /// block's policy).
    pub fn is_finite(&self) -> bool {
        self.feedback.iter().all(IirState::is_finite)
            && self.decoupler.iter().all(FirState::is_finite)
            && self.ring.is_finite()
    }

    /// The index into the period of the next tick's feed-forward sample.
    pub fn period_index(&self) -> usize {
        let [x, _] = &self.feedforward;
        x.index()
    }

    /// The policy's recovery: everything but the feed-forward index back to rest.
    #[cold]
    #[inline(never)]
    fn reset_filters(&mut self) {
        let index = self.feedforward;
        self.reset();
        self.feedforward = index;
    }
}

impl<F: afc_core::Sample, const M: usize, const L: usize, const N: usize> CoupledLoop<F, M, L, N> {
    /// The loop from its parts, `[x, y]` each: the feedback controllers `C_x`, `C_y` (V/µm),
    /// the decouplers `D_x,fir` (fed with the y command) and `D_y,fir` (fed with x's), the
    /// decoupler form, and the feed-forward tables (µm, one period each, the same length
    /// `P`). Validates only what relates the parts: the parts validated themselves.
    ///
    /// Errors: [`CoupledLoopError::PeriodMismatch`] (tables of different lengths);
    /// with [`DecouplerForm::PeriodPreview`], [`CoupledLoopError::Decoupler`] for
    /// `P ≤ M/2` ([`DecouplerError::PeriodTooShort`]) or `P − M/2 > L`
    /// ([`DecouplerError::DelayTooLong`]).
    ///
    /// ```
    /// use afc_core::{playback::Playback, Fir, Iir};
    /// use ilc::{CoupledLoop, CoupledLoopState, DecouplerForm};
    /// let c = Iir::<f32, 2>::from_sections(2.0, &[]).unwrap(); // C = 2 V/µm
    /// let d = Fir::new([0.0, 0.5]).unwrap(); // D_fir = 0.5 z^-1
    /// let ff = Playback::<f32, 4>::new(&[1.0, 1.0, 1.0, 1.0]).unwrap(); // u_ff = 1 µm
    /// let lp = CoupledLoop::<f32, 2, 0, 4>::new([c, c], [d, d], DecouplerForm::Causal, [ff, ff])
    ///     .unwrap();
    /// let mut s = CoupledLoopState::default();
    /// assert_eq!(lp.process(&mut s, [0.5, 0.0]), [1.0, 2.0]); // v = [1, 2], u_df = 0
    /// assert_eq!(lp.process(&mut s, [0.5, 0.0]), [0.0, 1.5]); // u_df = 0.5 · [2, 1]
    /// let short = Playback::new(&[1.0; 3]).unwrap();
    /// assert!(CoupledLoop::<f32, 2, 0, 4>::new([c, c], [d, d], DecouplerForm::Causal, [ff, short])
    ///     .is_err());
    /// ```
    pub fn new(
        feedback: [Iir<F, 2>; 2],
        decoupler: [Fir<F, M>; 2],
        form: DecouplerForm,
        feedforward: [Playback<F, N>; 2],
    ) -> Result<Self, CoupledLoopError> {
        let [x, y] = feedforward.each_ref().map(Playback::len);
        if x != y {
            return Err(CoupledLoopError::PeriodMismatch { x, y });
        }
        let delay = match form {
            DecouplerForm::Causal => 0,
            DecouplerForm::PeriodPreview => preview_delay(M, L, x)?,
        };
        Ok(Self {
            feedback,
            decoupler,
            feedforward,
            delay,
        })
    }

    /// Replaces the feed-forward tables (between trials: the next MIIC iterate). They must
    /// keep the loop's period. On error the loop is unchanged. A running state keeps its
    /// index into the period.
    ///
    /// Errors: [`CoupledLoopError::PeriodChanged`].
    pub fn set_feedforward(
        &mut self,
        feedforward: [Playback<F, N>; 2],
    ) -> Result<(), CoupledLoopError> {
        let period = self.period();
        let [x, y] = feedforward.each_ref().map(Playback::len);
        if x != period || y != period {
            return Err(CoupledLoopError::PeriodChanged { period, x, y });
        }
        self.feedforward = feedforward;
        Ok(())
    }

    /// The feedback controllers `[C_x, C_y]`.
    pub fn feedback(&self) -> &[Iir<F, 2>; 2] {
        &self.feedback
    }

    /// The decouplers `[D_x,fir, D_y,fir]`.
    pub fn decoupler(&self) -> &[Fir<F, M>; 2] {
        &self.decoupler
    }

    /// The feed-forward tables `[u_ff,x, u_ff,y]`.
    pub fn feedforward(&self) -> &[Playback<F, N>; 2] {
        &self.feedforward
    }

    /// The trajectory period `P`, samples.
    pub fn period(&self) -> usize {
        let [x, _] = &self.feedforward;
        x.len()
    }

    /// The decoupler's delay `d`, samples (0: causal, `P − M/2`: period preview).
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// One tick of both axes: the measured outputs `[y_x, y_y]` (µm) in, the plant commands
    /// `[u_x, u_y]` (V) out. Never fails; non-finite policy in the module docs.
    #[inline]
    pub fn process(&self, state: &mut CoupledLoopState<F, M, L>, y: [F; 2]) -> [F; 2] {
        let ([ff_x, ff_y], [pb_x, pb_y]) = (&self.feedforward, &mut state.feedforward);
        let ([c_x, c_y], [s_x, s_y]) = (&self.feedback, &mut state.feedback);
        let ([d_x, d_y], [f_x, f_y]) = (&self.decoupler, &mut state.decoupler);
        let [y_x, y_y] = y;
        let e_x = finite_or_zero(ff_x.process(pb_x, ()) - y_x);
        let e_y = finite_or_zero(ff_y.process(pb_y, ()) - y_y);
        let (v_x, sum) = c_x.process_unchecked(s_x, e_x);
        let (v_y, sum) = c_y.process_unchecked_summing(s_y, e_y, sum);
        // D_x is fed with the y axis' command, D_y with the x axis'
        let [w_y, w_x] = state.ring.push(self.delay, [v_y, v_x]);
        let u_x = v_x - decouple(d_x, f_x, w_y);
        let u_y = v_y - decouple(d_y, f_y, w_x);
        if (sum + u_x + u_y).is_finite() {
            [u_x, u_y]
        } else {
            state.reset_filters();
            [F::zero(); 2]
        }
    }
}

/// One unchecked decoupler tick ([`Fir::process_unchecked`]), out of line: inlined twice into the tick,
/// LLVM unrolls both 60-tap dot products completely and spills the taps to the stack.
#[inline(never)]
fn decouple<F: afc_core::Sample, const M: usize>(
    fir: &Fir<F, M>,
    state: &mut FirState<F, M>,
    x: F,
) -> F {
    fir.process_unchecked(state, x)
}

/// `x` if finite, else 0 (a compare and a select).
#[inline(always)]
fn finite_or_zero<F: afc_core::Sample>(x: F) -> F {
    if x.is_finite() {
        x
    } else {
        F::zero()
    }
}

/// The tick in the shape of every run-time block ([`afc_core::process`]): `[y_x, y_y]` (µm)
/// in, `[u_x, u_y]` (V) out, the state a separate [`CoupledLoopState`].
impl<F: afc_core::Sample, const M: usize, const L: usize, const N: usize>
    dsp_process::SplitProcess<[F; 2], [F; 2], CoupledLoopState<F, M, L>>
    for CoupledLoop<F, M, L, N>
{
    #[inline(always)]
    fn process(&self, state: &mut CoupledLoopState<F, M, L>, y: [F; 2]) -> [F; 2] {
        CoupledLoop::process(self, state, y)
    }
}
