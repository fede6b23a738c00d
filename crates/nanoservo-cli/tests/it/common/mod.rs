//! Helpers shared by the integration tests (`mod common;` in each test file).

/// The six contract keys of the afc-diso JSON report (Section III base-loop values), each a
/// direct key of the report object and of its `paper` object.
pub const CONTRACT_KEYS: [&str; 6] = [
    "gain_margin_db",
    "gain_crossover_hz",
    "phase_margin_deg",
    "phase_crossover_hz",
    "max_sensitivity_db_100_500hz",
    "closed_loop_max_pole_magnitude",
];
