//! The MIIC paper (Feng, Ling, Ming, Xiao, Proc. IMechE Part I 231(10), 2017): the coupled
//! parallel piezo stage (P-561.3CD) sampled at 10 kHz.
//!
//! * [`pxx`]: `P_xx(s) = P_yy(s)` of eq. (24), input V, output µm (the paper's ZPK: 6 zeros,
//!   8 poles, `k = −18 684`; the stray `∏_{j=1}^{6}` line printed under eq. (24) is an
//!   extraction artefact and is ignored). DC gain 0.841 µm/V, resonance 211.3 Hz, a
//!   non-minimum-phase zero at `+7345.7 rad/s`.
//! * [`feedback_controller`]: `C_x(s) = C_y(s)` of eq. (25).
//! * [`Coupling`] / [`CouplingPreset`]: the cross-coupling terms `P_xy`, `P_yx`, which the
//!   paper does **not** give (see [`PRIMARY`] for our definition).
//! * [`PartialFractionZoh`]: the exact ZOH realization used for every block. Eq. (24) has
//!   nearly cancelling pole/zero pairs (−1.1384 vs −1.16, −14.68 vs −15.02 rad/s); expanding
//!   it to polynomials and a companion-form state space loses ~4 digits, so the model is
//!   realized by partial fractions (one complex first-order block per pole, residues from the
//!   product form, which involves only differences of the printed roots) and each block is
//!   discretized in closed form: `z[k+1] = e^{pT} z[k] + (e^{pT} − 1)/p · u[k]`,
//!   `y = Re(c·z)`. That is the exact ZOH of the model (step invariant).

use crate::c2d;
use crate::discrete::{DiscreteSs, DiscreteTf};
use crate::error::{sample_time, PlantError};
use crate::tf::Tf;
use crate::zpk::Zpk;
use afc_core::FrequencyResponse;
use nalgebra::DMatrix;
use num_complex::Complex;

/// The paper's numbers, generated from `scenarios/miic.toml` by
/// `papers/src/sourcegen/miic.rs` (the scenario file is their single source).
mod data {
    use super::Coupling;
    include!("miic_data.rs");
}

/// Sample time, s (Section "Experimental setup": "the sampling frequency is set to 10 kHz";
/// `1 / sample_rate_hz` of `scenarios/miic.toml`).
///
/// ```
/// assert_eq!(diso_plant::presets::miic::TS, 1e-4);
/// ```
pub const TS: f64 = data::TS;

/// Gain `k` of eq. (24), µm/V·(rad/s)^2 (`[coupled.plant_xx] gain` of `scenarios/miic.toml`).
///
/// ```
/// assert_eq!(diso_plant::presets::miic::K_EQ24, -18_684.0);
/// ```
pub const K_EQ24: f64 = data::K_EQ24;

/// Zeros `z_i` of eq. (24), rad/s, as `(re, im)` (the paper prints `−47.22 ± 978.14`, read
/// as `± 978.14 j`).
///
/// ```
/// assert_eq!(diso_plant::presets::miic::ZEROS_EQ24[0], (7345.7, 0.0));
/// ```
pub const ZEROS_EQ24: [(f64, f64); data::ZEROS_EQ24.len()] = data::ZEROS_EQ24;

/// Poles `p_j` of eq. (24), rad/s, as `(re, im)`.
///
/// ```
/// assert_eq!(diso_plant::presets::miic::POLES_EQ24[7], (-1.1384, 0.0));
/// ```
pub const POLES_EQ24: [(f64, f64); data::POLES_EQ24.len()] = data::POLES_EQ24;

/// The non-minimum-phase zero of eq. (24), rad/s: `a = 7345.7` (the one zero of
/// [`ZEROS_EQ24`] in the right half plane).
///
/// ```
/// assert_eq!(diso_plant::presets::miic::NMP_ZERO, 7345.7);
/// ```
pub const NMP_ZERO: f64 = data::NMP_ZERO;

fn roots(r: &[(f64, f64)]) -> Vec<Complex<f64>> {
    r.iter().map(|&(re, im)| Complex::new(re, im)).collect()
}

/// `P_xx(s) = P_yy(s)` of eq. (24) (V → µm).
///
/// ```
/// use diso_plant::{presets::miic, ContinuousResponse};
/// let p = miic::pxx();
/// assert!((p.response_jw(0.0).re - 0.841).abs() < 1e-3); // µm/V
/// ```
pub fn pxx() -> Zpk {
    // printed roots are conjugate-symmetric and finite
    Zpk::new(roots(&ZEROS_EQ24), roots(&POLES_EQ24), K_EQ24)
        .unwrap_or_else(|_| unreachable!("eq. (24) is a valid ZPK"))
}

/// Numerator of `C(s)` of eq. (25), descending powers of `s` (V/µm).
///
/// ```
/// assert_eq!(diso_plant::presets::miic::C_NUM_EQ25, [400.0, 2.655e4, 7.05e8]);
/// ```
pub const C_NUM_EQ25: [f64; data::C_NUM_EQ25.len()] = data::C_NUM_EQ25;
/// Denominator of `C(s)` of eq. (25), descending powers of `s`.
///
/// ```
/// assert_eq!(diso_plant::presets::miic::C_DEN_EQ25, [1.0, 400.0, 4e6, 0.0]);
/// ```
pub const C_DEN_EQ25: [f64; data::C_DEN_EQ25.len()] = data::C_DEN_EQ25;

/// `C_x(s) = C_y(s) = (400 s² + 2.655e4 s + 7.05e8) / (s³ + 400 s² + 4e6 s)`, eq. (25)
/// (V/µm): a notch on the 211.3 Hz mode (zeros at ω = 1327.6 rad/s, ζ = 0.025), an
/// integrator and a 318 Hz (ζ = 0.1) roll-off.
///
/// ```
/// let c = diso_plant::presets::miic::feedback_controller();
/// assert_eq!(c.den().len(), 4);
/// ```
pub fn feedback_controller() -> Tf {
    Tf::new(C_NUM_EQ25.to_vec(), C_DEN_EQ25.to_vec())
        .unwrap_or_else(|_| unreachable!("eq. (25) is a valid TF"))
}

/// `C(z)`: eq. (25) discretized by exact ZOH at `ts` (the paper: "discretized via
/// zero-order holder (ZOH) method"), as a TF in `z^-1` (order 3, one pole at exactly
/// `z = 1` up to rounding). The companion realization of this third-order TF is well
/// conditioned (no near-cancellations), so [`c2d::zoh`] is used.
///
/// ```
/// use afc_core::FrequencyResponse;
/// let c = diso_plant::presets::miic::feedback_controller_zoh(1e-4)?;
/// assert_eq!(c.den().len(), 4);
/// assert!(c.freq_response(1e-6).norm() > 1e4); // integrator
/// # Ok::<(), diso_plant::PlantError>(())
/// ```
pub fn feedback_controller_zoh(ts: f64) -> Result<DiscreteTf, PlantError> {
    c2d::zoh(&feedback_controller().to_state_space(), ts)?.to_tf()
}

/// A cross-coupling term defined through its **true decoupler** (eqs. 10–11):
/// `D(s) = P_xy(s)/P_xx(s) = κ · (s/ω_z + 1)/(s/ω_p + 1) · (a + s)/(a − s)`, `a` =
/// [`NMP_ZERO`], `ω_z = 2π f_zero_hz`, `ω_p = 2π f_pole_hz`. Then
/// `P_xy = D·P_xx` has the NMP zero mirrored to `−a` and the model-based decoupler `D` has
/// an unstable pole at `s = +a` — the situation the paper's FIR decoupler addresses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// `κ = D(0)`, dimensionless (µm/µm of the two direct paths), signed.
    pub kappa: f64,
    /// Zero of the lead, Hz.
    pub f_zero_hz: f64,
    /// Pole of the lead, Hz.
    pub f_pole_hz: f64,
}

impl Coupling {
    /// `D(jω)` for eq. (24), ω in rad/s ([`Self::decoupler_jw_of`] with [`pxx`]).
    pub fn decoupler_jw(&self, omega_rad_s: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega_rad_s);
        let wz = core::f64::consts::TAU * self.f_zero_hz;
        let wp = core::f64::consts::TAU * self.f_pole_hz;
        (s / wz + 1.0) / (s / wp + 1.0) * (s + NMP_ZERO) / (-s + NMP_ZERO) * self.kappa
    }

    /// `D(jω)` of this coupling on the direct path `direct` (ω in rad/s): the lead times one
    /// all-pass `(s + z̄)/(z − s)` per right-half-plane zero `z` of `direct` (for eq. (24)
    /// the single factor `(a + s)/(a − s)`), times κ. Equals [`Self::decoupler_jw`] for
    /// [`pxx`].
    ///
    /// ```
    /// use diso_plant::presets::miic;
    /// let c = miic::PRIMARY.xy;
    /// assert_eq!(c.decoupler_jw_of(&miic::pxx(), 700.0), c.decoupler_jw(700.0));
    /// ```
    pub fn decoupler_jw_of(&self, direct: &Zpk, omega_rad_s: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega_rad_s);
        let wz = core::f64::consts::TAU * self.f_zero_hz;
        let wp = core::f64::consts::TAU * self.f_pole_hz;
        let mut d = (s / wz + 1.0) / (s / wp + 1.0);
        for &z in direct.zeros().iter().filter(|z| z.re > 0.0) {
            d = d * (s + z.conj()) / (z - s);
        }
        d * self.kappa
    }

    /// `P_xy = D·P_xx` (or `P_yx = D_y·P_yy`) as a ZPK: the zeros of eq. (24) with `+a`
    /// replaced by `−a`, plus `−ω_z`; the poles of eq. (24) plus `−ω_p`; gain
    /// `−κ k ω_p/ω_z`.
    ///
    /// ```
    /// use diso_plant::{presets::miic, ContinuousResponse};
    /// let c = miic::PRIMARY.xy;
    /// let pxy = c.coupling_zpk();
    /// let w = 1000.0;
    /// let want = c.decoupler_jw(w) * miic::pxx().response_jw(w);
    /// assert!((pxy.response_jw(w) - want).norm() < 1e-12 * want.norm());
    /// ```
    pub fn coupling_zpk(&self) -> Zpk {
        let wz = core::f64::consts::TAU * self.f_zero_hz;
        let wp = core::f64::consts::TAU * self.f_pole_hz;
        let mut zeros = roots(&ZEROS_EQ24);
        for z in zeros.iter_mut() {
            if z.re == NMP_ZERO && z.im == 0.0 {
                *z = Complex::new(-NMP_ZERO, 0.0);
            }
        }
        zeros.push(Complex::new(-wz, 0.0));
        let mut poles = roots(&POLES_EQ24);
        poles.push(Complex::new(-wp, 0.0));
        Zpk::new(zeros, poles, -self.kappa * K_EQ24 * wp / wz)
            .unwrap_or_else(|_| unreachable!("real roots keep the ZPK valid"))
    }

    /// `P_cross = D·P_direct` as a ZPK for any direct path (see [`Self::decoupler_jw_of`]):
    /// the zeros of `direct` with every right-half-plane zero `z` mirrored to `−z̄`, plus
    /// `−ω_z`; the poles of `direct` plus `−ω_p`; gain `(−1)^{n_rhp} κ k ω_p/ω_z`. For
    /// [`pxx`] this is [`Self::coupling_zpk`].
    ///
    /// Errors: non-finite κ or lead frequency ([`PlantError::NonFinite`]), a lead frequency
    /// ≤ 0 ([`PlantError::NonPositiveFrequency`]).
    ///
    /// ```
    /// use diso_plant::presets::miic;
    /// let c = miic::PRIMARY.yx;
    /// assert_eq!(c.coupling_zpk_of(&miic::pxx())?, c.coupling_zpk());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn coupling_zpk_of(&self, direct: &Zpk) -> Result<Zpk, PlantError> {
        if !self.kappa.is_finite() {
            return Err(PlantError::NonFinite {
                what: "kappa",
                value: self.kappa,
            });
        }
        for (what, v) in [
            ("f_zero_hz [Hz]", self.f_zero_hz),
            ("f_pole_hz [Hz]", self.f_pole_hz),
        ] {
            if !v.is_finite() {
                return Err(PlantError::NonFinite { what, value: v });
            }
            if v <= 0.0 {
                return Err(PlantError::NonPositiveFrequency { what, value: v });
            }
        }
        let wz = core::f64::consts::TAU * self.f_zero_hz;
        let wp = core::f64::consts::TAU * self.f_pole_hz;
        let mut sign = 1.0;
        let mut zeros = direct.zeros().to_vec();
        for z in zeros.iter_mut() {
            if z.re > 0.0 {
                *z = -z.conj();
                sign = -sign;
            }
        }
        zeros.push(Complex::new(-wz, 0.0));
        let mut poles = direct.poles().to_vec();
        poles.push(Complex::new(-wp, 0.0));
        Zpk::new(zeros, poles, sign * self.kappa * direct.gain() * wp / wz)
    }
}

/// The pair of coupling terms of one stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CouplingPreset {
    /// Name (for reports).
    pub name: &'static str,
    /// `D_x = P_xy/P_xx`: y input → x output.
    pub xy: Coupling,
    /// `D_y = P_yx/P_yy`: x input → y output.
    pub yx: Coupling,
}

/// The primary coupling preset (our definition; the paper gives no numbers for `P_xy`,
/// `P_yx`).
///
/// `D_x`: κ = 8.5e-3 (−41.4 dB at DC), lead zero 100 Hz, pole 400 Hz, so `|P_xy|` is
/// about −43 dB at DC and −29 dB at the 211 Hz resonance. The open-loop (C1) x-axis errors of
/// Table 1 scale linearly with κ: κ is the geometric-mean fit of the simulated C1 RMS at 25
/// and 50 Hz to the paper's 39.5 and 50.0 nm (a first run with κ = 5.0e-3 gave 27.0 and
/// 25.6 nm, so κ = 5.0e-3 · √((39.5/27.0)(50.0/25.6)) ≈ 8.5e-3). The lead frequencies were
/// chosen (not fitted) to make the coupling rise toward the resonance (Fig. 5 text: "at
/// frequency 211 Hz, both oscillation and cross-coupling-caused errors are large") while
/// keeping `D`'s impulse response well inside a 60-tap window. No constant-shape coupling
/// matches the paper's 1 Hz value (6.2 nm) together with 25–50 Hz; the reproduction
/// reports the mismatch.
///
/// `D_y`: κ = −5.1e-3 (other sign, 0.6× the magnitude), same shape, so that an x/y mix-up
/// shows in the tests.
///
/// ```
/// use diso_plant::presets::miic;
/// assert!((miic::PRIMARY.xy.decoupler_jw(0.0).re - 8.5e-3).abs() < 1e-15);
/// assert!(miic::PRIMARY.yx.kappa < 0.0);
/// ```
pub const PRIMARY: CouplingPreset = CouplingPreset {
    name: "primary",
    xy: data::PRIMARY_XY,
    yx: data::PRIMARY_YX,
};

/// A strongly coupled variant of [`PRIMARY`] (4× both κ), for robustness tests
/// (`[coupled.couplings.strong]` of `scenarios/miic.toml`).
///
/// ```
/// use diso_plant::presets::miic;
/// assert!((miic::STRONG.xy.kappa / miic::PRIMARY.xy.kappa - 4.0).abs() < 1e-12);
/// ```
pub const STRONG: CouplingPreset = CouplingPreset {
    name: "strong",
    xy: data::STRONG_XY,
    yx: data::STRONG_YX,
};

/// One first-order complex block of a [`PartialFractionZoh`]:
/// `z[k+1] = φ z[k] + γ u[k]`, contribution `Re(c·z)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PfBlock {
    /// `φ = e^{pT}`.
    pub phi: Complex<f64>,
    /// `γ = (e^{pT} − 1)/p` (`T` if `p = 0`).
    pub gamma: Complex<f64>,
    /// Output weight: the residue `r` for a real pole, `2r` for a complex pair (one block per
    /// pair, upper-half-plane pole).
    pub c: Complex<f64>,
}

/// Exact ZOH of a ZPK model with distinct poles, realized by partial fractions (see the
/// module docs). Strictly proper or biproper (`d` = direct term).
#[derive(Clone, Debug, PartialEq)]
pub struct PartialFractionZoh {
    blocks: Vec<PfBlock>,
    d: f64,
    ts: f64,
}

/// `(e^{pT} − 1)/p` without cancellation for small `|pT|` (`T` at `p = 0`).
fn zoh_gamma(p: Complex<f64>, ts: f64) -> Complex<f64> {
    let x = p * ts;
    if x.norm() < 1e-3 {
        // series 1 + x/2 + x²/6 + x³/24, truncation < 1e-13 relative
        ts * (Complex::new(1.0, 0.0) + x / 2.0 + x * x / 6.0 + x * x * x / 24.0)
    } else {
        // e^x − 1 = expm1(re)·cos(im) − 2 sin²(im/2) + j e^re sin(im)
        let em1 = Complex::new(
            x.re.exp_m1() * x.im.cos() - 2.0 * (x.im / 2.0).sin().powi(2),
            x.re.exp() * x.im.sin(),
        );
        em1 / p
    }
}

impl PartialFractionZoh {
    /// Realizes `g` at sample time `ts` (s). Residues `r_j = k Π_i (p_j − z_i) /
    /// Π_{l≠j} (p_j − p_l)` (for `#zeros = #poles` the direct term is `k` and the residues
    /// use the same product with one factor fewer — the standard identity).
    ///
    /// Errors: `ts` not finite/positive; repeated poles
    /// ([`PlantError::SingularMatrix`], `what` names the rule).
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::{presets::miic, ContinuousResponse};
    /// let g = miic::pxx();
    /// let gd = miic::PartialFractionZoh::new(&g, miic::TS)?;
    /// assert_eq!(gd.order(), 8);
    /// // ZOH is step invariant: the DC gains agree
    /// assert!((gd.freq_response(0.0).re - g.response_jw(0.0).re).abs() < 1e-12);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(g: &Zpk, ts: f64) -> Result<Self, PlantError> {
        sample_time(ts)?;
        let (zeros, poles, k) = (g.zeros(), g.poles(), g.gain());
        for (j, &pj) in poles.iter().enumerate() {
            if poles.iter().skip(j + 1).any(|&pl| pl == pj) {
                return Err(PlantError::SingularMatrix {
                    what: "partial fractions need distinct poles (a pole is repeated)",
                });
            }
        }
        let biproper = zeros.len() == poles.len();
        let mut blocks = Vec::new();
        for (j, &pj) in poles.iter().enumerate() {
            if pj.im < 0.0 {
                continue; // the upper-half-plane partner carries the pair
            }
            let num: Complex<f64> = zeros.iter().map(|&z| pj - z).product();
            let den: Complex<f64> = poles
                .iter()
                .enumerate()
                .filter(|&(l, _)| l != j)
                .map(|(_, &pl)| pj - pl)
                .product();
            let r = num / den * k;
            let c = if pj.im > 0.0 { r * 2.0 } else { r };
            blocks.push(PfBlock {
                phi: (pj * ts).exp(),
                gamma: zoh_gamma(pj, ts),
                c,
            });
        }
        Ok(Self {
            blocks,
            d: if biproper { k } else { 0.0 },
            ts,
        })
    }

    /// The blocks (one per real pole or complex pair).
    pub fn blocks(&self) -> &[PfBlock] {
        &self.blocks
    }

    /// Direct feedthrough (0 for a strictly proper model).
    pub fn d(&self) -> f64 {
        self.d
    }

    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Number of real states (1 per real pole, 2 per complex pair).
    pub fn order(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| if b.phi.im == 0.0 { 1 } else { 2 })
            .sum()
    }

    /// A zero state (one complex value per block).
    pub fn zero_state(&self) -> Vec<Complex<f64>> {
        vec![Complex::new(0.0, 0.0); self.blocks.len()]
    }

    /// `y(k)` from the state (without the direct term `d·u`, which is 0 for the strictly
    /// proper models of this preset).
    pub fn output(&self, state: &[Complex<f64>]) -> f64 {
        self.blocks
            .iter()
            .zip(state)
            .map(|(b, z)| (b.c * z).re)
            .sum()
    }

    /// Advances `state` by one tick with the held input `u`.
    pub fn step(&self, state: &mut [Complex<f64>], u: f64) {
        for (b, z) in self.blocks.iter().zip(state.iter_mut()) {
            *z = b.phi * *z + b.gamma * u;
        }
    }

    /// The same model as a real [`DiscreteSs`]: per block `[Re z, Im z]` (one state for a
    /// real pole), `A = [[φr, −φi], [φi, φr]]`, `B = [γr, γi]`, `C = [cr, −ci]`.
    pub fn to_discrete_ss(&self) -> Result<DiscreteSs, PlantError> {
        let n = self.order();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        let mut i = 0;
        for blk in &self.blocks {
            if blk.phi.im == 0.0 {
                a[(i, i)] = blk.phi.re;
                b[(i, 0)] = blk.gamma.re;
                c[(0, i)] = blk.c.re;
                i += 1;
            } else {
                a[(i, i)] = blk.phi.re;
                a[(i, i + 1)] = -blk.phi.im;
                a[(i + 1, i)] = blk.phi.im;
                a[(i + 1, i + 1)] = blk.phi.re;
                b[(i, 0)] = blk.gamma.re;
                b[(i + 1, 0)] = blk.gamma.im;
                c[(0, i)] = blk.c.re;
                c[(0, i + 1)] = -blk.c.im;
                i += 2;
            }
        }
        DiscreteSs::new(a, b, c, DMatrix::from_element(1, 1, self.d), self.ts)
    }
}

impl FrequencyResponse<f64> for PartialFractionZoh {
    /// `H(q) = d + Σ ½[cγ/(q − φ) + c̄γ̄/(q − φ̄)]`, `q = e^{jωT}`.
    fn freq_response(&self, omega_t: f64) -> Complex<f64> {
        let q = Complex::from_polar(1.0, omega_t);
        self.blocks
            .iter()
            .map(|b| {
                (b.c * b.gamma / (q - b.phi) + (b.c * b.gamma).conj() / (q - b.phi.conj())) * 0.5
            })
            .sum::<Complex<f64>>()
            + self.d
    }
}

/// The 2×2 stage of eqs. (1)–(3), each entry an exact ZOH [`PartialFractionZoh`]:
/// `out_x = P_xx u_x + P_xy u_y`, `out_y = P_yy u_y + P_yx u_x` (µm, inputs in V).
#[derive(Clone, Debug, PartialEq)]
pub struct CoupledStage {
    /// `P_xx` (x input → x output).
    pub xx: PartialFractionZoh,
    /// `P_xy` (y input → x output).
    pub xy: PartialFractionZoh,
    /// `P_yx` (x input → y output).
    pub yx: PartialFractionZoh,
    /// `P_yy` (y input → y output), equal to `P_xx` (eq. 24).
    pub yy: PartialFractionZoh,
    /// The coupling preset it was built from.
    pub preset: CouplingPreset,
    /// The continuous `P_xx` it was built from.
    pub pxx: Zpk,
    /// The continuous `P_yy` it was built from.
    pub pyy: Zpk,
}

impl CoupledStage {
    /// The stage with `preset`'s couplings at sample time `ts`.
    ///
    /// ```
    /// use diso_plant::presets::miic;
    /// let s = miic::CoupledStage::new(miic::PRIMARY, miic::TS)?;
    /// assert_eq!((s.xx.order(), s.xy.order()), (8, 9));
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(preset: CouplingPreset, ts: f64) -> Result<Self, PlantError> {
        let p = pxx();
        Self::from_models(&p, &p, preset, ts)
    }

    /// The stage with direct paths `pxx`, `pyy` (V → µm, distinct poles) and `preset`'s
    /// couplings `P_xy = D_x P_xx`, `P_yx = D_y P_yy` ([`Coupling::coupling_zpk_of`]) at
    /// sample time `ts`. [`Self::new`] is this with eq. (24) on both axes.
    ///
    /// ```
    /// use diso_plant::presets::miic;
    /// let p = miic::pxx();
    /// let a = miic::CoupledStage::from_models(&p, &p, miic::PRIMARY, miic::TS)?;
    /// assert_eq!(a, miic::CoupledStage::new(miic::PRIMARY, miic::TS)?);
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn from_models(
        pxx: &Zpk,
        pyy: &Zpk,
        preset: CouplingPreset,
        ts: f64,
    ) -> Result<Self, PlantError> {
        Ok(Self {
            xx: PartialFractionZoh::new(pxx, ts)?,
            xy: PartialFractionZoh::new(&preset.xy.coupling_zpk_of(pxx)?, ts)?,
            yx: PartialFractionZoh::new(&preset.yx.coupling_zpk_of(pyy)?, ts)?,
            yy: PartialFractionZoh::new(pyy, ts)?,
            preset,
            pxx: pxx.clone(),
            pyy: pyy.clone(),
        })
    }

    /// The true decoupler `D_x(jω) = P_xy/P_xx` (ω in rad/s).
    pub fn decoupler_x_jw(&self, omega_rad_s: f64) -> Complex<f64> {
        self.preset.xy.decoupler_jw_of(&self.pxx, omega_rad_s)
    }

    /// The true decoupler `D_y(jω) = P_yx/P_yy` (ω in rad/s).
    pub fn decoupler_y_jw(&self, omega_rad_s: f64) -> Complex<f64> {
        self.preset.yx.decoupler_jw_of(&self.pyy, omega_rad_s)
    }

    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.xx.ts()
    }
}

/// A [`CoupledStage`] with its state, stepped once per tick.
#[derive(Clone, Debug)]
pub struct CoupledStageSim {
    stage: CoupledStage,
    s: [Vec<Complex<f64>>; 4],
}

impl CoupledStageSim {
    /// `stage` at rest.
    pub fn new(stage: CoupledStage) -> Self {
        let s = [
            stage.xx.zero_state(),
            stage.xy.zero_state(),
            stage.yx.zero_state(),
            stage.yy.zero_state(),
        ];
        Self { stage, s }
    }

    /// The stage model.
    pub fn stage(&self) -> &CoupledStage {
        &self.stage
    }

    /// `[out_x(k), out_y(k)]`, µm (no feedthrough).
    pub fn output(&self) -> [f64; 2] {
        let st = &self.stage;
        let [sxx, sxy, syx, syy] = &self.s;
        [
            st.xx.output(sxx) + st.xy.output(sxy),
            st.yy.output(syy) + st.yx.output(syx),
        ]
    }

    /// Advances to `k + 1` with the held inputs `[u_x, u_y]` (V).
    pub fn update(&mut self, u: [f64; 2]) {
        let st = &self.stage;
        let [sxx, sxy, syx, syy] = &mut self.s;
        st.xx.step(sxx, u[0]);
        st.xy.step(sxy, u[1]);
        st.yx.step(syx, u[0]);
        st.yy.step(syy, u[1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::bode_continuous;
    use crate::continuous::ContinuousResponse;

    /// DC gain 0.841 µm/V and the resonance peak |P| = +5.4 dB at 211.3 Hz, as worked out
    /// independently in the issue from eq. (24).
    #[test]
    fn eq24_dc_gain_and_211hz_resonance() {
        let p = pxx();
        assert!((p.response_jw(0.0).re - 0.841).abs() < 5e-4);
        let f: Vec<f64> = (1000..3000).map(|i| i as f64 * 0.1).collect();
        let b = bode_continuous(&p, &f);
        let (imax, _) = b
            .mag_db
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |a, (i, &m)| if m > a.1 { (i, m) } else { a });
        // 0.1 Hz grid: the peak is located to ±0.5 Hz of 211.3 Hz
        assert!((f[imax] - 211.3).abs() < 0.5, "peak at {}", f[imax]);
        assert!((b.mag_db[imax] - 5.4).abs() < 0.1, "{}", b.mag_db[imax]);
    }

    /// The partial-fraction ZOH equals the ZOH of the same model computed by the augmented
    /// matrix exponential of its (well-conditioned, block-diagonal) modal realization, and
    /// approaches the continuous response at low frequency (ZOH error ∝ ωT/2).
    #[test]
    fn partial_fraction_zoh_matches_expm_of_modal_form_and_continuous_model() {
        let p = pxx();
        let pd = PartialFractionZoh::new(&p, TS).unwrap();
        let ss = pd.to_discrete_ss().unwrap();
        for f in [0.5, 10.0, 100.0, 211.0, 1000.0, 4000.0] {
            let w = core::f64::consts::TAU * f * TS;
            let h = pd.freq_response(w);
            assert!((ss.freq_response(w) - h).norm() < 1e-12 * h.norm().max(1e-3));
        }
        // at 1 Hz the ZOH (half-sample delay) changes the response by ~ωT/2 = 3e-4 rad
        let h1 = pd.freq_response(core::f64::consts::TAU * TS);
        let c1 = p.response_hz(1.0);
        assert!((h1 - c1).norm() < 1e-3 * c1.norm());
        // step invariance: the step response at kT of the ZOH model is the continuous one;
        // check DC and the exactness of the blocks against expm of the 2x2 real block
        let blk = pd.blocks()[0];
        let pole = p.poles()[0];
        let a = nalgebra::DMatrix::from_row_slice(2, 2, &[pole.re, -pole.im, pole.im, pole.re]);
        let e = (a * TS).exp();
        assert!((e[(0, 0)] - blk.phi.re).abs() < 1e-14);
        assert!((e[(1, 0)] - blk.phi.im).abs() < 1e-14);
    }

    /// The ZOH model has the NMP zero outside the unit circle (issue 6): its discrete
    /// `P_xx` has a zero with |z| > 1 and all poles inside.
    #[test]
    fn zoh_pxx_is_stable_and_non_minimum_phase() {
        let pd = PartialFractionZoh::new(&pxx(), TS)
            .unwrap()
            .to_discrete_ss()
            .unwrap();
        assert!(pd.max_pole_magnitude() < 1.0);
        let tf = pd.to_tf().unwrap();
        let zmax = tf.zeros().iter().map(|z| z.norm()).fold(0.0, f64::max);
        // e^{aT} = e^{0.7346} ≈ 2.08: roots of a degree-7 polynomial, well separated
        assert!((zmax - (NMP_ZERO * TS).exp()).abs() < 0.05, "{zmax}");
    }

    /// `P_yx` differs from `P_xy` (sign and gain), and the stage's coupled outputs use the
    /// right entries: a step on u_y moves x by D_x(0)·P(0), a step on u_x moves y by D_y(0)·P(0).
    #[test]
    fn coupled_stage_routes_each_input_through_its_coupling() {
        let st = CoupledStage::new(PRIMARY, TS).unwrap();
        let dc = pxx().response_jw(0.0).re;
        let mut sim = CoupledStageSim::new(st.clone());
        for _ in 0..100_000 {
            sim.update([0.0, 1.0]);
        }
        let [x, y] = sim.output();
        // 10 s: slowest pole −1.1384 rad/s with a small residue has decayed to e^-11
        assert!((x - PRIMARY.xy.kappa * dc).abs() < 1e-6, "{x}");
        assert!((y - dc).abs() < 1e-6);
        let mut sim = CoupledStageSim::new(st);
        for _ in 0..100_000 {
            sim.update([1.0, 0.0]);
        }
        let [x, y] = sim.output();
        assert!((y - PRIMARY.yx.kappa * dc).abs() < 1e-6, "{y}");
        assert!((x - dc).abs() < 1e-6);
    }

    /// C(z) of eq. (25): ZOH response close to the continuous one at low frequency; the
    /// notch zero at 211.3 Hz.
    #[test]
    fn eq25_controller_zoh_matches_continuous_below_100hz() {
        let c = feedback_controller();
        let cd = feedback_controller_zoh(TS).unwrap();
        for f in [1.0, 10.0, 50.0, 100.0] {
            let hd = cd.freq_response(core::f64::consts::TAU * f * TS);
            let hc = c.response_hz(f);
            // ZOH of C: phase error ≈ ωT/2 ≤ 0.031 rad at 100 Hz
            assert!((hd - hc).norm() < 0.04 * hc.norm(), "{f}: {hd} vs {hc}");
        }
        let notch = c.response_hz(211.3).norm() / c.response_hz(150.0).norm();
        assert!(notch < 0.2);
    }
}
