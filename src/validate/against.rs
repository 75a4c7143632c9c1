//! `rendeq validate SCENE --against mitsuba`: a second renderer as a check.
//! The scene is exported ([`crate::export::mitsuba`]), rendered K times by
//! Mitsuba 3 with K seeds at the same spp and resolution (through its
//! Python API, run by the Python that has the `mitsuba` package, with the
//! export's Phong plugin registered when it has one), and the rendeq render is
//! compared with the mean of the K runs, whose noise is their spread, by
//! `rendeq diff --reference-runs`'s statistics ([`super::image_diff::diff`]).
//! Its verdict becomes rows beside the estimator rows.
//!
//! The Python interpreter is `python3`, or `RENDEQ_PYTHON`. Mitsuba's
//! `llvm_ad_rgb` variant is used where it runs, else `scalar_rgb` (the LLVM
//! variant aborts with some system LLVM libraries: the first run tells).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

use super::ALPHA;
use super::check::Check;
use super::image_diff::{DiffOptions, DiffReport, Side, diff};
use crate::film::Film;

/// Settings of the Mitsuba runs.
#[derive(Debug, Clone)]
pub struct AgainstOptions {
    /// Independent Mitsuba renders (>= 2).
    pub runs: usize,
    pub spp: u32,
    pub width: u32,
    pub height: u32,
    /// Mixed into the Mitsuba seeds (run k has seed + 1 + k).
    pub seed: u64,
    /// Block side of the z-tests.
    pub block: u32,
}

/// The Python interpreter that runs Mitsuba: `RENDEQ_PYTHON`, else `python3`.
pub fn python() -> String {
    std::env::var("RENDEQ_PYTHON")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "python3".into())
}

const INSTALL: &str = "install Mitsuba 3 with `pip install mitsuba` (in a virtual environment: `python3 -m venv venv && venv/bin/pip install mitsuba`, then run with RENDEQ_PYTHON=venv/bin/python), or set RENDEQ_PYTHON to a Python that has it";

/// The variants of the importable `mitsuba` package, or an error saying how to install it.
pub(crate) fn mitsuba_variants(python: &str) -> Result<Vec<String>> {
    let out = Command::new(python)
        .args(["-c", "import mitsuba as mi; print(' '.join(mi.variants()))"])
        .output();
    let why = match out {
        Err(e) => format!("cannot run `{python}`: {e}"),
        Ok(o) if !o.status.success() => {
            let err = String::from_utf8_lossy(&o.stderr);
            let last = err
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            format!("`{python} -c \"import mitsuba\"` failed: {}", last.trim())
        }
        Ok(o) => {
            return Ok(String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .map(String::from)
                .collect());
        }
    };
    bail!("--against mitsuba needs the mitsuba Python package: {why}; {INSTALL}")
}

/// A Mitsuba XML scene rendered through Mitsuba's Python API: the user's
/// own with its `<default>`s and rendeq's `-D` overrides, or rendeq's
/// export with its `$width` and `$height`; spp and seed given to
/// `mi.render`, the film checked to be the size rendeq renders, and the
/// export's plugins (`rendeq_phong`) registered first when it has them.
const MITSUBA_XML: &str = r#"
import runpy
import sys
import mitsuba as mi
variant, xml, out, spp, seed, width, height, plugins = sys.argv[1:9]
mi.set_variant(variant)
if plugins:
    runpy.run_path(plugins)
# optimize=False: Mitsuba's merging of shapes that share a BSDF fails on
# a mesh with normals beside one without (3.9.1), and changes no pixel
scene = mi.load_file(xml, optimize=False, **dict(a.split("=", 1) for a in sys.argv[9:]))
size = tuple(scene.sensors()[0].film().size())
if size != (int(width), int(height)):
    sys.exit(f"its film is {size[0]}x{size[1]}, rendeq renders {width}x{height}")
# no <integrator>: Mitsuba's command line uses its path tracer, as rendeq's import
integrator = scene.integrator() or mi.load_dict({"type": "path"})
img = mi.render(scene, integrator=integrator, spp=int(spp), seed=int(seed))
mi.Bitmap(img).write(out)
"#;

fn render_once(
    p: &Prepared,
    variant: &str,
    out: &Path,
    o: &AgainstOptions,
    seed: u64,
) -> Result<()> {
    let (python, xml) = (&p.python, &p.xml);
    let (w, h) = (o.width.to_string(), o.height.to_string());
    let defines: Vec<String> = match &p.defines {
        // the user's XML: rendered as it is
        Some(defines) => defines.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        // rendeq's export, at the size rendeq renders
        None => vec![format!("width={w}"), format!("height={h}")],
    };
    let plugins = p.plugins.as_ref().map(|f| f.display().to_string());
    let res = Command::new(python)
        .args(["-c", MITSUBA_XML, variant])
        .arg(xml)
        .arg(out)
        .args([o.spp.to_string(), seed.to_string(), w, h])
        .arg(plugins.unwrap_or_default())
        .args(defines)
        .output()
        .with_context(|| format!("running `{python}` for Mitsuba"))?;
    if !res.status.success() || !out.is_file() {
        let err = String::from_utf8_lossy(&res.stderr);
        let tail: Vec<&str> = err.lines().rev().take(3).collect();
        bail!(
            "Mitsuba ({variant}) failed on {}: {}",
            xml.display(),
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        );
    }
    Ok(())
}

/// Mitsuba found and the scene exported, before anything renders: a missing
/// package or a scene Mitsuba cannot render is an error at once, not after
/// rendeq's renders.
pub struct Prepared {
    python: String,
    /// Variants to try, best first.
    variants: Vec<&'static str>,
    xml: PathBuf,
    /// `Some` (the `-D` overrides) when `xml` is the user's own Mitsuba
    /// scene, `None` when it is rendeq's export.
    defines: Option<Vec<(String, String)>>,
    /// The export's `NAME_plugins.py`, when it uses rendeq's plugin.
    plugins: Option<PathBuf>,
    dir: PathBuf,
    /// The temporary directory of the runs when no `keep` directory is given.
    _tmp: Option<tempfile::TempDir>,
}

/// Finds Mitsuba ([`python`], `mitsuba_variants`) and exports `scene_path`
/// into `keep` (or a temporary directory), where the runs will go.
pub fn prepare(
    scene_path: &Path,
    defines: &[(String, String)],
    keep: Option<&Path>,
) -> Result<Prepared> {
    let python = python();
    let found = mitsuba_variants(&python)?;
    let variants: Vec<&'static str> = ["llvm_ad_rgb", "scalar_rgb"]
        .into_iter()
        .filter(|v| found.iter().any(|x| x == v))
        .collect();
    if variants.is_empty() {
        bail!(
            "Mitsuba has neither llvm_ad_rgb nor scalar_rgb (variants: {})",
            found.join(" ")
        );
    }
    let (tmp, dir) = match keep {
        Some(d) => (None, d.to_path_buf()),
        None => {
            let t = tempfile::tempdir()?;
            let d = t.path().to_path_buf();
            (Some(t), d)
        }
    };
    let (xml, defines, plugins) = if crate::scene::is_mitsuba_xml(scene_path) {
        (scene_path.to_path_buf(), Some(defines.to_vec()), None)
    } else {
        let xml = dir.join("scene.xml");
        let plugins = crate::export::mitsuba::write(scene_path, &xml).with_context(|| {
            format!(
                "--against mitsuba: exporting {} for Mitsuba",
                scene_path.display()
            )
        })?;
        (xml, None, plugins)
    };
    Ok(Prepared {
        python,
        variants,
        xml,
        defines,
        plugins,
        dir,
        _tmp: tmp,
    })
}

/// The K Mitsuba renders `mitsuba0.exr`, ... beside the exported scene, and
/// the variant that made them.
pub(crate) fn render_mitsuba(p: &Prepared, o: &AgainstOptions) -> Result<(Vec<PathBuf>, String)> {
    if o.runs < 2 {
        bail!("--runs must be >= 2 (the spread of the runs is their noise)");
    }
    let mut candidates = p.variants.clone();
    let mut paths = Vec::new();
    for k in 0..o.runs {
        let out = p.dir.join(format!("mitsuba{k}.exr"));
        let seed = o.seed.wrapping_add(1 + k as u64);
        loop {
            match render_once(p, candidates[0], &out, o, seed) {
                Ok(()) => break,
                // the LLVM variant aborts on some machines' libLLVM: fall back once
                Err(e) if k == 0 && candidates.len() > 1 => {
                    eprintln!("validate: {e:#}; trying {}", candidates[1]);
                    candidates.remove(0);
                }
                Err(e) => return Err(e),
            }
        }
        paths.push(out);
    }
    Ok((paths, candidates[0].to_string()))
}

/// Per-channel means of the two sides over the pixels finite in both.
fn channel_means(a: &Side, b: &Side) -> ([f64; 3], [f64; 3]) {
    let (mut sa, mut sb, mut n) = ([0.0; 3], [0.0; 3], 0usize);
    for (p, q) in a.rgb.iter().zip(&b.rgb) {
        if p.iter().chain(q).all(|x| x.is_finite()) {
            for c in 0..3 {
                sa[c] += p[c] as f64;
                sb[c] += q[c] as f64;
            }
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    (sa.map(|x| x / n), sb.map(|x| x / n))
}

/// The verdict of `diff --reference-runs` (rendeq's render `image` against
/// the Mitsuba runs `reference`) as rows: the image mean, the blocks and the
/// non-finite pixels. They carry `diff`'s own verdict at its family-wise
/// alpha (half to the blocks, half to the mean), apart from the estimator rows.
pub fn rows(
    report: &DiffReport,
    image: &Side,
    reference: &Side,
    variant: &str,
    runs: usize,
) -> Vec<Check> {
    let from = format!("Mitsuba 3 {variant}: mean of {runs} runs, their spread as noise");
    let name = format!("{} vs Mitsuba 3 ({runs} runs)", image.label);
    let ch = ["R", "G", "B"];
    let mut out = Vec::new();
    if let (Some(z), Some(t)) = (report.image_z, report.image_z_threshold) {
        let c = (0..3)
            .max_by(|&a, &b| (z[a].abs() / t[a]).total_cmp(&(z[b].abs() / t[b])))
            .unwrap_or(0);
        let (ma, mb) = channel_means(image, reference);
        let mut row = Check::z(
            "peer",
            format!("{name}: image mean"),
            from.clone(),
            mb[c],
            ma[c],
            ((ma[c] - mb[c]) / z[c]).abs(),
            z[c],
            3,
            format!(
                "worst channel {} (z R {:+.2} G {:+.2} B {:+.2})",
                ch[c], z[0], z[1], z[2]
            ),
        );
        row.threshold = t[c];
        row.pass = z.iter().zip(&t).all(|(z, t)| z.abs() <= *t);
        out.push(row);
    }
    if let (Some(b), Some(stats)) = (report.worst_block, &report.block_stats) {
        let i = stats.block_of(b.x, b.y);
        let mut row = Check::z(
            "peer",
            format!("{name}: {}x{} blocks", report.block, report.block),
            from.clone(),
            0.0,
            stats.diff[i][b.channel],
            stats.var[i][b.channel].max(0.0).sqrt(),
            b.z,
            3 * report.blocks,
            format!(
                "{} blocks tested, {} beyond their thresholds; worst: block at pixel ({}, {}), channel {} (measured is the block's mean difference)",
                report.blocks, report.blocks_over, b.x, b.y, ch[b.channel]
            ),
        );
        row.threshold = b.threshold;
        row.pass = report.blocks_over == 0;
        out.push(row);
    }
    let nonfinite = report.image_nonfinite.count + report.reference_nonfinite.count;
    let mut row = Check::exact(
        "peer",
        format!("{name}: non-finite pixels"),
        "none",
        0.0,
        nonfinite as f64,
        format!(
            "rendeq {}, Mitsuba {}",
            report.image_nonfinite.count, report.reference_nonfinite.count
        ),
    );
    row.pass = nonfinite == 0;
    out.push(row);
    out
}

/// Renders the prepared scene with Mitsuba and compares `film` (rendeq's
/// render of the same scene, spp and resolution) with the runs: the rows.
pub fn against_mitsuba(
    p: &Prepared,
    film: &Film,
    label: &str,
    o: &AgainstOptions,
) -> Result<Vec<Check>> {
    let (paths, variant) = render_mitsuba(p, o)?;
    let reference = Side::from_runs(&paths)?;
    let image = Side::from_film(film, label);
    let opts = DiffOptions {
        block: o.block,
        alpha: ALPHA,
        exposure: 0.0,
    };
    let report = diff(&image, &reference, &opts)?;
    Ok(rows(&report, &image, &reference, &variant, o.runs))
}
