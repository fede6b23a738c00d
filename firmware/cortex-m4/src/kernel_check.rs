//! The Arm kernels of `afc_core::kernel` (assembly, what `Biquad::process`,
//! `SosCascade::process`, `Fir::process`, the block filters, the controllers' sections, the
//! AFC oscillators, banks and the controllers' walk over several banks run in `f32` on this
//! core)
//! against `afc_core::kernel::portable` (the same arithmetic in Rust, what every other
//! target runs) **on the core**, tick by tick: outputs and states bit for bit, over inputs
//! that take every path of the kernels: ordinary samples, ±0, subnormals, NaN, ±inf and
//! samples that overflow a state (the recovery paths), cascades of 1–5 sections (the even
//! and odd register patterns), FIRs of 2–60 taps (the 7-tap groups and the rest), blocks of
//! 0–70 samples (the 8-sample groups and the rest) from another slice and in place, every
//! phase count of short and long periods (the four quadrants), AFC segments of 1–11
//! channels and walks with and without extra rotations between their runs.
//!
//! NaN outputs of the unchecked block kernel compare equal whatever their payload (both
//! sides round the same operations, but which operand's payload a NaN carries is not part
//! of the contract); every other value compares by its bits.

use afc_core::afc::AfcLearning;
use afc_core::kernel::{portable, Block, Sample, WalkPhase, WalkPlan, WalkSegment};
use afc_core::{Biquad, Df2tState, Fir, FirState, SosCascade, SosState};
use core::num::NonZeroU32;
use cortex_m_semihosting::hprintln;

/// Ticks per case.
const TICKS: u32 = 600;

/// The `i`-th input: the firmware's Weyl sequence scaled by `scale`, with the special values
/// at fixed ticks (after the state has built up, so that a recovery has a state to lose).
fn sample(i: u32, scale: f32) -> f32 {
    match i % 97 {
        13 => f32::NAN,
        29 => f32::INFINITY,
        41 => f32::NEG_INFINITY,
        53 => 3.0e38,
        61 => -0.0,
        71 => 1.0e-40,
        83 => -3.0e38,
        _ => scale * super::input(i),
    }
}

fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits()
}

fn same_or_nan(a: f32, b: f32) -> bool {
    same(a, b) || (a.is_nan() && b.is_nan())
}

/// Bits of every register of a cascade state (`N ≤ 8` sections).
fn registers<const N: usize>(s: &SosState<f32, N>) -> [u32; 16] {
    let mut bits = [0; 16];
    for (slot, r) in bits
        .iter_mut()
        .zip(s.sections().iter().flat_map(|st| st.registers()))
    {
        *slot = r.to_bits();
    }
    bits
}

/// Counts of one check: compared values and mismatches.
#[derive(Default)]
struct Tally {
    compared: u32,
    mismatches: u32,
}

impl Tally {
    fn see(&mut self, equal: bool) {
        self.compared += 1;
        self.mismatches += u32::from(!equal);
    }

    fn report(&self, name: &str) -> bool {
        let ok = self.mismatches == 0 && self.compared > 0;
        hprintln!(
            "kernel_check {} compared {} mismatches {} {}",
            name,
            self.compared,
            self.mismatches,
            if ok { "PASS" } else { "FAIL" }
        );
        ok
    }
}

/// Sections that exercise the kernels: the firmware's notch section, a resonator, an
/// integrator (pole at 1: large inputs overflow it), a pure gain, a huge gain (overflows at
/// once).
fn sections(notch: &Biquad<f32>) -> [Biquad<f32>; 5] {
    let pick = |r: Result<Biquad<f32>, _>| r.unwrap_or_default();
    [
        *notch,
        pick(Biquad::new([0.2, 0.1, -0.1], [1.0, -1.8, 0.9025])),
        pick(Biquad::first_order([1.0, 0.0], [1.0, -1.0])),
        pick(Biquad::new([0.7, 0.0, 0.0], [1.0, 0.0, 0.0])),
        pick(Biquad::new([1.0e30, 2.0e30, 0.0], [1.0, 0.5, 0.0])),
    ]
}

fn biquad(sections: &[Biquad<f32>; 5]) -> bool {
    let mut t = Tally::default();
    for (k, bq) in sections.iter().enumerate() {
        let (mut a, mut b) = (Df2tState::default(), Df2tState::default());
        let scale = if k == 2 { 1.0e37 } else { 1.0 };
        for i in 0..TICKS {
            let x = sample(i, scale);
            let (ya, yb) = (bq.process(&mut a, x), portable::biquad_tick(bq, &mut b, x));
            t.see(same(ya, yb));
            let (ra, rb) = (a.registers(), b.registers());
            t.see(same(ra[0], rb[0]) && same(ra[1], rb[1]));
        }
    }
    t.report("biquad_tick")
}

fn cascade<const N: usize>(sections: &[Biquad<f32>; 5], t: &mut Tally) {
    for gain in [1.0, 1.0e6] {
        for offset in 0..sections.len() {
            let chosen: [Biquad<f32>; N] =
                core::array::from_fn(|i| sections[(offset + i) % sections.len()]);
            let Ok(c) = SosCascade::<f32, N>::from_sections(gain, &chosen) else {
                t.see(false);
                continue;
            };
            let (mut a, mut b) = (SosState::default(), SosState::default());
            for i in 0..TICKS {
                let x = sample(i, 1.0);
                let (ya, yb) = (c.process(&mut a, x), portable::cascade_tick(&c, &mut b, x));
                t.see(same(ya, yb));
                t.see(registers(&a) == registers(&b));
            }
        }
    }
}

fn cascades(sections: &[Biquad<f32>; 5]) -> bool {
    let mut t = Tally::default();
    cascade::<1>(sections, &mut t);
    cascade::<2>(sections, &mut t);
    cascade::<3>(sections, &mut t);
    cascade::<4>(sections, &mut t);
    cascade::<5>(sections, &mut t);
    t.report("cascade_tick")
}

/// `Fir::process` against the in-order sum over its history after the tick (`h_0 x_k`
/// first, then `+ h_i x_{k−i}`: the portable kernel's order): the kernel computes only the
/// output, the delay line is Rust's on both targets.
fn fir<const N: usize>(t: &mut Tally) {
    let taps: [f32; N] = core::array::from_fn(|i| 0.9 / (1.0 + i as f32) - 0.1);
    let Ok(fir) = Fir::new(taps) else {
        t.see(false);
        return;
    };
    let mut s = FirState::default();
    for i in 0..TICKS {
        let y = fir.process(&mut s, sample(i, 1.0));
        let mut terms = taps.iter().zip(s.history()).map(|(&h, w)| h * w);
        let first = terms.next().unwrap_or(0.0);
        let want = terms.fold(first, |acc, p| acc + p);
        t.see(same(y, want));
    }
}

fn firs() -> bool {
    let mut t = Tally::default();
    fir::<2>(&mut t);
    fir::<7>(&mut t);
    fir::<8>(&mut t);
    fir::<9>(&mut t);
    fir::<15>(&mut t);
    fir::<23>(&mut t);
    fir::<60>(&mut t);
    t.report("fir_output")
}

/// `f32`'s block kernel against the portable one, from another slice and in place, over
/// every length 0–70 (finite inputs and the special values alike: it has no policy).
fn blocks(sections: &[Biquad<f32>; 5]) -> bool {
    let mut t = Tally::default();
    for bq in sections {
        for n in 0..=70_usize {
            let mut x = [0.0_f32; 70];
            for (i, v) in x.iter_mut().enumerate() {
                *v = sample((7 * n + i) as u32, 1.0);
            }
            let input = x.get(..n).unwrap_or(&[]);
            let start = Df2tState::default();
            let (mut ya, mut yb) = ([0.0_f32; 70], [0.0_f32; 70]);
            let (mut sa, mut sb) = (start, start);
            <f32 as Sample>::df2t_block(bq, &mut sa, Block::From(input, &mut ya[..n]));
            portable::df2t_block(bq, &mut sb, Block::From(input, &mut yb[..n]));
            let (mut ia, mut ib) = (x, x);
            let (mut pa, mut pb) = (start, start);
            <f32 as Sample>::df2t_block(bq, &mut pa, Block::InPlace(&mut ia[..n]));
            portable::df2t_block(bq, &mut pb, Block::InPlace(&mut ib[..n]));
            for i in 0..n {
                t.see(same_or_nan(ya[i], yb[i]) && same_or_nan(ia[i], ib[i]));
            }
            // untouched beyond `n`
            let kept = ia[n..].iter().zip(&x[n..]).all(|(&a, &b)| same(a, b));
            t.see(ya[n..].iter().all(|&v| same(v, 0.0)) && kept);
            for (a, b) in [(sa, sb), (pa, pb)] {
                let (ra, rb) = (a.registers(), b.registers());
                t.see(same_or_nan(ra[0], rb[0]) && same_or_nan(ra[1], rb[1]));
            }
        }
    }
    t.report("df2t_block")
}

/// The controllers' unchecked sections (`cascade_summing` in place and `_into` another state)
/// against the portable ones, 1–5 sections, the running sum carried from tick to tick (it
/// goes non-finite and stays so: the comparison then is of the NaN/inf bits as well).
fn summing<const N: usize>(sections: &[Biquad<f32>; 5], t: &mut Tally) {
    for offset in 0..sections.len() {
        let chosen: [Biquad<f32>; N] =
            core::array::from_fn(|i| sections[(offset + i) % sections.len()]);
        let Ok(c) = SosCascade::<f32, N>::from_sections(1.0, &chosen) else {
            t.see(false);
            continue;
        };
        let (mut a, mut b) = (SosState::default(), SosState::default());
        let (mut sum_a, mut sum_b) = (0.0_f32, 0.0_f32);
        for i in 0..TICKS {
            // every 50 ticks from rest, so that most ticks are finite
            if i % 50 == 0 {
                (a, b, sum_a, sum_b) = (SosState::default(), SosState::default(), 0.0, 0.0);
            }
            let x = sample(i, 1.0);
            let mut into = SosState::default();
            let (ya, sa) = <f32 as Sample>::cascade_summing_into(&c, &a, &mut into, x, sum_a);
            let (yb, sb, nb) = portable::cascade_summing(&c, &b, x, sum_b);
            t.see(same_or_nan(ya, yb) && same_or_nan(sa, sb));
            let mut in_place = a;
            let (yc, sc) = <f32 as Sample>::cascade_summing(&c, &mut in_place, x, sum_a);
            t.see(same_or_nan(yc, yb) && same_or_nan(sc, sb));
            let regs = |s: &SosState<f32, N>| {
                let r = registers(s);
                r.map(|v| {
                    if f32::from_bits(v).is_nan() {
                        0x7fc0_0000
                    } else {
                        v
                    }
                })
            };
            t.see(regs(&into) == regs(&nb) && regs(&in_place) == regs(&nb));
            (a, b, sum_a, sum_b) = (into, nb, sa, sb);
        }
    }
}

/// A chain's two cascades in one call (`chain_summing`: controller into a new state, plus the
/// AFC addend `a`, notches in place) against the portable composition, `C` and `NN` sections.
fn chain<const C: usize, const NN: usize>(sections: &[Biquad<f32>; 5], t: &mut Tally) {
    let pick = |off: usize| -> [Biquad<f32>; 5] {
        core::array::from_fn(|i| sections[(off + i) % sections.len()])
    };
    let (cs, ns) = (pick(1), pick(3));
    let (Ok(ctl), Ok(notch)) = (
        SosCascade::<f32, C>::from_sections(1.0, &cs[..C]),
        SosCascade::<f32, NN>::from_sections(1.0, &ns[..NN]),
    ) else {
        t.see(false);
        return;
    };
    let zero = (SosState::default(), SosState::default());
    let ((mut ca, mut na), (mut cb, mut nb)) = (zero, zero);
    let (mut sum_a, mut sum_b) = (0.0_f32, 0.0_f32);
    let regs = |s: &[u32; 16]| {
        s.map(|v| {
            if f32::from_bits(v).is_nan() {
                0x7fc0_0000
            } else {
                v
            }
        })
    };
    for i in 0..TICKS {
        if i % 50 == 0 {
            ((ca, na), (cb, nb), sum_a, sum_b) = (zero, zero, 0.0, 0.0);
        }
        let (x, a) = (sample(i, 1.0), 0.3 * super::input(i + 7));
        let (mut new_a, mut new_b) = (SosState::default(), SosState::default());
        let (ya, sa) =
            <f32 as Sample>::chain_summing(&ctl, &ca, &mut new_a, &notch, &mut na, x, a, sum_a);
        let (yb, sb) = portable::chain_summing(&ctl, &cb, &mut new_b, &notch, &mut nb, x, a, sum_b);
        t.see(same_or_nan(ya, yb) && same_or_nan(sa, sb));
        t.see(regs(&registers(&new_a)) == regs(&registers(&new_b)));
        t.see(regs(&registers(&na)) == regs(&registers(&nb)));
        (ca, cb, sum_a, sum_b) = (new_a, new_b, sa, sb);
    }
}

fn summings(sections: &[Biquad<f32>; 5]) -> bool {
    let mut t = Tally::default();
    chain::<1, 1>(sections, &mut t);
    chain::<2, 4>(sections, &mut t);
    chain::<3, 2>(sections, &mut t);
    summing::<1>(sections, &mut t);
    summing::<2>(sections, &mut t);
    summing::<3>(sections, &mut t);
    summing::<4>(sections, &mut t);
    summing::<5>(sections, &mut t);
    t.report("cascade_summing")
}

/// `π/(2M)` in `f32` (the oscillators' constant; any value serves the comparison).
fn rad(m: u32) -> f32 {
    core::f32::consts::FRAC_PI_2 / m as f32
}

/// The walk kernel's phasor against the portable one at every count of periods 3–40, 200 and
/// 4001 and at 2000 counts spread over a period of 2^28: a walk of one channel with `λ cos θ =
/// 1`, `λ sin θ = 0` from `p = q = 0` learns `e = 1` as `(p, q) = (c, s)`, the phasor itself
/// (and its output and the advanced count are compared too); the gap phasor squared and not
/// alternately (it rotates the channel's phasor after its output: a wrong gap shows in the
/// next check, which runs from the next count).
fn phasors() -> bool {
    let mut t = Tally::default();
    let Ok(unit) = AfcLearning::new(1.0_f32, 0.0) else {
        t.see(false);
        return t.report("phasor");
    };
    let bank = [unit];
    let run = [WalkSegment::new(0, 0, 1, 0)];
    let mut one = |count: u32, m: u32| {
        let phase = NonZeroU32::new(m)
            .and_then(|p| WalkPhase::new(1, p, rad(m), count.is_multiple_of(2)).ok());
        let Some(plan) = phase.and_then(|p| WalkPlan::<f32, 1>::new(&run, 1, p).ok()) else {
            t.see(false);
            return;
        };
        let (mut pa, mut pb) = ([[0.0_f32; 2]], [[0.0_f32; 2]]);
        let (mut ca, mut cb) = (count, count);
        let (mut ua, mut ub) = ([0.0_f32], [0.0_f32]);
        <f32 as Sample>::afc_walk(&plan, &[&bank], &mut [&mut pa], 1.0, &mut ca, &mut ua);
        portable::walk(&plan, &[&bank], &mut [&mut pb], 1.0, &mut cb, &mut ub);
        let [[p, q]] = pa;
        let [[pr, qr]] = pb;
        t.see(same(p, pr) && same(q, qr) && same(ua[0], ub[0]) && ca == cb);
    };
    for m in (3..=40).chain([200, 4001]) {
        for count in 0..m {
            one(count, m);
        }
    }
    let big = 1_u32 << 28;
    for j in 0..2000_u32 {
        one(j.wrapping_mul(134_217_689) % big, big);
    }
    t.report("phasor")
}

/// Learning constants for `N` channels (λ ≈ 3e-3, phases spread; `None` cannot happen: the
/// constants are finite and never both 0).
fn learning<const N: usize>(turn: bool) -> Option<[AfcLearning<f32>; N]> {
    let mut out = [AfcLearning::new(1.0e-3, 0.0).ok()?; N];
    for (i, slot) in out.iter_mut().enumerate() {
        let th = 0.7 * i as f32 - 2.0;
        let (c, s) = (3.0e-3 * (1.0 - 0.3 * th), -2.0e-3 * th);
        *slot = if turn {
            AfcLearning::new(-s, c)
        } else {
            AfcLearning::new(c, s)
        }
        .ok()?;
    }
    Some(out)
}

/// A plain segment (learning) of 1–11 channels and two walks — the AFC-DISO proposed scheme's
/// (three runs, no extra rotations) and one with extra rotations before two of its four
/// runs — against the portable ones, tick by tick, `p`, `q` and the sums by their bits.
fn afc() -> bool {
    let mut t = Tally::default();
    let (Some(l), Some(la), Some(lb), Some(m)) = (
        learning::<11>(false),
        learning::<6>(false),
        learning::<6>(true),
        NonZeroU32::new(200),
    ) else {
        t.see(false);
        return t.report("afc_segment_walk");
    };
    let gap = (0.992_114_7_f32, 0.125_333_23_f32); // e^{j 2π/50}
    for n in 1..=11_usize {
        let (mut pa, mut pb) = ([[0.0_f32; 2]; 11], [[0.0_f32; 2]; 11]);
        for i in 0..200_u32 {
            let (e, phasor) = (super::input(i), portable::phasor(i, m, rad(200)));
            let (l, pa, pb) = (&l[..n], &mut pa[..n], &mut pb[..n]);
            let a = <f32 as Sample>::afc_segment::<true>(l, pa, e, phasor, gap, 0.5);
            let b = portable::afc_segment::<f32, true>(l, pb, e, phasor, gap, 0.5);
            t.see(same(a.0, b.0) && same(a.1 .0, b.1 .0) && same(a.1 .1, b.1 .1));
            t.see(
                pa.iter()
                    .flatten()
                    .zip(pb.iter().flatten())
                    .all(|(&x, &y)| same(x, y)),
            );
        }
    }
    let proposed = [
        WalkSegment::new(0, 0, 5, 0),
        WalkSegment::new(1, 0, 5, 0),
        WalkSegment::new(0, 5, 1, 0),
    ];
    let extras = [
        WalkSegment::new(0, 0, 2, 3),
        WalkSegment::new(1, 0, 1, 0),
        WalkSegment::new(0, 2, 4, 1),
        WalkSegment::new(1, 1, 5, 2),
    ];
    let banks = [&la, &lb];
    let same_pq = |x: &[[f32; 2]; 6], y: &[[f32; 2]; 6]| {
        x.iter()
            .flatten()
            .zip(y.iter().flatten())
            .all(|(&u, &v)| same(u, v))
    };
    for (segments, squared) in [(&proposed[..], true), (&extras[..], false)] {
        let phase = WalkPhase::new(3, m, rad(200), squared).ok();
        let Some(plan) = phase.and_then(|p| WalkPlan::<f32, 6>::new(segments, 2, p).ok()) else {
            t.see(false);
            continue;
        };
        let zero = [[0.0_f32; 2]; 6];
        let (mut a0, mut a1, mut b0, mut b1) = (zero, zero, zero, zero);
        let (mut count_a, mut count_b) = (0_u32, 0_u32);
        for i in 0..400_u32 {
            let e = super::input(i);
            let (mut acc_a, mut acc_b) = ([0.25_f32, -0.5], [0.25_f32, -0.5]);
            let mut pa = [&mut a0, &mut a1];
            <f32 as Sample>::afc_walk(&plan, &banks, &mut pa, e, &mut count_a, &mut acc_a);
            let mut pb = [&mut b0, &mut b1];
            portable::walk(&plan, &banks, &mut pb, e, &mut count_b, &mut acc_b);
            t.see(same(acc_a[0], acc_b[0]) && same(acc_a[1], acc_b[1]) && count_a == count_b);
            t.see(same_pq(&a0, &b0) && same_pq(&a1, &b1));
        }
    }
    t.report("afc_segment_walk")
}

/// Every check above; prints one line each.
pub fn check(notch: &Biquad<f32>) -> bool {
    let s = sections(notch);
    // not short-circuited: every line is printed
    let results = [
        biquad(&s),
        cascades(&s),
        firs(),
        blocks(&s),
        summings(&s),
        phasors(),
        afc(),
    ];
    results.iter().all(|&ok| ok)
}
