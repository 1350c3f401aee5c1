//! Integration tests of the core's algorithms, one test binary with a module per concern:
//!
//! - [`oracle`]: an independent exact solver of the transportation problem (minilp, in f64), the
//!   reference ground distance (paper eq. 3) and the oracle's own checks against closed forms.
//! - [`gen`]: proptest strategies for feature sets, EMD problems (degenerate ones among them) and
//!   motions, and the fixed-seed configuration every property runs with.
//! - [`rng`]: the seeded generator of the tests' fixed data.
//! - [`dp`]: Douglas-Peucker keeps both ends and the tolerance, masses and times.
//! - [`emd_lp`]: the EMD equals the LP optimum.
//! - [`metric`]: zero on equal sets, symmetry, triangle inequality, the ground distance, the
//!   centroid bound.
//! - [`abandon`]: early abandoning of the motion distance (paper eq. 1) never changes a result
//!   under the bound.
//! - [`robust`]: NaN, infinities, empty and oversized inputs give errors, never panics.
//! - [`regress`]: named degenerate cases.
//! - [`baselines`]: DTW and Uniform Scaling against plain references in f64.
//! - [`spring`]: SPRING against a brute-force subsequence DTW.
//!
//! Every property uses a fixed seed (see [`gen::config`]) and every fixed input comes from
//! [`rng::Rng`], so a failure reproduces on every run; the shrunk input is printed by proptest.

mod abandon;
mod baselines;
mod dp;
mod emd_lp;
mod gen;
mod metric;
mod oracle;
mod regress;
mod rng;
mod robust;
mod spring;
