//! Binned SAH construction (Wald 2007): centroids binned along all three axes, the cheapest
//! split taken, subtrees built in parallel with rayon, then flattened depth-first.

use super::{Item, Node, Primitive};
use crate::geometry::Aabb;
use glam::Vec3;

const BINS: usize = 16;
pub(super) const MAX_LEAF: usize = 8;
/// Cost of a traversal step relative to one primitive test.
const TRAVERSAL_COST: f32 = 1.0;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_THRESHOLD: usize = 4096;
/// Past this depth splits are median splits, so depth stays below `MAX_SAH_DEPTH + 32`
/// and traversal's fixed stack (`traverse::STACK_SIZE`) cannot overflow.
pub(super) const MAX_SAH_DEPTH: usize = 64;

#[derive(Clone, Copy)]
struct PrimRef {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

enum Tree {
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        children: Box<(Tree, Tree)>,
        size: usize,
    },
}

impl Tree {
    fn bounds(&self) -> Aabb {
        match self {
            Tree::Leaf { bounds, .. } | Tree::Inner { bounds, .. } => *bounds,
        }
    }

    fn node_count(&self) -> usize {
        match self {
            Tree::Leaf { .. } => 1,
            Tree::Inner { size, .. } => *size,
        }
    }
}

fn item_bounds(item: &Item) -> Aabb {
    match &item.prim {
        Primitive::Triangle([a, b, c]) => {
            let mut bb = Aabb::from_point(*a);
            bb.grow(*b);
            bb.grow(*c);
            bb
        }
        Primitive::Sphere(s) => s.bounds(),
    }
}

/// Builds the flat node array and the items reordered to match it.
pub(super) fn build(items: Vec<Item>) -> (Vec<Node>, Vec<Item>) {
    if items.is_empty() {
        return (Vec::new(), items); // traversal checks for an empty tree
    }
    let mut refs: Vec<PrimRef> = items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let bounds = item_bounds(it);
            PrimRef {
                bounds,
                centroid: bounds.center(),
                index: i as u32,
            }
        })
        .collect();
    let tree = subdivide(&mut refs, 0, 0);
    let mut nodes = Vec::with_capacity(tree.node_count());
    flatten(&tree, &mut nodes);
    let ordered = refs.iter().map(|r| items[r.index as usize]).collect();
    (nodes, ordered)
}

fn flatten(tree: &Tree, nodes: &mut Vec<Node>) {
    let b = tree.bounds();
    match tree {
        Tree::Leaf { start, count, .. } => {
            nodes.push(Node {
                min: b.min,
                offset: *start as u32,
                max: b.max,
                count: *count as u32,
            });
        }
        Tree::Inner { children, .. } => {
            let me = nodes.len();
            nodes.push(Node {
                min: b.min,
                offset: 0,
                max: b.max,
                count: 0,
            });
            flatten(&children.0, nodes);
            nodes[me].offset = nodes.len() as u32;
            flatten(&children.1, nodes);
        }
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: usize,
}

/// Builds the subtree over `refs`, whose first element is at `start` in the final order.
fn subdivide(refs: &mut [PrimRef], start: usize, depth: usize) -> Tree {
    let bounds = refs.iter().fold(Aabb::EMPTY, |b, r| b.union(&r.bounds));
    let n = refs.len();
    if n <= 1 {
        return Tree::Leaf {
            bounds,
            start,
            count: n,
        };
    }
    let cb = refs.iter().fold(Aabb::EMPTY, |b, r| {
        let mut b = b;
        b.grow(r.centroid);
        b
    });
    let ext = cb.extent();

    // Best split over all axes: (cost, axis, bin boundary).
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        if ext[axis] <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / ext[axis];
        let bin_of = |c: Vec3| (((c[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1);
        let mut bins = [Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }; BINS];
        for r in refs.iter() {
            let b = &mut bins[bin_of(r.centroid)];
            b.bounds = b.bounds.union(&r.bounds);
            b.count += 1;
        }
        // Sweep from the right, then from the left.
        let mut right_area = [0.0f32; BINS];
        let mut acc = Aabb::EMPTY;
        let mut cnt = 0;
        let mut right_count = [0usize; BINS];
        for i in (1..BINS).rev() {
            acc = acc.union(&bins[i].bounds);
            cnt += bins[i].count;
            right_area[i] = acc.area();
            right_count[i] = cnt;
        }
        let mut acc = Aabb::EMPTY;
        let mut cnt = 0;
        for i in 0..BINS - 1 {
            acc = acc.union(&bins[i].bounds);
            cnt += bins[i].count;
            if cnt == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = acc.area() * cnt as f32 + right_area[i + 1] * right_count[i + 1] as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i + 1));
            }
        }
    }

    let parent_area = bounds.area().max(f32::MIN_POSITIVE);
    let leaf_cost = n as f32;
    let mid = match best {
        _ if depth >= MAX_SAH_DEPTH => {
            refs.select_nth_unstable_by(n / 2, |a, b| {
                a.centroid[ext.max_position_axis()].total_cmp(&b.centroid[ext.max_position_axis()])
            });
            n / 2
        }
        Some((cost, axis, boundary)) => {
            let split_cost = TRAVERSAL_COST + cost / parent_area;
            if n <= MAX_LEAF && leaf_cost <= split_cost {
                return Tree::Leaf {
                    bounds,
                    start,
                    count: n,
                };
            }
            let scale = BINS as f32 / ext[axis];
            partition(refs, |r| {
                ((((r.centroid[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1)) < boundary
            })
        }
        None => {
            // All centroids coincide: no SAH split exists. Split by count if the leaf is too big.
            if n <= MAX_LEAF {
                return Tree::Leaf {
                    bounds,
                    start,
                    count: n,
                };
            }
            n / 2
        }
    };
    let mid = if mid == 0 || mid == n { n / 2 } else { mid };

    let (left, right) = refs.split_at_mut(mid);
    let (l, r) = if n > PARALLEL_THRESHOLD {
        rayon::join(
            || subdivide(left, start, depth + 1),
            || subdivide(right, start + mid, depth + 1),
        )
    } else {
        (
            subdivide(left, start, depth + 1),
            subdivide(right, start + mid, depth + 1),
        )
    };
    let size = 1 + l.node_count() + r.node_count();
    Tree::Inner {
        bounds,
        children: Box::new((l, r)),
        size,
    }
}

trait LargestAxis {
    fn max_position_axis(&self) -> usize;
}

impl LargestAxis for Vec3 {
    fn max_position_axis(&self) -> usize {
        if self.x >= self.y && self.x >= self.z {
            0
        } else if self.y >= self.z {
            1
        } else {
            2
        }
    }
}

/// In-place partition; returns the number of elements for which `pred` holds (now at the front).
fn partition(refs: &mut [PrimRef], pred: impl Fn(&PrimRef) -> bool) -> usize {
    let mut i = 0;
    for j in 0..refs.len() {
        if pred(&refs[j]) {
            refs.swap(i, j);
            i += 1;
        }
    }
    i
}
