//! Integration tests of `papers` (the reproductions, their f32/f64 and soak runs, the
//! generated constants), one test binary.

mod reliability_support;

mod firmware_reference;
mod reliability_f32_f64;
mod reliability_saturation;
mod scenario_file_afc_diso;
mod soak_afc_diso;
mod soak_hysteresis;
mod sourcegen_afc_diso;
mod sourcegen_dcf;
mod sourcegen_hysteresis;
mod sourcegen_miic;
