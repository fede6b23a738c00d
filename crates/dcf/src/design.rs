//! Design time (std, `f64`, nalgebra): the DISO plant, the doubly coprime factorization of
//! eq. (7), the Bezout check of eq. (5), the R design (eqs. 21–24), the Q design (eqs. 30–31),
//! the loops of eqs. (26), (27), (35), margins and the γ search of eqs. (36)–(37), and the
//! export of the Tustin-discretized run-time controller ([`crate::runtime`]).
//!
//! # Units and sign convention
//! µm, V, s; frequencies in Hz unless a name says rad/s. The paper uses **positive feedback**,
//! `u = K₁ r + K₂ y` (eq. (8)); stability margins are therefore computed on the
//! negative-feedback loop `L = −G K₂` (and `−G₁K₂₁` for the LM loop).
//!
//! # Reading of the printed equations (decisions)
//! - The printed `A` lost a row; the PA block is in controllable form, the missing row is
//!   `[0 0 0 1]`, `B = [[0,0],[k₁,0],[0,0],[0,k₂]]`, `C = [1 0 1 0]` ([`DisoPlant::state_space`]).
//! - The printed `F₂ = −[0.286 3.7e-4]` is used as printed (it gives the 60 Hz pole pair). The
//!   paper's "200 Hz / 250 Hz estimator bandwidths" are per-block targets; the eigenvalues of
//!   the coupled 4×4 `A − LC` are about 208 Hz and 238 Hz (a test records them).
//! - Theorem 1's `‖(X NR)NW‖` is `‖(X − NR) Ñ W‖` (eq. (13)).
//! - `N_i⁻¹` in eqs. (21)–(22) is the inverse of the block transfer function
//!   `N_i = k_i/d_i(s)`, `d_i(s) = det(sI − A_i + B_i F_i)`; `R_i` is realized as
//!   `c_i · d_i(s)/(k_i (ηs+1)²) · X(s)` with `c₁ = 1 − β`, `c₂ = β` (biproper, stable).

use afc_core::Complex;
use diso_plant::{PlantError, StateSpace};
use nalgebra::DMatrix;
use std::fmt;
use std::vec::Vec;

type CMat = DMatrix<Complex<f64>>;

mod exact_plant;
mod factorization;
mod loops;
mod margins;
mod realization;

pub use exact_plant::{half_sine_shock, ExactPlant, HalfSineShock, ShockFilter};
pub use factorization::{Dcf, Factors};
pub use loops::Loops;
pub use margins::{continuous_margins, peak_abs, VIRTUAL_FS_HZ};

/// Why a design step was rejected. Every variant names the value and the rule.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DcfError {
    /// `A − BF` has an eigenvalue with real part `≥ 0`: `F` does not stabilize (eq. (7) needs
    /// `A − BF` Hurwitz). `re`, `im` in rad/s.
    StateFeedbackNotHurwitz {
        /// real part of the offending eigenvalue, rad/s
        re: f64,
        /// imaginary part, rad/s
        im: f64,
    },
    /// `A − LC` has an eigenvalue with real part `≥ 0`: `L` does not give a stable observer.
    ObserverNotHurwitz {
        /// real part of the offending eigenvalue, rad/s
        re: f64,
        /// imaginary part, rad/s
        im: f64,
    },
    /// A matrix has the wrong shape `(rows, columns)`.
    DimensionMismatch {
        /// which matrix (`"F"`, `"L"`)
        what: &'static str,
        /// required shape
        expected: (usize, usize),
        /// given shape
        found: (usize, usize),
    },
    /// A scalar parameter is outside its admissible range (`what` names parameter and rule).
    InvalidParameter {
        /// name and rule, e.g. `"eta > 0"`
        what: &'static str,
        /// the offending value
        value: f64,
    },
    /// An entry of the Tustin `Φ` or `Γ` outside the run-time realization's block structure
    /// ([`crate::runtime::phi_entry_allowed`]) is more than rounding residue.
    BrokenStructure {
        /// `"phi"` or `"gamma"`
        what: &'static str,
        /// row
        row: usize,
        /// column
        col: usize,
        /// the value
        value: f64,
    },
    /// A plant-model or discretization step failed.
    Plant(PlantError),
}

impl fmt::Display for DcfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StateFeedbackNotHurwitz { re, im } => write!(
                f,
                "A - BF has the eigenvalue {re} + {im}j rad/s with real part >= 0: F must make A - BF Hurwitz (eq. 7)"
            ),
            Self::ObserverNotHurwitz { re, im } => write!(
                f,
                "A - LC has the eigenvalue {re} + {im}j rad/s with real part >= 0: L must make A - LC Hurwitz (eq. 7)"
            ),
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => write!(
                f,
                "{what} has shape {found:?}, expected {expected:?}"
            ),
            Self::InvalidParameter { what, value } => {
                write!(f, "parameter {value} violates {what}")
            }
            Self::BrokenStructure {
                what,
                row,
                col,
                value,
            } => write!(
                f,
                "Tustin {what}[{row}][{col}] = {value} lies outside the run-time block structure (it must be rounding residue, < 1e-12 of its row)"
            ),
            Self::Plant(e) => write!(f, "plant model: {e}"),
        }
    }
}

impl std::error::Error for DcfError {}

impl From<PlantError> for DcfError {
    fn from(e: PlantError) -> Self {
        Self::Plant(e)
    }
}

fn param(what: &'static str, value: f64, ok: bool) -> Result<(), DcfError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(DcfError::InvalidParameter { what, value })
    }
}

/// The DISO plant of eqs. (17)–(19): `G₁ = k₁/s²` (LM), `G₂ = k₂/(s² + a s + b)` (PA),
/// `y = y₁ + y₂` (µm), inputs `u₁`, `u₂` (V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisoPlant {
    /// LM gain `k₁`, µm/(s²·V).
    pub k1: f64,
    /// PA gain `k₂`, µm/(s²·V).
    pub k2: f64,
    /// PA damping coefficient `a`, 1/s.
    pub a: f64,
    /// PA stiffness coefficient `b`, 1/s².
    pub b: f64,
}

impl DisoPlant {
    /// The paper's identified plant (Section III-A): `k₁ = 1.5e7`, `k₂ = 3e6`, `a = 1810`,
    /// `b = 1e6`.
    ///
    /// ```
    /// let p = dcf::design::DisoPlant::paper();
    /// assert_eq!((p.k1, p.k2, p.a, p.b), (1.5e7, 3.0e6, 1810.0, 1.0e6));
    /// ```
    pub fn paper() -> Self {
        Self {
            k1: PAPER_K1,
            k2: PAPER_K2,
            a: PAPER_A,
            b: PAPER_B,
        }
    }

    /// The plant with a payload `m` (kg) on an LM of moving mass `m0` (kg): `k₁` scaled by
    /// `m0/(m0 + m)` (same force constant, larger mass). Rejects `m0 ≤ 0` or `m < 0`.
    ///
    /// ```
    /// let p = dcf::design::DisoPlant::paper().with_payload(5.0, 1.0)?;
    /// assert!((p.k1 - 1.5e7 * 5.0 / 6.0).abs() < 1e-6);
    /// # Ok::<(), dcf::design::DcfError>(())
    /// ```
    pub fn with_payload(&self, m0_kg: f64, m_kg: f64) -> Result<Self, DcfError> {
        param("moving mass m0 > 0 kg", m0_kg, m0_kg > 0.0)?;
        param("payload m >= 0 kg", m_kg, m_kg >= 0.0)?;
        Ok(Self {
            k1: self.k1 * m0_kg / (m0_kg + m_kg),
            ..*self
        })
    }

    /// State space of eq. (6) with the state `[y₁, ẏ₁, y₂, ẏ₂]` (µm, µm/s):
    /// `A = diag([[0,1],[0,0]], [[0,1],[−b,−a]])`, `B = [[0,0],[k₁,0],[0,0],[0,k₂]]`,
    /// `C = [1 0 1 0]`, `D = 0` (the printed `A` lost the row `[0 0 0 1]`).
    ///
    /// ```
    /// use diso_plant::ContinuousResponse;
    /// let g = dcf::design::DisoPlant::paper().state_space()?;
    /// let g1 = g.response_matrix(100.0)[(0, 0)]; // k1/(j100)^2
    /// assert!((g1.re + 1.5e7 / 1e4).abs() < 1e-6);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn state_space(&self) -> Result<StateSpace, PlantError> {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, //
                0.0, 0.0, 0.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                0.0, 0.0, -self.b, -self.a,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, self.k1, 0.0, 0.0, 0.0, 0.0, self.k2]);
        let c = DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]);
        StateSpace::new(a, b, c, DMatrix::zeros(1, 2))
    }

    /// `G₁(s)` (µm/V) at complex `s` (rad/s).
    pub fn g1(&self, s: Complex<f64>) -> Complex<f64> {
        Complex::new(self.k1, 0.0) / (s * s)
    }

    /// `G₂(s)` (µm/V) at complex `s` (rad/s).
    pub fn g2(&self, s: Complex<f64>) -> Complex<f64> {
        Complex::new(self.k2, 0.0) / (s * s + s * self.a + self.b)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::runtime::{gamma_entry_allowed, phi_entry_allowed, STATES};

    /// The state space of eq. (6) reproduces G₁ = k₁/s² and G₂ = k₂/(s² + as + b) of eqs.
    /// (17)–(18) (1e-12 relative: one 4×4 solve).
    #[test]
    fn state_space_eq6_matches_eqs_17_18() {
        let p = DisoPlant::paper();
        let g = p.state_space().unwrap();
        for f in [0.5, 10.0, 159.0, 3000.0] {
            let h = g.response_matrix(core::f64::consts::TAU * f);
            let s = jw(f);
            assert!((h[(0, 0)] - p.g1(s)).norm() <= 1e-12 * p.g1(s).norm());
            assert!((h[(0, 1)] - p.g2(s)).norm() <= 1e-12 * p.g2(s).norm());
        }
    }

    /// `N_i(0)`: `N₁(0) = 1/F₁[0]` (LM: `k₁/(k₁ F₁[0])`), `N₂(0) = k₂/(b + k₂F₂[0])`.
    #[test]
    fn n_dc_of_the_blocks() {
        let d = TwoDofDesign::paper().unwrap();
        assert!((d.n_dc(0) - 1.0 / 0.0024).abs() < 1e-9);
        assert!((d.n_dc(1) - 3e6 / (1e6 - 3e6 * 0.286)).abs() < 1e-9);
        let fa = d.dcf().factors(Complex::new(0.0, 0.0));
        assert!((fa.n[(0, 0)].re - d.n_dc(0)).abs() < 1e-9);
        assert!((fa.n[(0, 1)].re - d.n_dc(1)).abs() < 1e-9);
    }

    /// Outside the run-time block structure the dense Tustin `Φ`, `Γ` hold only the LU's
    /// round-off: below 1e-15 of their row's largest entry (the threshold that
    /// `runtime_coefficients` sets to exact zero is 1e-12), at 1 kHz, 5 kHz and 20 kHz.
    #[test]
    fn dense_tustin_outside_the_block_structure_is_round_off() {
        let d = TwoDofDesign::paper().unwrap();
        for ts in [1e-3, 2e-4, 5e-5] {
            let (_, phi, gam) = d.tustin_dense(ts).unwrap();
            let mut worst: f64 = 0.0;
            for i in 0..STATES {
                for j in 0..STATES {
                    if !phi_entry_allowed(i, j) {
                        worst = worst.max(phi[(i, j)].abs() / phi.row(i).amax());
                    }
                }
                for j in 0..4 {
                    if !gamma_entry_allowed(i, j) {
                        worst = worst.max(gam[(i, j)].abs() / gam.row(i).amax());
                    }
                }
            }
            assert!(worst < 1e-15, "{ts}: {worst:e}");
        }
    }
}

/// `j 2π f` for `f` in Hz.
pub fn jw(f_hz: f64) -> Complex<f64> {
    Complex::new(0.0, core::f64::consts::TAU * f_hz)
}

/// The DSA 2-DOF design of Section III-B: plant, gains `F`, `L` (eq. (20)), `η`, `β` (R,
/// eqs. 21–24), `γ` (Q, eqs. 30–31).
#[derive(Clone, Debug, PartialEq)]
pub struct TwoDofDesign {
    plant: DisoPlant,
    f_mat: DMatrix<f64>,
    l_mat: DMatrix<f64>,
    eta: f64,
    beta: f64,
    gamma: f64,
    dcf: Dcf,
    /// the disturbance filter `W` of `T_yd`
    shock: ShockFilter,
    /// `d_i(s) = s² + p1_i s + p0_i` of block i under state feedback
    d_coef: [[f64; 2]; 2],
}

/// Rejects `η ≤ 0` s, `β ∉ [0, 1]`, `γ ∉ [0, 1]` and plant gains `k₁`, `k₂` that are not > 0.
fn check_design_parameters(
    plant: &DisoPlant,
    eta: f64,
    beta: f64,
    gamma: f64,
) -> Result<(), DcfError> {
    param("eta > 0", eta, eta > 0.0)?;
    param("beta in [0, 1]", beta, (0.0..=1.0).contains(&beta))?;
    param("gamma in [0, 1]", gamma, (0.0..=1.0).contains(&gamma))?;
    for (what, v) in [("k1 > 0", plant.k1), ("k2 > 0", plant.k2)] {
        param(what, v, v > 0.0)?;
    }
    Ok(())
}

/// `F = diag(F₁, F₂)` (2×4, eq. (20)).
fn block_diagonal_gain(f1: [f64; 2], f2: [f64; 2]) -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 4, &[f1[0], f1[1], 0.0, 0.0, 0.0, 0.0, f2[0], f2[1]])
}

/// `[p1_i, p0_i]` of `d_i(s) = s² + p1_i s + p0_i = det(sI − A_i + B_i F_i)` per block:
/// `d₁ = s² + k₁F₁[1] s + k₁F₁[0]`, `d₂ = s² + (a + k₂F₂[1]) s + (b + k₂F₂[0])`.
fn closed_loop_block_coefficients(plant: &DisoPlant, f1: [f64; 2], f2: [f64; 2]) -> [[f64; 2]; 2] {
    [
        [plant.k1 * f1[1], plant.k1 * f1[0]],
        [plant.a + plant.k2 * f2[1], plant.b + plant.k2 * f2[0]],
    ]
}

// The paper's setup (plant, gains, η, β, γ, limits, thresholds, shock, Section IV values),
// generated from `scenarios/dcf.toml` by `sim-harness` (`src/sourcegen/dcf.rs`).
include!("paper_data.rs");

impl TwoDofDesign {
    /// The paper's design (plant of Section III-A, gains of eq. (20), η = 6.4e-4, β = 0.8,
    /// γ = 0.5).
    ///
    /// ```
    /// let d = dcf::design::TwoDofDesign::paper()?;
    /// assert_eq!((d.eta(), d.beta(), d.gamma()), (6.4e-4, 0.8, 0.5));
    /// # Ok::<(), dcf::design::DcfError>(())
    /// ```
    pub fn paper() -> Result<Self, DcfError> {
        Self::new(
            DisoPlant::paper(),
            PAPER_F1,
            PAPER_F2,
            PAPER_L,
            PAPER_ETA,
            PAPER_BETA,
            PAPER_GAMMA,
        )
    }

    /// A design from the plant, the block gains `F₁`, `F₂` (F = diag(F₁, F₂), eq. (20)), the
    /// observer gain `L` (4×1), `η > 0` (s), `β ∈ [0, 1]`, `γ ∈ [0, 1]`.
    ///
    /// ```
    /// use dcf::design::*;
    /// let e = TwoDofDesign::new(DisoPlant::paper(), PAPER_F1, PAPER_F2, PAPER_L, -1.0, 0.8, 0.5);
    /// assert!(matches!(e, Err(DcfError::InvalidParameter { what: "eta > 0", .. })));
    /// ```
    pub fn new(
        plant: DisoPlant,
        f1: [f64; 2],
        f2: [f64; 2],
        l: [f64; 4],
        eta: f64,
        beta: f64,
        gamma: f64,
    ) -> Result<Self, DcfError> {
        check_design_parameters(&plant, eta, beta, gamma)?;
        let f_mat = block_diagonal_gain(f1, f2);
        let l_mat = DMatrix::from_column_slice(4, 1, &l);
        let dcf = Dcf::new(&plant.state_space()?, &f_mat, &l_mat)?;
        let d_coef = closed_loop_block_coefficients(&plant, f1, f2);
        Ok(Self {
            plant,
            f_mat,
            l_mat,
            eta,
            beta,
            gamma,
            dcf,
            shock: ShockFilter::paper(),
            d_coef,
        })
    }

    /// The same design with the disturbance filter `W` of `T_yd` (eq. (13)) set to `w`
    /// (default [`ShockFilter::paper`]).
    pub fn with_shock_filter(&self, w: ShockFilter) -> Self {
        Self {
            shock: w,
            ..self.clone()
        }
    }

    /// The disturbance filter `W` of `T_yd`.
    pub fn shock_filter(&self) -> ShockFilter {
        self.shock
    }

    /// The same design with another `γ`.
    pub fn with_gamma(&self, gamma: f64) -> Result<Self, DcfError> {
        param("gamma in [0, 1]", gamma, (0.0..=1.0).contains(&gamma))?;
        Ok(Self {
            gamma,
            ..self.clone()
        })
    }

    /// The plant the design was made for (simulate another one, e.g.
    /// [`DisoPlant::with_payload`], to evaluate robustness without redesigning).
    pub fn plant(&self) -> DisoPlant {
        self.plant
    }
    /// `F = diag(F₁, F₂)` (2×4).
    pub fn f(&self) -> &DMatrix<f64> {
        &self.f_mat
    }
    /// `L` (4×1).
    pub fn l(&self) -> &DMatrix<f64> {
        &self.l_mat
    }
    /// `η`, s.
    pub fn eta(&self) -> f64 {
        self.eta
    }
    /// `β`.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// `γ`.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// The factorization of eq. (7).
    pub fn dcf(&self) -> &Dcf {
        &self.dcf
    }

    /// State-feedback pole pairs as natural frequencies `|λ|/2π`, Hz, ascending (one value per
    /// pole, so 4 values: two per block).
    pub fn state_feedback_poles_hz(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .dcf
            .state_feedback_poles()
            .iter()
            .map(|z| z.norm() / core::f64::consts::TAU)
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}
