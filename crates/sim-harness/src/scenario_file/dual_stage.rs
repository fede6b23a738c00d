//! The `[dual_stage]` section of a scenario file: the DCF paper (linear motor + piezo, 2-DOF DCF, PTOS).

use serde::Deserialize;

/// `[dual_stage]`: the DCF paper (linear motor + piezo, 2-DOF DCF, PTOS).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DualStageSection {}
