//! Reading and writing image files (EXR, PNG), with no renderer types: what
//! is written is named f32 channels or an RGB plane. Files are written to a
//! temporary file in the target directory and renamed into place, so an
//! output file is either whole or absent (an interrupted or failed write
//! never leaves half an image).
//!
//! Files are read after [`check_format`] has looked at their first bytes,
//! so that a PNG renamed `.exr` is called a PNG rather than the decoder's
//! "file identifier missing"; a file a scene names that is missing gets the
//! near miss of its name beside it ([`not_found_hint`]).
//!
//! EXR layout (one part, f32): an image's plain `R`, `G`, `B` (every viewer
//! shows them), further layers as `<layer>.<channel>`; the path tracer's
//! channels are listed at `crate::film::film_channels`. The header carries
//! text pairs (what made the image, [`crate::provenance`]) as one string
//! attribute, `provenance`, of `key=value` lines in order: the exr crate
//! writes custom attributes from a hash map, in no fixed order, and one
//! attribute keeps the file's bytes a function of its contents.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail, ensure};
use exr::prelude::*;
use glam::DVec3;

use crate::color::linear_to_srgb;

/// A named f32 channel, rows top to bottom.
pub type Channel = (String, Vec<f32>);

/// An RGB image in f32, rows top to bottom.
pub type Plane = Vec<[f32; 3]>;

pub fn rgb_channels(prefix: &str, plane: &Plane, names: [&str; 3]) -> [Channel; 3] {
    let dot = if prefix.is_empty() {
        String::new()
    } else {
        format!("{prefix}.")
    };
    [0, 1, 2].map(|c| {
        (
            format!("{dot}{}", names[c]),
            plane.iter().map(|p| p[c]).collect(),
        )
    })
}

/// The header attribute that holds the text pairs.
const PROVENANCE_ATTRIBUTE: &str = "provenance";

/// Writes named f32 channels as a single-part EXR (ZIP compression),
/// atomically, with the text pairs `header` in its header (see the module
/// documentation).
pub fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    channels: Vec<Channel>,
    header: &[(String, String)],
) -> Result<()> {
    let n = width as usize * height as usize;
    ensure!(
        channels.iter().all(|(_, v)| v.len() == n),
        "internal: channel size does not match {width}x{height}"
    );
    let list: smallvec::SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|(name, v)| AnyChannel::new(name.as_str(), FlatSamples::F32(v)))
        .collect();
    let mut attributes = LayerAttributes::default();
    if !header.is_empty() {
        let lines: String = header.iter().map(|(k, v)| format!("{k}={v}\n")).collect();
        // EXR strings are bytes: UTF-8 is kept as it is
        attributes.other.insert(
            Text::from(PROVENANCE_ATTRIBUTE),
            AttributeValue::Text(Text::from_slice_unchecked(lines.as_bytes())),
        );
    }
    let layer = Layer::new(
        (width as usize, height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |tmp| {
        image.write().to_file(tmp).map_err(|e| anyhow!("{e}"))
    })
}

/// What an EXR's first part holds, read from its header alone.
#[derive(Debug, Clone)]
pub struct ExrHeader {
    pub width: u32,
    pub height: u32,
    pub channels: Vec<String>,
    /// The text pairs [`write_exr`] wrote, in order; empty for an EXR
    /// another program wrote.
    pub text: Vec<(String, String)>,
}

/// Reads an EXR's header (not its pixels).
pub fn read_exr_header(path: &Path) -> Result<ExrHeader> {
    check_format(path, ImageFormat::OpenExr)?;
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| anyhow!("cannot read EXR {}: {e}", path.display()))?;
    let header = meta
        .headers
        .first()
        .ok_or_else(|| anyhow!("EXR {} has no image part", path.display()))?;
    let text = match header
        .own_attributes
        .other
        .get(&Text::from(PROVENANCE_ATTRIBUTE))
    {
        Some(AttributeValue::Text(t)) => String::from_utf8_lossy(t.as_slice())
            .lines()
            .filter_map(|l| l.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        _ => Vec::new(),
    };
    Ok(ExrHeader {
        width: header.layer_size.0 as u32,
        height: header.layer_size.1 as u32,
        channels: header
            .channels
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        text,
    })
}

/// Reads every f32/f16 channel of the first part of an EXR by name, with its size.
pub fn read_exr(path: &Path) -> Result<(u32, u32, BTreeMap<String, Vec<f32>>)> {
    check_format(path, ImageFormat::OpenExr)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| anyhow!("cannot read EXR {}: {e}", path.display()))?;
    let size = image.layer_data.size;
    let map = image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok((size.0 as u32, size.1 as u32, map))
}

/// 8-bit sRGB PNG of linear RGB, scaled by 2^exposure and clamped to [0, 1]
/// (the clamp is for display only; the EXR keeps the full range).
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &Plane, exposure: f32) -> Result<()> {
    let bytes = to_srgb8(rgb, exposure);
    write_rgb8_png(path, width, height, &bytes)
}

/// The 8-bit sRGB bytes (R, G, B per pixel) [`write_png`] writes: linear RGB
/// times 2^exposure, clamped to [0, 1], sRGB-encoded, rounded. NaN becomes 0.
pub fn to_srgb8(rgb: &Plane, exposure: f32) -> Vec<u8> {
    let scale = 2f32.powf(exposure);
    rgb.iter()
        .flat_map(|p| p.map(|c| (linear_to_srgb(c * scale) * 255.0 + 0.5) as u8))
        .collect()
}

/// Writes 8-bit RGB bytes (rows top to bottom) as a PNG, atomically.
pub fn write_rgb8_png(path: &Path, width: u32, height: u32, bytes: &[u8]) -> Result<()> {
    ensure!(
        bytes.len() == width as usize * height as usize * 3,
        "internal: {} bytes for a {width}x{height} RGB image",
        bytes.len()
    );
    write_atomically(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            bytes,
            width,
            height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| anyhow!("{e}"))
    })
}

/// Calls `write` on a temporary path next to `path`, then renames it over `path`.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create directory {}", dir.display()))?;
    let tmp = tempfile::Builder::new()
        .prefix(".rendeq-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a file in {}", dir.display()))?;
    write(tmp.path()).with_context(|| format!("cannot write {}", path.display()))?;
    // temporary files are created private (0600); an image is an ordinary file
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644))
            .with_context(|| format!("cannot set permissions of {}", path.display()))?;
    }
    tmp.persist(path)
        .map_err(|e| anyhow!("cannot write {}: {}", path.display(), e.error))?;
    Ok(())
}

/// Mean of an RGB plane, per channel.
pub fn plane_mean(p: &Plane) -> DVec3 {
    p.iter()
        .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
        .sum::<DVec3>()
        / p.len().max(1) as f64
}

/// The image formats rendeq reads, as their first bytes tell them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    OpenExr,
    Png,
    Jpeg,
    RadianceHdr,
}

impl ImageFormat {
    fn name(self) -> &'static str {
        match self {
            ImageFormat::OpenExr => "OpenEXR",
            ImageFormat::Png => "PNG",
            ImageFormat::Jpeg => "JPEG",
            ImageFormat::RadianceHdr => "Radiance HDR",
        }
    }

    /// The file name extensions of the format, the usual one first.
    fn extensions(self) -> &'static [&'static str] {
        match self {
            ImageFormat::OpenExr => &["exr"],
            ImageFormat::Png => &["png"],
            ImageFormat::Jpeg => &["jpg", "jpeg"],
            ImageFormat::RadianceHdr => &["hdr"],
        }
    }

    /// The format a file name's extension (any case) stands for.
    pub fn of_extension(path: &Path) -> Option<ImageFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        [
            ImageFormat::OpenExr,
            ImageFormat::Png,
            ImageFormat::Jpeg,
            ImageFormat::RadianceHdr,
        ]
        .into_iter()
        .find(|f| f.extensions().contains(&ext.as_str()))
    }

    /// "an OpenEXR image", "a PNG image".
    pub fn an_image(self) -> String {
        let article = if self == ImageFormat::OpenExr {
            "an"
        } else {
            "a"
        };
        format!("{article} {} image", self.name())
    }
}

/// What the first bytes of a file say it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sniffed {
    Image(ImageFormat),
    /// No bytes at all.
    Empty,
    /// None of the formats' signatures.
    Unknown,
}

/// The format of a file from its first bytes (16 are enough): OpenEXR's
/// magic number 76 2f 31 01, PNG's signature 89 50 4e 47 0d 0a 1a 0a,
/// JPEG's start of image ff d8 ff, Radiance HDR's `#?RADIANCE` or `#?RGBE`.
pub fn sniff(head: &[u8]) -> Sniffed {
    let format = if head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        ImageFormat::OpenExr
    } else if head.starts_with(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]) {
        ImageFormat::Png
    } else if head.starts_with(&[0xff, 0xd8, 0xff]) {
        ImageFormat::Jpeg
    } else if head.starts_with(b"#?RADIANCE") || head.starts_with(b"#?RGBE") {
        ImageFormat::RadianceHdr
    } else if head.is_empty() {
        return Sniffed::Empty;
    } else {
        return Sniffed::Unknown;
    };
    Sniffed::Image(format)
}

/// What the first bytes of the file at `path` say it holds.
pub fn sniff_file(path: &Path) -> Result<Sniffed> {
    use std::io::Read;
    let mut head = Vec::with_capacity(16);
    std::fs::File::open(path)
        .and_then(|f| f.take(16).read_to_end(&mut head))
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(sniff(&head))
}

/// Checks by its first bytes that `path` holds a `want` image, and says
/// what it holds otherwise: "sky.exr is a PNG image, not OpenEXR (its name
/// ends in .exr): rename it to .png, or convert it", "... is an empty file",
/// "cannot decode ...: it is not a PNG image".
pub fn check_format(path: &Path, want: ImageFormat) -> Result<()> {
    let p = path.display();
    let found = match sniff_file(path)? {
        Sniffed::Image(f) if f == want => return Ok(()),
        Sniffed::Image(f) => f,
        Sniffed::Empty => bail!("{p} is an empty file, not {}", want.an_image()),
        Sniffed::Unknown => bail!(
            "cannot decode {p}: it is not {} (its first bytes are none of the formats rendeq reads: OpenEXR, PNG, JPEG, Radiance HDR)",
            want.an_image()
        ),
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some(ext) if ImageFormat::of_extension(path) == Some(want) => bail!(
            "{p} is {}, not {} (its name ends in .{ext}): rename it to .{}, or convert it",
            found.an_image(),
            want.name(),
            found.extensions()[0]
        ),
        _ => bail!(
            "{p} is {}, not {}: convert it to {}",
            found.an_image(),
            want.name(),
            want.name()
        ),
    }
}

/// What to add to "file X not found": the near miss of its name in its
/// folder (" (did you mean `stanford-bunny.obj`?)": the same name but for
/// case and `-`, `_` or ` `, or within a third of its length in edit
/// distance), ": the folder D does not exist" (with the near miss of the
/// folder's name), ": it is a folder", or nothing.
pub fn not_found_hint(path: &Path) -> String {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let did_you_mean = |near: Option<String>| {
        near.map(|n| format!(" (did you mean `{n}`?)"))
            .unwrap_or_default()
    };
    if path.is_dir() {
        return ": it is a folder".into();
    }
    if !dir.is_dir() {
        let up = match dir.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let near = dir
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| nearest_name(up, n, true));
        return format!(
            ": the folder {} does not exist{}",
            dir.display(),
            did_you_mean(near)
        );
    }
    let near = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| nearest_name(dir, n, false));
    did_you_mean(near)
}

/// The entry of `dir` (a folder if `folder`, else a file) nearest to
/// `name`: compared without case, with `-`, `_` and ` ` alike, in edit
/// distance (a transposition counts once) within a third of its length.
fn nearest_name(dir: &Path, name: &str, folder: bool) -> Option<String> {
    let key = |s: &str| -> String {
        s.chars()
            .flat_map(char::to_lowercase)
            .map(|c| if c == '-' || c == ' ' { '_' } else { c })
            .collect()
    };
    let wanted = key(name);
    let most = name.chars().count() / 3;
    std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .filter(|e| e.path().is_dir() == folder)
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n != name)
        .map(|n| (strsim::osa_distance(&wanted, &key(&n)), n))
        .filter(|(d, _)| *d <= most)
        .min()
        .map(|(_, n)| n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniff_knows_the_signatures() {
        let png = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a, 0, 0];
        assert_eq!(sniff(&png), Sniffed::Image(ImageFormat::Png));
        assert_eq!(
            sniff(&[0x76, 0x2f, 0x31, 0x01, 2, 0]),
            Sniffed::Image(ImageFormat::OpenExr)
        );
        assert_eq!(
            sniff(&[0xff, 0xd8, 0xff, 0xe0]),
            Sniffed::Image(ImageFormat::Jpeg)
        );
        for hdr in [&b"#?RADIANCE\n"[..], b"#?RGBE\n"] {
            assert_eq!(sniff(hdr), Sniffed::Image(ImageFormat::RadianceHdr));
        }
        assert_eq!(sniff(b""), Sniffed::Empty);
        assert_eq!(sniff(b"P6\n2 2\n"), Sniffed::Unknown);
        assert_eq!(sniff(&png[..4]), Sniffed::Unknown, "a truncated signature");
    }

    #[test]
    fn not_found_hint_finds_the_near_miss() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("models")).unwrap();
        for f in ["models/stanford-bunny.obj", "models/teapot.obj"] {
            std::fs::write(d.join(f), "").unwrap();
        }
        let hint = |p: &str| not_found_hint(&d.join(p));
        let bunny = " (did you mean `stanford-bunny.obj`?)";
        assert_eq!(hint("models/stanford_bunny.obj"), bunny);
        assert_eq!(hint("models/Stanford Bunny.OBJ"), bunny);
        assert_eq!(hint("models/stanfrod-bunny.obj"), bunny);
        assert_eq!(hint("models/teapots.obj"), " (did you mean `teapot.obj`?)");
        assert_eq!(hint("models/dragon.obj"), "");
        assert_eq!(hint("model"), "", "a folder is no near miss of a file");
        assert_eq!(hint("models"), ": it is a folder");
        let missing = d.join("model");
        assert_eq!(
            hint("model/x.obj"),
            format!(
                ": the folder {} does not exist (did you mean `models`?)",
                missing.display()
            )
        );
    }
}
