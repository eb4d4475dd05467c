//! Field indices of Embree's SOA ray and hit packets (`RTCRayHitN`, `RTCHitN`): field `k` of
//! ray `i` is the 4-byte word at index `k·N + i`. For `N = 1` the layout is the single-ray
//! struct's, so the indices are that struct's field offsets in words, taken once here with
//! `offset_of!` from the bindings rather than written out by hand.

use super::sys::{RTCHit, RTCRayHit};
use std::mem::offset_of;

/// A byte offset in 4-byte words.
const fn word(bytes: usize) -> usize {
    bytes / 4
}

/// In a ray-and-hit packet (`RTCRayHitN`).
pub mod ray_hit {
    use super::*;
    pub const ORG_X: usize = word(offset_of!(RTCRayHit, ray.org_x));
    pub const TNEAR: usize = word(offset_of!(RTCRayHit, ray.tnear));
    pub const DIR_X: usize = word(offset_of!(RTCRayHit, ray.dir_x));
    pub const TFAR: usize = word(offset_of!(RTCRayHit, ray.tfar));
    pub const NG_X: usize = word(offset_of!(RTCRayHit, hit.Ng_x));
    pub const HIT_U: usize = word(offset_of!(RTCRayHit, hit.u));
    pub const HIT_V: usize = word(offset_of!(RTCRayHit, hit.v));
    pub const PRIM_ID: usize = word(offset_of!(RTCRayHit, hit.primID));
    pub const GEOM_ID: usize = word(offset_of!(RTCRayHit, hit.geomID));
    pub const INST_ID: usize = word(offset_of!(RTCRayHit, hit.instID));
}

/// In a hit packet alone (`RTCHitN`, what filter functions get).
pub mod hit {
    use super::*;
    pub const HIT_U: usize = word(offset_of!(RTCHit, u));
    pub const HIT_V: usize = word(offset_of!(RTCHit, v));
    pub const PRIM_ID: usize = word(offset_of!(RTCHit, primID));
    pub const INST_ID: usize = word(offset_of!(RTCHit, instID));
}

// The layout Embree 4 documents (rtcore_ray.h): a binding that differs fails to compile.
const _: () = assert!(
    ray_hit::ORG_X == 0
        && ray_hit::TNEAR == 3
        && ray_hit::DIR_X == 4
        && ray_hit::TFAR == 8
        && ray_hit::NG_X == 12
        && ray_hit::HIT_U == 15
        && ray_hit::HIT_V == 16
        && ray_hit::PRIM_ID == 17
        && ray_hit::GEOM_ID == 18
        && ray_hit::INST_ID == 19
);
const _: () = assert!(hit::HIT_U == 3 && hit::HIT_V == 4 && hit::PRIM_ID == 5 && hit::INST_ID == 7);
