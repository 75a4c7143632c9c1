//! The flags of `rendeq render` that make a render one part of a larger one:
//! a sample range, checkpoints, resumption and a time budget. The work
//! itself is [`rendeq::render::render_job`]; the state file is
//! [`rendeq::render_state`].

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Result, bail, ensure};

use rendeq::film::Accumulator;
use rendeq::render::{Checkpoint, RenderJob, RenderOptions, RenderStats, render_job};
use rendeq::render_state::{RenderIdentity, RenderState, write_state};
use rendeq::sampler::SampleRange;
use rendeq::scene::Scene;

#[derive(clap::Args)]
pub struct JobArgs {
    /// Render only sample indices A..B (B exclusive) of every pixel, and write
    /// a render state for `rendeq merge` (to --checkpoint, default: the EXR's
    /// path with .state).
    #[arg(long, value_name = "A..B", conflicts_with = "spp")]
    samples: Option<SampleRange>,
    /// Write the render state to FILE at most every --checkpoint-every and at
    /// the end (atomically: a killed render leaves the previous checkpoint).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// How often to write the checkpoint, e.g. 30s, 10m, 1h30m.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration, default_value = "60s")]
    checkpoint_every: Duration,
    /// Continue the render whose state FILE holds (same scene and settings);
    /// its checkpoints go back to FILE unless --checkpoint names another.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// Render until this much wall time is spent, in whole passes (every pixel
    /// gets the same number of samples), e.g. 90s, 10m, 2h; --spp, if given,
    /// still caps the samples.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration)]
    time: Option<Duration>,
}

/// Parses a duration: numbers with units `ms`, `s`, `m` or `h`, e.g. `60s`,
/// `10m`, `1h30m`, `1.5h`; a bare number is seconds.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let bad = || format!("expected a duration such as 60s, 10m or 1h30m, got \"{s}\"");
    let mut total = 0.0f64;
    let mut rest = s.trim();
    ensure_nonempty(rest).map_err(|_| bad())?;
    while !rest.is_empty() {
        let num_len = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(rest.len());
        let value: f64 = rest[..num_len].parse().map_err(|_| bad())?;
        rest = &rest[num_len..];
        let unit_len = rest
            .find(|c: char| c.is_ascii_digit() || c == '.')
            .unwrap_or(rest.len());
        let seconds = match &rest[..unit_len] {
            "ms" => 1e-3,
            "" | "s" => 1.0,
            "m" | "min" => 60.0,
            "h" => 3600.0,
            _ => return Err(bad()),
        };
        rest = &rest[unit_len..];
        total += value * seconds;
    }
    if !(total > 0.0 && total < 1e9) {
        return Err(format!("the duration must be positive, got \"{s}\""));
    }
    Ok(Duration::from_secs_f64(total))
}

fn ensure_nonempty(s: &str) -> Result<(), ()> {
    if s.is_empty() { Err(()) } else { Ok(()) }
}

/// A render's part, worked out from the flags: which samples, from which
/// state, and where its state goes.
pub struct Plan {
    pub range: SampleRange,
    pub identity: RenderIdentity,
    resume: Option<Accumulator>,
    state_path: Option<PathBuf>,
    periodic: Option<Duration>,
    time: Option<Duration>,
}

impl JobArgs {
    /// Checks the flags against each other and against the state to resume.
    /// `spp` is the `--spp` flag; the scene's own spp applies otherwise.
    pub fn plan(&self, scene: &Scene, spp: Option<u32>, outputs: [&Path; 2]) -> Result<Plan> {
        let identity = RenderIdentity::of(scene)?;
        let resumed = self
            .resume
            .as_ref()
            .map(|p| -> Result<(PathBuf, RenderState)> {
                let state = RenderState::read(p)?;
                let d = state.identity.differences(&identity);
                ensure!(
                    d.is_empty(),
                    "cannot resume {}: it is a state of another render ({}); resume with the \
                     scene and flags it was rendered with",
                    p.display(),
                    d.join(", ")
                );
                ensure!(
                    state.ranges.len() == 1,
                    "cannot resume {}: it is a merge of several ranges ({} of them); resume \
                     the parts it was merged from",
                    p.display(),
                    state.ranges.len()
                );
                Ok((p.clone(), state))
            })
            .transpose()?;
        let from_state = resumed.as_ref().map(|(_, s)| s.ranges[0]);
        let cap = |start: u32, end: u32| {
            SampleRange::new(start, end).map_err(|e| anyhow::anyhow!("samples {e}"))
        };
        let range = match (self.samples, from_state) {
            (Some(r), _) => r,
            (None, Some(s)) => match spp {
                Some(n) => cap(s.start, n)?,
                None => s,
            },
            (None, None) => match (self.time, spp) {
                (Some(_), None) => cap(0, SampleRange::LIMIT)?,
                _ => cap(0, scene.render.spp)?,
            },
        };
        let resume = match resumed {
            None => None,
            Some((p, state)) => {
                let s = state.ranges[0];
                ensure!(
                    s.start == range.start,
                    "cannot resume {} (samples {s}) as samples {range}: a resumed range must \
                     start where the state's does",
                    p.display()
                );
                let (_, most) = state.film.sample_range();
                ensure!(
                    most <= range.len(),
                    "cannot resume {} as samples {range}: its pixels already hold up to {most} \
                     samples",
                    p.display()
                );
                Some(state.film)
            }
        };
        let state_path = self
            .checkpoint
            .clone()
            .or_else(|| self.resume.clone())
            .or_else(|| self.samples.map(|_| outputs[0].with_extension("state")));
        if let Some(s) = &state_path {
            let flag = if self.checkpoint.is_some() {
                "--checkpoint"
            } else if self.resume.is_some() {
                "--resume"
            } else {
                "the render state"
            };
            super::output::check_file(s, flag, &[])?;
            for o in outputs {
                if s == o {
                    bail!(
                        "the render state and an image would both be written to {}",
                        s.display()
                    );
                }
            }
        }
        let periodic =
            (self.checkpoint.is_some() || self.resume.is_some()).then_some(self.checkpoint_every);
        Ok(Plan {
            range,
            identity,
            resume,
            state_path,
            periodic,
            time: self.time,
        })
    }
}

impl Plan {
    /// Renders the part, writing its checkpoints and its final state (also
    /// when interrupted: nothing computed is lost). Returns the film, the
    /// statistics and the range it holds (a time budget shortens it).
    pub fn render(
        self,
        scene: &Scene,
        opts: &RenderOptions,
    ) -> Result<(Accumulator, RenderStats, SampleRange, Option<PathBuf>)> {
        let Plan {
            range,
            identity,
            resume,
            state_path,
            periodic,
            time,
        } = self;
        let mut write = |film: &Accumulator| -> Result<()> {
            let path = state_path.as_ref().expect("checkpoints have a path");
            write_state(path, &identity, &[range], film)
        };
        let checkpoint = periodic.map(|every| Checkpoint {
            every,
            write: &mut write,
        });
        let job = RenderJob {
            range,
            resume,
            time_budget: time,
            checkpoint,
        };
        let (film, stats) = render_job(scene, opts, job)?;
        // a budget ends the range where the samples end
        let range = if time.is_some() {
            let (_, most) = film.sample_range();
            SampleRange {
                start: range.start,
                end: range.start + most.max(1),
            }
        } else {
            range
        };
        if let Some(path) = &state_path {
            write_state(path, &identity, &[range], &film)?;
        }
        Ok((film, stats, range, state_path))
    }
}

#[cfg(test)]
mod tests {
    use super::parse_duration;
    use std::time::Duration;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("60s"), Ok(Duration::from_secs(60)));
        assert_eq!(parse_duration("10m"), Ok(Duration::from_secs(600)));
        assert_eq!(parse_duration("1h30m"), Ok(Duration::from_secs(5400)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("2"), Ok(Duration::from_secs(2)));
        for bad in ["", "0s", "10x", "m", "-5s"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
    }
}
