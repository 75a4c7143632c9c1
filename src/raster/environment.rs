//! What environment mapping and the background see: radiance by world-space
//! direction.

use glam::Vec3A;

/// The surroundings seen by environment mapping: radiance arriving from the
/// world-space unit direction `dir`.
pub trait EnvLookup: Sync {
    fn radiance(&self, dir: Vec3A) -> Vec3A;
}

impl<F: Fn(Vec3A) -> Vec3A + Sync> EnvLookup for F {
    #[inline]
    fn radiance(&self, dir: Vec3A) -> Vec3A {
        self(dir)
    }
}

/// The scene's `[environment]`: the path tracer's lookup (same conventions,
/// rotation and scale).
impl EnvLookup for crate::light::environment::Environment {
    #[inline]
    fn radiance(&self, dir: Vec3A) -> Vec3A {
        self.lookup(dir)
    }
}

/// A black environment (no environment map).
pub fn no_environment(_dir: Vec3A) -> Vec3A {
    Vec3A::ZERO
}
