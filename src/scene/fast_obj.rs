//! A fast, parallel OBJ parser for the common subset (`v`, `vn`, triangle and quad `f` with
//! `a` or `a//n` vertices, `o`, `g`, `usemtl`, `mtllib`, `s`, comments) that produces exactly
//! what tobj produces with `single_index` and `triangulate` (same models, names, positions,
//! normals, indices and material ids). The file is read in blocks; each block is split at line
//! ends and parsed on all cores; models are then assembled in file order. Anything outside the
//! subset (texture coordinates, negative indices, polygons, vertex colours, odd spacing) makes
//! it return `None`, and the caller falls back to tobj, which stays the reference.

use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

const BLOCK: usize = 64 << 20;
const MISSING: u32 = u32::MAX;

/// One triangle's corners: position and normal indices (0-based; normal `MISSING` if none).
#[derive(Clone, Copy)]
struct Corner {
    v: u32,
    n: u32,
}

/// A statement that changes the model being built.
enum Marker {
    /// `o`/`g`: a new model name.
    Name(String),
    UseMtl(String),
    MtlLib(String),
}

/// Where a marker stands among the chunk's faces and positions (for tobj's bounds checks).
struct Mark {
    faces_before: usize,
    pos_before: u32,
    marker: Marker,
}

#[derive(Default)]
struct Chunk {
    pos: Vec<f32>,
    nrm: Vec<f32>,
    faces: Vec<[Corner; 3]>,
    marks: Vec<Mark>,
}

impl Chunk {
    fn mark(&mut self, marker: Marker) {
        let (faces_before, pos_before) = (self.faces.len(), (self.pos.len() / 3) as u32);
        self.marks.push(Mark {
            faces_before,
            pos_before,
            marker,
        });
    }
}

/// Exact powers of ten in f32 (10^10 = 2^10 · 9765625 is the last one a 24-bit mantissa holds).
const POW10: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// `str::parse::<f32>`, bit for bit (tobj uses it). Plain decimals with at most 7 significant
/// digits take Clinger's fast path: mantissa and power of ten are exact in f32, so one
/// correctly rounded division gives the correctly rounded result, as the full parser does.
fn float(tok: &[u8]) -> Option<f32> {
    let (neg, digits) = match tok.first() {
        Some(b'-') => (true, &tok[1..]),
        _ => (false, tok),
    };
    let mut m: u32 = 0;
    let mut frac = 0usize;
    let mut seen_dot = false;
    let mut n_digits = 0;
    let mut simple = !digits.is_empty() && digits.len() <= 12;
    if simple {
        for &b in digits {
            match b {
                b'0'..=b'9' => {
                    m = m.wrapping_mul(10).wrapping_add((b - b'0') as u32);
                    n_digits += 1;
                    frac += seen_dot as usize;
                }
                b'.' if !seen_dot => seen_dot = true,
                _ => {
                    simple = false;
                    break;
                }
            }
        }
    }
    if simple && n_digits > 0 && n_digits <= 7 && frac < POW10.len() {
        let v = m as f32 / POW10[frac];
        return Some(if neg { -v } else { v });
    }
    std::str::from_utf8(tok).ok()?.parse::<f32>().ok()
}

/// A 1-based index (at most 10 digits) as 0-based; `None` for anything else.
fn index(tok: &[u8]) -> Option<u32> {
    if tok.is_empty() || tok.len() > 10 {
        return None; // (negative, relative indices included: tobj's business)
    }
    let mut x: u64 = 0;
    for &b in tok {
        if !b.is_ascii_digit() {
            return None;
        }
        x = x * 10 + (b - b'0') as u64;
    }
    (1..u32::MAX as u64).contains(&x).then(|| (x - 1) as u32)
}

fn corner(tok: &[u8]) -> Option<Corner> {
    match tok.iter().position(|&b| b == b'/') {
        None => Some(Corner {
            v: index(tok)?,
            n: MISSING,
        }),
        Some(i) => {
            let rest = &tok[i..];
            // Only `a//n`: texture coordinates go to tobj.
            if rest.len() < 3 || &rest[..2] != b"//" {
                return None;
            }
            Some(Corner {
                v: index(&tok[..i])?,
                n: index(&rest[2..])?,
            })
        }
    }
}

/// The text after the keyword, as tobj takes it (`split_once(' ')`, trimmed).
fn rest_of_line(line: &[u8]) -> Option<String> {
    let s = std::str::from_utf8(line).ok()?;
    Some(s.split_once(' ').unwrap_or_default().1.trim().to_owned())
}

/// The whitespace-separated words of a line (what `split_whitespace` gives tobj, for ASCII).
struct Words<'a> {
    rest: &'a [u8],
}

/// `char::is_whitespace` for ASCII (which, unlike `u8::is_ascii_whitespace`, includes the
/// vertical tab): tobj splits with `split_whitespace`.
#[inline(always)]
fn is_space(b: u8) -> bool {
    b == b' ' || (b'\t'..=b'\r').contains(&b)
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a [u8];
    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        let start = self.rest.iter().position(|&b| !is_space(b))?;
        let rest = &self.rest[start..];
        let end = rest.iter().position(|&b| is_space(b)).unwrap_or(rest.len());
        self.rest = &rest[end..];
        Some(&rest[..end])
    }
}

fn parse_chunk(text: &[u8]) -> Option<Chunk> {
    let mut c = Chunk::default();
    // Rough sizes for a typical mesh file (a face line is ~20-40 bytes), to grow less.
    c.faces.reserve(text.len() / 48);
    c.pos.reserve(text.len() / 24);
    // Bytes tobj would see differently (non-ASCII whitespace, invalid UTF-8) are its business.
    if !text.is_ascii() {
        return None;
    }
    let mut start = 0;
    let ends = memchr::memchr_iter(b'\n', text).chain(std::iter::once(text.len()));
    for end in ends {
        if start > text.len() {
            break;
        }
        let raw = &text[start..end];
        start = end + 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let mut words = Words { rest: line };
        let Some(key) = words.next() else { continue };
        if key[0] == b'#' {
            continue;
        }
        let starts_at_column_0 = line.first() == key.first();
        match key {
            b"v" | b"vn" => {
                let mut xyz = [0f32; 3];
                for x in &mut xyz {
                    *x = float(words.next()?)?;
                }
                if words.next().is_some() {
                    return None; // w or vertex colours
                }
                if key == b"v" { &mut c.pos } else { &mut c.nrm }.extend_from_slice(&xyz);
            }
            b"f" => {
                let mut corners = [Corner { v: 0, n: 0 }; 4];
                let mut k = 0;
                for w in words {
                    if k == 4 {
                        return None; // polygons: tobj
                    }
                    corners[k] = corner(w)?;
                    k += 1;
                }
                if k < 3
                    || corners[..k]
                        .iter()
                        .any(|q| (q.n == MISSING) != (corners[0].n == MISSING))
                {
                    return None;
                }
                c.faces.push([corners[0], corners[1], corners[2]]);
                if k == 4 {
                    c.faces.push([corners[0], corners[2], corners[3]]);
                }
            }
            b"o" | b"g" if starts_at_column_0 => {
                let s = std::str::from_utf8(line).ok()?;
                let name = s[1..].trim();
                c.mark(Marker::Name(if name.is_empty() {
                    "unnamed_object".into()
                } else {
                    name.into()
                }));
            }
            b"usemtl" if starts_at_column_0 => {
                let name = rest_of_line(line)?;
                if name.is_empty() {
                    return None;
                }
                c.mark(Marker::UseMtl(name));
            }
            b"mtllib" if starts_at_column_0 => {
                let lib = rest_of_line(line)?;
                c.mark(Marker::MtlLib(lib));
            }
            b"s" => {}
            _ => return None,
        }
    }
    Some(c)
}

/// Splits `buf` into about `parts` pieces at line ends.
fn split_lines(buf: &[u8], parts: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(parts);
    let mut start = 0;
    for k in 1..parts {
        let mut cut = (buf.len() * k / parts).max(start);
        while cut < buf.len() && buf[cut] != b'\n' {
            cut += 1;
        }
        let cut = (cut + 1).min(buf.len());
        out.push(&buf[start..cut]);
        start = cut;
    }
    out.push(&buf[start..]);
    out
}

/// A model to export: its faces and what tobj's checks would see when it ended.
struct Job {
    faces: Vec<[Corner; 3]>,
    name: String,
    mat_id: Option<usize>,
    /// Positions defined when the model ended (faces may refer only to those).
    pos_limit: usize,
    /// Normal floats defined when the model ended.
    nrm_len: usize,
}

/// tobj's `export_faces`: vertices in first-use order, keyed by (position, normal). `None`
/// when an index is out of range (tobj reports that error).
fn export(job: Job, pos: &[f32], nrm: &[f32]) -> Option<tobj::Model> {
    let Job {
        faces,
        name,
        mat_id,
        pos_limit,
        nrm_len,
    } = job;
    let mut mesh = tobj::Mesh {
        material_id: mat_id,
        ..Default::default()
    };
    // When n == v throughout (or there are no normals), a flat table over the model's range of
    // positions does the job of tobj's hash map; objects usually use a contiguous range, so the
    // table is about as long as the model.
    let (lo, hi) = faces
        .iter()
        .flatten()
        .fold((u32::MAX, 0), |(lo, hi), c| (lo.min(c.v), hi.max(c.v)));
    let range = if lo <= hi { (hi - lo) as usize + 1 } else { 0 };
    let keyed_by_v = range <= 24 * faces.len().max(1) && faces.iter().flatten().all(|c| c.n == MISSING || c.n == c.v);
    let mut by_v: Vec<u32> = if keyed_by_v { vec![MISSING; range] } else { Vec::new() };
    let mut by_pair: HashMap<(u32, u32), u32> = HashMap::new();
    let mut next = 0u32;
    mesh.indices.reserve(faces.len() * 3);
    for c in faces.iter().flatten() {
        let slot = if keyed_by_v {
            &mut by_v[(c.v - lo) as usize]
        } else {
            by_pair.entry((c.v, c.n)).or_insert(MISSING)
        };
        if *slot == MISSING {
            let v = c.v as usize;
            if v >= pos_limit {
                return None;
            }
            mesh.positions.extend_from_slice(&pos[3 * v..3 * v + 3]);
            if nrm_len > 0 && c.n != MISSING {
                let n = c.n as usize;
                if 3 * n + 2 >= nrm_len {
                    return None;
                }
                mesh.normals.extend_from_slice(&nrm[3 * n..3 * n + 3]);
            }
            *slot = next;
            next += 1;
        }
        mesh.indices.push(*slot);
    }
    Some(tobj::Model::new(mesh, name))
}

/// tobj's state while replaying the file.
struct Assembler<'a> {
    dir: &'a Path,
    pos: Vec<f32>,
    nrm: Vec<f32>,
    name: String,
    mat_id: Option<usize>,
    faces: Vec<[Corner; 3]>,
    faces_pos_limit: usize,
    jobs: Vec<Job>,
    materials: Vec<tobj::Material>,
    mat_map: HashMap<String, usize>,
    mtl_error: Option<tobj::LoadError>,
}

impl Assembler<'_> {
    /// tobj's `pop_model`: the faces so far become a model. The export itself (first-use
    /// vertex order) waits for the end of the file, so that every model exports in parallel.
    fn pop_model(&mut self) {
        self.jobs.push(Job {
            faces: std::mem::take(&mut self.faces),
            name: self.name.clone(),
            mat_id: self.mat_id,
            pos_limit: self.faces_pos_limit,
            nrm_len: self.nrm.len(),
        });
    }

    fn replay(&mut self, chunk: Chunk) -> Option<()> {
        let base = self.pos.len() / 3;
        self.pos.extend_from_slice(&chunk.pos);
        self.nrm.extend_from_slice(&chunk.nrm);
        let mut done = 0;
        for mark in chunk.marks {
            self.faces.extend_from_slice(&chunk.faces[done..mark.faces_before]);
            done = mark.faces_before;
            let defined = base + mark.pos_before as usize;
            match mark.marker {
                Marker::Name(n) => {
                    if !self.faces.is_empty() {
                        self.faces_pos_limit = defined;
                        self.pop_model();
                    }
                    self.name = n;
                }
                Marker::UseMtl(m) => {
                    let new_mat = self.mat_map.get(&m).copied();
                    if self.mat_id != new_mat && !self.faces.is_empty() {
                        self.faces_pos_limit = defined;
                        self.pop_model();
                    }
                    self.mat_id = new_mat;
                }
                Marker::MtlLib(lib) => match super::mtl::load_mtl(&self.dir.join(lib)) {
                    Ok((mut mats, map)) => {
                        let offset = self.materials.len();
                        self.materials.append(&mut mats);
                        for (k, v) in map {
                            self.mat_map.insert(k, v + offset);
                        }
                    }
                    Err(e) => self.mtl_error = Some(e),
                },
            }
        }
        self.faces.extend_from_slice(&chunk.faces[done..]);
        Some(())
    }
}

/// Models and materials, as `tobj::load_obj_buf` returns them.
pub type Parsed = (Vec<tobj::Model>, Result<Vec<tobj::Material>, tobj::LoadError>);

/// Parses `path`; `Ok(None)` when the file is outside the fast subset (use tobj).
pub fn load<R: Read + Send>(path: &Path, mut reader: R) -> std::io::Result<Option<Parsed>> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut asm = Assembler {
        dir,
        pos: Vec::new(),
        nrm: Vec::new(),
        name: "unnamed_object".into(),
        mat_id: None,
        faces: Vec::new(),
        faces_pos_limit: 0,
        jobs: Vec::new(),
        materials: Vec::new(),
        mat_map: HashMap::new(),
        mtl_error: None,
    };
    let parts = rayon::current_num_threads().max(1) * 4;
    // Fill a block (reading only what is there: no 64 MiB of zeroes for a small file).
    let fill = |reader: &mut R, buf: &mut Vec<u8>| -> std::io::Result<bool> {
        let want = BLOCK.saturating_sub(buf.len()).max(4096);
        let n = reader.take(want as u64).read_to_end(buf)?;
        Ok(n < want) // end of file
    };
    let mut buf: Vec<u8> = Vec::new();
    let mut eof = fill(&mut reader, &mut buf)?;
    // A three-stage pipeline: while block k is parsed on all cores, block k+1 is read and the
    // chunks of block k-1 are appended to the models (replay is sequential, in file order).
    let mut parsed: Option<Vec<Chunk>> = None;
    loop {
        let end = if eof {
            buf.len()
        } else {
            buf.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
        };
        // The partial last line starts the next block.
        let mut next = buf[end..].to_vec();
        let previous = parsed.take();
        let ((chunks, read), replayed) = rayon::join(
            || {
                rayon::join(
                    || -> Option<Vec<Chunk>> {
                        split_lines(&buf[..end], parts)
                            .into_par_iter()
                            .map(parse_chunk)
                            .collect()
                    },
                    || if eof { Ok(true) } else { fill(&mut reader, &mut next) },
                )
            },
            || previous.map_or(Some(()), |chunks| chunks.into_iter().try_for_each(|c| asm.replay(c))),
        );
        if replayed.is_none() {
            return Ok(None);
        }
        let Some(chunks) = chunks else { return Ok(None) };
        parsed = Some(chunks);
        if eof {
            break;
        }
        eof = read?;
        buf = next;
    }
    if let Some(chunks) = parsed {
        if chunks.into_iter().try_for_each(|c| asm.replay(c)).is_none() {
            return Ok(None);
        }
    }
    asm.faces_pos_limit = asm.pos.len() / 3;
    asm.pop_model();
    let (pos, nrm) = (&asm.pos, &asm.nrm);
    let models: Option<Vec<tobj::Model>> = std::mem::take(&mut asm.jobs)
        .into_par_iter()
        .map(|j| export(j, pos, nrm))
        .collect();
    let Some(models) = models else { return Ok(None) };
    let mtl = if !asm.materials.is_empty() {
        Ok(asm.materials)
    } else if let Some(e) = asm.mtl_error {
        Err(e)
    } else {
        Ok(Vec::new())
    };
    Ok(Some((models, mtl)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_is_std_parse_bit_for_bit() {
        let mut cases: Vec<String> = [
            "0",
            "-0",
            "1",
            "-1.5",
            ".5",
            "5.",
            "0.1",
            "3.14159",
            "-1.02095",
            "16777216",
            "16777217",
            "1234567.8",
            "0.0000001",
            "1e5",
            "1E-3",
            "nan",
            "inf",
            "-inf",
            "+2",
            "12345678901",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut x: u64 = 1;
        for _ in 0..20000 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let digits = (x >> 33) % 100_000_000;
            let dot = ((x >> 20) % 9) as usize;
            let mut s = digits.to_string();
            if dot < s.len() {
                s.insert(s.len() - dot, '.');
            }
            if x & 1 == 0 {
                s.insert(0, '-');
            }
            cases.push(s);
        }
        for c in cases {
            let want = c.parse::<f32>().ok().map(f32::to_bits);
            assert_eq!(float(c.as_bytes()).map(f32::to_bits), want, "{c}");
        }
    }

    #[test]
    fn index_is_one_based_and_positive() {
        assert_eq!(index(b"1"), Some(0));
        assert_eq!(index(b"4294967295"), None);
        assert_eq!(index(b"0"), None);
        assert_eq!(index(b"-1"), None);
        assert_eq!(index(b"12a"), None);
    }
}
