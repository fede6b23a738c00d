//! # nanoservo
//!
//! Real-time precision motion control for piezo nanopositioners and dual-stage actuators.
//! This facade re-exports the workspace crates:
//!
//! - [`core`] (`afc-core`): the `no_std` run-time blocks: biquads, SOS cascades, IIR/FIR
//!   filters, saturation, the [`core::FrequencyResponse`] trait;
//! - [`plant`] (`diso-plant`, feature `std`): plant models, discretization, analysis;
//! - [`hysteresis`], [`dcf`], [`ilc`]: one crate per paper.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub use afc_core as core;
pub use dcf;
#[cfg(feature = "std")]
pub use diso_plant as plant;
pub use hysteresis;
pub use ilc;
