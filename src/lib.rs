//! whitted: a CPU Whitted/Hall ray tracer. Embree 4 (FFI) and a native Rust BVH answer the same
//! ray queries behind [`accel::Accel`]; the integrator in [`render`] shades whatever they return.

pub mod accel;
pub mod error;
pub mod geometry;
pub mod job;
pub mod page_buffer;
pub mod render;
pub mod scene;
pub mod tools;

pub use error::{Error, Result};
