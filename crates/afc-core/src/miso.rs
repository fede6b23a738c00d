//! The multi-input single-output (MISO) controller: `A` actuators whose displacements add, one
//! measured error, as one run-time block. The AFC-DISO paper's dual-input single-output loop
//! (Sections III–IV, eqs. (3)–(6), (11)–(19)) is the case of two actuators; `nanoservo run`
//! simulates this same block, in `f32` or `f64`, for any scenario file.
//!
//! # Signals and units
//! - `e(k) = r(k) − y(k)`: position error (µm), the common input of every chain;
//! - `u_i(k)`: command of actuator `i`, in the plant's input units (V);
//! - AFC outputs: in the units of the signal they are added to (µm at a controller input,
//!   controller-output units — V — before a notch cascade); `λ` carries the ratio.
//!
//! # Block diagram (negative feedback, `y = Σ_i P_i u_i`, `e = r − y`)
//! Per actuator `i` a main controller `C_i` ([`crate::Iir`]), a notch cascade `N_i`
//! ([`SosCascade`], a **product** of sections), an optional AFC bank `F_i` and an optional
//! command limit; optionally one shared bank `F_s` on the same error. Each bank's output
//! `a = F e` enters at its [`Injection`] point:
//!
//! ```text
//! x_i = e + a_s[ControllerInput] + a_i[ControllerInput]             controller input
//! v_i = N_i · (C_i x_i + a_s[BeforeNotch] + a_i[BeforeNotch])       before the notches
//! u_i = sat_i(v_i)
//! ```
//!
//! The AFC-DISO paper's schemes: *previous* = one shared bank at the controller inputs
//! (both chains see `e + a_s`); *proposed* = one bank per actuator, before its notches
//! (`Injection::BeforeNotch`, our reading; at the controller inputs Table 6 is unstable).
//!
//! # LTI-equivalent open loop (AFC replaced by eq. (14), no saturation)
//! `L = Σ_i P_i N_i (C_i (1 + F_s^{ci} + F_i^{ci}) + F_s^{bn} + F_i^{bn})`, where `F^{ci}`,
//! `F^{bn}` are the banks injected at the controller input / before the notches. The
//! frequency-domain analysis is design-time code (`diso_plant::miso`).
//!
//! # Anti-windup (actuators with a command limit)
//! - **AFC banks**: a bank that drives an actuator whose command was clipped in the previous
//!   tick does not learn in this tick (`p`, `q` held exactly, output and phases continue): a
//!   per-actuator bank freezes on its own actuator, the shared bank when any actuator was
//!   clipped. (One tick of latency: a bank learns from `e(k)` before the command exists.) The
//!   user's switch ([`AfcBankState::set_learning`]) is kept and combined with the freeze.
//! - **Main controllers** (when [`ActuatorChain::with_anti_windup`] is on, the default):
//!   conditional integration: in a tick whose command is clipped, the controller's state
//!   update is undone when it would push the next command further past the violated limit
//!   (its zero-input response from the new state exceeds the one from the old state in that
//!   direction). For `C = k/(1 − z^-1)` this is the classic "stop integrating while saturated
//!   and the error drives further into the limit". A tick that follows an unclipped tick and is
//!   itself unclipped changes nothing, so a run that never saturates is bit-identical to one
//!   without the mechanism.
//!
//! # Non-finite error samples, checked once per tick
//! A NaN/±inf `e(k)` is treated as `e(k) = 0` (crate policy): the chains and the banks see no
//! excitation, the banks do not learn, the AFC outputs continue;
//! [`MisoOutput::error_was_finite`] is `false` for that tick. The sections and channels run
//! without checks of their own; one sum of every new section register is tested once at the
//! end of the tick (it vouches for the bank outputs and the pre-limit commands too: a
//! non-finite input or output of a section always leaves a non-finite register, and every
//! bank output enters a section; a chain without any section adds its command). If it is not finite (an overflow,
//! only possible with signals of the order of the float type's largest value), every filter
//! state and every learned `p`, `q` is cleared (phases, enables and switches kept) and the
//! tick commands each actuator's limit-clamped 0.
//!
//! # Cost
//! O(sections + channels) per tick, fixed; no allocation, never panics.

use crate::afc::{AfcBank, AfcBankState};
use crate::kernel::Sample;
use crate::kernel::WalkPlan;
use crate::sample::finite_or_zero;
use crate::saturation::Saturation;
use crate::sos::{SosCascade, SosState};
use core::fmt;
use walk::learns_own;

mod walk;

/// Why a controller or actuator chain could not be constructed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum MisoError {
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
    /// A controller needs `1 ≤ actuators ≤ A`.
    ActuatorCount {
        /// actuators given
        actuators: usize,
        /// capacity `A`
        capacity: usize,
    },
}

impl fmt::Display for MisoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, value } => {
                write!(f, "controller parameter {what} = {value} is not finite")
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
            Self::ActuatorCount {
                actuators,
                capacity,
            } => write!(
                f,
                "a controller needs 1 to {capacity} actuators, {actuators} given"
            ),
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for MisoError {}

/// Where an AFC bank's output enters an actuator's chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Injection {
    /// Added to the error at the actuator's controller input: `u = N C (e + a)`; the bank's
    /// output is in error units (µm). The AFC-DISO paper's previous scheme.
    ControllerInput,
    /// Added after the main controller, before the notch cascade: `u = N (C e + a)`; the
    /// bank's output is in controller-output units (V). Our reading of the proposed scheme;
    /// the default.
    #[default]
    BeforeNotch,
}

/// One actuator's chain: main controller `C` (any poles, e.g. an integrator), notch cascade
/// `N`, optional AFC bank (`B` channels capacity) with its injection point, optional command
/// limit and the anti-windup switch. Coefficients only; the state is in [`ChainState`].
///
/// `C`: section capacity of the main controller; `NN`: of the notch cascade.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorChain<F, const C: usize, const NN: usize, const B: usize> {
    controller: SosCascade<F, C>,
    notch: SosCascade<F, NN>,
    bank: AfcBank<F, B>,
    injection: Injection,
    /// the command limit, `±F::MAX` when unlimited (the same clamp for every finite command,
    /// so the tick tests one limit without a branch on its presence)
    limit: Saturation<F>,
    anti_windup: bool,
}

/// Run-time state of one [`ActuatorChain`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainState<F, const C: usize, const NN: usize, const B: usize> {
    controller: SosState<F, C>,
    notch: SosState<F, NN>,
    bank: AfcBankState<F, B>,
    /// the command was clipped in the last tick (its bank's freeze)
    clipped: bool,
}

impl<F: Sample, const C: usize, const NN: usize, const B: usize> Default
    for ChainState<F, C, NN, B>
{
    fn default() -> Self {
        Self {
            controller: SosState::default(),
            notch: SosState::default(),
            bank: AfcBankState::new(),
            clipped: false,
        }
    }
}

impl<F: Sample, const C: usize, const NN: usize, const B: usize> ChainState<F, C, NN, B> {
    /// The main controller's state.
    pub fn controller(&self) -> &SosState<F, C> {
        &self.controller
    }

    /// The notch cascade's state.
    pub fn notch(&self) -> &SosState<F, NN> {
        &self.notch
    }

    /// The actuator's AFC bank state.
    pub fn bank(&self) -> &AfcBankState<F, B> {
        &self.bank
    }

    /// The actuator's AFC bank state, to reset, freeze or disable channels.
    pub fn bank_mut(&mut self) -> &mut AfcBankState<F, B> {
        &mut self.bank
    }

    /// `true` if every filter register and learned coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.controller.is_finite() && self.notch.is_finite() && self.bank.is_finite()
    }

    /// Filter states to rest and learned `p`, `q` to 0 (phases, enables, switches kept).
    fn clear(&mut self) {
        self.controller.reset();
        self.notch.reset();
        self.bank.reset();
    }
}

fn report<F: Sample>(x: F) -> f64 {
    x.to_f64().unwrap_or(f64::NAN)
}

impl<F: Sample, const C: usize, const NN: usize, const B: usize> ActuatorChain<F, C, NN, B> {
    /// Chain `C → N` without AFC, without a command limit, anti-windup on.
    ///
    /// ```
    /// use afc_core::{miso::ActuatorChain, Biquad, Iir, SosCascade};
    /// let c = Iir::<f32, 1>::from_sections(2.0, &[]).unwrap(); // C = 2
    /// let chain = ActuatorChain::<f32, 1, 0, 0>::new(c, SosCascade::identity());
    /// assert!(chain.limit().is_none() && chain.bank().is_empty());
    /// ```
    pub fn new(controller: SosCascade<F, C>, notch: SosCascade<F, NN>) -> Self {
        Self {
            controller,
            notch,
            bank: AfcBank::empty(),
            injection: Injection::BeforeNotch,
            limit: Saturation::unlimited(),
            anti_windup: true,
        }
    }

    /// The same chain with an AFC bank of its own, entering at `injection`.
    pub fn with_bank(self, bank: AfcBank<F, B>, injection: Injection) -> Self {
        Self {
            bank,
            injection,
            ..self
        }
    }

    /// The same chain with another command limit (V; `None`: unlimited).
    pub fn with_limit(self, limit: Option<Saturation<F>>) -> Self {
        Self {
            limit: limit.unwrap_or_else(Saturation::unlimited),
            ..self
        }
    }

    /// The same chain with its command limited to `±(stroke_um/2)/|dc_gain|` (V):
    /// `stroke_um` the actuator's peak-to-peak travel (µm, > 0), `dc_gain` its static gain
    /// `P(0)` (µm/V, nonzero); the command is the deviation from a mid-stroke bias, so at DC a
    /// command at the limit displaces the actuator by `±S/2` (a quasi-static limit: near a
    /// resonance the displacement per volt exceeds `|P(0)|`).
    ///
    /// Errors: [`MisoError::NonFinite`], [`MisoError::NonPositiveStroke`],
    /// [`MisoError::ZeroDcGain`], [`MisoError::LimitNotRepresentable`].
    ///
    /// ```
    /// use afc_core::{miso::{ActuatorChain, MisoError}, Iir, SosCascade};
    /// let c = Iir::<f64, 1>::from_sections(1.0, &[]).unwrap();
    /// let chain = ActuatorChain::<f64, 1, 0, 0>::new(c, SosCascade::identity());
    /// // 120 µm stroke, 0.047 µm/V: ±60 µm ↔ ±1276.6 V
    /// let limited = chain.with_stroke(120.0, 0.047).unwrap();
    /// assert!((limited.limit().unwrap().limits().1 - 60.0 / 0.047).abs() < 1e-9);
    /// assert_eq!(chain.with_stroke(120.0, 0.0), Err(MisoError::ZeroDcGain { dc_gain: 0.0 }));
    /// ```
    pub fn with_stroke(self, stroke_um: F, dc_gain: F) -> Result<Self, MisoError> {
        for (what, v) in [("stroke_um", stroke_um), ("dc_gain", dc_gain)] {
            if !v.is_finite() {
                return Err(MisoError::NonFinite {
                    what,
                    value: report(v),
                });
            }
        }
        if stroke_um <= F::zero() {
            return Err(MisoError::NonPositiveStroke {
                stroke_um: report(stroke_um),
            });
        }
        if dc_gain == F::zero() {
            return Err(MisoError::ZeroDcGain {
                dc_gain: report(dc_gain),
            });
        }
        let two = F::one() + F::one();
        let limit = stroke_um / two / dc_gain.abs();
        let sat = Saturation::new(-limit, limit).map_err(|_| MisoError::LimitNotRepresentable {
            limit: report(stroke_um) / 2.0 / report(dc_gain).abs(),
        })?;
        Ok(self.with_limit(Some(sat)))
    }

    /// The same chain with the controller's conditional-integration anti-windup on or off
    /// (module docs; on by default; the banks' freeze is always on).
    pub fn with_anti_windup(self, anti_windup: bool) -> Self {
        Self {
            anti_windup,
            ..self
        }
    }

    /// The main controller `C`.
    pub fn controller(&self) -> &SosCascade<F, C> {
        &self.controller
    }

    /// The notch cascade `N` (a product of sections).
    pub fn notch(&self) -> &SosCascade<F, NN> {
        &self.notch
    }

    /// The actuator's own AFC bank (empty if none).
    pub fn bank(&self) -> &AfcBank<F, B> {
        &self.bank
    }

    /// Where the actuator's bank enters the chain.
    pub fn injection(&self) -> Injection {
        self.injection
    }

    /// The command limit (V), `None` if unlimited.
    pub fn limit(&self) -> Option<&Saturation<F>> {
        (!self.limit.is_unlimited()).then_some(&self.limit)
    }

    /// Whether the controller's conditional integration is on.
    pub fn anti_windup(&self) -> bool {
        self.anti_windup
    }

    /// The same chain in another float type and capacities (`None` if a coefficient does not
    /// fit the type or a block does not fit its capacity).
    pub fn cast<G: Sample, const C2: usize, const NN2: usize, const B2: usize>(
        &self,
    ) -> Option<ActuatorChain<G, C2, NN2, B2>> {
        let limit = match self.limit() {
            Some(l) => {
                let (lo, hi) = l.limits();
                let c = |v: F| G::from(v).filter(|g| g.is_finite());
                Saturation::new(c(lo)?, c(hi)?).ok()?
            }
            None => Saturation::unlimited(),
        };
        Some(ActuatorChain {
            controller: self.controller.cast()?,
            notch: self.notch.cast()?,
            bank: self.bank.cast()?,
            injection: self.injection,
            limit,
            anti_windup: self.anti_windup,
        })
    }
}

impl<F: Sample, const C: usize, const NN: usize, const B: usize> crate::FrequencyResponse<F>
    for ActuatorChain<F, C, NN, B>
{
    /// `C(e^{jωT}) · N(e^{jωT})` (the AFC-DISO paper's eqs. (3)/(5)), `omega_t` in
    /// rad/sample; the bank and the limit are ignored (host-side analysis).
    fn freq_response(&self, omega_t: F) -> num_complex::Complex<F> {
        self.controller.freq_response(omega_t) * self.notch.freq_response(omega_t)
    }
}

/// The MISO controller (coefficients): `len ≤ A` [`ActuatorChain`]s and an optional shared
/// AFC bank (`S` channels capacity) with its injection point. Immutable; all run-time values
/// are in [`MisoState`]. A firmware type has exactly its sizes, e.g.
/// `MisoController<f32, 2, 2, 4, 0, 11>` for the AFC-DISO paper's previous scheme (2
/// actuators, 2 controller sections, 4 notches, no own banks, 11 shared channels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MisoController<
    F,
    const A: usize,
    const C: usize,
    const NN: usize,
    const B: usize,
    const S: usize,
> {
    chains: [ActuatorChain<F, C, NN, B>; A],
    len: usize,
    shared: AfcBank<F, S>,
    shared_injection: Injection,
    /// the chains' banks' common walk, if planned (module `walk`)
    walk: Option<WalkPlan<F, B>>,
}

/// Run-time state of a [`MisoController`]: every chain's filter and bank states, the shared
/// bank's state and the clip flags of the last tick (for the anti-windup freeze).
/// `Default`/[`new`](Self::new) is rest with fresh banks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MisoState<
    F,
    const A: usize,
    const C: usize,
    const NN: usize,
    const B: usize,
    const S: usize,
> {
    chains: [ChainState<F, C, NN, B>; A],
    shared: AfcBankState<F, S>,
    /// any chain's `clipped` (the shared bank's freeze, one load per tick)
    any_saturated: bool,
    /// what the banks' walk found of these states (module `walk`), cleared by `chain_mut`
    walk: walk::Verified,
}

/// What one [`MisoController::process`] produces (the first `len` entries are used).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MisoOutput<F, const A: usize> {
    /// Each actuator's command after its limit, plant input units (V).
    pub commands: [F; A],
    /// The AFC signal added to each chain this tick (sum of the shared and own banks'
    /// outputs at their injection points; 0 without AFC).
    pub afc: [F; A],
    /// Each actuator's command was clipped to its limit this tick.
    pub saturated: [bool; A],
    /// `false` if `e(k)` was NaN/±inf (then treated as 0).
    pub error_was_finite: bool,
}

impl<
        F: Sample,
        const A: usize,
        const C: usize,
        const NN: usize,
        const B: usize,
        const S: usize,
    > Default for MisoState<F, A, C, NN, B, S>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        F: Sample,
        const A: usize,
        const C: usize,
        const NN: usize,
        const B: usize,
        const S: usize,
    > MisoState<F, A, C, NN, B, S>
{
    /// Rest: zero filter states, fresh banks (learning on, all channels enabled), no clip.
    ///
    /// ```
    /// let s = afc_core::miso::MisoState::<f32, 2, 2, 4, 0, 11>::new();
    /// assert!(s.saturated(0) == Some(false) && s.shared_bank().is_learning());
    /// ```
    pub fn new() -> Self {
        Self {
            chains: [ChainState::default(); A],
            shared: AfcBankState::new(),
            any_saturated: false,
            walk: walk::Verified::NOT_YET,
        }
    }

    /// Back to rest (banks fresh: learned `p`, `q` cleared, phases 0, enables and learning
    /// switches back to on).
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Chain `i`'s state (`None` if `i ≥ A`).
    pub fn chain(&self, i: usize) -> Option<&ChainState<F, C, NN, B>> {
        self.chains.get(i)
    }

    /// Chain `i`'s state, to reset, freeze or disable its bank's channels.
    pub fn chain_mut(&mut self, i: usize) -> Option<&mut ChainState<F, C, NN, B>> {
        self.walk = walk::Verified::NOT_YET; // a bank's phase, enables or switch may change
        self.chains.get_mut(i)
    }

    /// The shared bank's state.
    pub fn shared_bank(&self) -> &AfcBankState<F, S> {
        &self.shared
    }

    /// The shared bank's state, to reset, freeze or disable channels.
    pub fn shared_bank_mut(&mut self) -> &mut AfcBankState<F, S> {
        &mut self.shared
    }

    /// Whether actuator `i`'s command was clipped in the last tick (`None` if `i ≥ A`).
    pub fn saturated(&self, i: usize) -> Option<bool> {
        self.chains.get(i).map(|c| c.clipped)
    }

    /// `true` if every filter register and learned coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.shared.is_finite() && self.chains.iter().all(ChainState::is_finite)
    }
}

impl<
        F: Sample,
        const A: usize,
        const C: usize,
        const NN: usize,
        const B: usize,
        const S: usize,
    > MisoController<F, A, C, NN, B, S>
{
    /// A controller of `chains` (`1 ≤ len ≤ A`) and a shared bank (`AfcBank::empty()` for
    /// none) entering every chain at `shared_injection`.
    ///
    /// Errors: [`MisoError::ActuatorCount`].
    ///
    /// ```
    /// use afc_core::{afc::AfcBank, miso::*, Iir, SosCascade};
    /// let c = |k: f64| Iir::<f64, 1>::from_sections(k, &[]).unwrap();
    /// let lp = ActuatorChain::new(c(2.0), SosCascade::<f64, 0>::identity());
    /// let up = ActuatorChain::new(c(3.0), SosCascade::identity());
    /// let ctl = MisoController::<f64, 2, 1, 0, 0, 0>::new(&[lp, up], AfcBank::empty(), Injection::ControllerInput).unwrap();
    /// let out = ctl.process(&mut MisoState::new(), 1.0);
    /// assert_eq!(out.commands, [2.0, 3.0]);
    /// ```
    pub fn new(
        chains: &[ActuatorChain<F, C, NN, B>],
        shared: AfcBank<F, S>,
        shared_injection: Injection,
    ) -> Result<Self, MisoError> {
        let Some(first) = chains.first().filter(|_| chains.len() <= A) else {
            return Err(MisoError::ActuatorCount {
                actuators: chains.len(),
                capacity: A,
            });
        };
        let mut all = [*first; A];
        for (slot, c) in all.iter_mut().zip(chains) {
            *slot = *c;
        }
        Ok(Self::assemble(all, chains.len(), shared, shared_injection))
    }

    /// The actuators' chains.
    pub fn chains(&self) -> &[ActuatorChain<F, C, NN, B>] {
        self.chains.get(..self.len).unwrap_or(&[])
    }

    /// The shared bank (empty if none).
    pub fn shared_bank(&self) -> &AfcBank<F, S> {
        &self.shared
    }

    /// Where the shared bank enters the chains.
    pub fn shared_injection(&self) -> Injection {
        self.shared_injection
    }

    /// A fresh state for this controller (same as `MisoState::new()`).
    pub fn new_state(&self) -> MisoState<F, A, C, NN, B, S> {
        MisoState::new()
    }

    /// The same controller in another float type and capacities (`None` if a coefficient
    /// does not fit or a block does not fit its capacity): e.g. a design made in `f64` run in
    /// the firmware's `f32`.
    pub fn cast<
        G: Sample,
        const A2: usize,
        const C2: usize,
        const NN2: usize,
        const B2: usize,
        const S2: usize,
    >(
        &self,
    ) -> Option<MisoController<G, A2, C2, NN2, B2, S2>> {
        let first = self.chains().first()?.cast::<G, C2, NN2, B2>()?;
        let mut chains = [first; A2];
        if self.len > A2 {
            return None;
        }
        for (slot, c) in chains.iter_mut().zip(self.chains()) {
            *slot = c.cast()?;
        }
        Some(MisoController::assemble(
            chains,
            self.len,
            self.shared.cast()?,
            self.shared_injection,
        ))
    }

    /// The controller of its parts, its banks' walk planned.
    fn assemble(
        chains: [ActuatorChain<F, C, NN, B>; A],
        len: usize,
        shared: AfcBank<F, S>,
        shared_injection: Injection,
    ) -> Self {
        let own = chains.each_ref().map(|c| &c.bank);
        let walk = walk::plan(own.get(..len).unwrap_or(&[]), shared.is_empty());
        Self {
            chains,
            len,
            shared,
            shared_injection,
            walk,
        }
    }

    /// One controller tick: error `e(k) = r(k) − y(k)` (µm) in, the limited commands (V) out
    /// (module docs for the block diagram, the anti-windup and the non-finite policy). O(1),
    /// never panics.
    #[inline(always)]
    pub fn process(&self, state: &mut MisoState<F, A, C, NN, B, S>, e: F) -> MisoOutput<F, A> {
        let error_was_finite = e.is_finite();
        let e = finite_or_zero(e);
        let zero = F::zero();
        let mut out = MisoOutput {
            commands: [zero; A],
            afc: [zero; A],
            saturated: [false; A],
            error_was_finite,
        };
        // "No AFC" is −0, the exact identity of `+` (`x + 0` is not: `−0 + 0 = +0`), so a
        // type without banks compiles the additions away.
        let mut own = [F::neg_zero(); A];
        let a_s = if S == 0 || self.shared.is_empty() {
            F::neg_zero()
        } else {
            let learn = state.shared.is_learning() && !state.any_saturated;
            self.shared.process_unchecked(&mut state.shared, e, learn)
        };
        if !(B > 0 && self.walk_banks(state, e, &mut own)) {
            let chains = self.chains.iter().zip(state.chains.iter_mut());
            for ((chain, st), a) in chains.zip(own.iter_mut()).take(self.len) {
                if B > 0 && !chain.bank.is_empty() {
                    let learn = learns_own(st);
                    *a = chain.bank.process_unchecked(&mut st.bank, e, learn);
                }
            }
        }
        let shared = Shared {
            e,
            a: a_s,
            at: split(self.shared_injection, a_s),
        };
        // Every bank output enters a section of its chain, and a section's non-finite input
        // or output always leaves a non-finite register: the registers' sum vouches for all.
        let mut sum = zero;
        let mut any = false;
        let outputs = out
            .commands
            .iter_mut()
            .zip(out.afc.iter_mut())
            .zip(out.saturated.iter_mut());
        let chains = self.chains.iter().zip(state.chains.iter_mut()).zip(outputs);
        for (((chain, st), out), &a_i) in chains.zip(own.iter()).take(self.len) {
            (sum, any) = chain.process_unchecked(st, out, &shared, a_i, sum, any);
        }
        state.any_saturated = any;
        if !sum.is_finite() {
            self.recover(state, &mut out);
        }
        out
    }

    /// An overflow somewhere this tick: every filter state and learned `p`, `q` cleared,
    /// every actuator commands its limit-clamped 0 (module docs).
    #[cold]
    #[inline(never)]
    fn recover(&self, state: &mut MisoState<F, A, C, NN, B, S>, out: &mut MisoOutput<F, A>) {
        state.shared.reset();
        let chains = self
            .chains
            .iter()
            .zip(state.chains.iter_mut())
            .zip(out.commands.iter_mut().zip(out.saturated.iter_mut()))
            .take(self.len);
        for ((chain, st), (command, clipped)) in chains {
            st.clear();
            let (u, hit) = chain.limit.apply_flagged(F::zero());
            *command = u;
            *clipped = hit;
            st.clipped = hit;
        }
        state.any_saturated = state.chains.iter().take(self.len).any(|c| c.clipped);
        out.afc = [F::zero(); A];
    }
}

/// What every chain of one tick shares: the (finite) error and the shared bank's output with
/// its split into (controller-input, before-notch) addends.
struct Shared<F> {
    e: F,
    a: F,
    at: (F, F),
}

/// One chain's outputs of a tick: its command, its AFC signal, its clip flag.
type ChainOut<'a, F> = ((&'a mut F, &'a mut F), &'a mut bool);

impl<F: Sample, const C: usize, const NN: usize, const B: usize> ActuatorChain<F, C, NN, B> {
    /// One tick of this chain inside [`MisoController::process`], its own bank's output `a_i`
    /// given (−0 without a bank), without the non-finite check: writes its outputs, updates its clip flag, returns the running register `sum` and
    /// whether any chain clipped so far.
    #[inline(always)]
    fn process_unchecked(
        &self,
        st: &mut ChainState<F, C, NN, B>,
        ((command, afc), clipped): ChainOut<'_, F>,
        shared: &Shared<F>,
        a_i: F,
        sum: F,
        any: bool,
    ) -> (F, bool) {
        let (s_in, s_bn) = shared.at;
        let (i_in, i_bn) = split(self.injection, a_i);
        let mut controller = SosState::default();
        let x = shared.e + (s_in + i_in);
        let (v, sum) = F::chain_summing(
            &self.controller,
            &st.controller,
            &mut controller,
            &self.notch,
            &mut st.notch,
            x,
            s_bn + i_bn,
            sum,
        );
        let sum = if C + NN == 0 { sum + v } else { sum };
        *afc = shared.a + a_i;
        let hit = !self.limit.contains(v);
        if hit {
            *command = self.clip(st, x, v);
        } else {
            st.controller = controller;
            *command = v;
        }
        *clipped = hit;
        st.clipped = hit;
        (sum, any | hit)
    }

    /// The rare tick whose pre-limit command `v` is outside the limit (or NaN, then the
    /// tick's check recovers anyway): the clamped command; the controller takes its update
    /// from input `x` (recomputed here from the old state, bit for bit the hot path's, so that
    /// path keeps it in registers) unless the anti-windup undoes it.
    #[cold]
    #[inline(never)]
    fn clip(&self, st: &mut ChainState<F, C, NN, B>, x: F, v: F) -> F {
        let u = self.limit.process(&mut (), v);
        let mut new = st.controller;
        self.controller.process_unchecked(&mut new, x);
        if !(self.anti_windup && winds_up(&self.controller, &new, &st.controller, v - u)) {
            st.controller = new;
        }
        u
    }
}

/// `(controller-input addend, before-notch addend)` of a bank output `a` entering at `at`
/// (the other one −0, the identity of `+`).
#[inline(always)]
fn split<F: Sample>(at: Injection, a: F) -> (F, F) {
    match at {
        Injection::ControllerInput => (a, F::neg_zero()),
        Injection::BeforeNotch => (F::neg_zero(), a),
    }
}

/// Conditional integration (module docs): `past = v − u` is how far the command went past
/// the violated limit (`> 0` above the maximum); `true` (keep the `old` controller state) when
/// the zero-input response from the `new` state moved further in that direction.
#[inline(always)]
fn winds_up<F: Sample, const C: usize>(
    controller: &SosCascade<F, C>,
    new: &SosState<F, C>,
    old: &SosState<F, C>,
    past: F,
) -> bool {
    let drift = controller.zero_input_output(new) - controller.zero_input_output(old);
    drift * past > F::zero()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod bit_identity;
