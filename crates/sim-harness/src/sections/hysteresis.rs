//! `run` and `export` of a scenario with a `[hysteresis]` section (the hysteresis paper's
//! stage: Coleman-Hodgdon plant, inverse compensator or linear feed-forward).
//!
//! Both go through the stage's code ([`crate::stages::hysteresis`], shared with the paper's
//! reproduction):
//! [`design_stage`] designs the feed-forward of `[hysteresis.run]` and [`simulate_stage`] is
//! the one simulation of every hysteresis run, so `nanoservo run scenarios/hysteresis.toml`
//! gives exactly the numbers of `nanoservo reproduce hysteresis` for the same case (tested).
//!
//! # `run`
//! Simulates the `[hysteresis.run]` plant set under its compensator (or linear feed-forward
//! `u = r/K̂`) for `duration_s` on the run's set reference (or a top-level `[reference]`), with
//! the `[hysteresis.realistic]` mode and noise if `realistic = true`. Reports over the last
//! `evaluate_last_s` (default 20 % of the run) the RMS and maximum of the recorded error
//! `e(k) = r(k−1) − x(k)` (µm, measured `x`), the largest `|u|` (V) of the run, and the
//! stationary error: `max |e|` over the last reference period (on the noise-free displacement
//! for realistic runs; over the evaluation window for a top-level `[reference]`).
//!
//! # `export`
//! The run-time constants of the designed feed-forward: `(α, β, γ)` and `(a, b, c)` of
//! eq. (4), `1/c`, the bound `b/a` of `ŵ_h` (µm), or the linear gain `K̂`; plus, with
//! `[hysteresis.identification]`, the RLS settings (λ, `θ̂(0)`, `P(0)`, `R0`, `dt`) and the
//! regressor low-pass `W_p` as a first-order section (sign convention as [`crate::export`]).

use super::SectionOutput;
use crate::export::{self as ex, Convention, Format};
use crate::scenario_file::hysteresis::{validate, HysteresisSection, Setup};
use crate::scenario_file::{located, Scenario, ScenarioError};
use crate::stages::hysteresis::trace::{csv, last_period};
use crate::stages::hysteresis::{design_stage, simulate_stage, Feedforward, Periodic, StageDesign};
use afc_core::hysteresis_compensator::ChCoefficients;
use afc_core::Biquad;
use hysteresis::FirstOrderLowpass;
use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, Table};
use serde::{Deserialize, Serialize};
use toml::Spanned;

/// What `run --json` prints for a `[hysteresis]` scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HysteresisRunReport {
    /// Scenario name.
    pub scenario: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Plant set.
    pub plant: String,
    /// Compensator set (`null`: linear feed-forward).
    pub compensator: Option<String>,
    /// The reference: a set name or `"[reference]"`.
    pub reference: String,
    /// Whether the `[hysteresis.realistic]` mode and noise were simulated.
    pub realistic: bool,
    /// `(a, b, c)` of eq. (4) of the compensator (1/V, µm/V, µm/V).
    pub coefficients: Option<ChCoefficients<f64>>,
    /// Linear feed-forward gain `K̂`, µm/V.
    pub linear_gain_um_per_v: Option<f64>,
    /// Length of the evaluation window, s.
    pub evaluate_last_s: f64,
    /// RMS of `e` over the window, µm (`null` without simulation).
    pub error_rms_um: Option<f64>,
    /// Max `|e|` over the window, µm.
    pub error_max_um: Option<f64>,
    /// Max `|u|` over the run, V.
    pub max_abs_u_v: Option<f64>,
    /// Stationary error (module docs), µm.
    pub stationary_error_um: Option<f64>,
    /// Window of the stationary error, s.
    pub stationary_window_s: Option<f64>,
}

fn setup_and_run(
    s: &Scenario,
    section: &Spanned<HysteresisSection>,
    file: &str,
    src: &str,
) -> Result<
    (
        Setup,
        crate::scenario_file::hysteresis::RunSettings,
        StageDesign,
    ),
    ScenarioError,
> {
    let setup = validate(s, section, file, src)?;
    let at = |m: String| located(file, src, section.span(), m);
    let rs = setup.run.ok_or_else(|| {
        at("[hysteresis.run] is missing; `nanoservo run` and `export` need it".into())
    })?;
    let design = design_stage(&setup, &rs).map_err(|e| at(e.to_string()))?;
    Ok((setup, rs, design))
}

fn name_of(setup: &Setup, i: usize) -> String {
    setup.sets.get(i).map_or(String::new(), |s| s.name.clone())
}

/// Designs and simulates a `[hysteresis]` scenario (module docs).
pub fn run(
    s: &Scenario,
    section: &Spanned<HysteresisSection>,
    file: &str,
    src: &str,
) -> Result<SectionOutput, ScenarioError> {
    let (setup, rs, design) = setup_and_run(s, section, file, src)?;
    let at = |m: String| located(file, src, section.span(), m);
    let ticks = (setup.duration_s * setup.fs_hz).round() as usize;
    let (reference, period, ref_label) = if s.reference.is_some() {
        let r = crate::run::reference_samples(s, file, src, ticks.max(1))?;
        (Periodic(r), None, "[reference]".to_string())
    } else {
        let n = design.reference.len();
        (
            design.reference.clone(),
            Some(n),
            name_of(&setup, rs.reference),
        )
    };
    let coefficients = match design.feedforward {
        Feedforward::Compensated(c) => Some(c.coefficients()),
        Feedforward::Linear { .. } => None,
    };
    let eval_n = setup
        .evaluate_last_s
        .map_or(ticks / 5, |w| (w * setup.fs_hz).round() as usize)
        .clamp(1, ticks.max(1));
    let mut report = HysteresisRunReport {
        scenario: setup.name.clone(),
        sample_rate_hz: setup.fs_hz,
        duration_s: setup.duration_s,
        plant: name_of(&setup, rs.plant),
        compensator: rs.compensator.map(|j| name_of(&setup, j)),
        reference: ref_label,
        realistic: rs.realistic,
        coefficients,
        linear_gain_um_per_v: design.linear_gain,
        evaluate_last_s: eval_n as f64 * setup.ts,
        error_rms_um: None,
        error_max_um: None,
        max_abs_u_v: None,
        stationary_error_um: None,
        stationary_window_s: None,
    };
    let mut files = Vec::new();
    if ticks > 0 {
        let plant = setup
            .sets
            .get(rs.plant)
            .map(|p| p.params)
            .ok_or_else(|| at("plant set out of range".into()))?;
        let realistic = if rs.realistic {
            setup.realistic.as_ref()
        } else {
            None
        };
        let sim = simulate_stage(
            &setup,
            plant,
            design.feedforward,
            &reference,
            ticks,
            realistic,
        )
        .map_err(|e| at(e.to_string()))?;
        let tr = &sim.trace;
        let e = &tr.e[0][tr.len().saturating_sub(eval_n)..];
        let n = e.len().max(1) as f64;
        report.error_rms_um = Some((e.iter().map(|v| v * v).sum::<f64>() / n).sqrt());
        report.error_max_um = Some(e.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        report.max_abs_u_v = Some(tr.u[0].iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        let st_n = period.unwrap_or(eval_n).min(ticks);
        report.stationary_error_um = Some(sim.stationary_error(st_n));
        report.stationary_window_s = Some(st_n as f64 * setup.ts);
        files.push(("trace.csv".to_string(), csv(tr, tr.len()).into_bytes()));
        files.push((
            "stage.svg".to_string(),
            figure(&report, tr, eval_n).into_bytes(),
        ));
    }
    let json = serde_json::to_value(&report).map_err(|e| at(e.to_string()))?;
    let pretty = serde_json::to_string_pretty(&json).map_err(|e| at(e.to_string()))? + "\n";
    files.push(("report.json".to_string(), pretty.into_bytes()));
    Ok(SectionOutput {
        json,
        text: render(&report),
        files,
    })
}

/// The human-readable summary of a run.
pub fn render(r: &HysteresisRunReport) -> String {
    let mut t = Table::new(["quantity", "value"]).title(format!(
        "{}: hysteresis stage at {} kHz",
        if r.scenario.is_empty() {
            "scenario"
        } else {
            &r.scenario
        },
        r.sample_rate_hz / 1000.0
    ));
    let opt = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |x| num(x, p));
    t.row(["plant set".to_string(), r.plant.clone()]);
    t.row([
        "feed-forward".to_string(),
        match &r.compensator {
            Some(c) => format!("compensator, set {c}"),
            None => "linear u = r/K".to_string(),
        },
    ]);
    if let Some(c) = &r.coefficients {
        t.row([
            "a [1/V], b [um/V], c [um/V]".to_string(),
            format!("{:.4e}, {:.4e}, {:.4e}", c.a(), c.b(), c.c()),
        ]);
    }
    if let Some(k) = r.linear_gain_um_per_v {
        t.row(["K (least squares) [um/V]".to_string(), num(k, 5)]);
    }
    t.row(["reference".to_string(), r.reference.clone()]);
    t.row([
        "realistic (mode + noise)".to_string(),
        r.realistic.to_string(),
    ]);
    t.row(["simulated [s]".to_string(), num(r.duration_s, 3)]);
    t.row([
        format!("error RMS, last {} s [um]", num(r.evaluate_last_s, 3)),
        opt(r.error_rms_um, 5),
    ]);
    t.row([
        format!("error MAX, last {} s [um]", num(r.evaluate_last_s, 3)),
        opt(r.error_max_um, 5),
    ]);
    t.row([
        format!(
            "stationary error, last {} s [um]",
            opt(r.stationary_window_s, 3)
        ),
        r.stationary_error_um
            .map_or("-".into(), |x| format!("{x:.3e}")),
    ]);
    t.row(["max |u| [V]".to_string(), opt(r.max_abs_u_v, 3)]);
    t.render()
}

fn figure(r: &HysteresisRunReport, tr: &crate::sim::Trace, n: usize) -> String {
    let (t, rr, _, x, e) = last_period(tr, n);
    Figure::new(&format!(
        "{}: plant {}, {}",
        r.scenario,
        r.plant,
        r.compensator
            .as_ref()
            .map_or("linear feed-forward".to_string(), |c| format!(
                "compensator {c}"
            ))
    ))
    .panel(
        Panel::new(
            "reference and displacement (evaluation window)",
            Axis::linear("t [s]"),
            Axis::linear("[um]"),
        )
        .with(Series::dashed("r", t.clone(), rr.clone()))
        .with(Series::line("x", t.clone(), x.clone())),
    )
    .panel(
        Panel::new("error", Axis::linear("t [s]"), Axis::linear("e [um]")).with(Series::line(
            "e = r - x",
            t,
            e,
        )),
    )
    .panel(
        Panel::new(
            "reference-to-displacement map",
            Axis::linear("r [um]"),
            Axis::linear("x [um]"),
        )
        .with(Series::line("x(r)", rr, x)),
    )
    .render()
}

// ---------------------------------------------------------------------------------------------
// Export

/// The online identification's run-time settings (Appendix A).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedIdentification {
    /// Forgetting factor λ of the identification runs, 1/s.
    pub lambda: f64,
    /// Forgetting factor of the adaptive loop, 1/s (if `[hysteresis.adaptive]` is given).
    pub adaptive_lambda: Option<f64>,
    /// `θ̂(0) = (α̂, β̂, γ̂)`.
    pub theta0: [f64; 3],
    /// `P(0)` diagonal.
    pub p0: [f64; 3],
    /// Covariance bound `R0` (Frobenius norm).
    pub r0: f64,
    /// Integration step, s.
    pub dt: f64,
    /// Regressor filter cut-off, Hz.
    pub regressor_cutoff_hz: f64,
    /// `W_p(z)` of the regressors (Tustin, pre-warped), a first-order section.
    pub regressor_lowpass: Biquad<f64>,
}

/// Everything `export --format json` writes for a `[hysteresis]` scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedHysteresis {
    /// The sign convention of the filter sections, in words.
    pub sign_convention: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Compensator set (`None`: linear feed-forward).
    pub compensator_set: Option<String>,
    /// `(α, β, γ)` of the compensator set (1/V, µm/V, µm/V²).
    pub theta: Option<[f64; 3]>,
    /// `(a, b, c)` of eq. (4): the run-time struct of
    /// [`afc_core::HysteresisCompensator::new`].
    pub compensator: Option<ChCoefficients<f64>>,
    /// `1/c`, V/µm.
    pub inv_c: Option<f64>,
    /// `b/a`, µm: the bound of `ŵ_h`.
    pub w_h_bound_um: Option<f64>,
    /// Linear feed-forward gain `K̂`, µm/V (`u = r/K̂`).
    pub linear_gain_um_per_v: Option<f64>,
    /// The online identification, if `[hysteresis.identification]` is given.
    pub identification: Option<ExportedIdentification>,
}

impl ExportedHysteresis {
    /// The export of a designed stage.
    pub fn from_design(setup: &Setup, design: &StageDesign) -> Result<Self, afc_core::FilterError> {
        let comp = match design.feedforward {
            Feedforward::Compensated(c) => Some(c.coefficients()),
            Feedforward::Linear { .. } => None,
        };
        let identification = match &setup.identification {
            Some(id) => Some(ExportedIdentification {
                lambda: id.lambda,
                adaptive_lambda: setup.adaptive.map(|a| a.lambda),
                theta0: id.theta0,
                p0: id.p0,
                r0: id.r0,
                dt: setup.ts,
                regressor_cutoff_hz: id.regressor_cutoff_hz,
                regressor_lowpass: FirstOrderLowpass::new(id.regressor_cutoff_hz, setup.ts)?
                    .section(),
            }),
            None => None,
        };
        Ok(Self {
            sign_convention: ex::PAPERS_CONVENTION.to_string(),
            sample_rate_hz: setup.fs_hz,
            compensator_set: design.compensator.map(|j| name_of(setup, j)),
            theta: design
                .compensator
                .and_then(|j| setup.sets.get(j))
                .map(|s| s.params.theta()),
            compensator: comp,
            inv_c: comp.map(|c| 1.0 / c.c()),
            w_h_bound_um: comp.map(|c| c.w_h_bound()),
            linear_gain_um_per_v: design.linear_gain,
            identification,
        })
    }

    /// The tables of the C and Rust outputs: `(identifier, rows, comment)`.
    fn tables(&self, c: Convention) -> Vec<ex::ExportTable> {
        let mut t = Vec::new();
        if let (Some(th), Some(k), Some(inv_c), Some(bound)) =
            (self.theta, self.compensator, self.inv_c, self.w_h_bound_um)
        {
            t.push((
                "compensator_theta".to_string(),
                vec![th.to_vec()],
                format!(
                    "compensator set `{}`: {{alpha [1/V], beta [um/V], gamma [um/V^2]}} of eq. (1)",
                    self.compensator_set.clone().unwrap_or_default()
                ),
            ));
            t.push((
                "compensator".to_string(),
                vec![vec![k.a(), k.b(), k.c(), inv_c, bound]],
                "inverse compensator eqs. (14)/(17): {a [1/V], b [um/V], c [um/V], 1/c [V/um], \
                 b/a [um]}; u = (r - w_h)/c"
                    .to_string(),
            ));
        }
        if let Some(k) = self.linear_gain_um_per_v {
            t.push((
                "linear_gain".to_string(),
                vec![vec![k]],
                "linear feed-forward gain K [um/V] of eq. (11): u = r/K".to_string(),
            ));
        }
        if let Some(id) = &self.identification {
            t.push((
                "rls_theta0".to_string(),
                vec![id.theta0.to_vec()],
                "RLS start {alpha, beta, gamma} (Appendix A)".to_string(),
            ));
            t.push((
                "rls_p0".to_string(),
                vec![id.p0.to_vec()],
                "RLS P(0) diagonal".to_string(),
            ));
            t.push((
                "rls_config".to_string(),
                vec![vec![
                    id.lambda,
                    id.adaptive_lambda.unwrap_or(id.lambda),
                    id.r0,
                    id.dt,
                ]],
                "RLS {lambda identification [1/s], lambda adaptive [1/s], R0, dt [s]}".to_string(),
            ));
            t.push((
                "regressor_lowpass_sos".to_string(),
                vec![ex::section_row(&id.regressor_lowpass, c).to_vec()],
                format!(
                    "regressor filter W_p, {} Hz first-order low-pass (one section)",
                    id.regressor_cutoff_hz
                ),
            ));
        }
        t
    }
}

/// Renders the export of `e` for scenario `scenario` (C header, Rust module or JSON), with the
/// sign convention at the top, through the one writer of every export
/// ([`crate::export::render_tables`] / [`crate::export::render_json`]).
pub fn render_export(
    e: &ExportedHysteresis,
    scenario: &str,
    format: Format,
    c: Convention,
) -> Result<String, ex::ExportError> {
    if format == Format::Json {
        return ex::render_json(e, c);
    }
    ex::render_tables(scenario, e.sample_rate_hz, &e.tables(c), format, c)
}

/// Every designed run-time constant of a `[hysteresis]` scenario in `format` (module docs).
pub fn export(
    s: &Scenario,
    section: &Spanned<HysteresisSection>,
    file: &str,
    src: &str,
    format: Format,
    convention: Convention,
) -> Result<String, ScenarioError> {
    let (setup, _, design) = setup_and_run(s, section, file, src)?;
    let at = |m: String| ScenarioError {
        file: file.to_string(),
        at: None,
        message: m,
    };
    let e = ExportedHysteresis::from_design(&setup, &design).map_err(|e| at(e.to_string()))?;
    let name = if setup.name.is_empty() {
        std::path::Path::new(file)
            .file_stem()
            .map_or("scenario".into(), |x| x.to_string_lossy().into_owned())
    } else {
        setup.name.clone()
    };
    render_export(&e, &name, format, convention).map_err(|e| at(e.to_string()))
}
