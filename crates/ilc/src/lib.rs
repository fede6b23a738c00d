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

pub mod axis;
pub mod decoupler;
#[cfg(feature = "std")]
pub mod design;

pub use axis::{AxisLoop, AxisTick};
pub use decoupler::{DecouplerError, DecouplerState, FirDecoupler, DFDC_TAPS};
