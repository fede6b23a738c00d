//! The coefficient boundary between the design and the tick: [`RawCoefficients`] (plain `f64`
//! arrays, what the design exports and firmware embeds), the realization's block structure
//! ([`phi_entry_allowed`], [`gamma_entry_allowed`]), and the checks [`super::DsaController::new`]
//! runs on the way in ([`RuntimeError`]).

use afc_core::ptos::PtosError;
use core::fmt;
use core::ops::Range;

/// Number of controller states (observer 4, LM model 2, `X` of R 4, `(ηs+1)⁻²` lags 2).
pub const STATES: usize = 12;
/// Number of controller inputs `w = [r, y, u₁ᵃ, u₂ᵃ]`.
pub const INPUTS: usize = 4;
/// Observer states `x̂ = [ŷ₁, ẏ̂₁, ŷ₂, ẏ̂₂]` (µm, µm/s, µm, µm/s).
pub const OBSERVER: Range<usize> = 0..4;
/// LM model states `ξ` (µm, µm/s), slaved to `x̂[0..2]` in the PTOS mode.
pub const LM_MODEL: Range<usize> = 4..6;
/// LM block of `ζ` (the `X ε` filter of R, `A₁ − B₁F₁`).
pub const ZETA_LM: Range<usize> = 6..8;
/// PA block of `ζ` (`A₂ − B₂F₂`).
pub const ZETA_PA: Range<usize> = 8..10;
/// The two lags `q₁`, `q₂` of `(ηs+1)⁻²`.
pub const LAGS: Range<usize> = 10..12;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Observer,
    LmModel,
    ZetaLm,
    ZetaPa,
    Lags,
    Outside,
}

const fn block(i: usize) -> Block {
    if i < OBSERVER.end {
        Block::Observer
    } else if i < LM_MODEL.end {
        Block::LmModel
    } else if i < ZETA_LM.end {
        Block::ZetaLm
    } else if i < ZETA_PA.end {
        Block::ZetaPa
    } else if i < LAGS.end {
        Block::Lags
    } else {
        Block::Outside
    }
}

/// Whether `Φ[row][col]` may be non-zero in the realization's block structure. The design
/// sets every other entry to exactly 0, [`super::DsaController::new`] rejects a non-zero one.
///
/// The state keeps the layout of [`crate::design::TwoDofDesign::controller_state_space`]
/// (continuous coordinates): observer `x̂` ([`OBSERVER`]), LM model `ξ` ([`LM_MODEL`]), the
/// `X` part `ζ` of the R filters in its LM and PA blocks ([`ZETA_LM`], [`ZETA_PA`]: `A − BF`
/// is block diagonal because `F = diag(F₁, F₂)`), and the two `(ηs+1)⁻¹` lags `q` ([`LAGS`]).
/// The continuous `A` is block lower triangular in this order (`ξ` is driven by `r` alone,
/// `ζ` and `q` by the innovation `ε = y − C x̂`), and Tustin keeps the pattern (63 of 144
/// entries; `Γ`: [`gamma_entry_allowed`]):
///
/// ```text
///            x̂    ξ    ζ_LM  ζ_PA  q
/// x̂        [ Φ    .    .     .     .  ]
/// ξ        [ .    Φ    .     .     .  ]
/// ζ_LM     [ Φ    .    Φ     .     .  ]
/// ζ_PA     [ Φ    .    .     Φ     .  ]
/// q        [ Φ    .    Φ     Φ     ◣  ]        (◣: q₁ ← q₁; q₂ ← q₁, q₂)
/// ```
///
/// ```
/// use dcf::runtime::phi_entry_allowed;
/// assert!(phi_entry_allowed(7, 1));  // ζ_LM ← x̂
/// assert!(!phi_entry_allowed(1, 7)); // x̂ is not driven by ζ
/// assert!(!phi_entry_allowed(10, 11) && phi_entry_allowed(11, 10)); // lags in cascade
/// ```
pub const fn phi_entry_allowed(row: usize, col: usize) -> bool {
    match (block(row), block(col)) {
        (Block::Lags, Block::Lags) => col <= row,
        (Block::Outside, _) | (_, Block::Outside) => false,
        (Block::ZetaLm | Block::ZetaPa | Block::Lags, Block::Observer)
        | (Block::Lags, Block::ZetaLm | Block::ZetaPa) => true,
        (a, b) => a as u8 == b as u8,
    }
}

/// Whether `Γ[row][col]` (columns `[r, y, u₁ᵃ, u₂ᵃ]`) may be non-zero: `r` drives only the
/// LM model, `y` and the applied inputs drive every other state (32 of 48 entries).
///
/// ```
/// use dcf::runtime::gamma_entry_allowed;
/// assert!(gamma_entry_allowed(5, 0) && !gamma_entry_allowed(5, 1));
/// assert!(gamma_entry_allowed(0, 2) && !gamma_entry_allowed(0, 0));
/// ```
pub const fn gamma_entry_allowed(row: usize, col: usize) -> bool {
    match block(row) {
        Block::Outside => false,
        Block::LmModel => col == 0,
        _ => col >= 1 && col < INPUTS,
    }
}

/// The plain coefficient set exported by the design ([`crate::design`]) and validated by
/// [`super::DsaController::new`]: `f64` arrays, no allocation, copyable into firmware as
/// constants. `Φ` and `Γ` are stored dense, with exact zeros outside the block structure
/// ([`phi_entry_allowed`], [`gamma_entry_allowed`]); the run-time struct keeps only the
/// structural entries.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RawCoefficients {
    /// `Φ` (STATES × STATES).
    pub phi: [[f64; STATES]; STATES],
    /// `Γ` (STATES × INPUTS), columns `[r, y, u₁ᵃ, u₂ᵃ]`.
    pub gamma: [[f64; INPUTS]; STATES],
    /// `C` (2 × STATES), V per state unit.
    pub c: [[f64; STATES]; 2],
    /// `E = C Γ + D` (2 × INPUTS).
    pub e: [[f64; INPUTS]; 2],
    /// Observer output row `C` over the first four states (`ŷ = ŷ₁ + ŷ₂`).
    pub c_y: [f64; 4],
    /// Input limits `[ū₁, ū₂]`, V.
    pub u_max: [f64; 2],
    /// PTOS parameters `[h₁, h₂, k₁, ū₁]` (see [`afc_core::ptos::Ptos::new`]).
    pub ptos: [f64; 4],
}

/// Why the run-time controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RuntimeError {
    /// A coefficient is NaN/±inf: `what[row][col]`.
    NonFinite {
        /// coefficient group (`"phi"`, `"gamma"`, `"c"`, `"e"`, `"c_y"`)
        what: &'static str,
        /// row
        row: usize,
        /// column
        col: usize,
    },
    /// A finite `f64` coefficient overflows the target float type.
    NotRepresentable {
        /// the value
        value: f64,
    },
    /// A coefficient outside the realization's block structure is not zero
    /// ([`phi_entry_allowed`], [`gamma_entry_allowed`]): the tick would ignore it.
    OutsideStructure {
        /// `"phi"` or `"gamma"`
        what: &'static str,
        /// row
        row: usize,
        /// column
        col: usize,
        /// the value
        value: f64,
    },
    /// A diagonal block of `Φ` has an eigenvalue on or outside the unit circle: every
    /// controller state must be a stable filter of `(r, y, uᵃ)` (the no-windup argument of
    /// the module docs).
    Unstable {
        /// the block (`"observer"`, `"LM model"`, `"zeta LM"`, `"zeta PA"`, `"lags"`)
        block: &'static str,
    },
    /// `‖E_u‖∞ ≥ 1`: the applied-input loop `uᵃ = sat(c + E_u uᵃ)` is not a contraction, so the
    /// tick could not solve it uniquely.
    AlgebraicLoop {
        /// the row-sum norm found (must be < 1)
        norm: f64,
    },
    /// A limit or threshold violates its rule (`what` names both).
    InvalidParameter {
        /// name and rule, e.g. `"u_max > 0"`
        what: &'static str,
        /// the value
        value: f64,
    },
    /// The PTOS parameters were rejected.
    Ptos(PtosError),
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { what, row, col } => {
                write!(f, "coefficient {what}[{row}][{col}] is not finite")
            }
            Self::NotRepresentable { value } => write!(
                f,
                "coefficient {value} is not representable in the target float type"
            ),
            Self::OutsideStructure {
                what,
                row,
                col,
                value,
            } => write!(
                f,
                "coefficient {what}[{row}][{col}] = {value} must be 0: it lies outside the realization's block structure (observer, LM model, R filter, lags)"
            ),
            Self::Unstable { block } => write!(
                f,
                "the {block} block of phi has an eigenvalue with |z| >= 1: every controller state must be a stable filter"
            ),
            Self::AlgebraicLoop { norm } => write!(
                f,
                "applied-input feedthrough norm {norm} must be < 1 for a unique solution of u = sat(c + E u)"
            ),
            Self::InvalidParameter { what, value } => write!(f, "{value} violates {what}"),
            Self::Ptos(e) => write!(f, "PTOS: {e}"),
        }
    }
}

impl core::error::Error for RuntimeError {}

/// `v` in `F`, rejecting a non-finite or non-representable value (`what[row][col]` names it).
pub(super) fn conv<F: afc_core::Sample>(
    v: f64,
    what: &'static str,
    row: usize,
    col: usize,
) -> Result<F, RuntimeError> {
    if !v.is_finite() {
        return Err(RuntimeError::NonFinite { what, row, col });
    }
    match F::from(v) {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(RuntimeError::NotRepresentable { value: v }),
    }
}

/// [`conv`] of every entry of `m`.
pub(super) fn conv_mat<F: afc_core::Sample, const R: usize, const C: usize>(
    m: &[[f64; C]; R],
    what: &'static str,
) -> Result<[[F; C]; R], RuntimeError> {
    let mut out = [[F::zero(); C]; R];
    for (i, (orow, mrow)) in out.iter_mut().zip(m.iter()).enumerate() {
        for (j, (o, &v)) in orow.iter_mut().zip(mrow.iter()).enumerate() {
            *o = conv(v, what, i, j)?;
        }
    }
    Ok(out)
}

/// Rejects a non-zero entry outside the pattern `allowed`.
pub(super) fn check_structure<const R: usize, const C: usize>(
    m: &[[f64; C]; R],
    what: &'static str,
    allowed: fn(usize, usize) -> bool,
) -> Result<(), RuntimeError> {
    for (row, r) in m.iter().enumerate() {
        for (col, &value) in r.iter().enumerate() {
            if value != 0.0 && !allowed(row, col) {
                return Err(RuntimeError::OutsideStructure {
                    what,
                    row,
                    col,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// The `R2 × C2` sub-block of `m` starting at `(r0, c0)` (zeros where `m` has no entry).
pub(super) fn sub<
    F: afc_core::Sample,
    const R2: usize,
    const C2: usize,
    const R: usize,
    const C: usize,
>(
    m: &[[F; C]; R],
    r0: usize,
    c0: usize,
) -> [[F; C2]; R2] {
    let mut out = [[F::zero(); C2]; R2];
    for (orow, mrow) in out.iter_mut().zip(m.iter().skip(r0)) {
        for (o, v) in orow.iter_mut().zip(mrow.iter().skip(c0)) {
            *o = *v;
        }
    }
    out
}

/// Whether every root of the monic polynomial `zⁿ + a[0] zⁿ⁻¹ + … + a[n−1]` lies strictly
/// inside the unit circle (Schur–Cohn step-down: the reflection coefficients `kₙ = aₙ`,
/// `a'ᵢ = (aᵢ − kₙ aₙ₋ᵢ)/(1 − kₙ²)` must all satisfy `|k| < 1`). `n ≤ 4`.
fn schur_stable<F: afc_core::Sample>(a: &[F]) -> bool {
    let mut c = [F::zero(); 4];
    let n = a.len().min(4);
    for (ci, ai) in c.iter_mut().zip(a) {
        *ci = *ai;
    }
    for m in (1..=n).rev() {
        let k = c.get(m - 1).copied().unwrap_or_else(F::nan);
        // NaN fails too
        if k.is_nan() || k.abs() >= F::one() {
            return false;
        }
        let prev = c;
        let d = F::one() - k * k;
        // a'_i = (a_i − k a_{m−i}) / (1 − k²), i = 1..m−1 (c[i−1] holds a_i)
        for (i, ci) in c.iter_mut().enumerate().take(m - 1) {
            let mirror = prev.get(m - 2 - i).copied().unwrap_or_else(F::zero);
            *ci = (prev.get(i).copied().unwrap_or_else(F::zero) - k * mirror) / d;
        }
    }
    true
}

/// Characteristic polynomial `zⁿ + a₁zⁿ⁻¹ + … + aₙ` of an `n × n` matrix (`n ≤ 4`) by
/// Faddeev–LeVerrier (`M₁ = I`, `aₖ = −tr(A Mₖ)/k`, `Mₖ₊₁ = A Mₖ + aₖ I`), as `[a₁, …, aₙ]`
/// in the first `n` entries.
fn char_poly<F: afc_core::Sample, const N: usize>(m: &[[F; N]; N]) -> [F; 4] {
    let mut a = [F::zero(); 4];
    let mut mk = [[F::zero(); N]; N];
    for (i, row) in mk.iter_mut().enumerate() {
        if let Some(v) = row.get_mut(i) {
            *v = F::one();
        }
    }
    let mut k = F::zero();
    for ak in a.iter_mut().take(N) {
        k = k + F::one();
        // A M_k
        let mut am = [[F::zero(); N]; N];
        for (arow, mrow) in am.iter_mut().zip(m.iter()) {
            for (j, v) in arow.iter_mut().enumerate() {
                *v = mrow.iter().zip(mk.iter()).fold(F::zero(), |acc, (&x, r)| {
                    acc + x * r.get(j).copied().unwrap_or_else(F::zero)
                });
            }
        }
        let tr = am.iter().enumerate().fold(F::zero(), |acc, (i, r)| {
            acc + r.get(i).copied().unwrap_or_else(F::zero)
        });
        *ak = -tr / k;
        mk = am;
        for (i, row) in mk.iter_mut().enumerate() {
            if let Some(v) = row.get_mut(i) {
                *v = *v + *ak;
            }
        }
    }
    a
}

/// Whether every eigenvalue of the `N × N` block `m` (`N ≤ 4`) lies strictly inside the unit
/// circle, computed in the block's own float type.
pub(super) fn block_stable<F: afc_core::Sample, const N: usize>(m: &[[F; N]; N]) -> bool {
    let a = char_poly(m);
    schur_stable(a.get(..N.min(4)).unwrap_or(&[]))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    /// The pattern has 63 entries in Φ and 32 in Γ (module docs), and both reject indices
    /// outside the matrices.
    #[test]
    fn block_structure_counts() {
        let phi = (0..STATES)
            .flat_map(|i| (0..STATES).map(move |j| (i, j)))
            .filter(|&(i, j)| phi_entry_allowed(i, j))
            .count();
        let gamma = (0..STATES)
            .flat_map(|i| (0..INPUTS).map(move |j| (i, j)))
            .filter(|&(i, j)| gamma_entry_allowed(i, j))
            .count();
        assert_eq!((phi, gamma), (63, 32));
        assert!(!phi_entry_allowed(STATES, 0) && !gamma_entry_allowed(0, INPUTS));
    }

    /// Schur–Cohn against known roots: (z − 0.9)(z + 0.5) stable, (z − 1.01) z unstable,
    /// a pair at |z| = 0.999 stable and at 1.001 unstable, and a quartic of two such pairs.
    #[test]
    fn schur_cohn_matches_known_roots() {
        let pair = |r: f64, th: f64| [-2.0 * r * th.cos(), r * r];
        assert!(schur_stable(&[-0.4, -0.45]));
        assert!(!schur_stable(&[-1.01, 0.0]));
        assert!(schur_stable(&pair(0.999, 0.3)));
        assert!(!schur_stable(&pair(1.001, 0.3)));
        let quartic = |p: [f64; 2], q: [f64; 2]| {
            [
                p[0] + q[0],
                p[1] + q[1] + p[0] * q[0],
                p[0] * q[1] + p[1] * q[0],
                p[1] * q[1],
            ]
        };
        assert!(schur_stable(&quartic(pair(0.99, 0.2), pair(0.5, 2.0))));
        assert!(!schur_stable(&quartic(pair(1.02, 0.2), pair(0.5, 2.0))));
        assert!(!schur_stable(&[f64::NAN, 0.0]));
    }

    /// Faddeev–LeVerrier: a rotation-scaling block r·R(θ) has z² − 2r cos θ z + r², and a
    /// block-diagonal 4×4 of two of them has their product.
    #[test]
    fn char_poly_of_rotation_blocks() {
        let (r, th) = (0.8_f64, 0.4_f64);
        let m = [[r * th.cos(), -r * th.sin()], [r * th.sin(), r * th.cos()]];
        let a = char_poly(&m);
        assert!((a[0] + 2.0 * r * th.cos()).abs() < 1e-15 && (a[1] - r * r).abs() < 1e-15);
        let mut m4 = [[0.0; 4]; 4];
        m4[0][0] = 0.5;
        m4[1][1] = -0.25;
        m4[2][2] = 1.5;
        m4[3][3] = 0.1;
        assert!(!block_stable(&m4));
        m4[2][2] = 0.9;
        m4[0][3] = 7.0; // triangular: eigenvalues stay on the diagonal
        assert!(block_stable(&m4));
    }
}
