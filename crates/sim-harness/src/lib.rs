#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod cli;
pub mod commands;
pub mod metrics;
pub mod report;
pub mod scenarios;
pub mod sim;
pub mod svg;
