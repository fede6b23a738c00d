//! The AFC-DISO closed loop in `f32`, `no_std`, shared by the firmware (`src/main.rs`), its
//! build script (which runs it on the host to produce the expected numbers) and the host test
//! `crates/sim-harness/tests/firmware_reference.rs` (which checks it against sim-harness's `f64`
//! simulation of the same loop).
//!
//! The loop is the one of `sim_harness::sim::simulate` (one tick: `y(k)` from the plant state,
//! `e(k) = r(k) − (y_lp + y_up)`, controller tick, plant update with `u(k)`), with the plants of
//! `sim_harness::scenarios::afc_diso::closed_loop::plant(0.0)` (exact ZOH of Tables 1–2 at
//! 2 kHz, mode by mode, coefficients rounded to `f32`) and the controller of
//! `closed_loop::controller(Scheme::Previous)` (C_mlp eq. (4), C_mup eq. (6) with `−0.33 z^-3`,
//! the matched-z notch cascades of Tables 3a/4a, the stroke limits, Table 5's shared bank with
//! `λ = 2.5e-3`), built in `f32` from [`LoopCoefficients`] (generated on the host from
//! `diso_plant::presets::afc_diso` by `host/coefficients.rs`). The reference is the 10 Hz
//! ±5 µm square wave (`r = +5` for `k mod 200 < 100`).
//!
//! The plant stepper [`ZohPlant`] is a fixed-size copy of `diso_plant::ModalZohPlant::step`
//! (which stores its blocks in a `Vec` and cannot run on the MCU); the sim-harness test checks
//! that both give the same loop.

use afc_core::afc::{AfcBank, AfcChannel};
use afc_core::diso::{ActuatorChain, DisoController, DisoState};
use afc_core::{Biquad, Iir, SosCascade};
// `f64::sin_cos` is inherent on the host (std); on the MCU it comes from `num_traits::Float` (libm).
#[cfg(target_os = "none")]
use num_traits::Float;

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
/// Channels of Table 5 (previous scheme, shared bank).
pub const SHARED_CHANNELS: usize = 11;

/// The controller of the loop: previous scheme, 11 shared channels.
pub type Ctl = DisoController<f32, SHARED_CHANNELS, 0, 0>;
/// Its state.
pub type CtlState = DisoState<f32, SHARED_CHANNELS, 0, 0>;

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

/// One actuator chain's coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainCoefficients {
    /// `C_m` numerator, ascending powers of `z^-1` (as printed, `f64`: [`Iir::new`] designs in `f64`)
    pub c_num: [f64; 4],
    /// `C_m` denominator
    pub c_den: [f64; 4],
    /// notch sections `[b0, b1, b2, 1, a1, a2]` (matched-z, computed in `f64`, rounded to `f32`)
    pub notch: [[f32; 6]; 4],
    /// stroke, µm
    pub stroke_um: f32,
    /// DC gain of the actuator model, µm/V
    pub dc_gain: f32,
}

/// The AFC bank's coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankCoefficients<const N: usize> {
    /// harmonic numbers `h` (`ωT = 2π h / 200`)
    pub harmonics: [u32; N],
    /// phases `θ`, rad (Table 5's degrees converted in `f64`, rounded to `f32`)
    pub theta_rad: [f32; N],
    /// step size `λ`
    pub lambda: f32,
}

/// Everything the loop needs, generated on the host (`host/coefficients.rs`).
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
}

/// Why the controller could not be built (the afc-core error, as text).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildError(pub &'static str);

fn section(c: &[f32; 6]) -> Result<Biquad<f32>, BuildError> {
    Biquad::new([c[0], c[1], c[2]], [c[3], c[4], c[5]]).map_err(|_| BuildError("notch section"))
}

/// The chain `C_m → N → limit` in `f32`.
pub fn chain(c: &ChainCoefficients) -> Result<ActuatorChain<f32>, BuildError> {
    let cm = Iir::<f32, 4>::new(&c.c_num, &c.c_den).map_err(|_| BuildError("C_m"))?;
    let n = SosCascade::new(
        1.0,
        [
            section(&c.notch[0])?,
            section(&c.notch[1])?,
            section(&c.notch[2])?,
            section(&c.notch[3])?,
        ],
    )
    .map_err(|_| BuildError("notch cascade"))?;
    ActuatorChain::with_stroke(cm, n, c.stroke_um, c.dc_gain).map_err(|_| BuildError("stroke"))
}

/// The AFC bank in `f32`.
pub fn bank<const N: usize>(b: &BankCoefficients<N>) -> Result<AfcBank<f32, N>, BuildError> {
    let channel = |h, th| {
        AfcChannel::from_period(h, PERIOD, b.lambda, th).map_err(|_| BuildError("AFC channel"))
    };
    let mut channels = [channel(1, 0.0)?; N];
    for (ch, (&h, &th)) in channels
        .iter_mut()
        .zip(b.harmonics.iter().zip(&b.theta_rad))
    {
        *ch = channel(h, th)?;
    }
    Ok(AfcBank::new(channels))
}

/// The previous-scheme controller in `f32`.
pub fn controller(c: &LoopCoefficients) -> Result<Ctl, BuildError> {
    DisoController::previous(chain(&c.lower)?, chain(&c.upper)?, bank(&c.shared)?)
        .map_err(|_| BuildError("DISO controller"))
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

/// Runs `n_ticks ≥ WINDOW` ticks of the closed loop from rest and evaluates the error harmonics
/// over the last [`WINDOW`] ticks. The DFT kernel `e^{−j2π h n/200}` is tabulated once (computed
/// in `f64`, rounded to `f32`), indexed by `(h·k) mod 200`: exact phases, no drift.
pub fn run(c: &LoopCoefficients, ctl: &Ctl, n_ticks: u32) -> LoopResult {
    let twiddle: [(f32, f32); PERIOD as usize] = core::array::from_fn(|n| {
        let (s, co) = (core::f64::consts::TAU * n as f64 / f64::from(PERIOD)).sin_cos();
        (co as f32, s as f32)
    });
    let mut st = ctl.new_state();
    let mut x_lp = [[0.0_f32; 2]; LOWER_MODES];
    let mut x_up = [[0.0_f32; 2]; UPPER_MODES];
    let mut acc = [(0.0_f32, 0.0_f32); N_HARMONICS];
    let (mut max_e, mut saturated) = (0.0_f32, 0_u32);
    let start = n_ticks.saturating_sub(WINDOW);
    for k in 0..n_ticks {
        let y = c.plant_lp.output(&x_lp) + c.plant_up.output(&x_up);
        let e = square_wave(k, c.r_amplitude_um) - y;
        let out = ctl.tick(&mut st, e);
        if out.saturated_lp || out.saturated_up {
            saturated += 1;
        }
        if k >= start {
            max_e = max_e.max(e.abs());
            let n = k % PERIOD;
            for (h, a) in acc.iter_mut().enumerate() {
                let idx = ((h as u32 + 1) * n % PERIOD) as usize;
                let (co, s) = twiddle.get(idx).copied().unwrap_or((0.0, 0.0));
                a.0 += e * co;
                a.1 -= e * s;
            }
        }
        c.plant_lp.update(&mut x_lp, out.u_lp);
        c.plant_up.update(&mut x_up, out.u_up);
    }
    let w = n_ticks.min(WINDOW) as f32;
    LoopResult {
        harmonics_um: core::array::from_fn(|h| {
            let (re, im) = acc[h];
            2.0 * re.hypot(im) / w
        }),
        max_abs_error_um: max_e,
        saturated_ticks: saturated,
    }
}
