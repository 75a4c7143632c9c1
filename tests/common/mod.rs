//! Shared test support: the chi-square harness, the spherical grids it bins
//! into (also used for quadrature), and small scene helpers.
#![allow(dead_code)]

pub mod chi2;
pub mod scenes;
