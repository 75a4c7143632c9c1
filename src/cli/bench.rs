//! `rendeq bench`: the benchmark suite of bundled scenes (see `rendeq::bench`).

use std::path::PathBuf;

use anyhow::{Context, Result};

use rendeq::bench::SUITE;
use rendeq::bundled::BundledScenes;

use super::flags::{Json, Threads};

#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Also write the report as JSON")))]
pub struct BenchArgs {
    /// Fewer samples per pixel (a smoke run: the noise figures are rough).
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    json: Json,
    #[command(flatten)]
    threads: Threads,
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
    a.json.check()?;
    // the scenes built into the binary, unless --scenes names others
    let bundled = match &a.scenes {
        Some(_) => None,
        None => Some(BundledScenes::extract()?),
    };
    let dir = match (&a.scenes, &bundled) {
        (Some(dir), _) => dir.clone(),
        (None, b) => b.as_ref().expect("extracted").path().to_path_buf(),
    };
    let report = rendeq::bench::run(&dir, &suite, a.quick, a.threads.threads, |m| {
        eprintln!("bench: {m}")
    })?;
    print!("{}", report.table());
    a.json.write(&report)
}
