//! CMSIS-DSP's transposed direct form II biquad cascade, the C peer of `src/peers.rs`, built
//! from its C sources for the firmware (called from `build.rs`).
//!
//! The sources come from the `cmsisdsp` source distribution on PyPI, fetched once into
//! `target/cmsis-dsp/` ([`cmsis_sources`]). The two files behind
//! `arm_biquad_cascade_df2T_init_f32` / `arm_biquad_cascade_df2T_f32` are compiled with
//! `arm-none-eabi-gcc -O3 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
//! -DARM_MATH_LOOPUNROLL` (the flags of the independent measurement) and
//! `-D__GNUC_PYTHON__`, which builds CMSIS-DSP without CMSIS-Core. Nothing is skipped: a
//! missing compiler, newlib, `pip` or a hash mismatch stops the build with a message naming
//! the fix.

use super::cmsis_sources::{self, SOURCES};
use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The C compiler for `thumbv7em-none-eabihf`.
const GCC: &str = "arm-none-eabi-gcc";
const INSTALL_HINT: &str =
    "apt-get install -y gcc-arm-none-eabi libnewlib-arm-none-eabi (Debian/Ubuntu)";

/// Fetches (once), unpacks and compiles CMSIS-DSP's DF2T biquad into a static library that
/// cargo links into the firmware.
pub fn build() {
    check_compiler();
    let root = sources();
    let mut cc = cc::Build::new();
    cc.compiler(GCC)
        .opt_level(3)
        .flag("-mcpu=cortex-m4")
        .flag("-mfpu=fpv4-sp-d16")
        .flag("-mfloat-abi=hard")
        .define("ARM_MATH_LOOPUNROLL", None)
        .define("__GNUC_PYTHON__", None)
        .include(root.join("Include"))
        .include(root.join("PrivateInclude"))
        .warnings(false);
    for s in SOURCES {
        cc.file(root.join(s));
    }
    cc.compile("cmsis_dsp_biquad");
}

/// Fails the build unless `arm-none-eabi-gcc` and newlib's headers are installed.
fn check_compiler() {
    let out = Command::new(GCC).arg("-print-file-name=libc.a").output();
    let libc = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_owned(),
        _ => panic!(
            "{GCC} not found: CMSIS-DSP (the peer of src/peers.rs) cannot be built; {INSTALL_HINT}"
        ),
    };
    // Without newlib gcc answers the bare file name instead of a path.
    if !Path::new(&libc).is_absolute() {
        panic!("newlib for {GCC} not found (CMSIS-DSP's headers need it); {INSTALL_HINT}");
    }
}

/// The unpacked source tree `target/cmsis-dsp/cmsisdsp-VERSION` ([`cmsis_sources`]); a
/// failure stops the build with its message.
fn sources() -> PathBuf {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    cmsis_sources::unpacked(&manifest.join("target").join("cmsis-dsp"), None)
        .unwrap_or_else(|e| panic!("CMSIS-DSP for the peer benchmarks: {e}"))
}
