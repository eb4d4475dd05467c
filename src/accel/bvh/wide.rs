//! A 4-wide BVH over triangles: binned SAH splits (all three axes, 16 bins) chosen top-down,
//! each node taking up to four children by repeatedly splitting its largest child (as Embree's
//! BVH4 builders do), subtrees built in parallel with rayon, then laid out depth-first with
//! the four children's boxes in SIMD lanes and the triangles packed four to a leaf in BVH order.
//! Traversal tests four boxes at once and visits hit children nearest first.

use super::tri4::{intersect4, ShearedRay, Tri4};
use crate::geometry::triangle::RayShear;
use crate::geometry::{Aabb, Ray};
use glam::{Vec3, Vec4};
use rayon::prelude::*;

const BINS: usize = 16;
/// Triangles per leaf: one `Tri4`.
const LEAF_SIZE: usize = 4;
/// Subtrees with more triangles than this are built on several threads.
const PARALLEL_THRESHOLD: usize = 8192;
/// Past this depth splits are median splits, which bounds the depth and the traversal stack.
const MAX_SAH_DEPTH: usize = 40;
const STACK_SIZE: usize = 256;
/// Child slot flag: the index is a leaf's `Tri4`, not a node.
const LEAF_BIT: u32 = 1 << 31;
const EMPTY: u32 = u32::MAX;

/// Four children's boxes, one per lane, and their indices.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node4 {
    /// `[min_x, min_y, min_z, max_x, max_y, max_z]`.
    bounds: [Vec4; 6],
    children: [u32; 4],
}

pub(crate) struct Bvh4 {
    nodes: Vec<Node4>,
    tris: Vec<Tri4>,
}

#[derive(Clone, Copy)]
struct PrimRef {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

enum BuildNode {
    Leaf { bounds: Aabb, start: usize, count: usize },
    Inner { bounds: Aabb, children: Vec<BuildNode> },
}

impl BuildNode {
    fn bounds(&self) -> Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => *bounds,
        }
    }
}

/// Bounds and centroid bounds of a range, in one pass.
fn range_bounds(refs: &[PrimRef]) -> (Aabb, Aabb) {
    let mut b = Aabb::EMPTY;
    let mut c = Aabb::EMPTY;
    for r in refs {
        b = b.union(&r.bounds);
        c.grow(r.centroid);
    }
    (b, c)
}

/// The best binned-SAH split of `refs`: how many go left after partitioning (now at the front),
/// or `None` when every centroid coincides.
fn sah_partition(refs: &mut [PrimRef], cb: &Aabb) -> Option<usize> {
    let ext = cb.extent();
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        if ext[axis] <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / ext[axis];
        let lo = cb.min[axis];
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for r in refs.iter() {
            let b = (((r.centroid[axis] - lo) * scale) as usize).min(BINS - 1);
            bins[b].0 = bins[b].0.union(&r.bounds);
            bins[b].1 += 1;
        }
        let mut right = [(0.0f32, 0usize); BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in (1..BINS).rev() {
            acc = acc.union(&bins[i].0);
            cnt += bins[i].1;
            right[i] = (acc.area(), cnt);
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in 0..BINS - 1 {
            acc = acc.union(&bins[i].0);
            cnt += bins[i].1;
            let (ra, rc) = right[i + 1];
            if cnt == 0 || rc == 0 {
                continue;
            }
            // Leaves are tested four triangles at a time: cost in units of packets.
            let cost = acc.area() * cnt.div_ceil(LEAF_SIZE) as f32 + ra * rc.div_ceil(LEAF_SIZE) as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let (_, axis, boundary) = best?;
    let scale = BINS as f32 / ext[axis];
    let lo = cb.min[axis];
    let mut i = 0;
    for j in 0..refs.len() {
        if ((((refs[j].centroid[axis] - lo) * scale) as usize).min(BINS - 1)) < boundary {
            refs.swap(i, j);
            i += 1;
        }
    }
    Some(i)
}

/// Splits in the middle by count along the widest centroid axis.
fn median_partition(refs: &mut [PrimRef], cb: &Aabb) -> usize {
    let e = cb.extent();
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = refs.len() / 2;
    refs.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    mid
}

fn split(refs: &mut [PrimRef], cb: &Aabb, depth: usize) -> usize {
    let n = refs.len();
    let mid = if depth >= MAX_SAH_DEPTH { None } else { sah_partition(refs, cb) };
    match mid {
        Some(m) if m > 0 && m < n => m,
        _ => median_partition(refs, cb),
    }
}

fn build_node(refs: &mut [PrimRef], start: usize, depth: usize) -> BuildNode {
    let (bounds, cb) = range_bounds(refs);
    if refs.len() <= LEAF_SIZE {
        return BuildNode::Leaf { bounds, start, count: refs.len() };
    }
    // Up to four parts: keep splitting the part with the largest area that can still be split.
    let mut parts: Vec<(usize, usize, Aabb, Aabb)> = vec![(0, refs.len(), bounds, cb)];
    while parts.len() < 4 {
        let Some(k) = (0..parts.len())
            .filter(|&k| parts[k].1 - parts[k].0 > LEAF_SIZE)
            .max_by(|&a, &b| parts[a].2.area().total_cmp(&parts[b].2.area()))
        else {
            break;
        };
        let (s, e, _, pcb) = parts[k];
        let m = s + split(&mut refs[s..e], &pcb, depth);
        let (lb, lcb) = range_bounds(&refs[s..m]);
        let (rb, rcb) = range_bounds(&refs[m..e]);
        parts[k] = (s, m, lb, lcb);
        parts.push((m, e, rb, rcb));
    }
    parts.sort_by_key(|p| p.0);
    // Disjoint slices for the children.
    let mut slices = Vec::with_capacity(parts.len());
    let mut rest = &mut refs[..];
    let mut offset = 0;
    for &(s, e, _, _) in &parts {
        let (_, tail) = rest.split_at_mut(s - offset);
        let (mine, tail) = tail.split_at_mut(e - s);
        slices.push((mine, start + s));
        rest = tail;
        offset = e;
    }
    let children: Vec<BuildNode> = if refs_len(&slices) > PARALLEL_THRESHOLD {
        slices.into_par_iter().map(|(sl, st)| build_node(sl, st, depth + 1)).collect()
    } else {
        slices.into_iter().map(|(sl, st)| build_node(sl, st, depth + 1)).collect()
    };
    BuildNode::Inner { bounds, children }
}

fn refs_len(slices: &[(&mut [PrimRef], usize)]) -> usize {
    slices.iter().map(|(s, _)| s.len()).sum()
}

impl Bvh4 {
    /// Builds over triangles given as `(vertices, geom_id, prim_id)`.
    pub fn build(tris: Vec<([Vec3; 3], u32, u32)>) -> Bvh4 {
        if tris.is_empty() {
            return Bvh4 { nodes: Vec::new(), tris: Vec::new() };
        }
        let mut refs: Vec<PrimRef> = tris
            .par_iter()
            .enumerate()
            .map(|(i, (v, _, _))| {
                let mut b = Aabb::from_point(v[0]);
                b.grow(v[1]);
                b.grow(v[2]);
                PrimRef { bounds: b, centroid: b.center(), index: i as u32 }
            })
            .collect();
        let root = build_node(&mut refs, 0, 0);
        let root = match root {
            leaf @ BuildNode::Leaf { .. } => BuildNode::Inner { bounds: leaf.bounds(), children: vec![leaf] },
            inner => inner,
        };
        let mut bvh = Bvh4 { nodes: Vec::new(), tris: Vec::with_capacity(tris.len().div_ceil(LEAF_SIZE)) };
        let mut packet = Vec::with_capacity(LEAF_SIZE);
        bvh.flatten(&root, &refs, &tris, &mut packet);
        bvh.nodes.shrink_to_fit();
        bvh.tris.shrink_to_fit();
        bvh
    }

    /// Appends `node` (an inner node) and its subtree; returns its index.
    fn flatten(
        &mut self,
        node: &BuildNode,
        refs: &[PrimRef],
        tris: &[([Vec3; 3], u32, u32)],
        packet: &mut Vec<([Vec3; 3], u32, u32)>,
    ) -> u32 {
        let BuildNode::Inner { children, .. } = node else { unreachable!("flatten is called on inner nodes") };
        let me = self.nodes.len();
        self.nodes.push(Node4 {
            bounds: [
                Vec4::splat(f32::INFINITY),
                Vec4::splat(f32::INFINITY),
                Vec4::splat(f32::INFINITY),
                Vec4::splat(f32::NEG_INFINITY),
                Vec4::splat(f32::NEG_INFINITY),
                Vec4::splat(f32::NEG_INFINITY),
            ],
            children: [EMPTY; 4],
        });
        for (lane, child) in children.iter().enumerate() {
            let b = child.bounds();
            let index = match child {
                BuildNode::Leaf { start, count, .. } => {
                    packet.clear();
                    packet.extend(refs[*start..start + count].iter().map(|r| tris[r.index as usize]));
                    self.tris.push(Tri4::new(packet));
                    LEAF_BIT | (self.tris.len() - 1) as u32
                }
                inner => self.flatten(inner, refs, tris, packet),
            };
            let n = &mut self.nodes[me];
            for axis in 0..3 {
                n.bounds[axis][lane] = b.min[axis];
                n.bounds[3 + axis][lane] = b.max[axis];
            }
            n.children[lane] = index;
        }
        me as u32
    }

    #[cfg(test)]
    pub fn max_leaf_lanes(&self) -> usize {
        self.tris.iter().map(Tri4::lanes).max().unwrap_or(0)
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node4>() + self.tris.capacity() * std::mem::size_of::<Tri4>()
    }
}

/// The per-ray constants of the box test: which of min/max is the near plane per axis, and
/// the origin pre-multiplied by the reciprocal direction.
struct BoxRay {
    near: [usize; 3],
    far: [usize; 3],
    inv: [Vec4; 3],
    org_inv: [Vec4; 3],
}

impl BoxRay {
    fn new(ray: &Ray) -> Self {
        let inv = Aabb::inv_dir(ray.dir);
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            // Negative (or -0.0) directions enter through the max plane.
            let neg = inv[a].is_sign_negative();
            near[a] = if neg { 3 + a } else { a };
            far[a] = if neg { a } else { 3 + a };
        }
        let o = ray.origin;
        BoxRay {
            near,
            far,
            inv: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            org_inv: [Vec4::splat(o.x * inv.x), Vec4::splat(o.y * inv.y), Vec4::splat(o.z * inv.z)],
        }
    }

    /// Entry distances of the four children and the mask of those the ray enters in `[t_min, t_max]`.
    #[inline(always)]
    fn test(&self, n: &Node4, t_min: f32, t_max: f32) -> (Vec4, u32) {
        let b = &n.bounds;
        let tn = |a: usize| b[self.near[a]] * self.inv[a] - self.org_inv[a];
        let tf = |a: usize| b[self.far[a]] * self.inv[a] - self.org_inv[a];
        let near = tn(0).max(tn(1)).max(tn(2).max(Vec4::splat(t_min)));
        let far = tf(0).min(tf(1)).min(tf(2).min(Vec4::splat(t_max)));
        // Widen far by 2 ulps so rounding never culls a hit (robust traversal, Ize 2013).
        let hit = near.cmple(far * (1.0 + 2.0 * f32::EPSILON));
        (near, hit.bitmask())
    }
}

/// The closest triangle hit.
pub(crate) struct TriHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
    pub geom_id: u32,
    pub prim_id: u32,
    /// Unit geometric normal, Embree's winding convention.
    pub ng: Vec3,
}

impl Bvh4 {
    pub fn closest(&self, ray: &Ray, t_min: f32, mut t_max: f32) -> Option<TriHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let br = BoxRay::new(ray);
        let sr = ShearedRay::new(RayShear::new(ray));
        let mut best: Option<(usize, usize, f32, f32)> = None; // (Tri4, lane, u, v)
        let mut stack = [(0u32, 0f32); STACK_SIZE];
        let mut sp = 1;
        stack[0] = (0, t_min);
        while sp > 0 {
            sp -= 1;
            let (mut index, entry) = stack[sp];
            if entry > t_max {
                continue; // entered beyond the closest hit found since it was pushed
            }
            loop {
                if index & LEAF_BIT != 0 {
                    let leaf = (index & !LEAF_BIT) as usize;
                    let (hit, t, u, v) = intersect4(&sr, &self.tris[leaf], t_min, t_max);
                    let mut mask = hit.bitmask();
                    while mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        if t[lane] < t_max {
                            t_max = t[lane];
                            best = Some((leaf, lane, u[lane], v[lane]));
                        }
                    }
                    break;
                }
                let node = &self.nodes[index as usize];
                let (dist, mut mask) = br.test(node, t_min, t_max);
                if mask == 0 {
                    break;
                }
                // Visit the nearest hit child now; push the others far-to-near.
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if mask == 0 {
                    index = node.children[first];
                    continue;
                }
                let mut hits = [(0u32, 0f32); 4];
                hits[0] = (node.children[first], dist[first]);
                let mut n = 1;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    hits[n] = (node.children[lane], dist[lane]);
                    n += 1;
                }
                // Insertion sort by distance, farthest first.
                for i in 1..n {
                    let mut j = i;
                    while j > 0 && hits[j - 1].1 < hits[j].1 {
                        hits.swap(j - 1, j);
                        j -= 1;
                    }
                }
                stack[sp..sp + n - 1].copy_from_slice(&hits[..n - 1]);
                sp += n - 1;
                index = hits[n - 1].0;
            }
        }
        best.map(|(leaf, lane, u, v)| {
            let tri = &self.tris[leaf];
            let [a, b, c] = tri.vertices(lane);
            TriHit {
                t: t_max,
                u,
                v,
                geom_id: tri.geom_id[lane],
                prim_id: tri.prim_id[lane],
                ng: crate::geometry::triangle::normal(a, b, c),
            }
        })
    }

    pub fn any(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let br = BoxRay::new(ray);
        let sr = ShearedRay::new(RayShear::new(ray));
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 1;
        stack[0] = 0;
        while sp > 0 {
            sp -= 1;
            let index = stack[sp];
            if index & LEAF_BIT != 0 {
                let tri = &self.tris[(index & !LEAF_BIT) as usize];
                if intersect4(&sr, tri, t_min, t_max).0.any() {
                    return true;
                }
                continue;
            }
            let node = &self.nodes[index as usize];
            let (_, mut mask) = br.test(node, t_min, t_max);
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                stack[sp] = node.children[lane];
                sp += 1;
            }
        }
        false
    }
}
