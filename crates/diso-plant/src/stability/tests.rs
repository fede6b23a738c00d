use super::*;

/// `Π (1 − r_i z^-1)` for given roots (with their conjugates for complex ones).
fn poly_from(roots: &[Complex<f64>]) -> impl Fn(Complex<f64>) -> Complex<f64> + '_ {
    move |z: Complex<f64>| {
        let w = z.inv();
        roots
            .iter()
            .flat_map(|&r| {
                let conj = (r.im != 0.0).then_some(r.conj());
                core::iter::once(r).chain(conj)
            })
            .map(|r| 1.0 - r * w)
            .product()
    }
}

fn outside(roots: &[Complex<f64>], radius: f64) -> usize {
    roots
        .iter()
        .map(|r| if r.im != 0.0 { 2 } else { 1 } * usize::from(r.norm() > radius))
        .sum()
}

/// Roots placed where a fixed grid fails: 2e-7 inside and outside the contour, a pair of
/// roots 1e-5 apart on the same side of it (two turns in a 1e-5 rad window), roots exactly
/// on the unit circle seen from `1 ∓ band`, and a 0.9997 pole beside a unit-circle one (an
/// AFC channel). Each count equals the direct count.
#[test]
fn counts_roots_close_to_the_contour() {
    let polar = |r: f64, t: f64| Complex::from_polar(r, t);
    let roots = [
        polar(1.0 - MARGINAL_BAND - 2e-7, 0.7),
        polar(1.0 - MARGINAL_BAND + 2e-7, 1.1),
        polar(0.9999, 0.3),
        polar(0.9999, 0.3 + 1e-5),
        polar(1.0, 0.05),
        Complex::new(1.0, 0.0),
        Complex::new(-1.0 - 5e-7, 0.0),
        polar(0.9997, 2.0),
        polar(1.0, 2.0 + 1e-4),
        Complex::new(0.5, 0.0),
    ];
    let f = poly_from(&roots);
    for radius in [1.0 - MARGINAL_BAND, 1.0 + MARGINAL_BAND, 0.99995, 0.6, 1.5] {
        assert_eq!(
            zeros_outside(&f, radius),
            Ok(outside(&roots, radius)),
            "radius {radius}"
        );
    }
    let c = argument_principle_count(&f).unwrap();
    assert_eq!(c, PoleCount::of(&expand(&roots)));
    assert_eq!((c.beyond_inner, c.beyond_outer), (8, 0)); // 2 + 2 + 1 + 1 + 2 within the band
    assert_eq!(c.stability(), Stability::Marginal);
}

fn expand(roots: &[Complex<f64>]) -> Vec<Complex<f64>> {
    roots
        .iter()
        .flat_map(|&r| {
            let conj = (r.im != 0.0).then_some(r.conj());
            core::iter::once(r).chain(conj)
        })
        .collect()
}

/// 120 roots spread near the circle (radius 0.999 … 1.001, a deterministic sequence): the
/// count at several radii equals the direct count.
#[test]
fn counts_many_roots() {
    let mut x: u64 = 12345;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let roots: Vec<Complex<f64>> = (0..60)
        .map(|_| Complex::from_polar(0.999 + 0.002 * next(), core::f64::consts::PI * next()))
        .collect();
    let f = poly_from(&roots);
    for radius in [0.9995, 1.0, 1.0005, 1.0 + MARGINAL_BAND] {
        assert_eq!(
            zeros_outside(&f, radius),
            Ok(outside(&roots, radius)),
            "{radius}"
        );
    }
}

/// A zero on the contour cannot be resolved, and a function with a pole outside is not a
/// polynomial in `z^-1` (its count would be negative): both are errors, not counts.
#[test]
fn refuses_what_it_cannot_count() {
    let on = |z: Complex<f64>| 1.0 - 0.9 / z;
    assert!(matches!(
        zeros_outside(on, 0.9),
        Err(ArgumentError::NotFinite { .. } | ArgumentError::Unresolved { .. })
    ));
    let pole = |z: Complex<f64>| 1.0 / (1.0 - 2.0 / z);
    assert!(matches!(
        zeros_outside(pole, 1.0),
        Err(ArgumentError::NotAWinding { .. })
    ));
    let e = zeros_outside(pole, 1.0).unwrap_err();
    assert!(e.to_string().contains("half-turns"), "{e}");
}

/// The verdict: agreed counts give the stability; different counts or a failed contour give
/// `Unresolved`, which is never stable.
#[test]
fn verdict_needs_both_criteria() {
    let eig = [Complex::new(0.0, 1.0 + 2e-6), Complex::new(0.2, 0.0)];
    let s = ClosedLoopStability::new(&eig, Ok(PoleCount::of(&eig)));
    assert_eq!(s.verdict(), Verdict::Agreed(Stability::Unstable));
    assert_eq!(s.verdict().name(), "unstable");
    assert!((s.max_pole_angle() - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
    let failed = ClosedLoopStability::new(&eig, Err(ArgumentError::TooManyEvaluations));
    assert_eq!(failed.verdict(), Verdict::Unresolved);
    assert!(!failed.verdict().is_stable());
    let stable = [Complex::new(0.5, 0.1)];
    let ok = ClosedLoopStability::new(&stable, Ok(PoleCount::of(&stable)));
    assert!(ok.verdict().is_stable());
    assert_eq!(ok.verdict().name(), "stable");
    let empty = ClosedLoopStability::new(&[], Ok(PoleCount::of(&[])));
    assert_eq!(
        (empty.max_pole_magnitude(), empty.verdict().name()),
        (0.0, "stable")
    );
}

#[test]
fn a_pole_without_answer_is_never_counted_stable() {
    let nan = Complex::new(f64::NAN, f64::NAN);
    let eig = [Complex::new(0.5, 0.0), nan, Complex::new(0.9, 0.0)];
    let count = PoleCount::of(&eig);
    assert_eq!((count.beyond_inner, count.beyond_outer), (1, 1));
    assert_eq!(count.stability(), Stability::Unstable);
    let s = ClosedLoopStability::new(&eig, Ok(PoleCount::of(&[Complex::new(0.5, 0.0)])));
    assert!(s.max_pole_magnitude().is_nan());
    assert_eq!(s.verdict(), Verdict::Unresolved);
}

#[test]
fn a_non_finite_closed_loop_matrix_returns_without_answer() {
    // nalgebra's own `complex_eigenvalues` never returns on this matrix.
    let a = nalgebra::DMatrix::from_row_slice(
        3,
        3,
        &[0.5, 1.0, 0.0, 0.0, f64::NAN, 1.0, 0.2, 0.0, 0.3],
    );
    let eig = crate::ss::eigenvalues(&a);
    assert_eq!(eig.len(), 3);
    assert!(PoleCount::of(&eig).stability() == Stability::Unstable);
    // A user's state space with such an `A` is refused before any analysis.
    let refused = crate::DiscreteSs::new(
        a,
        nalgebra::DMatrix::zeros(3, 1),
        nalgebra::DMatrix::zeros(1, 3),
        nalgebra::DMatrix::zeros(1, 1),
        1e-3,
    );
    assert!(matches!(
        refused,
        Err(crate::PlantError::NonFinite { what: "A", .. })
    ));
}
