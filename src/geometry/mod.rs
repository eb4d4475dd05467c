//! Rays, hits, bounding boxes and the course notes' intersection maths. Both backends call these
//! functions: the native BVH directly, Embree through its user-geometry callbacks.

mod aabb;
mod differential;
mod offset;
mod plane;
mod ray;
mod sphere;
pub(crate) mod triangle;

pub use aabb::{gamma, Aabb, SLAB_SLACK};
pub use differential::Differential;
pub use offset::{ErrorBoundedPoint, SHADOW_EPSILON};
pub use plane::Plane;
pub use ray::{Hit, Ray};
pub use sphere::Sphere;
