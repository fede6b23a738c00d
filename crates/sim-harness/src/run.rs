//! `nanoservo run FILE.toml`: design what is `auto`, analyse the loop, simulate it with
//! [`crate::sim::simulate`], summarize, and write figures and traces.
//!
//! # The loop a scenario describes
//! Actuator `i` has a ZOH-discretized plant `P_i`, a main controller `C_i`, a notch cascade
//! `N_i` (product of sections) and an optional command limit. The measured displacement is
//! `y = Σ y_i + d + n` (disturbances `d`, noise `n`), the error `e = r − y`, and
//! - without AFC: `u_i = N_i C_i e`, loop gain `L = Σ P_i C_i N_i` (the AFC-DISO paper's
//!   `L_tp`, Section III);
//! - with a per-actuator bank `F_i` (injection after `C_i`, before `N_i`):
//!   `u_i = N_i (C_i e + F_i e)`, `L = Σ P_i N_i (C_i + F_i)`;
//! - with a shared bank `F` at the controller inputs: `u_i = N_i C_i (e + F e)`,
//!   `L = (1 + F) Σ P_i C_i N_i`.
//!
//! `F` is the bank's LTI equivalent (eq. (14), [`afc_core::AfcChannel::lti_equivalent`]).
//! Margins and `max |S|` use [`diso_plant::analysis`]; stability is decided by the largest
//! eigenvalue magnitude of the closed-loop state space (`C_i` realized from the sections of
//! [`afc_core::Iir`], which removes unit-circle pole/zero cancellations).
//!
//! θ `auto`: a shared bank uses eq. (15) (`θ_i = ∠L(e^{jω_iT})`, [`afc_core::afc::design::theta_eq15`]);
//! a per-actuator bank uses the angle of its injection path `G_i = P_i N_i / (1 + L_base)`
//! ([`afc_core::afc::design::theta_for_path`], the before-notch form of eqs. (20)/(21)).

use crate::metrics;
use crate::report::{num, opt_num, Table};
use crate::scenario_file::{
    self as sf, located, OneOrMany, PlantKind, ReferenceKind, Scenario, ScenarioError, Theta,
};
use crate::sim::{self, ModalPlant, Trace};
use crate::svg::{Axis, Figure, Panel, Series};
use afc_core::afc::design as afc_design;
use afc_core::frequency::FnResponse;
use afc_core::{
    AfcChannel, AfcChannelState, Biquad, Complex, Df2tState, FrequencyResponse, Iir, IirState,
    Saturation,
};
use diso_plant::analysis::{margins, sensitivity_peak};
use diso_plant::{DiscreteSs, DiscreteTf, ModalSum, ModalZohPlant, Mode, StateSpace, Tf, Zpk};
use serde::Serialize;
use std::path::Path;

/// Capacity (order) of a main controller as an [`Iir`].
pub const CONTROLLER_CAPACITY: usize = 8;

/// The designed discrete plant of one actuator.
#[derive(Clone, Debug)]
pub enum DiscretePlant {
    /// Modal sum: exact ZOH mode by mode (frequency response from the modes).
    Modal {
        /// the continuous model
        model: ModalSum,
        /// ZOH of each mode
        modes: Vec<DiscreteTf>,
    },
    /// Any other form: ZOH of its state space.
    Ss(DiscreteTf),
}

/// One designed actuator chain.
#[derive(Clone, Debug)]
pub struct ActuatorDesign {
    /// name from the file
    pub name: String,
    /// discrete plant, for the frequency response and the simulation
    pub plant: DiscretePlant,
    /// the plant as a state space (ZOH)
    pub plant_ss: DiscreteSs,
    /// main controller as given (frequency response)
    pub controller_tf: DiscreteTf,
    /// main controller as run-time sections
    pub controller: Iir<f64, CONTROLLER_CAPACITY>,
    /// notch sections (cascade)
    pub notches: Vec<Biquad<f64>>,
    /// command limit
    pub limit: Option<Saturation<f64>>,
    /// stroke for the report
    pub stroke: Option<f64>,
    /// per-actuator AFC bank (before-notch injection)
    pub afc: Vec<AfcChannel<f64>>,
    /// whether each θ of `afc` was designed (`auto`)
    pub afc_auto: bool,
}

impl ActuatorDesign {
    /// `P_i(e^{jωT})`.
    pub fn plant_response(&self, w: f64) -> Complex<f64> {
        match &self.plant {
            DiscretePlant::Modal { modes, .. } => modes.iter().map(|m| m.freq_response(w)).sum(),
            DiscretePlant::Ss(tf) => tf.freq_response(w),
        }
    }
    /// `N_i(e^{jωT})`.
    pub fn notch_response(&self, w: f64) -> Complex<f64> {
        self.notches
            .iter()
            .fold(Complex::new(1.0, 0.0), |acc, n| acc * n.freq_response(w))
    }
    /// `P_i C_i N_i`.
    pub fn branch_response(&self, w: f64) -> Complex<f64> {
        self.plant_response(w) * self.controller_tf.freq_response(w) * self.notch_response(w)
    }
}

/// A designed scenario: every coefficient the loop runs with.
#[derive(Clone, Debug)]
pub struct Design {
    /// sample rate, Hz
    pub fs_hz: f64,
    /// the actuators
    pub actuators: Vec<ActuatorDesign>,
    /// the shared bank (empty: none)
    pub shared_afc: Vec<AfcChannel<f64>>,
    /// whether the shared θ were designed
    pub shared_afc_auto: bool,
}

fn bank_response(bank: &[AfcChannel<f64>], w: f64) -> Complex<f64> {
    bank.iter().map(|c| c.freq_response(w)).sum()
}

impl Design {
    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        1.0 / self.fs_hz
    }
    /// Base loop `L = Σ P_i C_i N_i` at `ωT`.
    pub fn base_loop(&self, w: f64) -> Complex<f64> {
        self.actuators.iter().map(|a| a.branch_response(w)).sum()
    }
    /// Whether any AFC bank is present.
    pub fn has_afc(&self) -> bool {
        !self.shared_afc.is_empty() || self.actuators.iter().any(|a| !a.afc.is_empty())
    }
    /// Loop gain with the AFC banks' LTI equivalents (module docs).
    pub fn afc_loop(&self, w: f64) -> Complex<f64> {
        let one = Complex::new(1.0, 0.0);
        let per: Complex<f64> = self
            .actuators
            .iter()
            .map(|a| {
                a.plant_response(w)
                    * a.notch_response(w)
                    * (a.controller_tf.freq_response(w) + bank_response(&a.afc, w))
            })
            .sum();
        (one + bank_response(&self.shared_afc, w)) * per
    }

    /// Closed-loop state space `L/(1 + L)` (with the banks when `with_afc`).
    pub fn closed_loop(&self, with_afc: bool) -> Result<DiscreteSs, String> {
        let ts = self.ts();
        let e = |e: diso_plant::PlantError| e.to_string();
        let mut total: Option<DiscreteSs> = None;
        for a in &self.actuators {
            let mut k = iir_realization(&a.controller, ts)?;
            if with_afc && !a.afc.is_empty() {
                k = k.parallel(&bank_realization(&a.afc, ts)?).map_err(e)?;
            }
            for n in &a.notches {
                k = k
                    .series(&DiscreteSs::from_biquad(n, ts).map_err(e)?)
                    .map_err(e)?;
            }
            let branch = k.series(&a.plant_ss).map_err(e)?;
            total = Some(match total {
                None => branch,
                Some(t) => t.parallel(&branch).map_err(e)?,
            });
        }
        let mut l = total.ok_or("no actuator")?;
        if with_afc && !self.shared_afc.is_empty() {
            let f = DiscreteSs::static_gain(1.0, ts)
                .map_err(e)?
                .parallel(&bank_realization(&self.shared_afc, ts)?)
                .map_err(e)?;
            l = f.series(&l).map_err(e)?;
        }
        l.unity_feedback().map_err(e)
    }
}

/// Minimal realization `gain · Π sections` of an [`Iir`] (one state per pole; first-order
/// sections, stored with `b2 = a2 = 0`, get one state).
pub fn iir_realization<const N: usize>(iir: &Iir<f64, N>, ts: f64) -> Result<DiscreteSs, String> {
    let mut ss = DiscreteSs::static_gain(iir.gain(), ts).map_err(|e| e.to_string())?;
    for s in iir.sections() {
        let trim = |c: [f64; 3]| {
            let mut v = c.to_vec();
            while v.len() > 1 && v.last() == Some(&0.0) {
                v.pop();
            }
            v
        };
        let tf = DiscreteTf::new(trim(s.b()), trim(s.a()), ts).map_err(|e| e.to_string())?;
        ss = ss
            .series(&DiscreteSs::from_tf(&tf))
            .map_err(|e| e.to_string())?;
    }
    Ok(ss)
}

fn bank_realization(bank: &[AfcChannel<f64>], ts: f64) -> Result<DiscreteSs, String> {
    let mut f: Option<DiscreteSs> = None;
    for c in bank {
        let s = DiscreteSs::from_biquad(&c.lti_equivalent(), ts).map_err(|e| e.to_string())?;
        f = Some(match f {
            None => s,
            Some(t) => t.parallel(&s).map_err(|e| e.to_string())?,
        });
    }
    f.ok_or_else(|| "empty AFC bank".to_string())
}

/// Context for located errors.
struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn err<T>(
        &self,
        span: core::ops::Range<usize>,
        msg: impl Into<String>,
    ) -> Result<T, ScenarioError> {
        Err(located(self.file, self.src, span, msg))
    }
}

fn discretize(
    ctx: &Ctx<'_>,
    p: &toml::Spanned<sf::Plant>,
    ts: f64,
) -> Result<(DiscretePlant, DiscreteSs), ScenarioError> {
    let span = p.span();
    let pl = p.get_ref();
    let fail =
        |e: diso_plant::PlantError| located(ctx.file, ctx.src, span.clone(), format!("plant: {e}"));
    let need = |what: &str| {
        located(
            ctx.file,
            ctx.src,
            span.clone(),
            format!("plant of kind {:?} needs `{what}`", pl.kind),
        )
    };
    let cx = |v: &[[f64; 2]]| {
        v.iter()
            .map(|z| Complex::new(z[0], z[1]))
            .collect::<Vec<_>>()
    };
    let mat = |m: &Vec<Vec<f64>>, what: &str| -> Result<nalgebra::DMatrix<f64>, ScenarioError> {
        let rows = m.len();
        let cols = m.first().map_or(0, Vec::len);
        if m.iter().any(|r| r.len() != cols) {
            return Err(located(
                ctx.file,
                ctx.src,
                span.clone(),
                format!("plant `{what}`: rows of unequal length"),
            ));
        }
        Ok(nalgebra::DMatrix::from_fn(rows, cols, |i, j| m[i][j]))
    };
    match pl.kind {
        PlantKind::Modal => {
            let modes = pl.modes.as_ref().ok_or_else(|| need("modes"))?;
            let g = ModalSum::new(
                modes
                    .iter()
                    .map(|m| Mode::from_hz(m.alpha, m.zeta, m.f0_hz))
                    .collect(),
            )
            .map_err(fail)?;
            let g = match pl.added_mass_ratio {
                Some(mu) => g.mass_loaded(mu).map_err(fail)?,
                None => g,
            };
            let ss = g.c2d_zoh(ts).map_err(fail)?;
            let modes = g.c2d_zoh_modes(ts).map_err(fail)?;
            Ok((DiscretePlant::Modal { model: g, modes }, ss))
        }
        kind => {
            if pl.added_mass_ratio.is_some() {
                return Err(located(
                    ctx.file,
                    ctx.src,
                    span.clone(),
                    format!(
                        "plant of kind {kind:?}: `added_mass_ratio` applies to kind = \"modal\""
                    ),
                ));
            }
            let cont: StateSpace = match kind {
                PlantKind::Tf => Tf::new(
                    pl.num.clone().ok_or_else(|| need("num"))?,
                    pl.den.clone().ok_or_else(|| need("den"))?,
                )
                .map_err(fail)?
                .to_state_space(),
                PlantKind::Zpk => Zpk::new(
                    cx(pl.zeros.as_deref().unwrap_or(&[])),
                    cx(pl.poles.as_deref().ok_or_else(|| need("poles"))?),
                    pl.gain.ok_or_else(|| need("gain"))?,
                )
                .map_err(fail)?
                .to_tf()
                .map_err(fail)?
                .to_state_space(),
                _ => {
                    let a = mat(pl.a.as_ref().ok_or_else(|| need("a"))?, "a")?;
                    let b = mat(pl.b.as_ref().ok_or_else(|| need("b"))?, "b")?;
                    let c = mat(pl.c.as_ref().ok_or_else(|| need("c"))?, "c")?;
                    let d = match &pl.d {
                        Some(d) => mat(d, "d")?,
                        None => nalgebra::DMatrix::zeros(1, 1),
                    };
                    StateSpace::new(a, b, c, d).map_err(fail)?
                }
            };
            if cont.inputs() != 1 || cont.outputs() != 1 {
                return Err(located(
                    ctx.file,
                    ctx.src,
                    span.clone(),
                    "plant: must be SISO (one input, one output)",
                ));
            }
            let ss = diso_plant::c2d::zoh(&cont, ts).map_err(fail)?;
            let tf = ss.to_tf().map_err(fail)?;
            Ok((DiscretePlant::Ss(tf), ss))
        }
    }
}

fn per_channel(
    ctx: &Ctx<'_>,
    span: core::ops::Range<usize>,
    v: &OneOrMany,
    n: usize,
    what: &str,
) -> Result<Vec<f64>, ScenarioError> {
    match v {
        OneOrMany::One(x) => Ok(vec![*x; n]),
        OneOrMany::Many(xs) if xs.len() == n => Ok(xs.clone()),
        OneOrMany::Many(xs) => ctx.err(
            span,
            format!("afc: `{what}` has {} values for {n} harmonics (give one value or one per harmonic)", xs.len()),
        ),
    }
}

/// `θ` per channel: `Some(given)` or `None` (auto).
fn thetas(
    ctx: &Ctx<'_>,
    span: core::ops::Range<usize>,
    t: &Theta,
    n: usize,
) -> Result<Option<Vec<f64>>, ScenarioError> {
    match t {
        Theta::AutoDefault => Ok(None),
        Theta::Word(w) if w == "auto" => Ok(None),
        Theta::Word(w) => ctx.err(
            span,
            format!("afc: theta_deg = \"{w}\": expected \"auto\" or a list of degrees"),
        ),
        Theta::Given(v) if v.len() == n => Ok(Some(v.clone())),
        Theta::Given(v) => ctx.err(
            span,
            format!("afc: theta_deg has {} values for {n} harmonics", v.len()),
        ),
    }
}

fn bank(
    ctx: &Ctx<'_>,
    spec: &toml::Spanned<sf::AfcSpec>,
    fs: f64,
    auto_theta: &dyn Fn(f64) -> f64,
) -> Result<(Vec<AfcChannel<f64>>, bool), ScenarioError> {
    let span = spec.span();
    let s = spec.get_ref();
    let n = s.harmonics_hz.len();
    if n == 0 {
        return ctx.err(span, "afc: `harmonics_hz` is empty");
    }
    let lambda = per_channel(ctx, span.clone(), &s.lambda, n, "lambda")?;
    let given = thetas(ctx, span.clone(), &s.theta_deg, n)?;
    let auto = given.is_none();
    let mut out = Vec::with_capacity(n);
    for (i, (&f, &l)) in s.harmonics_hz.iter().zip(&lambda).enumerate() {
        let wt = 2.0 * std::f64::consts::PI * f / fs;
        let th = match &given {
            Some(v) => v.get(i).copied().unwrap_or(0.0).to_radians(),
            None => auto_theta(wt),
        };
        let ch = match s.period_samples {
            None => AfcChannel::new(f, fs, l, th),
            Some(m) => {
                let h = f * f64::from(m) / fs;
                if (h - h.round()).abs() > 1e-9 * h.abs().max(1.0) || h.round() < 1.0 {
                    return ctx.err(
                        span,
                        format!(
                            "afc: harmonic {f} Hz is not a multiple of fs/period_samples = {} Hz",
                            fs / f64::from(m)
                        ),
                    );
                }
                AfcChannel::from_period(h.round() as u32, m, l, th)
            }
        };
        out.push(ch.map_err(|e| {
            located(
                ctx.file,
                ctx.src,
                span.clone(),
                format!("afc: harmonic {f} Hz: {e}"),
            )
        })?);
    }
    Ok((out, auto))
}

/// Designs every coefficient of a parsed scenario (`src` and `file` for error locations).
pub fn design(s: &Scenario, file: &str, src: &str) -> Result<Design, ScenarioError> {
    let ctx = Ctx { file, src };
    let fs = s.sample_rate(file, src)?;
    let ts = 1.0 / fs;
    let Some(actuators) = s.actuator.as_ref().filter(|a| !a.get_ref().is_empty()) else {
        let span = s.actuator.as_ref().map_or(0..0, toml::Spanned::span);
        return ctx.err(span, "expected at least one [[actuator]]");
    };
    let mut acts = Vec::new();
    for a in actuators.get_ref() {
        let (plant, plant_ss) = discretize(&ctx, &a.plant, ts)?;
        let (num, den, cspan) = match &a.controller {
            Some(c) => (c.get_ref().num.clone(), c.get_ref().den.clone(), c.span()),
            None => (vec![1.0], vec![1.0], actuators.span()),
        };
        let controller_tf = DiscreteTf::new(num.clone(), den.clone(), ts).map_err(|e| {
            located(
                file,
                src,
                cspan.clone(),
                format!("controller of `{}`: {e}", a.name),
            )
        })?;
        let controller = Iir::<f64, CONTROLLER_CAPACITY>::new(&num, &den).map_err(|e| {
            located(
                file,
                src,
                cspan.clone(),
                format!(
                    "controller of `{}` (order ≤ {CONTROLLER_CAPACITY}): {e}",
                    a.name
                ),
            )
        })?;
        let mut notches = Vec::new();
        for n in &a.notch {
            let sp = n.span();
            let v = n.get_ref();
            let bq = match (v.f0_hz, v.zeta_num, v.zeta_den, v.b, v.a) {
                (Some(f0), Some(zn), Some(zd), None, None) => {
                    diso_plant::notch::matched_notch(fs, f0, zn, zd)
                        .map_err(|e| located(file, src, sp.clone(), format!("notch: {e}")))?
                }
                (None, None, None, Some(b), Some(aa)) => Biquad::new(b, aa)
                    .map_err(|e| located(file, src, sp.clone(), format!("notch: {e}")))?,
                _ => {
                    return ctx.err(
                        sp,
                        "notch: expected either f0_hz, zeta_num and zeta_den, or b and a",
                    )
                }
            };
            notches.push(bq);
        }
        let limit = match (a.command_limit, a.command_limit_from_stroke, a.stroke) {
            (Some(_), true, _) => {
                return ctx.err(
                    a.plant.span(),
                    format!(
                        "actuator `{}`: give command_limit or command_limit_from_stroke, not both",
                        a.name
                    ),
                )
            }
            (None, true, None) => {
                return ctx.err(
                    a.plant.span(),
                    format!(
                        "actuator `{}`: command_limit_from_stroke needs `stroke`",
                        a.name
                    ),
                )
            }
            (None, true, Some(stroke)) => {
                let dc = match &plant {
                    DiscretePlant::Modal { model, .. } => model.dc_gain(),
                    DiscretePlant::Ss(tf) => tf.freq_response(0.0).re,
                };
                let v = 0.5 * stroke / dc.abs();
                Some(Saturation::new(-v, v).map_err(|e| {
                    located(
                        file,
                        src,
                        a.plant.span(),
                        format!(
                            "command limit of `{}` from stroke {stroke} and DC gain {dc}: {e}",
                            a.name
                        ),
                    )
                })?)
            }
            (Some([lo, hi]), false, _) => Some(Saturation::new(lo, hi).map_err(|e| {
                located(
                    file,
                    src,
                    a.plant.span(),
                    format!("command_limit of `{}`: {e}", a.name),
                )
            })?),
            (None, false, _) => None,
        };
        acts.push(ActuatorDesign {
            name: a.name.clone(),
            plant,
            plant_ss,
            controller_tf,
            controller,
            notches,
            limit,
            stroke: a.stroke,
            afc: Vec::new(),
            afc_auto: false,
        });
    }
    let mut d = Design {
        fs_hz: fs,
        actuators: acts,
        shared_afc: Vec::new(),
        shared_afc_auto: false,
    };
    // `afc_scheme` selects the banks that run (shared, per actuator).
    let (use_shared, use_own) = match s.afc_scheme.as_ref().map(|x| (*x.get_ref(), x.span())) {
        None | Some((sf::AfcScheme::All, _)) => (true, true),
        Some((sf::AfcScheme::None, _)) => (false, false),
        Some((sf::AfcScheme::Shared, sp)) if s.afc.is_none() => {
            return ctx.err(sp, "afc_scheme = \"shared\" needs a shared [afc] bank")
        }
        Some((sf::AfcScheme::Shared, _)) => (true, false),
        Some((sf::AfcScheme::PerActuator, sp))
            if actuators.get_ref().iter().all(|a| a.afc.is_none()) =>
        {
            return ctx.err(
                sp,
                "afc_scheme = \"per_actuator\" needs an [actuator.afc] bank",
            )
        }
        Some((sf::AfcScheme::PerActuator, _)) => (false, true),
    };
    // θ auto needs the base loop, so the banks come after the chains.
    let base = d.clone();
    for (i, a) in actuators.get_ref().iter().enumerate() {
        if let Some(spec) = a.afc.as_ref().filter(|_| use_own) {
            let ad = base
                .actuators
                .get(i)
                .ok_or("index")
                .map_err(|m| located(file, src, spec.span(), m))?;
            let path = FnResponse(|w: f64| {
                ad.plant_response(w) * ad.notch_response(w)
                    / (Complex::new(1.0, 0.0) + base.base_loop(w))
            });
            let auto = |wt: f64| afc_design::theta_for_path(&path, wt);
            let (b, au) = bank(&ctx, spec, fs, &auto)?;
            if let Some(t) = d.actuators.get_mut(i) {
                t.afc = b;
                t.afc_auto = au;
            }
        }
    }
    if let Some(spec) = s.afc.as_ref().filter(|_| use_shared) {
        let l = FnResponse(|w: f64| base.base_loop(w));
        let auto = |wt: f64| afc_design::theta_eq15(&l, wt);
        let (b, au) = bank(&ctx, spec, fs, &auto)?;
        d.shared_afc = b;
        d.shared_afc_auto = au;
    }
    Ok(d)
}

/// Margins, `max |S|` and closed-loop stability of one loop gain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopReport {
    /// worst gain margin, dB (`inf`: no phase crossover; JSON `null`)
    pub gain_margin_db: f64,
    /// where it is measured, Hz
    pub phase_crossover_hz: Option<f64>,
    /// worst phase margin, deg
    pub phase_margin_deg: f64,
    /// where it is measured, Hz
    pub gain_crossover_hz: Option<f64>,
    /// `max |S|` over the analysis band, dB
    pub max_sensitivity_db: f64,
    /// its frequency, Hz
    pub max_sensitivity_at_hz: f64,
    /// largest closed-loop eigenvalue magnitude
    pub closed_loop_max_pole_magnitude: f64,
    /// `closed_loop_max_pole_magnitude < 1`
    pub stable: bool,
}

/// Margins ([`margins`]), `max |S|` over `band` Hz ([`sensitivity_peak`]) of the loop gain
/// `l` at sample rate `fs` Hz, and the stability of its closed loop `cl` (largest eigenvalue
/// magnitude `< 1`). Used by `run` and `sweep`.
pub fn loop_report(
    l: &impl FrequencyResponse<f64>,
    fs: f64,
    band: [f64; 2],
    cl: &DiscreteSs,
) -> LoopReport {
    let m = margins(l, fs);
    let (s_db, s_hz) = sensitivity_peak(l, fs, band[0], band[1]);
    let p = cl.max_pole_magnitude();
    LoopReport {
        gain_margin_db: m.gain_margin_db,
        phase_crossover_hz: m.phase_crossover_hz,
        phase_margin_deg: m.phase_margin_deg,
        gain_crossover_hz: m.gain_crossover_hz,
        max_sensitivity_db: s_db,
        max_sensitivity_at_hz: s_hz,
        closed_loop_max_pole_magnitude: p,
        stable: p < 1.0,
    }
}

/// One AFC bank as designed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BankReport {
    /// `"shared"` or the actuator's name
    pub bank: String,
    /// channel frequencies, Hz
    pub harmonics_hz: Vec<f64>,
    /// λ per channel
    pub lambda: Vec<f64>,
    /// θ per channel, deg
    pub theta_deg: Vec<f64>,
    /// `"auto (eq. 15)"`, `"auto (injection path)"` or `"given"`
    pub theta_source: &'static str,
}

/// One actuator in the simulation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActuatorSummary {
    /// name
    pub name: String,
    /// `max |y_i|` over the run, output units
    pub max_abs_output: f64,
    /// the stroke from the file
    pub stroke: Option<f64>,
    /// `max |y_i| ≤ stroke` (`null` without a stroke)
    pub within_stroke: Option<bool>,
    /// `max |u_i|` over the run, command units
    pub max_abs_command: f64,
    /// `[min, max]` from the file
    pub command_limit: Option<[f64; 2]>,
    /// fraction of ticks with the command at a limit
    pub saturated_fraction: f64,
}

/// The simulation summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimSummary {
    /// simulated time, s
    pub duration_s: f64,
    /// evaluation window start, s
    pub evaluated_from_s: f64,
    /// RMS of `e` over the window
    pub error_rms: f64,
    /// `max |e|` over the window
    pub error_max: f64,
    /// `[f_hz, amplitude]` of `e` at each AFC harmonic and disturbance frequency
    pub harmonic_residuals: Vec<[f64; 2]>,
    /// per actuator
    pub actuators: Vec<ActuatorSummary>,
}

/// What `nanoservo run` reports (`--json` prints this object).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// the scenario's name
    pub name: String,
    /// Hz
    pub sample_rate_hz: f64,
    /// the loop without AFC
    pub base_loop: LoopReport,
    /// the loop with the banks' LTI equivalents (`null` without AFC)
    pub afc_loop: Option<LoopReport>,
    /// the designed banks
    pub afc_banks: Vec<BankReport>,
    /// `null` when `duration_s = 0`
    pub simulation: Option<SimSummary>,
}

/// The run-time controller of a [`Design`] (implements [`sim::Controller`]).
///
/// # Anti-windup (actuators with a command limit)
/// - **AFC banks** freeze as in [`afc_core::diso::DisoController`]: a bank that drives an
///   actuator whose command was clipped in the previous tick does not learn in this tick
///   ([`AfcChannel::tick_frozen`]: `p`, `q` held exactly, output and oscillator continue).
///   A per-actuator bank freezes on its own actuator; the shared bank freezes when any
///   actuator was clipped. (One tick of latency: the bank learns before the command exists.)
/// - **Main controllers** use conditional integration (clamping): in a tick whose command is
///   clipped, the controller's state update is undone when it would push the next command
///   further past the violated limit (its zero-input response from the new state exceeds the
///   one from the old state in that direction). For `C = k/(1 − z^-1)` this is the classic
///   "stop integrating while saturated and the error drives further into the limit".
///   `afc_core::diso::DisoController` does not clamp its controllers; this one does, because
///   a scenario's controller may integrate (e.g. `scenarios/piezo_two_mode.toml`).
///
/// Nothing changes in a tick that follows an unclipped tick and is itself unclipped, so a run
/// that never saturates is bit-identical to one without the mechanism.
pub struct ScenarioController {
    design: Design,
    ctl_state: Vec<IirState<f64, CONTROLLER_CAPACITY>>,
    notch_state: Vec<Vec<Df2tState<f64>>>,
    afc_state: Vec<Vec<AfcChannelState<f64>>>,
    shared_state: Vec<AfcChannelState<f64>>,
    disturbances: Vec<sf::Disturbance>,
    noise: Option<(f64, Rng)>,
    k: usize,
    /// ticks at a limit, per actuator
    pub saturated: Vec<usize>,
    /// the command of each actuator was clipped in the last tick (drives the bank freeze)
    last_saturated: Vec<bool>,
    /// anti-windup on (the default; see the type docs)
    anti_windup: bool,
}

impl ScenarioController {
    /// Rest state.
    pub fn new(
        design: Design,
        disturbances: Vec<sf::Disturbance>,
        noise: Option<sf::Noise>,
    ) -> Self {
        let n = design.actuators.len();
        Self {
            ctl_state: vec![IirState::default(); n],
            notch_state: design
                .actuators
                .iter()
                .map(|a| vec![Df2tState::default(); a.notches.len()])
                .collect(),
            afc_state: design
                .actuators
                .iter()
                .map(|a| vec![AfcChannelState::default(); a.afc.len()])
                .collect(),
            shared_state: vec![AfcChannelState::default(); design.shared_afc.len()],
            disturbances,
            noise: noise.map(|n| (n.std, Rng::new(n.seed))),
            k: 0,
            saturated: vec![0; n],
            last_saturated: vec![false; n],
            anti_windup: true,
            design,
        }
    }
}

impl ScenarioController {
    /// The same controller with the anti-windup switched off (banks and controllers keep
    /// integrating while clipped): for comparisons; `run` always uses it on.
    pub fn without_anti_windup(mut self) -> Self {
        self.anti_windup = false;
        self
    }
}

impl sim::Controller for ScenarioController {
    fn errors(&self) -> usize {
        1
    }
    fn step(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let t = self.k as f64 / self.design.fs_hz;
        self.k += 1;
        let d: f64 = self
            .disturbances
            .iter()
            .map(|d| {
                d.amplitude
                    * (2.0 * std::f64::consts::PI * d.frequency_hz * t + d.phase_deg.to_radians())
                        .sin()
            })
            .sum();
        let n = self.noise.as_mut().map_or(0.0, |(s, rng)| *s * rng.gauss());
        let err = r.first().copied().unwrap_or(0.0) - (y.iter().sum::<f64>() + d + n);
        if let Some(e0) = e.first_mut() {
            *e0 = err;
        }
        let freeze_shared = self.anti_windup && self.last_saturated.iter().any(|&x| x);
        let shared: f64 = self
            .design
            .shared_afc
            .iter()
            .zip(self.shared_state.iter_mut())
            .map(|(c, s)| {
                if freeze_shared {
                    c.tick_frozen(s)
                } else {
                    c.tick(s, err)
                }
            })
            .sum();
        for (i, a) in self.design.actuators.iter().enumerate() {
            let (Some(cs), Some(ns), Some(fs), Some(ui), Some(last)) = (
                self.ctl_state.get_mut(i),
                self.notch_state.get_mut(i),
                self.afc_state.get_mut(i),
                u.get_mut(i),
                self.last_saturated.get_mut(i),
            ) else {
                continue;
            };
            let before = *cs;
            let mut v = a.controller.process(cs, err + shared);
            let freeze = self.anti_windup && *last;
            v += a
                .afc
                .iter()
                .zip(fs.iter_mut())
                .map(|(c, s)| {
                    if freeze {
                        c.tick_frozen(s)
                    } else {
                        c.tick(s, err)
                    }
                })
                .sum::<f64>();
            for (n, s) in a.notches.iter().zip(ns.iter_mut()) {
                v = n.process(s, v);
            }
            let mut hit = false;
            if let Some(lim) = &a.limit {
                let (x, h) = lim.apply_flagged(v);
                hit = h;
                if hit {
                    // conditional integration: undo the update if it drives further past
                    // the violated limit (type docs)
                    let past = v - x; // > 0: above max, < 0: below min
                    let (mut s_new, mut s_old) = (*cs, before);
                    let drift = a.controller.process(&mut s_new, 0.0)
                        - a.controller.process(&mut s_old, 0.0);
                    if self.anti_windup && drift * past > 0.0 {
                        *cs = before;
                    }
                    if let Some(c) = self.saturated.get_mut(i) {
                        *c += 1;
                    }
                }
                v = x;
            }
            *last = hit;
            *ui = v;
        }
    }
}

/// A SISO discrete state space advanced once per tick (`x ← A x + B u`, `y = C x + D u`
/// with `D` taken at the previous command: ZOH plants have `D = 0`).
#[derive(Clone, Debug)]
pub struct SsPlant {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    c: Vec<f64>,
    x: Vec<f64>,
}

impl SsPlant {
    /// From a ZOH state space (single input, single output).
    pub fn new(ss: &DiscreteSs) -> Self {
        let n = ss.order();
        Self {
            a: (0..n)
                .map(|i| (0..n).map(|j| ss.a()[(i, j)]).collect())
                .collect(),
            b: (0..n).map(|i| ss.b()[(i, 0)]).collect(),
            c: (0..n).map(|j| ss.c()[(0, j)]).collect(),
            x: vec![0.0; n],
        }
    }
}

impl sim::Plant for SsPlant {
    fn inputs(&self) -> usize {
        1
    }
    fn outputs(&self) -> usize {
        1
    }
    fn output(&self, y: &mut [f64]) {
        if let Some(v) = y.first_mut() {
            *v = self.c.iter().zip(&self.x).map(|(c, x)| c * x).sum();
        }
    }
    fn update(&mut self, u: &[f64]) {
        let u = u.first().copied().unwrap_or(0.0);
        let x: Vec<f64> = self
            .a
            .iter()
            .zip(&self.b)
            .map(|(row, b)| row.iter().zip(&self.x).map(|(a, x)| a * x).sum::<f64>() + b * u)
            .collect();
        self.x = x;
    }
}

/// xorshift64* with Box-Muller: reproducible Gaussian noise.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// Seeded (0 is mapped to 1).
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A standard normal sample.
    pub fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The reference samples `r(0..n)`.
pub fn reference_samples(
    s: &Scenario,
    file: &str,
    src: &str,
    n: usize,
) -> Result<Vec<f64>, ScenarioError> {
    let Some(spec) = &s.reference else {
        return Ok(vec![0.0; n]);
    };
    let span = spec.span();
    let r = spec.get_ref();
    let fs = *s.sample_rate_hz.get_ref();
    let periodic = matches!(
        r.kind,
        ReferenceKind::Square | ReferenceKind::Triangle | ReferenceKind::Sine
    );
    if periodic && !(r.frequency_hz > 0.0 && r.frequency_hz < fs / 2.0) {
        return Err(located(
            file,
            src,
            span,
            format!(
                "reference: frequency_hz = {}: expected 0 < f < fs/2",
                r.frequency_hz
            ),
        ));
    }
    let phase = |k: usize| (k as f64 * r.frequency_hz / fs).fract();
    let out = match r.kind {
        ReferenceKind::Zero => vec![0.0; n],
        ReferenceKind::Square => (0..n)
            .map(|k| {
                if phase(k) < 0.5 {
                    r.amplitude
                } else {
                    -r.amplitude
                }
            })
            .collect(),
        ReferenceKind::Sine => (0..n)
            .map(|k| r.amplitude * (2.0 * std::f64::consts::PI * phase(k)).sin())
            .collect(),
        ReferenceKind::Triangle => {
            if !(0.0..1.0).contains(&r.blend) {
                return Err(located(
                    file,
                    src,
                    span,
                    format!("reference: blend = {}: expected 0 ≤ blend < 1", r.blend),
                ));
            }
            (0..n)
                .map(|k| r.amplitude * blended_triangle(phase(k), r.blend))
                .collect()
        }
        ReferenceKind::Prbs => {
            let hold = r.hold_samples.unwrap_or(1).max(1);
            let mut lfsr: u16 = r.seed.map_or(1, |s| (s as u16).max(1));
            let mut v = Vec::with_capacity(n);
            let mut level = r.amplitude;
            for k in 0..n {
                if k % hold == 0 {
                    // x^16 + x^14 + x^13 + x^11 + 1 (maximal length, period 65535)
                    let bit = (lfsr ^ (lfsr >> 2) ^ (lfsr >> 3) ^ (lfsr >> 5)) & 1;
                    lfsr = (lfsr >> 1) | (bit << 15);
                    level = if lfsr & 1 == 1 {
                        r.amplitude
                    } else {
                        -r.amplitude
                    };
                }
                v.push(level);
            }
            v
        }
        ReferenceKind::Raster | ReferenceKind::Star => {
            return Err(located(
                file,
                src,
                span,
                "reference: kind = \"raster\" / \"star\" is a 2-axis (x, y) reference; \
                 expected a [coupled] stage (an [[actuator]] stage has one output)",
            ))
        }
        ReferenceKind::Csv => {
            let Some(p) = &r.path else {
                return Err(located(
                    file,
                    src,
                    span,
                    "reference: kind = \"csv\" needs `path`",
                ));
            };
            let path = s.base_dir.join(p);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                located(
                    file,
                    src,
                    span.clone(),
                    format!("reference: cannot read {}: {e}", path.display()),
                )
            })?;
            let col = r.column.unwrap_or(0);
            let mut v = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let cell = line.split(',').nth(col).unwrap_or("").trim();
                match cell.parse::<f64>() {
                    Ok(x) => v.push(x),
                    Err(_) if i == 0 => {} // header
                    Err(_) => {
                        return Err(located(
                            file,
                            src,
                            span,
                            format!(
                                "reference: {}:{}: column {col} is not a number",
                                path.display(),
                                i + 1
                            ),
                        ))
                    }
                }
            }
            let last = v.last().copied().unwrap_or(0.0);
            v.resize(n.max(v.len()), last);
            v.truncate(n);
            v
        }
    };
    Ok(out.into_iter().map(|x| x + r.offset).collect())
}

/// A unit triangle (`+1` at phase 0.25, `−1` at 0.75, 0 at 0) whose corners are parabolic
/// blends: the velocity ramps linearly over `blend` of each half period around each vertex
/// (trapezoidal velocity), then the result is scaled to peak 1.
pub fn blended_triangle(phase: f64, blend: f64) -> f64 {
    // velocity profile over one period; integrate analytically sampled at 4096 points
    let vel = |p: f64| {
        let w = blend * 0.5; // half-period fraction → period fraction
        let tri = |x: f64| {
            // signed distance to the vertex at 0.25 (+→−) and 0.75 (−→+)
            if w <= 0.0 {
                return if (0.25..0.75).contains(&x) { -1.0 } else { 1.0 };
            }
            let d1 = x - 0.25;
            let d2 = x - 0.75;
            if d1.abs() < w / 2.0 {
                -2.0 * d1 / w
            } else if d2.abs() < w / 2.0 {
                2.0 * d2 / w
            } else if !(0.25..0.75).contains(&x) {
                1.0
            } else {
                -1.0
            }
        };
        tri(p)
    };
    // numerical integral from 0 to phase (midpoint rule), normalized by the integral to 0.25
    let integ = |to: f64| {
        let m = 2048;
        let h = to / m as f64;
        (0..m).map(|i| vel((i as f64 + 0.5) * h)).sum::<f64>() * h
    };
    let peak = integ(0.25);
    if peak == 0.0 {
        0.0
    } else {
        integ(phase) / peak
    }
}

/// Everything `run` produced.
pub struct RunOutput {
    /// the report
    pub report: RunReport,
    /// the design
    pub design: Design,
    /// the trace (empty without simulation)
    pub trace: Option<Trace>,
}

/// Designs, analyses and simulates a parsed scenario.
pub fn run_scenario(s: &Scenario, file: &str, src: &str) -> Result<RunOutput, ScenarioError> {
    let d = design(s, file, src)?;
    let fs = d.fs_hz;
    let band = s
        .analysis
        .and_then(|a| a.sensitivity_band_hz)
        .unwrap_or([1.0, 0.99 * fs / 2.0]);
    let fail = |m: String| ScenarioError {
        file: file.to_string(),
        at: None,
        message: m,
    };
    let base_cl = d.closed_loop(false).map_err(fail)?;
    let base_loop = loop_report(&FnResponse(|w: f64| d.base_loop(w)), fs, band, &base_cl);
    let afc_loop = if d.has_afc() {
        let cl = d.closed_loop(true).map_err(fail)?;
        Some(loop_report(
            &FnResponse(|w: f64| d.afc_loop(w)),
            fs,
            band,
            &cl,
        ))
    } else {
        None
    };
    let mut afc_banks = Vec::new();
    let bank_rep = |name: &str, b: &[AfcChannel<f64>], auto: bool, how: &'static str| BankReport {
        bank: name.to_string(),
        harmonics_hz: b
            .iter()
            .map(|c| c.omega_t() * fs / (2.0 * std::f64::consts::PI))
            .collect(),
        lambda: b.iter().map(AfcChannel::lambda).collect(),
        theta_deg: b.iter().map(|c| c.theta().to_degrees()).collect(),
        theta_source: if auto { how } else { "given" },
    };
    if !d.shared_afc.is_empty() {
        afc_banks.push(bank_rep(
            "shared",
            &d.shared_afc,
            d.shared_afc_auto,
            "auto (eq. 15)",
        ));
    }
    for a in &d.actuators {
        if !a.afc.is_empty() {
            afc_banks.push(bank_rep(
                &a.name,
                &a.afc,
                a.afc_auto,
                "auto (injection path)",
            ));
        }
    }
    let n = (s.duration_s.max(0.0) * fs).round() as usize;
    let (simulation, trace) = if n == 0 {
        (None, None)
    } else {
        let r = reference_samples(s, file, src, n)?;
        let plants: Vec<Box<dyn sim::Plant>> = d
            .actuators
            .iter()
            .map(|a| -> Result<Box<dyn sim::Plant>, String> {
                Ok(match &a.plant {
                    DiscretePlant::Modal { model, .. } => Box::new(ModalPlant::new(
                        ModalZohPlant::new(model, 1.0 / fs).map_err(|e| e.to_string())?,
                    )),
                    DiscretePlant::Ss(_) => Box::new(SsPlant::new(&a.plant_ss)),
                })
            })
            .collect::<Result<_, _>>()
            .map_err(fail)?;
        let mut plant = sim::Diagonal(plants);
        let mut ctl = ScenarioController::new(d.clone(), s.disturbance.clone(), s.noise);
        // a bar on a terminal only (crate::progress), one step per TICKS_PER_UPDATE ticks
        let bar = crate::progress::Progress::new(crate::progress::sim_steps(n), "simulate");
        let tr = sim::simulate(
            &mut plant,
            &mut crate::progress::Ticking::new(&mut ctl, &bar),
            1,
            |k, rr| rr[0] = r.get(k).copied().unwrap_or(0.0),
            n,
            1.0 / fs,
        );
        bar.finish();
        let win = s
            .evaluate_last_s
            .map_or(n / 5, |w| ((w * fs).round() as usize).min(n))
            .max(1);
        let start = n - win;
        let e = tr.e.first().map_or(&[][..], |v| &v[start..]);
        let error_rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let error_max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut freqs: Vec<f64> = d
            .shared_afc
            .iter()
            .chain(d.actuators.iter().flat_map(|a| a.afc.iter()))
            .map(|c| c.omega_t() * fs / (2.0 * std::f64::consts::PI))
            .chain(s.disturbance.iter().map(|x| x.frequency_hz))
            .collect();
        freqs.sort_by(f64::total_cmp);
        freqs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let harmonic_residuals = freqs
            .iter()
            .map(|&f| [f, metrics::harmonic_amplitude(e, f, fs)])
            .collect();
        let actuators = d
            .actuators
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let maxabs = |v: Option<&Vec<f64>>| {
                    v.map_or(0.0, |v| v.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
                };
                let my = maxabs(tr.y.get(i));
                ActuatorSummary {
                    name: a.name.clone(),
                    max_abs_output: my,
                    stroke: a.stroke,
                    within_stroke: a.stroke.map(|s| my <= s),
                    max_abs_command: maxabs(tr.u.get(i)),
                    command_limit: a.limit.map(|l| [l.limits().0, l.limits().1]),
                    saturated_fraction: ctl.saturated.get(i).copied().unwrap_or(0) as f64
                        / n as f64,
                }
            })
            .collect();
        (
            Some(SimSummary {
                duration_s: n as f64 / fs,
                evaluated_from_s: start as f64 / fs,
                error_rms,
                error_max,
                harmonic_residuals,
                actuators,
            }),
            Some(tr),
        )
    };
    Ok(RunOutput {
        report: RunReport {
            name: s.name.clone(),
            sample_rate_hz: fs,
            base_loop,
            afc_loop,
            afc_banks,
            simulation,
        },
        design: d,
        trace,
    })
}

/// The human-readable summary.
pub fn render(r: &RunReport) -> String {
    let mut t = Table::new([
        "",
        "GM [dB]",
        "at [Hz]",
        "PM [deg]",
        "at [Hz]",
        "max|S| [dB]",
        "at [Hz]",
        "max |pole|",
        "stable",
    ])
    .title(format!(
        "scenario `{}` at {} Hz: loop analysis",
        r.name, r.sample_rate_hz
    ));
    let mut row = |name: &str, l: &LoopReport| {
        t.row([
            name.to_string(),
            num(l.gain_margin_db, 2),
            opt_num(l.phase_crossover_hz, 1),
            num(l.phase_margin_deg, 2),
            opt_num(l.gain_crossover_hz, 1),
            num(l.max_sensitivity_db, 2),
            num(l.max_sensitivity_at_hz, 1),
            num(l.closed_loop_max_pole_magnitude, 5),
            (if l.stable { "yes" } else { "NO" }).to_string(),
        ]);
    };
    row("base loop", &r.base_loop);
    if let Some(a) = &r.afc_loop {
        row("with AFC (LTI equivalent)", a);
    }
    let mut out = t.render();
    for b in &r.afc_banks {
        let mut t = Table::new(["harmonic [Hz]", "lambda", "theta [deg]"])
            .title(format!("AFC bank `{}` (theta {})", b.bank, b.theta_source));
        for ((f, l), th) in b.harmonics_hz.iter().zip(&b.lambda).zip(&b.theta_deg) {
            t.row([num(*f, 2), num(*l, 4), num(*th, 2)]);
        }
        out.push('\n');
        out.push_str(&t.render());
    }
    if let Some(s) = &r.simulation {
        let mut t = Table::new(["quantity", "value"]).title(format!(
            "simulation: {} s, evaluated over [{}, {}] s",
            s.duration_s, s.evaluated_from_s, s.duration_s
        ));
        t.row(["error RMS".to_string(), num(s.error_rms, 5)]);
        t.row(["error MAX".to_string(), num(s.error_max, 5)]);
        for [f, a] in &s.harmonic_residuals {
            t.row([format!("residual at {} Hz", num(*f, 2)), num(*a, 5)]);
        }
        for a in &s.actuators {
            t.row([
                format!("{}: max |y| (stroke)", a.name),
                format!("{} ({})", num(a.max_abs_output, 4), opt_num(a.stroke, 4)),
            ]);
            t.row([
                format!("{}: max |u| (limit), saturated", a.name),
                format!(
                    "{} ({}), {:.2} %",
                    num(a.max_abs_command, 4),
                    a.command_limit
                        .map_or("-".to_string(), |l| format!("{}..{}", l[0], l[1])),
                    100.0 * a.saturated_fraction
                ),
            ]);
        }
        out.push('\n');
        out.push_str(&t.render());
    }
    out
}

/// Writes `trace.csv`, `error.svg`, `outputs.svg` and `sensitivity.svg` of a run into `dir`
/// (created). The files are first written into a temporary sibling directory, then renamed,
/// so `dir` never holds a half-written set.
pub fn write_outputs(out: &RunOutput, dir: &Path) -> Result<(), String> {
    crate::staging::write_staged(dir, |tmp| write_into(out, tmp))
}

fn write_into(out: &RunOutput, dir: &Path) -> Result<(), String> {
    let w = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text).map_err(|e| format!("cannot write {name}: {e}"))
    };
    let fs = out.design.fs_hz;
    let freqs: Vec<f64> = (0..600)
        .map(|i| 10f64.powf(0.0 + (fs / 2.0 * 0.99).log10() * i as f64 / 599.0))
        .collect();
    let s_db = |l: &dyn Fn(f64) -> Complex<f64>| -> Vec<f64> {
        freqs
            .iter()
            .map(|f| {
                let w = 2.0 * std::f64::consts::PI * f / fs;
                -20.0 * (Complex::new(1.0, 0.0) + l(w)).norm().log10()
            })
            .collect()
    };
    let mut p = Panel::new(
        "|S| = |1/(1+L)|",
        Axis::log("frequency [Hz]"),
        Axis::linear("gain [dB]"),
    );
    p.push(Series::line(
        "base loop",
        freqs.clone(),
        s_db(&|w| out.design.base_loop(w)),
    ));
    if out.design.has_afc() {
        p.push(Series::line(
            "with AFC",
            freqs.clone(),
            s_db(&|w| out.design.afc_loop(w)),
        ));
    }
    w(
        "sensitivity.svg",
        &Figure::new("sensitivity").panel(p).render(),
    )?;
    if let Some(tr) = &out.trace {
        let t: Vec<f64> = (0..tr.len()).map(|k| tr.t(k)).collect();
        let e = tr.e.first().cloned().unwrap_or_default();
        let pe = Panel::new(
            "error e = r - y",
            Axis::linear("time [s]"),
            Axis::linear("error"),
        )
        .with(Series::line("e", t.clone(), e));
        w(
            "error.svg",
            &Figure::new(&format!("{}: error", out.report.name))
                .panel(pe)
                .render(),
        )?;
        let mut py = Panel::new(
            "outputs",
            Axis::linear("time [s]"),
            Axis::linear("displacement"),
        );
        if let Some(r) = tr.r.first() {
            py.push(Series::dashed("r", t.clone(), r.clone()));
        }
        for (a, y) in out.design.actuators.iter().zip(&tr.y) {
            py.push(Series::line(&format!("y {}", a.name), t.clone(), y.clone()));
        }
        w(
            "outputs.svg",
            &Figure::new(&format!("{}: outputs", out.report.name))
                .panel(py)
                .render(),
        )?;
        let mut csv = String::from("t_s,r,e");
        for a in &out.design.actuators {
            csv.push_str(&format!(",y_{0},u_{0}", a.name));
        }
        csv.push('\n');
        for k in 0..tr.len() {
            csv.push_str(&format!("{},{},{}", tr.t(k), tr.r[0][k], tr.e[0][k]));
            for (y, u) in tr.y.iter().zip(&tr.u) {
                csv.push_str(&format!(",{},{}", y[k], u[k]));
            }
            csv.push('\n');
        }
        w("trace.csv", &csv)?;
    }
    let json = serde_json::to_string_pretty(&out.report).map_err(|e| e.to_string())?;
    w("report.json", &(json + "\n"))
}
