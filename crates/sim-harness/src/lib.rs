#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod export;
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
