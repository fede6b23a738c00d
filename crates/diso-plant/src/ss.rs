//! Continuous state space `ẋ = A x + B u`, `y = C x + D u` (time in s).

use crate::continuous::ContinuousResponse;
use crate::error::{finite, PlantError};
use crate::partial_fractions::PartialFractions;
use nalgebra::DMatrix;
use num_complex::Complex;

/// A continuous-time state-space model `ẋ = A x + B u`, `y = C x + D u`.
///
/// Shapes: `A` n×n, `B` n×m, `C` p×n, `D` p×m (n states, m inputs, p outputs); time in s,
/// so `A` has units 1/s.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds the model, checking that all shapes agree and every entry is finite.
    ///
    /// ```
    /// use diso_plant::{ContinuousResponse, StateSpace};
    /// use nalgebra::DMatrix;
    /// // ẋ = −x + u, y = x: G(s) = 1/(s+1)
    /// let one = |v: f64| DMatrix::from_element(1, 1, v);
    /// let g = StateSpace::new(one(-1.0), one(1.0), one(1.0), one(0.0))?;
    /// assert!((g.response_jw(0.0).re - 1.0).abs() < 1e-15);
    /// assert!(StateSpace::new(one(-1.0), DMatrix::zeros(2, 1), one(1.0), one(0.0)).is_err());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, PlantError> {
        check_dims(&a, &b, &c, &d)?;
        Ok(Self { a, b, c, d })
    }

    pub(crate) fn from_parts_unchecked(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Self {
        Self { a, b, c, d }
    }

    /// State matrix `A` (n×n, 1/s).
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

    /// `G(jω) = C (jωI − A)^-1 B + D` (p×m), ω in rad/s. A pole exactly at `jω` gives ∞/NaN.
    pub fn response_matrix(&self, omega_rad_s: f64) -> DMatrix<Complex<f64>> {
        resolvent_response(
            &self.a,
            &self.b,
            &self.c,
            &self.d,
            Complex::new(0.0, omega_rad_s),
        )
    }

    /// Continuous poles: the eigenvalues of `A` (balanced first), rad/s.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.a)
    }

    /// The same model after a diagonal state scaling `x = D x̃` (powers of two) that balances
    /// `A` (Parlett–Reinsch, as LAPACK's `dgebal`; [`StateSpace::poles`] balances the same
    /// way): `(D⁻¹AD, D⁻¹B, CD, D)`, the same transfer function.
    ///
    /// ```
    /// use diso_plant::{ContinuousResponse, Tf};
    /// let g = Tf::new(vec![7.2e11], vec![1.0, 160.8, 1.42e7, 1.43e8, 3.59e10])?;
    /// let (ss, bal) = (g.to_state_space(), g.to_state_space().balanced());
    /// assert!(bal.a().amax() < 1e-3 * ss.a().amax());
    /// assert!((bal.response_hz(300.0) - ss.response_hz(300.0)).norm() < 1e-12 * ss.response_hz(300.0).norm());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn balanced(&self) -> StateSpace {
        let (a, d) = balanced(&self.a);
        let mut b = self.b.clone();
        let mut c = self.c.clone();
        for (i, &di) in d.iter().enumerate() {
            b.row_mut(i).unscale_mut(di);
            c.column_mut(i).scale_mut(di);
        }
        Self::from_parts_unchecked(a, b, c, self.d.clone())
    }

    /// The partial-fraction form ([`crate::partial_fractions`]) of a SISO model: poles the
    /// eigenvalues of the balanced `A`, feedthrough `D`, coefficients by contour integrals of
    /// the balanced model's resolvent. Errors: [`PlantError::NotSiso`], and those of
    /// [`PartialFractions::new`].
    ///
    /// ```
    /// use diso_plant::StateSpace;
    /// use nalgebra::DMatrix;
    /// // ẋ = −2x + u, y = 3x: residue 3 at −2
    /// let one = |v: f64| DMatrix::from_element(1, 1, v);
    /// let pf = StateSpace::new(one(-2.0), one(1.0), one(3.0), one(0.0))?.partial_fractions()?;
    /// assert!((pf.groups()[0].coefficients()[0].re - 3.0).abs() < 1e-14);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn partial_fractions(&self) -> Result<PartialFractions, PlantError> {
        if self.inputs() != 1 || self.outputs() != 1 {
            return Err(PlantError::NotSiso {
                inputs: self.inputs(),
                outputs: self.outputs(),
            });
        }
        let g = self.balanced();
        PartialFractions::new(&g, &g.poles(), self.d[(0, 0)])
    }
}

impl ContinuousResponse for StateSpace {
    /// SISO response; for a MIMO model this is the (0, 0) entry of
    /// [`response_matrix`](StateSpace::response_matrix).
    fn response_s(&self, s: Complex<f64>) -> Complex<f64> {
        resolvent_response(&self.a, &self.b, &self.c, &self.d, s)
            .get((0, 0))
            .copied()
            .unwrap_or_else(|| Complex::new(0.0, 0.0))
    }
}

/// Checks shapes (A n×n, B n×m, C p×n, D p×m) and finiteness of all four matrices.
pub(crate) fn check_dims(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<(), PlantError> {
    let n = a.nrows();
    let (m, p) = (b.ncols(), c.nrows());
    let checks = [
        ("A", a.shape(), (n, n)),
        ("B", b.shape(), (n, m)),
        ("C", c.shape(), (p, n)),
        ("D", d.shape(), (p, m)),
    ];
    for (what, found, expected) in checks {
        if found != expected {
            return Err(PlantError::DimensionMismatch {
                what,
                expected,
                found,
            });
        }
    }
    for (what, mat) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        for &v in mat.iter() {
            finite(what, v)?;
        }
    }
    Ok(())
}

/// `C (xI − A)^-1 B + D` at complex `x`.
pub(crate) fn resolvent_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    x: Complex<f64>,
) -> DMatrix<Complex<f64>> {
    let to_c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let n = a.nrows();
    let dc = to_c(d);
    if n == 0 {
        return dc;
    }
    let m = DMatrix::<Complex<f64>>::identity(n, n) * x - to_c(a);
    let bc = to_c(b);
    match m.lu().solve(&bc) {
        Some(sol) => to_c(c) * sol + dc,
        None => DMatrix::from_element(
            d.nrows(),
            d.ncols(),
            Complex::new(f64::INFINITY, f64::INFINITY),
        ),
    }
}

/// Eigenvalues of a square matrix (empty for 0×0), taken after balancing; `n` NaNs when there
/// is no answer.
///
/// The matrix is first balanced by a diagonal similarity `D⁻¹ A D` with powers of two
/// (Parlett–Reinsch in the 2-norm, the scaling step of LAPACK's `dgebal`, with bounded loops):
/// exact, eigenvalue-preserving, and it makes row and column norms comparable, so a matrix
/// assembled from blocks of very different scales (a plant in µm/V beside a controller in
/// V/µm, a companion matrix with coefficients up to 1e12) has its eigenvalues computed to
/// `ε·‖D⁻¹AD‖` instead of `ε·‖A‖`. Then nalgebra's real Schur form (Francis double-shift QR),
/// which does not balance by itself, with its iterations bounded by
/// [`max_schur_iterations`]: nalgebra's `complex_eigenvalues` iterates without bound and never
/// returns on a matrix with a NaN entry. A matrix with a non-finite entry, or one whose QR
/// iteration does not converge within the bound, gives `n` eigenvalues `NaN + NaN·i`, which
/// every consumer of this crate counts as "not inside the unit circle" (never as stable).
///
/// ```
/// use diso_plant::ss::eigenvalues;
/// use nalgebra::DMatrix;
/// let a = DMatrix::from_row_slice(2, 2, &[0.5, 1.0, 0.0, -0.25]);
/// let mut re: Vec<f64> = eigenvalues(&a).iter().map(|z| z.re).collect();
/// re.sort_by(f64::total_cmp);
/// assert_eq!(re, [-0.25, 0.5]);
/// let poisoned = DMatrix::from_row_slice(3, 3, &[0.5, 1.0, 0.0, 0.0, f64::NAN, 1.0, 0.2, 0.0, 0.3]);
/// assert!(eigenvalues(&poisoned).iter().all(|z| z.re.is_nan() && z.im.is_nan()));
/// ```
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let n = a.nrows();
    let none = || vec![Complex::new(f64::NAN, f64::NAN); n];
    if n == 0 {
        return Vec::new();
    }
    if !a.is_square() || a.iter().any(|v| !v.is_finite()) {
        return none();
    }
    let b = balanced(a).0;
    let scale = b.amax();
    // The QR iteration can stall when every eigenvalue has the same modulus (a pure delay's
    // companion matrix, `z^n + c`, is a scaled cyclic shift); a real shift `A + σI` moves the
    // eigenvalues off a common circle without changing them beyond `ε·‖A‖`.
    for shift in SCHUR_SHIFTS.map(|f| f * scale) {
        let shifted = &b + DMatrix::identity(n, n) * shift;
        if let Some(schur) = shifted.try_schur(f64::EPSILON, max_schur_iterations(n)) {
            return schur
                .complex_eigenvalues()
                .iter()
                .map(|z| z - shift)
                .collect();
        }
    }
    none()
}

/// The shifts `σ/‖A‖_max` [`eigenvalues`] tries in turn (0 first: the unshifted matrix).
const SCHUR_SHIFTS: [f64; 4] = [0.0, 0.125, -0.375, 0.75];

/// The most QR iterations [`eigenvalues`] lets the Schur decomposition of an `n × n` matrix
/// take: LAPACK's `dlahqr` allows `30·max(10, n)` per eigenvalue, so `30·max(10, n)·n` in all.
pub fn max_schur_iterations(n: usize) -> usize {
    30 * n.max(10) * n.max(1)
}

/// `(D⁻¹ A D, d)`: `a` balanced by powers of two (see [`eigenvalues`]), `d` the diagonal of `D`.
///
/// The steps of nalgebra's `balance_parlett_reinsch` (2-norm, radix 2; the same operations, so
/// the same result), with its loops bounded: nalgebra's never ends when a row or column norm
/// overflows to inf (`inf / 2 = inf`) or underflows to 0 (found by the `design_notch` fuzz
/// target). A row/column whose norms are not finite and positive is left unscaled, and at most
/// [`MAX_BALANCING_SWEEPS`] sweeps are made (LAPACK's `dgebal` converges in a few).
pub(crate) fn balanced(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let mut m = a.clone();
    let n = m.nrows().min(m.ncols());
    let mut d = vec![1.0_f64; n];
    for _ in 0..MAX_BALANCING_SWEEPS {
        let mut converged = true;
        for (i, di) in d.iter_mut().enumerate() {
            let (sq_col, sq_row) = (m.column(i).norm_squared(), m.row(i).norm_squared());
            let s = sq_col + sq_row;
            let (mut col, mut row) = (sq_col.sqrt(), sq_row.sqrt());
            let usable = |v: f64| v.is_finite() && v > 0.0;
            if !(usable(col) && usable(row) && s.is_finite()) {
                continue;
            }
            let mut f = 1.0_f64;
            // Each loop moves the ratio col/row by 4 per step: within the f64 exponent range
            // that is at most ~1100 steps; the bound only guards against the impossible.
            for _ in 0..2200 {
                if col >= row / 2.0 {
                    break;
                }
                col *= 2.0;
                row /= 2.0;
                f *= 2.0;
            }
            for _ in 0..2200 {
                if col < row * 2.0 {
                    break;
                }
                col /= 2.0;
                row *= 2.0;
                f /= 2.0;
            }
            if col * col + row * row < 0.95 * s && f.is_finite() && f > 0.0 {
                converged = false;
                *di *= f;
                m.column_mut(i).scale_mut(f);
                m.row_mut(i).unscale_mut(f);
            }
        }
        if converged {
            break;
        }
    }
    (m, d)
}

/// Most sweeps [`balanced`] makes over the rows and columns.
const MAX_BALANCING_SWEEPS: usize = 100;

/// Controllable canonical realization of `num/den`, both in the same "descending" layout:
/// `(b0 x^n + … + bn)/(a0 x^n + … + an)` with `num` right-aligned (padded to `den.len()`).
///
/// Used for both `s` (descending powers of s) and `z^-1` (ascending powers of z^-1 multiplied
/// by z^n gives exactly this layout). `den[0]` must be nonzero, `num.len() ≤ den.len()`.
pub(crate) fn companion_realization(
    num: &[f64],
    den: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = den.len().saturating_sub(1);
    let a0 = den.first().copied().unwrap_or(1.0);
    let den: Vec<f64> = den.iter().map(|v| v / a0).collect();
    let mut padded = vec![0.0; (n + 1).saturating_sub(num.len())];
    padded.extend(num.iter().map(|v| v / a0));
    let b0 = padded.first().copied().unwrap_or(0.0);
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, 1);
    let mut c = DMatrix::<f64>::zeros(1, n);
    for j in 0..n {
        let aj = den.get(j + 1).copied().unwrap_or(0.0);
        a[(0, j)] = -aj;
        c[(0, j)] = padded.get(j + 1).copied().unwrap_or(0.0) - b0 * aj;
    }
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    if n > 0 {
        b[(0, 0)] = 1.0;
    }
    (a, b, c, DMatrix::from_element(1, 1, b0))
}

#[cfg(test)]
mod tests {
    /// Found by the `design_notch` fuzz target: nalgebra's balancing never returned when a
    /// row or column norm overflowed (`inf / 2 = inf`) or underflowed. Ours returns, and the
    /// eigenvalues of `[[0, 1e200], [1e-200, 0]]` (±1) and of a matrix whose squared norms
    /// overflow are right.
    #[test]
    fn balancing_returns_on_norms_that_overflow_or_underflow() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1e200, 1e-200, 0.0]);
        let mut ev: Vec<f64> = eigenvalues(&a).iter().map(|z| z.re).collect();
        ev.sort_by(f64::total_cmp);
        assert!(
            (ev[0] + 1.0).abs() < 1e-12 && (ev[1] - 1.0).abs() < 1e-12,
            "{ev:?}"
        );
        let huge = DMatrix::from_row_slice(2, 2, &[1e300, 1e300, 0.0, 2.0]);
        let (_, d) = balanced(&huge);
        assert!(d.iter().all(|v| v.is_finite() && *v > 0.0));
        let mut ev: Vec<f64> = eigenvalues(&huge).iter().map(|z| z.re).collect();
        ev.sort_by(f64::total_cmp);
        assert!(
            (ev[0] - 2.0).abs() < 1e-9 && (ev[1] / 1e300 - 1.0).abs() < 1e-12,
            "{ev:?}"
        );
        let tiny = DMatrix::from_row_slice(2, 2, &[0.5, 1e-320, 1e-320, 0.25]);
        assert!(balanced(&tiny).1.iter().all(|v| v.is_finite()));
    }

    use super::*;

    /// A pure delay closed by a gain, `1 + c z^-n = 0`: every pole on the circle
    /// `|z| = |c|^(1/n)`, where the unshifted QR iteration stalls (found through the Python
    /// binding's `closed_loop_stability` for delays of 10 samples and more). Every pole comes
    /// back, at `|c|^(1/n)` and at the angles of the n-th roots of `−c`.
    #[test]
    fn eigenvalues_of_a_pure_delay_loop_all_on_one_circle() {
        for n in [2_usize, 10, 11, 16, 24, 40] {
            for c in [0.5_f64, -0.9, 1.0, 3.0] {
                // companion matrix of z^n + c: ones on the subdiagonal, −c in the top right
                let mut a = DMatrix::zeros(n, n);
                for i in 1..n {
                    a[(i, i - 1)] = 1.0;
                }
                a[(0, n - 1)] = -c;
                let ev = eigenvalues(&a);
                assert_eq!(ev.len(), n);
                let r = c.abs().powf(1.0 / n as f64);
                for z in &ev {
                    assert!((z.norm() - r).abs() < 1e-9, "n = {n}, c = {c}: {z}");
                    // z^n = −c
                    let w = z.powu(n as u32) + c;
                    assert!(w.norm() < 1e-8 * c.abs().max(1.0), "n = {n}, c = {c}: {z}");
                }
            }
        }
    }

    #[test]
    fn rejects_dimension_mismatch() {
        let e = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(2, 1),
            DMatrix::zeros(1, 3),
            DMatrix::zeros(1, 1),
        );
        assert_eq!(
            e,
            Err(PlantError::DimensionMismatch {
                what: "C",
                expected: (1, 2),
                found: (1, 3)
            })
        );
    }

    #[test]
    fn rejects_non_finite_entry() {
        let e = StateSpace::new(
            DMatrix::from_element(1, 1, f64::INFINITY),
            DMatrix::zeros(1, 1),
            DMatrix::zeros(1, 1),
            DMatrix::zeros(1, 1),
        );
        assert!(matches!(e, Err(PlantError::NonFinite { what: "A", .. })));
    }
}
