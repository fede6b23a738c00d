//! The `[dual_stage]` section of a scenario file: the DCF paper's stage (a linear motor (LM)
//! carrying a piezo actuator (PA), `y = y₁ + y₂`), its 2-DOF controller designed by doubly
//! coprime factorization, the PTOS for steps beyond the PA range, the mode switch of Fig. 7,
//! the shock disturbance, the payload case and the experiments of Section IV.
//!
//! Units: µm, V, s, kg; frequencies in Hz unless a key says `rad_s`. The schema with every key
//! is in `scenarios/README.md` (`### [dual_stage]`); `scenarios/dcf.toml` is the paper's
//! setup. [`DualStageSection::setup`] validates the section into a plain [`DualStageSetup`]
//! and reports the first violated rule as `FILE:LINE:COLUMN: message` at the offending key.

use super::{located, Scenario, ScenarioError};
use serde::Deserialize;
use toml::Spanned;

/// `[dual_stage]`: the DCF paper's dual-stage actuator (linear motor + piezo, 2-DOF DCF, PTOS).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DualStageSection {
    /// Exact plant sub-steps per controller tick (≥ 1): the plant and the shock filter are
    /// advanced by their matrix exponential over `T_s / plant_substeps`, the shock `d(t)` held
    /// at each sub-step's mid-point.
    pub plant_substeps: Spanned<i64>,
    /// `[dual_stage.lm]`: the LM `G₁ = k₁/s²` (eq. (17)).
    pub lm: Spanned<LmSpec>,
    /// `[dual_stage.pa]`: the PA `G₂ = k₂/(s² + a s + b)` (eq. (18)).
    pub pa: Spanned<PaSpec>,
    /// `[dual_stage.gains]`: `F = diag(F₁, F₂)`, `L` (eq. (20)).
    pub gains: Spanned<GainsSpec>,
    /// `[dual_stage.two_dof]`: `η`, `β` (R, eqs. 21–24), `γ` (Q, eqs. 30–31).
    pub two_dof: Spanned<TwoDofSpec>,
    /// `[dual_stage.ptos]`: the PTOS of eqs. (38)–(41) (optional: `[h₁ h₂] = F₁`).
    pub ptos: Option<Spanned<PtosSpec>>,
    /// `[dual_stage.switching]`: the thresholds of the mode switch (Fig. 7).
    pub switching: Spanned<SwitchingSpec>,
    /// `[dual_stage.shock]`: the shock filter `W` and the half-sine `d` (Section III-A).
    pub shock: Spanned<ShockSpec>,
    /// `[dual_stage.payload]`: the payload of Table 1 (optional).
    pub payload: Option<Spanned<PayloadSpec>>,
    /// `[dual_stage.gamma_search]`: the γ search of eqs. (36)–(37) (optional).
    pub gamma_search: Option<Spanned<GammaSearchSpec>>,
    /// `[dual_stage.metrics]`: how J and the settling time are measured.
    pub metrics: Spanned<MetricsSpec>,
    /// `[dual_stage.run]`: what `nanoservo run` simulates (optional; default: dual stage,
    /// nominal plant, no shock).
    pub run: Option<Spanned<RunSpec>>,
    /// `[dual_stage.experiments]`: the runs of Section IV (`reproduce dcf` only).
    pub experiments: Option<Spanned<ExperimentsSpec>>,
    /// `[dual_stage.figures]`: the parameter sweeps of the Fig. 4 analogue (`reproduce dcf`).
    pub figures: Option<Spanned<FiguresSpec>>,
}

/// `[dual_stage.lm]`: the linear motor, eq. (17).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LmSpec {
    /// `k₁` of `G₁ = k₁/s²`, µm/(s²·V) (> 0).
    pub k1: Spanned<f64>,
    /// Input limit `ū₁`, V (> 0): `|u₁| ≤ ū₁`; also the PTOS saturation level.
    pub u_max_v: Spanned<f64>,
}

/// `[dual_stage.pa]`: the piezo actuator, eq. (18).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaSpec {
    /// `k₂`, µm/(s²·V) (> 0).
    pub k2: Spanned<f64>,
    /// Damping coefficient `a`, 1/s (≥ 0).
    pub a: Spanned<f64>,
    /// Stiffness coefficient `b`, 1/s² (> 0).
    pub b: Spanned<f64>,
    /// Input limit `ū₂`, V (> 0); also the bound of eq. (37).
    pub u_max_v: Spanned<f64>,
    /// Travel range: `|y₂| ≤ stroke_um`, µm (> 0); `run` reports the peak `|y₂|` against it.
    pub stroke_um: Spanned<f64>,
}

/// `[dual_stage.gains]`: the state-feedback and observer gains of eq. (20).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSpec {
    /// `F₁` (LM block), V/µm and V·s/µm; `A₁ − B₁F₁` must be Hurwitz.
    pub f1: Spanned<[f64; 2]>,
    /// `F₂` (PA block); `A₂ − B₂F₂` must be Hurwitz.
    pub f2: Spanned<[f64; 2]>,
    /// `L = [L₁; L₂]` (4×1), 1/s and 1/s²; `A − LC` must be Hurwitz.
    pub l: Spanned<[f64; 4]>,
}

/// `[dual_stage.two_dof]`: the free parameters of the 2-DOF design (Section III-B).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoDofSpec {
    /// `η` of the lag `(ηs + 1)⁻²` in `R` (eqs. 21–24), s (> 0).
    pub eta_s: Spanned<f64>,
    /// `β ∈ [0, 1]`: the PA's share of the disturbance rejection in `R` (eq. (27)).
    pub beta: Spanned<f64>,
    /// `γ ∈ [0, 1]`: the PA's share of the step response in `Q₂` (eq. (31)).
    pub gamma: Spanned<f64>,
}

/// `[dual_stage.ptos]`: the PTOS of eqs. (38)–(41).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PtosSpec {
    /// `[h₁, h₂]` (> 0), V/µm and V·s/µm; absent: `[h₁ h₂] = F₁` (the paper's choice, which
    /// makes the PTOS linear region the 2-DOF controller's LM law).
    pub h: Option<Spanned<[f64; 2]>>,
}

/// `[dual_stage.switching]`: the mode switch of Fig. 7 with hysteresis.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingSpec {
    /// Enter the 2-DOF mode when `|r − y| ≤ enter_um`, µm (> 0; the paper: the PA range).
    pub enter_um: Spanned<f64>,
    /// Fall back to the PTOS when `|r − y| > leave_um`, µm (≥ `enter_um`).
    pub leave_um: Spanned<f64>,
}

/// `[dual_stage.shock]`: `W = filter_gain/(filter_tau_s s + 1)` into the LM input and the
/// half-sine `d(t) = sin(omega_rad_s (t − t₀))` for `duration_s` (Section III-A).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShockSpec {
    /// Gain of `W`, V per unit of `d` (finite).
    pub filter_gain: Spanned<f64>,
    /// Time constant of `W`, s (> 0).
    pub filter_tau_s: Spanned<f64>,
    /// Angular frequency of the half-sine, rad/s (> 0).
    pub omega_rad_s: Spanned<f64>,
    /// Duration of the half-sine, s (> 0).
    pub duration_s: Spanned<f64>,
}

/// `[dual_stage.payload]`: a payload on the LM platform (Table 1 "w/ load"): `k₁` becomes
/// `k₁ m₀/(m₀ + m)`; the controller is not redesigned.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Payload `m`, kg (≥ 0).
    pub mass_kg: Spanned<f64>,
    /// LM moving mass `m₀`, kg (> 0; the paper does not give it: an assumption).
    pub lm_moving_mass_kg: Spanned<f64>,
}

/// `[dual_stage.gamma_search]`: the largest `γ ∈ [0, 1]` with `‖T_yr‖∞ ≤ tyr_max` (eq. (36))
/// and peak `|u₂| ≤ pa.u_max_v` for a step of `step_um` (eq. (37)).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GammaSearchSpec {
    /// Bound on `‖T_yr‖∞` (≥ 1).
    pub tyr_max: Spanned<f64>,
    /// Step of eq. (37), µm (> 0).
    pub step_um: Spanned<f64>,
}

/// `[dual_stage.metrics]`: the performance measures of Section IV.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// `J = Σ e² T_s` over the first `j_horizon_s` of a run, s (> 0).
    pub j_horizon_s: Spanned<f64>,
    /// Settling: the first time after which `|e| ≤ settle_band_um` for the rest of the run, µm
    /// (> 0).
    pub settle_band_um: Spanned<f64>,
}

/// Which controller `run` simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StageKind {
    /// Fig. 7: PTOS beyond the PA range, the 2-DOF controller within it.
    #[default]
    Dual,
    /// Section IV's baseline: the PTOS on the LM for any reference, PA off.
    Single,
}

/// `[dual_stage.run]`: the simulation of `nanoservo run` (the file's `[reference]` for
/// `duration_s`).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// `"dual"` (default) or `"single"`.
    #[serde(default)]
    pub stage: StageKind,
    /// Simulate the plant carrying `[dual_stage.payload]` (default false).
    pub payload: Option<Spanned<bool>>,
    /// Inject the shock at `t₀ = shock_t0_s`, s (≥ 0; absent: no shock).
    pub shock_t0_s: Option<Spanned<f64>>,
}

/// `[dual_stage.experiments]`: the runs of Section IV (`reproduce dcf`), each `duration_s`
/// long.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentsSpec {
    /// The steps of Table 1, µm (each > 0, at least one).
    pub table1_steps_um: Spanned<Vec<f64>>,
    /// Reference step of the shock run (Fig. 9), µm (> 0).
    pub shock_step_um: Spanned<f64>,
    /// Shock onset `t₀` of the shock run, s (0 ≤ t₀ < duration_s).
    pub shock_t0_s: Spanned<f64>,
    /// The step beyond the PA range (Fig. 10), µm (> 0).
    pub long_step_um: Spanned<f64>,
}

/// `[dual_stage.figures]`: the parameter sweeps of the Fig. 4 analogue.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiguresSpec {
    /// `η` values of Fig. 4(a) (`T_yd`), s (each > 0).
    pub fig4_eta_s: Spanned<Vec<f64>>,
    /// `β` values of Fig. 4(b) (`Γ`), each in [0, 1].
    pub fig4_beta: Spanned<Vec<f64>>,
}

/// The validated section: plain numbers, units as in [`DualStageSection`].
#[derive(Clone, Debug, PartialEq)]
pub struct DualStageSetup {
    /// Controller sample time `T_s = 1/sample_rate_hz`, s.
    pub ts: f64,
    /// Simulated time of every run, s (top-level `duration_s`).
    pub duration_s: f64,
    /// Plant sub-steps per tick.
    pub plant_substeps: usize,
    /// `k₁`, µm/(s²·V).
    pub k1: f64,
    /// `k₂`, µm/(s²·V).
    pub k2: f64,
    /// `a`, 1/s.
    pub a: f64,
    /// `b`, 1/s².
    pub b: f64,
    /// `[ū₁, ū₂]`, V.
    pub u_max: [f64; 2],
    /// PA stroke, µm.
    pub pa_stroke_um: f64,
    /// `F₁`.
    pub f1: [f64; 2],
    /// `F₂`.
    pub f2: [f64; 2],
    /// `L`.
    pub l: [f64; 4],
    /// `η`, s.
    pub eta_s: f64,
    /// `β`.
    pub beta: f64,
    /// `γ`.
    pub gamma: f64,
    /// PTOS `[h₁, h₂]` (`F₁` when not given).
    pub ptos_h: [f64; 2],
    /// Enter threshold, µm.
    pub enter_um: f64,
    /// Leave threshold, µm.
    pub leave_um: f64,
    /// Gain of `W`, V.
    pub shock_filter_gain: f64,
    /// Time constant of `W`, s.
    pub shock_filter_tau_s: f64,
    /// Half-sine `ω`, rad/s.
    pub shock_omega_rad_s: f64,
    /// Half-sine duration, s.
    pub shock_duration_s: f64,
    /// `(payload m, LM moving mass m₀)`, kg.
    pub payload: Option<(f64, f64)>,
    /// `(tyr_max, step_um)` of the γ search.
    pub gamma_search: Option<(f64, f64)>,
    /// J horizon, s.
    pub j_horizon_s: f64,
    /// Settling band, µm.
    pub settle_band_um: f64,
    /// `run`: the controller.
    pub run_stage: StageKind,
    /// `run`: simulate with the payload.
    pub run_payload: bool,
    /// `run`: shock onset, s.
    pub run_shock_t0_s: Option<f64>,
    /// Section IV runs (`reproduce dcf`).
    pub experiments: Option<Experiments>,
    /// Fig. 4 sweeps: `(η values s, β values)`.
    pub figures: Option<(Vec<f64>, Vec<f64>)>,
}

/// The validated `[dual_stage.experiments]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Experiments {
    /// Table 1 steps, µm.
    pub table1_steps_um: Vec<f64>,
    /// Shock-run step, µm.
    pub shock_step_um: f64,
    /// Shock onset, s.
    pub shock_t0_s: f64,
    /// Long step, µm.
    pub long_step_um: f64,
}

/// Checks one spanned number against `rule` (`ok`), naming the key.
fn num(
    file: &str,
    src: &str,
    key: &str,
    v: &Spanned<f64>,
    rule: &str,
    ok: impl Fn(f64) -> bool,
) -> Result<f64, ScenarioError> {
    let x = *v.get_ref();
    if x.is_finite() && ok(x) {
        Ok(x)
    } else {
        Err(located(
            file,
            src,
            v.span(),
            format!("[dual_stage] {key} = {x}: expected {rule}"),
        ))
    }
}

/// Checks every entry of a spanned list.
fn list(
    file: &str,
    src: &str,
    key: &str,
    v: &Spanned<Vec<f64>>,
    rule: &str,
    ok: impl Fn(f64) -> bool,
) -> Result<Vec<f64>, ScenarioError> {
    let xs = v.get_ref();
    if xs.is_empty() {
        return Err(located(
            file,
            src,
            v.span(),
            format!("[dual_stage] {key}: expected at least one value"),
        ));
    }
    if let Some((i, x)) = xs
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && ok(**x)))
    {
        return Err(located(
            file,
            src,
            v.span(),
            format!("[dual_stage] {key}[{i}] = {x}: expected {rule}"),
        ));
    }
    Ok(xs.clone())
}

fn finite_array<const N: usize>(
    file: &str,
    src: &str,
    key: &str,
    v: &Spanned<[f64; N]>,
) -> Result<[f64; N], ScenarioError> {
    let xs = *v.get_ref();
    if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(located(
            file,
            src,
            v.span(),
            format!("[dual_stage] {key}[{i}] = {x}: expected a finite number"),
        ));
    }
    Ok(xs)
}

impl DualStageSection {
    /// Validates the section together with the top-level `sample_rate_hz` and `duration_s`
    /// of `s`; `file`/`src` locate the error at the offending key.
    pub fn setup(
        &self,
        s: &Scenario,
        file: &str,
        src: &str,
    ) -> Result<DualStageSetup, ScenarioError> {
        let fs = s.sample_rate(file, src)?;
        if !(s.duration_s.is_finite() && s.duration_s >= 0.0) {
            return Err(ScenarioError {
                file: file.to_string(),
                at: None,
                message: format!("duration_s = {}: expected >= 0 s", s.duration_s),
            });
        }
        let substeps = *self.plant_substeps.get_ref();
        if !(1..=10_000).contains(&substeps) {
            return Err(located(
                file,
                src,
                self.plant_substeps.span(),
                format!("[dual_stage] plant_substeps = {substeps}: expected 1 ..= 10000"),
            ));
        }
        let pos = |x: f64| x > 0.0;
        let (lm, pa) = (self.lm.get_ref(), self.pa.get_ref());
        let k1 = num(file, src, "lm.k1", &lm.k1, "> 0 um/(s^2 V)", pos)?;
        let u1 = num(file, src, "lm.u_max_v", &lm.u_max_v, "> 0 V", pos)?;
        let k2 = num(file, src, "pa.k2", &pa.k2, "> 0 um/(s^2 V)", pos)?;
        let a = num(file, src, "pa.a", &pa.a, ">= 0 1/s", |x| x >= 0.0)?;
        let b = num(file, src, "pa.b", &pa.b, "> 0 1/s^2", pos)?;
        let u2 = num(file, src, "pa.u_max_v", &pa.u_max_v, "> 0 V", pos)?;
        let stroke = num(file, src, "pa.stroke_um", &pa.stroke_um, "> 0 um", pos)?;
        let g = self.gains.get_ref();
        let f1 = finite_array(file, src, "gains.f1", &g.f1)?;
        let f2 = finite_array(file, src, "gains.f2", &g.f2)?;
        let l = finite_array(file, src, "gains.l", &g.l)?;
        let t = self.two_dof.get_ref();
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        let eta = num(file, src, "two_dof.eta_s", &t.eta_s, "> 0 s", pos)?;
        let beta = num(file, src, "two_dof.beta", &t.beta, "0 <= beta <= 1", unit)?;
        let gamma = num(
            file,
            src,
            "two_dof.gamma",
            &t.gamma,
            "0 <= gamma <= 1",
            unit,
        )?;
        let ptos_h = match self.ptos.as_ref().and_then(|p| p.get_ref().h.as_ref()) {
            Some(h) => {
                let v = finite_array(file, src, "ptos.h", h)?;
                if !v.iter().all(|x| *x > 0.0) {
                    return Err(located(
                        file,
                        src,
                        h.span(),
                        format!("[dual_stage] ptos.h = {v:?}: expected h1 > 0 and h2 > 0"),
                    ));
                }
                v
            }
            None => f1,
        };
        let sw = self.switching.get_ref();
        let enter = num(file, src, "switching.enter_um", &sw.enter_um, "> 0 um", pos)?;
        let leave = num(
            file,
            src,
            "switching.leave_um",
            &sw.leave_um,
            &format!(">= switching.enter_um = {enter} um"),
            |x| x >= enter,
        )?;
        let sh = self.shock.get_ref();
        let wg = num(
            file,
            src,
            "shock.filter_gain",
            &sh.filter_gain,
            "finite",
            |_| true,
        )?;
        let wt = num(
            file,
            src,
            "shock.filter_tau_s",
            &sh.filter_tau_s,
            "> 0 s",
            pos,
        )?;
        let om = num(
            file,
            src,
            "shock.omega_rad_s",
            &sh.omega_rad_s,
            "> 0 rad/s",
            pos,
        )?;
        let sd = num(file, src, "shock.duration_s", &sh.duration_s, "> 0 s", pos)?;
        let payload = match &self.payload {
            Some(p) => {
                let p = p.get_ref();
                let m = num(file, src, "payload.mass_kg", &p.mass_kg, ">= 0 kg", |x| {
                    x >= 0.0
                })?;
                let m0 = num(
                    file,
                    src,
                    "payload.lm_moving_mass_kg",
                    &p.lm_moving_mass_kg,
                    "> 0 kg",
                    pos,
                )?;
                Some((m, m0))
            }
            None => None,
        };
        let gamma_search = match &self.gamma_search {
            Some(gs) => {
                let gs = gs.get_ref();
                let tm = num(
                    file,
                    src,
                    "gamma_search.tyr_max",
                    &gs.tyr_max,
                    ">= 1",
                    |x| x >= 1.0,
                )?;
                let st = num(
                    file,
                    src,
                    "gamma_search.step_um",
                    &gs.step_um,
                    "> 0 um",
                    pos,
                )?;
                Some((tm, st))
            }
            None => None,
        };
        let me = self.metrics.get_ref();
        let jh = num(
            file,
            src,
            "metrics.j_horizon_s",
            &me.j_horizon_s,
            "> 0 s",
            pos,
        )?;
        let band = num(
            file,
            src,
            "metrics.settle_band_um",
            &me.settle_band_um,
            "> 0 um",
            pos,
        )?;
        let run = self
            .run
            .as_ref()
            .map(|r| r.get_ref().clone())
            .unwrap_or_default();
        let run_payload = run.payload.as_ref().is_some_and(|p| *p.get_ref());
        if let Some(p) = run
            .payload
            .as_ref()
            .filter(|_| run_payload && payload.is_none())
        {
            return Err(located(
                file,
                src,
                p.span(),
                "[dual_stage] run.payload = true needs a [dual_stage.payload] table",
            ));
        }
        let run_shock = match &run.shock_t0_s {
            Some(t0) => Some(num(file, src, "run.shock_t0_s", t0, ">= 0 s", |x| {
                x >= 0.0
            })?),
            None => None,
        };
        let experiments = match &self.experiments {
            Some(e) => {
                let e = e.get_ref();
                let dur = s.duration_s;
                Some(Experiments {
                    table1_steps_um: list(
                        file,
                        src,
                        "experiments.table1_steps_um",
                        &e.table1_steps_um,
                        "> 0 um",
                        pos,
                    )?,
                    shock_step_um: num(
                        file,
                        src,
                        "experiments.shock_step_um",
                        &e.shock_step_um,
                        "> 0 um",
                        pos,
                    )?,
                    shock_t0_s: num(
                        file,
                        src,
                        "experiments.shock_t0_s",
                        &e.shock_t0_s,
                        &format!("0 <= t0 < duration_s = {dur} s"),
                        |x| (0.0..dur).contains(&x),
                    )?,
                    long_step_um: num(
                        file,
                        src,
                        "experiments.long_step_um",
                        &e.long_step_um,
                        "> 0 um",
                        pos,
                    )?,
                })
            }
            None => None,
        };
        let figures = match &self.figures {
            Some(f) => {
                let f = f.get_ref();
                Some((
                    list(file, src, "figures.fig4_eta_s", &f.fig4_eta_s, "> 0 s", pos)?,
                    list(
                        file,
                        src,
                        "figures.fig4_beta",
                        &f.fig4_beta,
                        "0 <= beta <= 1",
                        unit,
                    )?,
                ))
            }
            None => None,
        };
        Ok(DualStageSetup {
            ts: 1.0 / fs,
            duration_s: s.duration_s,
            plant_substeps: substeps as usize,
            k1,
            k2,
            a,
            b,
            u_max: [u1, u2],
            pa_stroke_um: stroke,
            f1,
            f2,
            l,
            eta_s: eta,
            beta,
            gamma,
            ptos_h,
            enter_um: enter,
            leave_um: leave,
            shock_filter_gain: wg,
            shock_filter_tau_s: wt,
            shock_omega_rad_s: om,
            shock_duration_s: sd,
            payload,
            gamma_search,
            j_horizon_s: jh,
            settle_band_um: band,
            run_stage: run.stage,
            run_payload,
            run_shock_t0_s: run_shock,
            experiments,
            figures,
        })
    }
}
