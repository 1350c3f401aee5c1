//! One module a command: its clap arguments and its `run`. The flags several commands share are
//! in [`crate::cli::args`]; what the commands compute is in the library layers.

pub mod classify;
pub mod convert;
pub mod embed;
pub mod eval;
pub mod eval_spot;
pub mod features;
pub mod info;
pub mod record;
pub mod search;
pub mod spot;
pub mod templates;
pub mod watch;
