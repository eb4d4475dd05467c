//! Finding the files a scene names (MTL libraries, texture maps) as exporters write them:
//! relative to the folder of the file that names them, never the working directory; `\` is a
//! separator (Windows exporters); when the exact name is missing, a match that ignores case, then
//! the base name in that folder (an absolute path from the exporting machine).

use std::path::{Component, Path, PathBuf};

/// The folder a file's relative references resolve against: its parent, or `.` for a bare
/// name (`Path::new("model.obj").parent()` is the empty path, which `read_dir` refuses).
pub fn folder_of(file: &Path) -> &Path {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Where a named file was found, or every path that was tried.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// The name as written, relative to the folder.
    Exact(PathBuf),
    /// A file whose name differs from the one written (in case, or in its folders): worth a
    /// one-line notice.
    Approximate(PathBuf),
    /// Nothing there: the paths tried, for the warning.
    Missing(Vec<PathBuf>),
}

impl Lookup {
    /// The file found, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Lookup::Exact(p) | Lookup::Approximate(p) => Some(p),
            Lookup::Missing(_) => None,
        }
    }

    /// "looked for A, B (ignoring case) and C": what the warning for a missing file says.
    pub fn tried(&self) -> String {
        match self {
            Lookup::Missing(tried) => {
                let shown: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
                format!("tried {}, ignoring case", shown.join(", "))
            }
            _ => String::new(),
        }
    }
}

/// Finds `name`, as a file that names it writes it, relative to `dir`: as written (with `\`
/// as `/`), then each component matched without regard to case, then by its base name in
/// `dir`, exactly or ignoring case.
pub fn find(dir: &Path, name: &str) -> Lookup {
    let name = name.trim().replace('\\', "/");
    let written = Path::new(&name);
    let direct = dir.join(written);
    // (A folder of that name is found too: its reader says what is wrong with it.)
    if direct.exists() {
        return Lookup::Exact(direct);
    }
    let mut tried = vec![direct];
    if written.is_relative() {
        if let Some(p) = find_ignoring_case(dir, written) {
            return Lookup::Approximate(p);
        }
    }
    if let Some(base) = written.file_name() {
        let in_dir = dir.join(base);
        if !tried.contains(&in_dir) {
            if in_dir.is_file() {
                return Lookup::Approximate(in_dir);
            }
            if let Some(p) = find_ignoring_case(dir, Path::new(base)) {
                return Lookup::Approximate(p);
            }
            tried.push(in_dir);
        }
    }
    Lookup::Missing(tried)
}

/// `relative` under `dir`, each component matched without regard to case.
fn find_ignoring_case(dir: &Path, relative: &Path) -> Option<PathBuf> {
    let mut at = dir.to_path_buf();
    for part in relative.components() {
        match part {
            Component::Normal(want) => {
                let want = want.to_string_lossy().to_lowercase();
                let found = std::fs::read_dir(&at)
                    .ok()?
                    .filter_map(|e| e.ok())
                    .find(|e| e.file_name().to_string_lossy().to_lowercase() == want)?;
                at = found.path();
            }
            Component::CurDir => {}
            Component::ParentDir => at.push(".."),
            _ => return None,
        }
    }
    at.is_file().then_some(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_found_as_exporters_write_them() {
        let d = std::env::temp_dir().join(format!("whitted-find-{}", std::process::id()));
        std::fs::create_dir_all(d.join("Maps/Wood")).unwrap();
        std::fs::write(d.join("Maps/Wood/Albedo.png"), b"x").unwrap();
        let want = d.join("Maps/Wood/Albedo.png");
        assert_eq!(find(&d, "Maps/Wood/Albedo.png"), Lookup::Exact(want.clone()));
        assert_eq!(find(&d, "maps\\wood\\ALBEDO.PNG"), Lookup::Approximate(want));
        std::fs::write(d.join("bark.jpg"), b"x").unwrap();
        assert_eq!(
            find(&d, "C:\\Users\\artist\\maps\\BARK.jpg"),
            Lookup::Approximate(d.join("bark.jpg"))
        );
        let missing = find(&d, "textures\\missing.png");
        assert_eq!(
            missing,
            Lookup::Missing(vec![d.join("textures/missing.png"), d.join("missing.png")])
        );
        assert!(missing.tried().contains("textures/missing.png"));
        // A folder is found as written (its reader refuses it), never by a looser match.
        assert_eq!(find(&d, "Maps"), Lookup::Exact(d.join("Maps")));
        assert!(matches!(find(&d, "maps"), Lookup::Missing(_)));
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_bare_file_name_resolves_in_the_working_folder() {
        assert_eq!(folder_of(Path::new("model.obj")), Path::new("."));
        assert_eq!(folder_of(Path::new("a/model.obj")), Path::new("a"));
    }
}
