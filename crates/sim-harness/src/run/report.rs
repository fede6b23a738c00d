//! The loop reports (margins, `max |S|`, stability), the bank reports, the simulation summary
//! and the warnings of a run, as data.

use crate::metrics;
use crate::scenario_file::Scenario;
use crate::sim::Trace;
use afc_core::frequency::FnResponse;
use afc_core::{AfcBank, FrequencyResponse};
use diso_plant::analysis::{margins, sensitivity_peak};
use diso_plant::stability::{self, ClosedLoopStability, PoleCount, Verdict};
use serde::Serialize;

use super::{Design, FloatType, LoopError, SimBank};

/// Margins, `max |S|` and closed-loop stability of one loop gain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopReport {
    /// worst gain margin, dB (`inf`: no phase crossover; JSON `null`)
    pub gain_margin_db: f64,
    /// where it is measured, Hz
    pub phase_crossover_hz: Option<f64>,
    /// worst phase margin, deg
    pub phase_margin_deg: f64,
    /// where it is measured, Hz
    pub gain_crossover_hz: Option<f64>,
    /// `max |S|` over the analysis band, dB
    pub max_sensitivity_db: f64,
    /// its frequency, Hz
    pub max_sensitivity_at_hz: f64,
    /// largest closed-loop eigenvalue magnitude (of the balanced closed-loop matrix)
    pub closed_loop_max_pole_magnitude: f64,
    /// the frequency of that pole, Hz (`|∠z|·fs/2π`)
    pub closed_loop_max_pole_hz: f64,
    /// `stability == "stable"`: both criteria place every closed-loop pole at
    /// `|z| < 1 − 1e-6`
    pub stable: bool,
    /// `"stable"`, `"marginal"` (a pole within 1e-6 of the unit circle, none beyond),
    /// `"unstable"` (a pole at `|z| > 1 + 1e-6`) — what both criteria of
    /// [`StabilityCheck`] agree on — or `"unresolved"` when they disagree
    pub stability: &'static str,
    /// the two criteria behind `stability`
    pub stability_check: StabilityCheck,
}

/// Where one criterion places the closed-loop poles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PoleCounts {
    /// `"stable"`, `"marginal"` or `"unstable"` by this criterion
    pub stability: &'static str,
    /// number of poles with `|z| > 1 − marginal_band`
    pub beyond_inner: usize,
    /// number of poles with `|z| > 1 + marginal_band`
    pub beyond_outer: usize,
}

impl From<PoleCount> for PoleCounts {
    fn from(c: PoleCount) -> Self {
        Self {
            stability: c.stability().name(),
            beyond_inner: c.beyond_inner,
            beyond_outer: c.beyond_outer,
        }
    }
}

/// The closed-loop stability by two independent criteria ([`diso_plant::stability`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilityCheck {
    /// half-width of the band around `|z| = 1` in which a pole is marginal
    pub marginal_band: f64,
    /// by the eigenvalues of the balanced closed-loop state matrix
    pub eigenvalues: PoleCounts,
    /// by the argument principle on the closed-loop characteristic function, evaluated from
    /// the blocks and the independently discretized plants; `null` if its contour did not
    /// resolve
    pub argument_principle: Option<PoleCounts>,
    /// why the argument principle gave no count; `null` when it did
    pub argument_principle_error: Option<String>,
    /// the two criteria count the same poles (else `stability` is `"unresolved"`)
    pub agree: bool,
}

/// Margins ([`margins`]), `max |S|` over `band` Hz ([`sensitivity_peak`]) of the loop gain
/// `l` at sample rate `fs` Hz, and the stability of its closed loop by both criteria
/// ([`Design::stability`]). Used by `run` and `sweep`.
pub fn loop_report(
    l: &impl FrequencyResponse<f64>,
    fs: f64,
    band: [f64; 2],
    cl: &ClosedLoopStability,
) -> LoopReport {
    let m = margins(l, fs);
    let (s_db, s_hz) = sensitivity_peak(l, fs, band[0], band[1]);
    let verdict = cl.verdict();
    LoopReport {
        gain_margin_db: m.gain_margin_db,
        phase_crossover_hz: m.phase_crossover_hz,
        phase_margin_deg: m.phase_margin_deg,
        gain_crossover_hz: m.gain_crossover_hz,
        max_sensitivity_db: s_db,
        max_sensitivity_at_hz: s_hz,
        closed_loop_max_pole_magnitude: cl.max_pole_magnitude(),
        closed_loop_max_pole_hz: cl.max_pole_angle() * fs / core::f64::consts::TAU,
        stable: verdict.is_stable(),
        stability: verdict.name(),
        stability_check: StabilityCheck {
            marginal_band: stability::MARGINAL_BAND,
            eigenvalues: cl.eigenvalues.into(),
            argument_principle: cl.argument_principle.ok().map(PoleCounts::from),
            argument_principle_error: cl.argument_principle.err().map(|e| e.to_string()),
            agree: verdict != Verdict::Unresolved,
        },
    }
}

/// One AFC bank as designed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BankReport {
    /// `"shared"` or the actuator's name
    pub bank: String,
    /// channel frequencies, Hz
    pub harmonics_hz: Vec<f64>,
    /// λ per channel
    pub lambda: Vec<f64>,
    /// θ per channel, deg
    pub theta_deg: Vec<f64>,
    /// `"auto (eq. 15)"`, `"auto (injection path)"` or `"given"`
    pub theta_source: &'static str,
}

/// One actuator in the simulation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActuatorSummary {
    /// name
    pub name: String,
    /// `max |y_i|` over the run, output units
    pub max_abs_output: f64,
    /// the stroke from the file (full travel, peak to peak, output units)
    pub stroke: Option<f64>,
    /// `max |y_i| ≤ stroke/2` (the output range is `±stroke/2`; `null` without a stroke)
    pub within_stroke: Option<bool>,
    /// `max |u_i|` over the run, command units
    pub max_abs_command: f64,
    /// `[min, max]` from the file
    pub command_limit: Option<[f64; 2]>,
    /// fraction of ticks with the command at a limit
    pub saturated_fraction: f64,
}

/// The simulation summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimSummary {
    /// the float type the controller ran in (`--float`)
    pub controller_float: FloatType,
    /// simulated time, s
    pub duration_s: f64,
    /// evaluation window start, s
    pub evaluated_from_s: f64,
    /// RMS of `e` over the window
    pub error_rms: f64,
    /// `max |e|` over the window
    pub error_max: f64,
    /// `[f_hz, amplitude]` of `e` at each AFC harmonic and disturbance frequency
    pub harmonic_residuals: Vec<[f64; 2]>,
    /// per actuator
    pub actuators: Vec<ActuatorSummary>,
}

/// What `nanoservo run` reports (`--json` prints this object).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// the scenario's name
    pub name: String,
    /// Hz
    pub sample_rate_hz: f64,
    /// the loop without AFC
    pub base_loop: LoopReport,
    /// the loop with the banks' LTI equivalents (`null` without AFC)
    pub afc_loop: Option<LoopReport>,
    /// the designed banks
    pub afc_banks: Vec<BankReport>,
    /// `null` when `duration_s = 0`
    pub simulation: Option<SimSummary>,
    /// What the user should look at although the run succeeded ([`warnings`]); `nanoservo
    /// run` also prints each on stderr as `nanoservo: warning: …`.
    pub warnings: Vec<String>,
}

/// |z| above which a controller pole is reported outside the unit circle (a designed
/// integrator's pole at z = 1 is computed from the coefficients to ~1e-12).
pub const UNSTABLE_CONTROLLER_POLE: f64 = 1.0 + 1e-9;

/// `x` rounded to 6 decimals, without trailing zeros (`10`, `1.01`, `5.077955`).
fn short(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

/// The warnings of a run ([`RunReport::warnings`]), in this order:
/// - `controller of `NAME` has a pole at |z| = M outside the unit circle (at F Hz): …` for
///   every main controller pole with `|z| >` [`UNSTABLE_CONTROLLER_POLE`];
/// - `AFC banks `A` and `B` both learn F, … Hz: …` for the harmonics two running banks share
///   (two integrators on one harmonic: the closed loop has a pole at exactly z = 1);
/// - `actuator `NAME`: simulated output reaches |y| = Y, beyond ±S/2 of its stroke S` (the
///   simulation's `within_stroke` = false).
pub fn warnings(d: &Design, simulation: Option<&SimSummary>) -> Vec<String> {
    let fs = d.fs_hz;
    let mut out = Vec::new();
    for a in &d.actuators {
        for p in a.controller_tf.poles() {
            // one warning per conjugate pair
            if p.im >= 0.0 && p.norm() > UNSTABLE_CONTROLLER_POLE {
                out.push(format!(
                    "controller of `{}` has a pole at |z| = {} outside the unit circle (at {} Hz): \
                     the controller alone is unstable; the loop may still be stable, but it \
                     diverges if the loop opens (saturation, a sensor fault)",
                    a.name,
                    short(p.norm()),
                    short(p.arg().abs() * fs / (2.0 * std::f64::consts::PI))
                ));
            }
        }
    }
    let banks: Vec<(&str, Vec<f64>)> = std::iter::once(("shared", &d.shared_afc))
        .chain(d.actuators.iter().map(|a| (a.name.as_str(), &a.afc)))
        .filter(|(_, b)| !b.is_empty())
        .map(|(n, b)| (n, bank_frequencies_hz(b, fs)))
        .collect();
    for (i, (na, fa)) in banks.iter().enumerate() {
        for (nb, fb) in banks.iter().skip(i + 1) {
            let shared: Vec<String> = fa
                .iter()
                .filter(|f| fb.iter().any(|g| (*f - g).abs() <= 1e-9 * f.abs().max(1.0)))
                .map(|f| short(*f))
                .collect();
            if !shared.is_empty() {
                out.push(format!(
                    "AFC banks `{na}` and `{nb}` both learn {} Hz: two integrators on one \
                     harmonic give the closed loop a pole at z = 1 (marginal; how the \
                     correction splits between them is undetermined); keep each harmonic in \
                     one bank",
                    shared.join(", ")
                ));
            }
        }
    }
    if let Some(sim) = simulation {
        for a in &sim.actuators {
            if let (Some(false), Some(stroke)) = (a.within_stroke, a.stroke) {
                out.push(format!(
                    "actuator `{}`: simulated output reaches |y| = {}, beyond ±stroke/2 of its stroke {}",
                    a.name,
                    short(a.max_abs_output),
                    short(stroke)
                ));
            }
        }
    }
    out
}

/// The channel frequencies of a bank at sample rate `fs` (Hz), in channel order.
pub fn bank_frequencies_hz<const N: usize>(b: &AfcBank<f64, N>, fs: f64) -> Vec<f64> {
    b.harmonics()
        .map(|h| fs * f64::from(h) / f64::from(b.period()))
        .collect()
}

/// The loop reports of the design over the scenario's `analysis.sensitivity_band_hz`: the
/// base loop, and the loop with the banks' LTI equivalents if it has a bank.
pub(super) fn loop_reports(
    s: &Scenario,
    d: &Design,
) -> Result<(LoopReport, Option<LoopReport>), LoopError> {
    let fs = d.fs_hz;
    let band = s
        .analysis
        .and_then(|a| a.sensitivity_band_hz)
        .unwrap_or([1.0, 0.99 * fs / 2.0]);
    let base_cl = d.stability(false)?;
    let base_loop = loop_report(&FnResponse(|w: f64| d.base_loop(w)), fs, band, &base_cl);
    let afc_loop = if d.has_afc() {
        let cl = d.stability(true)?;
        Some(loop_report(
            &FnResponse(|w: f64| d.afc_loop(w)),
            fs,
            band,
            &cl,
        ))
    } else {
        None
    };
    Ok((base_loop, afc_loop))
}

/// The report of every non-empty bank: the shared one first, then the actuators' in order.
pub(super) fn bank_reports(d: &Design) -> Vec<BankReport> {
    let fs = d.fs_hz;
    let bank_rep = |name: &str, b: &SimBank, auto: bool, how: &'static str| {
        let lt: Vec<(f64, f64)> = b
            .channels_learning()
            .iter()
            .map(diso_plant::afc::lambda_theta)
            .collect();
        BankReport {
            bank: name.to_string(),
            harmonics_hz: bank_frequencies_hz(b, fs),
            lambda: lt.iter().map(|x| x.0).collect(),
            theta_deg: lt.iter().map(|x| x.1.to_degrees()).collect(),
            theta_source: if auto { how } else { "given" },
        }
    };
    let mut afc_banks = Vec::new();
    if !d.shared_afc.is_empty() {
        afc_banks.push(bank_rep(
            "shared",
            &d.shared_afc,
            d.shared_afc_auto,
            "auto (eq. 15)",
        ));
    }
    for a in &d.actuators {
        if !a.afc.is_empty() {
            afc_banks.push(bank_rep(
                &a.name,
                &a.afc,
                a.afc_auto,
                "auto (injection path)",
            ));
        }
    }
    afc_banks
}

/// The simulation's summary over the scenario's evaluation window (`evaluate_last_s`, default
/// the last 20 %): error RMS and maximum, the residual at every bank and disturbance
/// frequency, and per actuator its output, command and clipped fraction.
pub(super) fn sim_summary(
    s: &Scenario,
    d: &Design,
    tr: &Trace,
    saturated: &[usize],
    float: FloatType,
) -> SimSummary {
    let fs = d.fs_hz;
    let n = tr.len();
    let win = s
        .evaluate_last_s
        .map_or(n / 5, |w| ((w * fs).round() as usize).min(n))
        .max(1);
    let start = n - win;
    let e = tr.e.first().map_or(&[][..], |v| &v[start..]);
    let error_rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let error_max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let harmonic_residuals = residual_frequencies_hz(s, d)
        .iter()
        .map(|&f| [f, metrics::harmonic_amplitude(e, f, fs)])
        .collect();
    let actuators = actuator_summaries(d, tr, saturated);
    SimSummary {
        controller_float: float,
        duration_s: n as f64 / fs,
        evaluated_from_s: start as f64 / fs,
        error_rms,
        error_max,
        harmonic_residuals,
        actuators,
    }
}

/// Every bank frequency and disturbance frequency of the design (Hz), ascending, each once.
fn residual_frequencies_hz(s: &Scenario, d: &Design) -> Vec<f64> {
    let fs = d.fs_hz;
    let mut freqs: Vec<f64> = std::iter::once(&d.shared_afc)
        .chain(d.actuators.iter().map(|a| &a.afc))
        .flat_map(|b| bank_frequencies_hz(b, fs))
        .chain(s.disturbance.iter().map(|x| x.frequency_hz))
        .collect();
    freqs.sort_by(f64::total_cmp);
    freqs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    freqs
}

/// Per actuator over the whole trace: its output and command peaks, its stroke and command
/// limit, and the fraction of ticks its command was clipped (`saturated` counts).
fn actuator_summaries(d: &Design, tr: &Trace, saturated: &[usize]) -> Vec<ActuatorSummary> {
    let n = tr.len();
    d.actuators
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let maxabs = |v: Option<&Vec<f64>>| {
                v.map_or(0.0, |v| v.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
            };
            let my = maxabs(tr.y.get(i));
            ActuatorSummary {
                name: a.name.clone(),
                max_abs_output: my,
                stroke: a.stroke,
                within_stroke: a.stroke.map(|s| my <= 0.5 * s),
                max_abs_command: maxabs(tr.u.get(i)),
                command_limit: a.limit.map(|l| [l.limits().0, l.limits().1]),
                saturated_fraction: saturated.get(i).copied().unwrap_or(0) as f64 / n as f64,
            }
        })
        .collect()
}
