//! Checks of single values (finite points, non-negative colours) that every
//! stage of loading a scene shares; each error names the field.

use anyhow::{Result, ensure};
use glam::{Vec3, Vec3A};

pub(super) fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

pub(super) fn finite3(a: [f32; 3], what: &str) -> Result<Vec3> {
    ensure!(
        a.iter().all(|x| x.is_finite()),
        "{what} must be finite, got {a:?}"
    );
    Ok(v3(a))
}

pub(super) fn nonneg_rgb(a: [f32; 3], what: &str) -> Result<Vec3A> {
    ensure!(
        a.iter().all(|x| x.is_finite() && *x >= 0.0),
        "{what} must be finite and >= 0, got {a:?}"
    );
    Ok(Vec3A::from_array(a))
}
