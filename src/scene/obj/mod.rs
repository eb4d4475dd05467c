//! OBJ loading: the project's parallel parser (the whole grammar: `v`, `vt`, `vn`, faces in
//! all four corner forms with relative indices and polygons of any size, `o`, `g`, `s`,
//! `usemtl`, several `mtllib`s, `\` continuations, CRLF), MTL libraries through the project's
//! MTL parser, and tobj as the reference it is checked against. Where whitted deliberately
//! differs from tobj: concave polygons are ear-clipped (tobj fans them, covering the notch);
//! `\` continues a line; `vt` may have one value; `usemtl` of a name no library defines is a
//! model cut with a warning (tobj silently merges it with its neighbours); statements tobj
//! rejects (`l` with texture indices, free-form curves) are skipped with a warning.

mod assemble;
mod number;
mod parse;
mod reference;
mod single_index;
mod triangles;

use super::file_read::read_at;
use super::{AlphaMap, Image, Maps, Material, Mesh, TextureRef};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One model of an OBJ file (an `o`/`g` with one material), single-indexed: vertex `i` has
/// position `positions[3i..]`, normal `normals[3i..]` and texture coordinates `uvs[2i..]`
/// (either may be empty), in first-use order of the file's (v, vt, vn) triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjModel {
    /// The `o` or `g` name (`unnamed_object` before any).
    pub name: String,
    /// The `usemtl` name in force.
    pub material: Option<String>,
    /// Flat `xyz`.
    pub positions: Vec<f32>,
    /// Flat `xyz`, or empty.
    pub normals: Vec<f32>,
    /// Flat `uv`, or empty.
    pub uvs: Vec<f32>,
    /// Triangles, three vertex numbers each.
    pub indices: Vec<u32>,
}

/// A parsed OBJ file.
#[derive(Clone, Debug, Default)]
pub struct ObjData {
    /// Its models, in file order.
    pub models: Vec<ObjModel>,
    /// The `mtllib` statements' text, in file order.
    pub mtllibs: Vec<String>,
    /// What was skipped, with line numbers.
    pub warnings: Vec<String>,
}

/// A mesh from an OBJ with the index of its material in the list passed to [`load`]
/// (`None`: the file gave it none).
pub struct LoadedMesh {
    /// The mesh.
    pub mesh: Mesh,
    /// Its MTL material, as an index into the scene's materials.
    pub material: Option<u32>,
}

/// Which OBJ parser to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parser {
    /// The project's parallel parser.
    Fast,
    /// tobj only (the reference).
    Tobj,
}

/// Where an OBJ's materials, their images and the loader's warnings go.
pub struct Library<'a> {
    /// The scene's materials: the OBJ's MTL materials are appended (or shared).
    pub materials: &'a mut Vec<Material>,
    /// The scene's images: the maps' files are appended (each file once).
    pub images: &'a mut Vec<Image>,
    /// Problems that do not stop the render.
    pub warnings: &'a mut Vec<String>,
}

/// Loads every object of an OBJ file, its materials and their images into `library`.
pub fn load(path: &Path, library: Library) -> Result<Vec<LoadedMesh>> {
    load_with(path, library, Parser::Fast)
}

/// Reads and parses an OBJ file with the chosen parser.
pub fn parse(path: &Path, parser: Parser) -> Result<ObjData> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(obj_error(path, "is a directory, not an OBJ file"));
    }
    match parser {
        Parser::Fast => parse_fast(path),
        Parser::Tobj => reference::parse(path),
    }
}

fn obj_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Obj {
        path: path.into(),
        message: message.into(),
    }
}

/// Whether a line starts at `p` in `text`, which begins at file offset `offset` (the file's
/// text begins at `origin`, past any byte-order mark; a `\` before the line end continues the
/// previous line, so no line starts after it).
fn line_starts_at(text: &[u8], offset: usize, origin: usize, p: usize) -> bool {
    if p + offset == origin {
        return true;
    }
    let before = |k: usize| (p >= k).then(|| text[p - k]);
    before(1) == Some(b'\n') && before(2) != Some(b'\\') && !(before(2) == Some(b'\r') && before(3) == Some(b'\\'))
}

/// Bytes each parallel task parses (enough to make a task's set-up cheap).
const PIECE: u64 = 4 << 20;

/// Bytes a task reads at a time: the copy out of the page cache lands in the core's own cache,
/// and the parse reads it there (docs/ARCHITECTURE.md, "OBJ loading").
const WINDOW: usize = 256 << 10;

/// Reads and parses the file in pieces on all cores, each task reading its own piece (reading
/// from the page cache is a copy, which one core does at half the speed of two). A piece holds
/// the statements that start in its nominal range, reading on past its end to finish the last
/// one.
fn read_chunks(path: &Path, piece: u64, window: usize) -> Result<Vec<parse::Chunk>> {
    use std::cell::RefCell;
    let io = |e| Error::io(path, e);
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let mut head = [0u8; 3];
    let n = read_at(&file, &mut head, 0).map_err(io)?;
    let bom = match &head[..n] {
        [0xEF, 0xBB, 0xBF] => 3,
        [0xFF, 0xFE, ..] | [0xFE, 0xFF, ..] => {
            return Err(obj_error(path, "is UTF-16 encoded; OBJ files must be UTF-8 (or ASCII)"))
        }
        _ => 0,
    };
    thread_local! {
        static BUF: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    }
    let pieces = len.div_ceil(piece).max(1);
    (0..pieces)
        .into_par_iter()
        .map(|k| {
            let nominal = (k * piece).max(bom)..((k + 1) * piece).min(len);
            BUF.with(|buf| read_piece(&file, len, bom, nominal, window, &mut buf.borrow_mut()))
        })
        .collect::<std::io::Result<Vec<_>>>()
        .map_err(io)
}

/// The statements that start in the file range `nominal` (of a file of `len` bytes whose text
/// begins at `bom`), read `window` bytes at a time into `buf`, each window parsed up to its
/// last line start before the next is read.
fn read_piece(
    file: &std::fs::File,
    len: u64,
    bom: u64,
    nominal: std::ops::Range<u64>,
    window: usize,
    buf: &mut Vec<u8>,
) -> std::io::Result<parse::Chunk> {
    if nominal.is_empty() {
        return Ok(parse::Chunk::default());
    }
    let mut chunk = parse::Chunk::for_bytes((nominal.end - nominal.start) as usize);
    // `buf[..filled]` is the file from offset `base`, starting three bytes before the piece
    // (to see whether a line starts at its first byte); its statements from `cursor` on are
    // not parsed yet.
    let mut base = nominal.start.saturating_sub(3).max(bom);
    let mut filled = 0;
    let mut cursor = None;
    let mut size = window.max(1);
    loop {
        if buf.len() < size {
            buf.resize(size, 0);
        }
        filled += read_at(file, &mut buf[filled..size], base + filled as u64)?;
        // The file's end (or a short read: the file shrank while being read): every statement
        // left is this piece's.
        let eof = filled < size || base + filled as u64 >= len;
        let text = &buf[..filled];
        let starts = |p: usize| line_starts_at(text, base as usize, bom as usize, p);
        let first = match cursor {
            Some(c) => c,
            None => match ((nominal.start - base) as usize..=filled).find(|&p| starts(p)) {
                Some(p) => p,
                None if eof => return Ok(chunk),
                None => {
                    size *= 2; // the statement before the piece's first is long: read further
                    continue;
                }
            },
        };
        cursor = Some(first);
        let tail = (nominal.end - base) as usize;
        let end = (first.max(tail)..=filled).find(|&p| starts(p));
        if let Some(end) = end.or(eof.then_some(filled)) {
            chunk.parse(&text[first..end.max(first)]);
            return Ok(chunk);
        }
        match (first + 1..=filled).rev().find(|&p| starts(p)) {
            Some(last) => {
                chunk.parse(&text[first..last]);
                if chunk.error.is_some() {
                    return Ok(chunk);
                }
                let keep = last.saturating_sub(3);
                buf.copy_within(keep..filled, 0);
                base += keep as u64;
                filled -= keep;
                cursor = Some(last - keep);
            }
            None => size *= 2, // a statement longer than the window
        }
    }
}

fn parse_fast(path: &Path) -> Result<ObjData> {
    let chunks = read_chunks(path, PIECE, WINDOW)?;
    assemble::assemble(chunks).map_err(|p| match p {
        assemble::Problem::Line(line, message) => obj_error(path, format!("line {line}: {message}")),
        assemble::Problem::IndexOutOfRange => {
            let text = std::fs::read(path).unwrap_or_default();
            obj_error(
                path,
                bad_face_line(&text).unwrap_or_else(|| "a face refers to an element that does not exist".into()),
            )
        }
    })
}

/// As [`load`], with a choice of parser.
pub fn load_with(path: &Path, library: Library, parser: Parser) -> Result<Vec<LoadedMesh>> {
    let Library {
        materials,
        images,
        warnings,
    } = library;
    let data = parse(path, parser)?;
    let shown = path.display();
    warnings.extend(data.warnings.iter().map(|w| format!("{shown}: {w}")));
    let by_name = load_libraries(path, &data.mtllibs, materials, images, warnings);
    let mut unknown: Vec<&str> = Vec::new();
    let mut material_of = Vec::with_capacity(data.models.len());
    for model in &data.models {
        let found = model.material.as_deref().and_then(|name| {
            let found = by_name.get(name).copied();
            if found.is_none() && !unknown.contains(&name) {
                unknown.push(name);
            }
            found
        });
        material_of.push(found);
    }
    for name in unknown {
        warnings.push(format!(
            "{shown}: usemtl '{name}' is not defined by any material library; its faces use the default material"
        ));
    }
    let meshes: Vec<Result<(LoadedMesh, usize, Option<String>)>> = data
        .models
        .into_par_iter()
        .zip(material_of)
        .map(|(m, material)| {
            let bad = |message| obj_error(path, message);
            let (mut mesh, dropped) = Mesh::new(m.name, m.positions, m.normals, m.indices).map_err(bad)?;
            let mut warning = None;
            if !m.uvs.is_empty() {
                if m.uvs.par_iter().all(|x| x.is_finite()) {
                    mesh = mesh.with_uvs(m.uvs).map_err(bad)?;
                } else {
                    warning = Some(format!(
                        "{shown}: object '{}' has a texture coordinate that is not a number; its vt are ignored",
                        mesh.name
                    ));
                }
            }
            Ok((LoadedMesh { mesh, material }, dropped, warning))
        })
        .collect();
    let mut loaded = Vec::with_capacity(meshes.len());
    let mut dropped = 0;
    for m in meshes {
        let (m, d, w) = m?;
        dropped += d;
        warnings.extend(w);
        if m.mesh.triangle_count() > 0 {
            loaded.push(m);
        }
    }
    if dropped > 0 {
        warnings.push(format!("{shown}: skipped {dropped} degenerate (zero-area) faces"));
    }
    if loaded.is_empty() {
        return Err(obj_error(
            path,
            "no triangles to render (the file has no faces, or only points and lines)",
        ));
    }
    Ok(loaded)
}

/// The MTL files an `mtllib` statement names: the whole rest of the line if that is a file
/// (a name with spaces), else each word.
fn library_files(dir: &Path, statement: &str) -> Vec<PathBuf> {
    let whole = dir.join(statement.replace('\\', "/"));
    if whole.is_file() {
        return vec![whole];
    }
    statement
        .split_whitespace()
        .map(|w| dir.join(w.replace('\\', "/")))
        .collect()
}

/// Loads the OBJ's material libraries into `materials` (a material already there, from the
/// same library loaded for another mesh, is shared), decodes the images their maps name into
/// `images` (each file once, in parallel), and gives each material name's scene index (the
/// first library to define a name wins).
fn load_libraries(
    path: &Path,
    mtllibs: &[String],
    materials: &mut Vec<Material>,
    images: &mut Vec<Image>,
    warnings: &mut Vec<String>,
) -> HashMap<String, u32> {
    use super::mtl::{MapKey, MtlMaterial};
    let dir = path.parent().unwrap_or(Path::new("."));
    let shown = path.display();
    let mut libraries: Vec<(PathBuf, Vec<MtlMaterial>)> = Vec::new();
    for statement in mtllibs {
        if statement.is_empty() {
            warnings.push(format!("{shown}: mtllib without a file name (skipped)"));
            continue;
        }
        for file in library_files(dir, statement) {
            match super::mtl::load_mtl(&file) {
                Ok((mtls, problems)) => {
                    warnings.extend(problems);
                    libraries.push((file.parent().unwrap_or(dir).to_path_buf(), mtls));
                }
                Err(_) => {
                    let why = if file.is_dir() {
                        "is a folder"
                    } else {
                        "cannot be opened"
                    };
                    warnings.push(format!(
                        "{shown}: material library {} {why}; its materials are the default material",
                        file.display()
                    ));
                }
            }
        }
    }
    // Every map's file, found as exporters write names; the ones not yet decoded, once each.
    let mut unsupported: Vec<(&'static str, usize)> = Vec::new();
    let mut located: HashMap<(usize, usize, usize), PathBuf> = HashMap::new();
    let mut to_decode: Vec<PathBuf> = Vec::new();
    for (l, (mtl_dir, mtls)) in libraries.iter().enumerate() {
        for (k, m) in mtls.iter().enumerate() {
            for (j, map) in m.maps.iter().enumerate() {
                if let MapKey::Unsupported(kind) = map.key {
                    match unsupported.iter_mut().find(|u| u.0 == kind) {
                        Some(u) => u.1 += 1,
                        None => unsupported.push((kind, 1)),
                    }
                    continue;
                }
                match super::texture::find(mtl_dir, &map.file) {
                    Some(p) => {
                        if !images.iter().any(|i| i.path == p) && !to_decode.contains(&p) {
                            to_decode.push(p.clone());
                        }
                        located.insert((l, k, j), p);
                    }
                    None => warnings.push(format!(
                        "{shown}: material '{}': texture '{}' not found (looked in {}, ignoring case, and by its base name); the material keeps its constant colour",
                        m.name,
                        map.file,
                        mtl_dir.display()
                    )),
                }
            }
        }
    }
    for (kind, count) in unsupported {
        warnings.push(format!(
            "{shown}: {kind} maps of {} are not applied: not part of Whitted's model",
            if count == 1 {
                "1 material".to_string()
            } else {
                format!("{count} materials")
            }
        ));
    }
    let decoded: Vec<(PathBuf, std::result::Result<Image, String>)> = to_decode
        .into_par_iter()
        .map(|p| {
            let r = Image::load(&p);
            (p, r)
        })
        .collect();
    let mut failed: Vec<PathBuf> = Vec::new();
    for (p, r) in decoded {
        match r {
            Ok(img) => images.push(img),
            Err(why) => {
                warnings.push(format!(
                    "texture {}: {why}; its materials keep their constant colours",
                    p.display()
                ));
                failed.push(p);
            }
        }
    }
    let mut by_name = HashMap::new();
    for (l, (_, mtls)) in libraries.iter().enumerate() {
        for (k, m) in mtls.iter().enumerate() {
            let texture = |key: MapKey| -> Option<TextureRef> {
                let j = m.maps.iter().rposition(|s| s.key == key)?;
                let p = located.get(&(l, k, j))?;
                let image = images.iter().position(|i| &i.path == p)? as u32;
                Some(TextureRef {
                    image,
                    clamp: m.maps[j].clamp,
                })
            };
            let mut maps = Maps {
                kd: texture(MapKey::Kd),
                ka: texture(MapKey::Ka),
                ks: texture(MapKey::Ks),
                ns: texture(MapKey::Ns),
                alpha: None,
            };
            // Without map_Ka the ambient term follows map_Kd (as `Ka` follows `Kd`).
            maps.ka = maps.ka.or(maps.kd);
            let scale = super::mtl::alpha_scale(m);
            maps.alpha = match texture(MapKey::D) {
                Some(t) => Some(AlphaMap { texture: t, scale }),
                // A colour map whose alpha channel has holes (foliage exported this way).
                None => maps
                    .kd
                    .filter(|t| images[t.image as usize].is_translucent())
                    .map(|t| AlphaMap { texture: t, scale }),
            };
            let mut material = super::mtl::from_mtl(m, maps.alpha.is_some());
            material.maps = maps;
            let index = match materials.iter().position(|e| *e == material) {
                Some(i) => i,
                None => {
                    materials.push(material);
                    materials.len() - 1
                }
            };
            by_name.entry(m.name.clone()).or_insert(index as u32);
        }
    }
    by_name
}

/// The first face line whose vertex, texture or normal index is out of range, described with
/// its line number (relative indices counted back from the elements read so far).
fn bad_face_line(text: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(text);
    let (mut v, mut vt, mut vn) = (0i64, 0i64, 0i64);
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => v += 1,
            Some("vt") => vt += 1,
            Some("vn") => vn += 1,
            Some("f") => {
                let kinds = [
                    (v, "vertex", "vertices"),
                    (vt, "texture coordinate", "texture coordinates"),
                    (vn, "normal", "normals"),
                ];
                for corner in words {
                    for (part, (count, one, many)) in corner.split('/').zip(kinds) {
                        let Ok(n) = part.parse::<i64>() else { continue };
                        let resolved = if n < 0 { count + n + 1 } else { n };
                        if resolved < 1 || resolved > count {
                            let defined = if count == 1 {
                                format!("1 {one} is")
                            } else {
                                format!("{count} {many} are")
                            };
                            return Some(format!(
                                "line {}: face refers to {one} {n}, but {defined} defined by then",
                                k + 1
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The models of the file at `path`, read in pieces and windows of these sizes.
    fn models(path: &Path, piece: u64, window: usize) -> Vec<ObjModel> {
        match assemble::assemble(read_chunks(path, piece, window).unwrap()) {
            Ok(d) => d.models,
            Err(assemble::Problem::Line(l, m)) => panic!("line {l}: {m}"),
            Err(_) => panic!("index out of range"),
        }
    }

    #[test]
    fn pieces_of_any_size_parse_as_one() {
        let text = "\u{feff}v 0 0 0\r\nv 1 \\\n 0 0\nv 0 1 0\\\r\n\nvt 0 0\no a b\nf 1/1 2/1 \\\n\\\n 3/1\n# c\\\nf 1 2 3\ng\nf -3 -2 -1";
        let dir = std::env::temp_dir().join(format!("whitted-pieces-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.obj");
        std::fs::write(&path, text).unwrap();
        let whole = models(&path, 1 << 20, 1 << 20);
        assert_eq!(whole.len(), 2);
        assert_eq!(whole[0].indices.len(), 3);
        for piece in 1..text.len() as u64 + 2 {
            for window in [1, 2, 3, 4, 5, 8, 13, 32, 1 << 20] {
                let got = models(&path, piece, window);
                assert_eq!(got, whole, "pieces of {piece} bytes, windows of {window}");
            }
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    /// A statement longer than a window (and than a piece) is read whole, by reading further:
    /// a polygon of 200,000 corners on one line, between ordinary lines, with the default
    /// window and piece and with smaller ones.
    #[test]
    fn a_statement_longer_than_a_window_is_read_whole() {
        let dir = std::env::temp_dir().join(format!("whitted-long-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let n = 200_000;
        let mut text = String::from("# a regular polygon\n");
        for k in 0..n {
            let a = k as f64 * std::f64::consts::TAU / n as f64;
            text += &format!("v {:.9} {:.9} 0\n", a.cos(), a.sin());
        }
        text += "f";
        for k in 1..=n {
            text += &format!(" {k}");
        }
        text += "\nv 0 0 1\nf 1 2 -1\n";
        assert!(text.len() > 2 * WINDOW);
        let path = dir.join("long.obj");
        std::fs::write(&path, &text).unwrap();
        for (piece, window) in [(PIECE, WINDOW), (1 << 20, 64 << 10), (300_000, 4 << 10)] {
            let got = models(&path, piece, window);
            assert_eq!(got.len(), 1);
            // The polygon's n - 2 triangles and the last face's one.
            assert_eq!(
                got[0].indices.len(),
                3 * (n - 1),
                "pieces of {piece}, windows of {window}"
            );
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    /// Files whose corners give each position one texture coordinate and normal take the
    /// whole-file path (the file's arrays as they are, or gathered per position); with one
    /// unused vertex more they take the per-model one. Both must give the same model, split
    /// into pieces anywhere.
    #[test]
    fn the_whole_file_path_gives_the_general_paths_model() {
        let dir = std::env::temp_dir().join(format!("whitted-whole-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut body = String::new();
        for k in 0..6 {
            body += &format!("v {k} {} 0\nvn 0 0 1\nvt 0.{k} 0.5\n", k * k);
        }
        body += "vn 1 0 0\nvt 1 1\n"; // one more normal and texture coordinate than positions
                                      // `m` is a texture coordinate of the position's own (not its number).
        for form in ["{}", "{}//{}", "{}/{}/{}", "{}/{}", "{}/m/{}", "{}/m"] {
            let corner = |i: usize| form.replace("{}", &i.to_string()).replace('m', &(8 - i).to_string());
            let mut faces = String::new();
            for t in [[1, 2, 3], [2, 4, 3], [4, 5, 6], [6, 5, 1]] {
                faces += &format!("f {} {} {}\n", corner(t[0]), corner(t[1]), corner(t[2]));
            }
            let read = |text: &str, piece: u64, window: usize| {
                let path = dir.join("w.obj");
                std::fs::write(&path, text).unwrap();
                models(&path, piece, window)
            };
            let whole = format!("{body}{faces}");
            let general = read(&format!("{whole}v 9 9 9\n"), 1 << 20, 1 << 20);
            assert_eq!(general.len(), 1);
            assert_eq!(general[0].positions.len(), 18, "{form}");
            assert_eq!(
                general[0].normals.is_empty(),
                !form.contains("//") && form.matches('/').count() < 2
            );
            for piece in 1..whole.len() as u64 + 2 {
                let window = [7, 40, 1 << 20][piece as usize % 3];
                assert_eq!(read(&whole, piece, window), general, "{form}, pieces of {piece} bytes");
            }
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
