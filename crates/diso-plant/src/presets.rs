//! Plant models and constants printed in the papers.

/// The AFC-DISO paper (Yabui et al., IEEE Access 2024): piezo stage of a dual-input
/// single-output (coarse–fine) system, sampled at 2 kHz.
///
/// Units: the input is the actuator voltage and the output the displacement (Section II); the
/// paper does not state the units of `α` explicitly — we read them as V → µm (the strokes are
/// given in µm), so `α` is in µm/V·(rad/s)² and `α/ω²` is the DC gain in µm/V.
///
/// The paper's setup (sample time, Tables 1–2, 3a/4a, 5, 6, eqs. (4) and (6), the Section IV
/// reference) is written once, in `scenarios/afc_diso.toml`; the constants here are
/// **generated** from it (`presets/afc_diso_data.rs`, by `sim-harness`'s `sourcegen::afc_diso`;
/// a test fails when they are out of date), and so is afc-core's test copy
/// (`afc-core/src/testing/afc_diso_paper_data.rs`). Edit the scenario file, then run
/// `cargo run -p papers --bin sourcegen`. The paper's
/// printed *results* kept for comparison (Tables 3b/4b, eq. (6) as printed) are hand-written
/// here.
///
/// ```
/// use diso_plant::presets::afc_diso;
/// // The AFC harmonics are multiples `h` of the reference frequency, below Nyquist.
/// for (h, _theta_deg) in afc_diso::TABLE5.iter().chain(&afc_diso::TABLE6_LOWER) {
///     let f = f64::from(*h) * afc_diso::REFERENCE_HZ;
///     assert!(f > 0.0 && f < 0.5 / afc_diso::TS);
/// }
/// assert_eq!(afc_diso::lower_piezo().modes().len(), afc_diso::LOWER_PIEZO_TABLE1.len());
/// ```
pub mod afc_diso {
    use crate::discrete::DiscreteSs;
    use crate::error::PlantError;
    use crate::modal::{ModalSum, Mode};

    include!("presets/afc_diso_data.rs");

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

    /// Eq. (6) denominator of `C_mup(z)` read literally as printed (`… + 1.45 z^-2 − 0.33 z^-2`):
    /// `1 − 2.10 z^-1 + 1.12 z^-2`, poles `1.05 ± 0.13j` (unstable): [`C_MUP_DEN`] with its
    /// `z^-3` term moved to `z^-2`. Kept only to show the typo; use [`C_MUP_DEN`].
    ///
    /// ```
    /// let [_, a1, a2] = diso_plant::presets::afc_diso::C_MUP_DEN_AS_PRINTED;
    /// assert!(a2 > 1.0 && a1 * a1 < 4.0 * a2); // complex pair with |z|² = a2 > 1
    /// ```
    pub const C_MUP_DEN_AS_PRINTED: [f64; 3] =
        [C_MUP_DEN[0], C_MUP_DEN[1], C_MUP_DEN[2] + C_MUP_DEN[3]];
}

pub mod miic;
