//! CMSIS-DSP's C sources, fetched once: the `cmsisdsp` source distribution on PyPI
//! ([`VERSION`], pinned by its SHA-256), downloaded with `pip download` into a cache folder
//! (never committed) and unpacked there; later calls reuse it. Shared by the firmware's build
//! script (`host/cmsis_dsp.rs`, the peer benchmarks) and the C-module test of `sim-harness`
//! (`crates/nanoservo-cli/tests/it/c_module.rs`, which includes this file by path).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `cmsisdsp` release whose C sources are compiled.
pub const VERSION: &str = "1.10.3";
/// SHA-256 of `cmsisdsp-1.10.3.tar.gz` as published on PyPI (`pip --require-hashes` checks it).
pub const SHA256: &str = "307d32298faa7c58db912851027fce35f886fec7eb1a27c4b309ce1a97f47519";
/// The C files behind `arm_biquad_cascade_df2T_init_f32` / `arm_biquad_cascade_df2T_f32`.
pub const SOURCES: [&str; 2] = [
    "Source/FilteringFunctions/arm_biquad_cascade_df2T_init_f32.c",
    "Source/FilteringFunctions/arm_biquad_cascade_df2T_f32.c",
];

/// The unpacked source tree `cache/cmsisdsp-VERSION`, fetched (or copied from `seed`, an
/// already downloaded sdist, if there is one) and unpacked if absent. Errors say what is
/// missing and how to provide it.
pub fn unpacked(cache: &Path, seed: Option<&Path>) -> Result<PathBuf, String> {
    let root = cache.join(format!("cmsisdsp-{VERSION}"));
    if SOURCES.iter().all(|s| root.join(s).is_file()) {
        return Ok(root);
    }
    fs::create_dir_all(cache).map_err(|e| format!("create {}: {e}", cache.display()))?;
    let sdist = cache.join(format!("cmsisdsp-{VERSION}.tar.gz"));
    if let Some(seed) = seed.filter(|s| s.is_file() && !sdist.is_file()) {
        fs::copy(seed, &sdist).map_err(|e| format!("copy {}: {e}", seed.display()))?;
    }
    if !sdist.is_file() {
        fetch(cache)?;
    }
    check_sha256(&sdist)?;
    let status = Command::new("tar")
        .arg("-xzf")
        .arg(&sdist)
        .arg("-C")
        .arg(cache)
        .status();
    if !matches!(status, Ok(s) if s.success()) {
        return Err(format!("could not unpack {} with tar", sdist.display()));
    }
    match SOURCES.iter().find(|s| !root.join(s).is_file()) {
        Some(s) => Err(format!(
            "{s} missing from {}: not the expected cmsisdsp {VERSION} sources",
            sdist.display()
        )),
        None => Ok(root),
    }
}

/// `Err` unless `sdist` has the pinned SHA-256 (also when it was put there by hand).
fn check_sha256(sdist: &Path) -> Result<(), String> {
    let out = Command::new("sha256sum").arg(sdist).output();
    let line = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).to_string(),
        _ => return Err(format!("sha256sum failed on {}", sdist.display())),
    };
    let got = line.split_whitespace().next().unwrap_or("");
    if got == SHA256 {
        Ok(())
    } else {
        Err(format!(
            "{} has sha256 {got}, expected {SHA256}: delete it and try again",
            sdist.display()
        ))
    }
}

/// `pip download` of the source distribution into `cache`, its SHA-256 checked by pip.
///
/// `--no-binary cmsisdsp` (not `:all:`, which would also build pip's build dependencies, e.g.
/// cmake, from source): pip prepares the package's metadata with wheels of its build tools.
fn fetch(cache: &Path) -> Result<(), String> {
    let req = cache.join("requirements.txt");
    fs::write(
        &req,
        format!("cmsisdsp=={VERSION} --hash=sha256:{SHA256}\n"),
    )
    .map_err(|e| format!("write {}: {e}", req.display()))?;
    let status = Command::new("python3")
        .args([
            "-m",
            "pip",
            "download",
            "--no-deps",
            "--no-binary",
            "cmsisdsp",
        ])
        .args([
            "--require-hashes",
            "--disable-pip-version-check",
            "-q",
            "-r",
        ])
        .arg(&req)
        .arg("-d")
        .arg(cache)
        .status();
    if matches!(status, Ok(s) if s.success()) {
        Ok(())
    } else {
        Err(format!(
            "could not fetch cmsisdsp {VERSION} (CMSIS-DSP's C sources) with `python3 -m pip \
             download`; needs python3 with pip and PyPI, or put cmsisdsp-{VERSION}.tar.gz \
             (sha256 {SHA256}) into {}",
            cache.display()
        ))
    }
}
