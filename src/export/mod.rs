//! Scenes written for other renderers, so that a second implementation of
//! the rendering equation can check rendeq's images ([`mitsuba`]: Mitsuba 3).

pub mod mitsuba;
