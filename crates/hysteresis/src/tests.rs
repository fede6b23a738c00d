//! Tests of the model, closed form, filters and estimators against the paper's equations.

extern crate std;

use crate::*;
use afc_core::FrequencyResponse;

const TS: f64 = 2e-5;

fn table(i: usize) -> ChParams<f64> {
    TABLE_I[i].params().unwrap()
}

/// A triangle in `u` between ±`amp` V, `n` samples per quarter period, tick `k`.
fn tri(amp: f64, n: usize, k: usize) -> f64 {
    let q = (k % (4 * n)) as f64 / n as f64; // 0..4
    amp * if q < 1.0 {
        q
    } else if q < 3.0 {
        2.0 - q
    } else {
        q - 4.0
    }
}

/// Section II.A: all five Table I sets satisfy α > 0, β > 0, β < γ/α ≤ 2β.
#[test]
fn table1_sets_satisfy_thermodynamic_constraints() {
    for s in &TABLE_I {
        let p = s.params().unwrap();
        let c = p.coefficients();
        assert!(
            c.a() > 0.0 && c.b() > 0.0 && c.b() <= c.beta(),
            "{}",
            s.name
        );
    }
}

/// Eq. (1) and eqs. (2)–(4) give the same input-output map. RK3 is exact for the term `c u`
/// that separates the two forms (its stages are consistent), so they differ only by round-off:
/// ~1e-16 relative per step on |w| ≤ 8 µm, accumulated over 2e5 steps, < 1e-9 µm.
#[test]
fn eq1_and_eqs2_4_give_the_same_map() {
    for s in &TABLE_I {
        let p = s.params().unwrap();
        let mut f1 = ChPlant::new(p);
        let mut f2 = ChReformulatedPlant::new(p.coefficients());
        let mut worst = 0.0_f64;
        for k in 0..200_000 {
            // a triangle with a superposed slower triangle: minor loops and reversals
            let u = tri(30.0, 2500, k) + tri(8.0, 700, k);
            worst = worst.max((f1.step(u) - f2.step(u)).abs());
        }
        assert!(worst < 1e-9, "{}: {worst}", s.name);
    }
}

/// The simulated stationary loop has the closed-form peak `W = cU − (b/a) tanh(aU)` and width.
/// 20 periods leave `e^{−2aU·20} < 1e-10` of the transient; RK3 with `aΔu ≤ 4e-4` has a global
/// error ~(aΔu)³·b/a ≈ 1e-10 µm. Tolerance 1e-8 µm.
#[test]
fn stationary_loop_matches_closed_form() {
    for (i, s) in TABLE_I[..4].iter().enumerate() {
        let p = table(i);
        let u_amp = s.amplitude_um / s.k;
        let n = 2500;
        let mut plant = ChPlant::new(p);
        for k in 0..20 * 4 * n {
            plant.step(tri(u_amp, n, k));
        }
        let l = StationaryLoop::new(p.coefficients(), u_amp);
        // k = 20·4n is u = 0 going up: the ascending branch at 0
        let w0 = plant.step(0.0);
        assert!((w0 - l.ascending(0.0)).abs() < 1e-8, "{i}: {w0}");
        assert!((l.ascending(0.0) + l.half_width_at_zero()).abs() < 1e-12);
        for k in 1..=n {
            plant.step(tri(u_amp, n, k));
        }
        assert!((plant.output() - l.peak()).abs() < 1e-8, "{i}");
    }
}

/// `linear_ff_max_error` against a brute-force search over the closed-form branches (1e5 points:
/// the maximum of a smooth function found to O(h²) ≈ 1e-10 relative).
#[test]
fn linear_ff_max_error_matches_brute_force() {
    for (i, s) in TABLE_I[..4].iter().enumerate() {
        let c = table(i).coefficients();
        let a = s.amplitude_um;
        let k = extremal_gain(c, a).unwrap();
        let u_amp = a / k;
        let l = StationaryLoop::new(c, u_amp);
        let mut m = 0.0_f64;
        for j in 0..=100_000 {
            let u = -u_amp + 2.0 * u_amp * j as f64 / 100_000.0;
            m = m.max((k * u - l.ascending(u)).abs());
        }
        let e = linear_ff_max_error(c, k, u_amp);
        assert!((e - m).abs() < 1e-8 * m, "{i}: {e} vs {m}");
        // with K matched to the extrema, the error there is zero (bisection to eps)
        assert!((k * u_amp - l.peak()).abs() < 1e-12);
    }
}

/// Table I K against the closed-form extremal gain at the nominal amplitude: within 2 %.
#[test]
fn table1_k_matches_closed_form_within_2pct() {
    for s in &TABLE_I[..4] {
        let k = extremal_gain(s.params().unwrap().coefficients(), s.amplitude_um).unwrap();
        assert!((k / s.k - 1.0).abs() < 0.02, "{}: {k}", s.name);
    }
}

/// Tustin with pre-warping puts the −3 dB point of W_p exactly at 2.5 kHz.
#[test]
fn regressor_filter_is_minus_3db_at_2500hz() {
    let lp = FirstOrderLowpass::new(2500.0, TS).unwrap();
    let h = lp.section().freq_response_hz(2500.0, 1.0 / TS).norm();
    assert!((h - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12, "{h}");
}

/// Eqs. (18)–(20): on noise-free plant data the filtered output and regressor satisfy
/// `z̄ = θᵀφ̄` up to the midpoint rule's O(T²) and the steps with a reversal: the rms residual
/// is below 1e-3 of the rms of z̄.
#[test]
fn filtered_regressor_satisfies_eq18() {
    let p = table(2);
    let mut plant = ChPlant::new(p);
    let reg = FilteredRegressor::new(2500.0, TS).unwrap();
    let mut rs = FilteredRegressorState::default();
    let (mut se, mut sz) = (0.0, 0.0);
    for k in 0..100_000 {
        let u = tri(32.0, 2500, k);
        let x = plant.step(u);
        let f = reg.process(&mut rs, (u, x));
        if k > 10_000 {
            let zh: f64 = f.phi.iter().zip(p.theta()).map(|(a, b)| a * b).sum();
            se += (f.z - zh).powi(2);
            sz += f.z.powi(2);
        }
    }
    assert!((se / sz).sqrt() < 1e-3, "{}", (se / sz).sqrt());
}

/// RLS (A5)–(A7) on exact data with a persistently exciting regressor converges to θ; with
/// λ = 0.1 and N = 3 the covariance settles (λ < 1/N) and never freezes.
#[test]
fn rls_converges_on_exact_pe_data() {
    let theta = [0.5, -1.0, 2.0];
    let cfg = RlsConfig {
        lambda: 0.1,
        r0: 100.0,
        dt: 1e-3,
    };
    let rls = Rls::new([0.0; 3], [10.0; 3], cfg).unwrap();
    let mut st = rls.initial_state();
    for k in 0..200_000 {
        let t = k as f64 * 1e-3;
        let phi = [(3.0 * t).sin(), (5.1 * t).cos(), 1.0];
        let z: f64 = phi.iter().zip(theta).map(|(a, b)| a * b).sum();
        rls.process(&mut st, (phi, z));
    }
    for (h, t) in st.theta().iter().zip(theta) {
        assert!((h - t).abs() < 1e-6, "{h} vs {t}");
    }
    assert!(!st.is_frozen());
}

/// (A6) with λ ≥ 1/N: in the normalized regime `d log det P/dt = Nλ − n_s²/m² > 0`, so ‖P‖ grows
/// to R0 and P freezes.
#[test]
fn rls_covariance_freezes_at_bound_for_lambda_above_one_over_n() {
    let cfg = RlsConfig {
        lambda: 0.5,
        r0: 1e3,
        dt: 1e-3,
    };
    let rls = Rls::new([0.0; 3], [10.0; 3], cfg).unwrap();
    let mut st = rls.initial_state();
    for k in 0..200_000 {
        let t = k as f64 * 1e-3;
        let phi = [100.0 * (3.0 * t).sin(), 100.0 * (5.1 * t).cos(), 100.0];
        rls.process(&mut st, (phi, 1.0));
    }
    assert!(st.is_frozen());
}

/// Non-finite samples skip the tick: θ̂ and P are unchanged.
#[test]
fn rls_ignores_non_finite_samples() {
    let cfg = RlsConfig {
        lambda: 0.1,
        r0: 100.0,
        dt: 1e-3,
    };
    let rls = Rls::new([1.0; 2], [1.0; 2], cfg).unwrap();
    let mut st = rls.initial_state();
    let before = st;
    assert_eq!(rls.process(&mut st, ([f64::NAN, 1.0], 1.0)), 0.0);
    assert_eq!(rls.process(&mut st, ([1.0, 1.0], f64::INFINITY)), 0.0);
    assert_eq!(st, before);
    let e = Rls::new([0.0; 2], [1.0; 2], RlsConfig { lambda: 0.0, ..cfg }).unwrap_err();
    assert!(matches!(e, RlsError::LambdaNotPositive { .. }));
    let e = Rls::new([0.0; 2], [100.0; 2], cfg).unwrap_err();
    assert!(matches!(e, RlsError::CovarianceAboveBound { .. }));
}

/// The plant ignores non-finite inputs (held input, no motion).
#[test]
fn plant_holds_on_non_finite_input() {
    let mut p = ChPlant::new(table(0));
    let w = p.step(10.0);
    assert_eq!(p.step(f64::NAN), w);
    assert_eq!(p.input(), 10.0);
}

/// The whole chain runs in f32 (the firmware type). After 30 s the f64 chain is at 0.9 %
/// parameter error (sim-harness identification series); f32 must get within 2 %: its
/// per-tick increments (dt·rate·θ ≈ 2e-5 θ) stay ~300× above f32 resolution.
#[test]
fn f32_identification_runs() {
    let p = table(2);
    let mut plant = ChPlant::new(p);
    let reg = FilteredRegressor::new(2500.0_f32, 2e-5).unwrap();
    let mut rs = FilteredRegressorState::default();
    let cfg = RlsConfig {
        lambda: 0.1_f32,
        r0: 1e-2,
        dt: 2e-5,
    };
    let rls = Rls::new([1e-2_f32, 1e-1, 1.5e-3], [1e-4; 3], cfg).unwrap();
    let mut st = rls.initial_state();
    for k in 0..1_500_000 {
        let u = tri(32.0, 2500, k);
        let x = plant.step(u);
        let f = reg.process(&mut rs, (u as f32, x as f32));
        rls.process(&mut st, (f.phi, f.z));
    }
    let th = st.theta();
    let err = p.max_rel_error([th[0] as f64, th[1] as f64, th[2] as f64]);
    assert!(th.iter().all(|v| v.is_finite()));
    assert!(err < 0.02, "{err}");
}

/// The compensator in f32 (the firmware type) against the f64 plant with matched parameters:
/// the 5 µm @ 5 Hz triangle after 10 periods is tracked to far below the 5 nm sensor noise.
/// f32 round-off on |r| ≤ 5 µm is 3e-7 µm per operation; the contraction of eq. (17) keeps the
/// accumulated error bounded (observed 1.3e-6 µm); bound 1e-5 µm.
#[test]
fn f32_compensator_tracks_matched_plant() {
    use afc_core::HysteresisCompensator;
    let p = table(2);
    let [a, b, g] = p.theta();
    let c32 = afc_core::ChCoefficients::from_ch(a as f32, b as f32, g as f32).unwrap();
    let comp = HysteresisCompensator::new(c32);
    let mut cs = afc_core::HysteresisCompensatorState::new(0.0);
    let mut plant = ChPlant::new(p);
    let mut worst = 0.0_f64;
    for k in 0..100_000 {
        let r = tri(5.0, 2500, k);
        let u = comp.process(&mut cs, r as f32);
        let x = plant.step(u as f64);
        if k >= 90_000 {
            worst = worst.max((r - x).abs());
        }
    }
    assert!(worst < 1e-5, "{worst}");
}

/// Non-finite measurements do not poison the regressor filters: a NaN/inf sample is replaced by
/// the previous value (no motion that step) and the outputs stay finite.
#[test]
fn filtered_regressor_ignores_non_finite_samples() {
    let reg = FilteredRegressor::new(2500.0, TS).unwrap();
    let mut rs = FilteredRegressorState::default();
    for k in 0..100 {
        reg.process(&mut rs, (k as f64 * 0.01, k as f64 * 0.0015));
    }
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let f = reg.process(&mut rs, (bad, bad));
        assert!(f.z.is_finite() && f.phi.iter().all(|v| v.is_finite()));
    }
    let f = reg.process(&mut rs, (1.0, 0.15));
    assert!(f.z.is_finite() && f.phi.iter().all(|v| v.is_finite()));
}

/// The adaptive loop of the paper on the Table I 5 µm plant (5 µm @ 5 Hz triangle reference,
/// generic start θ̂(0) = (1e-2, 1e-1, 1.5e-3), λ = 0.2/s, P(0) = 1e-4·I, R0 = 10‖P(0)‖), `s`
/// seconds, proposing every `every` ticks: the block, its state and `max |r(k) − x(k+1)|`
/// over the last reference period (µm).
fn adaptive_run(every: u32, s: f64) -> (AdaptiveCompensator<f64>, AdaptiveState<f64>, f64) {
    let theta0 = [1e-2, 1e-1, 1.5e-3];
    let comp = afc_core::HysteresisCompensator::new(
        ChCoefficients::from_ch(theta0[0], theta0[1], theta0[2]).unwrap(),
    );
    let cfg = RlsConfig {
        lambda: 0.2,
        r0: 10.0 * 3.0_f64.sqrt() * 1e-4,
        dt: TS,
    };
    let id = Identifier::new(
        FilteredRegressor::new(2500.0, TS).unwrap(),
        Rls::new(theta0, [1e-4; 3], cfg).unwrap(),
    );
    let ad = AdaptiveCompensator::new(comp, id, every).unwrap();
    let mut st = ad.initial_state(0.0);
    let mut plant = ChPlant::new(table(2));
    let n = (s / TS).round() as usize;
    let (mut x, mut worst) = (0.0, 0.0_f64);
    for k in 0..n {
        let r = tri(5.0, 2500, k);
        x = plant.step(ad.process(&mut st, (r, x)));
        if k >= n - 10_000 {
            worst = worst.max((r - x).abs());
        }
    }
    (ad, st, worst)
}

/// The decision of `adaptive`: proposing θ̂ every 50 ticks (1 ms) instead of every tick changes
/// nothing measurable. Tolerance (fixed before running): from the generic start θ̂ converges at
/// most ~0.1/s relative (50 % off, 1 % within tens of seconds), so a 1 ms hold perturbs the
/// compensator's parameters by ≲ 1e-4 relative; the commands, and through them the
/// identification, move by that order or less. Bounds: θ̂ within 1e-4 relative, the tracking
/// error over the last period within 1e-4 µm (1/50 of the 5 nm sensor noise of the
/// reproduction). Observed after 20 s: 5.8e-6 and 9e-6 µm.
#[test]
fn propose_every_50_ticks_matches_every_tick() {
    let (_, a1, e1) = adaptive_run(1, 20.0);
    let (_, a50, e50) = adaptive_run(DEFAULT_PROPOSE_EVERY, 20.0);
    let d: f64 = a1
        .theta()
        .iter()
        .zip(a50.theta())
        .fold(0.0, |m, (x, y)| m.max((x / y - 1.0).abs()));
    std::println!(
        "every tick: max |e| {e1:.3e} µm; every 50 ticks: {e50:.3e} µm; θ̂ differ by {d:.3e}"
    );
    assert!(d < 1e-4, "{d}");
    assert!((e1 - e50).abs() < 1e-4, "{e1} vs {e50}");
}

/// `propose_every = k`: the compensator takes θ̂ on ticks k, 2k, … (after that tick's
/// identification) and keeps its set in between.
#[test]
fn adaptive_compensator_proposes_on_every_kth_tick_only() {
    let (ad, mut st, _) = adaptive_run(3, 0.24); // 12 000 ticks: a proposal was the last tick
    let mut x = 0.0;
    let mut plant = ChPlant::new(table(2));
    let mut before = st.compensator().coefficients();
    for k in 1..=30 {
        x = plant.step(ad.process(&mut st, (tri(5.0, 2500, k), x)));
        let now = st.compensator().coefficients();
        let [a, b, g] = st.theta();
        if k % 3 == 0 {
            assert_eq!(now, ChCoefficients::from_ch(a, b, g).unwrap(), "tick {k}");
        } else {
            assert_eq!(now, before, "tick {k}");
        }
        before = now;
    }
    let e = AdaptiveCompensator::new(*ad.initial_compensator(), *ad.identifier(), 0).unwrap_err();
    assert!(std::format!("{e}").contains("propose_every >= 1"), "{e}");
}

/// The run-time regressor (four lanes, `1/T` folded into the gain, one overflow check) against
/// the literal form: the [`FirstOrderLowpass`] biquad applied to the step quotients `Δx/T`,
/// `−x_m|Δu|/T`, `Δu/T`, `|Δu| u_m/T`. Only the rounding of `g/T` against `·/T` differs:
/// relative 1e-12 of the signal's scale.
#[test]
fn filtered_regressor_equals_lowpass_of_step_quotients() {
    let p = table(2);
    let mut plant = ChPlant::new(p);
    let lp = FirstOrderLowpass::new(2500.0, TS).unwrap();
    let reg = FilteredRegressor::from_lowpass(lp, TS).unwrap();
    let mut rs = FilteredRegressorState::default();
    let mut st = [afc_core::Df2tState::default(); 4];
    let (mut u0, mut x0) = (0.0, 0.0);
    let mut worst = [0.0_f64; 4];
    let mut scale = [0.0_f64; 4];
    for k in 0..50_000 {
        let u = tri(32.0, 2500, k) + 0.3 * (k as f64 * 0.01).sin();
        let x = plant.step(u);
        let f = reg.process(&mut rs, (u, x));
        let (du, um, xm) = (u - u0, 0.5 * (u + u0), 0.5 * (x + x0));
        let raw = [
            (x - x0) / TS,
            -xm * (du / TS).abs(),
            du / TS,
            (du / TS).abs() * um,
        ];
        let got = [f.z, f.phi[0], f.phi[1], f.phi[2]];
        for i in 0..4 {
            let want = lp.process(&mut st[i], raw[i]);
            worst[i] = worst[i].max((got[i] - want).abs());
            scale[i] = scale[i].max(want.abs());
        }
        (u0, x0) = (u, x);
    }
    for i in 0..4 {
        assert!(
            worst[i] <= 1e-12 * scale[i],
            "lane {i}: {} of {}",
            worst[i],
            scale[i]
        );
    }
}

/// The run-time RLS (upper triangle, one reciprocal of `m²`, Kahan-summed θ̂, norm tested on
/// the updated P) against the literal forward-Euler step of (A3)–(A7) on the full matrix.
/// Both are the same arithmetic up to rounding (1e-16 relative per operation); over 2e5 ticks
/// of a converging estimate (|θ|, |z| of order 1) the difference stays below 1e-12 in ε and
/// 1e-10 in θ̂ and (relative to its diagonal) in P.
#[test]
fn rls_matches_literal_full_matrix_euler_step() {
    let cfg = RlsConfig {
        lambda: 0.1,
        r0: 100.0,
        dt: 1e-3,
    };
    let rls = Rls::new([0.0; 3], [10.0, 5.0, 1.0], cfg).unwrap();
    let mut st = rls.initial_state();
    let (mut th, mut p) = (
        [0.0_f64; 3],
        [[10.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 1.0]],
    );
    let theta = [0.5, -1.0, 2.0];
    for k in 0..200_000 {
        let t = k as f64 * 1e-3;
        let phi = [
            (3.0 * t).sin(),
            (5.1 * t).cos(),
            1.0 + 0.2 * (0.7 * t).sin(),
        ];
        let z: f64 = phi.iter().zip(theta).map(|(a, b)| a * b).sum();
        let eps = rls.process(&mut st, (phi, z));
        // literal: ε = (z − θ̂ᵀφ)/m², θ̂ += dt P ε φ, P += dt (λP − Pφφᵀ P/m²)
        let g: [f64; 3] = core::array::from_fn(|i| (0..3).map(|j| p[i][j] * phi[j]).sum());
        let m2 = 1.0 + (0..3).map(|i| phi[i] * g[i]).sum::<f64>();
        let e = (z - (0..3).map(|i| th[i] * phi[i]).sum::<f64>()) / m2;
        for i in 0..3 {
            th[i] += cfg.dt * g[i] * e;
            for j in 0..3 {
                p[i][j] += cfg.dt * (cfg.lambda * p[i][j] - g[i] * g[j] / m2);
            }
        }
        // ε = (z − θ̂ᵀφ)/m² is a difference of O(1) terms: compared absolutely
        assert!((eps - e).abs() <= 1e-12, "tick {k}: {eps} vs {e}");
    }
    let c = st.covariance();
    for i in 0..3 {
        assert!(
            (st.theta()[i] - th[i]).abs() < 1e-10,
            "{:?} vs {th:?}",
            st.theta()
        );
        for j in 0..3 {
            assert_eq!(c[i][j], c[j][i]);
            assert!(
                (c[i][j] - p[i][j]).abs() < 1e-10 * p[i][i].abs(),
                "{c:?} vs {p:?}"
            );
        }
    }
}
