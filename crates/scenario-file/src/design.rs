//! The `auto` design of a scenario: each actuator's plant, controller, notches and command
//! limit, the AFC banks, and the run-time controller that runs them.

use crate::{self as sf, located, OneOrMany, PlantKind, Scenario, ScenarioError, Theta};
use afc_core::frequency::FnResponse;
use afc_core::miso::{ActuatorChain, Injection, MisoController, MisoError, MisoState};
use afc_core::{AfcBank, Biquad, Complex, FrequencyResponse, Iir, Saturation, SosCascade};
use diso_plant::miso::{self as miso_analysis, BankRef};
use diso_plant::stability::ClosedLoopStability;
use diso_plant::{DiscreteSs, DiscreteTf, ModalSum, Mode, PlantError, StateSpace, Tf, Zpk};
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
    pub fn closed_loop(&self, with_afc: bool) -> Result<DiscreteSs, PlantError> {
        miso_analysis::closed_loop_ss(&self.controller, &self.plant_states(), with_afc)
    }
    /// Closed-loop stability (with the banks when `with_afc`) by both criteria: the
    /// eigenvalues of [`Design::closed_loop`] and the argument principle on the
    /// characteristic function with the independently discretized plants
    /// ([`ActuatorDesign::plant_check`]).
    pub fn stability(&self, with_afc: bool) -> Result<ClosedLoopStability, PlantError> {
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
    }
    /// The run-time controller of `chains` (each with its bank and injection) and a shared
    /// bank at the controller inputs: how the reproductions build their schemes from the
    /// designed parts.
    pub fn controller_of(
        chains: &[SimChain<f64>],
        shared: &SimBank,
    ) -> Result<Box<SimController<f64>>, MisoError> {
        SimController::new(chains, *shared, Injection::ControllerInput).map(Box::new)
    }
}

/// A coefficient of the `f64` design does not fit `f32` (`--float f32`, the C module).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("a coefficient of the design does not fit f32 (--float f32)")]
pub struct DoesNotFitF32;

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
    reject_keys_of_other_kinds(ctx, at, pl, span.clone())?;
    match pl.kind {
        PlantKind::Modal => modal_plant(ctx, at, pl, span, ts),
        kind => written_plant(ctx, at, pl, kind, span, ts),
    }
}

/// A plant key of another form than the plant's `kind` (`num` on a modal plant, …) is an
/// error at that key, never ignored.
fn reject_keys_of_other_kinds(
    ctx: &Ctx<'_>,
    at: &str,
    pl: &sf::Plant,
    span: core::ops::Range<usize>,
) -> Result<(), ScenarioError> {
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
    match given.iter().find(|(_, g, f)| *g && *f != kind_name) {
        Some((key, _, form)) => Err(located(
            ctx.file,
            ctx.src,
            ctx.value_span(&format!("{at}.plant.{key}"), span),
            format!("plant of kind \"{kind_name}\": `{key}` applies to kind = \"{form}\""),
        )),
        None => Ok(()),
    }
}

/// A plant-model error `e` at the plant (`span`).
fn plant_error(
    ctx: &Ctx<'_>,
    span: core::ops::Range<usize>,
    e: diso_plant::PlantError,
) -> ScenarioError {
    located(ctx.file, ctx.src, span, format!("plant: {e}"))
}

/// The plant of kind `kind` lacks the key `what`.
fn missing_plant_key(
    ctx: &Ctx<'_>,
    span: core::ops::Range<usize>,
    kind: PlantKind,
    what: &str,
) -> ScenarioError {
    located(
        ctx.file,
        ctx.src,
        span,
        format!("plant of kind {kind:?} needs `{what}`"),
    )
}

/// A modal plant (`at` = `actuator[i]`) and its ZOH discretization (one state space serves
/// as both the plant and its check). An error about one value is located at that value.
fn modal_plant(
    ctx: &Ctx<'_>,
    at: &str,
    pl: &sf::Plant,
    span: core::ops::Range<usize>,
    ts: f64,
) -> Result<(DiscretePlant, DiscreteSs, DiscreteSs), ScenarioError> {
    let fail = |e| plant_error(ctx, span.clone(), e);
    // a modal plant's errors about one value, at that value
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
    let modes = pl
        .modes
        .as_ref()
        .ok_or_else(|| missing_plant_key(ctx, span.clone(), pl.kind, "modes"))?;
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

/// A `tf`, `zpk` or `ss` plant (`at` = `actuator[i]`): its ZOH discretization by partial
/// fractions (the balanced form as written if its poles cluster) and, as the independent
/// check, the balanced form as written.
fn written_plant(
    ctx: &Ctx<'_>,
    at: &str,
    pl: &sf::Plant,
    kind: PlantKind,
    span: core::ops::Range<usize>,
    ts: f64,
) -> Result<(DiscretePlant, DiscreteSs, DiscreteSs), ScenarioError> {
    let fail = |e| plant_error(ctx, span.clone(), e);
    if pl.added_mass_ratio.is_some() {
        return Err(located(
            ctx.file,
            ctx.src,
            span.clone(),
            format!("plant of kind {kind:?}: `added_mass_ratio` applies to kind = \"modal\""),
        ));
    }
    let (cont, pf) = continuous_form(ctx, pl, kind, span.clone())?;
    reject_feedthrough(ctx, at, kind, &cont, span.clone())?;
    let check = diso_plant::c2d::zoh_balanced(&cont, ts).map_err(fail)?;
    let ss = match pf {
        Ok(pf) => diso_plant::c2d::zoh_partial_fractions(&pf, ts).map_err(fail)?,
        Err(diso_plant::PlantError::ClusteredPoles { .. }) => check.clone(),
        Err(e) => return Err(fail(e)),
    };
    let tf = ss.to_tf().map_err(fail)?;
    Ok((DiscretePlant::Ss(tf), ss, check))
}

/// The form as written (its state space) and its partial fractions.
fn continuous_form(
    ctx: &Ctx<'_>,
    pl: &sf::Plant,
    kind: PlantKind,
    span: core::ops::Range<usize>,
) -> Result<
    (
        StateSpace,
        Result<diso_plant::PartialFractions, diso_plant::PlantError>,
    ),
    ScenarioError,
> {
    let fail = |e| plant_error(ctx, span.clone(), e);
    let need = |what: &str| missing_plant_key(ctx, span.clone(), pl.kind, what);
    let cx = |v: &[[f64; 2]]| {
        v.iter()
            .map(|z| Complex::new(z[0], z[1]))
            .collect::<Vec<_>>()
    };
    Ok(match kind {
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
            let g = ss_form(ctx, pl, span)?;
            let pf = g.partial_fractions();
            (g, pf)
        }
    })
}

/// The `ss` plant as written: `a`, `b`, `c` and `d` (default 0), SISO.
fn ss_form(
    ctx: &Ctx<'_>,
    pl: &sf::Plant,
    span: core::ops::Range<usize>,
) -> Result<StateSpace, ScenarioError> {
    let need = |what: &str| missing_plant_key(ctx, span.clone(), pl.kind, what);
    let mat = |m: &Vec<Vec<f64>>, what: &str| plant_matrix(ctx, span.clone(), m, what);
    let a = mat(pl.a.as_ref().ok_or_else(|| need("a"))?, "a")?;
    let b = mat(pl.b.as_ref().ok_or_else(|| need("b"))?, "b")?;
    let c = mat(pl.c.as_ref().ok_or_else(|| need("c"))?, "c")?;
    let d = match &pl.d {
        Some(d) => mat(d, "d")?,
        None => nalgebra::DMatrix::zeros(1, 1),
    };
    let g = StateSpace::new(a, b, c, d).map_err(|e| plant_error(ctx, span.clone(), e))?;
    if g.inputs() != 1 || g.outputs() != 1 {
        return Err(located(
            ctx.file,
            ctx.src,
            span,
            "plant: must be SISO (one input, one output)",
        ));
    }
    Ok(g)
}

/// The matrix `what` of an `ss` plant from its rows (all of one length).
fn plant_matrix(
    ctx: &Ctx<'_>,
    span: core::ops::Range<usize>,
    m: &[Vec<f64>],
    what: &str,
) -> Result<nalgebra::DMatrix<f64>, ScenarioError> {
    let rows = m.len();
    let cols = m.first().map_or(0, Vec::len);
    if m.iter().any(|r| r.len() != cols) {
        return Err(located(
            ctx.file,
            ctx.src,
            span,
            format!("plant `{what}`: rows of unequal length"),
        ));
    }
    Ok(nalgebra::DMatrix::from_fn(rows, cols, |i, j| m[i][j]))
}

/// A direct feedthrough is rejected, not ignored: the analysis' loop gain would contain it,
/// while the sampled loop measures y(k) before it computes u(k), so the simulation cannot
/// feed u(k) through to the y(k) it was computed from.
fn reject_feedthrough(
    ctx: &Ctx<'_>,
    at: &str,
    kind: PlantKind,
    cont: &StateSpace,
    span: core::ops::Range<usize>,
) -> Result<(), ScenarioError> {
    let direct = cont.d().get((0, 0)).copied().unwrap_or(0.0);
    if direct == 0.0 {
        return Ok(());
    }
    let (key, form) = match kind {
        PlantKind::Ss => ("d", "`d`"),
        PlantKind::Tf => ("num", "a numerator of the denominator's degree"),
        _ => ("zeros", "as many zeros as poles"),
    };
    Err(located(
        ctx.file,
        ctx.src,
        ctx.value_span(&format!("{at}.plant.{key}"), span),
        format!(
            "plant: direct feedthrough D = {direct} ({form}) is not supported: the \
             sampled loop measures y(k) before it computes u(k), so u(k) cannot \
             reach that y(k); give a strictly proper plant (D = 0)"
        ),
    ))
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
    let (period, harmonics) = period_and_harmonics(s, fs, at)?;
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

/// The bank's period in samples and each frequency's harmonic number in it: `period_samples`
/// as given (every frequency must be a harmonic of `fs/period_samples`), or the smallest
/// period holding every frequency as a harmonic; `at` locates an error.
fn period_and_harmonics(
    s: &sf::AfcSpec,
    fs: f64,
    at: impl Fn(String) -> ScenarioError,
) -> Result<(u32, Vec<u32>), ScenarioError> {
    match s.period_samples {
        Some(m) => {
            let mut hs = Vec::with_capacity(s.harmonics_hz.len());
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
            Ok((m, hs))
        }
        None => diso_plant::afc::period_of(&s.harmonics_hz, fs).map_err(|e| {
            at(format!(
                "afc: harmonics_hz {:?}: {e} (give period_samples)",
                s.harmonics_hz
            ))
        }),
    }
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
        .map_err(|e| ctx.plain(e.to_string()))?;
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
            (None, true, Some(stroke)) => Some(limit_from_stroke(ctx, a, plant, stroke, at_value)?),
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

/// `±stroke / (2 |DC gain|)` of the discretized `plant` of actuator `a` (`stroke_span`
/// locates an error at its `stroke`).
fn limit_from_stroke(
    ctx: &Ctx<'_>,
    a: &sf::Actuator,
    plant: &DiscretePlant,
    stroke: f64,
    stroke_span: impl Fn(&str) -> core::ops::Range<usize>,
) -> Result<Saturation<f64>, ScenarioError> {
    let dc = match plant {
        DiscretePlant::Modal { model, .. } => model.dc_gain(),
        DiscretePlant::Ss(tf) => tf.freq_response(0.0).re,
    };
    let v = 0.5 * stroke / dc.abs();
    Saturation::new(-v, v).map_err(|e| {
        located(
            ctx.file,
            ctx.src,
            stroke_span("stroke"),
            format!(
                "command limit of `{}` from stroke {stroke} and DC gain {dc}: {e}",
                a.name
            ),
        )
    })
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
        .map_err(|e| ctx.plain(e.to_string()))?;
    Ok(d)
}
