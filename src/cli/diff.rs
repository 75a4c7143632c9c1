//! `rendeq diff`: the error of an image against a reference.

use std::path::PathBuf;

use anyhow::{Result, bail};

#[derive(clap::Args)]
pub struct DiffArgs {
    /// The image to judge (its R, G, B channels).
    image: PathBuf,
    /// The reference image.
    reference: PathBuf,
}

pub fn run(a: DiffArgs) -> Result<()> {
    let (w, h, img) = rendeq::metrics::read_rgb(&a.image)?;
    let (rw, rh, reference) = rendeq::metrics::read_rgb(&a.reference)?;
    if (w, h) != (rw, rh) {
        bail!(
            "{} is {w}x{h} but {} is {rw}x{rh}",
            a.image.display(),
            a.reference.display()
        );
    }
    let e = rendeq::metrics::image_error(&img, &reference)?;
    println!(
        "rmse {:.6e}  rel_mse {:.6e}  mae {:.6e}  mean {:.6} (reference {:.6}, ratio {:.5})",
        e.rmse,
        e.rel_mse,
        e.mae,
        e.mean,
        e.reference_mean,
        e.mean / e.reference_mean
    );
    Ok(())
}
