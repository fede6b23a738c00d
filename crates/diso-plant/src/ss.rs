//! Continuous state space `ẋ = A x + B u`, `y = C x + D u` (time in s).

use crate::continuous::ContinuousResponse;
use crate::error::{finite, PlantError};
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

    /// Continuous poles: the eigenvalues of `A`, rad/s.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.a)
    }
}

impl ContinuousResponse for StateSpace {
    /// SISO response; for a MIMO model this is the (0, 0) entry of
    /// [`response_matrix`](StateSpace::response_matrix).
    fn response_jw(&self, omega_rad_s: f64) -> Complex<f64> {
        self.response_matrix(omega_rad_s)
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

/// Eigenvalues of a square matrix (empty for 0×0).
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if a.nrows() == 0 {
        return Vec::new();
    }
    a.complex_eigenvalues().iter().copied().collect()
}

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
    use super::*;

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
