//! The data of the AFC-DISO paper (Yabui et al., IEEE Access 2024) for afc-core's unit tests
//! (`afc/tests.rs`, `diso/tests.rs`).
//!
//! The setup constants (sample time, Tables 1–2, 3a/4a, 5, 6, eqs. (4)/(6)) are **generated**
//! from `scenarios/afc_diso.toml` into `afc_diso_paper_data.rs` (by `sim-harness`'s
//! `sourcegen::afc_diso`, the same generator as `diso_plant::presets::afc_diso`; afc-core
//! depends on no other workspace crate, so it keeps its own generated copy). Names are the
//! same as in `diso_plant::presets::afc_diso`. Eq. (6) is read with `−0.33 z^-3` (the paper
//! prints `−0.33 z^-2` twice; read literally `C_mup` is unstable). Only the paper's printed
//! Table 3b (a result the tests compare against) is hand-written here.

include!("afc_diso_paper_data.rs");

/// Table 3b printed `[n_a, n_b, n_c, n_d, n_e]` of the lower-piezo notches (the paper's
/// result, not setup; same values as `diso_plant::presets::afc_diso::LOWER_NOTCHES_TABLE3B`).
pub const LOWER_NOTCHES_TABLE3B: [[f64; 5]; 4] = [
    [0.878, -1.64, 0.866, -1.65, 0.755],
    [0.595, -0.404, 0.566, -0.539, 0.297],
    [0.544, -0.110, 0.513, -0.284, 0.231],
    [0.718, -1.07, 0.707, -1.13, 0.486],
];
