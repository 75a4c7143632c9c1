//! Settings given from outside the scene file: the command line's flags and
//! the Python package's keywords, checked in one place so both say the same
//! about a bad value.

use anyhow::{Result, ensure};

use super::Scene;
use crate::sampler::SamplerKind;
use crate::settings::{IntegratorKind, Strategy};

/// Replacements for a scene's render settings and resolution; `None` keeps
/// the scene's own value.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    pub spp: Option<u32>,
    pub seed: Option<u64>,
    /// Width and height in pixels; the horizontal field of view is kept.
    pub resolution: Option<(u32, u32)>,
    /// Mitsuba 3's convention: -1 unlimited, 0 nothing, 1 emitters only.
    pub max_depth: Option<i32>,
    /// Wide enough for a bad value to be reported rather than wrapped.
    pub rr_depth: Option<i64>,
    pub sampler: Option<SamplerKind>,
    pub strategy: Option<Strategy>,
    pub integrator: Option<IntegratorKind>,
    pub layers: Option<bool>,
}

/// How a message names a setting: as the command line's flag
/// (`--max-depth`) or as the Python keyword (`max_depth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Naming {
    Flags,
    Keywords,
}

impl Naming {
    fn name(self, key: &str) -> String {
        match self {
            Naming::Flags => format!("--{}", key.replace('_', "-")),
            Naming::Keywords => key.to_string(),
        }
    }
}

impl Overrides {
    /// Checks every value, then gives them to `scene`; a bad value's
    /// message names it as `naming` says.
    pub fn apply(&self, scene: &mut Scene, naming: Naming) -> Result<()> {
        if let Some(d) = self.max_depth {
            ensure!(
                d >= -1,
                "{} must be -1 (unlimited) or >= 0 (0 renders nothing), got {d}",
                naming.name("max_depth")
            );
        }
        if let Some(d) = self.rr_depth {
            ensure!(
                (1..=u32::MAX as i64).contains(&d),
                "{} must be between 1 and {} (the path vertex from which Russian roulette may end a path), got {d}",
                naming.name("rr_depth"),
                u32::MAX
            );
        }
        if let Some(spp) = self.spp {
            ensure!(spp >= 1, "{} must be >= 1, got 0", naming.name("spp"));
        }
        if let Some((w, h)) = self.resolution {
            scene.set_resolution(w, h)?;
        }
        let r = &mut scene.render;
        r.spp = self.spp.unwrap_or(r.spp);
        r.seed = self.seed.unwrap_or(r.seed);
        r.max_depth = self.max_depth.unwrap_or(r.max_depth);
        r.rr_depth = self.rr_depth.map_or(r.rr_depth, |d| d as u32);
        r.sampler = self.sampler.unwrap_or(r.sampler);
        r.strategy = self.strategy.unwrap_or(r.strategy);
        r.integrator = self.integrator.unwrap_or(r.integrator);
        r.layers = self.layers.unwrap_or(r.layers);
        Ok(())
    }
}
