//! Frequency-domain analysis of discrete loops (design time).
