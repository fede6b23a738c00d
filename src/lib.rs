//! # nanoservo
//!
//! Real-time precision motion control for piezo nanopositioners and dual-stage actuators.
//! This facade re-exports the workspace crates:
//!
//! - [`runtime`] (`afc-core`): the `no_std` run-time blocks: biquads, SOS cascades, IIR/FIR
//!   filters, AFC banks, the N-actuator controller, saturation, the
//!   [`runtime::FrequencyResponse`] trait (named `runtime`, not `core`, so that `use nanoservo::*`
//!   never shadows Rust's `core`);
//! - [`plant`] (`diso-plant`, feature `std`): plant models, discretization, analysis;
//! - [`hysteresis`], [`dcf`], [`ilc`]: one crate per paper.
//!
//! ## Quick start in firmware
//!
//! `Cargo.toml`: `nanoservo = { path = "…/nanoservo", default-features = false }` (only the
//! `no_std` run-time crates; `std` adds the design-time ones). Coefficients come from
//! `nanoservo export FILE.toml --format rust` (rows `{b0, b1, b2, a1, a2}`, denominator added);
//! they are validated once, at start-up, and the tick in the ISR cannot fail or allocate:
//!
//! ```
//! use nanoservo::runtime::{Biquad, FilterError, SosCascade, SosState};
//! // One row of `LOWER_NOTCH_SOS` from `export scenarios/afc_diso.toml --format rust`.
//! const NOTCH_SOS: [[f32; 5]; 1] = [[0.8777429, -1.6364201, 0.8654758, -1.6478624, 0.75466096]];
//! fn notch() -> Result<SosCascade<f32, 1>, FilterError> {
//!     let [b0, b1, b2, a1, a2] = NOTCH_SOS[0];
//!     SosCascade::new(1.0, [Biquad::new([b0, b1, b2], [1.0, a1, a2])?])
//! }
//! let (filter, mut state) = (notch().unwrap(), SosState::default()); // at start-up
//! let y = filter.process(&mut state, 0.25); // in the ISR, once per sample
//! assert!((y - 0.8777429 * 0.25).abs() < 1e-7);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub use afc_core as runtime;
pub use dcf;
#[cfg(feature = "std")]
pub use diso_plant as plant;
pub use hysteresis;
pub use ilc;
