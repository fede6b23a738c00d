//! The `[hysteresis]` section of a scenario file: a piezo stage with Coleman-Hodgdon
//! hysteresis (eq. (1) of the hysteresis paper), its inverse compensator (eqs. (14)/(17)), the
//! online identification of Appendix A and the adaptive loop.
//!
//! The schema (units in every doc comment, the table in `scenarios/README.md`):
//!
//! - `[[hysteresis.set]]`: named parameter sets `(α, β, γ, K)` (Table I of the paper), each with
//!   the reference it was identified on (a smoothed triangle of `amplitude_um`/`frequency_hz`,
//!   or the filtered PRBS of `[hysteresis.prbs]`);
//! - `[hysteresis.run]`: what `nanoservo run` simulates (plant set, compensator set or `"none"`
//!   for linear feed-forward, reference, realistic extras);
//! - `[hysteresis.triangle]`, `[hysteresis.prbs]`: the reference signals of Section IV.A;
//! - `[hysteresis.identification]`, `[hysteresis.gain_estimator]`, `[hysteresis.adaptive]`,
//!   `[hysteresis.realistic]`, `stationary_periods`, `figure_sets`: the settings of
//!   `nanoservo reproduce hysteresis` (optional for a user's own stage).
//!
//! [`validate`] checks everything (parameter sets with
//! [`afc_core::hysteresis_compensator::check_ch_params`], names, ranges) and returns the typed
//! [`Setup`]; every problem is a [`SetupError`] located in the file
//! ([`crate::located`]).

use crate::{located, Scenario, ScenarioError};
use afc_core::hysteresis_compensator::ChParamError;
use core::fmt;
use hysteresis::ChParams;
use serde::Deserialize;
use toml::Spanned;

/// `[hysteresis]`: the hysteresis paper's stage (Coleman-Hodgdon model, inverse compensator,
/// RLS identification).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisSection {
    /// `[[hysteresis.set]]`: the parameter sets, at least one (the paper's Table I).
    pub set: Vec<Spanned<SetEntry>>,
    /// `[hysteresis.triangle]`: shape of the triangle references (default: sharp, blend 0).
    pub triangle: Option<Spanned<TriangleEntry>>,
    /// `[hysteresis.prbs]`: the filtered PRBS reference (needed when a set uses it).
    pub prbs: Option<Spanned<PrbsEntry>>,
    /// Reference periods simulated before the "stationary" period is measured (≥ 1; the
    /// reproduction's Tables II/III).
    pub stationary_periods: Option<Spanned<usize>>,
    /// Sets whose linear and compensated runs are drawn and written as CSV by
    /// `reproduce --out` (names of `[[hysteresis.set]]`).
    pub figure_sets: Option<Spanned<Vec<Spanned<String>>>>,
    /// `[hysteresis.run]`: what `nanoservo run` simulates.
    pub run: Option<Spanned<RunEntry>>,
    /// `[hysteresis.identification]`: Appendix A (filtered regressors, RLS).
    pub identification: Option<Spanned<IdentificationEntry>>,
    /// `[hysteresis.gain_estimator]`: the online linear gain of eq. (12).
    pub gain_estimator: Option<Spanned<GainEstimatorEntry>>,
    /// `[hysteresis.adaptive]`: the adaptive loop (compensator fed by the RLS estimate).
    pub adaptive: Option<Spanned<AdaptiveEntry>>,
    /// `[hysteresis.realistic]`: mechanical mode and sensor noise of the realistic runs.
    pub realistic: Option<Spanned<RealisticEntry>>,
}

/// One parameter set `[[hysteresis.set]]` of eq. (1) with the linear gain of eq. (8).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetEntry {
    /// Unique name (the row label, e.g. `"5.0 um @ 5.0 Hz"`).
    pub name: String,
    /// The reference the set was identified on: `"triangle"` (needs `amplitude_um`,
    /// `frequency_hz`) or `"prbs"` (the `[hysteresis.prbs]` signal).
    pub reference: Spanned<String>,
    /// Triangle amplitude, µm (> 0).
    pub amplitude_um: Option<Spanned<f64>>,
    /// Triangle frequency, Hz (`0 < f < fs/2`).
    pub frequency_hz: Option<Spanned<f64>>,
    /// α of eq. (1), 1/V.
    pub alpha: f64,
    /// β of eq. (1), µm/V.
    pub beta: f64,
    /// γ of eq. (1), µm/V².
    pub gamma: f64,
    /// Linear gain `K` of eq. (8), µm/V (> 0): the start of the least-squares fit of the
    /// linear feed-forward `u = r/K` and the gain of the identification run.
    pub k: Spanned<f64>,
}

/// `[hysteresis.triangle]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangleEntry {
    /// Half-width of the smoothed window around each extremum, fraction of the period
    /// (`0 ≤ blend < 0.25`; 0 = sharp). The window is an even quartic matching value, slope and
    /// curvature of the linear parts (`stages::hysteresis::signals::SmoothedTriangle`);
    /// 0.025 is the paper's "10 % of the signal".
    pub blend: Spanned<f64>,
}

/// `[hysteresis.prbs]`: a maximal-length LFSR, held `fs/clock_hz` samples per bit, through a
/// second-order Butterworth low-pass (Tustin, pre-warped), one period in periodic steady state.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrbsEntry {
    /// Register length `n` (2…16 bits); one period is `2^n − 1` bits.
    pub order: Spanned<u32>,
    /// Feedback taps of `x^n + … + 1` as exponents (each in 1…n, containing n), e.g. `[5, 3]`.
    pub taps: Spanned<Vec<u32>>,
    /// Initial register (1 … 2^n − 1).
    pub seed: Spanned<u32>,
    /// Bit clock, Hz (`fs/clock_hz` must be an integer ≥ 1).
    pub clock_hz: Spanned<f64>,
    /// Levels `±amplitude_um`, µm (> 0).
    pub amplitude_um: Spanned<f64>,
    /// Cut-off of the Butterworth filter, Hz (`0 < f < fs/2`).
    pub filter_hz: Spanned<f64>,
    /// Filter periods run before the returned period (≥ 0).
    pub settle_periods: usize,
}

/// `[hysteresis.run]`: the stage `nanoservo run` simulates for `duration_s`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunEntry {
    /// Name of the set simulated as the plant.
    pub plant: Spanned<String>,
    /// Name of the set the compensator of eqs. (14)/(17) uses, or `"none"`: linear
    /// feed-forward `u = r/K̂` with the least-squares gain of the plant on the reference.
    pub compensator: Spanned<String>,
    /// Name of the set whose reference drives the run (default: the plant's). Excludes a
    /// top-level `[reference]`.
    pub reference: Option<Spanned<String>>,
    /// `true`: add the `[hysteresis.realistic]` mechanical mode and sensor noise (default
    /// false).
    #[serde(default)]
    pub realistic: bool,
}

/// `[hysteresis.identification]`: Appendix A on linear feed-forward `u = r/K` of a set.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentificationEntry {
    /// Set simulated (plant, reference and `K`).
    pub set: Spanned<String>,
    /// Forgetting factor λ of (A4), 1/s (> 0).
    pub lambda: Spanned<f64>,
    /// Cut-off of the regressor filter `W_p(s)` (eqs. (18)–(20)), Hz (`0 < f < fs/2`).
    pub regressor_cutoff_hz: Spanned<f64>,
    /// `θ̂(0) = (α̂, β̂, γ̂)`, (1/V, µm/V, µm/V²); must be admissible (it also starts the
    /// compensator of the adaptive loop).
    pub theta0: Spanned<[f64; 3]>,
    /// Diagonal of `P(0) = Q0⁻¹` (each > 0).
    pub p0: Spanned<[f64; 3]>,
    /// `R0 = r0_factor · ‖P(0)‖_F` (≥ 1, so `‖P(0)‖ ≤ R0` as (A6) requires).
    pub r0_factor: Spanned<f64>,
    /// Length of the run, s (> 0).
    pub duration_s: Spanned<f64>,
    /// The noisy run's estimate is the mean over the last `average_last_s`, s
    /// (`0 < … ≤ duration_s`).
    pub average_last_s: Spanned<f64>,
    /// Sensor noise of the noisy run, µm rms (≥ 0).
    pub noise_um: Spanned<f64>,
    /// Seed of the noise generator.
    pub noise_seed: u64,
}

/// `[hysteresis.gain_estimator]`: eq. (12) online, `u = r/K̂(t)` (N = 1 RLS).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainEstimatorEntry {
    /// Forgetting factor, 1/s (> 0).
    pub lambda: Spanned<f64>,
    /// `K̂(0)`, µm/V (> 0).
    pub k0: Spanned<f64>,
    /// `P(0)`, (µm/V)² per µm² (> 0).
    pub p0: Spanned<f64>,
    /// Covariance bound `R0` (≥ p0).
    pub r0: Spanned<f64>,
    /// Length of the run, s (> 0).
    pub duration_s: Spanned<f64>,
}

/// `[hysteresis.adaptive]`: compensator + identification from `θ̂(0)` of
/// `[hysteresis.identification]` (its regressor filter, `P(0)` and `R0` rule too), the plant
/// switching sets mid-run.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveEntry {
    /// Set whose reference drives the loop.
    pub reference: Spanned<String>,
    /// Plant set before the switch.
    pub plant: Spanned<String>,
    /// Plant set after the switch.
    pub switch_to: Spanned<String>,
    /// Time of the switch, s (> 0; rounded to whole reference periods).
    pub switch_s: Spanned<f64>,
    /// Time simulated after the switch, s (> 0; rounded to whole periods).
    pub after_s: Spanned<f64>,
    /// Forgetting factor of the loop's RLS, 1/s (> 0).
    pub lambda: Spanned<f64>,
}

/// `[hysteresis.realistic]`: a mechanical mode after the hysteresis and sensor noise.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealisticEntry {
    /// Set of the reproduction's realistic case (plant and reference; compensated with its
    /// neighbouring set).
    pub set: Spanned<String>,
    /// Mode frequency, Hz (`0 < f < fs/2`); unit DC gain, exact ZOH.
    pub mode_hz: Spanned<f64>,
    /// Mode damping ratio (> 0).
    pub mode_zeta: Spanned<f64>,
    /// White Gaussian sensor noise, µm rms (≥ 0).
    pub noise_um: Spanned<f64>,
    /// Seed of the noise generator.
    pub noise_seed: u64,
}

// ---------------------------------------------------------------------------------------------
// The validated setup

/// The reference a set was identified on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetReference {
    /// Smoothed triangle ([`Setup::blend`]).
    Triangle {
        /// Nominal amplitude, µm.
        amplitude_um: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
    },
    /// The filtered PRBS ([`Setup::prbs`]).
    Prbs,
}

/// A validated parameter set.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSet {
    /// Name.
    pub name: String,
    /// Its reference.
    pub reference: SetReference,
    /// `(α, β, γ)` (admissible).
    pub params: ChParams<f64>,
    /// `K`, µm/V.
    pub k: f64,
}

/// Validated `[hysteresis.prbs]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PrbsSettings {
    /// Register length, bits.
    pub order: u32,
    /// Tap exponents.
    pub taps: Vec<u32>,
    /// Initial register.
    pub seed: u32,
    /// Samples per bit (`fs / clock_hz`).
    pub samples_per_bit: usize,
    /// Levels ±, µm.
    pub amplitude_um: f64,
    /// Butterworth cut-off, Hz.
    pub filter_hz: f64,
    /// Filter periods before the returned one.
    pub settle_periods: usize,
}

/// Validated `[hysteresis.run]` (indices into [`Setup::sets`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Plant set.
    pub plant: usize,
    /// Compensator set; `None` = linear feed-forward.
    pub compensator: Option<usize>,
    /// Set whose reference drives the run (ignored with a top-level `[reference]`).
    pub reference: usize,
    /// Mechanical mode and sensor noise of `[hysteresis.realistic]`.
    pub realistic: bool,
}

/// Validated `[hysteresis.identification]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentificationSettings {
    /// Set index.
    pub set: usize,
    /// λ, 1/s.
    pub lambda: f64,
    /// Regressor filter cut-off, Hz.
    pub regressor_cutoff_hz: f64,
    /// `θ̂(0)`.
    pub theta0: [f64; 3],
    /// `P(0)` diagonal.
    pub p0: [f64; 3],
    /// `R0 = r0_factor ‖P(0)‖_F`.
    pub r0: f64,
    /// Run length, s.
    pub duration_s: f64,
    /// Averaging window of the noisy run, s.
    pub average_last_s: f64,
    /// Sensor noise of the noisy run, µm rms.
    pub noise_um: f64,
    /// Noise seed.
    pub noise_seed: u64,
}

/// Validated `[hysteresis.gain_estimator]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainEstimatorSettings {
    /// λ, 1/s.
    pub lambda: f64,
    /// `K̂(0)`, µm/V.
    pub k0: f64,
    /// `P(0)`.
    pub p0: f64,
    /// `R0`.
    pub r0: f64,
    /// Run length, s.
    pub duration_s: f64,
}

/// Validated `[hysteresis.adaptive]` (set indices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSettings {
    /// Reference set.
    pub reference: usize,
    /// Plant before the switch.
    pub plant: usize,
    /// Plant after the switch.
    pub switch_to: usize,
    /// Switch time, s.
    pub switch_s: f64,
    /// Time after the switch, s.
    pub after_s: f64,
    /// λ, 1/s.
    pub lambda: f64,
}

/// Validated `[hysteresis.realistic]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealisticSettings {
    /// Set of the reproduction's realistic case.
    pub set: usize,
    /// Mode frequency, Hz.
    pub mode_hz: f64,
    /// Mode damping ratio.
    pub mode_zeta: f64,
    /// Sensor noise, µm rms.
    pub noise_um: f64,
    /// Noise seed.
    pub noise_seed: u64,
}

/// A validated `[hysteresis]` scenario: everything the design, `run`, `export` and
/// `reproduce hysteresis` use.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Scenario name.
    pub name: String,
    /// Sample rate, Hz.
    pub fs_hz: f64,
    /// Sample time `1/fs`, s.
    pub ts: f64,
    /// Simulated time of `run`, s.
    pub duration_s: f64,
    /// Evaluation window of `run`, s (`None`: last 20 %).
    pub evaluate_last_s: Option<f64>,
    /// The parameter sets, in file order.
    pub sets: Vec<ParamSet>,
    /// Triangle smoothing (fraction of the period per extremum).
    pub blend: f64,
    /// The PRBS, if given.
    pub prbs: Option<PrbsSettings>,
    /// Periods before the stationary one.
    pub stationary_periods: Option<usize>,
    /// Sets drawn by `reproduce --out`.
    pub figure_sets: Vec<usize>,
    /// `nanoservo run`.
    pub run: Option<RunSettings>,
    /// Appendix A.
    pub identification: Option<IdentificationSettings>,
    /// Eq. (12) online.
    pub gain_estimator: Option<GainEstimatorSettings>,
    /// Adaptive loop.
    pub adaptive: Option<AdaptiveSettings>,
    /// Realistic extras.
    pub realistic: Option<RealisticSettings>,
}

impl Setup {
    /// The set named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.sets.iter().position(|s| s.name == name)
    }
}

// ---------------------------------------------------------------------------------------------
// Errors

/// What is wrong with a `[hysteresis]` section (located in the file by [`validate`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SetupError {
    /// `[[hysteresis.set]]` is empty.
    NoSets,
    /// Two sets share a name.
    DuplicateSet {
        /// the name
        name: String,
    },
    /// A set violates the constraints of eq. (1).
    Inadmissible {
        /// `hysteresis.set` or `hysteresis.identification.theta0`
        what: String,
        /// the violated rule
        rule: ChParamError,
    },
    /// A name that is not a set.
    UnknownSet {
        /// the key
        key: &'static str,
        /// the name given
        name: String,
        /// the names known
        known: Vec<String>,
    },
    /// A value outside its range.
    OutOfRange {
        /// the key
        key: &'static str,
        /// the value
        value: f64,
        /// the admissible range, in words
        expected: String,
    },
    /// A key that the set's reference kind needs is missing, or one it excludes is given.
    ReferenceKeys {
        /// the set
        set: String,
        /// what is wrong
        problem: String,
    },
    /// A table needed by something else is missing.
    Missing {
        /// the table
        table: &'static str,
        /// what needs it
        needed_by: String,
    },
    /// A top-level key that a `[hysteresis]` stage does not use.
    NotSupported {
        /// the key
        key: &'static str,
        /// what to use instead
        instead: &'static str,
    },
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoSets => write!(f, "hysteresis: expected at least one [[hysteresis.set]]"),
            Self::DuplicateSet { name } => {
                write!(f, "hysteresis.set: the name `{name}` is used twice")
            }
            Self::Inadmissible { what, rule } => {
                write!(f, "{what}: not an admissible Coleman-Hodgdon set: {rule}")
            }
            Self::UnknownSet { key, name, known } => write!(
                f,
                "{key} = \"{name}\": no such [[hysteresis.set]] (known: {})",
                known
                    .iter()
                    .map(|k| format!("\"{k}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Self::OutOfRange {
                key,
                value,
                expected,
            } => write!(f, "{key} = {value}: expected {expected}"),
            Self::ReferenceKeys { set, problem } => write!(f, "hysteresis.set `{set}`: {problem}"),
            Self::Missing { table, needed_by } => {
                write!(f, "{table} is missing; {needed_by} needs it")
            }
            Self::NotSupported { key, instead } => {
                write!(f, "{key} is not used by a [hysteresis] stage; {instead}")
            }
        }
    }
}

impl std::error::Error for SetupError {}

// ---------------------------------------------------------------------------------------------
// Validation

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: core::ops::Range<usize>, e: SetupError) -> ScenarioError {
        located(self.file, self.src, span, e.to_string())
    }
    /// `v` must satisfy `ok`, else [`SetupError::OutOfRange`] at its span.
    fn check(
        &self,
        key: &'static str,
        v: &Spanned<f64>,
        ok: impl Fn(f64) -> bool,
        expected: impl Into<String>,
    ) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                SetupError::OutOfRange {
                    key,
                    value: x,
                    expected: expected.into(),
                },
            ))
        }
    }
    fn set(
        &self,
        key: &'static str,
        name: &Spanned<String>,
        sets: &[ParamSet],
    ) -> Result<usize, ScenarioError> {
        sets.iter()
            .position(|s| s.name == *name.get_ref())
            .ok_or_else(|| {
                self.err(
                    name.span(),
                    SetupError::UnknownSet {
                        key,
                        name: name.get_ref().clone(),
                        known: sets.iter().map(|s| s.name.clone()).collect(),
                    },
                )
            })
    }
}

/// 1-based position of a top-level table header `[name]` in `src` (for errors about keys
/// that carry no span).
fn header_span(src: &str, name: &str) -> core::ops::Range<usize> {
    let pat = format!("[{name}]");
    let pos = src
        .match_indices(&pat)
        .map(|(i, _)| i)
        .find(|&i| i == 0 || src.as_bytes().get(i - 1) == Some(&b'\n'))
        .or_else(|| src.find(&format!("{name} =")))
        .unwrap_or(0);
    pos..pos + 1
}

/// Checks a `[hysteresis]` section against the rest of the scenario `s` and returns the
/// validated [`Setup`].
pub fn validate(
    s: &Scenario,
    section: &Spanned<HysteresisSection>,
    file: &str,
    src: &str,
) -> Result<Setup, ScenarioError> {
    let cx = Ctx { file, src };
    let h = section.get_ref();
    let fs = cx.check(
        "sample_rate_hz",
        &s.sample_rate_hz,
        |v| v > 0.0,
        "a sample rate > 0 Hz",
    )?;
    let nyq = fs / 2.0;
    let below_nyquist = format!("0 < f < fs/2 = {nyq} Hz");
    if s.noise.is_some() {
        return Err(cx.err(
            header_span(src, "noise"),
            SetupError::NotSupported {
                key: "[noise]",
                instead: "set hysteresis.run.realistic = true for the [hysteresis.realistic] sensor noise",
            },
        ));
    }
    if !s.disturbance.is_empty() {
        return Err(cx.err(
            header_span(src, "[disturbance]"),
            SetupError::NotSupported {
                key: "[[disturbance]]",
                instead: "the hysteresis stage has no output disturbances",
            },
        ));
    }
    if s.afc.is_some() || s.analysis.is_some() {
        let key = if s.afc.is_some() { "afc" } else { "analysis" };
        return Err(cx.err(
            header_span(src, key),
            SetupError::NotSupported {
                key: if s.afc.is_some() {
                    "[afc]"
                } else {
                    "[analysis]"
                },
                instead: "they belong to [[actuator]] stages",
            },
        ));
    }
    if !(s.duration_s.is_finite() && s.duration_s >= 0.0) {
        return Err(cx.err(
            header_span(src, "duration_s"),
            SetupError::OutOfRange {
                key: "duration_s",
                value: s.duration_s,
                expected: "a time ≥ 0 s".into(),
            },
        ));
    }
    if let Some(w) = s.evaluate_last_s {
        if !(w.is_finite() && w > 0.0) {
            return Err(cx.err(
                header_span(src, "evaluate_last_s"),
                SetupError::OutOfRange {
                    key: "evaluate_last_s",
                    value: w,
                    expected: "a window > 0 s".into(),
                },
            ));
        }
    }

    // the sets
    if h.set.is_empty() {
        return Err(cx.err(section.span(), SetupError::NoSets));
    }
    let mut sets: Vec<ParamSet> = Vec::with_capacity(h.set.len());
    let mut needs_prbs: Option<(String, core::ops::Range<usize>)> = None;
    for e in &h.set {
        let span = e.span();
        let v = e.get_ref();
        if sets.iter().any(|s| s.name == v.name) {
            return Err(cx.err(
                span,
                SetupError::DuplicateSet {
                    name: v.name.clone(),
                },
            ));
        }
        let params = ChParams::new(v.alpha, v.beta, v.gamma).map_err(|rule| {
            cx.err(
                span.clone(),
                SetupError::Inadmissible {
                    what: format!("hysteresis.set `{}`", v.name),
                    rule,
                },
            )
        })?;
        let k = cx.check("hysteresis.set.k", &v.k, |x| x > 0.0, "a gain > 0 µm/V")?;
        let keys = |problem: &str| {
            cx.err(
                v.reference.span(),
                SetupError::ReferenceKeys {
                    set: v.name.clone(),
                    problem: problem.to_string(),
                },
            )
        };
        let reference = match v.reference.get_ref().as_str() {
            "triangle" => {
                let (Some(a), Some(f)) = (&v.amplitude_um, &v.frequency_hz) else {
                    return Err(keys(
                        "reference = \"triangle\" needs amplitude_um and frequency_hz",
                    ));
                };
                let amplitude_um = cx.check(
                    "hysteresis.set.amplitude_um",
                    a,
                    |x| x > 0.0,
                    "an amplitude > 0 µm",
                )?;
                let frequency_hz = cx.check(
                    "hysteresis.set.frequency_hz",
                    f,
                    |x| x > 0.0 && x < nyq && (fs / x).round() >= 2.0,
                    below_nyquist.clone(),
                )?;
                SetReference::Triangle {
                    amplitude_um,
                    frequency_hz,
                }
            }
            "prbs" => {
                if v.amplitude_um.is_some() || v.frequency_hz.is_some() {
                    return Err(keys(
                        "reference = \"prbs\" takes its amplitude and clock from [hysteresis.prbs]; \
                         remove amplitude_um and frequency_hz",
                    ));
                }
                needs_prbs.get_or_insert((v.name.clone(), span.clone()));
                SetReference::Prbs
            }
            other => {
                return Err(keys(&format!(
                    "reference = \"{other}\": expected \"triangle\" or \"prbs\""
                )))
            }
        };
        sets.push(ParamSet {
            name: v.name.clone(),
            reference,
            params,
            k,
        });
    }

    let blend = match &h.triangle {
        Some(t) => cx.check(
            "hysteresis.triangle.blend",
            &t.get_ref().blend,
            |x| (0.0..0.25).contains(&x),
            "0 ≤ blend < 0.25 (fraction of the period per extremum)",
        )?,
        None => 0.0,
    };

    let prbs = match &h.prbs {
        Some(p) => Some(validate_prbs(&cx, p.get_ref(), fs, &below_nyquist)?),
        None => None,
    };
    if let (Some((name, span)), None) = (&needs_prbs, &prbs) {
        return Err(cx.err(
            span.clone(),
            SetupError::Missing {
                table: "[hysteresis.prbs]",
                needed_by: format!("set `{name}` (reference = \"prbs\")"),
            },
        ));
    }

    let stationary_periods = match &h.stationary_periods {
        Some(n) if *n.get_ref() == 0 => {
            return Err(cx.err(
                n.span(),
                SetupError::OutOfRange {
                    key: "hysteresis.stationary_periods",
                    value: 0.0,
                    expected: "at least 1 period".into(),
                },
            ))
        }
        Some(n) => Some(*n.get_ref()),
        None => None,
    };
    let figure_sets = match &h.figure_sets {
        Some(v) => v
            .get_ref()
            .iter()
            .map(|n| cx.set("hysteresis.figure_sets", n, &sets))
            .collect::<Result<Vec<_>, _>>()?,
        None => Vec::new(),
    };

    let run = match &h.run {
        Some(r) => {
            let v = r.get_ref();
            let plant = cx.set("hysteresis.run.plant", &v.plant, &sets)?;
            let compensator = if v.compensator.get_ref() == "none" {
                None
            } else {
                Some(cx.set("hysteresis.run.compensator", &v.compensator, &sets)?)
            };
            let reference = match &v.reference {
                Some(n) => {
                    if s.reference.is_some() {
                        return Err(cx.err(
                            n.span(),
                            SetupError::NotSupported {
                                key: "hysteresis.run.reference",
                                instead: "the top-level [reference] is given; use one of the two",
                            },
                        ));
                    }
                    cx.set("hysteresis.run.reference", n, &sets)?
                }
                None => plant,
            };
            if v.realistic && h.realistic.is_none() {
                return Err(cx.err(
                    r.span(),
                    SetupError::Missing {
                        table: "[hysteresis.realistic]",
                        needed_by: "hysteresis.run.realistic = true".into(),
                    },
                ));
            }
            Some(RunSettings {
                plant,
                compensator,
                reference,
                realistic: v.realistic,
            })
        }
        None => None,
    };

    let identification = match &h.identification {
        Some(i) => Some(validate_identification(
            &cx,
            i.get_ref(),
            &sets,
            &below_nyquist,
            nyq,
        )?),
        None => None,
    };

    let gain_estimator = match &h.gain_estimator {
        Some(g) => {
            let v = g.get_ref();
            let pos = |key, x: &Spanned<f64>| cx.check(key, x, |y| y > 0.0, "a value > 0");
            let p0 = pos("hysteresis.gain_estimator.p0", &v.p0)?;
            Some(GainEstimatorSettings {
                lambda: pos("hysteresis.gain_estimator.lambda", &v.lambda)?,
                k0: pos("hysteresis.gain_estimator.k0", &v.k0)?,
                p0,
                r0: cx.check(
                    "hysteresis.gain_estimator.r0",
                    &v.r0,
                    |y| y >= p0,
                    format!("R0 ≥ P(0) = {p0}"),
                )?,
                duration_s: pos("hysteresis.gain_estimator.duration_s", &v.duration_s)?,
            })
        }
        None => None,
    };

    let adaptive = match &h.adaptive {
        Some(a) => {
            if identification.is_none() {
                return Err(cx.err(
                    a.span(),
                    SetupError::Missing {
                        table: "[hysteresis.identification]",
                        needed_by: "[hysteresis.adaptive] (θ̂(0), P(0), R0, regressor filter)"
                            .into(),
                    },
                ));
            }
            let v = a.get_ref();
            let pos = |key, x: &Spanned<f64>| cx.check(key, x, |y| y > 0.0, "a value > 0");
            Some(AdaptiveSettings {
                reference: cx.set("hysteresis.adaptive.reference", &v.reference, &sets)?,
                plant: cx.set("hysteresis.adaptive.plant", &v.plant, &sets)?,
                switch_to: cx.set("hysteresis.adaptive.switch_to", &v.switch_to, &sets)?,
                switch_s: pos("hysteresis.adaptive.switch_s", &v.switch_s)?,
                after_s: pos("hysteresis.adaptive.after_s", &v.after_s)?,
                lambda: pos("hysteresis.adaptive.lambda", &v.lambda)?,
            })
        }
        None => None,
    };

    let realistic = match &h.realistic {
        Some(r) => {
            let v = r.get_ref();
            Some(RealisticSettings {
                set: cx.set("hysteresis.realistic.set", &v.set, &sets)?,
                mode_hz: cx.check(
                    "hysteresis.realistic.mode_hz",
                    &v.mode_hz,
                    |x| x > 0.0 && x < nyq,
                    below_nyquist.clone(),
                )?,
                mode_zeta: cx.check(
                    "hysteresis.realistic.mode_zeta",
                    &v.mode_zeta,
                    |x| x > 0.0,
                    "a damping ratio > 0",
                )?,
                noise_um: cx.check(
                    "hysteresis.realistic.noise_um",
                    &v.noise_um,
                    |x| x >= 0.0,
                    "a noise level ≥ 0 µm",
                )?,
                noise_seed: v.noise_seed,
            })
        }
        None => None,
    };

    Ok(Setup {
        name: s.name.clone(),
        fs_hz: fs,
        ts: 1.0 / fs,
        duration_s: s.duration_s,
        evaluate_last_s: s.evaluate_last_s,
        sets,
        blend,
        prbs,
        stationary_periods,
        figure_sets,
        run,
        identification,
        gain_estimator,
        adaptive,
        realistic,
    })
}

fn validate_prbs(
    cx: &Ctx<'_>,
    v: &PrbsEntry,
    fs: f64,
    below_nyquist: &str,
) -> Result<PrbsSettings, ScenarioError> {
    let order = *v.order.get_ref();
    if !(2..=16).contains(&order) {
        return Err(cx.err(
            v.order.span(),
            SetupError::OutOfRange {
                key: "hysteresis.prbs.order",
                value: f64::from(order),
                expected: "2 … 16 bits".into(),
            },
        ));
    }
    let taps = v.taps.get_ref().clone();
    if taps.is_empty() || !taps.contains(&order) || taps.iter().any(|&t| t == 0 || t > order) {
        return Err(cx.err(
            v.taps.span(),
            SetupError::OutOfRange {
                key: "hysteresis.prbs.taps",
                value: f64::NAN,
                expected: format!("exponents in 1 … {order} including {order}"),
            },
        ));
    }
    let seed = *v.seed.get_ref();
    if seed == 0 || u64::from(seed) >= 1u64 << order {
        return Err(cx.err(
            v.seed.span(),
            SetupError::OutOfRange {
                key: "hysteresis.prbs.seed",
                value: f64::from(seed),
                expected: format!("1 … {}", (1u64 << order) - 1),
            },
        ));
    }
    let clock = cx.check(
        "hysteresis.prbs.clock_hz",
        &v.clock_hz,
        |c| {
            let n = fs / c;
            c > 0.0 && n >= 1.0 && (n - n.round()).abs() <= 1e-9 * n
        },
        format!("a clock that divides fs = {fs} Hz"),
    )?;
    Ok(PrbsSettings {
        order,
        taps,
        seed,
        samples_per_bit: (fs / clock).round() as usize,
        amplitude_um: cx.check(
            "hysteresis.prbs.amplitude_um",
            &v.amplitude_um,
            |x| x > 0.0,
            "an amplitude > 0 µm",
        )?,
        filter_hz: cx.check(
            "hysteresis.prbs.filter_hz",
            &v.filter_hz,
            |x| x > 0.0 && x < fs / 2.0,
            below_nyquist,
        )?,
        settle_periods: v.settle_periods,
    })
}

fn validate_identification(
    cx: &Ctx<'_>,
    v: &IdentificationEntry,
    sets: &[ParamSet],
    below_nyquist: &str,
    nyq: f64,
) -> Result<IdentificationSettings, ScenarioError> {
    let pos = |key, x: &Spanned<f64>| cx.check(key, x, |y| y > 0.0, "a value > 0");
    let [a, b, g] = *v.theta0.get_ref();
    ChParams::new(a, b, g).map_err(|rule| {
        cx.err(
            v.theta0.span(),
            SetupError::Inadmissible {
                what: "hysteresis.identification.theta0".into(),
                rule,
            },
        )
    })?;
    let p0 = *v.p0.get_ref();
    if p0.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(cx.err(
            v.p0.span(),
            SetupError::OutOfRange {
                key: "hysteresis.identification.p0",
                value: p0.iter().copied().fold(f64::INFINITY, f64::min),
                expected: "every diagonal entry > 0".into(),
            },
        ));
    }
    let norm0 = p0.iter().map(|v| v * v).sum::<f64>().sqrt();
    let r0_factor = cx.check(
        "hysteresis.identification.r0_factor",
        &v.r0_factor,
        |x| x >= 1.0,
        "≥ 1 (‖P(0)‖ ≤ R0, (A6))",
    )?;
    let duration_s = pos("hysteresis.identification.duration_s", &v.duration_s)?;
    Ok(IdentificationSettings {
        set: cx.set("hysteresis.identification.set", &v.set, sets)?,
        lambda: pos("hysteresis.identification.lambda", &v.lambda)?,
        regressor_cutoff_hz: cx.check(
            "hysteresis.identification.regressor_cutoff_hz",
            &v.regressor_cutoff_hz,
            |x| x > 0.0 && x < nyq,
            below_nyquist,
        )?,
        theta0: [a, b, g],
        p0,
        r0: r0_factor * norm0,
        duration_s,
        average_last_s: cx.check(
            "hysteresis.identification.average_last_s",
            &v.average_last_s,
            |x| x > 0.0 && x <= duration_s,
            format!("0 < window ≤ duration_s = {duration_s} s"),
        )?,
        noise_um: cx.check(
            "hysteresis.identification.noise_um",
            &v.noise_um,
            |x| x >= 0.0,
            "a noise level ≥ 0 µm",
        )?,
        noise_seed: v.noise_seed,
    })
}
