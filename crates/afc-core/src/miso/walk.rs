//! One walk over the harmonics of the chains' own AFC banks of a [`MisoController`]: the AFC-DISO
//! paper's proposed scheme has two banks on one grid (harmonics 1, 3, 5, 7, 9, 21 and
//! 11, …, 19 of the 10 Hz period), each of which alone would evaluate the same base phasor
//! and rotate up to its channels. The walk evaluates it once and visits the channels of all
//! banks in harmonic order, in *segments* (runs of one bank's consecutive channels one
//! rotation apart), each run by [`Sample::afc_segment`](crate::kernel::Sample::afc_segment).
//!
//! **Same bits as bank by bank.** The walk is planned only for banks with equal grids
//! ([`AfcBank::grid`]: period, base harmonic, gap, gap phasor), plain channels and distinct
//! harmonics, so every channel's phasor is the base phasor rotated the same number of times
//! in the same order as in its own bank's tick, and each bank sums its own channels in its
//! own order, from 0. It runs only when every bank's channels are all enabled and every
//! bank's phase counts are equal (a state replaced by a fresh one has its phase at 0): else
//! the controller runs bank by bank. `miso::bit_identity` pins this. (The walk is planned
//! when every chain has a bank and there is no shared bank, the paper's proposed scheme;
//! other layouts run bank by bank.)

use super::{ChainState, MisoController, MisoState};
use crate::afc::{rotate, AfcBank};
use crate::kernel::{portable, Sample, WalkPlan, WalkSegment, MAX_WALK_SEGMENTS};

/// Most chains a walk plans over.
const MAX_CHAINS: usize = 8;

/// The walk over the chains' own banks (`banks`, by chain), or `None` unless there are at
/// least two chains, every one has a non-empty, plain bank, all on one grid, with distinct
/// harmonics, in at most [`MAX_WALK_SEGMENTS`] runs, and there is no shared bank
/// (`shared_empty`).
pub(super) fn plan<F: Sample, const B: usize>(
    banks: &[&AfcBank<F, B>],
    shared_empty: bool,
) -> Option<WalkPlan<F, B>> {
    if !shared_empty || banks.len() < 2 || banks.len() > MAX_CHAINS {
        return None;
    }
    let mut grid = None;
    for b in banks {
        let g = b.grid()?;
        if grid.is_some_and(|first| first != g) {
            return None;
        }
        grid = Some(g);
    }
    let (_, base, gap, _) = grid?;
    let phase = banks.first()?.walk_phase()?;
    let mut segments = [WalkSegment {
        bank: 0,
        start: 0,
        len: 0,
        extra: 0,
    }; MAX_WALK_SEGMENTS];
    let mut len: usize = 0;
    let mut cursors = [0usize; MAX_CHAINS];
    let mut previous: Option<u32> = None;
    loop {
        // the chain whose bank's next channel has the lowest harmonic
        let next = banks
            .iter()
            .zip(cursors.iter())
            .enumerate()
            .filter_map(|(k, (b, &i))| b.harmonics().nth(i).map(|h| (h, k, i)))
            .min_by_key(|&(h, _, _)| h);
        let Some((h, k, i)) = next else { break };
        if previous.is_some_and(|p| p >= h) {
            return None; // a harmonic in two banks
        }
        let steps = u16::try_from((h - previous.unwrap_or(base)) / gap).ok()?;
        let (bank, start) = (u16::try_from(k).ok()?, u16::try_from(i).ok()?);
        let last = len.checked_sub(1).and_then(|l| segments.get_mut(l));
        match last {
            Some(seg) if seg.bank == bank && seg.start + seg.len == start && steps == 1 => {
                seg.len = seg.len.checked_add(1)?;
            }
            _ => {
                *segments.get_mut(len)? = WalkSegment {
                    bank,
                    start,
                    len: 1,
                    extra: if previous.is_some() { steps - 1 } else { steps },
                };
                len += 1;
            }
        }
        *cursors.get_mut(k)? += 1;
        previous = Some(h);
    }
    WalkPlan::new(segments.get(..len)?, banks.len(), phase).ok()
}

impl<
        F: Sample,
        const A: usize,
        const C: usize,
        const NN: usize,
        const B: usize,
        const S: usize,
    > MisoController<F, A, C, NN, B, S>
{
    /// Runs the chains' own banks through the planned walk with error `e` (finite): their
    /// outputs into `own` (by chain), phases advanced; `false` (nothing touched) when the
    /// states do not allow the walk (module docs).
    #[inline(always)]
    pub(super) fn walk_banks(
        &self,
        state: &mut MisoState<F, A, C, NN, B, S>,
        e: F,
        own: &mut [F; A],
    ) -> bool {
        let Some(walk) = &self.walk else {
            return false;
        };
        let Some(lead_state) = state.chains.first() else {
            return false;
        };
        // the lead bank's enables are part of what `Verified` looks at
        let count = lead_state.bank.phase_count();
        if usize::from(state.walk.agreeing) != walk.banks() {
            state.walk = Verified::of(state.chains.iter().take(walk.banks()), count);
            if usize::from(state.walk.agreeing) != walk.banks() {
                return false;
            }
        }
        let all_learn = state.walk.learning && !state.any_saturated;
        *own = [F::zero(); A];
        let mut next = count;
        if all_learn {
            let learning = self.chains.each_ref().map(|c| c.bank.learning_slots());
            let mut pq = state.chains.each_mut().map(|st| st.bank.pq_mut());
            F::afc_walk(walk, &learning, &mut pq, e, &mut next, own);
        } else {
            let (mut phasor, gap) = portable::walk_phasors(walk.phase(), count);
            for seg in walk.segments() {
                for _ in 0..seg.extra {
                    phasor = rotate(phasor, gap);
                }
                let k = usize::from(seg.bank);
                let (Some(chain), Some(st), Some(acc)) =
                    (self.chains.get(k), state.chains.get_mut(k), own.get_mut(k))
                else {
                    continue;
                };
                let start = usize::from(seg.start);
                let end = start + usize::from(seg.len);
                (*acc, phasor) = if learns_own(st) {
                    chain
                        .bank
                        .segment::<true>(&mut st.bank, start, end, e, phasor, gap, *acc)
                } else {
                    chain
                        .bank
                        .segment::<false>(&mut st.bank, start, end, e, phasor, gap, *acc)
                };
            }
            next = walk.phase().advance(count);
        }
        for st in state.chains.iter_mut().take(walk.banks()) {
            st.bank.set_phase(next);
        }
        true
    }
}

/// What the walk found of a state's banks, kept between ticks so that a tick need not look
/// again: that the first `agreeing` chains' banks have equal phases and every channel enabled
/// (0: not looked, or they do not), and whether every one's learning switch is on. Only
/// [`MisoState::chain_mut`] can change either (it resets this); a walk keeps the phases
/// equal; a walk over another number of chains (a state handed to another controller of the
/// same type) looks again. A cache, not state: equal for `==`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Verified {
    agreeing: u8,
    learning: bool,
}

impl PartialEq for Verified {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Verified {
    /// Nothing known: the next walk looks.
    pub(super) const NOT_YET: Self = Self {
        agreeing: 0,
        learning: false,
    };

    /// Looks at `chains`' banks (at most 255: a walk plans over at most 8): all enabled at
    /// base phase count `phase`?
    fn of<'a, F: Sample + 'a, const C: usize, const NN: usize, const B: usize>(
        chains: impl Iterator<Item = &'a ChainState<F, C, NN, B>>,
        phase: u32,
    ) -> Self {
        let (mut agree, mut learning, mut n) = (true, true, 0_u8);
        for st in chains {
            agree &= st.bank.walk_count() == Some(phase);
            learning &= st.bank.is_learning();
            n = n.saturating_add(1);
        }
        Self {
            agreeing: if agree { n } else { 0 },
            learning,
        }
    }
}

/// Whether a chain's own bank learns this tick (its switch, and no clip in the last tick).
#[inline(always)]
pub(super) fn learns_own<F: Sample, const C: usize, const NN: usize, const B: usize>(
    st: &ChainState<F, C, NN, B>,
) -> bool {
    st.bank.is_learning() && !st.clipped
}
