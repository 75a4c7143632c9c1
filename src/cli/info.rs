//! `rendeq info FILE.exr`: what made an image, from its header (the
//! provenance of [`rendeq::provenance`]), with its size, its channels and a
//! hash of their pixels: two files with equal `pixels` and equal entries but
//! `command` hold the same image (one render and its merged parts do).

use std::path::PathBuf;

use anyhow::Result;

use rendeq::image_io::{read_exr, read_exr_header};
use rendeq::provenance::{FNV_OFFSET, PREFIX, Provenance, fnv1a};

use super::flags::Json;

#[derive(clap::Args)]
pub struct InfoArgs {
    /// The EXR image.
    file: PathBuf,
    #[command(flatten)]
    json: Json,
}

pub fn run(a: InfoArgs) -> Result<()> {
    a.json.check()?;
    let h = read_exr_header(&a.file)?;
    let p = Provenance::from_attributes(&h.text);
    let pixels = format!("{:016x}", pixels_hash(&a.file)?);
    println!(
        "{}: {}x{}, {} channels: {}",
        a.file.display(),
        h.width,
        h.height,
        h.channels.len(),
        h.channels.join(" ")
    );
    println!("pixels {pixels} (FNV-1a 64 of the channels' names and bits)");
    if p.entries.is_empty() {
        println!("no rendeq provenance in its header (another program wrote it)");
    } else {
        println!("provenance:");
    }
    let width = p
        .entries
        .iter()
        .map(|(k, _)| k.len() - PREFIX.len())
        .max()
        .unwrap_or(0);
    for (k, v) in &p.entries {
        println!("  {:width$}  {v}", &k[PREFIX.len()..]);
    }
    let provenance: serde_json::Map<String, serde_json::Value> = p
        .entries
        .iter()
        .map(|(k, v)| {
            (
                k[PREFIX.len()..].to_string(),
                serde_json::Value::String(v.clone()),
            )
        })
        .collect();
    a.json.write(&serde_json::json!({
        "file": a.file.display().to_string(),
        "width": h.width,
        "height": h.height,
        "channels": h.channels,
        "pixels": pixels,
        "provenance": provenance,
    }))
}

/// FNV-1a 64 of every channel's name and f32 bits, in name order.
fn pixels_hash(file: &std::path::Path) -> Result<u64> {
    let (_, _, channels) = read_exr(file)?;
    let mut h = FNV_OFFSET;
    for (name, values) in &channels {
        h = fnv1a(h, name.as_bytes());
        h = fnv1a(h, &[0]);
        for v in values {
            h = fnv1a(h, &v.to_bits().to_le_bytes());
        }
    }
    Ok(h)
}
