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
pub mod error;
pub mod fir;
pub mod frequency;
pub mod hysteresis_compensator;
pub mod iir;
pub mod kernel;
pub mod miso;
pub mod playback;
pub mod process;
pub mod ptos;
pub mod saturation;
#[cfg(feature = "serde")]
pub mod serde_array;
pub mod sos;

mod sample;
#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod testing;

pub use afc::{AfcBank, AfcBankState, AfcChannel, AfcChannelState, AfcError, AfcLearning};
pub use biquad::{Biquad, Df2tState};
/// The tick trait every run-time block implements ([`process`]), re-exported so
/// that a user composes blocks without a dependency of its own.
pub use dsp_process;
pub use error::FilterError;
pub use fir::{Fir, FirState};
pub use frequency::FrequencyResponse;
pub use hysteresis_compensator::{
    ChCoefficients, ChParamError, CompensatorStatus, HysteresisCompensator,
    HysteresisCompensatorState,
};
pub use iir::{Iir, IirState};
pub use kernel::Sample;
pub use miso::{
    ActuatorChain, ChainState, Injection, MisoController, MisoError, MisoOutput, MisoState,
};
pub use num_complex::Complex;
pub use saturation::Saturation;
pub use sos::{SosCascade, SosState};
