//! `rendeq export mitsuba`: a scene as a Mitsuba 3 scene ([`rendeq::export::mitsuba`]).

use std::path::PathBuf;

use anyhow::Result;

#[derive(clap::Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    to: Target,
}

#[derive(clap::Subcommand)]
enum Target {
    /// A Mitsuba 3 scene (XML), with a lat-long map beside it for an environment.
    Mitsuba {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The XML to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

pub fn run(a: ExportArgs) -> Result<()> {
    match a.to {
        Target::Mitsuba { scene, output } => {
            super::output::check_file(&output, "-o", &["xml"])?;
            rendeq::export::mitsuba::write(&scene, &output)?;
            println!(
                "wrote {} (render it with: mitsuba {})",
                output.display(),
                output.display()
            );
            Ok(())
        }
    }
}
