//! Crate-private polynomial helpers (coefficient vectors, real and complex).

use nalgebra::DMatrix;
use num_complex::Complex;

/// Product of two polynomials given by coefficient vectors in the same ordering
/// (ascending or descending: convolution does not care).
pub(crate) fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    if p.is_empty() || q.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, &a) in p.iter().enumerate() {
        for (j, &b) in q.iter().enumerate() {
            if let Some(o) = out.get_mut(i + j) {
                *o += a * b;
            }
        }
    }
    out
}

/// Sum of two polynomials in **descending** powers (aligned at the constant term).
pub(crate) fn add_desc(p: &[f64], q: &[f64]) -> Vec<f64> {
    let n = p.len().max(q.len());
    let mut out = vec![0.0; n];
    for (o, &a) in out.iter_mut().skip(n - p.len()).zip(p) {
        *o += a;
    }
    for (o, &b) in out.iter_mut().skip(n - q.len()).zip(q) {
        *o += b;
    }
    out
}

/// Sum of two polynomials in **ascending** powers (aligned at the constant term).
pub(crate) fn add_asc(p: &[f64], q: &[f64]) -> Vec<f64> {
    let n = p.len().max(q.len());
    let mut out = vec![0.0; n];
    for (o, &a) in out.iter_mut().zip(p) {
        *o += a;
    }
    for (o, &b) in out.iter_mut().zip(q) {
        *o += b;
    }
    out
}

/// Monic polynomial `Π (x − r_i)` from its roots, descending powers, complex coefficients.
pub(crate) fn from_roots(roots: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let mut p = vec![Complex::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); p.len() + 1];
        for (i, &c) in p.iter().enumerate() {
            if let Some(n) = next.get_mut(i) {
                *n += c;
            }
            if let Some(n) = next.get_mut(i + 1) {
                *n -= c * r;
            }
        }
        p = next;
    }
    p
}

/// Evaluates a real polynomial in descending powers at complex `x` (Horner).
pub(crate) fn eval_desc(p: &[f64], x: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * x + c)
}

/// Roots of a polynomial in descending powers, `p[0] x^n + … + p[n]`, as the eigenvalues of
/// its companion matrix. `p[0]` must be nonzero.
pub(crate) fn roots_desc(p: &[f64]) -> Vec<Complex<f64>> {
    let n = p.len().saturating_sub(1);
    let Some(&lead) = p.first() else {
        return Vec::new();
    };
    if n == 0 {
        return Vec::new();
    }
    let mut c = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        c[(0, j)] = -p.get(j + 1).copied().unwrap_or(0.0) / lead;
    }
    for i in 1..n {
        c[(i, i - 1)] = 1.0;
    }
    c.complex_eigenvalues().iter().copied().collect()
}

/// Removes leading (highest-power, descending order) zero coefficients; keeps at least one.
pub(crate) fn trim_leading_zeros(p: &[f64]) -> Vec<f64> {
    let first = p
        .iter()
        .position(|&c| c != 0.0)
        .unwrap_or(p.len().saturating_sub(1));
    p.get(first..).map(<[f64]>::to_vec).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_of_known_quadratic() {
        // (x − 1)(x − 2) = x² − 3x + 2
        let mut r: Vec<f64> = roots_desc(&[1.0, -3.0, 2.0]).iter().map(|z| z.re).collect();
        r.sort_by(f64::total_cmp);
        assert!((r[0] - 1.0).abs() < 1e-12 && (r[1] - 2.0).abs() < 1e-12);
        let p = from_roots(&[Complex::new(1.0, 0.0), Complex::new(2.0, 0.0)]);
        assert!((p[1].re + 3.0).abs() < 1e-15 && (p[2].re - 2.0).abs() < 1e-15);
        assert_eq!(mul(&[1.0, 1.0], &[1.0, -1.0]), vec![1.0, 0.0, -1.0]);
        assert_eq!(add_desc(&[1.0, 2.0], &[3.0]), vec![1.0, 5.0]);
        assert_eq!(add_asc(&[1.0, 2.0], &[3.0]), vec![4.0, 2.0]);
        assert_eq!(trim_leading_zeros(&[0.0, 0.0, 2.0]), vec![2.0]);
    }
}
