//! The `nanoservo` argument parser on arbitrary argument lists (NUL-separated UTF-8): never
//! panics; an error is one line.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &str| {
    let args: Vec<String> = data.split('\0').map(str::to_string).collect();
    if let Err(e) = nanoservo_cli::cli::parse(args) {
        assert_eq!(e.to_string().lines().count(), 1);
    }
});
