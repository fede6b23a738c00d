//! Host-side realization of a general IIR filter/controller `num(z^-1)/den(z^-1)` as the
//! second-order sections an [`afc_core::Iir`] runs (design time, `f64`; the run-time block
//! only takes the sections, [`afc_core::SosCascade::from_sections`]).
//!
//! Why not a direct form: a canonical direct form II of `num/den` keeps the state
//! `w = x / den`. When `den` and `num` share a factor on the unit circle (the AFC-DISO
//! controller `C_mlp` shares `(1 - z^-1)`), `w` integrates the input through a pole that
//! the output never shows, and drifts without bound while `y` still looks right. Removing
//! the common factor *before* realization leaves only the poles the transfer function
//! really has, so every internal state is an observable signal.
//!
//! Realization ([`IirDesign::new`], `f64`, orders up to [`MAX_ORDER`]):
//! 1. roots of both polynomials (in `z`) by Aberth–Ehrlich with Newton polishing
//!    (private module `roots`);
//! 2. a zero and a pole closer than `tol(m) = clamp(64·eps^(1/m), 1e-9, 1e-4)·max(1, |p|)`
//!    are a common factor, `m` the multiplicity of the root cluster (a double root is only
//!    found to ~`sqrt(eps)`); both polynomials are divided exactly (synthetic division) by
//!    the more accurately known root (the isolated one), and the roots are found again, until
//!    no common root remains;
//! 3. the remaining roots are paired into real second-order sections like scipy's
//!    `zpk2sos(pairing="nearest")`: the pole closest to the unit circle first, with its
//!    conjugate or the next-closest real pole, and the zero(s) nearest to it; sections with
//!    poles nearer the unit circle run later. Real poles at `z = ±1` (within `64 eps`) are
//!    snapped to exactly `±1` and given their own first-order section, so an integrator stays
//!    an exact integrator in `f32` (`1 - z^-1` is exact, `1 - 1.52 z^-1 + 0.52 z^-2` is not);
//!    complex pairs with `|p|^2` within `64 eps` of 1 get exactly `a2 = 1`;
//! 4. the overall gain `num[first nonzero] / den[0]` is applied at the output.

mod roots;

use afc_core::{Biquad, FilterError, FrequencyResponse, Iir};
use num_complex::Complex;
use roots::{Monic, Roots, C64};

/// The highest order [`IirDesign::new`] realizes (after trailing zeros are dropped).
///
/// ```
/// assert_eq!(diso_plant::iir::MAX_ORDER, 32);
/// ```
pub const MAX_ORDER: usize = 32;

const N: usize = MAX_ORDER;

/// A realized IIR design: `H(z) = gain · ∏ sections`, the sections in processing order, and
/// what the realization found (the order after cancellation, the cancelled factors).
#[derive(Clone, Debug, PartialEq)]
pub struct IirDesign {
    gain: f64,
    sections: Vec<Biquad<f64>>,
    order: usize,
    cancelled: usize,
}

/// A real root factor, in `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Factor {
    /// `(1 - r z^-1)`
    Real(f64),
    /// `(1 - p z^-1)(1 - p* z^-1) = 1 + s z^-1 + t z^-2`; `p` the upper-half-plane root
    Pair { p: C64, s: f64, t: f64 },
    /// `z^-1` (a zero at infinity: leading zero coefficients of the numerator)
    Delay,
}

impl Factor {
    /// Coefficients in `z^-1` (ascending), padded to degree 2.
    fn poly(self) -> [f64; 3] {
        match self {
            Self::Real(r) => [1.0, -r, 0.0],
            Self::Pair { s, t, .. } => [1.0, s, t],
            Self::Delay => [0.0, 1.0, 0.0],
        }
    }

    fn degree(self) -> usize {
        match self {
            Self::Pair { .. } => 2,
            _ => 1,
        }
    }

    fn root(self) -> Option<C64> {
        match self {
            Self::Real(r) => Some(C64::new(r, 0.0)),
            Self::Pair { p, .. } => Some(p),
            Self::Delay => None,
        }
    }

    /// `|1 - |p||`: distance of the pole from the unit circle.
    fn circle_distance(self) -> f64 {
        self.root()
            .map_or(f64::INFINITY, |p| (1.0 - p.norm()).abs())
    }

    fn is_unit_real(self) -> bool {
        matches!(self, Self::Real(r) if r.abs() == 1.0)
    }
}

/// Product of two (at most first-degree) or one second-degree factor polynomials.
fn mul(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    let [p0, p1, p2] = p;
    let [q0, q1, q2] = q;
    // degree(p) + degree(q) <= 2 by construction, so the z^-3, z^-4 terms are zero
    [p0 * q0, p0 * q1 + p1 * q0, p0 * q2 + p1 * q1 + p2 * q0]
}

/// Fixed-capacity bag of factors with "taken" marks.
#[derive(Clone, Copy)]
struct Bag<const N: usize> {
    items: [Option<Factor>; N],
}

impl<const N: usize> Bag<N> {
    fn new() -> Self {
        Self { items: [None; N] }
    }

    fn push(&mut self, f: Factor) {
        if let Some(slot) = self.items.iter_mut().find(|s| s.is_none()) {
            *slot = Some(f);
        }
    }

    fn is_empty(&self) -> bool {
        self.items.iter().all(Option::is_none)
    }

    /// Removes and returns the factor minimizing `key` among those accepted by `filter`.
    fn take_min(
        &mut self,
        filter: impl Fn(Factor) -> bool,
        key: impl Fn(Factor) -> f64,
    ) -> Option<Factor> {
        let mut best: Option<(&mut Option<Factor>, f64)> = None;
        for slot in self.items.iter_mut() {
            if let Some(f) = *slot {
                if filter(f) {
                    let k = key(f);
                    if best.as_ref().is_none_or(|(_, bk)| k < *bk) {
                        best = Some((slot, k));
                    }
                }
            }
        }
        best.and_then(|(slot, _)| slot.take())
    }
}

const EPS: f64 = f64::EPSILON;

fn snap_unit(x: f64) -> f64 {
    if (x.abs() - 1.0).abs() <= 64.0 * EPS {
        x.signum()
    } else {
        x
    }
}

/// Splits roots into real roots and conjugate pairs (each pair once, by its upper root).
fn factors<const N: usize>(roots: &[C64], bag: &mut Bag<N>) {
    let thr = |z: C64| 1e-6 * z.norm().max(1.0);
    let mut lower_used = [false; N];
    for &u in roots.iter().filter(|&&z| z.im > thr(z)) {
        // the unused lower-half root closest to conj(u)
        let partner = roots
            .iter()
            .zip(lower_used.iter_mut())
            .filter(|(z, used)| z.im < -thr(**z) && !**used)
            .min_by(|(a, _), (b, _)| {
                let da = (**a - u.conj()).norm();
                let db = (**b - u.conj()).norm();
                da.total_cmp(&db)
            });
        match partner {
            Some((l, used)) => {
                *used = true;
                let p = (u + l.conj()) * 0.5;
                let t = p.norm_sqr();
                let t = if (t - 1.0).abs() <= 64.0 * EPS {
                    1.0
                } else {
                    t
                };
                bag.push(Factor::Pair {
                    p,
                    s: -2.0 * p.re,
                    t,
                });
            }
            None => bag.push(Factor::Real(snap_unit(u.re))),
        }
    }
    for (z, used) in roots.iter().zip(lower_used.iter()) {
        if z.im.abs() <= thr(*z) || (z.im < 0.0 && !*used) {
            bag.push(Factor::Real(snap_unit(z.re)));
        }
    }
}

/// The zero factors for a section whose denominator has `slots` (1 or 2) degrees and whose
/// critical pole is `p1`.
fn take_zeros<const N: usize>(zeros: &mut Bag<N>, p1: C64, slots: usize) -> [f64; 3] {
    let dist = |f: Factor| f.root().map_or(f64::INFINITY, |z| (z - p1).norm());
    let real_or_delay = |f: Factor| !matches!(f, Factor::Pair { .. });
    let is_real = |f: Factor| matches!(f, Factor::Real(_));
    let is_pair = |f: Factor| matches!(f, Factor::Pair { .. });
    let one = [1.0, 0.0, 0.0];
    if slots == 1 {
        let z = zeros
            .take_min(is_real, dist)
            .or_else(|| zeros.take_min(real_or_delay, dist))
            .or_else(|| zeros.take_min(is_pair, dist));
        return z.map_or(one, Factor::poly);
    }
    let Some(z1) = zeros.take_min(|_| true, dist) else {
        return one;
    };
    if z1.degree() == 2 {
        return z1.poly();
    }
    if let Some(z2) = zeros
        .take_min(is_real, dist)
        .or_else(|| zeros.take_min(real_or_delay, dist))
    {
        return mul(z1.poly(), z2.poly());
    }
    // z1 is the only first-degree zero left: prefer a pair now and keep z1 for later
    if let Some(pair) = zeros.take_min(is_pair, dist) {
        zeros.push(z1);
        return pair.poly();
    }
    z1.poly()
}

/// `(b, a)` coefficient pairs (ascending powers of `z^-1`, `a[0] = 1`) of up to `N` sections.
type SectionsF64<const N: usize> = [([f64; 3], [f64; 3]); N];

/// Sections as `(b, a)` in `f64`, in processing order; `None` if more than `N` are needed.
fn pair_sections<const N: usize>(
    mut zeros: Bag<N>,
    mut poles: Bag<N>,
    isolate_unit_poles: bool,
) -> Option<(SectionsF64<N>, usize)> {
    let mut pole_secs = [([0.0; 3], [0.0; 3]); N];
    let mut n_pole = 0;
    while let Some(p1) = poles.take_min(|_| true, Factor::circle_distance) {
        let r1 = p1.root().unwrap_or_default();
        let (den, slots) = match p1 {
            Factor::Real(_) if isolate_unit_poles && p1.is_unit_real() => (p1.poly(), 1),
            Factor::Real(_) => {
                let partner = poles.take_min(
                    |f| matches!(f, Factor::Real(_)) && !(isolate_unit_poles && f.is_unit_real()),
                    Factor::circle_distance,
                );
                match partner {
                    Some(p2) => (mul(p1.poly(), p2.poly()), 2),
                    None => (p1.poly(), 1),
                }
            }
            _ => (p1.poly(), 2),
        };
        let num = take_zeros(&mut zeros, r1, slots);
        *pole_secs.get_mut(n_pole)? = (num, den);
        n_pole += 1;
    }
    let mut zero_secs = [([0.0; 3], [1.0, 0.0, 0.0]); N];
    let mut n_zero = 0;
    while !zeros.is_empty() {
        let num = take_zeros(&mut zeros, C64::new(0.0, 0.0), 2);
        zero_secs.get_mut(n_zero)?.0 = num;
        n_zero += 1;
    }
    if n_pole + n_zero > N {
        return None;
    }
    // zero-only sections first, then pole sections from least to most critical
    let mut out = [([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]); N];
    let order = zero_secs
        .iter()
        .take(n_zero)
        .chain(pole_secs.iter().take(n_pole).rev());
    for (slot, sec) in out.iter_mut().zip(order) {
        *slot = *sec;
    }
    Some((out, n_pole + n_zero))
}

/// Cluster size of `z` among `roots` (itself included): roots within `1e-3·max(1,|z|)`.
fn multiplicity(z: C64, roots: &[C64]) -> usize {
    let r = 1e-3 * z.norm().max(1.0);
    roots.iter().filter(|&&w| (w - z).norm() <= r).count()
}

/// Distance from `roots[index]` to the nearest *other* root of `roots`.
fn isolation(index: usize, roots: &[C64]) -> f64 {
    let z = roots.get(index).copied().unwrap_or_default();
    roots
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != index)
        .map(|(_, &w)| (w - z).norm())
        .fold(f64::INFINITY, f64::min)
}

/// The best common root of the two root sets, as the more accurately known estimate.
fn common_root<const N: usize>(zr: &Roots<N>, pr: &Roots<N>) -> Option<C64> {
    let (zs, ps) = (zr.as_slice(), pr.as_slice());
    let mut best: Option<(usize, usize, f64)> = None;
    for (i, &z) in zs.iter().enumerate() {
        for (j, &p) in ps.iter().enumerate() {
            let m = multiplicity(z, zs).max(multiplicity(p, ps));
            let tol = (64.0 * EPS.powf(1.0 / m as f64)).clamp(1e-9, 1e-4) * p.norm().max(1.0);
            let d = (z - p).norm();
            if d <= tol && best.is_none_or(|(_, _, bd)| d / tol < bd) {
                best = Some((i, j, d / tol));
            }
        }
    }
    let (i, j, _) = best?;
    let (z, p) = (zs.get(i).copied()?, ps.get(j).copied()?);
    let (iz, ip) = (isolation(i, zs), isolation(j, ps));
    let cluster = 1e-3 * p.norm().max(1.0);
    Some(if iz > cluster && ip > cluster {
        (z + p) * 0.5
    } else if iz >= ip {
        z
    } else {
        p
    })
}

fn trim_trailing_zeros(p: &[f64]) -> &[f64] {
    let len = p.iter().rposition(|&c| c != 0.0).map_or(0, |i| i + 1);
    p.get(..len).unwrap_or(&[])
}

fn check_finite(what: &'static str, p: &[f64]) -> Result<(), FilterError> {
    match p.iter().position(|c| !c.is_finite()) {
        Some(index) => Err(FilterError::NonFinite { what, index }),
        None => Ok(()),
    }
}

fn to_f<F: afc_core::Sample>(v: f64) -> Result<F, FilterError> {
    F::from(v)
        .filter(|x| x.is_finite())
        .ok_or(FilterError::NotRepresentable { value: v })
}

impl IirDesign {
    /// `H(z) = (num[0] + num[1] z^-1 + ...) / (den[0] + den[1] z^-1 + ...)` (ascending
    /// powers of `z^-1`, the papers' sign convention), realized as sections (module docs).
    /// Trailing zero coefficients are ignored; leading zero numerator coefficients are pure
    /// delays.
    ///
    /// Errors: [`FilterError::EmptyNumerator`], [`FilterError::EmptyDenominator`],
    /// [`FilterError::NonFinite`] (`what = "num"`/`"den"`), [`FilterError::ZeroLeadingDenominator`],
    /// [`FilterError::OrderTooHigh`] (above [`MAX_ORDER`]), [`FilterError::RootsNotConverged`].
    ///
    /// ```
    /// use diso_plant::iir::IirDesign;
    /// // C_mlp of the AFC-DISO paper: (1 - z^-1) cancels, one integrator remains
    /// let c = IirDesign::new(&[1.86, -1.14, -1.86, 1.14], &[1.0, -2.52, 2.04, -0.52]).unwrap();
    /// assert_eq!((c.order(), c.cancelled(), c.sections().len()), (2, 1, 2));
    /// assert_eq!(c.gain(), 1.86);
    /// assert_eq!(c.sections()[1].a(), [1.0, -1.0, 0.0]); // the exact integrator, last
    /// ```
    pub fn new(num: &[f64], den: &[f64]) -> Result<Self, FilterError> {
        if num.is_empty() {
            return Err(FilterError::EmptyNumerator);
        }
        if den.is_empty() {
            return Err(FilterError::EmptyDenominator);
        }
        check_finite("num", num)?;
        check_finite("den", den)?;
        let den0 = den.first().copied().unwrap_or(0.0);
        if den0 == 0.0 {
            return Err(FilterError::ZeroLeadingDenominator);
        }
        let num = trim_trailing_zeros(num);
        let den = trim_trailing_zeros(den);
        let n = den.len().saturating_sub(1);
        let m = num.len().saturating_sub(1);
        let order = m.max(n);
        if order > N {
            return Err(FilterError::OrderTooHigh { order, capacity: N });
        }
        let Some(delays) = num.iter().position(|&c| c != 0.0) else {
            // H = 0
            return Ok(Self {
                gain: 0.0,
                sections: Vec::new(),
                order: 0,
                cancelled: 0,
            });
        };
        let lead = num.get(delays).copied().unwrap_or(1.0);
        let mut zp = Monic::<N>::new("num/num[first nonzero]", lead, num.iter().skip(delays + 1))?;
        let mut pp = Monic::<N>::new("den/den[0]", den0, den.iter().skip(1))?;

        let mut cancelled = 0;
        let (zr, pr) = loop {
            let (zr, pr) = (zp.roots()?, pp.roots()?);
            let Some(r) = common_root(&zr, &pr) else {
                break (zr, pr);
            };
            if r.im.abs() <= 1e-6 * r.norm().max(1.0) || zp.degree() < 2 || pp.degree() < 2 {
                let r = snap_unit(r.re);
                zp.deflate_real(r);
                pp.deflate_real(r);
                cancelled += 1;
            } else {
                let (s, t) = (-2.0 * r.re, r.norm_sqr());
                zp.deflate_quadratic(s, t);
                pp.deflate_quadratic(s, t);
                cancelled += 2;
            }
        };

        let mut zeros = Bag::<N>::new();
        factors(zr.as_slice(), &mut zeros);
        for _ in 0..delays {
            zeros.push(Factor::Delay);
        }
        let mut poles = Bag::<N>::new();
        factors(pr.as_slice(), &mut poles);
        let (secs, used) = pair_sections(zeros, poles, true)
            .or_else(|| pair_sections(zeros, poles, false))
            .ok_or(FilterError::OrderTooHigh { order, capacity: N })?;

        let sections = secs
            .iter()
            .take(used)
            .map(|&(b, a)| Biquad::new(b, a))
            .collect::<Result<Vec<_>, _>>()?;
        let gain = lead / den0;
        if !gain.is_finite() {
            return Err(FilterError::NonFinite {
                what: "num[first nonzero]/den[0]",
                index: 0,
            });
        }
        Ok(Self {
            gain,
            sections,
            order: (zp.degree() + delays).max(pp.degree()),
            cancelled,
        })
    }

    /// The sections, in processing order.
    pub fn sections(&self) -> &[Biquad<f64>] {
        &self.sections
    }

    /// Overall gain `num[first nonzero] / den[0]`, applied at the output.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Order of the realized filter, after common factors were removed.
    pub fn order(&self) -> usize {
        self.order
    }

    /// How many common pole/zero factors (roots, a complex pair counts 2) were removed.
    pub fn cancelled(&self) -> usize {
        self.cancelled
    }

    /// Largest pole magnitude of the realized (reduced) filter.
    pub fn max_pole_magnitude(&self) -> f64 {
        self.sections
            .iter()
            .map(Biquad::max_pole_magnitude)
            .fold(0.0, f64::max)
    }

    /// The run-time block: the sections rounded once to `F` in an [`afc_core::Iir`] of
    /// capacity `C` (no root finding at run time).
    ///
    /// Errors: [`FilterError::NotRepresentable`] (a coefficient overflows `F`),
    /// [`FilterError::TooManySections`] (more sections than `C`).
    ///
    /// ```
    /// use diso_plant::iir::IirDesign;
    /// let d = IirDesign::new(&[1.86, -1.14, -1.86, 1.14], &[1.0, -2.52, 2.04, -0.52]).unwrap();
    /// let c = d.realize::<f32, 2>().unwrap();
    /// assert_eq!(c.len(), 2);
    /// assert!(d.realize::<f32, 1>().is_err());
    /// ```
    pub fn realize<F: afc_core::Sample, const C: usize>(&self) -> Result<Iir<F, C>, FilterError> {
        let mut sections = Vec::with_capacity(self.sections.len());
        for s in &self.sections {
            let worst = s
                .b()
                .into_iter()
                .chain(s.a())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            sections.push(
                s.cast()
                    .ok_or(FilterError::NotRepresentable { value: worst })?,
            );
        }
        Iir::from_sections(to_f(self.gain)?, &sections)
    }
}

/// [`IirDesign::new`] then [`IirDesign::realize`]: the run-time `Iir<F, C>` of `num/den`.
///
/// ```
/// let c = diso_plant::iir::realize::<f64, 4>(&[1.0], &[1.0, -1.0]).unwrap(); // integrator
/// assert_eq!(c.sections()[0].a(), [1.0, -1.0, 0.0]);
/// ```
pub fn realize<F: afc_core::Sample, const C: usize>(
    num: &[f64],
    den: &[f64],
) -> Result<Iir<F, C>, FilterError> {
    IirDesign::new(num, den)?.realize()
}

impl FrequencyResponse<f64> for IirDesign {
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        self.sections
            .iter()
            .fold(Complex::new(self.gain, 0.0), |acc, s| {
                acc * s.freq_response(omega_t)
            })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use afc_core::frequency::poly_z_inv;
    use afc_core::IirState;

    /// Product of polynomials in `z^-1` (ascending coefficients).
    fn poly(factors: &[&[f64]]) -> Vec<f64> {
        factors.iter().fold(vec![1.0], |acc, f| {
            let mut out = vec![0.0; acc.len() + f.len() - 1];
            for (i, a) in acc.iter().enumerate() {
                for (j, b) in f.iter().enumerate() {
                    out[i + j] += a * b;
                }
            }
            out
        })
    }

    fn pair(r: f64, theta: f64) -> [f64; 3] {
        [1.0, -2.0 * r * theta.cos(), r * r]
    }

    struct Case {
        name: &'static str,
        num: Vec<f64>,
        den: Vec<f64>,
        order: usize,
        cancelled: usize,
        /// frequencies (rad/sample) where num/den is 0/0 and is not compared
        skip: Vec<f64>,
    }

    fn cases() -> Vec<Case> {
        vec![
            Case {
                name: "order-5 lowpass-like, complex and real poles, zeros at -1 and on the circle",
                num: poly(&[&[0.5], &[1.0, 1.0], &[1.0, 1.0], &pair(1.0, 2.0)]),
                den: poly(&[&pair(0.9, 0.3), &pair(0.7, 1.2), &[1.0, -0.3]]),
                order: 5,
                cancelled: 0,
                skip: vec![],
            },
            Case {
                name: "unit-circle complex pair cancelled",
                num: poly(&[&pair(1.0, 0.8), &[1.0, -0.5]]),
                den: poly(&[&pair(1.0, 0.8), &pair(0.8, 0.4)]),
                order: 2,
                cancelled: 2,
                skip: vec![0.8],
            },
            Case {
                name: "pure delays in the numerator",
                num: vec![0.0, 0.0, 1.0, 0.5],
                den: vec![1.0, -0.9],
                order: 3,
                cancelled: 0,
                skip: vec![],
            },
            Case {
                name: "FIR only",
                num: vec![1.0, 2.0, 3.0, 2.0, 1.0],
                den: vec![2.0],
                order: 4,
                cancelled: 0,
                skip: vec![],
            },
            Case {
                name: "double zero cancels double pole",
                num: poly(&[&[1.0, -0.9], &[1.0, -0.9], &[1.0, 0.3]]),
                den: poly(&[&[1.0, -0.9], &[1.0, -0.9], &[1.0, -0.2], &[1.0, -0.5]]),
                order: 2,
                cancelled: 2,
                skip: vec![],
            },
            Case {
                name: "simple zero cancels one of a triple pole",
                num: poly(&[&[1.0, -0.6], &[1.0, 0.5]]),
                den: poly(&[&[1.0, -0.6], &[1.0, -0.6], &[1.0, -0.6]]),
                order: 2,
                cancelled: 1,
                skip: vec![],
            },
            Case {
                name: "C_mlp of the AFC-DISO paper",
                num: vec![1.86, -1.14, -1.86, 1.14],
                den: vec![1.0, -2.52, 2.04, -0.52],
                order: 2,
                cancelled: 1,
                skip: vec![0.0],
            },
        ]
    }

    #[test]
    fn iir_order_and_cancellation_count_match_the_factorization() {
        for c in cases() {
            let iir = IirDesign::new(&c.num, &c.den).unwrap();
            assert_eq!(
                (iir.order(), iir.cancelled()),
                (c.order, c.cancelled),
                "{}",
                c.name
            );
            assert!(iir.sections().len() <= 6);
        }
    }

    #[test]
    fn iir_frequency_response_equals_polynomial_ratio() {
        for c in cases() {
            let iir = IirDesign::new(&c.num, &c.den).unwrap();
            let iir32 = realize::<f32, 6>(&c.num, &c.den).unwrap();
            for i in 0..=500 {
                let w = core::f64::consts::PI * i as f64 / 500.0;
                if c.skip.iter().any(|s| (w - s).abs() < 0.01) {
                    continue;
                }
                let direct = poly_z_inv(&c.num, w) / poly_z_inv(&c.den, w);
                let h = iir.freq_response(w);
                let scale = direct.norm().max(1e-6);
                assert!(
                    (h - direct).norm() <= 1e-9 * scale,
                    "{} at w={w}: {h} vs {direct}",
                    c.name
                );
                let h32 = iir32.freq_response(w as f32);
                let d32 = (Complex::new(h32.re as f64, h32.im as f64) - direct).norm();
                assert!(d32 <= 1e-3 * scale.max(1e-2), "{} f32 at w={w}", c.name);
            }
        }
    }

    #[test]
    fn iir_impulse_response_equals_long_division() {
        for c in cases() {
            let iir = realize::<f64, 6>(&c.num, &c.den).unwrap();
            let mut h = [0.0_f64; 50];
            for k in 0..50 {
                let feedback: f64 = (1..c.den.len())
                    .filter(|&j| j <= k)
                    .map(|j| c.den[j] * h[k - j])
                    .sum();
                h[k] = (c.num.get(k).copied().unwrap_or(0.0) - feedback) / c.den[0];
            }
            let mut s = IirState::default();
            for (k, &hk) in h.iter().enumerate() {
                let y = iir.process(&mut s, if k == 0 { 1.0 } else { 0.0 });
                assert!(
                    (y - hk).abs() <= 1e-9 * hk.abs().max(1.0),
                    "{} k={k}: {y} vs {hk}",
                    c.name
                );
            }
        }
    }

    #[test]
    fn iir_sections_put_poles_nearest_the_unit_circle_last() {
        let c = &cases()[0];
        let iir = realize::<f64, 6>(&c.num, &c.den).unwrap();
        let mags: Vec<f64> = iir
            .sections()
            .iter()
            .map(Biquad::max_pole_magnitude)
            .collect();
        assert_eq!(mags.len(), 3);
        assert!(mags.windows(2).all(|w| w[0] <= w[1] + 1e-12), "{mags:?}");
        assert!((iir.max_pole_magnitude() - 0.9).abs() < 1e-12);
    }

    #[test]
    fn iir_rejects_invalid_polynomials() {
        type I = IirDesign;
        assert_eq!(I::new(&[], &[1.0]), Err(FilterError::EmptyNumerator));
        assert_eq!(I::new(&[1.0], &[]), Err(FilterError::EmptyDenominator));
        assert_eq!(
            I::new(&[1.0, f64::NAN], &[1.0]),
            Err(FilterError::NonFinite {
                what: "num",
                index: 1
            })
        );
        assert_eq!(
            I::new(&[1.0], &[1.0, f64::INFINITY]),
            Err(FilterError::NonFinite {
                what: "den",
                index: 1
            })
        );
        assert_eq!(
            I::new(&[1.0], &[0.0, 1.0]),
            Err(FilterError::ZeroLeadingDenominator)
        );
        let mut long = vec![0.0; MAX_ORDER + 2];
        long[0] = 1.0;
        long[MAX_ORDER + 1] = 1.0;
        assert_eq!(
            I::new(&long, &[1.0]),
            Err(FilterError::OrderTooHigh {
                order: MAX_ORDER + 1,
                capacity: MAX_ORDER
            })
        );
        // more sections than the run-time block holds
        assert_eq!(
            I::new(&[1.0, 0.0, 0.0, 0.0, 1.0], &[1.0])
                .unwrap()
                .realize::<f64, 1>(),
            Err(FilterError::TooManySections {
                sections: 2,
                capacity: 1
            })
        );
        // trailing zeros do not count towards the order
        assert!(I::new(&[1.0, 0.5, 0.0, 0.0, 0.0], &[1.0, -0.5, 0.0, 0.0]).is_ok());
        assert!(matches!(
            realize::<f32, 2>(&[1e300], &[1.0]),
            Err(FilterError::NotRepresentable { .. })
        ));
    }

    #[test]
    fn iir_zero_numerator_is_the_zero_filter() {
        let iir = realize::<f64, 2>(&[0.0, 0.0], &[1.0, -0.5]).unwrap();
        let mut s = IirState::default();
        assert_eq!(iir.process(&mut s, 1.0), 0.0);
        assert_eq!(iir.freq_response(0.3), Complex::new(0.0, 0.0));
        // the gain 0 is a section of its own (`SosCascade::from_sections`)
        assert_eq!(iir.sections().len(), 1);
        assert_eq!(iir.sections()[0].b(), [0.0; 3]);
    }

    fn check_policy<F: afc_core::Sample + core::fmt::Debug>(huge: F) {
        let c = cases().pop().unwrap(); // C_mlp: contains an integrator
        let iir = realize::<F, 4>(&c.num, &c.den).unwrap();
        let input = |k: usize| F::from((k as f64 * 0.41).sin()).unwrap();
        let (mut st, mut st_ref) = (IirState::default(), IirState::default());
        for k in 0..300 {
            let (x, x_ref) = match k {
                100 => (F::nan(), F::zero()),
                101 => (F::infinity(), F::zero()),
                102 => (F::neg_infinity(), F::zero()),
                _ => (input(k), input(k)),
            };
            assert_eq!(iir.process(&mut st, x), iir.process(&mut st_ref, x_ref));
            assert!(st.is_finite());
        }
        // huge finite samples (1e300 / 1e38) leave the state finite
        let mut st = IirState::default();
        for _ in 0..5000 {
            let y = iir.process(&mut st, huge);
            assert!(st.is_finite() && y.is_finite());
        }
        // overflow (the integrator under F::MAX) resets the state; then the block is fresh
        let mut st = IirState::default();
        let mut reset = false;
        for _ in 0..5000 {
            let y = iir.process(&mut st, F::max_value());
            assert!(st.is_finite() && y.is_finite());
            if st == IirState::default() {
                reset = true;
                break;
            }
        }
        assert!(reset);
        let mut fresh = IirState::default();
        for k in 0..100 {
            assert_eq!(
                iir.process(&mut st, input(k)),
                iir.process(&mut fresh, input(k))
            );
        }
    }

    #[test]
    fn iir_non_finite_input_is_zero_and_overflow_resets_f64() {
        check_policy(1e300_f64);
    }

    #[test]
    fn iir_non_finite_input_is_zero_and_overflow_resets_f32() {
        check_policy(1e38_f32);
    }
}
