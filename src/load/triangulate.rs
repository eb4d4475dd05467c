//! Polygons to triangles: a fan where the polygon is convex (what every OBJ reader does, and
//! right there), ear clipping where it is not (a fan would cover the notch and leave holes).

use glam::{Vec2, Vec3};

/// Triangles covering the polygon with corners `p` (in order), as triples of corner numbers
/// wound as the polygon is, appended to `out`.
pub fn triangulate(p: &[Vec3], out: &mut Vec<[u32; 3]>) {
    let n = p.len();
    let fan = |out: &mut Vec<[u32; 3]>| out.extend((1..n as u32 - 1).map(|k| [0, k, k + 1]));
    if n == 3 {
        out.push([0, 1, 2]);
        return;
    }
    // Newell's normal, then the polygon in the plane of its two other axes, counter-clockwise.
    let mut normal = Vec3::ZERO;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        normal += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let abs = normal.abs();
    if abs.max_element().is_nan() || abs.max_element() <= 0.0 {
        return fan(out);
    }
    let (axis, sign) = if abs.x >= abs.y && abs.x >= abs.z {
        (0, normal.x)
    } else if abs.y >= abs.z {
        (1, normal.y)
    } else {
        (2, normal.z)
    };
    let flat: Vec<Vec2> = p
        .iter()
        .map(|q| {
            let v = match axis {
                0 => Vec2::new(q.y, q.z),
                1 => Vec2::new(q.z, q.x),
                _ => Vec2::new(q.x, q.y),
            };
            if sign < 0.0 {
                Vec2::new(v.y, v.x)
            } else {
                v
            }
        })
        .collect();
    let scale = flat.iter().fold(0f32, |m, q| m.max(q.abs().max_element()));
    let tolerance = 8.0 * f32::EPSILON * scale;
    if (0..n).all(|i| !right_turn(flat[i], flat[(i + 1) % n], flat[(i + 2) % n], tolerance)) {
        return fan(out);
    }
    ear_clip(&flat, tolerance, out);
}

/// Whether the path `a`, `b`, `c` turns right (clockwise) by more than the rounding error of its
/// cross product: `tolerance` (a few units of f32 rounding of the coordinates' magnitude) times
/// the edges' lengths. Many-sided polygons (the caps of cylinders, discs) have turns far below
/// that error, which gives their signs at random; they count as convex.
fn right_turn(a: Vec2, b: Vec2, c: Vec2, tolerance: f32) -> bool {
    let (u, v) = (b - a, c - b);
    u.perp_dot(v) + tolerance * (u.length() + v.length()) < 0.0
}

/// Containment tests the ear clipping may make before it fans what is left of a polygon (a few
/// seconds' work): ear clipping is quadratic in the worst case, and a polygon of hundreds of
/// thousands of concave corners must not stall the load.
const EAR_CLIP_BUDGET: u64 = 1 << 28;

/// Ear clipping of a counter-clockwise polygon. The corners left are a ring (`prev`/`next`),
/// the search for the next ear goes on from the last one, and only concave corners can lie
/// inside an ear (Eberly, "Triangulation by ear clipping"), so each candidate is tested against
/// those near it alone (concave beyond rounding, see [`right_turn`], filed in a grid), where
/// testing every corner against every other was n³. Corners repeated at the
/// same place (the bridge exporters cut to join a hole to the outline) do not block an ear. If
/// no ear is found (a self-intersecting polygon), a convex corner is clipped anyway; with none
/// left, or past [`EAR_CLIP_BUDGET`], the rest is fanned.
fn ear_clip(flat: &[Vec2], tolerance: f32, out: &mut Vec<[u32; 3]>) {
    let n = flat.len();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let cross = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp_dot(c - a);
    let inside = |q: Vec2, a: Vec2, b: Vec2, c: Vec2| {
        q != a && q != b && q != c && cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0
    };
    let convex = |i: usize, prev: &[usize], next: &[usize]| cross(flat[prev[i]], flat[i], flat[next[i]]) > 0.0;
    // Concave beyond rounding: only these can block an ear. Corners whose turn is within
    // rounding of straight are neither ear tips nor in the way.
    let concave =
        |i: usize, prev: &[usize], next: &[usize]| right_turn(flat[prev[i]], flat[i], flat[next[i]], tolerance);
    // The concave corners, flagged, and filed in a grid over the polygon (an ear is tested
    // against those in the cells its box covers; entries of corners turned convex stay behind,
    // skipped by their flag).
    let mut is_concave: Vec<bool> = (0..n).map(|i| concave(i, &prev, &next)).collect();
    let mut concave_left = is_concave.iter().filter(|&&c| c).count();
    let mut grid = Grid::new(flat, (0..n).filter(|&i| is_concave[i]));
    let mut budget = EAR_CLIP_BUDGET;
    let (mut left, mut i, mut misses) = (n, 0, 0);
    // With no concave corner left, what is left is convex: the fan below.
    while left > 3 && concave_left > 0 {
        let (a, c) = (prev[i], next[i]);
        let tip = convex(i, &prev, &next);
        if !is_concave[i] && concave(i, &prev, &next) {
            // (Only a self-intersecting polygon turns a convex corner concave.)
            is_concave[i] = true;
            concave_left += 1;
            grid.insert(flat, i);
        }
        let ear = tip && {
            let (pa, pb, pc) = (flat[a], flat[i], flat[c]);
            !grid.any_in(pa.min(pb).min(pc), pa.max(pb).max(pc), &mut budget, |j| {
                is_concave[j] && j != a && j != c && inside(flat[j], pa, pb, pc)
            })
        };
        if budget == 0 {
            break;
        }
        let clip = if ear {
            Some(i)
        } else {
            misses += 1;
            if misses < left {
                i = c;
                continue;
            }
            // A whole turn without an ear: the first convex corner, if any.
            let mut k = i;
            (0..left).find_map(|_| {
                let found = convex(k, &prev, &next).then_some(k);
                k = next[k];
                found
            })
        };
        let Some(b) = clip else { break };
        let (a, c) = (prev[b], next[b]);
        out.push([a as u32, b as u32, c as u32]);
        next[a] = c;
        prev[c] = a;
        left -= 1;
        // Clipping changes the turn only at the two neighbours; a corner once convex stays so.
        for j in [a, c] {
            if is_concave[j] && !concave(j, &prev, &next) {
                is_concave[j] = false;
                concave_left -= 1;
            }
        }
        (i, misses) = (c, 0);
    }
    // What is left, fanned from any corner of the ring.
    let mut ring = Vec::with_capacity(left);
    let mut k = i;
    for _ in 0..left {
        ring.push(k as u32);
        k = next[k];
    }
    out.extend((1..ring.len().saturating_sub(1)).map(|k| [ring[0], ring[k], ring[k + 1]]));
}

/// Corner numbers filed by position in a uniform grid of about one cell per corner.
struct Grid {
    lo: Vec2,
    /// Cells per unit of length, along each axis.
    scale: Vec2,
    size: [usize; 2],
    cells: Vec<Vec<usize>>,
}

impl Grid {
    fn new(flat: &[Vec2], corners: impl Iterator<Item = usize> + Clone) -> Grid {
        let (lo, hi) = corners
            .clone()
            .fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(lo, hi), i| {
                (lo.min(flat[i]), hi.max(flat[i]))
            });
        let count = corners.clone().count().clamp(1, 1 << 20) as f32;
        let extent = (hi - lo).max(Vec2::splat(f32::MIN_POSITIVE));
        // Square cells, about `count` of them.
        let side = (extent.x * extent.y / count).sqrt().max(extent.max_element() / count);
        let size = [
            ((extent.x / side).ceil() as usize).clamp(1, 1 << 10),
            ((extent.y / side).ceil() as usize).clamp(1, 1 << 10),
        ];
        let mut grid = Grid {
            lo: if lo.is_finite() { lo } else { Vec2::ZERO },
            scale: Vec2::new(size[0] as f32, size[1] as f32) / extent,
            size,
            cells: vec![Vec::new(); size[0] * size[1]],
        };
        for i in corners {
            grid.insert(flat, i);
        }
        grid
    }

    /// The cell coordinates of `p`, clamped to the grid.
    fn cell(&self, p: Vec2) -> [usize; 2] {
        let c = ((p - self.lo) * self.scale).max(Vec2::ZERO);
        [
            (c.x as usize).min(self.size[0] - 1),
            (c.y as usize).min(self.size[1] - 1),
        ]
    }

    fn insert(&mut self, flat: &[Vec2], i: usize) {
        let [x, y] = self.cell(flat[i]);
        self.cells[y * self.size[0] + x].push(i);
    }

    /// Whether `test` holds for a corner filed in the cells the box `lo..hi` covers; each
    /// corner and cell looked at is taken from `budget`.
    fn any_in(&self, lo: Vec2, hi: Vec2, budget: &mut u64, mut test: impl FnMut(usize) -> bool) -> bool {
        let ([x0, y0], [x1, y1]) = (self.cell(lo), self.cell(hi));
        for y in y0..=y1 {
            for cell in &self.cells[y * self.size[0] + x0..=y * self.size[0] + x1] {
                *budget = budget.saturating_sub(cell.len() as u64 + 1);
                if cell.iter().any(|&j| test(j)) {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(p: &[Vec3], tris: &[[u32; 3]]) -> f32 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| p[i as usize]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum()
    }

    #[test]
    fn convex_polygons_fan_and_concave_ones_keep_their_area() {
        let square: Vec<Vec3> = [(0., 0.), (1., 0.), (1., 1.), (0., 1.)]
            .map(|(x, y)| Vec3::new(x, y, 0.))
            .to_vec();
        let mut t = Vec::new();
        triangulate(&square, &mut t);
        assert_eq!(t, [[0, 1, 2], [0, 2, 3]]);
        // An L (area 3) and an arrow whose notch is at corner 0's neighbour: a fan from 0 would
        // cover the notch.
        let l: Vec<Vec3> = [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]
            .map(|(x, y)| Vec3::new(x, y, 0.))
            .to_vec();
        let arrow: Vec<Vec3> = [(0., 0.), (1., 0.5), (2., 0.), (1., 2.)]
            .map(|(x, y)| Vec3::new(x, y, 0.))
            .to_vec();
        for (poly, want) in [(l, 3.0), (arrow, 1.5)] {
            let mut t = Vec::new();
            triangulate(&poly, &mut t);
            assert_eq!(t.len(), poly.len() - 2);
            assert!((area(&poly, &t) - want).abs() < 1e-6, "{t:?}");
            // Every triangle is wound as the polygon (positive area).
            for tri in &t {
                assert!(area(&poly, std::slice::from_ref(tri)) > 0.0);
            }
        }
        // Clockwise and in another plane: the same rules.
        let cw: Vec<Vec3> = [(0., 0.), (0., 2.), (1., 2.), (1., 1.), (2., 1.), (2., 0.)]
            .map(|(x, y)| Vec3::new(x, 0.0, y))
            .to_vec();
        let mut t = Vec::new();
        triangulate(&cw, &mut t);
        let a: f32 = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| cw[i as usize]);
                (b - a).cross(c - a).length() / 2.0
            })
            .sum();
        assert!((a - 3.0).abs() < 1e-6);
    }

    /// Polygons of many corners take a moment, not the quadratic (or cubic) time of testing
    /// every corner against every other: a disc of 200,000 corners, whose turns are below
    /// f32's rounding (a fan), and a star of 40,000 concave corners (ear clipping), both
    /// covering their areas with triangles wound as they are.
    #[test]
    fn many_sided_polygons_are_triangulated_quickly() {
        let disc: Vec<Vec3> = (0..200_000)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 200_000.0;
                Vec3::new(a.cos() as f32, a.sin() as f32, 0.0)
            })
            .collect();
        let star: Vec<Vec3> = (0..80_000)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 80_000.0;
                let r = if k % 2 == 0 { 1.0 } else { 0.999 };
                Vec3::new((r * a.cos()) as f32, (r * a.sin()) as f32, 0.0)
            })
            .collect();
        for poly in [disc, star] {
            // The shoelace formula's area.
            let n = poly.len();
            let want: f64 = (0..n)
                .map(|k| {
                    let (a, b) = (poly[k].as_dvec3(), poly[(k + 1) % n].as_dvec3());
                    (a.x * b.y - a.y * b.x) / 2.0
                })
                .sum();
            let mut t = Vec::new();
            triangulate(&poly, &mut t);
            assert_eq!(t.len(), n - 2);
            let areas: Vec<f64> = t
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| poly[i as usize].as_dvec3());
                    (b - a).cross(c - a).z / 2.0
                })
                .collect();
            // Wound as the polygon, up to the disc's f32 rounding (its corners are off the
            // circle by more than the circle bulges between them); a fan over the star's
            // notches would wind some backwards by up to 1e-4.
            let least = areas.iter().copied().fold(f64::MAX, f64::min);
            assert!(least > -1e-9, "{n} corners: a triangle of area {least}");
            let got: f64 = areas.iter().sum();
            assert!((got - want).abs() < 1e-4, "{n} corners: area {got}, want {want}");
        }
    }
}
