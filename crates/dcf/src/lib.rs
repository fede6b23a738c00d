#![no_std]
#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
#[allow(clippy::indexing_slicing)]
pub mod design;
pub mod runtime;

pub use afc_core::ptos::{Ptos, PtosError};
pub use runtime::{DsaController, DsaOutput, DsaState, Mode, RawCoefficients, RuntimeError};
