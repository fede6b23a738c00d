//! The DCF paper's design values (Section III-B) against our design, and the internal
//! consistency of the factorization and the closed forms (eqs. 5, 7, 9–10, 25–27, 35).
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use afc_core::Complex;
use dcf::design::*;
use nalgebra::DMatrix;

fn design() -> TwoDofDesign {
    TwoDofDesign::paper().unwrap()
}

/// Relative difference of two complex numbers.
fn rel(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

/// Log grid 1 Hz – 10 kHz, 10 points per decade (excludes s = 0, a plant pole).
fn grid() -> Vec<f64> {
    (0..=40).map(|i| 10f64.powf(f64::from(i) / 10.0)).collect()
}

/// "make the LM loop … a bandwidth of 30 … Hz … the PA with 60 … Hz": the A − BF pole pairs
/// have natural frequencies 30.2 and 60.0 Hz, within the ±1 Hz the printed 2–3 digit gains allow.
#[test]
fn state_feedback_poles_are_30_and_60_hz() {
    let p = design().state_feedback_poles_hz();
    assert_eq!(p.len(), 4);
    assert!(
        (p[0] - 30.0).abs() < 1.0 && (p[1] - 30.0).abs() < 1.0,
        "{p:?}"
    );
    assert!(
        (p[2] - 60.0).abs() < 1.0 && (p[3] - 60.0).abs() < 1.0,
        "{p:?}"
    );
}

/// The coupled 4×4 observer: the per-block "200 / 250 Hz" targets become pole pairs at about
/// 208 and 238 Hz (the blocks share the one measurement y = y1 + y2). ±1 Hz.
#[test]
fn coupled_observer_poles_are_208_and_238_hz() {
    let mut f: Vec<f64> = design()
        .dcf()
        .observer_poles()
        .iter()
        .map(|z| z.norm() / core::f64::consts::TAU)
        .collect();
    f.sort_by(f64::total_cmp);
    assert!(
        (f[0] - 208.0).abs() < 1.0 && (f[3] - 238.0).abs() < 1.0,
        "{f:?}"
    );
    assert!(design().dcf().observer_poles().iter().all(|z| z.re < 0.0));
}

/// Eq. (5) holds to 1e-9 (entries are O(1)–O(10); f64 round-off of the 4×4 resolvents gives
/// ~1e-13) on 0–10 kHz every 5 Hz, including s = 0.
#[test]
fn bezout_identity_eq5_holds_to_1e9_from_0_to_10khz() {
    let d = design();
    let worst = (0..=2000)
        .map(|i| d.dcf().bezout_residual(jw(5.0 * f64::from(i))))
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst:e}");
}

/// Gains that do not stabilize are rejected with the offending eigenvalue: F₁ with the sign of
/// the damping gain flipped puts the LM pair at Re = +k1·2.2e-5/2 = +165 rad/s.
#[test]
fn unstable_state_feedback_is_rejected_naming_the_eigenvalue() {
    let e = TwoDofDesign::new(
        DisoPlant::paper(),
        [0.0024, -2.2e-5],
        PAPER_F2,
        PAPER_L,
        PAPER_ETA,
        PAPER_BETA,
        PAPER_GAMMA,
    )
    .unwrap_err();
    match e {
        DcfError::StateFeedbackNotHurwitz { re, .. } => assert!((re - 165.0).abs() < 1e-6, "{re}"),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("A - BF has the eigenvalue 165"));
}

/// An observer gain of zero leaves the plant poles (LM double integrator at 0) in A − LC.
#[test]
fn unstable_observer_is_rejected_naming_the_eigenvalue() {
    let e = TwoDofDesign::new(
        DisoPlant::paper(),
        PAPER_F1,
        PAPER_F2,
        [0.0; 4],
        PAPER_ETA,
        PAPER_BETA,
        PAPER_GAMMA,
    )
    .unwrap_err();
    assert!(
        matches!(e, DcfError::ObserverNotHurwitz { re, im } if re == 0.0 && im == 0.0),
        "{e:?}"
    );
    let g = DisoPlant::paper().state_space().unwrap();
    let e = Dcf::new(&g, &DMatrix::zeros(2, 3), design().l()).unwrap_err();
    assert!(matches!(e, DcfError::DimensionMismatch { what: "F", .. }));
}

/// Eq. (26) (closed form) equals G K₂ from eqs. (9)–(10); eq. (27) equals OL₁/OL₂; eq. (35)
/// equals N Q (eq. (12)); eq. (25) equals (X − NR) Ñ W. All to 1e-9 relative: the two sides
/// are different algebra over the same O(1) factors, so they agree to round-off.
#[test]
fn closed_forms_eq25_26_27_35_match_the_lumped_controller() {
    let d = design();
    for f in grid() {
        let s = jw(f);
        let l = d.loops(s);
        assert!(rel(d.ol_eq26(s), l.ol) < 1e-9, "eq26 at {f}");
        assert!(rel(d.gamma_eq27(s), l.gamma) < 1e-9, "eq27 at {f}");
        assert!(rel(d.tyr_eq35(s), l.tyr) < 1e-9, "eq35 at {f}");
        let fa = d.dcf().factors(s);
        let lag = (s * d.eta() + 1.0).powi(2);
        let w = Complex::new(0.05, 0.0) / (s * 0.0008 + 1.0);
        let eq25 = (Complex::new(1.0, 0.0) - 1.0 / lag) * fa.x[(0, 0)] * fa.nt[(0, 0)] * w;
        assert!(rel(eq25, l.tyd) < 1e-9, "eq25 at {f}");
    }
}

/// The closed loop of Fig. 1 with K₁, K₂ of eqs. (9)–(10) has T_yr = (1 − G K₂)⁻¹ G K₁ = N Q
/// (eq. (12), proved in the Appendix): checked numerically, 1e-9 relative.
#[test]
fn appendix_tyr_equals_nq() {
    let d = design();
    for f in grid() {
        let s = jw(f);
        let l = d.loops(s);
        let g = [d.plant().g1(s), d.plant().g2(s)];
        let gk1 = g[0] * l.k1[(0, 0)] + g[1] * l.k1[(1, 0)];
        let tyr = gk1 / (Complex::new(1.0, 0.0) - l.ol);
        assert!(rel(tyr, l.tyr) < 1e-9, "{f}");
    }
}

/// "the DSA system achieves a PM of 54° at 146 Hz": ±3° and ±5 Hz (the printed gains have
/// 2–3 significant digits, which moves the crossover by a few Hz).
#[test]
fn dsa_phase_margin_is_54_deg_at_146_hz() {
    let m = design().dsa_margins();
    assert!(
        (m.phase_margin_deg - 54.0).abs() < 3.0,
        "{}",
        m.phase_margin_deg
    );
    let fc = m.gain_crossover_hz.unwrap();
    assert!((fc - 146.0).abs() < 5.0, "{fc}");
    // "a GM of ∞": no phase crossover above the gain crossover (the one below it, where
    // |L| > 1, is the conditional-stability crossing of the double integrator).
    assert!(m
        .phase_crossovers
        .iter()
        .all(|c| c.freq_hz < fc && c.margin < 0.0));
}

/// "the LM loop whose PM is only 13° at 84 Hz": ±3°, ±5 Hz.
#[test]
fn lm_only_phase_margin_is_13_deg_at_84_hz() {
    let m = design().lm_margins();
    assert!(
        (m.phase_margin_deg - 13.0).abs() < 3.0,
        "{}",
        m.phase_margin_deg
    );
    assert!((m.gain_crossover_hz.unwrap() - 84.0).abs() < 5.0);
}

/// "β = 0.8, which achieves a PM of 102° for Γ": ±3°.
#[test]
fn gamma_phase_margin_is_102_deg() {
    let m = design().gamma_margins();
    assert!(
        (m.phase_margin_deg - 102.0).abs() < 3.0,
        "{}",
        m.phase_margin_deg
    );
}

/// Eq. (36) with the paper's γ = 0.5: ‖T_yr‖∞ ≤ 1.067; and T_yr(0) = 1 (eq. (32)).
#[test]
fn tyr_peak_meets_eq36_with_gamma_half() {
    let d = design();
    let (peak, _) = d.tyr_peak();
    assert!(peak <= 1.067, "{peak}");
    assert!(rel(d.tyr_eq35(Complex::new(0.0, 0.0)), Complex::new(1.0, 0.0)) < 1e-12);
}

/// Eq. (37) with γ = 0.5 for a 15 µm step (the PA range): peak |u₂| ≤ 5 V.
#[test]
fn u2_peak_for_15um_step_meets_eq37() {
    let p = design().u2_step_peak(15.0).unwrap();
    assert!(p <= 5.0 && p > 0.5 * 15.0 / design().n_dc(1) * 0.999, "{p}");
}

/// The γ search returns a γ that meets (36)–(37), a slightly larger γ violates one of them,
/// and the paper's γ = 0.5 is feasible (so the search's γ ≥ 0.5).
#[test]
fn gamma_search_maximizes_gamma_under_eqs_36_37() {
    let d = design();
    let g = d.gamma_search(1.067, 5.0, 15.0).unwrap().unwrap();
    assert!(g >= 0.5, "{g}");
    let ok = |g: f64| {
        let dd = d.with_gamma(g).unwrap();
        dd.tyr_peak().0 <= 1.067 && dd.u2_step_peak(15.0).unwrap() <= 5.0
    };
    assert!(ok(g));
    assert!(!ok((g + 2e-4).min(1.0)) || g == 1.0);
}

/// The observer-based realization (the controller state space with uᵃ = u) equals the lumped
/// K₁, K₂ of eqs. (9)–(10) to round-off (1e-8 relative; the 12-state resolvent at 1 Hz has
/// entries spanning ~1e8, so round-off reaches ~1e-10).
#[test]
fn observer_realization_equals_lumped_k1_k2() {
    let d = design();
    let ss = d.controller_state_space().unwrap();
    for f in grid() {
        let h = ss.response_matrix(core::f64::consts::TAU * f);
        let hu = h.view((0, 2), (2, 2)).into_owned();
        let m = (DMatrix::<Complex<f64>>::identity(2, 2) - hu)
            .try_inverse()
            .unwrap();
        let k1 = &m * h.view((0, 0), (2, 1));
        let k2 = &m * h.view((0, 1), (2, 1));
        let l = d.loops(jw(f));
        for i in 0..2 {
            assert!(rel(k1[(i, 0)], l.k1[(i, 0)]) < 1e-8, "K1[{i}] at {f}");
            assert!(rel(k2[(i, 0)], l.k2[(i, 0)]) < 1e-8, "K2[{i}] at {f}");
        }
    }
}

/// The run-time split form `s' = Φ s + (Φ + I) Γ w`, `u = C s + E w` has exactly the Tustin
/// transfer function `H(s = (2/T)(z − 1)/(z + 1))` of the controller state space (1e-8
/// relative, round-off of the 12×12 inverses).
#[test]
fn runtime_coefficients_are_the_tustin_discretization() {
    let d = design();
    let ts = 2e-4;
    let raw = d.runtime_coefficients(ts).unwrap();
    let ss = d.controller_state_space().unwrap();
    let n = dcf::runtime::STATES;
    let c = |v: f64| Complex::new(v, 0.0);
    let phi = DMatrix::from_fn(n, n, |i, j| c(raw.phi[i][j]));
    let gam = DMatrix::from_fn(n, 4, |i, j| c(raw.gamma[i][j]));
    let cm = DMatrix::from_fn(2, n, |i, j| c(raw.c[i][j]));
    let em = DMatrix::from_fn(2, 4, |i, j| c(raw.e[i][j]));
    let id = DMatrix::<Complex<f64>>::identity(n, n);
    for f in [1.0, 30.0, 146.0, 700.0, 2400.0] {
        let wt = core::f64::consts::TAU * f * ts;
        let z = Complex::from_polar(1.0, wt);
        let hd = &cm * (&id * z - &phi).try_inverse().unwrap() * (&phi + &id) * &gam + &em;
        let w_c = 2.0 / ts * (0.5 * wt).tan();
        let hc = ss.response_matrix(w_c);
        for i in 0..2 {
            for j in 0..4 {
                let (a, b) = (hd[(i, j)], hc[(i, j)]);
                assert!(
                    (a - b).norm() <= 1e-8 * b.norm().max(1e-6),
                    "({i},{j}) at {f}"
                );
            }
        }
    }
}

/// "Discretized by Tustin at 5 kHz this keeps PM ≈ 49°" (issue, independent recomputation):
/// the sampled loop (ZOH plant, Tustin controller) loses about 5° to the hold and the
/// warping; 49° ± 2°.
#[test]
fn sampled_loop_keeps_about_49_deg() {
    let m = design().discrete_margins(2e-4).unwrap();
    assert!(
        (m.phase_margin_deg - 49.0).abs() < 2.0,
        "{}",
        m.phase_margin_deg
    );
}

#[test]
fn invalid_design_parameters_are_rejected_by_name() {
    let p = DisoPlant::paper();
    let e = TwoDofDesign::new(p, PAPER_F1, PAPER_F2, PAPER_L, 6.4e-4, 1.5, 0.5).unwrap_err();
    assert_eq!(e.to_string(), "parameter 1.5 violates beta in [0, 1]");
    assert!(p.with_payload(0.0, 1.0).is_err());
    assert!(design().with_gamma(-0.1).is_err());
}
