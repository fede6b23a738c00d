//! A scenario file before any simulation: the schema (TOML) read by `nanoservo run` and
//! `nanoservo export`, its `--set PATH=VALUE` overrides ([`overrides`]), the design of its
//! `[[actuator]]` stage, θ `auto` included ([`design`]: the run-time controller that
//! firmware links and `nanoservo run` simulates), and the export of designed coefficients as
//! C, Rust, JSON or a C module ([`export`]). The schema's types are what every section of a
//! file deserializes into, validated as far as a value alone can be, with each error at its
//! line.
//!
//! A scenario describes a stage: the sample rate, one or more actuators (plant, main
//! controller, notch cascade, command limit, optional AFC bank) whose displacements **add**
//! (`y = Σ y_i`, the dual-stage arrangement of the AFC-DISO paper; one actuator is a plain
//! SISO loop), an optional shared AFC bank, the reference, disturbances, measurement noise
//! and the simulated duration. The full schema with units is in `scenarios/README.md` and the
//! crate README; every struct here is one TOML table.
//!
//! Parsing: [`parse`] returns a [`Scenario`] or one [`ScenarioError`] naming the file, the
//! line and column, and what was expected. Unknown keys are errors (typos do not pass
//! silently).

pub mod coupled;
pub mod design;
pub mod dual_stage;
pub mod export;
pub mod hysteresis;
pub mod overrides;
pub mod spans;

use core::fmt;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A whole scenario file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text printed in the report.
    #[serde(default)]
    pub name: String,
    /// Sample rate `1/T_s`, Hz (> 0).
    pub sample_rate_hz: Spanned<f64>,
    /// Simulated time, s (≥ 0; 0 = design and analysis only).
    #[serde(default)]
    pub duration_s: f64,
    /// Length of the window at the end of the run over which RMS/MAX and the harmonic
    /// residuals are evaluated, s (default: the last 20 % of the run).
    pub evaluate_last_s: Option<f64>,
    /// The actuators (`[[actuator]]`); their outputs add. At least one, unless the file
    /// describes its stage with one of the paper sections below instead.
    pub actuator: Option<Spanned<Vec<Actuator>>>,
    /// A bank shared by all actuators (the AFC-DISO paper's "previous" scheme): fed by `e`,
    /// its output added to the error at every controller input. θ `auto` = eq. (15).
    pub afc: Option<Spanned<AfcSpec>>,
    /// Which of the file's AFC banks run (`"all"`, the default; `"shared"`, `"per_actuator"`
    /// or `"none"`), so one file can describe several schemes (the AFC-DISO paper's none /
    /// previous / proposed). Absent: `"all"`.
    pub afc_scheme: Option<Spanned<AfcScheme>>,
    /// The reference `r(k)` (default: zero).
    pub reference: Option<Spanned<Reference>>,
    /// Sinusoidal output disturbances added to the measured displacement.
    #[serde(default)]
    pub disturbance: Vec<Disturbance>,
    /// Gaussian measurement noise added to the measured displacement.
    pub noise: Option<Noise>,
    /// Frequency band of the `max |S|` report.
    pub analysis: Option<Analysis>,
    /// A piezo stage with Coleman-Hodgdon hysteresis, its inverse compensator and RLS
    /// identification (the hysteresis paper), instead of `[[actuator]]`.
    pub hysteresis: Option<Spanned<hysteresis::HysteresisSection>>,
    /// A linear-motor + piezo dual-stage actuator under 2-DOF DCF control with PTOS mode
    /// switching (the DCF paper), instead of `[[actuator]]`.
    pub dual_stage: Option<Spanned<dual_stage::DualStageSection>>,
    /// A coupled 2-axis (2×2) stage with feedback, FIR decoupler and MIIC learning (the MIIC
    /// paper), instead of `[[actuator]]`.
    pub coupled: Option<Spanned<coupled::CoupledSection>>,
    /// Directory of the file (set by [`parse_file`]; CSV references are relative to it).
    #[serde(skip)]
    pub base_dir: PathBuf,
}

impl Scenario {
    /// `sample_rate_hz`, Hz, checked finite and > 0 (the one check every stage kind uses).
    pub fn sample_rate(&self, file: &str, src: &str) -> Result<f64, ScenarioError> {
        let fs = *self.sample_rate_hz.get_ref();
        if fs.is_finite() && fs > 0.0 {
            Ok(fs)
        } else {
            Err(located(
                file,
                src,
                self.sample_rate_hz.span(),
                format!("sample_rate_hz = {fs}: expected a finite value > 0 Hz"),
            ))
        }
    }
}

/// One actuator: plant, controller, notches, limits, optional per-actuator AFC bank.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Name used in reports and in the exported identifiers (`[A-Za-z0-9_]` after sanitizing).
    pub name: String,
    /// The continuous plant from command (e.g. V) to displacement (e.g. µm).
    pub plant: Spanned<Plant>,
    /// Main controller `C(z) = Σ num_i z^-i / Σ den_i z^-i` (ascending powers of `z^-1`);
    /// default: the constant 1.
    pub controller: Option<Spanned<Controller>>,
    /// Notch cascade `N(z)` (a **product** of sections), in order.
    #[serde(default)]
    pub notch: Vec<Spanned<Notch>>,
    /// Command limit `[min, max]` (controller-output units), a saturation after the notches.
    pub command_limit: Option<[f64; 2]>,
    /// Stroke of the actuator: its full travel (peak to peak, output units, > 0), so the
    /// output range is `±stroke/2`; the simulation reports max |y_i| against `stroke/2`.
    pub stroke: Option<f64>,
    /// `true`: the command limit is `±(stroke/2)/|DC gain|` (as
    /// `afc_core::diso::ActuatorChain::with_stroke`); needs `stroke`, excludes `command_limit`.
    #[serde(default)]
    pub command_limit_from_stroke: bool,
    /// Per-actuator AFC bank (the AFC-DISO paper's "proposed" scheme), fed by `e`, output
    /// added after the main controller, before the notches. θ `auto` = ∠ of the injection
    /// path `P_i N_i / (1 + L)` (eqs. (20)/(21) with the before-notch injection).
    pub afc: Option<Spanned<AfcSpec>>,
}

/// A continuous plant; `kind` selects the form. Discretized by exact ZOH at the sample rate.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plant {
    /// `"modal"`, `"tf"`, `"zpk"` or `"ss"`.
    pub kind: PlantKind,
    /// `modal`: the modes `α / (s² + 2ζω0 s + ω0²)`, `ω0 = 2π f0_hz`.
    pub modes: Option<Vec<ModeEntry>>,
    /// `modal`: added mass as a ratio μ of the modal mass (≥ 0, default 0): every modal
    /// frequency scales by `1/√(1+μ)`, DC gain and ζ unchanged
    /// (`diso_plant::ModalSum::mass_loaded`; the AFC-DISO paper's robustness test). The
    /// parameter `nanoservo sweep --param actuator[i].plant.added_mass_ratio` varies.
    pub added_mass_ratio: Option<f64>,
    /// `tf`: numerator, descending powers of `s`.
    pub num: Option<Vec<f64>>,
    /// `tf`: denominator, descending powers of `s`.
    pub den: Option<Vec<f64>>,
    /// `zpk`: zeros `[re, im]`, rad/s.
    pub zeros: Option<Vec<[f64; 2]>>,
    /// `zpk`: poles `[re, im]`, rad/s.
    pub poles: Option<Vec<[f64; 2]>>,
    /// `zpk`: gain `k` of `k Π(s − z)/Π(s − p)`.
    pub gain: Option<f64>,
    /// `ss`: `A` (rows).
    pub a: Option<Vec<Vec<f64>>>,
    /// `ss`: `B` (rows, one column).
    pub b: Option<Vec<Vec<f64>>>,
    /// `ss`: `C` (one row).
    pub c: Option<Vec<Vec<f64>>>,
    /// `ss`: `D` (1×1; default 0). Only 0 is accepted: a direct feedthrough is rejected
    /// (as a `tf` numerator of the denominator's degree and a `zpk` with as many zeros as
    /// poles), since the sampled loop measures `y(k)` before it computes `u(k)`.
    pub d: Option<Vec<Vec<f64>>>,
}

/// The form of a [`Plant`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// Modal sum.
    Modal,
    /// Transfer function.
    Tf,
    /// Zeros, poles, gain.
    Zpk,
    /// State space (SISO).
    Ss,
}

/// One mode of a modal plant.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeEntry {
    /// Natural frequency, Hz.
    pub f0_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Residue α (output units · s⁻² per input unit).
    pub alpha: f64,
}

/// A discrete main controller, ascending powers of `z^-1`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Numerator `[n0, n1, …]`.
    pub num: Vec<f64>,
    /// Denominator `[d0, d1, …]` (`d0 ≠ 0`).
    pub den: Vec<f64>,
}

/// One notch section: a specification (`f0_hz`, `zeta_num`, `zeta_den`) discretized by
/// matched-z with DC gain 1, or given coefficients `b`, `a` (papers' convention).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Notch {
    /// Centre frequency, Hz.
    pub f0_hz: Option<f64>,
    /// Numerator damping ζ_n.
    pub zeta_num: Option<f64>,
    /// Denominator damping ζ_d.
    pub zeta_den: Option<f64>,
    /// Given numerator `[b0, b1, b2]`.
    pub b: Option<[f64; 3]>,
    /// Given denominator `[a0, a1, a2]`.
    pub a: Option<[f64; 3]>,
}

/// Which AFC banks of a file run ([`Scenario::afc_scheme`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AfcScheme {
    /// Every bank the file has (shared and per-actuator).
    #[default]
    All,
    /// Only the shared `[afc]` bank (the AFC-DISO "previous" scheme); the file must have it.
    Shared,
    /// Only the `[actuator.afc]` banks (the AFC-DISO "proposed" scheme); the file must have one.
    PerActuator,
    /// No bank (the base loop).
    None,
}

/// An AFC bank: harmonics, step sizes, phases.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AfcSpec {
    /// Channel frequencies, Hz (each below Nyquist).
    pub harmonics_hz: Vec<f64>,
    /// Step size λ: one value for every channel, or one per channel.
    pub lambda: OneOrMany,
    /// Phase θ in degrees, one per channel, or `"auto"` (designed, see [`Actuator::afc`] and
    /// [`Scenario::afc`]).
    #[serde(default)]
    pub theta_deg: Theta,
    /// Optional period `M` of the reference in samples: every harmonic must then be an exact
    /// multiple `h · fs / M` and its oscillator steps `h` counts out of `M` (exactly periodic,
    /// [`afc_core::AfcChannel::from_period`]); without it, the smallest period holding every
    /// harmonic (`diso_plant::afc::period_of`).
    pub period_samples: Option<u32>,
}

/// A scalar for every channel or one value per channel.
#[derive(Clone, Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "expected a number (the same for every channel) or an array of numbers (one per harmonic)"
)]
pub enum OneOrMany {
    /// The same value everywhere.
    One(f64),
    /// One value per channel.
    Many(Vec<f64>),
}

/// θ given or designed.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(
    untagged,
    expecting = "expected \"auto\" or an array of degrees (one per harmonic)"
)]
pub enum Theta {
    /// `"auto"`.
    #[default]
    #[serde(skip)]
    AutoDefault,
    /// The string `"auto"`.
    Word(String),
    /// Degrees, one per channel.
    Given(Vec<f64>),
}

/// The reference `r(k)`; `kind` selects the waveform.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// `"zero"`, `"square"`, `"triangle"`, `"sine"`, `"prbs"`, `"csv"`, or the 2-axis
    /// `"raster"` and `"star"` (a `[coupled]` stage only).
    pub kind: ReferenceKind,
    /// Peak amplitude (output units); square/triangle/sine/prbs.
    #[serde(default)]
    pub amplitude: f64,
    /// Fundamental frequency, Hz; square/triangle/sine.
    #[serde(default)]
    pub frequency_hz: f64,
    /// Constant added to the waveform.
    #[serde(default)]
    pub offset: f64,
    /// Triangle: fraction of each half period (0 ≤ blend < 1) over which the velocity ramps
    /// linearly through the turning point (parabolic blend); 0 = sharp triangle.
    #[serde(default)]
    pub blend: f64,
    /// PRBS: samples each level is held (≥ 1, default 1).
    pub hold_samples: Option<usize>,
    /// PRBS: LFSR seed (non-zero; default 1).
    pub seed: Option<u32>,
    /// CSV: file (relative to the scenario file), one sample per row at the sample rate.
    pub path: Option<String>,
    /// CSV: 0-based column (default 0).
    pub column: Option<usize>,
    /// Raster/star (2-axis kinds): one period of the figure (a raster frame, one star), s.
    pub period_s: Option<f64>,
    /// Raster: peak amplitude of the slow x-axis triangle (output units); `amplitude` is the
    /// fast y axis'.
    pub amplitude_x: Option<f64>,
    /// Raster: fast-axis (y) triangle cycles per period (≥ 1).
    pub lines: Option<usize>,
    /// Star: number of points `n` (odd, ≥ 5) of the star polygon `{n/((n−1)/2)}`.
    pub points: Option<usize>,
}

/// The waveform of a [`Reference`]. `raster` and `star` are **2-axis** (x, y) references:
/// only a `[coupled]` stage has two axes; with `[[actuator]]` they are an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    /// `r = offset`.
    Zero,
    /// `±amplitude`, starting at `+amplitude`.
    Square,
    /// Triangle between `±amplitude` with optional parabolic blends.
    Triangle,
    /// `amplitude · sin(2π f t)`.
    Sine,
    /// `±amplitude` from a 16-bit maximal-length LFSR.
    Prbs,
    /// Samples from a CSV file (held at the last value after its end).
    Csv,
    /// 2-axis raster scan: x a triangle of `amplitude_x` with one cycle per `period_s`, y a
    /// triangle of `amplitude` with `lines` cycles per period (both start at 0, rising).
    Raster,
    /// 2-axis star: the star polygon of `points` vertices on a circle of radius `amplitude`
    /// (first vertex at 90°), traced at constant speed once per `period_s`.
    Star,
}

/// A sinusoidal output disturbance `d(t) = amplitude · sin(2π f t + phase)`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Amplitude, output units.
    pub amplitude: f64,
    /// Phase, degrees.
    #[serde(default)]
    pub phase_deg: f64,
}

/// Gaussian measurement noise.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// Standard deviation, output units.
    pub std: f64,
    /// Seed of the generator (default 1).
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

/// Analysis options.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analysis {
    /// `[lo, hi]` band of the reported `max |S|`, Hz (default: 1 Hz to 0.99 × Nyquist).
    pub sensitivity_band_hz: Option<[f64; 2]>,
}

/// A scenario file problem: the file, where (1-based line and column) and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError {
    /// The file as given.
    pub file: String,
    /// 1-based line and column, if known.
    pub at: Option<(usize, usize)>,
    /// What was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let msg = self.message.replace('\n', " ");
        match self.at {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.file, msg.trim()),
            None => write!(f, "{}: {}", self.file, msg.trim()),
        }
    }
}

impl std::error::Error for ScenarioError {}

/// 1-based (line, column) of byte offset `pos` in `src`.
pub fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(src.len());
    let before = src.get(..pos).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, col)
}

/// Parses scenario text. `file` is only used in error messages; CSV paths resolve against
/// `base_dir`.
pub fn parse(src: &str, file: &str, base_dir: &Path) -> Result<Scenario, ScenarioError> {
    let mut s: Scenario = toml::from_str(src).map_err(|e| ScenarioError {
        file: file.to_string(),
        at: e.span().map(|r| line_col(src, r.start)),
        // toml's message alone (its Display repeats the source snippet over several lines)
        message: e.message().to_string(),
    })?;
    s.base_dir = base_dir.to_path_buf();
    Ok(s)
}

/// Reads and parses a scenario file.
pub fn parse_file(path: &Path) -> Result<(Scenario, String), ScenarioError> {
    let file = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: file.clone(),
        at: None,
        message: format!("cannot read the file: {e}"),
    })?;
    let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    Ok((parse(&src, &file, &dir)?, src))
}

/// An error located at `span` of `src`.
pub fn located(
    file: &str,
    src: &str,
    span: core::ops::Range<usize>,
    message: impl Into<String>,
) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        at: Some(line_col(src, span.start)),
        message: message.into(),
    }
}

/// An error of `file` that no span locates (a missing section, an impossible setting).
pub fn unlocated(file: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        file: file.to_string(),
        at: None,
        message: message.into(),
    }
}
