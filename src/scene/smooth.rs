//! Vertex normals for meshes that come without them but ask to be smooth: OBJ smoothing groups
//! (`s 1`, what 3ds Max, Maya and old archives write instead of `vn`) and PLY's `smooth = true`.
//! A vertex of a face in smoothing group `g` gets the area-weighted mean of the normals of the
//! group's faces at that position; faces of group 0 (`s off`, `s 0`) stay flat. Positions count
//! as shared when their coordinates are equal, whether or not the file shares their index.

use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// A run of consecutive triangles in one smoothing group (0: flat).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SmoothRun {
    /// How many triangles.
    pub triangles: u32,
    /// The group (`s N`); 0 is `s off`.
    pub group: u32,
}

/// Appends `triangles` of `group` to `runs`, merging it with the last run of the same group.
pub fn push_run(runs: &mut Vec<SmoothRun>, triangles: u32, group: u32) {
    if triangles == 0 {
        return;
    }
    match runs.last_mut() {
        Some(last) if last.group == group => last.triangles += triangles,
        _ => runs.push(SmoothRun { triangles, group }),
    }
}

/// Whether `runs` smooth anything.
pub fn any_smooth(runs: &[SmoothRun]) -> bool {
    runs.iter().any(|r| r.group != 0)
}

/// What smoothing gives a mesh.
pub enum Smoothed {
    /// One unit normal (flat `xyz`) for each of its vertices, which stay as they are.
    Normals(Vec<f32>),
    /// New arrays, some vertices split between groups or flat faces.
    Split(SplitMesh),
}

/// A smoothed mesh's new arrays: flat `xyz` positions and normals, three indices a triangle.
pub struct SplitMesh {
    /// Positions.
    pub positions: Vec<f32>,
    /// One unit normal a vertex.
    pub normals: Vec<f32>,
    /// The triangles.
    pub indices: Vec<u32>,
    /// Flat `uv` per vertex, or empty when the input had none.
    pub uvs: Vec<f32>,
}

/// The normals of `positions`/`indices` (flat arrays) smoothed by `runs`, which cover the
/// triangles in order (triangles past their end are flat). When one group covers every
/// triangle the vertices stay as they are and only normals are added; otherwise a vertex used
/// by several groups, or by a flat face, is split into one per group (and one per flat face).
/// `uvs`: flat texture coordinates per vertex, or empty. `None`: nothing to smooth.
pub fn smooth_normals(positions: &[f32], uvs: &[f32], indices: &[u32], runs: &[SmoothRun]) -> Option<Smoothed> {
    if !any_smooth(runs) {
        return None;
    }
    let n_tris = indices.len() / 3;
    let covered: usize = runs.iter().map(|r| r.triangles as usize).sum();
    let weld = weld(positions);
    if runs.len() == 1 && covered >= n_tris {
        let sums = accumulate(positions, indices, &weld);
        let mut per_vertex = vec![0.0f32; positions.len()];
        per_vertex
            .par_chunks_mut(3)
            .zip(weld.id.par_iter())
            .for_each(|(n, &id)| {
                n.copy_from_slice(&unit(sums[id as usize]));
            });
        return Some(Smoothed::Normals(per_vertex));
    }
    Some(Smoothed::Split(split_by_group(positions, uvs, indices, runs, &weld)))
}

/// Each vertex's welded id: the first vertex (in the mesh's order) with the same coordinates
/// (`-0` equal to `0`). Ids in the mesh's own order keep the sums below as local in memory as
/// the mesh is.
struct Weld {
    id: Vec<u32>,
}

fn weld(positions: &[f32]) -> Weld {
    let n = positions.len() / 3;
    // `+ 0.0` makes −0 into +0, so the two compare equal as bits.
    let key = |v: usize| -> [u32; 3] { std::array::from_fn(|k| (positions[3 * v + k] + 0.0).to_bits()) };
    // A 32-bit hash of the coordinates, then the vertex: equal positions sort together, the
    // first one first, in half the bytes the coordinates would take. Runs of one hash are
    // checked coordinate by coordinate, so collisions merge nothing.
    let mut order: Vec<u64> = (0..n)
        .into_par_iter()
        .map(|v| (mix(key(v)) >> 32) << 32 | v as u64)
        .collect();
    order.par_sort_unstable();
    let same_hash = |k: usize| k > 0 && order[k] >> 32 == order[k - 1] >> 32;
    let repeats: Vec<(u32, u32)> = (1..n)
        .into_par_iter()
        .filter(|&k| same_hash(k))
        .filter_map(|k| {
            let v = order[k] as u32;
            let mut start = k - 1;
            while same_hash(start) {
                start -= 1;
            }
            (start..k)
                .map(|j| order[j] as u32)
                .find(|&u| key(u as usize) == key(v as usize))
                .map(|u| (v, u))
        })
        .collect();
    let mut id: Vec<u32> = (0..n as u32).into_par_iter().collect();
    // Ascending, so a vertex's first is settled before it is copied on.
    for (v, u) in repeats {
        id[v as usize] = id[u as usize];
    }
    Weld { id }
}

/// A 64-bit hash of three words (a multiply-xorshift mix; the keys are float bits, which only
/// need spreading, not protection from adversaries).
#[inline]
fn mix(k: [u32; 3]) -> u64 {
    let a = (k[0] as u64 | (k[1] as u64) << 32).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let b = (k[2] as u64 ^ a.rotate_left(29)).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    b ^ (b >> 31)
}

/// The unnormalised normal of triangle `t`: twice its area along its unit normal.
#[inline]
fn face_normal(positions: &[f32], indices: &[u32], t: usize) -> Vec3 {
    let p = |k: usize| {
        let v = 3 * indices[3 * t + k] as usize;
        Vec3::new(positions[v], positions[v + 1], positions[v + 2])
    };
    let a = p(0);
    (p(1) - a).cross(p(2) - a)
}

/// The sum of the face normals at each welded position, over all triangles: each thread sums
/// its share of the triangles into an array of its own, and the arrays are added.
fn accumulate(positions: &[f32], indices: &[u32], weld: &Weld) -> Vec<Vec3> {
    let (n_tris, slots) = (indices.len() / 3, positions.len() / 3);
    let parts = rayon::current_num_threads().clamp(1, 8);
    let per = n_tris.div_ceil(parts).max(1);
    let mut sums: Vec<Vec<Vec3>> = (0..parts)
        .into_par_iter()
        .map(|p| {
            let mut sum = vec![Vec3::ZERO; slots];
            for t in p * per..((p + 1) * per).min(n_tris) {
                let n = face_normal(positions, indices, t);
                for &v in &indices[3 * t..3 * t + 3] {
                    sum[weld.id[v as usize] as usize] += n;
                }
            }
            sum
        })
        .collect();
    let mut total = sums.swap_remove(0);
    for other in sums {
        total.par_iter_mut().zip(other.par_iter()).for_each(|(a, b)| *a += *b);
    }
    total
}

/// A unit vector along `n` (zero where the faces around cancel out).
#[inline]
fn unit(n: Vec3) -> [f32; 3] {
    n.normalize_or_zero().to_array()
}

/// The general case: one vertex per (position, group) for smoothed faces, three of their own
/// for each flat face.
fn split_by_group(positions: &[f32], uvs: &[f32], indices: &[u32], runs: &[SmoothRun], weld: &Weld) -> SplitMesh {
    let n_tris = indices.len() / 3;
    let mut group_of = Vec::with_capacity(n_tris);
    for r in runs {
        group_of.extend(std::iter::repeat_n(r.group, r.triangles as usize));
    }
    group_of.resize(n_tris, 0);
    // Sums per (welded position, group).
    let mut sums: HashMap<(u32, u32), Vec3> = HashMap::new();
    for (t, &g) in group_of.iter().enumerate() {
        if g == 0 {
            continue;
        }
        let n = face_normal(positions, indices, t);
        for &v in &indices[3 * t..3 * t + 3] {
            *sums.entry((weld.id[v as usize], g)).or_default() += n;
        }
    }
    let mut out = SplitMesh {
        positions: Vec::with_capacity(positions.len()),
        normals: Vec::with_capacity(positions.len()),
        indices: Vec::with_capacity(indices.len()),
        uvs: Vec::with_capacity(uvs.len()),
    };
    let mut made: HashMap<(u32, u32), u32> = HashMap::new();
    let add = |out: &mut SplitMesh, v: usize, n: [f32; 3]| -> u32 {
        out.positions.extend_from_slice(&positions[3 * v..3 * v + 3]);
        out.normals.extend_from_slice(&n);
        if !uvs.is_empty() {
            out.uvs.extend_from_slice(&uvs[2 * v..2 * v + 2]);
        }
        (out.positions.len() / 3 - 1) as u32
    };
    for (t, &g) in group_of.iter().enumerate() {
        let flat = (g == 0).then(|| unit(face_normal(positions, indices, t)));
        for k in 0..3 {
            let v = indices[3 * t + k] as usize;
            let id = match flat {
                Some(n) => add(&mut out, v, n),
                None => match made.get(&(v as u32, g)) {
                    Some(&id) => id,
                    None => {
                        let id = add(&mut out, v, unit(sums[&(weld.id[v], g)]));
                        made.insert((v as u32, g), id);
                        id
                    }
                },
            };
            out.indices.push(id);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(triangles: u32, group: u32) -> SmoothRun {
        SmoothRun { triangles, group }
    }

    /// The arrays of a smoothing of `p`/`i` (given back as they were when only normals change).
    fn smoothed(p: &[f32], i: &[u32], runs: &[SmoothRun]) -> Option<SplitMesh> {
        Some(match smooth_normals(p, &[], i, runs)? {
            Smoothed::Normals(normals) => SplitMesh {
                positions: p.to_vec(),
                normals,
                indices: i.to_vec(),
                uvs: Vec::new(),
            },
            Smoothed::Split(s) => s,
        })
    }

    /// Two triangles folded along a shared edge at 90°: a smooth group averages them there by
    /// area, and the vertices off the edge keep their own face's normal.
    #[test]
    fn a_fold_is_averaged_by_area_at_its_shared_edge() {
        // Triangle A in z = 0 (area 1, normal +z), triangle B in x = 0 (area 2, normal +x).
        let p = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 4.0f32];
        let i = [0, 2, 1, 0, 1, 3];
        let s = smoothed(&p, &i, &[run(2, 1)]).unwrap();
        assert_eq!(s.indices, i);
        let n = |v: usize| [s.normals[3 * v], s.normals[3 * v + 1], s.normals[3 * v + 2]];
        let w = (1.0f32 + 4.0).sqrt();
        assert_eq!(n(2), [0.0, 0.0, 1.0]);
        assert_eq!(n(3), [1.0, 0.0, 0.0]);
        for v in [0, 1] {
            let got = n(v);
            let want = [2.0 / w, 0.0, 1.0 / w];
            assert!((0..3).all(|c| (got[c] - want[c]).abs() < 1e-6), "{got:?}");
        }
    }

    /// Positions equal in coordinates but not in index are one position; faces of another
    /// group or flat faces do not join in.
    #[test]
    fn equal_coordinates_weld_and_groups_stay_apart() {
        // The fold again, with B's copy of the shared edge written as new vertices 4 and 5.
        let p = [
            0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 4.0, -0.0, 0.0, 0.0, 0.0, 1.0, 0.0f32,
        ];
        let i = [0, 2, 1, 4, 5, 3];
        let welded = smoothed(&p, &i, &[run(2, 1)]).unwrap();
        assert_eq!(welded.normals[0..3], welded.normals[12..15]);
        assert!(welded.normals[0] > 0.5);
        // A in group 1, B in group 2: each keeps its own normal everywhere.
        let apart = smoothed(&p, &[0, 2, 1, 0, 1, 3], &[run(1, 1), run(1, 2)]).unwrap();
        assert_eq!(apart.positions.len(), 6 * 3, "the shared edge is split");
        for t in 0..2 {
            let want = if t == 0 { [0.0, 0.0, 1.0] } else { [1.0, 0.0, 0.0] };
            for k in 0..3 {
                let v = apart.indices[3 * t + k] as usize;
                assert_eq!(apart.normals[3 * v..3 * v + 3], want);
            }
        }
        // A smooth, B flat (`s off`): the same.
        let flat = smoothed(&p, &[0, 2, 1, 0, 1, 3], &[run(1, 1), run(1, 0)]).unwrap();
        assert_eq!(flat.normals, apart.normals);
        assert!(smoothed(&p, &i, &[run(2, 0)]).is_none());
        assert!(smoothed(&p, &i, &[]).is_none());
    }
}
