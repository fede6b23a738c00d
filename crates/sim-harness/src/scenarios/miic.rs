//! `nanoservo reproduce miic`: the MIIC paper (Feng, Ling, Ming, Xiao, 2017) — the coupled
//! parallel piezo stage of eq. (24) with the coupling preset
//! [`diso_plant::presets::miic::PRIMARY`], the baseline feedback of eq. (25), the DFDC of eqs.
//! (14)–(23) designed from a simulated two-run PRBS experiment (Fig. 3), and MIIC (eq. 12)
//! on the closed loop; the four configurations of Section "Experimental results":
//!
//! * **C1** open loop: `u = r / P(0)` (DC-calibrated; eq. (24)'s DC gain 0.841 would
//!   otherwise dominate every C1 error by a 16 % scale error the paper's C1 rows do not show),
//! * **C2** feedback `C` per axis,
//! * **C3** feedback + MIIC (both axes),
//! * **C4** feedback + MIIC + DFDC, the decoupler run in the **period-preview** form
//!   ([`ilc::FirDecoupler::period_preview`]); the causal form (`c4_causal`) is reported beside
//!   it for Table 1.
//!
//! Every run: 10 kHz, exact ZOH plant, 2 nm rms Gaussian sensor noise from a seeded
//! generator on both measurements (fed back, learned from, and in the reported error
//! `r − y_measured`, as in an experiment). A trial starts from rest, runs whole periods for
//! at least [`WARMUP_S`] s, then records two periods; RMS and MAX are over the last period.
//! MIIC runs [`N_ITER`] updates (11 trials, iteration 0 = the feedback-only loop); the tables
//! report the last trial.
//!
//! Trajectories (the paper gives their ranges and periods, not their shapes; decisions):
//! * Table 1: `r_x = 0`, `r_y` a triangle of 20 µm peak-to-peak at 1, 25, 50 Hz;
//! * raster (Table 2): `x` a triangle of 27.75 µm p-p with one cycle per period (slow axis),
//!   `y` a triangle of 20 µm p-p with [`RASTER_LINES`] cycles per period (fast axis; the
//!   paper: "the input of y axis is a triangle signal that contains higher frequency
//!   components"). [`RASTER_LINES`] = 4 is even: the y triangle's harmonics are then the
//!   *even* harmonics of the period, where the symmetric x triangle has no energy, so eq.
//!   (12) sets `u_ffx = 0` there and MIIC cannot act on the coupling — the mechanism the
//!   paper gives for C3's large x error. With an odd count the y harmonics fall on x's
//!   (nonzero) odd harmonics and, in this linear simulation, MIIC's x axis learns the
//!   coupling away as well (C3 ≈ C4; first run, 5 lines: 3.7 nm for both at 0.112 s);
//!   [`raster_trajectory_lines`] exposes the choice;
//! * star (Table 3): a pentagram (five-pointed star polygon) of circumradius 10 µm, traced
//!   at constant speed, one star per period; its x range is `2·10·sin 72° = 19.02 µm`, the
//!   paper's "x axis scan range 19.02 µm".

mod figures;

use super::ReproductionOutput;
use crate::report::{num, Table};
use crate::sim::{simulate, Controller, Plant};
use afc_core::playback::{Playback, PlaybackState};
use afc_core::{FrequencyResponse, IirState};
use diso_plant::presets::miic::{
    self as preset, CoupledStage, CoupledStageSim, PartialFractionZoh,
};
use diso_plant::ContinuousResponse;
use ilc::design::{dfdc, feedback, miic, prbs};
use ilc::{AxisLoop, DecouplerState, FirDecoupler, DFDC_TAPS};
use serde_json::{json, Map, Value};

/// Sample time, s (10 kHz).
pub const TS: f64 = preset::TS;
/// Sample rate, Hz.
pub const FS: f64 = 1.0 / TS;
/// Sensor noise rms, µm (2 nm).
pub const NOISE_RMS_UM: f64 = 2e-3;
/// Seed of the noise generator.
pub const SEED: u64 = 0x6d69_6963_2017;
/// MIIC updates per configuration (trials 0..=N_ITER).
pub const N_ITER: usize = 10;
/// Minimum settling time before the two recorded periods, s.
pub const WARMUP_S: f64 = 2.0;
/// Fast-axis lines (triangle cycles of y) per raster period.
pub const RASTER_LINES: usize = 4;
/// Longest period (samples): the 1 Hz / 1 s cases.
pub const MAX_PERIOD: usize = 10_000;
/// PRBS of the DFDC experiment: bits (period 4095), amplitude V, settle + averaged periods.
pub const PRBS_BITS: u32 = 12;
/// PRBS amplitude, V.
pub const PRBS_AMPLITUDE_V: f64 = 2.0;
/// PRBS periods averaged per run (after one settling period).
pub const PRBS_PERIODS: usize = 4;
/// Convergence criterion of the issue: RMS change below 5 % between iterations.
pub const CONVERGED_REL_CHANGE: f64 = 0.05;

/// Table 1 frequencies, Hz.
pub const TABLE1_HZ: [f64; 3] = [1.0, 25.0, 50.0];
/// Table 2 periods, s.
pub const RASTER_PERIODS_S: [f64; 4] = [0.7, 0.28, 0.14, 0.112];
/// Table 3 periods, s.
pub const STAR_PERIODS_S: [f64; 4] = [1.0, 0.1, 0.04, 0.03];

/// Paper Table 1 (x-axis cross-coupling error, nm): `[config][freq] = (rms, max)`.
pub const PAPER_TABLE1: [[(f64, f64); 3]; 4] = [
    [(6.156, 19.7762), (39.479, 80.539), (50.024, 108.179)],
    [(2.204, 8.067), (22.545, 50.812), (37.725, 72.789)],
    [(2.238, 7.973), (30.895, 80.101), (51.952, 108.129)],
    [(2.052, 8.089), (8.915, 18.452), (16.741, 29.685)],
];
/// Paper Table 2 (raster, nm): `[axis][config][period] = (rms, max)`.
pub const PAPER_TABLE2: [[[(f64, f64); 4]; 4]; 2] = [
    [
        [
            (498.28, 820.65),
            (886.00, 1499.30),
            (1409.50, 2416.61),
            (1649.95, 2886.92),
        ],
        [
            (197.83, 327.68),
            (486.34, 760.16),
            (893.44, 1517.12),
            (1095.40, 1899.12),
        ],
        [
            (13.69, 49.53),
            (30.74, 107.60),
            (52.79, 158.32),
            (229.66, 428.01),
        ],
        [
            (11.23, 35.55),
            (17.46, 100.49),
            (25.32, 209.55),
            (29.35, 243.65),
        ],
    ],
    [
        [
            (1424.1, 2357.12),
            (3209.41, 4859.92),
            (5496.82, 8853.21),
            (6409.44, 11140.10),
        ],
        [
            (1182.91, 1493.12),
            (2789.01, 3712.32),
            (4927.02, 7270.04),
            (5812.52, 9269.71),
        ],
        [
            (12.02, 38.08),
            (11.7034, 36.28),
            (25.28, 49.58),
            (23.40, 55.24),
        ],
        [
            (11.94, 37.64),
            (10.33, 24.08),
            (21.31, 49.40),
            (23.14, 56.16),
        ],
    ],
];
/// Paper Table 3 (star, nm): `[axis][config][period] = (rms, max)`.
pub const PAPER_TABLE3: [[[(f64, f64); 4]; 4]; 2] = [
    [
        [
            (377.67, 785.32),
            (2329.12, 4317.91),
            (4416.31, 8106.52),
            (5360.21, 9251.12),
        ],
        [
            (186.05, 310.60),
            (1639.41, 2643.72),
            (3236.51, 5842.41),
            (4113.83, 7438.43),
        ],
        [
            (11.36, 36.56),
            (16.38, 37.93),
            (72.99, 168.40),
            (109.81, 172.42),
        ],
        [
            (10.32, 28.97),
            (16.24, 27.78),
            (27.79, 70.93),
            (24.89, 41.05),
        ],
    ],
    [
        [
            (397.20, 1034.81),
            (2459.21, 5823.83),
            (5179.94, 13298.01),
            (6596.81, 15884.11),
        ],
        [
            (186.51, 389.67),
            (1695.21, 3656.41),
            (3733.24, 9204.51),
            (4745.51, 11351.11),
        ],
        [
            (13.79, 40.17),
            (26.65, 66.56),
            (89.71, 203.96),
            (104.16, 169.10),
        ],
        [
            (11.32, 37.78),
            (25.56, 54.13),
            (38.82, 134.08),
            (39.03, 89.70),
        ],
    ],
];
/// Paper Fig. 7: closed-loop bandwidth, Hz.
pub const PAPER_BANDWIDTH_HZ: f64 = 40.3;

type Decoupler = FirDecoupler<f64, DFDC_TAPS, MAX_PERIOD>;
type DecState = DecouplerState<f64, DFDC_TAPS, MAX_PERIOD>;
type Table1d = Playback<f64, MAX_PERIOD>;

/// A configuration of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Config {
    /// Open loop, `u = r/P(0)`.
    C1,
    /// Feedback only.
    C2,
    /// Feedback + MIIC.
    C3,
    /// Feedback + MIIC + DFDC (period preview).
    C4,
    /// Feedback + MIIC + DFDC run causally (eq. 23 as printed: `z^{−M/2} D`).
    C4Causal,
}

impl Config {
    /// JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Self::C1 => "c1",
            Self::C2 => "c2",
            Self::C3 => "c3",
            Self::C4 => "c4",
            Self::C4Causal => "c4_causal",
        }
    }
    fn learns(self) -> bool {
        matches!(self, Self::C3 | Self::C4 | Self::C4Causal)
    }
}

/// One period of a two-axis trajectory, µm.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// `r_x(k)`, `k < P`.
    pub x: Vec<f64>,
    /// `r_y(k)`.
    pub y: Vec<f64>,
}

impl Trajectory {
    /// Period `P`, samples.
    pub fn period(&self) -> usize {
        self.x.len()
    }
}

/// Triangle of unit amplitude at phase `φ ∈ [0, 1)`, starting at 0 and rising.
fn tri(phi: f64) -> f64 {
    let p = phi - phi.floor();
    if p < 0.25 {
        4.0 * p
    } else if p < 0.75 {
        2.0 - 4.0 * p
    } else {
        4.0 * p - 4.0
    }
}

fn samples(period_s: f64) -> usize {
    (period_s * FS).round() as usize
}

/// Table 1: `r_x = 0`, `r_y` a 20 µm p-p triangle at `f_hz`.
pub fn table1_trajectory(f_hz: f64) -> Trajectory {
    let p = samples(1.0 / f_hz);
    Trajectory {
        x: vec![0.0; p],
        y: (0..p).map(|k| 10.0 * tri(k as f64 / p as f64)).collect(),
    }
}

/// Raster (Table 2): x slow triangle 27.75 µm p-p, y fast triangle 20 µm p-p,
/// [`RASTER_LINES`] cycles per period.
pub fn raster_trajectory(period_s: f64) -> Trajectory {
    raster_trajectory_lines(period_s, RASTER_LINES)
}

/// Raster with `lines` fast-axis triangle cycles per period (see the module docs).
pub fn raster_trajectory_lines(period_s: f64, lines: usize) -> Trajectory {
    let p = samples(period_s);
    Trajectory {
        x: (0..p).map(|k| 13.875 * tri(k as f64 / p as f64)).collect(),
        y: (0..p)
            .map(|k| 10.0 * tri(lines as f64 * k as f64 / p as f64))
            .collect(),
    }
}

/// Star (Table 3): pentagram of circumradius 10 µm, vertices at 90° + j·144°, constant speed.
pub fn star_trajectory(period_s: f64) -> Trajectory {
    let p = samples(period_s);
    let vertex = |j: usize| {
        let a = (90.0 + 144.0 * j as f64).to_radians();
        (10.0 * a.cos(), 10.0 * a.sin())
    };
    let (mut x, mut y) = (Vec::with_capacity(p), Vec::with_capacity(p));
    for k in 0..p {
        let s = 5.0 * k as f64 / p as f64;
        let j = s.floor() as usize;
        let f = s - j as f64;
        let (a, b) = (vertex(j), vertex(j + 1));
        x.push(a.0 + f * (b.0 - a.0));
        y.push(a.1 + f * (b.1 - a.1));
    }
    Trajectory { x, y }
}

/// splitmix64 + Box–Muller: reproducible Gaussian noise without a dependency.
struct Gauss(u64);

impl Gauss {
    fn next_u01(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn vec(&mut self, n: usize, sigma: f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(n + 1);
        while v.len() < n {
            let (u1, u2) = (self.next_u01(), self.next_u01());
            let r = (-2.0 * u1.ln()).sqrt() * sigma;
            let a = core::f64::consts::TAU * u2;
            v.push(r * a.cos());
            v.push(r * a.sin());
        }
        v.truncate(n);
        v
    }
}

/// The stage with 2 nm measurement noise as a 2-input, 2-output [`Plant`].
struct NoisyStage {
    sim: CoupledStageSim,
    noise: [Vec<f64>; 2],
    k: usize,
}

impl NoisyStage {
    fn new(stage: &CoupledStage, n: usize, seed: u64) -> Self {
        let mut g = Gauss(seed);
        let nx = g.vec(n, NOISE_RMS_UM);
        let ny = g.vec(n, NOISE_RMS_UM);
        Self {
            sim: CoupledStageSim::new(stage.clone()),
            noise: [nx, ny],
            k: 0,
        }
    }
}

impl Plant for NoisyStage {
    fn inputs(&self) -> usize {
        2
    }
    fn outputs(&self) -> usize {
        2
    }
    fn output(&self, y: &mut [f64]) {
        let o = self.sim.output();
        for (i, yi) in y.iter_mut().enumerate().take(2) {
            *yi = o[i] + self.noise[i].get(self.k).copied().unwrap_or(0.0);
        }
    }
    fn update(&mut self, u: &[f64]) {
        self.sim.update([u[0], u[1]]);
        self.k += 1;
    }
}

/// The designed decouplers (taps of `D_x`, `D_y`).
#[derive(Clone, Debug, PartialEq)]
pub struct DfdcDesign {
    /// `D_x,fir` taps (≈ `z^{−M/2} P_xy/P_xx`).
    pub taps_x: [f64; DFDC_TAPS],
    /// `D_y,fir` taps (≈ `z^{−M/2} P_yx/P_yy`).
    pub taps_y: [f64; DFDC_TAPS],
}

/// The loop of one configuration (both axes), run-time blocks only.
struct Loop {
    config: Config,
    dc_inv: f64,
    axes: AxisLoop<f64>,
    c_state: [IirState<f64, 3>; 2],
    ff: [Box<Table1d>; 2],
    ff_state: [PlaybackState; 2],
    dec: Option<[Box<Decoupler>; 2]>,
    dec_state: [Box<DecState>; 2],
}

impl Controller for Loop {
    fn errors(&self) -> usize {
        2
    }
    fn step(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        e[0] = r[0] - y[0];
        e[1] = r[1] - y[1];
        if self.config == Config::C1 {
            u[0] = r[0] * self.dc_inv;
            u[1] = r[1] * self.dc_inv;
            return;
        }
        let mut v = [0.0; 2];
        for i in 0..2 {
            let uff = if self.config.learns() {
                self.ff[i].next(&mut self.ff_state[i])
            } else {
                r[i]
            };
            v[i] = self.axes.tick(&mut self.c_state[i], uff, y[i], 0.0).v;
        }
        let df = match &self.dec {
            Some([dx, dy]) => [
                dx.process(&mut self.dec_state[0], v[1]),
                dy.process(&mut self.dec_state[1], v[0]),
            ],
            None => [0.0; 2],
        };
        u[0] = v[0] - df[0];
        u[1] = v[1] - df[1];
    }
}

/// What one trial leaves: measured outputs over the two recorded periods and the error
/// over the last period, per axis.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRecord {
    /// Measured `y_i` over the last two periods (µm).
    pub y2: [Vec<f64>; 2],
    /// `e_i = r_i − y_i` over the last period (µm).
    pub e: [Vec<f64>; 2],
}

impl TrialRecord {
    /// RMS of axis `i`'s error, nm.
    pub fn rms_nm(&self, i: usize) -> f64 {
        let e = &self.e[i];
        1e3 * (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
    }
    /// MAX |error| of axis `i`, nm.
    pub fn max_nm(&self, i: usize) -> f64 {
        1e3 * self.e[i].iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    }
}

fn warmup_periods(p: usize) -> usize {
    samples(WARMUP_S).div_ceil(p).max(1)
}

/// One trial of `config` on `traj` with the loop references `ff` (one period each; ignored
/// for C1/C2) and the decouplers of `dfdc` (C4 forms only).
pub fn trial(
    stage: &CoupledStage,
    traj: &Trajectory,
    config: Config,
    ff: &[Vec<f64>; 2],
    dfdc: Option<&DfdcDesign>,
    seed: u64,
) -> Result<TrialRecord, String> {
    let p = traj.period();
    let n_warm = warmup_periods(p);
    let n = (n_warm + 2) * p;
    let c = feedback::controller_iir::<f64>(TS).map_err(|e| e.to_string())?;
    let table = |v: &[f64]| Table1d::new(v).map(Box::new).map_err(|e| e.to_string());
    let dec = match (config, dfdc) {
        (Config::C4 | Config::C4Causal, Some(d)) => {
            let mk = |t: [f64; DFDC_TAPS]| {
                if config == Config::C4 {
                    Decoupler::period_preview(t, p)
                } else {
                    Decoupler::causal(t)
                }
                .map(Box::new)
                .map_err(|e| e.to_string())
            };
            Some([mk(d.taps_x)?, mk(d.taps_y)?])
        }
        (Config::C4 | Config::C4Causal, None) => return Err("C4 needs a DFDC design".into()),
        _ => None,
    };
    let mut lp = Loop {
        config,
        dc_inv: 1.0 / preset::pxx().response_jw(0.0).re,
        axes: AxisLoop::new(c),
        c_state: [IirState::default(); 2],
        ff: [table(&ff[0])?, table(&ff[1])?],
        ff_state: [PlaybackState::default(); 2],
        dec,
        dec_state: [Box::default(), Box::default()],
    };
    let mut plant = NoisyStage::new(stage, n, seed);
    let tr = simulate(
        &mut plant,
        &mut lp,
        2,
        |k, r| {
            r[0] = traj.x[k % p];
            r[1] = traj.y[k % p];
        },
        n,
        TS,
    );
    let last2 = n_warm * p;
    let last = (n_warm + 1) * p;
    Ok(TrialRecord {
        y2: [tr.y[0][last2..].to_vec(), tr.y[1][last2..].to_vec()],
        e: [tr.e[0][last..].to_vec(), tr.e[1][last..].to_vec()],
    })
}

/// One configuration on one trajectory: the trial records (1 for C1/C2, `N_ITER + 1` for
/// the learning configurations) and the RMS history.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigRun {
    /// The configuration.
    pub config: Config,
    /// Per trial, per axis: (RMS nm, MAX nm).
    pub history: Vec<[(f64, f64); 2]>,
    /// The last trial.
    pub last: TrialRecord,
    /// Iterations to convergence (first `k ≥ 1` whose RMS change, both axes, is below 5 %),
    /// `None` if not reached or not learning.
    pub converged_at: Option<usize>,
}

/// Noise seed of trial `it` of case `tag`: the same for every configuration (common random
/// numbers), so configurations are compared on identical noise and C3's iteration 0 is
/// exactly the C2 run.
fn seed_of(tag: u64, it: usize) -> u64 {
    SEED ^ tag.wrapping_mul(0x1000_0000_01b3) ^ ((it as u64) << 20)
}

/// Runs `config` on `traj` (MIIC iterations for the learning configurations).
pub fn run_config(
    stage: &CoupledStage,
    traj: &Trajectory,
    config: Config,
    dfdc: Option<&DfdcDesign>,
    tag: u64,
) -> Result<ConfigRun, String> {
    let cfg = miic::MiicConfig::new(FS, NOISE_RMS_UM);
    let refs = [traj.x.clone(), traj.y.clone()];
    let mut ff = [miic::initial(&cfg, &refs[0]), miic::initial(&cfg, &refs[1])];
    let trials = if config.learns() { N_ITER + 1 } else { 1 };
    let mut history = Vec::with_capacity(trials);
    let mut last = None;
    for it in 0..trials {
        let rec = trial(stage, traj, config, &ff, dfdc, seed_of(tag, it))?;
        history.push([
            (rec.rms_nm(0), rec.max_nm(0)),
            (rec.rms_nm(1), rec.max_nm(1)),
        ]);
        if it + 1 < trials {
            for i in 0..2 {
                let u2: Vec<f64> = ff[i].iter().chain(&ff[i]).copied().collect();
                ff[i] = miic::update(&cfg, &refs[i], &u2, &rec.y2[i])
                    .map_err(|e| e.to_string())?
                    .u_ff;
            }
        }
        last = Some(rec);
    }
    let converged_at = if config.learns() {
        (1..history.len()).find(|&k| {
            (0..2).all(|i| {
                let (a, b) = (history[k - 1][i].0, history[k][i].0);
                (b - a).abs() < CONVERGED_REL_CHANGE * a
            })
        })
    } else {
        None
    };
    Ok(ConfigRun {
        config,
        history,
        last: last.ok_or("no trial ran")?,
        converged_at,
    })
}

/// The DFDC experiment (Fig. 3) and design, with its accuracy against the true decoupler.
#[derive(Clone, Debug, PartialEq)]
pub struct DfdcResult {
    /// The taps.
    pub design: DfdcDesign,
    /// Largest `|20 log10 |H_fir e^{jωTM/2}| − 20 log10 |D(jω)||` over 1–500 Hz, dB, per axis.
    pub max_error_db: [f64; 2],
    /// Largest phase error over 1–500 Hz, degrees, per axis.
    pub max_phase_error_deg: [f64; 2],
}

/// Frequencies of the DFDC accuracy check: 1–500 Hz, 200 log-spaced points.
pub fn dfdc_check_freqs() -> Vec<f64> {
    (0..200)
        .map(|i| 10f64.powf(i as f64 / 199.0 * 500f64.log10()))
        .collect()
}

/// Runs the two-run PRBS experiment on `stage` (open loop, noisy measurements) and designs
/// both 60-tap decouplers.
pub fn design_dfdc(stage: &CoupledStage, seed: u64) -> Result<DfdcResult, String> {
    let s = prbs::mls(PRBS_BITS, PRBS_AMPLITUDE_V).map_err(|e| e.to_string())?;
    let l = s.len();
    let n = (1 + PRBS_PERIODS) * l;
    struct Inject<'a> {
        s: &'a [f64],
        axis: usize,
        k: usize,
    }
    impl Controller for Inject<'_> {
        fn errors(&self) -> usize {
            0
        }
        fn step(&mut self, _r: &[f64], _y: &[f64], _e: &mut [f64], u: &mut [f64]) {
            u[0] = 0.0;
            u[1] = 0.0;
            u[self.axis] = self.s[self.k % self.s.len()];
            self.k += 1;
        }
    }
    let mut outs = Vec::new();
    for (run, axis) in [(0u64, 0usize), (1, 1)] {
        let mut plant = NoisyStage::new(stage, n, seed ^ (run + 1).wrapping_mul(0x9e37));
        let mut inj = Inject { s: &s, axis, k: 0 };
        let tr = simulate(&mut plant, &mut inj, 0, |_, _| {}, n, TS);
        let avg = |i: usize| dfdc::synchronous_average(&tr.y[i], l, 1, PRBS_PERIODS);
        outs.push([
            avg(0).map_err(|e| e.to_string())?,
            avg(1).map_err(|e| e.to_string())?,
        ]);
    }
    let [x_out1, y_out1] = &outs[0];
    let [x_out2, y_out2] = &outs[1];
    let dx = dfdc::decoupler_etfe(x_out1, &s, x_out2, &s).map_err(|e| e.to_string())?;
    let dy = dfdc::decoupler_etfe(y_out2, &s, y_out1, &s).map_err(|e| e.to_string())?;
    let taps_x = dfdc::windowed_fir::<DFDC_TAPS>(&dx).map_err(|e| e.to_string())?;
    let taps_y = dfdc::windowed_fir::<DFDC_TAPS>(&dy).map_err(|e| e.to_string())?;
    let mut max_error_db = [0.0; 2];
    let mut max_phase_error_deg = [0.0; 2];
    for (i, (taps, c)) in [(&taps_x, stage.preset.xy), (&taps_y, stage.preset.yx)]
        .into_iter()
        .enumerate()
    {
        let fir = afc_core::Fir::new(*taps).map_err(|e| e.to_string())?;
        for f in dfdc_check_freqs() {
            let w = core::f64::consts::TAU * f;
            let h = fir.freq_response(w * TS)
                * afc_core::Complex::from_polar(1.0, w * TS * (DFDC_TAPS / 2) as f64);
            let d = c.decoupler_jw(w);
            let ratio = h / d;
            max_error_db[i] = f64::max(max_error_db[i], (20.0 * ratio.norm().log10()).abs());
            max_phase_error_deg[i] =
                f64::max(max_phase_error_deg[i], ratio.arg().to_degrees().abs());
        }
    }
    Ok(DfdcResult {
        design: DfdcDesign { taps_x, taps_y },
        max_error_db,
        max_phase_error_deg,
    })
}

/// Closed-loop bandwidth and phase margin of one axis (Fig. 7).
pub fn bandwidth_and_margin() -> Result<(f64, f64), String> {
    let p = PartialFractionZoh::new(&preset::pxx(), TS).map_err(|e| e.to_string())?;
    let c = feedback::controller_iir::<f64>(TS).map_err(|e| e.to_string())?;
    let l = afc_core::frequency::Series(&p, &c);
    let bw = feedback::bandwidth_hz(&feedback::Complementary(&l), FS)
        .ok_or("closed loop has no -3 dB point below Nyquist")?;
    let pm = diso_plant::analysis::margins(&l, FS).phase_margin_deg;
    Ok((bw, pm))
}

/// One trajectory case with all its configuration runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case label (`1hz`, `0.7`, …).
    pub key: String,
    /// The trajectory.
    pub traj: Trajectory,
    /// The runs, in the order C1, C2, C3, C4 (then C4 causal for Table 1).
    pub runs: Vec<ConfigRun>,
}

impl Case {
    /// The run of `config`.
    pub fn run(&self, config: Config) -> Option<&ConfigRun> {
        self.runs.iter().find(|r| r.config == config)
    }
}

/// Everything the reproduction computes.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// Closed-loop −3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Phase margin of one axis, degrees.
    pub phase_margin_deg: f64,
    /// DFDC design and accuracy.
    pub dfdc: DfdcResult,
    /// Table 1 cases.
    pub table1: Vec<Case>,
    /// Raster cases.
    pub raster: Vec<Case>,
    /// Star cases.
    pub star: Vec<Case>,
}

impl Results {
    /// Largest iteration-to-convergence count over every learning run (`None` if one never
    /// converged within [`N_ITER`]).
    pub fn miic_iterations(&self) -> Option<usize> {
        let mut worst = 0;
        for case in self.table1.iter().chain(&self.raster).chain(&self.star) {
            for r in case.runs.iter().filter(|r| r.config.learns()) {
                worst = worst.max(r.converged_at?);
            }
        }
        Some(worst)
    }
}

fn run_case(
    stage: &CoupledStage,
    key: String,
    traj: Trajectory,
    configs: &[Config],
    dfdc: &DfdcDesign,
    tag: u64,
) -> Result<Case, String> {
    let runs = configs
        .iter()
        .map(|&c| run_config(stage, &traj, c, Some(dfdc), tag))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Case { key, traj, runs })
}

/// Runs the whole reproduction (a few seconds in release).
pub fn reproduce() -> Result<Results, String> {
    let stage = CoupledStage::new(preset::PRIMARY, TS).map_err(|e| e.to_string())?;
    let (bandwidth_hz, phase_margin_deg) = bandwidth_and_margin()?;
    let dfdc = design_dfdc(&stage, SEED)?;
    let all = [Config::C1, Config::C2, Config::C3, Config::C4];
    let t1 = [
        Config::C1,
        Config::C2,
        Config::C3,
        Config::C4,
        Config::C4Causal,
    ];
    let mut table1 = Vec::new();
    for (i, f) in TABLE1_HZ.iter().enumerate() {
        table1.push(run_case(
            &stage,
            format!("{f}hz"),
            table1_trajectory(*f),
            &t1,
            &dfdc.design,
            100 + i as u64,
        )?);
    }
    let mut raster = Vec::new();
    for (i, t) in RASTER_PERIODS_S.iter().enumerate() {
        raster.push(run_case(
            &stage,
            format!("{t}"),
            raster_trajectory(*t),
            &all,
            &dfdc.design,
            200 + i as u64,
        )?);
    }
    let mut star = Vec::new();
    for (i, t) in STAR_PERIODS_S.iter().enumerate() {
        star.push(run_case(
            &stage,
            format!("{t}"),
            star_trajectory(*t),
            &all,
            &dfdc.design,
            300 + i as u64,
        )?);
    }
    Ok(Results {
        bandwidth_hz,
        phase_margin_deg,
        dfdc,
        table1,
        raster,
        star,
    })
}

fn metric(rms: f64, max: f64) -> Value {
    json!({ "rms_nm": rms, "max_nm": max })
}

fn axis_json(case: &Case, axis: usize) -> Value {
    let mut m = Map::new();
    for r in &case.runs {
        m.insert(
            r.config.key().into(),
            metric(r.last.rms_nm(axis), r.last.max_nm(axis)),
        );
    }
    Value::Object(m)
}

/// The JSON object (keys of issue 6).
pub fn to_json(r: &Results) -> Value {
    let t1: Map<String, Value> = r
        .table1
        .iter()
        .map(|c| (c.key.clone(), axis_json(c, 0)))
        .collect();
    let both = |cases: &[Case]| -> Value {
        cases
            .iter()
            .map(|c| {
                (
                    c.key.clone(),
                    json!({ "x": axis_json(c, 0), "y": axis_json(c, 1) }),
                )
            })
            .collect::<Map<String, Value>>()
            .into()
    };
    json!({
        "bandwidth_hz": r.bandwidth_hz,
        "phase_margin_deg": r.phase_margin_deg,
        "dfdc_max_error_db": r.dfdc.max_error_db[0].max(r.dfdc.max_error_db[1]),
        "dfdc_max_phase_error_deg": r.dfdc.max_phase_error_deg[0].max(r.dfdc.max_phase_error_deg[1]),
        "table1": t1,
        "raster": both(&r.raster),
        "star": both(&r.star),
        "miic_iterations": r.miic_iterations(),
    })
}

const CONFIGS: [Config; 4] = [Config::C1, Config::C2, Config::C3, Config::C4];

fn paper_ours_table(
    title: &str,
    cases: &[Case],
    axis: usize,
    paper: &[[(f64, f64); 4]; 4],
) -> String {
    let mut headers = vec!["config".to_string()];
    for c in cases {
        headers.push(format!("{} s RMS paper/ours", c.key));
        headers.push("MAX paper/ours".into());
    }
    let mut t = Table::new(headers).title(title);
    for (ci, cfg) in CONFIGS.iter().enumerate() {
        let mut row = vec![cfg.key().to_uppercase()];
        for (pi, c) in cases.iter().enumerate() {
            let (prms, pmax) = paper[ci][pi];
            let (rms, max) = c.run(*cfg).map_or((f64::NAN, f64::NAN), |r| {
                (r.last.rms_nm(axis), r.last.max_nm(axis))
            });
            row.push(format!("{} / {}", num(prms, 1), num(rms, 1)));
            row.push(format!("{} / {}", num(pmax, 1), num(max, 1)));
        }
        t.row(row);
    }
    t.render()
}

/// The human-readable report.
pub fn render(r: &Results) -> String {
    let mut s = String::new();
    let mut t = Table::new(["quantity", "paper", "ours"])
        .title("MIIC paper: loop and DFDC (primary coupling preset)");
    t.row([
        "closed-loop bandwidth (Fig. 7), Hz".to_string(),
        num(PAPER_BANDWIDTH_HZ, 1),
        num(r.bandwidth_hz, 2),
    ]);
    t.row([
        "phase margin, deg".to_string(),
        "-".into(),
        num(r.phase_margin_deg, 1),
    ]);
    t.row([
        "DFDC |H_fir z^(M/2)| vs |D| max error 1-500 Hz, dB (x / y)".to_string(),
        "- (Fig. 6: 'captures well')".into(),
        format!(
            "{} / {}",
            num(r.dfdc.max_error_db[0], 2),
            num(r.dfdc.max_error_db[1], 2)
        ),
    ]);
    t.row([
        "DFDC phase error 1-500 Hz, deg (x / y)".to_string(),
        "-".into(),
        format!(
            "{} / {}",
            num(r.dfdc.max_phase_error_deg[0], 1),
            num(r.dfdc.max_phase_error_deg[1], 1)
        ),
    ]);
    t.row([
        "MIIC iterations to converge (<5 % RMS change), worst run".to_string(),
        "-".into(),
        r.miic_iterations()
            .map_or("not within 10".into(), |n| n.to_string()),
    ]);
    s.push_str(&t.render());
    s.push('\n');
    let mut headers = vec!["config".to_string()];
    for c in &r.table1 {
        headers.push(format!("{} RMS paper/ours", c.key));
        headers.push("MAX paper/ours".into());
    }
    let mut t = Table::new(headers)
        .title("Table 1: x-axis cross-coupling error, nm (20 um p-p triangle into y)");
    for (ci, cfg) in [
        Config::C1,
        Config::C2,
        Config::C3,
        Config::C4,
        Config::C4Causal,
    ]
    .iter()
    .enumerate()
    {
        let mut row = vec![cfg.key().to_uppercase()];
        for (fi, c) in r.table1.iter().enumerate() {
            let p = PAPER_TABLE1.get(ci).map(|row| row[fi]);
            let (rms, max) = c.run(*cfg).map_or((f64::NAN, f64::NAN), |x| {
                (x.last.rms_nm(0), x.last.max_nm(0))
            });
            let (prms, pmax) = p.map_or(("-".to_string(), "-".to_string()), |(a, b)| {
                (num(a, 1), num(b, 1))
            });
            row.push(format!("{prms} / {}", num(rms, 1)));
            row.push(format!("{pmax} / {}", num(max, 1)));
        }
        t.row(row);
    }
    s.push_str(&t.render());
    s.push('\n');
    for (axis, name) in [(0, "x"), (1, "y")] {
        s.push_str(&paper_ours_table(
            &format!("Table 2: raster, {name} axis error, nm"),
            &r.raster,
            axis,
            &PAPER_TABLE2[axis],
        ));
        s.push('\n');
    }
    for (axis, name) in [(0, "x"), (1, "y")] {
        s.push_str(&paper_ours_table(
            &format!("Table 3: XY star, {name} axis error, nm"),
            &r.star,
            axis,
            &PAPER_TABLE3[axis],
        ));
        s.push('\n');
    }
    s.push_str(
        "Notes: simulated linear plant of eqs. (24)-(25) (no hysteresis), coupling preset 'primary' \
         (the paper gives no P_xy, P_yx), 2 nm rms sensor noise. C1 is DC-calibrated open loop. \
         An independent simulation also finds the feedback-only loop (C2) 1.4-3x worse than the \
         paper's measured C2; C2 < C1 need not hold here.\n",
    );
    s
}

/// `reproduce miic`: runs, renders, and with `out` writes figures and convergence data.
pub fn run(out: Option<&std::path::Path>) -> Result<ReproductionOutput, String> {
    let r = reproduce()?;
    let json = to_json(&r);
    let mut text = render(&r);
    if let Some(dir) = out {
        let files = figures::write(dir, &r)?;
        text.push_str(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    Ok(ReproductionOutput { json, text })
}
