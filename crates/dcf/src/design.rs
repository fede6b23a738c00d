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

use afc_core::frequency::FnResponse;
use afc_core::Complex;
use diso_plant::analysis::{self, Margins};
use diso_plant::{c2d, PlantError, StateSpace};
use nalgebra::DMatrix;
use std::fmt;
use std::vec::Vec;

use crate::runtime::{gamma_entry_allowed, phi_entry_allowed, RawCoefficients, STATES};

type CMat = DMatrix<Complex<f64>>;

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

/// The eight factors of eq. (7) at one complex frequency `s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Factors {
    /// `N = C (sI − A + BF)⁻¹ B` (p×m)
    pub n: CMat,
    /// `D = I − F (sI − A + BF)⁻¹ B` (m×m)
    pub d: CMat,
    /// `Ñ = C (sI − A + LC)⁻¹ B` (p×m)
    pub nt: CMat,
    /// `D̃ = I − C (sI − A + LC)⁻¹ L` (p×p)
    pub dt: CMat,
    /// `X = I + C (sI − A + BF)⁻¹ L` (p×p)
    pub x: CMat,
    /// `X̃ = I + F (sI − A + LC)⁻¹ B` (m×m)
    pub xt: CMat,
    /// `Y = −F (sI − A + BF)⁻¹ L` (m×p)
    pub y: CMat,
    /// `Ỹ = −F (sI − A + LC)⁻¹ L` (m×p)
    pub yt: CMat,
}

/// A doubly coprime factorization of `G = C (sI − A)⁻¹ B` built from a state-feedback gain
/// `F` and an observer gain `L` (eq. (7), after Nett et al.).
#[derive(Clone, Debug, PartialEq)]
pub struct Dcf {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    f: DMatrix<f64>,
    l: DMatrix<f64>,
    af: DMatrix<f64>,
    al: DMatrix<f64>,
}

fn to_c(m: &DMatrix<f64>) -> CMat {
    m.map(|v| Complex::new(v, 0.0))
}

fn first_unstable(m: &DMatrix<f64>) -> Option<Complex<f64>> {
    diso_plant::ss::eigenvalues(m)
        .into_iter()
        .filter(|z| z.re >= 0.0 || z.re.is_nan())
        .max_by(|p, q| p.re.total_cmp(&q.re))
}

impl Dcf {
    /// The factorization for `(A, B, C)` of `plant` (its `D` must be 0, else
    /// [`DcfError::InvalidParameter`]) and gains `F` (m×n), `L` (n×p). Rejects gains for which `A − BF` or `A − LC` is not Hurwitz, naming the
    /// offending eigenvalue (the one of largest real part).
    ///
    /// ```
    /// use dcf::design::{Dcf, DcfError, DisoPlant, TwoDofDesign};
    /// use nalgebra::DMatrix;
    /// let g = DisoPlant::paper().state_space()?;
    /// let d = TwoDofDesign::paper()?;
    /// assert!(Dcf::new(&g, d.f(), d.l()).is_ok());
    /// // F = 0 leaves the LM double integrator: eigenvalue 0 is rejected
    /// let e = Dcf::new(&g, &DMatrix::zeros(2, 4), d.l()).unwrap_err();
    /// assert!(matches!(e, DcfError::StateFeedbackNotHurwitz { re, .. } if re == 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(plant: &StateSpace, f: &DMatrix<f64>, l: &DMatrix<f64>) -> Result<Self, DcfError> {
        let (n, m, p) = (plant.order(), plant.inputs(), plant.outputs());
        for (what, mat, shape) in [("F", f, (m, n)), ("L", l, (n, p))] {
            if mat.shape() != shape {
                return Err(DcfError::DimensionMismatch {
                    what,
                    expected: shape,
                    found: mat.shape(),
                });
            }
            if let Some(v) = mat.iter().find(|v| !v.is_finite()) {
                return Err(DcfError::InvalidParameter {
                    what: "gain entries must be finite",
                    value: *v,
                });
            }
        }
        if let Some(v) = plant.d().iter().find(|v| **v != 0.0) {
            return Err(DcfError::InvalidParameter {
                what: "plant D = 0 (eq. 7 is for a strictly proper G)",
                value: *v,
            });
        }
        let (a, b, c) = (plant.a().clone(), plant.b().clone(), plant.c().clone());
        let af = &a - &b * f;
        let al = &a - l * &c;
        if let Some(z) = first_unstable(&af) {
            return Err(DcfError::StateFeedbackNotHurwitz { re: z.re, im: z.im });
        }
        if let Some(z) = first_unstable(&al) {
            return Err(DcfError::ObserverNotHurwitz { re: z.re, im: z.im });
        }
        Ok(Self {
            a,
            b,
            c,
            f: f.clone(),
            l: l.clone(),
            af,
            al,
        })
    }

    /// Eigenvalues of `A − BF` (rad/s).
    pub fn state_feedback_poles(&self) -> Vec<Complex<f64>> {
        diso_plant::ss::eigenvalues(&self.af)
    }

    /// Eigenvalues of `A − LC` (rad/s).
    pub fn observer_poles(&self) -> Vec<Complex<f64>> {
        diso_plant::ss::eigenvalues(&self.al)
    }

    /// `A − BF`.
    pub fn a_f(&self) -> &DMatrix<f64> {
        &self.af
    }

    /// All eight factors of eq. (7) at complex `s` (rad/s).
    pub fn factors(&self, s: Complex<f64>) -> Factors {
        let n = self.a.nrows();
        let id = CMat::identity(n, n) * s;
        let inv = |m: &DMatrix<f64>| {
            (&id - to_c(m))
                .try_inverse()
                .unwrap_or_else(|| CMat::from_element(n, n, Complex::new(f64::NAN, f64::NAN)))
        };
        let (rf, rl) = (inv(&self.af), inv(&self.al));
        let (b, c, f, l) = (to_c(&self.b), to_c(&self.c), to_c(&self.f), to_c(&self.l));
        let (m, p) = (b.ncols(), c.nrows());
        let im = CMat::identity(m, m);
        let ip = CMat::identity(p, p);
        Factors {
            n: &c * &rf * &b,
            d: &im - &f * &rf * &b,
            nt: &c * &rl * &b,
            dt: &ip - &c * &rl * &l,
            x: &ip + &c * &rf * &l,
            xt: &im + &f * &rl * &b,
            y: -(&f * &rf * &l),
            yt: -(&f * &rl * &l),
        }
    }

    /// Largest entry magnitude of `[[X̃, −Ỹ], [−Ñ, D̃]]·[[D, Y], [N, X]] − I` at `s` (eq. (5)).
    ///
    /// ```
    /// use dcf::design::TwoDofDesign;
    /// use afc_core::Complex;
    /// let d = TwoDofDesign::paper()?;
    /// assert!(d.dcf().bezout_residual(Complex::new(0.0, 1000.0)) < 1e-9);
    /// # Ok::<(), dcf::design::DcfError>(())
    /// ```
    pub fn bezout_residual(&self, s: Complex<f64>) -> f64 {
        let fa = self.factors(s);
        let (m, p) = (fa.d.nrows(), fa.x.nrows());
        let mut left = CMat::zeros(m + p, m + p);
        left.view_mut((0, 0), (m, m)).copy_from(&fa.xt);
        left.view_mut((0, m), (m, p)).copy_from(&(-&fa.yt));
        left.view_mut((m, 0), (p, m)).copy_from(&(-&fa.nt));
        left.view_mut((m, m), (p, p)).copy_from(&fa.dt);
        let mut right = CMat::zeros(m + p, m + p);
        right.view_mut((0, 0), (m, m)).copy_from(&fa.d);
        right.view_mut((0, m), (m, p)).copy_from(&fa.y);
        right.view_mut((m, 0), (p, m)).copy_from(&fa.n);
        right.view_mut((m, m), (p, p)).copy_from(&fa.x);
        let r = left * right - CMat::identity(m + p, m + p);
        r.iter().map(|z| z.norm()).fold(0.0, f64::max)
    }
}

/// `j 2π f` for `f` in Hz.
pub fn jw(f_hz: f64) -> Complex<f64> {
    Complex::new(0.0, core::f64::consts::TAU * f_hz)
}

/// Sample rate of the virtual sampling through which continuous loops are handed to
/// [`diso_plant::analysis::margins`] (which is written for discrete loops): the response
/// `L(e^{jωT})` is defined as `L_c(j ω)` with `ω = ωT · fs_v`, an exact change of variable,
/// so the margins scan `LOW_FREQ_FRACTION · fs_v/2 = 1 Hz` to `fs_v/2 = 100 kHz`.
pub const VIRTUAL_FS_HZ: f64 = 200_000.0;

/// Margins of a continuous negative-feedback loop `l(s)` via [`VIRTUAL_FS_HZ`].
pub fn continuous_margins(l: impl Fn(Complex<f64>) -> Complex<f64>) -> Margins {
    let resp = FnResponse(move |wt: f64| l(Complex::new(0.0, wt * VIRTUAL_FS_HZ)));
    analysis::margins(&resp, VIRTUAL_FS_HZ)
}

/// Frequency responses of one 2-DOF design at one frequency (all at `s = jω`).
#[derive(Clone, Debug, PartialEq)]
pub struct Loops {
    /// `K₁` (2×1), V/µm, eq. (9)
    pub k1: CMat,
    /// `K₂` (2×1), V/µm, eq. (10)
    pub k2: CMat,
    /// `OL = G K₂`, eq. (26) (positive-feedback loop gain)
    pub ol: Complex<f64>,
    /// `OL₁ = G₁ K₂₁`
    pub ol1: Complex<f64>,
    /// `OL₂ = G₂ K₂₂`
    pub ol2: Complex<f64>,
    /// `Γ = OL₁/OL₂`, eq. (27)
    pub gamma: Complex<f64>,
    /// `T_yr = N Q`, eqs. (12), (35)
    pub tyr: Complex<f64>,
    /// `T_yd = (X − NR) Ñ W`, eq. (13), with `W = [0.05/(0.0008 s + 1); 0]` (the design's
    /// [`ShockFilter`])
    pub tyd: Complex<f64>,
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
        param("eta > 0", eta, eta > 0.0)?;
        param("beta in [0, 1]", beta, (0.0..=1.0).contains(&beta))?;
        param("gamma in [0, 1]", gamma, (0.0..=1.0).contains(&gamma))?;
        for (what, v) in [("k1 > 0", plant.k1), ("k2 > 0", plant.k2)] {
            param(what, v, v > 0.0)?;
        }
        let f_mat =
            DMatrix::from_row_slice(2, 4, &[f1[0], f1[1], 0.0, 0.0, 0.0, 0.0, f2[0], f2[1]]);
        let l_mat = DMatrix::from_column_slice(4, 1, &l);
        let ss = plant.state_space()?;
        let dcf = Dcf::new(&ss, &f_mat, &l_mat)?;
        // d_1 = s² + k1 F1[1] s + k1 F1[0];  d_2 = s² + (a + k2 F2[1]) s + (b + k2 F2[0])
        let d_coef = [
            [plant.k1 * f1[1], plant.k1 * f1[0]],
            [plant.a + plant.k2 * f2[1], plant.b + plant.k2 * f2[0]],
        ];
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

    /// `d_i(s)` of block `i` (0 = LM, 1 = PA) under state feedback.
    fn d_i(&self, i: usize, s: Complex<f64>) -> Complex<f64> {
        let [p1, p0] = self.d_coef[i];
        s * s + s * p1 + p0
    }

    fn k_i(&self, i: usize) -> f64 {
        if i == 0 {
            self.plant.k1
        } else {
            self.plant.k2
        }
    }

    /// `N_i(0) = k_i / d_i(0)`, µm/V.
    pub fn n_dc(&self, i: usize) -> f64 {
        self.k_i(i) / self.d_coef[i][1]
    }

    /// `R = [R₁; R₂]` (eqs. 21–24) at `s`: `R_i = N_i⁻¹ X r_i`, V/µm.
    pub fn r(&self, s: Complex<f64>) -> [Complex<f64>; 2] {
        let x = self.dcf.factors(s).x[(0, 0)];
        let lag = (s * self.eta + 1.0).powi(2);
        let c = [1.0 - self.beta, self.beta];
        [0, 1].map(|i| x * self.d_i(i, s) / self.k_i(i) * c[i] / lag)
    }

    /// `Q = [Q₁; Q₂]` (eqs. 30–31) at `s`: `Q₁ = N₁(0)⁻¹`, `Q₂ = γ N₂(0)⁻¹ (1 − N₁/N₁(0))`.
    pub fn q(&self, s: Complex<f64>) -> [Complex<f64>; 2] {
        let n1 = self.plant.k1 / self.d_i(0, s);
        let q1 = Complex::new(1.0 / self.n_dc(0), 0.0);
        let q2 = (Complex::new(1.0, 0.0) - n1 / self.n_dc(0)) * (self.gamma / self.n_dc(1));
        [q1, q2]
    }

    /// All loops at `s = jω` (`s` must not be a plant pole, i.e. `s ≠ 0`).
    pub fn loops(&self, s: Complex<f64>) -> Loops {
        let fa = self.dcf.factors(s);
        let r = self.r(s);
        let q = self.q(s);
        let rm = CMat::from_column_slice(2, 1, &r);
        let qm = CMat::from_column_slice(2, 1, &q);
        let m = &fa.xt - &rm * &fa.nt;
        let minv = m
            .try_inverse()
            .unwrap_or_else(|| CMat::from_element(2, 2, Complex::new(f64::NAN, 0.0)));
        let k1 = &minv * &qm;
        let k2 = &minv * (&fa.yt - &rm * &fa.dt);
        let (g1, g2) = (self.plant.g1(s), self.plant.g2(s));
        let ol1 = g1 * k2[(0, 0)];
        let ol2 = g2 * k2[(1, 0)];
        let w = self.shock.response(s);
        let xnr = fa.x[(0, 0)] - (fa.n.clone() * &rm)[(0, 0)];
        Loops {
            tyr: (fa.n.clone() * &qm)[(0, 0)],
            tyd: xnr * fa.nt[(0, 0)] * w,
            k1,
            k2,
            ol: ol1 + ol2,
            ol1,
            ol2,
            gamma: ol1 / ol2,
        }
    }

    /// `OL` by the closed form of eq. (26):
    /// `(Y₁G₁ + Y₂G₂ − X/(ηs+1)²) / (X (1 − 1/(ηs+1)²))`. Note: with the signs of eq. (7),
    /// `Y` is (2×1) and `Y_i` its entries.
    pub fn ol_eq26(&self, s: Complex<f64>) -> Complex<f64> {
        let fa = self.dcf.factors(s);
        let x = fa.x[(0, 0)];
        let lag = (s * self.eta + 1.0).powi(2);
        let one = Complex::new(1.0, 0.0);
        (fa.y[(0, 0)] * self.plant.g1(s) + fa.y[(1, 0)] * self.plant.g2(s) - x / lag)
            / (x * (one - one / lag))
    }

    /// `Γ` by the closed form of eq. (27):
    /// `(X(1−β) − (ηs+1)² Y₁G₁) / (Xβ − (ηs+1)² Y₂G₂)`.
    pub fn gamma_eq27(&self, s: Complex<f64>) -> Complex<f64> {
        let fa = self.dcf.factors(s);
        let x = fa.x[(0, 0)];
        let lag = (s * self.eta + 1.0).powi(2);
        (x * (1.0 - self.beta) - lag * fa.y[(0, 0)] * self.plant.g1(s))
            / (x * self.beta - lag * fa.y[(1, 0)] * self.plant.g2(s))
    }

    /// `T_yr` by eq. (35): `T₁ + γ T₂ (1 − T₁)`, `T_i = N_i/N_i(0)` (eqs. 33–34).
    pub fn tyr_eq35(&self, s: Complex<f64>) -> Complex<f64> {
        let t1 = self.plant.k1 / self.d_i(0, s) / self.n_dc(0);
        let t2 = self.plant.k2 / self.d_i(1, s) / self.n_dc(1);
        t1 + t2 * (Complex::new(1.0, 0.0) - t1) * self.gamma
    }

    /// Margins of the DSA loop `L = −G K₂` (continuous design, eq. (26)).
    pub fn dsa_margins(&self) -> Margins {
        continuous_margins(|s| -self.loops(s).ol)
    }

    /// Margins of the LM-only loop `L = −G₁ K₂₁`.
    pub fn lm_margins(&self) -> Margins {
        continuous_margins(|s| -self.loops(s).ol1)
    }

    /// Margins of `Γ` (eq. (27)) read as a loop: the PQ-method phase margin
    /// `180° + ∠Γ` at `|Γ| = 1` (no sign change: `Γ` is a ratio of two loops of the same
    /// sign).
    pub fn gamma_margins(&self) -> Margins {
        continuous_margins(|s| self.loops(s).gamma)
    }

    /// `‖T_yr‖∞` over a log grid 0.1 Hz – 10 kHz (2000 points/decade) refined by a parabola
    /// through the largest point and its neighbours. `(peak, at_hz)`.
    pub fn tyr_peak(&self) -> (f64, f64) {
        peak_abs(|f| self.tyr_eq35(jw(f)), 0.1, 1.0e4, 2000)
    }

    /// Continuous state space of `u = D Q r` (2 outputs, V per µm of `r`): by eq. (29)
    /// `y_i = N_i Q_i r`, hence `u = D Q r`. States `[ξ (LM model, 2), η₁ (2), η₂ (2)]`.
    pub fn reference_to_input(&self) -> Result<StateSpace, DcfError> {
        let af = self.dcf.a_f();
        let (k1, k2) = (self.plant.k1, self.plant.k2);
        let f1 = [self.f_mat[(0, 0)], self.f_mat[(0, 1)]];
        let f2 = [self.f_mat[(1, 2)], self.f_mat[(1, 3)]];
        let q1 = 1.0 / self.n_dc(0);
        let g2 = self.gamma / self.n_dc(1);
        let a1 = af.view((0, 0), (2, 2)).into_owned();
        let a2 = af.view((2, 2), (2, 2)).into_owned();
        let mut a = DMatrix::zeros(6, 6);
        let mut b = DMatrix::zeros(6, 1);
        let mut c = DMatrix::zeros(2, 6);
        let mut d = DMatrix::zeros(2, 1);
        // ξ' = A1F ξ + B1 Q1 r ;  q2 = g2 (r − ξ_0)
        a.view_mut((0, 0), (2, 2)).copy_from(&a1);
        b[(1, 0)] = k1 * q1;
        // η1' = A1F η1 + B1 Q1 r ; u1 = Q1 r − F1 η1     (D1 Q1 r)
        a.view_mut((2, 2), (2, 2)).copy_from(&a1);
        b[(3, 0)] = k1 * q1;
        c[(0, 2)] = -f1[0];
        c[(0, 3)] = -f1[1];
        d[(0, 0)] = q1;
        // η2' = A2F η2 + B2 q2 ; u2 = q2 − F2 η2         (D2 Q2 r)
        a.view_mut((4, 4), (2, 2)).copy_from(&a2);
        b[(5, 0)] = k2 * g2;
        a[(5, 0)] = -k2 * g2;
        c[(1, 0)] = -g2;
        c[(1, 4)] = -f2[0];
        c[(1, 5)] = -f2[1];
        d[(1, 0)] = g2;
        Ok(StateSpace::new(a, b, c, d)?)
    }

    /// Peak `|u₂|` (V) of the ideal (unsaturated, LTI) response to a step of `step_um` µm,
    /// from the exact ZOH step response of [`Self::reference_to_input`] on a 2 µs grid over
    /// 0.1 s. With the biproper `D₂Q₂` the jump at `t = 0⁺` (`γ r/N₂(0)`) is included.
    pub fn u2_step_peak(&self, step_um: f64) -> Result<f64, DcfError> {
        let sys = self.reference_to_input()?;
        let dt = 2e-6;
        let gd = c2d::zoh(&sys, dt)?;
        let n = gd.order();
        let mut x = DMatrix::<f64>::zeros(n, 1);
        let mut peak: f64 = 0.0;
        let u = DMatrix::from_element(1, 1, step_um);
        for _ in 0..50_000 {
            let y = gd.c() * &x + gd.d() * &u;
            peak = peak.max(y[(1, 0)].abs());
            x = gd.a() * &x + gd.b() * &u;
        }
        Ok(peak)
    }

    /// γ search of eqs. (36)–(37): the largest `γ ∈ [0, 1]` with `‖T_yr‖∞ ≤ tyr_max` and
    /// peak `|u₂| ≤ u2_max` V for a step of `step_um` µm (the PA range, 15 µm). Scans γ in
    /// steps of 0.02 and bisects the first infeasible cell to 1e-4. `None` if even γ = 0
    /// is infeasible.
    pub fn gamma_search(
        &self,
        tyr_max: f64,
        u2_max: f64,
        step_um: f64,
    ) -> Result<Option<f64>, DcfError> {
        let feasible = |g: f64| -> Result<bool, DcfError> {
            let d = self.with_gamma(g)?;
            Ok(d.tyr_peak().0 <= tyr_max && d.u2_step_peak(step_um)? <= u2_max)
        };
        if !feasible(0.0)? {
            return Ok(None);
        }
        let mut lo = 0.0;
        for i in 1..=50 {
            let g = f64::from(i) * 0.02;
            if feasible(g)? {
                lo = g;
            } else {
                let mut hi = g;
                while hi - lo > 1e-4 {
                    let mid = 0.5 * (lo + hi);
                    if feasible(mid)? {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return Ok(Some(lo));
            }
        }
        Ok(Some(lo))
    }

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
        let n = STATES;
        let (a, b, c) = (
            self.plant.state_space()?.a().clone(),
            self.plant.state_space()?.b().clone(),
            DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 1.0, 0.0]),
        );
        let l = &self.l_mat;
        let af = self.dcf.a_f().clone();
        let eta = self.eta;
        let q1 = 1.0 / self.n_dc(0);
        let g2 = self.gamma / self.n_dc(1);
        let mut ac = DMatrix::<f64>::zeros(n, n);
        let mut bc = DMatrix::<f64>::zeros(n, 4);
        let mut cc = DMatrix::<f64>::zeros(2, n);
        let mut dc = DMatrix::<f64>::zeros(2, 4);
        // observer: x̂' = (A − LC) x̂ + L y + B uᵃ
        ac.view_mut((0, 0), (4, 4)).copy_from(&(&a - l * &c));
        bc.view_mut((0, 1), (4, 1)).copy_from(l);
        bc.view_mut((0, 2), (4, 2)).copy_from(&b);
        // LM model ξ
        ac.view_mut((4, 4), (2, 2))
            .copy_from(&af.view((0, 0), (2, 2)).into_owned());
        bc[(5, 0)] = self.plant.k1 * q1;
        // ζ' = A_F ζ + L (y − C x̂)
        ac.view_mut((6, 6), (4, 4)).copy_from(&af);
        ac.view_mut((6, 0), (4, 4)).copy_from(&(-(l * &c)));
        bc.view_mut((6, 1), (4, 1)).copy_from(l);
        // χ = C ζ − C x̂ + y as a row over [z | w]
        let mut chi_z = DMatrix::<f64>::zeros(1, n);
        chi_z.view_mut((0, 6), (1, 4)).copy_from(&c);
        chi_z.view_mut((0, 0), (1, 4)).copy_from(&(-&c));
        let chi_y = 1.0;
        // q1' = (χ − q1)/η ; q2' = (q1 − q2)/η
        for j in 0..n {
            ac[(10, j)] = chi_z[(0, j)] / eta;
        }
        ac[(10, 10)] -= 1.0 / eta;
        bc[(10, 1)] = chi_y / eta;
        ac[(11, 10)] = 1.0 / eta;
        ac[(11, 11)] = -1.0 / eta;
        // outputs
        let cgain = [1.0 - self.beta, self.beta];
        for i in 0..2 {
            let [p1, p0] = self.d_coef[i];
            let kk = cgain[i] / self.k_i(i);
            // ρ_i = (χ − 2q1 + q2)/η² + p1 (q1 − q2)/η + p0 q2  ;  u_i −= kk ρ_i
            let mut row = chi_z.clone() / (eta * eta);
            row[(0, 10)] += -2.0 / (eta * eta) + p1 / eta;
            row[(0, 11)] += 1.0 / (eta * eta) - p1 / eta + p0;
            for j in 0..n {
                cc[(i, j)] -= kk * row[(0, j)];
            }
            dc[(i, 1)] -= kk * chi_y / (eta * eta);
            // −F x̂
            for j in 0..4 {
                cc[(i, j)] -= self.f_mat[(i, j)];
            }
        }
        // Q r
        dc[(0, 0)] += q1;
        dc[(1, 0)] += g2;
        cc[(1, 4)] -= g2;
        Ok(StateSpace::new(ac, bc, cc, dc)?)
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
        param("ts > 0", ts, ts > 0.0)?;
        param("u_max[0] > 0 V", u_max[0], u_max[0] > 0.0)?;
        param("u_max[1] > 0 V", u_max[1], u_max[1] > 0.0)?;
        param("PTOS h1 > 0", ptos_h[0], ptos_h[0] > 0.0)?;
        param("PTOS h2 > 0", ptos_h[1], ptos_h[1] > 0.0)?;
        let (sys, phi, gam) = self.tustin_dense(ts)?;
        let n = STATES;
        let e = sys.c() * &gam + sys.d();
        let mut raw = RawCoefficients::default();
        for i in 0..n {
            for j in 0..n {
                raw.phi[i][j] = structural("phi", &phi, i, j, phi_entry_allowed(i, j))?;
            }
            for j in 0..4 {
                raw.gamma[i][j] = structural("gamma", &gam, i, j, gamma_entry_allowed(i, j))?;
            }
        }
        for i in 0..2 {
            for j in 0..n {
                raw.c[i][j] = sys.c()[(i, j)];
            }
            for j in 0..4 {
                raw.e[i][j] = e[(i, j)];
            }
        }
        raw.c_y = [1.0, 0.0, 1.0, 0.0];
        raw.u_max = u_max;
        raw.ptos = [ptos_h[0], ptos_h[1], self.plant.k1, u_max[0]];
        Ok(raw)
    }

    /// [`Self::controller_state_space`] and its dense Tustin `Φ = (I − A T/2)⁻¹ (I + A T/2)`,
    /// `Γ = (I − A T/2)⁻¹ B T/2` at `ts` s, before the block structure is imposed.
    fn tustin_dense(&self, ts: f64) -> Result<(StateSpace, DMatrix<f64>, DMatrix<f64>), DcfError> {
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

    /// Discrete loop `L_d = −G_zoh(e^{jωT}) K₂(j (2/T) tan(ωT/2))` at `f_hz`: the plant by
    /// exact ZOH at `ts`, the controller by Tustin (what the run-time controller implements).
    pub fn discrete_loop(&self, f_hz: f64, ts: f64, gz: &diso_plant::DiscreteSs) -> Complex<f64> {
        let wt = core::f64::consts::TAU * f_hz * ts;
        let s = Complex::new(0.0, 2.0 / ts * (0.5 * wt).tan());
        let k2 = self.loops(s).k2;
        let g = gz.response_matrix(wt);
        -(g[(0, 0)] * k2[(0, 0)] + g[(0, 1)] * k2[(1, 0)])
    }

    /// Margins of the sampled loop (ZOH plant, Tustin controller) at `ts`.
    pub fn discrete_margins(&self, ts: f64) -> Result<Margins, DcfError> {
        let gz = c2d::zoh(&self.plant.state_space()?, ts)?;
        let resp =
            FnResponse(|wt: f64| self.discrete_loop(wt / (core::f64::consts::TAU * ts), ts, &gz));
        Ok(analysis::margins(&resp, 1.0 / ts))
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

/// `max |h(f)|` over a log grid `[lo, hi]` Hz (`per_decade` points per decade), refined by a
/// parabola in log f through the best point and its neighbours. `(peak, at_hz)`.
pub fn peak_abs(
    h: impl Fn(f64) -> Complex<f64>,
    lo: f64,
    hi: f64,
    per_decade: usize,
) -> (f64, f64) {
    let decades = (hi / lo).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(2);
    let f = |i: usize| lo * 10f64.powf(decades * i as f64 / n as f64);
    let (mut bi, mut bv) = (0, f64::NEG_INFINITY);
    for i in 0..=n {
        let v = h(f(i)).norm();
        if v > bv {
            bv = v;
            bi = i;
        }
    }
    if bi == 0 || bi == n {
        return (bv, f(bi));
    }
    let (y0, y1, y2) = (h(f(bi - 1)).norm(), bv, h(f(bi + 1)).norm());
    let den = y0 - 2.0 * y1 + y2;
    let off = if den < 0.0 {
        0.5 * (y0 - y2) / den
    } else {
        0.0
    };
    let fx = lo * 10f64.powf(decades * (bi as f64 + off) / n as f64);
    let vx = h(fx).norm();
    if vx > bv {
        (vx, fx)
    } else {
        (bv, f(bi))
    }
}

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
        let tau = w.tau_s;
        let a = DMatrix::from_row_slice(
            5,
            5,
            &[
                0.0,
                1.0,
                0.0,
                0.0,
                0.0, //
                0.0,
                0.0,
                0.0,
                0.0,
                p.k1, //
                0.0,
                0.0,
                0.0,
                1.0,
                0.0, //
                0.0,
                0.0,
                -p.b,
                -p.a,
                0.0, //
                0.0,
                0.0,
                0.0,
                0.0,
                -1.0 / tau,
            ],
        );
        let b = DMatrix::from_row_slice(
            5,
            3,
            &[
                0.0,
                0.0,
                0.0, //
                p.k1,
                0.0,
                0.0, //
                0.0,
                0.0,
                0.0, //
                0.0,
                p.k2,
                0.0, //
                0.0,
                0.0,
                w.gain / tau,
            ],
        );
        let c = DMatrix::from_row_slice(2, 5, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let ss = StateSpace::new(a, b, c, DMatrix::zeros(2, 3))?;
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
