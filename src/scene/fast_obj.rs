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

enum Item {
    Tri([Corner; 3]),
    /// `o`/`g`: a new model name.
    Name(String),
    UseMtl(String),
    MtlLib(String),
}

#[derive(Default)]
struct Chunk {
    pos: Vec<f32>,
    nrm: Vec<f32>,
    items: Vec<Item>,
    /// Positions defined before each item (relative to the chunk), for tobj's bounds checks.
    pos_before: Vec<u32>,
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

fn parse_chunk(text: &[u8]) -> Option<Chunk> {
    let mut c = Chunk::default();
    for raw in text.split(|&b| b == b'\n') {
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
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
                c.pos_before.push((c.pos.len() / 3) as u32);
                c.items.push(Item::Tri([corners[0], corners[1], corners[2]]));
                if k == 4 {
                    c.pos_before.push((c.pos.len() / 3) as u32);
                    c.items.push(Item::Tri([corners[0], corners[2], corners[3]]));
                }
            }
            b"o" | b"g" if starts_at_column_0 => {
                let s = std::str::from_utf8(line).ok()?;
                let name = s[1..].trim();
                c.pos_before.push((c.pos.len() / 3) as u32);
                c.items.push(Item::Name(if name.is_empty() {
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
                c.pos_before.push((c.pos.len() / 3) as u32);
                c.items.push(Item::UseMtl(name));
            }
            b"mtllib" if starts_at_column_0 => {
                c.pos_before.push((c.pos.len() / 3) as u32);
                c.items.push(Item::MtlLib(rest_of_line(line)?));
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

/// tobj's state while replaying the file.
struct Assembler<'a> {
    dir: &'a Path,
    pos: Vec<f32>,
    nrm: Vec<f32>,
    name: String,
    mat_id: Option<usize>,
    faces: Vec<[Corner; 3]>,
    faces_pos_limit: usize,
    models: Vec<tobj::Model>,
    materials: Vec<tobj::Material>,
    mat_map: HashMap<String, usize>,
    mtl_error: Option<tobj::LoadError>,
}

impl Assembler<'_> {
    /// tobj's `pop_model`: the faces so far become a model with first-use vertex order.
    /// `None` when an index is out of range (tobj reports that error).
    fn pop_model(&mut self) -> Option<()> {
        let limit = self.faces_pos_limit;
        let mut mesh = tobj::Mesh {
            material_id: self.mat_id,
            ..Default::default()
        };
        let with_normals = self.faces.first().is_some_and(|f| f[0].n != MISSING) && !self.nrm.is_empty();
        // Vertices are keyed by (v, n); when n == v throughout (or there are no normals) a
        // flat table indexed by v does the job of tobj's hash map.
        // (A table as long as every position so far only pays for big models.)
        let keyed_by_v =
            self.faces.len() * 24 >= limit && self.faces.iter().flatten().all(|c| c.n == MISSING || c.n == c.v);
        let mut by_v: Vec<u32> = if keyed_by_v { vec![MISSING; limit] } else { Vec::new() };
        let mut by_pair: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = 0u32;
        mesh.indices.reserve(self.faces.len() * 3);
        for c in self.faces.iter().flatten() {
            let slot = if keyed_by_v {
                by_v.get_mut(c.v as usize)?
            } else {
                by_pair.entry((c.v, c.n)).or_insert(MISSING)
            };
            if *slot == MISSING {
                let v = c.v as usize;
                if v >= limit {
                    return None;
                }
                mesh.positions.extend_from_slice(&self.pos[3 * v..3 * v + 3]);
                if with_normals && c.n != MISSING {
                    let n = c.n as usize;
                    if 3 * n + 2 >= self.nrm.len() {
                        return None;
                    }
                    mesh.normals.extend_from_slice(&self.nrm[3 * n..3 * n + 3]);
                }
                *slot = next;
                next += 1;
            }
            mesh.indices.push(*slot);
        }
        self.models.push(tobj::Model::new(mesh, self.name.clone()));
        self.faces.clear();
        Some(())
    }

    fn replay(&mut self, chunk: Chunk) -> Option<()> {
        let base = self.pos.len() / 3;
        self.pos.extend_from_slice(&chunk.pos);
        self.nrm.extend_from_slice(&chunk.nrm);
        for (item, before) in chunk.items.into_iter().zip(chunk.pos_before) {
            let defined = base + before as usize;
            match item {
                Item::Tri(t) => self.faces.push(t),
                Item::Name(n) => {
                    if !self.faces.is_empty() {
                        self.faces_pos_limit = defined;
                        self.pop_model()?;
                    }
                    self.name = n;
                }
                Item::UseMtl(m) => {
                    let new_mat = self.mat_map.get(&m).copied();
                    if self.mat_id != new_mat && !self.faces.is_empty() {
                        self.faces_pos_limit = defined;
                        self.pop_model()?;
                    }
                    self.mat_id = new_mat;
                }
                Item::MtlLib(lib) => match tobj::load_mtl(self.dir.join(lib)) {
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
        Some(())
    }
}

/// Parses `path`; `Ok(None)` when the file is outside the fast subset (use tobj).
/// Models and materials, as `tobj::load_obj_buf` returns them.
pub type Parsed = (Vec<tobj::Model>, Result<Vec<tobj::Material>, tobj::LoadError>);

pub fn load(path: &Path, mut reader: impl Read) -> std::io::Result<Option<Parsed>> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut asm = Assembler {
        dir,
        pos: Vec::new(),
        nrm: Vec::new(),
        name: "unnamed_object".into(),
        mat_id: None,
        faces: Vec::new(),
        faces_pos_limit: 0,
        models: Vec::new(),
        materials: Vec::new(),
        mat_map: HashMap::new(),
        mtl_error: None,
    };
    let parts = rayon::current_num_threads().max(1) * 4;
    let mut buf: Vec<u8> = Vec::new();
    let mut eof = false;
    while !eof {
        // Fill a block (reading only what is there: no 64 MiB of zeroes for a small file),
        // keep the partial last line for the next one.
        let want = BLOCK.saturating_sub(buf.len()).max(4096);
        let n = (&mut reader).take(want as u64).read_to_end(&mut buf)?;
        eof = n < want;
        let end = if eof {
            buf.len()
        } else {
            buf.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
        };
        if end == 0 && !eof {
            continue; // one enormous line: keep reading
        }
        let chunks: Option<Vec<Chunk>> = split_lines(&buf[..end], parts)
            .into_par_iter()
            .map(parse_chunk)
            .collect();
        let Some(chunks) = chunks else { return Ok(None) };
        for c in chunks {
            if asm.replay(c).is_none() {
                return Ok(None);
            }
        }
        buf.drain(..end);
    }
    asm.faces_pos_limit = asm.pos.len() / 3;
    if asm.pop_model().is_none() {
        return Ok(None);
    }
    let mtl = if !asm.materials.is_empty() {
        Ok(asm.materials)
    } else if let Some(e) = asm.mtl_error {
        Err(e)
    } else {
        Ok(Vec::new())
    };
    Ok(Some((asm.models, mtl)))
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
