//! Integration tests of the `nanoservo` command line and of the reproductions it runs (every
//! test that starts the binary is here: cargo builds it only for this package), one test
//! binary.

mod common;

mod afc_diso;
mod afc_diso_closed_loop;
mod c_module;
mod cli;
mod cli_help;
mod dcf;
mod golden_reproduce;
mod html_report;
mod hysteresis;
mod miic;
mod reliability_cli;
mod scenario_file;
mod stability_forms;
mod sweep;
