//! Plant models and constants printed in the papers.

/// The AFC-DISO paper (Yabui et al., IEEE Access 2024): piezo stage of a dual-input
/// single-output (coarse–fine) system, sampled at 2 kHz.
///
/// Units: the input is the actuator voltage and the output the displacement (Section II); the
/// paper does not state the units of `α` explicitly — we read them as V → µm (the strokes are
/// given in µm), so `α` is in µm/V·(rad/s)² and `α/ω²` is the DC gain in µm/V.
///
/// This module is the single source of the paper's printed data (Tables 1–6, eqs. (4) and (6))
/// for design-time code and `sim-harness`. `afc-core` cannot depend on this crate, so its unit
/// tests use a copy, `afc-core/src/testing/afc_diso_paper.rs` (`#[cfg(test)]`); change both
/// together.
pub mod afc_diso {
    use crate::discrete::DiscreteSs;
    use crate::error::PlantError;
    use crate::modal::{ModalSum, Mode};

    /// Sample time `T_s` of the DSP, s (Section III: `T_s = 0.0005`, i.e. 2 kHz).
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::TS, 0.0005);
    /// ```
    pub const TS: f64 = 0.0005;

    /// Table 1 `(f_i [Hz], α_i, ζ_i)` of `P_lp(s)`, eq. (1); `ω_i = 2π f_i`.
    pub const LOWER_PIEZO_TABLE1: [(f64, f64, f64); 4] = [
        (112.0, 1500.0, 0.015),
        (387.0, 240_000.0, 0.025),
        (425.0, -100_000.0, 0.05),
        (467.0, 150_000.0, 0.02),
    ];

    /// Table 2 `(f_i [Hz], α_i, ζ_i)` of `P_up(s)`, eq. (2); `ω_i = 2π f_i`.
    pub const UPPER_PIEZO_TABLE2: [(f64, f64, f64); 5] = [
        (55.0, 50.0, 0.5),
        (225.0, 1000.0, 0.01),
        (395.0, -5000.0, 0.01),
        (450.0, -15000.0, 0.01),
        (470.0, 60000.0, 0.02),
    ];

    fn build(table: &[(f64, f64, f64)]) -> ModalSum {
        let modes = table
            .iter()
            .map(|&(f, alpha, zeta)| Mode::from_hz(alpha, zeta, f))
            .collect();
        // The tables are valid (ζ > 0, ω > 0, finite): this cannot fail.
        ModalSum::new(modes).unwrap_or_else(|_| unreachable!("paper tables are valid"))
    }

    /// Lower (coarse) piezo `P_lp(s) = Σ_{i=1}^{4} α_i/(s² + 2ζ_i ω_i s + ω_i²)`, eq. (1),
    /// Table 1. Input V, output µm (units not stated explicitly in the paper).
    ///
    /// ```
    /// use diso_plant::presets::afc_diso;
    /// let p = afc_diso::lower_piezo();
    /// assert_eq!(p.modes().len(), 4);
    /// assert!((p.dc_gain() - 0.04704).abs() < 1e-4); // µm/V
    /// ```
    pub fn lower_piezo() -> ModalSum {
        build(&LOWER_PIEZO_TABLE1)
    }

    /// Upper (fine) piezo `P_up(s) = Σ_{i=1}^{5} α_i/(s² + 2ζ_i ω_i s + ω_i²)`, eq. (2),
    /// Table 2. Input V, output µm (units not stated explicitly in the paper).
    ///
    /// ```
    /// use diso_plant::presets::afc_diso;
    /// let p = afc_diso::upper_piezo();
    /// assert_eq!(p.modes().len(), 5);
    /// assert!(p.modes()[0].omega > 345.0 && p.modes()[0].omega < 346.0); // 55·2π rad/s
    /// ```
    pub fn upper_piezo() -> ModalSum {
        build(&UPPER_PIEZO_TABLE2)
    }

    /// `P_lp` discretized by exact ZOH at [`TS`] = 0.5 ms, mode by mode
    /// ([`ModalSum::c2d_zoh`]): 8 states, `D = 0`. For fast simulation use
    /// [`ModalZohPlant::new`](crate::ModalZohPlant::new)`(&lower_piezo(), TS)` (the same model
    /// as 2×2 blocks), for per-mode biquads [`ModalSum::c2d_zoh_modes`].
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::presets::afc_diso;
    /// let p = afc_diso::lower_piezo_zoh();
    /// assert_eq!((p.order(), p.ts()), (8, 0.0005));
    /// let dc = afc_diso::lower_piezo().dc_gain();
    /// assert!((p.freq_response(0.0).re - dc).abs() < 1e-12 * dc);
    /// ```
    pub fn lower_piezo_zoh() -> DiscreteSs {
        zoh(&lower_piezo())
    }

    /// `P_up` discretized by exact ZOH at [`TS`] = 0.5 ms, mode by mode: 10 states, `D = 0`
    /// (see [`lower_piezo_zoh`]).
    ///
    /// ```
    /// let p = diso_plant::presets::afc_diso::upper_piezo_zoh();
    /// assert_eq!(p.order(), 10);
    /// assert!(p.max_pole_magnitude() < 1.0);
    /// ```
    pub fn upper_piezo_zoh() -> DiscreteSs {
        zoh(&upper_piezo())
    }

    /// The mass-loaded upper piezo `upper_piezo().mass_loaded(mu)` (modal frequencies scaled by
    /// `1/√(1+μ)`, DC gain and ζ unchanged; see [`ModalSum::mass_loaded`]) discretized by exact
    /// ZOH at [`TS`] = 0.5 ms. `mu_ratio` = μ is dimensionless (added mass / modal mass).
    ///
    /// The paper's robustness test (Section IV, Fig. 13/14, Table 8) adds
    /// [`ADDED_MASSES_G`] = 0, 200, 350 and 400 g to the upper piezo, but it does not give the
    /// stage's moving mass, so the μ of a given weight is **unknown**; a scenario sweeps μ
    /// (e.g. by the drop of the 225 Hz resonance it wants to reproduce). Rejects μ < 0
    /// ([`PlantError::NegativeMassRatio`]) and non-finite μ.
    ///
    /// ```
    /// use diso_plant::presets::afc_diso;
    /// assert_eq!(afc_diso::upper_piezo_loaded(0.0)?, afc_diso::upper_piezo_zoh());
    /// assert!(afc_diso::upper_piezo_loaded(-1.0).is_err());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn upper_piezo_loaded(mu_ratio: f64) -> Result<DiscreteSs, PlantError> {
        upper_piezo().mass_loaded(mu_ratio)?.c2d_zoh(TS)
    }

    /// The weights added to the upper piezo in the paper's robustness test, g (Section IV:
    /// "weights of 0, 200, 350, and 400g"; previous scheme unstable at 400 g). The paper does
    /// not give the moving mass, so these do not map to a known μ (see
    /// [`upper_piezo_loaded`]).
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::ADDED_MASSES_G, [0.0, 200.0, 350.0, 400.0]);
    /// ```
    pub const ADDED_MASSES_G: [f64; 4] = [0.0, 200.0, 350.0, 400.0];

    fn zoh(g: &ModalSum) -> DiscreteSs {
        // TS > 0 is finite and every mode is valid: the ZOH cannot fail.
        g.c2d_zoh(TS)
            .unwrap_or_else(|_| unreachable!("ZOH of a valid modal sum at TS"))
    }

    /// Table 3a `(f0 [Hz], ζ_n, ζ_d)` of the lower-piezo notches `N_lps,i` (ω_n = ω_d = 2π f0).
    pub const LOWER_NOTCHES_TABLE3A: [(f64, f64, f64); 4] = [
        (112.0, 0.02, 0.40),
        (387.0, 0.02, 0.50),
        (467.0, 0.02, 0.50),
        (230.0, 0.01, 0.50),
    ];

    /// Table 4a `(f0 [Hz], ζ_n, ζ_d)` of the upper-piezo notches `N_ups,i` (ω_n = ω_d = 2π f0).
    pub const UPPER_NOTCHES_TABLE4A: [(f64, f64, f64); 4] = [
        (225.0, 0.005, 0.50),
        (395.0, 0.03, 0.50),
        (470.0, 0.02, 0.50),
        (160.0, 0.10, 0.50),
    ];

    /// Table 3b: the printed matched-z coefficients `[n_a, n_b, n_c, n_d, n_e]` of the
    /// lower-piezo notches, `N_lps,i(z) = (n_a + n_b z^-1 + n_c z^-2)/(1 + n_d z^-1 + n_e z^-2)`,
    /// rows in the order of [`LOWER_NOTCHES_TABLE3A`].
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::LOWER_NOTCHES_TABLE3B[0][0], 0.878);
    /// ```
    pub const LOWER_NOTCHES_TABLE3B: [[f64; 5]; 4] = [
        [0.878, -1.64, 0.866, -1.65, 0.755],
        [0.595, -0.404, 0.566, -0.539, 0.297],
        [0.544, -0.110, 0.513, -0.284, 0.231],
        [0.718, -1.07, 0.707, -1.13, 0.486],
    ];

    /// Table 4b: the printed coefficients `[n_a, n_b, n_c, n_d, n_e]` of the upper-piezo
    /// notches (as [`LOWER_NOTCHES_TABLE3B`]), rows in the order of [`UPPER_NOTCHES_TABLE4A`].
    /// Known typo, kept as printed: `N_up2` `n_a` is printed 0.600, Table 4a gives 0.596.
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::UPPER_NOTCHES_TABLE4B[1][0], 0.600);
    /// ```
    pub const UPPER_NOTCHES_TABLE4B: [[f64; 5]; 4] = [
        [0.719, -1.09, 0.715, -1.15, 0.493],
        [0.600, -0.373, 0.554, -0.512, 0.289],
        [0.542, -0.099, 0.511, -0.275, 0.228],
        [0.826, -1.38, 0.747, -1.41, 0.605],
    ];

    /// Eq. (4) numerator of the lower-piezo main controller `C_mlp(z)`, ascending powers of
    /// `z^-1`, as printed.
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::C_MLP_NUM, [1.86, -1.14, -1.86, 1.14]);
    /// ```
    pub const C_MLP_NUM: [f64; 4] = [1.86, -1.14, -1.86, 1.14];
    /// Eq. (4) denominator of `C_mlp(z)`, ascending powers of `z^-1`, as printed. It shares
    /// the factor `(1 − z^-1)` with [`C_MLP_NUM`] (an exact pole/zero cancellation at `z = 1`).
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::C_MLP_DEN, [1.0, -2.52, 2.04, -0.52]);
    /// ```
    pub const C_MLP_DEN: [f64; 4] = [1.0, -2.52, 2.04, -0.52];
    /// Eq. (6) numerator of the upper-piezo main controller `C_mup(z)`, ascending powers of
    /// `z^-1`, as printed.
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::C_MUP_NUM, [74.85, -59.07, -74.85, 59.07]);
    /// ```
    pub const C_MUP_NUM: [f64; 4] = [74.85, -59.07, -74.85, 59.07];
    /// Eq. (6) denominator of `C_mup(z)`, ascending powers of `z^-1`, **with our reading of a
    /// typo**: the paper prints `1 − 2.10 z^-1 + 1.45 z^-2 − 0.33 z^-2` (`z^-2` twice); we read
    /// the last term as `−0.33 z^-3`. Read literally ([`C_MUP_DEN_AS_PRINTED`]) `C_mup` has
    /// poles at `1.05 ± 0.13j` (unstable).
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::C_MUP_DEN, [1.0, -2.10, 1.45, -0.33]);
    /// ```
    pub const C_MUP_DEN: [f64; 4] = [1.0, -2.10, 1.45, -0.33];
    /// Eq. (6) denominator of `C_mup(z)` read literally as printed (`… + 1.45 z^-2 − 0.33 z^-2`):
    /// `1 − 2.10 z^-1 + 1.12 z^-2`, poles `1.05 ± 0.13j` (unstable). Kept only to show the typo;
    /// use [`C_MUP_DEN`].
    ///
    /// ```
    /// let [_, a1, a2] = diso_plant::presets::afc_diso::C_MUP_DEN_AS_PRINTED;
    /// assert!(a2 > 1.0 && a1 * a1 < 4.0 * a2); // complex pair with |z|² = a2 > 1
    /// ```
    pub const C_MUP_DEN_AS_PRINTED: [f64; 3] = [1.0, -2.10, 1.45 - 0.33];

    /// Table 5 (previous scheme, one bank at the common controller input):
    /// `(harmonic of 10 Hz, θ_ai [deg])`, step size [`LAMBDA_TABLE5`].
    ///
    /// ```
    /// let t = diso_plant::presets::afc_diso::TABLE5;
    /// assert_eq!((t.len(), t[0]), (11, (1, -11.23)));
    /// ```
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
    /// Table 5 step size `λ_ai` (all channels).
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::LAMBDA_TABLE5, 2.5e-3);
    /// ```
    pub const LAMBDA_TABLE5: f64 = 2.5e-3;
    /// Table 6, lower piezo (proposed scheme): `(harmonic of 10 Hz, θ_ali [deg])`, step size
    /// [`LAMBDA_TABLE6_LOWER`].
    ///
    /// ```
    /// let t = diso_plant::presets::afc_diso::TABLE6_LOWER;
    /// assert_eq!((t.len(), t[5]), (6, (21, -122.47)));
    /// ```
    pub const TABLE6_LOWER: [(u32, f64); 6] = [
        (1, 48.27),
        (3, 32.71),
        (5, -3.80),
        (7, -64.82),
        (9, -96.23),
        (21, -122.47),
    ];
    /// Table 6 lower step size `λ_ali`.
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::LAMBDA_TABLE6_LOWER, 3.3e-3);
    /// ```
    pub const LAMBDA_TABLE6_LOWER: f64 = 3.3e-3;
    /// Table 6, upper piezo (proposed scheme): `(harmonic of 10 Hz, θ_aui [deg])`, step size
    /// [`LAMBDA_TABLE6_UPPER`].
    ///
    /// ```
    /// let t = diso_plant::presets::afc_diso::TABLE6_UPPER;
    /// assert_eq!((t.len(), t[0]), (5, (11, -69.90)));
    /// ```
    pub const TABLE6_UPPER: [(u32, f64); 5] = [
        (11, -69.90),
        (13, -101.63),
        (15, -115.36),
        (17, -83.48),
        (19, -84.61),
    ];
    /// Table 6 upper step size `λ_aui`.
    ///
    /// ```
    /// assert_eq!(diso_plant::presets::afc_diso::LAMBDA_TABLE6_UPPER, 2.4e-3);
    /// ```
    pub const LAMBDA_TABLE6_UPPER: f64 = 2.4e-3;
}

pub mod miic;
