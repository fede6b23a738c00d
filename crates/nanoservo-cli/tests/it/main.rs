//! Integration tests of the crates above the simulator, `papers` and `nanoservo-cli`: the
//! command line (every test that starts the binary is here: cargo builds it only for its own
//! package), the reproductions, their f32/f64, saturation and 24-hour soak runs, the generated
//! constants. One test binary, so the long runs (the AFC-DISO soak alone is about a minute of
//! one core) overlap with the rest instead of leaving a core idle.

mod common;
mod reliability_support;

mod afc_diso;
mod afc_diso_closed_loop;
mod c_module;
mod cli;
mod cli_help;
mod dcf;
mod firmware_reference;
mod golden_reproduce;
mod html_report;
mod hysteresis;
mod miic;
mod reliability_cli;
mod reliability_f32_f64;
mod reliability_saturation;
mod scenario_file;
mod scenario_file_afc_diso;
mod soak_afc_diso;
mod soak_hysteresis;
mod sourcegen_afc_diso;
mod sourcegen_dcf;
mod sourcegen_hysteresis;
mod sourcegen_miic;
mod stability_forms;
mod sweep;
