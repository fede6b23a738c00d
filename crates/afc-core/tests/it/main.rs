//! Integration tests of `afc-core`, one test binary (one link instead of one per file).

mod kernel_check_order;
mod reliability_runtime;
mod reliability_validation;
