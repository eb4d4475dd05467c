//! OBJ/MTL loading through tobj: n-gons fan-triangulated, one mesh per OBJ object/group,
//! a missing or broken MTL replaced by the default material with a warning.

use super::{Material, Mesh};
use crate::error::{Error, Result};
use std::path::Path;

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
    /// The fast parallel parser where the file is in its subset, else tobj.
    Auto,
    /// tobj only (the reference).
    Tobj,
}

/// Loads every object of an OBJ file. MTL materials are appended to `materials`; problems that
/// do not stop the render are pushed to `warnings`.
pub fn load(path: &Path, materials: &mut Vec<Material>, warnings: &mut Vec<String>) -> Result<Vec<LoadedMesh>> {
    load_with(path, materials, warnings, Parser::Auto)
}

/// The models and materials of an OBJ as tobj gives them (`single_index`, `triangulate`), and
/// whether it named an MTL library.
pub fn parse_models(path: &Path, parser: Parser) -> Result<(super::fast_obj::Parsed, bool)> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::Obj {
            path: path.into(),
            message: "is a directory, not an OBJ file".into(),
        });
    }
    if parser == Parser::Auto {
        if let Some((models, mtl)) = super::fast_obj::load(path, open_text(path)?).map_err(|e| Error::io(path, e))? {
            return Ok(((models, mtl), true));
        }
    }
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let reader = open_text(path)?;
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let wanted_mtl = std::cell::Cell::new(false);
    let (models, mtl) = tobj::load_obj_buf(&mut { reader }, &options, |mtl_path| {
        wanted_mtl.set(true);
        super::mtl::load_mtl(&dir.join(mtl_path))
    })
    .map_err(|e| Error::Obj {
        path: path.into(),
        message: describe_tobj_error(&e),
    })?;
    Ok(((models, mtl), wanted_mtl.get()))
}

/// As [`load`], with a choice of parser.
pub fn load_with(
    path: &Path,
    materials: &mut Vec<Material>,
    warnings: &mut Vec<String>,
    parser: Parser,
) -> Result<Vec<LoadedMesh>> {
    let ((models, mtl), wanted_mtl) = match parse_models(path, parser) {
        Err(Error::Obj { message, .. }) if message.contains("does not exist") => {
            // tobj does not say where: find the face.
            let message = bad_face_line(path).unwrap_or(message);
            return Err(Error::Obj {
                path: path.into(),
                message,
            });
        }
        other => other?,
    };
    warnings.extend(super::mtl::take_warnings());
    // The scene index of each of the library's materials: one already there (the same MTL
    // loaded for another mesh) is shared, not added twice.
    let mut scene_index = Vec::new();
    match mtl {
        Ok(mtls) => {
            let textured = mtls
                .iter()
                .filter(|m| m.diffuse_texture.is_some() || m.ambient_texture.is_some())
                .count();
            if textured > 0 {
                warnings.push(format!(
                    "{}: texture maps (map_Kd, map_Ka) of {textured} material(s) are not applied; they keep their constant colours",
                    path.display()
                ));
            }
            for m in mtls.iter().map(super::mtl::from_mtl) {
                let k = match materials.iter().position(|e| *e == m) {
                    Some(k) => k,
                    None => {
                        materials.push(m);
                        materials.len() - 1
                    }
                };
                scene_index.push(k as u32);
            }
        }
        Err(_) if !wanted_mtl => {}
        Err(e) => warnings.push(format!(
            "{}: material library unusable ({}); using the default material",
            path.display(),
            describe_tobj_error(&e)
        )),
    }

    let mut out = Vec::with_capacity(models.len());
    let mut dropped = 0;
    for model in models {
        let m = model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        // The loader's arrays become the mesh's as they are (no copies).
        let normals = if m.normals.len() == m.positions.len() {
            m.normals
        } else {
            Vec::new()
        };
        let uvs = m.texcoords;
        let (mut mesh, d) = Mesh::new(model.name, m.positions, normals, m.indices).map_err(|message| Error::Obj {
            path: path.into(),
            message,
        })?;
        // Texture coordinates per vertex, as tobj's single index gives them.
        if !uvs.is_empty() && uvs.len() == 2 * mesh.vertex_count() {
            if uvs.iter().all(|x| x.is_finite()) {
                mesh = mesh.with_uvs(uvs).map_err(|message| Error::Obj {
                    path: path.into(),
                    message,
                })?;
            } else {
                warnings.push(format!(
                    "{}: mesh '{}' has a texture coordinate that is not a number; its vt are ignored",
                    path.display(),
                    mesh.name
                ));
            }
        }
        dropped += d;
        if mesh.triangle_count() == 0 {
            continue;
        }
        let material = m.material_id.and_then(|i| scene_index.get(i).copied());
        out.push(LoadedMesh { mesh, material });
    }
    if dropped > 0 {
        warnings.push(format!(
            "{}: skipped {dropped} degenerate (zero-area) faces",
            path.display()
        ));
    }
    if out.is_empty() {
        return Err(Error::Obj {
            path: path.into(),
            message: "no triangles to render (the file has no faces, or only points and lines)".into(),
        });
    }
    Ok(out)
}

/// The file as a buffered text reader, past a UTF-8 byte-order mark; UTF-16 files (which
/// tobj would misread line by line) are refused with a clear message.
fn open_text(path: &Path) -> Result<std::io::BufReader<std::fs::File>> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut head = [0u8; 3];
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => return Err(Error::io(path, e)),
        }
    }
    let skip = match &head[..n] {
        [0xEF, 0xBB, 0xBF] => 3,
        [0xFF, 0xFE, ..] | [0xFE, 0xFF, ..] => {
            return Err(Error::Obj {
                path: path.into(),
                message: "is UTF-16 encoded; OBJ files must be UTF-8 (or ASCII)".into(),
            })
        }
        _ => 0,
    };
    f.seek(SeekFrom::Start(skip)).map_err(|e| Error::io(path, e))?;
    Ok(std::io::BufReader::with_capacity(1 << 20, f))
}

fn describe_tobj_error(e: &tobj::LoadError) -> String {
    use tobj::LoadError::*;
    match e {
        OpenFileFailed => "cannot open the file".into(),
        ReadError => "read error (not a text OBJ file?)".into(),
        UnrecognizedCharacter => "unrecognised character".into(),
        PositionParseError => "malformed vertex position (v)".into(),
        NormalParseError => "malformed vertex normal (vn)".into(),
        TexcoordParseError => "malformed texture coordinate (vt)".into(),
        FaceParseError => "malformed face (f)".into(),
        MaterialParseError => "malformed material".into(),
        InvalidObjectName => "invalid object name".into(),
        InvalidPolygon => "invalid polygon".into(),
        FaceVertexOutOfBounds => "face refers to a vertex that does not exist".into(),
        FaceTexCoordOutOfBounds => "face refers to a texture coordinate that does not exist".into(),
        FaceNormalOutOfBounds => "face refers to a normal that does not exist".into(),
        FaceColorOutOfBounds => "face refers to a colour that does not exist".into(),
        ColorParseError => "malformed vertex colour".into(),
        ScalingByZeroError => "scaling by zero".into(),
        InvalidLoadOptionConfig => "invalid load options".into(),
        GenericFailure => "cannot load".into(),
    }
}

/// The fast parser alone: `None` when the file is outside its subset (for tests and benches).
pub fn parse_fast(path: &Path) -> Result<Option<super::fast_obj::Parsed>> {
    super::fast_obj::load(path, open_text(path)?).map_err(|e| Error::io(path, e))
}

/// The first face line whose vertex, texture or normal index is out of range, described with
/// its line number (relative indices counted back from the elements read so far).
fn bad_face_line(path: &Path) -> Option<String> {
    let text = std::fs::read(path).ok()?;
    let text = String::from_utf8_lossy(&text);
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
