//! The printed data of the AFC-DISO paper (Yabui et al., IEEE Access 2024) for afc-core's unit
//! tests (`afc/tests.rs`, `diso/tests.rs`).
//!
//! **A mirror of `diso_plant::presets::afc_diso`** (crates/diso-plant/src/presets.rs), which is
//! the single source for design-time code and `sim-harness`; afc-core depends on no other
//! workspace crate, so its tests keep this one copy. Names are the same as there; change both
//! together (this copy holds only what the tests use). Eq. (6) is read with `−0.33 z^-3` (the paper prints `−0.33 z^-2` twice; read
//! literally `C_mup` is unstable).

/// Sample time `T_s`, s (2 kHz).
pub const TS: f64 = 0.0005;

/// Table 1 `(f [Hz], α, ζ)` of `P_lp(s) = Σ α/(s² + 2ζωs + ω²)`, eq. (1).
pub const LOWER_PIEZO_TABLE1: [(f64, f64, f64); 4] = [
    (112.0, 1500.0, 0.015),
    (387.0, 240_000.0, 0.025),
    (425.0, -100_000.0, 0.05),
    (467.0, 150_000.0, 0.02),
];
/// Table 2 `(f [Hz], α, ζ)` of `P_up(s)`, eq. (2).
pub const UPPER_PIEZO_TABLE2: [(f64, f64, f64); 5] = [
    (55.0, 50.0, 0.5),
    (225.0, 1000.0, 0.01),
    (395.0, -5000.0, 0.01),
    (450.0, -15000.0, 0.01),
    (470.0, 60000.0, 0.02),
];

/// Eq. (4) numerator of `C_mlp`, ascending powers of `z^-1`.
pub const C_MLP_NUM: [f64; 4] = [1.86, -1.14, -1.86, 1.14];
/// Eq. (4) denominator of `C_mlp`.
pub const C_MLP_DEN: [f64; 4] = [1.0, -2.52, 2.04, -0.52];
/// Eq. (6) numerator of `C_mup`.
pub const C_MUP_NUM: [f64; 4] = [74.85, -59.07, -74.85, 59.07];
/// Eq. (6) denominator of `C_mup`, last term read as `−0.33 z^-3` (module docs).
pub const C_MUP_DEN: [f64; 4] = [1.0, -2.10, 1.45, -0.33];

/// Table 3a `(f0 [Hz], ζ_n, ζ_d)` of the lower-piezo notches.
pub const LOWER_NOTCHES_TABLE3A: [(f64, f64, f64); 4] = [
    (112.0, 0.02, 0.40),
    (387.0, 0.02, 0.50),
    (467.0, 0.02, 0.50),
    (230.0, 0.01, 0.50),
];
/// Table 4a `(f0 [Hz], ζ_n, ζ_d)` of the upper-piezo notches.
pub const UPPER_NOTCHES_TABLE4A: [(f64, f64, f64); 4] = [
    (225.0, 0.005, 0.50),
    (395.0, 0.03, 0.50),
    (470.0, 0.02, 0.50),
    (160.0, 0.10, 0.50),
];
/// Table 3b printed `[n_a, n_b, n_c, n_d, n_e]` of the lower-piezo notches.
pub const LOWER_NOTCHES_TABLE3B: [[f64; 5]; 4] = [
    [0.878, -1.64, 0.866, -1.65, 0.755],
    [0.595, -0.404, 0.566, -0.539, 0.297],
    [0.544, -0.110, 0.513, -0.284, 0.231],
    [0.718, -1.07, 0.707, -1.13, 0.486],
];

/// Table 5 (previous scheme): `(harmonic of 10 Hz, θ_ai [deg])`, step [`LAMBDA_TABLE5`].
pub const TABLE5: [(u32, f64); 11] = [
    (1, -11.23),
    (3, -43.26),
    (5, -50.04),
    (7, -46.72),
    (9, -55.16),
    (11, -70.19),
    (13, -94.56),
    (15, -117.16),
    (17, -119.38),
    (19, -128.45),
    (21, -150.40),
];
/// Table 5 step size `λ_ai`.
pub const LAMBDA_TABLE5: f64 = 2.5e-3;
/// Table 6, lower piezo: `(harmonic, θ_ali [deg])`, step [`LAMBDA_TABLE6_LOWER`].
pub const TABLE6_LOWER: [(u32, f64); 6] = [
    (1, 48.27),
    (3, 32.71),
    (5, -3.80),
    (7, -64.82),
    (9, -96.23),
    (21, -122.47),
];
/// Table 6 lower step size `λ_ali`.
pub const LAMBDA_TABLE6_LOWER: f64 = 3.3e-3;
/// Table 6, upper piezo: `(harmonic, θ_aui [deg])`, step [`LAMBDA_TABLE6_UPPER`].
pub const TABLE6_UPPER: [(u32, f64); 5] = [
    (11, -69.90),
    (13, -101.63),
    (15, -115.36),
    (17, -83.48),
    (19, -84.61),
];
/// Table 6 upper step size `λ_aui`.
pub const LAMBDA_TABLE6_UPPER: f64 = 2.4e-3;
