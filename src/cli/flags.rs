//! The flags several subcommands share, each declared once and flattened
//! into every command that takes it (`#[command(flatten)]`), so that its
//! name, help, value check and messages are the same everywhere. A command
//! whose flag means a little more says so with `mut_arg` (`--json` of
//! `bench`, `--resolution` of `converge`).

use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;

use rendeq::scene::Scene;

/// `--threads N`.
#[derive(clap::Args)]
pub struct Threads {
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = super::parse_count::<usize>, allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

/// `-D NAME=VALUE`, repeatable: a Mitsuba XML scene's `<default>`
/// parameter, as Mitsuba's own `-D`.
#[derive(clap::Args)]
pub struct Defines {
    /// Set the <default> parameter NAME of a Mitsuba XML scene (repeatable).
    #[arg(short = 'D', value_name = "NAME=VALUE", value_parser = parse_define)]
    pub define: Vec<(String, String)>,
}

impl Defines {
    /// Loads the scene at `path` (TOML, or Mitsuba XML with these parameters).
    pub fn load(&self, path: &std::path::Path) -> Result<Scene> {
        rendeq::scene::load_scene_with(path, &self.define)
    }
}

fn parse_define(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, got \"{s}\""))?;
    if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!(
            "\"{k}\" is not a parameter name (letters, digits, _)"
        ));
    }
    Ok((k.to_string(), v.to_string()))
}

/// `--resolution WxH`.
#[derive(clap::Args)]
pub struct Resolution {
    /// Image size as WxH (overrides [camera] resolution).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<(u32, u32)>,
}

impl Resolution {
    /// Gives `scene` the resolution, when the flag is there.
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        if let Some((w, h)) = self.resolution {
            scene.set_resolution(w, h)?;
        }
        Ok(())
    }
}

/// `--json FILE`.
#[derive(clap::Args)]
pub struct Json {
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

impl Json {
    /// Checks the path before the work starts ([`super::output`]).
    pub fn check(&self) -> Result<()> {
        super::output::check_optional(self.json.as_deref(), "--json", &["json"])
    }

    /// Writes `value` as pretty JSON, when the flag is there.
    pub fn write(&self, value: &impl Serialize) -> Result<()> {
        match &self.json {
            Some(path) => super::write_json(path, value),
            None => Ok(()),
        }
    }
}

/// Parses `WxH` (e.g. `256x256`).
pub fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WxH, e.g. 256x256, got \"{s}\""))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in \"{s}\""))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in \"{s}\""))?;
    if w == 0 || h == 0 {
        return Err(format!("resolution must be at least 1x1, got \"{s}\""));
    }
    Ok((w, h))
}
