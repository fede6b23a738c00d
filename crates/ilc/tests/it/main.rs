//! Integration tests of `ilc`, one test binary (one link instead of one per file).

mod coupled_loop;
mod f32_loop;
mod reliability_runtime;
mod reliability_validation;
