//! Each model's vertices made single-indexed: the file's arrays as they are for a whole file
//! whose positions each have one texture coordinate and normal, those positions in file order
//! for such a model, and otherwise the (position, texture, normal) triples deduped in first-use
//! order (see docs/ARCHITECTURE.md, "OBJ loading").

use super::number::{MISSING, RELATIVE};
use super::plan::{Elements, Plan, Problem, Resolved};
use super::triangles::{Attr, Triangles};
use super::ObjModel;
use crate::page_buffer::PageBuffer;
use crate::scene::smooth::push_run;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering::Relaxed};

/// Where each distinct corner went in the model's vertex arrays.
enum VertexMap {
    /// Dense: a chain per position index (most positions have one or a few triples).
    Chains {
        lo: u32,
        head: Vec<u32>,
        /// (t, n, vertex, next in chain)
        links: Vec<(u32, u32, u32, u32)>,
    },
    /// Sparse (a small model indexing into a large file's shared pool).
    Hash(HashMap<Resolved, u32>),
}

impl VertexMap {
    /// The vertex of `c`, or `Err(slot)` to fill with `insert` after adding it.
    #[inline(always)]
    fn get_or_add(&mut self, c: Resolved, next: u32) -> Option<u32> {
        match self {
            VertexMap::Chains { lo, head, links } => {
                let h = &mut head[(c.v - *lo) as usize];
                let mut l = *h;
                while l != MISSING {
                    let (t, n, vertex, next_link) = links[l as usize];
                    if t == c.t && n == c.n {
                        return Some(vertex);
                    }
                    l = next_link;
                }
                links.push((c.t, c.n, next, *h));
                *h = links.len() as u32 - 1;
                None
            }
            VertexMap::Hash(map) => match map.entry(c) {
                std::collections::hash_map::Entry::Occupied(e) => Some(*e.get()),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(next);
                    None
                }
            },
        }
    }
}

/// What a run of triangles refers to.
#[derive(Clone, Copy)]
struct Stats {
    lo: u32,
    hi: u32,
    triangles: usize,
    all_t: bool,
    no_t: bool,
    all_n: bool,
    no_n: bool,
    /// Every corner's texture and normal indices are missing or equal to its position's.
    aligned: bool,
}

impl Stats {
    const EMPTY: Stats = Stats {
        lo: u32::MAX,
        hi: 0,
        triangles: 0,
        all_t: true,
        no_t: true,
        all_n: true,
        no_n: true,
        aligned: true,
    };

    #[inline(always)]
    fn add(&mut self, t: [Resolved; 3]) {
        for c in t {
            self.lo = self.lo.min(c.v);
            self.hi = self.hi.max(c.v);
            self.all_t &= c.t != MISSING;
            self.no_t &= c.t == MISSING;
            self.all_n &= c.n != MISSING;
            self.no_n &= c.n == MISSING;
            self.aligned &= (c.t == MISSING || c.t == c.v) && (c.n == MISSING || c.n == c.v);
        }
        self.triangles += 1;
    }

    fn merge(self, o: Stats) -> Stats {
        Stats {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            triangles: self.triangles + o.triangles,
            all_t: self.all_t && o.all_t,
            no_t: self.no_t && o.no_t,
            all_n: self.all_n && o.all_n,
            no_n: self.no_n && o.no_n,
            aligned: self.aligned && o.aligned,
        }
    }
}

/// The whole file's single model, when its vertices are the file's positions as they are:
/// every triangle's corners written with absolute indices, each position used and with one
/// texture coordinate and one normal (or none, the same for every corner). Most generated and
/// scanned meshes are written this way. Then the indices are the file's, the positions are
/// taken as they are, and so are the texture coordinates and normals where each corner repeats
/// its position's number; where not, they are gathered by the numbers recorded per position.
/// `None`: the general path.
pub(super) struct Whole {
    pub indices: PageBuffer<u32>,
    pub uvs: Take,
    pub normals: Take,
}

/// How the whole-file model gets an attribute.
pub(super) enum Take {
    /// It has none.
    Not,
    /// The file's array, as far as the positions go.
    AsItIs,
    /// The file's elements of these numbers, one per position.
    Gather(Vec<u32>),
}

/// One slot per position for the number of its texture coordinate or normal, none yet.
fn unrecorded(n: usize) -> Vec<AtomicU32> {
    (0..n).into_par_iter().map(|_| AtomicU32::new(MISSING)).collect()
}

/// Records `value` in `slot` unless it holds another already (the first writer wins); whether
/// it holds `value` now.
#[inline(always)]
fn record_once(slot: &AtomicU32, value: u32) -> bool {
    slot.load(Relaxed) == value
        || match slot.compare_exchange(MISSING, value, Relaxed, Relaxed) {
            Ok(_) => true,
            Err(other) => other == value,
        }
}

pub(super) fn whole_file_indices(plan: &Plan, all: &Elements) -> Result<Option<Whole>, Problem> {
    let segments: Vec<(&Triangles, Range<usize>)> = plan
        .segments
        .iter()
        .filter(|s| !s.tris.is_empty() || !s.polys.is_empty())
        .map(|s| (&all.faces[s.chunk].0, s.tris.clone()))
        .collect();
    if segments.is_empty()
        || plan.segments.iter().any(|s| !s.polys.is_empty())
        || segments.iter().any(|(t, _)| t.relative)
    {
        return Ok(None);
    }
    // Every corner has the attribute or none has; whether any chunk stores its own numbers.
    let kind = |get: fn(&Triangles) -> &Attr| -> Option<(bool, bool)> {
        let missing = segments.iter().filter(|(t, _)| *get(t) == Attr::Missing).count();
        let own = segments.iter().any(|(t, _)| matches!(get(t), Attr::Own(_)));
        match missing {
            0 => Some((true, own)),
            m if m == segments.len() => Some((false, false)),
            _ => None,
        }
    };
    let (Some((has_t, own_t)), Some((has_n, own_n))) = (kind(|t| &t.t), kind(|t| &t.n)) else {
        return Ok(None);
    };
    let total = all.total;
    let (tmap, nmap) = (own_t.then(|| unrecorded(total.v)), own_n.then(|| unrecorded(total.v)));
    // Whether each position is used: a recorded number says so where there is a map.
    let used: Option<Vec<AtomicBool>> = (tmap.is_none() && nmap.is_none())
        .then(|| (0..total.v).into_par_iter().map(|_| AtomicBool::new(false)).collect());
    let (out_of_range, general) = (AtomicBool::new(false), AtomicBool::new(false));
    // Records that position `v` has element `e` of `count`; false when it already had another
    // (or `e` is relative or missing: the general path resolves those).
    let record = |m: &[AtomicU32], v: usize, e: u32, count: usize| {
        if e & RELATIVE != 0 {
            general.store(true, Relaxed);
        } else if e as usize >= count {
            out_of_range.store(true, Relaxed);
        } else if !record_once(&m[v], e) {
            general.store(true, Relaxed);
        }
    };
    // The indices are the file's: copied out in the same pass (each segment to its place).
    let mut indices = PageBuffer::zeroed(segments.iter().map(|(_, r)| 3 * r.len()).sum());
    let mut outs = Vec::with_capacity(segments.len());
    let mut rest = &mut indices[..];
    for (_, range) in &segments {
        let (head, tail) = rest.split_at_mut(3 * range.len());
        outs.push(head);
        rest = tail;
    }
    segments.par_iter().zip(outs).for_each(|((tris, range), out)| {
        let first = 3 * range.start;
        for (j, (&v, o)) in tris.v[first..3 * range.end].iter().zip(out).enumerate() {
            if j % 4096 == 0 && general.load(Relaxed) {
                return;
            }
            *o = v;
            let (k, v) = (first + j, v as usize);
            if v >= total.v {
                out_of_range.store(true, Relaxed);
                return;
            }
            if let Some(used) = &used {
                used[v].store(true, Relaxed);
            }
            for (m, a, count) in [(&tmap, &tris.t, total.t), (&nmap, &tris.n, total.n)] {
                match (m, a) {
                    (Some(m), a) => record(m, v, a.get(k, v as u32), count),
                    (None, Attr::Same) if v >= count => out_of_range.store(true, Relaxed),
                    _ => {}
                }
            }
        }
    });
    if out_of_range.load(Relaxed) {
        return Err(Problem::IndexOutOfRange);
    }
    let all_used = match (&used, tmap.as_ref().or(nmap.as_ref())) {
        (Some(used), _) => used.par_iter().all(|u| u.load(Relaxed)),
        (None, Some(m)) => m.par_iter().all(|e| e.load(Relaxed) != MISSING),
        (None, None) => false,
    };
    if general.load(Relaxed) || !all_used {
        return Ok(None);
    }
    drop(used);
    let take = |has: bool, map: Option<Vec<AtomicU32>>| match (has, map) {
        (false, _) => Take::Not,
        (true, None) => Take::AsItIs,
        (true, Some(m)) => Take::Gather(m.into_par_iter().map(AtomicU32::into_inner).collect()),
    };
    Ok(Some(Whole {
        indices,
        uvs: take(has_t, tmap),
        normals: take(has_n, nmap),
    }))
}

/// One model's single-indexed arrays, and a warning if some of its faces lacked normals.
pub(super) fn export(plan: Plan, all: &Elements) -> Option<(ObjModel, Option<String>)> {
    let stats: Vec<Stats> = plan
        .segments
        .par_iter()
        .map(|s| {
            let mut st = Stats::EMPTY;
            all.for_each_triangle_in(s, &mut |t| st.add(t))?;
            Some(st)
        })
        .collect::<Option<_>>()?;
    let total = stats.iter().fold(Stats::EMPTY, |a, b| a.merge(*b));
    let warning = (!total.all_n && !total.no_n).then(|| {
        format!(
            "object '{}': some faces have normals (vn) and some do not; its shading normals are dropped",
            plan.name
        )
    });
    // When each position the model uses has one texture coordinate and one normal (as
    // generated and scanned meshes write them), no dedupe is needed: the model's vertices are
    // those positions, in file order, found and copied in parallel.
    let clean = (total.all_t || total.no_t) && (total.all_n || total.no_n);
    let single = if clean {
        export_per_position(&plan, all, &stats, total)
    } else {
        None
    };
    let (positions, normals, uvs, indices) = match single {
        Some(arrays) => arrays,
        None => export_deduped(&plan, all, total)?,
    };
    let mut smoothing = Vec::new();
    for (s, st) in plan.segments.iter().zip(&stats) {
        push_run(&mut smoothing, st.triangles as u32, s.smooth);
    }
    Some((
        ObjModel {
            name: plan.name,
            material: plan.material,
            positions,
            normals,
            uvs,
            indices,
            smoothing,
        },
        warning,
    ))
}

type Arrays = (PageBuffer<f32>, PageBuffer<f32>, PageBuffer<f32>, PageBuffer<u32>);

/// Gathers `width` floats per used vertex from `src` (a spare float of room at the end when
/// `pad`, for the mesh's padding).
pub(super) fn gather(src: &[f32], used: &[u32], width: usize, pad: bool) -> PageBuffer<f32> {
    // (Fresh zero pages, faulted in by the parallel copies; see `concat`.)
    let mut out = PageBuffer::zeroed_with_room(width * used.len(), pad as usize);
    out.par_chunks_mut(width * 1024)
        .zip(used.par_chunks(1024))
        .for_each(|(dst, vs)| {
            for (d, &v) in dst.chunks_exact_mut(width).zip(vs) {
                let i = width * v as usize;
                d.copy_from_slice(&src[i..i + width]);
            }
        });
    out
}

/// The model's arrays when each position it uses has a single texture coordinate and a single
/// normal (or none), its vertices being those positions in file order; `None` when some
/// position has two (seams: the general path dedupes the triples).
fn export_per_position(plan: &Plan, all: &Elements, stats: &[Stats], total: Stats) -> Option<Arrays> {
    let lo = total.lo;
    let range = (total.hi - lo) as usize + 1;
    let used: Vec<AtomicBool> = (0..range).into_par_iter().map(|_| AtomicBool::new(false)).collect();
    // Each position's texture coordinate and normal, unless they are its own number.
    let map = |present: bool| (present && !total.aligned).then(|| unrecorded(range));
    let (tmap, nmap) = (map(total.all_t), map(total.all_n));
    let two = AtomicBool::new(false);
    let record = |m: &[AtomicU32], k: usize, value: u32| {
        if !record_once(&m[k], value) {
            two.store(true, Relaxed);
        }
    };
    plan.segments.par_iter().for_each(|s| {
        let _ = all.for_each_triangle_in(s, &mut |t| {
            if two.load(Relaxed) {
                return;
            }
            for c in t {
                let k = (c.v - lo) as usize;
                used[k].store(true, Relaxed);
                if let Some(m) = &tmap {
                    record(m, k, c.t);
                }
                if let Some(m) = &nmap {
                    record(m, k, c.n);
                }
            }
        });
    });
    if two.load(Relaxed) {
        return None;
    }
    let mut remap = vec![MISSING; range];
    let mut list = Vec::with_capacity(range);
    for (k, u) in used.iter().enumerate() {
        if u.load(Relaxed) {
            remap[k] = list.len() as u32;
            list.push(lo + k as u32);
        }
    }
    drop(used);
    let mut indices = PageBuffer::zeroed(3 * total.triangles);
    let mut parts = Vec::with_capacity(stats.len());
    let mut rest = &mut indices[..];
    for st in stats {
        let (head, tail) = rest.split_at_mut(3 * st.triangles);
        parts.push(head);
        rest = tail;
    }
    plan.segments.par_iter().zip(parts).for_each(|(s, out)| {
        let mut k = 0;
        let _ = all.for_each_triangle_in(s, &mut |t| {
            for c in t {
                out[k] = remap[(c.v - lo) as usize];
                k += 1;
            }
        });
    });
    // The elements of the listed positions: their own numbers, or the ones recorded.
    let elements = |m: &Option<Vec<AtomicU32>>| -> Vec<u32> {
        match m {
            None => list.clone(),
            Some(m) => list.par_iter().map(|&v| m[(v - lo) as usize].load(Relaxed)).collect(),
        }
    };
    let (positions, (normals, uvs)) = rayon::join(
        || gather(all.pos, &list, 3, true),
        || {
            rayon::join(
                || {
                    if total.all_n {
                        gather(all.nrm, &elements(&nmap), 3, false)
                    } else {
                        PageBuffer::default()
                    }
                },
                || {
                    if total.all_t {
                        gather(all.uv, &elements(&tmap), 2, false)
                    } else {
                        PageBuffer::default()
                    }
                },
            )
        },
    );
    Some((positions, normals, uvs, indices))
}

/// Vertices keyed by their (position, texture, normal) triples, in first-use order.
fn export_deduped(plan: &Plan, all: &Elements, total: Stats) -> Option<Arrays> {
    let corners = 3 * total.triangles;
    let (lo, hi) = (total.lo, total.hi);
    let range = (hi - lo) as usize + 1;
    let mut map = if range <= 8 * corners {
        VertexMap::Chains {
            lo,
            head: vec![MISSING; range],
            links: Vec::with_capacity(range.min(corners)),
        }
    } else {
        VertexMap::Hash(HashMap::with_capacity(corners / 4))
    };
    let (any_t, all_n) = (!total.no_t, total.all_n);
    let vertices_guess = range.min(corners);
    let mut positions = Vec::with_capacity(3 * vertices_guess + 1);
    let mut normals = Vec::with_capacity(if all_n { 3 * vertices_guess } else { 0 });
    let mut uvs = Vec::with_capacity(if any_t { 2 * vertices_guess } else { 0 });
    let mut indices = Vec::with_capacity(corners);
    let mut next = 0u32;
    all.for_each_triangle(plan, |t| {
        for c in t {
            let vertex = map.get_or_add(c, next).unwrap_or_else(|| {
                let v = 3 * c.v as usize;
                positions.extend_from_slice(&all.pos[v..v + 3]);
                if all_n {
                    let n = 3 * c.n as usize;
                    normals.extend_from_slice(&all.nrm[n..n + 3]);
                }
                if any_t {
                    if c.t == MISSING {
                        uvs.extend_from_slice(&[0.0, 0.0]);
                    } else {
                        let t = 2 * c.t as usize;
                        uvs.extend_from_slice(&all.uv[t..t + 2]);
                    }
                }
                next += 1;
                next - 1
            });
            indices.push(vertex);
        }
    })?;
    Some((positions.into(), normals.into(), uvs.into(), indices.into()))
}
