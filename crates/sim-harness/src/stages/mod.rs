//! The stages a scenario section describes, designed and simulated independently of any
//! paper: [`coupled`] (a `[coupled]` 2-axis stage with feedback, DFDC and MIIC) and
//! [`hysteresis`] (a `[hysteresis]` piezo stage with feed-forward compensation).
//!
//! Layering: these modules read the schema ([`crate::scenario_file`]) and the simulator
//! ([`crate::sim`]); `sections` (`run`/`export` of a section) and the papers' reproductions
//! (`scenarios`) import them, never the other way round (enforced by the `layering` test).

pub mod coupled;
pub mod hysteresis;

use coupled::{MAX_PERIOD, SUPPORTED_TAPS};

/// Why a stage could not be designed or simulated: a block the design builds refused its
/// coefficients, or the stage lacks what the run needs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StageError {
    /// A plant model or its discretization.
    #[error(transparent)]
    Plant(#[from] diso_plant::PlantError),
    /// The DFDC experiment, a decoupler design or the MIIC update.
    #[error(transparent)]
    Learning(#[from] ilc::design::DesignError),
    /// A run-time filter (biquad, FIR, regressor filter) refused its coefficients.
    #[error("{0}")]
    Filter(afc_core::FilterError),
    /// The RLS estimator refused its settings.
    #[error("{0}")]
    Rls(::hysteresis::RlsError),
    /// A loop reference (one period) cannot be played back.
    #[error("{0}")]
    Playback(afc_core::playback::PlaybackError),
    /// The run-time coupled loop refused its parts.
    #[error("{0}")]
    CoupledLoop(ilc::CoupledLoopError),
    /// The scenario has no `table` (e.g. `[hysteresis.prbs]`), which the run needs.
    #[error("the scenario has no {table}; the reproduction needs it")]
    MissingTable {
        /// The table, as written in the file.
        table: &'static str,
    },
    /// `hysteresis.stationary_periods` is not given.
    #[error("the scenario has no hysteresis.stationary_periods")]
    NoStationaryPeriods,
    /// A parameter-set index past the sets of the file.
    #[error("no parameter set {0}")]
    NoParameterSet(usize),
    /// A decoupler of another length than the loop's.
    #[error("{len} taps, expected {expected}")]
    TapCount {
        /// Taps given.
        len: usize,
        /// Taps of the loop.
        expected: usize,
    },
    /// A decoupler length the run-time loop is not built for.
    #[error("{0} decoupler taps: expected one of {SUPPORTED_TAPS:?}")]
    UnsupportedTaps(usize),
    /// A trajectory period outside the run-time loop's capacity.
    #[error("period {0} samples: expected 1 ..= {MAX_PERIOD}")]
    Period(usize),
    /// Configuration C1 on a plant without a usable DC gain.
    #[error("C1 (u = r/P(0)) needs a finite, nonzero plant DC gain")]
    NoDcGain,
    /// Configuration C4 without a DFDC design.
    #[error("C4 needs a DFDC design")]
    NoDfdcDesign,
    /// A configuration asked for zero trials.
    #[error("no trial ran")]
    NoTrial,
    /// The closed loop's magnitude does not fall to −3 dB below Nyquist.
    #[error("closed loop has no -3 dB point below Nyquist")]
    NoBandwidth,
}
