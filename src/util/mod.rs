//! The bottom layer: what every other layer may use and that names none of them.

pub mod random;
