//! Item 5 of the reliability issue: each paper's closed loop with the run-time controller in
//! `f64` and in `f32` (coefficients designed in `f64`, rounded to `f32`; the plant is `f64`
//! physics in both), steady-state figures side by side. Every tolerance is argued before the
//! run; where `f32` cannot meet a figure the test says which and why.

use crate::reliability_support::{harmonics, hyst_setup, to_f32, Adaptive, Loop};
use afc_core::hysteresis_compensator::{
    ChCoefficients, HysteresisCompensator, HysteresisCompensatorState,
};
use dcf::design::{DisoPlant, TwoDofDesign};
use dcf::{DsaController, DsaState};
use papers::afc_diso::closed_loop::{controller, plant, square_wave, Scheme, N_TICKS};
use papers::afc_diso::TS;
use papers::dcf::{self as dcf_scn, DsaPlant};
use sim_harness::metrics::std_dev;
use sim_harness::sim::{simulate, Trace};
use sim_harness::stages::hysteresis::{set_reference, HysteresisPlant};

fn afc_run<F: afc_core::Sample>(ctl: Box<sim_harness::run::SimController<F>>) -> Trace {
    let mut p = plant(0.0).unwrap();
    let mut c = Loop::new(ctl);
    simulate(
        &mut p,
        1,
        |r, y, e, u| c.process(r, y, e, u),
        1,
        |k, r| r[0] = square_wave(k),
        N_TICKS,
        TS,
    )
}

/// AFC-DISO (Tables 5–7): the 60 s square-wave run of the reproduction, previous scheme and
/// our redesigned proposed scheme. Figures: the 21 error harmonics over the last second and
/// σ(y_lp), σ(y_up), σ(y_tp) over the last 5 s. Tolerance on every harmonic `1e-3 µm` (the
/// issue's example): `f32` rounds `e` (≤ 5 µm) by `3e-7 µm` and the AFC coefficients by
/// `≈ 2e-6 |p|` in steady state (random walk over the 800-tick AFC time constant, see
/// `soak_afc_diso.rs`), i.e. `≲ 1e-5 µm`; 1e-3 µm is 100× that and 1/300 of the 0.3 µm
/// criterion. On σ: relative `1e-4` (σ of a ±5 µm motion moved by errors `≲ 1e-5 µm`, a
/// relative `2e-6`, with 50× margin).
#[test]
fn afc_diso_f32_matches_f64_harmonics_within_1e_3_um_and_sigma_within_1e_4() {
    for scheme in [Scheme::Previous, Scheme::ProposedRedesigned] {
        let c64 = controller(scheme).unwrap();
        let t32 = afc_run(to_f32(&c64));
        let t64 = afc_run(c64);
        let n = t64.len();
        let (h64, h32) = (
            harmonics(&t64.e[0][n - 2000..]),
            harmonics(&t32.e[0][n - 2000..]),
        );
        let dh = h64
            .iter()
            .zip(&h32)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let sig = |t: &Trace| {
            let w = n - 10_000;
            let tp: Vec<f64> = (w..n).map(|k| t.y[0][k] + t.y[1][k]).collect();
            [std_dev(&t.y[0][w..]), std_dev(&t.y[1][w..]), std_dev(&tp)]
        };
        let (s64, s32) = (sig(&t64), sig(&t32));
        let ds = s64
            .iter()
            .zip(&s32)
            .fold(0.0_f64, |m, (a, b)| m.max((a / b - 1.0).abs()));
        println!(
            "{}: max harmonic f64 {:.3e} µm, f32 {:.3e} µm, max |Δ| {dh:.3e} µm; σ f64 {s64:.4?} \
             f32 {s32:.4?} µm, max relative Δ {ds:.2e}",
            scheme.name(),
            h64.iter().fold(0.0_f64, |m, v| m.max(*v)),
            h32.iter().fold(0.0_f64, |m, v| m.max(*v)),
        );
        assert!(dh <= 1e-3, "{}: {dh}", scheme.name());
        assert!(ds <= 1e-4, "{}: {ds}", scheme.name());
    }
}

/// The compensator alone (no identification) on the plant it was designed for.
struct Comp<F: afc_core::Sample> {
    comp: HysteresisCompensator<F>,
    state: HysteresisCompensatorState<F>,
    r_prev: f64,
}

impl<F: afc_core::Sample> Comp<F> {
    /// One tick of the loop, the controller of [`simulate`](sim_harness::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        u[0] = self
            .comp
            .process(&mut self.state, F::from(r[0]).unwrap())
            .to_f64()
            .unwrap();
        e[0] = self.r_prev - y[0];
        self.r_prev = r[0];
    }
}

fn matched_error<F: afc_core::Sample>() -> f64 {
    let row = 2;
    let setup = hyst_setup();
    let r = set_reference(&setup, row).unwrap();
    let [a, b, g] = hysteresis::TABLE_I[row].theta;
    let f = |x: f64| F::from(x).unwrap();
    let mut c = Comp {
        comp: HysteresisCompensator::new(ChCoefficients::from_ch(f(a), f(b), f(g)).unwrap()),
        state: HysteresisCompensatorState::new(F::zero()),
        r_prev: 0.0,
    };
    let mut p = HysteresisPlant::new(hysteresis::TABLE_I[row].params().unwrap());
    let n = r.len();
    let tr = simulate(
        &mut p,
        1,
        |r, y, e, u| c.process(r, y, e, u),
        1,
        |k, v| v[0] = r.at(k),
        setup.stationary_periods.unwrap() * n,
        setup.ts,
    );
    tr.e[0][tr.len() - n..]
        .iter()
        .fold(0.0, |m: f64, e| m.max(e.abs()))
}

/// Hysteresis paper, Table II "matched" column (5 µm @ 5 Hz, compensator = plant): `f64` is
/// exact to the integrator (~1e-10 µm), `f32` is limited by rounding the parameters
/// (`2^-24` relative each) and the integrated `ŵ_h` (≈ 1.5 µm, ulp 1.2e-7 µm, accumulated
/// over a period of 10 000 steps as a random walk: `√1e4 · 6e-8 µm ≈ 6e-6 µm`); the bound
/// `1e-4 µm` is 1/50 of the 5 nm sensor noise and ~15× that estimate.
#[test]
fn hysteresis_matched_compensation_f32_error_below_1e_4_um() {
    let (e64, e32) = (matched_error::<f64>(), matched_error::<f32>());
    println!(
        "matched compensation, max |e| over the 9th period: f64 {e64:.3e} µm, f32 {e32:.3e} µm"
    );
    assert!(e64 < 1e-8);
    assert!(e32 < 1e-4, "{e32}");
}

fn adaptive_theta<F: afc_core::Sample + num_traits::FloatConst>(seconds: f64) -> ([f64; 3], f64) {
    let row = 2;
    let setup = hyst_setup();
    let r = set_reference(&setup, row).unwrap();
    let mut p = HysteresisPlant::new(hysteresis::TABLE_I[row].params().unwrap());
    let mut c = Adaptive::<F>::new();
    let periods = (seconds / (r.len() as f64 * setup.ts)).round() as usize;
    let mut e = 0.0;
    for _ in 0..periods {
        let tr = simulate(
            &mut p,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |k, v| v[0] = r.at(k),
            r.len(),
            setup.ts,
        );
        e = tr.e[0].iter().fold(0.0, |m: f64, x| m.max(x.abs()));
    }
    (c.theta(), e)
}

/// Hysteresis paper, adaptive loop (`hysteresis::AdaptiveCompensator`: regressor filters, RLS,
/// proposals every 50 ticks, compensator; 50 kHz, matched plant, 60 s): the figure is the
/// identification error `max_i |θ̂_i/θ_i − 1|` (criterion 1 %). With plain summation `f32`
/// could not match `f64` here: the RLS update `dθ̂ = P ε φ dt` at `dt = 2e-5 s` becomes smaller
/// than half an `f32` ulp of `θ̂` once `P` has shrunk (β̂ ≈ 0.147 has an ulp of 1.5e-8), so β̂
/// stopped at 0.146714 (error 2.7e-3, 860× the `f64` error). The RLS now accumulates `θ̂` with
/// compensated (Kahan) summation, which keeps those increments. Asserted: the 1 % criterion,
/// and `f32` within 10× of `f64` (the stall was ≥ 10×; what remains is `f32` rounding of the
/// regressor and of `ε`, white, averaged by the RLS over its memory `1/λ` = 250 000 ticks, so
/// it is far below the `f64` convergence error after 60 s: observed 4.5e-6 vs 3.2e-6). The
/// residual tracking error then is that of matched `f32` compensation: bound `1e-4 µm`, the
/// bound (and reasoning) of the matched-compensation row above (observed 2.9e-6 µm).
#[test]
fn hysteresis_adaptive_f32_meets_1pct_and_tracks_f64_with_compensated_rls() {
    let truth = hysteresis::TABLE_I[2].params().unwrap();
    let (th64, e64) = adaptive_theta::<f64>(60.0);
    let (th32, e32) = adaptive_theta::<f32>(60.0);
    let (r64, r32) = (truth.max_rel_error(th64), truth.max_rel_error(th32));
    println!(
        "adaptive 60 s: f64 θ̂ {th64:?} rel. error {r64:.3e}, max |e| {e64:.3e} µm; \
         f32 θ̂ {th32:?} rel. error {r32:.3e}, max |e| {e32:.3e} µm"
    );
    assert!(r32 < 0.01, "f32 misses the 1 % criterion: {r32}");
    assert!(
        r32 < 10.0 * r64,
        "f32 RLS stalls again (compensated summation lost?): {r32} vs {r64}"
    );
    assert!(e32 < 1e-4, "f32 adaptive tracking error {e32} µm");
}

struct Dsa<F: afc_core::Sample> {
    ctl: DsaController<F>,
    st: DsaState<F>,
}

impl<F: afc_core::Sample> Dsa<F> {
    /// One tick of the loop, the controller of [`simulate`](sim_harness::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let f = |x: f64| F::from(x).unwrap();
        let o = self.ctl.process(&mut self.st, (f(r[0]), f(y[0] + y[1])));
        e[0] = r[0] - (y[0] + y[1]);
        u[0] = o.u1.to_f64().unwrap();
        u[1] = o.u2.to_f64().unwrap();
    }
}

fn dcf_step<F: afc_core::Sample>(step: f64) -> Trace {
    let raw = TwoDofDesign::paper()
        .unwrap()
        .runtime_coefficients(dcf_scn::TS)
        .unwrap();
    let f = |x: f64| F::from(x).unwrap();
    let ctl = DsaController::<F>::new(&raw, f(dcf_scn::ENTER_UM), f(dcf_scn::LEAVE_UM)).unwrap();
    let mut p = DsaPlant::new(&DisoPlant::paper(), None).unwrap();
    let mut c = Dsa {
        ctl,
        st: DsaState::default(),
    };
    let n = (0.5 / dcf_scn::TS).round() as usize;
    simulate(
        &mut p,
        1,
        |r, y, e, u| c.process(r, y, e, u),
        1,
        |_, r| r[0] = step,
        n,
        dcf_scn::TS,
    )
}

/// DCF paper, Table 1: settling time (±1 µm) and cost `J` of the dual-stage steps. Tolerances:
/// settling time identical to the tick (an `f32` error in `y` of `≲ 1e-3 µm` cannot move a
/// crossing of ±1 µm by a 0.2 ms tick unless the error grazes the band edge), `J` within
/// relative `1e-4` (`J` integrates `e²` over the transient, where `f32` rounding is `≈ 1e-7`
/// relative), final error below `1e-3 µm` (1/1000 of the settling band). Where `f32` differs:
/// the final static error is ~1e-13 µm in `f64` but `1e-6 … 4e-4 µm` in `f32` (growing with the
/// step): the 12-state pre-state is rounded each tick and its slowest poles (close to `z = 1`)
/// amplify that rounding into a static offset of a few `1e-6` of the step; within the bound,
/// but not the `f64` figure.
#[test]
fn dcf_f32_matches_f64_settling_and_cost() {
    for step in dcf_scn::TABLE1_STEPS_UM {
        let (t64, t32) = (dcf_step::<f64>(step), dcf_step::<f32>(step));
        let (s64, s32) = (
            dcf_scn::settling_time(&t64, 1.0),
            dcf_scn::settling_time(&t32, 1.0),
        );
        let (j64, j32) = (dcf_scn::cost_j(&t64, 0.1), dcf_scn::cost_j(&t32, 0.1));
        let (f64_, f32_) = (*t64.e[0].last().unwrap(), *t32.e[0].last().unwrap());
        println!(
            "DCF {step} µm: settling f64 {s64:?} s, f32 {s32:?} s; J f64 {j64:.6e}, f32 {j32:.6e} \
             (rel Δ {:.1e}); final e f64 {f64_:.1e}, f32 {f32_:.1e} µm",
            (j32 / j64 - 1.0).abs()
        );
        assert_eq!(s64, s32, "{step} µm");
        assert!(
            (j32 / j64 - 1.0).abs() <= 1e-4,
            "{step} µm: J {j32} vs {j64}"
        );
        assert!(f64_.abs() < 1e-3 && f32_.abs() < 1e-3, "{step} µm");
    }
}
