//! The `[coupled]` section of a scenario file: a coupled 2-axis (2×2) stage with per-axis
//! feedback, the data-based FIR decoupler (DFDC) and MIIC learning — the MIIC paper
//! (`scenarios/miic.toml`). `nanoservo run`/`export` and `nanoservo reproduce miic` build
//! the stage from it through one design path (`stages::coupled::Setup`).
//!
//! The stage (eqs. (1)–(3) of the MIIC paper), inputs in V, outputs in µm:
//! `y_x = P_xx u_x + P_xy u_y`, `y_y = P_yy u_y + P_yx u_x`, each coupling defined through
//! its true decoupler `D_x = P_xy/P_xx = κ (s/ω_z + 1)/(s/ω_p + 1) · Π (s + z̄)/(z − s)`, the
//! product over the right-half-plane zeros `z` of the direct path (for eq. (24) the single
//! all-pass `(a + s)/(a − s)`), so the model-based decoupler is unstable — the case the FIR
//! decoupler is for (`diso_plant::presets::miic::Coupling`).
//!
//! The common top-level keys in a `[coupled]` file: `sample_rate_hz` (Hz), `duration_s` (the
//! settling time of every trial before its two recorded periods, s; 0 = design and analysis
//! only), `[noise]` (sensor noise on both measurements, µm rms, and its seed), `[reference]`
//! (what `run` simulates; a 1-axis kind drives [`CoupledSection::drive_axis`], the other
//! axis gets 0). `evaluate_last_s`, `[afc]`, `[[disturbance]]` and `[analysis]` are not used
//! by a coupled stage and are errors.

use super::{located, Plant, Reference, ScenarioError};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// `[coupled]`: the 2×2 stage, its feedback, decoupler and learning settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoupledSection {
    /// `P_xx` (x input → x output, V → µm), `kind = "zpk"`: zeros/poles in rad/s, distinct
    /// poles (the model is realized by exact partial-fraction ZOH).
    pub plant_xx: Spanned<Plant>,
    /// `P_yy` (y input → y output); default: equal to `P_xx` (eq. (24)).
    pub plant_yy: Option<Spanned<Plant>>,
    /// Name of the coupling set of the stage: a key of [`Self::couplings`].
    pub coupling: Spanned<String>,
    /// Named coupling sets (`[coupled.couplings.NAME]`).
    pub couplings: BTreeMap<String, Spanned<CouplingSet>>,
    /// The feedback controller of both axes (continuous, discretized at the sample rate).
    pub controller: Spanned<FeedbackController>,
    /// The FIR decoupler and its identification experiment.
    pub dfdc: Spanned<DfdcSpec>,
    /// The MIIC learning settings.
    pub miic: Spanned<MiicSpec>,
    /// Configurations `run` simulates, in order.
    pub configs: Spanned<Vec<ConfigName>>,
    /// The axis a 1-axis `[reference]` drives (the other axis' reference is 0); required for
    /// 1-axis kinds, not allowed with `raster`/`star`.
    pub drive_axis: Option<AxisName>,
    /// The paper's experiments, run by `nanoservo reproduce miic` (not by `run`).
    pub paper: Option<Spanned<PaperExperiments>>,
}

/// `[coupled.couplings.NAME]`: the two coupling terms.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSet {
    /// `D_x = P_xy/P_xx`: y input → x output.
    pub xy: CouplingTerm,
    /// `D_y = P_yx/P_yy`: x input → y output.
    pub yx: CouplingTerm,
}

/// One coupling term through its true decoupler `D = κ (s/ω_z + 1)/(s/ω_p + 1) · all-pass`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingTerm {
    /// `κ = D(0)`, dimensionless (µm/µm of the two paths), signed, finite.
    pub kappa: f64,
    /// Lead zero `ω_z/2π`, Hz (> 0).
    pub f_zero_hz: f64,
    /// Lead pole `ω_p/2π`, Hz (> 0).
    pub f_pole_hz: f64,
}

/// `[coupled.controller]`: `C(s) = Σ num_i s^(n−i) / Σ den_i s^(m−i)` (descending powers of
/// `s`, V/µm), proper, order ≤ 3 (the run-time `afc_core::Iir<_, 2>` of `ilc::CoupledLoop`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackController {
    /// Numerator, descending powers of `s`.
    pub num: Vec<f64>,
    /// Denominator, descending powers of `s`.
    pub den: Vec<f64>,
    /// `"zoh"` (exact zero-order hold) or `"tustin"` (bilinear, no pre-warping).
    pub discretization: Discretization,
}

/// How the continuous controller is discretized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Discretization {
    /// Exact zero-order hold (`diso_plant::c2d::zoh`).
    Zoh,
    /// Tustin (`diso_plant::c2d::tustin_tf`, no pre-warping).
    Tustin,
}

/// `[coupled.dfdc]`: the FIR decoupler and the two-run PRBS experiment that identifies it
/// (Fig. 3: run 1 excites x, run 2 excites y, open loop, noisy measurements).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfdcSpec {
    /// FIR length `M` (= the Hann window length of eqs. (21)–(22)); one of
    /// `stages::coupled::SUPPORTED_TAPS`.
    pub taps: usize,
    /// PRBS register length, bits: 8, 10, 12, 14 or 16 (period `2^bits − 1` samples).
    pub prbs_bits: u32,
    /// PRBS amplitude, V (> 0).
    pub prbs_amplitude: f64,
    /// PRBS periods discarded before averaging (≥ 0).
    pub prbs_settle_periods: usize,
    /// PRBS periods synchronously averaged (≥ 1).
    pub prbs_periods: usize,
    /// `[lo, hi]`: band of the reported FIR-vs-true-decoupler error, Hz (0 < lo < hi < fs/2).
    pub check_band_hz: [f64; 2],
    /// Log-spaced frequencies of that check (≥ 2).
    pub check_points: usize,
}

/// `[coupled.miic]`: eqs. (12)–(13) (see `ilc::design::miic`).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MiicSpec {
    /// MIIC updates per learning configuration (trials `0..=iterations`; trial 0 is the
    /// feedback-only loop).
    pub iterations: usize,
    /// `α` of eq. (12): `u_0 = α r` (nonzero).
    pub alpha: f64,
    /// Highest learned frequency, Hz (≥ 0).
    pub f_max_hz: f64,
    /// NSR bound of eq. (13) (> 0; default `1 − √2/2`).
    pub nsr_limit: Option<f64>,
    /// Sensor-noise rms assumed by eq. (13), µm (≥ 0; default: `[noise] std`).
    pub noise_rms: Option<f64>,
    /// A learning run has converged at the first iteration whose RMS error changed by less
    /// than this fraction on both axes (> 0).
    pub converged_rel_change: f64,
}

/// A configuration of the loop (the paper's C1–C4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConfigName {
    /// Open loop `u = r/P(0)`.
    C1,
    /// Feedback only.
    C2,
    /// Feedback + MIIC.
    C3,
    /// Feedback + MIIC + DFDC (period-preview form).
    C4,
    /// Feedback + MIIC + DFDC run causally.
    C4Causal,
}

/// An axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisName {
    /// x.
    X,
    /// y.
    Y,
}

impl AxisName {
    /// 0 for x, 1 for y.
    pub fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
        }
    }
}

/// `[coupled.paper]`: the experiments of `reproduce miic`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperExperiments {
    /// Table 1: a 1-axis reference into one axis at several frequencies.
    pub table1: Spanned<FrequencySweep>,
    /// Table 2: the raster at several periods.
    pub raster: Spanned<PeriodSweep>,
    /// Table 3: the star at several periods.
    pub star: Spanned<PeriodSweep>,
}

/// A 1-axis periodic reference (`frequency_hz` replaced by each entry) into `drive_axis`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrequencySweep {
    /// The reference template (`kind` triangle/sine/square; `frequency_hz` is ignored).
    pub reference: Spanned<Reference>,
    /// The driven axis.
    pub drive_axis: AxisName,
    /// Frequencies, Hz (each a whole number of samples per period).
    pub frequencies_hz: Vec<f64>,
    /// Configurations run at each frequency.
    pub configs: Vec<ConfigName>,
}

/// A 2-axis reference (`period_s` replaced by each entry).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodSweep {
    /// The reference template (`kind` raster/star; `period_s` is ignored). Absent: the file's
    /// top-level `[reference]` (so the raster that `run` simulates is written once).
    pub reference: Option<Spanned<Reference>>,
    /// Periods, s.
    pub periods_s: Vec<f64>,
    /// Configurations run at each period.
    pub configs: Vec<ConfigName>,
}

/// Checks the section's scalar rules (ranges, names); the model-level checks (ZPK form,
/// controller order, tap counts, periods) are made where the design is built, with the same
/// located errors (`stages::coupled::Setup::from_section`).
pub fn validate(
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
) -> Result<(), ScenarioError> {
    let c = section.get_ref();
    let err = |span: core::ops::Range<usize>, m: String| Err(located(file, src, span, m));
    if !c.couplings.contains_key(c.coupling.get_ref()) {
        let names: Vec<&str> = c.couplings.keys().map(String::as_str).collect();
        return err(
            c.coupling.span(),
            format!(
                "coupled.coupling = \"{}\": expected one of the [coupled.couplings.*] names {:?}",
                c.coupling.get_ref(),
                names
            ),
        );
    }
    for (name, set) in &c.couplings {
        for (term, t) in [("xy", set.get_ref().xy), ("yx", set.get_ref().yx)] {
            if !t.kappa.is_finite() {
                return err(
                    set.span(),
                    format!("coupled.couplings.{name}.{term}.kappa: expected a finite number"),
                );
            }
            for (k, v) in [("f_zero_hz", t.f_zero_hz), ("f_pole_hz", t.f_pole_hz)] {
                if !(v.is_finite() && v > 0.0) {
                    return err(
                        set.span(),
                        format!("coupled.couplings.{name}.{term}.{k} = {v}: expected > 0 (Hz)"),
                    );
                }
            }
        }
    }
    let d = c.dfdc.get_ref();
    let dspan = c.dfdc.span();
    if !(d.prbs_amplitude.is_finite() && d.prbs_amplitude > 0.0) {
        return err(
            dspan,
            format!(
                "coupled.dfdc.prbs_amplitude = {}: expected > 0 (V)",
                d.prbs_amplitude
            ),
        );
    }
    if ![8, 10, 12, 14, 16].contains(&d.prbs_bits) {
        return err(
            dspan,
            format!(
                "coupled.dfdc.prbs_bits = {}: expected 8, 10, 12, 14 or 16",
                d.prbs_bits
            ),
        );
    }
    if d.prbs_periods == 0 {
        return err(dspan, "coupled.dfdc.prbs_periods = 0: expected ≥ 1".into());
    }
    let [lo, hi] = d.check_band_hz;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) || d.check_points < 2 {
        return err(
            dspan,
            format!(
                "coupled.dfdc: check_band_hz = [{lo}, {hi}], check_points = {}: expected \
                 0 < lo < hi (Hz) and ≥ 2 points",
                d.check_points
            ),
        );
    }
    let m = c.miic.get_ref();
    let mspan = c.miic.span();
    let checks = [
        ("alpha", m.alpha, m.alpha != 0.0, "nonzero"),
        ("f_max_hz", m.f_max_hz, m.f_max_hz >= 0.0, "≥ 0 (Hz)"),
        (
            "nsr_limit",
            m.nsr_limit.unwrap_or(1.0),
            m.nsr_limit.unwrap_or(1.0) > 0.0,
            "> 0",
        ),
        (
            "noise_rms",
            m.noise_rms.unwrap_or(0.0),
            m.noise_rms.unwrap_or(0.0) >= 0.0,
            "≥ 0 (µm)",
        ),
        (
            "converged_rel_change",
            m.converged_rel_change,
            m.converged_rel_change > 0.0,
            "> 0",
        ),
    ];
    for (k, v, ok, rule) in checks {
        if !(ok && v.is_finite()) {
            return err(
                mspan,
                format!("coupled.miic.{k} = {v}: expected a finite number {rule}"),
            );
        }
    }
    if c.configs.get_ref().is_empty() {
        return err(
            c.configs.span(),
            "coupled.configs: expected at least one of \"c1\", \"c2\", \"c3\", \"c4\", \"c4_causal\""
                .into(),
        );
    }
    if let Some(p) = &c.paper {
        let p = p.get_ref();
        let t1 = p.table1.get_ref();
        if t1.frequencies_hz.is_empty() || t1.configs.is_empty() {
            return err(
                p.table1.span(),
                "coupled.paper.table1: expected at least one frequency and one config".into(),
            );
        }
        for (name, sw) in [("raster", &p.raster), ("star", &p.star)] {
            if sw.get_ref().periods_s.is_empty() || sw.get_ref().configs.is_empty() {
                return err(
                    sw.span(),
                    format!("coupled.paper.{name}: expected at least one period and one config"),
                );
            }
        }
    }
    Ok(())
}
