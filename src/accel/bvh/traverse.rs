//! Stack-based, front-to-back traversal: the nearer child first, subtrees beyond the closest
//! hit skipped, and an early exit for `occluded`.

use super::{BinaryBvh, Item, Node, Primitive};
use crate::geometry::triangle::{self, RayShear};
use crate::geometry::{Hit, Ray};
use glam::Vec3;
use std::cell::OnceCell;

/// Enough for any tree `build` makes (depth < `MAX_SAH_DEPTH + 32`).
const STACK_SIZE: usize = 128;

#[inline(always)]
fn node_hit(n: &Node, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
    crate::geometry::Aabb::new(n.min, n.max).hit(origin, inv, t_min, t_max)
}

/// One primitive test: `(t, u, v)`. `shear` is set up on first use: the tree usually holds
/// only spheres, which do not need it.
#[inline(always)]
fn test(item: &Item, ray: &Ray, shear: &OnceCell<RayShear>, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    match &item.prim {
        Primitive::Triangle([a, b, c]) => {
            triangle::intersect(shear.get_or_init(|| RayShear::new(ray)), *a, *b, *c, t_min, t_max)
        }
        Primitive::Sphere(s) => s.intersect(ray, t_min, t_max).map(|t| (t, 0.0, 0.0)),
    }
}

impl BinaryBvh {
    /// The closest hit among the binary tree's items: `(t, item, u, v)`.
    pub(super) fn closest_item(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, usize, f32, f32)> {
        if self.nodes.is_empty() {
            return None; // no per-ray set-up for scenes without spheres
        }
        let mut best_t = t_max;
        let mut best: Option<(usize, f32, f32)> = None;

        let shear = OnceCell::new();
        let inv = crate::geometry::Aabb::inv_dir(ray.dir);
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0;
        let mut node = 0usize;
        if node_hit(&self.nodes[0], ray.origin, inv, t_min, best_t).is_some() {
            loop {
                let n = &self.nodes[node];
                if n.count > 0 {
                    let start = n.offset as usize;
                    for i in start..start + n.count as usize {
                        if let Some((t, u, v)) = test(&self.items[i], ray, &shear, t_min, best_t) {
                            best_t = t;
                            best = Some((i, u, v));
                        }
                    }
                } else {
                    let (l, r) = (node + 1, n.offset as usize);
                    let tl = node_hit(&self.nodes[l], ray.origin, inv, t_min, best_t);
                    let tr = node_hit(&self.nodes[r], ray.origin, inv, t_min, best_t);
                    match (tl, tr) {
                        (Some(a), Some(b)) => {
                            let (near, far) = if a <= b { (l, r) } else { (r, l) };
                            stack[sp] = far as u32;
                            sp += 1;
                            node = near;
                            continue;
                        }
                        (Some(_), None) => {
                            node = l;
                            continue;
                        }
                        (None, Some(_)) => {
                            node = r;
                            continue;
                        }
                        (None, None) => {}
                    }
                }
                // Pop the next subtree that is still nearer than the closest hit.
                loop {
                    if sp == 0 {
                        return best.map(|(i, u, v)| (best_t, i, u, v));
                    }
                    sp -= 1;
                    let cand = stack[sp] as usize;
                    if node_hit(&self.nodes[cand], ray.origin, inv, t_min, best_t).is_some() {
                        node = cand;
                        break;
                    }
                }
            }
        }
        best.map(|(i, u, v)| (best_t, i, u, v))
    }

    /// The `Hit` for item `i` hit at `t`.
    pub(super) fn item_hit(&self, ray: &Ray, t: f32, i: usize, u: f32, v: f32) -> Hit {
        let item = &self.items[i];
        let ng = match &item.prim {
            Primitive::Triangle([a, b, c]) => triangle::normal(*a, *b, *c),
            Primitive::Sphere(s) => s.normal_at(ray.at(t)).normalize(),
        };
        Hit {
            t,
            geom_id: item.geom_id,
            prim_id: item.prim_id,
            u,
            v,
            ng,
        }
    }

    pub(super) fn any_item(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let shear = OnceCell::new();
        let inv = crate::geometry::Aabb::inv_dir(ray.dir);
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0;
        if node_hit(&self.nodes[0], ray.origin, inv, t_min, t_max).is_none() {
            return false;
        }
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                let start = n.offset as usize;
                if self.items[start..start + n.count as usize]
                    .iter()
                    .any(|it| test(it, ray, &shear, t_min, t_max).is_some())
                {
                    return true;
                }
            } else {
                let (l, r) = (node + 1, n.offset as usize);
                let hl = node_hit(&self.nodes[l], ray.origin, inv, t_min, t_max).is_some();
                let hr = node_hit(&self.nodes[r], ray.origin, inv, t_min, t_max).is_some();
                match (hl, hr) {
                    (true, true) => {
                        stack[sp] = r as u32;
                        sp += 1;
                        node = l;
                        continue;
                    }
                    (true, false) => {
                        node = l;
                        continue;
                    }
                    (false, true) => {
                        node = r;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if sp == 0 {
                return false;
            }
            sp -= 1;
            node = stack[sp] as usize;
        }
    }
}
