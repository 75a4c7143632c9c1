//! `rendeq compare`: what local lighting with an ambient term gets right and
//! wrong against the full solution of the rendering equation.

pub mod falsecolor;
pub mod plot;
