//! The integration test binary: reading the real corpus, malformed input, round trips, the CLI,
//! retrieval, evaluation and classification.

mod cli;
mod evaluation;
mod formats;
mod retrieval;
mod spot_eval;
mod spotting;
mod templates;
mod watch;
