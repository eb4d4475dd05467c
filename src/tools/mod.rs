//! The library side of the tools around the renderer: comparing the backends (`validate`),
//! timing them (`bench`) and making test meshes and skies (`generate`).

pub mod bench;
pub mod cutout;
pub mod forest;
pub mod generate;
pub mod sky;
pub mod validate;
