//! Integration tests of `sim-harness`, one test binary (one link instead of one per file).

mod common;
mod reliability_support;

mod afc_diso;
mod afc_diso_closed_loop;
mod anti_windup;
mod c_module;
mod cli;
mod cli_help;
mod dcf;
mod export_json_validation;
mod export_roundtrip;
mod firmware_reference;
mod golden_reproduce;
mod html_report;
mod hysteresis;
mod layering;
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
