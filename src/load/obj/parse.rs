//! One chunk of an OBJ file (a run of whole lines) read into its elements, faces and state
//! changes. Chunks are parsed in parallel and merged in file order by `assemble`; relative
//! indices stay relative to the chunk until then (see `number::RELATIVE`).

use super::number::{float_at, index_at, is_space, plain_index_at, MISSING};
use super::triangles::{Corner, Triangles};

/// A statement that changes the model being built.
pub enum Marker {
    /// `o` or `g`: a new model name.
    Name(String),
    /// `usemtl`.
    UseMtl(String),
    /// `mtllib`: the rest of the line (one name with spaces, or several names).
    MtlLib(String),
    /// `s`: the smoothing group of the faces that follow (0 for `s off`).
    Smooth(u32),
}

/// A marker and how many triangles and polygons of its chunk precede it.
pub struct Mark {
    pub tris_before: usize,
    pub polys_before: usize,
    pub marker: Marker,
}

/// A face of more than three corners: `len` corners from `start` in `poly_corners`, coming
/// after `tris_before` of the chunk's triangles.
#[derive(Clone, Copy)]
pub struct Poly {
    pub tris_before: usize,
    pub start: usize,
    pub len: usize,
}

/// Statements skipped, by keyword: how many and where the first was.
pub struct Skipped {
    pub keyword: String,
    pub count: usize,
    pub first_line: usize,
}

/// Puts a face's corner `k`: the first three in `tri`, all of them in `scratch` once there are
/// more (a polygon).
#[inline(always)]
fn place(tri: &mut [Corner; 3], scratch: &mut Vec<Corner>, k: usize, c: Corner) {
    if k < 3 {
        tri[k] = c;
    } else {
        if k == 3 {
            scratch.clear();
            scratch.extend_from_slice(tri);
        }
        scratch.push(c);
    }
}

/// What a chunk holds. Line numbers are the chunk's own (1-based).
#[derive(Default)]
pub struct Chunk {
    pub pos: Vec<f32>,
    pub uv: Vec<f32>,
    pub nrm: Vec<f32>,
    pub tris: Triangles,
    pub polys: Vec<Poly>,
    pub poly_corners: Vec<Corner>,
    pub marks: Vec<Mark>,
    /// Lines read (every chunk but the last ends at a line end, so this is its line count).
    pub lines: usize,
    /// The first problem that stops the load, and its line.
    pub error: Option<(usize, String)>,
    pub skipped: Vec<Skipped>,
    /// Faces of fewer than three corners: how many, and the first one's line.
    pub short_faces: Option<(usize, usize)>,
    scratch: Vec<Corner>,
}

/// Whitespace within a line (not its end).
#[inline(always)]
fn is_blank(b: u8) -> bool {
    is_space(b) && b != b'\n'
}

/// The next whitespace-separated word of `s`, advancing `s` past it.
#[inline(always)]
fn next_word<'a>(s: &mut &'a [u8]) -> Option<&'a [u8]> {
    let mut i = 0;
    while i < s.len() && is_space(s[i]) {
        i += 1;
    }
    if i == s.len() {
        *s = &[];
        return None;
    }
    let mut j = i + 1;
    while j < s.len() && !is_space(s[j]) {
        j += 1;
    }
    let w = &s[i..j];
    *s = &s[j..];
    Some(w)
}

/// The word starting at `s[start]`.
fn word_at(s: &[u8], start: usize) -> &[u8] {
    let end = s[start..]
        .iter()
        .position(|&b| is_space(b))
        .map_or(s.len(), |k| start + k);
    &s[start..end]
}

fn trim(s: &[u8]) -> &[u8] {
    let a = s.iter().position(|&b| !is_space(b)).unwrap_or(s.len());
    let b = s.iter().rposition(|&b| !is_space(b)).map_or(a, |i| i + 1);
    &s[a..b]
}

fn text(s: &[u8]) -> String {
    String::from_utf8_lossy(trim(s)).into_owned()
}

fn shown(s: &[u8]) -> String {
    let t = text(s);
    if t.chars().count() > 40 {
        format!("{}...", t.chars().take(40).collect::<String>())
    } else {
        t
    }
}

impl Chunk {
    fn mark(&mut self, marker: Marker) {
        self.marks.push(Mark {
            tris_before: self.tris.len(),
            polys_before: self.polys.len(),
            marker,
        });
    }

    fn floats<const N: usize>(rest: &[u8], need: usize, key: &str) -> Result<[f32; N], String> {
        let mut out = [0f32; N];
        let mut i = 0;
        for (k, x) in out.iter_mut().enumerate() {
            while i < rest.len() && is_space(rest[i]) {
                i += 1;
            }
            if i == rest.len() {
                if k >= need {
                    break;
                }
                return Err(format!(
                    "{key} needs {} numbers, got '{}'",
                    if need == 3 { "three" } else { "one to three" },
                    shown(rest)
                ));
            }
            let start = i;
            *x = float_at(rest, &mut i)
                .ok_or_else(|| format!("{key}: '{}' is not a number", shown(word_at(rest, start))))?;
        }
        Ok(out)
    }

    /// Up to `N` numbers from `s[*i]` to the line's end (any more are ignored, as
    /// [`Chunk::floats`] ignores them), and `*i` past the line; `None` (`*i` unchanged) when
    /// fewer than `need` are there or one is not a number: the general path reads the line.
    #[inline(always)]
    fn floats_at<const N: usize>(s: &[u8], i: &mut usize, need: usize) -> Option<[f32; N]> {
        let mut j = *i;
        let mut out = [0f32; N];
        for (k, x) in out.iter_mut().enumerate() {
            while j < s.len() && is_blank(s[j]) {
                j += 1;
            }
            if j == s.len() || s[j] == b'\n' {
                if k < need {
                    return None;
                }
                break;
            }
            *x = float_at(s, &mut j)?;
        }
        *i = match s.get(j) {
            Some(b'\n') => j + 1,
            _ => memchr::memchr(b'\n', &s[j..]).map_or(s.len(), |e| j + e + 1),
        };
        Some(out)
    }

    /// The corner at `s[*i]` when its indices are plain (see [`plain_index_at`]), advancing
    /// `*i` past it; `None` (`*i` unchanged) when not: [`Chunk::any_corner_at`] reads it instead.
    #[inline(always)]
    fn plain_corner_at(s: &[u8], i: &mut usize) -> Option<Corner> {
        let mut j = *i;
        let v = plain_index_at(s, &mut j)?;
        let (mut t, mut n) = (MISSING, MISSING);
        if s.get(j) == Some(&b'/') {
            j += 1;
            if s.get(j) != Some(&b'/') {
                t = plain_index_at(s, &mut j)?;
            }
            if s.get(j) == Some(&b'/') {
                j += 1;
                n = plain_index_at(s, &mut j)?;
            }
        }
        if s.get(j).is_some_and(|&b| !is_space(b)) {
            return None;
        }
        *i = j;
        Some(Corner { v, t, n })
    }

    /// The corner at `s[*i]` (`v`, `v/t`, `v//n` or `v/t/n`), advancing `*i` past it, or why it
    /// is not one.
    fn any_corner_at(&self, s: &[u8], i: &mut usize) -> Result<Corner, String> {
        let start = *i;
        let bad = |why: &str| format!("face corner '{}' {why}", shown(word_at(s, start)));
        let v = index_at(s, i, self.pos.len() / 3).map_err(bad)?;
        let (mut t, mut n) = (MISSING, MISSING);
        if s.get(*i) == Some(&b'/') {
            *i += 1;
            if s.get(*i) != Some(&b'/') {
                t = index_at(s, i, self.uv.len() / 2).map_err(bad)?;
            }
            if s.get(*i) == Some(&b'/') {
                *i += 1;
                n = index_at(s, i, self.nrm.len() / 3).map_err(bad)?;
            }
        }
        if s.get(*i).is_some_and(|&b| !is_space(b)) {
            return Err(bad(if s[*i] == b'/' {
                "has more than three parts"
            } else {
                "is not an index"
            }));
        }
        Ok(Corner { v, t, n })
    }

    /// A face's corners from `s[*i]` to the line's end (or the text's), leaving `*i` there.
    #[inline(always)]
    fn face_at(&mut self, s: &[u8], i: &mut usize, line: usize) -> Result<(), String> {
        // Triangles (most faces) straight into the array; polygons through the scratch list.
        let mut tri = [Corner { v: 0, t: 0, n: 0 }; 3];
        let mut k = 0;
        loop {
            while *i < s.len() && is_blank(s[*i]) {
                *i += 1;
            }
            if *i == s.len() || s[*i] == b'\n' {
                break;
            }
            // The plain corner placed on its own path: merged with the general reader's result
            // (returned in memory), its three indices were stored one by one and loaded back
            // as one, a store-forwarding stall (docs/ARCHITECTURE.md, "OBJ loading").
            match Self::plain_corner_at(s, i) {
                Some(c) => place(&mut tri, &mut self.scratch, k, c),
                None => {
                    let c = self.any_corner_at(s, i)?;
                    place(&mut tri, &mut self.scratch, k, c);
                }
            }
            k += 1;
        }
        match k {
            0..=2 => {
                let s = self.short_faces.get_or_insert((0, line));
                s.0 += 1;
            }
            3 => self.tris.push(tri),
            len => {
                self.polys.push(Poly {
                    tris_before: self.tris.len(),
                    start: self.poly_corners.len(),
                    len,
                });
                self.poly_corners.extend_from_slice(&self.scratch);
            }
        }
        Ok(())
    }

    fn skip(&mut self, keyword: &[u8], line: usize) {
        let keyword = String::from_utf8_lossy(keyword);
        match self.skipped.iter_mut().find(|s| s.keyword == keyword) {
            Some(s) => s.count += 1,
            None => self.skipped.push(Skipped {
                keyword: keyword.into_owned(),
                count: 1,
                first_line: line,
            }),
        }
    }

    /// One statement (a whole line, continuations joined).
    fn statement(&mut self, line: &[u8], number: usize) -> Result<(), String> {
        // The common statements, written at the line's start, without splitting off a word.
        let space_at = |i: usize| line.get(i).is_some_and(|&b| is_space(b));
        match line.first() {
            Some(b'f') if space_at(1) => return self.face_at(&line[2..], &mut 0, number),
            Some(b'v') if space_at(1) => {
                let p: [f32; 3] = Self::floats(&line[2..], 3, "v")?;
                self.pos.extend_from_slice(&p);
                return Ok(());
            }
            _ => {}
        }
        let mut rest = line;
        let Some(key) = next_word(&mut rest) else {
            return Ok(());
        };
        match key {
            b"v" => {
                // Extra values (w, or the vertex colours some exporters append) are ignored.
                let p: [f32; 3] = Self::floats(rest, 3, "v")?;
                self.pos.extend_from_slice(&p);
            }
            b"vt" => {
                let t: [f32; 2] = Self::floats(rest, 1, "vt")?;
                self.uv.extend_from_slice(&t);
            }
            b"vn" => {
                let n: [f32; 3] = Self::floats(rest, 3, "vn")?;
                self.nrm.extend_from_slice(&n);
            }
            b"f" => self.face_at(rest, &mut 0, number)?,
            b"s" => {
                let group = text(rest);
                let group = match group.as_str() {
                    "off" | "" => 0,
                    g => g
                        .parse::<u32>()
                        .map_err(|_| format!("s needs a group number or off, got '{g}'"))?,
                };
                self.mark(Marker::Smooth(group));
            }
            b"o" | b"g" => {
                let name = text(rest);
                self.mark(Marker::Name(if name.is_empty() {
                    "unnamed_object".into()
                } else {
                    name
                }));
            }
            b"usemtl" => self.mark(Marker::UseMtl(text(rest))),
            b"mtllib" => self.mark(Marker::MtlLib(text(rest))),
            _ if key[0] == b'#' => {}
            _ => self.skip(key, number),
        }
        Ok(())
    }
}

impl Chunk {
    /// The statement at `s[*at]`, a line of text without continuations, leaving `*at` past its
    /// end. `v`, `vn`, `vt` and `f` lines are read in place; others (and any line those
    /// readers refuse, to report it) go through [`Chunk::statement`].
    #[inline(always)]
    fn plain_statement(&mut self, s: &[u8], at: &mut usize, number: usize) -> Result<(), String> {
        let b = |k: usize| s.get(*at + k).copied().unwrap_or(b'\n');
        match (b(0), b(1)) {
            (b'v', b1) if is_blank(b1) => {
                let mut i = *at + 2;
                if let Some(p) = Self::floats_at::<3>(s, &mut i, 3) {
                    self.pos.extend_from_slice(&p);
                    *at = i;
                    return Ok(());
                }
            }
            (b'v', b'n') if is_blank(b(2)) => {
                let mut i = *at + 3;
                if let Some(n) = Self::floats_at::<3>(s, &mut i, 3) {
                    self.nrm.extend_from_slice(&n);
                    *at = i;
                    return Ok(());
                }
            }
            (b'v', b't') if is_blank(b(2)) => {
                let mut i = *at + 3;
                if let Some(t) = Self::floats_at::<2>(s, &mut i, 1) {
                    self.uv.extend_from_slice(&t);
                    *at = i;
                    return Ok(());
                }
            }
            (b'f', b1) if is_blank(b1) => {
                let mut i = *at + 2;
                self.face_at(s, &mut i, number)?;
                *at = i + 1;
                return Ok(());
            }
            _ => {}
        }
        let end = memchr::memchr(b'\n', &s[*at..]).map_or(s.len(), |e| *at + e);
        let line = strip_cr(&s[*at..end]);
        *at = end + 1;
        self.statement(line, number)
    }
}

fn strip_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Parses whole lines. A problem that stops the load ends the chunk with `error` set.
#[cfg(test)]
pub fn parse_chunk(text: &[u8]) -> Chunk {
    let mut c = Chunk::for_bytes(text.len());
    c.parse(text);
    c
}

impl Chunk {
    /// An empty chunk with room for what `bytes` of a typical mesh file hold (a face line is
    /// ~20-80 bytes, a vertex line ~25-40), to grow less.
    pub fn for_bytes(bytes: usize) -> Chunk {
        let mut c = Chunk::default();
        c.tris.v.reserve(bytes / 16);
        c.pos.reserve(bytes / 24);
        c
    }

    /// Parses whole lines that follow the chunk's earlier ones (a chunk is read in windows
    /// that end at line starts). After a problem that stops the load (`error` set), nothing.
    pub fn parse(&mut self, text: &[u8]) {
        if self.error.is_some() {
            return;
        }
        let c = self;
        let mut at = 0;
        let mut line_no = c.lines;
        let mut joined = Vec::new();
        let next_line = |at: &mut usize, line_no: &mut usize| {
            let end = memchr::memchr(b'\n', &text[*at..]).map_or(text.len(), |i| *at + i);
            *line_no += 1;
            let line = strip_cr(&text[*at..end]);
            *at = end + 1;
            line
        };
        if memchr::memchr(b'\\', text).is_none() {
            // No continuations: the common statements are read straight from the text, each
            // number parser stopping at the line's end, without finding the end first.
            while at < text.len() {
                if let Err(e) = c.plain_statement(text, &mut at, line_no + 1) {
                    c.error = Some((line_no + 1, e));
                    line_no += 1;
                    break;
                }
                line_no += 1;
            }
            c.lines = line_no;
            return;
        }
        while at < text.len() {
            let mut line = next_line(&mut at, &mut line_no);
            let first = line_no;
            if let Some(head) = line.strip_suffix(b"\\") {
                // `\` at the end continues the statement on the next line.
                joined.clear();
                joined.extend_from_slice(head);
                while at < text.len() {
                    joined.push(b' ');
                    let next = next_line(&mut at, &mut line_no);
                    match next.strip_suffix(b"\\") {
                        Some(h) => joined.extend_from_slice(h),
                        None => {
                            joined.extend_from_slice(next);
                            break;
                        }
                    }
                }
                line = &joined;
            }
            if let Err(e) = c.statement(line, first) {
                c.error = Some((first, e));
                break;
            }
        }
        c.lines = line_no;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::obj::triangles::Attr;

    #[test]
    fn continuations_join() {
        let c = parse_chunk(b"v 1 \\\n 2 3\nf 1 \\\r\n1 1\n");
        assert!(c.error.is_none(), "{:?}", c.error);
        assert_eq!(c.pos, [1.0, 2.0, 3.0]);
        assert_eq!(c.tris.len(), 1);
        assert_eq!(c.tris.t, Attr::Missing);
        assert_eq!(c.lines, 4);
    }

    #[test]
    fn corner_indices_are_stored_only_where_they_differ() {
        let c = parse_chunk(b"f 1//1 2//2 3//3\nf 4//4 5//5 6//6\n");
        assert_eq!((&c.tris.t, &c.tris.n), (&Attr::Missing, &Attr::Same));
        // A corner that differs stores every corner's own from then on, earlier ones included.
        let c = parse_chunk(b"f 1//1 2//2 3//3\nf 4//4 5//9 6//6\nf 1 2 3\n");
        assert_eq!(c.tris.n, Attr::Own(vec![0, 1, 2, 3, 8, 5, MISSING, MISSING, MISSING]));
        let c = parse_chunk(b"f 1 2 3\nf 1/1 2/2 3/3\n");
        assert_eq!(c.tris.t, Attr::Own(vec![MISSING, MISSING, MISSING, 0, 1, 2]));
        // Relative indices are never "the same": they resolve against different counts.
        let c = parse_chunk(b"v 0 0 0\nvn 0 0 1\nf -1//-1 -1//-1 -1//-1\n");
        assert!(c.tris.relative);
        assert!(matches!(c.tris.n, Attr::Own(_)));
        for k in 0..3 {
            assert_eq!(c.tris.corner(k).n, c.tris.n.get(k, 0));
        }
    }

    #[test]
    fn plain_corners_read_as_any_corner_reads_them() {
        let mut c = parse_chunk(b"v 0 0 0\nvt 0 0\nvn 0 0 1\n");
        c.pos.resize(30, 0.0);
        let parts = [
            "1",
            "7",
            "42",
            "0",
            "-1",
            "+3",
            "1234567",
            "12345678",
            "123456789",
            "",
            "x",
            "9a",
        ];
        let ends = [" ", "\n", "/", "//", "\r", "", "        "];
        let mut rng = crate::util::random::SplitMix64::new(3);
        for _ in 0..20_000 {
            let x = rng.next_u64();
            let pick = |k: u32, n: usize| (x >> (8 * k)) as usize % n;
            let form = pick(0, 4);
            let mut corner = parts[pick(1, parts.len())].to_string();
            if form > 0 {
                corner.push('/');
                if form != 2 {
                    corner.push_str(parts[pick(2, parts.len())]);
                }
            }
            if form >= 2 {
                corner.push('/');
                corner.push_str(parts[pick(3, parts.len())]);
            }
            corner.push_str(ends[pick(4, ends.len())]);
            let s = corner.as_bytes();
            let (mut i, mut j) = (0, 0);
            if let Some(plain) = Chunk::plain_corner_at(s, &mut i) {
                assert_eq!(c.any_corner_at(s, &mut j), Ok(plain), "{corner:?}");
                assert_eq!(i, j, "{corner:?}");
            }
        }
        // The common forms do take the plain path (with eight bytes to read at each index).
        for corner in [
            "12//12 \nf 1 2",
            "1/2/3\n\n\n\n\n\n\n",
            "7       ",
            "1234567/1/1        ",
        ] {
            assert!(
                Chunk::plain_corner_at(corner.as_bytes(), &mut 0).is_some(),
                "{corner:?}"
            );
        }
    }

    #[test]
    fn corner_forms_and_errors() {
        let c = parse_chunk(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1/1\n");
        assert!(c.error.is_none());
        let [a, b, d] = [0, 1, 2].map(|k| c.tris.corner(k));
        assert_eq!((a.v, a.t, a.n), (0, 0, 0));
        assert_eq!((b.t, b.n), (MISSING, 0));
        assert_eq!(d.n, MISSING);
        let e = parse_chunk(b"v 0 0\n").error.unwrap();
        assert_eq!(e.0, 1);
        assert!(e.1.contains("three numbers"), "{}", e.1);
        let e = parse_chunk(b"\n\nf 1/2/3/4 1 1\n").error.unwrap();
        assert_eq!(e.0, 3);
        let c = parse_chunk(b"l 1 2\nl 2 3\ncurv 0 1 1 2\nf 1 2\n");
        assert_eq!(c.skipped.len(), 2);
        assert_eq!(c.skipped[0].count, 2);
        assert_eq!(c.short_faces, Some((1, 4)));
    }
}
