//! The render state file: a film's exact sums, with what the render that made
//! them was (the scene's files, the settings, the sample ranges), so that
//! ranges of one render rendered apart can be merged and an interrupted render
//! resumed, both to the same bits as one uninterrupted render.
//!
//! The format (little-endian, versioned, CRC-32 at the end) is documented in
//! [the render state page](../docs/guide/render-state.md#the-file-format);
//! keep the two in step, and bump `FORMAT_VERSION` on any change.

use std::fmt;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail, ensure};

use crate::film::{
    Accumulator, LayerReplicates, LayerSums, PixelReplicates, PixelSums, ReplicateSums,
};
use crate::filter::Filter;
use crate::image_io::{Sniffed, sniff_file, write_atomically};
use crate::provenance::Provenance;
use crate::repro_sum::{BINS, FixedSum3, MAX_TERMS, ReproMoments3, ReproSum3};
use crate::sampler::{REPLICATES, SampleRange, SamplerKind};
use crate::settings::{IntegratorKind, RenderSettings, Strategy};

/// The version this build writes and reads. Version 2 added the filter;
/// version 1 files, which predate filters, read as the box. Version 3 added
/// the settings flags, version 4 the replicate sums of the Sobol sampler
/// (whose earlier states, without replicates, are refused). Version 5 keeps
/// the AOVs in fixed point and, with replicates, no sum beside theirs;
/// earlier states convert on reading.
pub(crate) const FORMAT_VERSION: u32 = 5;
const MAGIC: &[u8; 8] = b"RDQSTATE";
/// Bytes of one serialized [`ReproSum3`].
const SUM_BYTES: usize = 4 * 3 + 4 + 8 * 3 * BINS;
/// Bytes of one serialized [`FixedSum3`].
const FIXED_BYTES: usize = 8 * 3 + 4;

/// What must be equal for two parts to be one render: the scene (by the hash
/// of its files), every setting that changes a sample, and the film's size.
///
/// `settings.spp` is no part of it (the parts of one render hold other
/// sample ranges) and is not stored: a state read from a file or merged
/// has there the samples per pixel its ranges ask for.
#[derive(Debug, Clone)]
pub struct RenderIdentity {
    /// FNV-1a 64 of the scene file and every file it loads
    /// ([`crate::provenance::scene_hash`]).
    pub(crate) scene_hash: u64,
    /// The build and the scene's files ([`Provenance::of_scene`]), carried
    /// into the EXR header; not compared (the hash is), and empty for a
    /// version-1 state.
    pub origin: Provenance,
    /// The integrator too: the tuned and the textbook path tracer have the
    /// same expectation but other samples, so parts of the two do not merge.
    pub settings: RenderSettings,
    pub width: u32,
    pub height: u32,
}

impl RenderIdentity {
    /// The identity of rendering `scene` (after CLI overrides).
    pub fn of(scene: &crate::scene::Scene) -> Result<Self> {
        let (origin, scene_hash) = Provenance::of_scene(scene)?;
        Ok(Self {
            scene_hash,
            origin,
            settings: scene.render,
            width: scene.camera.width,
            height: scene.camera.height,
        })
    }

    /// The header of an image of `ranges` of this render: the origin, the
    /// settings, the samples and this process's command line.
    pub fn provenance(&self, ranges: &[SampleRange]) -> Provenance {
        self.origin
            .clone()
            .with_render(&self.settings, (self.width, self.height), ranges)
            .with_command()
    }

    /// What differs between two identities, as "field a vs b" phrases.
    pub fn differences(&self, other: &Self) -> Vec<String> {
        let mut d = Vec::new();
        let mut field = |name: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{name} {a} vs {b}"));
            }
        };
        // destructured, so that a new setting cannot be left out here
        let RenderSettings {
            spp: _,
            max_depth,
            rr_depth,
            seed,
            sampler,
            filter,
            sample_border,
            hide_emitters,
            strategy,
            integrator,
            layers,
        } = self.settings;
        let o = &other.settings;
        field(
            "scene (hash of the scene file and the files it loads)",
            format!("{:016x}", self.scene_hash),
            format!("{:016x}", other.scene_hash),
        );
        field("seed", seed.to_string(), o.seed.to_string());
        field(
            "sampler",
            format!("{sampler:?}"),
            format!("{:?}", o.sampler),
        );
        field(
            "strategy",
            format!("{strategy:?}"),
            format!("{:?}", o.strategy),
        );
        field(
            "integrator",
            format!("{integrator:?}"),
            format!("{:?}", o.integrator),
        );
        field("filter", filter.describe(), o.filter.describe());
        field(
            "sample_border",
            sample_border.to_string(),
            o.sample_border.to_string(),
        );
        field(
            "hide_emitters",
            hide_emitters.to_string(),
            o.hide_emitters.to_string(),
        );
        field("max_depth", max_depth.to_string(), o.max_depth.to_string());
        field("rr_depth", rr_depth.to_string(), o.rr_depth.to_string());
        field(
            "resolution",
            format!("{}x{}", self.width, self.height),
            format!("{}x{}", other.width, other.height),
        );
        field(
            "layers",
            if layers { "on" } else { "off" }.into(),
            if o.layers { "on" } else { "off" }.into(),
        );
        d
    }
}

/// A film of `ranges` of the render `identity` as rendeq's EXR: every
/// channel of [`crate::film::film_channels`], and the provenance in its
/// header (written whole or not at all).
pub fn write_render_exr(
    path: &Path,
    film: &crate::film::Film,
    identity: &RenderIdentity,
    ranges: &[SampleRange],
) -> Result<()> {
    crate::image_io::write_exr(
        path,
        film.width,
        film.height,
        crate::film::film_channels(film, identity.settings.layers),
        &identity.provenance(ranges).entries,
    )
}

/// A render's exact sums and what they are the sums of.
#[derive(Debug, Clone)]
pub struct RenderState {
    pub identity: RenderIdentity,
    /// The sample ranges this state was asked to hold, sorted and disjoint:
    /// one for a render, several for a merge of parts with gaps between.
    pub ranges: Vec<SampleRange>,
    pub film: Accumulator,
}

impl RenderState {
    /// Samples per pixel the ranges ask for.
    pub fn requested(&self) -> u64 {
        self.ranges.iter().map(|r| r.len() as u64).sum()
    }

    /// Whether every pixel holds every requested sample.
    pub fn is_complete(&self) -> bool {
        let (lo, _) = self.film.sample_range();
        lo as u64 == self.requested()
    }

    /// Writes the state to `path`, whole or not at all (temporary file,
    /// flushed to disk, renamed over `path`).
    pub fn write(&self, path: &Path) -> Result<()> {
        write_state(path, &self.identity, &self.ranges, &self.film)
    }

    pub fn read(path: &Path) -> Result<Self> {
        Self::read_unnamed(path).map_err(|e| anyhow!("render state {}: {e:#}", path.display()))
    }

    fn read_unnamed(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).context("cannot open it")?;
        let len = file.metadata().context("cannot read its size")?.len();
        let mut r = Checksummed::new(BufReader::with_capacity(1 << 20, file));
        let mut magic = [0u8; 8];
        if r.read_exact(&mut magic).is_err() || &magic != MAGIC {
            bail!("not a rendeq render state file{}", what_it_is(path));
        }
        let version = r.u32()?;
        ensure!(
            (1..=FORMAT_VERSION).contains(&version),
            "format version {version}, but this rendeq reads versions 1 to {FORMAT_VERSION}"
        );
        let scene_hash = r.u64()?;
        let seed = r.u64()?;
        let mut codes = [0u8; 4];
        r.read_exact(&mut codes)?;
        let (filter_code, filter_parameter) = if version >= 2 {
            (r.u32()?, f32::from_bits(r.u32()?))
        } else {
            (0, 0.0)
        };
        // version 3: bit 0 hide_emitters, bit 1 no sample_border; the
        // other bits must be clear
        let flags = if version >= 3 { r.u32()? } else { 0 };
        ensure!(
            flags & !3 == 0,
            "unknown settings flags {flags:#x} (this rendeq knows bits 0, hide_emitters, and 1, no sample_border)"
        );
        let hide_emitters = flags & 1 == 1;
        let sample_border = flags & 2 == 0;
        let origin_len = if version >= 2 { r.u32()? } else { 0 };
        ensure!(
            (origin_len as u64) < len,
            "truncated or corrupt: its provenance announces {origin_len} bytes, the file has {len}"
        );
        let mut origin = vec![0u8; origin_len as usize];
        r.read_exact(&mut origin)?;
        let max_depth = r.u32()? as i32;
        let rr_depth = r.u32()?;
        let width = r.u32()?;
        let height = r.u32()?;
        let truncated = r.u64()?;
        let nonfinite = r.u64()?;
        let range_count = r.u32()?;
        let filter_bytes = match version {
            1 => 0,
            2 => 8 + 4 + origin_len as u64,
            _ => 8 + 4 + 4 + origin_len as u64,
        };
        let header = 8 + 4 + 8 + 8 + 4 + filter_bytes + 4 * 4 + 8 + 8 + 4 + 8 * range_count as u64;
        let layers = codes[2] == 1;
        let sampler =
            sampler_from(codes[0]).ok_or_else(|| anyhow!("unknown sampler code {}", codes[0]))?;
        let replicated = sampler.has_replicates();
        ensure!(
            !replicated || version >= 4,
            "a Sobol render of format version {version}, which drew one point set per pixel \
             without replicates; this rendeq's Sobol sampler draws other samples, so render it again"
        );
        // since version 5 the AOVs are fixed point, and a replicated film
        // stores no beauty or layer sum beside its replicates'
        let fixed_aovs = version >= 5;
        let totals = !replicated || !fixed_aovs;
        let moments = if layers { 4 } else { 1 };
        let sums = moments * (1 + totals as usize)
            + if fixed_aovs { 0 } else { 2 }
            + if replicated { REPLICATES * moments } else { 0 };
        let record = 4
            + SUM_BYTES as u64 * sums as u64
            + if fixed_aovs {
                2 * FIXED_BYTES as u64
            } else {
                0
            }
            + if replicated { 4 * REPLICATES as u64 } else { 0 };
        let expected = header + width as u64 * height as u64 * record + 4;
        ensure!(
            len == expected,
            "truncated or corrupt: it has {len} bytes, its header announces {expected} \
             ({width}x{height} pixels, {range_count} range(s){})",
            if layers { ", with layers" } else { "" }
        );
        let mut ranges = Vec::with_capacity(range_count as usize);
        for _ in 0..range_count {
            let (start, end) = (r.u32()?, r.u32()?);
            ranges.push((start, end));
        }
        let n_pixels = width as usize * height as usize;
        let mut pixels = Vec::with_capacity(n_pixels);
        let mut layer_sums = layers.then(|| Vec::with_capacity(n_pixels));
        let mut replicate_sums = replicated.then(|| Vec::with_capacity(n_pixels));
        let mut layer_replicate_sums = (replicated && layers).then(|| Vec::with_capacity(n_pixels));
        let bad_sum: std::cell::RefCell<Option<String>> = Default::default();
        let note = |e: String| {
            bad_sum.borrow_mut().get_or_insert(e);
        };
        let sum = |r: &mut Checksummed<_>| -> Result<ReproSum3> {
            let (top, special, bins) = read_sum(r)?;
            Ok(
                ReproSum3::from_parts(top, special, bins).unwrap_or_else(|e| {
                    note(e);
                    ReproSum3::default()
                }),
            )
        };
        let aov = |r: &mut Checksummed<_>| -> Result<FixedSum3> {
            if !fixed_aovs {
                return Ok(FixedSum3::from_sum(&sum(r)?));
            }
            let units = [r.u64()? as i64, r.u64()? as i64, r.u64()? as i64];
            let flags = r.u32()?;
            if flags > 1 {
                note(format!("unknown fixed-point sum flags {flags:#x}"));
            }
            Ok(
                FixedSum3::from_parts(units, flags == 1).unwrap_or_else(|e| {
                    note(e);
                    FixedSum3::default()
                }),
            )
        };
        // a version-4 replicated film's totals equal its replicates' merged
        // (the sums are exact), so they are read and dropped
        let moments = |r: &mut Checksummed<_>| -> Result<ReproMoments3> {
            let total = if totals {
                sum(r)?
            } else {
                ReproSum3::default()
            };
            Ok(ReproMoments3 {
                sum: if replicated {
                    ReproSum3::default()
                } else {
                    total
                },
                squares: sum(r)?,
            })
        };
        for _ in 0..n_pixels {
            let n = r.u32()?;
            let beauty = moments(&mut r)?;
            let (albedo, normal) = (aov(&mut r)?, aov(&mut r)?);
            pixels.push(PixelSums {
                n,
                beauty,
                albedo,
                normal,
            });
            if let Some(l) = &mut layer_sums {
                let mut m = || moments(&mut r);
                l.push(LayerSums {
                    emitted: m()?,
                    direct: m()?,
                    indirect: m()?,
                });
            }
            if let Some(reps) = &mut replicate_sums {
                let mut counts = [0u32; REPLICATES];
                for c in &mut counts {
                    *c = r.u32()?;
                }
                let mut beauty = ReplicateSums::default();
                for b in &mut beauty {
                    *b = sum(&mut r)?;
                }
                reps.push(PixelReplicates { n: counts, beauty });
            }
            if let Some(l) = &mut layer_replicate_sums {
                let mut lr = LayerReplicates::default();
                for part in [&mut lr.emitted, &mut lr.direct, &mut lr.indirect] {
                    for b in part {
                        *b = sum(&mut r)?;
                    }
                }
                l.push(lr);
            }
        }
        let crc = r.crc.clone().finalize();
        let mut stored = [0u8; 4];
        r.inner.read_exact(&mut stored)?;
        ensure!(
            u32::from_le_bytes(stored) == crc,
            "corrupt: its CRC-32 does not match its contents"
        );
        // the checksum holds: what is still wrong was written so
        if let Some(e) = bad_sum.into_inner() {
            bail!("invalid contents: {e}");
        }
        let strategy =
            strategy_from(codes[1]).ok_or_else(|| anyhow!("unknown strategy code {}", codes[1]))?;
        ensure!(codes[2] <= 1, "invalid layers flag {}", codes[2]);
        let integrator = integrator_from(codes[3])
            .ok_or_else(|| anyhow!("unknown integrator code {}", codes[3]))?;
        let filter = filter_from(filter_code, filter_parameter).ok_or_else(|| {
            anyhow!("unknown filter code {filter_code} or invalid parameter {filter_parameter}")
        })?;
        let origin = std::str::from_utf8(&origin)
            .ok()
            .and_then(Provenance::from_lines)
            .ok_or_else(|| anyhow!("invalid provenance lines"))?;
        let ranges = ranges
            .into_iter()
            .map(|(s, e)| SampleRange::new(s, e).map_err(|e| anyhow!("invalid range: {e}")))
            .collect::<Result<Vec<_>>>()?;
        ensure!(
            ranges.windows(2).all(|w| w[0].end <= w[1].start),
            "its ranges are not sorted and disjoint"
        );
        let requested: u64 = ranges.iter().map(|r| r.len() as u64).sum();
        if let Some((i, p)) = pixels
            .iter()
            .enumerate()
            .find(|(_, p)| p.n as u64 > requested)
        {
            bail!(
                "pixel ({}, {}) holds {} samples, more than its ranges' {requested}",
                i % width as usize,
                i / width as usize,
                p.n
            );
        }
        if let Some((i, _)) = replicate_sums
            .iter()
            .flatten()
            .enumerate()
            .find(|(i, reps)| reps.n.iter().map(|&k| k as u64).sum::<u64>() != pixels[*i].n as u64)
        {
            bail!(
                "pixel ({}, {}): its replicates hold other than its {} samples",
                i % width as usize,
                i / width as usize,
                pixels[i].n
            );
        }
        Ok(Self {
            identity: RenderIdentity {
                scene_hash,
                origin,
                settings: RenderSettings {
                    spp: requested.min(u32::MAX as u64) as u32,
                    max_depth,
                    rr_depth,
                    seed,
                    sampler,
                    filter,
                    sample_border,
                    hide_emitters,
                    strategy,
                    integrator,
                    layers,
                },
                width,
                height,
            },
            ranges,
            film: Accumulator {
                width,
                height,
                pixels,
                layers: layer_sums,
                replicates: replicate_sums,
                layer_replicates: layer_replicate_sums,
                truncated,
                nonfinite,
            },
        })
    }
}

/// Why a file is not a render state, for "not a rendeq render state
/// file": what it is when its first bytes say so (an EXR or PNG given in
/// place of the state is the likely mistake), else what a state starts with.
fn what_it_is(path: &Path) -> String {
    let magic = String::from_utf8_lossy(MAGIC);
    match sniff_file(path) {
        Ok(Sniffed::Image(f)) => format!(
            ": it is {} (render states are the files `rendeq render --samples` and `--checkpoint` write)",
            f.an_image()
        ),
        Ok(Sniffed::Empty) => ": it is an empty file".into(),
        _ => format!(" (it does not start with {magic})"),
    }
}

/// Writes a state from its parts (a checkpoint does not copy the film).
pub fn write_state(
    path: &Path,
    identity: &RenderIdentity,
    ranges: &[SampleRange],
    film: &Accumulator,
) -> Result<()> {
    write_atomically(path, |tmp| {
        let file = std::fs::File::create(tmp)?;
        let mut w = Checksummed::new(BufWriter::with_capacity(1 << 20, file));
        encode(&mut w, identity, ranges, film)?;
        let crc = w.crc.clone().finalize();
        let mut inner = w.inner;
        inner.write_all(&crc.to_le_bytes())?;
        let file = inner.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(())
    })
    .with_context(|| format!("writing render state {}", path.display()))
}

fn encode(
    w: &mut impl Write,
    id: &RenderIdentity,
    ranges: &[SampleRange],
    film: &Accumulator,
) -> std::io::Result<()> {
    let s = &id.settings;
    w.write_all(MAGIC)?;
    w.write_all(&FORMAT_VERSION.to_le_bytes())?;
    w.write_all(&id.scene_hash.to_le_bytes())?;
    w.write_all(&s.seed.to_le_bytes())?;
    w.write_all(&[
        sampler_code(s.sampler),
        strategy_code(s.strategy),
        s.layers as u8,
        integrator_code(s.integrator),
    ])?;
    let (filter_code, filter_parameter) = filter_code(s.filter);
    w.write_all(&filter_code.to_le_bytes())?;
    w.write_all(&filter_parameter.to_bits().to_le_bytes())?;
    let flags = s.hide_emitters as u32 | (!s.sample_border as u32) << 1;
    w.write_all(&flags.to_le_bytes())?;
    let origin = id.origin.to_lines();
    w.write_all(&(origin.len() as u32).to_le_bytes())?;
    w.write_all(origin.as_bytes())?;
    w.write_all(&s.max_depth.to_le_bytes())?;
    w.write_all(&s.rr_depth.to_le_bytes())?;
    w.write_all(&id.width.to_le_bytes())?;
    w.write_all(&id.height.to_le_bytes())?;
    w.write_all(&film.truncated.to_le_bytes())?;
    w.write_all(&film.nonfinite.to_le_bytes())?;
    w.write_all(&(ranges.len() as u32).to_le_bytes())?;
    for r in ranges {
        w.write_all(&r.start.to_le_bytes())?;
        w.write_all(&r.end.to_le_bytes())?;
    }
    // with replicates the totals are theirs, and the moments' sums empty
    let totals = film.replicates.is_none();
    let write_moments = |w: &mut dyn Write, m: &ReproMoments3| -> std::io::Result<()> {
        if totals {
            write_sum(w, &m.sum)?;
        }
        write_sum(w, &m.squares)
    };
    for (i, p) in film.pixels.iter().enumerate() {
        w.write_all(&p.n.to_le_bytes())?;
        write_moments(w, &p.beauty)?;
        for aov in [&p.albedo, &p.normal] {
            let (units, out_of_range) = aov.to_parts();
            for u in units {
                w.write_all(&u.to_le_bytes())?;
            }
            w.write_all(&(out_of_range as u32).to_le_bytes())?;
        }
        if let Some(layers) = &film.layers {
            let l = &layers[i];
            for m in [&l.emitted, &l.direct, &l.indirect] {
                write_moments(w, m)?;
            }
        }
        if let Some(reps) = &film.replicates {
            for n in reps[i].n {
                w.write_all(&n.to_le_bytes())?;
            }
            for sum in &reps[i].beauty {
                write_sum(w, sum)?;
            }
        }
        if let Some(l) = &film.layer_replicates {
            let l = &l[i];
            for sum in l.emitted.iter().chain(&l.direct).chain(&l.indirect) {
                write_sum(w, sum)?;
            }
        }
    }
    Ok(())
}

fn write_sum(w: &mut (impl Write + ?Sized), s: &ReproSum3) -> std::io::Result<()> {
    let (top, special, bins) = s.to_parts();
    for t in top {
        w.write_all(&t.to_le_bytes())?;
    }
    w.write_all(&[special[0], special[1], special[2], 0])?;
    for b in bins.iter().flatten() {
        w.write_all(&b.to_le_bytes())?;
    }
    Ok(())
}

type SumParts = ([i32; 3], [u8; 3], [[i64; BINS]; 3]);

fn read_sum(r: &mut impl Read) -> Result<SumParts> {
    let mut buf = [0u8; SUM_BYTES];
    r.read_exact(&mut buf)?;
    let word = |i: usize| i64::from_le_bytes(buf[16 + 8 * i..24 + 8 * i].try_into().unwrap());
    let top =
        std::array::from_fn(|c| i32::from_le_bytes(buf[4 * c..4 * c + 4].try_into().unwrap()));
    let special = [buf[12], buf[13], buf[14]];
    let bins = std::array::from_fn(|c| std::array::from_fn(|b| word(c * BINS + b)));
    Ok((top, special, bins))
}

/// The filter's code and its one parameter (0 for the box).
fn filter_code(f: Filter) -> (u32, f32) {
    match f {
        Filter::Box => (0, 0.0),
        Filter::Tent { radius } => (1, radius),
        Filter::Gaussian { stddev } => (2, stddev),
    }
}

fn filter_from(code: u32, parameter: f32) -> Option<Filter> {
    let valid = parameter.is_finite() && parameter > 0.0;
    match code {
        0 => Some(Filter::Box),
        1 if valid => Some(Filter::Tent { radius: parameter }),
        2 if valid => Some(Filter::Gaussian { stddev: parameter }),
        _ => None,
    }
}

fn sampler_code(s: SamplerKind) -> u8 {
    match s {
        SamplerKind::Independent => 0,
        SamplerKind::Sobol => 1,
    }
}

fn sampler_from(c: u8) -> Option<SamplerKind> {
    [SamplerKind::Independent, SamplerKind::Sobol]
        .into_iter()
        .find(|s| sampler_code(*s) == c)
}

fn strategy_code(s: Strategy) -> u8 {
    match s {
        Strategy::Mis => 0,
        Strategy::Nee => 1,
        Strategy::Bsdf => 2,
    }
}

fn integrator_code(i: IntegratorKind) -> u8 {
    match i {
        IntegratorKind::Path => 0,
        IntegratorKind::Simple => 1,
    }
}

fn integrator_from(c: u8) -> Option<IntegratorKind> {
    [IntegratorKind::Path, IntegratorKind::Simple]
        .into_iter()
        .find(|i| integrator_code(*i) == c)
}

fn strategy_from(c: u8) -> Option<Strategy> {
    [Strategy::Mis, Strategy::Nee, Strategy::Bsdf]
        .into_iter()
        .find(|s| strategy_code(*s) == c)
}

/// A reader or writer that keeps the CRC-32 of the bytes passing through.
struct Checksummed<T> {
    inner: T,
    crc: crc32fast::Hasher,
}

impl<T> Checksummed<T> {
    fn new(inner: T) -> Self {
        Self {
            inner,
            crc: crc32fast::Hasher::new(),
        }
    }
}

impl<R: Read> Checksummed<R> {
    fn u32(&mut self) -> Result<u32> {
        let mut b = [0u8; 4];
        self.read_exact(&mut b)?;
        Ok(u32::from_le_bytes(b))
    }
    fn u64(&mut self) -> Result<u64> {
        let mut b = [0u8; 8];
        self.read_exact(&mut b)?;
        Ok(u64::from_le_bytes(b))
    }
}

impl<R: Read> Read for Checksummed<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.crc.update(&buf[..n]);
        Ok(n)
    }
}

impl<W: Write> Write for Checksummed<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// One state among several, with the file it came from (for messages).
pub struct Part {
    pub path: PathBuf,
    pub state: RenderState,
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())
    }
}

/// Why some parts do not make one complete render.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Problem {
    /// Parts of different renders (scene, seed, settings): never mergeable.
    Mismatch(String),
    /// Two parts hold the same samples: never mergeable.
    Overlap(String),
    /// Samples between the first and the last range that no part holds.
    Gap(String),
    /// A part that holds fewer samples than its range asks for.
    Incomplete(String),
}

impl Problem {
    /// Whether `--allow-gaps` lets a merge go on despite it.
    pub(crate) fn is_gap(&self) -> bool {
        matches!(self, Problem::Gap(_) | Problem::Incomplete(_))
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (Problem::Mismatch(s) | Problem::Overlap(s) | Problem::Gap(s) | Problem::Incomplete(s)) =
            self;
        f.write_str(s)
    }
}

/// Everything that keeps `parts` from being one complete render.
pub fn problems(parts: &[Part]) -> Vec<Problem> {
    let mut out = Vec::new();
    let Some(first) = parts.first() else {
        return out;
    };
    for p in &parts[1..] {
        let d = first.state.identity.differences(&p.state.identity);
        if !d.is_empty() {
            out.push(Problem::Mismatch(format!(
                "{first} and {p} are parts of different renders: {}",
                d.join(", ")
            )));
        }
    }
    for p in parts {
        if !p.state.is_complete() {
            let (lo, hi) = p.state.film.sample_range();
            out.push(Problem::Incomplete(format!(
                "{p} is incomplete: its pixels hold {lo} to {hi} of the {} samples of {} \
                 (finish it with `rendeq render ... --resume {p}`)",
                p.state.requested(),
                range_list(&p.state.ranges),
            )));
        }
    }
    let mut ranges: Vec<(SampleRange, &Part)> = parts
        .iter()
        .flat_map(|p| p.state.ranges.iter().map(move |r| (*r, p)))
        .collect();
    ranges.sort_by_key(|(r, _)| (r.start, r.end));
    for w in ranges.windows(2) {
        let ((a, pa), (b, pb)) = (w[0], w[1]);
        if b.start < a.end {
            out.push(Problem::Overlap(format!(
                "{pb} (samples {b}) overlaps {pa} (samples {a}): samples {} are in both",
                SampleRange {
                    start: b.start,
                    end: a.end.min(b.end)
                }
            )));
        } else if b.start > a.end {
            let gap = SampleRange {
                start: a.end,
                end: b.start,
            };
            out.push(Problem::Gap(format!(
                "samples {gap} are in no part (between {pa} and {pb}): render them with \
                 `--samples {gap}`, or merge with --allow-gaps"
            )));
        }
    }
    out
}

fn range_list(ranges: &[SampleRange]) -> String {
    let v: Vec<String> = ranges.iter().map(|r| r.to_string()).collect();
    v.join(", ")
}

/// Merges the parts of one render into one state (its sums are exact, so the
/// order of the parts does not change a bit). Mismatched settings and
/// overlapping ranges are errors; gaps and incomplete parts too, unless
/// `allow_gaps`.
pub fn merge(parts: Vec<Part>, allow_gaps: bool) -> Result<RenderState> {
    ensure!(!parts.is_empty(), "no render states to merge");
    let fatal: Vec<String> = problems(&parts)
        .into_iter()
        .filter(|p| !(allow_gaps && p.is_gap()))
        .map(|p| p.to_string())
        .collect();
    ensure!(fatal.is_empty(), "{}", fatal.join("\n"));
    let total: u64 = parts.iter().map(|p| p.state.requested()).sum();
    ensure!(
        total <= MAX_TERMS,
        "the parts hold {total} samples per pixel, more than the {MAX_TERMS} one state can hold"
    );
    let commits = distinct(
        parts
            .iter()
            .filter_map(|p| p.state.identity.origin.get("rendeq.commit")),
    );
    let mut parts = parts.into_iter();
    let mut merged = parts.next().expect("one part").state;
    if commits.contains(',') {
        // parts of one render from several builds: the header names them all
        merged.identity.origin = merged.identity.origin.with("commit", commits);
    }
    for p in parts {
        merged.film.merge(&p.state.film);
        merged.ranges.extend(p.state.ranges);
    }
    merged.ranges = coalesce(merged.ranges);
    // as a state read from a file has it
    merged.identity.settings.spp = merged.requested().min(u32::MAX as u64) as u32;
    Ok(merged)
}

/// The distinct values, in first-seen order, joined by ", ".
fn distinct<'a>(values: impl Iterator<Item = &'a str>) -> String {
    let mut seen: Vec<&str> = Vec::new();
    for v in values {
        if !seen.contains(&v) {
            seen.push(v);
        }
    }
    seen.join(", ")
}

/// Sorted disjoint ranges with touching ones joined.
fn coalesce(mut ranges: Vec<SampleRange>) -> Vec<SampleRange> {
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<SampleRange> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => out.push(r),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_ranges_coalesce() {
        let r = |s, e| SampleRange { start: s, end: e };
        assert_eq!(
            coalesce(vec![r(4, 8), r(0, 4), r(10, 12)]),
            vec![r(0, 8), r(10, 12)]
        );
    }

    #[test]
    fn codes_round_trip() {
        for s in [SamplerKind::Independent, SamplerKind::Sobol] {
            assert_eq!(sampler_from(sampler_code(s)), Some(s));
        }
        for s in [Strategy::Mis, Strategy::Nee, Strategy::Bsdf] {
            assert_eq!(strategy_from(strategy_code(s)), Some(s));
        }
        assert_eq!(sampler_from(7), None);
    }
}
