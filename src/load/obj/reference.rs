//! tobj as the reference parser (`single_index`, `triangulate`), its output in the project's
//! form, for the property tests and `whitted info --compare-parsers`.

use super::{obj_error, ObjData, ObjModel};
use crate::error::{Error, Result};
use crate::page_buffer::PageBuffer;
use std::path::Path;

/// The OBJ as tobj reads it, its MTL libraries read by the project's MTL parser.
pub fn parse(path: &Path) -> Result<ObjData> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let reader = open_text(path)?;
    let dir = crate::load::find_file::folder_of(path).to_path_buf();
    let mtllibs = std::cell::RefCell::new(Vec::new());
    let (models, mtl) = tobj::load_obj_buf(&mut { reader }, &options, |mtl_path| {
        mtllibs.borrow_mut().push(mtl_path.to_string_lossy().into_owned());
        // Only the names matter here (the project's MTL parser is the one that counts).
        let (mtls, _) =
            super::super::mtl::load_mtl(&dir.join(mtl_path)).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        let index = mtls.iter().enumerate().map(|(k, m)| (m.name.clone(), k)).collect();
        let names = mtls
            .into_iter()
            .map(|m| tobj::Material {
                name: m.name,
                ..Default::default()
            })
            .collect();
        Ok((names, index))
    })
    .map_err(|e| obj_error(path, describe_tobj_error(&e)))?;
    let names: Vec<String> = mtl.map(|m| m.into_iter().map(|m| m.name).collect()).unwrap_or_default();
    let models = models
        .into_iter()
        .map(|m| {
            let mesh = m.mesh;
            let n = mesh.positions.len() / 3;
            ObjModel {
                name: m.name,
                material: mesh.material_id.and_then(|i| names.get(i).cloned()),
                normals: if mesh.normals.len() == 3 * n {
                    mesh.normals.into()
                } else {
                    PageBuffer::default()
                },
                // (tobj gives partial arrays when only some faces have them.)
                uvs: if mesh.texcoords.len() == 2 * n {
                    mesh.texcoords.into()
                } else {
                    PageBuffer::default()
                },
                positions: mesh.positions.into(),
                indices: mesh.indices.into(),
                // tobj does not read smoothing groups.
                smoothing: Vec::new(),
            }
        })
        .filter(|m| !m.indices.is_empty())
        .collect();
    Ok(ObjData {
        models,
        mtllibs: mtllibs.into_inner(),
        warnings: Vec::new(),
    })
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
