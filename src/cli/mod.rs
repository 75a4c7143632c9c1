//! The subcommands, one module each, and what they share: the common flags
//! ([`flags`]), scene overrides, output paths and the signals that stop a
//! render.

pub mod bench;
pub mod compare;
pub mod converge;
pub mod diff;
pub mod export;
pub mod flags;
pub mod info;
pub mod job;
pub mod material;
pub mod merge;
pub mod output;
pub mod raster;
pub mod render;
pub mod validate;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use rendeq::film::Film;
use rendeq::image_io::write_png;
use rendeq::render_state::RenderIdentity;
use rendeq::sampler::SampleRange;
use rendeq::scene::Scene;

/// The PNG path: `--png`, or the EXR's path with .png; never the EXR itself.
pub fn png_path(exr: &Path, png: Option<&Path>) -> Result<PathBuf> {
    let png = png
        .map(Path::to_path_buf)
        .unwrap_or_else(|| exr.with_extension("png"));
    if png == exr {
        bail!(
            "the EXR and the PNG would both be written to {} (give -o a .exr path, or --png another one)",
            exr.display()
        );
    }
    Ok(png)
}

/// A path-traced film of `ranges` of the render `identity` as the EXR
/// (every channel of `film_channels`, and the provenance in its header) and
/// the PNG.
pub fn write_images(
    exr: &Path,
    png: &Path,
    film: &Film,
    (identity, ranges): (&RenderIdentity, &[SampleRange]),
    exposure: f32,
) -> Result<()> {
    rendeq::render_state::write_render_exr(exr, film, identity, ranges)?;
    write_png(png, film.width, film.height, &film.beauty(), exposure)
        .with_context(|| "writing the PNG")
}

/// A check that ran and failed: the command has printed its report, and
/// exits with 1 (`main` prints this message without the `error:` prefix).
#[derive(Debug)]
pub struct CheckFailed(pub String);

impl std::fmt::Display for CheckFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FAIL: {}", self.0)
    }
}

impl std::error::Error for CheckFailed {}

/// Checks that ran and could not decide at this sample count: no row
/// failed, some were inconclusive; the command exits with 3.
#[derive(Debug)]
pub struct Inconclusive(pub String);

impl std::fmt::Display for Inconclusive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "INCONCLUSIVE: {}", self.0)
    }
}

impl std::error::Error for Inconclusive {}

/// Writes `value` as pretty JSON to `path`, atomically.
pub fn write_json(path: &std::path::Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    rendeq::image_io::write_atomically(path, |tmp| Ok(std::fs::write(tmp, text + "\n")?))
}

/// `--spp`, `--seed` and `--resolution`, shared by `render`, `compare` and
/// `validate SCENE`.
pub fn apply_common_overrides(
    scene: &mut Scene,
    spp: Option<u32>,
    seed: Option<u64>,
    resolution: &flags::Resolution,
) -> Result<()> {
    rendeq::scene::Overrides {
        spp,
        seed,
        resolution: resolution.resolution,
        ..Default::default()
    }
    .apply(scene, rendeq::scene::Naming::Flags)
}

/// SIGINT (Ctrl-C) and SIGTERM (what `timeout`, Slurm and Kubernetes send
/// before they kill): either sets the stop flag, so a render finishes the
/// rows in flight and writes what was computed (its image, and its state
/// when it has one), then exits with 128 + the signal's number.
pub struct Interrupt {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicI32>,
}

impl Interrupt {
    /// Takes over SIGINT and SIGTERM for the rest of the process.
    pub fn install() -> Result<Self> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let stop = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicI32::new(0));
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
            .context("cannot install the SIGINT and SIGTERM handlers")?;
        let (s, which) = (stop.clone(), signal.clone());
        std::thread::spawn(move || {
            for sig in signals.forever() {
                // a second signal while stopping is ignored: the outputs are written first
                if which
                    .compare_exchange(0, sig, Ordering::Relaxed, Ordering::Relaxed)
                    .is_ok()
                {
                    s.store(true, Ordering::Relaxed);
                    let name = if sig == SIGTERM { "SIGTERM" } else { "SIGINT" };
                    eprintln!(
                        "\ninterrupted ({name}): finishing the rows in flight, then writing what was computed"
                    );
                }
            }
        });
        Ok(Self { stop, signal })
    }

    /// The flag the render polls.
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }

    /// `Err(Interrupted)` when a signal came, so that the process exits with
    /// 130 (SIGINT) or 143 (SIGTERM) once its outputs are written.
    pub fn check(&self) -> Result<()> {
        match self.signal.load(Ordering::Relaxed) {
            0 => Ok(()),
            sig => Err(Interrupted(sig).into()),
        }
    }
}

/// The command stopped on a signal after writing what it had computed; the
/// process exits with 128 + the signal's number, as a shell reports a
/// process the signal killed, so scripts can tell it from a finished run.
#[derive(Debug)]
pub struct Interrupted(pub i32);

impl Interrupted {
    pub fn exit_code(&self) -> u8 {
        (128 + self.0).clamp(0, 255) as u8
    }
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self.0 {
            signal_hook::consts::SIGTERM => "SIGTERM",
            signal_hook::consts::SIGINT => "SIGINT",
            _ => "a signal",
        };
        write!(
            f,
            "stopped by {name}: the outputs hold the samples computed (exit code {})",
            self.exit_code()
        )
    }
}

impl std::error::Error for Interrupted {}

/// The value parser of the count flags (`--spp`, `--threads`, `--block`,
/// ...): a whole number >= 1, with the complaint in the user's words
/// (`expected a whole number ≥ 1, got "-4"`). Give the flag
/// `allow_negative_numbers = true`, so that `--spp -4` reaches it rather
/// than clap's advice to write `-- -4` (`allow_hyphen_values` would also
/// take a flag for the value: `--spp --threads 2` would complain of `2`).
pub fn parse_count<T: TryFrom<u64>>(s: &str) -> Result<T, String> {
    parse_whole(s, 1)
}

/// The value parser of `--seed`: any whole number >= 0 that fits in 64 bits.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    parse_whole(s, 0)
}

fn parse_whole<T: TryFrom<u64>>(s: &str, least: u64) -> Result<T, String> {
    let t = s.trim();
    let too_large = || {
        // the largest 2^k - 1 that T holds
        let most = (0..64)
            .map(|k| u64::MAX >> k)
            .find(|&m| T::try_from(m).is_ok());
        format!(
            "expected a whole number from {least} to {}, got \"{s}\"",
            most.unwrap_or(0)
        )
    };
    match t.parse::<u64>() {
        Ok(n) if n >= least => T::try_from(n).map_err(|_| too_large()),
        Err(_) if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) => Err(too_large()),
        _ => Err(format!("expected a whole number ≥ {least}, got \"{s}\"")),
    }
}

#[cfg(test)]
mod tests {
    use super::{parse_count, parse_seed};

    #[test]
    fn parse_count_takes_whole_numbers_from_one() {
        assert_eq!(parse_count::<u32>("4"), Ok(4));
        assert_eq!(parse_count::<usize>(" 12 "), Ok(12));
        for bad in ["0", "-4", "2.5", "ten", ""] {
            assert_eq!(
                parse_count::<u32>(bad),
                Err(format!("expected a whole number ≥ 1, got \"{bad}\"")),
            );
        }
        assert_eq!(
            parse_count::<u32>("4294967296"),
            Err("expected a whole number from 1 to 4294967295, got \"4294967296\"".into())
        );
        assert_eq!(
            parse_count::<u64>("99999999999999999999"),
            Err(
                "expected a whole number from 1 to 18446744073709551615, got \"99999999999999999999\""
                    .into()
            )
        );
        assert_eq!(parse_seed("0"), Ok(0));
        assert_eq!(
            parse_seed("-1"),
            Err("expected a whole number ≥ 0, got \"-1\"".into())
        );
    }
}
