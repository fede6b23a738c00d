//! The paper's on-line scheme (Section III.B with Appendix A): the identifier (filtered
//! regressors of eqs. (18)–(20) feeding the RLS of (A1)–(A8)) and the compensator of eqs.
//! (14)/(17) fed with its estimate. Run-time code: `no_std`, generic float, O(1) per tick.
//!
//! # How often the compensator takes the estimate (decision; the paper does not say)
//! The paper runs the identification "while using the compensation scheme" (Section IV.B) and
//! writes the scheme in continuous time, where the compensator uses `θ̂(t)`; it says nothing
//! about when a sampled implementation hands `θ̂` over. Two facts make a slower hand-over
//! admissible:
//! - the identifier never reads the compensator's parameters: it identifies the plant from the
//!   applied `u` and the measured `x`, so it runs every tick exactly as before;
//! - `θ̂` moves on the time scale of the RLS (`1/λ = 5 s` for the adaptive loop's λ = 0.2/s;
//!   the reproduction recovers from a plant switch in 18 s), so holding it for `k` ticks
//!   delays the compensator's parameters by `kT`, a relative change of `kT · |θ̂̇/θ̂|`.
//!
//! So [`AdaptiveCompensator`] proposes `θ̂` every `k`-th tick (`k` = `propose_every`,
//! validated `≥ 1`; `k = 1` is every tick). The default [`DEFAULT_PROPOSE_EVERY`] = 50 is 1 ms
//! at the paper's 50 kHz: `kT` is 1/5000 of `1/λ`, the parameters a tick uses are at most 1 ms
//! old (measured effect: see the crate tests), and `propose` (the constraint checks and three
//! divisions) costs `1/50` of itself per tick on average. The worst single tick is the one in
//! which `propose` runs.

use crate::filters::{FilteredRegressor, FilteredRegressorState};
use crate::rls::{Rls, RlsState};
use afc_core::hysteresis_compensator::{HysteresisCompensator, HysteresisCompensatorState};
use core::fmt;

/// Ticks between two proposals of `θ̂` to the compensator unless set otherwise: 50, i.e. 1 ms
/// at the paper's 50 kHz (see the module docs).
pub const DEFAULT_PROPOSE_EVERY: u32 = 50;

/// Why an [`AdaptiveCompensator`] could not be constructed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AdaptiveError {
    /// `propose_every ≥ 1` is violated.
    ProposeEveryZero,
}

impl fmt::Display for AdaptiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ProposeEveryZero => write!(
                f,
                "propose_every = 0 violates propose_every >= 1 (ticks between proposals)"
            ),
        }
    }
}

/// The message is the `Display` text; there is no inner error to chain (`source()` is `None`).
impl core::error::Error for AdaptiveError {}

/// The online identification of `θ = (α, β, γ)` (Appendix A): the filtered regressors of eqs.
/// (18)–(20) feeding the 3-parameter RLS. Its state is an [`IdentifierState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identifier<F> {
    regressor: FilteredRegressor<F>,
    rls: Rls<F, 3>,
}

/// What an [`Identifier`] tick updates: the regressor filters and the estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifierState<F> {
    regressor: FilteredRegressorState<F>,
    rls: RlsState<F, 3>,
}

impl<F: afc_core::Sample> IdentifierState<F> {
    /// `θ̂ = (α̂, β̂, γ̂)` in 1/V, µm/V, µm/V².
    pub fn theta(&self) -> [F; 3] {
        self.rls.theta()
    }
    /// The regressor filters' state.
    pub fn regressor(&self) -> &FilteredRegressorState<F> {
        &self.regressor
    }
    /// The estimator's state (`θ̂`, `P`).
    pub fn rls(&self) -> &RlsState<F, 3> {
        &self.rls
    }
}

impl<F: afc_core::Sample> Identifier<F> {
    /// `regressor` and `rls` at the same sample time (the caller's contract: the regressor's
    /// `ts` is the RLS's `dt`).
    pub fn new(regressor: FilteredRegressor<F>, rls: Rls<F, 3>) -> Self {
        Self { regressor, rls }
    }
    /// The filters at rest, the RLS at `θ̂(0)`, `P(0)`: the state to start (or restart) from.
    pub fn initial_state(&self) -> IdentifierState<F> {
        IdentifierState {
            regressor: FilteredRegressorState::default(),
            rls: self.rls.initial_state(),
        }
    }
    /// One tick with the input `u` (V) applied over the last step and the displacement `x`
    /// (µm) measured at its end; returns the normalized estimation error `ε` of (A3).
    #[inline]
    pub fn process(&self, state: &mut IdentifierState<F>, (u, x): (F, F)) -> F {
        let f = self.regressor.process(&mut state.regressor, (u, x));
        self.rls.process(&mut state.rls, (f.phi, f.z))
    }
    /// The regressor filters.
    pub fn regressor(&self) -> &FilteredRegressor<F> {
        &self.regressor
    }
    /// The estimator.
    pub fn rls(&self) -> &Rls<F, 3> {
        &self.rls
    }
}

/// The paper's on-line tick: identification every tick, `θ̂` proposed to the compensator every
/// `propose_every`-th tick, then the compensator's command. Input: reference `r` (µm) and the
/// measured displacement `x` (µm, the response to the previous command); output: the command
/// `u_h` (V). Holds the settings (the identifier's coefficients, the compensator to start
/// from, the proposal period); what a tick updates, the adapted compensator included (its
/// coefficients are learned, like an AFC channel's `p`, `q`), is an [`AdaptiveState`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveCompensator<F> {
    compensator: HysteresisCompensator<F>,
    identifier: Identifier<F>,
    propose_every: u32,
}

/// What an [`AdaptiveCompensator`] tick updates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveState<F> {
    /// the compensator in use: its coefficients are the last accepted proposal
    compensator: HysteresisCompensator<F>,
    compensator_state: HysteresisCompensatorState<F>,
    identifier: IdentifierState<F>,
    /// ticks left until the next proposal (1 = this tick)
    countdown: u32,
    u_prev: F,
}

impl<F: afc_core::Sample> AdaptiveState<F> {
    /// The compensator in use (coefficients, status of the last proposal).
    pub fn compensator(&self) -> &HysteresisCompensator<F> {
        &self.compensator
    }
    /// The compensator's state (`ŵ_h`).
    pub fn compensator_state(&self) -> &HysteresisCompensatorState<F> {
        &self.compensator_state
    }
    /// The identifier's state.
    pub fn identifier(&self) -> &IdentifierState<F> {
        &self.identifier
    }
    /// The current estimate `θ̂ = (α̂, β̂, γ̂)` (the compensator may still use an older one).
    pub fn theta(&self) -> [F; 3] {
        self.identifier.theta()
    }
}

impl<F: afc_core::Sample> AdaptiveCompensator<F> {
    /// The compensator (its set is used until the first proposal), the identifier and the
    /// proposal period `propose_every` (ticks, `≥ 1`; [`DEFAULT_PROPOSE_EVERY`]). The first
    /// proposal is at tick `propose_every`.
    ///
    /// ```
    /// use afc_core::hysteresis_compensator::{ChCoefficients, HysteresisCompensator};
    /// use hysteresis::{
    ///     AdaptiveCompensator, FilteredRegressor, Identifier, Rls, RlsConfig,
    ///     DEFAULT_PROPOSE_EVERY,
    /// };
    /// let theta0 = [1e-2_f32, 1e-1, 1.5e-3];
    /// let comp = HysteresisCompensator::new(
    ///     ChCoefficients::from_ch(theta0[0], theta0[1], theta0[2]).unwrap(),
    /// );
    /// let cfg = RlsConfig { lambda: 0.2, r0: 1.7e-3, dt: 2e-5 };
    /// let id = Identifier::new(
    ///     FilteredRegressor::new(2500.0, 2e-5).unwrap(),
    ///     Rls::new(theta0, [1e-4; 3], cfg).unwrap(),
    /// );
    /// let ad = AdaptiveCompensator::new(comp, id, DEFAULT_PROPOSE_EVERY).unwrap();
    /// let mut state = ad.initial_state(0.0);
    /// assert_eq!(ad.process(&mut state, (0.0, 0.0)), 0.0);
    /// assert!(AdaptiveCompensator::new(comp, id, 0).is_err());
    /// ```
    pub fn new(
        compensator: HysteresisCompensator<F>,
        identifier: Identifier<F>,
        propose_every: u32,
    ) -> Result<Self, AdaptiveError> {
        if propose_every == 0 {
            return Err(AdaptiveError::ProposeEveryZero);
        }
        Ok(Self {
            compensator,
            identifier,
            propose_every,
        })
    }

    /// The state to start (or restart) from: the compensator given at construction at rest
    /// with previous reference `r0` (µm), the identifier's initial state, previous command 0,
    /// the first proposal `propose_every` ticks ahead.
    pub fn initial_state(&self, r0: F) -> AdaptiveState<F> {
        AdaptiveState {
            compensator: self.compensator,
            compensator_state: HysteresisCompensatorState::new(r0),
            identifier: self.identifier.initial_state(),
            countdown: self.propose_every,
            u_prev: F::zero(),
        }
    }

    /// One tick: the identifier on `(u(k−1), x)`, every `propose_every`-th tick
    /// `compensator.propose(θ̂)`, then `u = compensator.process(r)`. Non-finite `r` or `x`
    /// follow the blocks' policies (no motion; held measurement), so `u` is always finite.
    #[inline]
    pub fn process(&self, state: &mut AdaptiveState<F>, (r, x): (F, F)) -> F {
        self.identifier
            .process(&mut state.identifier, (state.u_prev, x));
        if state.countdown <= 1 {
            state.countdown = self.propose_every;
            let [a, b, g] = state.identifier.theta();
            state
                .compensator
                .propose(&mut state.compensator_state, a, b, g);
        } else {
            state.countdown -= 1;
        }
        let u = state.compensator.process(&mut state.compensator_state, r);
        state.u_prev = u;
        u
    }

    /// The compensator given at construction (what [`initial_state`](Self::initial_state)
    /// starts from).
    pub fn initial_compensator(&self) -> &HysteresisCompensator<F> {
        &self.compensator
    }
    /// The identifier.
    pub fn identifier(&self) -> &Identifier<F> {
        &self.identifier
    }
    /// Ticks between proposals.
    pub fn propose_every(&self) -> u32 {
        self.propose_every
    }
}

/// One shape for every tick ([`afc_core::process`]): the hysteresis blocks implement
/// [`dsp_process::SplitProcess`] with their inherent `process`.
mod split {
    use super::*;
    use crate::filters::Filtered;
    use crate::rls::GainEstimator;
    use afc_core::dsp_process::SplitProcess;

    impl<F: afc_core::Sample> SplitProcess<(F, F), F, AdaptiveState<F>> for AdaptiveCompensator<F> {
        #[inline(always)]
        fn process(&self, state: &mut AdaptiveState<F>, rx: (F, F)) -> F {
            AdaptiveCompensator::process(self, state, rx)
        }
    }

    impl<F: afc_core::Sample> SplitProcess<(F, F), F, IdentifierState<F>> for Identifier<F> {
        #[inline(always)]
        fn process(&self, state: &mut IdentifierState<F>, ux: (F, F)) -> F {
            Identifier::process(self, state, ux)
        }
    }

    impl<F: afc_core::Sample> SplitProcess<(F, F), Filtered<F>, FilteredRegressorState<F>>
        for FilteredRegressor<F>
    {
        #[inline(always)]
        fn process(&self, state: &mut FilteredRegressorState<F>, ux: (F, F)) -> Filtered<F> {
            FilteredRegressor::process(self, state, ux)
        }
    }

    impl<F: afc_core::Sample, const N: usize> SplitProcess<([F; N], F), F, RlsState<F, N>>
        for Rls<F, N>
    {
        #[inline(always)]
        fn process(&self, state: &mut RlsState<F, N>, phi_z: ([F; N], F)) -> F {
            Rls::process(self, state, phi_z)
        }
    }

    impl<F: afc_core::Sample> SplitProcess<(F, F), F, RlsState<F, 1>> for GainEstimator<F> {
        #[inline(always)]
        fn process(&self, state: &mut RlsState<F, 1>, ux: (F, F)) -> F {
            GainEstimator::process(self, state, ux)
        }
    }
}
