//! `rendeq validate`: the physics suite ([`rendeq::validate::run_suite`]),
//! or, given a scene, the three strategies z-tested against each other on it
//! ([`rendeq::validate::scene`]).

use std::path::PathBuf;

use anyhow::{Result, bail};

use rendeq::bundled::BundledScenes;
use rendeq::image_io::{write_exr, write_rgb8_png};
use rendeq::provenance::Provenance;
use rendeq::sampler::SampleRange;
use rendeq::validate::against;
use rendeq::validate::image_diff::block_z_map;
use rendeq::validate::scene::{SceneOptions, strategy_settings, validate_scene};
use rendeq::validate::{Level, SuiteOptions, report, run_suite};

use rendeq::settings::IntegratorKind;

use super::flags::{Json, Resolution, Threads};
use super::{CheckFailed, Inconclusive, write_json};

#[derive(clap::Args)]
#[command(mut_arg("resolution", |a| {
    a.help("SCENE only: image size as WxH (overrides [camera] resolution)")
}))]
pub struct ValidateArgs {
    #[command(flatten)]
    defines: super::flags::Defines,
    /// Validate this scene (strategy agreement) instead of running the suite.
    scene: Option<PathBuf>,
    /// The quick suite (the default): at most a minute on 2 cores.
    #[arg(long, conflicts_with = "full")]
    quick: bool,
    /// The full suite: the test suite's sample counts, at most 15 minutes on 2 cores.
    #[arg(long)]
    full: bool,
    /// Mixed into every seed, to rerun the checks on other samples.
    #[arg(long, default_value_t = 0, value_parser = super::parse_seed, allow_negative_numbers = true)]
    seed: u64,
    #[command(flatten)]
    threads: Threads,
    /// Write report.html and report.json (suite), or the z maps and report.json (scene).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    json: Json,
    /// The scenes directory the suite renders (default: the bundled scenes,
    /// built into the binary).
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// SCENE only: samples per pixel of each strategy's render.
    #[arg(long, default_value_t = 64, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    spp: u32,
    #[command(flatten)]
    resolution: Resolution,
    /// SCENE only: block side in pixels of the z-tests.
    #[arg(long, default_value_t = 16, value_parser = super::parse_count::<u32>, allow_negative_numbers = true)]
    block: u32,
    /// SCENE only: the path tracer that renders.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Path)]
    integrator: IntegratorKind,
    /// SCENE only: also render the scene with this second renderer (Mitsuba 3,
    /// through Python: `pip install mitsuba`) and compare it with rendeq's mis
    /// render as `diff --reference-runs` does.
    #[arg(long, value_enum)]
    against: Option<Peer>,
    /// With --against: independent renders of the second renderer (>= 2),
    /// whose spread is its noise.
    #[arg(long, default_value_t = 4, requires = "against")]
    runs: usize,
}

/// A second renderer for `--against`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Peer {
    Mitsuba,
}

fn progress(name: &str) {
    eprintln!("validate: {name} ...");
}

pub fn run(a: ValidateArgs) -> Result<()> {
    a.json.check()?;
    super::output::prepare_optional_dir(a.out.as_deref(), "--out")?;
    if a.against.is_some() && a.scene.is_none() {
        bail!("--against compares a scene: give SCENE (rendeq validate SCENE --against mitsuba)");
    }
    match &a.scene {
        Some(path) => run_scene(path, &a),
        None => run_suite_cmd(&a),
    }
}

fn run_suite_cmd(a: &ValidateArgs) -> Result<()> {
    // the scenes built into the binary, unless --scenes names others
    let bundled = match &a.scenes {
        Some(_) => None,
        None => Some(BundledScenes::extract()?),
    };
    let opts = SuiteOptions {
        level: if a.full { Level::Full } else { Level::Quick },
        seed: a.seed,
        threads: a.threads.threads,
        scenes: match (&a.scenes, &bundled) {
            (Some(dir), _) => dir.clone(),
            (None, b) => b.as_ref().expect("extracted").path().to_path_buf(),
        },
        progress: Some(progress),
    };
    let r = run_suite(&opts)?;
    print!("{}", report::table(&r.checks));
    print!("{}", report::summary(&r));
    if let Some(dir) = &a.out {
        report::write(dir, &r)?;
        eprintln!(
            "wrote {} and {}",
            dir.join("report.html").display(),
            dir.join("report.json").display()
        );
    }
    if let Some(p) = &a.json.json {
        rendeq::image_io::write_atomically(p, |t| {
            Ok(std::fs::write(t, report::json(&r)? + "\n")?)
        })?;
    }
    if r.failed() > 0 {
        return Err(CheckFailed(format!(
            "{} of {} checks failed",
            r.failed(),
            r.checks.len()
        ))
        .into());
    }
    Ok(())
}

fn run_scene(path: &std::path::Path, a: &ValidateArgs) -> Result<()> {
    if a.spp < 2 {
        bail!("--spp must be >= 2 (a pixel's variance needs two samples)");
    }
    let mut scene = a.defines.load(path)?;
    let seed = scene.render.seed.wrapping_add(a.seed);
    super::apply_common_overrides(&mut scene, None, Some(seed), &a.resolution)?;
    scene.render.integrator = a.integrator;
    let opts = SceneOptions {
        spp: a.spp,
        block: a.block,
        threads: a.threads.threads,
        progress: true,
    };
    let (w, h) = scene.resolution();
    // before rendering: a missing Mitsuba or a scene it cannot render is an
    // error at once, never a skipped row
    let peer = match a.against {
        Some(Peer::Mitsuba) => {
            if a.runs < 2 {
                bail!("--runs must be >= 2 (the spread of the runs is their noise)");
            }
            if rendeq::scene::is_mitsuba_xml(path) && a.resolution.resolution.is_some() {
                bail!(
                    "--resolution with --against mitsuba and a Mitsuba XML scene: Mitsuba renders its own film; set its size with -D if the scene has a parameter for it"
                );
            }
            Some(against::prepare(path, &a.defines.define, a.out.as_deref())?)
        }
        None => None,
    };
    let mut r = validate_scene(&scene, &opts)?;
    println!(
        "{}: {} spp per strategy (mis, nee, bsdf), {w}x{h} pixels in blocks of {b}x{b}",
        path.display(),
        opts.spp,
        b = opts.block
    );
    if let Some(p) = &peer {
        eprintln!("validate: Mitsuba 3, {} runs ...", a.runs);
        let o = against::AgainstOptions {
            runs: a.runs,
            spp: a.spp,
            width: w,
            height: h,
            seed,
            block: opts.block,
        };
        let (name, film, _) = &r.films[0];
        r.checks
            .extend(against::against_mitsuba(p, film, name, &o)?);
    }
    print!("{}", r.table());
    if let Some(dir) = &a.out {
        for p in &r.pairs {
            let zb = p.stats.block_z();
            let range = rendeq::validate::stats::z_threshold(r.alpha_row, 3 * p.stats.count() + 3);
            let (mw, mh, bytes) = block_z_map(&p.stats, &zb, w, h, range);
            write_rgb8_png(&dir.join(format!("z_{}_{}.png", p.a, p.b)), mw, mh, &bytes)?;
        }
        let (origin, _) = Provenance::of_scene(&scene)?;
        for (i, (name, film, _)) in r.films.iter().enumerate() {
            let settings = strategy_settings(&scene, &opts, i);
            let samples = SampleRange {
                start: 0,
                end: settings.spp,
            };
            let provenance = origin
                .clone()
                .with_render(&settings, (w, h), &[samples])
                .with_command();
            write_exr(
                &dir.join(format!("{name}.exr")),
                w,
                h,
                rendeq::film::film_channels(film, false),
                &provenance.entries,
            )?;
        }
        write_json(&dir.join("report.json"), &r.checks)?;
        eprintln!(
            "wrote the z maps z_*.png, the renders and report.json into {}",
            dir.display()
        );
    }
    a.json.write(&r.checks)?;
    if r.failed() > 0 {
        return Err(CheckFailed(format!(
            "{} of {} checks failed on {}",
            r.failed(),
            r.checks.len(),
            path.display()
        ))
        .into());
    }
    if r.inconclusive() > 0 {
        return Err(Inconclusive(format!(
            "{} of {} checks on {} could not be decided at {} spp (see the spp named above)",
            r.inconclusive(),
            r.checks.len(),
            path.display(),
            a.spp
        ))
        .into());
    }
    Ok(())
}
