//! R (eqs. 21–24), Q (eqs. 30–31) and the loops of eqs. (26), (27), (35) of a [`TwoDofDesign`].

use afc_core::Complex;

use super::{CMat, TwoDofDesign};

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
    /// [`ShockFilter`](super::ShockFilter))
    pub tyd: Complex<f64>,
}

impl TwoDofDesign {
    /// `d_i(s)` of block `i` (0 = LM, 1 = PA) under state feedback.
    pub(super) fn d_i(&self, i: usize, s: Complex<f64>) -> Complex<f64> {
        let [p1, p0] = self.d_coef[i];
        s * s + s * p1 + p0
    }

    pub(super) fn k_i(&self, i: usize) -> f64 {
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
}
