//! Reproduction of the AFC-DISO paper (Yabui et al., IEEE Access 2024), Sections II–III: the
//! base (non-AFC) dual-stage loop at `T_s = 0.5 ms`; Sections IV–V in [`closed_loop`].
//!
//! The whole setup (sample rate, plants, controllers, notch specifications, strokes, AFC
//! banks, reference, duration, analysis band) is read from `scenarios/afc_diso.toml`
//! ([`setup::Setup`], through [`crate::paper_files::load`] and [`sim_harness::run::design`]); the
//! paper's *reported* values (Tables 3b/4b, margins, Tables 7–8) stay here as the "paper"
//! column. [`reproduce_from`] runs the reproduction on any [`setup::Setup`], e.g. the file with
//! an override.
//!
//! # What is computed
//! 1. The eight notches of Tables 3a/4a, discretized by matched-z with DC gain 1
//!    ([`diso_plant::notch::matched_notch`]), against the printed Tables 3b/4b.
//! 2. The base loop `L_tp = P_dlp·C_mlp·N_lp + P_dup·C_mup·N_up` (Section III), negative
//!    feedback, with
//!    - `P_dlp`, `P_dup`: eqs. (1)–(2), Tables 1–2, discretized by exact ZOH at `T_s`;
//!    - `C_mlp`: eq. (4) as printed;
//!    - `C_mup`: eq. (6) with the last denominator term read as `−0.33 z^-3` (see below);
//!    - `N_lp`, `N_up`: the **cascade** (product) of the four notches of each actuator.
//! 3. Its gain/phase margins and crossovers ([`diso_plant::analysis::margins`]), the peak of
//!    `|S| = |1/(1 + L_tp)|` over 100–500 Hz ([`diso_plant::analysis::sensitivity_peak`]), and
//!    the largest closed-loop pole magnitude from the eigenvalues of the closed-loop
//!    state-space realization ([`diso_plant::DiscreteSs`] interconnections).
//!
//! # Decisions where the paper is ambiguous or wrong (see `shared/papers/README.md`)
//! - **Notches are a cascade.** Eqs. (7)–(10) print a sum of the four sections; with the sum
//!   the loop is unstable. We use the product.
//! - **Eq. (6) denominator.** Printed `1 − 2.10 z^-1 + 1.45 z^-2 − 0.33 z^-2`; read literally
//!   (`1 − 2.10 z^-1 + 1.12 z^-2`) `C_mup` has poles at `1.05 ± 0.13j` (unstable, tested in
//!   `tests::eq6_as_printed_is_unstable`). We read the last term as `−0.33 z^-3`.
//! - **Minimal realization of `C_mlp`.** The printed eq. (4) factors as
//!   `(1 + z^-1)(1.86 − 1.14 z^-1)(1 − z^-1) / [(1 − z^-1)² (1 − 0.52 z^-1)]`: an exact
//!   pole/zero cancellation at `z = 1`. A non-minimal (canonical) realization keeps an
//!   uncontrollable closed-loop eigenvalue at exactly `z = 1` (and drifts). The closed-loop
//!   state space is therefore built from the second-order sections of [`afc_core::Iir`], which
//!   removes unit-circle pole/zero cancellations. The frequency response is the same either way.
//! - **Table 4b `N_up2` `a`** (= `n_upa2`, the scale factor `b0`) is printed 0.600 but computes to
//!   0.596 from Table 4a: flagged as a known paper typo, not adjusted.
//! - **Margins.** The paper gives GM 17.39 dB and PM 79.87°; an independent computation gives
//!   GM ≈ 16 dB. The phase margin depends strongly on the rounding of the printed `C_mup`
//!   coefficients (two decimals on a pole pair near `z = 1`). We report what we compute and do
//!   not tune anything.

pub mod closed_loop;
pub mod output;
pub mod setup;

use crate::{ReproductionError, ReproductionOutput};
use afc_core::{Biquad, Complex, FrequencyResponse};
use diso_plant::analysis::{margins, sensitivity_peak, Crossing};
use diso_plant::presets::afc_diso as preset;
use diso_plant::{DiscreteSs, DiscreteTf, PlantError};
use report::table::{num, opt_num, Table};
use serde::Serialize;
use setup::Setup;
use sim_harness::export::SectionCoefficients;
use sim_harness::run::{ActuatorDesign, DiscretePlant, SimBank};
use std::collections::BTreeMap;

/// Sample time `T_s`, s (Section III): the file's `1/sample_rate_hz`, as a constant (through
/// the generated `diso_plant::presets::afc_diso::TS`; the reproduction uses [`Setup::ts`]).
pub const TS: f64 = preset::TS;
/// Sample rate `1/T_s`, Hz (constant copy of the file's `sample_rate_hz`, see [`TS`]).
pub const FS_HZ: f64 = 1.0 / preset::TS;

/// Values printed in the paper for the base loop (Section III). `None` where not printed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperLoopValues {
    /// "gain margin … 17.39 dB"
    pub gain_margin_db: Option<f64>,
    /// not printed
    pub gain_crossover_hz: Option<f64>,
    /// "phase margin … 79.87 deg"
    pub phase_margin_deg: Option<f64>,
    /// not printed
    pub phase_crossover_hz: Option<f64>,
    /// "the maximum gain of S_tp is less than 3 dB" (100–500 Hz): an upper bound, not a value
    pub max_sensitivity_db_100_500hz: Option<f64>,
    /// not printed (the loop is stated to be stable: any value < 1)
    pub closed_loop_max_pole_magnitude: Option<f64>,
}

/// The paper's Section III values.
pub const PAPER: PaperLoopValues = PaperLoopValues {
    gain_margin_db: Some(17.39),
    gain_crossover_hz: None,
    phase_margin_deg: Some(79.87),
    phase_crossover_hz: None,
    max_sensitivity_db_100_500hz: Some(3.0),
    closed_loop_max_pole_magnitude: None,
};

/// One notch of Tables 3/4: design parameters (Table 3a/4a, from the file) and printed
/// coefficients (3b/4b, the paper's results).
#[derive(Clone, Debug, PartialEq)]
pub struct NotchSpec {
    /// `N_lp1` … `N_up4`
    pub name: String,
    /// centre frequency `ω/2π`, Hz (numerator and denominator share it)
    pub f0_hz: f64,
    /// numerator damping `ζ_n`
    pub zeta_num: f64,
    /// denominator damping `ζ_d`
    pub zeta_den: f64,
    /// printed `[n_a, n_b, n_c]`
    pub paper_b: [f64; 3],
    /// printed `[1, n_d, n_e]`
    pub paper_a: [f64; 3],
    /// a known misprint in the table, if any
    pub known_typo: Option<&'static str>,
}

/// The known misprint of Tables 3b/4b: `(notch, note)`.
pub const KNOWN_TYPOS: [(&str, &str); 1] = [(
    "N_up2",
    "Table 4b prints n_upa2 = 0.600; Table 4a gives 0.596 (paper typo)",
)];

/// Tables 3 (lower piezo) and 4 (upper piezo): the file's notch specifications (3a/4a) beside
/// the printed coefficients (3b/4b, [`preset::LOWER_NOTCHES_TABLE3B`],
/// [`preset::UPPER_NOTCHES_TABLE4B`]), in table order.
pub fn notch_specs(setup: &Setup) -> Result<Vec<NotchSpec>, ReproductionError> {
    let mut out = Vec::new();
    for (a, prefix, printed) in [
        (&setup.lower, "N_lp", &preset::LOWER_NOTCHES_TABLE3B),
        (&setup.upper, "N_up", &preset::UPPER_NOTCHES_TABLE4B),
    ] {
        if a.notch_specs.len() != printed.len() {
            return Err(ReproductionError::NotchCount {
                name: a.name.clone(),
                in_file: a.notch_specs.len(),
                printed: printed.len(),
            });
        }
        for (i, (&(f0_hz, zeta_num, zeta_den), p)) in a.notch_specs.iter().zip(printed).enumerate()
        {
            let name = format!("{prefix}{}", i + 1);
            let [na, nb, nc, nd, ne] = *p;
            out.push(NotchSpec {
                known_typo: KNOWN_TYPOS
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, t)| *t),
                name,
                f0_hz,
                zeta_num,
                zeta_den,
                paper_b: [na, nb, nc],
                paper_a: [1.0, nd, ne],
            });
        }
    }
    Ok(out)
}

/// Our notch against the paper's, one row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NotchComparison {
    /// `N_lp1` … `N_up4`
    pub name: String,
    /// computed (matched-z, DC gain 1)
    pub ours: SectionCoefficients,
    /// printed in Table 3b/4b
    pub paper: SectionCoefficients,
    /// `max_i |ours_i − paper_i|` over the five free coefficients
    pub max_abs_diff: f64,
    /// `max_i |ours_i − paper_i| / unit_i`, `unit_i` one unit of the last printed digit of
    /// the paper's value ([`printed_unit`]); ≤ 1 means "agrees to the printed precision"
    pub max_diff_printed_units: f64,
    /// the known misprint, if any (then `max_abs_diff` is expected to exceed the rounding)
    pub known_paper_typo: Option<String>,
}

/// A crossing as reported in JSON.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CrossingReport {
    /// Hz
    pub freq_hz: f64,
    /// dB (phase crossover) or degrees (gain crossover)
    pub margin: f64,
}

impl From<&Crossing> for CrossingReport {
    fn from(c: &Crossing) -> Self {
        Self {
            freq_hz: c.freq_hz,
            margin: c.margin,
        }
    }
}

/// The afc-diso reproduction. The first six fields are the JSON contract (computed values).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AfcDisoReport {
    /// worst gain margin of `L_tp`, dB
    pub gain_margin_db: f64,
    /// gain crossover (|L_tp| = 1) where the phase margin is measured, Hz
    pub gain_crossover_hz: Option<f64>,
    /// worst phase margin of `L_tp`, degrees
    pub phase_margin_deg: f64,
    /// phase crossover (∠L_tp = −180°) where the gain margin is measured, Hz
    pub phase_crossover_hz: Option<f64>,
    /// `max |S|` over 100–500 Hz, dB
    pub max_sensitivity_db_100_500hz: f64,
    /// largest `|z|` of the closed-loop eigenvalues (stable iff < 1)
    pub closed_loop_max_pole_magnitude: f64,
    /// frequency of the `|S|` peak, Hz
    pub max_sensitivity_at_hz: f64,
    /// number of states of the closed-loop realization
    pub closed_loop_order: usize,
    /// every gain crossover with its phase margin
    pub gain_crossovers: Vec<CrossingReport>,
    /// every phase crossover with its gain margin
    pub phase_crossovers: Vec<CrossingReport>,
    /// the eight notches, ours vs Tables 3b/4b
    pub notches: Vec<NotchComparison>,
    /// the paper's values, keyed like the computed ones
    pub paper: PaperLoopValues,
    /// the decisions taken where the paper is ambiguous
    pub decisions: Vec<&'static str>,
    /// GM of `L_tpa = (1 + ΣF_ai) L_tp` (previous AFC, Table 5), dB; paper 15.92
    pub gain_margin_previous_afc_db: f64,
    /// rms of eq. (15) θ (continuous plant, no ZOH delay) − Table 5, deg
    pub theta_table5_rms_error_deg: f64,
    /// rms of eqs. (20)/(21) θ as printed (continuous plant) − Table 6, deg
    pub theta_table6_rms_error_deg: f64,
    /// largest error harmonic 10–210 Hz over the last 1 s, µm, per scheme
    pub max_residual_harmonic_um: BTreeMap<&'static str, f64>,
    /// σ of y_lp, y_up, y_tp over the last 5 s, µm, per AFC scheme
    pub sigma_um: BTreeMap<&'static str, closed_loop::Sigma>,
    /// time after which every harmonic stays below 0.3 µm, s (`null`: not within 60 s)
    pub convergence_time_s: BTreeMap<&'static str, Option<f64>>,
    /// first added-mass ratio μ ∈ [0, 1.5] with an unstable closed loop (`null`: stable)
    pub instability_mass_ratio: BTreeMap<&'static str, Option<f64>>,
    /// Sections IV–V details (per scheme, θ designs, sine sweep)
    pub closed_loop: ClosedLoopDetails,
    /// the paper's Section IV–V values
    pub paper_closed_loop: PaperClosedLoop,
}

/// Details of Sections IV–V in the JSON (`closed_loop`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosedLoopDetails {
    /// per-scheme results
    pub schemes: Vec<closed_loop::SchemeResult>,
    /// harmonic frequencies of `harmonics_um`, Hz
    pub harmonics_hz: Vec<f64>,
    /// eq. (15) θ, continuous plant, deg (Table 5 order)
    pub theta_eq15_deg: Vec<f64>,
    /// eq. (15) θ with the ZOH plant, deg
    pub theta_eq15_zoh_deg: Vec<f64>,
    /// rms vs Table 5 with the ZOH plant, deg
    pub theta_table5_rms_error_zoh_deg: f64,
    /// eqs. (20)/(21) θ, deg (Table 6 order: lower then upper)
    pub theta_eq20_21_deg: Vec<f64>,
    /// θ of the redesign (∠ of the before-notch path, ZOH), deg
    pub theta_redesign_deg: Vec<f64>,
    /// rms of the redesign θ − Table 6, deg
    pub theta_redesign_vs_table6_rms_deg: f64,
    /// Table 6 injected at the controller inputs: harmonics with unstable eigenvalues, Hz
    pub controller_input_injection_unstable_hz: Vec<f64>,
    /// that loop's largest pole magnitude
    pub controller_input_injection_max_pole: f64,
    /// stepped-sine |S| (no AFC): `[f_hz, estimate_db, analytic_db]`
    pub sensitivity_sweep: Vec<[f64; 3]>,
    /// max |estimate − analytic| over 20–500 Hz, dB
    pub sensitivity_sweep_max_error_db: f64,
}

/// Table 8 row: `(grams, w/o AFC, previous, proposed)`, dB, `None` = unstable.
pub type Table8Row = (f64, Option<f64>, Option<f64>, Option<f64>);

/// The paper's Section IV–V values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperClosedLoop {
    /// 15.92 dB
    pub gain_margin_previous_afc_db: f64,
    /// 74.29 deg
    pub phase_margin_previous_afc_deg: f64,
    /// Table 7
    pub sigma_um: BTreeMap<&'static str, closed_loop::Sigma>,
    /// "about 30 s"
    pub convergence_time_s: f64,
    /// Table 8: `[grams, w/o AFC, previous, proposed]` dB (`null` = unstable)
    pub max_sensitivity_db_table8: Vec<Table8Row>,
    /// the criterion, µm
    pub criterion_um: f64,
}

/// Table 7 and 8 and the Section IV/V values.
pub fn paper_closed_loop() -> PaperClosedLoop {
    let mut sigma = BTreeMap::new();
    sigma.insert(
        "previous",
        closed_loop::Sigma {
            lp: 9.09,
            up: 5.47,
            tp: 4.91,
        },
    );
    sigma.insert(
        "proposed",
        closed_loop::Sigma {
            lp: 7.80,
            up: 2.98,
            tp: 4.93,
        },
    );
    PaperClosedLoop {
        gain_margin_previous_afc_db: 15.92,
        phase_margin_previous_afc_deg: 74.29,
        sigma_um: sigma,
        convergence_time_s: 30.0,
        max_sensitivity_db_table8: vec![
            (0.0, Some(5.40), Some(5.45), Some(5.42)),
            (200.0, Some(5.68), Some(5.58), Some(5.54)),
            (350.0, Some(9.01), Some(13.06), Some(9.36)),
            (400.0, Some(15.02), None, Some(21.55)),
        ],
        criterion_um: closed_loop::CRITERION_UM,
    }
}

/// The decisions, as printed in the report (see the module docs).
pub const DECISIONS: [&str; 5] = [
    "notches N_lp, N_up are the cascade (product) of the four sections; the printed sum makes the loop unstable",
    "C_mup eq. (6): last denominator term read as -0.33 z^-3; as printed (-0.33 z^-2) C_mup has poles 1.05 +- 0.13j",
    "C_mlp eq. (4) has an exact (1 - z^-1) pole/zero cancellation: the closed loop is realized from afc_core::Iir sections (cancellation removed)",
    "plants P_dlp, P_dup: exact ZOH of eqs. (1)-(2) at Ts = 0.5 ms; negative feedback on L_tp = L_lp + L_up",
    "Table 4b N_up2 b0 (n_upa2) printed 0.600, computes 0.596: paper typo, reported, not adjusted",
];

/// One unit of the last printed digit of a Table 3b/4b coefficient: the tables print three
/// significant digits, i.e. three decimals below 1 in magnitude (`0.878`, `-0.099`) and two
/// from 1 up (`-1.64`). The leading `1` of the denominator is exact (unit 0.001 is used).
///
/// ```
/// use papers::afc_diso::printed_unit;
/// assert_eq!((printed_unit(0.878), printed_unit(-1.64)), (0.001, 0.01));
/// ```
pub fn printed_unit(paper_value: f64) -> f64 {
    if paper_value.abs() < 1.0 {
        0.001
    } else {
        0.01
    }
}

/// The eight notches of `setup` ([`sim_harness::run::design`]: matched-z, DC gain 1) against Tables
/// 3b/4b.
pub fn notch_comparisons_of(setup: &Setup) -> Result<Vec<NotchComparison>, ReproductionError> {
    let specs = notch_specs(setup)?;
    let designed: Vec<Biquad<f64>> = [&setup.lower, &setup.upper]
        .into_iter()
        .map(|a| {
            setup
                .actuator_design(a)
                .map(|d| d.notches.sections().to_vec())
        })
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    Ok(specs
        .iter()
        .zip(&designed)
        .map(|(n, bq)| {
            let ours = SectionCoefficients {
                b: bq.b(),
                a: bq.a(),
            };
            let pairs = || {
                ours.b
                    .iter()
                    .zip(&n.paper_b)
                    .chain(ours.a.iter().zip(&n.paper_a))
            };
            let max_abs_diff = pairs().map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            let max_diff_printed_units = pairs()
                .map(|(x, y)| (x - y).abs() / printed_unit(*y))
                .fold(0.0, f64::max);
            NotchComparison {
                name: n.name.clone(),
                ours,
                paper: SectionCoefficients {
                    b: n.paper_b,
                    a: n.paper_a,
                },
                max_abs_diff,
                max_diff_printed_units,
                known_paper_typo: n.known_typo.map(str::to_string),
            }
        })
        .collect())
}

/// [`notch_comparisons_of`] the file as written.
pub fn notch_comparisons() -> Result<Vec<NotchComparison>, ReproductionError> {
    notch_comparisons_of(Setup::paper()?)
}

/// One actuator's branch `P_d · C_m · N` of the base loop, as the parts that define it.
#[derive(Clone, Debug)]
pub struct Branch {
    /// ZOH-discretized plant (block-diagonal, one 2×2 block per mode)
    pub plant: DiscreteSs,
    /// the same plant mode by mode (`Σ` of these is `plant`); used for the frequency
    /// response, which is much cheaper to evaluate than the state-space resolvent
    pub plant_modes: Vec<DiscreteTf>,
    /// main controller exactly as given (ascending `z^-1`); used for the frequency response
    pub controller: DiscreteTf,
    /// the controller's minimal realization from its `afc_core::Iir` sections
    /// ([`diso_plant::miso::cascade_ss`])
    pub controller_ss: DiscreteSs,
    /// the notch sections (cascade)
    pub notches: Vec<Biquad<f64>>,
}

impl FrequencyResponse<f64> for Branch {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        let p: Complex<f64> = self
            .plant_modes
            .iter()
            .map(|m| m.freq_response(omega_t))
            .sum();
        self.notches
            .iter()
            .fold(p * self.controller.freq_response(omega_t), |acc, n| {
                acc * n.freq_response(omega_t)
            })
    }
}

impl Branch {
    /// The branch of one designed actuator ([`sim_harness::run::design`]: its controller as given
    /// for the response, the run-time sections of the same controller for the state space).
    pub fn from_design(d: &ActuatorDesign) -> Result<Self, ReproductionError> {
        let DiscretePlant::Modal { modes, .. } = &d.plant else {
            return Err(ReproductionError::NotModal(d.name.clone()));
        };
        let ts = d.plant_ss.ts();
        Ok(Self {
            plant: d.plant_ss.clone(),
            plant_modes: modes.clone(),
            controller: d.controller_tf.clone(),
            controller_ss: diso_plant::miso::cascade_ss(&d.controller, ts)?,
            notches: d.notches.sections().to_vec(),
        })
    }

    /// The branch as one state space `P_d · C_m · N` (controller from the minimal realization).
    pub fn to_state_space(&self) -> Result<DiscreteSs, PlantError> {
        let ts = self.plant.ts();
        let mut k = self.controller_ss.clone();
        for n in &self.notches {
            k = k.series(&DiscreteSs::from_biquad(n, ts)?)?;
        }
        k.series(&self.plant)
    }
}

/// The base loop `L_tp = L_lp + L_up` of Section III.
#[derive(Clone, Debug)]
pub struct BaseLoop {
    /// `L_lp = P_dlp · C_mlp · N_lp`
    pub lower: Branch,
    /// `L_up = P_dup · C_mup · N_up`
    pub upper: Branch,
}

impl FrequencyResponse<f64> for BaseLoop {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        self.lower.freq_response(omega_t) + self.upper.freq_response(omega_t)
    }
}

impl BaseLoop {
    /// The loop of the file as written, with our readings of the paper (module docs).
    pub fn new() -> Result<Self, ReproductionError> {
        Self::from_setup(Setup::paper()?)
    }

    /// The loop of `setup` (its [`sim_harness::run::design`]).
    pub fn from_setup(setup: &Setup) -> Result<Self, ReproductionError> {
        let branch = |a: &setup::ActuatorSetup| Branch::from_design(setup.actuator_design(a)?);
        Ok(Self {
            lower: branch(&setup.lower)?,
            upper: branch(&setup.upper)?,
        })
    }

    /// `L_tp` as one state space (the two branches in parallel).
    pub fn to_state_space(&self) -> Result<DiscreteSs, PlantError> {
        self.lower
            .to_state_space()?
            .parallel(&self.upper.to_state_space()?)
    }

    /// The closed loop `L_tp/(1 + L_tp)` (unity negative feedback) as a state space.
    pub fn closed_loop(&self) -> Result<DiscreteSs, PlantError> {
        self.to_state_space()?.unity_feedback()
    }
}

/// Runs the whole reproduction (Sections II–V) on the file as written.
pub fn reproduce() -> Result<AfcDisoReport, ReproductionError> {
    Ok(reproduce_with_traces()?.0)
}

/// Runs the whole reproduction (Sections II–V) on `setup` (e.g. the file with an override).
pub fn reproduce_from(setup: &Setup) -> Result<AfcDisoReport, ReproductionError> {
    Ok(reproduce_with_traces_from(setup)?.0)
}

/// The whole reproduction and the closed-loop results (traces for `--out`), file as written.
pub fn reproduce_with_traces(
) -> Result<(AfcDisoReport, closed_loop::ClosedLoopResults), ReproductionError> {
    reproduce_with_traces_from(Setup::paper()?)
}

/// θ of a bank in degrees: as the file gives them (Table 5/6), or as designed if `"auto"`.
fn bank_theta_deg(table: &setup::BankTable, designed: &SimBank) -> Vec<f64> {
    table.theta_deg.clone().unwrap_or_else(|| {
        designed
            .channels_learning()
            .iter()
            .map(|l| diso_plant::afc::lambda_theta(l).1.to_degrees())
            .collect()
    })
}

/// [`reproduce_with_traces`] on `setup`.
pub fn reproduce_with_traces_from(
    setup: &Setup,
) -> Result<(AfcDisoReport, closed_loop::ClosedLoopResults), ReproductionError> {
    let mut r = reproduce_base_from(setup)?;
    let c = setup.reproduce_closed_loop()?;
    let t5 = bank_theta_deg(&setup.shared_bank, &setup.design.shared_afc);
    let t6: Vec<f64> = [&setup.lower, &setup.upper]
        .into_iter()
        .map(|a| -> Result<Vec<f64>, ReproductionError> {
            let table = a
                .bank
                .as_ref()
                .ok_or_else(|| ReproductionError::NoBank(a.name.clone()))?;
            Ok(bank_theta_deg(table, &setup.actuator_design(a)?.afc))
        })
        .collect::<Result<Vec<_>, _>>()?
        .concat();
    r.gain_margin_previous_afc_db = c.gain_margin_previous_afc_db;
    r.theta_table5_rms_error_deg = closed_loop::rms_deg(&c.theta_eq15_deg, &t5);
    r.theta_table6_rms_error_deg = closed_loop::rms_deg(&c.theta_eq20_21_deg, &t6);
    for s in &c.schemes {
        r.max_residual_harmonic_um
            .insert(s.name, s.max_residual_harmonic_um);
        r.instability_mass_ratio
            .insert(s.name, s.instability_mass_ratio);
        if s.name != "none" {
            r.sigma_um.insert(s.name, s.sigma_um);
            r.convergence_time_s.insert(s.name, s.convergence_time_s);
        }
    }
    let band: Vec<&(f64, f64, f64)> = c
        .sweep
        .iter()
        .filter(|x| (20.0..=500.0).contains(&x.0))
        .collect();
    r.closed_loop = ClosedLoopDetails {
        schemes: c.schemes.clone(),
        harmonics_hz: setup.harmonics_hz.clone(),
        theta_eq15_deg: c.theta_eq15_deg.clone(),
        theta_eq15_zoh_deg: c.theta_eq15_zoh_deg.clone(),
        theta_table5_rms_error_zoh_deg: closed_loop::rms_deg(&c.theta_eq15_zoh_deg, &t5),
        theta_eq20_21_deg: c.theta_eq20_21_deg.clone(),
        theta_redesign_deg: c.theta_redesign_deg.clone(),
        theta_redesign_vs_table6_rms_deg: closed_loop::rms_deg(&c.theta_redesign_deg, &t6),
        controller_input_injection_unstable_hz: c.controller_input_unstable_hz.clone(),
        controller_input_injection_max_pole: c.controller_input_max_pole,
        sensitivity_sweep: c.sweep.iter().map(|x| [x.0, x.1, x.2]).collect(),
        sensitivity_sweep_max_error_db: band.iter().map(|x| (x.1 - x.2).abs()).fold(0.0, f64::max),
    };
    Ok((r, c))
}

/// Sections II–III only (notches, base loop) of the file as written; the closed-loop fields
/// are empty/NaN.
pub fn reproduce_base() -> Result<AfcDisoReport, ReproductionError> {
    reproduce_base_from(Setup::paper()?)
}

/// [`reproduce_base`] on `setup`: `max |S|` over the file's `[analysis] sensitivity_band_hz`
/// (100–500 Hz, the band of the paper's "< 3 dB").
pub fn reproduce_base_from(setup: &Setup) -> Result<AfcDisoReport, ReproductionError> {
    let notches = notch_comparisons_of(setup)?;
    let l = BaseLoop::from_setup(setup)?;
    let fs = setup.fs_hz;
    let [lo, hi] = setup
        .scenario
        .analysis
        .and_then(|a| a.sensitivity_band_hz)
        .ok_or(ReproductionError::AfcDisoMissing(
            "[analysis] sensitivity_band_hz",
        ))?;
    let m = margins(&l, fs);
    let (s_db, s_hz) = sensitivity_peak(&l, fs, lo, hi);
    let cl = l.closed_loop()?;
    Ok(AfcDisoReport {
        gain_margin_db: m.gain_margin_db,
        gain_crossover_hz: m.gain_crossover_hz,
        phase_margin_deg: m.phase_margin_deg,
        phase_crossover_hz: m.phase_crossover_hz,
        max_sensitivity_db_100_500hz: s_db,
        closed_loop_max_pole_magnitude: cl.max_pole_magnitude(),
        max_sensitivity_at_hz: s_hz,
        closed_loop_order: cl.order(),
        gain_crossovers: m.gain_crossovers.iter().map(Into::into).collect(),
        phase_crossovers: m.phase_crossovers.iter().map(Into::into).collect(),
        notches,
        paper: PAPER,
        decisions: DECISIONS.to_vec(),
        gain_margin_previous_afc_db: f64::NAN,
        theta_table5_rms_error_deg: f64::NAN,
        theta_table6_rms_error_deg: f64::NAN,
        max_residual_harmonic_um: BTreeMap::new(),
        sigma_um: BTreeMap::new(),
        convergence_time_s: BTreeMap::new(),
        instability_mass_ratio: BTreeMap::new(),
        closed_loop: ClosedLoopDetails {
            schemes: Vec::new(),
            harmonics_hz: Vec::new(),
            theta_eq15_deg: Vec::new(),
            theta_eq15_zoh_deg: Vec::new(),
            theta_table5_rms_error_zoh_deg: f64::NAN,
            theta_eq20_21_deg: Vec::new(),
            theta_redesign_deg: Vec::new(),
            theta_redesign_vs_table6_rms_deg: f64::NAN,
            controller_input_injection_unstable_hz: Vec::new(),
            controller_input_injection_max_pole: f64::NAN,
            sensitivity_sweep: Vec::new(),
            sensitivity_sweep_max_error_db: f64::NAN,
        },
        paper_closed_loop: paper_closed_loop(),
    })
}

/// `|value − paper|` when the paper prints a value.
fn diff(ours: f64, paper: Option<f64>) -> String {
    paper.map_or_else(|| "-".to_string(), |p| num(ours - p, 2))
}

/// The human-readable report.
pub fn render(r: &AfcDisoReport) -> String {
    let mut out = String::new();
    let mut t = Table::new(["notch", "coef", "paper", "ours", "ours-paper", "note"]).title(
        "AFC-DISO Tables 3b/4b: matched-z notches at Ts = 0.5 ms (DC gain 1), \
         H = (n_a + n_b z^-1 + n_c z^-2)/(1 + n_d z^-1 + n_e z^-2)",
    );
    for n in &r.notches {
        let coefs = [
            ("n_a", n.paper.b[0], n.ours.b[0]),
            ("n_b", n.paper.b[1], n.ours.b[1]),
            ("n_c", n.paper.b[2], n.ours.b[2]),
            ("n_d", n.paper.a[1], n.ours.a[1]),
            ("n_e", n.paper.a[2], n.ours.a[2]),
        ];
        for (i, (c, p, o)) in coefs.iter().enumerate() {
            let d = o - p;
            let off = d.abs() > printed_unit(*p);
            let note = if off && n.known_paper_typo.is_some() {
                "known paper typo"
            } else if off {
                "MISMATCH (beyond the printed digit)"
            } else {
                ""
            };
            let name = if i == 0 { n.name.as_str() } else { "" };
            t.row([
                name.to_string(),
                c.to_string(),
                num(*p, 3),
                num(*o, 4),
                num(d, 4),
                note.to_string(),
            ]);
        }
    }
    out.push_str(&t.align(5, report::table::Align::Left).render());
    out.push('\n');

    let p = &r.paper;
    let mut t = Table::new(["quantity", "paper", "ours", "ours-paper"]).title(
        "AFC-DISO Section III: base loop L_tp = P_dlp C_mlp N_lp + P_dup C_mup N_up \
         (negative feedback, Ts = 0.5 ms)",
    );
    t.row([
        "gain margin [dB]".to_string(),
        opt_num(p.gain_margin_db, 2),
        num(r.gain_margin_db, 2),
        diff(r.gain_margin_db, p.gain_margin_db),
    ]);
    t.row([
        "phase crossover [Hz]".to_string(),
        opt_num(p.phase_crossover_hz, 1),
        opt_num(r.phase_crossover_hz, 1),
        "-".to_string(),
    ]);
    t.row([
        "phase margin [deg]".to_string(),
        opt_num(p.phase_margin_deg, 2),
        num(r.phase_margin_deg, 2),
        diff(r.phase_margin_deg, p.phase_margin_deg),
    ]);
    t.row([
        "gain crossover [Hz]".to_string(),
        opt_num(p.gain_crossover_hz, 1),
        opt_num(r.gain_crossover_hz, 1),
        "-".to_string(),
    ]);
    t.row([
        "max |S| 100-500 Hz [dB]".to_string(),
        p.max_sensitivity_db_100_500hz
            .map_or_else(|| "-".to_string(), |v| format!("< {}", num(v, 1))),
        format!(
            "{} at {} Hz",
            num(r.max_sensitivity_db_100_500hz, 2),
            num(r.max_sensitivity_at_hz, 1)
        ),
        "-".to_string(),
    ]);
    t.row([
        "closed-loop max |pole|".to_string(),
        "< 1 (stable)".to_string(),
        format!(
            "{} ({} states)",
            num(r.closed_loop_max_pole_magnitude, 5),
            r.closed_loop_order
        ),
        "-".to_string(),
    ]);
    out.push_str(&t.render());
    let list = |cs: &[CrossingReport], unit: &str| {
        cs.iter()
            .map(|c| format!("{:.1} Hz ({:.2} {unit})", c.freq_hz, c.margin))
            .collect::<Vec<_>>()
            .join(", ")
    };
    out.push_str(&format!(
        "all phase crossovers: {}\nall gain crossovers: {}\n",
        list(&r.phase_crossovers, "dB"),
        list(&r.gain_crossovers, "deg")
    ));
    out.push_str("decisions:\n");
    for d in &r.decisions {
        out.push_str(&report::table::wrap(d, report::table::TEXT_WIDTH, "  - "));
    }
    out
}

/// The Sections IV–V table (paper beside ours); the title names `setup`'s rate, reference and
/// run length.
pub fn render_closed_loop(r: &AfcDisoReport, setup: &Setup) -> String {
    let c = &r.closed_loop;
    let p = &r.paper_closed_loop;
    let get = |name: &str| c.schemes.iter().find(|s| s.name == name);
    let run_s = setup.n_ticks as f64 * setup.ts;
    let mut t = Table::new(["quantity", "paper", "ours", "note"]).title(format!(
        "AFC-DISO Sections IV-V: closed loop at {} kHz, {} Hz square wave +-{} um, {} s \
         (proposed = Table 6 injected before the notch cascades)",
        setup.fs_hz / 1000.0,
        setup.reference_hz,
        setup.reference_amplitude_um,
        run_s
    ));
    let o = |x: Option<f64>, prec: usize| opt_num(x, prec);
    t.row([
        "GM with previous AFC, L_tpa [dB]".to_string(),
        num(p.gain_margin_previous_afc_db, 2),
        num(r.gain_margin_previous_afc_db, 2),
        String::new(),
    ]);
    t.row([
        "PM with previous AFC [deg]".to_string(),
        num(p.phase_margin_previous_afc_deg, 2),
        o(get("previous").map(|s| s.phase_margin_deg), 2),
        get("previous")
            .and_then(|s| {
                Some((
                    s.phase_margin_main_crossover_deg?,
                    s.main_gain_crossover_hz?,
                ))
            })
            .map_or(String::new(), |(pm, f)| {
                format!("worst of all crossings; at the main crossover ({f:.1} Hz): {pm:.2}")
            }),
    ]);
    t.row([
        "theta eq. (15) vs Table 5, rms [deg]".to_string(),
        "-".to_string(),
        num(r.theta_table5_rms_error_deg, 2),
        format!(
            "continuous plant (no ZOH delay); with ZOH {}",
            num(c.theta_table5_rms_error_zoh_deg, 2)
        ),
    ]);
    t.row([
        "theta eqs. (20)/(21) vs Table 6, rms [deg]".to_string(),
        "-".to_string(),
        num(r.theta_table6_rms_error_deg, 2),
        format!(
            "as printed (P/(1+L_own)); angle of the before-notch path P N/(1+L_tp): {}",
            num(c.theta_redesign_vs_table6_rms_deg, 2)
        ),
    ]);
    t.row([
        "Table 6 at controller inputs".to_string(),
        "-".to_string(),
        format!(
            "unstable at {:?} Hz (max |pole| {})",
            c.controller_input_injection_unstable_hz,
            num(c.controller_input_injection_max_pole, 6)
        ),
        "why we inject before the notches".to_string(),
    ]);
    for s in &c.schemes {
        t.row([
            format!("max residual harmonic, {} [um]", s.name),
            if s.name == "none" { "> 0.3" } else { "< 0.3" }.to_string(),
            num(s.max_residual_harmonic_um, 3),
            format!(
                "10 Hz: {}, 110 Hz: {}",
                num(s.harmonics_um[0], 3),
                num(s.harmonics_um[10], 3)
            ),
        ]);
    }
    for s in c.schemes.iter().filter(|s| s.name != "none") {
        let ps = p.sigma_um.get(s.name);
        for (which, ours, paper) in [
            ("lp", s.sigma_um.lp, ps.map(|x| x.lp)),
            ("up", s.sigma_um.up, ps.map(|x| x.up)),
            ("tp", s.sigma_um.tp, ps.map(|x| x.tp)),
        ] {
            t.row([
                format!("sigma y_{which}, {} [um]", s.name),
                o(paper, 2),
                num(ours, 3),
                String::new(),
            ]);
        }
    }
    if let Some(prev) = get("previous") {
        for s in c.schemes.iter().filter(|s| s.name.starts_with("proposed")) {
            let d = |a: f64, b: f64| format!("{:+.0}%", 100.0 * (a / b - 1.0));
            t.row([
                format!("sigma change lp/up/tp, {} vs previous", s.name),
                "-14% / -45% / 0%".to_string(),
                format!(
                    "{} / {} / {}",
                    d(s.sigma_um.lp, prev.sigma_um.lp),
                    d(s.sigma_um.up, prev.sigma_um.up),
                    d(s.sigma_um.tp, prev.sigma_um.tp)
                ),
                String::new(),
            ]);
        }
    }
    for s in c.schemes.iter().filter(|s| s.name != "none") {
        t.row([
            format!("convergence time, {} [s]", s.name),
            format!("about {}", num(p.convergence_time_s, 0)),
            s.convergence_time_s
                .map_or_else(|| format!("not within {run_s} s"), |v| num(v, 1)),
            "all harmonics < 0.3 um in every later 1-s window".to_string(),
        ]);
    }
    for s in &c.schemes {
        t.row([
            format!("instability mass ratio mu, {}", s.name),
            match s.name {
                "previous" => "350-400 g",
                "none" | "proposed" => "> 400 g",
                _ => "-",
            }
            .to_string(),
            s.instability_mass_ratio
                .map_or_else(|| "stable to 1.5".to_string(), |v| num(v, 3)),
            format!(
                "max |pole| at mu=0: {}",
                num(s.closed_loop_max_pole_magnitude, 6)
            ),
        ]);
    }
    for s in &c.schemes {
        let row: Vec<String> = s
            .max_sensitivity_db_vs_mu
            .iter()
            .map(|(mu, v)| format!("{mu}:{}", v.map_or("unst.".to_string(), |x| num(x, 2))))
            .collect();
        t.row([
            format!("max |S| [dB] vs mu, {}", s.name),
            match s.name {
                "none" => "5.40/5.68/9.01/15.02 (0/200/350/400 g)",
                "previous" => "5.45/5.58/13.06/unstable",
                "proposed" => "5.42/5.54/9.36/21.55",
                _ => "-",
            }
            .to_string(),
            row.join(" "),
            String::new(),
        ]);
    }
    t.row([
        "sine-sweep |S| vs analytic, 20-500 Hz [dB]".to_string(),
        "-".to_string(),
        format!("max |diff| {}", num(c.sensitivity_sweep_max_error_db, 4)),
        "stepped sines, AFC off".to_string(),
    ]);
    for s in &c.schemes {
        t.row([
            format!("peak |u_lp|, |u_up|, {} [V]", s.name),
            "-".to_string(),
            format!(
                "{} , {}",
                num(s.peak_command_v[0], 0),
                num(s.peak_command_v[1], 0)
            ),
            format!(
                "limits +-{} / +-{} V, clipped ticks {}",
                num(s.command_limit_v[0], 0),
                num(s.command_limit_v[1], 0),
                s.saturated_ticks
            ),
        ]);
    }
    t.align(3, report::table::Align::Left).render()
}

/// Registry entry point: the report as JSON and as text; with `out`, also the CSV traces and
/// SVG figures written there.
pub fn run(
    overrides: &[(String, toml::Value)],
    out: Option<&std::path::Path>,
) -> Result<ReproductionOutput, ReproductionError> {
    let loaded;
    let setup = if overrides.is_empty() {
        Setup::paper()?
    } else {
        loaded = Setup::load(overrides)?;
        &loaded
    };
    let (r, c) = reproduce_with_traces_from(setup)?;
    let json = serde_json::to_value(&r)?;
    let mut text = render(&r);
    text.push('\n');
    text.push_str(&render_closed_loop(&r, setup));
    if let Some(dir) = out {
        let files = output::write(dir, setup, &c)?;
        text.push_str(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    Ok(ReproductionOutput { json, text })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. (6) read literally has an unstable pole pair at 1.05 ± 0.13j.
    #[test]
    fn eq6_as_printed_is_unstable() {
        let c = DiscreteTf::new(
            preset::C_MUP_NUM.to_vec(),
            preset::C_MUP_DEN_AS_PRINTED.to_vec(),
            TS,
        )
        .unwrap();
        let poles = c.poles();
        let max = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        assert!(max > 1.05, "{poles:?}");
        assert!(poles
            .iter()
            .any(|p| (p.re - 1.05).abs() < 0.005 && (p.im.abs() - 0.13).abs() < 0.005));
        // our reading is stable
        let c =
            DiscreteTf::new(preset::C_MUP_NUM.to_vec(), preset::C_MUP_DEN.to_vec(), TS).unwrap();
        assert!(c.poles().iter().all(|p| p.norm() < 1.0));
    }
}
