//! The bottom layer: what every other layer may use and that names none of them.

pub mod atomic_file;
pub mod float;
pub mod memory;
pub mod random;
