//! The exact simulation of the DSA plant with the shock filter and the half-sine shock
//! (Section III-A).

use afc_core::Complex;
use diso_plant::{c2d, StateSpace};
use nalgebra::DMatrix;

use super::{
    param, DcfError, DisoPlant, SHOCK_DURATION_S, SHOCK_GAIN, SHOCK_OMEGA_RAD_S, SHOCK_TAU_S,
};

/// Exact simulation of the DSA plant with the shock filter of Section III-A (`W = 0.05/(0.0008
/// s + 1)` into the LM input, or another [`ShockFilter`]): one 5-state system `[y₁, ẏ₁, y₂, ẏ₂, w]` (µm, µm/s, V), inputs
/// `[u₁, u₂, d]`, advanced by its matrix exponential ([`diso_plant::c2d::zoh`]) over
/// `substeps` sub-steps per tick `ts`. Exact for commands held over the tick; the shock
/// `d(t)` is held over each sub-step at its mid-point value.
#[derive(Clone, Debug)]
pub struct ExactPlant {
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
    x: DMatrix<f64>,
    h: f64,
    substeps: usize,
    t: f64,
}

/// The shock filter `W = gain/(τ s + 1)` of Section III-A, through which the shock `d` enters
/// the LM input (V per unit of `d`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShockFilter {
    /// Gain, V per unit of `d`.
    pub gain: f64,
    /// Time constant `τ`, s.
    pub tau_s: f64,
}

impl ShockFilter {
    /// The paper's `W = 0.05/(0.0008 s + 1)` ([`SHOCK_GAIN`], [`SHOCK_TAU_S`]).
    ///
    /// ```
    /// let w = dcf::design::ShockFilter::paper();
    /// assert_eq!((w.gain, w.tau_s), (0.05, 0.0008));
    /// ```
    pub fn paper() -> Self {
        Self {
            gain: SHOCK_GAIN,
            tau_s: SHOCK_TAU_S,
        }
    }

    /// A filter with `gain` (finite) and `tau_s > 0` s.
    ///
    /// ```
    /// use dcf::design::{DcfError, ShockFilter};
    /// assert!(matches!(ShockFilter::new(0.05, 0.0), Err(DcfError::InvalidParameter { .. })));
    /// ```
    pub fn new(gain: f64, tau_s: f64) -> Result<Self, DcfError> {
        param("shock filter gain finite", gain, true)?;
        param("shock filter tau > 0 s", tau_s, tau_s > 0.0)?;
        Ok(Self { gain, tau_s })
    }

    /// `W(s)` at complex `s` (rad/s).
    pub fn response(&self, s: Complex<f64>) -> Complex<f64> {
        Complex::new(self.gain, 0.0) / (s * self.tau_s + 1.0)
    }
}

/// The half-sine shock of Section III-A: `d(t) = sin(ω (t − t₀))` for
/// `t ∈ [t₀, t₀ + duration]`, else 0 (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSineShock {
    /// `ω`, rad/s (the paper's 314: a half period of 10 ms).
    pub omega_rad_s: f64,
    /// Duration, s (the paper's 0.01).
    pub duration_s: f64,
}

impl HalfSineShock {
    /// The paper's `sin(314 (t − t₀))` over 10 ms ([`SHOCK_OMEGA_RAD_S`], [`SHOCK_DURATION_S`]).
    pub fn paper() -> Self {
        Self {
            omega_rad_s: SHOCK_OMEGA_RAD_S,
            duration_s: SHOCK_DURATION_S,
        }
    }

    /// A half-sine with `omega_rad_s > 0` and `duration_s > 0`.
    pub fn new(omega_rad_s: f64, duration_s: f64) -> Result<Self, DcfError> {
        param("shock omega > 0 rad/s", omega_rad_s, omega_rad_s > 0.0)?;
        param("shock duration > 0 s", duration_s, duration_s > 0.0)?;
        Ok(Self {
            omega_rad_s,
            duration_s,
        })
    }

    /// `d(t)` for a shock starting at `t0` s.
    ///
    /// ```
    /// let d = dcf::design::HalfSineShock::paper();
    /// assert_eq!(d.value(0.1, 0.05), 0.0);
    /// assert!((d.value(0.1, 0.105) - (314.0f64 * 0.005).sin()).abs() < 1e-12);
    /// ```
    pub fn value(&self, t0: f64, t: f64) -> f64 {
        if t >= t0 && t <= t0 + self.duration_s {
            (self.omega_rad_s * (t - t0)).sin()
        } else {
            0.0
        }
    }
}

/// The 5-state plant `[y₁, ẏ₁, y₂, ẏ₂, w]` with inputs `[u₁, u₂, d]` and outputs `[y₁, y₂]`:
/// [`DisoPlant::state_space`] with the shock filter `w' = (gain d − w)/τ` feeding the LM.
fn plant_with_shock_filter(p: &DisoPlant, w: ShockFilter) -> Result<StateSpace, DcfError> {
    let tau = w.tau_s;
    let mut a = DMatrix::zeros(5, 5);
    a[(0, 1)] = 1.0;
    a[(1, 4)] = p.k1;
    a[(2, 3)] = 1.0;
    a[(3, 2)] = -p.b;
    a[(3, 3)] = -p.a;
    a[(4, 4)] = -1.0 / tau;
    let mut b = DMatrix::zeros(5, 3);
    b[(1, 0)] = p.k1;
    b[(3, 1)] = p.k2;
    b[(4, 2)] = w.gain / tau;
    let mut c = DMatrix::zeros(2, 5);
    c[(0, 0)] = 1.0;
    c[(1, 2)] = 1.0;
    Ok(StateSpace::new(a, b, c, DMatrix::zeros(2, 3))?)
}

impl ExactPlant {
    /// The plant `p` from rest at `t = 0`.
    ///
    /// ```
    /// use dcf::design::{DisoPlant, ExactPlant};
    /// let mut g = ExactPlant::new(&DisoPlant::paper(), 2e-4, 20)?;
    /// g.update([1.0, 0.0], |_| 0.0);           // 1 V on the LM for 0.2 ms
    /// let y1 = g.output()[0];
    /// assert!((y1 - 0.5 * 1.5e7 * 2e-4f64.powi(2)).abs() < 1e-9); // k1 t²/2 = 0.3 µm
    /// # Ok::<(), dcf::design::DcfError>(())
    /// ```
    pub fn new(p: &DisoPlant, ts: f64, substeps: usize) -> Result<Self, DcfError> {
        Self::with_shock_filter(p, ts, substeps, ShockFilter::paper())
    }

    /// The plant `p` from rest, with the shock filter `w` instead of the paper's.
    pub fn with_shock_filter(
        p: &DisoPlant,
        ts: f64,
        substeps: usize,
        w: ShockFilter,
    ) -> Result<Self, DcfError> {
        param("ts > 0", ts, ts > 0.0)?;
        param("substeps >= 1", substeps as f64, substeps >= 1)?;
        let ss = plant_with_shock_filter(p, w)?;
        let h = ts / substeps as f64;
        let gd = c2d::zoh(&ss, h)?;
        Ok(Self {
            ad: gd.a().clone(),
            bd: gd.b().clone(),
            x: DMatrix::zeros(5, 1),
            h,
            substeps,
            t: 0.0,
        })
    }

    /// `[y₁, y₂]`, µm (no feedthrough).
    pub fn output(&self) -> [f64; 2] {
        [self.x[(0, 0)], self.x[(2, 0)]]
    }

    /// The full state `[y₁, ẏ₁, y₂, ẏ₂, w]`.
    pub fn state(&self) -> [f64; 5] {
        [0, 1, 2, 3, 4].map(|i| self.x[(i, 0)])
    }

    /// Advances one tick with the held commands `u` (V) and the shock `d(t)` (t in s).
    pub fn update(&mut self, u: [f64; 2], d: impl Fn(f64) -> f64) {
        for j in 0..self.substeps {
            let tm = self.t + (j as f64 + 0.5) * self.h;
            let w = DMatrix::from_column_slice(3, 1, &[u[0], u[1], d(tm)]);
            self.x = &self.ad * &self.x + &self.bd * w;
        }
        self.t += self.h * self.substeps as f64;
    }
}

/// The paper's half-sine shock `d(t) = sin(314 (t − t₀))` for `t ∈ [t₀, t₀ + 0.01]`, else 0
/// (Section III-A; dimensionless, `‖d‖₂ ≤ 0.0707`): [`HalfSineShock::paper`].
pub fn half_sine_shock(t0: f64, t: f64) -> f64 {
    HalfSineShock::paper().value(t0, t)
}
