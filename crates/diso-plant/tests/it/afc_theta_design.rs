//! The AFC phase design of the AFC-DISO paper (Yabui et al., IEEE Access 2024), Section IV,
//! against its Tables 5 and 6, and the analysis of `diso_plant::miso` against the run-time
//! controller it describes. The printed constants (eqs. (4), (6) read with `−0.33 z^-3`, Tables
//! 1–2 evaluated as the continuous modal sums at `s = jω`, Tables 3a/4a matched-z notches with
//! DC gain 1, Tables 5–6) come from `diso_plant::presets::afc_diso` (generated from
//! `scenarios/afc_diso.toml`). The numbers are printed with `--nocapture` (README "AFC phase
//! design").

use afc_core::frequency::{FnResponse, Parallel, Series};
use afc_core::miso::{ActuatorChain, Injection, MisoController};
use afc_core::{AfcBank, AfcChannelState, Complex, FrequencyResponse, SosCascade};
use diso_plant::afc::{
    channel, converges, lambda_theta, lti_equivalents, phase_mismatch, rephase, theta_eq15,
    theta_eq20, theta_for_path, wrap_pi, Feedback,
};
use diso_plant::iir::realize;
use diso_plant::miso::{afc_path, open_loop, optimal_thetas, BankRef};
use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso::*;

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

fn notches(t: &[(f64, f64, f64); 4]) -> SosCascade<f64, 4> {
    let s: Vec<_> = t
        .iter()
        .map(|&(f, zn, zd)| matched_notch(1.0 / TS, f, zn, zd).unwrap())
        .collect();
    SosCascade::from_sections(1.0, &s).unwrap()
}

type Chain = ActuatorChain<f64, 2, 4, 6>;

fn chain_lp() -> Chain {
    ActuatorChain::new(
        realize(&C_MLP_NUM, &C_MLP_DEN).unwrap(),
        notches(&LOWER_NOTCHES_TABLE3A),
    )
}

fn chain_up() -> Chain {
    ActuatorChain::new(
        realize(&C_MUP_NUM, &C_MUP_DEN).unwrap(),
        notches(&UPPER_NOTCHES_TABLE4A),
    )
}

fn bank<const N: usize>(t: &[(u32, f64)], lambda: f64) -> AfcBank<f64, N> {
    let ch: Vec<_> = t
        .iter()
        .map(|&(h, th)| channel(h, PERIOD, lambda, th.to_radians()).unwrap())
        .collect();
    AfcBank::new(&ch).unwrap()
}

type Paper = MisoController<f64, 2, 2, 4, 6, 11>;

/// The paper's controller: `previous` = Table 5 shared at the controller inputs; otherwise
/// Table 6 per actuator at `injection`.
fn paper(previous: bool, injection: Injection) -> Paper {
    if previous {
        Paper::new(
            &[chain_lp(), chain_up()],
            bank(&TABLE5, LAMBDA_TABLE5),
            Injection::ControllerInput,
        )
        .unwrap()
    } else {
        Paper::new(
            &[
                chain_lp().with_bank(bank(&TABLE6_LOWER, LAMBDA_TABLE6_LOWER), injection),
                chain_up().with_bank(bank(&TABLE6_UPPER, LAMBDA_TABLE6_UPPER), injection),
            ],
            AfcBank::empty(),
            Injection::ControllerInput,
        )
        .unwrap()
    }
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

fn plants(zoh: bool) -> [FnResponse<impl Fn(f64) -> Complex<f64> + Copy>; 2] {
    [
        FnResponse(modal(&LOWER_PIEZO_TABLE1, zoh)),
        FnResponse(modal(&UPPER_PIEZO_TABLE2, zoh)),
    ]
}

#[test]
fn table3b_lower_notches_from_matched_z_match_printed_coefficients() {
    for (&(f, zn, zd), p) in LOWER_NOTCHES_TABLE3A
        .iter()
        .zip(LOWER_NOTCHES_TABLE3B.iter())
    {
        let bq = matched_notch(1.0 / TS, f, zn, zd).unwrap();
        let (b, a) = (bq.b(), bq.a());
        let ours = [b[0], b[1], b[2], a[1], a[2]];
        for (o, q) in ours.iter().zip(p.iter()) {
            assert!((o - q).abs() < 6e-3, "{f} Hz: ours {ours:?} printed {p:?}");
        }
    }
}

fn l_tp(zoh: bool) -> impl FrequencyResponse<f64> + Copy {
    let [p_lp, p_up] = plants(zoh);
    let (c_lp, c_up) = (chain_lp(), chain_up());
    let chain = |c: Chain| Series(*c.controller(), *c.notch());
    Parallel(Series(p_lp, chain(c_lp)), Series(p_up, chain(c_up)))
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
    let ctl = paper(true, Injection::ControllerInput);
    let p = plants(false);
    let l = l_tp(false);
    for &(h, _) in &TABLE5 {
        let a = theta_eq15(&l, wt(h));
        let b = afc_path(&ctl, &p, BankRef::Shared, wt(h)).arg();
        assert!(wrap_pi(a - b).abs() < 1e-9, "{h}: {a} vs {b}");
    }
    let thetas = optimal_thetas(&ctl, &p, BankRef::Shared);
    for (t, &(h, _)) in thetas.iter().zip(TABLE5.iter()) {
        assert!(wrap_pi(t - theta_eq15(&l, wt(h))).abs() < 1e-9);
    }
}

/// Table 6 against six readings of eqs. (20)/(21) (rms over its 11 channels, printed with
/// `--nocapture`). As printed (`P_d` without the notch) it is far off; with the notch in the
/// numerator, `∠[P_x N_x/(1 + L_x)]`, it is ≈ 11° rms (no ZOH delay) — Table 6 was designed for
/// an injection **before the notch**, with the actuator's own loop `L_x` in the denominator
/// (the exact before-notch path with `L_tp` gives ≈ 13°). The controller-input paths are ≈ 61°
/// off.
#[test]
fn table6_is_matched_by_eq20_with_the_notch_in_the_numerator_not_as_printed() {
    let mut rms_of = std::collections::BTreeMap::new();
    for zoh in [false, true] {
        let [p_lp, p_up] = plants(zoh);
        let (c_lp, c_up) = (chain_lp(), chain_up());
        let l_lp = Series(p_lp, Series(*c_lp.controller(), *c_lp.notch()));
        let l_up = Series(p_up, Series(*c_up.controller(), *c_up.notch()));
        let l = l_tp(zoh);
        let pn_lp = Series(p_lp, *c_lp.notch());
        let pn_up = Series(p_up, *c_up.notch());
        let fb = |forward: &dyn FrequencyResponse<f64>,
                  loop_gain: &dyn FrequencyResponse<f64>,
                  w: f64| { theta_for_path(&Feedback { forward, loop_gain }, w) };
        let cands: Vec<(&str, Vec<f64>, Vec<f64>)> = vec![
            (
                "eq.(20)/(21) as printed",
                TABLE6_LOWER
                    .iter()
                    .map(|&(h, _)| theta_eq20(&p_lp, &l_lp, wt(h)))
                    .collect(),
                TABLE6_UPPER
                    .iter()
                    .map(|&(h, _)| theta_eq20(&p_up, &l_up, wt(h)))
                    .collect(),
            ),
            (
                "optimal, before notch",
                TABLE6_LOWER
                    .iter()
                    .map(|&(h, _)| fb(&pn_lp, &l, wt(h)))
                    .collect(),
                TABLE6_UPPER
                    .iter()
                    .map(|&(h, _)| fb(&pn_up, &l, wt(h)))
                    .collect(),
            ),
            (
                "optimal, controller input",
                TABLE6_LOWER
                    .iter()
                    .map(|&(h, _)| fb(&l_lp, &l, wt(h)))
                    .collect(),
                TABLE6_UPPER
                    .iter()
                    .map(|&(h, _)| fb(&l_up, &l, wt(h)))
                    .collect(),
            ),
            (
                "isolated loop, before notch",
                TABLE6_LOWER
                    .iter()
                    .map(|&(h, _)| fb(&pn_lp, &l_lp, wt(h)))
                    .collect(),
                TABLE6_UPPER
                    .iter()
                    .map(|&(h, _)| fb(&pn_up, &l_up, wt(h)))
                    .collect(),
            ),
        ];
        for (name, lo, hi) in cands {
            let pairs = lo
                .iter()
                .zip(TABLE6_LOWER.iter())
                .chain(hi.iter().zip(TABLE6_UPPER.iter()))
                .map(|(a, &(_, b))| (a.to_degrees(), b));
            let rms = rms_deg(pairs);
            eprintln!("Table 6, zoh_delay = {zoh}, {name}: rms {rms:.1} deg");
            rms_of.insert((zoh, name), rms);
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
fn table6_mismatch(injection: Injection, zoh: bool) -> (Vec<f64>, Vec<f64>) {
    let ctl = paper(false, injection);
    let p = plants(zoh);
    let g = |i: usize| FnResponse(move |w: f64| afc_path(&ctl, &p, BankRef::Actuator(i), w));
    let (gl, gu) = (g(0), g(1));
    (
        TABLE6_LOWER
            .iter()
            .map(|&(h, th)| phase_mismatch(&gl, wt(h), th.to_radians()).to_degrees())
            .collect(),
        TABLE6_UPPER
            .iter()
            .map(|&(h, th)| phase_mismatch(&gu, wt(h), th.to_radians()).to_degrees())
            .collect(),
    )
}

/// The small-λ criterion `|θ − ∠G| < 90°` per channel. With Table 6's phases, before-notch
/// injection passes on every channel (both plant models); controller-input injection fails at
/// 30 and 50 Hz in both models, and at 210 Hz with the ZOH half-sample delay.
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
        assert!(bn_lo.iter().chain(bn_hi.iter()).all(|m| m.abs() < 90.0));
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
        let ch = channel(h, PERIOD, 0.01, theta).unwrap();
        let mut st = AfcChannelState::new();
        let mut u_hist = [0.0_f64; 3];
        let mut last_max: f64 = 0.0;
        for k in 0..40_000usize {
            let d = (w0 * k as f64).sin();
            let e = d - 0.8 * u_hist[2];
            let u = ch.process(&mut st, e);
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
    let b: AfcBank<f64, 11> = bank::<11>(&TABLE5, LAMBDA_TABLE5)
        .with_leakage(1e-6)
        .unwrap()
        .with_max_amplitude(3.0)
        .unwrap();
    let ctl = paper(true, Injection::ControllerInput);
    let th = optimal_thetas(&ctl, &plants(false), BankRef::Shared);
    let b2 = rephase(&b, &th).unwrap();
    for ((c, c2), t) in b
        .channels_learning()
        .iter()
        .zip(b2.channels_learning())
        .zip(&th)
    {
        let ((l1, _), (l2, t2)) = (lambda_theta(c), lambda_theta(c2));
        assert!(wrap_pi(t2 - t).abs() < 1e-12 && (l1 - l2).abs() < 1e-18);
        assert!((c2.leakage() - c.leakage()).abs() < 1e-16);
        assert_eq!(c2.max_amplitude(), c.max_amplitude());
    }
    assert_eq!(
        b2.harmonics().collect::<Vec<_>>(),
        b.harmonics().collect::<Vec<_>>()
    );
}

/// The open loop of `diso_plant::miso` equals the paper's formulas per scheme, composed here
/// from each block's own response (`L_tp`, `(1 + ΣF_ai) L_tp`, `(1 + ΣF_ali) L_lp + …`,
/// `P_lp N_lp (C_mlp + ΣF_ali) + …`).
#[test]
fn open_loop_formulas_match_the_composition_per_scheme() {
    let p = plants(true);
    let w = TAU * 37.0 * TS; // away from every AFC frequency
    let one = Complex::new(1.0, 0.0);
    let (pl, pu) = (p[0].freq_response(w), p[1].freq_response(w));
    let (a, b) = (chain_lp(), chain_up());
    let (cl, nl) = (a.controller().freq_response(w), a.notch().freq_response(w));
    let (cu, nu) = (b.controller().freq_response(w), b.notch().freq_response(w));
    let fs = bank::<11>(&TABLE5, LAMBDA_TABLE5).freq_response(w);
    let fl = bank::<6>(&TABLE6_LOWER, LAMBDA_TABLE6_LOWER).freq_response(w);
    let fu = bank::<6>(&TABLE6_UPPER, LAMBDA_TABLE6_UPPER).freq_response(w);
    let ltp = pl * cl * nl + pu * cu * nu;
    let cases = [
        (paper(true, Injection::ControllerInput), false, ltp),
        (
            paper(true, Injection::ControllerInput),
            true,
            (one + fs) * ltp,
        ),
        (
            paper(false, Injection::ControllerInput),
            true,
            (one + fl) * pl * nl * cl + (one + fu) * pu * nu * cu,
        ),
        (
            paper(false, Injection::BeforeNotch),
            true,
            pl * nl * (cl + fl) + pu * nu * (cu + fu),
        ),
    ];
    for (i, (ctl, with_afc, want)) in cases.iter().enumerate() {
        let got = open_loop(ctl, &p, *with_afc, w);
        assert!(
            (got - want).norm() <= 1e-12 * want.norm(),
            "case {i}: {got} vs {want}"
        );
    }
    // and the eq. (14) biquads of a bank sum to its response
    let sum: Complex<f64> = lti_equivalents(&bank::<11>(&TABLE5, LAMBDA_TABLE5))
        .unwrap()
        .iter()
        .map(|q| q.freq_response(w))
        .sum();
    assert!((sum - fs).norm() < 1e-12 * fs.norm());
}
