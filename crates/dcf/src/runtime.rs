//! Run time (`no_std`, generic float, fixed size, no allocation, no panics): the
//! Tustin-discretized observer-based 2-DOF controller, the PTOS of eqs. (38)–(41) for long
//! steps, and the mode switch of the paper's Fig. 7 with a bumpless hand-over.
//!
//! # The 2-DOF controller (mode b)
//! The continuous controller of [`design::TwoDofDesign::controller_state_space`] (12 states:
//! observer `x̂`, LM model `ξ`, the R filters) has inputs `w = [r, y, u₁ᵃ, u₂ᵃ]` (µm, µm, V,
//! V) and outputs `u = [u₁, u₂]` (V). It is discretized by Tustin (the trapezoidal rule) in
//! the split form
//!
//! ```text
//! x_k     = s_k + Γ w_k              (the continuous-state estimate at t = kT)
//! u_k     = C s_k + E w_k,   E = C Γ + D
//! s_{k+1} = Φ x_k + Γ w_k,   Φ = (I − A T/2)⁻¹ (I + A T/2),  Γ = (I − A T/2)⁻¹ B T/2
//! ```
//!
//! which has exactly the Tustin transfer function `K(s = (2/T)(z − 1)/(z + 1))` and keeps the
//! state in continuous coordinates (so the observer's LM velocity can feed the PTOS and the
//! LM model can be re-initialized at a hand-over).
//!
//! **Applied input and the algebraic loop.** The observer is fed the *applied* (saturated)
//! inputs `uᵃ = sat(u)`. Tustin makes the controller biproper in `uᵃ` (`E_u = E[:, 2..4] ≠ 0`,
//! about `−(T/2) F B`), so each tick solves `uᵃ = sat(c + E_u uᵃ)` with
//! `c = C s + E_r r + E_y y`. Construction requires `‖E_u‖∞ < 1`, which makes the right side
//! a contraction with a unique fixed point; the tick finds it exactly by enumerating the
//! 3 × 3 active sets (free, upper, lower limit) of the two channels, O(1).
//!
//! **No windup.** `K₂` has integral action (its pole at `s = 0` comes from
//! `X − NR = X (1 − (ηs+1)⁻²)`, eq. (25)), but in this realization every state is a stable
//! filter of `(r, y, uᵃ)` (`A − LC`, `A − BF`, the lags): the integrator exists only through
//! the loop `uᵃ = u`, which the saturation opens. This is the classical observer-based
//! anti-windup; a test drives `u₂` into its limit and the loop still settles.
//!
//! # The mode switch (Fig. 7) and the bumpless hand-over (our design; the paper gives none)
//! - **Mode a (PTOS)** while `|r − y| > enter` (15 µm, the PA range): `u₁` from the PTOS with
//!   the observer's LM velocity estimate, `u₂ = 0` (PA off).
//! - **Mode b (2-DOF)** once `|r − y| ≤ enter`; it returns to mode a only when
//!   `|r − y| > leave` (`leave ≥ enter`, default 20 µm): a hysteresis band so that noise at the
//!   boundary cannot chatter the PA on and off. (A new reference step of 15–20 µm issued in
//!   mode b is therefore handled by the 2-DOF controller; `u₂` may then reach its limit,
//!   which the applied-input observer tolerates.)
//!
//! Hand-over: (1) the observer and the R filters run in **both** modes, fed the applied
//! inputs, so their states are consistent at every switch (nothing is reset); (2) while in
//! mode a the LM model `ξ` (the state of `Q₂`, whose output is the PA's share
//! `γ N₂(0)⁻¹ (r − C₁ξ)` of the LM's predicted error) is **slaved to the observer's LM
//! estimate** `ξ := x̂_LM`, so at the hand-over the PA is commanded to fill the LM's
//! *predicted* remaining error from the LM's actual position and velocity — exactly what
//! the 2-DOF design does for a fresh step of the remaining size (≤ 15 µm, within the
//! γ design's PA limit); (3) with `[h₁ h₂] = F₁`, the PTOS linear region (`y_l = 417 µm ≫
//! 15 µm`) is the 2-DOF controller's LM law `Q₁ r − F₁ x̂_LM` up to the small terms
//! `h₁ (x̂₁ − y)` and `R₁ ε`, so `u₁` is continuous across the switch up to those terms.
//!
//! # Non-finite samples
//! A non-finite `r` is replaced by the last finite one (initially 0); a non-finite `y` by the
//! observer's own output `C x̂` (solved for `ε = 0` with the previous applied input: pure
//! model propagation for that tick). If an update would leave a non-finite state (overflow),
//! the state is reset to zero (mode a) and the tick outputs `u = 0`.
//!
//! [`design::TwoDofDesign::controller_state_space`]: crate::design::TwoDofDesign::controller_state_space

use afc_core::ptos::{Ptos, PtosError};
use core::fmt;
use num_traits::Float;

/// Number of controller states (observer 4, LM model 2, `X` of R 4, `(ηs+1)⁻²` lags 2).
pub const STATES: usize = 12;
/// Number of controller inputs `w = [r, y, u₁ᵃ, u₂ᵃ]`.
pub const INPUTS: usize = 4;

/// The plain coefficient set exported by the design ([`crate::design`]) and validated by
/// [`DsaController::new`]: `f64` arrays, no allocation, copyable into firmware as constants.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RawCoefficients {
    /// `Φ` (STATES × STATES).
    pub phi: [[f64; STATES]; STATES],
    /// `Γ` (STATES × INPUTS), columns `[r, y, u₁ᵃ, u₂ᵃ]`.
    pub gamma: [[f64; INPUTS]; STATES],
    /// `C` (2 × STATES), V per state unit.
    pub c: [[f64; STATES]; 2],
    /// `E = C Γ + D` (2 × INPUTS).
    pub e: [[f64; INPUTS]; 2],
    /// Observer output row `C` over the first four states (`ŷ = ŷ₁ + ŷ₂`).
    pub c_y: [f64; 4],
    /// Input limits `[ū₁, ū₂]`, V.
    pub u_max: [f64; 2],
    /// PTOS parameters `[h₁, h₂, k₁, ū₁]` (see [`afc_core::ptos::Ptos::new`]).
    pub ptos: [f64; 4],
}

/// Why the run-time controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RuntimeError {
    /// A coefficient is NaN/±inf: `what[row][col]`.
    NonFinite {
        /// coefficient group (`"phi"`, `"gamma"`, `"c"`, `"e"`, `"c_y"`)
        what: &'static str,
        /// row
        row: usize,
        /// column
        col: usize,
    },
    /// A finite `f64` coefficient overflows the target float type.
    NotRepresentable {
        /// the value
        value: f64,
    },
    /// `‖E_u‖∞ ≥ 1`: the applied-input loop `uᵃ = sat(c + E_u uᵃ)` is not a contraction, so the
    /// tick could not solve it uniquely.
    AlgebraicLoop {
        /// the row-sum norm found (must be < 1)
        norm: f64,
    },
    /// A limit or threshold violates its rule (`what` names both).
    InvalidParameter {
        /// name and rule, e.g. `"u_max > 0"`
        what: &'static str,
        /// the value
        value: f64,
    },
    /// The PTOS parameters were rejected.
    Ptos(PtosError),
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, row, col } => {
                write!(f, "coefficient {what}[{row}][{col}] is not finite")
            }
            Self::NotRepresentable { value } => write!(
                f,
                "coefficient {value} is not representable in the target float type"
            ),
            Self::AlgebraicLoop { norm } => write!(
                f,
                "applied-input feedthrough norm {norm} must be < 1 for a unique solution of u = sat(c + E u)"
            ),
            Self::InvalidParameter { what, value } => write!(f, "{value} violates {what}"),
            Self::Ptos(e) => write!(f, "PTOS: {e}"),
        }
    }
}

impl core::error::Error for RuntimeError {}

fn conv<F: Float>(v: f64, what: &'static str, row: usize, col: usize) -> Result<F, RuntimeError> {
    if !v.is_finite() {
        return Err(RuntimeError::NonFinite { what, row, col });
    }
    match F::from(v) {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(RuntimeError::NotRepresentable { value: v }),
    }
}

fn conv_mat<F: Float, const R: usize, const C: usize>(
    m: &[[f64; C]; R],
    what: &'static str,
) -> Result<[[F; C]; R], RuntimeError> {
    let mut out = [[F::zero(); C]; R];
    for (i, (orow, mrow)) in out.iter_mut().zip(m.iter()).enumerate() {
        for (j, (o, &v)) in orow.iter_mut().zip(mrow.iter()).enumerate() {
            *o = conv(v, what, i, j)?;
        }
    }
    Ok(out)
}

/// Controller mode of Fig. 7.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Switch position "a": PTOS on the LM, PA off.
    #[default]
    Ptos,
    /// Switch position "b": the 2-DOF controller drives both actuators.
    TwoDof,
}

/// The mutable state of a [`DsaController`] (reset: `DsaState::default()`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DsaState<F> {
    s: [F; STATES],
    mode: Mode,
    last_r: F,
    last_u: [F; 2],
}

impl<F: Float> Default for DsaState<F> {
    fn default() -> Self {
        Self {
            s: [F::zero(); STATES],
            mode: Mode::Ptos,
            last_r: F::zero(),
            last_u: [F::zero(); 2],
        }
    }
}

impl<F: Float> DsaState<F> {
    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The pre-state `s_k` (continuous coordinates up to the `Γ w_k` term; layout in
    /// [`crate::design::TwoDofDesign::controller_state_space`]).
    pub fn pre_state(&self) -> &[F; STATES] {
        &self.s
    }
}

/// One tick's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DsaOutput<F> {
    /// Applied LM input `u₁`, V (within `±ū₁`).
    pub u1: F,
    /// Applied PA input `u₂`, V (within `±ū₂`; 0 in mode a).
    pub u2: F,
    /// Tracking error `e = r − y` the tick acted on, µm.
    pub e: F,
    /// Mode used in this tick.
    pub mode: Mode,
    /// The observer's LM velocity estimate at this tick, µm/s.
    pub lm_velocity: F,
}

/// The DSA controller of Fig. 7: 2-DOF controller, PTOS, mode switch (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DsaController<F> {
    phi: [[F; STATES]; STATES],
    gamma: [[F; INPUTS]; STATES],
    c: [[F; STATES]; 2],
    e: [[F; INPUTS]; 2],
    c_y: [F; 4],
    /// `c_y Γ` (1 × INPUTS): the observer output's dependence on this tick's inputs.
    cy_gamma: [F; INPUTS],
    u_max: [F; 2],
    ptos: Ptos<F>,
    enter: F,
    leave: F,
    pa_enabled: bool,
}

impl<F: Float> DsaController<F> {
    /// Validates `raw` and converts it to `F`; `enter_um` (µm, > 0) is the PA-range threshold
    /// of Fig. 7 (15 µm in the paper), `leave_um ≥ enter_um` the threshold to fall back to
    /// the PTOS.
    ///
    /// ```
    /// use dcf::design::TwoDofDesign;
    /// use dcf::runtime::{DsaController, DsaState, Mode};
    /// let raw = TwoDofDesign::paper()?.runtime_coefficients(2e-4)?;
    /// let ctl = DsaController::<f32>::new(&raw, 15.0, 20.0)?;
    /// let mut st = DsaState::default();
    /// let out = ctl.tick(&mut st, 5.0, 0.0); // a 5 µm step: inside the PA range
    /// assert_eq!(out.mode, Mode::TwoDof);
    /// assert!(out.u2 > 0.0 && out.u2 <= 5.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(raw: &RawCoefficients, enter_um: F, leave_um: F) -> Result<Self, RuntimeError> {
        let phi = conv_mat(&raw.phi, "phi")?;
        let gamma = conv_mat(&raw.gamma, "gamma")?;
        let c = conv_mat(&raw.c, "c")?;
        let e = conv_mat(&raw.e, "e")?;
        let c_y = conv_mat(&[raw.c_y], "c_y")?[0];
        let mut cyg = [0.0; INPUTS];
        for (j, v) in cyg.iter_mut().enumerate() {
            *v = raw
                .c_y
                .iter()
                .zip(raw.gamma.iter())
                .map(|(c, row)| c * row.get(j).copied().unwrap_or(0.0))
                .sum();
        }
        let ry = 1.0 - cyg[1];
        if ry.is_nan() || ry <= 0.0 {
            return Err(RuntimeError::InvalidParameter {
                what: "1 - c_y gamma_y > 0 (observer output prediction)",
                value: ry,
            });
        }
        let cy_gamma = conv_mat(&[cyg], "c_y gamma")?[0];
        let u_max = conv_mat(&[raw.u_max], "u_max")?[0];
        for &u in &raw.u_max {
            if u.is_nan() || u <= 0.0 {
                return Err(RuntimeError::InvalidParameter {
                    what: "u_max > 0",
                    value: u,
                });
            }
        }
        let norm = raw
            .e
            .iter()
            .map(|row| row[2].abs() + row[3].abs())
            .fold(0.0, f64::max);
        if norm.is_nan() || norm >= 1.0 {
            return Err(RuntimeError::AlgebraicLoop { norm });
        }
        let p = conv_mat(&[raw.ptos], "ptos")?[0];
        let ptos = Ptos::new(p[0], p[1], p[2], p[3]).map_err(RuntimeError::Ptos)?;
        let to64 = |x: F| x.to_f64().unwrap_or(f64::NAN);
        if !(enter_um.is_finite() && enter_um > F::zero()) {
            return Err(RuntimeError::InvalidParameter {
                what: "enter threshold > 0 um",
                value: to64(enter_um),
            });
        }
        if !(leave_um.is_finite() && leave_um >= enter_um) {
            return Err(RuntimeError::InvalidParameter {
                what: "leave threshold >= enter threshold",
                value: to64(leave_um),
            });
        }
        Ok(Self {
            phi,
            gamma,
            c,
            e,
            c_y,
            cy_gamma,
            u_max,
            ptos,
            enter: enter_um,
            leave: leave_um,
            pa_enabled: true,
        })
    }

    /// The single-stage baseline of Section IV: the same controller with the PA switched off
    /// for any reference (mode a always: PTOS on the LM, `u₂ = 0`).
    pub fn single_stage(mut self) -> Self {
        self.pa_enabled = false;
        self
    }

    /// The PTOS block in use.
    pub fn ptos(&self) -> &Ptos<F> {
        &self.ptos
    }

    /// The observer's output `ŷ = C x̂_k` with `ε = 0`, taking this tick's applied input equal
    /// to the last one: `ŷ = c_y (s + Γ_r r + Γ_u u_prev) / (1 − c_y Γ_y)`, µm (used in place
    /// of a non-finite measurement).
    fn predicted_output(&self, st: &DsaState<F>, r: F) -> F {
        let [g_r, g_y, g_u1, g_u2] = self.cy_gamma;
        let cs = self
            .c_y
            .iter()
            .zip(st.s.iter())
            .fold(F::zero(), |acc, (&c, &s)| acc + c * s);
        (cs + g_r * r + g_u1 * st.last_u[0] + g_u2 * st.last_u[1]) / (F::one() - g_y)
    }

    /// One 5 kHz tick: reference `r` (µm), measured `y = y₁ + y₂` (µm) → applied inputs.
    /// O(1): about 300 multiply-adds (Φ x is 144 of them), no allocation, no panics.
    pub fn tick(&self, st: &mut DsaState<F>, r: F, y: F) -> DsaOutput<F> {
        let r = if r.is_finite() {
            st.last_r = r;
            r
        } else {
            st.last_r
        };
        let y = if y.is_finite() {
            y
        } else {
            self.predicted_output(st, r)
        };
        let e = r - y;
        let mode = if !self.pa_enabled {
            Mode::Ptos
        } else {
            match st.mode {
                Mode::Ptos if e.abs() <= self.enter => Mode::TwoDof,
                Mode::TwoDof if e.abs() > self.leave => Mode::Ptos,
                m => m,
            }
        };
        st.mode = mode;

        // x̂_LM velocity without this tick's input: v0 = s[1] + Γ[1][r] r + Γ[1][y] y
        let [g_r, g_y, g_u1, _] = self.gamma.get(1).copied().unwrap_or([F::zero(); INPUTS]);
        let v0 = st.s.get(1).copied().unwrap_or_else(F::zero) + g_r * r + g_y * y;

        let (u1, u2) = match mode {
            Mode::TwoDof => {
                let mut c = [F::zero(); 2];
                for (ci, (crow, erow)) in c.iter_mut().zip(self.c.iter().zip(self.e.iter())) {
                    let acc = crow
                        .iter()
                        .zip(st.s.iter())
                        .fold(F::zero(), |acc, (&a, &s)| acc + a * s);
                    *ci = acc + erow[0] * r + erow[1] * y;
                }
                let eu = [[self.e[0][2], self.e[0][3]], [self.e[1][2], self.e[1][3]]];
                let u = solve_sat2(c, eu, self.u_max);
                (u[0], u[1])
            }
            Mode::Ptos => (self.ptos.output_with_feedthrough(e, v0, g_u1), F::zero()),
        };
        let w = [r, y, u1, u2];
        // x = s + Γ w
        let mut x = st.s;
        for (xi, grow) in x.iter_mut().zip(self.gamma.iter()) {
            *xi = *xi
                + grow
                    .iter()
                    .zip(w.iter())
                    .fold(F::zero(), |acc, (&g, &wj)| acc + g * wj);
        }
        let lm_velocity = x[1];
        if mode == Mode::Ptos {
            // bumpless hand-over: the LM model follows the LM estimate while the PTOS drives
            x[4] = x[0];
            x[5] = x[1];
        }
        // s' = Φ x + Γ w
        let mut next = [F::zero(); STATES];
        let mut finite = true;
        for ((ni, prow), grow) in next.iter_mut().zip(self.phi.iter()).zip(self.gamma.iter()) {
            let a = prow
                .iter()
                .zip(x.iter())
                .fold(F::zero(), |acc, (&p, &xj)| acc + p * xj);
            let b = grow
                .iter()
                .zip(w.iter())
                .fold(F::zero(), |acc, (&g, &wj)| acc + g * wj);
            *ni = a + b;
            finite &= ni.is_finite();
        }
        if !(finite && u1.is_finite() && u2.is_finite()) {
            *st = DsaState {
                last_r: st.last_r,
                ..DsaState::default()
            };
            return DsaOutput {
                u1: F::zero(),
                u2: F::zero(),
                e,
                mode,
                lm_velocity: F::zero(),
            };
        }
        st.s = next;
        st.last_u = [u1, u2];
        DsaOutput {
            u1,
            u2,
            e,
            mode,
            lm_velocity,
        }
    }
}

/// Solves `v = sat(c + E v)` (2 channels, limits `±lim`) exactly for a contraction
/// (`‖E‖∞ < 1`), by trying the 9 active sets: free/upper/lower for each channel. Falls back to
/// 16 fixed-point iterations if rounding makes every set inconsistent at a boundary.
fn solve_sat2<F: Float>(c: [F; 2], e: [[F; 2]; 2], lim: [F; 2]) -> [F; 2] {
    let one = F::one();
    let sat = |x: F, l: F| x.max(-l).min(l);
    // tolerance for the consistency checks at a limit
    let tol = F::from(1e-9).unwrap_or_else(F::epsilon) * (one + lim[0].max(lim[1]));
    // s ∈ {0: free, 1: +lim, 2: −lim}
    for s0 in 0..3u8 {
        for s1 in 0..3u8 {
            let fixed = |s: u8, l: F| match s {
                1 => Some(l),
                2 => Some(-l),
                _ => None,
            };
            let (f0, f1) = (fixed(s0, lim[0]), fixed(s1, lim[1]));
            let v = match (f0, f1) {
                (Some(a), Some(b)) => [a, b],
                (Some(a), None) => [a, (c[1] + e[1][0] * a) / (one - e[1][1])],
                (None, Some(b)) => [(c[0] + e[0][1] * b) / (one - e[0][0]), b],
                (None, None) => {
                    let (a11, a12, a21, a22) = (one - e[0][0], -e[0][1], -e[1][0], one - e[1][1]);
                    let det = a11 * a22 - a12 * a21;
                    [
                        (c[0] * a22 - a12 * c[1]) / det,
                        (a11 * c[1] - a21 * c[0]) / det,
                    ]
                }
            };
            let u = [
                c[0] + e[0][0] * v[0] + e[0][1] * v[1],
                c[1] + e[1][0] * v[0] + e[1][1] * v[1],
            ];
            let ok = |s: u8, vi: F, ui: F, l: F| match s {
                1 => ui >= l - tol,
                2 => ui <= -l + tol,
                _ => vi.abs() <= l + tol,
            };
            if ok(s0, v[0], u[0], lim[0]) && ok(s1, v[1], u[1], lim[1]) {
                return [sat(v[0], lim[0]), sat(v[1], lim[1])];
            }
        }
    }
    let mut v = [sat(c[0], lim[0]), sat(c[1], lim[1])];
    for _ in 0..16 {
        v = [
            sat(c[0] + e[0][0] * v[0] + e[0][1] * v[1], lim[0]),
            sat(c[1] + e[1][0] * v[0] + e[1][1] * v[1], lim[1]),
        ];
    }
    v
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::design::TwoDofDesign;

    fn ctl() -> DsaController<f64> {
        let raw = TwoDofDesign::paper()
            .unwrap()
            .runtime_coefficients(2e-4)
            .unwrap();
        DsaController::new(&raw, 15.0, 20.0).unwrap()
    }

    /// The applied-input feedthrough of the Tustin controller: its diagonal is about
    /// `−(T/2) F B = diag(−0.033, +0.111)` (`T/2 = 1e-4 s`, `F₁B₁ = 330`, `F₂B₂ = −1110`;
    /// higher-order terms of `(I − AT/2)⁻¹` move it by < 0.01); the cross term `u₁ᵃ → u₂` is the
    /// PA's `R₂` feedthrough `β/(k₂η²) = 0.65 V/µm` acting on the LM position the observer
    /// gains within the half tick, `(T/2)² k₁ = 0.15 µm/V`, i.e. ≈ 0.1. So
    /// `‖E_u‖∞ ≈ 0.19 < 0.25`: a contraction with margin.
    #[test]
    fn applied_input_feedthrough_is_about_half_tick_times_fb() {
        let raw = TwoDofDesign::paper()
            .unwrap()
            .runtime_coefficients(2e-4)
            .unwrap();
        assert!((raw.e[0][2] + 0.033).abs() < 0.01, "{}", raw.e[0][2]);
        assert!((raw.e[1][3] - 0.111).abs() < 0.01, "{}", raw.e[1][3]);
        assert!((raw.e[1][2] - 0.1).abs() < 0.03, "{}", raw.e[1][2]);
        let norm = raw
            .e
            .iter()
            .map(|r| r[2].abs() + r[3].abs())
            .fold(0.0, f64::max);
        assert!(norm < 0.25, "{norm}");
    }

    /// Fig. 7 switch with our hysteresis: enter the 2-DOF mode at |e| ≤ 15 µm, stay there for
    /// 15 < |e| ≤ 20 µm, fall back to the PTOS for |e| > 20 µm; the single-stage variant never
    /// leaves the PTOS and keeps u₂ = 0.
    #[test]
    fn mode_switch_has_hysteresis_between_15_and_20_um() {
        let c = ctl();
        let mut st = DsaState::default();
        assert_eq!(c.tick(&mut st, 25.0, 0.0).mode, Mode::Ptos);
        assert_eq!(c.tick(&mut st, 15.0, 0.0).mode, Mode::TwoDof);
        assert_eq!(c.tick(&mut st, 18.0, 0.0).mode, Mode::TwoDof);
        assert_eq!(c.tick(&mut st, 20.5, 0.0).mode, Mode::Ptos);
        assert_eq!(c.tick(&mut st, 18.0, 0.0).mode, Mode::Ptos);
        let s = c.single_stage();
        let mut st = DsaState::default();
        let o = s.tick(&mut st, 5.0, 0.0);
        assert_eq!((o.mode, o.u2), (Mode::Ptos, 0.0));
    }

    /// A non-finite state resets to zero (mode a, which the next tick re-decides) and the tick
    /// outputs 0: the state is never left non-finite.
    #[test]
    fn overflow_resets_the_state() {
        let c = ctl();
        let mut st = DsaState::default();
        st.s[3] = f64::INFINITY; // a corrupted state
        let o = c.tick(&mut st, 5.0, 0.0);
        assert_eq!((o.u1, o.u2), (0.0, 0.0));
        assert!(st.pre_state().iter().all(|v| *v == 0.0));
        assert_eq!(st.mode(), Mode::Ptos);
        let o = c.tick(&mut st, 5.0, 0.0);
        assert!(o.mode == Mode::TwoDof && o.u1.is_finite() && o.u2 > 0.0);
    }

    /// The enumeration returns the fixed point of v = sat(c + E v) in every active set.
    #[test]
    fn sat_solver_finds_the_fixed_point_in_every_active_set() {
        let e = [[-0.03, 0.01], [0.02, 0.11]];
        let lim = [1.0, 5.0];
        for c in [
            [0.3, 2.0],
            [3.0, 1.0],
            [-0.2, 9.0],
            [-4.0, -8.0],
            [0.999, -4.5],
        ] {
            let v = solve_sat2(c, e, lim);
            let g = [
                (c[0] + e[0][0] * v[0] + e[0][1] * v[1]).clamp(-1.0, 1.0),
                (c[1] + e[1][0] * v[0] + e[1][1] * v[1]).clamp(-5.0, 5.0),
            ];
            assert!(
                (g[0] - v[0]).abs() < 1e-12 && (g[1] - v[1]).abs() < 1e-12,
                "{c:?}"
            );
        }
    }
}
