//! The integration test binary: reading real motion files, malformed input, round trips, the CLI,
//! retrieval, evaluation, classification, templates, recording examples, spotting and `watch`.
//!
//! `cargo test` runs on the bundled data of `data/`; `cargo test -- --ignored` runs the tests
//! that need the research-only corpora of `../shared/data` (see [`fixtures`]) and the surveys.

mod cli;
mod evaluation;
mod fixtures;
mod formats;
mod fuzz_corpus;
mod plot;
mod record;
mod retrieval;
mod root;
mod spot_eval;
mod spotting;
mod templates;
mod watch;
