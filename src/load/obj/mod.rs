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
mod pieces;
mod plan;
mod reference;
mod single_index;
mod triangles;

use super::find_file::{self, Lookup};
use crate::error::{Error, Result};
use crate::page_buffer::PageBuffer;
use crate::scene::smooth::SmoothRun;
use crate::scene::{AlphaMap, BumpMap, Channel, Image, Maps, Material, Mesh, NormalMap, TextureRef, ALPHA_CUTOFF};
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
    pub positions: PageBuffer<f32>,
    /// Flat `xyz`, or empty.
    pub normals: PageBuffer<f32>,
    /// Flat `uv`, or empty.
    pub uvs: PageBuffer<f32>,
    /// Triangles, three vertex numbers each.
    pub indices: PageBuffer<u32>,
    /// The triangles' smoothing groups (`s`), in order; empty when every face is flat.
    pub smoothing: Vec<SmoothRun>,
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
    /// The files read: the mesh and its material libraries are appended (images are the
    /// scene's own record, `Image::path`).
    pub sources: &'a mut Vec<PathBuf>,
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

fn parse_fast(path: &Path) -> Result<ObjData> {
    let chunks = pieces::read_chunks(path, pieces::PIECE, pieces::WINDOW)?;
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
        sources,
    } = library;
    let data = parse(path, parser)?;
    let shown = path.display();
    warnings.extend(data.warnings.iter().map(|w| format!("{shown}: {w}")));
    let by_name = load_libraries(path, &data.mtllibs, materials, images, warnings, sources)?;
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
            let mut m = m;
            if m.normals.is_empty() {
                use crate::scene::smooth::{smooth_normals, Smoothed};
                match smooth_normals(&m.positions, &m.uvs, &m.indices, &m.smoothing) {
                    Some(Smoothed::Normals(n)) => m.normals = n.into(),
                    Some(Smoothed::Split(s)) => {
                        (m.positions, m.normals, m.indices, m.uvs) =
                            (s.positions.into(), s.normals.into(), s.indices.into(), s.uvs.into());
                    }
                    None => {}
                }
            }
            let (mut mesh, dropped) = Mesh::new(m.name, m.positions, m.normals, m.indices).map_err(bad)?;
            let mut warning = None;
            if !m.uvs.is_empty() {
                if crate::scene::mesh::all_finite(&m.uvs) {
                    mesh = mesh.with_finite_uvs(m.uvs).map_err(bad)?;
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

/// The MTL files an `mtllib` statement names, each found as exporters write names: the whole
/// rest of the line if that is a file (a name with spaces), else each word.
fn library_files(dir: &Path, statement: &str) -> Vec<Lookup> {
    let whole = find_file::find(dir, statement);
    if whole.path().is_some() || !statement.trim().contains(char::is_whitespace) {
        return vec![whole];
    }
    statement.split_whitespace().map(|w| find_file::find(dir, w)).collect()
}

/// One notice for each texture option of an MTL file that is parsed but not applied, naming
/// the option, the file and the first line that gives it.
fn option_notices(mtl_file: &Path, mtls: &[super::mtl::MtlMaterial]) -> Vec<String> {
    use super::map_options::Channel;
    use super::mtl::MapKey;
    let mut seen: Vec<(&'static str, usize)> = Vec::new();
    for map in mtls.iter().flat_map(|m| &m.maps) {
        let colour = matches!(map.key, MapKey::Ka | MapKey::Kd | MapKey::Ks);
        let mut not_applied = map.options.ignored.clone();
        if colour && map.options.lookup.channel != Channel::Default {
            not_applied.push("-imfchan");
        }
        for option in not_applied {
            if !seen.iter().any(|s| s.0 == option) {
                seen.push((option, map.line));
            }
        }
    }
    seen.sort_by_key(|s| s.1);
    seen.into_iter()
        .map(|(option, line)| {
            let why = match option {
                "-imfchan" => "colour maps read all three channels",
                "-type" => "reflection maps are not part of this renderer (mirrors are ray traced)",
                "-blendu" | "-blendv" => "textures are not blended across seams",
                "-t" => "turbulence is not applied",
                _ => "not applied",
            };
            format!(
                "{}: line {line}: texture option {option} is parsed but {why}",
                mtl_file.display()
            )
        })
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
    sources: &mut Vec<PathBuf>,
) -> Result<HashMap<String, u32>> {
    let libraries = read_libraries(path, mtllibs, warnings)?;
    sources.extend(libraries.iter().map(|(file, _)| file.clone()));
    let (located, to_decode) = locate_maps(path, &libraries, images, warnings);
    decode_images(to_decode, images, warnings);
    Ok(bind_materials(&libraries, &located, materials, images))
}

/// An MTL library's file and its materials.
type MtlLibrary = (PathBuf, Vec<super::mtl::MtlMaterial>);

/// Where each map statement's file is: by (library, material, statement).
type Located = HashMap<(usize, usize, usize), PathBuf>;

/// The libraries the OBJ's `mtllib` statements name, read; those that cannot be are warnings.
fn read_libraries(path: &Path, mtllibs: &[String], warnings: &mut Vec<String>) -> Result<Vec<MtlLibrary>> {
    let dir = find_file::folder_of(path);
    let shown = path.display();
    let mut libraries: Vec<MtlLibrary> = Vec::new();
    for statement in mtllibs {
        if statement.is_empty() {
            warnings.push(format!("{shown}: mtllib without a file name (skipped)"));
            continue;
        }
        for lookup in library_files(dir, statement) {
            let Some(file) = lookup.path() else {
                warnings.push(format!(
                    "{shown}: material library '{statement}' not found ({}); its materials are the default material",
                    lookup.tried()
                ));
                continue;
            };
            if let Lookup::Approximate(p) = &lookup {
                warnings.push(format!(
                    "{shown}: material library '{statement}' read from {}",
                    p.display()
                ));
            }
            match super::mtl::load_mtl(file) {
                Ok((mtls, problems)) => {
                    warnings.extend(problems);
                    libraries.push((file.to_path_buf(), mtls));
                }
                Err(Error::Io { cause, .. }) => warnings.push(format!(
                    "{shown}: material library {} cannot be read ({cause}); its materials are the default material",
                    file.display()
                )),
                // A value out of range: the file and line say which.
                Err(other) => return Err(other),
            }
        }
    }
    Ok(libraries)
}

/// Every map's file, found as exporters write names, and those not yet among `images` (each
/// once); maps outside the model and files not found are warnings.
fn locate_maps(
    path: &Path,
    libraries: &[MtlLibrary],
    images: &[Image],
    warnings: &mut Vec<String>,
) -> (Located, Vec<PathBuf>) {
    use super::mtl::MapKey;
    let shown = path.display();
    let mut unsupported: Vec<(&'static str, usize)> = Vec::new();
    let mut located: HashMap<(usize, usize, usize), PathBuf> = HashMap::new();
    let mut to_decode: Vec<PathBuf> = Vec::new();
    for (l, (mtl_file, mtls)) in libraries.iter().enumerate() {
        let mtl_dir = find_file::folder_of(mtl_file);
        warnings.extend(option_notices(mtl_file, mtls));
        for (k, m) in mtls.iter().enumerate() {
            for (j, map) in m.maps.iter().enumerate() {
                if let MapKey::Unsupported(kind) = map.key {
                    match unsupported.iter_mut().find(|u| u.0 == kind) {
                        Some(u) => u.1 += 1,
                        None => unsupported.push((kind, 1)),
                    }
                    continue;
                }
                let lookup = find_file::find(mtl_dir, &map.file);
                match lookup.path() {
                    Some(p) => {
                        let p = p.to_path_buf();
                        if !images.iter().any(|i| i.path == p) && !to_decode.contains(&p) {
                            if let Lookup::Approximate(_) = lookup {
                                warnings.push(format!(
                                    "material '{}': texture '{}' read from {}",
                                    m.name,
                                    map.file,
                                    p.display()
                                ));
                            }
                            to_decode.push(p.clone());
                        }
                        located.insert((l, k, j), p);
                    }
                    None => warnings.push(format!(
                        "{shown}: material '{}': texture '{}' not found ({}); the material keeps its constant colour",
                        m.name,
                        map.file,
                        lookup.tried()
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
    (located, to_decode)
}

/// Decodes `files` on all cores into `images`; an image that cannot be decoded is a warning.
fn decode_images(files: Vec<PathBuf>, images: &mut Vec<Image>, warnings: &mut Vec<String>) {
    let decoded: Vec<(PathBuf, std::result::Result<Image, String>)> = files
        .into_par_iter()
        .map(|p| {
            let r = Image::load(&p);
            (p, r)
        })
        .collect();
    for (p, r) in decoded {
        match r {
            Ok(img) => images.push(img),
            Err(why) => {
                warnings.push(format!(
                    "texture {}: {why}; its materials keep their constant colours",
                    p.display()
                ));
            }
        }
    }
}

/// The materials of `libraries` with their maps bound to `images`, added to `materials` (or
/// shared with an equal one there), and each material name's scene index (the first library to
/// define a name wins).
fn bind_materials(
    libraries: &[MtlLibrary],
    located: &Located,
    materials: &mut Vec<Material>,
    images: &[Image],
) -> HashMap<String, u32> {
    use super::mtl::MapKey;
    let mut by_name = HashMap::new();
    for (l, (_, mtls)) in libraries.iter().enumerate() {
        for (k, m) in mtls.iter().enumerate() {
            let texture = |key: MapKey| -> Option<TextureRef> {
                let j = m.maps.iter().rposition(|s| s.key == key)?;
                let p = located.get(&(l, k, j))?;
                let image = images.iter().position(|i| &i.path == p)? as u32;
                Some(m.maps[j].options.texture(image))
            };
            let mut maps = Maps {
                kd: texture(MapKey::Kd),
                ka: texture(MapKey::Ka),
                ks: texture(MapKey::Ks),
                ns: texture(MapKey::Ns),
                ke: texture(MapKey::Ke),
                alpha: None,
                normal: texture(MapKey::Norm).map(|texture| NormalMap { texture, scale: 1.0 }),
                bump: None,
            };
            // `map_Bump`: a height map, or (as Blender's exporter writes them) a normal map,
            // told apart by its colours; `-bm` is the height's scale or the normal map's strength.
            if let Some(j) = m.maps.iter().rposition(|s| s.key == MapKey::Bump) {
                let strength = m.maps[j].options.bump;
                match texture(MapKey::Bump) {
                    Some(texture) if images[texture.image as usize].looks_like_normal_map() => {
                        maps.normal = maps.normal.or(Some(NormalMap {
                            texture,
                            scale: strength,
                        }));
                    }
                    Some(mut texture) => {
                        // The MTL specification reads a bump map's luminance by default.
                        if texture.channel == Channel::Default {
                            texture.channel = Channel::Luminance;
                        }
                        maps.bump = Some(BumpMap {
                            texture,
                            scale: strength,
                        });
                    }
                    None => {}
                }
            }
            // Without map_Ka the ambient term follows map_Kd (as `Ka` follows `Kd`).
            maps.ka = maps.ka.or(maps.kd);
            let scale = super::mtl::alpha_scale(m);
            maps.alpha = match texture(MapKey::D) {
                Some(t) => Some(AlphaMap {
                    texture: t,
                    scale,
                    cutoff: ALPHA_CUTOFF,
                }),
                // A colour map whose alpha channel has holes (foliage exported this way).
                None => maps
                    .kd
                    .filter(|t| images[t.image as usize].is_translucent())
                    .map(|t| AlphaMap {
                        texture: t,
                        scale,
                        cutoff: ALPHA_CUTOFF,
                    }),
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
    use super::pieces::tests::models;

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
