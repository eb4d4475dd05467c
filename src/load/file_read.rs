//! Reading input files with every core: from the page cache a read is a copy, which one core
//! does at half the speed of two. Shared by the OBJ and PLY loaders.

use crate::error::{Error, Result};
use rayon::prelude::*;
use std::path::Path;

/// Reads at `offset` until `buf` is full or the file ends; the bytes read.
pub fn read_at(file: &std::fs::File, buf: &mut [u8], offset: u64) -> std::io::Result<usize> {
    #[cfg(unix)]
    use std::os::unix::fs::FileExt;
    #[cfg(windows)]
    use std::os::windows::fs::FileExt;
    let mut n = 0;
    while n < buf.len() {
        #[cfg(unix)]
        let r = file.read_at(&mut buf[n..], offset + n as u64);
        #[cfg(windows)]
        let r = file.seek_read(&mut buf[n..], offset + n as u64);
        match r {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The whole file, its 8 MiB pieces read in parallel into one buffer.
pub fn read_parallel(path: &Path) -> Result<Vec<u8>> {
    const PIECE: usize = 8 << 20;
    let io = |e| Error::io(path, e);
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len() as usize;
    let mut buf = vec![0u8; len];
    let got: usize = buf
        .par_chunks_mut(PIECE)
        .enumerate()
        .map(|(k, piece)| read_at(&file, piece, (k * PIECE) as u64))
        .collect::<std::io::Result<Vec<usize>>>()
        .map_err(io)?
        .into_iter()
        .sum();
    // A file that shrank while being read ends where its bytes did.
    buf.truncate(got.min(len));
    Ok(buf)
}
