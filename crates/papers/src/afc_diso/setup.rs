//! The whole setup of the AFC-DISO reproduction, read from `scenarios/afc_diso.toml`
//! ([`crate::paper_files::load`]) and designed by the code `nanoservo run` uses
//! ([`sim_harness::run::design`]).
//!
//! The file describes every scheme at once: plants (Tables 1–2), main controllers (eqs. (4),
//! (6)), notches (Tables 3a/4a), strokes, the shared bank of the previous scheme (`[afc]`,
//! Table 5), the per-actuator banks of the proposed scheme (`[actuator.afc]`, Table 6), the
//! reference (10 Hz ±5 µm square wave), the duration and the evaluation window. The
//! reproduction loads it with `afc_scheme = "all"` (every bank designed) and picks the banks
//! per scheme through [`Scheme`](super::closed_loop::Scheme); `nanoservo run` of the same file with
//! `afc_scheme = "none" | "shared" | "per_actuator"` runs one scheme (tested equal).
//!
//! [`Setup::load`] takes dotted-path overrides of the file
//! ([`sim_harness::scenario_file::overrides`]), so a variant of the paper (another λ, another
//! plant mode) is one override away; [`Setup::paper`] is the file as written.

use crate::paper_files;
use crate::ReproductionError;
use diso_plant::ModalSum;
use sim_harness::run::{self, Design, DiscretePlant};
use sim_harness::scenario_file::{Actuator, AfcSpec, OneOrMany, ReferenceKind, Scenario, Theta};
use std::sync::OnceLock;

/// The scenario file of the paper (in `scenarios/`).
pub const FILE: &str = "afc_diso.toml";

/// One AFC bank as the file gives it, in the file's channel order.
#[derive(Clone, Debug, PartialEq)]
pub struct BankTable {
    /// Each channel's harmonic number `h` of the reference frequency (`f = h · f_ref`).
    pub harmonics: Vec<u32>,
    /// θ per channel as given in the file, degrees (`None`: `"auto"`).
    pub theta_deg: Option<Vec<f64>>,
    /// λ per channel.
    pub lambda: Vec<f64>,
}

impl BankTable {
    /// The table of `spec`; `f_ref` is the reference frequency, Hz (each harmonic must be an
    /// integer multiple of it).
    pub fn from_spec(spec: &AfcSpec, f_ref: f64) -> Result<Self, ReproductionError> {
        let n = spec.harmonics_hz.len();
        let mut harmonics = Vec::with_capacity(n);
        for &f in &spec.harmonics_hz {
            harmonics.push(harmonic_number(f, f_ref)?);
        }
        let lambda = match &spec.lambda {
            OneOrMany::One(l) => vec![*l; n],
            OneOrMany::Many(v) if v.len() == n => v.clone(),
            OneOrMany::Many(v) => {
                return Err(ReproductionError::LambdaCount {
                    given: v.len(),
                    harmonics: n,
                })
            }
        };
        let theta_deg = match &spec.theta_deg {
            Theta::Given(v) if v.len() == n => Some(v.clone()),
            Theta::Given(v) => {
                return Err(ReproductionError::ThetaCount {
                    given: v.len(),
                    harmonics: n,
                })
            }
            Theta::AutoDefault | Theta::Word(_) => None,
        };
        Ok(Self {
            harmonics,
            theta_deg,
            lambda,
        })
    }

    /// `(h, θ_deg)` pairs (the paper's Table 5/6 layout); `None` if θ is `"auto"`.
    pub fn pairs(&self) -> Option<Vec<(u32, f64)>> {
        let th = self.theta_deg.as_ref()?;
        Some(
            self.harmonics
                .iter()
                .copied()
                .zip(th.iter().copied())
                .collect(),
        )
    }

    /// The single λ of the bank, if every channel has the same one.
    pub fn common_lambda(&self) -> Option<f64> {
        let first = *self.lambda.first()?;
        self.lambda.iter().all(|&l| l == first).then_some(first)
    }
}

/// A frequency that is not an integer multiple (≥ 1) of the reference frequency.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("AFC harmonic {f_hz} Hz is not a multiple of the reference frequency {f_ref_hz} Hz")]
pub struct NotAHarmonic {
    /// The frequency, Hz.
    pub f_hz: f64,
    /// The reference frequency, Hz.
    pub f_ref_hz: f64,
}

/// `f / f_ref` as an integer ≥ 1 (checked to 1e-9 relative).
pub fn harmonic_number(f_hz: f64, f_ref_hz: f64) -> Result<u32, NotAHarmonic> {
    let h = f_hz / f_ref_hz;
    if !(h.is_finite() && h >= 0.5) || (h - h.round()).abs() > 1e-9 * h.abs() {
        return Err(NotAHarmonic { f_hz, f_ref_hz });
    }
    Ok(h.round() as u32)
}

/// One actuator of the file: its name, data and design.
#[derive(Clone, Debug)]
pub struct ActuatorSetup {
    /// As in the file (`"lower"` / `"upper"`).
    pub name: String,
    /// Its position in `[[actuator]]` (and in [`Design::actuators`]).
    pub index: usize,
    /// The modes `(f_i [Hz], α_i, ζ_i)` as the file gives them (Table 1 or 2).
    pub modes: Vec<(f64, f64, f64)>,
    /// The continuous modal plant (eq. (1) or (2)) built from them.
    pub model: ModalSum,
    /// Main controller numerator, ascending powers of `z^-1` (eq. (4) or (6)).
    pub controller_num: Vec<f64>,
    /// Main controller denominator.
    pub controller_den: Vec<f64>,
    /// Notch specifications `(f0 [Hz], ζ_n, ζ_d)` (Table 3a or 4a), in cascade order.
    pub notch_specs: Vec<(f64, f64, f64)>,
    /// Stroke, µm (Section II).
    pub stroke_um: Option<f64>,
    /// The per-actuator bank (Table 6), if the file has one.
    pub bank: Option<BankTable>,
}

/// The parsed and designed file.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The parsed scenario (with `afc_scheme = "all"` and the overrides applied).
    pub scenario: Scenario,
    /// The text it was parsed from.
    pub src: String,
    /// [`run::design`] of it: every bank designed.
    pub design: Design,
    /// Sample rate, Hz.
    pub fs_hz: f64,
    /// Sample time `1/fs`, s.
    pub ts: f64,
    /// The lower (coarse) piezo: `[[actuator]]` named `lower`.
    pub lower: ActuatorSetup,
    /// The upper (fine) piezo: `[[actuator]]` named `upper`.
    pub upper: ActuatorSetup,
    /// The shared bank of the previous scheme (Table 5).
    pub shared_bank: BankTable,
    /// Reference frequency, Hz (square wave).
    pub reference_hz: f64,
    /// Reference amplitude, µm.
    pub reference_amplitude_um: f64,
    /// Samples per reference period (`fs / f_ref`, an integer).
    pub period: usize,
    /// Ticks of each closed-loop run (`duration_s · fs`).
    pub n_ticks: usize,
    /// Ticks of the evaluation window at the end of a run (`evaluate_last_s · fs`).
    pub evaluate_ticks: usize,
    /// The reference samples `r(0..n_ticks)` ([`run::reference_samples`]).
    pub reference: Vec<f64>,
    /// Harmonics evaluated in the error: `f_ref, 2 f_ref, …` up to the highest AFC harmonic, Hz.
    pub harmonics_hz: Vec<f64>,
}

fn actuator(
    acts: &[Actuator],
    design: &Design,
    name: &str,
    f_ref: f64,
) -> Result<ActuatorSetup, ReproductionError> {
    let i = acts
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| ReproductionError::NoActuatorNamed(name.to_string()))?;
    let (a, d) = (&acts[i], &design.actuators[i]);
    let model = match &d.plant {
        DiscretePlant::Modal { model, .. } => model.clone(),
        DiscretePlant::Ss(_) => return Err(ReproductionError::NotModal(name.to_string())),
    };
    let modes = a
        .plant
        .get_ref()
        .modes
        .as_ref()
        .ok_or_else(|| ReproductionError::NotModal(name.to_string()))?
        .iter()
        .map(|m| (m.f0_hz, m.alpha, m.zeta))
        .collect();
    let c = a
        .controller
        .as_ref()
        .ok_or_else(|| ReproductionError::NoController(name.to_string()))?
        .get_ref();
    let notch_specs = a
        .notch
        .iter()
        .map(|n| {
            let n = n.get_ref();
            match (n.f0_hz, n.zeta_num, n.zeta_den) {
                (Some(f), Some(zn), Some(zd)) => Ok((f, zn, zd)),
                _ => Err(ReproductionError::NotchForm(name.to_string())),
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(ActuatorSetup {
        name: name.to_string(),
        index: i,
        modes,
        model,
        controller_num: c.num.clone(),
        controller_den: c.den.clone(),
        notch_specs,
        stroke_um: a.stroke,
        bank: a
            .afc
            .as_ref()
            .map(|b| BankTable::from_spec(b.get_ref(), f_ref))
            .transpose()?,
    })
}

impl Setup {
    /// Loads `scenarios/afc_diso.toml` with `afc_scheme = "all"` and then `overrides`
    /// (dotted paths, e.g. `("afc.lambda", 5e-3)`), and designs it.
    pub fn load(overrides: &[(String, toml::Value)]) -> Result<Self, ReproductionError> {
        let mut all = vec![("afc_scheme".to_string(), toml::Value::from("all"))];
        all.extend_from_slice(overrides);
        let (scenario, src) = paper_files::load(FILE, &all)?;
        let file = format!("scenarios/{FILE}");
        let design = run::design(&scenario, &file, &src)?;
        let fs_hz = design.fs_hz;
        let r = scenario
            .reference
            .as_ref()
            .ok_or(ReproductionError::AfcDisoMissing("[reference]"))?
            .get_ref();
        if r.kind != ReferenceKind::Square {
            return Err(ReproductionError::NotSquareWave);
        }
        let reference_hz = r.frequency_hz;
        let period = harmonic_number(fs_hz, reference_hz)
            .map_err(|_| ReproductionError::PeriodNotInteger)? as usize;
        let acts = scenario
            .actuator
            .as_ref()
            .ok_or(ReproductionError::AfcDisoMissing("[[actuator]]"))?
            .get_ref();
        let lower = actuator(acts, &design, "lower", reference_hz)?;
        let upper = actuator(acts, &design, "upper", reference_hz)?;
        let shared_bank = BankTable::from_spec(
            scenario
                .afc
                .as_ref()
                .ok_or(ReproductionError::AfcDisoMissing("shared [afc] bank"))?
                .get_ref(),
            reference_hz,
        )?;
        let n_ticks = (scenario.duration_s * fs_hz).round() as usize;
        let evaluate_ticks = scenario
            .evaluate_last_s
            .map_or(n_ticks / 5, |w| (w * fs_hz).round() as usize)
            .clamp(1, n_ticks.max(1));
        let reference = run::reference_samples(&scenario, &file, &src, n_ticks)?;
        let max_h = [&shared_bank]
            .into_iter()
            .chain(lower.bank.as_ref())
            .chain(upper.bank.as_ref())
            .flat_map(|b| b.harmonics.iter().copied())
            .max()
            .unwrap_or(1);
        let harmonics_hz = (1..=max_h).map(|h| reference_hz * f64::from(h)).collect();
        Ok(Self {
            fs_hz,
            ts: design.ts(),
            reference_amplitude_um: r.amplitude,
            reference_hz,
            scenario,
            src,
            design,
            lower,
            upper,
            shared_bank,
            period,
            n_ticks,
            evaluate_ticks,
            reference,
            harmonics_hz,
        })
    }

    /// The file as written (loaded once; an error is not kept, a later call loads again).
    pub fn paper() -> Result<&'static Self, ReproductionError> {
        static PAPER: OnceLock<Setup> = OnceLock::new();
        if let Some(s) = PAPER.get() {
            return Ok(s);
        }
        let s = Self::load(&[])?;
        Ok(PAPER.get_or_init(|| s))
    }

    /// The design of `a` ([`run::ActuatorDesign`]: ZOH plant, controller, notch biquads,
    /// command limit, bank).
    pub fn actuator_design(
        &self,
        a: &ActuatorSetup,
    ) -> Result<&run::ActuatorDesign, ReproductionError> {
        self.design
            .actuators
            .get(a.index)
            .ok_or_else(|| ReproductionError::NotDesigned(a.name.clone()))
    }

    /// The lower bank (Table 6, lower piezo).
    pub fn lower_bank(&self) -> Result<&BankTable, ReproductionError> {
        self.lower
            .bank
            .as_ref()
            .ok_or_else(|| ReproductionError::NoBank("lower".into()))
    }

    /// The upper bank (Table 6, upper piezo).
    pub fn upper_bank(&self) -> Result<&BankTable, ReproductionError> {
        self.upper
            .bank
            .as_ref()
            .ok_or_else(|| ReproductionError::NoBank("upper".into()))
    }

    /// `ωT` of harmonic `h` of the reference, rad/sample (`2π h / period`).
    pub fn omega_t(&self, h: u32) -> f64 {
        core::f64::consts::TAU * f64::from(h) / self.period as f64
    }
}
