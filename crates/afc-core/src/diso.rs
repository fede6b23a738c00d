//! The dual-input single-output (DISO) controller of the AFC-DISO paper as one run-time block:
//! per actuator a chain `C_m → notch cascade → saturation`, plus AFC banks in the paper's
//! *previous* or *proposed* arrangement (Sections III–IV, eqs. (3)–(6), (11)–(19)).
//!
//! # Signals and units
//! - `e(k) = r(k) − y(k)`: position error in µm (the common input of both chains);
//! - `u_lp(k)`, `u_up(k)`: commands of the lower (coarse) and upper (fine) piezo, in the plant's
//!   input units (V);
//! - AFC outputs: in the units of the signal they are added to (µm at a controller input,
//!   controller-output units — V — before a notch cascade); `λ` carries the ratio.
//!
//! # Block diagram (negative feedback, `y = P_lp u_lp + P_up u_up`, `e = r − y`)
//! ```text
//! None:                       u_x = sat(N_x · C_mx · e)
//! Previous:    u_a = ΣF_ai e  u_x = sat(N_x · C_mx · (e + u_a))          (both chains see e + u_a)
//! Proposed, Injection::ControllerInput:
//!              u_ax = ΣF_axi e u_x = sat(N_x · C_mx · (e + u_ax))
//! Proposed, Injection::BeforeNotch (default):
//!              u_ax = ΣF_axi e u_x = sat(N_x · (C_mx · e + u_ax))
//! ```
//! `x ∈ {lp, up}`; every bank is fed by the common error `e` (eqs. (12)–(13), (17)–(18)).
//!
//! # LTI-equivalent open loops (AFC replaced by eq. (14)/(19), no saturation)
//! With `L_x = P_x N_x C_mx`, `L_tp = L_lp + L_up` (Section III):
//! - None: `L = L_tp`;
//! - Previous: `v = (1 + F_a) e`, so `L = (1 + ΣF_ai) L_tp` — the paper's `L_tpa`;
//! - Proposed, controller input: `u_x = N_x C_mx (1 + F_ax) e`, so
//!   `L = (1 + ΣF_ali) L_lp + (1 + ΣF_aui) L_up` — the paper's `L_lpa + L_upa` (Section IV-B);
//! - Proposed, before notch: `u_x = N_x (C_mx + F_ax) e`, so
//!   `L = P_lp N_lp (C_mlp + ΣF_ali) + P_up N_up (C_mup + ΣF_aui)`.
//!
//! [`DisoController::open_loop`] returns this `L` as a [`FrequencyResponse`].
//!
//! # The path an AFC bank sees (what its phase `θ` must compensate)
//! Closing the base loop (AFC of the other banks off), the transfer from a bank's output to
//! `−e` is
//! - Previous (shared bank, controller input): `G = L_tp / (1 + L_tp)`;
//! - Proposed, controller input, bank of actuator `x`: `G = L_x / (1 + L_tp)`;
//! - Proposed, before notch, bank of actuator `x`: `G = P_x N_x / (1 + L_tp)`.
//!
//! A channel converges (small `λ`) iff `cos(θ − ∠G(e^{jωT})) > 0` and is best damped at
//! `θ = ∠G(e^{jωT})`; see [`crate::afc::design`] and [`DisoController::afc_path`].
//!
//! # Stroke limits and anti-windup (decision)
//! Each chain ends in a [`Saturation`] on its **command** (V). [`ActuatorChain::with_stroke`]
//! sets it from a stroke `S` (µm, peak-to-peak travel) and the actuator's DC gain `|P(0)|`
//! (µm/V) as `±(S/2)/|P(0)|`: the command is the deviation from a mid-stroke bias, and at DC a
//! command at the limit displaces the actuator by `±S/2`. (The paper: coarse 120 µm, fine
//! 20 µm, `diso_plant::presets::afc_diso::{LOWER_STROKE_UM, UPPER_STROKE_UM}`.) This is a quasi-static limit: near a
//! resonance the displacement per volt exceeds `|P(0)|`. A limit on the displacement itself is
//! the plant model's business (sim-harness).
//!
//! [`DisoOutput::saturated_lp`]/[`DisoOutput::saturated_up`] report that the command of tick
//! `k` was clipped. **Anti-windup:** a bank that drives a saturated actuator does not learn in
//! the *next* tick (its `p`, `q` are frozen exactly, its output continues): in Previous the
//! shared bank freezes when either actuator saturated, in Proposed each actuator's bank freezes
//! when its own actuator saturated. The one-tick latency is inherent: the AFC learns from
//! `e(k)` before it outputs (module [`crate::afc`]), and saturation is only known after the
//! command is formed. The user's own switch ([`AfcBankState::set_learning`] on
//! [`DisoState::shared_bank_mut`] etc.) is kept and combined with the freeze (a bank learns iff
//! the user allows it and its actuator did not saturate). The main controllers `C_m` are not
//! clamped (no integrator anti-windup).
//!
//! # Non-finite error samples
//! A NaN/±inf `e(k)` is treated as `e(k) = 0` (crate policy): the chains and the banks see no
//! excitation, the banks do not learn, the AFC outputs continue;
//! [`DisoOutput::error_was_finite`] is `false` for that tick.
//!
//! # Cost
//! O(NC + NN + NS + NL + NU) per tick, fixed; no allocation, never panics. Banks not used by
//! the arrangement are not run (their oscillators do not advance; reset them before switching
//! arrangement with [`DisoController::with_arrangement`]).

use crate::afc::{AfcBank, AfcBankState};
use crate::frequency::FrequencyResponse;
use crate::iir::{Iir, IirState};
use crate::sample::finite_or_zero;
use crate::saturation::Saturation;
use crate::sos::{SosCascade, SosState};
use core::fmt;
use num_complex::Complex;
use num_traits::Float;

/// Why a DISO controller or actuator chain could not be constructed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DisoError {
    /// A parameter is NaN or ±inf.
    NonFinite {
        /// which parameter, e.g. `"stroke_um"`, `"dc_gain"`
        what: &'static str,
        /// its value
        value: f64,
    },
    /// The stroke must be `> 0` µm.
    NonPositiveStroke {
        /// the rejected stroke, µm
        stroke_um: f64,
    },
    /// The DC gain `|P(0)|` must be `> 0` (µm/V) to convert a stroke to a command limit.
    ZeroDcGain {
        /// the rejected DC gain, µm/V
        dc_gain: f64,
    },
    /// The command limit `(S/2)/|P(0)|` overflows the float type.
    LimitNotRepresentable {
        /// the limit computed in `f64`, V
        limit: f64,
    },
    /// The arrangement needs a bank with at least one channel, but it has none.
    EmptyBank {
        /// `"shared"` (Previous) or `"lower and upper"` (Proposed)
        bank: &'static str,
        /// the arrangement that needs it
        arrangement: AfcArrangement,
    },
}

impl fmt::Display for DisoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, value } => {
                write!(f, "DISO parameter {what} = {value} is not finite")
            }
            Self::NonPositiveStroke { stroke_um } => {
                write!(f, "actuator stroke {stroke_um} µm must be > 0")
            }
            Self::ZeroDcGain { dc_gain } => write!(
                f,
                "actuator DC gain |P(0)| = {dc_gain} µm/V must be > 0 to convert a stroke to a command limit"
            ),
            Self::LimitNotRepresentable { limit } => write!(
                f,
                "command limit (S/2)/|P(0)| = {limit} V is not representable in the float type"
            ),
            Self::EmptyBank { bank, arrangement } => write!(
                f,
                "AFC arrangement {arrangement:?} needs a non-empty {bank} bank (N = 0 channels given)"
            ),
        }
    }
}

/// Where each actuator's AFC output enters its chain in the [`AfcArrangement::Proposed`] scheme.
///
/// The paper does not say (its figures are lost). With the phases of Table 6,
/// `ControllerInput` makes the 30, 50 and 210 Hz channels unstable and `BeforeNotch` is
/// stable (papers README; characterized in this crate's tests), so `BeforeNotch` is the
/// default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Injection {
    /// Added to the actuator's controller input: `u_x = N_x C_mx (e + u_ax)`; the bank's
    /// output is in µm; the bank sees `G = L_x / (1 + L_tp)`.
    ControllerInput,
    /// Added after the main controller, before the notch cascade: `u_x = N_x (C_mx e + u_ax)`;
    /// the bank's output is in controller-output units (V); the bank sees
    /// `G = P_x N_x / (1 + L_tp)`. The default.
    #[default]
    BeforeNotch,
}

/// Which AFC banks run and where their outputs go (module docs for the block diagram).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum AfcArrangement {
    /// No AFC: `u_x = N_x C_mx e`. The default.
    #[default]
    None,
    /// The paper's previous scheme (Section IV-A): one shared bank fed by `e`, its output
    /// `u_a` added to the error at the common controller input (both chains see `e + u_a`).
    Previous,
    /// The paper's proposed scheme (Section IV-B): one bank per actuator, each fed by `e`,
    /// its output injected at the given point of its own chain.
    Proposed(Injection),
}

/// One actuator's run-time chain: main controller `C_m` (eq. (4) or (6)), notch cascade `N`
/// (eqs. (9)/(10), a **product** of sections), and the command limit. Coefficients only; the
/// state is in [`DisoState`]. Its [`FrequencyResponse`] is `C_m(e^{jωT}) N(e^{jωT})`
/// (eq. (3)/(5), no saturation).
///
/// `NC`: capacity (order) of `C_m` as an [`Iir`]; `NN`: sections of the notch cascade.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "F: serde::Serialize + Copy",
        deserialize = "F: serde::Deserialize<'de> + Copy"
    ))
)]
pub struct ActuatorChain<F, const NC: usize = 4, const NN: usize = 4> {
    controller: Iir<F, NC>,
    notch: SosCascade<F, NN>,
    limit: Option<Saturation<F>>,
}

/// The AFC banks a [`DisoController`] holds: `shared` (Previous), `lower` and `upper`
/// (Proposed). Banks the arrangement does not use are kept but not run; use a zero-channel
/// bank (`AfcBank::new([])`) for a bank you never need.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "F: serde::Serialize + Copy",
        deserialize = "F: serde::Deserialize<'de> + Copy"
    ))
)]
pub struct DisoBanks<F, const NS: usize, const NL: usize, const NU: usize> {
    /// The shared bank of the previous scheme (`F_ai`, Table 5), output in µm.
    pub shared: AfcBank<F, NS>,
    /// The lower-piezo bank of the proposed scheme (`F_ali`, Table 6).
    pub lower: AfcBank<F, NL>,
    /// The upper-piezo bank of the proposed scheme (`F_aui`, Table 6).
    pub upper: AfcBank<F, NU>,
}

/// The DISO controller (coefficients): two [`ActuatorChain`]s, the AFC banks and the
/// [`AfcArrangement`]. Immutable; all run-time values are in [`DisoState`].
///
/// Generic sizes: `NS`, `NL`, `NU` channels of the shared, lower and upper banks; `NC` the
/// capacity of each `C_m`, `NN` the notch sections per actuator (both default 4, enough for
/// the paper's third-order controllers and four notches).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "F: serde::Serialize + Copy",
        deserialize = "F: serde::Deserialize<'de> + Copy"
    ))
)]
pub struct DisoController<
    F,
    const NS: usize,
    const NL: usize,
    const NU: usize,
    const NC: usize = 4,
    const NN: usize = 4,
> {
    lower: ActuatorChain<F, NC, NN>,
    upper: ActuatorChain<F, NC, NN>,
    banks: DisoBanks<F, NS, NL, NU>,
    arrangement: AfcArrangement,
}

/// Run-time state of a [`DisoController`]: filter states of both chains, learned AFC
/// coefficients of all banks, and the saturation flags of the last tick (for the
/// anti-windup freeze). `Default`/[`new`](Self::new) is rest with fresh banks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisoState<
    F,
    const NS: usize,
    const NL: usize,
    const NU: usize,
    const NC: usize = 4,
    const NN: usize = 4,
> {
    c_lp: IirState<F, NC>,
    n_lp: SosState<F, NN>,
    c_up: IirState<F, NC>,
    n_up: SosState<F, NN>,
    shared: AfcBankState<F, NS>,
    lower: AfcBankState<F, NL>,
    upper: AfcBankState<F, NU>,
    saturated_lp: bool,
    saturated_up: bool,
}

/// What one [`DisoController::tick`] produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisoOutput<F> {
    /// Lower (coarse) piezo command after the limit, plant input units (V).
    pub u_lp: F,
    /// Upper (fine) piezo command after the limit, plant input units (V).
    pub u_up: F,
    /// AFC signal added to the lower chain this tick (µm at a controller input, V before the
    /// notch; 0 without AFC). In Previous it equals `afc_up` (the shared `u_a`).
    pub afc_lp: F,
    /// AFC signal added to the upper chain this tick (units as `afc_lp`).
    pub afc_up: F,
    /// The lower command was clipped to its limit this tick.
    pub saturated_lp: bool,
    /// The upper command was clipped to its limit this tick.
    pub saturated_up: bool,
    /// `false` if `e(k)` was NaN/±inf (then treated as 0).
    pub error_was_finite: bool,
}

/// Which bank of a [`DisoController`] a design query is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BankId {
    /// The shared bank of the previous scheme.
    Shared,
    /// The lower-piezo bank of the proposed scheme.
    Lower,
    /// The upper-piezo bank of the proposed scheme.
    Upper,
}

/// LTI-equivalent open loop `L(e^{jωT})` of a [`DisoController`] with plant responses
/// `P_lp`, `P_up` (µm/V), for the arrangement it was made with (module docs for the
/// formulas). Negative feedback: the closed loop is `1/(1 + L)`.
#[derive(Clone, Copy, Debug)]
pub struct OpenLoop<
    'a,
    F,
    PL,
    PU,
    const NS: usize,
    const NL: usize,
    const NU: usize,
    const NC: usize,
    const NN: usize,
> {
    controller: &'a DisoController<F, NS, NL, NU, NC, NN>,
    arrangement: AfcArrangement,
    p_lp: PL,
    p_up: PU,
}

/// The transfer `G(e^{jωT})` from one AFC bank's output to `−e` with the base loop closed
/// (all AFC off): the path whose phase the bank's `θ` must compensate (module docs).
#[derive(Clone, Copy, Debug)]
pub struct AfcPath<
    'a,
    F,
    PL,
    PU,
    const NS: usize,
    const NL: usize,
    const NU: usize,
    const NC: usize,
    const NN: usize,
> {
    controller: &'a DisoController<F, NS, NL, NU, NC, NN>,
    bank: BankId,
    arrangement: AfcArrangement,
    p_lp: PL,
    p_up: PU,
}

fn report<F: Float>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

impl<F: Float, const NC: usize, const NN: usize> ActuatorChain<F, NC, NN> {
    /// Chain `C_m → N → limit` from its parts (`limit` on the command, V).
    ///
    /// ```
    /// use afc_core::{diso::ActuatorChain, Biquad, Iir, Saturation, SosCascade};
    /// let c = Iir::<f64, 4>::new(&[1.86, -1.14, -1.86, 1.14], &[1.0, -2.52, 2.04, -0.52]).unwrap();
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// let chain = ActuatorChain::new(c, n, Saturation::new(-10.0, 10.0).unwrap());
    /// assert_eq!(chain.limit().map(|s| s.limits()), Some((-10.0, 10.0)));
    /// ```
    pub fn new(controller: Iir<F, NC>, notch: SosCascade<F, NN>, limit: Saturation<F>) -> Self {
        Self {
            controller,
            notch,
            limit: Some(limit),
        }
    }

    /// Chain without a command limit (never flags saturation).
    ///
    /// ```
    /// use afc_core::{diso::ActuatorChain, Biquad, Iir, SosCascade};
    /// let c = Iir::<f32, 4>::new(&[2.0], &[1.0]).unwrap();
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// assert!(ActuatorChain::unlimited(c, n).limit().is_none());
    /// ```
    pub fn unlimited(controller: Iir<F, NC>, notch: SosCascade<F, NN>) -> Self {
        Self {
            controller,
            notch,
            limit: None,
        }
    }

    /// Chain whose command is limited to `±(stroke_um/2)/|dc_gain|` (V): `stroke_um` the
    /// actuator's peak-to-peak travel (µm, > 0), `dc_gain` its static gain `P(0)` (µm/V,
    /// nonzero); the command is the deviation from a mid-stroke bias (module docs).
    ///
    /// Errors: [`DisoError::NonFinite`], [`DisoError::NonPositiveStroke`],
    /// [`DisoError::ZeroDcGain`], [`DisoError::LimitNotRepresentable`].
    ///
    /// ```
    /// use afc_core::{diso::{ActuatorChain, DisoError}, Biquad, Iir, SosCascade};
    /// let c = Iir::<f64, 4>::new(&[1.0], &[1.0]).unwrap();
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// // 120 µm stroke, 0.047 µm/V: ±60 µm ↔ ±1276.6 V
    /// let chain = ActuatorChain::with_stroke(c, n, 120.0, 0.047).unwrap();
    /// assert!((chain.limit().unwrap().limits().1 - 60.0 / 0.047).abs() < 1e-9);
    /// assert_eq!(ActuatorChain::with_stroke(c, n, 120.0, 0.0), Err(DisoError::ZeroDcGain { dc_gain: 0.0 }));
    /// ```
    pub fn with_stroke(
        controller: Iir<F, NC>,
        notch: SosCascade<F, NN>,
        stroke_um: F,
        dc_gain: F,
    ) -> Result<Self, DisoError> {
        if !stroke_um.is_finite() {
            return Err(DisoError::NonFinite {
                what: "stroke_um",
                value: report(stroke_um),
            });
        }
        if !dc_gain.is_finite() {
            return Err(DisoError::NonFinite {
                what: "dc_gain",
                value: report(dc_gain),
            });
        }
        if stroke_um <= F::zero() {
            return Err(DisoError::NonPositiveStroke {
                stroke_um: report(stroke_um),
            });
        }
        if dc_gain == F::zero() {
            return Err(DisoError::ZeroDcGain {
                dc_gain: report(dc_gain),
            });
        }
        let two = F::one() + F::one();
        let limit = stroke_um / two / dc_gain.abs();
        if !limit.is_finite() {
            return Err(DisoError::LimitNotRepresentable {
                limit: report(stroke_um) / 2.0 / report(dc_gain).abs(),
            });
        }
        let sat = Saturation::new(-limit, limit).map_err(|_| DisoError::LimitNotRepresentable {
            limit: report(limit),
        })?;
        Ok(Self::new(controller, notch, sat))
    }

    /// The main controller `C_m` (eq. (4) or (6)).
    pub fn controller(&self) -> &Iir<F, NC> {
        &self.controller
    }

    /// The notch cascade `N` (eq. (9) or (10), as a product).
    pub fn notch(&self) -> &SosCascade<F, NN> {
        &self.notch
    }

    /// The command limit (V), `None` if unlimited.
    pub fn limit(&self) -> Option<&Saturation<F>> {
        self.limit.as_ref()
    }

    /// The same chain with another command limit (`None`: unlimited).
    pub fn with_limit(self, limit: Option<Saturation<F>>) -> Self {
        Self { limit, ..self }
    }

    /// `(limited command, clipped?)` for a command `v` (V).
    #[inline]
    fn limit_command(&self, v: F) -> (F, bool) {
        match &self.limit {
            Some(sat) => sat.apply_flagged(v),
            None => (v, false),
        }
    }

    /// `(C_m(e^{jωT}), N(e^{jωT}))`, the main controller's and the notch cascade's responses
    /// apart (the AFC injection points sit between them), `omega_t` in rad/sample.
    fn split_response(&self, omega_t: F) -> (Complex<F>, Complex<F>) {
        (
            self.controller.freq_response(omega_t),
            self.notch.freq_response(omega_t),
        )
    }
}

impl<F: Float, const NC: usize, const NN: usize> FrequencyResponse<F> for ActuatorChain<F, NC, NN> {
    /// `C_m(e^{jωT}) · N(e^{jωT})` (eqs. (3)/(5)), `omega_t` in rad/sample; the limit is ignored.
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let (cm, n) = self.split_response(omega_t);
        cm * n
    }
}

impl<
        F: Float,
        const NS: usize,
        const NL: usize,
        const NU: usize,
        const NC: usize,
        const NN: usize,
    > Default for DisoState<F, NS, NL, NU, NC, NN>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        F: Float,
        const NS: usize,
        const NL: usize,
        const NU: usize,
        const NC: usize,
        const NN: usize,
    > DisoState<F, NS, NL, NU, NC, NN>
{
    /// Rest: zero filter states, fresh banks (learning on, all channels enabled), no
    /// saturation.
    ///
    /// ```
    /// let s = afc_core::diso::DisoState::<f32, 11, 6, 5>::new();
    /// assert!(!s.saturated_lp() && s.shared_bank().is_learning());
    /// ```
    pub fn new() -> Self {
        Self {
            c_lp: IirState::default(),
            n_lp: SosState::default(),
            c_up: IirState::default(),
            n_up: SosState::default(),
            shared: AfcBankState::new(),
            lower: AfcBankState::new(),
            upper: AfcBankState::new(),
            saturated_lp: false,
            saturated_up: false,
        }
    }

    /// Back to rest (banks fresh: learned `p`, `q` cleared, enables and learning switches back
    /// to on).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// The shared bank's state (previous scheme).
    pub fn shared_bank(&self) -> &AfcBankState<F, NS> {
        &self.shared
    }

    /// The shared bank's state, to reset, freeze or disable channels.
    pub fn shared_bank_mut(&mut self) -> &mut AfcBankState<F, NS> {
        &mut self.shared
    }

    /// The lower bank's state (proposed scheme).
    pub fn lower_bank(&self) -> &AfcBankState<F, NL> {
        &self.lower
    }

    /// The lower bank's state, to reset, freeze or disable channels.
    pub fn lower_bank_mut(&mut self) -> &mut AfcBankState<F, NL> {
        &mut self.lower
    }

    /// The upper bank's state (proposed scheme).
    pub fn upper_bank(&self) -> &AfcBankState<F, NU> {
        &self.upper
    }

    /// The upper bank's state, to reset, freeze or disable channels.
    pub fn upper_bank_mut(&mut self) -> &mut AfcBankState<F, NU> {
        &mut self.upper
    }

    /// The lower command was clipped in the last tick (drives the anti-windup freeze).
    pub fn saturated_lp(&self) -> bool {
        self.saturated_lp
    }

    /// The upper command was clipped in the last tick (drives the anti-windup freeze).
    pub fn saturated_up(&self) -> bool {
        self.saturated_up
    }

    /// Filter states of the lower chain: `(C_mlp, N_lp)`.
    pub fn lower_chain(&self) -> (&IirState<F, NC>, &SosState<F, NN>) {
        (&self.c_lp, &self.n_lp)
    }

    /// Filter states of the upper chain: `(C_mup, N_up)`.
    pub fn upper_chain(&self) -> (&IirState<F, NC>, &SosState<F, NN>) {
        (&self.c_up, &self.n_up)
    }
}

/// Ticks `bank` with learning allowed iff the user allows it and `freeze` is false; the
/// user's switch is restored afterwards.
#[inline]
fn tick_bank<F: Float, const N: usize>(
    bank: &AfcBank<F, N>,
    state: &mut AfcBankState<F, N>,
    e: F,
    freeze: bool,
) -> F {
    let user = state.is_learning();
    state.set_learning(user && !freeze);
    let u = bank.tick(state, e);
    state.set_learning(user);
    u
}

impl<F: Float, const NC: usize, const NN: usize> DisoController<F, 0, 0, 0, NC, NN> {
    /// The base loop of Section III (no AFC).
    ///
    /// ```
    /// use afc_core::{diso::{ActuatorChain, DisoController, DisoState}, Biquad, Iir, SosCascade};
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// let lp = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[2.0], &[1.0]).unwrap(), n);
    /// let up = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[3.0], &[1.0]).unwrap(), n);
    /// let ctl = DisoController::without_afc(lp, up);
    /// let out = ctl.tick(&mut DisoState::new(), 1.0);
    /// assert_eq!((out.u_lp, out.u_up), (2.0, 3.0));
    /// ```
    pub fn without_afc(lower: ActuatorChain<F, NC, NN>, upper: ActuatorChain<F, NC, NN>) -> Self {
        Self {
            lower,
            upper,
            banks: DisoBanks {
                shared: AfcBank::new([]),
                lower: AfcBank::new([]),
                upper: AfcBank::new([]),
            },
            arrangement: AfcArrangement::None,
        }
    }
}

impl<F: Float, const NS: usize, const NC: usize, const NN: usize>
    DisoController<F, NS, 0, 0, NC, NN>
{
    /// The previous scheme (Section IV-A): one shared bank at the common controller input.
    ///
    /// Errors: [`DisoError::EmptyBank`] if `NS = 0`.
    ///
    /// ```
    /// use afc_core::{afc::{AfcBank, AfcChannel}, diso::{ActuatorChain, DisoController}, Biquad, Iir, SosCascade};
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// let lp = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[2.0], &[1.0]).unwrap(), n);
    /// let up = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[3.0], &[1.0]).unwrap(), n);
    /// let bank = AfcBank::new([AfcChannel::from_period(1, 200, 2.5e-3, (-11.23f64).to_radians()).unwrap()]);
    /// let ctl = DisoController::previous(lp, up, bank).unwrap();
    /// assert_eq!(ctl.arrangement(), afc_core::diso::AfcArrangement::Previous);
    /// assert!(DisoController::previous(lp, up, AfcBank::<f64, 0>::new([])).is_err());
    /// ```
    pub fn previous(
        lower: ActuatorChain<F, NC, NN>,
        upper: ActuatorChain<F, NC, NN>,
        shared: AfcBank<F, NS>,
    ) -> Result<Self, DisoError> {
        Self::new(
            lower,
            upper,
            DisoBanks {
                shared,
                lower: AfcBank::new([]),
                upper: AfcBank::new([]),
            },
            AfcArrangement::Previous,
        )
    }
}

impl<F: Float, const NL: usize, const NU: usize, const NC: usize, const NN: usize>
    DisoController<F, 0, NL, NU, NC, NN>
{
    /// The proposed scheme (Section IV-B): a bank per actuator, injected at `injection`
    /// (use [`Injection::default()`] = `BeforeNotch` unless you have a reason).
    ///
    /// Errors: [`DisoError::EmptyBank`] if `NL = NU = 0`.
    ///
    /// ```
    /// use afc_core::{afc::{AfcBank, AfcChannel}, diso::{ActuatorChain, DisoController, Injection}, Biquad, Iir, SosCascade};
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// let lp = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[2.0], &[1.0]).unwrap(), n);
    /// let up = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[3.0], &[1.0]).unwrap(), n);
    /// let lower = AfcBank::new([AfcChannel::from_period(1, 200, 3.3e-3, 0.84).unwrap()]);
    /// let upper = AfcBank::new([AfcChannel::from_period(11, 200, 2.4e-3, -1.22).unwrap()]);
    /// let ctl = DisoController::proposed(lp, up, lower, upper, Injection::default()).unwrap();
    /// assert_eq!(ctl.arrangement(), afc_core::diso::AfcArrangement::Proposed(Injection::BeforeNotch));
    /// ```
    pub fn proposed(
        lower: ActuatorChain<F, NC, NN>,
        upper: ActuatorChain<F, NC, NN>,
        lower_bank: AfcBank<F, NL>,
        upper_bank: AfcBank<F, NU>,
        injection: Injection,
    ) -> Result<Self, DisoError> {
        Self::new(
            lower,
            upper,
            DisoBanks {
                shared: AfcBank::new([]),
                lower: lower_bank,
                upper: upper_bank,
            },
            AfcArrangement::Proposed(injection),
        )
    }
}

impl<
        F: Float,
        const NS: usize,
        const NL: usize,
        const NU: usize,
        const NC: usize,
        const NN: usize,
    > DisoController<F, NS, NL, NU, NC, NN>
{
    /// A controller holding all banks, running `arrangement` (one type for all schemes, e.g.
    /// `DisoController<f64, 11, 6, 5>` for Tables 5 and 6).
    ///
    /// Errors: [`DisoError::EmptyBank`] if `arrangement` is `Previous` and `NS = 0`, or
    /// `Proposed` and `NL = NU = 0`.
    ///
    /// ```
    /// use afc_core::{afc::{AfcBank, AfcChannel}, diso::*, Biquad, Iir, SosCascade};
    /// let n = SosCascade::new(1.0, [Biquad::identity(); 4]).unwrap();
    /// let lp = ActuatorChain::unlimited(Iir::<f64, 4>::new(&[2.0], &[1.0]).unwrap(), n);
    /// let ch = AfcChannel::from_period(1, 200, 2.5e-3, 0.0).unwrap();
    /// let banks = DisoBanks { shared: AfcBank::new([ch]), lower: AfcBank::new([ch]), upper: AfcBank::new([]) };
    /// let ctl = DisoController::new(lp, lp, banks, AfcArrangement::Previous).unwrap();
    /// let ctl = ctl.with_arrangement(AfcArrangement::Proposed(Injection::BeforeNotch)).unwrap();
    /// assert_eq!(ctl.banks().lower.channels().len(), 1);
    /// ```
    pub fn new(
        lower: ActuatorChain<F, NC, NN>,
        upper: ActuatorChain<F, NC, NN>,
        banks: DisoBanks<F, NS, NL, NU>,
        arrangement: AfcArrangement,
    ) -> Result<Self, DisoError> {
        Self::check(arrangement)?;
        Ok(Self {
            lower,
            upper,
            banks,
            arrangement,
        })
    }

    fn check(arrangement: AfcArrangement) -> Result<(), DisoError> {
        match arrangement {
            AfcArrangement::Previous if NS == 0 => Err(DisoError::EmptyBank {
                bank: "shared",
                arrangement,
            }),
            AfcArrangement::Proposed(_) if NL == 0 && NU == 0 => Err(DisoError::EmptyBank {
                bank: "lower and upper",
                arrangement,
            }),
            _ => Ok(()),
        }
    }

    /// The same controller running another arrangement (same errors as [`new`](Self::new)).
    /// Reset the banks' state when switching at run time.
    pub fn with_arrangement(self, arrangement: AfcArrangement) -> Result<Self, DisoError> {
        Self::check(arrangement)?;
        Ok(Self {
            arrangement,
            ..self
        })
    }

    /// The same controller with other banks (e.g. re-phased by
    /// [`crate::afc::design::rephase`]), same arrangement.
    pub fn with_banks(self, banks: DisoBanks<F, NS, NL, NU>) -> Self {
        Self { banks, ..self }
    }

    /// The arrangement that runs.
    pub fn arrangement(&self) -> AfcArrangement {
        self.arrangement
    }

    /// The lower (coarse) piezo chain; its [`FrequencyResponse`] is `C_lp = C_mlp N_lp`.
    pub fn lower(&self) -> &ActuatorChain<F, NC, NN> {
        &self.lower
    }

    /// The upper (fine) piezo chain; its [`FrequencyResponse`] is `C_up = C_mup N_up`.
    pub fn upper(&self) -> &ActuatorChain<F, NC, NN> {
        &self.upper
    }

    /// All banks.
    pub fn banks(&self) -> &DisoBanks<F, NS, NL, NU> {
        &self.banks
    }

    /// A fresh state for this controller (same as `DisoState::new()`).
    pub fn new_state(&self) -> DisoState<F, NS, NL, NU, NC, NN> {
        DisoState::new()
    }

    /// One controller tick: error `e(k) = r(k) − y(k)` (µm) in, the two limited commands
    /// (V) out, with the AFC of the arrangement (module docs for the block diagram, the
    /// anti-windup freeze and the non-finite policy). O(1), never panics.
    #[inline]
    pub fn tick(&self, state: &mut DisoState<F, NS, NL, NU, NC, NN>, e: F) -> DisoOutput<F> {
        let error_was_finite = e.is_finite();
        let e = finite_or_zero(e);
        let (sat_lp, sat_up) = (state.saturated_lp, state.saturated_up);
        let zero = F::zero();
        // (controller-input addend, before-notch addend) per chain
        let ((in_lp, bn_lp), (in_up, bn_up)) = match self.arrangement {
            AfcArrangement::None => ((zero, zero), (zero, zero)),
            AfcArrangement::Previous => {
                let ua = tick_bank(&self.banks.shared, &mut state.shared, e, sat_lp || sat_up);
                ((ua, zero), (ua, zero))
            }
            AfcArrangement::Proposed(injection) => {
                let ul = tick_bank(&self.banks.lower, &mut state.lower, e, sat_lp);
                let uu = tick_bank(&self.banks.upper, &mut state.upper, e, sat_up);
                match injection {
                    Injection::ControllerInput => ((ul, zero), (uu, zero)),
                    Injection::BeforeNotch => ((zero, ul), (zero, uu)),
                }
            }
        };
        let x_lp = self.lower.controller.process(&mut state.c_lp, e + in_lp) + bn_lp;
        let x_up = self.upper.controller.process(&mut state.c_up, e + in_up) + bn_up;
        let v_lp = self.lower.notch.process(&mut state.n_lp, x_lp);
        let v_up = self.upper.notch.process(&mut state.n_up, x_up);
        let (u_lp, saturated_lp) = self.lower.limit_command(v_lp);
        let (u_up, saturated_up) = self.upper.limit_command(v_up);
        state.saturated_lp = saturated_lp;
        state.saturated_up = saturated_up;
        DisoOutput {
            u_lp,
            u_up,
            afc_lp: in_lp + bn_lp,
            afc_up: in_up + bn_up,
            saturated_lp,
            saturated_up,
            error_was_finite,
        }
    }

    /// The LTI-equivalent open loop `L(e^{jωT})` of the running arrangement, given the
    /// discretized plant responses `P_lp`, `P_up` (µm/V) — module docs for the formulas.
    /// Feed it to margin / sensitivity analysis; `1/(1 + L)` is the sensitivity.
    pub fn open_loop<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        p_lp: PL,
        p_up: PU,
    ) -> OpenLoop<'_, F, PL, PU, NS, NL, NU, NC, NN> {
        self.open_loop_with(self.arrangement, p_lp, p_up)
    }

    /// As [`open_loop`](Self::open_loop) for another arrangement (e.g. `None` for the base
    /// loop `L_tp`), using this controller's chains and banks.
    pub fn open_loop_with<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        arrangement: AfcArrangement,
        p_lp: PL,
        p_up: PU,
    ) -> OpenLoop<'_, F, PL, PU, NS, NL, NU, NC, NN> {
        OpenLoop {
            controller: self,
            arrangement,
            p_lp,
            p_up,
        }
    }

    /// The path `G` from `bank`'s output to `−e`, base loop closed (module docs), with the
    /// injection of the running arrangement (`BeforeNotch` for `Lower`/`Upper` if the
    /// arrangement is not `Proposed`). The optimal phase of a channel at `ωT` is
    /// `∠G(e^{jωT})` ([`crate::afc::design::theta_for_path`]).
    pub fn afc_path<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        bank: BankId,
        p_lp: PL,
        p_up: PU,
    ) -> AfcPath<'_, F, PL, PU, NS, NL, NU, NC, NN> {
        let arrangement = match (bank, self.arrangement) {
            (BankId::Shared, _) => AfcArrangement::Previous,
            (_, AfcArrangement::Proposed(i)) => AfcArrangement::Proposed(i),
            _ => AfcArrangement::Proposed(Injection::default()),
        };
        AfcPath {
            controller: self,
            bank,
            arrangement,
            p_lp,
            p_up,
        }
    }

    /// As [`afc_path`](Self::afc_path) with an explicit injection point for `Lower`/`Upper`
    /// (ignored for `Shared`).
    pub fn afc_path_at<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        bank: BankId,
        injection: Injection,
        p_lp: PL,
        p_up: PU,
    ) -> AfcPath<'_, F, PL, PU, NS, NL, NU, NC, NN> {
        let arrangement = match bank {
            BankId::Shared => AfcArrangement::Previous,
            _ => AfcArrangement::Proposed(injection),
        };
        AfcPath {
            controller: self,
            bank,
            arrangement,
            p_lp,
            p_up,
        }
    }

    /// The optimal phases `θ_i = ∠G(e^{jω_iT})` (rad) of the shared bank's channels.
    pub fn optimal_thetas_shared<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        p_lp: PL,
        p_up: PU,
    ) -> [F; NS] {
        self.optimal_thetas(BankId::Shared, &self.banks.shared, p_lp, p_up)
    }

    /// The optimal phases (rad) of the lower bank's channels for the running injection point.
    pub fn optimal_thetas_lower<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        p_lp: PL,
        p_up: PU,
    ) -> [F; NL] {
        self.optimal_thetas(BankId::Lower, &self.banks.lower, p_lp, p_up)
    }

    /// The optimal phases (rad) of the upper bank's channels for the running injection point.
    pub fn optimal_thetas_upper<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        p_lp: PL,
        p_up: PU,
    ) -> [F; NU] {
        self.optimal_thetas(BankId::Upper, &self.banks.upper, p_lp, p_up)
    }

    /// `θ_i = ∠G(e^{jω_iT})` over the channels of `channels`, the bank `bank` of `self`, with
    /// `G` its [`afc_path`](Self::afc_path).
    fn optimal_thetas<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>, const N: usize>(
        &self,
        bank: BankId,
        channels: &AfcBank<F, N>,
        p_lp: PL,
        p_up: PU,
    ) -> [F; N] {
        let g = self.afc_path(bank, p_lp, p_up);
        channels
            .channels()
            .map(|ch| crate::afc::design::theta_for_path(&g, ch.omega_t()))
    }

    /// The base-loop factors at `omega_t` (rad/sample) that [`OpenLoop`] and [`AfcPath`]
    /// combine: `([P_lp·N_lp, P_up·N_up], [C_mlp, C_mup])`.
    fn base_loop_factors<PL: FrequencyResponse<F>, PU: FrequencyResponse<F>>(
        &self,
        p_lp: &PL,
        p_up: &PU,
        omega_t: F,
    ) -> ([Complex<F>; 2], [Complex<F>; 2]) {
        let (cm_lp, n_lp) = self.lower.split_response(omega_t);
        let (cm_up, n_up) = self.upper.split_response(omega_t);
        (
            [
                p_lp.freq_response(omega_t) * n_lp,
                p_up.freq_response(omega_t) * n_up,
            ],
            [cm_lp, cm_up],
        )
    }
}

impl<
        'a,
        F,
        PL,
        PU,
        const NS: usize,
        const NL: usize,
        const NU: usize,
        const NC: usize,
        const NN: usize,
    > FrequencyResponse<F> for OpenLoop<'a, F, PL, PU, NS, NL, NU, NC, NN>
where
    F: Float,
    PL: FrequencyResponse<F>,
    PU: FrequencyResponse<F>,
{
    /// `L(e^{jωT})` of the module docs, `omega_t` rad/sample (infinite at an AFC frequency).
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let c = self.controller;
        let one = Complex::new(F::one(), F::zero());
        let ([pn_lp, pn_up], [cm_lp, cm_up]) = c.base_loop_factors(&self.p_lp, &self.p_up, omega_t);
        let (l_lp, l_up) = (pn_lp * cm_lp, pn_up * cm_up);
        match self.arrangement {
            AfcArrangement::None => l_lp + l_up,
            AfcArrangement::Previous => {
                (one + c.banks.shared.freq_response(omega_t)) * (l_lp + l_up)
            }
            AfcArrangement::Proposed(Injection::ControllerInput) => {
                (one + c.banks.lower.freq_response(omega_t)) * l_lp
                    + (one + c.banks.upper.freq_response(omega_t)) * l_up
            }
            AfcArrangement::Proposed(Injection::BeforeNotch) => {
                pn_lp * (cm_lp + c.banks.lower.freq_response(omega_t))
                    + pn_up * (cm_up + c.banks.upper.freq_response(omega_t))
            }
        }
    }
}

impl<
        'a,
        F,
        PL,
        PU,
        const NS: usize,
        const NL: usize,
        const NU: usize,
        const NC: usize,
        const NN: usize,
    > FrequencyResponse<F> for AfcPath<'a, F, PL, PU, NS, NL, NU, NC, NN>
where
    F: Float,
    PL: FrequencyResponse<F>,
    PU: FrequencyResponse<F>,
{
    /// `G(e^{jωT})` of the module docs, `omega_t` rad/sample.
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let c = self.controller;
        let one = Complex::new(F::one(), F::zero());
        let ([pn_lp, pn_up], [cm_lp, cm_up]) = c.base_loop_factors(&self.p_lp, &self.p_up, omega_t);
        let (l_lp, l_up) = (pn_lp * cm_lp, pn_up * cm_up);
        let s = one / (one + l_lp + l_up);
        let forward = match (self.bank, self.arrangement) {
            (BankId::Shared, _) | (_, AfcArrangement::Previous | AfcArrangement::None) => {
                l_lp + l_up
            }
            (BankId::Lower, AfcArrangement::Proposed(Injection::ControllerInput)) => l_lp,
            (BankId::Upper, AfcArrangement::Proposed(Injection::ControllerInput)) => l_up,
            (BankId::Lower, AfcArrangement::Proposed(Injection::BeforeNotch)) => pn_lp,
            (BankId::Upper, AfcArrangement::Proposed(Injection::BeforeNotch)) => pn_up,
        };
        forward * s
    }
}

#[cfg(test)]
mod tests;
