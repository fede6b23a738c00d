//! The AFC-DISO closed loop in `f32`, `no_std`, shared by the firmware (`src/main.rs`, the
//! control-only image `src/bin/control.rs`), its build script (which runs it on the host to
//! produce the expected numbers) and the host test
//! `crates/nanoservo-cli/tests/it/firmware_reference.rs` (which ties it to `nanoservo run`).
//!
//! The loop is the one of `sim_harness::sim::simulate` (one tick: `y(k)` from the plant state,
//! `e(k) = r(k) − (y_lp + y_up)`, controller tick, plant update with `u(k)`), with the plants of
//! `scenarios/afc_diso.toml` (exact ZOH of Tables 1–2 at 2 kHz, mode by mode, coefficients
//! rounded to `f32`) and the controller `nanoservo run` simulates for that file with the
//! previous scheme: [`afc_core::MisoController`] — the same type, here with the firmware's
//! exact sizes ([`Ctl`]) — built with the cheap constructors from the tick constants
//! [`LoopCoefficients`] that `host/coefficients.rs` takes from sim-harness's design (C_mlp
//! eq. (4) and C_mup eq. (6) as sections after the exact `(1 − z^-1)` cancellation, the
//! matched-z notch cascades of Tables 3a/4a, the stroke limits, Table 5's shared bank). No
//! root finding, no trigonometry runs here. The reference is the 10 Hz ±5 µm square wave
//! (`r = +5` for `k mod 200 < 100`).
//!
//! The plant stepper [`ZohPlant`] is a fixed-size copy of `diso_plant::ModalZohPlant::step`
//! (which stores its blocks in a `Vec`); the sim-harness test checks both are bit-identical.

use afc_core::miso::{ActuatorChain, Injection, MisoController, MisoState};
use afc_core::{AfcBank, AfcChannel, Biquad, SosCascade};
// `f32::sqrt` is inherent on the host (std); on the MCU it comes from `num_traits::Float`
// (libm's `f32` `sqrtf`, used 21 times at the end of a run).
#[cfg(target_os = "none")]
use num_traits::Float;

/// Sampling rate of the loop, Hz: the rate of the plants' ZOH discretization and of the
/// controller's design (a size of this fixed-size build; `host/coefficients.rs` checks it
/// against `scenarios/afc_diso.toml`). The control-only image ticks at this rate.
#[allow(dead_code)] // read by the control-only image and host/coefficients.rs, not src/main.rs
pub const SAMPLE_RATE_HZ: u32 = 2000;
/// Samples per period of the 10 Hz reference at 2 kHz (a size of this fixed-size build;
/// `host/coefficients.rs` checks it against `scenarios/afc_diso.toml`).
pub const PERIOD: u32 = 200;
/// Harmonics evaluated: `10·h` Hz, `h = 1 … 21` (10–210 Hz).
pub const N_HARMONICS: usize = 21;
/// Ticks of the DFT window at the end of a run: 1 s = 10 reference periods, so every harmonic
/// has an integer number of periods in it (no leakage, no window).
pub const WINDOW: u32 = 2000;
/// Modes of the lower piezo (Table 1).
pub const LOWER_MODES: usize = 4;
/// Modes of the upper piezo (Table 2).
pub const UPPER_MODES: usize = 5;
/// Sections of each main controller after its realization (C_mlp: lag and exact integrator;
/// C_mup: a real pole and a pole pair).
pub const CONTROLLER_SECTIONS: usize = 2;
/// Notch sections per actuator (Tables 3a/4a).
pub const NOTCHES: usize = 4;
/// Channels of Table 5 (previous scheme, shared bank).
pub const SHARED_CHANNELS: usize = 11;
/// Channels of Table 6's lower bank (proposed scheme).
pub const LOWER_CHANNELS: usize = 6;
/// Channels of Table 6's upper bank.
pub const UPPER_CHANNELS: usize = 5;

/// A controller of the loop's sizes with `B` channels per own bank and `S` shared ones.
pub type Controller<const B: usize, const S: usize> =
    MisoController<f32, 2, CONTROLLER_SECTIONS, NOTCHES, B, S>;
/// Its state.
pub type ControllerState<const B: usize, const S: usize> =
    MisoState<f32, 2, CONTROLLER_SECTIONS, NOTCHES, B, S>;
/// The controller of the loop: two actuators, previous scheme (11 shared channels).
pub type Ctl = MisoController<f32, 2, CONTROLLER_SECTIONS, NOTCHES, 0, SHARED_CHANNELS>;
/// Its state.
pub type CtlState = MisoState<f32, 2, CONTROLLER_SECTIONS, NOTCHES, 0, SHARED_CHANNELS>;
/// The proposed scheme's controller (Table 6 banks before the notches).
pub type ProposedCtl = MisoController<f32, 2, CONTROLLER_SECTIONS, NOTCHES, LOWER_CHANNELS, 0>;
/// Its state.
pub type ProposedState = MisoState<f32, 2, CONTROLLER_SECTIONS, NOTCHES, LOWER_CHANNELS, 0>;

/// One mode's ZOH block `x⁺ = a x + b u`, `y = c·x` (as `diso_plant::ModalZohBlock`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZohBlock {
    /// `A_d`, row-major
    pub a: [[f32; 2]; 2],
    /// `B_d`
    pub b: [f32; 2],
    /// `C`, µm per state unit
    pub c: [f32; 2],
}

/// A ZOH-discretized modal sum with `M` modes, input V, output µm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZohPlant<const M: usize> {
    /// one block per mode
    pub blocks: [ZohBlock; M],
}

impl<const M: usize> ZohPlant<M> {
    /// `y(k) = Σ C_i x_i(k)`, µm (no feedthrough).
    #[inline]
    pub fn output(&self, x: &[[f32; 2]; M]) -> f32 {
        self.blocks
            .iter()
            .zip(x)
            .fold(0.0, |y, (b, x)| y + b.c[0] * x[0] + b.c[1] * x[1])
    }

    /// `x(k+1) = A x(k) + B u(k)`, `u` in V.
    #[inline]
    pub fn update(&self, x: &mut [[f32; 2]; M], u: f32) {
        for (b, x) in self.blocks.iter().zip(x.iter_mut()) {
            let [x0, x1] = *x;
            *x = [
                b.a[0][0] * x0 + b.a[0][1] * x1 + b.b[0] * u,
                b.a[1][0] * x0 + b.a[1][1] * x1 + b.b[1] * u,
            ];
        }
    }
}

/// One second-order section `[b0, b1, b2, a1, a2]` of
/// `(b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)` (papers convention).
pub type Section = [f32; 5];

/// One actuator chain's tick constants (`f32`, computed on the host).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainCoefficients {
    /// main controller sections, in processing order (its gain folded into the first)
    pub controller: [Section; CONTROLLER_SECTIONS],
    /// notch cascade sections (matched-z, DC gain 1), in processing order; cascade gain 1
    pub notch: [Section; NOTCHES],
    /// command limit `[min, max]`, V (`±(stroke/2)/|P(0)|`)
    pub limit: [f32; 2],
}

/// An AFC bank's tick constants: the period and, per channel, the harmonic and the learning
/// constants `λ cos θ`, `λ sin θ` (Table 5's θ and λ, multiplied out on the host in `f64`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankCoefficients<const N: usize> {
    /// period `M`, samples
    pub period: u32,
    /// harmonic `h` of each channel, ascending
    pub harmonics: [u32; N],
    /// `λ cos θ` of each channel
    pub lambda_cos_theta: [f32; N],
    /// `λ sin θ` of each channel
    pub lambda_sin_theta: [f32; N],
}

/// Everything the loop needs, computed on the host (`host/coefficients.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopCoefficients {
    /// lower (coarse) chain
    pub lower: ChainCoefficients,
    /// upper (fine) chain
    pub upper: ChainCoefficients,
    /// Table 5
    pub shared: BankCoefficients<SHARED_CHANNELS>,
    /// lower piezo, ZOH at 2 kHz
    pub plant_lp: ZohPlant<LOWER_MODES>,
    /// upper piezo, ZOH at 2 kHz
    pub plant_up: ZohPlant<UPPER_MODES>,
    /// square-wave reference amplitude, µm
    pub r_amplitude_um: f32,
    /// DFT kernel `(cos, sin)(2π n / PERIOD)`, `n = 0 … PERIOD−1` (computed in `f64`, rounded)
    pub twiddle: [(f32, f32); PERIOD as usize],
}

/// Why the controller could not be built (the afc-core error, as text).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildError(pub &'static str);

fn section(c: &Section) -> Result<Biquad<f32>, BuildError> {
    let [b0, b1, b2, a1, a2] = *c;
    Biquad::new([b0, b1, b2], [1.0, a1, a2]).map_err(|_| BuildError("section"))
}

fn sections<const N: usize>(s: &[Section; N]) -> Result<[Biquad<f32>; N], BuildError> {
    let mut out = [Biquad::identity(); N];
    for (o, c) in out.iter_mut().zip(s) {
        *o = section(c)?;
    }
    Ok(out)
}

/// The chain `C_m → N → limit` in `f32` (with a bank of capacity `B`, none yet).
pub fn chain<const B: usize>(
    c: &ChainCoefficients,
) -> Result<ActuatorChain<f32, CONTROLLER_SECTIONS, NOTCHES, B>, BuildError> {
    let cm = SosCascade::new(1.0, sections(&c.controller)?).map_err(|_| BuildError("C_m"))?;
    let n = SosCascade::new(1.0, sections(&c.notch)?).map_err(|_| BuildError("notch cascade"))?;
    let [lo, hi] = c.limit;
    let limit = afc_core::Saturation::new(lo, hi).map_err(|_| BuildError("limit"))?;
    Ok(ActuatorChain::new(cm, n).with_limit(Some(limit)))
}

/// The AFC bank in `f32`.
pub fn bank<const N: usize>(b: &BankCoefficients<N>) -> Result<AfcBank<f32, N>, BuildError> {
    let err = |_| BuildError("AFC channel");
    let mut channels = [AfcChannel::from_period(1, 3, 1.0, 0.0).map_err(err)?; N];
    for (ch, ((&h, &lc), &ls)) in channels.iter_mut().zip(
        b.harmonics
            .iter()
            .zip(&b.lambda_cos_theta)
            .zip(&b.lambda_sin_theta),
    ) {
        *ch = AfcChannel::from_period(h, b.period, lc, ls).map_err(err)?;
    }
    AfcBank::new(&channels).map_err(|_| BuildError("AFC bank"))
}

/// The previous-scheme controller in `f32`: the shared bank at the controller inputs.
pub fn controller(c: &LoopCoefficients) -> Result<Ctl, BuildError> {
    MisoController::new(
        &[chain(&c.lower)?, chain(&c.upper)?],
        bank(&c.shared)?,
        Injection::ControllerInput,
    )
    .map_err(|_| BuildError("controller"))
}

/// The proposed-scheme controller in `f32`: each actuator's bank before its notches.
pub fn proposed_controller(
    c: &LoopCoefficients,
    lower: &BankCoefficients<LOWER_CHANNELS>,
    upper: &BankCoefficients<UPPER_CHANNELS>,
) -> Result<ProposedCtl, BuildError> {
    let upper_bank = bank(upper)?.cast().ok_or(BuildError("upper bank"))?;
    MisoController::new(
        &[
            chain(&c.lower)?.with_bank(bank(lower)?, Injection::BeforeNotch),
            chain(&c.upper)?.with_bank(upper_bank, Injection::BeforeNotch),
        ],
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .map_err(|_| BuildError("controller"))
}

/// What a run produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopResult {
    /// single-sided amplitude `2|X(10h Hz)|/W` of `e` over the last [`WINDOW`] ticks, µm,
    /// `h = 1 … 21`
    pub harmonics_um: [f32; N_HARMONICS],
    /// `max |e|` over the last window, µm
    pub max_abs_error_um: f32,
    /// ticks at which either command was clipped
    pub saturated_ticks: u32,
}

/// The square-wave reference of amplitude `amplitude_um` (µm) at tick `k`, starting at `+`.
#[inline]
pub fn square_wave(k: u32, amplitude_um: f32) -> f32 {
    if k % PERIOD < PERIOD / 2 {
        amplitude_um
    } else {
        -amplitude_um
    }
}

/// Both piezos' modal states (V in, µm out), at rest when zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// lower piezo, one `[x0, x1]` per mode of Table 1
    pub lower: [[f32; 2]; LOWER_MODES],
    /// upper piezo, one `[x0, x1]` per mode of Table 2
    pub upper: [[f32; 2]; UPPER_MODES],
}

/// What one tick of the loop produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopTick {
    /// `e(k) = r(k) − (y_lp(k) + y_up(k))`, µm: exactly the controller's input
    pub error_um: f32,
    /// `[u_lp(k), u_up(k)]`, V: the controller's commands after their limits
    pub commands: [f32; 2],
    /// either command was clipped to its limit
    pub saturated: bool,
}

/// One sampling period of the loop with the reference `r_um = r(k)` (µm), in the order of
/// `sim_harness::sim::simulate`: `y(k)` from the plant states, `e(k) = r(k) − y(k)`, the
/// controller's tick, both plants updated with `u(k)`. [`run`] and the control-only image
/// (`src/bin/control.rs`, from its SysTick handler) both call it. (The controller's state is
/// an argument of its own rather than a field beside the plants': inside one struct with
/// them it cost the loop ~35 more instructions per tick on the M4F.)
#[inline]
pub fn tick<const B: usize, const S: usize>(
    c: &LoopCoefficients,
    ctl: &Controller<B, S>,
    ctl_state: &mut ControllerState<B, S>,
    plants: &mut PlantState,
    r_um: f32,
) -> LoopTick {
    let y = c.plant_lp.output(&plants.lower) + c.plant_up.output(&plants.upper);
    let e = r_um - y;
    let out = ctl.process(ctl_state, e);
    let [u_lp, u_up] = out.commands;
    c.plant_lp.update(&mut plants.lower, u_lp);
    c.plant_up.update(&mut plants.upper, u_up);
    LoopTick {
        error_um: e,
        commands: out.commands,
        saturated: out.saturated.iter().any(|&s| s),
    }
}

/// Runs `n_ticks ≥ WINDOW` ticks of the closed loop from rest and evaluates the error harmonics
/// over the last [`WINDOW`] ticks. The DFT kernel `e^{−j2π h n/200}` is the host's table,
/// indexed by `(h·k) mod 200`: exact phases, no drift, no trigonometry here.
pub fn run<const B: usize, const S: usize>(
    c: &LoopCoefficients,
    ctl: &Controller<B, S>,
    n_ticks: u32,
) -> LoopResult {
    let mut ctl_state = ctl.new_state();
    let mut plants = PlantState::default();
    let mut acc = [(0.0_f32, 0.0_f32); N_HARMONICS];
    let (mut max_e, mut saturated) = (0.0_f32, 0_u32);
    let start = n_ticks.saturating_sub(WINDOW);
    for k in 0..n_ticks {
        let t = tick(
            c,
            ctl,
            &mut ctl_state,
            &mut plants,
            square_wave(k, c.r_amplitude_um),
        );
        let e = t.error_um;
        if t.saturated {
            saturated += 1;
        }
        if k >= start {
            max_e = max_e.max(e.abs());
            let n = k % PERIOD;
            for (h, a) in acc.iter_mut().enumerate() {
                let idx = ((h as u32 + 1) * n % PERIOD) as usize;
                let (co, s) = c.twiddle.get(idx).copied().unwrap_or((0.0, 0.0));
                a.0 += e * co;
                a.1 -= e * s;
            }
        }
    }
    let w = n_ticks.min(WINDOW) as f32;
    LoopResult {
        harmonics_um: core::array::from_fn(|h| {
            let (re, im) = acc.get(h).copied().unwrap_or((0.0, 0.0));
            2.0 * (re * re + im * im).sqrt() / w
        }),
        max_abs_error_um: max_e,
        saturated_ticks: saturated,
    }
}
