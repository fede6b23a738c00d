//! Reproduction of the hysteresis paper (Eielsen, Gravdahl, Pettersen, Rev. Sci. Instrum. 83,
//! 085001, 2012) at 50 kHz: Tables I–III, the online identification of Appendix A and the
//! adaptive loop.
//!
//! # What is simulated
//! The plant is the Coleman-Hodgdon model (1) with a Table I parameter set
//! ([`hysteresis::ChPlant`], input linearly interpolated per step, Bogacki–Shampine RK3), and
//! `x = w` (eq. (9)); "realistic" runs add a 1.5 kHz mechanical mode (ζ = 0.05, unit DC gain,
//! exact ZOH) after the hysteresis and 5 nm rms white sensor noise. Every run goes through
//! [`crate::sim::simulate`].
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
//! - **Stationary error** is `max |e|` over the last period after 8 periods (triangles) or
//!   6 PRBS periods; the loop contracts by `e^{−2aU}` per period, so 8 periods leave < 1e-4 of
//!   the start-up transient.
//! - **Where the paper's compensated residuals come from.** With a plant that *is* the model
//!   the compensator is exact (matched column, ~1e-10 µm). The residual of Table II is model
//!   mismatch; we reproduce it by compensating each row's plant with a *neighbouring* Table I
//!   set, chosen by a computed rule: the other triangle set closest in the relative parameter
//!   distance `max_i |θ_i/θ'_i − 1|` (for the PRBS plant, the triangle set closest to it).
//! - **Identification** runs on linear feed-forward of the 5 µm @ 5 Hz triangle with the
//!   plant's Table I gain, filtered regressors at 2.5 kHz, λ = 0.1 /s, from the generic start
//!   `θ̂(0) = (1e-2, 1e-1, 1.5e-3)` (not derived from any Table I set) with
//!   `P(0) = 1e-4·I` (normalization dominant: `n_s² ≈ 1e-4·|φ|² ≫ 1` at the start) and
//!   `R0 = 10 ‖P(0)‖`. The adaptive loop uses λ = 0.2 /s, the fast end of the range in which
//!   the covariance does not freeze (with λ = 0.1 /s it recovers in about 34 s instead of 18 s).
//! - **PRBS start-up.** The PRBS period starts at −4.7 µm while the plant starts at rest, so
//!   the first tick is a large jump; it is a transient that the loop contracts away before the
//!   measured (sixth) period.

pub mod output;
pub mod signals;

use crate::report::{num, Table};
use crate::scenarios::ReproductionOutput;
use crate::sim::{simulate, Controller, ModalPlant, Plant, Trace};
use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
use diso_plant::{ModalSum, ModalZohPlant, Mode};
use hysteresis::{
    extremal_gain, fit_gain, ChParams, ChPlant, FilteredRegressor, GainEstimator, Rls, RlsConfig,
    TABLE_I,
};
use serde::Serialize;
use signals::{prbs_period, Gauss, SmoothedTriangle, BLEND_FRACTION, FS_HZ, TS};

/// Regressor filter cut-off, Hz (Appendix A).
pub const REGRESSOR_FC_HZ: f64 = 2500.0;
/// Forgetting factor of the identification runs, 1/s.
pub const ID_LAMBDA: f64 = 0.1;
/// Generic start of the identification, `(α, β, γ)`.
pub const ID_THETA0: [f64; 3] = [1e-2, 1e-1, 1.5e-3];
/// `P(0)` diagonal of the identification.
pub const ID_P0: [f64; 3] = [1e-4, 1e-4, 1e-4];
/// Sensor noise of the noisy/realistic runs, µm rms.
pub const NOISE_UM: f64 = 5e-3;
/// Frequency of the mechanical mode of the realistic runs, Hz.
pub const MODE_HZ: f64 = 1500.0;
/// Damping ratio of that mode.
pub const MODE_ZETA: f64 = 0.05;

/// Table II of the paper: (linear feed-forward error, compensated error), µm, rows as
/// [`TABLE_I`].
pub const PAPER_TABLE2: [(f64, f64); 5] = [
    (0.20, 0.016),
    (0.54, 0.055),
    (0.54, 0.045),
    (0.93, 0.053),
    (0.71, 0.30),
];
/// Table III of the paper: (plant/reference row, compensator row, error µm).
pub const PAPER_TABLE3: [(usize, usize, f64); 2] = [(0, 3, 0.28), (3, 0, 0.67)];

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
    /// Adds the [`MODE_HZ`] mechanical mode (unit DC gain) after the hysteresis.
    pub fn with_mode(mut self) -> Result<Self, String> {
        let w = std::f64::consts::TAU * MODE_HZ;
        let g = ModalSum::new(vec![Mode::new(w * w, MODE_ZETA, w)]).map_err(|e| e.to_string())?;
        self.mode = Some(ModalPlant::new(
            ModalZohPlant::new(&g, TS).map_err(|e| e.to_string())?,
        ));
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

/// Online identification of `(α, β, γ)`: filtered regressors (18)–(20) and RLS (A1)–(A8).
#[derive(Clone, Copy, Debug)]
pub struct Identifier {
    /// The regressor filters.
    pub regressor: FilteredRegressor<f64>,
    /// The estimator.
    pub rls: Rls<f64, 3>,
}

impl Identifier {
    /// The identification settings of this reproduction with forgetting factor `lambda`.
    pub fn new(lambda: f64) -> Result<Self, String> {
        let norm0 = ID_P0.iter().map(|v| v * v).sum::<f64>().sqrt();
        Ok(Self {
            regressor: FilteredRegressor::new(REGRESSOR_FC_HZ, TS).map_err(|e| e.to_string())?,
            rls: Rls::new(
                ID_THETA0,
                ID_P0,
                RlsConfig {
                    lambda,
                    r0: 10.0 * norm0,
                    dt: TS,
                },
            )
            .map_err(|e| e.to_string())?,
        })
    }
}

/// Feed-forward controller, optionally identifying online and (if `adapt`) handing every new
/// estimate to the compensator. Records `e(k) = r(k−1) − x(k)` (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct FfController {
    /// The feed-forward law.
    pub ff: Feedforward,
    /// Online identification, if any.
    pub id: Option<Identifier>,
    /// Whether estimates are proposed to the compensator each tick.
    pub adapt: bool,
    /// Online gain estimator of eq. (12); with linear feed-forward, `K` follows it each tick.
    pub gain: Option<GainEstimator<f64>>,
    r_prev: f64,
    u_prev: f64,
}

impl FfController {
    /// A controller at rest.
    pub fn new(ff: Feedforward) -> Self {
        Self {
            ff,
            id: None,
            adapt: false,
            gain: None,
            r_prev: 0.0,
            u_prev: 0.0,
        }
    }
}

impl Controller for FfController {
    fn errors(&self) -> usize {
        1
    }
    fn step(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let (r, x) = (
            r.first().copied().unwrap_or(0.0),
            y.first().copied().unwrap_or(0.0),
        );
        if let Some(est) = &mut self.gain {
            let k_hat = est.update(self.u_prev, x);
            if let Feedforward::Linear { k } = &mut self.ff {
                if k_hat > 0.0 {
                    *k = k_hat;
                }
            }
        }
        if let Some(id) = &mut self.id {
            let f = id.regressor.tick(self.u_prev, x);
            id.rls.update(f.phi, f.z);
            if self.adapt {
                if let Feedforward::Compensated(c) = &mut self.ff {
                    let [a, b, g] = id.rls.theta();
                    c.propose(a, b, g);
                }
            }
        }
        let cmd = match &mut self.ff {
            Feedforward::Linear { k } => r / *k,
            Feedforward::Compensated(c) => c.tick(r),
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

// ---------------------------------------------------------------------------------------------
// Runs

/// A periodic reference: one period of samples, repeated.
#[derive(Clone, Debug)]
pub struct Periodic(pub Vec<f64>);

impl Periodic {
    /// The smoothed triangle of `amp` µm at `freq` Hz.
    pub fn triangle(amp: f64, freq: f64, blend: f64) -> Self {
        let tri = SmoothedTriangle { amp, freq, blend };
        Self(
            (0..tri.period_samples())
                .map(|k| tri.value(k as f64 * TS))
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

/// Runs `periods` periods of `reference`; returns the trace.
pub fn run(
    plant: &mut HysteresisPlant,
    ctrl: &mut FfController,
    reference: &Periodic,
    periods: usize,
) -> Trace {
    simulate(
        plant,
        ctrl,
        1,
        |k, r| r[0] = reference.at(k),
        periods * reference.len(),
        TS,
    )
}

/// `max |e|` over the last `n` samples of the trace, µm.
pub fn last_max_abs_error(tr: &Trace, n: usize) -> f64 {
    let e = &tr.e[0];
    e[e.len().saturating_sub(n)..]
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// The least-squares gain of the stationary loop under linear feed-forward, iterated to its
/// fixed point from `k0`: `K̂ = Σ x(k+1) u(k) / Σ u(k)²` over the last period.
pub fn ls_gain(params: ChParams<f64>, reference: &Periodic, k0: f64) -> f64 {
    let mut k = k0;
    for _ in 0..6 {
        let mut p = HysteresisPlant::new(params);
        let mut c = FfController::new(Feedforward::Linear { k });
        let tr = run(&mut p, &mut c, reference, STATIONARY_PERIODS + 1);
        let n = reference.len();
        let len = tr.len();
        let u = &tr.u[0][len - n - 1..len - 1];
        let x = &tr.y[0][len - n..];
        match fit_gain(u, x) {
            Some(kn) if (kn - k).abs() < 1e-12 * k => return kn,
            Some(kn) => k = kn,
            None => return k,
        }
    }
    k
}

/// Periods simulated before the stationary period is measured.
pub const STATIONARY_PERIODS: usize = 8;

/// Stationary max error (µm) with linear feed-forward gain `k`.
pub fn linear_error(params: ChParams<f64>, reference: &Periodic, k: f64) -> (f64, Trace) {
    let mut p = HysteresisPlant::new(params);
    let mut c = FfController::new(Feedforward::Linear { k });
    let tr = run(&mut p, &mut c, reference, STATIONARY_PERIODS);
    (last_max_abs_error(&tr, reference.len()), tr)
}

/// Stationary max error (µm) of the compensator with `comp_params` on a plant with `plant`.
pub fn compensated_error(
    plant: ChParams<f64>,
    comp_params: ChParams<f64>,
    reference: &Periodic,
) -> (f64, Trace) {
    let mut p = HysteresisPlant::new(plant);
    let comp = HysteresisCompensator::new(comp_params.coefficients(), 0.0);
    let mut c = FfController::new(Feedforward::Compensated(comp));
    let tr = run(&mut p, &mut c, reference, STATIONARY_PERIODS);
    (last_max_abs_error(&tr, reference.len()), tr)
}

fn params(i: usize) -> Result<ChParams<f64>, String> {
    TABLE_I
        .get(i)
        .ok_or_else(|| format!("no Table I row {i}"))?
        .params()
        .map_err(|e| e.to_string())
}

/// The neighbouring Table I set of row `i` (see the module docs): the other Table I row with
/// the smallest relative parameter distance `max_j |θ_j/θ'_j − 1|`.
pub fn neighbour(i: usize) -> usize {
    let th = |k: usize| TABLE_I.get(k).map_or([1.0; 3], |s| s.theta);
    let dist = |a: [f64; 3], b: [f64; 3]| {
        a.iter()
            .zip(b)
            .fold(0.0_f64, |m, (x, y)| m.max((x / y - 1.0).abs()))
    };
    (0..TABLE_I.len())
        .filter(|&k| k != i)
        .min_by(|&a, &b| dist(th(i), th(a)).total_cmp(&dist(th(i), th(b))))
        .unwrap_or(0)
}

/// The reference of Table I row `i` (triangles with the given blend; the PRBS for row 4).
pub fn reference(i: usize, blend: f64) -> Result<Periodic, String> {
    let s = TABLE_I
        .get(i)
        .ok_or_else(|| format!("no Table I row {i}"))?;
    match s.frequency_hz {
        Some(f) => Ok(Periodic::triangle(s.amplitude_um, f, blend)),
        None => Ok(Periodic(prbs_period()?)),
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
    /// Table I row used by the compensator in the mismatch column.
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
    /// The online estimate of eq. (12) after [`ONLINE_K_SECONDS`] of linear feed-forward with
    /// `u = r/K̂(t)`, from `K̂(0) = 0.1` µm/V, µm/V.
    pub online: f64,
}

/// Length of the online-K run, s.
pub const ONLINE_K_SECONDS: f64 = 40.0;
/// Forgetting factor of the online K estimator, 1/s (N = 1: the covariance settles where
/// `n_s²/m² = λ`, so λ = 0.5 adapts at about 0.5/s while averaging over 2 s ≫ one period).
pub const ONLINE_K_LAMBDA: f64 = 0.5;

/// Eq. (12) online: linear feed-forward whose gain is the running RLS estimate (the paper's
/// "adapting the gain coefficient K"). Returns `K̂` at the end of the run, µm/V.
pub fn online_gain(i: usize, blend: f64) -> Result<f64, String> {
    let r = reference(i, blend)?;
    let mut plant = HysteresisPlant::new(params(i)?);
    let mut c = FfController::new(Feedforward::Linear { k: 0.1 });
    c.gain = Some(
        GainEstimator::new(
            0.1,
            1e-3,
            RlsConfig {
                lambda: ONLINE_K_LAMBDA,
                r0: 1.0,
                dt: TS,
            },
        )
        .map_err(|e| e.to_string())?,
    );
    let periods = (ONLINE_K_SECONDS * FS_HZ / r.len() as f64).ceil() as usize;
    for _ in 0..periods {
        let _ = simulate(&mut plant, &mut c, 1, |k, v| v[0] = r.at(k), r.len(), TS);
    }
    Ok(c.gain.map_or(f64::NAN, |g| g.gain()))
}

/// Identification results.
#[derive(Clone, Debug, Serialize)]
pub struct IdentificationResult {
    /// Time after which `max_i |θ̂_i/θ_i − 1| < 1 %` for good (noise-free), s.
    pub time_to_1pct_s: Option<f64>,
    /// Final `max_i |θ̂_i/θ_i − 1|`, noise-free.
    pub final_rel_error: f64,
    /// Same for the mean estimate over the last 10 s with 5 nm sensor noise.
    pub final_rel_error_noise: f64,
}

/// Adaptive-loop results.
#[derive(Clone, Debug, Serialize)]
pub struct AdaptiveResult {
    /// Time from the plant switch after which the per-period max error stays below 0.01 µm, s.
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
    /// Realistic mismatch (5 µm @ 5 Hz, mode + noise + neighbouring set): (linear, compensated).
    pub realistic: (f64, f64),
    #[serde(skip)]
    /// The PRBS compensated with the 5.0 µm @ 5.0 Hz set (the mismatch case):
    /// (error µm, reduction %).
    pub prbs_with_5um_set: (f64, f64),
}

/// Named traces for the figures and CSV files.
pub type NamedTraces = Vec<(String, Trace)>;
/// `(t s, max |e| µm)` per period.
pub type ErrorSeries = Vec<(f64, f64)>;

/// Table II (and the traces of row 2 and the PRBS for the figures).
pub fn table2(blend: f64) -> Result<(Vec<Table2Row>, NamedTraces), String> {
    let mut rows = Vec::new();
    let mut traces = Vec::new();
    for (i, s) in TABLE_I.iter().enumerate() {
        let p = params(i)?;
        let r = reference(i, blend)?;
        let k = ls_gain(p, &r, s.k);
        let (lin, tr_lin) = linear_error(p, &r, k);
        let (matched, _) = compensated_error(p, p, &r);
        let j = neighbour(i);
        let (mis, tr_comp) = compensated_error(p, params(j)?, &r);
        let (pl, pc) = PAPER_TABLE2.get(i).copied().unwrap_or((f64::NAN, f64::NAN));
        if i == 2 || i == 4 {
            let tag = if i == 2 { "tri5um5hz" } else { "prbs" };
            traces.push((format!("{tag}_linear"), tr_lin));
            traces.push((format!("{tag}_compensated"), tr_comp));
        }
        rows.push(Table2Row {
            reference: s.name.to_string(),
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

/// Table III.
pub fn table3() -> Result<Vec<Table3Row>, String> {
    PAPER_TABLE3
        .iter()
        .map(|&(i, j, paper)| {
            let r = reference(i, BLEND_FRACTION)?;
            let (e, _) = compensated_error(params(i)?, params(j)?, &r);
            Ok(Table3Row {
                case: format!(
                    "{} using parameters of {}",
                    TABLE_I[i].name, TABLE_I[j].name
                ),
                paper_um: paper,
                ours_um: e,
            })
        })
        .collect()
}

/// Table I gains: closed form (at the smoothed peak) and least squares.
pub fn k_rows(blend: f64) -> Result<Vec<KRow>, String> {
    (0..4)
        .map(|i| {
            let s = &TABLE_I[i];
            let p = params(i)?;
            let peak = s.amplitude_um * (1.0 - 1.5 * blend);
            let cf = extremal_gain(p.coefficients(), peak).ok_or("no closed-form gain")?;
            let r = reference(i, blend)?;
            Ok(KRow {
                reference: s.name.to_string(),
                paper: s.k,
                closed_form: cf,
                least_squares: ls_gain(p, &r, s.k),
                online: online_gain(i, blend)?,
            })
        })
        .collect()
}

/// Identification run: linear feed-forward of row `row`'s reference on its plant for
/// `seconds`, RLS with `lambda`; returns the per-period `(t, max rel error, θ̂)`.
pub fn identify(
    row: usize,
    lambda: f64,
    seconds: f64,
    noise: Option<f64>,
) -> Result<Vec<(f64, f64, [f64; 3])>, String> {
    let p = params(row)?;
    let r = reference(row, BLEND_FRACTION)?;
    let mut plant = HysteresisPlant::new(p);
    if let Some(s) = noise {
        plant = plant.with_noise(s, 0x5eed);
    }
    let mut c = FfController::new(Feedforward::Linear { k: TABLE_I[row].k });
    c.id = Some(Identifier::new(lambda)?);
    let periods = (seconds * FS_HZ / r.len() as f64).ceil() as usize;
    let mut out = Vec::with_capacity(periods);
    for n in 0..periods {
        // one period per call; plant and controller keep their state between calls
        let _ = simulate(&mut plant, &mut c, 1, |k, v| v[0] = r.at(k), r.len(), TS);
        let th = c.id.as_ref().map_or([0.0; 3], |i| i.rls.theta());
        out.push((
            (n + 1) as f64 * r.len() as f64 * TS,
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

/// Identification results (noise-free and with 5 nm noise, 60 s each).
pub fn identification() -> Result<IdentificationResult, String> {
    let clean = identify(2, ID_LAMBDA, 60.0, None)?;
    let series: Vec<(f64, f64)> = clean.iter().map(|(t, e, _)| (*t, *e)).collect();
    let noisy = identify(2, ID_LAMBDA, 60.0, Some(NOISE_UM))?;
    let tail: Vec<&[f64; 3]> = noisy
        .iter()
        .filter(|(t, _, _)| *t > 50.0)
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
        time_to_1pct_s: settle_time(&series, 0.01),
        final_rel_error: series.last().map_or(f64::NAN, |s| s.1),
        final_rel_error_noise: params(2)?.max_rel_error(mean),
    })
}

/// Forgetting factor of the adaptive loop, 1/s (the fastest of the range 0.05–0.2 in which
/// the covariance does not run into its bound: tracking speed is what the adaptive loop needs).
pub const ADAPTIVE_LAMBDA: f64 = 0.2;
/// Adaptive loop length before the switch, s.
pub const ADAPTIVE_SWITCH_S: f64 = 40.0;
/// Adaptive loop length after the switch, s.
pub const ADAPTIVE_AFTER_S: f64 = 40.0;

/// The adaptive loop: 5 µm @ 5 Hz triangle, plant with the 2.5 µm set switching to the 7.5 µm
/// set at [`ADAPTIVE_SWITCH_S`]; identification and compensator from the generic start.
/// Returns the result and the per-period `(t, max |e|)`.
pub fn adaptive() -> Result<(AdaptiveResult, ErrorSeries), String> {
    let r = reference(2, BLEND_FRACTION)?;
    let mut plant = HysteresisPlant::new(params(0)?);
    let [a, b, g] = ID_THETA0;
    let start = ChCoefficients::from_ch(a, b, g).map_err(|e| e.to_string())?;
    let mut c = FfController::new(Feedforward::Compensated(HysteresisCompensator::new(
        start, 0.0,
    )));
    c.id = Some(Identifier::new(ADAPTIVE_LAMBDA)?);
    c.adapt = true;
    let per = r.len() as f64 * TS;
    let n_before = (ADAPTIVE_SWITCH_S / per).round() as usize;
    let n_after = (ADAPTIVE_AFTER_S / per).round() as usize;
    let mut series = Vec::new();
    for n in 0..n_before + n_after {
        if n == n_before {
            plant.switch_params(params(3)?);
        }
        let tr = simulate(&mut plant, &mut c, 1, |k, v| v[0] = r.at(k), r.len(), TS);
        series.push(((n + 1) as f64 * per, last_max_abs_error(&tr, r.len())));
    }
    let after: Vec<(f64, f64)> = series
        .iter()
        .skip(n_before)
        .map(|(t, e)| (t - ADAPTIVE_SWITCH_S, *e))
        .collect();
    // the first period after the switch starts at 0 s: report time from the switch
    let rec = settle_time(&after, 0.01).map(|t| t - per);
    Ok((
        AdaptiveResult {
            recovery_time_s: rec,
            final_error_um: series.last().map_or(f64::NAN, |s| s.1),
        },
        series,
    ))
}

/// Realistic mismatch: 5 µm @ 5 Hz on the 5 µm set with the mechanical mode and 5 nm noise,
/// linear feed-forward vs compensation with the neighbouring set; errors on the noise-free
/// displacement (µm).
pub fn realistic() -> Result<(f64, f64), String> {
    let i = 2;
    let r = reference(i, BLEND_FRACTION)?;
    let p = params(i)?;
    let k = ls_gain(p, &r, TABLE_I[i].k);
    let true_err = |ff: Feedforward| -> Result<f64, String> {
        let mut plant = HysteresisPlant::new(p)
            .with_mode()?
            .with_noise(NOISE_UM, 11);
        plant.log_true = Some(Vec::with_capacity(STATIONARY_PERIODS * r.len()));
        let mut c = FfController::new(ff);
        let tr = run(&mut plant, &mut c, &r, STATIONARY_PERIODS);
        let x_true = plant.log_true.unwrap_or_default();
        // x_true[k] is the displacement after the command of tick k: compare with r(k)
        let n = r.len();
        let start = tr.len().saturating_sub(n);
        Ok((start..tr.len())
            .filter_map(|k| Some((tr.r[0][k] - x_true.get(k)?).abs()))
            .fold(0.0, f64::max))
    };
    let comp = HysteresisCompensator::new(params(neighbour(i))?.coefficients(), 0.0);
    Ok((
        true_err(Feedforward::Linear { k })?,
        true_err(Feedforward::Compensated(comp))?,
    ))
}

/// The PRBS row compensated with Table I set `j`: (stationary max error µm, reduction % against
/// linear feed-forward).
pub fn prbs_with_set(j: usize) -> Result<(f64, f64), String> {
    let p = params(4)?;
    let r = reference(4, BLEND_FRACTION)?;
    let (lin, _) = linear_error(p, &r, ls_gain(p, &r, TABLE_I[4].k));
    let (e, _) = compensated_error(p, params(j)?, &r);
    Ok((e, 100.0 * (1.0 - e / lin)))
}

/// Computes the whole report (and the traces for the figures).
pub fn reproduce() -> Result<(Report, NamedTraces, ErrorSeries), String> {
    let (t2, traces) = table2(BLEND_FRACTION)?;
    let (adaptive, series) = adaptive()?;
    Ok((
        Report {
            table2: t2,
            table3: table3()?,
            k_closed_form: k_rows(BLEND_FRACTION)?,
            identification: identification()?,
            adaptive,
            realistic: realistic()?,
            prbs_with_5um_set: prbs_with_set(2)?,
        },
        traces,
        series,
    ))
}

/// The human-readable report.
pub fn render(r: &Report) -> String {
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
    .title("Table II: maximum stationary error [um] (50 kHz, RK3)");
    for row in &r.table2 {
        t.row([
            row.reference.clone(),
            num(row.paper_linear_um, 2),
            num(row.linear_um, 3),
            num(row.paper_compensated_um, 3),
            format!("{:.1e}", row.compensated_matched_um),
            num(row.compensated_mismatch_um, 3),
            TABLE_I[row.mismatch_set].name.to_string(),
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
    let mut t = Table::new(["quantity", "issue target", "ours"])
        .title("Appendix A identification (5 um @ 5 Hz, lambda = 0.1/s) and adaptive loop");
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
    t.row([
        "final rel. error (bias), 5 nm noise".to_string(),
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
    t.row([
        "PRBS compensated with the 5.0 um @ 5.0 Hz set: error [um] / reduction [%]".to_string(),
        "0.30 / 59 (paper)".into(),
        format!(
            "{} / {}",
            num(r.prbs_with_5um_set.0, 3),
            num(r.prbs_with_5um_set.1, 1)
        ),
    ]);
    t.row([
        "realistic (1.5 kHz mode, 5 nm noise): linear / compensated [um]".to_string(),
        "-".into(),
        format!("{} / {}", num(r.realistic.0, 3), num(r.realistic.1, 3)),
    ]);
    out.push('\n');
    out.push_str(&t.render());
    out
}

/// Registry entry point.
pub fn run_reproduction(out: Option<&std::path::Path>) -> Result<ReproductionOutput, String> {
    let (r, traces, series) = reproduce()?;
    let json = serde_json::to_value(&r).map_err(|e| format!("JSON serialization failed: {e}"))?;
    let mut text = render(&r);
    if let Some(dir) = out {
        let files = output::write(dir, &traces, &series)?;
        text.push_str(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    Ok(ReproductionOutput { json, text })
}
