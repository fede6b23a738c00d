#![no_std]
#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod afc;
pub mod biquad;
pub mod diso;
pub mod error;
pub mod fir;
pub mod frequency;
pub mod hysteresis_compensator;
pub mod iir;
pub mod playback;
pub mod ptos;
pub mod saturation;
#[cfg(feature = "serde")]
pub mod serde_array;
pub mod sos;

mod roots;
mod sample;
#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod testing;

pub use afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState, AfcError};
pub use biquad::{Biquad, Df2tState};
pub use diso::{
    ActuatorChain, AfcArrangement, BankId, DisoBanks, DisoController, DisoError, DisoOutput,
    DisoState, Injection,
};
pub use error::FilterError;
pub use fir::{Fir, FirState};
pub use frequency::FrequencyResponse;
pub use hysteresis_compensator::{
    ChCoefficients, ChParamError, CompensatorStatus, HysteresisCompensator,
};
pub use iir::{Iir, IirState};
pub use num_complex::Complex;
pub use saturation::Saturation;
pub use sos::{SosCascade, SosState};
