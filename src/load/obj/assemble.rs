//! Parsed chunks to models: element arrays joined in parallel, models cut at `o`/`g` and at
//! material changes (as tobj cuts them), indices resolved (relative ones against the counts
//! before their chunk), polygons triangulated, and each model handed to `single_index`, in
//! parallel over models.

use super::parse::{Chunk, Marker};
pub use super::plan::Problem;
use super::plan::{Counts, Elements, Plan, Segment};
use super::single_index::{export, gather, whole_file_indices, Take};
use super::{ObjData, ObjModel};
use crate::page_buffer::PageBuffer;
use crate::scene::smooth::push_run;
use bytemuck::Pod;
use rayon::prelude::*;

/// Joins the chunks' arrays into one, copying in parallel, with room for `spare` more.
pub(super) fn concat<T: Pod + Send + Sync>(parts: &[&[T]], spare: usize) -> PageBuffer<T> {
    let total: usize = parts.iter().map(|p| p.len()).sum();
    // (Zeros from fresh pages, not written here: the copies below fault the pages in, on all
    // cores, rather than one thread zeroing them first.)
    let mut out = PageBuffer::zeroed_with_room(total, spare);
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
fn join<T: Pod + Send + Sync>(parts: Vec<Vec<T>>, spare: usize) -> PageBuffer<T> {
    if parts.len() == 1 && parts[0].capacity() - parts[0].len() >= spare {
        return parts.into_iter().next().unwrap_or_default().into();
    }
    concat(&parts.iter().map(Vec::as_slice).collect::<Vec<_>>(), spare)
}

/// The models of a file parsed as `chunks` (in file order).
pub fn assemble(chunks: Vec<Chunk>) -> Result<ObjData, Problem> {
    let mut warnings = notices(&chunks)?;
    let Planned {
        mut plans,
        bases,
        total,
        mtllibs,
    } = plan(&chunks);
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
            vec![(whole_model(plan, w, (pos, uv, nrm), total), None)]
        }
        None => plans
            .into_par_iter()
            .map(|p| export(p, &all))
            .collect::<Option<_>>()
            .ok_or(Problem::IndexOutOfRange)?,
    };
    // The chunks' faces (a quarter of a gigabyte for 10M triangles, in hundreds of arrays)
    // are unmapped by an idle worker while the caller goes on to check the meshes.
    rayon::spawn(move || drop(faces));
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

/// The first chunk's error, or what the user should hear about the statements skipped (each
/// keyword once, at its first line, with how many more) and the faces too short to keep.
fn notices(chunks: &[Chunk]) -> Result<Vec<String>, Problem> {
    let mut line0 = 0;
    let mut skipped: Vec<(String, usize, usize)> = Vec::new();
    let mut short: Option<(usize, usize)> = None;
    for c in chunks {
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
    let more = |count: usize| {
        if count == 1 {
            String::new()
        } else {
            format!(" (and {} more)", count - 1)
        }
    };
    let mut warnings = Vec::new();
    for (keyword, count, line) in skipped {
        let what = match keyword.as_str() {
            "l" | "p" => "points and lines are not surfaces",
            "curv" | "curv2" | "surf" | "cstype" | "deg" | "bmat" | "step" | "parm" | "trim" | "hole" | "scrv"
            | "sp" | "end" | "con" | "vp" => "free-form curves and surfaces are not supported",
            _ => "not an OBJ statement whitted uses",
        };
        warnings.push(format!("line {line}: '{keyword}' skipped{}: {what}", more(count)));
    }
    if let Some((count, line)) = short {
        warnings.push(format!(
            "line {line}: a face of fewer than three corners skipped{}",
            more(count)
        ));
    }
    Ok(warnings)
}

/// The models' plans, where each chunk's elements start, the file's element counts, and the
/// MTL libraries it names.
struct Planned {
    plans: Vec<Plan>,
    bases: Vec<Counts>,
    total: Counts,
    mtllibs: Vec<String>,
}

/// Cuts the chunks' faces into models at `o`/`g` and at material changes, and each model's
/// faces into segments of one chunk and one smoothing group.
fn plan(chunks: &[Chunk]) -> Planned {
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
    let new_model = |current: &mut Plan, plans: &mut Vec<Plan>| {
        let next = Plan {
            name: current.name.clone(),
            material: current.material.clone(),
            segments: Vec::new(),
        };
        plans.push(std::mem::replace(current, next));
    };
    let mut smooth = 0;
    for (k, c) in chunks.iter().enumerate() {
        bases.push(total);
        total.v += c.pos.len() / 3;
        total.t += c.uv.len() / 2;
        total.n += c.nrm.len() / 3;
        let (mut tri0, mut poly0) = (0, 0);
        let mut cut = |p: &mut Plan, tris: usize, polys: usize, smooth: u32| {
            if tris > tri0 || polys > poly0 {
                p.segments.push(Segment {
                    chunk: k,
                    tris: tri0..tris,
                    polys: poly0..polys,
                    smooth,
                });
            }
            (tri0, poly0) = (tris, polys);
        };
        for mark in &c.marks {
            cut(&mut current, mark.tris_before, mark.polys_before, smooth);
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
                Marker::Smooth(g) => smooth = *g,
            }
        }
        cut(&mut current, c.tris.len(), c.polys.len(), smooth);
    }
    plans.push(current);
    plans.retain(has_faces);
    Planned {
        plans,
        bases,
        total,
        mtllibs,
    }
}

/// The one model of a file whose faces index its arrays as they are: the arrays taken whole
/// (normals and texture coordinates gathered where `w` says so).
fn whole_model(
    plan: Plan,
    w: super::single_index::Whole,
    (pos, uv, nrm): (PageBuffer<f32>, PageBuffer<f32>, PageBuffer<f32>),
    total: Counts,
) -> ObjModel {
    let take = |mut a: PageBuffer<f32>, how: Take, width: usize| match how {
        Take::Not => PageBuffer::default(),
        Take::AsItIs => {
            a.truncate(width * total.v);
            a
        }
        Take::Gather(numbers) => gather(&a, &numbers, width, false),
    };
    let (normals, uvs) = rayon::join(|| take(nrm, w.normals, 3), || take(uv, w.uvs, 2));
    let mut smoothing = Vec::new();
    for s in &plan.segments {
        push_run(&mut smoothing, s.tris.len() as u32, s.smooth);
    }
    ObjModel {
        name: plan.name,
        material: plan.material,
        positions: pos,
        normals,
        uvs,
        indices: w.indices,
        smoothing,
    }
}
