//! The `[hysteresis]` section of a scenario file: the hysteresis paper (Coleman-Hodgdon model, inverse compensator, RLS).

use serde::Deserialize;

/// `[hysteresis]`: the hysteresis paper (Coleman-Hodgdon model, inverse compensator, RLS).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisSection {}
