//! Bit-level regression of [`MisoController::process`]: digests of every output and of the final
//! learned state, recorded from the tick of commit 1fbe510 (each bank evaluating and rotating
//! its own phasor), for the AFC-DISO paper's bank layouts (Table 5: one shared bank at
//! harmonics 1, 3, …, 21; Table 6: harmonics 1, 3, 5, 7, 9, 21 and 11, …, 19 per actuator)
//! and for random non-uniform bank sets, in `f32` and `f64`, with NaN/±inf samples, clipping,
//! overflows, frozen and disabled channels and phase-reset bank states in the error sequence.
//! The C port of the `f32` controller must match these bits too, so a faster tick (e.g. one
//! walk over all banks on their common harmonic grid) must keep them.

extern crate std;

use super::*;
use crate::afc::{AfcChannel, AfcLearning, Oscillator};
use crate::biquad::Biquad;
use crate::kernel::Sample;
use std::vec::Vec;

/// xorshift64*: a reproducible stream without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// uniform in `[0, 1)`
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// FNV-1a over 64-bit words.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// `x` exactly (an `f32` widens to `f64` exactly and injectively).
    fn float<F: Sample>(&mut self, x: F) {
        self.word(x.to_f64().unwrap().to_bits());
    }
}

fn c<F: Sample>(x: f64) -> F {
    F::from(x).unwrap()
}

fn controller_sections<F: Sample, const C: usize>(gain: f64) -> SosCascade<F, C> {
    let lag = Biquad::first_order([c(1.0), c(1.0)], [c(1.0), c(-0.52)]).unwrap();
    let int = Biquad::first_order([c(1.0), c(-1.14 / 1.86)], [c(1.0), c(-1.0)]).unwrap();
    SosCascade::from_sections(c(gain), &[lag, int]).unwrap()
}

fn notches<F: Sample, const N: usize>(w: &[f64]) -> SosCascade<F, N> {
    let s: Vec<Biquad<F>> = w
        .iter()
        .map(|&w| {
            Biquad::new(
                [c(0.9), c(-2.0 * 0.9 * w.cos()), c(0.9)],
                [c(1.0), c(-2.0 * 0.95 * w.cos()), c(0.95 * 0.95)],
            )
            .unwrap()
        })
        .collect();
    SosCascade::from_sections(F::one(), &s).unwrap()
}

/// A bank at `harmonics` of `period`, `λ = lambda`, `θ` varying with the harmonic; channels
/// in `leaky` get leakage, channels in `clamped` an amplitude limit.
fn bank<F: Sample, const N: usize>(
    harmonics: &[u32],
    period: u32,
    lambda: f64,
    leaky: &[usize],
    clamped: &[usize],
) -> AfcBank<F, N> {
    let ch: Vec<AfcChannel<F>> = harmonics
        .iter()
        .enumerate()
        .map(|(i, &h)| {
            let theta = -0.7 + 0.37 * f64::from(h);
            let mut l = AfcLearning::new(c(lambda * theta.cos()), c(lambda * theta.sin())).unwrap();
            if leaky.contains(&i) {
                l = l.with_leakage(c(1e-4)).unwrap();
            }
            if clamped.contains(&i) {
                l = l.with_max_amplitude(c(0.05)).unwrap();
            }
            AfcChannel::new(Oscillator::new(h, period).unwrap(), l)
        })
        .collect();
    AfcBank::new(&ch).unwrap()
}

/// The error sequence: a periodic disturbance with a step, NaN/±inf samples, bursts that clip
/// the commands and (rarely) samples that overflow the float type.
fn error<F: Sample>(k: usize, rng: &mut Rng) -> F {
    let t = k as f64;
    let base = (t * std::f64::consts::TAU / 200.0).sin()
        + 0.4 * (t * std::f64::consts::TAU * 7.0 / 200.0 + 0.3).cos()
        + 0.2 * (t * std::f64::consts::TAU * 21.0 / 200.0).sin()
        + if k % 400 < 200 { 0.05 } else { -0.05 };
    match rng.below(1000) {
        0..=4 => F::nan(),
        5..=6 => F::infinity(),
        7..=8 => F::neg_infinity(),
        9 => F::max_value() / c(4.0),
        10..=30 => c(base * 100.0),
        _ => c(base + 0.01 * (rng.unit() - 0.5)),
    }
}

/// What the runs went through (so that the digests cover these paths).
#[derive(Default)]
struct Coverage {
    non_finite: usize,
    clipped: usize,
    recovered: usize,
}

/// Digest of a run of `ticks` ticks of `ctl` on [`error`], with the bank switches of
/// `disturb` applied at some ticks, then of the learned state.
fn run<
    F: Sample,
    const A: usize,
    const C: usize,
    const NN: usize,
    const B: usize,
    const S: usize,
>(
    ctl: &MisoController<F, A, C, NN, B, S>,
    ticks: usize,
    seed: u64,
    disturb: bool,
    cov: &mut Coverage,
) -> u64 {
    let mut rng = Rng(seed);
    let mut st = ctl.new_state();
    let mut d = Digest::new();
    for k in 0..ticks {
        if disturb {
            disturb_state(&mut st, k, ctl.chains().len(), &mut rng);
        }
        let e = error(k, &mut rng);
        let out = ctl.process(&mut st, e);
        cov.non_finite += usize::from(!out.error_was_finite);
        cov.clipped += usize::from(out.saturated.iter().any(|&s| s));
        // only a recovery clears the integrating controller's registers after a nonzero error
        let cleared = st.chain(0).unwrap().controller() == &SosState::default();
        cov.recovered += usize::from(cleared && e.is_finite() && e != F::zero());
        for i in 0..A {
            d.float(out.commands[i]);
            d.float(out.afc[i]);
            d.word(u64::from(out.saturated[i]));
        }
        d.word(u64::from(out.error_was_finite));
    }
    for i in 0..S {
        let (p, q) = st.shared_bank().coefficients(i).unwrap();
        d.float(p);
        d.float(q);
    }
    for i in 0..A {
        for j in 0..B {
            let (p, q) = st.chain(i).unwrap().bank().coefficients(j).unwrap();
            d.float(p);
            d.float(q);
        }
    }
    d.0
}

/// At some ticks: a bank's learning switched off or on, a channel disabled or enabled, a
/// bank's state replaced by a fresh one (its phase back to 0, out of step with the others).
fn disturb_state<
    F: Sample,
    const A: usize,
    const C: usize,
    const NN: usize,
    const B: usize,
    const S: usize,
>(
    st: &mut MisoState<F, A, C, NN, B, S>,
    k: usize,
    chains: usize,
    rng: &mut Rng,
) {
    if k % 97 != 13 {
        return;
    }
    let which = rng.below(chains as u64 + 1) as usize;
    let action = rng.below(6);
    let channel = rng.below(6) as usize;
    if which == chains {
        disturb_bank(st.shared_bank_mut(), action, channel);
    } else {
        disturb_bank(st.chain_mut(which).unwrap().bank_mut(), action, channel);
    }
}

fn disturb_bank<F: Sample, const N: usize>(
    bank: &mut crate::afc::AfcBankState<F, N>,
    action: u64,
    channel: usize,
) {
    match action {
        0 => bank.set_learning(false),
        1 => bank.set_learning(true),
        2 => {
            let _ = bank.set_enabled(channel, false);
        }
        3 => {
            let _ = bank.set_enabled(channel, true);
        }
        4 => *bank = crate::afc::AfcBankState::new(),
        _ => {}
    }
}

fn chain<F: Sample, const B: usize>(i: usize, limit: f64) -> ActuatorChain<F, 2, 4, B> {
    ActuatorChain::new(
        controller_sections(1.5 + i as f64),
        notches(&[0.4 + 0.2 * i as f64, 0.9, 1.3 + 0.1 * i as f64, 2.0]),
    )
    .with_limit(Some(Saturation::new(c(-limit), c(limit)).unwrap()))
}

const ODD_21: [u32; 11] = [1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21];

/// Table 5's layout: one shared bank at the odd harmonics 1…21, at the controller inputs.
fn table5<F: Sample>() -> MisoController<F, 2, 2, 4, 0, 11> {
    MisoController::new(
        &[chain(0, 400.0), chain(1, 250.0)],
        bank(&ODD_21, 200, 2.5e-3, &[], &[]),
        Injection::ControllerInput,
    )
    .unwrap()
}

/// Table 6's layout: 1, 3, 5, 7, 9, 21 on the lower actuator, 11…19 on the upper, each before
/// its notches.
fn table6<F: Sample>(leaky: &[usize]) -> MisoController<F, 2, 2, 4, 6, 0> {
    MisoController::new(
        &[
            chain(0, 400.0).with_bank(
                bank(&[1, 3, 5, 7, 9, 21], 200, 2e-3, leaky, &[]),
                Injection::BeforeNotch,
            ),
            chain(1, 250.0).with_bank(
                bank(&[11, 13, 15, 17, 19], 200, 1.5e-3, &[], leaky),
                Injection::BeforeNotch,
            ),
        ],
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .unwrap()
}

/// A random sorted set of `1..=n` harmonics `first + gap·j` (random `j`) below Nyquist of `period`.
fn harmonics(rng: &mut Rng, period: u32, first: u32, gap: u32, n: usize) -> Vec<u32> {
    let mut h: Vec<u32> = Vec::new();
    let count = 1 + rng.below(n as u64) as usize;
    while h.len() < count {
        let x = first + gap * rng.below(12) as u32;
        if 2 * x < period && !h.contains(&x) {
            h.push(x);
        }
    }
    h.sort_unstable();
    h
}

type Random<F> = MisoController<F, 3, 2, 4, 5, 6>;

/// Random non-uniform bank sets: three actuators, a shared bank and own banks, random
/// injection points, banks on one grid (mergeable) or on different grids, some leaky or
/// clamped channels.
fn random_controller<F: Sample>(rng: &mut Rng) -> Random<F> {
    let period = [200, 120, 1000][rng.below(3) as usize];
    let (first, gap) = [(1, 2), (2, 2), (1, 1), (3, 3), (5, 2)][rng.below(5) as usize];
    let same_grid = rng.below(3) != 0;
    let grid = |rng: &mut Rng| {
        if same_grid {
            (first, gap)
        } else {
            [(1, 2), (2, 2), (1, 1), (3, 3), (5, 2)][rng.below(5) as usize]
        }
    };
    let injection = |rng: &mut Rng| {
        if rng.below(2) == 0 {
            Injection::ControllerInput
        } else {
            Injection::BeforeNotch
        }
    };
    let n_act = 1 + rng.below(3) as usize;
    let chains: Vec<ActuatorChain<F, 2, 4, 5>> = (0..n_act)
        .map(|i| {
            let mut ch = chain::<F, 5>(i, 300.0 + 100.0 * i as f64);
            if rng.below(4) != 0 {
                let (f, g) = grid(rng);
                let h = harmonics(rng, period, f, g, 5);
                let leaky: &[usize] = if rng.below(4) == 0 { &[0] } else { &[] };
                let clamped: &[usize] = if rng.below(4) == 0 { &[1] } else { &[] };
                ch = ch.with_bank(bank(&h, period, 1e-3, leaky, clamped), injection(rng));
            }
            ch
        })
        .collect();
    let shared = if rng.below(3) != 0 {
        let (f, g) = grid(rng);
        bank(&harmonics(rng, period, f, g, 6), period, 1e-3, &[], &[])
    } else {
        AfcBank::empty()
    };
    MisoController::new(&chains, shared, injection(rng)).unwrap()
}

/// Ticks of each paper-layout run (the random layouts run 2000).
const TICKS: usize = 6000;

fn digests<F: Sample>() -> Vec<u64> {
    let mut cov = Coverage::default();
    let mut v = std::vec![
        run(&table5::<F>(), TICKS, 1, false, &mut cov),
        run(&table5::<F>(), TICKS, 2, true, &mut cov),
        run(&table6::<F>(&[]), TICKS, 3, false, &mut cov),
        run(&table6::<F>(&[]), TICKS, 4, true, &mut cov),
        run(&table6::<F>(&[1]), TICKS, 5, true, &mut cov),
    ];
    let mut rng = Rng(0x5eed_0000_0000_0013);
    for i in 0..24 {
        let ctl = random_controller::<F>(&mut rng);
        v.push(run(&ctl, 2000, 100 + i, i % 2 == 1, &mut cov));
    }
    std::eprintln!(
        "non-finite samples {}, clipped ticks {}, recoveries {}",
        cov.non_finite,
        cov.clipped,
        cov.recovered
    );
    assert!(cov.non_finite > 100 && cov.clipped > 100 && cov.recovered > 10);
    v
}

const RECORDED_F32: [u64; 29] = [
    0xbb7a6907656c9191,
    0x45ff27c4c2e79142,
    0x4fb0066eec63f904,
    0x3f11288c3cc069b1,
    0xe06a705eac3c6feb,
    0x21ec5340ae0a7cc0,
    0x97f7117900d60581,
    0x5f464bd0a3ac4877,
    0x7b84696694fa35e4,
    0x2d198fbcd3805978,
    0x4c53d3561778f0a3,
    0xb136240448a92c73,
    0x4f4b37a92830fa69,
    0xc54fdb1912555c69,
    0x4f517ac8c3ce3988,
    0x1e905db78e7bb15f,
    0xec716e5383eddfb,
    0x7db085ec549dcb85,
    0x1f74558af576ee47,
    0x79c6ed5ef836ca23,
    0xce9e26a8ba6f2f86,
    0xeda0ef54d2d15b49,
    0xf7ffae83c3d76ccf,
    0xd3508347e3df0c6c,
    0xe9e861fb9b4cb66c,
    0xdabb144e5785e293,
    0x9dc0e19d0369c002,
    0x2b82872b48aeb155,
    0xa2549f66433391da,
];
const RECORDED_F64: [u64; 29] = [
    0xc11a16be40f11131,
    0x20551ae497b24dc9,
    0x3d4790121ef02f44,
    0xcacac2d9c030f203,
    0x460d2e8a697aee12,
    0x40c920156fdb567a,
    0xbb04af7d4840da12,
    0xa1e8d03464745a59,
    0xd3afa7c18d50929a,
    0xf220660f1c7e167b,
    0xf89dd7b7c9e0b718,
    0x7c40e0346e425071,
    0x59730b90e6a22367,
    0x52f89922c6710250,
    0xe53b2799a4efc9ab,
    0x7e756609e42c24bc,
    0xdca82f6fada57831,
    0xc9ac3748d98f7921,
    0x3cb8b727eda95676,
    0xf6701449065381cd,
    0xe0c1547ac91df6ce,
    0x2680575f23f96321,
    0x1b2a7a1476850c59,
    0x71e2c8c37d647c5f,
    0x368e2bcc6de1c187,
    0x77defae48904887b,
    0x4094eb3457e392b4,
    0xdfa235f6da822122,
    0x97fe53d50fc491cc,
];

#[test]
fn f32_outputs_are_the_recorded_bits() {
    let got = digests::<f32>();
    std::eprintln!("f32 {got:#x?}");
    assert_eq!(got, RECORDED_F32);
}

#[test]
fn f64_outputs_are_the_recorded_bits() {
    let got = digests::<f64>();
    std::eprintln!("f64 {got:#x?}");
    assert_eq!(got, RECORDED_F64);
}

/// `(bank, start, len, extra)` of each run of a controller's walk (`None`: no walk).
fn runs<F: Sample, const A: usize, const B: usize, const S: usize>(
    ctl: &MisoController<F, A, 2, 4, B, S>,
) -> Option<Vec<(u16, u16, u16, u16)>> {
    ctl.walk.map(|w| {
        w.segments()
            .iter()
            .map(|s| (s.bank, s.start, s.len, s.extra))
            .collect()
    })
}

/// The digests above pin the walk's bits only if the walk runs: it is planned for Table 6
/// (three runs: lower 1…9, upper 11…19, lower 21, no extra rotations), with extra rotations
/// where the banks interleave with gaps, and not for Table 5 (one shared bank), a leaky
/// channel or banks on different grids.
#[test]
fn the_walk_is_planned_where_the_banks_share_a_grid() {
    let t6 = table6::<f32>(&[]);
    assert_eq!(
        runs(&t6),
        Some(std::vec![(0, 0, 5, 0), (1, 0, 5, 0), (0, 5, 1, 0)])
    );
    assert_eq!(runs(&table5::<f32>()), None);
    assert_eq!(runs(&table6::<f32>(&[1])), None);
    let pair = |a: &[u32], b: &[u32]| {
        MisoController::<f64, 2, 2, 4, 3, 0>::new(
            &[
                chain(0, 400.0).with_bank(bank(a, 200, 1e-3, &[], &[]), Injection::BeforeNotch),
                chain(1, 250.0).with_bank(bank(b, 200, 1e-3, &[], &[]), Injection::BeforeNotch),
            ],
            AfcBank::empty(),
            Injection::ControllerInput,
        )
        .unwrap()
    };
    let interleaved = pair(&[1, 3, 9], &[5, 13, 15]);
    let expected = std::vec![(0, 0, 2, 0), (1, 0, 1, 0), (0, 2, 1, 1), (1, 1, 2, 1)];
    assert_eq!(runs(&interleaved), Some(expected));
    assert_eq!(runs(&pair(&[1, 3, 5], &[2, 4, 6])), None); // gap 2 from 1 and from 2
    assert_eq!(runs(&pair(&[1, 3, 5], &[3, 7, 9])), None); // harmonic 3 in both
}

/// Two or three chains whose banks share one grid and split runs of its harmonics between
/// them (each bank 2–5 channels, its first run early enough to share the grid's base phasor,
/// a run of two consecutive grid harmonics in each so that its gap is the grid's; some chains
/// clip): what the walk is planned for.
fn walkable<F: Sample>(rng: &mut Rng) -> MisoController<F, 3, 2, 4, 5, 0> {
    let period = [200, 120, 1000][rng.below(3) as usize];
    let (first, gap) = [(1, 2), (2, 2), (1, 1), (3, 3), (5, 2)][rng.below(5) as usize];
    let n_act = 2 + rng.below(2) as usize;
    let mut owned: Vec<Vec<u32>> = std::vec![Vec::new(); n_act];
    let mut h = first;
    let mut turn = 0;
    while 2 * (h + 3 * gap) < period && owned.iter().any(|v| v.len() < 4) {
        // every bank's first run in turn, then runs to random banks, sometimes a gap
        let k = if turn < n_act {
            turn
        } else {
            rng.below(n_act as u64) as usize
        };
        turn += 1;
        if let Some(v) = owned.get_mut(k).filter(|v| v.len() < 4) {
            for _ in 0..2 {
                v.push(h);
                h += gap;
            }
        }
        h += gap * rng.below(2) as u32;
    }
    let chains: Vec<ActuatorChain<F, 2, 4, 5>> = owned
        .iter()
        .enumerate()
        .map(|(i, hs)| {
            chain::<F, 5>(i, 200.0 + 150.0 * i as f64)
                .with_bank(bank(hs, period, 1e-3, &[], &[]), Injection::BeforeNotch)
        })
        .collect();
    MisoController::new(&chains, AfcBank::empty(), Injection::ControllerInput).unwrap()
}

/// The walk against bank by bank on random walkable layouts, `f32` and `f64`: the same
/// controller with its walk removed gives the same bits for every output of every tick and
/// for the learned state, through NaN/±inf errors, clipping, overflows and the bank
/// disturbances of [`disturb_state`] (switches, disabled channels, phase resets).
#[test]
fn the_walk_gives_the_bits_of_bank_by_bank() {
    fn check<F: Sample>() -> usize {
        let mut rng = Rng(0x3a1c_0000_0000_0042);
        let mut walked = 0;
        for i in 0..40 {
            let ctl = walkable::<F>(&mut rng);
            if ctl.walk.is_none() {
                continue;
            }
            walked += 1;
            let by_bank = MisoController { walk: None, ..ctl };
            let mut cov = Coverage::default();
            let seed = 500 + i;
            let (a, b) = (
                run(&ctl, 3000, seed, true, &mut cov),
                run(&by_bank, 3000, seed, true, &mut cov),
            );
            let plan = ctl.walk.map(|w| w.segments().to_vec());
            assert_eq!(a, b, "layout {i}: runs {plan:?}");
        }
        walked
    }
    let (w32, w64) = (check::<f32>(), check::<f64>());
    assert!(
        w32 >= 25 && w64 >= 25,
        "walks planned: {w32} f32, {w64} f64 of 40"
    );
}

/// A state handed from a two-chain controller to a three-chain one of the same type: the
/// third bank's phase was never advanced, so the walk must look again (its cached finding
/// covered two chains) and run bank by bank; the same bits as without the walk.
#[test]
fn a_state_handed_to_a_controller_with_more_chains_is_looked_at_again() {
    let mk = |n: usize| {
        let hs: [&[u32]; 3] = [&[1, 3, 9], &[5, 7], &[11, 13]];
        let chains: Vec<ActuatorChain<f32, 2, 4, 5>> = (0..n)
            .map(|i| {
                chain::<f32, 5>(i, 300.0)
                    .with_bank(bank(hs[i], 200, 1e-3, &[], &[]), Injection::BeforeNotch)
            })
            .collect();
        MisoController::<f32, 3, 2, 4, 5, 0>::new(
            &chains,
            AfcBank::empty(),
            Injection::ControllerInput,
        )
        .unwrap()
    };
    let (two, three) = (mk(2), mk(3));
    assert!(two.walk.is_some() && three.walk.is_some());
    let outputs = |walk: bool| {
        let (a, b) = if walk {
            (two, three)
        } else {
            (
                MisoController { walk: None, ..two },
                MisoController {
                    walk: None,
                    ..three
                },
            )
        };
        let mut rng = Rng(7);
        let mut st = a.new_state();
        let mut d = Digest::new();
        for k in 0..600 {
            let ctl = if k < 300 { &a } else { &b };
            let out = ctl.process(&mut st, error(k, &mut rng));
            out.commands.iter().for_each(|&u| d.float(u));
        }
        // (from rest a channel is time-invariant: its outputs do not show its phase, its
        // learned p, q do)
        for i in 0..3 {
            for j in 0..3 {
                if let Some((p, q)) = st.chain(i).unwrap().bank().coefficients(j) {
                    d.float(p);
                    d.float(q);
                }
            }
        }
        d.0
    };
    assert_eq!(outputs(true), outputs(false));
}
