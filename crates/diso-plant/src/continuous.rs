//! The continuous-time frequency-response trait (s domain), implemented by every continuous
//! model: [`ModalSum`](crate::ModalSum), [`Tf`](crate::Tf), [`Zpk`](crate::Zpk),
//! [`StateSpace`](crate::StateSpace) (SISO).
//!
//! Discrete models implement [`afc_core::FrequencyResponse`] instead.

use num_complex::Complex;

/// Frequency response `G(jω)` of a continuous-time SISO model.
pub trait ContinuousResponse {
    /// `G(jω)` at `omega_rad_s` = ω in rad/s. Units of `G`: output unit / input unit.
    fn response_jw(&self, omega_rad_s: f64) -> Complex<f64>;

    /// `G(j·2πf)` at `f_hz` in Hz.
    fn response_hz(&self, f_hz: f64) -> Complex<f64> {
        self.response_jw(core::f64::consts::TAU * f_hz)
    }
}
