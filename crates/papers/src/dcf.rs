//! Reproduction of the DCF paper (Zheng, Su, Fu, IEEE/ASME Trans. Mechatronics 2010):
//! the 2-DOF design of Section III-B (margins, Γ, T_yr), the switching control of III-C/D and
//! the experiments of Section IV (Table 1, Figs. 9–10) in simulation.
//!
//! The whole setup (plant, gains, η, β, γ, limits, thresholds, shock, payload, steps,
//! durations, metrics) is `scenarios/dcf.toml` ([`PAPER_FILE`], loaded through
//! [`crate::paper_files::load`]) and is designed by [`sim_harness::sections::dual_stage::design`],
//! the path `nanoservo run scenarios/dcf.toml` uses. Only the paper's reported results
//! ([`TABLE1`], the "paper" column of the tables) are here.
//!
//! # What is simulated (values of the paper's file)
//! - **Plant**, exactly: `G₁ = k₁/s²`, `G₂ = k₂/(s² + a s + b)` and the shock filter
//!   `W = 0.05/(0.0008 s + 1)` into the LM input, as one 5-state continuous system advanced by
//!   its matrix exponential over `plant_substeps` sub-steps per tick
//!   ([`diso_plant::c2d::zoh`]): exact for the held commands; the shock `d(t)` is held over
//!   each 10 µs sub-step at its mid-point value.
//! - **Controller** at 5 kHz: [`dcf::DsaController`] (`f64`), the Tustin-discretized
//!   observer-based 2-DOF controller with the PTOS and the mode switch of Fig. 7, through the
//!   one simulation loop [`sim_harness::sim::simulate`] (no computational delay).
//! - **Steps** of Table 1 (5 … 100 µm) and 1000 µm; **J** = `Σ e² T` over the first 0.1 s
//!   (µm²·s, eq. (1) truncated as in Fig. 9(c)); **settling time** = the first time after
//!   which `|e| ≤ 1 µm` for the rest of a 0.2 s run (the paper's ±1 µm accuracy).
//! - **Shock** (Figs. 8–9): a 5 µm step at 0 and `d = sin(314 (t − t₀))` for 10 ms at
//!   `t₀ = 0.1 s`; peak `|e|` after `t₀`.
//! - **Single-stage baseline**: the same controller with the PA off (PTOS on the LM always).
//! - **Payload**: 1 kg on an LM of moving mass 5 kg (our assumption: the paper does not give
//!   it), `k₁ → k₁ m₀/(m₀ + 1)`; the controller is not redesigned.

use crate::{ReproductionError, ReproductionOutput};
use dcf::design::{jw, TwoDofDesign};
use dcf::Mode;
use report::staging::OutputError;
use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, opt_num, Table};
use serde::Serialize;
use sim_harness::scenario_file::dual_stage::DualStageSetup;
pub use sim_harness::scenario_file::dual_stage::StageKind as Stage;
use sim_harness::sections::dual_stage::{self as section, ms, pair_hz, peak};
pub use sim_harness::sections::dual_stage::{
    cost_j, peak_error_after, settling_time, DsaLoop, DsaPlant, DualStageDesign,
};
use sim_harness::sim::Trace;
use std::fmt::Write;

/// The paper's scenario file (`scenarios/dcf.toml`), the source of the whole setup.
pub const PAPER_FILE: &str = "dcf.toml";

// The paper's values for callers that need them as constants (tests): generated from
// `scenarios/dcf.toml` into `dcf::design` (crates/dcf/src/paper_data.rs); the reproduction
// itself reads the file.
/// Controller sample time, s (`1/sample_rate_hz`).
pub const TS: f64 = dcf::design::PAPER_TS_S;
/// Plant sub-steps per controller tick.
pub const SUBSTEPS: usize = dcf::design::PAPER_PLANT_SUBSTEPS;
/// PA-range threshold of Fig. 7, µm.
pub const ENTER_UM: f64 = dcf::design::PAPER_ENTER_UM;
/// Threshold to fall back to the PTOS (our hysteresis), µm.
pub const LEAVE_UM: f64 = dcf::design::PAPER_LEAVE_UM;
/// Assumed LM moving mass for the payload case, kg (not given in the paper).
pub const LM_MOVING_MASS_KG: f64 = dcf::design::PAPER_LM_MOVING_MASS_KG;
/// The payload of Table 1, kg.
pub const PAYLOAD_KG: f64 = dcf::design::PAPER_PAYLOAD_KG;
/// Table 1 steps, µm.
pub const TABLE1_STEPS_UM: [f64; 5] = dcf::design::PAPER_TABLE1_STEPS_UM;
/// Shock onset `t₀` of the shock run, s.
pub const SHOCK_T0: f64 = dcf::design::PAPER_SHOCK_T0_S;
/// Reference step of the shock run, µm.
pub const SHOCK_STEP_UM: f64 = dcf::design::PAPER_SHOCK_STEP_UM;

/// Table 1 as printed (the paper's reported results): (step µm, settle ms w/o load, w/ load,
/// J w/o load, J w/ load).
pub const TABLE1: [(f64, f64, f64, f64, f64); 5] = [
    (5.0, 15.0, 20.0, 0.13, 0.13),
    (15.0, 14.0, 15.0, 0.98, 0.98),
    (25.0, 22.0, 23.0, 6.63, 6.72),
    (50.0, 24.0, 25.0, 20.42, 20.79),
    (100.0, 25.0, 30.0, 70.37, 71.46),
];
/// CSV header (a contract).
pub const CSV_HEADER: &str = "t,r,y,y1,y2,u1,u2";

/// Loads `scenarios/dcf.toml` (with `overrides`, dotted paths) and designs its stage through
/// [`sim_harness::sections::dual_stage::design`], the path `nanoservo run` uses.
pub fn load_design(
    overrides: &[(String, toml::Value)],
) -> Result<DualStageDesign, ReproductionError> {
    let (s, src) = crate::paper_files::load(PAPER_FILE, overrides)?;
    let file = format!("scenarios/{PAPER_FILE}");
    let sec = s
        .dual_stage
        .as_ref()
        .ok_or(ReproductionError::DcfExpected("a [dual_stage] section"))?;
    Ok(section::design(&s, sec, &file, &src)?)
}

/// One row of the step table (JSON `steps[]`).
#[derive(Clone, Debug, Serialize)]
pub struct StepRow {
    /// Step size, µm.
    pub step_um: f64,
    /// DSA settling time (±1 µm), ms.
    pub settle_ms: Option<f64>,
    /// DSA J over 0.1 s, µm²·s.
    pub j: f64,
    /// Single-stage settling time, ms.
    pub single_stage_settle_ms: Option<f64>,
    /// Single-stage J, µm²·s.
    pub single_stage_j: f64,
    /// DSA J with the 1 kg payload, µm²·s.
    pub j_payload: f64,
    /// DSA settling time with the payload, ms.
    pub settle_ms_payload: Option<f64>,
    /// Peak |u₁|, V (DSA).
    pub u1_peak_v: f64,
    /// Peak |u₂|, V (DSA).
    pub u2_peak_v: f64,
    /// Paper's settling time w/o load, ms (Table 1).
    pub paper_settle_ms: f64,
    /// Paper's J w/o load (Table 1).
    pub paper_j: f64,
    /// Paper's J w/ load (Table 1).
    pub paper_j_payload: f64,
}

/// Shock peak errors (JSON `shock_peak_error_um`).
#[derive(Clone, Debug, Serialize)]
pub struct ShockPeaks {
    /// Dual stage, µm.
    pub dsa: f64,
    /// Single stage, µm.
    pub single_stage: f64,
}

/// The 1000 µm step (switching control, Fig. 10).
#[derive(Clone, Debug, Serialize)]
pub struct LongStep {
    /// Step, µm.
    pub step_um: f64,
    /// DSA settling time (±1 µm), ms.
    pub settle_ms: Option<f64>,
    /// Single-stage settling time, ms.
    pub single_stage_settle_ms: Option<f64>,
    /// Time of the hand-over to the 2-DOF controller (Fig. 10(a): "t = 0.02 s"), ms.
    pub handover_ms: Option<f64>,
    /// Fraction of the PTOS-phase ticks with `|u₁| = ū₁` (saturated).
    pub ptos_u1_saturated_fraction: f64,
    /// Peak `|u₂|`, V (must stay below 5 V).
    pub u2_peak_v: f64,
    /// `|e|` at the end of the run, µm.
    pub final_error_um: f64,
    /// Mode switches during the run.
    pub mode_switches: usize,
}

/// Everything the reproduction computes (the JSON object).
#[derive(Clone, Debug, Serialize)]
pub struct DcfResults {
    /// Natural frequencies of the `A − BF` pole pairs, Hz (paper: 30, 60).
    pub state_feedback_poles_hz: Vec<f64>,
    /// Natural frequencies of the `A − LC` pole pairs, Hz.
    pub observer_poles_hz: Vec<f64>,
    /// Largest Bezout residual of eq. (5) over 0–10 kHz.
    pub bezout_max_residual: f64,
    /// DSA loop PM (continuous design), deg (paper 54).
    pub dsa_phase_margin_deg: f64,
    /// DSA gain crossover, Hz (paper 146).
    pub dsa_crossover_hz: Option<f64>,
    /// DSA GM above the crossover: `None` = no phase crossover above it (paper: ∞).
    pub dsa_gain_margin_above_crossover_db: Option<f64>,
    /// PM of the sampled loop (ZOH plant, Tustin controller, 5 kHz), deg.
    pub dsa_discrete_phase_margin_deg: f64,
    /// Its gain crossover, Hz.
    pub dsa_discrete_crossover_hz: Option<f64>,
    /// LM-only loop PM, deg (paper 13).
    pub lm_phase_margin_deg: f64,
    /// LM-only crossover, Hz (paper 84).
    pub lm_crossover_hz: Option<f64>,
    /// Γ PM, deg (paper 102).
    pub gamma_phase_margin_deg: f64,
    /// Γ crossover (hand-off frequency), Hz.
    pub gamma_crossover_hz: Option<f64>,
    /// `‖T_yr‖∞` with γ = 0.5 (bound 1.067).
    pub tyr_peak: f64,
    /// Peak |u₂| of the simulated 15 µm step, V (bound 5).
    pub u2_peak_15um_v: f64,
    /// Peak |u₂| of the ideal LTI 15 µm step response `D₂Q₂ r`, V.
    pub u2_peak_15um_design_v: f64,
    /// γ search of eqs. (36)–(37) (paper: 0.5).
    pub gamma_search: Option<f64>,
    /// Table 1 steps.
    pub steps: Vec<StepRow>,
    /// Shock peak errors.
    pub shock_peak_error_um: ShockPeaks,
    /// The 1000 µm step.
    pub step_1000um: LongStep,
    /// Assumed LM moving mass for the payload case, kg.
    pub payload_moving_mass_kg: f64,
}

/// Runs everything on the paper's file; also returns the traces for `--out`.
pub fn compute() -> Result<(DcfResults, Vec<(String, Trace)>), ReproductionError> {
    compute_from(&load_design(&[])?)
}

/// Runs everything on a designed stage (its `[dual_stage.experiments]`, `gamma_search` and
/// `payload` are required).
pub fn compute_from(
    dd: &DualStageDesign,
) -> Result<(DcfResults, Vec<(String, Trace)>), ReproductionError> {
    let st = &dd.setup;
    let ex = st
        .experiments
        .as_ref()
        .ok_or(ReproductionError::DcfExpected("[dual_stage.experiments]"))?;
    let (tyr_max, search_step) = st
        .gamma_search
        .ok_or(ReproductionError::DcfExpected("[dual_stage.gamma_search]"))?;
    let (_, moving_mass) = st
        .payload
        .ok_or(ReproductionError::DcfExpected("[dual_stage.payload]"))?;
    let payload = dd
        .payload_plant
        .ok_or(ReproductionError::DcfExpected("[dual_stage.payload]"))?;
    let d = &dd.design;
    let plant = dd.plant;
    let sf = pair_hz(&d.dcf().state_feedback_poles());
    let ob = pair_hz(&d.dcf().observer_poles());
    let bezout = (0..=2000)
        .map(|i| d.dcf().bezout_residual(jw(5.0 * f64::from(i))))
        .fold(0.0, f64::max);
    let m = d.dsa_margins();
    let gm_above = section::gain_margin_above_crossover(&m);
    let md = d.discrete_margins(st.ts)?;
    let lm = d.lm_margins();
    let gm = d.gamma_margins();
    let gamma_search = d.gamma_search(tyr_max, st.u_max[1], search_step)?;
    let u2_design = d.u2_step_peak(search_step)?;
    let (jh, band) = (st.j_horizon_s, st.settle_band_um);

    let mut traces = Vec::new();
    let mut steps = Vec::new();
    let mut u2_15 = 0.0;
    for &s in &ex.table1_steps_um {
        let (dsa, _) = dd.run_step(&plant, Stage::Dual, s, None)?;
        let (ss, _) = dd.run_step(&plant, Stage::Single, s, None)?;
        let (pl, _) = dd.run_step(&payload, Stage::Dual, s, None)?;
        if s == search_step {
            u2_15 = peak(&dsa.u[1]);
        }
        let paper = TABLE1.iter().copied().find(|row| row.0 == s).unwrap_or((
            s,
            f64::NAN,
            f64::NAN,
            f64::NAN,
            f64::NAN,
        ));
        steps.push(StepRow {
            step_um: s,
            settle_ms: ms(settling_time(&dsa, band)),
            j: cost_j(&dsa, jh),
            single_stage_settle_ms: ms(settling_time(&ss, band)),
            single_stage_j: cost_j(&ss, jh),
            j_payload: cost_j(&pl, jh),
            settle_ms_payload: ms(settling_time(&pl, band)),
            u1_peak_v: peak(&dsa.u[0]),
            u2_peak_v: peak(&dsa.u[1]),
            paper_settle_ms: paper.1,
            paper_j: paper.3,
            paper_j_payload: paper.4,
        });
        traces.push((format!("step_{s}um_dsa"), dsa));
        traces.push((format!("step_{s}um_single"), ss));
        traces.push((format!("step_{s}um_payload"), pl));
    }

    let t0 = ex.shock_t0_s;
    let (sh_d, _) = dd.run_step(&plant, Stage::Dual, ex.shock_step_um, Some(t0))?;
    let (sh_s, _) = dd.run_step(&plant, Stage::Single, ex.shock_step_um, Some(t0))?;
    let shock = ShockPeaks {
        dsa: peak_error_after(&sh_d, t0),
        single_stage: peak_error_after(&sh_s, t0),
    };
    traces.push(("shock_dsa".into(), sh_d));
    traces.push(("shock_single".into(), sh_s));

    let (long, modes) = dd.run_step(&plant, Stage::Dual, ex.long_step_um, None)?;
    let (long_s, _) = dd.run_step(&plant, Stage::Single, ex.long_step_um, None)?;
    let handover = modes.iter().position(|m| *m == Mode::TwoDof);
    let ptos_ticks: Vec<usize> = (0..handover.unwrap_or(modes.len())).collect();
    let sat = ptos_ticks
        .iter()
        .filter(|&&k| long.u[0][k].abs() >= st.u_max[0] - 1e-12)
        .count();
    let step_1000um = LongStep {
        step_um: ex.long_step_um,
        settle_ms: ms(settling_time(&long, band)),
        single_stage_settle_ms: ms(settling_time(&long_s, band)),
        handover_ms: ms(handover.map(|k| long.t(k))),
        ptos_u1_saturated_fraction: sat as f64 / ptos_ticks.len().max(1) as f64,
        u2_peak_v: peak(&long.u[1]),
        final_error_um: long.e[0].last().map_or(f64::NAN, |v| v.abs()),
        mode_switches: section::mode_switches(&modes),
    };
    traces.push(("step_1000um_dsa".into(), long));
    traces.push(("step_1000um_single".into(), long_s));

    Ok((
        DcfResults {
            state_feedback_poles_hz: sf,
            observer_poles_hz: ob,
            bezout_max_residual: bezout,
            dsa_phase_margin_deg: m.phase_margin_deg,
            dsa_crossover_hz: m.gain_crossover_hz,
            dsa_gain_margin_above_crossover_db: gm_above,
            dsa_discrete_phase_margin_deg: md.phase_margin_deg,
            dsa_discrete_crossover_hz: md.gain_crossover_hz,
            lm_phase_margin_deg: lm.phase_margin_deg,
            lm_crossover_hz: lm.gain_crossover_hz,
            gamma_phase_margin_deg: gm.phase_margin_deg,
            gamma_crossover_hz: gm.gain_crossover_hz,
            tyr_peak: d.tyr_peak().0,
            u2_peak_15um_v: u2_15,
            u2_peak_15um_design_v: u2_design,
            gamma_search,
            steps,
            shock_peak_error_um: shock,
            step_1000um,
            payload_moving_mass_kg: moving_mass,
        },
        traces,
    ))
}

/// The human-readable report (`st`: the setup the results were computed from).
pub fn render(r: &DcfResults, st: &DualStageSetup) -> String {
    let mut t = Table::new(["quantity", "paper", "ours"])
        .title("DCF paper, Section III-B: design (continuous unless noted)");
    let list = |v: &[f64]| v.iter().map(|f| num(*f, 1)).collect::<Vec<_>>().join(", ");
    t.row([
        "A-BF poles [Hz]".to_string(),
        "30, 60".into(),
        list(&r.state_feedback_poles_hz),
    ]);
    t.row([
        "A-LC poles [Hz]".to_string(),
        "200, 250 (per block)".into(),
        list(&r.observer_poles_hz),
    ]);
    t.row([
        "Bezout residual eq. (5), 0-10 kHz".to_string(),
        "0".into(),
        format!("{:.1e}", r.bezout_max_residual),
    ]);
    t.row([
        "DSA PM [deg] at crossover [Hz]".to_string(),
        "54 at 146".into(),
        format!(
            "{} at {}",
            num(r.dsa_phase_margin_deg, 1),
            opt_num(r.dsa_crossover_hz, 1)
        ),
    ]);
    t.row([
        "DSA GM above crossover [dB]".to_string(),
        "inf".into(),
        opt_num(r.dsa_gain_margin_above_crossover_db, 1).replace('-', "inf"),
    ]);
    t.row([
        "DSA PM sampled (ZOH plant, Tustin K, 5 kHz)".to_string(),
        "-".into(),
        format!(
            "{} at {}",
            num(r.dsa_discrete_phase_margin_deg, 1),
            opt_num(r.dsa_discrete_crossover_hz, 1)
        ),
    ]);
    t.row([
        "LM-only PM [deg] at crossover [Hz]".to_string(),
        "13 at 84".into(),
        format!(
            "{} at {}",
            num(r.lm_phase_margin_deg, 1),
            opt_num(r.lm_crossover_hz, 1)
        ),
    ]);
    t.row([
        "Gamma PM [deg] (hand-off [Hz])".to_string(),
        "102".into(),
        format!(
            "{} ({})",
            num(r.gamma_phase_margin_deg, 1),
            opt_num(r.gamma_crossover_hz, 1)
        ),
    ]);
    t.row([
        format!("||T_yr||inf, gamma = {}", st.gamma),
        "<= 1.067".into(),
        num(r.tyr_peak, 4),
    ]);
    t.row([
        "peak |u2|, 15 um step [V] (sim / ideal)".to_string(),
        "<= 5".into(),
        format!(
            "{} / {}",
            num(r.u2_peak_15um_v, 2),
            num(r.u2_peak_15um_design_v, 2)
        ),
    ]);
    t.row([
        "gamma search, eqs. (36)-(37)".to_string(),
        "0.5".into(),
        opt_num(r.gamma_search, 3),
    ]);
    let mut s = t.render();
    s.push('\n');
    let mut t = Table::new([
        "step [um]",
        "settle paper",
        "settle DSA",
        "settle SS",
        "J paper",
        "J DSA",
        "J SS",
        "J load paper",
        "J load DSA",
        "dJ load paper %",
        "dJ load DSA %",
    ])
    .title(format!(
        "Table 1 (settle ms, +-{} um; J = int e^2 dt over {} s, um^2 s; load: {} kg on m0 = {} kg)",
        st.settle_band_um,
        st.j_horizon_s,
        st.payload.map_or(f64::NAN, |p| p.0),
        r.payload_moving_mass_kg
    ));
    for row in &r.steps {
        t.row([
            num(row.step_um, 0),
            num(row.paper_settle_ms, 0),
            opt_num(row.settle_ms, 1),
            opt_num(row.single_stage_settle_ms, 1),
            num(row.paper_j, 2),
            num(row.j, 3),
            num(row.single_stage_j, 3),
            num(row.paper_j_payload, 2),
            num(row.j_payload, 3),
            num(100.0 * (row.paper_j_payload / row.paper_j - 1.0), 1),
            num(100.0 * (row.j_payload / row.j - 1.0), 1),
        ]);
    }
    s.push_str(&t.render());
    s.push('\n');
    let mut t = Table::new(["quantity", "paper", "ours"]).title(format!(
        "Shock (Fig. 9) and {} um step (Fig. 10)",
        r.step_1000um.step_um
    ));
    let sp = &r.shock_peak_error_um;
    t.row([
        "shock peak |e| DSA / single stage [um]".to_string(),
        "DSA much smaller".into(),
        format!(
            "{} / {} ({}x)",
            num(sp.dsa, 2),
            num(sp.single_stage, 2),
            num(sp.single_stage / sp.dsa, 1)
        ),
    ]);
    let l = &r.step_1000um;
    t.row([
        format!("{} um: hand-over to 2-DOF [ms]", l.step_um),
        "20".into(),
        opt_num(l.handover_ms, 1),
    ]);
    t.row([
        format!("{} um: settle DSA / SS [ms]", l.step_um),
        "-".into(),
        format!(
            "{} / {}",
            opt_num(l.settle_ms, 1),
            opt_num(l.single_stage_settle_ms, 1)
        ),
    ]);
    t.row([
        format!("{} um: PTOS ticks with |u1| = {} V", l.step_um, st.u_max[0]),
        "-".into(),
        format!("{}%", num(100.0 * l.ptos_u1_saturated_fraction, 1)),
    ]);
    t.row([
        format!("{} um: peak |u2| [V] / final |e| [um]", l.step_um),
        "< 5".into(),
        format!("{} / {:.1e}", num(l.u2_peak_v, 2), l.final_error_um),
    ]);
    s.push_str(&t.render());
    s
}

/// One trace as CSV (`t,r,y,y1,y2,u1,u2`).
pub fn csv(tr: &Trace) -> String {
    let mut s = String::with_capacity(tr.len() * 90);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for k in 0..tr.len() {
        let (y1, y2) = (tr.y[0][k], tr.y[1][k]);
        let _ = writeln!(
            s,
            "{:.4},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
            tr.t(k),
            tr.r[0][k],
            y1 + y2,
            y1,
            y2,
            tr.u[0][k],
            tr.u[1][k]
        );
    }
    s
}

fn logf(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn db(c: afc_core::Complex<f64>) -> f64 {
    20.0 * c.norm().log10()
}

fn phase(v: &[afc_core::Complex<f64>]) -> Vec<f64> {
    let mut p: Vec<f64> = v.iter().map(|c| c.arg().to_degrees()).collect();
    diso_plant::analysis::unwrap_deg(&mut p);
    // display convention: the curve starts in (−360°, 0] (e.g. −270° for the LM loop's
    // double integrator with integral action, rather than its principal value +90°)
    let shift = p
        .first()
        .map_or(0.0, |&p0| if p0 > 0.0 { -360.0 } else { 0.0 });
    p.iter().map(|v| v + shift).collect()
}

fn bode_pair(title: &str, f: &[f64], curves: &[(&str, Vec<afc_core::Complex<f64>>)]) -> [Panel; 2] {
    let mut mag = Panel::new(
        &format!("{title}: magnitude"),
        Axis::log("frequency [Hz]"),
        Axis::linear("[dB]"),
    );
    let mut ph = Panel::new(
        &format!("{title}: phase"),
        Axis::log("frequency [Hz]"),
        Axis::linear("[deg]"),
    );
    for (name, h) in curves {
        mag.push(Series::line(
            name,
            f.to_vec(),
            h.iter().map(|&c| db(c)).collect(),
        ));
        ph.push(Series::line(name, f.to_vec(), phase(h)));
    }
    [mag, ph]
}

fn time_panel(title: &str, tr: &Trace, what: &[(&str, usize)], unit: &str) -> Panel {
    let t: Vec<f64> = (0..tr.len()).map(|k| 1e3 * tr.t(k)).collect();
    let mut p = Panel::new(title, Axis::linear("t [ms]"), Axis::linear(unit));
    for &(name, which) in what {
        let v: Vec<f64> = (0..tr.len())
            .map(|k| match which {
                0 => tr.r[0][k],
                1 => tr.y[0][k] + tr.y[1][k],
                2 => tr.y[0][k],
                3 => tr.y[1][k],
                4 => tr.u[0][k],
                _ => tr.u[1][k],
            })
            .collect();
        p.push(Series::line(name, t.clone(), v));
    }
    p
}

fn cumulative_j(tr: &Trace) -> Vec<f64> {
    let mut acc = 0.0;
    tr.e[0]
        .iter()
        .map(|e| {
            acc += e * e * tr.ts;
            acc
        })
        .collect()
}

/// Writes the CSV traces (`<trace>.csv`) and the SVG figures (analogues of Figs. 4–6, 9, 10:
/// `fig04_tyd_gamma.svg`, `fig05_open_loops.svg`, `fig06_closed_loops.svg`, `fig09_shock.svg`,
/// `fig10_step_1000um.svg`) of the paper's file into `dir`.
pub fn write_outputs(
    dir: &std::path::Path,
    traces: &[(String, Trace)],
) -> Result<Vec<String>, ReproductionError> {
    write_outputs_for(&load_design(&[])?, dir, traces)
}

/// [`write_outputs`] for a designed stage (its `[dual_stage.figures]` is required).
pub fn write_outputs_for(
    dd: &DualStageDesign,
    dir: &std::path::Path,
    traces: &[(String, Trace)],
) -> Result<Vec<String>, ReproductionError> {
    let (etas, betas) = dd
        .setup
        .figures
        .clone()
        .ok_or(ReproductionError::DcfExpected("[dual_stage.figures]"))?;
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateOut {
        dir: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let mut put = |name: &str, text: &str| -> Result<(), OutputError> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|source| OutputError::Writing {
            path: p.clone(),
            source,
        })?;
        written.push(p.display().to_string());
        Ok(())
    };
    for (name, tr) in traces {
        put(&format!("{name}.csv"), &csv(tr))?;
    }
    let d = dd.design.clone();
    let st = &dd.setup;
    let variant = |eta: f64, beta: f64| {
        TwoDofDesign::new(d.plant(), st.f1, st.f2, st.l, eta, beta, st.gamma)
            .map(|x| x.with_shock_filter(dd.shock_filter))
    };
    let f = logf(1.0, 5000.0, 600);
    let ev = |g: &dyn Fn(&dcf::design::Loops) -> afc_core::Complex<f64>,
              dd: &TwoDofDesign|
     -> Vec<afc_core::Complex<f64>> {
        f.iter().map(|&x| g(&dd.loops(jw(x)))).collect()
    };
    // Fig. 4: T_yd for several η, Γ for several β.
    let mut tyd = Vec::new();
    for &eta in &etas {
        let dd = variant(eta, st.beta)?;
        tyd.push((format!("T_yd, eta = {eta:e}"), ev(&|l| l.tyd, &dd)));
    }
    let mut gam = Vec::new();
    for &beta in &betas {
        let dd = variant(st.eta_s, beta)?;
        gam.push((format!("Gamma, beta = {beta}"), ev(&|l| l.gamma, &dd)));
    }
    let tyd_ref: Vec<(&str, Vec<_>)> = tyd.iter().map(|(n, v)| (n.as_str(), v.clone())).collect();
    let gam_ref: Vec<(&str, Vec<_>)> = gam.iter().map(|(n, v)| (n.as_str(), v.clone())).collect();
    let [m1, _] = bode_pair("Fig. 4(a) T_yd", &f, &tyd_ref);
    let [m2, p2] = bode_pair("Fig. 4(b) Gamma", &f, &gam_ref);
    put(
        "fig04_tyd_gamma.svg",
        &Figure::new("Fig. 4 analogue: T_yd (eq. 25) and Gamma (eq. 27)")
            .panel(m1)
            .panel(m2)
            .panel(p2)
            .render(),
    )?;
    // Fig. 5: open loops.
    let [m, p] = bode_pair(
        "Fig. 5 open loops (-G K2)",
        &f,
        &[
            ("-OL (DSA)", ev(&|l| -l.ol, &d)),
            ("-OL1 (LM)", ev(&|l| -l.ol1, &d)),
            ("-OL2 (PA)", ev(&|l| -l.ol2, &d)),
        ],
    );
    put(
        "fig05_open_loops.svg",
        &Figure::new("Fig. 5 analogue: DSA open loops")
            .panel(m)
            .panel(p)
            .render(),
    )?;
    // Fig. 6: closed loops.
    let t1: Vec<_> = f
        .iter()
        .map(|&x| {
            let s = jw(x);
            dd_t(&d, s, 0)
        })
        .collect();
    let t2: Vec<_> = f
        .iter()
        .map(|&x| {
            let s = jw(x);
            dd_t(&d, s, 1)
        })
        .collect();
    let [m, p] = bode_pair(
        "Fig. 6 closed loops",
        &f,
        &[
            ("T_yr", ev(&|l| l.tyr, &d)),
            ("T_1 (LM)", t1),
            ("T_2 (PA)", t2),
        ],
    );
    put(
        "fig06_closed_loops.svg",
        &Figure::new("Fig. 6 analogue: T_yr, T_1, T_2")
            .panel(m)
            .panel(p)
            .render(),
    )?;
    // Figs. 9 and 10.
    let find = |n: &str| {
        traces
            .iter()
            .find(|(k, _)| k == n)
            .map(|(_, t)| t)
            .ok_or_else(|| ReproductionError::MissingTrace(n.to_string()))
    };
    for (num_fig, dsa, single) in [
        (9, "shock_dsa", "shock_single"),
        (10, "step_1000um_dsa", "step_1000um_single"),
    ] {
        // named like its traces: fig09_shock.svg beside shock_dsa.csv
        let what = dsa.strip_suffix("_dsa").unwrap_or(dsa);
        let (a, b) = (find(dsa)?, find(single)?);
        let t: Vec<f64> = (0..a.len()).map(|k| 1e3 * a.t(k)).collect();
        let j = Panel::new(
            "(c) performance cost J(e)",
            Axis::linear("t [ms]"),
            Axis::linear("[um^2 s]"),
        )
        .with(Series::line("DSA", t.clone(), cumulative_j(a)))
        .with(Series::line("single stage", t, cumulative_j(b)));
        let fig = Figure::new(&format!("Fig. {num_fig} analogue (simulation)"))
            .panel(time_panel(
                "(a) DSA positions",
                a,
                &[("r", 0), ("y", 1), ("y1 (LM)", 2), ("y2 (PA)", 3)],
                "[um]",
            ))
            .panel(time_panel(
                "(a) DSA inputs",
                a,
                &[("u1", 4), ("u2", 5)],
                "[V]",
            ))
            .panel(time_panel(
                "(b) single stage positions",
                b,
                &[("r", 0), ("y", 1)],
                "[um]",
            ))
            .panel(time_panel("(b) single stage input", b, &[("u1", 4)], "[V]"))
            .panel(j);
        put(&format!("fig{num_fig:02}_{what}.svg"), &fig.render())?;
    }
    Ok(written)
}

/// `T_i = N_i / N_i(0)` (eqs. 33–34) via `T_yr` with γ = 0 (T₁) and the PA block alone (T₂).
fn dd_t(d: &TwoDofDesign, s: afc_core::Complex<f64>, i: usize) -> afc_core::Complex<f64> {
    let fa = d.dcf().factors(s);
    fa.n[(0, i)] / d.n_dc(i)
}

/// `nanoservo reproduce dcf`.
pub fn run(
    overrides: &[(String, toml::Value)],
    out: Option<&std::path::Path>,
) -> Result<ReproductionOutput, ReproductionError> {
    let dd = load_design(overrides)?;
    let (r, traces) = compute_from(&dd)?;
    let mut text = render(&r, &dd.setup);
    if let Some(dir) = out {
        let files = write_outputs_for(&dd, dir, traces.as_slice())?;
        let _ = writeln!(text, "\nwrote {} files into {}", files.len(), dir.display());
    }
    let json = serde_json::to_value(&r)?;
    Ok(ReproductionOutput { json, text })
}
