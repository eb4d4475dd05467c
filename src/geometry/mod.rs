//! Rays, hits, bounding boxes and the seed's intersection maths. Both backends call these
//! functions: the native BVH directly, Embree through its user-geometry callbacks.

mod aabb;
mod plane;
mod ray;
mod sphere;
pub mod triangle;

pub use aabb::Aabb;
pub use plane::Plane;
pub use ray::{Hit, Ray};
pub use sphere::Sphere;
