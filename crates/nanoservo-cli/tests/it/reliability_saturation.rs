//! Item 3 of the reliability issue: saturation and wind-up, in the reproductions' closed loops.
//!
//! - AFC-DISO: the fine (upper) piezo's stroke cut from 20 µm to 5 µm (command limit
//!   `±(5/2)/|P_up(0)|`, `afc_core::miso::ActuatorChain::with_stroke`) for 10 s of the 10 Hz ±5 µm square
//!   wave, then lifted back to 20 µm (the controller's parameters swapped between ticks, its
//!   state kept).
//! - DCF: the PA input `u₂` limited to 1 V instead of 5 V on steps inside the PA range.

use crate::reliability_support::Loop;
use afc_core::miso::MisoController;
use dcf::design::{DisoPlant, TwoDofDesign};
use dcf::{DsaController, DsaState};
use diso_plant::presets::afc_diso as preset;
use diso_plant::presets::afc_diso::UPPER_STROKE_UM;
use papers::afc_diso::closed_loop::{
    controller, plant, square_wave, Ctl, Scheme, CRITERION_UM, HARMONICS_HZ, PERIOD,
};
use papers::afc_diso::{FS_HZ, TS};
use papers::dcf::{self as dcf_scn, DsaPlant};
use sim_harness::metrics::convergence_time;
use sim_harness::sim::simulate;

/// Stroke of the fine piezo during the saturation phase, µm.
const CUT_STROKE_UM: f64 = 5.0;
/// Ticks of each phase (10 s at 2 kHz).
const PHASE: usize = 20_000;

fn with_upper_stroke(ctl: &Ctl, stroke_um: f64) -> Box<Ctl> {
    let mut chains = ctl.chains().to_vec();
    chains[1] = chains[1]
        .with_stroke(stroke_um, preset::upper_piezo().dc_gain())
        .unwrap();
    Box::new(MisoController::new(&chains, *ctl.shared_bank(), ctl.shared_injection()).unwrap())
}

/// `ctl` with every channel of every bank limited to amplitude `max`
/// (`AfcBank::with_max_amplitude`).
fn with_max_amplitude(ctl: &Ctl, max: f64) -> Box<Ctl> {
    let chains: Vec<_> = ctl
        .chains()
        .iter()
        .map(|c| c.with_bank(c.bank().with_max_amplitude(max).unwrap(), c.injection()))
        .collect();
    let shared = ctl.shared_bank().with_max_amplitude(max).unwrap();
    Box::new(MisoController::new(&chains, shared, ctl.shared_injection()).unwrap())
}

fn max_amplitude(l: &Loop<f64>) -> f64 {
    l.coefficients()
        .iter()
        .fold(0.0, |m: f64, (p, q)| m.max(p.hypot(*q)))
}

/// What one saturation run measured.
struct SatRun {
    /// ticks with a clipped command during the saturated phase
    clipped: usize,
    /// largest channel amplitude `√(p² + q²)` of the unsaturated, converged loop (10 s)
    a_nominal: f64,
    /// largest channel amplitude at the end of each 10 s of the saturated phase
    a_every_10s: Vec<f64>,
    /// time after lifting until every harmonic is below 0.3 µm over a 1 s window, s
    recovery_s: Option<f64>,
}

/// The AFC-DISO loop of `scheme` with the fine stroke cut to 5 µm for `sat_s` seconds, then the
/// nominal 20 µm (controller parameters swapped, state kept), 10 s more. With `cap = Some(c)`
/// every channel of the running banks is limited to `c ×` the nominal converged amplitude
/// (`AfcBank::with_max_amplitude`).
fn saturation_run(scheme: Scheme, sat_s: usize, cap: Option<f64>) -> SatRun {
    let nominal = controller(scheme).unwrap();
    let mut p_ref = plant(0.0).unwrap();
    let mut c_ref = Loop::new(nominal.clone());
    simulate(
        &mut p_ref,
        1,
        |r, y, e, u| c_ref.process(r, y, e, u),
        1,
        |k, r| r[0] = square_wave(k),
        PHASE,
        TS,
    );
    let a_nominal = max_amplitude(&c_ref);
    let nominal = match cap {
        Some(c) => with_max_amplitude(&nominal, c * a_nominal),
        None => nominal,
    };
    let mut p = plant(0.0).unwrap();
    let mut c = Loop::new(with_upper_stroke(&nominal, CUT_STROKE_UM));
    let mut a_every_10s = Vec::new();
    for _ in 0..sat_s / 10 {
        simulate(
            &mut p,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |j, r| r[0] = square_wave(j),
            PHASE,
            TS,
        );
        let a = max_amplitude(&c);
        assert!(a.is_finite());
        a_every_10s.push(a);
    }
    let clipped = c.saturated_ticks();
    c.inner
        .set_controller(with_upper_stroke(&nominal, UPPER_STROKE_UM));
    let tr = simulate(
        &mut p,
        1,
        |r, y, e, u| c.process(r, y, e, u),
        1,
        |j, r| r[0] = square_wave(j),
        PHASE,
        TS,
    );
    let recovery_s = convergence_time(&tr.e[0], FS_HZ, &HARMONICS_HZ, CRITERION_UM, 2000, PERIOD);
    let r = SatRun {
        clipped,
        a_nominal,
        a_every_10s,
        recovery_s,
    };
    println!(
        "{} cap {cap:?}: {sat_s} s at fine stroke {CUT_STROKE_UM} µm, {} ticks clipped; max \
         AFC amplitude every 10 s {:.3?} (unsaturated {:.3}); recovery after lifting {:?} s",
        scheme.name(),
        r.clipped,
        r.a_every_10s,
        r.a_nominal,
        r.recovery_s
    );
    r
}

/// Bounded: the amplitude settles (its last two 10 s samples within 1 %) instead of growing
/// without bound, as a bank learning from an error the clipped actuator cannot remove would
/// (linear growth at `λ|e|/2` per tick: ~25 µm per 10 s for |e| ~ 1 µm, λ = 2.5e-3).
fn assert_bounded(r: &SatRun) {
    assert!(r.clipped > 0, "the 5 µm stroke never bound");
    let n = r.a_every_10s.len();
    let (a, b) = (r.a_every_10s[n - 2], r.a_every_10s[n - 1]);
    assert!(
        (b / a - 1.0).abs() <= 0.01,
        "amplitude still moving: {a} → {b}"
    );
}

/// Previous scheme (Table 5), 10 s of saturation: bounded and recovered within 2 s.
#[test]
fn afc_diso_previous_fine_stroke_5um_10s_keeps_afc_bounded_and_recovers_within_2s() {
    let r = saturation_run(Scheme::Previous, 10, None);
    assert!(r.clipped > 0);
    assert!(r.recovery_s.unwrap() <= 2.0);
}

/// Previous scheme, 120 s of saturation: the shared bank (frozen on clipped ticks only)
/// plateaus at ~2.2× its unsaturated amplitude — bounded — but then needs more than 2 s to
/// recover. With every channel capped at 1.5× the unsaturated amplitude it recovers within
/// 2 s.
#[test]
fn afc_diso_previous_fine_stroke_5um_120s_bounded_and_with_amplitude_cap_recovers_within_2s() {
    let r = saturation_run(Scheme::Previous, 120, None);
    assert_bounded(&r);
    let capped = saturation_run(Scheme::Previous, 120, Some(1.5));
    assert_bounded(&capped);
    assert!(capped
        .a_every_10s
        .iter()
        .all(|&a| a <= 1.5 * capped.a_nominal * (1.0 + 1e-12)));
    assert!(capped.recovery_s.unwrap() <= 2.0);
}

/// Proposed scheme with our redesigned banks (before-notch injection), 120 s.
#[test]
fn afc_diso_proposed_redesigned_fine_stroke_5um_120s_bounded_and_recovers_within_2s() {
    let r = saturation_run(Scheme::ProposedRedesigned, 120, None);
    assert_bounded(&r);
    assert!(r.recovery_s.unwrap() <= 2.0);
}

/// The DSA controller as the loop's controller (measures `y = y₁ + y₂`).
struct Dsa {
    ctl: DsaController<f64>,
    st: DsaState<f64>,
}

impl Dsa {
    /// One tick of the loop, the controller of [`simulate`](sim_harness::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let o = self.ctl.process(&mut self.st, (r[0], y[0] + y[1]));
        e[0] = o.e;
        u[0] = o.u1;
        u[1] = o.u2;
    }
}

/// The DCF loop with `|u₂| ≤ 1 V` (instead of 5 V) on 5, 10 and 15 µm steps (the PA range,
/// handled by the 2-DOF controller) and a 15 µm step during which the half-sine shock of the
/// reproduction hits: `u₂` clips (checked), the applied inputs stay within their limits, the
/// error settles into ±1 µm (the reproduction's settling band) and ends within ±1e-3 µm of
/// the target after 0.5 s (no wind-up: the integral action of `K₂` lives only through the
/// loop `uᵃ = u`, which the saturation opens — module docs of `dcf::runtime`).
#[test]
fn dcf_u2_limited_to_1v_stays_stable_and_settles() {
    let design = TwoDofDesign::paper().unwrap();
    let mut raw = design.runtime_coefficients(dcf_scn::TS).unwrap();
    raw.u_max[1] = 1.0;
    let ctl = DsaController::new(&raw, dcf_scn::ENTER_UM, dcf_scn::LEAVE_UM).unwrap();
    let n = (0.5 / dcf_scn::TS).round() as usize;
    for (step, shock) in [
        (5.0, None),
        (10.0, None),
        (15.0, None),
        (15.0, Some(dcf_scn::SHOCK_T0)),
    ] {
        let mut p = DsaPlant::new(&DisoPlant::paper(), shock).unwrap();
        let mut c = Dsa {
            ctl,
            st: DsaState::default(),
        };
        let tr = simulate(
            &mut p,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |_, r| r[0] = step,
            n,
            dcf_scn::TS,
        );
        let clipped = tr.u[1]
            .iter()
            .filter(|u| (u.abs() - 1.0).abs() < 1e-12)
            .count();
        let peak_u1 = tr.u[0].iter().fold(0.0_f64, |m, u| m.max(u.abs()));
        let settle = dcf_scn::settling_time(&tr, 1.0);
        let last = *tr.e[0].last().unwrap();
        println!(
            "DCF step {step} µm, shock {shock:?}: u2 clipped {clipped} ticks, peak |u1| \
             {peak_u1:.3} V, settling (±1 µm) {settle:?} s, final e {last:.2e} µm"
        );
        assert!(tr.u[1].iter().all(|u| u.abs() <= 1.0) && peak_u1 <= 1.0);
        assert!(tr.e[0].iter().all(|e| e.is_finite()));
        if step > 5.0 {
            assert!(
                clipped > 0,
                "u2 never reached its 1 V limit for the {step} µm step"
            );
        }
        assert!(settle.is_some(), "did not settle into ±1 µm");
        assert!(last.abs() < 1e-3, "final error {last} µm");
    }
}
