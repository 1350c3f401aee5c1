//! The integration test binary: reading the real corpus, malformed input, round trips, the CLI.

mod cli;
mod formats;
