//! Integration tests of `diso-plant`, one test binary (one link instead of one per file).

mod afc_diso_basic_loop;
mod afc_theta_design;
mod cmlp_cancellation;
mod miso_analysis;
mod reliability_validation;
