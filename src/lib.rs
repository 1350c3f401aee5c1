//! # morphmatch
//!
//! The std front-end of morphmatch: it reads motion (BVH, ASF/AMC, delimited text), turns clips
//! into Douglas-Peucker features with the `no_std` core [`morphmatch_core`], and compares them by
//! the Earth Mover's Distance of "Motion Retrieval Based on Energy Morphing" (Tam, Zheng, Corbyn,
//! Lau). The matching itself lives in the core; this crate never reimplements it.
//!
//! Modules: [`cli`] (the command line), [`mod@bench`] (benchmark commands that print figures),
//! [`formats`] (BVH, ASF/AMC and delimited-text readers), [`motion`] (the clip model),
//! [`weights`] (per-joint weights), [`manifest`] (labelled segments), [`commands`] (`info`,
//! `features`, `convert`, `search`, `eval`, `classify`), [`metric`] (EMD, DTW, US and ED behind
//! one enum), [`retrieval`] (databases, k-NN with pruning), [`eval`] (precision-recall, the
//! paper's section 4), [`plot`] (PNG figures).

pub mod bench;
pub mod calibrate;
pub mod cli;
pub mod commands;
pub mod compare;
pub mod demo;
pub mod error;
pub mod eval;
pub mod formats;
pub mod latency;
pub mod manifest;
pub mod metric;
pub mod motion;
pub mod pipeline;
pub mod plot;
pub mod retrieval;
pub mod serial;
pub mod spot_eval;
pub mod spotting;
pub mod templates;
pub mod tour;
pub mod weights;

pub use morphmatch_core as core;
