//! Reproduction of the hysteresis paper (Eielsen, Gravdahl, Pettersen, Rev. Sci. Instrum. 83,
//! 085001, 2012) at 50 kHz: Tables I–III, the online identification of Appendix A and the
//! adaptive loop, on the stage of [`sim_harness::stages::hysteresis`] (the design/simulation code
//! that `nanoservo run` uses for any `[hysteresis]` scenario).
//!
//! # Setup
//! The whole setup (Table I, the sample rate, the references, the identification and
//! adaptive-loop settings, the realistic extras, run lengths) is `scenarios/hysteresis.toml`,
//! read through [`crate::paper_files::load`] and validated into a
//! [`Setup`] by
//! [`sim_harness::scenario_file::hysteresis::validate`]. Only the paper's *reported* results
//! ([`PAPER_TABLE2`], [`PAPER_TABLE3`], [`PAPER_PRBS_CASE`]) and the evaluation criteria
//! ([`ID_CRITERION`], [`RECOVERY_UM`]) are in this module; everything else that needs a setup
//! value (the reliability and soak tests included) reads the file through [`paper_setup`].
//!
//! # What is simulated
//! The plant is the Coleman-Hodgdon model (1) with a parameter set ([`hysteresis::ChPlant`],
//! input linearly interpolated per step, Bogacki–Shampine RK3), and `x = w` (eq. (9));
//! "realistic" runs add a mechanical mode (`[hysteresis.realistic]`: 1.5 kHz, ζ = 0.05, unit DC
//! gain, exact ZOH) after the hysteresis and white sensor noise (5 nm rms). Every run goes
//! through [`sim_harness::sim::simulate`], via [`simulate_stage`].
//!
//! - **Linear feed-forward** (eq. (11)): `u = r/K̂` with `K̂` the least-squares gain of the
//!   stationary loop (eq. (12) solved non-recursively, [`hysteresis::fit_gain`]), iterated to
//!   its fixed point (`K̂` depends on the amplitude of `u = r/K̂`).
//! - **Compensation** (eqs. (14)/(17)): [`afc_core::HysteresisCompensator`].
//!
//! # Decisions (see the issue; each is tested)
//! - **Error alignment.** The model is rate-independent, so the displacement measured at tick
//!   `k` is the response to the command of tick `k−1`; the recorded error is
//!   `e(k) = r(k−1) − x(k)`, the error of the command whose response is measured (otherwise one
//!   tick of reference motion, 2 nm for 5 µm at 5 Hz, would hide the exactness of the matched
//!   compensator).
//! - **Stationary error** is `max |e|` over the last reference period after
//!   `hysteresis.stationary_periods` (8) periods, for the triangles and the PRBS alike; the
//!   loop contracts by `e^{−2aU}` per period, so 8 periods leave < 1e-4 of the start-up
//!   transient.
//! - **Where the paper's compensated residuals come from.** With a plant that *is* the model
//!   the compensator is exact (matched column, ~1e-10 µm). The residual of Table II is model
//!   mismatch; we reproduce it by compensating each row's plant with a *neighbouring* set,
//!   chosen by a computed rule ([`neighbour`]): the other set of the file closest in the
//!   relative parameter distance `max_i |θ_i/θ'_i − 1|`.
//! - **Identification** (`[hysteresis.identification]`) runs on linear feed-forward of the
//!   5 µm @ 5 Hz triangle with the set's Table I gain, filtered regressors at 2.5 kHz,
//!   λ = 0.1 /s, from the generic start `θ̂(0) = (1e-2, 1e-1, 1.5e-3)` (not derived from any
//!   Table I set) with `P(0) = 1e-4·I` (normalization dominant: `n_s² ≈ 1e-4·|φ|² ≫ 1` at the
//!   start) and `R0 = 10 ‖P(0)‖`. The adaptive loop uses λ = 0.2 /s, the fast end of the range
//!   in which the covariance does not freeze (with λ = 0.1 /s it recovers in about 34 s
//!   instead of 18 s).
//! - **Adaptive loop** ([`AdaptiveController`]): the firmware's run-time block
//!   [`hysteresis::AdaptiveCompensator`], identifying every tick and proposing `θ̂` to the
//!   compensator every [`hysteresis::DEFAULT_PROPOSE_EVERY`] = 50 ticks (1 ms; the decision is
//!   documented in `hysteresis::adaptive`).
//! - **PRBS start-up.** The PRBS period starts at −4.7 µm while the plant starts at rest, so
//!   the first tick is a large jump; it is a transient that the loop contracts away before the
//!   measured period.

pub mod output;

use crate::{ReproductionError, ReproductionOutput};
use afc_core::dsp_process::Split;
use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use hysteresis::{
    extremal_gain, AdaptiveCompensator, GainEstimator, RlsConfig, DEFAULT_PROPOSE_EVERY,
};
use report::table::{num, Table};
use serde::Serialize;
use sim_harness::scenario_file::hysteresis::{self as schema, ParamSet, SetReference, Setup};
use sim_harness::scenario_file::ScenarioError;
use sim_harness::sim::{simulate, Trace};
use sim_harness::stages::hysteresis::{
    compensated_error, identifier, last_max_abs_error, linear_error, ls_gain, param_set, required,
    set_params, set_reference, simulate_stage, stationary_periods, AdaptiveController, Feedforward,
    FfController, HysteresisPlant, Periodic,
};

/// Table II of the paper: (reference, linear feed-forward error µm, compensated error µm).
pub const PAPER_TABLE2: [(&str, f64, f64); 5] = [
    ("2.5 um @ 5.0 Hz", 0.20, 0.016),
    ("5.0 um @ 2.5 Hz", 0.54, 0.055),
    ("5.0 um @ 5.0 Hz", 0.54, 0.045),
    ("7.5 um @ 5.0 Hz", 0.93, 0.053),
    ("Filtered PRBS", 0.71, 0.30),
];
/// Table III of the paper: (plant/reference set, compensator set, error µm).
pub const PAPER_TABLE3: [(&str, &str, f64); 2] = [
    ("2.5 um @ 5.0 Hz", "7.5 um @ 5.0 Hz", 0.28),
    ("7.5 um @ 5.0 Hz", "2.5 um @ 5.0 Hz", 0.67),
];
/// The paper's PRBS result read as a mismatch case (Section IV.B, Table II): the filtered PRBS
/// compensated with the 5.0 µm @ 5.0 Hz set, (plant set, compensator set, error µm,
/// reduction %).
pub const PAPER_PRBS_CASE: (&str, &str, f64, f64) =
    ("Filtered PRBS", "5.0 um @ 5.0 Hz", 0.30, 59.0);
/// The identification criterion: `max_i |θ̂_i/θ_i − 1|` below 1 %.
pub const ID_CRITERION: f64 = 0.01;
/// The adaptive loop's recovery criterion: per-period `max |e|` below 0.01 µm.
pub const RECOVERY_UM: f64 = 0.01;

/// The paper's setup: `scenarios/hysteresis.toml`, validated.
pub fn paper_setup() -> Result<Setup, ScenarioError> {
    paper_setup_with(&[])
}

/// The paper's setup with `overrides` (dotted paths, e.g. `hysteresis.triangle.blend`).
pub fn paper_setup_with(overrides: &[(String, toml::Value)]) -> Result<Setup, ScenarioError> {
    let (s, src) = crate::paper_files::load("hysteresis.toml", overrides)?;
    let file = "scenarios/hysteresis.toml";
    let section = s.hysteresis.as_ref().ok_or_else(|| ScenarioError {
        file: file.to_string(),
        at: None,
        message: "expected a [hysteresis] section".into(),
    })?;
    schema::validate(&s, section, file, &src)
}
fn index(s: &Setup, name: &str) -> Result<usize, ReproductionError> {
    s.index(name)
        .ok_or_else(|| ReproductionError::NoSetNamed(name.to_string()))
}

/// The neighbouring set of set `i` (see the module docs): the other set of the scenario with
/// the smallest relative parameter distance `max_j |θ_j/θ'_j − 1|`.
pub fn neighbour(setup: &Setup, i: usize) -> usize {
    let th = |k: usize| setup.sets.get(k).map_or([1.0; 3], |s| s.params.theta());
    let dist = |a: [f64; 3], b: [f64; 3]| {
        a.iter()
            .zip(b)
            .fold(0.0_f64, |m, (x, y)| m.max((x / y - 1.0).abs()))
    };
    (0..setup.sets.len())
        .filter(|&k| k != i)
        .min_by(|&a, &b| dist(th(i), th(a)).total_cmp(&dist(th(i), th(b))))
        .unwrap_or(0)
}

/// The reference of set `i` of the paper file (`scenarios/hysteresis.toml`) with the triangle
/// smoothing `blend` instead of the file's.
pub fn reference(i: usize, blend: f64) -> Result<Periodic, ReproductionError> {
    let mut s = paper_setup()?;
    s.blend = blend;
    Ok(set_reference(&s, i)?)
}

/// The file-name tag of a set's figures and CSV traces: `tri{A}um{f}hz` (`.` as `p`) or
/// `prbs`.
pub fn figure_tag(s: &ParamSet) -> String {
    match s.reference {
        SetReference::Triangle {
            amplitude_um,
            frequency_hz,
        } => format!("tri{amplitude_um}um{frequency_hz}hz").replace('.', "p"),
        SetReference::Prbs => "prbs".to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// Report

/// One row of Table II.
#[derive(Clone, Debug, Serialize)]
pub struct Table2Row {
    /// Row label of the paper.
    pub reference: String,
    /// Paper: linear feed-forward max error, µm.
    pub paper_linear_um: f64,
    /// Ours, µm.
    pub linear_um: f64,
    /// Paper: compensated max error, µm.
    pub paper_compensated_um: f64,
    /// Ours with the plant's own set (exactness), µm.
    pub compensated_matched_um: f64,
    /// Ours with the neighbouring set, µm.
    pub compensated_mismatch_um: f64,
    /// `100 (1 − mismatch/linear)`, %.
    pub reduction_pct: f64,
    #[serde(skip)]
    /// Set used by the compensator in the mismatch column.
    pub mismatch_set: usize,
    #[serde(skip)]
    /// The linear feed-forward gain used, µm/V.
    pub k_linear: f64,
}

/// One row of Table III.
#[derive(Clone, Debug, Serialize)]
pub struct Table3Row {
    /// Description.
    pub case: String,
    /// Paper, µm.
    pub paper_um: f64,
    /// Ours, µm.
    pub ours_um: f64,
}

/// K of Table I against the closed form and the least-squares fit.
#[derive(Clone, Debug, Serialize)]
pub struct KRow {
    /// Row label.
    pub reference: String,
    /// Paper, µm/V.
    pub paper: f64,
    /// Extremal-value gain from the closed form `W(U) = A` at the smoothed peak, µm/V.
    pub closed_form: f64,
    /// Least-squares gain of the simulated stationary loop, µm/V.
    pub least_squares: f64,
    /// The online estimate of eq. (12) after `hysteresis.gain_estimator.duration_s` of linear
    /// feed-forward with `u = r/K̂(t)` from `K̂(0) = k0`, µm/V.
    pub online: f64,
}

/// Eq. (12) online (`[hysteresis.gain_estimator]`): linear feed-forward whose gain is the
/// running RLS estimate (the paper's "adapting the gain coefficient K") on set `i`. Returns
/// `K̂` at the end of the run, µm/V.
pub fn online_gain(setup: &Setup, i: usize) -> Result<f64, ReproductionError> {
    let g = required(&setup.gain_estimator, "[hysteresis.gain_estimator]")?;
    let r = set_reference(setup, i)?;
    let mut plant = HysteresisPlant::new(set_params(setup, i)?);
    let mut c = FfController::new(Feedforward::Linear { k: g.k0 });
    let est = GainEstimator::new(
        g.k0,
        g.p0,
        RlsConfig {
            lambda: g.lambda,
            r0: g.r0,
            dt: setup.ts,
        },
    )?;
    c.gain = Some(Split::new(est, est.initial_state()));
    let periods = (g.duration_s * setup.fs_hz / r.len() as f64).ceil() as usize;
    for _ in 0..periods {
        let _ = simulate(
            &mut plant,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |k, v| v[0] = r.at(k),
            r.len(),
            setup.ts,
        );
    }
    Ok(c.gain.map_or(f64::NAN, |g| GainEstimator::gain(&g.state)))
}

/// Identification results.
#[derive(Clone, Debug, Serialize)]
pub struct IdentificationResult {
    /// Time after which `max_i |θ̂_i/θ_i − 1| < 1 %` for good (noise-free), s.
    pub time_to_1pct_s: Option<f64>,
    /// Final `max_i |θ̂_i/θ_i − 1|`, noise-free.
    pub final_rel_error: f64,
    /// Same for the mean estimate over the last `average_last_s` with sensor noise.
    pub final_rel_error_noise: f64,
}

/// Adaptive-loop results.
#[derive(Clone, Debug, Serialize)]
pub struct AdaptiveResult {
    /// Time from the plant switch after which the per-period max error stays below
    /// [`RECOVERY_UM`], s.
    pub recovery_time_s: Option<f64>,
    /// Max error over the last period, µm.
    pub final_error_um: f64,
}

/// Everything `reproduce hysteresis` reports.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Table II.
    pub table2: Vec<Table2Row>,
    /// Table III.
    pub table3: Vec<Table3Row>,
    /// Table I gains.
    pub k_closed_form: Vec<KRow>,
    /// Appendix A identification.
    pub identification: IdentificationResult,
    /// The adaptive loop.
    pub adaptive: AdaptiveResult,
    #[serde(skip)]
    /// Realistic mismatch (`[hysteresis.realistic]`: mode + noise + neighbouring set):
    /// (linear, compensated), µm.
    pub realistic: (f64, f64),
    #[serde(skip)]
    /// [`PAPER_PRBS_CASE`]: (error µm, reduction %).
    pub prbs_with_5um_set: (f64, f64),
}

/// Named traces for the figures and CSV files.
pub type NamedTraces = Vec<(String, Trace)>;
/// `(t s, max |e| µm)` per period.
pub type ErrorSeries = Vec<(f64, f64)>;

/// Table II (and the traces of the `figure_sets` for the figures).
pub fn table2(setup: &Setup) -> Result<(Vec<Table2Row>, NamedTraces), ReproductionError> {
    let mut rows = Vec::new();
    let mut traces = Vec::new();
    for (i, s) in setup.sets.iter().enumerate() {
        let p = s.params;
        let r = set_reference(setup, i)?;
        let k = ls_gain(setup, p, &r, s.k)?;
        let (lin, tr_lin) = linear_error(setup, p, &r, k)?;
        let (matched, _) = compensated_error(setup, p, p, &r)?;
        let j = neighbour(setup, i);
        let (mis, tr_comp) = compensated_error(setup, p, set_params(setup, j)?, &r)?;
        let (pl, pc) = PAPER_TABLE2
            .iter()
            .find(|row| row.0 == s.name)
            .map_or((f64::NAN, f64::NAN), |row| (row.1, row.2));
        if setup.figure_sets.contains(&i) {
            let tag = figure_tag(s);
            traces.push((format!("{tag}_linear"), tr_lin));
            traces.push((format!("{tag}_compensated"), tr_comp));
        }
        rows.push(Table2Row {
            reference: s.name.clone(),
            paper_linear_um: pl,
            linear_um: lin,
            paper_compensated_um: pc,
            compensated_matched_um: matched,
            compensated_mismatch_um: mis,
            reduction_pct: 100.0 * (1.0 - mis / lin),
            mismatch_set: j,
            k_linear: k,
        });
    }
    Ok((rows, traces))
}

/// Table III ([`PAPER_TABLE3`]'s cases on the file's sets).
pub fn table3(setup: &Setup) -> Result<Vec<Table3Row>, ReproductionError> {
    PAPER_TABLE3
        .iter()
        .map(|&(plant, comp, paper)| {
            let (i, j) = (index(setup, plant)?, index(setup, comp)?);
            let r = set_reference(setup, i)?;
            let (e, _) =
                compensated_error(setup, set_params(setup, i)?, set_params(setup, j)?, &r)?;
            Ok(Table3Row {
                case: format!("{plant} using parameters of {comp}"),
                paper_um: paper,
                ours_um: e,
            })
        })
        .collect()
}

/// Table I gains of the triangle sets: closed form (at the smoothed peak), least squares and
/// eq. (12) online.
pub fn k_rows(setup: &Setup) -> Result<Vec<KRow>, ReproductionError> {
    setup
        .sets
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match s.reference {
            SetReference::Triangle { amplitude_um, .. } => Some((i, s, amplitude_um)),
            SetReference::Prbs => None,
        })
        .map(|(i, s, amp)| {
            let peak = amp * (1.0 - 1.5 * setup.blend);
            let cf = extremal_gain(s.params.coefficients(), peak)
                .ok_or(ReproductionError::NoClosedFormGain)?;
            let r = set_reference(setup, i)?;
            Ok(KRow {
                reference: s.name.clone(),
                paper: s.k,
                closed_form: cf,
                least_squares: ls_gain(setup, s.params, &r, s.k)?,
                online: online_gain(setup, i)?,
            })
        })
        .collect()
}

/// Identification run: linear feed-forward `u = r/K` of set `row` (its Table I gain) on its
/// plant for `seconds`, RLS of `[hysteresis.identification]` with forgetting factor `lambda`,
/// optional sensor noise `noise` µm rms; returns the per-period `(t, max rel error, θ̂)`.
pub fn identify(
    setup: &Setup,
    row: usize,
    lambda: f64,
    seconds: f64,
    noise: Option<f64>,
) -> Result<Vec<(f64, f64, [f64; 3])>, ReproductionError> {
    let id = required(&setup.identification, "[hysteresis.identification]")?;
    let s = param_set(setup, row)?;
    let p = s.params;
    let r = set_reference(setup, row)?;
    let mut plant = HysteresisPlant::new(p);
    if let Some(sigma) = noise {
        plant = plant.with_noise(sigma, id.noise_seed);
    }
    let mut c = FfController::new(Feedforward::Linear { k: s.k });
    let ident = identifier(id, lambda, setup.ts)?;
    c.id = Some(Split::new(ident, ident.initial_state()));
    let periods = (seconds * setup.fs_hz / r.len() as f64).ceil() as usize;
    let mut out = Vec::with_capacity(periods);
    for n in 0..periods {
        // one period per call; plant and controller keep their state between calls
        let _ = simulate(
            &mut plant,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |k, v| v[0] = r.at(k),
            r.len(),
            setup.ts,
        );
        let th = c.id.as_ref().map_or([0.0; 3], |id| id.state.theta());
        out.push((
            (n + 1) as f64 * r.len() as f64 * setup.ts,
            p.max_rel_error(th),
            th,
        ));
    }
    Ok(out)
}

/// The end time of the earliest sample from which on every value is below `thr`.
pub fn settle_time(series: &[(f64, f64)], thr: f64) -> Option<f64> {
    let last_bad = series.iter().rposition(|(_, v)| *v >= thr);
    match last_bad {
        None => series.first().map(|(t, _)| *t),
        Some(i) if i + 1 < series.len() => Some(series[i + 1].0),
        Some(_) => None,
    }
}

/// Identification results of `[hysteresis.identification]` (noise-free, and with its sensor
/// noise: mean estimate over the last `average_last_s`).
pub fn identification(setup: &Setup) -> Result<IdentificationResult, ReproductionError> {
    let id = required(&setup.identification, "[hysteresis.identification]")?;
    let clean = identify(setup, id.set, id.lambda, id.duration_s, None)?;
    let series: Vec<(f64, f64)> = clean.iter().map(|(t, e, _)| (*t, *e)).collect();
    let noisy = identify(setup, id.set, id.lambda, id.duration_s, Some(id.noise_um))?;
    let from = id.duration_s - id.average_last_s;
    let tail: Vec<&[f64; 3]> = noisy
        .iter()
        .filter(|(t, _, _)| *t > from)
        .map(|(_, _, th)| th)
        .collect();
    let n = tail.len().max(1) as f64;
    let mut mean = [0.0; 3];
    for th in &tail {
        for (m, v) in mean.iter_mut().zip(th.iter()) {
            *m += v / n;
        }
    }
    Ok(IdentificationResult {
        time_to_1pct_s: settle_time(&series, ID_CRITERION),
        final_rel_error: series.last().map_or(f64::NAN, |s| s.1),
        final_rel_error_noise: set_params(setup, id.set)?.max_rel_error(mean),
    })
}

/// The adaptive loop of `[hysteresis.adaptive]`: the reference set's triangle, the plant
/// switching sets at `switch_s`; identification and compensator from `θ̂(0)` of
/// `[hysteresis.identification]`. Returns the result and the per-period `(t, max |e|)`.
pub fn adaptive(setup: &Setup) -> Result<(AdaptiveResult, ErrorSeries), ReproductionError> {
    let ad = required(&setup.adaptive, "[hysteresis.adaptive]")?;
    let id = required(&setup.identification, "[hysteresis.identification]")?;
    let r = set_reference(setup, ad.reference)?;
    let mut plant = HysteresisPlant::new(set_params(setup, ad.plant)?);
    let [a, b, g] = id.theta0;
    let start = ChCoefficients::from_ch(a, b, g)?;
    let mut c = AdaptiveController::new(AdaptiveCompensator::new(
        HysteresisCompensator::new(start),
        identifier(id, ad.lambda, setup.ts)?,
        DEFAULT_PROPOSE_EVERY,
    )?);
    let per = r.len() as f64 * setup.ts;
    let n_before = (ad.switch_s / per).round() as usize;
    let n_after = (ad.after_s / per).round() as usize;
    let mut series = Vec::new();
    for n in 0..n_before + n_after {
        if n == n_before {
            plant.switch_params(set_params(setup, ad.switch_to)?);
        }
        let tr = simulate(
            &mut plant,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            |k, v| v[0] = r.at(k),
            r.len(),
            setup.ts,
        );
        series.push(((n + 1) as f64 * per, last_max_abs_error(&tr, r.len())));
    }
    let after: Vec<(f64, f64)> = series
        .iter()
        .skip(n_before)
        .map(|(t, e)| (t - ad.switch_s, *e))
        .collect();
    // the first period after the switch starts at 0 s: report time from the switch
    let rec = settle_time(&after, RECOVERY_UM).map(|t| t - per);
    Ok((
        AdaptiveResult {
            recovery_time_s: rec,
            final_error_um: series.last().map_or(f64::NAN, |s| s.1),
        },
        series,
    ))
}

/// Realistic mismatch (`[hysteresis.realistic]`): its set with the mechanical mode and sensor
/// noise, linear feed-forward (least-squares gain) vs compensation with the neighbouring set;
/// errors on the noise-free displacement (µm).
pub fn realistic(setup: &Setup) -> Result<(f64, f64), ReproductionError> {
    let x = required(&setup.realistic, "[hysteresis.realistic]")?;
    let periods = stationary_periods(setup)?;
    let i = x.set;
    let r = set_reference(setup, i)?;
    let s = param_set(setup, i)?;
    let k = ls_gain(setup, s.params, &r, s.k)?;
    let true_err = |ff: Feedforward| -> Result<f64, ReproductionError> {
        Ok(
            simulate_stage(setup, s.params, ff, &r, periods * r.len(), Some(x))?
                .stationary_error(r.len()),
        )
    };
    let comp = HysteresisCompensator::new(set_params(setup, neighbour(setup, i))?.coefficients());
    Ok((
        true_err(Feedforward::Linear { k })?,
        true_err(Feedforward::Compensated(comp))?,
    ))
}

/// Plant set `plant` compensated with set `j`: (stationary max error µm, reduction % against
/// linear feed-forward with the least-squares gain).
pub fn prbs_with_set(
    setup: &Setup,
    plant: usize,
    j: usize,
) -> Result<(f64, f64), ReproductionError> {
    let s = param_set(setup, plant)?;
    let r = set_reference(setup, plant)?;
    let (lin, _) = linear_error(setup, s.params, &r, ls_gain(setup, s.params, &r, s.k)?)?;
    let (e, _) = compensated_error(setup, s.params, set_params(setup, j)?, &r)?;
    Ok((e, 100.0 * (1.0 - e / lin)))
}

/// [`PAPER_PRBS_CASE`] on the file's sets: (error µm, reduction %).
pub fn prbs_case(setup: &Setup) -> Result<(f64, f64), ReproductionError> {
    let (plant, comp, _, _) = PAPER_PRBS_CASE;
    prbs_with_set(setup, index(setup, plant)?, index(setup, comp)?)
}

/// Computes the whole report (and the traces for the figures).
pub fn reproduce(setup: &Setup) -> Result<(Report, NamedTraces, ErrorSeries), ReproductionError> {
    let (t2, traces) = table2(setup)?;
    let (adaptive, series) = adaptive(setup)?;
    Ok((
        Report {
            table2: t2,
            table3: table3(setup)?,
            k_closed_form: k_rows(setup)?,
            identification: identification(setup)?,
            adaptive,
            realistic: realistic(setup)?,
            prbs_with_5um_set: prbs_case(setup)?,
        },
        traces,
        series,
    ))
}

/// The human-readable report.
pub fn render(r: &Report, setup: &Setup) -> String {
    let mut out = String::new();
    let mut t = Table::new([
        "Table II reference",
        "linear paper",
        "linear ours",
        "comp. paper",
        "comp. matched",
        "comp. mismatch",
        "mismatch set",
        "reduction %",
    ])
    .title(format!(
        "Table II: maximum stationary error [um] ({} kHz, RK3)",
        setup.fs_hz / 1000.0
    ));
    for row in &r.table2 {
        t.row([
            row.reference.clone(),
            num(row.paper_linear_um, 2),
            num(row.linear_um, 3),
            num(row.paper_compensated_um, 3),
            format!("{:.1e}", row.compensated_matched_um),
            num(row.compensated_mismatch_um, 3),
            setup
                .sets
                .get(row.mismatch_set)
                .map_or(String::new(), |s| s.name.clone()),
            num(row.reduction_pct, 1),
        ]);
    }
    out.push_str(&t.render());
    let mut t = Table::new(["Table III case", "paper [um]", "ours [um]"]).title("Table III");
    for row in &r.table3 {
        t.row([row.case.clone(), num(row.paper_um, 2), num(row.ours_um, 3)]);
    }
    out.push('\n');
    out.push_str(&t.render());
    let mut t = Table::new([
        "Table I reference",
        "K paper",
        "K closed form",
        "K least squares",
        "K online eq. (12)",
    ])
    .title("Table I: linear gain K [um/V]");
    for row in &r.k_closed_form {
        t.row([
            row.reference.clone(),
            num(row.paper, 3),
            num(row.closed_form, 4),
            num(row.least_squares, 4),
            num(row.online, 4),
        ]);
    }
    out.push('\n');
    out.push_str(&t.render());
    let id = &r.identification;
    let ad = &r.adaptive;
    let name = |i: usize| setup.sets.get(i).map_or("?", |s| s.name.as_str());
    let title = match &setup.identification {
        Some(x) => format!(
            "Appendix A identification ({}, lambda = {}/s) and adaptive loop",
            name(x.set),
            x.lambda
        ),
        None => "Appendix A identification and adaptive loop".into(),
    };
    let mut t = Table::new(["quantity", "issue target", "ours"]).title(title);
    let opt = |v: Option<f64>| v.map_or("not reached".to_string(), |x| num(x, 1));
    t.row([
        "time to 1 % parameter error [s]".to_string(),
        "< 40".into(),
        opt(id.time_to_1pct_s),
    ]);
    t.row([
        "final rel. error, no noise".to_string(),
        "< 0.01".into(),
        format!("{:.1e}", id.final_rel_error),
    ]);
    let noise = setup.identification.map_or(String::new(), |x| {
        format!(", {} nm noise", x.noise_um * 1e3)
    });
    t.row([
        format!("final rel. error (bias){noise}"),
        "< 0.01".into(),
        format!("{:.1e}", id.final_rel_error_noise),
    ]);
    t.row([
        "adaptive: recovery to 0.01 um after switch [s]".to_string(),
        "< 20".into(),
        opt(ad.recovery_time_s),
    ]);
    t.row([
        "adaptive: final max error [um]".to_string(),
        "< 0.01".into(),
        format!("{:.1e}", ad.final_error_um),
    ]);
    let (_, comp, pe, pr) = PAPER_PRBS_CASE;
    t.row([
        format!("PRBS compensated with the {comp} set: error [um] / reduction [%]"),
        format!("{pe:.2} / {pr} (paper)"),
        format!(
            "{} / {}",
            num(r.prbs_with_5um_set.0, 3),
            num(r.prbs_with_5um_set.1, 1)
        ),
    ]);
    let extras = setup.realistic.map_or(String::new(), |x| {
        format!(
            " ({} kHz mode, {} nm noise)",
            x.mode_hz / 1000.0,
            x.noise_um * 1e3
        )
    });
    t.row([
        format!("realistic{extras}: linear / compensated [um]"),
        "-".into(),
        format!("{} / {}", num(r.realistic.0, 3), num(r.realistic.1, 3)),
    ]);
    out.push('\n');
    out.push_str(&t.render());
    out
}

/// Registry entry point: the paper file's setup, reproduced.
pub fn run_reproduction(
    overrides: &[(String, toml::Value)],
    out: Option<&std::path::Path>,
) -> Result<ReproductionOutput, ReproductionError> {
    let setup = paper_setup_with(overrides)?;
    let (r, traces, series) = reproduce(&setup)?;
    let json = serde_json::to_value(&r)?;
    let mut text = render(&r, &setup);
    if let Some(dir) = out {
        let files = output::write(dir, &setup, &traces, &series)?;
        text.push_str(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    Ok(ReproductionOutput { json, text })
}
