//! Output paths, checked before any work is done: a run that would fail to write its result
//! after minutes of rendering should fail at once instead.

use std::path::{Path, PathBuf};
use whitted::Error;

/// Checks that `path` can be written as a file of one of the `extensions` (lower case):
/// its folder exists and it is not itself a folder. `what` names the flag in messages.
pub fn check_output(path: &Path, extensions: &[&str], what: &str) -> Result<(), Error> {
    let bad = |message: String| Error::InvalidInput(format!("{what} {}: {message}", path.display()));
    let ext = whitted::scene::lowercase_extension(path);
    if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        return Err(bad(format!("the file name must end in {}", list.join(" or "))));
    }
    if path.is_dir() {
        return Err(bad("is a folder".into()));
    }
    let folder = folder_of(path);
    if !folder.is_dir() {
        return Err(bad(format!("the folder {} does not exist", folder.display())));
    }
    Ok(())
}

/// Checks, before any work, that the folder `path` (which may not exist yet) can be made and
/// written: it is no file, and the nearest folder of it that exists takes a new file.
pub fn check_folder_writable(path: &Path, what: &str) -> Result<(), Error> {
    let bad = |message: String| Error::InvalidInput(format!("{what} {}: {message}", path.display()));
    if path.exists() && !path.is_dir() {
        return Err(bad("is a file, not a folder".into()));
    }
    let mut existing = path;
    while !existing.exists() {
        existing = match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !existing.is_dir() {
        return Err(bad(format!("{} is a file, not a folder", existing.display())));
    }
    let probe = existing.join(format!(".whitted-probe-{}", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(bad(format!("cannot write in {}: {e}", existing.display()))),
    }
}

/// The folder a file would be written into.
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
