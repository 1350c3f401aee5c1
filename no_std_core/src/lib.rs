//! # morphmatch-core
//!
//! The allocation-free heart of morphmatch, an implementation of "Motion Retrieval Based on Energy
//! Morphing" (Tam, Zheng, Corbyn, Lau): per joint, a time series of 3-D samples is simplified by
//! Douglas-Peucker into weighted key points `<x, y, z, t, m>`, and two motions are compared by the
//! weighted sum over joints of the Earth Mover's Distance between their key points (the paper's
//! eq. 1-3).
//!
//! ## Guarantees
//!
//! - `#![no_std]`, no `alloc`, `#![deny(unsafe_code)]`: it builds for `thumbv7em-none-eabihf`.
//!   The one exception is the `vsqrt.f32` instruction on Arm hard-float targets ([`float`]).
//! - **No panics on any input.** Every public function validates its input (lengths, NaN,
//!   infinity, capacities) and returns a typed error. The only documented panics are compile-time
//!   capacity assertions.
//! - **Bounded memory.** All storage is caller-provided or sized by const generics; exceeding a
//!   capacity is an error such as [`error::SimplifyError::CapacityExceeded`], never a silent
//!   truncation.
//! - **Cost.** Batch Douglas-Peucker is O(n * k) for n samples and k key points; one EMD between
//!   feature sets of sizes n and m is O(n m) per simplex pivot with O(N^2) memory
//!   ([`emd::EmdSolver`]).
//!
//! ## Modules
//!
//! - [`motion`]: samples, frames, timestamps, angle unwrapping and circular differences.
//! - [`simplify`]: batch Douglas-Peucker into key points with masses.
//! - [`emd`]: the paper's ground distance (eq. 3) and an exact transportation simplex.
//! - [`distance`]: the motion distance (eq. 1), lower bounds and early abandoning.
//! - [`dtw`]: the DTW baseline over whole frames: Sakoe-Chiba band, early abandoning, LB_Keogh.
//! - [`scaling`]: the Uniform Scaling baseline (Keogh et al., VLDB 2004) and its lower bound.
//! - [`spring`]: SPRING, streaming subsequence DTW (Sakurai et al., ICDE 2007), O(m) a frame.
//! - [`incremental`]: streaming Douglas-Peucker, epsilon-bounded key points as frames arrive.
//! - [`matcher`]: the streaming matcher: frames in, an event when a template matches.
//! - [`pack`]: the template pack, a versioned, checksummed binary format (nom parser, emitter).
//! - [`error`]: the error enums.
//! - [`float`]: the f32 square root, on the FPU where there is one.
//!
//! ## Out of scope
//!
//! - Reading files, threads, clocks, allocation: the std front-end `morphmatch` does those.
//! - Euler-angle conversion and skeleton semantics: a joint is three numbers and a [`motion::JointKind`].
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
// Only for `f32::sqrt`, which vectorises where libm's does not ([`float`]).
#[cfg(all(feature = "std", not(test)))]
extern crate std;

pub mod distance;
pub mod dtw;
pub mod emd;
pub mod error;
pub mod float;
pub mod incremental;
pub mod matcher;
pub mod motion;
pub mod pack;
pub mod scaling;
pub mod simplify;
pub mod spring;
#[cfg(test)]
mod test_rng;

pub use distance::{Distance, JointMetric};
pub use dtw::{Envelope, FrameMetric};
pub use emd::{EmdSolver, Ground};
pub use error::{DistanceError, DtwError, EmdError, SimplifyError, SpringError};
pub use motion::{Feature, Instant, JointKind, Sample};
