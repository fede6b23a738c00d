//! The `[coupled]` section of a scenario file: the MIIC paper (coupled 2-axis stage, DFDC, MIIC).

use serde::Deserialize;

/// `[coupled]`: the MIIC paper (coupled 2-axis stage, DFDC, MIIC).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoupledSection {}
