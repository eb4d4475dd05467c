//! A glTF file opened: the `.glb` container split (only its JSON is read here), the JSON checked
//! against the schema by the `gltf` crate, the required extensions checked against what
//! whitted supports, and every buffer's bytes found: the binary chunk or an external `.bin`
//! (read with every core straight into the arrays that need them, so a mesh's bytes are copied
//! once), or a `data:` URI (decoded).

use crate::load::find_file;
use base64::Engine;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Extensions whitted reads. Anything else in `extensionsRequired` refuses the file; anything
/// else in `extensionsUsed` is a notice.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
];

/// A buffer's bytes.
enum Bytes {
    /// `len` bytes of a file from `offset` (a `.glb`'s binary chunk, an external `.bin`), never
    /// read whole: each accessor's or image's range is read when it is needed, straight into the
    /// array it becomes where it can be.
    File {
        file: std::sync::Arc<std::fs::File>,
        offset: u64,
        len: usize,
    },
    /// A data URI's, decoded.
    Owned(Vec<u8>),
}

impl Bytes {
    fn len(&self) -> usize {
        match self {
            Bytes::File { len, .. } => *len,
            Bytes::Owned(v) => v.len(),
        }
    }
}

/// Fills `to` from `file` at `offset`, in pieces on every core (each read lands in memory no
/// other copy has touched: the arrays are the only copy).
fn read_exact_parallel(file: &std::fs::File, offset: u64, to: &mut [u8]) -> Result<(), String> {
    use rayon::prelude::*;
    const PIECE: usize = 4 << 20;
    to.par_chunks_mut(PIECE).enumerate().try_for_each(|(k, piece)| {
        let at = offset + (k * PIECE) as u64;
        match crate::load::file_read::read_at(file, piece, at) {
            Ok(n) if n == piece.len() => Ok(()),
            Ok(_) => Err("the file ended before its buffer did (did it change while being read?)".to_string()),
            Err(e) => Err(e.to_string()),
        }
    })
}

/// An opened glTF file: its document and its buffers.
pub struct Source {
    /// The file.
    pub path: PathBuf,
    /// Its folder, which relative URIs resolve against.
    pub dir: PathBuf,
    /// The validated document.
    pub document: gltf::Document,
    /// Every other file read: external buffers and images.
    pub files: Vec<PathBuf>,
    buffers: Vec<Bytes>,
}

/// A whole file, read with every core.
fn read_file(path: &Path) -> Result<Vec<u8>, String> {
    crate::load::file_read::read_parallel(path).map_err(|e| e.to_string())
}

impl Source {
    /// Opens `path`: `Err` says what is wrong, in a sentence without the file's name. Of a
    /// `.glb` only the header and the JSON are read here; its binary chunk is read as the
    /// accessors need it.
    pub fn open(path: &Path) -> Result<Source, String> {
        let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
        let size = file.metadata().map_err(|e| e.to_string())?.len();
        let mut magic = [0u8; 4];
        let glb =
            crate::load::file_read::read_at(&file, &mut magic, 0).map_err(|e| e.to_string())? == 4 && &magic == b"glTF";
        let file = std::sync::Arc::new(file);
        let (json, chunk) = if glb {
            let (json, chunk) = glb_chunks(&file, size)?;
            let mut text = vec![0u8; json.end - json.start];
            read_exact_parallel(&file, json.start as u64, &mut text)?;
            (text, chunk)
        } else {
            (read_file(path)?, None)
        };
        let root = parse_json(&json)?;
        drop(json);
        check_extensions(&root.extensions_required)?;
        validate(&root)?;
        let document = gltf::Document::from_json_without_validation(root);
        let dir = find_file::folder_of(path).to_path_buf();
        let mut source = Source {
            path: path.to_path_buf(),
            dir,
            document,
            files: Vec::new(),
            buffers: Vec::new(),
        };
        let chunk = chunk.map(|r| (file, r));
        source.buffers = source.read_buffers(chunk)?;
        Ok(source)
    }

    /// How many bytes buffer `i` has.
    pub fn buffer_len(&self, i: usize) -> usize {
        self.buffers[i].len()
    }

    /// Bytes `start..start + len` of buffer `i`: read from its file, or borrowed from a data
    /// URI's decoded bytes.
    pub fn range(&self, i: usize, start: usize, len: usize) -> Result<Cow<'_, [u8]>, String> {
        if start.checked_add(len).is_none_or(|end| end > self.buffers[i].len()) {
            return Err(format!(
                "bytes {start}..{} run past the end of buffer {i}",
                start.saturating_add(len)
            ));
        }
        match &self.buffers[i] {
            Bytes::File { .. } => {
                let mut v = vec![0u8; len];
                self.read_into(i, start, &mut v)?;
                Ok(Cow::Owned(v))
            }
            Bytes::Owned(v) => Ok(Cow::Borrowed(&v[start..start + len])),
        }
    }

    /// Copies bytes `start..start + to.len()` of buffer `i` into `to` (in range: the caller
    /// has checked), from the file itself where the buffer is one.
    pub fn read_into(&self, i: usize, start: usize, to: &mut [u8]) -> Result<(), String> {
        match &self.buffers[i] {
            Bytes::File { file, offset, .. } => {
                read_exact_parallel(file, offset + start as u64, to).map_err(|e| format!("buffer {i}: {e}"))
            }
            Bytes::Owned(v) => {
                use rayon::prelude::*;
                const BYTES: usize = 1 << 21;
                let from = &v[start..start + to.len()];
                to.par_chunks_mut(BYTES)
                    .zip(from.par_chunks(BYTES))
                    .for_each(|(t, f)| t.copy_from_slice(f));
                Ok(())
            }
        }
    }

    fn read_buffers(
        &mut self,
        chunk: Option<(std::sync::Arc<std::fs::File>, std::ops::Range<usize>)>,
    ) -> Result<Vec<Bytes>, String> {
        let mut out = Vec::new();
        for b in self.document.buffers() {
            let what = describe("buffer", b.index(), b.name());
            let bytes = match b.source() {
                gltf::buffer::Source::Bin => {
                    let (file, r) = chunk
                        .clone()
                        .ok_or_else(|| format!("{what} is the .glb's binary chunk, which the file does not have"))?;
                    Bytes::File {
                        file,
                        offset: r.start as u64,
                        len: r.len(),
                    }
                }
                gltf::buffer::Source::Uri(uri) => match decode_data_uri(uri) {
                    Some(data) => Bytes::Owned(data.map_err(|e| format!("{what}: {e}"))?),
                    None => {
                        let name = self.resolve(uri).map_err(|e| format!("{what}: {e}"))?;
                        let opened = std::fs::File::open(&name).and_then(|f| Ok((f.metadata()?.len(), f)));
                        let (len, file) = opened.map_err(|e| format!("{what}: {}: {e}", name.display()))?;
                        self.files.push(name);
                        Bytes::File {
                            file: std::sync::Arc::new(file),
                            offset: 0,
                            len: len as usize,
                        }
                    }
                },
            };
            let len = bytes.len();
            if len < b.length() {
                return Err(format!(
                    "{what} claims {} bytes, but its data has only {len}",
                    b.length()
                ));
            }
            out.push(bytes);
        }
        Ok(out)
    }

    /// The file a relative URI names (percent-decoded, against the glTF's folder).
    pub fn resolve(&self, uri: &str) -> Result<PathBuf, String> {
        if uri.contains("://") {
            return Err(format!("'{uri}' is a URL; whitted reads only local files"));
        }
        let name = percent_decode(uri);
        match find_file::find(&self.dir, &name) {
            find_file::Lookup::Exact(p) | find_file::Lookup::Approximate(p) => Ok(p),
            missing @ find_file::Lookup::Missing(_) => Err(format!("'{name}' not found ({})", missing.tried())),
        }
    }
}

/// The JSON chunk's and the binary chunk's places in a `.glb` of `size` bytes (glTF 2.0,
/// "Binary glTF Layout"): the header's length must fit the file, and each chunk its header's
/// length.
type Chunks = (std::ops::Range<usize>, Option<std::ops::Range<usize>>);
fn glb_chunks(file: &std::fs::File, size: u64) -> Result<Chunks, String> {
    let word = |at: usize| -> Option<u32> {
        let mut b = [0u8; 4];
        match crate::load::file_read::read_at(file, &mut b, at as u64) {
            Ok(4) => Some(u32::from_le_bytes(b)),
            _ => None,
        }
    };
    let (version, length) = (word(4), word(8));
    if version != Some(2) {
        return Err(format!(
            "is a .glb of version {}; whitted reads glTF 2.0",
            version.map_or("?".into(), |v| v.to_string())
        ));
    }
    let length = length.unwrap_or(0) as usize;
    if length as u64 > size || length < 20 {
        return Err(format!(
            "is a truncated .glb: its header says {length} bytes, the file has {size}"
        ));
    }
    let chunk = |at: usize| -> Result<Option<(u32, std::ops::Range<usize>)>, String> {
        if at + 8 > length {
            return Ok(None);
        }
        let (len, kind) = (word(at).unwrap_or(0) as usize, word(at + 4).unwrap_or(0));
        let start = at + 8;
        if len > length - start {
            return Err(format!(
                "is a truncated .glb: a chunk at byte {at} claims {len} bytes, {} are left",
                length - start
            ));
        }
        Ok(Some((kind, start..start + len)))
    };
    const JSON: u32 = 0x4E4F534A;
    const BIN: u32 = 0x004E4942;
    let json = match chunk(12)? {
        Some((JSON, r)) => r,
        _ => return Err("is a .glb whose first chunk is not its JSON".into()),
    };
    // Chunks are padded to 4 bytes; unknown chunk types after them are skipped, as the
    // specification asks.
    let mut at = (json.end + 3) & !3;
    while let Some((kind, r)) = chunk(at)? {
        if kind == BIN {
            return Ok((json, Some(r)));
        }
        at = (r.end + 3) & !3;
    }
    Ok((json, None))
}

/// The document's JSON. whitted renders no animation, so a file whose `animations` the `gltf`
/// crate cannot read (`KHR_animation_pointer` targets without a `node`) is read without them.
fn parse_json(json: &[u8]) -> Result<gltf::json::Root, String> {
    let first = match gltf::json::Root::from_slice(json) {
        Ok(root) => return Ok(root),
        Err(e) => format!("is not valid glTF JSON: {e}"),
    };
    let Ok(serde_json::Value::Object(mut value)) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Err(first);
    };
    if value.remove("animations").is_none() {
        return Err(first);
    }
    serde_json::from_value(serde_json::Value::Object(value)).map_err(|_| first)
}

/// The `gltf` crate's schema checks, but for a missing `min` or `max` of an accessor, which
/// the specification asks of `POSITION` and exporters often leave out (whitted computes its
/// own bounds).
fn validate(root: &gltf::json::Root) -> Result<(), String> {
    use gltf::json::validation::{Error as Invalid, Validate};
    check_primitive_references(root)?;
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let path = path().to_string();
        let missing_bounds = (path.ends_with(".min") || path.ends_with(".max")) && matches!(error, Invalid::Missing);
        // The crate refuses required extensions it does not know; whitted knows more (its
        // accessors read quantized attributes) and has checked them already.
        let ours = path.starts_with("extensionsRequired") && matches!(error, Invalid::Unsupported);
        if !(missing_bounds || ours) {
            errors.push(format!("{path}: {error}"));
        }
    });
    if errors.is_empty() {
        return Ok(());
    }
    let more = if errors.len() > 3 {
        format!(" (and {} more)", errors.len() - 3)
    } else {
        String::new()
    };
    errors.truncate(3);
    Err(format!("breaks the glTF schema: {}{more}", errors.join("; ")))
}

/// Refuses a primitive naming an accessor or material past the file's: the `gltf` crate's
/// checks index its `POSITION` accessor before they check the index (and would panic).
fn check_primitive_references(root: &gltf::json::Root) -> Result<(), String> {
    let (accessors, materials) = (root.accessors.len(), root.materials.len());
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, p) in mesh.primitives.iter().enumerate() {
            let what = || format!("{}, primitive {k}", describe("mesh", m, mesh.name.as_deref()));
            let named = p.attributes.iter().map(|(semantic, a)| {
                let name = match semantic {
                    gltf::json::validation::Checked::Valid(s) => s.to_string(),
                    gltf::json::validation::Checked::Invalid => "attribute".into(),
                };
                (format!("its {name}"), a.value())
            });
            let indices = p.indices.iter().map(|a| ("its indices".to_string(), a.value()));
            for (role, a) in named.chain(indices) {
                if a >= accessors {
                    return Err(format!(
                        "{}: {role} names accessor {a}, past the file's {accessors} accessors",
                        what()
                    ));
                }
            }
            if let Some(i) = p.material.map(|i| i.value()).filter(|&i| i >= materials) {
                return Err(format!(
                    "{}: its material {i} is past the file's {materials} materials",
                    what()
                ));
            }
        }
    }
    Ok(())
}

/// Refuses a required extension whitted does not support.
fn check_extensions(required: &[String]) -> Result<(), String> {
    let missing: Vec<&str> = required
        .iter()
        .map(String::as_str)
        .filter(|e| !SUPPORTED_EXTENSIONS.contains(e))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(format!(
        "requires {} {}, which whitted does not support (it reads {}); export without {}",
        if missing.len() == 1 {
            "the extension"
        } else {
            "the extensions"
        },
        missing.join(", "),
        SUPPORTED_EXTENSIONS.join(", "),
        if missing.len() == 1 { "it" } else { "them" },
    ))
}

/// The optional extensions a file uses that whitted ignores.
pub fn unsupported_used(document: &gltf::Document) -> Vec<&str> {
    document
        .extensions_used()
        .filter(|e| !SUPPORTED_EXTENSIONS.contains(e))
        .collect()
}

/// `buffer 2 ('geometry')`: how messages name a glTF object.
pub fn describe(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) if !n.is_empty() => format!("{kind} {index} ('{n}')"),
        _ => format!("{kind} {index}"),
    }
}

/// A `data:` URI's bytes: `None` for any other URI.
pub fn decode_data_uri(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((header, data)) = rest.split_once(',') else {
        return Some(Err("a data URI without a comma".into()));
    };
    if !header.ends_with(";base64") {
        return Some(Ok(percent_decode(data).into_bytes()));
    }
    Some(
        base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| format!("its data URI is not valid base64 ({e})")),
    )
}

/// `%20` and the like decoded (URIs in glTF are percent-encoded); malformed escapes are kept.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_uris_and_percent_escapes() {
        assert_eq!(
            decode_data_uri("data:application/octet-stream;base64,AAEC"),
            Some(Ok(vec![0, 1, 2]))
        );
        assert_eq!(decode_data_uri("Box0.bin"), None);
        assert!(matches!(decode_data_uri("data:;base64,@@"), Some(Err(_))));
        assert_eq!(percent_decode("my%20file.bin"), "my file.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("a%2"), "a%2");
    }
}
