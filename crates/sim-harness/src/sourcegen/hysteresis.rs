//! Generated data of the hysteresis paper (hysteresis::TABLE_I), from its scenario file.
