//! Tests of the DISO controller (item 4) and of the AFC phase design (item 3) against the
//! AFC-DISO paper. The printed constants of eqs. (4), (6) (eq. (6) read with `−0.33 z^-3`),
//! Tables 1–2 (plants, evaluated as the continuous modal sums at `s = jω`), Tables 3a/4a
//! (notches, matched-z with DC gain 1) and Tables 5–6 (AFC phases) come from the shared fixture
//! [`crate::testing::afc_diso_paper`], the mirror of `diso_plant::presets::afc_diso`.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

extern crate std;

use super::*;
use crate::afc::design::{
    converges, phase_mismatch, rephase, theta_eq15, theta_eq20, theta_for_path, wrap_pi, Feedback,
};
use crate::afc::AfcChannel;
use crate::biquad::{Biquad, Df2tState};
use crate::frequency::{FnResponse, Series};
use std::string::ToString;
use std::vec::Vec;
use std::{eprintln, format};

use crate::testing::afc_diso_paper::{
    C_MLP_DEN, C_MLP_NUM, C_MUP_DEN, C_MUP_NUM, LAMBDA_TABLE5, LAMBDA_TABLE6_LOWER,
    LAMBDA_TABLE6_UPPER, LOWER_NOTCHES_TABLE3A as N_LP, LOWER_NOTCHES_TABLE3B as N_LP_PRINTED,
    LOWER_PIEZO_TABLE1 as P_LP, TABLE5, TABLE6_LOWER as TABLE6_LP, TABLE6_UPPER as TABLE6_UP, TS,
    UPPER_NOTCHES_TABLE4A as N_UP, UPPER_PIEZO_TABLE2 as P_UP,
};

const TAU: f64 = core::f64::consts::TAU;
const PERIOD: u32 = 200; // 10 Hz at 2 kHz

/// Continuous modal sum `Σ α/(s² + 2ζωs + ω²)` at `s = jω`, `ω = ωT/T` (signed), times the ZOH
/// half-sample delay `e^{−jωT/2}` if `zoh_delay`.
fn modal(
    table: &'static [(f64, f64, f64)],
    zoh_delay: bool,
) -> impl Fn(f64) -> Complex<f64> + Copy {
    move |wt: f64| {
        let s = Complex::new(0.0, wt / TS);
        let p: Complex<f64> = table
            .iter()
            .map(|&(f, a, z)| {
                let w = TAU * f;
                a / (s * s + 2.0 * z * w * s + w * w)
            })
            .sum();
        if zoh_delay {
            p * Complex::from_polar(1.0, -wt / 2.0)
        } else {
            p
        }
    }
}

/// Matched-z notch with DC gain 1 (Tables 3b/4b from 3a/4a).
fn matched_notch(f: f64, zn: f64, zd: f64) -> Biquad<f64> {
    let quad = |z: f64| {
        let w = TAU * f;
        let r = (-z * w * TS).exp();
        [1.0, -2.0 * r * (w * TS * (1.0 - z * z).sqrt()).cos(), r * r]
    };
    let (n, d) = (quad(zn), quad(zd));
    let k = d.iter().sum::<f64>() / n.iter().sum::<f64>();
    Biquad::new([k * n[0], k * n[1], k * n[2]], d).unwrap()
}

fn notches(t: &[(f64, f64, f64); 4]) -> SosCascade<f64, 4> {
    SosCascade::new(1.0, t.map(|(f, zn, zd)| matched_notch(f, zn, zd))).unwrap()
}

fn chain_lp() -> ActuatorChain<f64> {
    ActuatorChain::unlimited(Iir::new(&C_MLP_NUM, &C_MLP_DEN).unwrap(), notches(&N_LP))
}

fn chain_up() -> ActuatorChain<f64> {
    ActuatorChain::unlimited(Iir::new(&C_MUP_NUM, &C_MUP_DEN).unwrap(), notches(&N_UP))
}

fn bank<const N: usize>(t: &[(u32, f64); N], lambda: f64) -> AfcBank<f64, N> {
    AfcBank::new(
        t.map(|(h, th)| AfcChannel::from_period(h, PERIOD, lambda, th.to_radians()).unwrap()),
    )
}

type Paper = DisoController<f64, 11, 6, 5>;

fn paper(arrangement: AfcArrangement) -> Paper {
    let banks = DisoBanks {
        shared: bank(&TABLE5, LAMBDA_TABLE5),
        lower: bank(&TABLE6_LP, LAMBDA_TABLE6_LOWER),
        upper: bank(&TABLE6_UP, LAMBDA_TABLE6_UPPER),
    };
    DisoController::new(chain_lp(), chain_up(), banks, arrangement).unwrap()
}

fn wt(h: u32) -> f64 {
    TAU * f64::from(h) / f64::from(PERIOD)
}

fn rms_deg(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let d: Vec<f64> = pairs
        .map(|(a, b)| wrap_pi((a - b).to_radians()).to_degrees())
        .collect();
    (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
}

/// A deterministic, zero-mean test sequence (LCG, uniform in [−1, 1)).
fn noise(n: usize) -> Vec<f64> {
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

// ---------------------------------------------------------------- fixture sanity

#[test]
fn table3b_lower_notches_from_matched_z_match_printed_coefficients() {
    for ((f, zn, zd), p) in N_LP.iter().zip(N_LP_PRINTED.iter()) {
        let bq = matched_notch(*f, *zn, *zd);
        let (b, a) = (bq.b(), bq.a());
        let ours = [b[0], b[1], b[2], a[1], a[2]];
        for (o, q) in ours.iter().zip(p.iter()) {
            assert!((o - q).abs() < 6e-3, "{f} Hz: ours {ours:?} printed {p:?}");
        }
    }
}

// ---------------------------------------------------------------- item 3: θ design

fn l_tp(zoh: bool) -> impl FrequencyResponse<f64> + Copy {
    let (p_lp, p_up) = (FnResponse(modal(&P_LP, zoh)), FnResponse(modal(&P_UP, zoh)));
    let (c_lp, c_up) = (chain_lp(), chain_up());
    crate::frequency::Parallel(Series(p_lp, c_lp), Series(p_up, c_up))
}

#[test]
fn table5_theta_from_eq15_within_5deg_rms_without_zoh_delay() {
    let mut report = [0.0; 2];
    for (k, zoh) in [false, true].into_iter().enumerate() {
        let l = l_tp(zoh);
        let rows: Vec<(f64, f64)> = TABLE5
            .iter()
            .map(|&(h, th)| (theta_eq15(&l, wt(h)).to_degrees(), th))
            .collect();
        report[k] = rms_deg(rows.iter().copied());
        eprintln!(
            "Table 5, zoh_delay = {zoh}: (ours, paper) = {rows:.2?}, rms = {:.2} deg",
            report[k]
        );
    }
    assert!(report[0] < 5.0, "no-ZOH rms {} deg", report[0]);
    // the ZOH half-sample delay makes it clearly worse (papers README: ~14 deg)
    assert!(report[1] > report[0]);
}

#[test]
fn eq15_equals_optimal_theta_of_the_previous_schemes_path() {
    let ctl = paper(AfcArrangement::Previous);
    let (p_lp, p_up) = (
        FnResponse(modal(&P_LP, false)),
        FnResponse(modal(&P_UP, false)),
    );
    let g = ctl.afc_path(BankId::Shared, p_lp, p_up);
    let l = l_tp(false);
    for &(h, _) in &TABLE5 {
        let a = theta_eq15(&l, wt(h));
        let b = theta_for_path(&g, wt(h));
        assert!(wrap_pi(a - b).abs() < 1e-9, "{h}: {a} vs {b}");
    }
    let thetas = ctl.optimal_thetas_shared(p_lp, p_up);
    for (t, &(h, _)) in thetas.iter().zip(TABLE5.iter()) {
        assert!(wrap_pi(t - theta_eq15(&l, wt(h))).abs() < 1e-9);
    }
}

/// The candidate formulas for Table 6, each as θ(h) in degrees, lower and upper.
fn table6_candidates(zoh: bool) -> Vec<(&'static str, [f64; 6], [f64; 5])> {
    let (p_lp, p_up) = (FnResponse(modal(&P_LP, zoh)), FnResponse(modal(&P_UP, zoh)));
    let (c_lp, c_up) = (chain_lp(), chain_up());
    let l_lp = Series(p_lp, c_lp);
    let l_up = Series(p_up, c_up);
    let l = l_tp(zoh);
    let pn_lp = Series(p_lp, *c_lp.notch());
    let pn_up = Series(p_up, *c_up.notch());
    let lo = |f: &dyn Fn(f64) -> f64| TABLE6_LP.map(|(h, _)| f(wt(h)).to_degrees());
    let hi = |f: &dyn Fn(f64) -> f64| TABLE6_UP.map(|(h, _)| f(wt(h)).to_degrees());
    std::vec![
        (
            "eq.(20)/(21) as printed: -arg[P/(1+L_x)](e^-jwT)",
            lo(&|w| theta_eq20(&p_lp, &l_lp, w)),
            hi(&|w| theta_eq20(&p_up, &l_up, w)),
        ),
        (
            "eq.(20)/(21) with L_tp: arg[P/(1+L_tp)]",
            lo(&|w| theta_eq20(&p_lp, &l, w)),
            hi(&|w| theta_eq20(&p_up, &l, w)),
        ),
        (
            "optimal, before notch: arg[P N/(1+L_tp)]",
            lo(&|w| theta_for_path(
                &Feedback {
                    forward: pn_lp,
                    loop_gain: l
                },
                w
            )),
            hi(&|w| theta_for_path(
                &Feedback {
                    forward: pn_up,
                    loop_gain: l
                },
                w
            )),
        ),
        (
            "optimal, controller input: arg[L_x/(1+L_tp)]",
            lo(&|w| theta_for_path(
                &Feedback {
                    forward: l_lp,
                    loop_gain: l
                },
                w
            )),
            hi(&|w| theta_for_path(
                &Feedback {
                    forward: l_up,
                    loop_gain: l
                },
                w
            )),
        ),
        (
            "isolated loop, before notch: arg[P N/(1+L_x)]",
            lo(&|w| theta_for_path(
                &Feedback {
                    forward: pn_lp,
                    loop_gain: l_lp
                },
                w
            )),
            hi(&|w| theta_for_path(
                &Feedback {
                    forward: pn_up,
                    loop_gain: l_up
                },
                w
            )),
        ),
        (
            "isolated loop, controller input: arg[L_x/(1+L_x)]",
            lo(&|w| theta_for_path(
                &Feedback {
                    forward: l_lp,
                    loop_gain: l_lp
                },
                w
            )),
            hi(&|w| theta_for_path(
                &Feedback {
                    forward: l_up,
                    loop_gain: l_up
                },
                w
            )),
        ),
    ]
}

/// Table 6 against six readings of eqs. (20)/(21) (rms over its 11 channels, printed with
/// `--nocapture`). As printed (`P_d` without the notch) it is far off (≈ 91° rms without the
/// ZOH delay, ≈ 80° with); with the notch in the numerator, `∠[P_x N_x/(1 + L_x)]`, it is
/// ≈ 11° rms (no ZOH delay) — Table 6 was designed for an injection **before the notch**,
/// with the actuator's own loop `L_x` in the denominator (the exact before-notch path with
/// `L_tp` gives ≈ 13°). The controller-input paths are ≈ 61° off.
#[test]
fn table6_is_matched_by_eq20_with_the_notch_in_the_numerator_not_as_printed() {
    let mut rms_of = std::collections::BTreeMap::new();
    for zoh in [false, true] {
        for (name, lo, hi) in table6_candidates(zoh) {
            let pairs = lo
                .iter()
                .zip(TABLE6_LP.iter())
                .chain(hi.iter().zip(TABLE6_UP.iter()))
                .map(|(a, &(_, b))| (*a, b));
            let rms = rms_deg(pairs);
            eprintln!("Table 6, zoh_delay = {zoh}, {name}: lower {lo:.1?} upper {hi:.1?} rms {rms:.1} deg");
            rms_of.insert((zoh, name.split(':').next().unwrap_or(name)), rms);
        }
    }
    let r = |zoh: bool, k: &str| rms_of[&(zoh, k)];
    assert!(r(false, "eq.(20)/(21) as printed") > 60.0);
    assert!(r(false, "isolated loop, before notch") < 12.0);
    assert!(r(false, "optimal, before notch") < 15.0);
    assert!(r(false, "optimal, controller input") > 45.0);
    assert!(r(true, "isolated loop, before notch") > r(false, "isolated loop, before notch"));
}

/// Phase mismatch `θ_Table6 − ∠G` (deg) per channel for an injection point.
fn table6_mismatch(injection: Injection, zoh: bool) -> ([f64; 6], [f64; 5]) {
    let ctl = paper(AfcArrangement::Proposed(injection));
    let (p_lp, p_up) = (FnResponse(modal(&P_LP, zoh)), FnResponse(modal(&P_UP, zoh)));
    let gl = ctl.afc_path(BankId::Lower, p_lp, p_up);
    let gu = ctl.afc_path(BankId::Upper, p_lp, p_up);
    (
        TABLE6_LP.map(|(h, th)| phase_mismatch(&gl, wt(h), th.to_radians()).to_degrees()),
        TABLE6_UP.map(|(h, th)| phase_mismatch(&gu, wt(h), th.to_radians()).to_degrees()),
    )
}

/// The small-λ criterion `|θ − ∠G| < 90°` per channel. With Table 6's phases, before-notch
/// injection passes on every channel (both plant models); controller-input injection fails at
/// 30 and 50 Hz in both models. At 210 Hz it fails only with the ZOH half-sample delay
/// (mismatch 78.5° without, beyond 90° with): the papers README's "unstable at 30, 50 and
/// 210 Hz" is the ZOH plant.
#[test]
fn table6_phases_diverge_at_30_50hz_with_controller_input_injection_and_converge_before_notch() {
    for zoh in [false, true] {
        let (ci_lo, ci_hi) = table6_mismatch(Injection::ControllerInput, zoh);
        let (bn_lo, bn_hi) = table6_mismatch(Injection::BeforeNotch, zoh);
        eprintln!(
            "zoh_delay = {zoh}: mismatch controller input lower {ci_lo:.1?} upper {ci_hi:.1?}"
        );
        eprintln!(
            "zoh_delay = {zoh}: mismatch before notch      lower {bn_lo:.1?} upper {bn_hi:.1?}"
        );
        // before notch: every channel within ±90° (converges)
        assert!(bn_lo.iter().chain(bn_hi.iter()).all(|m| m.abs() < 90.0));
        // controller input: 30, 50 Hz (lower bank indices 1, 2) beyond ±90°; 210 Hz (index 5)
        // too with the ZOH delay
        let bad: Vec<usize> = (0..6).filter(|&i| ci_lo[i].abs() >= 90.0).collect();
        let want: &[usize] = if zoh { &[1, 2, 5] } else { &[1, 2] };
        assert_eq!(bad, want, "zoh {zoh}: {ci_lo:?}");
        assert!(ci_hi.iter().all(|m| m.abs() < 90.0));
    }
}

#[test]
fn theta_for_path_converges_and_its_negative_diverges_in_a_delay_loop() {
    // e = d − G u, G = 0.8 z^-3, d = sin at ωT = 2π·20/200 (∠G = −108°).
    let g = FnResponse(|w: f64| Complex::from_polar(0.8, -3.0 * w));
    let h = 20;
    let w0 = wt(h);
    let run = |theta: f64| {
        let ch = AfcChannel::from_period(h, PERIOD, 0.01, theta).unwrap();
        let mut st = crate::afc::AfcChannelState::new();
        let mut u_hist = [0.0_f64; 3];
        let mut last_max: f64 = 0.0;
        for k in 0..40_000usize {
            let d = (w0 * k as f64).sin();
            let e = d - 0.8 * u_hist[2];
            let u = ch.tick(&mut st, e);
            u_hist = [u, u_hist[0], u_hist[1]];
            if k >= 40_000 - 200 {
                last_max = last_max.max(e.abs());
            }
        }
        last_max
    };
    let th = theta_for_path(&g, w0);
    assert!((th.to_degrees() + 108.0).abs() < 1e-9);
    assert!(converges(&g, w0, th) && !converges(&g, w0, -th));
    assert!(run(th) < 1e-6, "optimal θ: {}", run(th));
    assert!(run(-th) > 1.0, "sign-flipped θ must diverge: {}", run(-th));
    assert!(run(th + core::f64::consts::PI) > 1.0);
}

#[test]
fn rephase_applies_designed_thetas_and_keeps_the_rest() {
    let b = bank(&TABLE5, LAMBDA_TABLE5)
        .with_leakage(1e-6)
        .unwrap()
        .with_max_amplitude(3.0)
        .unwrap();
    let ctl = paper(AfcArrangement::Previous);
    let th = ctl.optimal_thetas_shared(
        FnResponse(modal(&P_LP, false)),
        FnResponse(modal(&P_UP, false)),
    );
    let b2 = rephase(&b, &th).unwrap();
    for ((c, c2), t) in b.channels().iter().zip(b2.channels()).zip(th.iter()) {
        assert_eq!(c2.theta(), *t);
        assert_eq!(
            (c2.omega_t(), c2.lambda(), c2.leakage(), c2.max_amplitude()),
            (c.omega_t(), c.lambda(), c.leakage(), c.max_amplitude())
        );
    }
}

// ---------------------------------------------------------------- item 4: controller = LTI composition

/// Runs the bank's eq. (14) biquads summed (the LTI `ΣF_ai`).
struct LtiBank<const N: usize> {
    f: [Biquad<f64>; N],
    s: [Df2tState<f64>; N],
}

impl<const N: usize> LtiBank<N> {
    fn new(b: &AfcBank<f64, N>) -> Self {
        Self {
            f: b.lti_equivalents(),
            s: [Df2tState::default(); N],
        }
    }
    fn process(&mut self, e: f64) -> f64 {
        self.f
            .iter()
            .zip(self.s.iter_mut())
            .map(|(f, s)| f.process(s, e))
            .sum()
    }
}

struct LtiChain {
    c: (Iir<f64, 4>, IirState<f64, 4>),
    n: (SosCascade<f64, 4>, SosState<f64, 4>),
}

impl LtiChain {
    fn new(ch: &ActuatorChain<f64>) -> Self {
        Self {
            c: (*ch.controller(), IirState::default()),
            n: (*ch.notch(), SosState::default()),
        }
    }
    /// `N(C_m(x) + add)`
    fn run(&mut self, x: f64, add: f64) -> f64 {
        let c = self.c.0.process(&mut self.c.1, x);
        self.n.0.process(&mut self.n.1, c + add)
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn check_lti_composition(arrangement: AfcArrangement) {
    let ctl = paper(arrangement);
    let mut st = ctl.new_state();
    let (mut lp, mut up) = (LtiChain::new(ctl.lower()), LtiChain::new(ctl.upper()));
    let mut fs = LtiBank::new(&ctl.banks().shared);
    let mut fl = LtiBank::new(&ctl.banks().lower);
    let mut fu = LtiBank::new(&ctl.banks().upper);
    for (k, e) in noise(4000).into_iter().enumerate() {
        let out = ctl.tick(&mut st, e);
        let (u_lp, u_up) = match arrangement {
            AfcArrangement::None => (lp.run(e, 0.0), up.run(e, 0.0)),
            AfcArrangement::Previous => {
                let v = e + fs.process(e); // (1 + ΣF_ai) e
                (lp.run(v, 0.0), up.run(v, 0.0))
            }
            AfcArrangement::Proposed(Injection::ControllerInput) => {
                let (vl, vu) = (e + fl.process(e), e + fu.process(e));
                (lp.run(vl, 0.0), up.run(vu, 0.0))
            }
            AfcArrangement::Proposed(Injection::BeforeNotch) => {
                let (al, au) = (fl.process(e), fu.process(e));
                (lp.run(e, al), up.run(e, au))
            }
        };
        assert!(
            close(out.u_lp, u_lp) && close(out.u_up, u_up),
            "{arrangement:?} k = {k}: {} vs {u_lp}, {} vs {u_up}",
            out.u_lp,
            out.u_up
        );
        assert!(!out.saturated_lp && !out.saturated_up && out.error_was_finite);
    }
}

#[test]
fn without_afc_tick_equals_cmlp_then_notch_cascade_sample_by_sample() {
    check_lti_composition(AfcArrangement::None);
}

#[test]
fn previous_scheme_tick_equals_one_plus_sum_fai_composition_of_eq14() {
    check_lti_composition(AfcArrangement::Previous);
}

#[test]
fn proposed_controller_input_tick_equals_one_plus_sum_fali_composition() {
    check_lti_composition(AfcArrangement::Proposed(Injection::ControllerInput));
}

#[test]
fn proposed_before_notch_tick_equals_cm_plus_sum_fali_composition() {
    check_lti_composition(AfcArrangement::Proposed(Injection::BeforeNotch));
}

#[test]
fn open_loop_formulas_match_the_composition_per_arrangement() {
    let (p_lp, p_up) = (
        FnResponse(modal(&P_LP, true)),
        FnResponse(modal(&P_UP, true)),
    );
    let w = TAU * 37.0 * TS; // away from every AFC frequency
    let one = Complex::new(1.0, 0.0);
    let c = paper(AfcArrangement::None);
    let (pl, pu) = (p_lp.freq_response(w), p_up.freq_response(w));
    let (cl, nl) = (
        c.lower().controller().freq_response(w),
        c.lower().notch().freq_response(w),
    );
    let (cu, nu) = (
        c.upper().controller().freq_response(w),
        c.upper().notch().freq_response(w),
    );
    let fs = c.banks().shared.freq_response(w);
    let (fl, fu) = (
        c.banks().lower.freq_response(w),
        c.banks().upper.freq_response(w),
    );
    let ltp = pl * cl * nl + pu * cu * nu;
    let cases = [
        (AfcArrangement::None, ltp),
        (AfcArrangement::Previous, (one + fs) * ltp),
        (
            AfcArrangement::Proposed(Injection::ControllerInput),
            (one + fl) * pl * nl * cl + (one + fu) * pu * nu * cu,
        ),
        (
            AfcArrangement::Proposed(Injection::BeforeNotch),
            pl * nl * (cl + fl) + pu * nu * (cu + fu),
        ),
    ];
    for (a, want) in cases {
        let got = c.open_loop_with(a, p_lp, p_up).freq_response(w);
        assert!((got - want).norm() <= 1e-12 * want.norm(), "{a:?}");
    }
    // the chain's response is C_m·N
    assert!((c.lower().freq_response(w) - cl * nl).norm() < 1e-12);
    // the open loop of the running arrangement
    let p = paper(AfcArrangement::Previous);
    assert!(
        (p.open_loop(p_lp, p_up).freq_response(w) - cases[1].1).norm() <= 1e-12 * cases[1].1.norm()
    );
}

// ---------------------------------------------------------------- saturation and anti-windup

fn limited(limit_lp: f64, limit_up: f64, arrangement: AfcArrangement) -> Paper {
    let c = paper(arrangement);
    let lp = c
        .lower()
        .with_limit(Some(Saturation::new(-limit_lp, limit_lp).unwrap()));
    let up = c
        .upper()
        .with_limit(Some(Saturation::new(-limit_up, limit_up).unwrap()));
    DisoController::new(lp, up, *c.banks(), arrangement).unwrap()
}

fn pq<const N: usize>(s: &AfcBankState<f64, N>) -> Vec<(f64, f64)> {
    s.channels().iter().map(|c| (c.p(), c.q())).collect()
}

#[test]
fn saturated_command_is_clipped_and_flagged() {
    let c = limited(0.5, 1e9, AfcArrangement::None);
    let mut st = c.new_state();
    let out = c.tick(&mut st, 10.0); // C_mlp b0 = 1.86·N_lp(b0…) ≫ 0.5
    assert!(out.saturated_lp && !out.saturated_up);
    assert_eq!(out.u_lp, 0.5);
    assert!(st.saturated_lp() && !st.saturated_up());
    let out = c.tick(&mut st, 0.0);
    assert!(out.u_lp.abs() <= 0.5);
}

#[test]
fn previous_scheme_freezes_the_shared_bank_after_either_actuator_saturates() {
    for (ll, lu) in [(0.5, 1e9), (1e9, 0.5)] {
        let c = limited(ll, lu, AfcArrangement::Previous);
        let mut st = c.new_state();
        let out = c.tick(&mut st, 10.0);
        assert!(out.saturated_lp || out.saturated_up);
        let before = pq(st.shared_bank());
        let out2 = c.tick(&mut st, 3.0);
        assert_eq!(
            pq(st.shared_bank()),
            before,
            "frozen the tick after saturation"
        );
        assert!(out2.afc_lp != 0.0, "frozen bank keeps outputting");
        assert!(st.shared_bank().is_learning(), "user switch untouched");
    }
    // no saturation: learns
    let c = limited(1e9, 1e9, AfcArrangement::Previous);
    let mut st = c.new_state();
    c.tick(&mut st, 10.0);
    let before = pq(st.shared_bank());
    c.tick(&mut st, 3.0);
    assert_ne!(pq(st.shared_bank()), before);
}

#[test]
fn proposed_scheme_freezes_only_the_bank_of_the_saturated_actuator() {
    for injection in [Injection::BeforeNotch, Injection::ControllerInput] {
        let c = limited(0.5, 1e9, AfcArrangement::Proposed(injection));
        let mut st = c.new_state();
        let out = c.tick(&mut st, 10.0);
        assert!(out.saturated_lp && !out.saturated_up);
        let (bl, bu) = (pq(st.lower_bank()), pq(st.upper_bank()));
        c.tick(&mut st, 3.0);
        assert_eq!(pq(st.lower_bank()), bl, "{injection:?}: lower frozen");
        assert_ne!(pq(st.upper_bank()), bu, "{injection:?}: upper learns");
    }
}

#[test]
fn user_learning_switch_is_kept_and_combined_with_the_freeze() {
    let c = paper(AfcArrangement::Previous);
    let mut st = c.new_state();
    st.shared_bank_mut().set_learning(false);
    c.tick(&mut st, 1.0);
    assert!(!st.shared_bank().is_learning());
    assert!(pq(st.shared_bank())
        .iter()
        .all(|&(p, q)| p == 0.0 && q == 0.0));
}

// ---------------------------------------------------------------- non-finite policy

#[test]
fn non_finite_error_is_treated_as_zero_and_flagged() {
    for a in [
        AfcArrangement::None,
        AfcArrangement::Previous,
        AfcArrangement::Proposed(Injection::BeforeNotch),
        AfcArrangement::Proposed(Injection::ControllerInput),
    ] {
        let c = paper(a);
        let (mut s1, mut s2) = (c.new_state(), c.new_state());
        let e = noise(300);
        for (k, &x) in e.iter().enumerate() {
            let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
            let (o1, o2) = if k % 7 == 3 {
                (c.tick(&mut s1, bad), c.tick(&mut s2, 0.0))
            } else {
                (c.tick(&mut s1, x), c.tick(&mut s2, x))
            };
            assert_eq!(o1.error_was_finite, k % 7 != 3);
            assert_eq!(
                (o1.u_lp, o1.u_up, o1.afc_lp, o1.afc_up),
                (o2.u_lp, o2.u_up, o2.afc_lp, o2.afc_up)
            );
            assert!(o1.u_lp.is_finite() && o1.u_up.is_finite());
        }
        assert_eq!(s1, s2);
    }
}

// ---------------------------------------------------------------- construction errors

#[test]
fn arrangement_without_channels_is_rejected_with_the_bank_named() {
    let e =
        DisoController::previous(chain_lp(), chain_up(), AfcBank::<f64, 0>::new([])).unwrap_err();
    assert_eq!(
        e,
        DisoError::EmptyBank {
            bank: "shared",
            arrangement: AfcArrangement::Previous
        }
    );
    assert!(e.to_string().contains("shared") && e.to_string().contains("Previous"));
    let e = DisoController::proposed(
        chain_lp(),
        chain_up(),
        AfcBank::<f64, 0>::new([]),
        AfcBank::<f64, 0>::new([]),
        Injection::BeforeNotch,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        DisoError::EmptyBank {
            bank: "lower and upper",
            ..
        }
    ));
    let ok = DisoController::proposed(
        chain_lp(),
        chain_up(),
        bank(&TABLE6_LP, LAMBDA_TABLE6_LOWER),
        AfcBank::<f64, 0>::new([]),
        Injection::BeforeNotch,
    );
    assert!(ok.is_ok());
    let none = DisoController::without_afc(chain_lp(), chain_up());
    assert_eq!(none.arrangement(), AfcArrangement::None);
    let p = paper(AfcArrangement::None);
    assert!(p.with_arrangement(AfcArrangement::Previous).is_ok());
    let small = DisoController::<f64, 0, 1, 0>::new(
        chain_lp(),
        chain_up(),
        DisoBanks {
            shared: AfcBank::new([]),
            lower: bank(&[(1, 0.0)], 1e-3),
            upper: AfcBank::new([]),
        },
        AfcArrangement::None,
    )
    .unwrap();
    assert!(small.with_arrangement(AfcArrangement::Previous).is_err());
}

#[test]
fn stroke_limit_rejects_bad_values_and_names_them() {
    let (c, n) = (*chain_lp().controller(), *chain_lp().notch());
    let cases: [(f64, f64, DisoError); 5] = [
        (
            f64::NAN,
            0.05,
            DisoError::NonFinite {
                what: "stroke_um",
                value: f64::NAN,
            },
        ),
        (
            120.0,
            f64::INFINITY,
            DisoError::NonFinite {
                what: "dc_gain",
                value: f64::INFINITY,
            },
        ),
        (0.0, 0.05, DisoError::NonPositiveStroke { stroke_um: 0.0 }),
        (-1.0, 0.05, DisoError::NonPositiveStroke { stroke_um: -1.0 }),
        (120.0, 0.0, DisoError::ZeroDcGain { dc_gain: 0.0 }),
    ];
    for (s, g, want) in cases {
        let got = ActuatorChain::with_stroke(c, n, s, g).unwrap_err();
        assert_eq!(format!("{got:?}"), format!("{want:?}"));
    }
    assert!(ActuatorChain::with_stroke(c, n, 0.0, 0.05)
        .unwrap_err()
        .to_string()
        .contains("0 µm must be > 0"));
    let c32 = Iir::<f32, 4>::new(&[1.0], &[1.0]).unwrap();
    let n32 = SosCascade::new(1.0_f32, [Biquad::identity(); 4]).unwrap();
    assert!(matches!(
        ActuatorChain::with_stroke(c32, n32, 120.0, 1e-38),
        Err(DisoError::LimitNotRepresentable { .. })
    ));
    // negative DC gain: |P(0)| is used
    let ch = ActuatorChain::with_stroke(c, n, 20.0, -0.005).unwrap();
    assert!((ch.limit().unwrap().limits().1 - 2000.0).abs() < 1e-9);
}

#[test]
fn controller_runs_in_f32_and_matches_f64() {
    let c64 = paper(AfcArrangement::Proposed(Injection::BeforeNotch));
    let n32 = |t: &[(f64, f64, f64); 4]| {
        SosCascade::new(
            1.0_f32,
            t.map(|(f, zn, zd)| matched_notch(f, zn, zd).cast::<f32>().unwrap()),
        )
        .unwrap()
    };
    let lp = ActuatorChain::unlimited(
        Iir::<f32, 4>::new(&C_MLP_NUM, &C_MLP_DEN).unwrap(),
        n32(&N_LP),
    );
    let up = ActuatorChain::unlimited(
        Iir::<f32, 4>::new(&C_MUP_NUM, &C_MUP_DEN).unwrap(),
        n32(&N_UP),
    );
    let b32 = |t: &[(u32, f64)], l: f64| -> Vec<AfcChannel<f32>> {
        t.iter()
            .map(|&(h, th)| {
                AfcChannel::from_period(h, PERIOD, l as f32, (th as f32).to_radians()).unwrap()
            })
            .collect()
    };
    let lo: [AfcChannel<f32>; 6] = b32(&TABLE6_LP, LAMBDA_TABLE6_LOWER).try_into().unwrap();
    let hi: [AfcChannel<f32>; 5] = b32(&TABLE6_UP, LAMBDA_TABLE6_UPPER).try_into().unwrap();
    let c32 = DisoController::proposed(
        lp,
        up,
        AfcBank::new(lo),
        AfcBank::new(hi),
        Injection::BeforeNotch,
    )
    .unwrap();
    let (mut s64, mut s32) = (c64.new_state(), c32.new_state());
    for e in noise(2000) {
        let a = c64.tick(&mut s64, e);
        let b = c32.tick(&mut s32, e as f32);
        assert!((a.u_lp - f64::from(b.u_lp)).abs() < 1e-3 * a.u_lp.abs().max(1.0));
        assert!((a.u_up - f64::from(b.u_up)).abs() < 1e-3 * a.u_up.abs().max(10.0));
    }
}
