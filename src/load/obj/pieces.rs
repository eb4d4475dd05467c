//! Reading an OBJ file in pieces on all cores, each piece in cache-sized windows, into the
//! parser's chunks (docs/ARCHITECTURE.md, "OBJ loading").

use super::super::file_read::read_at;
use super::{obj_error, parse};
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::path::Path;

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
pub(super) const PIECE: u64 = 4 << 20;

/// Bytes a task reads at a time: the copy out of the page cache lands in the core's own cache,
/// and the parse reads it there (docs/ARCHITECTURE.md, "OBJ loading").
pub(super) const WINDOW: usize = 256 << 10;

/// Reads and parses the file in pieces on all cores, each task reading its own piece (reading
/// from the page cache is a copy, which one core does at half the speed of two). A piece holds
/// the statements that start in its nominal range, reading on past its end to finish the last
/// one.
pub(super) fn read_chunks(path: &Path, piece: u64, window: usize) -> Result<Vec<parse::Chunk>> {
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

#[cfg(test)]
pub(super) mod tests {
    use super::super::{assemble, ObjModel};
    use super::*;

    /// The models of the file at `path`, read in pieces and windows of these sizes.
    pub(in crate::load::obj) fn models(path: &Path, piece: u64, window: usize) -> Vec<ObjModel> {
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
}
