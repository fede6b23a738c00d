//! `nanoservo run FILE.toml`: design what is `auto`, analyse the loop, simulate it with
//! [`crate::sim::simulate`] and summarize it as data ([`RunReport`], [`RunOutput`]); the text
//! report, figures and traces are written by `run_report`.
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
//! **The controller that ships.** The design is one [`afc_core::MisoController`] — the
//! run-time block firmware links — of the simulator's capacities ([`SimController`]); the
//! analysis ([`diso_plant::miso`]: margins, `max |S|`, the closed-loop eigenvalues) is made on
//! it, and the simulation runs it, in `f64` or, with `--float f32`, in the firmware's `f32`
//! ([`FloatType`]; the plants stay `f64`). `F` is each bank's LTI equivalent (eq. (14)).
//!
//! θ `auto`: a shared bank uses eq. (15) (`θ_i = ∠[L/(1+L)](e^{jω_iT})`,
//! [`diso_plant::afc::theta_eq15`]); a per-actuator bank uses the angle of its injection path
//! `G_i = P_i N_i / (1 + L_base)` ([`diso_plant::miso::afc_path`], the before-notch form of
//! eqs. (20)/(21)).

use crate::metrics;
use crate::scenario_file::{
    self as sf, located, OneOrMany, PlantKind, ReferenceKind, Scenario, ScenarioError, Theta,
};
use crate::sim::{self, ModalPlant, Trace};
use afc_core::frequency::FnResponse;
use afc_core::miso::{ActuatorChain, Injection, MisoController, MisoState};
use afc_core::{AfcBank, Biquad, Complex, FrequencyResponse, Iir, Saturation, SosCascade};
use diso_plant::analysis::{margins, sensitivity_peak};
use diso_plant::miso::{self as miso_analysis, BankRef};
use diso_plant::stability::{self, ClosedLoopStability, PoleCount, Verdict};
use diso_plant::{DiscreteSs, DiscreteTf, ModalSum, ModalZohPlant, Mode, StateSpace, Tf, Zpk};
use num_traits::Float;
use serde::Serialize;

/// Most actuators a scenario may have (the simulator's [`SimController`] capacity).
pub const MAX_ACTUATORS: usize = 4;
/// Capacity of a main controller in second-order sections (order ≤ 16; a real pole on the
/// unit circle takes a section of its own).
pub const CONTROLLER_CAPACITY: usize = 8;
/// Most notch sections per actuator.
pub const NOTCH_CAPACITY: usize = 8;
/// Most channels of an AFC bank (shared or per actuator).
pub const BANK_CAPACITY: usize = 32;

/// The run-time controller every scenario runs: [`afc_core::MisoController`] with the
/// simulator's capacities (a firmware type has its exact sizes; the code is the same).
pub type SimController<F> = MisoController<
    F,
    MAX_ACTUATORS,
    CONTROLLER_CAPACITY,
    NOTCH_CAPACITY,
    BANK_CAPACITY,
    BANK_CAPACITY,
>;
/// Its state.
pub type SimState<F> =
    MisoState<F, MAX_ACTUATORS, CONTROLLER_CAPACITY, NOTCH_CAPACITY, BANK_CAPACITY, BANK_CAPACITY>;
/// One actuator chain of it.
pub type SimChain<F> = ActuatorChain<F, CONTROLLER_CAPACITY, NOTCH_CAPACITY, BANK_CAPACITY>;
/// One AFC bank of it.
pub type SimBank = AfcBank<f64, BANK_CAPACITY>;

/// The float type the simulated controller runs in (`--float`; the plants are always `f64`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FloatType {
    /// double precision (the default)
    #[default]
    F64,
    /// single precision: the firmware's arithmetic (every coefficient rounded once)
    F32,
}

impl FloatType {
    /// `"f64"` / `"f32"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F64 => "f64",
            Self::F32 => "f32",
        }
    }
}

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
    /// the plant as a well-conditioned state space (ZOH): the modal blocks of a `modal`
    /// plant, the partial-fraction form of any other ([`diso_plant::partial_fractions`]),
    /// for the closed-loop eigenvalues and the simulation
    pub plant_ss: DiscreteSs,
    /// the plant discretized independently of `plant_ss`: the ZOH of the balanced state
    /// space of the form as written (the modal blocks for `modal`), for the argument-principle
    /// check of the stability verdict ([`diso_plant::miso::closed_loop_stability`])
    pub plant_check: DiscreteSs,
    /// main controller as given (its polynomials)
    pub controller_tf: DiscreteTf,
    /// main controller as run-time sections ([`diso_plant::iir`]: common factors removed)
    pub controller: Iir<f64, CONTROLLER_CAPACITY>,
    /// notch sections (cascade)
    pub notches: SosCascade<f64, NOTCH_CAPACITY>,
    /// command limit
    pub limit: Option<Saturation<f64>>,
    /// stroke for the report
    pub stroke: Option<f64>,
    /// per-actuator AFC bank (before-notch injection; empty: none)
    pub afc: SimBank,
    /// whether each θ of `afc` was designed (`auto`)
    pub afc_auto: bool,
}

impl ActuatorDesign {
    /// The chain of the run-time controller: `C_i`, `N_i`, the limit, and `bank` (if any)
    /// entering at `injection`.
    pub fn chain(&self, bank: Option<(&SimBank, Injection)>) -> SimChain<f64> {
        let c = ActuatorChain::new(self.controller, self.notches).with_limit(self.limit);
        match bank {
            Some((b, at)) => c.with_bank(*b, at),
            None => c,
        }
    }
}

impl FrequencyResponse<f64> for ActuatorDesign {
    /// The actuator's plant `P_i(e^{jωT})` (µm/V), `omega_t` in rad/sample: what
    /// [`diso_plant::miso`] needs per chain.
    fn freq_response(&self, w: f64) -> Complex<f64> {
        match &self.plant {
            DiscretePlant::Modal { modes, .. } => modes.iter().map(|m| m.freq_response(w)).sum(),
            DiscretePlant::Ss(tf) => tf.freq_response(w),
        }
    }
}

/// A designed scenario: every coefficient the loop runs with, and the run-time controller
/// built from them.
#[derive(Clone, Debug)]
pub struct Design {
    /// sample rate, Hz
    pub fs_hz: f64,
    /// the actuators
    pub actuators: Vec<ActuatorDesign>,
    /// the shared bank (empty: none), at the controller inputs
    pub shared_afc: SimBank,
    /// whether the shared θ were designed
    pub shared_afc_auto: bool,
    /// the run-time controller (f64) of the scenario: every chain with its own bank before
    /// its notches, the shared bank at the controller inputs
    pub controller: Box<SimController<f64>>,
}

impl Design {
    /// The sample time, s.
    pub fn ts(&self) -> f64 {
        1.0 / self.fs_hz
    }
    /// Whether any AFC bank is present.
    pub fn has_afc(&self) -> bool {
        !self.shared_afc.is_empty() || self.actuators.iter().any(|a| !a.afc.is_empty())
    }
    /// Base loop `L = Σ P_i C_i N_i` at `ωT` (rad/sample).
    pub fn base_loop(&self, w: f64) -> Complex<f64> {
        miso_analysis::open_loop(&self.controller, &self.actuators, false, w)
    }
    /// Loop gain with the AFC banks' LTI equivalents (module docs).
    pub fn afc_loop(&self, w: f64) -> Complex<f64> {
        miso_analysis::open_loop(&self.controller, &self.actuators, true, w)
    }
    /// The plants as state spaces, in actuator order.
    pub fn plant_states(&self) -> Vec<DiscreteSs> {
        self.actuators.iter().map(|a| a.plant_ss.clone()).collect()
    }
    /// Closed-loop state space `L/(1 + L)` (with the banks when `with_afc`).
    pub fn closed_loop(&self, with_afc: bool) -> Result<DiscreteSs, String> {
        miso_analysis::closed_loop_ss(&self.controller, &self.plant_states(), with_afc)
            .map_err(|e| e.to_string())
    }
    /// Closed-loop stability (with the banks when `with_afc`) by both criteria: the
    /// eigenvalues of [`Design::closed_loop`] and the argument principle on the
    /// characteristic function with the independently discretized plants
    /// ([`ActuatorDesign::plant_check`]).
    pub fn stability(&self, with_afc: bool) -> Result<ClosedLoopStability, String> {
        let check: Vec<DiscreteSs> = self
            .actuators
            .iter()
            .map(|a| a.plant_check.clone())
            .collect();
        miso_analysis::closed_loop_stability(
            &self.controller,
            &self.plant_states(),
            &check,
            with_afc,
        )
        .map_err(|e| e.to_string())
    }
    /// The run-time controller of `chains` (each with its bank and injection) and a shared
    /// bank at the controller inputs: how the reproductions build their schemes from the
    /// designed parts.
    pub fn controller_of(
        chains: &[SimChain<f64>],
        shared: &SimBank,
    ) -> Result<Box<SimController<f64>>, String> {
        SimController::new(chains, *shared, Injection::ControllerInput)
            .map(Box::new)
            .map_err(|e| e.to_string())
    }
}

/// Context for located errors.
struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    /// An error of the file at no particular place.
    fn plain(&self, message: String) -> ScenarioError {
        sf::unlocated(self.file, message)
    }

    fn err<T>(
        &self,
        span: core::ops::Range<usize>,
        msg: impl Into<String>,
    ) -> Result<T, ScenarioError> {
        Err(located(self.file, self.src, span, msg))
    }

    /// The span of the value at dotted `path` ([`sf::spans::SpanIndex`]), or `fallback`
    /// (e.g. its section's header) if the text has no such value.
    fn value_span(&self, path: &str, fallback: core::ops::Range<usize>) -> core::ops::Range<usize> {
        sf::spans::SpanIndex::new(self.src)
            .value(path)
            .unwrap_or(fallback)
    }
}

/// The plant of the file discretized twice (ZOH): `(plant, well-conditioned state space,
/// independent check)` — see [`ActuatorDesign::plant_ss`] and
/// [`ActuatorDesign::plant_check`]. A `tf`, `zpk` or `ss` plant whose distinct poles are
/// closer than [`diso_plant::partial_fractions::CLUSTER_TOLERANCE`] has no well-conditioned
/// partial fractions; its state space is then the balanced form as written too.
fn discretize(
    ctx: &Ctx<'_>,
    at: &str,
    p: &toml::Spanned<sf::Plant>,
    ts: f64,
) -> Result<(DiscretePlant, DiscreteSs, DiscreteSs), ScenarioError> {
    let span = p.span();
    let pl = p.get_ref();
    let fail =
        |e: diso_plant::PlantError| located(ctx.file, ctx.src, span.clone(), format!("plant: {e}"));
    // a modal plant's errors about one value, at that value (`at` = `actuator[i]`)
    let modal_fail = |e: diso_plant::PlantError| match e {
        diso_plant::PlantError::NonPositiveDamping { index, zeta } => located(
            ctx.file,
            ctx.src,
            ctx.value_span(&format!("{at}.plant.modes[{index}].zeta"), span.clone()),
            format!("plant: damping ratio modes[{index}].zeta = {zeta} must be > 0"),
        ),
        diso_plant::PlantError::NegativeMassRatio { .. } => located(
            ctx.file,
            ctx.src,
            ctx.value_span(&format!("{at}.plant.added_mass_ratio"), span.clone()),
            format!("plant: {e}"),
        ),
        e => fail(e),
    };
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
    // a key of another form is an error, never ignored
    let given = [
        ("modes", pl.modes.is_some(), "modal"),
        ("num", pl.num.is_some(), "tf"),
        ("den", pl.den.is_some(), "tf"),
        ("zeros", pl.zeros.is_some(), "zpk"),
        ("poles", pl.poles.is_some(), "zpk"),
        ("gain", pl.gain.is_some(), "zpk"),
        ("a", pl.a.is_some(), "ss"),
        ("b", pl.b.is_some(), "ss"),
        ("c", pl.c.is_some(), "ss"),
        ("d", pl.d.is_some(), "ss"),
    ];
    let kind_name = format!("{:?}", pl.kind).to_lowercase();
    if let Some((key, _, form)) = given.iter().find(|(_, g, f)| *g && *f != kind_name) {
        return Err(located(
            ctx.file,
            ctx.src,
            ctx.value_span(&format!("{at}.plant.{key}"), span.clone()),
            format!("plant of kind \"{kind_name}\": `{key}` applies to kind = \"{form}\""),
        ));
    }
    match pl.kind {
        PlantKind::Modal => {
            let modes = pl.modes.as_ref().ok_or_else(|| need("modes"))?;
            let g = ModalSum::new(
                modes
                    .iter()
                    .map(|m| Mode::from_hz(m.alpha, m.zeta, m.f0_hz))
                    .collect(),
            )
            .map_err(modal_fail)?;
            let g = match pl.added_mass_ratio {
                Some(mu) => g.mass_loaded(mu).map_err(modal_fail)?,
                None => g,
            };
            let ss = g.c2d_zoh(ts).map_err(fail)?;
            let modes = g.c2d_zoh_modes(ts).map_err(fail)?;
            Ok((DiscretePlant::Modal { model: g, modes }, ss.clone(), ss))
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
            // the form as written (its state space) and its partial fractions
            let (cont, pf): (StateSpace, _) = match kind {
                PlantKind::Tf => {
                    let g = Tf::new(
                        pl.num.clone().ok_or_else(|| need("num"))?,
                        pl.den.clone().ok_or_else(|| need("den"))?,
                    )
                    .map_err(fail)?;
                    (g.to_state_space(), g.partial_fractions())
                }
                PlantKind::Zpk => {
                    let g = Zpk::new(
                        cx(pl.zeros.as_deref().unwrap_or(&[])),
                        cx(pl.poles.as_deref().ok_or_else(|| need("poles"))?),
                        pl.gain.ok_or_else(|| need("gain"))?,
                    )
                    .map_err(fail)?;
                    (
                        g.to_tf().map_err(fail)?.to_state_space(),
                        g.partial_fractions(),
                    )
                }
                _ => {
                    let a = mat(pl.a.as_ref().ok_or_else(|| need("a"))?, "a")?;
                    let b = mat(pl.b.as_ref().ok_or_else(|| need("b"))?, "b")?;
                    let c = mat(pl.c.as_ref().ok_or_else(|| need("c"))?, "c")?;
                    let d = match &pl.d {
                        Some(d) => mat(d, "d")?,
                        None => nalgebra::DMatrix::zeros(1, 1),
                    };
                    let g = StateSpace::new(a, b, c, d).map_err(fail)?;
                    if g.inputs() != 1 || g.outputs() != 1 {
                        return Err(located(
                            ctx.file,
                            ctx.src,
                            span.clone(),
                            "plant: must be SISO (one input, one output)",
                        ));
                    }
                    let pf = g.partial_fractions();
                    (g, pf)
                }
            };
            // A direct feedthrough is rejected, not ignored: the analysis' loop gain would
            // contain it, while the sampled loop measures y(k) before it computes u(k), so the
            // simulation cannot feed u(k) through to the y(k) it was computed from.
            let direct = cont.d().get((0, 0)).copied().unwrap_or(0.0);
            if direct != 0.0 {
                let (key, form) = match kind {
                    PlantKind::Ss => ("d", "`d`"),
                    PlantKind::Tf => ("num", "a numerator of the denominator's degree"),
                    _ => ("zeros", "as many zeros as poles"),
                };
                return Err(located(
                    ctx.file,
                    ctx.src,
                    ctx.value_span(&format!("{at}.plant.{key}"), span.clone()),
                    format!(
                        "plant: direct feedthrough D = {direct} ({form}) is not supported: the \
                         sampled loop measures y(k) before it computes u(k), so u(k) cannot \
                         reach that y(k); give a strictly proper plant (D = 0)"
                    ),
                ));
            }
            let check = diso_plant::c2d::zoh_balanced(&cont, ts).map_err(fail)?;
            let ss = match pf {
                Ok(pf) => diso_plant::c2d::zoh_partial_fractions(&pf, ts).map_err(fail)?,
                Err(diso_plant::PlantError::ClusteredPoles { .. }) => check.clone(),
                Err(e) => return Err(fail(e)),
            };
            let tf = ss.to_tf().map_err(fail)?;
            Ok((DiscretePlant::Ss(tf), ss, check))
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
) -> Result<(SimBank, bool), ScenarioError> {
    let span = spec.span();
    let s = spec.get_ref();
    let n = s.harmonics_hz.len();
    if n == 0 {
        return ctx.err(span, "afc: `harmonics_hz` is empty");
    }
    if n > BANK_CAPACITY {
        return ctx.err(
            span,
            format!("afc: {n} harmonics exceed the simulator's bank capacity {BANK_CAPACITY}"),
        );
    }
    let lambda = per_channel(ctx, span.clone(), &s.lambda, n, "lambda")?;
    let given = thetas(ctx, span.clone(), &s.theta_deg, n)?;
    let auto = given.is_none();
    let at = |m: String| located(ctx.file, ctx.src, span.clone(), m);
    // the period: as given, or the smallest one holding every frequency as a harmonic
    let (period, harmonics) = match s.period_samples {
        Some(m) => {
            let mut hs = Vec::with_capacity(n);
            for &f in &s.harmonics_hz {
                let h = f * f64::from(m) / fs;
                if (h - h.round()).abs() > 1e-9 * h.abs().max(1.0) || h.round() < 1.0 {
                    return Err(at(format!(
                        "afc: harmonic {f} Hz is not a multiple of fs/period_samples = {} Hz",
                        fs / f64::from(m)
                    )));
                }
                hs.push(h.round() as u32);
            }
            (m, hs)
        }
        None => diso_plant::afc::period_of(&s.harmonics_hz, fs).map_err(|e| {
            at(format!(
                "afc: harmonics_hz {:?}: {e} (give period_samples)",
                s.harmonics_hz
            ))
        })?,
    };
    // channels in ascending harmonic order (the bank's rotation plan), each with its own λ, θ
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| harmonics.get(i).copied().unwrap_or(0));
    let mut channels = Vec::with_capacity(n);
    for &i in &order {
        let (f, l, h) = (s.harmonics_hz[i], lambda[i], harmonics[i]);
        let th = match &given {
            Some(v) => v.get(i).copied().unwrap_or(0.0).to_radians(),
            None => auto_theta(2.0 * std::f64::consts::PI * f / fs),
        };
        channels.push(
            diso_plant::afc::channel(h, period, l, th)
                .map_err(|e| at(format!("afc: harmonic {f} Hz: {e}")))?,
        );
    }
    let bank = AfcBank::new(&channels).map_err(|e| at(format!("afc: {e}")))?;
    Ok((bank, auto))
}

/// Designs every coefficient of a parsed scenario (`src` and `file` for error locations):
/// each actuator (`actuator_design`), the base controller, then the AFC banks that
/// `afc_scheme` selects (`add_banks`; θ `auto` needs the base loop).
pub fn design(s: &Scenario, file: &str, src: &str) -> Result<Design, ScenarioError> {
    let ctx = Ctx { file, src };
    let fs = s.sample_rate(file, src)?;
    let actuators = actuator_specs(&ctx, s)?;
    let acts = actuators
        .get_ref()
        .iter()
        .enumerate()
        .map(|(i, a)| actuator_design(&ctx, i, a, actuators.span(), fs))
        .collect::<Result<Vec<_>, _>>()?;
    let base_ctl = Design::controller_of(&chains(&acts, false), &AfcBank::empty())
        .map_err(|m| ctx.plain(m))?;
    let base = Design {
        fs_hz: fs,
        actuators: acts,
        shared_afc: AfcBank::empty(),
        shared_afc_auto: false,
        controller: base_ctl,
    };
    let (use_shared, use_own) = afc_scheme(&ctx, s, actuators.get_ref())?;
    add_banks(&ctx, s, actuators.get_ref(), base, use_shared, use_own)
}

/// The `[[actuator]]` list: at least one, at most [`MAX_ACTUATORS`].
fn actuator_specs<'s>(
    ctx: &Ctx<'_>,
    s: &'s Scenario,
) -> Result<&'s toml::Spanned<Vec<sf::Actuator>>, ScenarioError> {
    let Some(actuators) = s.actuator.as_ref().filter(|a| !a.get_ref().is_empty()) else {
        let span = s.actuator.as_ref().map_or(0..0, toml::Spanned::span);
        return ctx.err(span, "expected at least one [[actuator]]");
    };
    if actuators.get_ref().len() > MAX_ACTUATORS {
        return ctx.err(
            actuators.span(),
            format!(
                "{} actuators exceed the simulator's capacity of {MAX_ACTUATORS}",
                actuators.get_ref().len()
            ),
        );
    }
    Ok(actuators)
}

/// The run-time chains of `acts`, with their own banks (before-notch injection) if
/// `with_own`.
fn chains(acts: &[ActuatorDesign], with_own: bool) -> Vec<SimChain<f64>> {
    acts.iter()
        .map(|a| a.chain(with_own.then_some((&a.afc, Injection::BeforeNotch))))
        .collect()
}

/// Actuator `i` of the file at sample rate `fs` (Hz), without its AFC bank: the plant
/// ([`discretize`]), the main controller, the notch cascade and the command limit.
/// `list_span` (the `[[actuator]]` list) locates the errors of an actuator without a
/// controller.
fn actuator_design(
    ctx: &Ctx<'_>,
    i: usize,
    a: &sf::Actuator,
    list_span: core::ops::Range<usize>,
    fs: f64,
) -> Result<ActuatorDesign, ScenarioError> {
    let at = format!("actuator[{i}]");
    let ts = 1.0 / fs;
    let (plant, plant_ss, plant_check) = discretize(ctx, &at, &a.plant, ts)?;
    let (controller_tf, controller) = main_controller(ctx, a, list_span, ts)?;
    let notches = a
        .notch
        .iter()
        .enumerate()
        .map(|(j, n)| notch_section(ctx, &format!("{at}.notch[{j}]"), n, fs))
        .collect::<Result<Vec<_>, _>>()?;
    let limit = command_limit(ctx, &at, a, &plant)?;
    let notches = SosCascade::from_sections(1.0, &notches).map_err(|e| {
        located(
            ctx.file,
            ctx.src,
            a.plant.span(),
            format!("notches of `{}`: {e} (the simulator's capacity)", a.name),
        )
    })?;
    Ok(ActuatorDesign {
        name: a.name.clone(),
        plant,
        plant_ss,
        plant_check,
        controller_tf,
        controller,
        notches,
        limit,
        stroke: a.stroke,
        afc: AfcBank::empty(),
        afc_auto: false,
    })
}

/// The main controller of actuator `a` at sample time `ts` (s): as given (`1/1` without a
/// `controller`), and as run-time sections ([`diso_plant::iir::realize`]).
fn main_controller(
    ctx: &Ctx<'_>,
    a: &sf::Actuator,
    list_span: core::ops::Range<usize>,
    ts: f64,
) -> Result<(DiscreteTf, Iir<f64, CONTROLLER_CAPACITY>), ScenarioError> {
    let (file, src) = (ctx.file, ctx.src);
    let (num, den, cspan) = match &a.controller {
        Some(c) => (c.get_ref().num.clone(), c.get_ref().den.clone(), c.span()),
        None => (vec![1.0], vec![1.0], list_span),
    };
    let controller_tf = DiscreteTf::new(num.clone(), den.clone(), ts).map_err(|e| {
        located(
            file,
            src,
            cspan.clone(),
            format!("controller of `{}`: {e}", a.name),
        )
    })?;
    let controller =
        diso_plant::iir::realize::<f64, CONTROLLER_CAPACITY>(&num, &den).map_err(|e| {
            located(
                file,
                src,
                cspan.clone(),
                format!(
                    "controller of `{}` (at most {CONTROLLER_CAPACITY} sections): {e}",
                    a.name
                ),
            )
        })?;
    Ok((controller_tf, controller))
}

/// One notch section (`at` is its dotted path, `actuator[i].notch[j]`) at sample rate `fs`
/// (Hz): the matched notch of `f0_hz`, `zeta_num`, `zeta_den`, or the given `b`, `a`. An
/// error about one value is located at that value, named as in the file.
fn notch_section(
    ctx: &Ctx<'_>,
    at: &str,
    n: &toml::Spanned<sf::Notch>,
    fs: f64,
) -> Result<Biquad<f64>, ScenarioError> {
    let (file, src) = (ctx.file, ctx.src);
    let sp = n.span();
    let v = n.get_ref();
    let notch_fail = |e: diso_plant::PlantError| match e {
        diso_plant::PlantError::NonPositiveDamping { index, zeta } => {
            let key = if index == 0 { "zeta_num" } else { "zeta_den" };
            located(
                file,
                src,
                ctx.value_span(&format!("{at}.{key}"), sp.clone()),
                format!("notch: damping ratio {key} = {zeta} must be > 0"),
            )
        }
        diso_plant::PlantError::AboveNyquist { .. }
        | diso_plant::PlantError::NonPositiveFrequency { .. } => located(
            file,
            src,
            ctx.value_span(&format!("{at}.f0_hz"), sp.clone()),
            format!("notch: {e}"),
        ),
        e => located(file, src, sp.clone(), format!("notch: {e}")),
    };
    match (v.f0_hz, v.zeta_num, v.zeta_den, v.b, v.a) {
        (Some(f0), Some(zn), Some(zd), None, None) => {
            diso_plant::notch::matched_notch(fs, f0, zn, zd).map_err(notch_fail)
        }
        (None, None, None, Some(b), Some(aa)) => {
            Biquad::new(b, aa).map_err(|e| located(file, src, sp.clone(), format!("notch: {e}")))
        }
        _ => ctx.err(
            sp,
            "notch: expected either f0_hz, zeta_num and zeta_den, or b and a",
        ),
    }
}

/// The command limit of actuator `a` (`at`: `actuator[i]`): `command_limit`, or
/// `±stroke / (2 |DC gain|)` of the discretized `plant` with `command_limit_from_stroke`, or
/// none.
fn command_limit(
    ctx: &Ctx<'_>,
    at: &str,
    a: &sf::Actuator,
    plant: &DiscretePlant,
) -> Result<Option<Saturation<f64>>, ScenarioError> {
    let (file, src) = (ctx.file, ctx.src);
    // an error about one value of this actuator, at that value (else at its plant)
    let at_value = |key: &str| ctx.value_span(&format!("{at}.{key}"), a.plant.span());
    if let Some(stroke) = a.stroke.filter(|s| !(s.is_finite() && *s > 0.0)) {
        return ctx.err(
            at_value("stroke"),
            format!(
                "actuator `{}`: stroke = {stroke} must be a finite travel > 0 (peak to peak, output units)",
                a.name
            ),
        );
    }
    Ok(
        match (a.command_limit, a.command_limit_from_stroke, a.stroke) {
            (Some(_), true, _) => {
                return ctx.err(
                    at_value("command_limit_from_stroke"),
                    format!(
                        "actuator `{}`: give command_limit or command_limit_from_stroke, not both",
                        a.name
                    ),
                )
            }
            (None, true, None) => {
                return ctx.err(
                    at_value("command_limit_from_stroke"),
                    format!(
                        "actuator `{}`: command_limit_from_stroke needs `stroke`",
                        a.name
                    ),
                )
            }
            (None, true, Some(stroke)) => {
                let dc = match plant {
                    DiscretePlant::Modal { model, .. } => model.dc_gain(),
                    DiscretePlant::Ss(tf) => tf.freq_response(0.0).re,
                };
                let v = 0.5 * stroke / dc.abs();
                Some(Saturation::new(-v, v).map_err(|e| {
                    located(
                        file,
                        src,
                        at_value("stroke"),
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
                    at_value("command_limit"),
                    format!("command_limit of `{}`: {e}", a.name),
                )
            })?),
            (None, false, _) => None,
        },
    )
}

/// The banks that `afc_scheme` selects: `(shared, per actuator)`.
fn afc_scheme(
    ctx: &Ctx<'_>,
    s: &Scenario,
    actuators: &[sf::Actuator],
) -> Result<(bool, bool), ScenarioError> {
    Ok(
        match s.afc_scheme.as_ref().map(|x| (*x.get_ref(), x.span())) {
            None | Some((sf::AfcScheme::All, _)) => (true, true),
            Some((sf::AfcScheme::None, _)) => (false, false),
            Some((sf::AfcScheme::Shared, sp)) if s.afc.is_none() => {
                return ctx.err(sp, "afc_scheme = \"shared\" needs a shared [afc] bank")
            }
            Some((sf::AfcScheme::Shared, _)) => (true, false),
            Some((sf::AfcScheme::PerActuator, sp)) if actuators.iter().all(|a| a.afc.is_none()) => {
                return ctx.err(
                    sp,
                    "afc_scheme = \"per_actuator\" needs an [actuator.afc] bank",
                )
            }
            Some((sf::AfcScheme::PerActuator, _)) => (false, true),
        },
    )
}

/// `base` (the design without banks) with the selected AFC banks of the file, θ `auto`
/// designed on the base loop (per actuator: the angle of its injection path; shared:
/// eq. (15)), and the controller that runs them.
fn add_banks(
    ctx: &Ctx<'_>,
    s: &Scenario,
    actuators: &[sf::Actuator],
    base: Design,
    use_shared: bool,
    use_own: bool,
) -> Result<Design, ScenarioError> {
    let fs = base.fs_hz;
    let mut d = base.clone();
    for (i, a) in actuators.iter().enumerate() {
        if let Some(spec) = a.afc.as_ref().filter(|_| use_own) {
            let path = |wt: f64| {
                miso_analysis::afc_path(&base.controller, &base.actuators, BankRef::Actuator(i), wt)
            };
            let auto = |wt: f64| path(wt).arg();
            let (b, au) = bank(ctx, spec, fs, &auto)?;
            if let Some(t) = d.actuators.get_mut(i) {
                t.afc = b;
                t.afc_auto = au;
            }
        }
    }
    if let Some(spec) = s.afc.as_ref().filter(|_| use_shared) {
        let l = FnResponse(|w: f64| base.base_loop(w));
        let auto = |wt: f64| diso_plant::afc::theta_eq15(&l, wt);
        let (b, au) = bank(ctx, spec, fs, &auto)?;
        d.shared_afc = b;
        d.shared_afc_auto = au;
    }
    d.controller = Design::controller_of(&chains(&d.actuators, true), &d.shared_afc)
        .map_err(|m| ctx.plain(m))?;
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
    /// largest closed-loop eigenvalue magnitude (of the balanced closed-loop matrix)
    pub closed_loop_max_pole_magnitude: f64,
    /// the frequency of that pole, Hz (`|∠z|·fs/2π`)
    pub closed_loop_max_pole_hz: f64,
    /// `stability == "stable"`: both criteria place every closed-loop pole at
    /// `|z| < 1 − 1e-6`
    pub stable: bool,
    /// `"stable"`, `"marginal"` (a pole within 1e-6 of the unit circle, none beyond),
    /// `"unstable"` (a pole at `|z| > 1 + 1e-6`) — what both criteria of
    /// [`StabilityCheck`] agree on — or `"unresolved"` when they disagree
    pub stability: &'static str,
    /// the two criteria behind `stability`
    pub stability_check: StabilityCheck,
}

/// Where one criterion places the closed-loop poles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PoleCounts {
    /// `"stable"`, `"marginal"` or `"unstable"` by this criterion
    pub stability: &'static str,
    /// number of poles with `|z| > 1 − marginal_band`
    pub beyond_inner: usize,
    /// number of poles with `|z| > 1 + marginal_band`
    pub beyond_outer: usize,
}

impl From<PoleCount> for PoleCounts {
    fn from(c: PoleCount) -> Self {
        Self {
            stability: c.stability().name(),
            beyond_inner: c.beyond_inner,
            beyond_outer: c.beyond_outer,
        }
    }
}

/// The closed-loop stability by two independent criteria ([`diso_plant::stability`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilityCheck {
    /// half-width of the band around `|z| = 1` in which a pole is marginal
    pub marginal_band: f64,
    /// by the eigenvalues of the balanced closed-loop state matrix
    pub eigenvalues: PoleCounts,
    /// by the argument principle on the closed-loop characteristic function, evaluated from
    /// the blocks and the independently discretized plants; `null` if its contour did not
    /// resolve
    pub argument_principle: Option<PoleCounts>,
    /// why the argument principle gave no count; `null` when it did
    pub argument_principle_error: Option<String>,
    /// the two criteria count the same poles (else `stability` is `"unresolved"`)
    pub agree: bool,
}

/// Margins ([`margins`]), `max |S|` over `band` Hz ([`sensitivity_peak`]) of the loop gain
/// `l` at sample rate `fs` Hz, and the stability of its closed loop by both criteria
/// ([`Design::stability`]). Used by `run` and `sweep`.
pub fn loop_report(
    l: &impl FrequencyResponse<f64>,
    fs: f64,
    band: [f64; 2],
    cl: &ClosedLoopStability,
) -> LoopReport {
    let m = margins(l, fs);
    let (s_db, s_hz) = sensitivity_peak(l, fs, band[0], band[1]);
    let verdict = cl.verdict();
    LoopReport {
        gain_margin_db: m.gain_margin_db,
        phase_crossover_hz: m.phase_crossover_hz,
        phase_margin_deg: m.phase_margin_deg,
        gain_crossover_hz: m.gain_crossover_hz,
        max_sensitivity_db: s_db,
        max_sensitivity_at_hz: s_hz,
        closed_loop_max_pole_magnitude: cl.max_pole_magnitude(),
        closed_loop_max_pole_hz: cl.max_pole_angle() * fs / core::f64::consts::TAU,
        stable: verdict.is_stable(),
        stability: verdict.name(),
        stability_check: StabilityCheck {
            marginal_band: stability::MARGINAL_BAND,
            eigenvalues: cl.eigenvalues.into(),
            argument_principle: cl.argument_principle.ok().map(PoleCounts::from),
            argument_principle_error: cl.argument_principle.err().map(|e| e.to_string()),
            agree: verdict != Verdict::Unresolved,
        },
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
    /// the stroke from the file (full travel, peak to peak, output units)
    pub stroke: Option<f64>,
    /// `max |y_i| ≤ stroke/2` (the output range is `±stroke/2`; `null` without a stroke)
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
    /// the float type the controller ran in (`--float`)
    pub controller_float: FloatType,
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
    /// What the user should look at although the run succeeded ([`warnings`]); `nanoservo
    /// run` also prints each on stderr as `nanoservo: warning: …`.
    pub warnings: Vec<String>,
}

/// |z| above which a controller pole is reported outside the unit circle (a designed
/// integrator's pole at z = 1 is computed from the coefficients to ~1e-12).
pub const UNSTABLE_CONTROLLER_POLE: f64 = 1.0 + 1e-9;

/// `x` rounded to 6 decimals, without trailing zeros (`10`, `1.01`, `5.077955`).
fn short(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

/// The warnings of a run ([`RunReport::warnings`]), in this order:
/// - `controller of `NAME` has a pole at |z| = M outside the unit circle (at F Hz): …` for
///   every main controller pole with `|z| >` [`UNSTABLE_CONTROLLER_POLE`];
/// - `AFC banks `A` and `B` both learn F, … Hz: …` for the harmonics two running banks share
///   (two integrators on one harmonic: the closed loop has a pole at exactly z = 1);
/// - `actuator `NAME`: simulated output reaches |y| = Y, beyond ±S/2 of its stroke S` (the
///   simulation's `within_stroke` = false).
pub fn warnings(d: &Design, simulation: Option<&SimSummary>) -> Vec<String> {
    let fs = d.fs_hz;
    let mut out = Vec::new();
    for a in &d.actuators {
        for p in a.controller_tf.poles() {
            // one warning per conjugate pair
            if p.im >= 0.0 && p.norm() > UNSTABLE_CONTROLLER_POLE {
                out.push(format!(
                    "controller of `{}` has a pole at |z| = {} outside the unit circle (at {} Hz): \
                     the controller alone is unstable; the loop may still be stable, but it \
                     diverges if the loop opens (saturation, a sensor fault)",
                    a.name,
                    short(p.norm()),
                    short(p.arg().abs() * fs / (2.0 * std::f64::consts::PI))
                ));
            }
        }
    }
    let banks: Vec<(&str, Vec<f64>)> = std::iter::once(("shared", &d.shared_afc))
        .chain(d.actuators.iter().map(|a| (a.name.as_str(), &a.afc)))
        .filter(|(_, b)| !b.is_empty())
        .map(|(n, b)| (n, bank_frequencies_hz(b, fs)))
        .collect();
    for (i, (na, fa)) in banks.iter().enumerate() {
        for (nb, fb) in banks.iter().skip(i + 1) {
            let shared: Vec<String> = fa
                .iter()
                .filter(|f| fb.iter().any(|g| (*f - g).abs() <= 1e-9 * f.abs().max(1.0)))
                .map(|f| short(*f))
                .collect();
            if !shared.is_empty() {
                out.push(format!(
                    "AFC banks `{na}` and `{nb}` both learn {} Hz: two integrators on one \
                     harmonic give the closed loop a pole at z = 1 (marginal; how the \
                     correction splits between them is undetermined); keep each harmonic in \
                     one bank",
                    shared.join(", ")
                ));
            }
        }
    }
    if let Some(sim) = simulation {
        for a in &sim.actuators {
            if let (Some(false), Some(stroke)) = (a.within_stroke, a.stroke) {
                out.push(format!(
                    "actuator `{}`: simulated output reaches |y| = {}, beyond ±stroke/2 of its stroke {}",
                    a.name,
                    short(a.max_abs_output),
                    short(stroke)
                ));
            }
        }
    }
    out
}

/// The run-time controller of a [`Design`] in the simulation loop (the controller of [`sim::simulate`]): the
/// [`SimController`] in float type `F` with its state, the scenario's disturbances and
/// sensor noise added to the measurement, and the clipped-tick counts.
///
/// Per tick, in `f64`: `y = Σ y_i + d + n`, `e = r − y`; then `e` is rounded once to `F` and
/// is **exactly** the controller's input (the recorded `e`), and the commands it returns
/// are exactly the recorded `u` (the plants take them in `f64`). Anti-windup (bank freeze,
/// conditional integration) is the controller's own ([`afc_core::miso`]).
pub struct ControllerLoop<F: Float> {
    ctl: Box<SimController<F>>,
    state: Box<SimState<F>>,
    disturbances: Vec<sf::Disturbance>,
    noise: Option<(f64, Rng)>,
    fs_hz: f64,
    k: usize,
    /// ticks at a limit, per actuator
    pub saturated: Vec<usize>,
    /// ticks at which any actuator was at a limit
    pub clipped_ticks: usize,
}

impl<F: Float> ControllerLoop<F> {
    /// `ctl` from rest, with disturbances and noise (none for a reproduction), at `fs_hz` Hz.
    pub fn new(
        ctl: Box<SimController<F>>,
        disturbances: Vec<sf::Disturbance>,
        noise: Option<sf::Noise>,
        fs_hz: f64,
    ) -> Self {
        let n = ctl.chains().len();
        Self {
            state: Box::new(ctl.new_state()),
            ctl,
            disturbances,
            noise: noise.map(|n| (n.std, Rng::new(n.seed))),
            fs_hz,
            k: 0,
            saturated: vec![0; n],
            clipped_ticks: 0,
        }
    }

    /// The controller's state (learned AFC coefficients, filter registers).
    pub fn state(&self) -> &SimState<F> {
        &self.state
    }

    /// The controller's state, e.g. to freeze a bank or lift a limit mid-run.
    pub fn state_mut(&mut self) -> &mut SimState<F> {
        &mut self.state
    }

    /// The same loop running another controller with the state kept (e.g. a limit lifted).
    pub fn set_controller(&mut self, ctl: Box<SimController<F>>) {
        self.ctl = ctl;
    }
}

impl<F: Float> ControllerLoop<F> {
    /// One tick of the loop, the controller of [`simulate`](crate::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let t = self.k as f64 / self.fs_hz;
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
        let err = F::from(err).unwrap_or_else(F::nan);
        let out = self.ctl.process(&mut self.state, err);
        if let Some(e0) = e.first_mut() {
            *e0 = err.to_f64().unwrap_or(f64::NAN);
        }
        for (((ui, &c), &clipped), count) in u
            .iter_mut()
            .zip(&out.commands)
            .zip(&out.saturated)
            .zip(self.saturated.iter_mut())
        {
            *ui = c.to_f64().unwrap_or(0.0);
            *count += usize::from(clipped);
        }
        self.clipped_ticks += usize::from(out.saturated.iter().any(|&c| c));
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

/// A `[reference]` key that its `kind` does not use is an error at that key's value, never
/// ignored (`amplitude`, `frequency_hz`, `blend` count as given when not 0).
pub fn check_reference_keys(s: &Scenario, file: &str, src: &str) -> Result<(), ScenarioError> {
    let Some(spec) = &s.reference else {
        return Ok(());
    };
    let r = spec.get_ref();
    let given = [
        ("amplitude", r.amplitude != 0.0),
        ("frequency_hz", r.frequency_hz != 0.0),
        ("blend", r.blend != 0.0),
        ("hold_samples", r.hold_samples.is_some()),
        ("seed", r.seed.is_some()),
        ("path", r.path.is_some()),
        ("column", r.column.is_some()),
        ("period_s", r.period_s.is_some()),
        ("amplitude_x", r.amplitude_x.is_some()),
        ("lines", r.lines.is_some()),
        ("points", r.points.is_some()),
    ];
    let uses: &[&str] = match r.kind {
        ReferenceKind::Zero => &[],
        ReferenceKind::Square | ReferenceKind::Sine => &["amplitude", "frequency_hz"],
        ReferenceKind::Triangle => &["amplitude", "frequency_hz", "blend"],
        ReferenceKind::Prbs => &["amplitude", "hold_samples", "seed"],
        ReferenceKind::Csv => &["path", "column"],
        // 2-axis kinds: rejected with [[actuator]] by reference_samples
        ReferenceKind::Raster | ReferenceKind::Star => return Ok(()),
    };
    match given.iter().find(|(k, g)| *g && !uses.contains(k)) {
        Some((key, _)) => Err(located(
            file,
            src,
            sf::spans::SpanIndex::new(src)
                .value(&format!("reference.{key}"))
                .unwrap_or(spec.span()),
            format!(
                "reference of kind {:?}: `{key}` does not apply to it",
                format!("{:?}", r.kind).to_lowercase()
            ),
        )),
        None => Ok(()),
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

/// The channel frequencies of a bank at sample rate `fs` (Hz), in channel order.
pub fn bank_frequencies_hz<const N: usize>(b: &AfcBank<f64, N>, fs: f64) -> Vec<f64> {
    b.harmonics()
        .map(|h| fs * f64::from(h) / f64::from(b.period()))
        .collect()
}

/// `n = r.len()` ticks of `ctl` in closed loop with `plant` (a progress bar on a terminal
/// only, [`crate::progress`]); the trace and the clipped-tick counts per actuator.
fn simulate_loop<F: Float>(
    mut ctl: ControllerLoop<F>,
    plant: &mut sim::Diagonal<Box<dyn sim::Plant>>,
    r: &[f64],
    fs: f64,
) -> (Trace, Vec<usize>) {
    let n = r.len();
    let bar = crate::progress::Progress::new(crate::progress::sim_steps(n), "simulate");
    let tr = sim::simulate(
        plant,
        1,
        crate::progress::ticking(&bar, |r, y, e, u| ctl.process(r, y, e, u)),
        1,
        |k, rr| rr[0] = r.get(k).copied().unwrap_or(0.0),
        n,
        1.0 / fs,
    );
    bar.finish();
    (tr, ctl.saturated)
}

/// Designs, analyses and simulates a parsed scenario; the controller runs in `float`.
pub fn run_scenario(
    s: &Scenario,
    file: &str,
    src: &str,
    float: FloatType,
) -> Result<RunOutput, ScenarioError> {
    let d = design(s, file, src)?;
    check_reference_keys(s, file, src)?;
    let fs = d.fs_hz;
    let fail = |m: String| sf::unlocated(file, m);
    let (base_loop, afc_loop) = loop_reports(s, &d).map_err(fail)?;
    let n = (s.duration_s.max(0.0) * fs).round() as usize;
    let (simulation, trace) = if n == 0 {
        (None, None)
    } else {
        let r = reference_samples(s, file, src, n)?;
        let (tr, saturated) = simulate_design(s, &d, &r, float).map_err(fail)?;
        (Some(sim_summary(s, &d, &tr, &saturated, float)), Some(tr))
    };
    let warnings = warnings(&d, simulation.as_ref());
    Ok(RunOutput {
        report: RunReport {
            name: s.name.clone(),
            sample_rate_hz: fs,
            base_loop,
            afc_loop,
            afc_banks: bank_reports(&d),
            simulation,
            warnings,
        },
        design: d,
        trace,
    })
}

/// The loop reports of the design over the scenario's `analysis.sensitivity_band_hz`: the
/// base loop, and the loop with the banks' LTI equivalents if it has a bank.
fn loop_reports(s: &Scenario, d: &Design) -> Result<(LoopReport, Option<LoopReport>), String> {
    let fs = d.fs_hz;
    let band = s
        .analysis
        .and_then(|a| a.sensitivity_band_hz)
        .unwrap_or([1.0, 0.99 * fs / 2.0]);
    let base_cl = d.stability(false)?;
    let base_loop = loop_report(&FnResponse(|w: f64| d.base_loop(w)), fs, band, &base_cl);
    let afc_loop = if d.has_afc() {
        let cl = d.stability(true)?;
        Some(loop_report(
            &FnResponse(|w: f64| d.afc_loop(w)),
            fs,
            band,
            &cl,
        ))
    } else {
        None
    };
    Ok((base_loop, afc_loop))
}

/// The report of every non-empty bank: the shared one first, then the actuators' in order.
fn bank_reports(d: &Design) -> Vec<BankReport> {
    let fs = d.fs_hz;
    let bank_rep = |name: &str, b: &SimBank, auto: bool, how: &'static str| {
        let lt: Vec<(f64, f64)> = b
            .channels_learning()
            .iter()
            .map(diso_plant::afc::lambda_theta)
            .collect();
        BankReport {
            bank: name.to_string(),
            harmonics_hz: bank_frequencies_hz(b, fs),
            lambda: lt.iter().map(|x| x.0).collect(),
            theta_deg: lt.iter().map(|x| x.1.to_degrees()).collect(),
            theta_source: if auto { how } else { "given" },
        }
    };
    let mut afc_banks = Vec::new();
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
    afc_banks
}

/// The design's plants stepped in closed loop with its controller (in `float`) on the
/// reference samples `r`, with the scenario's disturbances and noise: the trace and the
/// clipped-tick counts per actuator.
fn simulate_design(
    s: &Scenario,
    d: &Design,
    r: &[f64],
    float: FloatType,
) -> Result<(Trace, Vec<usize>), String> {
    let fs = d.fs_hz;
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
        .collect::<Result<_, _>>()?;
    let mut plant = sim::Diagonal(plants);
    Ok(match float {
        FloatType::F64 => simulate_loop(
            ControllerLoop::new(d.controller.clone(), s.disturbance.clone(), s.noise, fs),
            &mut plant,
            r,
            fs,
        ),
        FloatType::F32 => {
            let c32: SimController<f32> = d
                .controller
                .cast()
                .ok_or("a coefficient of the design does not fit f32 (--float f32)")?;
            simulate_loop(
                ControllerLoop::new(Box::new(c32), s.disturbance.clone(), s.noise, fs),
                &mut plant,
                r,
                fs,
            )
        }
    })
}

/// The simulation's summary over the scenario's evaluation window (`evaluate_last_s`, default
/// the last 20 %): error RMS and maximum, the residual at every bank and disturbance
/// frequency, and per actuator its output, command and clipped fraction.
fn sim_summary(
    s: &Scenario,
    d: &Design,
    tr: &Trace,
    saturated: &[usize],
    float: FloatType,
) -> SimSummary {
    let fs = d.fs_hz;
    let n = tr.len();
    let win = s
        .evaluate_last_s
        .map_or(n / 5, |w| ((w * fs).round() as usize).min(n))
        .max(1);
    let start = n - win;
    let e = tr.e.first().map_or(&[][..], |v| &v[start..]);
    let error_rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let error_max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let mut freqs: Vec<f64> = std::iter::once(&d.shared_afc)
        .chain(d.actuators.iter().map(|a| &a.afc))
        .flat_map(|b| bank_frequencies_hz(b, fs))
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
                within_stroke: a.stroke.map(|s| my <= 0.5 * s),
                max_abs_command: maxabs(tr.u.get(i)),
                command_limit: a.limit.map(|l| [l.limits().0, l.limits().1]),
                saturated_fraction: saturated.get(i).copied().unwrap_or(0) as f64 / n as f64,
            }
        })
        .collect();
    SimSummary {
        controller_float: float,
        duration_s: n as f64 / fs,
        evaluated_from_s: start as f64 / fs,
        error_rms,
        error_max,
        harmonic_residuals,
        actuators,
    }
}
