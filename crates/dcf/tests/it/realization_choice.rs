//! Why the run-time controller keeps the physical coordinates (`dcf::runtime`, "Sparse
//! realization"): similarity transforms to a block-diagonal (modal) `Φ` are exact in `f64`
//! but ill-conditioned, and with the coefficients rounded to `f32` they lose the exact
//! cancellation that gives `K₂` its integrator, so the static error of a step grows by one to
//! two orders of magnitude.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use dcf::design::TwoDofDesign;
use diso_plant::c2d;
use nalgebra::{DMatrix, DVector};

const TS: f64 = 2e-4;

/// The Tustin split form `(Φ, Γ, C, E)` of `(A, B, C, D)` at `TS`.
type Split = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// Solves `Dᵢ Y − Y Dⱼ = −E` (Kronecker form).
fn sylvester(di: &DMatrix<f64>, dj: &DMatrix<f64>, e: &DMatrix<f64>) -> DMatrix<f64> {
    let (ni, nj) = (di.nrows(), dj.nrows());
    let mut k = DMatrix::zeros(ni * nj, ni * nj);
    for c in 0..nj {
        for r in 0..ni {
            for r2 in 0..ni {
                k[(c * ni + r, c * ni + r2)] += di[(r, r2)];
            }
            for c2 in 0..nj {
                k[(c * ni + r, c2 * ni + r)] -= dj[(c2, c)];
            }
        }
    }
    let rhs = DVector::from_fn(ni * nj, |i, _| -e[(i % ni, i / ni)]);
    let y = k.lu().solve(&rhs).unwrap();
    DMatrix::from_fn(ni, nj, |r, c| y[c * ni + r])
}

/// Refines `t` until `t⁻¹ a t` is block diagonal for the partition `sizes` (Newton steps
/// `t ← t (I + Y)`, `Dᵢ Yᵢⱼ − Yᵢⱼ Dⱼ = −Eᵢⱼ`; off-blocks that are exactly zero stay zero),
/// then returns `t`.
fn block_diagonalize(a: &DMatrix<f64>, mut t: DMatrix<f64>, sizes: &[usize]) -> DMatrix<f64> {
    let n = a.nrows();
    let off: Vec<usize> = sizes
        .iter()
        .scan(0, |o, s| {
            let b = *o;
            *o += s;
            Some(b)
        })
        .collect();
    for _ in 0..8 {
        let am = t.clone().try_inverse().unwrap() * a * &t;
        let mut y = DMatrix::<f64>::zeros(n, n);
        for (i, (&oi, &si)) in off.iter().zip(sizes).enumerate() {
            for (j, (&oj, &sj)) in off.iter().zip(sizes).enumerate() {
                let e = am.view((oi, oj), (si, sj)).into_owned();
                if i == j || e.iter().all(|v| *v == 0.0) {
                    continue;
                }
                let di = am.view((oi, oi), (si, si)).into_owned();
                let dj = am.view((oj, oj), (sj, sj)).into_owned();
                y.view_mut((oi, oj), (si, sj))
                    .copy_from(&sylvester(&di, &dj, &e));
            }
        }
        t = &t * (DMatrix::identity(n, n) + y);
    }
    t
}

/// The controller in the coordinates `x = t z`, off-blocks of `t⁻¹ A t` set to zero, by
/// Tustin at `TS`.
fn realize(d: &TwoDofDesign, t: &DMatrix<f64>, sizes: &[usize]) -> Split {
    let sys = d.controller_state_space().unwrap();
    let ti = t.clone().try_inverse().unwrap();
    let mut am = &ti * sys.a() * t;
    let block: Vec<usize> = sizes
        .iter()
        .enumerate()
        .flat_map(|(b, &s)| std::iter::repeat_n(b, s))
        .collect();
    for i in 0..am.nrows() {
        for j in 0..am.ncols() {
            if block[i] != block[j] {
                am[(i, j)] = 0.0;
            }
        }
    }
    let n = am.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let m = (&id - &am * (0.5 * TS)).try_inverse().unwrap();
    let phi = &m * (&id + &am * (0.5 * TS));
    let gam = &m * (&ti * sys.b()) * (0.5 * TS);
    let c = sys.c() * t;
    let e = &c * &gam + sys.d();
    (phi, gam, c, e)
}

/// Relative static error `1 − y∞/r` of the sampled loop in mode b (ZOH plant, the split form
/// `x = s + Γ w`, `u = (I − E_u)⁻¹ (C s + E_r r + E_y y)`, `s' = Φ x + Γ w`), from its
/// steady state (a linear solve, no simulation).
fn static_error(d: &TwoDofDesign, (phi, gam, c, e): &Split) -> f64 {
    let gz = c2d::zoh(&d.plant().state_space().unwrap(), TS).unwrap();
    let (ad, bd, cp) = (gz.a(), gz.b(), gz.c());
    let n = phi.nrows();
    let m = (DMatrix::identity(2, 2) - e.columns(2, 2))
        .try_inverse()
        .unwrap();
    // u = Kp xp + Ks s + Kr r
    let kp = &m * e.column(1) * cp;
    let ks = &m * c;
    let kr = &m * e.column(0);
    let gu = gam.columns(2, 2).into_owned();
    // g = Γ w = Gp xp + Gs s + Gr r
    let gp = gam.column(1) * cp + &gu * &kp;
    let gs = &gu * &ks;
    let gr = gam.column(0) + &gu * &kr;
    let phi_i = phi + DMatrix::identity(n, n);
    let np = ad.nrows();
    let mut a = DMatrix::<f64>::zeros(np + n, np + n);
    a.view_mut((0, 0), (np, np)).copy_from(&(ad + bd * &kp));
    a.view_mut((0, np), (np, n)).copy_from(&(bd * &ks));
    a.view_mut((np, 0), (n, np)).copy_from(&(&phi_i * &gp));
    a.view_mut((np, np), (n, n))
        .copy_from(&(phi + &phi_i * &gs));
    let mut b = DVector::<f64>::zeros(np + n);
    b.rows_mut(0, np).copy_from(&(bd * &kr));
    b.rows_mut(np, n).copy_from(&(&phi_i * &gr));
    let z = (DMatrix::identity(np + n, np + n) - a)
        .lu()
        .solve(&b)
        .unwrap();
    1.0 - (cp * z.rows(0, np))[0]
}

fn to_f32((phi, gam, c, e): &Split) -> Split {
    let q = |m: &DMatrix<f64>| m.map(|v| v as f32 as f64);
    (q(phi), q(gam), q(c), q(e))
}

fn condition(t: &DMatrix<f64>) -> f64 {
    let s = t.clone().svd(false, false).singular_values;
    s.max() / s.min()
}

/// Three realizations of the same controller: the physical coordinates (the run-time one),
/// the R filter and lags decoupled from the observer (blocks x̂ 4, ξ 2, ζ_LM 2, ζ_PA 2, q 2),
/// and a fully modal form (ξ first, then the observer's two pole pairs split through the
/// kernels of `(A − LC)² − 2 Re λ (A − LC) + |λ|²`, then ζ_LM, ζ_PA, q: six 2×2 blocks).
/// In `f64` all three track a step with a static error below 1e-9 (the transforms' round-off,
/// condition number × 1e-16). With `f32` coefficients the physical one keeps 1.2e-6 of the
/// step (< 2e-6 asserted), the decoupled one 2.5e-5 (≥ 10× asserted), the modal one 8.6e-5
/// (≥ 30×); both transforms have condition numbers above 1e4 (2.5e5 and 1.1e5).
#[test]
fn modal_realizations_lose_the_static_accuracy_in_f32() {
    let d = TwoDofDesign::paper().unwrap();
    let a = d.controller_state_space().unwrap().a().clone();
    let id = DMatrix::<f64>::identity(12, 12);
    let physical = (id.clone(), vec![12]);
    let decoupled_sizes = vec![4, 2, 2, 2, 2];
    let decoupled = (
        block_diagonalize(&a, id.clone(), &decoupled_sizes),
        decoupled_sizes,
    );
    // modal: ξ (states 4, 5) first, the observer's pair subspaces next, ζ and q in place
    let obs = a.view((0, 0), (4, 4)).into_owned();
    let mut cols = Vec::new();
    for z in obs.complex_eigenvalues().iter().filter(|z| z.im > 0.0) {
        let k = &obs * &obs - &obs * (2.0 * z.re) + DMatrix::identity(4, 4) * z.norm_sqr();
        let svd = k.svd(false, true);
        let v_t = svd.v_t.unwrap();
        let mut order: Vec<usize> = (0..4).collect();
        order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
        cols.extend(order[..2].iter().map(|&r| v_t.row(r).transpose()));
    }
    assert_eq!(cols.len(), 4, "two complex pole pairs");
    let mut t0 = DMatrix::<f64>::zeros(12, 12);
    t0[(4, 0)] = 1.0;
    t0[(5, 1)] = 1.0;
    t0.view_mut((0, 2), (4, 4))
        .copy_from(&DMatrix::from_columns(&cols));
    for k in 6..12 {
        t0[(k, k)] = 1.0;
    }
    let modal_sizes = vec![2; 6];
    let modal = (block_diagonalize(&a, t0, &modal_sizes), modal_sizes);

    let mut e32 = Vec::new();
    for (name, (t, sizes)) in [
        ("physical", &physical),
        ("decoupled", &decoupled),
        ("modal", &modal),
    ] {
        let split = realize(&d, t, sizes);
        let (e64, e) = (static_error(&d, &split), static_error(&d, &to_f32(&split)));
        let k = condition(t);
        println!("{name}: cond(T) {k:.2e}, static error f64 {e64:.1e}, f32 coefficients {e:.2e}");
        assert!(e64.abs() < 1e-9, "{name}: {e64}");
        if name != "physical" {
            assert!(k > 1e4, "{name}: {k}");
        }
        e32.push(e.abs());
    }
    assert!(e32[0] < 2e-6, "{e32:?}");
    assert!(
        e32[1] >= 10.0 * e32[0] && e32[2] >= 30.0 * e32[0],
        "{e32:?}"
    );
}
