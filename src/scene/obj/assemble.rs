//! Parsed chunks to models: element arrays joined in parallel, models cut at `o`/`g` and at
//! material changes (as tobj cuts them), indices resolved (relative ones against the counts
//! before their chunk), polygons triangulated, and each model's vertices made single-indexed
//! in first-use order of their (position, texture, normal) triples, in parallel over models.

use super::super::triangulate::triangulate;
use super::number::{resolve, MISSING, RELATIVE};
use super::parse::{Attr, Chunk, Corner, Marker, Triangles};
use super::{ObjData, ObjModel};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;

/// Why the chunks do not make models.
pub enum Problem {
    /// A statement that cannot be read: its line (in the file) and what is wrong.
    Line(usize, String),
    /// A face refers to an element that does not exist (the caller finds the line).
    IndexOutOfRange,
}

/// Part of a model: a range of one chunk's triangles and polygons.
struct Segment {
    chunk: usize,
    tris: Range<usize>,
    polys: Range<usize>,
}

struct Plan {
    name: String,
    material: Option<String>,
    segments: Vec<Segment>,
}

/// Element counts before each chunk, and in the whole file.
#[derive(Clone, Copy, Default)]
struct Counts {
    v: usize,
    t: usize,
    n: usize,
}

/// Joins the chunks' arrays into one, copying in parallel, with room for `spare` more.
fn concat<T: Copy + Default + Send + Sync>(parts: &[&[T]], spare: usize) -> Vec<T> {
    let total: usize = parts.iter().map(|p| p.len()).sum();
    let mut out = Vec::with_capacity(total + spare);
    out.resize(total, T::default());
    let mut slices = Vec::with_capacity(parts.len());
    let mut rest = &mut out[..];
    for p in parts {
        let (head, tail) = rest.split_at_mut(p.len());
        slices.push(head);
        rest = tail;
    }
    slices
        .into_par_iter()
        .zip(parts.par_iter())
        .for_each(|(dst, src)| dst.copy_from_slice(src));
    out
}

/// [`concat`] of owned parts, freeing them (a single part is taken as it is when it has the room).
fn join<T: Copy + Default + Send + Sync>(parts: Vec<Vec<T>>, spare: usize) -> Vec<T> {
    if parts.len() == 1 && parts[0].capacity() - parts[0].len() >= spare {
        return parts.into_iter().next().unwrap_or_default();
    }
    concat(&parts.iter().map(Vec::as_slice).collect::<Vec<_>>(), spare)
}

/// The models of a file parsed as `chunks` (in file order).
pub fn assemble(chunks: Vec<Chunk>) -> Result<ObjData, Problem> {
    let mut warnings = Vec::new();
    let mut line0 = 0;
    let mut skipped: Vec<(String, usize, usize)> = Vec::new();
    let mut short: Option<(usize, usize)> = None;
    for c in &chunks {
        if let Some((line, message)) = &c.error {
            return Err(Problem::Line(line0 + line, message.clone()));
        }
        for s in &c.skipped {
            match skipped.iter_mut().find(|k| k.0 == s.keyword) {
                Some(k) => k.1 += s.count,
                None => skipped.push((s.keyword.clone(), s.count, line0 + s.first_line)),
            }
        }
        if let Some((count, line)) = c.short_faces {
            let s = short.get_or_insert((0, line0 + line));
            s.0 += count;
        }
        line0 += c.lines;
    }
    for (keyword, count, line) in skipped {
        let what = match keyword.as_str() {
            "l" | "p" => "points and lines are not surfaces",
            "curv" | "curv2" | "surf" | "cstype" | "deg" | "bmat" | "step" | "parm" | "trim" | "hole" | "scrv"
            | "sp" | "end" | "con" | "vp" => "free-form curves and surfaces are not supported",
            _ => "not an OBJ statement whitted uses",
        };
        let times = if count == 1 {
            String::new()
        } else {
            format!(" (and {} more)", count - 1)
        };
        warnings.push(format!("line {line}: '{keyword}' skipped{times}: {what}"));
    }
    if let Some((count, line)) = short {
        let times = if count == 1 {
            String::new()
        } else {
            format!(" (and {} more)", count - 1)
        };
        warnings.push(format!(
            "line {line}: a face of fewer than three corners skipped{times}"
        ));
    }

    // Where each chunk's elements start, and the models' plans.
    let mut bases = Vec::with_capacity(chunks.len());
    let mut total = Counts::default();
    let mut plans = Vec::new();
    let mut mtllibs = Vec::new();
    let mut current = Plan {
        name: "unnamed_object".into(),
        material: None,
        segments: Vec::new(),
    };
    let has_faces = |p: &Plan| p.segments.iter().any(|s| !s.tris.is_empty() || !s.polys.is_empty());
    for (k, c) in chunks.iter().enumerate() {
        bases.push(total);
        total.v += c.pos.len() / 3;
        total.t += c.uv.len() / 2;
        total.n += c.nrm.len() / 3;
        let (mut tri0, mut poly0) = (0, 0);
        let mut cut = |p: &mut Plan, tris: usize, polys: usize| {
            if tris > tri0 || polys > poly0 {
                p.segments.push(Segment {
                    chunk: k,
                    tris: tri0..tris,
                    polys: poly0..polys,
                });
            }
            (tri0, poly0) = (tris, polys);
        };
        for mark in &c.marks {
            cut(&mut current, mark.tris_before, mark.polys_before);
            let new_model = |current: &mut Plan, plans: &mut Vec<Plan>| {
                let next = Plan {
                    name: current.name.clone(),
                    material: current.material.clone(),
                    segments: Vec::new(),
                };
                plans.push(std::mem::replace(current, next));
            };
            match &mark.marker {
                Marker::Name(name) => {
                    if has_faces(&current) {
                        new_model(&mut current, &mut plans);
                    }
                    current.name = name.clone();
                }
                Marker::UseMtl(m) => {
                    let m = (!m.is_empty()).then(|| m.clone());
                    if m != current.material && has_faces(&current) {
                        new_model(&mut current, &mut plans);
                    }
                    current.material = m;
                }
                Marker::MtlLib(lib) => mtllibs.push(lib.clone()),
            }
        }
        cut(&mut current, c.tris.len(), c.polys.len());
    }
    plans.push(current);
    plans.retain(has_faces);

    // One array of each element kind (the chunks' own are freed as they are joined).
    let mut parts = (Vec::new(), Vec::new(), Vec::new());
    let mut faces = Vec::with_capacity(chunks.len());
    for c in chunks {
        parts.0.push(c.pos);
        parts.1.push(c.uv);
        parts.2.push(c.nrm);
        faces.push((c.tris, c.polys, c.poly_corners));
    }
    // (A float of room after the positions, for the mesh's padding when they are moved.)
    let (pos, (uv, nrm)) = rayon::join(
        || join(parts.0, 1),
        || rayon::join(|| join(parts.1, 0), || join(parts.2, 0)),
    );
    let all = Elements {
        pos: &pos,
        uv: &uv,
        nrm: &nrm,
        total,
        bases: &bases,
        faces: &faces,
    };
    let whole = match plans.as_slice() {
        [plan] => whole_file_indices(plan, &all)?,
        _ => None,
    };
    let exported: Vec<(ObjModel, Option<String>)> = match whole {
        Some(w) => {
            let plan = plans.pop().expect("one plan");
            let take = |mut a: Vec<f32>, how: Take, width: usize| match how {
                Take::Not => Vec::new(),
                Take::AsItIs => {
                    a.truncate(width * total.v);
                    a
                }
                Take::Gather(numbers) => gather(&a, &numbers, width, false),
            };
            let (normals, uvs) = rayon::join(|| take(nrm, w.normals, 3), || take(uv, w.uvs, 2));
            vec![(
                ObjModel {
                    name: plan.name,
                    material: plan.material,
                    positions: pos,
                    normals,
                    uvs,
                    indices: w.indices,
                },
                None,
            )]
        }
        None => plans
            .into_par_iter()
            .map(|p| export(p, &all))
            .collect::<Option<_>>()
            .ok_or(Problem::IndexOutOfRange)?,
    };
    let mut models = Vec::with_capacity(exported.len());
    for (m, w) in exported {
        warnings.extend(w);
        models.push(m);
    }
    Ok(ObjData {
        models,
        mtllibs,
        warnings,
    })
}

type Faces = (Triangles, Vec<super::parse::Poly>, Vec<Corner>);

struct Elements<'a> {
    pos: &'a [f32],
    uv: &'a [f32],
    nrm: &'a [f32],
    total: Counts,
    bases: &'a [Counts],
    faces: &'a [Faces],
}

/// A corner with its indices resolved to 0-based file-wide ones (`MISSING` kept).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Resolved {
    v: u32,
    t: u32,
    n: u32,
}

impl Elements<'_> {
    #[inline(always)]
    fn resolve(&self, c: Corner, base: Counts) -> Option<Resolved> {
        let total = self.total;
        Some(Resolved {
            v: resolve(c.v, base.v, total.v)?,
            t: if c.t == MISSING {
                MISSING
            } else {
                resolve(c.t, base.t, total.t)?
            },
            n: if c.n == MISSING {
                MISSING
            } else {
                resolve(c.n, base.n, total.n)?
            },
        })
    }

    /// Every triangle of the plan, polygons triangulated, in file order.
    fn for_each_triangle(&self, plan: &Plan, mut f: impl FnMut([Resolved; 3])) -> Option<()> {
        plan.segments
            .iter()
            .try_for_each(|s| self.for_each_triangle_in(s, &mut f))
    }

    /// Every triangle of a segment, polygons triangulated, in file order.
    #[inline]
    fn for_each_triangle_in<F: FnMut([Resolved; 3])>(&self, s: &Segment, f: &mut F) -> Option<()> {
        let base = self.bases[s.chunk];
        let (tris, polys, corners) = &self.faces[s.chunk];
        let triangles = |range: Range<usize>, f: &mut F| -> Option<()> {
            for k in range {
                f([
                    self.resolve(tris.corner(3 * k), base)?,
                    self.resolve(tris.corner(3 * k + 1), base)?,
                    self.resolve(tris.corner(3 * k + 2), base)?,
                ]);
            }
            Some(())
        };
        let mut next_tri = s.tris.start;
        let (mut poly, mut poly_pos, mut poly_tris) = (Vec::new(), Vec::new(), Vec::new());
        for p in &polys[s.polys.clone()] {
            let upto = p.tris_before.max(s.tris.start).min(s.tris.end);
            triangles(next_tri..upto, f)?;
            next_tri = upto;
            poly.clear();
            for &c in &corners[p.start..p.start + p.len] {
                poly.push(self.resolve(c, base)?);
            }
            poly_pos.clear();
            poly_pos.extend(poly.iter().map(|c| self.position(c.v)));
            poly_tris.clear();
            triangulate(&poly_pos, &mut poly_tris);
            for t in &poly_tris {
                f(t.map(|k| poly[k as usize]));
            }
        }
        triangles(next_tri..s.tris.end, f)
    }

    fn position(&self, v: u32) -> Vec3 {
        let i = 3 * v as usize;
        Vec3::new(self.pos[i], self.pos[i + 1], self.pos[i + 2])
    }
}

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
struct Whole {
    indices: Vec<u32>,
    uvs: Take,
    normals: Take,
}

/// How the whole-file model gets an attribute.
enum Take {
    /// It has none.
    Not,
    /// The file's array, as far as the positions go.
    AsItIs,
    /// The file's elements of these numbers, one per position.
    Gather(Vec<u32>),
}

fn whole_file_indices(plan: &Plan, all: &Elements) -> Result<Option<Whole>, Problem> {
    use std::sync::atomic::{AtomicBool, AtomicU32, Ordering::Relaxed};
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
    let used: Vec<AtomicBool> = (0..total.v).into_par_iter().map(|_| AtomicBool::new(false)).collect();
    let map = |own: bool| own.then(|| (0..total.v).into_par_iter().map(|_| AtomicU32::new(MISSING)).collect());
    let (tmap, nmap): (Option<Vec<AtomicU32>>, Option<Vec<AtomicU32>>) = (map(own_t), map(own_n));
    let (out_of_range, general) = (AtomicBool::new(false), AtomicBool::new(false));
    // Records that position `v` has element `e` of `count`; false when it already had another
    // (or `e` is relative or missing: the general path resolves those).
    let record = |m: &[AtomicU32], v: usize, e: u32, count: usize| {
        if e & RELATIVE != 0 {
            general.store(true, Relaxed);
        } else if e as usize >= count {
            out_of_range.store(true, Relaxed);
        } else if m[v].load(Relaxed) != e {
            if let Err(other) = m[v].compare_exchange(MISSING, e, Relaxed, Relaxed) {
                if other != e {
                    general.store(true, Relaxed);
                }
            }
        }
    };
    segments.par_iter().for_each(|(tris, range)| {
        for k in 3 * range.start..3 * range.end {
            if k % 4096 == 0 && general.load(Relaxed) {
                return;
            }
            let v = tris.v[k] as usize;
            if v >= total.v {
                out_of_range.store(true, Relaxed);
                return;
            }
            used[v].store(true, Relaxed);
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
    if general.load(Relaxed) || !used.par_iter().all(|u| u.load(Relaxed)) {
        return Ok(None);
    }
    drop(used);
    let take = |has: bool, map: Option<Vec<AtomicU32>>| match (has, map) {
        (false, _) => Take::Not,
        (true, None) => Take::AsItIs,
        (true, Some(m)) => Take::Gather(m.into_par_iter().map(AtomicU32::into_inner).collect()),
    };
    let parts: Vec<&[u32]> = segments
        .iter()
        .map(|(tris, range)| &tris.v[3 * range.start..3 * range.end])
        .collect();
    Ok(Some(Whole {
        indices: concat(&parts, 0),
        uvs: take(has_t, tmap),
        normals: take(has_n, nmap),
    }))
}

/// One model's single-indexed arrays, and a warning if some of its faces lacked normals.
fn export(plan: Plan, all: &Elements) -> Option<(ObjModel, Option<String>)> {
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
    Some((
        ObjModel {
            name: plan.name,
            material: plan.material,
            positions,
            normals,
            uvs,
            indices,
        },
        warning,
    ))
}

type Arrays = (Vec<f32>, Vec<f32>, Vec<f32>, Vec<u32>);

/// Gathers `width` floats per used vertex from `src` (a spare float of room at the end when
/// `pad`, for the mesh's padding).
fn gather(src: &[f32], used: &[u32], width: usize, pad: bool) -> Vec<f32> {
    let mut out = Vec::with_capacity(width * used.len() + pad as usize);
    out.resize(width * used.len(), 0.0);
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
    use std::sync::atomic::{AtomicBool, AtomicU32, Ordering::Relaxed};
    let lo = total.lo;
    let range = (total.hi - lo) as usize + 1;
    let used: Vec<AtomicBool> = (0..range).into_par_iter().map(|_| AtomicBool::new(false)).collect();
    // Each position's texture coordinate and normal, unless they are its own number.
    let map = |present: bool| {
        (present && !total.aligned).then(|| (0..range).into_par_iter().map(|_| AtomicU32::new(MISSING)).collect())
    };
    let (tmap, nmap): (Option<Vec<AtomicU32>>, Option<Vec<AtomicU32>>) = (map(total.all_t), map(total.all_n));
    let two = AtomicBool::new(false);
    let record = |m: &[AtomicU32], k: usize, value: u32| {
        let one = m[k].load(Relaxed) == value
            || match m[k].compare_exchange(MISSING, value, Relaxed, Relaxed) {
                Ok(_) => true,
                Err(other) => other == value,
            };
        if !one {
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
    let mut indices = vec![0u32; 3 * total.triangles];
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
                        Vec::new()
                    }
                },
                || {
                    if total.all_t {
                        gather(all.uv, &elements(&tmap), 2, false)
                    } else {
                        Vec::new()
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
    Some((positions, normals, uvs, indices))
}
