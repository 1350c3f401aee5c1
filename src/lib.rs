//! # morphmatch
//!
//! The std front-end of morphmatch: it reads motion (BVH, ASF/AMC, delimited text), turns clips
//! into Douglas-Peucker features with the `no_std` core [`morphmatch_core`], and compares them by
//! the Earth Mover's Distance of "Motion Retrieval Based on Energy Morphing" (Tam, Zheng, Corbyn,
//! Lau). The matching itself lives in the core; this crate never reimplements it.
//!
//! The layers, each using only those listed before it (and the core):
//!
//! - [`error`]: the front-end's [`Error`](error::Error) and [`Result`](error::Result).
//! - [`json`]: numbers as JSON text (a `f32`'s shortest decimal, seconds to the microsecond).
//! - [`parallel`]: a parallel map and a closure run on a large stack.
//! - [`motion`]: the clip model (joints, kinds, frames, resampling).
//!   - [`motion::weights`]: per-joint weights of the motion distance.
//! - [`io`]: reading motion, and where the bundled data lives.
//!   - [`io::formats`]: the readers' common interface, whole or streamed, and their errors.
//!     - [`io::formats::bvh`]: BVH files.
//!     - [`io::formats::asf_amc`]: Acclaim ASF skeletons and AMC motion.
//!     - [`io::formats::csv`]: delimited text, a frame a line.
//!     - [`io::formats::ucr`]: UCR time-series archive sets.
//!     - [`io::formats::weights`]: joint weights files.
//!     - [`io::formats::lex`]: lexical items the parsers share.
//!   - [`io::manifest`]: manifests of labelled segments.
//!   - [`io::serial`]: clean lines from a serial port.
//! - [`retrieval`]: comparing clips and the paper's experiments.
//!   - [`retrieval::compare`]: clip features and the core's motion distance.
//!   - [`retrieval::metric`]: EMD, DTW, Uniform Scaling and Euclidean behind one enum.
//!   - [`retrieval::search`]: databases and k-nearest-neighbour search with pruning.
//!   - [`retrieval::eval`]: precision-recall and classification (the paper's section 4).
//!   - [`retrieval::plot`]: PNG figures.
//! - [`spotting`]: spotting gestures in streams with the core's matcher.
//!   - [`spotting::templates`]: templates in memory, the desktop matcher, replaying a clip.
//!   - [`spotting::setup`]: reading a pack and setting a matcher up.
//!   - [`spotting::build`]: building template packs from labelled examples.
//!   - [`spotting::calibrate`]: threshold calibration on recordings with truth.
//!   - [`spotting::score`]: events against truth action points.
//!   - [`spotting::pipeline`]: the live pipeline (reader, matcher and sink threads).
//! - [`cli`]: the command line: dispatch and exit codes.
//!   - [`cli::args`]: shared flag groups and the value parsers.
//!   - [`cli::commands`]: one module a command.
//!     - [`cli::commands::info`]: `info`, what a motion file holds.
//!     - [`cli::commands::features`]: `features`, key points and features of each joint.
//!     - [`cli::commands::convert`]: `convert`, a clip's frames as delimited text.
//!     - [`cli::commands::search`]: `search`, the k nearest clips of a database.
//!     - [`cli::commands::eval`]: `eval`, the paper's experiments on a manifest.
//!     - [`cli::commands::classify`]: `classify`, 1-NN classification.
//!     - [`cli::commands::templates`]: `templates build | show | segments`.
//!     - [`cli::commands::spot`]: `spot`, events in a recording.
//!     - [`cli::commands::eval_spot`]: `eval-spot`, spotting scored against truth.
//!     - [`cli::commands::watch`]: `watch`, a live stream.
//!     - [`cli::commands::embed`]: `embed`, the firmware example's inputs.
//!   - [`cli::bench`]: benchmark commands that print figures.
//!   - [`cli::latency`]: `bench latency`, the live pipeline's latency.
//!   - [`cli::soak`]: `bench soak`, the memory of an hour-long watch.
//!   - [`cli::demo`]: the demo, run with no command.
//!   - [`cli::tour`]: `tour`, the bundled clips compared.
//!
//! [`core`] re-exports the core crate.

pub mod cli;
pub mod error;
pub mod io;
pub mod json;
pub mod motion;
pub mod parallel;
pub mod retrieval;
pub mod spotting;

pub use morphmatch_core as core;
