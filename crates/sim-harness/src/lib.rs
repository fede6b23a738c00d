#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

/// `nanoservo export`: the `scenario-file` crate's export of designed coefficients (C, Rust,
/// JSON, the C module), re-exported under the module name this crate's users know.
pub use scenario_file::export;
pub mod metrics;
pub mod progress;
pub mod run;
/// The scenario-file schema and its `--set` overrides: the `scenario-file` crate, below this
/// one (re-exported under the module name the rest of this crate and its users know).
pub use scenario_file;
pub mod sections;
pub mod sim;
pub mod stages;
pub mod sweep;
