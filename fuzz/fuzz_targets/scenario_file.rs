//! The scenario-file parser (`nanoservo run FILE.toml`) on arbitrary text: never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|src: &str| {
    let _ = sim_harness::scenario_file::parse(src, "fuzz.toml", std::path::Path::new("."));
});
