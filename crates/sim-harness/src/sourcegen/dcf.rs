//! Generated data of the DCF paper (the dcf crate's paper design constants), from its scenario file.
