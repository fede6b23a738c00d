//! Shared helpers of the reliability tests (`reliability_*.rs`, `soak_*.rs`): the AFC-DISO
//! controller of the reproduction rebuilt in `f32` from the same design, and that controller as a
//! the controller of [`sim_harness::sim::simulate`] (the plant stays `f64`: it is the physics, the controller
//! is what the firmware runs).

use papers::afc_diso::closed_loop::{Ctl, HARMONICS_HZ};
use papers::afc_diso::FS_HZ;
use sim_harness::metrics::harmonic_amplitude;
use sim_harness::run::{ControllerLoop, SimController};

/// The AFC-DISO controller in `f32`: the same `afc_core::MisoController` with every
/// coefficient rounded once to `f32` (`nanoservo run --float f32`, what the firmware runs).
pub type Ctl32 = SimController<f32>;

/// `ctl` (designed in `f64` by the reproduction) with every coefficient rounded to `f32`.
pub fn to_f32(ctl: &Ctl) -> Box<Ctl32> {
    Box::new(ctl.cast().unwrap())
}

/// A controller of float type `F` as the loop's controller (`nanoservo run`'s loop: `e = r −
/// (y_lp + y_up)` formed in `f64` and rounded to `F`, commands widened to `f64`), with the
/// learned coefficients readable.
pub struct Loop<F: afc_core::Sample> {
    /// the simulation loop of `nanoservo run`
    pub inner: ControllerLoop<F>,
}

impl<F: afc_core::Sample> Loop<F> {
    /// Fresh state.
    pub fn new(ctl: Box<SimController<F>>) -> Self {
        Self {
            inner: ControllerLoop::new(ctl, Vec::new(), None, FS_HZ),
        }
    }
    /// Ticks at which either command was clipped.
    pub fn saturated_ticks(&self) -> usize {
        self.inner.clipped_ticks
    }
    /// `(p, q)` of every channel of every bank (shared, then each actuator's), widened to
    /// `f64`.
    pub fn coefficients(&self) -> Vec<(f64, f64)> {
        let w = |x: F| x.to_f64().unwrap();
        let s = self.inner.state();
        let banks = std::iter::once(s.shared_bank())
            .chain((0..2).filter_map(|i| s.chain(i).map(|c| c.bank())));
        banks
            .flat_map(|b| (0..32).filter_map(|i| b.coefficients(i)))
            .filter(|&(p, q)| p != F::zero() || q != F::zero())
            .map(|(p, q)| (w(p), w(q)))
            .collect()
    }
}

impl<F: afc_core::Sample> Loop<F> {
    /// One tick of the loop, the controller of [`simulate`](sim_harness::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        self.inner.process(r, y, e, u);
    }
}

/// Amplitudes of `e` at 10, 20, …, 210 Hz over `window` (an integer number of reference
/// periods), µm.
pub fn harmonics(window: &[f64]) -> Vec<f64> {
    HARMONICS_HZ
        .iter()
        .map(|&f| harmonic_amplitude(window, f, FS_HZ))
        .collect()
}

/// The adaptive hysteresis loop of the reproduction (`scenarios::hysteresis::adaptive`: the
/// run-time block `hysteresis::AdaptiveCompensator` — regressor filters (18)–(20), the RLS of
/// Appendix A, `θ̂` proposed to the compensator of eqs. (14)/(17) every
/// `DEFAULT_PROPOSE_EVERY` ticks) in float type `F`, as the loop's controller. Records
/// `e(k) = r(k−1) − x(k)` like the reproduction's `AdaptiveController`.
pub struct Adaptive<F: afc_core::Sample> {
    /// the run-time block
    pub ctl: hysteresis::AdaptiveCompensator<F>,
    /// its state
    pub state: hysteresis::AdaptiveState<F>,
    r_prev: F,
}

impl<F: afc_core::Sample + num_traits::FloatConst> Adaptive<F> {
    /// The reproduction's adaptive settings from `scenarios/hysteresis.toml` (generic start
    /// θ̂(0), `P(0)`, `R0`, regressor filters at the file's cut-off, the adaptive loop's
    /// forgetting factor), designed in `f64` (the low-pass's `tan`) and rounded to `F`, as the
    /// firmware gets them.
    pub fn new() -> Self {
        let setup = hyst_setup();
        let id = setup.identification.as_ref().unwrap();
        let lambda = setup.adaptive.as_ref().unwrap().lambda;
        let f = |x: f64| F::from(x).unwrap();
        let ts = setup.ts;
        let [a, b, g] = id.theta0;
        let lp = hysteresis::FirstOrderLowpass::new(id.regressor_cutoff_hz, ts).unwrap();
        let lp = hysteresis::FirstOrderLowpass::from_coefficients(f(lp.g()), f(lp.a1())).unwrap();
        let identifier = hysteresis::Identifier::new(
            hysteresis::FilteredRegressor::from_lowpass(lp, f(ts)).unwrap(),
            hysteresis::Rls::new(
                id.theta0.map(f),
                id.p0.map(f),
                hysteresis::RlsConfig {
                    lambda: f(lambda),
                    r0: f(id.r0),
                    dt: f(ts),
                },
            )
            .unwrap(),
        );
        let comp = afc_core::HysteresisCompensator::new(
            afc_core::ChCoefficients::from_ch(f(a), f(b), f(g)).unwrap(),
        );
        let ctl = hysteresis::AdaptiveCompensator::new(
            comp,
            identifier,
            hysteresis::DEFAULT_PROPOSE_EVERY,
        )
        .unwrap();
        Self {
            state: ctl.initial_state(F::zero()),
            ctl,
            r_prev: F::zero(),
        }
    }
    /// `θ̂ = (α̂, β̂, γ̂)` widened to `f64`.
    pub fn theta(&self) -> [f64; 3] {
        self.state.theta().map(|v| v.to_f64().unwrap())
    }
}

/// The hysteresis reproduction's setup, `scenarios/hysteresis.toml` (sample time, references,
/// identification and adaptive settings).
pub fn hyst_setup() -> sim_harness::scenario_file::hysteresis::Setup {
    papers::hysteresis::paper_setup().unwrap()
}

impl<F: afc_core::Sample + num_traits::FloatConst> Adaptive<F> {
    /// One tick of the loop, the controller of [`simulate`](sim_harness::sim::simulate) (1 error
    /// signal): reads `r(k)`, `y(k)`, writes `e(k)` and the commands `u(k)`.
    pub fn process(&mut self, r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]) {
        let (r64, x64) = (r[0], y[0]);
        let (r, x) = (F::from(r64).unwrap(), F::from(x64).unwrap());
        let cmd = self.ctl.process(&mut self.state, (r, x));
        e[0] = self.r_prev.to_f64().unwrap() - x64;
        u[0] = cmd.to_f64().unwrap();
        self.r_prev = r;
    }
}
