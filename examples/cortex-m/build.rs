//! Puts memory.x on the linker's path (cortex-m-rt's link.x includes it) and points the
//! firmware's `include_bytes!` at the folder of inputs `morphmatch embed` wrote:
//! `$MORPHMATCH_FW_INPUTS`, by default `generated/` next to this file.

use std::env;
use std::fs;
use std::path::PathBuf;

const INPUTS: [&str; 3] = ["pack.mmpk", "stream.bin", "expected.bin"];

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("writing memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");

    let here = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let dir =
        env::var_os("MORPHMATCH_FW_INPUTS").map_or_else(|| here.join("generated"), PathBuf::from);
    println!("cargo:rerun-if-env-changed=MORPHMATCH_FW_INPUTS");
    for f in INPUTS {
        let p = dir.join(f);
        if !p.is_file() {
            panic!(
                "{} is missing: write the firmware's inputs first, e.g. \
                 morphmatch embed --templates PACK --out {} FILES (docs/firmware.md)",
                p.display(),
                dir.display()
            );
        }
        println!("cargo:rerun-if-changed={}", p.display());
    }
    let dir = dir.canonicalize().expect("the inputs folder exists");
    println!("cargo:rustc-env=MORPHMATCH_FW_INPUTS={}", dir.display());
}
