//! A `.glb` of one mesh, positions and `u32` indices only: what `whitted generate -o X.glb`
//! writes for the loader's speed measurements (glTF 2.0, "Binary glTF Layout").

use crate::error::Result;
use std::path::Path;

/// Writes `positions` and `triangles` as a one-node, one-mesh `.glb`, atomically.
pub fn write_glb(path: &Path, positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Result<()> {
    use std::io::Write;
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in positions {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    if positions.is_empty() {
        (lo, hi) = ([0.0; 3], [0.0; 3]);
    }
    let pos_bytes = 12 * positions.len();
    let idx_bytes = 12 * triangles.len();
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "whitted generate"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 3 * triangles.len(), "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_bytes, "target": 34962},
            {"buffer": 0, "byteOffset": pos_bytes, "byteLength": idx_bytes, "target": 34963}
        ],
        "buffers": [{"byteLength": pos_bytes + idx_bytes}]
    });
    let mut text = serde_json::to_vec(&json).map_err(|e| crate::error::Error::InvalidInput(e.to_string()))?;
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let bin = pos_bytes + idx_bytes;
    let total = 12 + 8 + text.len() + 8 + bin;
    if total > u32::MAX as usize {
        return Err(crate::error::Error::InvalidInput(format!(
            "{}: a .glb holds at most 4 GiB; this mesh needs {total} bytes (write a .ply)",
            path.display()
        )));
    }
    crate::util::atomic_file::atomic_write(path, |tmp| {
        let f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        let io = |e: std::io::Error| e.to_string();
        let word = |w: &mut std::io::BufWriter<std::fs::File>, x: u32| w.write_all(&x.to_le_bytes());
        w.write_all(b"glTF").map_err(io)?;
        word(&mut w, 2).map_err(io)?;
        word(&mut w, total as u32).map_err(io)?;
        word(&mut w, text.len() as u32).map_err(io)?;
        w.write_all(b"JSON").map_err(io)?;
        w.write_all(&text).map_err(io)?;
        word(&mut w, bin as u32).map_err(io)?;
        w.write_all(b"BIN\0").map_err(io)?;
        w.write_all(bytemuck::cast_slice(positions)).map_err(io)?;
        w.write_all(bytemuck::cast_slice(triangles)).map_err(io)?;
        w.flush().map_err(io)
    })
}
