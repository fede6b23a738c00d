//! The coupled 2-axis stage of a `[coupled]` section: design and trial simulation, for any
//! stage a scenario file describes (the MIIC paper's stage is one of them, `scenarios/miic.toml`).
//!
//! * **design** ([`Setup::from_section`]): the stage realized by exact partial-fraction ZOH,
//!   the continuous feedback controller `C(z)` discretized at the sample rate, the MIIC and
//!   DFDC settings; [`axis_loop_analysis`] / [`bandwidth_and_margin`] analyse `P_ii C`, and
//!   [`design_dfdc`] designs the data-based FIR decoupler (DFDC) from a simulated two-run PRBS
//!   experiment with its error against the true decoupler;
//! * **trajectories** ([`trajectory`]): one period of a raster, star or 1-axis reference;
//! * **simulation** ([`trial`], [`run_config`]): one configuration (open loop, feedback,
//!   MIIC, MIIC + DFDC) on a trajectory, through the run-time [`CoupledLoop`] the firmware
//!   runs, with seeded Gaussian sensor noise, MIIC updates between trials.
//!
//! Used by `nanoservo run`/`export` of a `[coupled]` file (`sections::coupled`) and
//! by the paper's reproduction (`scenarios::miic`), which imports it; nothing here knows the
//! paper's printed numbers.

use crate::progress::Progress;
use crate::scenario_file::coupled::{
    self as cf, AxisName, ConfigName, CoupledSection, Discretization,
};
use crate::scenario_file::{
    located, unlocated, Plant as PlantSpec, PlantKind, Reference, ReferenceKind, Scenario,
    ScenarioError,
};
use crate::sim::{simulate, Plant};
use afc_core::dsp_process::Process;
use afc_core::frequency::poly_z_inv;
use afc_core::playback::Playback;
use afc_core::{Complex, Fir, Iir};
use diso_plant::presets::miic::{
    CoupledStage, CoupledStageSim, Coupling, CouplingPreset, PartialFractionZoh,
};
use diso_plant::{c2d, ContinuousResponse, Tf, Zpk};
use ilc::design::{dfdc, feedback, miic, prbs};
use ilc::{CoupledLoop, CoupledLoopState, DecouplerForm};
use toml::Spanned;

use super::StageError;

/// Longest trajectory period, samples (the capacity of the run-time feed-forward table and
/// of the decoupler's delay line; the 1 Hz / 1 s cases of the paper).
pub const MAX_PERIOD: usize = 10_000;
/// FIR decoupler lengths `M` this build can run (`coupled.dfdc.taps`; the run-time
/// [`CoupledLoop`] has a compile-time length).
pub const SUPPORTED_TAPS: [usize; 8] = [20, 30, 40, 50, 60, 80, 100, 120];

/// The DFDC identification experiment and its accuracy check (`[coupled.dfdc]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DfdcSettings {
    /// FIR length `M`.
    pub taps: usize,
    /// PRBS register length, bits.
    pub prbs_bits: u32,
    /// PRBS amplitude, V.
    pub prbs_amplitude: f64,
    /// PRBS periods discarded before averaging.
    pub settle_periods: usize,
    /// PRBS periods averaged.
    pub periods: usize,
    /// Band of the accuracy check, Hz.
    pub check_band_hz: [f64; 2],
    /// Log-spaced points of the accuracy check.
    pub check_points: usize,
}

/// A coupled stage with its designed feedback and all run settings, built from a `[coupled]`
/// scenario ([`Self::from_scenario`]); the one design path of `reproduce miic`, `run` and
/// `export`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Scenario name.
    pub name: String,
    /// Sample rate, Hz.
    pub fs: f64,
    /// Sample time `1/fs`, s.
    pub ts: f64,
    /// Name of the coupling set (`coupled.coupling`).
    pub coupling_name: String,
    /// The 2×2 stage (exact ZOH).
    pub stage: CoupledStage,
    /// The discretized feedback controller `C(z)` of both axes, V/µm.
    pub controller: Iir<f64, 2>,
    /// `1/P_ii(0)` per axis, V/µm (C1).
    pub dc_inv: [f64; 2],
    /// Sensor-noise rms, µm.
    pub noise_rms: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Settling time of a trial before its two recorded periods, s.
    pub settle_s: f64,
    /// MIIC update parameters.
    pub miic: miic::MiicConfig,
    /// MIIC updates per learning run.
    pub iterations: usize,
    /// Convergence criterion (relative RMS change).
    pub converged_rel_change: f64,
    /// The DFDC experiment.
    pub dfdc: DfdcSettings,
}

/// A `[coupled]` plant as a ZPK (`kind = "zpk"`, strictly proper).
fn zpk_of(p: &Spanned<PlantSpec>, key: &str, file: &str, src: &str) -> Result<Zpk, ScenarioError> {
    let spec = p.get_ref();
    let err = |m: String| located(file, src, p.span(), m);
    if spec.kind != PlantKind::Zpk {
        return Err(err(format!(
            "{key}: expected kind = \"zpk\" (a coupled stage is realized by exact \
             partial-fraction ZOH of zeros/poles/gain)"
        )));
    }
    let others = [
        spec.modes.is_some(),
        spec.num.is_some(),
        spec.den.is_some(),
        spec.a.is_some(),
        spec.b.is_some(),
        spec.c.is_some(),
        spec.d.is_some(),
    ];
    if others.iter().any(|&x| x) {
        return Err(err(format!(
            "{key}: kind = \"zpk\" takes only zeros, poles and gain"
        )));
    }
    let (Some(z), Some(pl), Some(k)) = (&spec.zeros, &spec.poles, spec.gain) else {
        return Err(err(format!(
            "{key}: kind = \"zpk\" needs zeros, poles and gain"
        )));
    };
    if z.len() >= pl.len() {
        return Err(err(format!(
            "{key}: expected a strictly proper model (fewer zeros than poles), got {} zeros \
             and {} poles",
            z.len(),
            pl.len()
        )));
    }
    let roots = |r: &[[f64; 2]]| r.iter().map(|&[re, im]| Complex::new(re, im)).collect();
    Zpk::new(roots(z), roots(pl), k).map_err(|e| err(format!("{key}: {e}")))
}

fn config_of(c: ConfigName) -> Config {
    match c {
        ConfigName::C1 => Config::C1,
        ConfigName::C2 => Config::C2,
        ConfigName::C3 => Config::C3,
        ConfigName::C4 => Config::C4,
        ConfigName::C4Causal => Config::C4Causal,
    }
}

/// The configurations of a `configs` list.
pub fn configs_of(c: &[ConfigName]) -> Vec<Config> {
    c.iter().copied().map(config_of).collect()
}

impl Setup {
    /// Builds the design of a `[coupled]` scenario; every problem is a located
    /// [`ScenarioError`].
    pub fn from_scenario(s: &Scenario, file: &str, src: &str) -> Result<Self, ScenarioError> {
        let section = s.coupled.as_ref().ok_or_else(|| {
            unlocated(
                file,
                "expected a [coupled] section (a coupled 2-axis stage)",
            )
        })?;
        Self::from_section(s, section, file, src)
    }

    /// [`Self::from_scenario`] with the section given.
    pub fn from_section(
        s: &Scenario,
        section: &Spanned<CoupledSection>,
        file: &str,
        src: &str,
    ) -> Result<Self, ScenarioError> {
        cf::validate(section, file, src)?;
        let c = section.get_ref();
        let fs = s.sample_rate(file, src)?;
        if let Some(a) = &s.afc {
            return Err(located(
                file,
                src,
                a.span(),
                "[afc] is not used by a [coupled] stage (remove it)",
            ));
        }
        if !s.disturbance.is_empty() || s.analysis.is_some() || s.evaluate_last_s.is_some() {
            return Err(unlocated(
                file,
                "[[disturbance]], [analysis] and evaluate_last_s are not used by a [coupled] \
                 stage (its error is evaluated over the last period of each trial); remove them",
            ));
        }
        if !(s.duration_s.is_finite() && s.duration_s >= 0.0) {
            return Err(unlocated(
                file,
                format!("duration_s = {}: expected ≥ 0 (s)", s.duration_s),
            ));
        }
        let ts = 1.0 / fs;
        let pxx = zpk_of(&c.plant_xx, "coupled.plant_xx", file, src)?;
        let pyy = match &c.plant_yy {
            Some(p) => zpk_of(p, "coupled.plant_yy", file, src)?,
            None => pxx.clone(),
        };
        let set = c
            .couplings
            .get(c.coupling.get_ref())
            .ok_or_else(|| unlocated(file, "coupled.coupling: unknown name"))?;
        let term = |t: cf::CouplingTerm| Coupling {
            kappa: t.kappa,
            f_zero_hz: t.f_zero_hz,
            f_pole_hz: t.f_pole_hz,
        };
        let preset = CouplingPreset {
            name: "scenario file",
            xy: term(set.get_ref().xy),
            yx: term(set.get_ref().yx),
        };
        let stage = CoupledStage::from_models(&pxx, &pyy, preset, ts).map_err(|e| {
            located(
                file,
                src,
                c.plant_xx.span(),
                format!("coupled stage: {e} (partial fractions need distinct poles)"),
            )
        })?;
        let ctl = c.controller.get_ref();
        let cerr = |m: String| located(file, src, c.controller.span(), m);
        let tf = Tf::new(ctl.num.clone(), ctl.den.clone())
            .map_err(|e| cerr(format!("coupled.controller: {e}")))?;
        let cd = match ctl.discretization {
            Discretization::Zoh => c2d::zoh(&tf.to_state_space(), ts).and_then(|d| d.to_tf()),
            Discretization::Tustin => c2d::tustin_tf(&tf, ts, None),
        }
        .map_err(|e| cerr(format!("coupled.controller: {e}")))?;
        let controller = diso_plant::iir::realize::<f64, 2>(cd.num(), cd.den()).map_err(|e| {
            cerr(format!(
                "coupled.controller: {e} (expected a proper controller of order ≤ 3)"
            ))
        })?;
        let dc_inv = [1.0 / pxx.response_jw(0.0).re, 1.0 / pyy.response_jw(0.0).re];
        let (noise_rms, seed) = s.noise.map_or((0.0, 1), |n| (n.std, n.seed));
        if !(noise_rms.is_finite() && noise_rms >= 0.0) {
            return Err(unlocated(
                file,
                format!("noise.std = {noise_rms}: expected ≥ 0 (µm)"),
            ));
        }
        let m = c.miic.get_ref();
        let miic = miic::MiicConfig {
            alpha: m.alpha,
            fs_hz: fs,
            f_max_hz: m.f_max_hz,
            noise_rms: m.noise_rms.unwrap_or(noise_rms),
            nsr_limit: m.nsr_limit.unwrap_or(miic::NSR_LIMIT),
        };
        let d = c.dfdc.get_ref();
        if !SUPPORTED_TAPS.contains(&d.taps) {
            return Err(located(
                file,
                src,
                c.dfdc.span(),
                format!(
                    "coupled.dfdc.taps = {}: expected one of {SUPPORTED_TAPS:?}",
                    d.taps
                ),
            ));
        }
        if d.taps >= (1usize << d.prbs_bits) - 1 {
            return Err(located(
                file,
                src,
                c.dfdc.span(),
                "coupled.dfdc: the PRBS period (2^prbs_bits − 1 samples) must exceed taps",
            ));
        }
        if d.check_band_hz[1] >= fs / 2.0 {
            return Err(located(
                file,
                src,
                c.dfdc.span(),
                format!(
                    "coupled.dfdc.check_band_hz: {} Hz is not below Nyquist ({} Hz)",
                    d.check_band_hz[1],
                    fs / 2.0
                ),
            ));
        }
        Ok(Self {
            name: s.name.clone(),
            fs,
            ts,
            coupling_name: c.coupling.get_ref().clone(),
            stage,
            controller,
            dc_inv,
            noise_rms,
            seed,
            settle_s: s.duration_s,
            miic,
            iterations: m.iterations,
            converged_rel_change: m.converged_rel_change,
            dfdc: DfdcSettings {
                taps: d.taps,
                prbs_bits: d.prbs_bits,
                prbs_amplitude: d.prbs_amplitude,
                settle_periods: d.prbs_settle_periods,
                periods: d.prbs_periods,
                check_band_hz: d.check_band_hz,
                check_points: d.check_points,
            },
        })
    }

    /// `round(period_s · fs)` samples.
    pub fn samples(&self, period_s: f64) -> usize {
        (period_s * self.fs).round() as usize
    }

    /// Frequencies of the DFDC accuracy check, Hz (log-spaced over the band).
    pub fn dfdc_check_freqs(&self) -> Vec<f64> {
        let [lo, hi] = self.dfdc.check_band_hz;
        let (a, b) = (lo.log10(), hi.log10());
        let n = self.dfdc.check_points;
        (0..n)
            .map(|i| 10f64.powf(a + i as f64 / (n - 1) as f64 * (b - a)))
            .collect()
    }

    /// The true decoupler `D_axis(jω)` (axis 0: `P_xy/P_xx`, 1: `P_yx/P_yy`), ω in rad/s.
    pub fn true_decoupler_jw(&self, axis: usize, omega_rad_s: f64) -> Complex<f64> {
        if axis == 0 {
            self.stage.decoupler_x_jw(omega_rad_s)
        } else {
            self.stage.decoupler_y_jw(omega_rad_s)
        }
    }

    /// The direct path of `axis` (exact ZOH).
    pub fn direct(&self, axis: usize) -> &PartialFractionZoh {
        if axis == 0 {
            &self.stage.xx
        } else {
            &self.stage.yy
        }
    }
}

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
    /// Whether the configuration runs MIIC.
    pub fn learns(self) -> bool {
        matches!(self, Self::C3 | Self::C4 | Self::C4Causal)
    }
    /// Whether the configuration runs the DFDC.
    pub fn decouples(self) -> bool {
        matches!(self, Self::C4 | Self::C4Causal)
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

/// Raster of `p` samples: x a triangle of peak `ax` (one cycle), y a triangle of peak `ay`
/// with `lines` cycles.
fn raster(p: usize, ax: f64, ay: f64, lines: usize) -> Trajectory {
    Trajectory {
        x: (0..p).map(|k| ax * tri(k as f64 / p as f64)).collect(),
        y: (0..p)
            .map(|k| ay * tri(lines as f64 * k as f64 / p as f64))
            .collect(),
    }
}

/// Star polygon `{n/((n−1)/2)}` of circumradius `radius`, first vertex at 90°, `p` samples at
/// constant speed.
fn star(p: usize, radius: f64, n: usize) -> Trajectory {
    let step = 360.0 * ((n - 1) / 2) as f64 / n as f64;
    let vertex = |j: usize| {
        let a = (90.0 + step * j as f64).to_radians();
        (radius * a.cos(), radius * a.sin())
    };
    let (mut x, mut y) = (Vec::with_capacity(p), Vec::with_capacity(p));
    for k in 0..p {
        let s = n as f64 * k as f64 / p as f64;
        let j = s.floor() as usize;
        let f = s - j as f64;
        let (a, b) = (vertex(j), vertex(j + 1));
        x.push(a.0 + f * (b.0 - a.0));
        y.push(a.1 + f * (b.1 - a.1));
    }
    Trajectory { x, y }
}

/// One period of `reference` as a 2-axis trajectory at `setup`'s rate. The period is
/// `period_s` if given, else the reference's own (`period_s` for raster/star,
/// `1/frequency_hz` for the 1-axis kinds); a 1-axis kind (triangle, sine, square) drives
/// `drive_axis`, the other axis is 0. Errors are located at the reference.
pub fn trajectory(
    setup: &Setup,
    reference: &Spanned<Reference>,
    period_s: Option<f64>,
    drive_axis: Option<AxisName>,
    file: &str,
    src: &str,
) -> Result<Trajectory, ScenarioError> {
    let r = reference.get_ref();
    let err = |m: String| located(file, src, reference.span(), format!("reference: {m}"));
    let two_axis = matches!(r.kind, ReferenceKind::Raster | ReferenceKind::Star);
    let t = match period_s {
        Some(t) => t,
        None if two_axis => r
            .period_s
            .ok_or_else(|| err("kind = \"raster\"/\"star\" needs period_s (s)".into()))?,
        None => 1.0 / r.frequency_hz,
    };
    if !(t.is_finite() && t > 0.0) {
        return Err(err(format!(
            "period {t} s: expected a positive period (period_s, or frequency_hz > 0)"
        )));
    }
    let p = setup.samples(t);
    if (t * setup.fs - p as f64).abs() > 1e-6 * p.max(1) as f64 {
        return Err(err(format!(
            "period {t} s is {} samples: expected a whole number of samples (MIIC learns \
             periodic trajectories)",
            t * setup.fs
        )));
    }
    if !(2..=MAX_PERIOD).contains(&p) {
        return Err(err(format!(
            "period of {p} samples: expected 2 ..= {MAX_PERIOD}"
        )));
    }
    if two_axis && drive_axis.is_some() {
        return Err(err(
            "drive_axis applies to 1-axis references; raster and star drive both axes".into(),
        ));
    }
    let need = |v: Option<usize>, key: &str| v.ok_or_else(|| err(format!("needs `{key}`")));
    let mut traj = match r.kind {
        ReferenceKind::Raster => {
            let ax = r
                .amplitude_x
                .ok_or_else(|| err("kind = \"raster\" needs amplitude_x".into()))?;
            let lines = need(r.lines, "lines (fast-axis cycles per period, ≥ 1)")?;
            if lines == 0 {
                return Err(err("lines = 0: expected ≥ 1".into()));
            }
            raster(p, ax, r.amplitude, lines)
        }
        ReferenceKind::Star => {
            let n = need(r.points, "points (odd, ≥ 5)")?;
            if n < 5 || n % 2 == 0 {
                return Err(err(format!("points = {n}: expected an odd number ≥ 5")));
            }
            star(p, r.amplitude, n)
        }
        ReferenceKind::Triangle | ReferenceKind::Sine | ReferenceKind::Square => {
            let axis = drive_axis.ok_or_else(|| {
                err(
                    "a 1-axis reference on a [coupled] stage needs drive_axis = \"x\" or \"y\""
                        .into(),
                )
            })?;
            if r.kind == ReferenceKind::Triangle && !(0.0..1.0).contains(&r.blend) {
                return Err(err(format!("blend = {}: expected 0 ≤ blend < 1", r.blend)));
            }
            let wave = |k: usize| {
                let phi = k as f64 / p as f64;
                match r.kind {
                    ReferenceKind::Triangle if r.blend == 0.0 => r.amplitude * tri(phi),
                    ReferenceKind::Triangle => {
                        r.amplitude * crate::run::blended_triangle(phi, r.blend)
                    }
                    ReferenceKind::Sine => r.amplitude * (core::f64::consts::TAU * phi).sin(),
                    _ => {
                        if phi < 0.5 {
                            r.amplitude
                        } else {
                            -r.amplitude
                        }
                    }
                }
            };
            let driven: Vec<f64> = (0..p).map(wave).collect();
            let zero = vec![0.0; p];
            if axis.index() == 0 {
                Trajectory { x: driven, y: zero }
            } else {
                Trajectory { x: zero, y: driven }
            }
        }
        ReferenceKind::Zero | ReferenceKind::Prbs | ReferenceKind::Csv => {
            return Err(err(
                "a [coupled] stage learns periodic references: expected kind raster, star, \
                 triangle, sine or square"
                    .into(),
            ))
        }
    };
    if r.offset != 0.0 {
        for v in traj.x.iter_mut().chain(traj.y.iter_mut()) {
            *v += r.offset;
        }
    }
    Ok(traj)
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

/// The stage with measurement noise as a 2-input, 2-output [`Plant`].
struct NoisyStage {
    sim: CoupledStageSim,
    noise: [Vec<f64>; 2],
    k: usize,
}

impl NoisyStage {
    fn new(stage: &CoupledStage, n: usize, sigma: f64, seed: u64) -> Self {
        let mut g = Gauss(seed);
        let nx = g.vec(n, sigma);
        let ny = g.vec(n, sigma);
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

/// The designed decouplers (taps of `D_x`, `D_y`, `M` each).
#[derive(Clone, Debug, PartialEq)]
pub struct DfdcDesign {
    /// `D_x,fir` taps (≈ `z^{−M/2} P_xy/P_xx`).
    pub taps_x: Vec<f64>,
    /// `D_y,fir` taps (≈ `z^{−M/2} P_yx/P_yy`).
    pub taps_y: Vec<f64>,
}

/// The run-time two-axis loop ([`CoupledLoop`], the block the firmware runs) with its state,
/// for a decoupler length chosen at run time: a [`Process`] of `[y_x, y_y]` (µm) into
/// `[u_x, u_y]` (V).
type RunLoop = dyn Process<[f64; 2]>;

/// A [`CoupledLoop`] of `M` taps (`M = 0`: no decoupler, `u_df = 0` exactly), boxed (its
/// tables and period ring hold [`MAX_PERIOD`] samples each).
struct Coupled<const M: usize> {
    ctl: Box<CoupledLoop<f64, M, MAX_PERIOD, MAX_PERIOD>>,
    state: Box<CoupledLoopState<f64, M, MAX_PERIOD>>,
}

impl<const M: usize> Process<[f64; 2]> for Coupled<M> {
    fn process(&mut self, y: [f64; 2]) -> [f64; 2] {
        self.ctl.process(&mut self.state, y)
    }
}

fn make_loop<const M: usize>(
    controller: Iir<f64, 2>,
    taps: [&[f64]; 2],
    form: DecouplerForm,
    ff: [&[f64]; 2],
) -> Result<Box<RunLoop>, StageError> {
    let fir = |t: &[f64]| -> Result<Fir<f64, M>, StageError> {
        let t: [f64; M] = t.try_into().map_err(|_| StageError::TapCount {
            len: t.len(),
            expected: M,
        })?;
        Fir::new(t).map_err(StageError::Filter)
    };
    let table = |v: &[f64]| Table1d::new(v).map_err(StageError::Playback);
    let ctl = CoupledLoop::new(
        [controller; 2],
        [fir(taps[0])?, fir(taps[1])?],
        form,
        [table(ff[0])?, table(ff[1])?],
    )
    .map_err(StageError::CoupledLoop)?;
    Ok(Box::new(Coupled {
        ctl: Box::new(ctl),
        state: Box::default(),
    }))
}

/// The run-time loop with `taps = [D_x, D_y]` of one of the [`SUPPORTED_TAPS`] lengths (or
/// none: no decoupler), the decoupler `form`, and the loop references `ff` (µm, one period
/// each).
fn coupled_loop(
    controller: Iir<f64, 2>,
    taps: Option<[&[f64]; 2]>,
    form: DecouplerForm,
    ff: [&[f64]; 2],
) -> Result<Box<RunLoop>, StageError> {
    let Some(taps) = taps else {
        return make_loop::<0>(controller, [&[], &[]], form, ff);
    };
    macro_rules! by_len {
        ($($m:literal),*) => {
            match taps[0].len() {
                $($m => make_loop::<$m>(controller, taps, form, ff),)*
                n => Err(StageError::UnsupportedTaps(n)),
            }
        };
    }
    by_len!(20, 30, 40, 50, 60, 80, 100, 120)
}

/// `H_fir(e^{jωT}) · e^{jωT M/2}` (the FIR with its design delay removed), `ωT` in rad/sample.
pub fn fir_advanced_response(taps: &[f64], omega_t: f64) -> Complex<f64> {
    poly_z_inv(taps, omega_t) * Complex::from_polar(1.0, omega_t * (taps.len() / 2) as f64)
}

/// The loop of one configuration (both axes): C1's open-loop calibration, or the run-time
/// [`CoupledLoop`].
struct Loop {
    dc_inv: [f64; 2],
    coupled: Option<Box<RunLoop>>,
}

impl Loop {
    /// One tick of the loop, the controller of [`simulate`] (2 error
    /// signals): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        e[0] = r[0] - y[0];
        e[1] = r[1] - y[1];
        let cmd = match &mut self.coupled {
            Some(lp) => lp.process([y[0], y[1]]),
            None => [r[0] * self.dc_inv[0], r[1] * self.dc_inv[1]],
        };
        u[..2].copy_from_slice(&cmd);
    }
}

/// What one trial leaves: measured outputs over the two recorded periods and the error and
/// command over the last period, per axis.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRecord {
    /// Measured `y_i` over the last two periods (µm).
    pub y2: [Vec<f64>; 2],
    /// `e_i = r_i − y_i` over the last period (µm).
    pub e: [Vec<f64>; 2],
    /// Command `u_i` over the last period (V).
    pub u: [Vec<f64>; 2],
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

/// One trial of `config` on `traj` with the loop references `ff` (one period each; ignored
/// for C1/C2) and the decouplers of `dfdc` (C4 forms only).
pub fn trial(
    setup: &Setup,
    traj: &Trajectory,
    config: Config,
    ff: &[Vec<f64>; 2],
    dfdc: Option<&DfdcDesign>,
    seed: u64,
) -> Result<TrialRecord, StageError> {
    let p = traj.period();
    if p == 0 || p > MAX_PERIOD {
        return Err(StageError::Period(p));
    }
    let n_warm = setup.samples(setup.settle_s).div_ceil(p).max(1);
    let n = (n_warm + 2) * p;
    if config == Config::C1 && !setup.dc_inv.iter().all(|v| v.is_finite()) {
        return Err(StageError::NoDcGain);
    }
    let taps = match (config, dfdc) {
        (Config::C4 | Config::C4Causal, Some(d)) => Some([&d.taps_x[..], &d.taps_y[..]]),
        (Config::C4 | Config::C4Causal, None) => return Err(StageError::NoDfdcDesign),
        _ => None,
    };
    let form = if config == Config::C4 {
        DecouplerForm::PeriodPreview
    } else {
        DecouplerForm::Causal
    };
    // the loop reference: the learned feed-forward, or `r` itself without learning
    let ff = if config.learns() {
        [&ff[0][..], &ff[1][..]]
    } else {
        [&traj.x[..], &traj.y[..]]
    };
    let coupled = match config {
        Config::C1 => None,
        _ => Some(coupled_loop(setup.controller, taps, form, ff)?),
    };
    let mut lp = Loop {
        dc_inv: setup.dc_inv,
        coupled,
    };
    let mut plant = NoisyStage::new(&setup.stage, n, setup.noise_rms, seed);
    let tr = simulate(
        &mut plant,
        2,
        |r, y, e, u| lp.process(r, y, e, u),
        2,
        |k, r| {
            r[0] = traj.x[k % p];
            r[1] = traj.y[k % p];
        },
        n,
        setup.ts,
    );
    let last2 = n_warm * p;
    let last = (n_warm + 1) * p;
    Ok(TrialRecord {
        y2: [tr.y[0][last2..].to_vec(), tr.y[1][last2..].to_vec()],
        e: [tr.e[0][last..].to_vec(), tr.e[1][last..].to_vec()],
        u: [tr.u[0][last..].to_vec(), tr.u[1][last..].to_vec()],
    })
}

/// One configuration on one trajectory: the trial records (1 for C1/C2, `iterations + 1`
/// for the learning configurations) and the RMS history.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigRun {
    /// The configuration.
    pub config: Config,
    /// Per trial, per axis: (RMS nm, MAX nm).
    pub history: Vec<[(f64, f64); 2]>,
    /// The last trial.
    pub last: TrialRecord,
    /// The loop reference (learned feed-forward, µm) of the last trial, one period per axis
    /// (`α r` for the configurations that do not learn).
    pub u_ff: [Vec<f64>; 2],
    /// Iterations to convergence (first `k ≥ 1` whose RMS change, both axes, is below the
    /// criterion), `None` if not reached or not learning.
    pub converged_at: Option<usize>,
}

/// Noise seed of trial `it` of case `tag`: the same for every configuration (common random
/// numbers), so configurations are compared on identical noise and C3's iteration 0 is
/// exactly the C2 run.
fn seed_of(seed: u64, tag: u64, it: usize) -> u64 {
    seed ^ tag.wrapping_mul(0x1000_0000_01b3) ^ ((it as u64) << 20)
}

/// Trials `config` runs (1, or `iterations + 1` when it learns).
pub fn trials_of(setup: &Setup, config: Config) -> usize {
    if config.learns() {
        setup.iterations + 1
    } else {
        1
    }
}

/// Runs `config` on `traj` (MIIC iterations for the learning configurations); `progress`
/// advances by one per trial.
pub fn run_config(
    setup: &Setup,
    traj: &Trajectory,
    config: Config,
    dfdc: Option<&DfdcDesign>,
    tag: u64,
    progress: &Progress,
) -> Result<ConfigRun, StageError> {
    let cfg = setup.miic;
    let refs = [traj.x.clone(), traj.y.clone()];
    let mut ff = [miic::initial(&cfg, &refs[0]), miic::initial(&cfg, &refs[1])];
    let trials = trials_of(setup, config);
    let mut history = Vec::with_capacity(trials);
    let mut last = None;
    for it in 0..trials {
        let rec = trial(setup, traj, config, &ff, dfdc, seed_of(setup.seed, tag, it))?;
        history.push([
            (rec.rms_nm(0), rec.max_nm(0)),
            (rec.rms_nm(1), rec.max_nm(1)),
        ]);
        if it + 1 < trials {
            for i in 0..2 {
                let u2: Vec<f64> = ff[i].iter().chain(&ff[i]).copied().collect();
                ff[i] = miic::update(&cfg, &refs[i], &u2, &rec.y2[i])?.u_ff;
            }
        }
        last = Some(rec);
        progress.inc(1);
    }
    let converged_at = if config.learns() {
        (1..history.len()).find(|&k| {
            (0..2).all(|i| {
                let (a, b) = (history[k - 1][i].0, history[k][i].0);
                (b - a).abs() < setup.converged_rel_change * a
            })
        })
    } else {
        None
    };
    Ok(ConfigRun {
        config,
        history,
        last: last.ok_or(StageError::NoTrial)?,
        u_ff: ff,
        converged_at,
    })
}

/// The DFDC experiment (Fig. 3) and design, with its accuracy against the true decoupler.
#[derive(Clone, Debug, PartialEq)]
pub struct DfdcResult {
    /// The taps.
    pub design: DfdcDesign,
    /// Largest `|20 log10 |H_fir e^{jωTM/2}| − 20 log10 |D(jω)||` over the check band, dB,
    /// per axis.
    pub max_error_db: [f64; 2],
    /// Largest phase error over the check band, degrees, per axis.
    pub max_phase_error_deg: [f64; 2],
    /// Largest residual coupling `20 log10 |1 − H_fir e^{jωTM/2}/D|` over the check band, dB,
    /// per axis (the coupling left by the period-preview decoupler relative to none).
    pub coupling_residual_db: [f64; 2],
}

/// Runs the two-run PRBS experiment on the stage (open loop, noisy measurements) and designs
/// both `M`-tap decouplers.
pub fn design_dfdc(setup: &Setup, seed: u64) -> Result<DfdcResult, StageError> {
    let d = setup.dfdc;
    let s = prbs::mls(d.prbs_bits, d.prbs_amplitude)?;
    let l = s.len();
    let n = (d.settle_periods + d.periods) * l;
    struct Inject<'a> {
        s: &'a [f64],
        axis: usize,
        k: usize,
    }
    impl Inject<'_> {
        /// One tick of the loop, the controller of [`simulate`] (0 error
        /// signals): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
        pub fn process(&mut self, _r: &[f64], _y: &[f64], _e: &mut [f64], u: &mut [f64]) {
            u[0] = 0.0;
            u[1] = 0.0;
            u[self.axis] = self.s[self.k % self.s.len()];
            self.k += 1;
        }
    }
    let mut outs = Vec::new();
    for (run, axis) in [(0u64, 0usize), (1, 1)] {
        let mut plant = NoisyStage::new(
            &setup.stage,
            n,
            setup.noise_rms,
            seed ^ (run + 1).wrapping_mul(0x9e37),
        );
        let mut inj = Inject { s: &s, axis, k: 0 };
        let tr = simulate(
            &mut plant,
            0,
            |r, y, e, u| inj.process(r, y, e, u),
            0,
            |_, _| {},
            n,
            setup.ts,
        );
        let avg = |i: usize| dfdc::synchronous_average(&tr.y[i], l, d.settle_periods, d.periods);
        outs.push([avg(0)?, avg(1)?]);
    }
    let [x_out1, y_out1] = &outs[0];
    let [x_out2, y_out2] = &outs[1];
    let dx = dfdc::decoupler_etfe(x_out1, &s, x_out2, &s)?;
    let dy = dfdc::decoupler_etfe(y_out2, &s, y_out1, &s)?;
    let taps_x = dfdc::windowed_fir_taps(&dx, d.taps)?;
    let taps_y = dfdc::windowed_fir_taps(&dy, d.taps)?;
    let mut max_error_db = [0.0; 2];
    let mut max_phase_error_deg = [0.0; 2];
    let mut coupling_residual_db = [f64::NEG_INFINITY; 2];
    for (i, taps) in [&taps_x, &taps_y].into_iter().enumerate() {
        for f in setup.dfdc_check_freqs() {
            let w = core::f64::consts::TAU * f;
            let h = fir_advanced_response(taps, w * setup.ts);
            let dtrue = setup.true_decoupler_jw(i, w);
            let ratio = h / dtrue;
            max_error_db[i] = f64::max(max_error_db[i], (20.0 * ratio.norm().log10()).abs());
            max_phase_error_deg[i] =
                f64::max(max_phase_error_deg[i], ratio.arg().to_degrees().abs());
            coupling_residual_db[i] = f64::max(
                coupling_residual_db[i],
                20.0 * (Complex::new(1.0, 0.0) - ratio).norm().log10(),
            );
        }
    }
    Ok(DfdcResult {
        design: DfdcDesign { taps_x, taps_y },
        max_error_db,
        max_phase_error_deg,
        coupling_residual_db,
    })
}

/// Closed-loop −3 dB bandwidth (Hz), phase margin (deg) and gain margin (dB) of `axis`'s
/// decoupled loop `P_ii C` (Fig. 7).
pub fn axis_loop_analysis(setup: &Setup, axis: usize) -> Result<(f64, f64, f64), StageError> {
    let p = setup.direct(axis);
    let l = afc_core::frequency::Series(p, &setup.controller);
    let bw = feedback::bandwidth_hz(&feedback::Complementary(&l), setup.fs)
        .ok_or(StageError::NoBandwidth)?;
    let m = diso_plant::analysis::margins(&l, setup.fs);
    Ok((bw, m.phase_margin_deg, m.gain_margin_db))
}

/// Closed-loop bandwidth and phase margin of the x axis (Fig. 7).
pub fn bandwidth_and_margin(setup: &Setup) -> Result<(f64, f64), StageError> {
    axis_loop_analysis(setup, 0).map(|(bw, pm, _)| (bw, pm))
}
