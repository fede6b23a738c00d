//! The run-time DSA controller (2-DOF + PTOS + mode switch) against the exact plant: linear
//! agreement with an independent sampled-loop model, the paper's specifications (Section
//! III-B), saturation with the applied input, the bumpless hand-over, f32, non-finite samples.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use dcf::design::{half_sine_shock, DisoPlant, ExactPlant, TwoDofDesign};
use dcf::{DsaController, DsaState, Mode, RuntimeError};
use diso_plant::c2d;
use nalgebra::{DMatrix, DVector};

const TS: f64 = 2e-4;

fn controller(enter: f64, leave: f64) -> DsaController<f64> {
    let raw = TwoDofDesign::paper()
        .unwrap()
        .runtime_coefficients(TS)
        .unwrap();
    DsaController::new(&raw, enter, leave).unwrap()
}

struct Run {
    y: Vec<f64>,
    y2: Vec<f64>,
    u1: Vec<f64>,
    u2: Vec<f64>,
    e: Vec<f64>,
    modes: Vec<Mode>,
}

fn run<F: afc_core::Sample>(
    ctl: &DsaController<F>,
    plant: &DisoPlant,
    step: f64,
    n: usize,
    shock_t0: Option<f64>,
    corrupt: impl Fn(usize, f64) -> f64,
) -> Run {
    let mut g = ExactPlant::new(plant, TS, 20).unwrap();
    let mut st = DsaState::<F>::default();
    let mut out = Run {
        y: vec![],
        y2: vec![],
        u1: vec![],
        u2: vec![],
        e: vec![],
        modes: vec![],
    };
    for k in 0..n {
        let [y1, y2] = g.output();
        let y = y1 + y2;
        let o = ctl.process(
            &mut st,
            (F::from(step).unwrap(), F::from(corrupt(k, y)).unwrap()),
        );
        let (u1, u2) = (o.u1.to_f64().unwrap(), o.u2.to_f64().unwrap());
        out.y.push(y);
        out.y2.push(y2);
        out.u1.push(u1);
        out.u2.push(u2);
        out.e.push(step - y);
        out.modes.push(o.mode);
        g.update([u1, u2], |t| {
            shock_t0.map_or(0.0, |t0| half_sine_shock(t0, t))
        });
    }
    out
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Independent model of the sampled loop in mode b without saturation: ZOH plant
/// `x⁺ = A_d x + B_d u` and the controller's split form `s⁺ = Φ s + (Φ + I) Γ w`,
/// `u = (I − E_u)⁻¹ (C s + E_r r + E_y y)`, as one linear recursion. The tick must reproduce
/// it to round-off (1e-9 µm on a 5 µm step).
#[test]
fn tick_matches_an_independent_linear_sampled_loop() {
    let d = TwoDofDesign::paper().unwrap();
    let raw = d.runtime_coefficients(TS).unwrap();
    let gz = c2d::zoh(&d.plant().state_space().unwrap(), TS).unwrap();
    let n = dcf::runtime::STATES;
    let phi = DMatrix::from_fn(n, n, |i, j| raw.phi[i][j]);
    let gam = DMatrix::from_fn(n, 4, |i, j| raw.gamma[i][j]);
    let g2 = (&phi + DMatrix::identity(n, n)) * &gam;
    let cm = DMatrix::from_fn(2, n, |i, j| raw.c[i][j]);
    let em = DMatrix::from_fn(2, 4, |i, j| raw.e[i][j]);
    let eu = em.view((0, 2), (2, 2)).into_owned();
    let minv = (DMatrix::identity(2, 2) - eu).try_inverse().unwrap();
    let (mut xp, mut s) = (DVector::zeros(4), DVector::zeros(n));
    let r = 5.0;
    let mut ys = vec![];
    for _ in 0..500 {
        let y = (gz.c() * &xp)[0];
        ys.push(y);
        let u = &minv * (&cm * &s + em.column(0) * r + em.column(1) * y);
        let w = DVector::from_vec(vec![r, y, u[0], u[1]]);
        s = &phi * &s + &g2 * w;
        xp = gz.a() * &xp + gz.b() * &u;
    }
    let out = run(&controller(15.0, 20.0), &d.plant(), r, 500, None, |_, y| y);
    assert!(out.modes.iter().all(|m| *m == Mode::TwoDof));
    let worst = ys
        .iter()
        .zip(&out.y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst:e}");
}

/// Specifications 1)–3) of Section III-B for the steps inside the PA range (5, 15 µm):
/// overshoot < 1 µm, |u₁| ≤ 1 V and |u₂| ≤ 5 V without saturating, and the PA back at zero
/// at steady state (|y₂| < 1e-3 of the step after 0.3 s: the slowest closed-loop pole pair,
/// 30 Hz with ζ ≈ 0.87, has decayed by e^-49 by then, so only round-off remains).
#[test]
fn steps_in_pa_range_meet_the_section_3b_specifications() {
    let ctl = controller(15.0, 20.0);
    for step in [5.0, 15.0] {
        let o = run(&ctl, &DisoPlant::paper(), step, 1500, None, |_, y| y);
        let overshoot = o.y.iter().fold(f64::MIN, |m, y| m.max(*y)) - step;
        assert!(overshoot < 1.0, "{step}: {overshoot}");
        assert!(peak(&o.u1) < 1.0 && peak(&o.u2) < 5.0, "{step}");
        assert!(o.y2.last().unwrap().abs() < 1e-3 * step, "{step}");
        assert!(o.e.last().unwrap().abs() < 1e-6);
    }
}

/// Saturation of both inputs with the observer fed the applied input: a 60 µm step forced
/// into the 2-DOF controller (thresholds 1000 µm) drives u₂ into its 5 V limit; the applied
/// inputs never exceed the limits and the loop still settles to the target (no windup: every
/// controller state is a stable filter of (r, y, uᵃ)).
#[test]
fn saturated_two_dof_keeps_limits_and_settles() {
    let ctl = controller(1000.0, 1000.0);
    let o = run(&ctl, &DisoPlant::paper(), 60.0, 2000, None, |_, y| y);
    assert!(
        o.u2.iter().any(|u| (u.abs() - 5.0).abs() < 1e-12),
        "u2 never saturated"
    );
    assert!(peak(&o.u1) <= 1.0 && peak(&o.u2) <= 5.0);
    assert!(o.e.last().unwrap().abs() < 1e-3, "{}", o.e.last().unwrap());
}

/// The 1000 µm step (Fig. 10): PTOS with u₁ saturated, PA off (u₂ = 0) until |e| ≤ 15 µm,
/// then the 2-DOF controller; the PA never saturates and the target is reached.
#[test]
fn long_step_uses_saturated_ptos_then_hands_over() {
    let o = run(
        &controller(15.0, 20.0),
        &DisoPlant::paper(),
        1000.0,
        1500,
        None,
        |_, y| y,
    );
    let k = o.modes.iter().position(|m| *m == Mode::TwoDof).unwrap();
    assert!(o.e[k].abs() <= 15.0 && o.e[k - 1].abs() > 15.0);
    assert!(
        o.u1[..k].contains(&1.0),
        "u1 never saturated in the PTOS phase"
    );
    assert!(o.u2[..k].iter().all(|u| *u == 0.0));
    assert!(peak(&o.u2) < 5.0);
    assert!(
        o.modes[k..].iter().all(|m| *m == Mode::TwoDof),
        "chattering back to PTOS"
    );
    assert!(o.e.last().unwrap().abs() < 1e-3);
}

/// Bumpless hand-over: at the switch tick the LM input changes by no more than the largest
/// tick-to-tick change of the 20 PTOS ticks before it (the PTOS linear region is the 2-DOF
/// LM law up to h₁(x̂₁ − y) + R₁ε, see `runtime` docs), and u₂ starts at the value the 2-DOF
/// design gives a fresh step of the remaining error, `γ e/N₂(0)` plus the feedback terms,
/// well inside 5 V.
#[test]
fn handover_is_bumpless() {
    let o = run(
        &controller(15.0, 20.0),
        &DisoPlant::paper(),
        1000.0,
        600,
        None,
        |_, y| y,
    );
    let k = o.modes.iter().position(|m| *m == Mode::TwoDof).unwrap();
    let before = (k - 20..k)
        .map(|i| (o.u1[i] - o.u1[i - 1]).abs())
        .fold(0.0, f64::max);
    let jump = (o.u1[k] - o.u1[k - 1]).abs();
    assert!(jump <= before, "jump {jump} vs {before}");
    let d = TwoDofDesign::paper().unwrap();
    let fresh = 0.5 * o.e[k] / d.n_dc(1);
    assert!(
        o.u2[k].abs() < 5.0 && o.u2[k].signum() == fresh.signum(),
        "{} vs {fresh}",
        o.u2[k]
    );
}

/// f32 run time against f64 on the 15 µm step: f32 rounding (6e-8 relative) of the 12-state
/// recursion with poles near z = 0.96 keeps the outputs within 0.01 µm of the f64 run.
#[test]
fn f32_controller_tracks_the_f64_one() {
    let raw = TwoDofDesign::paper()
        .unwrap()
        .runtime_coefficients(TS)
        .unwrap();
    let c32 = DsaController::<f32>::new(&raw, 15.0, 20.0).unwrap();
    let a = run(
        &controller(15.0, 20.0),
        &DisoPlant::paper(),
        15.0,
        1000,
        None,
        |_, y| y,
    );
    let b = run(&c32, &DisoPlant::paper(), 15.0, 1000, None, |_, y| y);
    let worst =
        a.y.iter()
            .zip(&b.y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
    assert!(worst < 0.01, "{worst}");
}

/// A NaN measurement for 5 ticks (and an infinite one) is replaced by the observer's
/// prediction: no state is poisoned, the outputs stay finite and within limits, and the
/// response stays within 1e-3 µm of the clean one (the model is exact here, so a blind tick
/// differs from a measured one only through `u_k ≈ u_{k−1}` in the prediction, a change of
/// ~1e-4 V per tick 40 ms into a 5 µm step).
#[test]
fn non_finite_measurements_do_not_poison_the_state() {
    let ctl = controller(15.0, 20.0);
    let clean = run(&ctl, &DisoPlant::paper(), 5.0, 1500, None, |_, y| y);
    let bad = run(&ctl, &DisoPlant::paper(), 5.0, 1500, None, |k, y| match k {
        200..=204 => f64::NAN,
        205 => f64::INFINITY,
        _ => y,
    });
    assert!(bad.u1.iter().chain(&bad.u2).all(|u| u.is_finite()));
    assert!(peak(&bad.u1) <= 1.0 && peak(&bad.u2) <= 5.0);
    let maxdev = bad
        .y
        .iter()
        .zip(&clean.y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(maxdev < 1e-3, "{maxdev}");
    // a non-finite reference holds the last finite one
    let mut st = DsaState::default();
    let o1 = ctl.process(&mut st, (5.0, 0.0));
    let mut st2 = DsaState::default();
    let o2 = ctl.process(&mut st2, (5.0, 0.0));
    let o3 = ctl.process(&mut st2, (f64::NAN, 0.0));
    let o4 = ctl.process(&mut st, (5.0, 0.0));
    assert_eq!(o1, o2);
    assert_eq!(o3, o4);
}

/// Shock (Fig. 9): with the PA the peak error is at least 3× smaller than with the LM alone.
#[test]
fn shock_peak_error_is_3x_smaller_with_the_pa() {
    let ctl = controller(15.0, 20.0);
    let dsa = run(&ctl, &DisoPlant::paper(), 5.0, 1000, Some(0.1), |_, y| y);
    let ss = run(
        &ctl.single_stage(),
        &DisoPlant::paper(),
        5.0,
        1000,
        Some(0.1),
        |_, y| y,
    );
    let (a, b) = (peak(&dsa.e[500..]), peak(&ss.e[500..]));
    assert!(b >= 3.0 * a, "{a} vs {b}");
    assert!(ss.modes.iter().all(|m| *m == Mode::Ptos) && ss.u2.iter().all(|u| *u == 0.0));
}

#[test]
fn construction_errors_name_the_rule() {
    let d = TwoDofDesign::paper().unwrap();
    let mut raw = d.runtime_coefficients(TS).unwrap();
    let e = DsaController::<f64>::new(&raw, 15.0, 10.0).unwrap_err();
    assert!(matches!(
        e,
        RuntimeError::InvalidParameter {
            what: "leave threshold >= enter threshold",
            ..
        }
    ));
    raw.e[1][3] = 1.5;
    let e = DsaController::<f64>::new(&raw, 15.0, 20.0).unwrap_err();
    assert!(matches!(e, RuntimeError::AlgebraicLoop { norm } if norm >= 1.5));
    raw.phi[3][4] = f64::NAN;
    let e = DsaController::<f64>::new(&raw, 15.0, 20.0).unwrap_err();
    assert_eq!(e.to_string(), "coefficient phi[3][4] is not finite");
    let mut raw = d.runtime_coefficients(TS).unwrap();
    raw.phi[0][0] = 1e300;
    assert!(matches!(
        DsaController::<f32>::new(&raw, 15.0, 20.0),
        Err(RuntimeError::NotRepresentable { .. })
    ));
}
