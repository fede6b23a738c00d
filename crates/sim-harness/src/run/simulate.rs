//! The simulation of a design: its run-time controller in closed loop with its plants, the
//! scenario's disturbances and sensor noise.

use crate::scenario_file::{self as sf, Scenario};
use crate::sim::{self, ModalPlant, Trace};
use diso_plant::{DiscreteSs, ModalZohPlant, PlantError};

use super::{Design, DiscretePlant, DoesNotFitF32, FloatType, LoopError, SimController, SimState};

/// The run-time controller of a [`Design`] in the simulation loop (the controller of [`sim::simulate`]): the
/// [`SimController`] in float type `F` with its state, the scenario's disturbances and
/// sensor noise added to the measurement, and the clipped-tick counts.
///
/// Per tick, in `f64`: `y = Σ y_i + d + n`, `e = r − y`; then `e` is rounded once to `F` and
/// is **exactly** the controller's input (the recorded `e`), and the commands it returns
/// are exactly the recorded `u` (the plants take them in `f64`). Anti-windup (bank freeze,
/// conditional integration) is the controller's own ([`afc_core::miso`]).
pub struct ControllerLoop<F: afc_core::Sample> {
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

impl<F: afc_core::Sample> ControllerLoop<F> {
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

impl<F: afc_core::Sample> ControllerLoop<F> {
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

/// `n = r.len()` ticks of `ctl` in closed loop with `plant` (a progress bar on a terminal
/// only, [`crate::progress`]); the trace and the clipped-tick counts per actuator.
fn simulate_loop<F: afc_core::Sample>(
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

/// The design's plants stepped in closed loop with its controller (in `float`) on the
/// reference samples `r`, with the scenario's disturbances and noise: the trace and the
/// clipped-tick counts per actuator.
pub(super) fn simulate_design(
    s: &Scenario,
    d: &Design,
    r: &[f64],
    float: FloatType,
) -> Result<(Trace, Vec<usize>), LoopError> {
    let fs = d.fs_hz;
    let plants: Vec<Box<dyn sim::Plant>> = d
        .actuators
        .iter()
        .map(|a| -> Result<Box<dyn sim::Plant>, PlantError> {
            Ok(match &a.plant {
                DiscretePlant::Modal { model, .. } => {
                    Box::new(ModalPlant::new(ModalZohPlant::new(model, 1.0 / fs)?))
                }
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
            let c32: SimController<f32> = d.controller.cast().ok_or(DoesNotFitF32)?;
            simulate_loop(
                ControllerLoop::new(Box::new(c32), s.disturbance.clone(), s.noise, fs),
                &mut plant,
                r,
                fs,
            )
        }
    })
}
