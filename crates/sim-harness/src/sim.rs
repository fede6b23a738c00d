//! THE closed-loop simulation loop of nanoservo: every scenario (every paper) runs its
//! plant and controller through [`simulate`].
//!
//! # One tick `k` (sample time `T_s`)
//! 1. `y(k) = plant.output()` — the plant is strictly proper (ZOH-discretized plants have no
//!    feedthrough), so `y(k)` depends on the state `x(k)` only;
//! 2. `r(k)` from the reference;
//! 3. `controller(r(k), y(k), e(k), u(k))` — the controller (any closure: a run-time block's
//!    `process(&self, &mut state, x)` with its state, plus what the scenario adds to the
//!    measurement) forms its own error (a DISO controller measures `y_lp + y_up`, a MIMO one a
//!    vector) and writes it for the record with the commands;
//! 4. record `t = k T_s`, `r(k)`, `e(k)`, `y(k)`, `u(k)` into preallocated buffers;
//! 5. `plant.update(u(k))`: `x(k+1)` (the command is held over `[kT, (k+1)T)`).
//!
//! There is one computational delay of zero samples between the measurement and the command
//! (as in a DSP that samples, computes and writes within the tick); the ZOH plant model then
//! contributes its own half-sample hold delay.
//!
//! Signals are `f64` and in the scenario's units (for the AFC-DISO paper: µm and V).

use diso_plant::{ModalZohPlant, ModalZohState};

/// A discrete-time plant advanced once per tick.
pub trait Plant {
    /// Number of inputs (actuator commands).
    fn inputs(&self) -> usize;
    /// Number of outputs (recorded displacements; the controller chooses what it measures).
    fn outputs(&self) -> usize;
    /// Writes `y(k)` (from the current state, no feedthrough) into `y` (`len = outputs()`).
    fn output(&self, y: &mut [f64]);
    /// Advances the state to `k + 1` with the command `u(k)` (`len = inputs()`).
    fn update(&mut self, u: &[f64]);
}

impl<P: Plant + ?Sized> Plant for Box<P> {
    fn inputs(&self) -> usize {
        (**self).inputs()
    }
    fn outputs(&self) -> usize {
        (**self).outputs()
    }
    fn output(&self, y: &mut [f64]) {
        (**self).output(y);
    }
    fn update(&mut self, u: &[f64]) {
        (**self).update(u);
    }
}

/// Recorded signals, one contiguous `Vec` per channel (`r[i][k]`, `e[i][k]`, …), allocated
/// once before the loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Sample time, s.
    pub ts: f64,
    /// References `r_i(k)`.
    pub r: Vec<Vec<f64>>,
    /// Errors `e_i(k)` as formed by the controller.
    pub e: Vec<Vec<f64>>,
    /// Plant outputs `y_i(k)`.
    pub y: Vec<Vec<f64>>,
    /// Commands `u_i(k)`.
    pub u: Vec<Vec<f64>>,
}

impl Trace {
    /// Number of recorded ticks.
    pub fn len(&self) -> usize {
        self.r.first().map_or(0, Vec::len)
    }
    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Time of tick `k`, s.
    pub fn t(&self, k: usize) -> f64 {
        k as f64 * self.ts
    }
}

/// Runs `n_ticks` ticks of the loop (see the module docs for the order within a tick).
/// `controller(r, y, e, u)` is one tick of the controller: it reads `r(k)` and the plant
/// outputs `y(k)`, writes the `n_errors` error(s) `e(k)` it acted on (e.g. 1 for a DISO loop)
/// and the commands `u(k)` (`len = plant.inputs()`); the simulator needs no controller trait
/// of its own: a closure calls the run-time block's `process` with its state.
/// `reference(k, r)` writes `r(k)` (`n_refs` values). Returns the trace.
///
/// ```
/// use sim_harness::sim::{simulate, Plant};
/// // y(k+1) = 0.5 y(k) + u(k), u = e = r − y: a first-order loop, DC gain 1/(1 + 1/0.5) = 2/3
/// struct P(f64);
/// impl Plant for P {
///     fn inputs(&self) -> usize { 1 }
///     fn outputs(&self) -> usize { 1 }
///     fn output(&self, y: &mut [f64]) { y[0] = self.0 }
///     fn update(&mut self, u: &[f64]) { self.0 = 0.5 * self.0 + u[0] }
/// }
/// let unit_gain = |r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]| {
///     e[0] = r[0] - y[0];
///     u[0] = e[0];
/// };
/// let tr = simulate(&mut P(0.0), 1, unit_gain, 1, |_, r| r[0] = 1.0, 100, 1e-3);
/// assert_eq!(tr.len(), 100);
/// assert!((tr.y[0][99] - 2.0 / 3.0).abs() < 1e-12);
/// ```
pub fn simulate<P, C, R>(
    plant: &mut P,
    n_errors: usize,
    mut controller: C,
    n_refs: usize,
    mut reference: R,
    n_ticks: usize,
    ts: f64,
) -> Trace
where
    P: Plant + ?Sized,
    C: FnMut(&[f64], &[f64], &mut [f64], &mut [f64]),
    R: FnMut(usize, &mut [f64]),
{
    let (ny, nu, ne) = (plant.outputs(), plant.inputs(), n_errors);
    let buffers = |n: usize| vec![Vec::with_capacity(n_ticks); n];
    let mut tr = Trace {
        ts,
        r: buffers(n_refs),
        e: buffers(ne),
        y: buffers(ny),
        u: buffers(nu),
    };
    let (mut r, mut e, mut y, mut u) = (
        vec![0.0; n_refs],
        vec![0.0; ne],
        vec![0.0; ny],
        vec![0.0; nu],
    );
    for k in 0..n_ticks {
        plant.output(&mut y);
        reference(k, &mut r);
        controller(&r, &y, &mut e, &mut u);
        for (buf, v) in
            tr.r.iter_mut()
                .zip(&r)
                .chain(tr.e.iter_mut().zip(&e))
                .chain(tr.y.iter_mut().zip(&y))
                .chain(tr.u.iter_mut().zip(&u))
        {
            buf.push(*v);
        }
        plant.update(&u);
    }
    tr
}

/// SISO plants side by side: input `i` drives plant `i`, whose output is output `i` (a
/// decoupled multi-actuator stage, e.g. the AFC-DISO paper's two piezos, whose coupling the
/// paper shows to be negligible, Fig. 3).
#[derive(Debug)]
pub struct Diagonal<P>(pub Vec<P>);

impl<P: Plant> Plant for Diagonal<P> {
    fn inputs(&self) -> usize {
        self.0.len()
    }
    fn outputs(&self) -> usize {
        self.0.len()
    }
    fn output(&self, y: &mut [f64]) {
        for (p, yi) in self.0.iter().zip(y.iter_mut()) {
            let mut v = [0.0];
            p.output(&mut v);
            *yi = v[0];
        }
    }
    fn update(&mut self, u: &[f64]) {
        for (p, ui) in self.0.iter_mut().zip(u) {
            p.update(std::slice::from_ref(ui));
        }
    }
}

/// A ZOH-discretized modal sum ([`diso_plant::ModalZohPlant`], exact, 2 states per mode)
/// with its state, as a SISO [`Plant`].
#[derive(Clone, Debug)]
pub struct ModalPlant {
    plant: ModalZohPlant<f64>,
    state: ModalZohState<f64>,
}

impl ModalPlant {
    /// `plant` from zero state.
    pub fn new(plant: ModalZohPlant<f64>) -> Self {
        let state = plant.zero_state();
        Self { plant, state }
    }
}

impl Plant for ModalPlant {
    fn inputs(&self) -> usize {
        1
    }
    fn outputs(&self) -> usize {
        1
    }
    fn output(&self, y: &mut [f64]) {
        if let Some(v) = y.first_mut() {
            *v = self.plant.output(&self.state);
        }
    }
    fn update(&mut self, u: &[f64]) {
        self.plant
            .step(&mut self.state, u.first().copied().unwrap_or(0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use diso_plant::presets::afc_diso;

    /// A unit step through the ZOH lower piezo settles to its DC gain (Table 1: 0.047 µm/V),
    /// and `y(0) = 0` (no feedthrough: the hold delay).
    #[test]
    fn modal_plant_step_response_settles_to_dc_gain() {
        let g = afc_diso::lower_piezo();
        let mut p = ModalPlant::new(ModalZohPlant::new(&g, afc_diso::TS).unwrap());
        let mut y = [1.0];
        p.output(&mut y);
        assert_eq!(y[0], 0.0);
        for _ in 0..20_000 {
            p.update(&[1.0]);
        }
        p.output(&mut y);
        assert!((y[0] - g.dc_gain()).abs() < 1e-9);
    }
}
