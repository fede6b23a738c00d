//! AFC phase design (design time, but `no_std` and allocation-free): the phase `θ` of each
//! channel from frequency responses of the loop (AFC-DISO paper, eqs. (15), (20), (21)).
//!
//! # Which `θ` makes a channel converge (derived from this crate's AFC)
//! A channel with learn-then-output ordering is exactly eq. (14); its impulse response is
//! `h(n) = λ cos(ωTn − θ)` (module [`crate::afc`]), so near its pole `z = e^{jω₀T}`
//!
//! ```text
//! F(z) ≈ (λ/2) e^{−jθ} / (1 − e^{jω₀T} z^{-1}).
//! ```
//!
//! Let `G(z)` be the transfer from the bank's output to `−e` with the rest of the loop closed
//! (`e = e₀ − G u_a`, `u_a = F e`, so `e = e₀ / (1 + G F)`). The phasor `U` of the channel's
//! output then evolves as `U ← U + (λ/2) e^{−jθ} G(e^{jω₀T}) (E₀ − …)`: for small `λ` it
//! converges iff `Re(e^{−jθ} G(e^{jω₀T})) > 0`, i.e.
//!
//! ```text
//! cos(θ − ∠G(e^{jω₀T})) > 0,        best damped (circle of G·F farthest from −1) at
//! θ = ∠G(e^{jω₀T}).
//! ```
//!
//! [`theta_for_path`] returns that `θ`, [`phase_mismatch`] and [`converges`] the criterion.
//! The sign is checked in a tiny closed loop in the tests
//! (`theta_for_path_converges_and_its_negative_diverges_in_a_delay_loop`).
//!
//! # The paper's formulas, as printed
//! - eq. (15) (previous scheme): `θ_ai = −∠[L_tp/(1 + L_tp)](e^{−jω_aiT})` — [`theta_eq15`];
//! - eqs. (20)/(21) (proposed): `θ_ali = −∠[P_dlp/(1 + L_lp)](e^{−jω_aliT})` (and `up`) —
//!   [`theta_eq20`].
//!
//! **The `e^{−jωT}` reading.** All responses here have real coefficients, so
//! `H(e^{−jωT}) = conj H(e^{jωT})` and `−∠H(e^{−jωT}) = +∠H(e^{jωT})`: eq. (15) as printed is
//! `θ = ∠T(e^{jωT})` with `T = L_tp/(1 + L_tp)` — the phase of the complementary sensitivity
//! with the sign "reversed in the usual way" by evaluating at the conjugate point. This
//! reproduces the signs of Table 5 (all negative: phase lag). It is also exactly the optimal
//! `θ` above for the previous scheme, whose path is `G = T` (output added to the error at the
//! controller input). The functions evaluate `H` at `−ωT` through
//! [`FrequencyResponse::freq_response`], which for real-coefficient blocks and for closures
//! over `P(s)` at `s = jω` (with `ω = ωT/T` taken signed) is the conjugate.
//!
//! For the proposed scheme the printed eqs. (20)/(21) are **not** the phase of the path of
//! either injection point: before the notch, `G = P_x N_x/(1 + L_tp)`; at the controller input,
//! `G = L_x/(1 + L_tp)` (module [`crate::diso`]). Eq. (20) uses neither the notch nor the
//! total loop; it equals the path of an injection at the plant input *of an isolated
//! single-actuator loop*. Use [`theta_for_path`] with [`crate::diso::DisoController::afc_path`]
//! for the `θ` your injection point calls for.
//!
//! **What Table 6 is (found by recomputation, tests in `crate::diso`).** With the continuous
//! plants (no ZOH delay), eq. (20)/(21) as printed is ≈ 91° rms away from Table 6; with the
//! notch in the numerator, `θ = ∠[P_x N_x/(1 + L_x)](e^{jωT})` (i.e. [`theta_eq20`] called
//! with `Series(P_x, N_x)`), it is ≈ 11° rms, and the exact before-notch path
//! `∠[P_x N_x/(1 + L_tp)]` ≈ 13° rms. So Table 6 was designed for injection **before the
//! notch** (our default), ignoring the other actuator's loop; at the controller input its
//! phases are > 90° off at 30 and 50 Hz (and 210 Hz with the ZOH delay), i.e. those channels
//! diverge.
//!
//! # Plant discretization for `θ`
//! The papers README: Table 5 is matched to about 3° rms with the plant evaluated **without**
//! the ZOH half-sample delay (the continuous `P(jω)` of eqs. (1)–(2)) and to about 14° rms with
//! ZOH. The functions take any [`FrequencyResponse`]; this crate's tests evaluate both and
//! report the numbers (README "AFC phase design"). For a `θ` that matches the plant the
//! controller actually drives (ZOH + sampling), use the ZOH-discretized plant.

use super::{AfcBank, AfcChannel, AfcError};
use crate::frequency::FrequencyResponse;
use num_complex::Complex;
use num_traits::{Float, FloatConst};

/// `A/(1 + L)`: a forward path `A` closed by the loop gain `L` (negative feedback).
///
/// ```
/// use afc_core::{afc::design::Feedback, frequency::FnResponse, Complex, FrequencyResponse};
/// let l = FnResponse(|_w: f64| Complex::new(1.0, 0.0));
/// assert_eq!(Feedback { forward: l, loop_gain: l }.freq_response(0.3), Complex::new(0.5, 0.0));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Feedback<A, L> {
    /// the forward path `A` (from the injection point to `−e`, open loop)
    pub forward: A,
    /// the loop gain `L` of the closed loop
    pub loop_gain: L,
}

impl<F: Float, A: FrequencyResponse<F>, L: FrequencyResponse<F>> FrequencyResponse<F>
    for Feedback<A, L>
{
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let one = Complex::new(F::one(), F::zero());
        self.forward.freq_response(omega_t) / (one + self.loop_gain.freq_response(omega_t))
    }
}

/// Eq. (15) as printed: `θ = −∠[L_tp/(1 + L_tp)](e^{−jωT})` (rad), `omega_t = ωT` rad/sample,
/// `l_tp` the total open loop `L_tp = L_lp + L_up`. Equals `∠T(e^{jωT})` (module docs).
///
/// ```
/// use afc_core::{afc::design::theta_eq15, frequency::FnResponse, Complex};
/// // L = 2 z^-1: T(e^{jw}) = 2e^{-jw}/(1 + 2e^{-jw}); θ = ∠T(e^{jw})
/// let l = FnResponse(|w: f64| Complex::from_polar(2.0, -w));
/// let w = 0.4;
/// let t = Complex::from_polar(2.0, -w) / (1.0 + Complex::from_polar(2.0, -w));
/// assert!((theta_eq15(&l, w) - t.arg()).abs() < 1e-12);
/// ```
pub fn theta_eq15<F: Float, L: FrequencyResponse<F>>(l_tp: &L, omega_t: F) -> F {
    let t = Feedback {
        forward: l_tp,
        loop_gain: l_tp,
    };
    -t.freq_response(-omega_t).arg()
}

/// Eqs. (20)/(21) as printed: `θ = −∠[P_d/(1 + L)](e^{−jωT})` (rad) with `plant` the
/// actuator's discretized plant `P_dlp` (or `P_dup`) and `l_own` its own open loop `L_lp`
/// (or `L_up`), `omega_t = ωT` rad/sample. See the module docs for why this is not the path
/// of either injection point.
///
/// ```
/// use afc_core::{afc::design::theta_eq20, frequency::FnResponse, Complex};
/// let p = FnResponse(|w: f64| Complex::from_polar(1.0, -w));
/// let l = FnResponse(|w: f64| Complex::from_polar(3.0, -w));
/// let w = 0.2;
/// let g = Complex::from_polar(1.0, -w) / (1.0 + Complex::from_polar(3.0, -w));
/// assert!((theta_eq20(&p, &l, w) - g.arg()).abs() < 1e-12);
/// ```
pub fn theta_eq20<F: Float, P: FrequencyResponse<F>, L: FrequencyResponse<F>>(
    plant: &P,
    l_own: &L,
    omega_t: F,
) -> F {
    let g = Feedback {
        forward: plant,
        loop_gain: l_own,
    };
    -g.freq_response(-omega_t).arg()
}

/// The optimal phase `θ = ∠G(e^{jωT})` (rad, in `(−π, π]`) of a channel at `omega_t`
/// rad/sample whose output reaches `−e` through `path` = `G` (module docs for the derivation).
///
/// ```
/// use afc_core::{afc::design::theta_for_path, frequency::FnResponse, Complex};
/// let g = FnResponse(|w: f64| Complex::from_polar(0.8, -3.0 * w)); // 0.8 z^-3
/// assert!((theta_for_path(&g, 0.5) + 1.5).abs() < 1e-12);
/// ```
pub fn theta_for_path<F: Float, G: FrequencyResponse<F>>(path: &G, omega_t: F) -> F {
    path.freq_response(omega_t).arg()
}

/// `θ − ∠G(e^{jωT})` wrapped to `[−π, π)` (rad): how far a channel's phase is from optimal.
/// A channel converges (small `λ`) iff `|mismatch| < π/2`.
///
/// ```
/// use afc_core::{afc::design::phase_mismatch, frequency::FnResponse, Complex};
/// let g = FnResponse(|_w: f64| Complex::from_polar(1.0, 3.0));
/// assert!((phase_mismatch(&g, 0.1, -3.0) - (-6.0 + 2.0 * core::f64::consts::PI)).abs() < 1e-12);
/// ```
pub fn phase_mismatch<F: Float + FloatConst, G: FrequencyResponse<F>>(
    path: &G,
    omega_t: F,
    theta: F,
) -> F {
    wrap_pi(theta - theta_for_path(path, omega_t))
}

/// Whether a channel with phase `theta` (rad) at `omega_t` converges through `path` for small
/// `λ`: `cos(θ − ∠G(e^{jωT})) > 0` (module docs).
///
/// ```
/// use afc_core::{afc::design::converges, frequency::FnResponse, Complex};
/// let g = FnResponse(|w: f64| Complex::from_polar(1.0, -w));
/// assert!(converges(&g, 0.5, -0.5) && !converges(&g, 0.5, 2.5));
/// ```
pub fn converges<F: Float, G: FrequencyResponse<F>>(path: &G, omega_t: F, theta: F) -> bool {
    (theta - theta_for_path(path, omega_t)).cos() > F::zero()
}

/// `x` wrapped to `[−π, π)`.
///
/// ```
/// use afc_core::afc::design::wrap_pi;
/// assert!((wrap_pi(3.0 * core::f64::consts::PI) + core::f64::consts::PI).abs() < 1e-12);
/// ```
pub fn wrap_pi<F: Float + FloatConst>(x: F) -> F {
    let two_pi = F::TAU();
    let y = (x + F::PI()) % two_pi;
    let y = if y < F::zero() { y + two_pi } else { y };
    y - F::PI()
}

/// The bank with every channel's phase replaced by `thetas` (rad; same frequencies, step
/// sizes, leakage and amplitude limits): apply a designed `θ`.
///
/// Errors: as [`AfcChannel::with_oscillator`] (e.g. a non-finite `θ`).
///
/// ```
/// use afc_core::afc::{design::rephase, AfcBank, AfcChannel};
/// let bank = AfcBank::new([AfcChannel::<f64>::from_period(1, 200, 2.5e-3, 0.0).unwrap()]);
/// let b2 = rephase(&bank, &[-0.2]).unwrap();
/// assert_eq!(b2.channels()[0].theta(), -0.2);
/// assert!(rephase(&bank, &[f64::NAN]).is_err());
/// ```
pub fn rephase<F: Float, const N: usize>(
    bank: &AfcBank<F, N>,
    thetas: &[F; N],
) -> Result<AfcBank<F, N>, AfcError> {
    let mut channels = *bank.channels();
    for (ch, &theta) in channels.iter_mut().zip(thetas.iter()) {
        let mut c = AfcChannel::with_oscillator(*ch.oscillator(), ch.lambda(), theta)?
            .with_leakage(ch.leakage())?;
        if let Some(max) = ch.max_amplitude() {
            c = c.with_max_amplitude(max)?;
        }
        *ch = c;
    }
    Ok(AfcBank::new(channels))
}
