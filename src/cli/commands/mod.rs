//! The motion commands: `info`, `features`, `convert`, `search`, `eval`, `classify`, and the
//! reading flags they share.

pub mod classify;
pub mod convert;
pub mod embed;
pub mod eval;
pub mod eval_spot;
pub mod features;
pub mod info;
pub mod search;
pub mod spot;
pub mod templates;
pub mod watch;
