//! Reading and writing motion: the file formats ([`formats`]: BVH, ASF/AMC, delimited text, UCR
//! sets), manifests of labelled segments ([`manifest`]), the serial-port line framing of live
//! streams ([`serial`]), and where the bundled data lives ([`demo_dir`], [`cmu_demo_dir`]).

pub mod formats;
pub mod manifest;
pub mod serial;

use std::path::{Path, PathBuf};

/// The bundled demo folder (pack, recording and truth of the demo): `data/demo` under the
/// working directory, else under the source tree the binary was built from.
pub fn demo_dir() -> PathBuf {
    let local = Path::new("data/demo");
    if local.join("demo.mmpk").is_file() {
        return local.to_path_buf();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/demo")
}

/// The bundled CMU clips: `data/cmu-demo` under the working directory, else under the source
/// tree the binary was built from.
pub fn cmu_demo_dir() -> PathBuf {
    let local = Path::new("data/cmu-demo");
    if local.is_dir() {
        return local.to_path_buf();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/cmu-demo")
}
