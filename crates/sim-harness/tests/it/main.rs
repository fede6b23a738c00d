//! Integration tests of `sim-harness`, one test binary (one link instead of one per file).

mod anti_windup;
mod export_json_validation;
mod export_roundtrip;
mod layering;
