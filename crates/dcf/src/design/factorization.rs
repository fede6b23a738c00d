//! The doubly coprime factorization of eq. (7) and the Bezout check of eq. (5).

use afc_core::Complex;
use diso_plant::StateSpace;
use nalgebra::DMatrix;
use std::vec::Vec;

use super::{CMat, DcfError};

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

/// Rejects gains `F` (m×n), `L` (n×p) of the wrong shape for `plant` or with a non-finite
/// entry.
fn check_gains(plant: &StateSpace, f: &DMatrix<f64>, l: &DMatrix<f64>) -> Result<(), DcfError> {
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
    Ok(())
}

/// Rejects a plant with a nonzero `D` (eq. (7) is for a strictly proper `G`).
fn check_strictly_proper(plant: &StateSpace) -> Result<(), DcfError> {
    match plant.d().iter().find(|v| **v != 0.0) {
        Some(v) => Err(DcfError::InvalidParameter {
            what: "plant D = 0 (eq. 7 is for a strictly proper G)",
            value: *v,
        }),
        None => Ok(()),
    }
}

/// The eigenvalue of `m` of largest real part if that real part is `≥ 0` (or NaN).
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
        check_gains(plant, f, l)?;
        check_strictly_proper(plant)?;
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
