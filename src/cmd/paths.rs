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

/// The folder a file would be written into.
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
