//! AFC-DISO paper, Sections IV–V: the closed loop with AFC at 2 kHz (Tables 5–8, Figs. 6–14).
//!
//! Every setup number comes from `scenarios/afc_diso.toml` through a [`Setup`] (parsed by
//! [`crate::paper_files::load`], designed by [`sim_harness::run::design`]); the functions here are
//! methods of it, so an override of the file changes the reproduction.
//!
//! # The loop
//! - Plants: the exact ZOH discretizations of the file's modal plants (eqs. (1)–(2), Tables
//!   1–2) at its sample rate (`T_s = 0.5 ms`), simulated mode by mode
//!   ([`diso_plant::ModalZohPlant`]); the upper piezo optionally mass-loaded
//!   ([`diso_plant::ModalSum::mass_loaded`], ratio `μ`).
//! - Controller: the [`afc_core::MisoController`] of `nanoservo run` ([`sim_harness::run::SimController`]),
//!   per actuator `C_m → notch cascade → stroke limit`; `C_mlp` eq. (4), `C_mup` eq. (6) read with `−0.33 z^-3`, notches the
//!   **cascade** of Tables 3a/4a (module [`super`]), as the file gives them.
//! - Reference: the file's square wave (10 Hz, `r(k) = +5 µm` for `k mod 200 < 100`, else
//!   `−5 µm`, from `k = 0`; [`sim_harness::run::reference_samples`]); `e = r − (y_lp + y_up)`; the
//!   file's `duration_s` (60 s = 120 000 ticks), through [`sim_harness::sim::simulate`]; harmonics
//!   evaluated over the file's `evaluate_last_s` (1 s).
//! - Schemes: `none`; `previous` — the file's `[afc]` bank (Table 5: θ, λ = 2.5e-3) added to
//!   the error at the common controller input; `proposed` — its `[actuator.afc]` banks
//!   (Table 6: lower θ_al, λ = 3.3e-3; upper θ_au, λ = 2.4e-3), each injected **after its main
//!   controller, before its notch cascade** (papers README: Table 6 at the controller inputs is
//!   unstable at 30, 50 and 210 Hz, which [`Setup::instability_of_controller_input_injection`]
//!   checks and reports).
//! - Stroke limits: the file's strokes (coarse 120 µm, fine 20 µm) as command limits
//!   `±(S/2)/|P(0)|` (`command_limit_from_stroke`, as
//!   [`afc_core::miso::ActuatorChain::with_stroke`]); with `r = ±5 µm` they never bind here
//!   (the report prints the peak commands beside the limits).
//!
//! # Eigenvalue stability (μ sweep)
//! The closed loop as one [`DiscreteSs`]: plants (ZOH), `C_m` (minimal realizations,
//! [`diso_plant::miso::cascade_ss`]), notch sections and every AFC channel as its LTI
//! equivalent `F_ai` of eq. (14) (a biquad with poles on the unit circle at `e^{±jω_iT}`),
//! placed where the scheme injects it, under unity negative feedback. Stable iff every
//! eigenvalue has `|z| < 1`.

use super::setup::{BankTable, Setup};
use super::FS_HZ;
use crate::ReproductionError;
use afc_core::frequency::FnResponse;
use afc_core::miso::Injection;
use afc_core::{AfcBank, Complex, FrequencyResponse};
use diso_plant::afc::{lambda_theta, redesign, theta_eq15, theta_eq20};
use diso_plant::miso::{self as analysis, BankRef};
use diso_plant::presets::afc_diso as preset;
use diso_plant::{ContinuousResponse, DiscreteSs, ModalSum, ModalZohPlant};
use sim_harness::metrics;
use sim_harness::run::{ControllerLoop, Design, SimBank, SimController};
use sim_harness::sim::{self, Diagonal, ModalPlant, Trace};

// The constants below are compile-time copies of the file's values (through the constants
// generated from it into `diso_plant::presets::afc_diso`) for callers that need a constant
// (array lengths, other tests); the reproduction itself reads a [`Setup`], and a test checks
// that `Setup::paper()` has these values.

/// Samples per period of the reference (`sample_rate_hz / reference.frequency_hz` of the
/// file: the 10 Hz square wave at 2 kHz).
pub const PERIOD: usize = (FS_HZ / preset::REFERENCE_HZ + 0.5) as usize;
/// Simulated time, s (the file's `duration_s`; Section V: "about 30 s" to converge).
pub const DURATION_S: f64 = preset::DURATION_S;
/// Ticks simulated (`duration_s · fs`).
pub const N_TICKS: usize = (preset::DURATION_S * FS_HZ + 0.5) as usize;
/// Square-wave amplitude, µm (the file's `reference.amplitude`).
pub const R_AMPLITUDE_UM: f64 = preset::REFERENCE_AMPLITUDE_UM;
/// The compensation criterion of Section IV: every harmonic of `e` below 0.3 µm.
pub const CRITERION_UM: f64 = 0.3;
/// The σ window of Table 7: the last 5 s of each run.
pub const SIGMA_WINDOW_S: f64 = 5.0;

const fn max_harmonic(tables: [&[(u32, f64)]; 3]) -> usize {
    let mut m = 1;
    let mut t = 0;
    while t < tables.len() {
        let mut i = 0;
        while i < tables[t].len() {
            if tables[t][i].0 as usize > m {
                m = tables[t][i].0 as usize;
            }
            i += 1;
        }
        t += 1;
    }
    m
}
/// The highest AFC harmonic number of the banks (21: 210 Hz).
const MAX_HARMONIC: usize = max_harmonic([
    &preset::TABLE5,
    &preset::TABLE6_LOWER,
    &preset::TABLE6_UPPER,
]);
/// The harmonics evaluated: 10, 20, …, 210 Hz (multiples of the reference up to the highest
/// AFC harmonic; the AFCs cover the odd ones).
pub const HARMONICS_HZ: [f64; MAX_HARMONIC] = {
    let mut h = [0.0; MAX_HARMONIC];
    let mut i = 0;
    while i < MAX_HARMONIC {
        h[i] = preset::REFERENCE_HZ * (i + 1) as f64;
        i += 1;
    }
    h
};

/// The controller every scheme runs: the `afc_core::MisoController` of `nanoservo run`
/// ([`SimController`]) in `f64`, built from the file's design.
pub type Ctl = SimController<f64>;

/// A control scheme of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// No AFC (Section III).
    None,
    /// Previous scheme, Table 5.
    Previous,
    /// Proposed scheme, Table 6, injected before the notch cascades.
    Proposed,
    /// Proposed scheme, Table 6, injected at each actuator's controller input (reported only).
    ProposedControllerInput,
    /// Proposed scheme before the notches with our redesign ([`Setup::redesigned_banks`]).
    ProposedRedesigned,
}

impl Scheme {
    /// Name in JSON, CSV file names and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Previous => "previous",
            Self::Proposed => "proposed",
            Self::ProposedControllerInput => "proposed_controller_input",
            Self::ProposedRedesigned => "proposed_redesigned",
        }
    }

    /// The file's `afc_scheme` that makes `nanoservo run` run this scheme (`None` for the
    /// variants `run` does not describe: controller-input injection, the redesign).
    pub fn afc_scheme(self) -> Option<&'static str> {
        match self {
            Self::None => Some("none"),
            Self::Previous => Some("shared"),
            Self::Proposed => Some("per_actuator"),
            Self::ProposedControllerInput | Self::ProposedRedesigned => None,
        }
    }
}

/// The three banks of the file: shared (Table 5), lower and upper (Table 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperBanks {
    /// `[afc]`, Table 5
    pub shared: SimBank,
    /// lower `[actuator.afc]`, Table 6
    pub lower: SimBank,
    /// upper `[actuator.afc]`, Table 6
    pub upper: SimBank,
}

/// Plant frequency responses used for analysis: ZOH (the simulated plant) and the continuous
/// model evaluated at `s = jω` (no hold delay; the model Table 5 matches best, papers README).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantModel {
    /// Exact ZOH discretization (what is simulated).
    Zoh,
    /// `P(jω)`, `ω = ωT/T`: no half-sample hold delay.
    Continuous,
}

/// `P_lp`, `P_up(μ)` as frequency responses (rad/sample in), boxed for uniform handling.
pub type Resp = Box<dyn Fn(f64) -> Complex<f64>>;

/// μ range of the robustness sweep.
pub const MU_MAX: f64 = 1.5;

/// The μ values of the Table 8 analogue (`max |S|` vs added mass).
pub const MU_TABLE8: [f64; 4] = [0.0, 0.1, 0.2, 0.3];

impl Setup {
    /// The file's banks: `[afc]` (Table 5, shared) and the `[actuator.afc]` banks (Table 6,
    /// lower, upper), as designed by [`sim_harness::run::design`].
    pub fn paper_banks(&self) -> Result<PaperBanks, ReproductionError> {
        let own = |a: &super::setup::ActuatorSetup| -> Result<SimBank, ReproductionError> {
            Ok(self.actuator_design(a)?.afc)
        };
        Ok(PaperBanks {
            shared: self.design.shared_afc,
            lower: own(&self.lower)?,
            upper: own(&self.upper)?,
        })
    }

    /// The controller of `scheme` with the file's banks (or, for
    /// [`Scheme::ProposedRedesigned`], [`Setup::redesigned_banks`]).
    pub fn controller(&self, scheme: Scheme) -> Result<Box<Ctl>, ReproductionError> {
        if scheme == Scheme::ProposedRedesigned {
            return self.controller_with(scheme, &self.redesigned_banks()?);
        }
        self.controller_with(scheme, &self.paper_banks()?)
    }

    /// The controller of `scheme` with the given banks: per actuator `C_m` (the file's
    /// polynomials, realized by `diso_plant::iir`), the notch cascade and the command limit
    /// of [`sim_harness::run::design`] (`±(stroke/2)/|P(0)|`); the banks at the scheme's injection
    /// points.
    pub fn controller_with(
        &self,
        scheme: Scheme,
        banks: &PaperBanks,
    ) -> Result<Box<Ctl>, ReproductionError> {
        let (lp, up) = (
            self.actuator_design(&self.lower)?,
            self.actuator_design(&self.upper)?,
        );
        let own = |at: Injection| {
            [
                lp.chain(Some((&banks.lower, at))),
                up.chain(Some((&banks.upper, at))),
            ]
        };
        let (chains, shared) = match scheme {
            Scheme::None => ([lp.chain(None), up.chain(None)], AfcBank::empty()),
            Scheme::Previous => ([lp.chain(None), up.chain(None)], banks.shared),
            Scheme::Proposed | Scheme::ProposedRedesigned => {
                (own(Injection::BeforeNotch), AfcBank::empty())
            }
            Scheme::ProposedControllerInput => (own(Injection::ControllerInput), AfcBank::empty()),
        };
        Ok(Design::controller_of(&chains, &shared)?)
    }

    /// Our redesign of the proposed banks for injection before the notches (Table 6 is stable
    /// there but its channels see a path `G = P_x N_x/(1 + L_tp)` of gain 0.001–0.03 µm/V, so
    /// with Table 6's λ their time constants are 100–500 s): same channels (harmonics) as
    /// Table 6, `θ_i = ∠G(e^{jω_iT})` for the simulated (ZOH) plant
    /// ([`diso_plant::miso::optimal_thetas`]), and `λ_i = λ_Table6 / |G(e^{jω_iT})|`, so each
    /// channel's learning rate `λ_i|G_i|/2` equals Table 6's `λ/2` with a unit-gain path (as a
    /// previous-scheme channel at low frequency, where `|T| ≈ 1`).
    pub fn redesigned_banks(&self) -> Result<PaperBanks, ReproductionError> {
        let paper = self.paper_banks()?;
        let ctl = self.controller_with(Scheme::Proposed, &paper)?;
        let (pl, pu) = self.plant_responses(PlantModel::Zoh, 0.0)?;
        let plants = [FnResponse(&pl), FnResponse(&pu)];
        let re = |i: usize,
                  table: &BankTable,
                  bank: &SimBank|
         -> Result<SimBank, ReproductionError> {
            let thetas = analysis::optimal_thetas(&ctl, &plants, BankRef::Actuator(i));
            let lt: Vec<(f64, f64)> = table
                .harmonics
                .iter()
                .zip(&table.lambda)
                .zip(&thetas)
                .map(|((&h, &lambda), &t)| {
                    let g =
                        analysis::afc_path(&ctl, &plants, BankRef::Actuator(i), self.omega_t(h));
                    (lambda / g.norm(), t)
                })
                .collect();
            Ok(redesign(bank, &lt)?)
        };
        Ok(PaperBanks {
            shared: paper.shared,
            lower: re(0, self.lower_bank()?, &paper.lower)?,
            upper: re(1, self.upper_bank()?, &paper.upper)?,
        })
    }

    /// The two plants (upper mass-loaded by `mu`) as the simulated DISO stage (exact modal
    /// ZOH at the file's sample rate).
    pub fn plant(&self, mu: f64) -> Result<Diagonal<ModalPlant>, ReproductionError> {
        let lp = ModalZohPlant::new(&self.lower.model, self.ts)?;
        let up = ModalZohPlant::new(&self.upper_loaded(mu)?, self.ts)?;
        Ok(Diagonal(vec![ModalPlant::new(lp), ModalPlant::new(up)]))
    }

    /// One closed-loop run: trace (`r[0]`, `e[0]`, `y = [y_lp, y_up]`, `u = [u_lp, u_up]`) and
    /// the number of ticks with a clipped command.
    pub fn run_with(
        &self,
        ctl: Box<Ctl>,
        mu: f64,
        n_ticks: usize,
        reference: impl FnMut(usize, &mut [f64]),
    ) -> Result<(Trace, usize), ReproductionError> {
        let mut p = self.plant(mu)?;
        let mut c = ControllerLoop::new(ctl, Vec::new(), None, self.fs_hz);
        let tr = sim::simulate(
            &mut p,
            1,
            |r, y, e, u| c.process(r, y, e, u),
            1,
            reference,
            n_ticks,
            self.ts,
        );
        Ok((tr, c.clipped_ticks))
    }

    /// The file's run of `ctl`: its reference ([`Setup::reference`]) for `duration_s`,
    /// nominal plant.
    pub fn run_reference(&self, ctl: Box<Ctl>) -> Result<(Trace, usize), ReproductionError> {
        let r = &self.reference;
        self.run_with(ctl, 0.0, self.n_ticks, |k, v| {
            v[0] = r.get(k).copied().unwrap_or(0.0);
        })
    }

    /// The upper piezo's modal sum loaded by `mu` ([`ModalSum::mass_loaded`]).
    pub fn upper_loaded(&self, mu: f64) -> Result<ModalSum, ReproductionError> {
        Ok(self.upper.model.mass_loaded(mu)?)
    }

    /// Frequency responses of the two plants for `model`, upper mass-loaded by `mu`.
    pub fn plant_responses(
        &self,
        model: PlantModel,
        mu: f64,
    ) -> Result<(Resp, Resp), ReproductionError> {
        let lp = self.lower.model.clone();
        let up = self.upper_loaded(mu)?;
        let ts = self.ts;
        Ok(match model {
            PlantModel::Zoh => {
                let a = ModalZohPlant::<f64>::new(&lp, ts)?;
                let b = ModalZohPlant::<f64>::new(&up, ts)?;
                (
                    Box::new(move |w| a.freq_response(w)),
                    Box::new(move |w| b.freq_response(w)),
                )
            }
            PlantModel::Continuous => (
                Box::new(move |w| lp.response_jw(w / ts)),
                Box::new(move |w| up.response_jw(w / ts)),
            ),
        })
    }

    /// The LTI-equivalent open loop `L(e^{jωT})` of `ctl` (its banks as eq. (14)) with the
    /// plant `model`, upper mass-loaded by `mu` ([`diso_plant::miso::open_loop`]).
    pub fn open_loop<'a>(
        &self,
        ctl: &'a Ctl,
        model: PlantModel,
        mu: f64,
    ) -> Result<impl FrequencyResponse<f64> + 'a, ReproductionError> {
        let (pl, pu) = self.plant_responses(model, mu)?;
        Ok(FnResponse(move |w: f64| {
            analysis::open_loop(ctl, &[FnResponse(&pl), FnResponse(&pu)], true, w)
        }))
    }

    /// The open loop `e → y_tp` of `ctl` as one state space, AFC channels as their eq. (14)
    /// biquads, upper piezo mass-loaded by `mu` (ZOH plants, [`diso_plant::miso::open_loop_ss`]).
    /// Unity negative feedback of it is the closed loop.
    pub fn open_loop_ss(&self, ctl: &Ctl, mu: f64) -> Result<DiscreteSs, ReproductionError> {
        let p_lp = self.lower.model.c2d_zoh(self.ts)?;
        let p_up = self.upper_loaded(mu)?.c2d_zoh(self.ts)?;
        Ok(analysis::open_loop_ss(ctl, &[p_lp, p_up], true)?)
    }

    /// Largest closed-loop eigenvalue magnitude of `ctl` with the upper piezo loaded by `mu`.
    pub fn closed_loop_max_pole(&self, ctl: &Ctl, mu: f64) -> Result<f64, ReproductionError> {
        Ok(self
            .open_loop_ss(ctl, mu)?
            .unity_feedback()?
            .max_pole_magnitude())
    }

    /// The harmonics of the reference (Hz) near which `ctl`'s closed loop (nominal plant) has
    /// an eigenvalue with `|z| ≥ 1` (within 2 Hz of a multiple of the reference frequency):
    /// which channels are unstable.
    pub fn unstable_harmonics(&self, ctl: &Ctl) -> Result<Vec<f64>, ReproductionError> {
        let cl = self.open_loop_ss(ctl, 0.0)?.unity_feedback()?;
        let f_ref = self.reference_hz;
        let mut out = Vec::new();
        for z in cl.eigenvalues().iter().filter(|z| z.norm() >= 1.0) {
            let f = z.arg().abs() / core::f64::consts::TAU * self.fs_hz;
            let h = (f / f_ref).round() * f_ref;
            if (f - h).abs() < 2.0 && !out.contains(&h) {
                out.push(h);
            }
        }
        out.sort_by(f64::total_cmp);
        Ok(out)
    }

    /// The added-mass ratio at which `ctl`'s closed loop first becomes unstable in
    /// `[0, MU_MAX]` (grid of 0.05, bisection to 1e-4), `None` if stable throughout.
    pub fn instability_mass_ratio(&self, ctl: &Ctl) -> Result<Option<f64>, ReproductionError> {
        let mut err = None;
        let r = metrics::first_instability(
            |mu| match self.closed_loop_max_pole(ctl, mu) {
                Ok(m) => m >= 1.0,
                Err(e) => {
                    err = Some(e);
                    true
                }
            },
            0.0,
            MU_MAX,
            30,
            1e-4,
        );
        match err {
            Some(e) => Err(e),
            None => Ok(r),
        }
    }

    /// `θ` design by eq. (15) (shared bank), [`diso_plant::afc::theta_eq15`]:
    /// `θ_i = −∠T(e^{−jω_iT}) = ∠T(e^{jω_iT})`, `T = L_tp/(1 + L_tp)`, with plant `model`.
    /// Degrees, at the harmonics of the shared bank (Table 5 order).
    pub fn theta_eq15_deg(&self, model: PlantModel) -> Result<Vec<f64>, ReproductionError> {
        let ctl = self.controller(Scheme::None)?;
        let l = self.open_loop(&ctl, model, 0.0)?;
        Ok(self
            .shared_bank
            .harmonics
            .iter()
            .map(|&h| theta_eq15(&l, self.omega_t(h)).to_degrees())
            .collect())
    }

    /// `θ` design by eqs. (20)–(21) as printed (per-actuator banks),
    /// [`diso_plant::afc::theta_eq20`]: `θ_x = ∠(P_x/(1 + L_x))` with `L_x = P_x C_mx N_x`
    /// of that actuator alone, plant `model`. Degrees, lower then upper (Table 6 order).
    pub fn theta_eq20_21_deg(
        &self,
        model: PlantModel,
    ) -> Result<(Vec<f64>, Vec<f64>), ReproductionError> {
        let ctl = self.controller(Scheme::None)?;
        let (pl, pu) = self.plant_responses(model, 0.0)?;
        let th = |p: &Resp, chain: usize, h: u32| -> Result<f64, ReproductionError> {
            let c = ctl
                .chains()
                .get(chain)
                .ok_or(ReproductionError::MissingChain)?;
            let w = self.omega_t(h);
            let plant = FnResponse(p);
            let l_own = FnResponse(|w: f64| {
                p(w) * c.controller().freq_response(w) * c.notch().freq_response(w)
            });
            Ok(theta_eq20(&plant, &l_own, w).to_degrees())
        };
        Ok((
            self.lower_bank()?
                .harmonics
                .iter()
                .map(|&h| th(&pl, 0, h))
                .collect::<Result<_, _>>()?,
            self.upper_bank()?
                .harmonics
                .iter()
                .map(|&h| th(&pu, 1, h))
                .collect::<Result<_, _>>()?,
        ))
    }

    /// Stepped-sine estimate of eq. (22), `20 log10 |F[e]/F[r]|`, for `ctl` (nominal plant): at
    /// each frequency (whole Hz, so 1 s holds whole periods) `r = sin(2π f t)` µm for 2 s, the
    /// DFT ratio over the last second. Returns `(f, estimate dB, analytic |1/(1+L)| dB)`.
    pub fn sine_sweep(
        &self,
        ctl: &Ctl,
        freqs_hz: &[f64],
    ) -> Result<Vec<(f64, f64, f64)>, ReproductionError> {
        let settle = self.fs_hz.round() as usize;
        let window = settle;
        let l = self.open_loop(ctl, PlantModel::Zoh, 0.0)?;
        let mut out = Vec::with_capacity(freqs_hz.len());
        for &f in freqs_hz {
            let w = core::f64::consts::TAU * f / self.fs_hz;
            let (tr, _) = self.run_with(Box::new(*ctl), 0.0, settle + window, |k, r| {
                r[0] = (w * k as f64).sin();
            })?;
            let est = metrics::gain_db(&tr.r[0][settle..], &tr.e[0][settle..], f, self.fs_hz);
            let s = 1.0 / (1.0 + l.freq_response(w));
            out.push((f, est, 20.0 * s.norm().log10()));
        }
        Ok(out)
    }

    /// `max |1/(1+L)|` of `ctl` over 1 Hz … Nyquist with the upper piezo loaded by `mu`, dB
    /// (Table 8 analogue; the LTI-equivalent AFC included).
    pub fn max_sensitivity_db(&self, ctl: &Ctl, mu: f64) -> Result<f64, ReproductionError> {
        let l = self.open_loop(ctl, PlantModel::Zoh, mu)?;
        Ok(diso_plant::analysis::sensitivity_peak(&l, self.fs_hz, 1.0, 0.5 * self.fs_hz - 1e-6).0)
    }

    /// Channels of controller-input injection with Table 6 that are unstable (harmonics, Hz),
    /// and the closed loop's largest pole magnitude.
    pub fn instability_of_controller_input_injection(
        &self,
    ) -> Result<(Vec<f64>, f64), ReproductionError> {
        let ctl = self.controller(Scheme::ProposedControllerInput)?;
        Ok((
            self.unstable_harmonics(&ctl)?,
            self.closed_loop_max_pole(&ctl, 0.0)?,
        ))
    }
}

// Free functions on the file as written ([`Setup::paper`]), for callers outside the
// reproduction (reliability tests, firmware cross-checks).

/// [`Setup::controller`] of the file as written.
pub fn controller(scheme: Scheme) -> Result<Box<Ctl>, ReproductionError> {
    Setup::paper()?.controller(scheme)
}

/// [`Setup::plant`] of the file as written.
pub fn plant(mu: f64) -> Result<Diagonal<ModalPlant>, ReproductionError> {
    Setup::paper()?.plant(mu)
}

/// [`Setup::run_with`] of the file as written.
pub fn run_with(
    ctl: Box<Ctl>,
    mu: f64,
    n_ticks: usize,
    reference: impl FnMut(usize, &mut [f64]),
) -> Result<(Trace, usize), ReproductionError> {
    Setup::paper()?.run_with(ctl, mu, n_ticks, reference)
}

/// [`Setup::run_reference`] of the file as written (the 60 s square-wave run, nominal plant).
pub fn run_square_wave(ctl: Box<Ctl>) -> Result<(Trace, usize), ReproductionError> {
    Setup::paper()?.run_reference(ctl)
}

/// The square-wave reference of Section IV at tick `k`, µm (`+R_AMPLITUDE_UM` for
/// `k mod PERIOD < PERIOD/2`, from `k = 0`; equal to the file's [`Setup::reference`], tested).
pub fn square_wave(k: usize) -> f64 {
    if k % PERIOD < PERIOD / 2 {
        R_AMPLITUDE_UM
    } else {
        -R_AMPLITUDE_UM
    }
}

/// Ticks per second at the file's rate (for window lengths).
fn ticks(setup: &Setup, seconds: f64) -> usize {
    (seconds * setup.fs_hz).round() as usize
}

/// RMS of the angle differences (wrapped to ±180°), degrees.
pub fn rms_deg(ours: &[f64], paper: &[f64]) -> f64 {
    let n = ours.len().min(paper.len()).max(1) as f64;
    (ours
        .iter()
        .zip(paper)
        .map(|(a, b)| diso_plant::analysis::wrap_deg(a - b).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

// ---------------------------------------------------------------------------------------------
// The whole Section IV–V reproduction

/// Per-scheme numbers (serialized under `closed_loop.schemes`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SchemeResult {
    /// scheme name
    pub name: &'static str,
    /// amplitude of `e` at 10, 20, …, 210 Hz over the last 1 s, µm
    pub harmonics_um: Vec<f64>,
    /// the largest of `harmonics_um`, µm
    pub max_residual_harmonic_um: f64,
    /// σ of `y_lp`, `y_up`, `y_tp` over the last 5 s, µm
    pub sigma_um: Sigma,
    /// convergence time (module [`sim_harness::metrics`]), s; `None` if not converged by 60 s
    pub convergence_time_s: Option<f64>,
    /// largest closed-loop eigenvalue magnitude, nominal plant
    pub closed_loop_max_pole_magnitude: f64,
    /// first unstable added-mass ratio in `[0, 1.5]`; `None` if stable throughout
    pub instability_mass_ratio: Option<f64>,
    /// worst gain margin of the LTI-equivalent open loop, dB
    pub gain_margin_db: f64,
    /// worst phase margin over every gain crossover, deg
    pub phase_margin_deg: f64,
    /// phase margin at the lowest-frequency gain crossover (the loop's bandwidth crossover,
    /// as read off a Bode plot; the AFC peaks add crossings around each harmonic), deg
    pub phase_margin_main_crossover_deg: Option<f64>,
    /// frequency of that crossover, Hz
    pub main_gain_crossover_hz: Option<f64>,
    /// `max |S|` over 1 Hz–Nyquist at μ = 0, 0.1, 0.2, 0.3, dB (Table 8 analogue)
    pub max_sensitivity_db_vs_mu: Vec<(f64, Option<f64>)>,
    /// peak `|u_lp|`, `|u_up|` over the run, V; and the command limits, V
    pub peak_command_v: [f64; 2],
    /// the stroke limits on the commands, V
    pub command_limit_v: [f64; 2],
    /// ticks with a clipped command
    pub saturated_ticks: usize,
}

/// σ of the displacements, µm.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Sigma {
    /// lower piezo
    pub lp: f64,
    /// upper piezo
    pub up: f64,
    /// total `y_lp + y_up`
    pub tp: f64,
}

/// Everything of Sections IV–V: per-scheme results, θ designs, sweep. Traces kept for output.
#[derive(Clone, Debug)]
pub struct ClosedLoopResults {
    /// none, previous, proposed (Table 6), proposed_redesigned
    pub schemes: Vec<SchemeResult>,
    /// the 60 s traces, same order
    pub traces: Vec<Trace>,
    /// eq. (15) θ with the continuous plant (no ZOH delay), deg
    pub theta_eq15_deg: Vec<f64>,
    /// eq. (15) θ with the ZOH plant, deg
    pub theta_eq15_zoh_deg: Vec<f64>,
    /// eqs. (20)/(21) as printed, continuous plant, deg (lower then upper)
    pub theta_eq20_21_deg: Vec<f64>,
    /// θ = ∠G of the before-notch path (ZOH), used by the redesign, deg (lower then upper)
    pub theta_redesign_deg: Vec<f64>,
    /// GM of `L_tpa = (1 + ΣF_ai) L_tp`, dB
    pub gain_margin_previous_afc_db: f64,
    /// Table 6 at the controller inputs: unstable harmonics (Hz) and max pole magnitude
    pub controller_input_unstable_hz: Vec<f64>,
    /// max pole of that loop
    pub controller_input_max_pole: f64,
    /// `(f, estimate dB, analytic dB)` of the stepped-sine |S| (no AFC)
    pub sweep: Vec<(f64, f64, f64)>,
}

fn thetas_deg(b: &SimBank) -> Vec<f64> {
    b.channels_learning()
        .iter()
        .map(|l| lambda_theta(l).1.to_degrees())
        .collect()
}

/// The scheme list of the comparison, in output order.
pub const SCHEMES: [Scheme; 4] = [
    Scheme::None,
    Scheme::Previous,
    Scheme::Proposed,
    Scheme::ProposedRedesigned,
];

impl Setup {
    /// Runs Sections IV–V (the [`SCHEMES`] over the file's run + the redesign + sweeps): a
    /// second or two in release.
    pub fn reproduce_closed_loop(&self) -> Result<ClosedLoopResults, ReproductionError> {
        let fs = self.fs_hz;
        let mut schemes = Vec::new();
        let mut traces = Vec::new();
        for s in SCHEMES {
            let ctl = self.controller(s)?;
            let (tr, saturated_ticks) = self.run_reference(ctl.clone())?;
            let n = tr.len();
            let eval = &tr.e[0][n - self.evaluate_ticks.min(n)..];
            let harmonics_um: Vec<f64> = self
                .harmonics_hz
                .iter()
                .map(|&f| metrics::harmonic_amplitude(eval, f, fs))
                .collect();
            let w5 = n - ticks(self, SIGMA_WINDOW_S).min(n);
            let ytp: Vec<f64> = (w5..n).map(|k| tr.y[0][k] + tr.y[1][k]).collect();
            let l = self.open_loop(&ctl, PlantModel::Zoh, 0.0)?;
            let m = diso_plant::analysis::margins(&l, fs);
            let mut s_vs_mu = Vec::new();
            for mu in MU_TABLE8 {
                let stable = self.closed_loop_max_pole(&ctl, mu)? < 1.0;
                s_vs_mu.push((
                    mu,
                    stable
                        .then(|| self.max_sensitivity_db(&ctl, mu))
                        .transpose()?,
                ));
            }
            let peak = |u: &[f64]| u.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            schemes.push(SchemeResult {
                name: s.name(),
                max_residual_harmonic_um: harmonics_um.iter().copied().fold(0.0, f64::max),
                harmonics_um,
                sigma_um: Sigma {
                    lp: metrics::std_dev(&tr.y[0][w5..]),
                    up: metrics::std_dev(&tr.y[1][w5..]),
                    tp: metrics::std_dev(&ytp),
                },
                convergence_time_s: metrics::convergence_time(
                    &tr.e[0],
                    fs,
                    &self.harmonics_hz,
                    CRITERION_UM,
                    self.evaluate_ticks,
                    self.period,
                ),
                closed_loop_max_pole_magnitude: self.closed_loop_max_pole(&ctl, 0.0)?,
                instability_mass_ratio: self.instability_mass_ratio(&ctl)?,
                gain_margin_db: m.gain_margin_db,
                phase_margin_deg: m.phase_margin_deg,
                phase_margin_main_crossover_deg: lowest_crossing(&m).map(|c| c.margin),
                main_gain_crossover_hz: lowest_crossing(&m).map(|c| c.freq_hz),
                max_sensitivity_db_vs_mu: s_vs_mu,
                peak_command_v: [peak(&tr.u[0]), peak(&tr.u[1])],
                command_limit_v: [limit_of(&ctl, 0), limit_of(&ctl, 1)],
                saturated_ticks,
            });
            traces.push(tr);
        }
        let (l20, u20) = self.theta_eq20_21_deg(PlantModel::Continuous)?;
        let red = self.redesigned_banks()?;
        let (ci_h, ci_pole) = self.instability_of_controller_input_injection()?;
        let freqs: Vec<f64> = (2..=50).map(|i| 10.0 * i as f64).collect();
        Ok(ClosedLoopResults {
            gain_margin_previous_afc_db: schemes
                .iter()
                .find(|s| s.name == "previous")
                .map_or(f64::NAN, |s| s.gain_margin_db),
            schemes,
            traces,
            theta_eq15_deg: self.theta_eq15_deg(PlantModel::Continuous)?,
            theta_eq15_zoh_deg: self.theta_eq15_deg(PlantModel::Zoh)?,
            theta_eq20_21_deg: l20.into_iter().chain(u20).collect(),
            theta_redesign_deg: thetas_deg(&red.lower)
                .into_iter()
                .chain(thetas_deg(&red.upper))
                .collect(),
            controller_input_unstable_hz: ci_h,
            controller_input_max_pole: ci_pole,
            sweep: self.sine_sweep(&*self.controller(Scheme::None)?, &freqs)?,
        })
    }
}

/// [`Setup::reproduce_closed_loop`] of the file as written.
pub fn reproduce_closed_loop() -> Result<ClosedLoopResults, ReproductionError> {
    Setup::paper()?.reproduce_closed_loop()
}

/// The upper command limit of chain `i` (V; `inf` if unlimited).
fn limit_of(ctl: &Ctl, i: usize) -> f64 {
    ctl.chains()
        .get(i)
        .and_then(|c| c.limit())
        .map_or(f64::INFINITY, |l| l.limits().1)
}

/// The gain crossover with the lowest frequency.
fn lowest_crossing(m: &diso_plant::analysis::Margins) -> Option<diso_plant::analysis::Crossing> {
    m.gain_crossovers
        .iter()
        .copied()
        .min_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz))
}
