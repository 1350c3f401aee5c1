//! Property tests of the core's algorithms (issue 2, CONVENTIONS.md item 13), one test binary with
//! a module per concern:
//!
//! - [`oracle`]: an independent exact solver of the transportation problem (minilp, in f64), the
//!   reference ground distance (paper eq. 3) and the oracle's own checks against closed forms.
//! - [`gen`]: proptest strategies for feature sets, EMD problems (degenerate ones among them) and
//!   motions, and the fixed-seed configuration every property runs with.
//! - [`dp`]: Douglas-Peucker keeps both ends and the tolerance, masses and times.
//! - [`emd_lp`]: the EMD equals the LP optimum.
//! - [`metric`]: zero on equal sets, symmetry, triangle inequality, the ground distance, the
//!   centroid bound.
//! - [`abandon`]: early abandoning of the motion distance (paper eq. 1) never changes a result
//!   under the bound.
//! - [`robust`]: NaN, infinities, empty and oversized inputs give errors, never panics.
//! - [`regress`]: named degenerate cases.
//!
//! Every property uses a fixed seed (see [`gen::config`]), so a failure reproduces on every run;
//! the shrunk input is printed by proptest.

#[path = "props/abandon.rs"]
mod abandon;
#[path = "props/dp.rs"]
mod dp;
#[path = "props/emd_lp.rs"]
mod emd_lp;
#[path = "props/gen.rs"]
mod gen;
#[path = "props/metric.rs"]
mod metric;
#[path = "props/oracle.rs"]
mod oracle;
#[path = "props/regress.rs"]
mod regress;
#[path = "props/robust.rs"]
mod robust;
