//! Generated data of the MIIC paper (diso_plant::presets::miic), from its scenario file.
