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
    let turn = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp_dot(c - b);
    if (0..n).all(|i| turn(flat[i], flat[(i + 1) % n], flat[(i + 2) % n]) >= 0.0) {
        return fan(out);
    }
    ear_clip(&flat, out);
}

/// Ear clipping of a counter-clockwise polygon (O(n²); polygons in OBJ files are small).
/// Corners repeated at the same place (the bridge exporters cut to join a hole to the outline)
/// do not block an ear. If no ear is found (a self-intersecting polygon), a convex corner is
/// clipped anyway; with none left, the rest is fanned.
fn ear_clip(flat: &[Vec2], out: &mut Vec<[u32; 3]>) {
    let mut left: Vec<u32> = (0..flat.len() as u32).collect();
    let cross = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp_dot(c - a);
    let inside = |q: Vec2, a: Vec2, b: Vec2, c: Vec2| {
        q != a && q != b && q != c && cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0
    };
    while left.len() > 3 {
        let m = left.len();
        let corner = |i: usize| {
            let (ia, ib, ic) = (left[(i + m - 1) % m], left[i], left[(i + 1) % m]);
            (ia, ib, ic, flat[ia as usize], flat[ib as usize], flat[ic as usize])
        };
        let convex = |i: usize| {
            let (_, _, _, a, b, c) = corner(i);
            cross(a, b, c) > 0.0
        };
        let ear = (0..m)
            .find(|&i| {
                let (ia, ib, ic, a, b, c) = corner(i);
                convex(i)
                    && left
                        .iter()
                        .filter(|&&j| j != ia && j != ib && j != ic)
                        .all(|&j| !inside(flat[j as usize], a, b, c))
            })
            .or_else(|| (0..m).find(|&i| convex(i)));
        let Some(i) = ear else { break };
        let (ia, ib, ic, ..) = corner(i);
        out.push([ia, ib, ic]);
        left.remove(i);
    }
    out.extend((1..left.len() - 1).map(|k| [left[0], left[k], left[k + 1]]));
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
}
