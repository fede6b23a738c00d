//! The hysteresis stage of a `[hysteresis]` section: the Coleman-Hodgdon plant (with the
//! optional mechanical mode and sensor noise of `[hysteresis.realistic]`), the feed-forward
//! laws (linear `u = r/K̂`, the inverse compensator of eqs. (14)/(17)), the controllers that
//! record `e(k) = r(k−1) − x(k)`, the periodic references of the parameter sets, and the one
//! simulation of every hysteresis run ([`simulate_stage`]), with the design of a
//! `[hysteresis.run]` stage ([`design_stage`]).
//!
//! `nanoservo run`/`export` of a `[hysteresis]` file (`sections::hysteresis`) and the
//! paper's reproduction (`scenarios::hysteresis`, which imports this module) run the same
//! code, so `nanoservo run scenarios/hysteresis.toml` gives exactly the numbers of
//! `nanoservo reproduce hysteresis` for the same case. Nothing here knows the paper's printed
//! numbers.

pub mod signals;
pub mod trace;

use super::StageError;
use crate::scenario_file::hysteresis::{
    IdentificationSettings, ParamSet, RealisticSettings, RunSettings, SetReference, Setup,
};
use crate::sim::{simulate, ModalPlant, Plant, Trace};
use afc_core::dsp_process::{Process, Split};
use afc_core::hysteresis_compensator::{HysteresisCompensator, HysteresisCompensatorState};
use diso_plant::{ModalSum, ModalZohPlant, Mode};
use hysteresis::{
    fit_gain, AdaptiveCompensator, AdaptiveState, ChParams, ChPlant, FilteredRegressor,
    GainEstimator, Identifier, IdentifierState, Rls, RlsConfig, RlsState,
};
use signals::{prbs_period, Gauss, SmoothedTriangle};

/// `v`, or the error that the scenario has no `table` (the run needs it).
pub fn required<'a, T>(v: &'a Option<T>, table: &'static str) -> Result<&'a T, StageError> {
    v.as_ref().ok_or(StageError::MissingTable { table })
}

/// `hysteresis.stationary_periods`: reference periods before the measured one.
pub fn stationary_periods(s: &Setup) -> Result<usize, StageError> {
    s.stationary_periods.ok_or(StageError::NoStationaryPeriods)
}

/// Parameter set `i` of the setup.
pub fn param_set(s: &Setup, i: usize) -> Result<&ParamSet, StageError> {
    s.sets.get(i).ok_or(StageError::NoParameterSet(i))
}

/// The Coleman-Hodgdon parameters of set `i`.
pub fn set_params(s: &Setup, i: usize) -> Result<ChParams<f64>, StageError> {
    Ok(param_set(s, i)?.params)
}

// ---------------------------------------------------------------------------------------------
// Plant and controllers

/// The simulated stage: hysteresis (1), optional mechanical mode, optional sensor noise.
#[derive(Debug)]
pub struct HysteresisPlant {
    ch: ChPlant<f64>,
    mode: Option<ModalPlant>,
    noise: Option<Gauss>,
    x_true: f64,
    x_meas: f64,
    /// If `Some`, every update appends the noise-free displacement (µm) it produced.
    pub log_true: Option<Vec<f64>>,
}

impl HysteresisPlant {
    /// The ideal plant `x = w` with `params`.
    pub fn new(params: ChParams<f64>) -> Self {
        Self {
            ch: ChPlant::new(params),
            mode: None,
            noise: None,
            x_true: 0.0,
            x_meas: 0.0,
            log_true: None,
        }
    }
    /// Adds a mechanical mode of `mode_hz` (Hz) and damping ratio `zeta` with unit DC gain
    /// after the hysteresis, discretized by exact ZOH at sample time `ts` (s).
    pub fn with_mode(
        mut self,
        mode_hz: f64,
        zeta: f64,
        ts: f64,
    ) -> Result<Self, diso_plant::PlantError> {
        let w = std::f64::consts::TAU * mode_hz;
        let g = ModalSum::new(vec![Mode::new(w * w, zeta, w)])?;
        self.mode = Some(ModalPlant::new(ModalZohPlant::new(&g, ts)?));
        Ok(self)
    }
    /// Adds white Gaussian sensor noise of `sigma` µm rms.
    pub fn with_noise(mut self, sigma: f64, seed: u64) -> Self {
        self.noise = Some(Gauss::new(sigma, seed));
        self
    }
    /// Switches the hysteresis parameters (state kept).
    pub fn switch_params(&mut self, params: ChParams<f64>) {
        self.ch.set_params(params);
    }
    /// The noise-free displacement, µm.
    pub fn x_true(&self) -> f64 {
        self.x_true
    }
}

impl Plant for HysteresisPlant {
    fn inputs(&self) -> usize {
        1
    }
    fn outputs(&self) -> usize {
        1
    }
    fn output(&self, y: &mut [f64]) {
        if let Some(v) = y.first_mut() {
            *v = self.x_meas;
        }
    }
    fn update(&mut self, u: &[f64]) {
        let w = self.ch.step(u.first().copied().unwrap_or(0.0));
        self.x_true = match &mut self.mode {
            Some(m) => {
                m.update(&[w]);
                let mut y = [0.0];
                m.output(&mut y);
                y[0]
            }
            None => w,
        };
        self.x_meas = self.x_true + self.noise.as_mut().map_or(0.0, Gauss::sample);
        if let Some(log) = &mut self.log_true {
            log.push(self.x_true);
        }
    }
}

/// The feed-forward law.
#[derive(Clone, Copy, Debug)]
pub enum Feedforward {
    /// Eq. (11): `u = r/K`.
    Linear {
        /// `K`, µm/V
        k: f64,
    },
    /// Eqs. (14)/(17).
    Compensated(HysteresisCompensator<f64>),
}

/// Online identification of `(α, β, γ)` (filtered regressors (18)–(20) and RLS (A1)–(A8),
/// [`hysteresis::Identifier`]) from the identification settings `id` (regressor cut-off,
/// `θ̂(0)`, `P(0)`, `R0`) with forgetting factor `lambda` (1/s) at sample time `ts` (s).
pub fn identifier(
    id: &IdentificationSettings,
    lambda: f64,
    ts: f64,
) -> Result<Identifier<f64>, StageError> {
    Ok(Identifier::new(
        FilteredRegressor::new(id.regressor_cutoff_hz, ts).map_err(StageError::Filter)?,
        Rls::new(
            id.theta0,
            id.p0,
            RlsConfig {
                lambda,
                r0: id.r0,
                dt: ts,
            },
        )
        .map_err(StageError::Rls)?,
    ))
}

/// Feed-forward controller, optionally identifying online (without handing the estimate to
/// the compensator: that is [`AdaptiveController`]). Records `e(k) = r(k−1) − x(k)` (see the
/// module docs).
#[derive(Clone, Copy, Debug)]
pub struct FfController {
    /// The feed-forward law.
    pub ff: Feedforward,
    /// Online identification with its state, if any.
    pub id: Option<Split<Identifier<f64>, IdentifierState<f64>>>,
    /// Online gain estimator of eq. (12) with its state; with linear feed-forward, `K` follows
    /// it each tick.
    pub gain: Option<Split<GainEstimator<f64>, RlsState<f64, 1>>>,
    /// the state of a compensating feed-forward
    comp: HysteresisCompensatorState<f64>,
    r_prev: f64,
    u_prev: f64,
}

impl FfController {
    /// A controller at rest.
    pub fn new(ff: Feedforward) -> Self {
        Self {
            ff,
            id: None,
            gain: None,
            comp: HysteresisCompensatorState::default(),
            r_prev: 0.0,
            u_prev: 0.0,
        }
    }
}

impl FfController {
    /// One tick of the loop, the controller of [`simulate`] (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let (r, x) = (
            r.first().copied().unwrap_or(0.0),
            y.first().copied().unwrap_or(0.0),
        );
        if let Some(est) = &mut self.gain {
            let k_hat = est.process((self.u_prev, x));
            if let Feedforward::Linear { k } = &mut self.ff {
                if k_hat > 0.0 {
                    *k = k_hat;
                }
            }
        }
        if let Some(id) = &mut self.id {
            id.process((self.u_prev, x));
        }
        let cmd = match &mut self.ff {
            Feedforward::Linear { k } => r / *k,
            Feedforward::Compensated(c) => c.process(&mut self.comp, r),
        };
        if let Some(v) = e.first_mut() {
            *v = self.r_prev - x;
        }
        if let Some(v) = u.first_mut() {
            *v = cmd;
        }
        self.r_prev = r;
        self.u_prev = cmd;
    }
}

/// The paper's adaptive loop as the firmware runs it, [`hysteresis::AdaptiveCompensator`]
/// (identification every tick, `θ̂` proposed to the compensator every `propose_every`-th
/// tick). Records `e(k) = r(k−1) − x(k)` like [`FfController`].
#[derive(Clone, Copy, Debug)]
pub struct AdaptiveController {
    /// The run-time block.
    pub ctl: AdaptiveCompensator<f64>,
    /// its state
    pub state: AdaptiveState<f64>,
    r_prev: f64,
}

impl AdaptiveController {
    /// The block, at rest.
    pub fn new(ctl: AdaptiveCompensator<f64>) -> Self {
        Self {
            state: ctl.initial_state(0.0),
            ctl,
            r_prev: 0.0,
        }
    }
}

impl AdaptiveController {
    /// One tick of the loop, the controller of [`simulate`] (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let (r, x) = (
            r.first().copied().unwrap_or(0.0),
            y.first().copied().unwrap_or(0.0),
        );
        let cmd = self.ctl.process(&mut self.state, (r, x));
        if let Some(v) = e.first_mut() {
            *v = self.r_prev - x;
        }
        if let Some(v) = u.first_mut() {
            *v = cmd;
        }
        self.r_prev = r;
    }
}

// ---------------------------------------------------------------------------------------------
// Runs

/// A periodic reference: one period of samples, repeated.
#[derive(Clone, Debug)]
pub struct Periodic(pub Vec<f64>);

impl Periodic {
    /// The smoothed triangle of `amp` µm at `freq` Hz with smoothing `blend`, sampled at
    /// `fs_hz`.
    pub fn triangle(amp: f64, freq: f64, blend: f64, fs_hz: f64) -> Self {
        let tri = SmoothedTriangle { amp, freq, blend };
        let ts = 1.0 / fs_hz;
        Self(
            (0..tri.period_samples(fs_hz))
                .map(|k| tri.value(k as f64 * ts))
                .collect(),
        )
    }
    /// Samples per period.
    pub fn len(&self) -> usize {
        self.0.len()
    }
    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    /// `r(k)`.
    pub fn at(&self, k: usize) -> f64 {
        if self.0.is_empty() {
            0.0
        } else {
            self.0[k % self.0.len()]
        }
    }
}

/// Runs `periods` periods of `reference` at sample time `ts` (s); returns the trace.
pub fn run(
    plant: &mut HysteresisPlant,
    ctrl: &mut FfController,
    reference: &Periodic,
    periods: usize,
    ts: f64,
) -> Trace {
    simulate(
        plant,
        1,
        |r, y, e, u| ctrl.process(r, y, e, u),
        1,
        |k, r| r[0] = reference.at(k),
        periods * reference.len(),
        ts,
    )
}

/// `max |e|` over the last `n` samples of the trace, µm.
pub fn last_max_abs_error(tr: &Trace, n: usize) -> f64 {
    let e = &tr.e[0];
    e[e.len().saturating_sub(n)..]
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// One simulated stage: the trace and, for realistic runs, the noise-free displacement.
#[derive(Clone, Debug)]
pub struct StageRun {
    /// The recorded loop (`e(k) = r(k−1) − x(k)` on the measured `x`).
    pub trace: Trace,
    /// Realistic runs: the noise-free displacement after the command of tick `k`, µm.
    pub x_true: Option<Vec<f64>>,
}

impl StageRun {
    /// Stationary error over the last `n` ticks, µm: `max |e|` of the trace, or for realistic
    /// runs `max |r(k) − x_true(k)|` (the noise-free displacement after the command of tick
    /// `k`).
    pub fn stationary_error(&self, n: usize) -> f64 {
        let tr = &self.trace;
        match &self.x_true {
            None => last_max_abs_error(tr, n),
            Some(x_true) => {
                let start = tr.len().saturating_sub(n);
                (start..tr.len())
                    .filter_map(|k| Some((tr.r[0][k] - x_true.get(k)?).abs()))
                    .fold(0.0, f64::max)
            }
        }
    }
}

/// The one simulation of a `[hysteresis]` stage: plant `plant` (with the mechanical mode and
/// sensor noise of `realistic`, if given) under feed-forward `ff`, `ticks` ticks of
/// `reference`.
pub fn simulate_stage(
    setup: &Setup,
    plant: ChParams<f64>,
    ff: Feedforward,
    reference: &Periodic,
    ticks: usize,
    realistic: Option<&RealisticSettings>,
) -> Result<StageRun, StageError> {
    let mut p = HysteresisPlant::new(plant);
    if let Some(x) = realistic {
        p = p
            .with_mode(x.mode_hz, x.mode_zeta, setup.ts)?
            .with_noise(x.noise_um, x.noise_seed);
        p.log_true = Some(Vec::with_capacity(ticks));
    }
    let mut c = FfController::new(ff);
    let trace = simulate(
        &mut p,
        1,
        |r, y, e, u| c.process(r, y, e, u),
        1,
        |k, r| r[0] = reference.at(k),
        ticks,
        setup.ts,
    );
    Ok(StageRun {
        trace,
        x_true: p.log_true.take(),
    })
}

/// The least-squares gain of the stationary loop under linear feed-forward, iterated to its
/// fixed point from `k0`: `K̂ = Σ x(k+1) u(k) / Σ u(k)²` over the last period.
pub fn ls_gain(
    setup: &Setup,
    params: ChParams<f64>,
    reference: &Periodic,
    k0: f64,
) -> Result<f64, StageError> {
    let periods = stationary_periods(setup)?;
    let mut k = k0;
    for _ in 0..6 {
        let n = reference.len();
        let tr = simulate_stage(
            setup,
            params,
            Feedforward::Linear { k },
            reference,
            (periods + 1) * n,
            None,
        )?
        .trace;
        let len = tr.len();
        let u = &tr.u[0][len - n - 1..len - 1];
        let x = &tr.y[0][len - n..];
        match fit_gain(u, x) {
            Some(kn) if (kn - k).abs() < 1e-12 * k => return Ok(kn),
            Some(kn) => k = kn,
            None => return Ok(k),
        }
    }
    Ok(k)
}

/// Stationary max error (µm) with linear feed-forward gain `k`.
pub fn linear_error(
    setup: &Setup,
    params: ChParams<f64>,
    reference: &Periodic,
    k: f64,
) -> Result<(f64, Trace), StageError> {
    let periods = stationary_periods(setup)?;
    let r = simulate_stage(
        setup,
        params,
        Feedforward::Linear { k },
        reference,
        periods * reference.len(),
        None,
    )?;
    Ok((r.stationary_error(reference.len()), r.trace))
}

/// Stationary max error (µm) of the compensator with `comp_params` on a plant with `plant`.
pub fn compensated_error(
    setup: &Setup,
    plant: ChParams<f64>,
    comp_params: ChParams<f64>,
    reference: &Periodic,
) -> Result<(f64, Trace), StageError> {
    let periods = stationary_periods(setup)?;
    let comp = HysteresisCompensator::new(comp_params.coefficients());
    let r = simulate_stage(
        setup,
        plant,
        Feedforward::Compensated(comp),
        reference,
        periods * reference.len(),
        None,
    )?;
    Ok((r.stationary_error(reference.len()), r.trace))
}

/// The reference of set `i`: its smoothed triangle (blend of the setup) or the PRBS period.
pub fn set_reference(setup: &Setup, i: usize) -> Result<Periodic, StageError> {
    match param_set(setup, i)?.reference {
        SetReference::Triangle {
            amplitude_um,
            frequency_hz,
        } => Ok(Periodic::triangle(
            amplitude_um,
            frequency_hz,
            setup.blend,
            setup.fs_hz,
        )),
        SetReference::Prbs => Ok(Periodic(prbs_period(
            required(&setup.prbs, "[hysteresis.prbs]")?,
            setup.ts,
        )?)),
    }
}

// ---------------------------------------------------------------------------------------------
// The stage of `nanoservo run`

/// What `nanoservo run` designs for a `[hysteresis]` stage.
#[derive(Clone, Debug)]
pub struct StageDesign {
    /// Plant set index.
    pub plant: usize,
    /// Compensator set index (`None`: linear feed-forward).
    pub compensator: Option<usize>,
    /// The feed-forward law at rest.
    pub feedforward: Feedforward,
    /// Linear feed-forward only: the least-squares gain `K̂` of the plant on the run's set
    /// reference, µm/V.
    pub linear_gain: Option<f64>,
    /// The set reference of the run (one period).
    pub reference: Periodic,
}

/// Designs the `[hysteresis.run]` stage: the compensator of its set, or linear feed-forward
/// with the least-squares gain of the plant on the run's set reference.
pub fn design_stage(setup: &Setup, run: &RunSettings) -> Result<StageDesign, StageError> {
    let reference = set_reference(setup, run.reference)?;
    let plant = param_set(setup, run.plant)?;
    let (feedforward, linear_gain) = match run.compensator {
        Some(j) => (
            Feedforward::Compensated(HysteresisCompensator::new(
                set_params(setup, j)?.coefficients(),
            )),
            None,
        ),
        None => {
            let k = ls_gain(setup, plant.params, &reference, plant.k)?;
            (Feedforward::Linear { k }, Some(k))
        }
    };
    Ok(StageDesign {
        plant: run.plant,
        compensator: run.compensator,
        feedforward,
        linear_gain,
        reference,
    })
}
