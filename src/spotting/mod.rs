//! Spotting gestures in streams with the core's matcher: the template set in memory, the desktop
//! matcher and replaying a clip ([`templates`]), reading a pack and setting a matcher up
//! ([`setup`]), building packs from labelled examples ([`build`]), calibrating thresholds on
//! recordings ([`calibrate`]), cutting repetitions out of a stream ([`segment`]), setting each template's threshold against the stream ([`decide`]),
//! scoring events against truth ([`score`]), the live pipeline ([`pipeline`]), and the picture of
//! a clip's decisions ([`trace`], [`plot`]).

pub mod build;
pub mod calibrate;
pub mod decide;
pub mod pipeline;
pub mod plot;
pub mod score;
pub mod segment;
pub mod setup;
pub mod templates;
pub mod trace;
