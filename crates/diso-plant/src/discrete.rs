//! Discrete-time models: transfer functions in `z^-1` and state space
//! `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`, with sample time `ts` in s.
//!
//! Both implement [`afc_core::FrequencyResponse`] (argument `ω·T` in rad/sample).

use crate::error::{finite, sample_time, PlantError};
use crate::poly;
use crate::ss::{check_dims, companion_realization, eigenvalues, resolvent_response};
use afc_core::frequency::poly_z_inv;
use afc_core::{Biquad, FilterError, FrequencyResponse};
use nalgebra::DMatrix;
use num_complex::Complex;

/// The highest order [`DiscreteTf::minreal`] accepts (that of the realization it reduces
/// through, [`crate::iir::MAX_ORDER`]).
///
/// ```
/// assert_eq!(diso_plant::MINREAL_MAX_ORDER, 32);
/// ```
pub const MINREAL_MAX_ORDER: usize = crate::iir::MAX_ORDER;

/// `H(z) = (n0 + n1 z^-1 + … ) / (1 + d1 z^-1 + … )`, coefficients in **ascending** powers
/// of `z^-1` (the papers' convention), sample time `ts` in s.
///
/// The denominator is normalized on construction so that `den[0] = 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteTf {
    num: Vec<f64>,
    den: Vec<f64>,
    ts: f64,
}

impl DiscreteTf {
    /// Builds `num / den` (ascending powers of `z^-1`), dividing both by `den[0]`.
    ///
    /// Rejects non-finite coefficients, an empty `num`/`den`, `den[0] = 0` (not causal) and
    /// `ts ≤ 0` or non-finite.
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::DiscreteTf;
    /// // 0.5 z^-1 / (1 − 0.5 z^-1): DC gain 1
    /// let h = DiscreteTf::new(vec![0.0, 1.0], vec![2.0, -1.0], 0.0005)?;
    /// assert_eq!(h.num(), &[0.0, 0.5]);
    /// assert!((h.freq_response(0.0).re - 1.0).abs() < 1e-15);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(num: Vec<f64>, den: Vec<f64>, ts: f64) -> Result<Self, PlantError> {
        sample_time(ts)?;
        for &v in &num {
            finite("num", v)?;
        }
        for &v in &den {
            finite("den", v)?;
        }
        let d0 = match den.first() {
            Some(&d0) if d0 != 0.0 => d0,
            _ => return Err(PlantError::ZeroDenominator),
        };
        if num.is_empty() {
            return Err(PlantError::EmptyModel {
                what: "DiscreteTf numerator",
            });
        }
        Ok(Self {
            num: num.iter().map(|v| v / d0).collect(),
            den: den.iter().map(|v| v / d0).collect(),
            ts,
        })
    }

    /// The biquad's coefficients as a `DiscreteTf` at sample time `ts` (s).
    ///
    /// ```
    /// use afc_core::Biquad;
    /// use diso_plant::DiscreteTf;
    /// let bq = Biquad::new([1.0, 0.0, 0.0], [1.0, -0.5, 0.0])?;
    /// let h = DiscreteTf::from_biquad(&bq, 0.001)?;
    /// assert_eq!(h.den(), &[1.0, -0.5, 0.0]);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn from_biquad(bq: &Biquad<f64>, ts: f64) -> Result<Self, PlantError> {
        Self::new(bq.b().to_vec(), bq.a().to_vec(), ts)
    }

    /// Numerator, ascending powers of `z^-1`.
    pub fn num(&self) -> &[f64] {
        &self.num
    }
    /// Denominator, ascending powers of `z^-1`, `den[0] = 1`.
    pub fn den(&self) -> &[f64] {
        &self.den
    }
    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// As an `afc_core::Biquad` if both polynomials have at most 3 coefficients.
    pub fn to_biquad(&self) -> Result<Biquad<f64>, PlantError> {
        let order = self.num.len().max(self.den.len()).saturating_sub(1);
        if order > 2 {
            return Err(PlantError::OrderTooHigh { order, max: 2 });
        }
        let pad = |p: &[f64]| {
            let mut out = [0.0; 3];
            for (o, &v) in out.iter_mut().zip(p) {
                *o = v;
            }
            out
        };
        Ok(Biquad::new(pad(&self.num), pad(&self.den))?)
    }

    /// Poles `z` (roots of `z^n · den(z^-1)`), trailing zero coefficients give poles at 0.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        poly::roots_desc(&self.den)
    }

    /// Zeros `z` (roots of `z^m · num(z^-1)`, leading zero coefficients are delays).
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        let first = self
            .num
            .iter()
            .position(|&c| c != 0.0)
            .unwrap_or(self.num.len());
        poly::roots_desc(self.num.get(first..).unwrap_or(&[]))
    }

    /// `Err(UnstableDiscretePole)` for the first pole with `|z| ≥ 1`.
    pub fn check_stable(&self) -> Result<(), PlantError> {
        check_poles_stable(&self.poles())
    }

    /// The minimal (coprime) form: common pole/zero factors removed **exactly**, the same
    /// response wherever both are defined.
    ///
    /// This is the cancellation of [`crate::iir::IirDesign::new`] — the one cancellation
    /// algorithm of nanoservo, which also realizes every `afc_core::Iir`: it finds the roots by Aberth–Ehrlich with multiplicity-aware Newton polishing, declares a
    /// zero and a pole common when they are closer than a multiplicity-dependent tolerance
    /// (`clamp(64·ε^(1/m), 1e-9, 1e-4)·max(1, |p|)`), divides both polynomials exactly by the
    /// better-known root (synthetic division) and repeats; real poles within `64ε` of `±1`
    /// become exactly `±1`. The result is rebuilt as `gain · Π b_i / Π a_i` over its
    /// second-order sections (trailing zero coefficients dropped), so the reduced polynomials
    /// carry only the rounding of the section products.
    ///
    /// Needed e.g. for the AFC-DISO C_mlp, eq. (4), whose printed coefficients contain an exact
    /// cancellation at `z = 1`: a non-minimal realization keeps a hidden mode at `|z| = 1`.
    ///
    /// Errors: [`PlantError::OrderTooHigh`] above order [`MINREAL_MAX_ORDER`] (= 32);
    /// [`PlantError::Filter`] if the roots do not converge.
    ///
    /// ```
    /// use diso_plant::DiscreteTf;
    /// // (1 − 0.5 z^-1) / ((1 − 0.5 z^-1)(1 − 0.9 z^-1)) → 1 / (1 − 0.9 z^-1)
    /// let h = DiscreteTf::new(vec![1.0, -0.5], vec![1.0, -1.4, 0.45], 0.001)?;
    /// let r = h.minreal()?;
    /// assert_eq!((r.num().len(), r.den().len()), (1, 2));
    /// assert!((r.den()[1] + 0.9).abs() < 1e-12 && (r.num()[0] - 1.0).abs() < 1e-12);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn minreal(&self) -> Result<Self, PlantError> {
        let iir = crate::iir::IirDesign::new(&self.num, &self.den).map_err(|e| match e {
            FilterError::OrderTooHigh { order, capacity } => PlantError::OrderTooHigh {
                order,
                max: capacity,
            },
            e => PlantError::Filter(e),
        })?;
        let mut num = vec![iir.gain()];
        let mut den = vec![1.0];
        for sec in iir.sections() {
            num = poly::mul(&num, &sec.b());
            den = poly::mul(&den, &sec.a());
        }
        let trim = |p: &mut Vec<f64>| {
            let len = p.iter().rposition(|&c| c != 0.0).map_or(1, |i| i + 1);
            p.truncate(len);
        };
        trim(&mut num);
        trim(&mut den);
        Self::new(num, den, self.ts)
    }

    /// Series connection `self · other` (polynomial products). Sample times must agree.
    pub fn series(&self, other: &Self) -> Result<Self, PlantError> {
        same_ts(self.ts, other.ts)?;
        Self::new(
            poly::mul(&self.num, &other.num),
            poly::mul(&self.den, &other.den),
            self.ts,
        )
    }

    /// Parallel connection `self + other` over the common denominator `den1·den2`.
    pub fn parallel(&self, other: &Self) -> Result<Self, PlantError> {
        same_ts(self.ts, other.ts)?;
        let num = poly::add_asc(
            &poly::mul(&self.num, &other.den),
            &poly::mul(&other.num, &self.den),
        );
        Self::new(num, poly::mul(&self.den, &other.den), self.ts)
    }
}

impl FrequencyResponse<f64> for DiscreteTf {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        poly_z_inv(&self.num, omega_t) / poly_z_inv(&self.den, omega_t)
    }
}

/// Discrete state space `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`, sample time
/// `ts` in s. Shapes as [`StateSpace`](crate::StateSpace).
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteSs {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    ts: f64,
}

impl DiscreteSs {
    /// Builds the model, checking shapes, finiteness and `ts > 0`.
    ///
    /// ```
    /// use diso_plant::DiscreteSs;
    /// use nalgebra::DMatrix;
    /// let one = |v: f64| DMatrix::from_element(1, 1, v);
    /// let g = DiscreteSs::new(one(0.5), one(1.0), one(1.0), one(0.0), 0.001)?;
    /// assert_eq!(g.max_pole_magnitude(), 0.5);
    /// assert!(DiscreteSs::new(one(0.5), one(1.0), one(1.0), one(0.0), 0.0).is_err());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        ts: f64,
    ) -> Result<Self, PlantError> {
        sample_time(ts)?;
        check_dims(&a, &b, &c, &d)?;
        Ok(Self { a, b, c, d, ts })
    }

    /// A static gain `y = d·u` (no states), SISO.
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::DiscreteSs;
    /// let k = DiscreteSs::static_gain(2.0, 0.001)?;
    /// assert_eq!(k.freq_response(0.3).re, 2.0);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn static_gain(d: f64, ts: f64) -> Result<Self, PlantError> {
        Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 1),
            DMatrix::zeros(1, 0),
            DMatrix::from_element(1, 1, d),
            ts,
        )
    }

    /// Controllable canonical realization of a `DiscreteTf` (order = `max(len num, len den) − 1`):
    /// `A` companion with first row `[−d1 … −dn]`, ones on the subdiagonal, `B = e1`,
    /// `C_j = n_j − n0 d_j`, `D = n0`.
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::{DiscreteSs, DiscreteTf};
    /// let h = DiscreteTf::new(vec![0.2, 0.1], vec![1.0, -0.9, 0.2], 0.001)?;
    /// let ss = DiscreteSs::from_tf(&h);
    /// assert!((ss.freq_response(0.4) - h.freq_response(0.4)).norm() < 1e-12);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn from_tf(tf: &DiscreteTf) -> Self {
        let n = tf.num.len().max(tf.den.len());
        let pad = |p: &[f64]| {
            let mut v = p.to_vec();
            v.resize(n, 0.0);
            v
        };
        let (a, b, c, d) = companion_realization(&pad(&tf.num), &pad(&tf.den));
        Self {
            a,
            b,
            c,
            d,
            ts: tf.ts,
        }
    }

    /// A biquad as a 2-state `DiscreteSs` at sample time `ts` (s).
    ///
    /// ```
    /// use afc_core::Biquad;
    /// use diso_plant::DiscreteSs;
    /// let bq = Biquad::new([0.5, 0.0, 0.0], [1.0, -0.5, 0.06])?;
    /// let ss = DiscreteSs::from_biquad(&bq, 0.001)?;
    /// assert_eq!(ss.order(), 2);
    /// assert!((ss.max_pole_magnitude() - 0.3).abs() < 1e-12); // poles 0.2, 0.3
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn from_biquad(bq: &Biquad<f64>, ts: f64) -> Result<Self, PlantError> {
        Ok(Self::from_tf(&DiscreteTf::from_biquad(bq, ts)?))
    }

    /// State matrix `A` (n×n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// Input matrix `B` (n×m).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// Output matrix `C` (p×n).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// Feedthrough matrix `D` (p×m).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }
    /// Number of states n.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs p.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// `H(e^{jωT}) = C (zI − A)^-1 B + D` at `z = e^{j·omega_t}` (p×m), `omega_t` in
    /// rad/sample.
    pub fn response_matrix(&self, omega_t: f64) -> DMatrix<Complex<f64>> {
        resolvent_response(
            &self.a,
            &self.b,
            &self.c,
            &self.d,
            Complex::from_polar(1.0, omega_t),
        )
    }

    /// The SISO transfer function's denominator and numerator as polynomials in `z^-1`,
    /// evaluated at a complex `z`: `den = det(I − A z^-1)` (its zeros are every eigenvalue of
    /// `A`, hidden modes included) and `num = den · H(z) = det([[I − A z^-1, −B z^-1],
    /// [C, D]])` (Schur complement), both by LU determinants, so neither is infinite at a
    /// pole. Returns `(num, den)`; for MIMO the (0, 0) channel.
    ///
    /// ```
    /// use diso_plant::{DiscreteSs, DiscreteTf};
    /// use num_complex::Complex;
    /// let h = DiscreteTf::new(vec![0.0, 0.3, 0.1], vec![1.0, -1.2, 0.5], 0.001)?;
    /// let (num, den) = DiscreteSs::from_tf(&h).num_den_at(Complex::new(0.3, 0.8));
    /// let w: Complex<f64> = Complex::new(0.3, 0.8).inv();
    /// let (d, n): (Complex<f64>, Complex<f64>) = (1.0 - 1.2 * w + 0.5 * w * w, 0.3 * w + 0.1 * w * w);
    /// assert!((den - d).norm() < 1e-14 && (num - n).norm() < 1e-14);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn num_den_at(&self, z: Complex<f64>) -> (Complex<f64>, Complex<f64>) {
        let n = self.order();
        let w = z.inv();
        let to_c = |v: f64| Complex::new(v, 0.0);
        let d = to_c(self.d.get((0, 0)).copied().unwrap_or(0.0));
        if n == 0 {
            return (d, to_c(1.0));
        }
        let mut m = DMatrix::<Complex<f64>>::zeros(n + 1, n + 1);
        for i in 0..n {
            for j in 0..n {
                let id = if i == j { 1.0 } else { 0.0 };
                m[(i, j)] = to_c(id) - to_c(self.a[(i, j)]) * w;
            }
            m[(i, n)] = -to_c(self.b.get((i, 0)).copied().unwrap_or(0.0)) * w;
            m[(n, i)] = to_c(self.c.get((0, i)).copied().unwrap_or(0.0));
        }
        m[(n, n)] = d;
        let den = m.view((0, 0), (n, n)).into_owned().lu().determinant();
        (m.lu().determinant(), den)
    }

    /// Poles: the eigenvalues of `A` (empty for a static gain), computed after balancing `A`
    /// (a diagonal similarity by powers of two; exact, eigenvalue-preserving).
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.a)
    }

    /// Spectral radius `max |λ_i(A)|` (0 for a static gain); < 1 ⇔ asymptotically stable.
    /// NaN when the eigenvalues have no answer (a non-finite `A`; see [`crate::ss::eigenvalues`]).
    pub fn max_pole_magnitude(&self) -> f64 {
        self.eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, |m, r| {
                if r.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.max(r)
                }
            })
    }

    /// `Err(UnstableDiscretePole)` for the first eigenvalue of `A` with `|z| ≥ 1`.
    pub fn check_stable(&self) -> Result<(), PlantError> {
        check_poles_stable(&self.eigenvalues())
    }

    /// Series connection: `u → self → other → y`, so `H = H_other · H_self`.
    ///
    /// State `[x_self; x_other]`, `A = [[A1, 0], [B2 C1, A2]]`, `B = [B1; B2 D1]`,
    /// `C = [D2 C1, C2]`, `D = D2 D1`. Requires equal `ts`, `other.inputs() == self.outputs()`.
    pub fn series(&self, other: &Self) -> Result<Self, PlantError> {
        same_ts(self.ts, other.ts)?;
        if other.inputs() != self.outputs() {
            return Err(PlantError::DimensionMismatch {
                what: "other.B (inputs of the second system)",
                expected: (other.order(), self.outputs()),
                found: other.b.shape(),
            });
        }
        let (n1, n2) = (self.order(), other.order());
        let (m, p) = (self.inputs(), other.outputs());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&other.b * &self.c));
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, m))
            .copy_from(&(&other.b * &self.d));
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&(&other.d * &self.c));
        c.view_mut((0, n1), (p, n2)).copy_from(&other.c);
        let d = &other.d * &self.d;
        Self::new(a, b, c, d, self.ts)
    }

    /// Parallel connection `H = H_self + H_other` (same input, outputs added).
    ///
    /// State `[x_self; x_other]`, `A = diag(A1, A2)`, `B = [B1; B2]`, `C = [C1, C2]`,
    /// `D = D1 + D2`. Requires equal `ts` and equal input/output counts.
    pub fn parallel(&self, other: &Self) -> Result<Self, PlantError> {
        same_ts(self.ts, other.ts)?;
        if other.d.shape() != self.d.shape() {
            return Err(PlantError::DimensionMismatch {
                what: "other.D",
                expected: self.d.shape(),
                found: other.d.shape(),
            });
        }
        let (n1, n2) = (self.order(), other.order());
        let (p, m) = self.d.shape();
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&other.a);
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&self.b);
        b.view_mut((n1, 0), (n2, m)).copy_from(&other.b);
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&self.c);
        c.view_mut((0, n1), (p, n2)).copy_from(&other.c);
        Self::new(a, b, c, &self.d + &other.d, self.ts)
    }

    /// Negative feedback with `k` in the feedback path: `e = r − K y`, `y = G e`, so the
    /// closed loop from `r` to `y` is `G / (1 + G K)` (SISO; MIMO: `(I + G K)^-1 G`).
    ///
    /// State `[x_G; x_K]`. With `E = (I + D_G D_K)^-1`:
    /// `y = E (C_G x_G − D_G C_K x_K + D_G r)`, `e = r − C_K x_K − D_K y`,
    /// `x_G⁺ = A_G x_G + B_G e`, `x_K⁺ = A_K x_K + B_K y`.
    /// The closed loop is stable iff [`max_pole_magnitude`](Self::max_pole_magnitude) < 1.
    /// Fails with `SingularMatrix` if `I + D_G D_K` is singular (ill-posed algebraic loop).
    ///
    /// ```
    /// use diso_plant::DiscreteSs;
    /// use nalgebra::DMatrix;
    /// let one = |v: f64| DMatrix::from_element(1, 1, v);
    /// // G = z^-1/(1 − 0.5 z^-1), K = 1: closed-loop pole 0.5 − 1 = −0.5
    /// let g = DiscreteSs::new(one(0.5), one(1.0), one(1.0), one(0.0), 0.001)?;
    /// let k = DiscreteSs::static_gain(1.0, 0.001)?;
    /// let cl = g.feedback_negative(&k)?;
    /// assert!((cl.eigenvalues()[0].re + 0.5).abs() < 1e-12);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn feedback_negative(&self, k: &Self) -> Result<Self, PlantError> {
        same_ts(self.ts, k.ts)?;
        if k.inputs() != self.outputs() || k.outputs() != self.inputs() {
            return Err(PlantError::DimensionMismatch {
                what: "K.D (feedback system must map G's outputs to G's inputs)",
                expected: (self.inputs(), self.outputs()),
                found: k.d.shape(),
            });
        }
        let (n1, n2) = (self.order(), k.order());
        let (p, m) = self.d.shape();
        let e = (DMatrix::<f64>::identity(p, p) + &self.d * &k.d)
            .try_inverse()
            .ok_or(PlantError::SingularMatrix {
                what: "I + D_G D_K",
            })?;
        // y = Cy_g x_G + Cy_k x_K + Dy r
        let cy_g = &e * &self.c;
        let cy_k = -(&e * &self.d * &k.c);
        let dy = &e * &self.d;
        // e = r − C_K x_K − D_K y = Ce_g x_G + Ce_k x_K + De r
        let ce_g = -(&k.d * &cy_g);
        let ce_k = -&k.c - &k.d * &cy_k;
        let de = DMatrix::<f64>::identity(m, m) - &k.d * &dy;
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1))
            .copy_from(&(&self.a + &self.b * &ce_g));
        a.view_mut((0, n1), (n1, n2)).copy_from(&(&self.b * &ce_k));
        a.view_mut((n1, 0), (n2, n1)).copy_from(&(&k.b * &cy_g));
        a.view_mut((n1, n1), (n2, n2))
            .copy_from(&(&k.a + &k.b * &cy_k));
        let mut b = DMatrix::zeros(n1 + n2, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&(&self.b * &de));
        b.view_mut((n1, 0), (n2, m)).copy_from(&(&k.b * &dy));
        let mut c = DMatrix::zeros(p, n1 + n2);
        c.view_mut((0, 0), (p, n1)).copy_from(&cy_g);
        c.view_mut((0, n1), (p, n2)).copy_from(&cy_k);
        Self::new(a, b, c, dy, self.ts)
    }

    /// Unity negative feedback `G / (1 + G)` (square systems).
    pub fn unity_feedback(&self) -> Result<Self, PlantError> {
        let p = self.outputs();
        let k = Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, p),
            DMatrix::zeros(p, 0),
            DMatrix::identity(p, p),
            self.ts,
        )?;
        self.feedback_negative(&k)
    }

    /// SISO transfer function `C (zI − A)^-1 B + D` as a `DiscreteTf` (Faddeev–LeVerrier; fine
    /// for moderate orders, ill-conditioned for high orders with clustered poles).
    pub fn to_tf(&self) -> Result<DiscreteTf, PlantError> {
        if self.inputs() != 1 || self.outputs() != 1 {
            return Err(PlantError::NotSiso {
                inputs: self.inputs(),
                outputs: self.outputs(),
            });
        }
        let n = self.order();
        let d = self.d[(0, 0)];
        // adj(zI − A) = Σ_{k=0}^{n-1} M_k z^{n-1-k}, det = z^n + c_1 z^{n-1} + … + c_n
        let mut den = vec![1.0];
        let mut num = vec![0.0];
        let mut m = DMatrix::<f64>::identity(n, n);
        for k in 1..=n {
            let cb = (&self.c * &m * &self.b)[(0, 0)];
            num.push(cb);
            let am = &self.a * &m;
            let ck = -am.trace() / k as f64;
            den.push(ck);
            m = am + DMatrix::<f64>::identity(n, n) * ck;
        }
        // num(z^-1) = Σ c M_{k-1} b z^-k ; add D·den
        let num: Vec<f64> = num.iter().zip(&den).map(|(&nk, &dk)| nk + d * dk).collect();
        DiscreteTf::new(num, den, self.ts)
    }
}

impl FrequencyResponse<f64> for DiscreteSs {
    /// SISO response; for MIMO the (0, 0) entry of [`DiscreteSs::response_matrix`].
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        self.response_matrix(omega_t)
            .get((0, 0))
            .copied()
            .unwrap_or_else(|| Complex::new(0.0, 0.0))
    }
}

fn same_ts(left: f64, right: f64) -> Result<(), PlantError> {
    if (left - right).abs() <= 1e-12 * left.abs().max(right.abs()) {
        Ok(())
    } else {
        Err(PlantError::SampleTimeMismatch { left, right })
    }
}

pub(crate) fn check_poles_stable(poles: &[Complex<f64>]) -> Result<(), PlantError> {
    // A NaN pole (the eigen-solver had no answer) is not a stable one.
    match poles
        .iter()
        .enumerate()
        .find(|(_, z)| z.norm() >= 1.0 || z.norm().is_nan())
    {
        Some((index, z)) => Err(PlantError::UnstableDiscretePole {
            index,
            magnitude: z.norm(),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    #[test]
    fn feedback_of_first_order_system_gives_known_closed_loop_pole() {
        // G(z) = b z^-1 / (1 − a z^-1), K = k: 1 + G K = 0 ⇔ z = a − b k
        let (a, b, k) = (0.9, 0.3, 2.0);
        let g = DiscreteSs::new(one(a), one(b), one(1.0), one(0.0), 0.001).unwrap();
        let kk = DiscreteSs::static_gain(k, 0.001).unwrap();
        let cl = g.feedback_negative(&kk).unwrap();
        let eig = cl.eigenvalues();
        assert_eq!(eig.len(), 1);
        assert!((eig[0] - Complex::new(a - b * k, 0.0)).norm() < 1e-14);
        // and the response is G/(1+GK)
        for wt in [0.0, 0.3, 2.0] {
            let gr = g.freq_response(wt);
            let expected = gr / (1.0 + gr * k);
            assert!((cl.freq_response(wt) - expected).norm() < 1e-12);
        }
    }

    #[test]
    fn dynamic_feedback_with_feedthrough_matches_formula() {
        let g = DiscreteSs::from_tf(
            &DiscreteTf::new(vec![0.3, 0.2], vec![1.0, -1.2, 0.5], 0.001).unwrap(),
        );
        let k =
            DiscreteSs::from_tf(&DiscreteTf::new(vec![1.5, -1.0], vec![1.0, -0.3], 0.001).unwrap());
        let cl = g.feedback_negative(&k).unwrap();
        let ser = g.series(&k).unwrap();
        let par = g.parallel(&k).unwrap();
        for wt in [0.0, 0.1, 1.0, 3.0] {
            let (gr, kr) = (g.freq_response(wt), k.freq_response(wt));
            assert!((cl.freq_response(wt) - gr / (1.0 + gr * kr)).norm() < 1e-12);
            assert!((ser.freq_response(wt) - gr * kr).norm() < 1e-12);
            assert!((par.freq_response(wt) - (gr + kr)).norm() < 1e-12);
        }
        // closed-loop poles are the roots of den_G den_K + num_G num_K
        let tf = cl.to_tf().unwrap();
        for wt in [0.2, 1.3] {
            assert!((tf.freq_response(wt) - cl.freq_response(wt)).norm() < 1e-10);
        }
    }

    #[test]
    fn rejects_sample_time_mismatch_and_non_siso_dims() {
        let g = DiscreteSs::static_gain(1.0, 0.001).unwrap();
        let h = DiscreteSs::static_gain(1.0, 0.002).unwrap();
        assert!(matches!(
            g.series(&h),
            Err(PlantError::SampleTimeMismatch { .. })
        ));
        let two = DiscreteSs::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 2),
            DMatrix::zeros(1, 0),
            DMatrix::zeros(1, 2),
            0.001,
        )
        .unwrap();
        assert!(matches!(
            g.parallel(&two),
            Err(PlantError::DimensionMismatch { .. })
        ));
        assert!(matches!(two.to_tf(), Err(PlantError::NotSiso { .. })));
    }

    #[test]
    fn to_biquad_rejects_third_order() {
        let h = DiscreteTf::new(vec![1.0], vec![1.0, 0.1, 0.1, 0.1], 0.001).unwrap();
        assert_eq!(
            h.to_biquad(),
            Err(PlantError::OrderTooHigh { order: 3, max: 2 })
        );
        let h = DiscreteTf::new(vec![1.0, 0.2], vec![1.0, -0.5], 0.001).unwrap();
        assert_eq!(h.to_biquad().unwrap().a(), [1.0, -0.5, 0.0]);
    }

    /// Eq. (4) C_mlp = (1+z^-1)(1.86-1.14z^-1)(1-z^-1) / [(1-z^-1)^2 (1-0.52z^-1)]: minreal
    /// gives exactly order 2 with poles exactly 1 and 0.52, and the response equals the
    /// original to 1e-9 relative away from z = 1.
    #[test]
    fn eq4_c_mlp_minreal_is_exactly_order_2_with_the_same_response() {
        let c = DiscreteTf::new(
            vec![1.86, -1.14, -1.86, 1.14],
            vec![1.0, -2.52, 2.04, -0.52],
            0.0005,
        )
        .unwrap();
        let r = c.minreal().unwrap();
        assert_eq!((r.num().len(), r.den().len()), (3, 3));
        // (1 − z^-1)(1 − 0.52 z^-1) = 1 − 1.52 z^-1 + 0.52 z^-2, the integrator exact
        assert!((r.den()[1] + 1.52).abs() < 1e-15 && (r.den()[2] - 0.52).abs() < 1e-15);
        assert!(r.den().iter().sum::<f64>().abs() < 1e-15);
        let mut worst = 0.0_f64;
        for i in 1..=1000 {
            let wt = core::f64::consts::PI * i as f64 / 1000.0;
            let (a, b) = (c.freq_response(wt), r.freq_response(wt));
            worst = worst.max((a - b).norm() / a.norm());
        }
        println!("C_mlp minreal: max relative response error {worst:e}");
        assert!(worst <= 1e-9, "{worst}");
    }

    #[test]
    fn minreal_keeps_delays_and_coprime_models_and_rejects_high_order() {
        // z^-2 (1 + 0.5 z^-1) / (1 − 0.9 z^-1): nothing to cancel, delays kept
        let h = DiscreteTf::new(vec![0.0, 0.0, 2.0, 1.0], vec![1.0, -0.9], 0.001).unwrap();
        let r = h.minreal().unwrap();
        assert_eq!(r.num().len(), 4);
        assert_eq!((r.num()[0], r.num()[1]), (0.0, 0.0));
        for wt in [0.1, 1.0, 3.0] {
            let (a, b) = (h.freq_response(wt), r.freq_response(wt));
            assert!((a - b).norm() <= 1e-12 * a.norm());
        }
        // a cancelled complex pair on the unit circle
        let pair = [1.0, -2.0 * 0.8_f64.cos(), 1.0];
        let num = poly::mul(&pair, &[1.0, -0.5]);
        let den = poly::mul(&pair, &[1.0, -1.2, 0.5]);
        let r = DiscreteTf::new(num, den, 0.001).unwrap().minreal().unwrap();
        assert_eq!((r.num().len(), r.den().len()), (2, 3));
        // zero numerator
        let z = DiscreteTf::new(vec![0.0], vec![1.0, -0.5], 0.001).unwrap();
        assert_eq!(z.minreal().unwrap().num(), &[0.0]);
        let mut den = vec![0.0; 34];
        den[0] = 1.0;
        den[33] = 0.1;
        assert_eq!(
            DiscreteTf::new(vec![1.0], den, 0.001).unwrap().minreal(),
            Err(PlantError::OrderTooHigh { order: 33, max: 32 })
        );
    }

    #[test]
    fn algebraic_loop_is_rejected() {
        let g = DiscreteSs::static_gain(1.0, 0.001).unwrap();
        let k = DiscreteSs::static_gain(-1.0, 0.001).unwrap();
        assert!(matches!(
            g.feedback_negative(&k),
            Err(PlantError::SingularMatrix { .. })
        ));
    }

    #[test]
    fn tf_checks() {
        assert_eq!(
            DiscreteTf::new(vec![1.0], vec![0.0, 1.0], 0.001),
            Err(PlantError::ZeroDenominator)
        );
        assert_eq!(
            DiscreteTf::new(vec![1.0], vec![1.0], -1.0),
            Err(PlantError::NonPositiveSampleTime { ts: -1.0 })
        );
        let h = DiscreteTf::new(vec![1.0], vec![1.0, -1.5, 0.56], 0.001).unwrap();
        let mut mags: Vec<f64> = h.poles().iter().map(|z| z.norm()).collect();
        mags.sort_by(f64::total_cmp);
        assert!((mags[0] - 0.7).abs() < 1e-12 && (mags[1] - 0.8).abs() < 1e-12);
        assert!(h.check_stable().is_ok());
        let u = DiscreteTf::new(vec![1.0], vec![1.0, -1.1], 0.001).unwrap();
        assert!(matches!(
            u.check_stable(),
            Err(PlantError::UnstableDiscretePole { index: 0, .. })
        ));
        let s = h.series(&u).unwrap();
        let p = h.parallel(&u).unwrap();
        for wt in [0.1, 1.0] {
            let (a, b) = (h.freq_response(wt), u.freq_response(wt));
            assert!((s.freq_response(wt) - a * b).norm() < 1e-12 * (a * b).norm());
            assert!((p.freq_response(wt) - (a + b)).norm() < 1e-12 * (a + b).norm());
        }
    }
}
