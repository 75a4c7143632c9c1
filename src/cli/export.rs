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
        #[command(flatten)]
        defines: super::flags::Defines,
        /// The scene file (TOML, or Mitsuba XML: rendeq's reading of it).
        scene: PathBuf,
        /// The XML to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

pub fn run(a: ExportArgs) -> Result<()> {
    match a.to {
        Target::Mitsuba {
            defines,
            scene,
            output,
        } => {
            super::output::check_file(&output, "-o", &["xml"])?;
            if scene == output {
                anyhow::bail!("{} is the scene; it would be overwritten", scene.display());
            }
            if let Some(plugins) =
                rendeq::export::mitsuba::write_with(&scene, &defines.define, &output)?
            {
                // the plugin lives in Python: Mitsuba's command line cannot load it
                println!(
                    "wrote {} and {} (render it from Python: import mitsuba as mi; mi.set_variant(\"llvm_ad_rgb\"); import runpy; runpy.run_path(\"{}\"); mi.render(mi.load_file(\"{}\")))",
                    output.display(),
                    plugins.display(),
                    plugins.display(),
                    output.display()
                );
            } else {
                println!(
                    "wrote {} (render it with: mitsuba {})",
                    output.display(),
                    output.display()
                );
            }
            Ok(())
        }
    }
}
