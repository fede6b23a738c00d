//! The stages a scenario section describes, designed and simulated independently of any
//! paper: [`coupled`] (a `[coupled]` 2-axis stage with feedback, DFDC and MIIC) and
//! [`hysteresis`] (a `[hysteresis]` piezo stage with feed-forward compensation).
//!
//! Layering: these modules read the schema ([`crate::scenario_file`]) and the simulator
//! ([`crate::sim`]); `sections` (`run`/`export` of a section) and the papers' reproductions
//! (`scenarios`) import them, never the other way round (enforced by the `layering` test).

pub mod coupled;
pub mod hysteresis;
