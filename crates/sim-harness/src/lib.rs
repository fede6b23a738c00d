#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod cli;
pub mod commands;
pub mod export;
pub mod html;
pub mod metrics;
pub mod paper_files;
pub mod progress;
pub mod report;
pub mod run;
pub mod run_report;
/// The scenario-file schema and its `--set` overrides: the `scenario-file` crate, below this
/// one (re-exported under the module name the rest of this crate and its users know).
pub use scenario_file;
pub mod scenarios;
pub mod sections;
pub mod sim;
pub mod sourcegen;
pub mod stages;
pub mod staging;
pub mod svg;
pub mod sweep;
pub mod sweep_report;
