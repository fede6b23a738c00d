//! The C module of `scenarios/afc_diso.toml` (`nanoservo export --format c-module`, issue 16),
//! compiled by `build.rs` (`host/c_module.rs`), beside the Rust controller: checked bit for bit
//! against the host's Rust `f32` controller of the same file, and timed in the same harness
//! (`instr_per_tick c_module_afc_diso_tick`, the two commands summed as the Rust ticks do).

use cortex_m_semihosting::hprintln;

include!(concat!(env!("OUT_DIR"), "/c_module_expected.rs"));

extern "C" {
    /// `afc_diso_init` of the module's one static state (glue.c).
    fn nanoservo_c_module_init();
    /// `afc_diso_tick` of that state: `u` receives `ACTUATORS` commands.
    fn nanoservo_c_module_tick(e: f32, u: *mut f32);
}

/// The module's commands for error `e` (µm).
fn tick(e: f32) -> [f32; ACTUATORS] {
    let mut u = [0.0f32; ACTUATORS];
    // SAFETY: the glue's state is a static initialized by `init`; `u` has room for the
    // module's `ACTUATORS` commands.
    unsafe { nanoservo_c_module_tick(e, u.as_mut_ptr()) };
    u
}

fn init() {
    // SAFETY: writes the glue's static state only (single-threaded firmware).
    unsafe { nanoservo_c_module_init() };
}

/// The module in the benchmark harness: a type of its own, so that `super::measure` gets an
/// instance of its own (sharing `measure::<(), ()>` with the empty call would turn that
/// call's constant function into an indirect one and shift every count's baseline).
pub struct Module;

/// One tick in the benchmark harness's shape (`super::measure`).
#[inline(never)]
pub fn c_module_afc_diso_tick(_c: &Module, _s: &mut (), x: f32) -> f32 {
    tick(x).iter().sum()
}

/// `CHECK_TICKS` ticks of the firmware's excitation from rest: the FNV-1a of the command bits
/// must equal the host Rust controller's (`EXPECTED_HASH`). Prints the verdict.
pub fn check() -> bool {
    init();
    let mut hash = 0x811C_9DC5u32;
    for i in 0..CHECK_TICKS {
        for u in tick(super::input(i)) {
            for b in u.to_bits().to_le_bytes() {
                hash = (hash ^ u32::from(b)).wrapping_mul(0x0100_0193);
            }
        }
    }
    let ok = hash == EXPECTED_HASH;
    hprintln!(
        "c_module_vs_host_rust {} ticks {} hash {:#010x} expected {:#010x}",
        if ok { "PASS" } else { "FAIL" },
        CHECK_TICKS,
        hash,
        EXPECTED_HASH
    );
    init();
    ok
}
