#![no_std]
#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod biquad;
pub mod error;
pub mod frequency;

pub use biquad::Biquad;
pub use error::FilterError;
pub use frequency::FrequencyResponse;
pub use num_complex::Complex;
