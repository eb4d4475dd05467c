//! Tells the linker where libembree4 is, and sets an rpath so tests and the binary run without
//! LD_LIBRARY_PATH. `embree4-sys` only emits `link-lib=embree4`.
//!
//! Search order: `EMBREE_DIR` (a folder with `lib/libembree4.so`), then the project's provisioned
//! copy in `.embree/` (made by `scripts/setup.sh`), then the system linker path.

use std::env;
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo:rerun-if-env-changed=EMBREE_DIR");
    println!("cargo:rerun-if-changed=build.rs");
    if env::var_os("CARGO_FEATURE_EMBREE").is_none() {
        return;
    }
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let vendored = manifest.join(".embree").join("lib");
    println!("cargo:rerun-if-changed={}", vendored.display());

    let lib_dir = if let Some(dir) = env::var_os("EMBREE_DIR") {
        let lib = PathBuf::from(dir).join("lib");
        if !has_embree(&lib) {
            fail(&format!("EMBREE_DIR is set but {} has no libembree4.so", lib.display()));
        }
        Some(lib)
    } else if has_embree(&vendored) {
        Some(vendored)
    } else {
        None
    };

    match lib_dir {
        Some(lib) => {
            println!("cargo:rustc-link-search=native={}", lib.display());
            println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
        }
        None => {
            let system = ["/usr/lib/x86_64-linux-gnu", "/usr/lib64", "/usr/lib", "/usr/local/lib"];
            if !system.iter().any(|d| has_embree(Path::new(d))) {
                fail("libembree4.so not found");
            }
            // On the system path the dynamic loader finds it without an rpath.
        }
    }
}

fn has_embree(dir: &Path) -> bool {
    dir.join("libembree4.so").exists()
}

fn fail(why: &str) -> ! {
    eprintln!(
        "error: {why}.\n\
         whitted's Embree backend needs Embree 4. Run `scripts/setup.sh` (it provisions Embree 4 into .embree/),\n\
         or set EMBREE_DIR to a folder with lib/libembree4.so, or install Debian 13's libembree-dev,\n\
         or build without Embree: `cargo build --no-default-features` (native backend only)."
    );
    std::process::exit(1);
}
