//! The default job, run by `morphmatch` with no arguments: a short tour of the bundled clips.
//!
//! Until spotting exists, it reads the bundled CMU clips, prints their Douglas-Peucker features
//! and the EMD motion distances between them.

use crate::cli::{Error, EXIT_OK};

/// Run the tour.
pub fn run() -> Result<u8, Error> {
    println!("morphmatch: the tour of the bundled clips needs the BVH reader (in progress)");
    Ok(EXIT_OK)
}
