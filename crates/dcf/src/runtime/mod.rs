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
//! **Sparse realization.** In these coordinates `A` is block lower triangular (observer →
//! R filter → lags; the LM model apart) and `A − BF` block diagonal, and Tustin keeps that
//! pattern ([`phi_entry_allowed`], [`gamma_entry_allowed`]): 63 of `Φ`'s 144 entries and 32
//! of `Γ`'s 48 are structurally non-zero, and [`DsaController`] stores and reads only those
//! (`Γ w` once per tick). Each row is summed in column order, so a tick equals the dense
//! product bit for bit (tested). A modal (block-diagonal) form would need only 24 entries of
//! `Φ`, but its transform (condition number ≈ 1e5, the observer's two pole pairs at 208 Hz and
//! 237 Hz having nearly parallel invariant subspaces) breaks the exact cancellation that
//! makes `K₂`'s integrator: with the coefficients rounded to `f32` the static error grows from
//! 1.2e-6 of the step (these coordinates) to 2.5e-5 (observer kept, R filter and lags
//! decoupled) and 8.6e-5 (fully modal), so the physical coordinates are kept (test
//! `realization_choice`).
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
//! model propagation for that tick). If an update would leave a non-finite state (overflow;
//! checked once per tick on the sum of the new state and the outputs, so a state within a
//! factor 14 of the float's range counts too), the state is reset to zero (mode a) and the
//! tick outputs `u = 0`.
//!
//! [`design::TwoDofDesign::controller_state_space`]: crate::design::TwoDofDesign::controller_state_space

mod coefficients;

pub use coefficients::{
    gamma_entry_allowed, phi_entry_allowed, RawCoefficients, RuntimeError, INPUTS, LAGS, LM_MODEL,
    OBSERVER, STATES, ZETA_LM, ZETA_PA,
};

use afc_core::ptos::Ptos;
use coefficients::{block_stable, check_structure, conv_mat, sub};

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

impl<F: afc_core::Sample> Default for DsaState<F> {
    fn default() -> Self {
        Self {
            s: [F::zero(); STATES],
            mode: Mode::Ptos,
            last_r: F::zero(),
            last_u: [F::zero(); 2],
        }
    }
}

impl<F: afc_core::Sample> DsaState<F> {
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
/// It holds exactly what the tick reads: the structural entries of `Φ` and `Γ`
/// ([`phi_entry_allowed`], [`gamma_entry_allowed`]), `C`, `E`, the observer output row, the
/// limits, the PTOS and the switch thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DsaController<F> {
    /// `Φ` of the observer, `x̂ ← x̂`.
    phi_obs: [[F; 4]; 4],
    /// `Φ` of the LM model, `ξ ← ξ`.
    phi_model: [[F; 2]; 2],
    /// `Φ` of the R-filter states (`ζ_LM`, `ζ_PA`, `q₁`, `q₂`: rows 6..12) over the observer.
    phi_r_obs: [[F; 4]; 6],
    /// `Φ` of `ζ`: its LM and PA 2×2 diagonal blocks.
    phi_zeta: [[[F; 2]; 2]; 2],
    /// `Φ` of the lags over `ζ` (2 × 4).
    phi_lag_zeta: [[F; 4]; 2],
    /// `Φ` of the lags, lower triangular: `[q₁ ← q₁, q₂ ← q₁, q₂ ← q₂]`.
    phi_lag: [F; 3],
    /// `Γ` of the LM model over `r`.
    gamma_model: [F; 2],
    /// `Γ` of the other states (rows 0..4, 6..12) over `[y, u₁ᵃ, u₂ᵃ]`.
    gamma_yu: [[F; 3]; 10],
    c: [[F; STATES]; 2],
    e: [[F; INPUTS]; 2],
    c_y: [F; 4],
    /// `c_y Γ` over `[y, u₁ᵃ, u₂ᵃ]`: the observer output's dependence on this tick's inputs
    /// (its `r` entry is 0 by the structure).
    cy_gamma: [F; 3],
    u_max: [F; 2],
    ptos: Ptos<F>,
    enter: F,
    leave: F,
    pa_enabled: bool,
}

impl<F: afc_core::Sample> DsaController<F> {
    /// Validates `raw` and converts it to `F`; `enter_um` (µm, > 0) is the PA-range threshold
    /// of Fig. 7 (15 µm in the paper), `leave_um ≥ enter_um` the threshold to fall back to
    /// the PTOS. Checks: every coefficient finite and representable in `F`, `Φ` and `Γ` zero
    /// outside the block structure, every diagonal block of `Φ` stable (in `F`), `‖E_u‖∞ < 1`,
    /// `1 − c_y Γ_y > 0`, `ū > 0`, the PTOS parameters, the thresholds. O(1), no allocation.
    ///
    /// ```
    /// use dcf::design::TwoDofDesign;
    /// use dcf::runtime::{DsaController, DsaState, Mode};
    /// let raw = TwoDofDesign::paper()?.runtime_coefficients(2e-4)?;
    /// let ctl = DsaController::<f32>::new(&raw, 15.0, 20.0)?;
    /// let mut st = DsaState::default();
    /// let out = ctl.process(&mut st, (5.0, 0.0)); // a 5 µm step: inside the PA range
    /// assert_eq!(out.mode, Mode::TwoDof);
    /// assert!(out.u2 > 0.0 && out.u2 <= 5.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(raw: &RawCoefficients, enter_um: F, leave_um: F) -> Result<Self, RuntimeError> {
        let phi: [[F; STATES]; STATES] = conv_mat(&raw.phi, "phi")?;
        let gamma: [[F; INPUTS]; STATES] = conv_mat(&raw.gamma, "gamma")?;
        let c = conv_mat(&raw.c, "c")?;
        let e = conv_mat(&raw.e, "e")?;
        let c_y = conv_mat(&[raw.c_y], "c_y")?[0];
        check_structure(&raw.phi, "phi", phi_entry_allowed)?;
        check_structure(&raw.gamma, "gamma", gamma_entry_allowed)?;
        let phi_obs = sub(&phi, OBSERVER.start, OBSERVER.start);
        let phi_model = sub(&phi, LM_MODEL.start, LM_MODEL.start);
        let phi_zeta = [
            sub(&phi, ZETA_LM.start, ZETA_LM.start),
            sub(&phi, ZETA_PA.start, ZETA_PA.start),
        ];
        let lags: [[F; 2]; 2] = sub(&phi, LAGS.start, LAGS.start);
        for (block, stable) in [
            ("observer", block_stable(&phi_obs)),
            ("LM model", block_stable(&phi_model)),
            ("zeta LM", block_stable(&phi_zeta[0])),
            ("zeta PA", block_stable(&phi_zeta[1])),
            ("lags", block_stable(&lags)),
        ] {
            if !stable {
                return Err(RuntimeError::Unstable { block });
            }
        }
        let [[l11, _], [l21, l22]] = lags;
        let gamma_obs: [[F; 3]; 4] = sub(&gamma, OBSERVER.start, 1);
        let gamma_r: [[F; 3]; 6] = sub(&gamma, ZETA_LM.start, 1);
        let mut gamma_yu = [[F::zero(); 3]; 10];
        for (o, g) in gamma_yu.iter_mut().zip(gamma_obs.iter().chain(&gamma_r)) {
            *o = *g;
        }
        let gm: [[F; 1]; 2] = sub(&gamma, LM_MODEL.start, 0);
        let mut cyg = [0.0; 3];
        for (j, v) in cyg.iter_mut().enumerate() {
            *v = raw
                .c_y
                .iter()
                .zip(raw.gamma.iter())
                .map(|(c, row)| c * row.get(j + 1).copied().unwrap_or(0.0))
                .sum();
        }
        let ry = 1.0 - cyg[0];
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
            phi_obs,
            phi_model,
            phi_r_obs: sub(&phi, ZETA_LM.start, OBSERVER.start),
            phi_zeta,
            phi_lag_zeta: sub(&phi, LAGS.start, ZETA_LM.start),
            phi_lag: [l11, l21, l22],
            gamma_model: [gm[0][0], gm[1][0]],
            gamma_yu,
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
    /// to the last one: `ŷ = c_y (s + Γ_u u_prev) / (1 − c_y Γ_y)`, µm (used in place of a
    /// non-finite measurement).
    fn predicted_output(&self, st: &DsaState<F>) -> F {
        let [g_y, g_u1, g_u2] = self.cy_gamma;
        let [s0, s1, s2, s3, ..] = st.s;
        let cs = dot(&self.c_y, &[s0, s1, s2, s3]);
        let [u1, u2] = st.last_u;
        (cs + g_u1 * u1 + g_u2 * u2) / (F::one() - g_y)
    }

    /// One 5 kHz tick: reference `r` (µm), measured `y = y₁ + y₂` (µm) → applied inputs.
    /// O(1): about 125 multiply-adds (the 63 structural entries of `Φ`, the 32 of `Γ`, `C`'s
    /// 24, `E`'s 4), no allocation, no panics.
    pub fn process(&self, st: &mut DsaState<F>, (r, y): (F, F)) -> DsaOutput<F> {
        let r = if r.is_finite() {
            st.last_r = r;
            r
        } else {
            st.last_r
        };
        let y = if y.is_finite() {
            y
        } else {
            self.predicted_output(st)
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

        let [g_obs0, g_obs1, g_obs2, g_obs3, g_r0, g_r1, g_r2, g_r3, g_r4, g_r5] = self.gamma_yu;
        let (u1, u2) = match mode {
            Mode::TwoDof => {
                let [e0, e1] = self.e;
                let [c0, c1] = &self.c;
                let c = [
                    dot(c0, &st.s) + e0[0] * r + e0[1] * y,
                    dot(c1, &st.s) + e1[0] * r + e1[1] * y,
                ];
                let eu = [[e0[2], e0[3]], [e1[2], e1[3]]];
                let [u1, u2] = solve_sat2(c, eu, self.u_max);
                (u1, u2)
            }
            Mode::Ptos => {
                // x̂_LM velocity without this tick's input: v0 = s[1] + Γ[1][y] y
                let [_, s1, ..] = st.s;
                let v0 = s1 + g_obs1[0] * y;
                (
                    self.ptos.output_with_feedthrough(e, v0, g_obs1[1]),
                    F::zero(),
                )
            }
        };
        // Γ w, row by row in the state layout (rows 4, 5: the LM model, driven by r alone)
        let w = [y, u1, u2];
        let [gm0, gm1] = self.gamma_model;
        let g = [
            dot(&g_obs0, &w),
            dot(&g_obs1, &w),
            dot(&g_obs2, &w),
            dot(&g_obs3, &w),
            gm0 * r,
            gm1 * r,
            dot(&g_r0, &w),
            dot(&g_r1, &w),
            dot(&g_r2, &w),
            dot(&g_r3, &w),
            dot(&g_r4, &w),
            dot(&g_r5, &w),
        ];
        // x = s + Γ w: the continuous-state estimate at t = kT
        let mut x = st.s;
        for (xi, gi) in x.iter_mut().zip(g.iter()) {
            *xi = *xi + *gi;
        }
        if mode == Mode::Ptos {
            // bumpless hand-over: the LM model follows the LM estimate while the PTOS drives
            let [x0, x1, ..] = x;
            if let Some([m0, m1]) = x.get_mut(LM_MODEL) {
                *m0 = x0;
                *m1 = x1;
            }
        }
        let next = self.propagate(&x, &g);
        let finite = next.iter().fold(u1 + u2, |acc, &v| acc + v).is_finite();
        if !finite {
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
        let [_, lm_velocity, ..] = x;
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

    /// `s' = Φ x + Γ w` over the structural entries of `Φ` only, each row summed in column
    /// order (the order of a dense product, so the result equals it bit for bit).
    fn propagate(&self, x: &[F; STATES], g: &[F; STATES]) -> [F; STATES] {
        let [x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11] = *x;
        let xo = [x0, x1, x2, x3];
        let zeta = [x6, x7, x8, x9];
        let [o0, o1, o2, o3] = &self.phi_obs;
        let [m0, m1] = &self.phi_model;
        let [r0, r1, r2, r3, r4, r5] = &self.phi_r_obs;
        let [[zl0, zl1], [zp0, zp1]] = &self.phi_zeta;
        let [lz0, lz1] = &self.phi_lag_zeta;
        let [l11, l21, l22] = self.phi_lag;
        let [g0, g1, g2, g3, g4, g5, g6, g7, g8, g9, g10, g11] = *g;
        [
            dot(o0, &xo) + g0,
            dot(o1, &xo) + g1,
            dot(o2, &xo) + g2,
            dot(o3, &xo) + g3,
            dot(m0, &[x4, x5]) + g4,
            dot(m1, &[x4, x5]) + g5,
            dot_from(dot(r0, &xo), zl0, &[x6, x7]) + g6,
            dot_from(dot(r1, &xo), zl1, &[x6, x7]) + g7,
            dot_from(dot(r2, &xo), zp0, &[x8, x9]) + g8,
            dot_from(dot(r3, &xo), zp1, &[x8, x9]) + g9,
            dot_from(dot(r4, &xo), lz0, &zeta) + l11 * x10 + g10,
            dot_from(dot(r5, &xo), lz1, &zeta) + l21 * x10 + l22 * x11 + g11,
        ]
    }
}

/// `Σ aᵢ bᵢ`, summed left to right from 0.
#[inline(always)]
fn dot<F: afc_core::Sample, const N: usize>(a: &[F; N], b: &[F; N]) -> F {
    dot_from(F::zero(), a, b)
}

/// `acc + Σ aᵢ bᵢ`, summed left to right.
#[inline(always)]
fn dot_from<F: afc_core::Sample, const N: usize>(acc: F, a: &[F; N], b: &[F; N]) -> F {
    a.iter()
        .zip(b.iter())
        .fold(acc, |acc, (&p, &q)| acc + p * q)
}

/// Solves `v = sat(c + E v)` (2 channels, limits `±lim`) exactly for a contraction
/// (`‖E‖∞ < 1`), by trying the 9 active sets: free/upper/lower for each channel. Falls back to
/// 16 fixed-point iterations if rounding makes every set inconsistent at a boundary.
fn solve_sat2<F: afc_core::Sample>(c: [F; 2], e: [[F; 2]; 2], lim: [F; 2]) -> [F; 2] {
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

/// The tick in the shape of every run-time block ([`afc_core::process`]): the input is
/// `(r, y)` (µm), the state a separate [`DsaState`].
impl<F: afc_core::Sample> dsp_process::SplitProcess<(F, F), DsaOutput<F>, DsaState<F>>
    for DsaController<F>
{
    #[inline(always)]
    fn process(&self, state: &mut DsaState<F>, ry: (F, F)) -> DsaOutput<F> {
        DsaController::process(self, state, ry)
    }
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

    /// The `SplitProcess` shape is the tick itself: the same bits on the same `(r, y)`.
    #[test]
    fn split_process_is_the_tick() {
        use dsp_process::SplitProcess;
        let c = ctl();
        let (mut a, mut b) = (DsaState::default(), DsaState::default());
        for k in 0..500 {
            let (r, y) = (if k < 250 { 1.0 } else { 0.0 }, 0.001 * f64::from(k % 37));
            let p = SplitProcess::process(&c, &mut a, (r, y));
            let t = c.process(&mut b, (r, y));
            assert_eq!(p, t, "tick {k}");
        }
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
        assert_eq!(c.process(&mut st, (25.0, 0.0)).mode, Mode::Ptos);
        assert_eq!(c.process(&mut st, (15.0, 0.0)).mode, Mode::TwoDof);
        assert_eq!(c.process(&mut st, (18.0, 0.0)).mode, Mode::TwoDof);
        assert_eq!(c.process(&mut st, (20.5, 0.0)).mode, Mode::Ptos);
        assert_eq!(c.process(&mut st, (18.0, 0.0)).mode, Mode::Ptos);
        let s = c.single_stage();
        let mut st = DsaState::default();
        let o = s.process(&mut st, (5.0, 0.0));
        assert_eq!((o.mode, o.u2), (Mode::Ptos, 0.0));
    }

    /// A non-finite state resets to zero (mode a, which the next tick re-decides) and the tick
    /// outputs 0: the state is never left non-finite.
    #[test]
    fn overflow_resets_the_state() {
        let c = ctl();
        let mut st = DsaState::default();
        st.s[3] = f64::INFINITY; // a corrupted state
        let o = c.process(&mut st, (5.0, 0.0));
        assert_eq!((o.u1, o.u2), (0.0, 0.0));
        assert!(st.pre_state().iter().all(|v| *v == 0.0));
        assert_eq!(st.mode(), Mode::Ptos);
        let o = c.process(&mut st, (5.0, 0.0));
        assert!(o.mode == Mode::TwoDof && o.u1.is_finite() && o.u2 > 0.0);
    }

    /// The enumeration returns the fixed point of v = sat(c + E v) in every active set.
    #[test]
    fn sat_solver_finds_the_fixed_point_in_every_active_set() {
        let e: [[f64; 2]; 2] = [[-0.03, 0.01], [0.02, 0.11]];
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
