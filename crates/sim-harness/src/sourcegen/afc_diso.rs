//! Generated data of the AFC-DISO paper (diso_plant::presets::afc_diso, afc-core's test data), from its scenario file.
