//! `rendeq bench`: the benchmark suite of bundled scenes (see `rendeq::bench`).

use std::path::PathBuf;

use anyhow::{Context, Result};

use rendeq::bench::SUITE;
use rendeq::bundled::BundledScenes;
use rendeq::image_io::write_atomically;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Fewer samples per pixel (a smoke run: the noise figures are rough).
    #[arg(long)]
    quick: bool,
    /// Also write the report as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = super::parse_count::<usize>, allow_negative_numbers = true)]
    threads: Option<usize>,
    /// The `scenes/` directory of a rendeq checkout (default: the bundled
    /// scenes, built into the binary).
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// Only these suite scenes, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Print the suite (name, scene file under scenes/, spp, spp with --quick) and render nothing.
    #[arg(long)]
    list: bool,
}

pub fn run(a: BenchArgs) -> Result<()> {
    let suite: Vec<_> = if a.only.is_empty() {
        SUITE.to_vec()
    } else {
        a.only
            .iter()
            .map(|n| {
                SUITE
                    .iter()
                    .find(|s| s.name == n)
                    .copied()
                    .with_context(|| {
                        let names: Vec<_> = SUITE.iter().map(|s| s.name).collect();
                        format!(
                            "--only: no suite scene \"{n}\" (the suite: {})",
                            names.join(", ")
                        )
                    })
            })
            .collect::<Result<_>>()?
    };
    if a.list {
        print!("{}", rendeq::bench::list(&suite));
        return Ok(());
    }
    super::output::check_optional(a.json.as_deref(), "--json", &["json"])?;
    // the scenes built into the binary, unless --scenes names others
    let bundled = match &a.scenes {
        Some(_) => None,
        None => Some(BundledScenes::extract()?),
    };
    let dir = match (&a.scenes, &bundled) {
        (Some(dir), _) => dir.clone(),
        (None, b) => b.as_ref().expect("extracted").path().to_path_buf(),
    };
    let report = rendeq::bench::run(&dir, &suite, a.quick, a.threads, |m| {
        eprintln!("bench: {m}")
    })?;
    print!("{}", report.table());
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report)?;
        write_atomically(path, |tmp| Ok(std::fs::write(tmp, text + "\n")?))?;
    }
    Ok(())
}
