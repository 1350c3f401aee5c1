//! Spotting gestures in streams with the core's matcher: the template set in memory, the desktop
//! matcher and replaying a clip ([`templates`]), reading a pack and setting a matcher up
//! ([`setup`]), building packs from labelled examples ([`build`]), calibrating thresholds on
//! recordings ([`calibrate`]), setting each template's threshold against the stream ([`decide`]), scoring events against truth ([`score`]), and the live pipeline
//! ([`pipeline`]).

pub mod build;
pub mod calibrate;
pub mod decide;
pub mod pipeline;
pub mod score;
pub mod setup;
pub mod templates;
