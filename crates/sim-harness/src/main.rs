//! The `nanoservo` command line.
fn main() {}
