//! `run` and `export` of a scenario with a `[dual_stage]` section (the DCF paper's stage), and
//! the one design and simulation path that `nanoservo reproduce dcf` shares with them.
//!
//! # Design ([`design`])
//! The validated section ([`DualStageSetup`]) gives the plant of eqs. (17)–(18), the gains of
//! eq. (20), `η, β, γ`, the shock filter `W`; [`dcf::design::TwoDofDesign`] builds the 2-DOF
//! controller and [`dcf::design::TwoDofDesign::runtime_coefficients_with`] its Tustin
//! realization at `T_s = 1/sample_rate_hz` with the file's input limits and PTOS gains.
//!
//! # Simulation ([`DualStageDesign::simulate`])
//! The exact plant ([`dcf::design::ExactPlant`]: `G₁`, `G₂`, `W`, matrix exponential over
//! `plant_substeps` sub-steps per tick), [`dcf::DsaController`] (`f64`) through the one
//! simulation loop [`crate::sim::simulate`]; the measurement is `y = y₁ + y₂` plus the file's
//! `[noise]` and `[[disturbance]]`.
//!
//! # `run` report
//! Continuous design: `A − BF` and `A − LC` poles, DSA / LM-only / Γ margins, `‖T_yr‖∞`, the
//! LTI peak `|u₂|` and the γ search (when `[dual_stage.gamma_search]` is given); sampled loop
//! (ZOH plant, Tustin controller, mode b, unsaturated): margins and the largest closed-loop
//! eigenvalue magnitude; the PTOS constants `α`, `y_l` (eq. (41)). Simulation of `[reference]`
//! for `duration_s`: `J`, settling time, final and peak error, peak `|y₁|`, `|y₂|` against the
//! PA stroke, peak `|u_i|` against the limits and the saturated fractions, mode switches and
//! the first hand-over to the 2-DOF mode.
//!
//! # `export`
//! The run-time coefficients ([`dcf::RawCoefficients`]: `Φ`, `Γ` (exact zeros outside the
//! realization's block structure, [`dcf::runtime::phi_entry_allowed`]), `C`, `E`, `c_y`, the
//! limits, the PTOS parameters) and the switch thresholds; JSON is [`DualStageExport`]
//! (`f64`, the struct the run-time controller is built from and validated by).

use super::SectionOutput;
use crate::export::{Convention, ExportError, Format};
use crate::scenario_file::dual_stage::{DualStageSection, DualStageSetup, StageKind};
use crate::scenario_file::{located, unlocated, Scenario, ScenarioError};
use crate::sim::{simulate, Plant, Trace};
use afc_core::Complex;
use dcf::design::DcfError;
use dcf::design::{
    jw, DisoPlant, ExactPlant, HalfSineShock, ShockFilter, TwoDofDesign, PAPER_PLANT_SUBSTEPS,
    PAPER_TS_S,
};
use dcf::runtime::RuntimeError;
use dcf::{DsaController, DsaState, Mode, RawCoefficients};
use nalgebra::DMatrix;
use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, opt_num, Table};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use toml::Spanned;

/// The exact DSA plant ([`dcf::design::ExactPlant`]) with an optional half-sine shock, as a
/// [`Plant`]: outputs `[y₁, y₂]` (µm), inputs `[u₁, u₂]` (V).
#[derive(Clone, Debug)]
pub struct DsaPlant {
    plant: ExactPlant,
    shock: Option<(HalfSineShock, f64)>,
}

/// Why a designed dual stage could not be analysed or simulated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DualStageError {
    /// The design's analysis (margins, step peaks, Γ search) or the simulated plant.
    #[error(transparent)]
    Design(#[from] DcfError),
    /// The run-time controller refused the exported coefficients.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The plant's state space or its ZOH discretization.
    #[error(transparent)]
    Plant(#[from] diso_plant::PlantError),
    /// `I − E_u` of the run-time controller has no inverse (the sampled closed loop is not
    /// defined).
    #[error("I - E_u is singular")]
    SingularFeedthrough,
    /// The report could not be serialized.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl DsaPlant {
    /// The plant `p` from rest at the paper's tick and sub-steps (generated from
    /// `scenarios/dcf.toml`), the paper's `W` and half-sine, with a shock at `shock_t0` s if
    /// given.
    pub fn new(p: &DisoPlant, shock_t0: Option<f64>) -> Result<Self, DcfError> {
        Self::with(
            p,
            PAPER_TS_S,
            PAPER_PLANT_SUBSTEPS,
            ShockFilter::paper(),
            shock_t0.map(|t0| (HalfSineShock::paper(), t0)),
        )
    }

    /// The plant `p` from rest, tick `ts` s, `substeps` sub-steps per tick, shock filter `w`,
    /// and an optional shock `(d, t₀ s)`.
    pub fn with(
        p: &DisoPlant,
        ts: f64,
        substeps: usize,
        w: ShockFilter,
        shock: Option<(HalfSineShock, f64)>,
    ) -> Result<Self, DcfError> {
        Ok(Self {
            plant: ExactPlant::with_shock_filter(p, ts, substeps, w)?,
            shock,
        })
    }
}

impl Plant for DsaPlant {
    fn inputs(&self) -> usize {
        2
    }
    fn outputs(&self) -> usize {
        2
    }
    fn output(&self, y: &mut [f64]) {
        let [y1, y2] = self.plant.output();
        if let [a, b, ..] = y {
            *a = y1;
            *b = y2;
        }
    }
    fn update(&mut self, u: &[f64]) {
        let u = [
            u.first().copied().unwrap_or(0.0),
            u.get(1).copied().unwrap_or(0.0),
        ];
        let shock = self.shock;
        self.plant
            .update(u, |t| shock.map_or(0.0, |(d, t0)| d.value(t0, t)));
    }
}

/// [`DsaController`] as the controller of [`simulate`]: measures `y = y₁ + y₂` plus an optional additive
/// measurement term per tick (noise, disturbances; µm), records the mode of every tick.
#[derive(Clone, Debug)]
pub struct DsaLoop {
    ctl: DsaController<f64>,
    st: DsaState<f64>,
    measurement: Vec<f64>,
    /// Mode of every tick.
    pub modes: Vec<Mode>,
}

impl DsaLoop {
    /// The controller from rest; `measurement[k]` (µm) is added to `y` at tick `k` (missing
    /// entries: 0).
    pub fn new(ctl: DsaController<f64>, measurement: Vec<f64>) -> Self {
        Self {
            ctl,
            st: DsaState::default(),
            measurement,
            modes: Vec::new(),
        }
    }
}

impl DsaLoop {
    /// One tick of the loop, the controller of [`simulate`] (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let extra = self
            .measurement
            .get(self.modes.len())
            .copied()
            .unwrap_or(0.0);
        let out = self.ctl.process(&mut self.st, (r[0], y[0] + y[1] + extra));
        e[0] = out.e;
        u[0] = out.u1;
        u[1] = out.u2;
        self.modes.push(out.mode);
    }
}

/// `J = Σ e² T` over the first `horizon` s of `tr`, µm²·s.
pub fn cost_j(tr: &Trace, horizon: f64) -> f64 {
    let n = ((horizon / tr.ts).round() as usize).min(tr.len());
    tr.e[0][..n].iter().map(|e| e * e * tr.ts).sum()
}

/// First time (s) after which `|e| ≤ band` for the rest of the trace; `None` if the last
/// sample is outside the band.
pub fn settling_time(tr: &Trace, band: f64) -> Option<f64> {
    let e = &tr.e[0];
    match e.iter().rposition(|v| v.abs() > band) {
        None => Some(0.0),
        Some(k) if k + 1 < e.len() => Some(tr.t(k + 1)),
        Some(_) => None,
    }
}

/// Peak `|e|` at or after `t0`, µm.
pub fn peak_error_after(tr: &Trace, t0: f64) -> f64 {
    let k0 = (t0 / tr.ts).round() as usize;
    tr.e[0].iter().skip(k0).fold(0.0, |m, v| m.max(v.abs()))
}

/// `max |x|`.
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Number of mode changes between consecutive ticks.
pub fn mode_switches(modes: &[Mode]) -> usize {
    modes.windows(2).filter(|w| w[0] != w[1]).count()
}

/// A designed `[dual_stage]` stage: the setup, the 2-DOF design, the plants and the run-time
/// coefficients.
#[derive(Clone, Debug)]
pub struct DualStageDesign {
    /// The validated section.
    pub setup: DualStageSetup,
    /// The 2-DOF design (nominal plant, the file's `W`).
    pub design: TwoDofDesign,
    /// The nominal plant.
    pub plant: DisoPlant,
    /// The plant with the payload, if `[dual_stage.payload]` is given.
    pub payload_plant: Option<DisoPlant>,
    /// The shock filter `W`.
    pub shock_filter: ShockFilter,
    /// The half-sine `d`.
    pub shock: HalfSineShock,
    /// The run-time coefficients at `T_s` with the file's limits and PTOS gains.
    pub raw: RawCoefficients,
}

/// Designs the stage of `section` (the single design path of `run`, `export` and
/// `reproduce dcf`). A rejected gain or parameter is reported at its table.
pub fn design(
    s: &Scenario,
    section: &Spanned<DualStageSection>,
    file: &str,
    src: &str,
) -> Result<DualStageDesign, ScenarioError> {
    let sec = section.get_ref();
    let st = sec.setup(s, file, src)?;
    let at = |span: core::ops::Range<usize>| {
        move |e: dcf::design::DcfError| {
            located(file, src, span.clone(), format!("[dual_stage] {e}"))
        }
    };
    let plant = DisoPlant {
        k1: st.k1,
        k2: st.k2,
        a: st.a,
        b: st.b,
    };
    let shock_filter = ShockFilter::new(st.shock_filter_gain, st.shock_filter_tau_s)
        .map_err(at(sec.shock.span()))?;
    let shock = HalfSineShock::new(st.shock_omega_rad_s, st.shock_duration_s)
        .map_err(at(sec.shock.span()))?;
    let design = TwoDofDesign::new(plant, st.f1, st.f2, st.l, st.eta_s, st.beta, st.gamma)
        .map_err(at(sec.gains.span()))?
        .with_shock_filter(shock_filter);
    let payload_plant = match (st.payload, &sec.payload) {
        (Some((m, m0)), Some(p)) => Some(plant.with_payload(m0, m).map_err(at(p.span()))?),
        _ => None,
    };
    let raw = design
        .runtime_coefficients_with(st.ts, st.u_max, st.ptos_h)
        .map_err(at(section.span()))?;
    // validate the run-time side now (feedthrough contraction, PTOS, thresholds)
    DsaController::<f64>::new(&raw, st.enter_um, st.leave_um).map_err(|e| {
        located(
            file,
            src,
            section.span(),
            format!("[dual_stage] run-time controller: {e}"),
        )
    })?;
    Ok(DualStageDesign {
        setup: st,
        design,
        plant,
        payload_plant,
        shock_filter,
        shock,
        raw,
    })
}

impl DualStageDesign {
    /// The run-time controller (`f64`), single stage (PA off) if `stage` says so.
    pub fn controller(&self, stage: StageKind) -> Result<DsaController<f64>, RuntimeError> {
        let c = DsaController::new(&self.raw, self.setup.enter_um, self.setup.leave_um)?;
        Ok(match stage {
            StageKind::Dual => c,
            StageKind::Single => c.single_stage(),
        })
    }

    /// The PTOS acceleration discount `α = 2h₁/(k₁h₂²)` of eq. (41) for the exported PTOS
    /// parameters (a design figure; the run-time [`dcf::Ptos`] keeps only its tick constants).
    pub fn ptos_alpha(&self) -> f64 {
        let [h1, h2, k1, _] = self.raw.ptos;
        afc_core::ptos::alpha(h1, h2, k1)
    }

    /// Simulates `plant` under `stage` for `duration_s` (the setup's): reference `r[k]`
    /// (held at its last value), additive measurement `measurement[k]`, optional shock at
    /// `shock_t0` s. Returns the trace and the mode of every tick.
    pub fn simulate(
        &self,
        plant: &DisoPlant,
        stage: StageKind,
        r: &[f64],
        measurement: Vec<f64>,
        shock_t0: Option<f64>,
    ) -> Result<(Trace, Vec<Mode>), DualStageError> {
        let st = &self.setup;
        let n = (st.duration_s / st.ts).round() as usize;
        let mut lp = DsaLoop::new(self.controller(stage)?, measurement);
        lp.modes.reserve(n);
        let mut p = DsaPlant::with(
            plant,
            st.ts,
            st.plant_substeps,
            self.shock_filter,
            shock_t0.map(|t0| (self.shock, t0)),
        )?;
        let last = r.last().copied().unwrap_or(0.0);
        let tr = simulate(
            &mut p,
            1,
            |r, y, e, u| lp.process(r, y, e, u),
            1,
            |k, out| out[0] = r.get(k).copied().unwrap_or(last),
            n,
            st.ts,
        );
        Ok((tr, lp.modes))
    }

    /// A step of `step_um` at `t = 0` (no measurement noise).
    pub fn run_step(
        &self,
        plant: &DisoPlant,
        stage: StageKind,
        step_um: f64,
        shock_t0: Option<f64>,
    ) -> Result<(Trace, Vec<Mode>), DualStageError> {
        self.simulate(plant, stage, &[step_um], Vec::new(), shock_t0)
    }

    /// Largest eigenvalue magnitude of the sampled closed loop in mode b (ZOH plant at `T_s`,
    /// the Tustin controller of [`Self::raw`], no saturation): states `[x_p (4), s (12)]`,
    /// `u = (I − E_u)⁻¹ (C s + E_y y)`, `y = C_p x_p`.
    pub fn sampled_closed_loop_max_pole(&self) -> Result<f64, DualStageError> {
        let gz = diso_plant::c2d::zoh(&self.plant.state_space()?, self.setup.ts)?;
        let raw = &self.raw;
        let n = dcf::runtime::STATES;
        let phi = DMatrix::from_fn(n, n, |i, j| raw.phi[i][j]);
        let gy = DMatrix::from_fn(n, 1, |i, _| raw.gamma[i][1]);
        let gu = DMatrix::from_fn(n, 2, |i, j| raw.gamma[i][2 + j]);
        let c = DMatrix::from_fn(2, n, |i, j| raw.c[i][j]);
        let ey = DMatrix::from_fn(2, 1, |i, _| raw.e[i][1]);
        let eu = DMatrix::from_fn(2, 2, |i, j| raw.e[i][2 + j]);
        let m = (DMatrix::<f64>::identity(2, 2) - eu)
            .try_inverse()
            .ok_or(DualStageError::SingularFeedthrough)?;
        let (ad, bd, cp) = (gz.a(), gz.b(), gz.c());
        // u = Ku_p x_p + Ku_s s
        let ku_p = &m * &ey * cp;
        let ku_s = &m * &c;
        // x = s + Γ_y y + Γ_u u ; s' = Φ x + Γ_y y + Γ_u u
        let x_p = &gy * cp + &gu * &ku_p;
        let x_s = DMatrix::<f64>::identity(n, n) + &gu * &ku_s;
        let s_p = &phi * &x_p + &x_p;
        let s_s = &phi * &x_s + &gu * &ku_s;
        let np = ad.nrows();
        let mut a = DMatrix::<f64>::zeros(np + n, np + n);
        a.view_mut((0, 0), (np, np)).copy_from(&(ad + bd * &ku_p));
        a.view_mut((0, np), (np, n)).copy_from(&(bd * &ku_s));
        a.view_mut((np, 0), (n, np)).copy_from(&s_p);
        a.view_mut((np, np), (n, n)).copy_from(&s_s);
        // NaN when the eigenvalues have no answer (a non-finite matrix), never a silent 0.
        Ok(diso_plant::ss::eigenvalues(&a)
            .iter()
            .map(|z| z.norm())
            .fold(0.0, |m, r| {
                if r.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.max(r)
                }
            }))
    }
}

/// The continuous and sampled design report of `run`.
#[derive(Clone, Debug, Serialize)]
pub struct DesignReport {
    /// Natural frequencies of the `A − BF` poles, Hz (one per pole, ascending).
    pub state_feedback_poles_hz: Vec<f64>,
    /// Natural frequencies of the `A − LC` poles, Hz.
    pub observer_poles_hz: Vec<f64>,
    /// DSA loop `−G K₂` PM (continuous), deg.
    pub dsa_phase_margin_deg: f64,
    /// Its gain crossover, Hz.
    pub dsa_crossover_hz: Option<f64>,
    /// Worst GM of a phase crossover above the gain crossover, dB (`None`: none, GM = ∞).
    pub dsa_gain_margin_above_crossover_db: Option<f64>,
    /// LM-only loop PM, deg.
    pub lm_phase_margin_deg: f64,
    /// LM-only crossover, Hz.
    pub lm_crossover_hz: Option<f64>,
    /// Γ PM (eq. (27)), deg.
    pub gamma_phase_margin_deg: f64,
    /// Γ crossover (hand-off frequency), Hz.
    pub gamma_crossover_hz: Option<f64>,
    /// `‖T_yr‖∞` (eq. (35)).
    pub tyr_peak: f64,
    /// Where it is reached, Hz.
    pub tyr_peak_hz: f64,
    /// `‖T_yd‖∞` (eq. (13) with the file's `W`), µm per unit of `d`.
    pub tyd_peak: f64,
    /// Sampled loop (ZOH plant, Tustin controller) PM, deg.
    pub sampled_phase_margin_deg: f64,
    /// Its gain crossover, Hz.
    pub sampled_crossover_hz: Option<f64>,
    /// Largest closed-loop eigenvalue magnitude of the sampled loop in mode b.
    pub sampled_closed_loop_max_pole: f64,
    /// `sampled_closed_loop_max_pole < 1`.
    pub stable: bool,
    /// `‖E_u‖∞` of the applied-input feedthrough (must be < 1).
    pub applied_input_feedthrough_norm: f64,
    /// PTOS `[h₁, h₂]`.
    pub ptos_h: [f64; 2],
    /// PTOS acceleration discount `α = 2h₁/(k₁h₂²)` (eq. (41)).
    pub ptos_alpha: f64,
    /// PTOS linear region `y_l = ū₁/h₁`, µm (eq. (41)).
    pub ptos_linear_region_um: f64,
    /// Peak `|u₂|` of the ideal LTI response to a step of `gamma_search.step_um` (eq. (37)), V.
    pub u2_step_peak_design_v: Option<f64>,
    /// γ search of eqs. (36)–(37) (`None` without `[dual_stage.gamma_search]` or if even
    /// γ = 0 is infeasible).
    pub gamma_search: Option<f64>,
}

/// The simulation summary of `run`.
#[derive(Clone, Debug, Serialize)]
pub struct SimulationReport {
    /// `"dual"` or `"single"`.
    pub stage: String,
    /// Whether the plant carried the payload.
    pub payload: bool,
    /// Shock onset, s (`None`: no shock).
    pub shock_t0_s: Option<f64>,
    /// Simulated ticks.
    pub ticks: usize,
    /// `J = Σ e² T` over the first `j_horizon_s`, µm²·s.
    pub j: f64,
    /// The horizon of `j`, s.
    pub j_horizon_s: f64,
    /// Settling time (last exit from `±settle_band_um`), ms; `None`: not settled.
    pub settle_ms: Option<f64>,
    /// The band, µm.
    pub settle_band_um: f64,
    /// `|e|` at the end, µm.
    pub final_error_um: f64,
    /// Peak `|e|`, µm.
    pub max_abs_error_um: f64,
    /// Peak `|y₁|` (LM), µm.
    pub lm_peak_um: f64,
    /// Peak `|y₂|` (PA), µm.
    pub pa_peak_um: f64,
    /// PA stroke, µm.
    pub pa_stroke_um: f64,
    /// `pa_peak_um ≤ pa_stroke_um`.
    pub pa_within_stroke: bool,
    /// Peak `|u₁|`, V.
    pub u1_peak_v: f64,
    /// Peak `|u₂|`, V.
    pub u2_peak_v: f64,
    /// `[ū₁, ū₂]`, V.
    pub u_limits_v: [f64; 2],
    /// Fraction of ticks with `|u₁| = ū₁`.
    pub u1_saturated_fraction: f64,
    /// Fraction of ticks with `|u₂| = ū₂`.
    pub u2_saturated_fraction: f64,
    /// Mode changes.
    pub mode_switches: usize,
    /// First tick in the 2-DOF mode, ms.
    pub handover_ms: Option<f64>,
    /// Fraction of ticks in the 2-DOF mode.
    pub two_dof_fraction: f64,
}

/// What `run --json` prints for a `[dual_stage]` scenario.
#[derive(Clone, Debug, Serialize)]
pub struct DualStageReport {
    /// Scenario name.
    pub name: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The design and its analysis.
    pub design: DesignReport,
    /// The simulation (`None` when `duration_s = 0`).
    pub simulation: Option<SimulationReport>,
}

/// s → ms rounded to 1 ns (removes the binary-fraction noise of `k · T_s`).
pub fn ms(t: Option<f64>) -> Option<f64> {
    t.map(|v| (1e9 * v).round() / 1e6)
}

/// Sorted natural frequencies `|λ|/2π` of `poles` with conjugate pairs merged (Hz).
pub fn pair_hz(poles: &[Complex<f64>]) -> Vec<f64> {
    let mut v: Vec<f64> = poles
        .iter()
        .map(|z| z.norm() / core::f64::consts::TAU)
        .collect();
    v.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::new();
    for f in v {
        if out.last().is_none_or(|l| (f - l).abs() > 1e-6 * f) {
            out.push(f);
        }
    }
    out
}

/// The worst GM of the phase crossovers above the gain crossover, dB.
pub fn gain_margin_above_crossover(m: &diso_plant::analysis::Margins) -> Option<f64> {
    m.phase_crossovers
        .iter()
        .filter(|c| m.gain_crossover_hz.is_some_and(|fc| c.freq_hz > fc))
        .map(|c| c.margin)
        .reduce(f64::min)
}

fn design_report(d: &DualStageDesign) -> Result<DesignReport, DualStageError> {
    let dd = &d.design;
    let m = dd.dsa_margins();
    let lm = dd.lm_margins();
    let gm = dd.gamma_margins();
    let md = dd.discrete_margins(d.setup.ts)?;
    let (tyr, tyr_hz) = dd.tyr_peak();
    let tyd = dcf::design::peak_abs(|f| dd.loops(jw(f)).tyd, 0.1, 1.0e4, 200).0;
    let pole = d.sampled_closed_loop_max_pole()?;
    let ptos = *d.controller(StageKind::Dual)?.ptos();
    let (u2_design, gamma_search) = match d.setup.gamma_search {
        Some((tyr_max, step)) => (
            Some(dd.u2_step_peak(step)?),
            dd.gamma_search(tyr_max, d.setup.u_max[1], step)?,
        ),
        None => (None, None),
    };
    Ok(DesignReport {
        state_feedback_poles_hz: pair_hz(&dd.dcf().state_feedback_poles()),
        observer_poles_hz: pair_hz(&dd.dcf().observer_poles()),
        dsa_phase_margin_deg: m.phase_margin_deg,
        dsa_crossover_hz: m.gain_crossover_hz,
        dsa_gain_margin_above_crossover_db: gain_margin_above_crossover(&m),
        lm_phase_margin_deg: lm.phase_margin_deg,
        lm_crossover_hz: lm.gain_crossover_hz,
        gamma_phase_margin_deg: gm.phase_margin_deg,
        gamma_crossover_hz: gm.gain_crossover_hz,
        tyr_peak: tyr,
        tyr_peak_hz: tyr_hz,
        tyd_peak: tyd,
        sampled_phase_margin_deg: md.phase_margin_deg,
        sampled_crossover_hz: md.gain_crossover_hz,
        sampled_closed_loop_max_pole: pole,
        stable: pole < 1.0,
        applied_input_feedthrough_norm: d
            .raw
            .e
            .iter()
            .map(|r| r[2].abs() + r[3].abs())
            .fold(0.0, f64::max),
        ptos_h: d.setup.ptos_h,
        ptos_alpha: d.ptos_alpha(),
        ptos_linear_region_um: ptos.linear_region(),
        u2_step_peak_design_v: u2_design,
        gamma_search,
    })
}

/// The measurement term of `[noise]` and `[[disturbance]]` for `n` ticks, µm.
fn measurement_terms(s: &Scenario, ts: f64, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    for d in &s.disturbance {
        for (k, x) in v.iter_mut().enumerate() {
            *x += d.amplitude
                * (core::f64::consts::TAU * d.frequency_hz * k as f64 * ts
                    + d.phase_deg.to_radians())
                .sin();
        }
    }
    if let Some(nz) = &s.noise {
        let mut rng = crate::run::Rng::new(nz.seed);
        for x in &mut v {
            *x += nz.std * rng.gauss();
        }
    }
    v
}

fn simulation_report(d: &DualStageDesign, tr: &Trace, modes: &[Mode]) -> SimulationReport {
    let st = &d.setup;
    let n = tr.len().max(1) as f64;
    let sat = |u: &[f64], lim: f64| u.iter().filter(|v| v.abs() >= lim - 1e-12).count() as f64 / n;
    let y1 = &tr.y[0];
    let y2 = &tr.y[1];
    let pa_peak = peak(y2);
    SimulationReport {
        stage: match st.run_stage {
            StageKind::Dual => "dual".into(),
            StageKind::Single => "single".into(),
        },
        payload: st.run_payload,
        shock_t0_s: st.run_shock_t0_s,
        ticks: tr.len(),
        j: cost_j(tr, st.j_horizon_s),
        j_horizon_s: st.j_horizon_s,
        settle_ms: ms(settling_time(tr, st.settle_band_um)),
        settle_band_um: st.settle_band_um,
        final_error_um: tr.e[0].last().map_or(f64::NAN, |v| v.abs()),
        max_abs_error_um: peak(&tr.e[0]),
        lm_peak_um: peak(y1),
        pa_peak_um: pa_peak,
        pa_stroke_um: st.pa_stroke_um,
        pa_within_stroke: pa_peak <= st.pa_stroke_um,
        u1_peak_v: peak(&tr.u[0]),
        u2_peak_v: peak(&tr.u[1]),
        u_limits_v: st.u_max,
        u1_saturated_fraction: sat(&tr.u[0], st.u_max[0]),
        u2_saturated_fraction: sat(&tr.u[1], st.u_max[1]),
        mode_switches: mode_switches(modes),
        handover_ms: ms(modes
            .iter()
            .position(|m| *m == Mode::TwoDof)
            .map(|k| tr.t(k))),
        two_dof_fraction: modes.iter().filter(|m| **m == Mode::TwoDof).count() as f64 / n,
    }
}

fn render_report(r: &DualStageReport) -> String {
    let d = &r.design;
    let list = |v: &[f64]| v.iter().map(|f| num(*f, 1)).collect::<Vec<_>>().join(", ");
    let mut t = Table::new(["quantity", "value"]).title(format!(
        "{}: dual-stage 2-DOF DCF design at {} Hz",
        r.name,
        num(r.sample_rate_hz, 0)
    ));
    t.row([
        "A-BF poles [Hz]".to_string(),
        list(&d.state_feedback_poles_hz),
    ]);
    t.row(["A-LC poles [Hz]".to_string(), list(&d.observer_poles_hz)]);
    t.row([
        "DSA PM [deg] at [Hz] (continuous)".to_string(),
        format!(
            "{} at {}",
            num(d.dsa_phase_margin_deg, 1),
            opt_num(d.dsa_crossover_hz, 1)
        ),
    ]);
    t.row([
        "DSA GM above crossover [dB]".to_string(),
        d.dsa_gain_margin_above_crossover_db
            .map_or("inf".to_string(), |v| num(v, 1)),
    ]);
    t.row([
        "LM-only PM [deg] at [Hz]".to_string(),
        format!(
            "{} at {}",
            num(d.lm_phase_margin_deg, 1),
            opt_num(d.lm_crossover_hz, 1)
        ),
    ]);
    t.row([
        "Gamma PM [deg] (hand-off [Hz])".to_string(),
        format!(
            "{} ({})",
            num(d.gamma_phase_margin_deg, 1),
            opt_num(d.gamma_crossover_hz, 1)
        ),
    ]);
    t.row([
        "||T_yr||inf (at [Hz])".to_string(),
        format!("{} ({})", num(d.tyr_peak, 4), num(d.tyr_peak_hz, 1)),
    ]);
    t.row([
        "||T_yd||inf [um per unit d]".to_string(),
        num(d.tyd_peak, 3),
    ]);
    t.row([
        "sampled PM [deg] at [Hz]".to_string(),
        format!(
            "{} at {}",
            num(d.sampled_phase_margin_deg, 1),
            opt_num(d.sampled_crossover_hz, 1)
        ),
    ]);
    t.row([
        "sampled closed loop: max |pole| (mode b)".to_string(),
        format!(
            "{} ({})",
            num(d.sampled_closed_loop_max_pole, 5),
            if d.stable { "stable" } else { "UNSTABLE" }
        ),
    ]);
    t.row([
        "||E_u||inf (applied-input feedthrough)".to_string(),
        num(d.applied_input_feedthrough_norm, 3),
    ]);
    t.row([
        "PTOS alpha, y_l [um]".to_string(),
        format!(
            "{}, {}",
            num(d.ptos_alpha, 4),
            num(d.ptos_linear_region_um, 1)
        ),
    ]);
    if let Some(u) = d.u2_step_peak_design_v {
        t.row([
            "peak |u2| of the LTI design step [V]".to_string(),
            num(u, 3),
        ]);
    }
    if d.u2_step_peak_design_v.is_some() {
        t.row([
            "gamma search (36)-(37)".to_string(),
            opt_num(d.gamma_search, 4),
        ]);
    }
    let mut s = t.render();
    if let Some(sim) = &r.simulation {
        let mut t = Table::new(["quantity", "value"]).title(format!(
            "simulation: {} s, {} stage{}{}",
            num(r.duration_s, 3),
            sim.stage,
            if sim.payload { ", with payload" } else { "" },
            sim.shock_t0_s
                .map_or(String::new(), |t0| format!(", shock at {} s", num(t0, 3)))
        ));
        t.row([
            format!("J over {} s [um^2 s]", num(sim.j_horizon_s, 3)),
            num(sim.j, 4),
        ]);
        t.row([
            format!("settling (+-{} um) [ms]", num(sim.settle_band_um, 2)),
            opt_num(sim.settle_ms, 1),
        ]);
        t.row([
            "final / max |e| [um]".to_string(),
            format!(
                "{:.2e} / {}",
                sim.final_error_um,
                num(sim.max_abs_error_um, 3)
            ),
        ]);
        t.row([
            "peak |y1| / |y2| [um] (PA stroke)".to_string(),
            format!(
                "{} / {} ({}{})",
                num(sim.lm_peak_um, 3),
                num(sim.pa_peak_um, 3),
                num(sim.pa_stroke_um, 1),
                if sim.pa_within_stroke {
                    ""
                } else {
                    ", EXCEEDED"
                }
            ),
        ]);
        t.row([
            "peak |u1| / |u2| [V] (limits)".to_string(),
            format!(
                "{} / {} ({} / {})",
                num(sim.u1_peak_v, 3),
                num(sim.u2_peak_v, 3),
                num(sim.u_limits_v[0], 1),
                num(sim.u_limits_v[1], 1)
            ),
        ]);
        t.row([
            "ticks saturated u1 / u2".to_string(),
            format!(
                "{}% / {}%",
                num(100.0 * sim.u1_saturated_fraction, 1),
                num(100.0 * sim.u2_saturated_fraction, 1)
            ),
        ]);
        t.row([
            "mode switches, first hand-over [ms]".to_string(),
            format!("{}, {}", sim.mode_switches, opt_num(sim.handover_ms, 1)),
        ]);
        s.push('\n');
        s.push_str(&t.render());
    }
    s
}

/// `t,r,y,e,y1,y2,u1,u2,mode` of a run (`mode`: 0 = PTOS, 1 = 2-DOF).
pub fn trace_csv(tr: &Trace, modes: &[Mode]) -> String {
    let mut s = String::with_capacity(tr.len() * 100);
    s.push_str("t_s,r,y,e,y1,y2,u1,u2,mode\n");
    for k in 0..tr.len() {
        let (y1, y2) = (tr.y[0][k], tr.y[1][k]);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            tr.t(k),
            tr.r[0][k],
            y1 + y2,
            tr.e[0][k],
            y1,
            y2,
            tr.u[0][k],
            tr.u[1][k],
            u8::from(modes.get(k) == Some(&Mode::TwoDof))
        );
    }
    s
}

fn time_figure(name: &str, tr: &Trace, limits: [f64; 2]) -> String {
    let t: Vec<f64> = (0..tr.len()).map(|k| 1e3 * tr.t(k)).collect();
    let y: Vec<f64> = (0..tr.len()).map(|k| tr.y[0][k] + tr.y[1][k]).collect();
    let pos = Panel::new("positions", Axis::linear("t [ms]"), Axis::linear("[um]"))
        .with(Series::dashed("r", t.clone(), tr.r[0].clone()))
        .with(Series::line("y", t.clone(), y))
        .with(Series::line("y1 (LM)", t.clone(), tr.y[0].clone()))
        .with(Series::line("y2 (PA)", t.clone(), tr.y[1].clone()));
    let err = Panel::new(
        "error e = r - y",
        Axis::linear("t [ms]"),
        Axis::linear("[um]"),
    )
    .with(Series::line("e", t.clone(), tr.e[0].clone()));
    let u = Panel::new("inputs", Axis::linear("t [ms]"), Axis::linear("[V]"))
        .with(Series::line("u1", t.clone(), tr.u[0].clone()))
        .with(Series::line("u2", t, tr.u[1].clone()))
        .hline(limits[0], "u1 limit")
        .hline(limits[1], "u2 limit");
    Figure::new(&format!("{name}: simulation"))
        .panel(pos)
        .panel(err)
        .panel(u)
        .render()
}

/// One curve of the loop figure: a response picked from [`dcf::design::Loops`].
type LoopCurve = fn(&dcf::design::Loops) -> Complex<f64>;

fn loop_figure(name: &str, d: &TwoDofDesign) -> String {
    let f: Vec<f64> = (0..600)
        .map(|i| 10f64.powf(3.7 * i as f64 / 599.0))
        .collect();
    let mut mag = Panel::new(
        "open loops -G K2: magnitude",
        Axis::log("frequency [Hz]"),
        Axis::linear("[dB]"),
    );
    let curves: [(&str, LoopCurve); 3] = [
        ("-OL (DSA)", |l| -l.ol),
        ("-OL1 (LM)", |l| -l.ol1),
        ("-OL2 (PA)", |l| -l.ol2),
    ];
    for (label, g) in curves {
        mag.push(Series::line(
            label,
            f.clone(),
            f.iter()
                .map(|&x| 20.0 * g(&d.loops(jw(x))).norm().log10())
                .collect(),
        ));
    }
    let tyr =
        Panel::new("|T_yr|", Axis::log("frequency [Hz]"), Axis::linear("[dB]")).with(Series::line(
            "T_yr",
            f.clone(),
            f.iter()
                .map(|&x| 20.0 * d.tyr_eq35(jw(x)).norm().log10())
                .collect(),
        ));
    Figure::new(&format!("{name}: loops (continuous design)"))
        .panel(mag)
        .panel(tyr)
        .render()
}

fn scenario_name(s: &Scenario, file: &str) -> String {
    if s.name.is_empty() {
        std::path::Path::new(file)
            .file_stem()
            .map_or("scenario".into(), |x| x.to_string_lossy().into_owned())
    } else {
        s.name.clone()
    }
}

/// Designs, analyses and simulates a `[dual_stage]` scenario.
pub fn run(
    s: &Scenario,
    section: &Spanned<DualStageSection>,
    file: &str,
    src: &str,
) -> Result<SectionOutput, ScenarioError> {
    let d = design(s, section, file, src)?;
    let fail = |e: DualStageError| unlocated(file, e.to_string());
    let name = scenario_name(s, file);
    let design_rep = design_report(&d).map_err(fail)?;
    let st = &d.setup;
    let n = (st.duration_s / st.ts).round() as usize;
    let mut files = Vec::new();
    let simulation = if n > 0 {
        let r = crate::run::reference_samples(s, file, src, n)?;
        let plant = if st.run_payload {
            d.payload_plant.unwrap_or(d.plant)
        } else {
            d.plant
        };
        let (tr, modes) = d
            .simulate(
                &plant,
                st.run_stage,
                &r,
                measurement_terms(s, st.ts, n),
                st.run_shock_t0_s,
            )
            .map_err(fail)?;
        files.push(("trace.csv".to_string(), trace_csv(&tr, &modes).into_bytes()));
        files.push((
            "simulation.svg".to_string(),
            time_figure(&name, &tr, st.u_max).into_bytes(),
        ));
        Some(simulation_report(&d, &tr, &modes))
    } else {
        None
    };
    files.push((
        "loops.svg".to_string(),
        loop_figure(&name, &d.design).into_bytes(),
    ));
    let report = DualStageReport {
        name,
        sample_rate_hz: 1.0 / st.ts,
        duration_s: st.duration_s,
        design: design_rep,
        simulation,
    };
    let json = serde_json::to_value(&report).map_err(|e| fail(e.into()))?;
    let pretty = serde_json::to_string_pretty(&report).map_err(|e| fail(e.into()))?;
    files.push(("report.json".to_string(), (pretty + "\n").into_bytes()));
    Ok(SectionOutput {
        json,
        text: render_report(&report),
        files,
    })
}

/// How the exported realization is evaluated (the comment of the first C/Rust table, the
/// `realization` field of the JSON).
pub const REALIZATION: &str = "DCF run-time controller: a state-space realization in row-major matrices (no biquad sections: the sign convention above does not apply to them): inputs w = [r, y, u1a, u2a] (um, um, applied V, applied V); per tick x = s + GAMMA w, u = C s + E w solved with u = sat(u) (u_max), s' = PHI x + GAMMA w (states [x_hat 4, xi 2, zeta_lm 2, zeta_pa 2, q 2]; PHI, GAMMA have exact zeros outside their block structure, which a tick may skip: x_hat <- x_hat; xi <- xi, r; zeta_lm, zeta_pa <- x_hat and their own block; q <- x_hat, zeta, q lower triangular; y, u1a, u2a drive every state but xi); in PTOS mode x[4..6] = x[0..2] before the update; y_hat = C_Y x[0..4]; PTOS = {h1, h2, k1, u1_max} of u1 = sat(h2 (f(e) - v)); mode b (2-DOF) when |r - y| <= enter_um, back to PTOS when |r - y| > leave_um (dcf::DsaController)";

/// Everything `export --format json` writes for a `[dual_stage]` scenario: the run-time
/// coefficients of [`dcf::DsaController::new`] and its thresholds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DualStageExport {
    /// How the realization is evaluated ([`REALIZATION`]).
    pub realization: String,
    /// Controller sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The run-time coefficients (`f64`).
    pub raw: RawCoefficients,
    /// Enter threshold of the 2-DOF mode, µm.
    pub enter_um: f64,
    /// Leave threshold, µm.
    pub leave_um: f64,
    /// PTOS `α` (eq. (41)), for reference.
    pub ptos_alpha: f64,
    /// PTOS linear region `y_l`, µm (eq. (41)), for reference.
    pub ptos_linear_region_um: f64,
}

impl DualStageExport {
    /// The export of a design.
    pub fn from_design(d: &DualStageDesign) -> Result<Self, RuntimeError> {
        let ptos = *d.controller(StageKind::Dual)?.ptos();
        Ok(Self {
            realization: REALIZATION.to_string(),
            sample_rate_hz: 1.0 / d.setup.ts,
            raw: d.raw,
            enter_um: d.setup.enter_um,
            leave_um: d.setup.leave_um,
            ptos_alpha: d.ptos_alpha(),
            ptos_linear_region_um: ptos.linear_region(),
        })
    }

    /// The tables of the C and Rust outputs: `(identifier, rows, comment)`.
    pub fn tables(&self) -> Vec<crate::export::ExportTable> {
        let rows = |m: &[&[f64]]| m.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
        let r = &self.raw;
        let phi: Vec<&[f64]> = r.phi.iter().map(|x| x.as_slice()).collect();
        let gam: Vec<&[f64]> = r.gamma.iter().map(|x| x.as_slice()).collect();
        let c: Vec<&[f64]> = r.c.iter().map(|x| x.as_slice()).collect();
        let e: Vec<&[f64]> = r.e.iter().map(|x| x.as_slice()).collect();
        vec![
            (
                "dcf_phi".into(),
                rows(&phi),
                format!(
                    "{}. PHI (12 x 12), Tustin state transition",
                    self.realization
                ),
            ),
            (
                "dcf_gamma".into(),
                rows(&gam),
                "GAMMA (12 x 4), columns [r, y, u1a, u2a]".into(),
            ),
            (
                "dcf_c".into(),
                rows(&c),
                "C (2 x 12), V per state unit".into(),
            ),
            ("dcf_e".into(), rows(&e), "E = C GAMMA + D (2 x 4)".into()),
            (
                "dcf_c_y".into(),
                vec![r.c_y.to_vec()],
                "observer output row over x[0..4]".into(),
            ),
            (
                "dcf_u_max".into(),
                vec![r.u_max.to_vec()],
                "input limits {u1_max, u2_max}, V".into(),
            ),
            (
                "dcf_ptos".into(),
                vec![r.ptos.to_vec()],
                "PTOS {h1, h2, k1, u1_max} (eqs. 38-41)".into(),
            ),
            (
                "dcf_ptos_derived".into(),
                vec![vec![self.ptos_alpha, self.ptos_linear_region_um]],
                "PTOS {alpha, y_l um} (eq. 41)".into(),
            ),
            (
                "dcf_switch".into(),
                vec![vec![self.enter_um, self.leave_um]],
                "mode switch {enter_um, leave_um} (Fig. 7)".into(),
            ),
        ]
    }
}

/// Renders the export: JSON through [`crate::export::render_json`], C and Rust (`f32`)
/// through [`crate::export::render_tables`] (the one writer of every export), with
/// [`REALIZATION`] as the comment of the first table.
pub fn render_export(
    e: &DualStageExport,
    scenario: &str,
    format: Format,
    convention: Convention,
) -> Result<String, ExportError> {
    if format == Format::Json {
        return crate::export::render_json(e, convention);
    }
    let tables = e.tables();
    crate::export::render_tables(scenario, e.sample_rate_hz, &tables, format, convention)
}

/// Every designed coefficient of a `[dual_stage]` scenario in `format`.
pub fn export(
    s: &Scenario,
    section: &Spanned<DualStageSection>,
    file: &str,
    src: &str,
    format: Format,
    convention: Convention,
) -> Result<String, ScenarioError> {
    let d = design(s, section, file, src)?;
    let e = DualStageExport::from_design(&d).map_err(|e| unlocated(file, e.to_string()))?;
    render_export(&e, &scenario_name(s, file), format, convention)
        .map_err(|e| unlocated(file, e.to_string()))
}
