//! The run-time realization: the controller's continuous state space (Fig. 7), its Tustin
//! discretization and the split run-time coefficients ([`crate::runtime::RawCoefficients`]).

use diso_plant::{PlantError, StateSpace};
use nalgebra::DMatrix;

use super::{param, DcfError, TwoDofDesign, PAPER_U_MAX};
use crate::runtime::{gamma_entry_allowed, phi_entry_allowed, RawCoefficients, STATES};

/// The `y` coefficient of `χ = C ζ − C x̂ + y` (the measurement enters `χ` once).
const CHI_Y: f64 = 1.0;

/// The matrices `A`, `B`, `C`, `D` of [`TwoDofDesign::controller_state_space`] ([`STATES`]
/// states; inputs `[r, y, u₁ᵃ, u₂ᵃ]`; outputs `[u₁, u₂]`) while its blocks are filled in.
struct ControllerMatrices {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl ControllerMatrices {
    /// All four matrices zero.
    fn zeros() -> Self {
        Self {
            a: DMatrix::zeros(STATES, STATES),
            b: DMatrix::zeros(STATES, 4),
            c: DMatrix::zeros(2, STATES),
            d: DMatrix::zeros(2, 4),
        }
    }
}

/// The plant's output row `C = [1 0 1 0]` (`y = y₁ + y₂`).
fn plant_output_row() -> DMatrix<f64> {
    DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0])
}

/// `χ = C ζ − C x̂ + y` as a row over the states (its `y` coefficient is [`CHI_Y`]).
fn chi_row(c: &DMatrix<f64>) -> DMatrix<f64> {
    let mut chi = DMatrix::<f64>::zeros(1, STATES);
    chi.view_mut((0, 6), (1, 4)).copy_from(c);
    chi.view_mut((0, 0), (1, 4)).copy_from(&(-c));
    chi
}

/// Rejects a sample time `ts` (s), input limits `u_max` (V) or PTOS gains `ptos_h` that are
/// not finite and > 0.
fn check_runtime_settings(ts: f64, u_max: [f64; 2], ptos_h: [f64; 2]) -> Result<(), DcfError> {
    param("ts > 0", ts, ts > 0.0)?;
    param("u_max[0] > 0 V", u_max[0], u_max[0] > 0.0)?;
    param("u_max[1] > 0 V", u_max[1], u_max[1] > 0.0)?;
    param("PTOS h1 > 0", ptos_h[0], ptos_h[0] > 0.0)?;
    param("PTOS h2 > 0", ptos_h[1], ptos_h[1] > 0.0)?;
    Ok(())
}

/// `raw.phi`, `raw.gamma` from the dense Tustin `Φ`, `Γ`, exactly 0 outside the block
/// structure ([`structural`]).
fn structured_state_update(
    phi: &DMatrix<f64>,
    gam: &DMatrix<f64>,
    raw: &mut RawCoefficients,
) -> Result<(), DcfError> {
    for i in 0..STATES {
        for j in 0..STATES {
            raw.phi[i][j] = structural("phi", phi, i, j, phi_entry_allowed(i, j))?;
        }
        for j in 0..4 {
            raw.gamma[i][j] = structural("gamma", gam, i, j, gamma_entry_allowed(i, j))?;
        }
    }
    Ok(())
}

/// `raw.c = C` and `raw.e = C Γ + D` of the Tustin output equation of `sys`.
fn output_equation(sys: &StateSpace, gam: &DMatrix<f64>, raw: &mut RawCoefficients) {
    let e = sys.c() * gam + sys.d();
    for i in 0..2 {
        for j in 0..STATES {
            raw.c[i][j] = sys.c()[(i, j)];
        }
        for j in 0..4 {
            raw.e[i][j] = e[(i, j)];
        }
    }
}

impl TwoDofDesign {
    /// Continuous state space of the observer-based 2-DOF controller (the paper's Fig. 7
    /// structure). Inputs `w = [r, y, u₁ᵃ, u₂ᵃ]` (µm, µm, V, V: the *applied* inputs), outputs
    /// `[u₁, u₂]` (V). With `u₁ᵃ = u₁`, `u₂ᵃ = u₂` it equals `u = K₁ r + K₂ y` of eqs. (9)–(10).
    ///
    /// State `z` ([`STATES`] = 12), layout:
    /// - `z[0..4] = x̂`: observer `x̂' = A x̂ + B uᵃ + L ε`, `ε = y − C x̂`;
    /// - `z[4..6] = ξ`: LM model `ξ' = (A₁ − B₁F₁) ξ + B₁ Q₁ r`, so `T₁ r = C₁ ξ` and
    ///   `Q₂ r = γ N₂(0)⁻¹ (r − C₁ ξ)` (eq. (31));
    /// - `z[6..10] = ζ`: `X ε` with `ζ' = (A − BF) ζ + L ε`, `χ = C ζ + ε`;
    /// - `z[10..12] = (q₁, q₂)`: `q₂ = χ/(ηs+1)²` as two lags `q₁' = (χ − q₁)/η`,
    ///   `q₂' = (q₁ − q₂)/η`; then `d_i(s) q₂ = (χ − 2q₁ + q₂)/η² + p1_i (q₁ − q₂)/η + p0_i q₂`
    ///   and `R_i ε = c_i d_i(s) q₂ / k_i` (eqs. 21–24).
    ///
    /// Output `u = −F x̂ + Q r − R ε`. (`R₁` carries the `d₁` modes of `X` as stable,
    /// cancelled modes; the realization is not minimal but every block stays in physical
    /// coordinates, which keeps the `f32` run-time matrices well conditioned.)
    pub fn controller_state_space(&self) -> Result<StateSpace, DcfError> {
        let c = plant_output_row();
        let chi = chi_row(&c);
        let mut m = ControllerMatrices::zeros();
        self.observer_rows(&mut m, &c)?;
        self.lm_model_rows(&mut m);
        self.x_filter_rows(&mut m, &c);
        self.lag_rows(&mut m, &chi);
        self.feedback_outputs(&mut m, &chi);
        self.reference_outputs(&mut m);
        Ok(StateSpace::new(m.a, m.b, m.c, m.d)?)
    }

    /// `Q₁ = N₁(0)⁻¹` (V/µm, eq. (30)).
    pub(super) fn q1_gain(&self) -> f64 {
        1.0 / self.n_dc(0)
    }

    /// `γ N₂(0)⁻¹` (V/µm), the gain of `Q₂ = γ N₂(0)⁻¹ (1 − T₁)` (eq. (31)).
    pub(super) fn q2_gain(&self) -> f64 {
        self.gamma / self.n_dc(1)
    }

    /// States 0..4, the observer: `x̂' = (A − LC) x̂ + L y + B uᵃ`.
    fn observer_rows(&self, m: &mut ControllerMatrices, c: &DMatrix<f64>) -> Result<(), DcfError> {
        let g = self.plant.state_space()?;
        let l = &self.l_mat;
        m.a.view_mut((0, 0), (4, 4)).copy_from(&(g.a() - l * c));
        m.b.view_mut((0, 1), (4, 1)).copy_from(l);
        m.b.view_mut((0, 2), (4, 2)).copy_from(g.b());
        Ok(())
    }

    /// States 4..6, the LM model: `ξ' = (A₁ − B₁F₁) ξ + B₁ Q₁ r`.
    fn lm_model_rows(&self, m: &mut ControllerMatrices) {
        m.a.view_mut((4, 4), (2, 2))
            .copy_from(&self.dcf.a_f().view((0, 0), (2, 2)).into_owned());
        m.b[(5, 0)] = self.plant.k1 * self.q1_gain();
    }

    /// States 6..10, `X ε`: `ζ' = A_F ζ + L (y − C x̂)`.
    fn x_filter_rows(&self, m: &mut ControllerMatrices, c: &DMatrix<f64>) {
        let l = &self.l_mat;
        m.a.view_mut((6, 6), (4, 4)).copy_from(self.dcf.a_f());
        m.a.view_mut((6, 0), (4, 4)).copy_from(&(-(l * c)));
        m.b.view_mut((6, 1), (4, 1)).copy_from(l);
    }

    /// States 10..12, the lags of `χ/(ηs+1)²`: `q₁' = (χ − q₁)/η`, `q₂' = (q₁ − q₂)/η`.
    fn lag_rows(&self, m: &mut ControllerMatrices, chi: &DMatrix<f64>) {
        let eta = self.eta;
        for j in 0..STATES {
            m.a[(10, j)] = chi[(0, j)] / eta;
        }
        m.a[(10, 10)] -= 1.0 / eta;
        m.b[(10, 1)] = CHI_Y / eta;
        m.a[(11, 10)] = 1.0 / eta;
        m.a[(11, 11)] = -1.0 / eta;
    }

    /// The feedback part of the outputs: `u_i = −F_i x̂ − R_i ε` with
    /// `R_i ε = c_i d_i(s) q₂ / k_i` (eqs. 21–24), `c₁ = 1 − β`, `c₂ = β`.
    fn feedback_outputs(&self, m: &mut ControllerMatrices, chi: &DMatrix<f64>) {
        let cgain = [1.0 - self.beta, self.beta];
        for (i, c_i) in cgain.into_iter().enumerate() {
            let kk = c_i / self.k_i(i);
            let row = self.d_i_q2_row(i, chi);
            for j in 0..STATES {
                m.c[(i, j)] -= kk * row[(0, j)];
            }
            m.d[(i, 1)] -= kk * CHI_Y / (self.eta * self.eta);
            // −F x̂
            for j in 0..4 {
                m.c[(i, j)] -= self.f_mat[(i, j)];
            }
        }
    }

    /// `d_i(s) q₂ = (χ − 2q₁ + q₂)/η² + p1_i (q₁ − q₂)/η + p0_i q₂` as a row over the states
    /// (its `y` coefficient is `CHI_Y/η²`).
    fn d_i_q2_row(&self, i: usize, chi: &DMatrix<f64>) -> DMatrix<f64> {
        let [p1, p0] = self.d_coef[i];
        let eta = self.eta;
        let mut row = chi.clone() / (eta * eta);
        row[(0, 10)] += -2.0 / (eta * eta) + p1 / eta;
        row[(0, 11)] += 1.0 / (eta * eta) - p1 / eta + p0;
        row
    }

    /// The feedforward part of the outputs, `Q r`: `u₁ += Q₁ r`,
    /// `u₂ += γ N₂(0)⁻¹ (r − C₁ ξ)`.
    fn reference_outputs(&self, m: &mut ControllerMatrices) {
        let g2 = self.q2_gain();
        m.d[(0, 0)] += self.q1_gain();
        m.d[(1, 0)] += g2;
        m.c[(1, 4)] -= g2;
    }

    /// The run-time coefficients: [`Self::controller_state_space`] discretized by Tustin
    /// (trapezoidal rule, no pre-warp) at `ts` s, in the split form of
    /// [`crate::runtime::RawCoefficients`] with exact zeros outside the block structure
    /// ([`crate::runtime::phi_entry_allowed`]: the dense inverse's round-off there is set to
    /// 0; anything above 1e-12 of its row is [`DcfError::BrokenStructure`]), with the paper's
    /// input limits
    /// ([`PAPER_U_MAX`]: `ū₁ = 1 V`, `ū₂ = 5 V`) and PTOS gains `[h₁ h₂] = F₁` (Section III-C).
    pub fn runtime_coefficients(&self, ts: f64) -> Result<RawCoefficients, DcfError> {
        let f1 = [self.f_mat[(0, 0)], self.f_mat[(0, 1)]];
        self.runtime_coefficients_with(ts, PAPER_U_MAX, f1)
    }

    /// [`Self::runtime_coefficients`] with the input limits `u_max = [ū₁, ū₂]` (V, > 0) and
    /// the PTOS gains `ptos_h = [h₁, h₂]` (eqs. (38)–(41); the PTOS saturates at `ū₁`).
    ///
    /// ```
    /// use dcf::design::{TwoDofDesign, PAPER_F1, PAPER_U_MAX};
    /// let d = TwoDofDesign::paper()?;
    /// let raw = d.runtime_coefficients_with(2e-4, PAPER_U_MAX, PAPER_F1)?;
    /// assert_eq!(raw, d.runtime_coefficients(2e-4)?);
    /// assert!(d.runtime_coefficients_with(2e-4, [0.0, 5.0], PAPER_F1).is_err());
    /// # Ok::<(), dcf::design::DcfError>(())
    /// ```
    pub fn runtime_coefficients_with(
        &self,
        ts: f64,
        u_max: [f64; 2],
        ptos_h: [f64; 2],
    ) -> Result<RawCoefficients, DcfError> {
        check_runtime_settings(ts, u_max, ptos_h)?;
        let (sys, phi, gam) = self.tustin_dense(ts)?;
        let mut raw = RawCoefficients::default();
        structured_state_update(&phi, &gam, &mut raw)?;
        output_equation(&sys, &gam, &mut raw);
        raw.c_y = [1.0, 0.0, 1.0, 0.0];
        raw.u_max = u_max;
        raw.ptos = [ptos_h[0], ptos_h[1], self.plant.k1, u_max[0]];
        Ok(raw)
    }

    /// [`Self::controller_state_space`] and its dense Tustin `Φ = (I − A T/2)⁻¹ (I + A T/2)`,
    /// `Γ = (I − A T/2)⁻¹ B T/2` at `ts` s, before the block structure is imposed.
    pub(super) fn tustin_dense(
        &self,
        ts: f64,
    ) -> Result<(StateSpace, DMatrix<f64>, DMatrix<f64>), DcfError> {
        let sys = self.controller_state_space()?;
        let id = DMatrix::<f64>::identity(STATES, STATES);
        let m = (&id - sys.a() * (0.5 * ts))
            .try_inverse()
            .ok_or(DcfError::Plant(PlantError::SingularMatrix {
                what: "I − A T/2",
            }))?;
        let phi = &m * (&id + sys.a() * (0.5 * ts));
        let gam = &m * sys.b() * (0.5 * ts);
        Ok((sys, phi, gam))
    }
}

/// Relative size (to the largest entry of its row) below which an entry of the dense Tustin
/// `Φ`, `Γ` outside the realization's block structure is rounding residue of the inverse
/// `(I − A T/2)⁻¹`: `A` is exactly zero there and the structure is closed under inversion,
/// so only the LU's round-off lands there (< 1e-15 of the row for the paper's design, tested).
const STRUCTURE_RESIDUE: f64 = 1e-12;

/// `m[(i, j)]`, or exactly 0 where the block structure has no entry (`allowed` false) and
/// `m[(i, j)]` is rounding residue ([`STRUCTURE_RESIDUE`]); a larger value there means the
/// design broke the structure the run-time controller relies on.
fn structural(
    what: &'static str,
    m: &DMatrix<f64>,
    i: usize,
    j: usize,
    allowed: bool,
) -> Result<f64, DcfError> {
    let v = m[(i, j)];
    if allowed {
        return Ok(v);
    }
    let scale = m.row(i).amax();
    if v.abs() <= STRUCTURE_RESIDUE * scale {
        Ok(0.0)
    } else {
        Err(DcfError::BrokenStructure {
            what,
            row: i,
            col: j,
            value: v,
        })
    }
}
