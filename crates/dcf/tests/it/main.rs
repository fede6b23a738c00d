//! Integration tests of `dcf`, one test binary (one link instead of one per file).

mod design_paper_values;
mod realization_choice;
mod reliability_runtime;
mod reliability_validation;
mod runtime_closed_loop;
mod runtime_realization;
