//! Two unbiased estimators of one image must agree within their noise:
//! block by block and in the image mean. The suite pits the strategies
//! (mis, nee, bsdf) against each other on the Cornell box and an
//! environment-lit scene, and the tuned integrator against the textbook one
//! on every bundled scene; `rendeq validate SCENE` does the former on the
//! user's scene.

use std::path::Path;

use anyhow::{Context, Result};

use super::Level;
use super::analytic::STRATEGIES;
use super::check::Check;
use super::stats::{BlockStats, Worst, ZTest, film_block_stats, image_mean_and_se};
use crate::film::Film;
use crate::scene::{Scene, load_scene};
use crate::settings::IntegratorKind;
use crate::settings::Strategy;

/// The row of two films of one scene: the worst of every block's and the
/// image mean's channel z-tests (blocks x 3 + 3 sub-tests), with the block
/// statistics for maps and listings.
pub fn pair_row(
    family: &'static str,
    name: &str,
    a: &Film,
    b: &Film,
    block: u32,
) -> (Check, BlockStats) {
    let stats = film_block_stats(a, b, block);
    let row = pair_row_of(family, name, a, b, &stats, &|_, _| true);
    (row, stats)
}

/// [`pair_row`] over the block statistics `stats`, with only the sub-tests
/// `trusted(block, channel)` accepts counted for the row's verdict (block
/// index `stats.count()` is the image mean); the row's Šidák count stays
/// all sub-tests, so leaving tests out never makes the rest less strict.
pub(crate) fn pair_row_of(
    family: &'static str,
    name: &str,
    a: &Film,
    b: &Film,
    stats: &BlockStats,
    trusted: &dyn Fn(usize, usize) -> bool,
) -> Check {
    let (ma, sa) = image_mean_and_se(a);
    let (mb, sb) = image_mean_and_se(b);
    let ch = ["R", "G", "B"];
    let blocks = stats.count();
    let tests = stats
        .diff
        .iter()
        .zip(&stats.var)
        .enumerate()
        .flat_map(|(i, (d, v))| {
            (0..3).map(move |c| (i, c, ZTest::new(d[c], 0.0, v[c].max(0.0).sqrt(), 0.0)))
        })
        .chain((0..3).map(|c| {
            (
                blocks,
                c,
                ZTest::new(
                    ma[c] - mb[c],
                    0.0,
                    (sa[c] * sa[c] + sb[c] * sb[c]).sqrt(),
                    0.0,
                ),
            )
        }));
    let all = 3 * blocks + 3;
    let Some(mut w): Option<Worst> = Worst::of(tests.filter(|(i, c, _)| trusted(*i, *c))) else {
        return Check::z(
            family,
            name,
            "the other estimator",
            mb[0],
            ma[0],
            (sa[0] * sa[0] + sb[0] * sb[0]).sqrt(),
            0.0,
            all,
            "no sub-test could be trusted at this spp",
        );
    };
    w.tests = all;
    let (measured, expected, detail) = if w.index == blocks {
        let c = w.channel;
        (
            ma[c],
            mb[c],
            format!("worst: the image mean, channel {}", ch[c]),
        )
    } else {
        let (x, y) = stats.block_origin(w.index);
        (
            w.test.measured,
            0.0,
            format!(
                "worst: block at pixel ({x}, {y}), channel {} (measured is the block's mean difference)",
                ch[w.channel]
            ),
        )
    };
    Check::z(
        family,
        name,
        "the other estimator",
        expected,
        measured,
        w.test.stderr,
        w.test.z,
        w.tests,
        detail,
    )
}

/// Scales `scene` down so its longer side has `longest` pixels.
pub fn shrink(scene: &mut Scene, longest: u32) -> Result<()> {
    let (w, h) = scene.resolution();
    let k = longest as f64 / w.max(h) as f64;
    if k < 1.0 {
        scene.set_resolution(
            ((w as f64 * k).round() as u32).max(1),
            ((h as f64 * k).round() as u32).max(1),
        )?;
    }
    Ok(())
}

/// mis, nee and bsdf on the Cornell box and on `smooth_sky.toml`, spheres
/// under a lat-long sky without a sharp sun, where light sampling, BSDF
/// sampling and MIS all have a variance small enough that their block means
/// are normal. (Under `environment.toml`, whose sun is a few texels and whose
/// mirror sphere has n = 1000, light-only and BSDF-only estimates are heavy
/// tailed: docs/guide/validation.md.)
pub fn strategies(
    scenes: &Path,
    level: Level,
    render: &dyn Fn(&Scene, Strategy, IntegratorKind) -> Result<Film>,
) -> Result<Vec<Check>> {
    let (longest, spp) = match level {
        Level::Quick => (32, 128),
        Level::Full => (64, 512),
    };
    let mut rows = Vec::new();
    for file in ["cornell.toml", "smooth_sky.toml"] {
        let mut scene = load_scene(scenes.join(file))?;
        shrink(&mut scene, longest)?;
        scene.render.spp = spp;
        let films: Vec<(&str, Film)> = STRATEGIES
            .iter()
            .enumerate()
            .map(|(i, (s, name))| {
                // independent seeds: the renders must not share random numbers
                let mut sc = scene.clone();
                sc.render.seed = sc.render.seed.wrapping_add(1 + i as u64);
                render(&sc, *s, IntegratorKind::Path).map(|f| (*name, f))
            })
            .collect::<Result<_>>()?;
        for i in 0..3 {
            for j in i + 1..3 {
                let name = format!("{file}: {} vs {}", films[i].0, films[j].0);
                rows.push(pair_row("agreement", &name, &films[i].1, &films[j].1, 8).0);
            }
        }
    }
    Ok(rows)
}

/// The tuned integrator against the textbook one on every bundled scene.
pub(crate) fn integrators(
    scenes: &Path,
    level: Level,
    render: &dyn Fn(&Scene, Strategy, IntegratorKind) -> Result<Film>,
) -> Result<Vec<Check>> {
    let (longest, spp) = match level {
        Level::Quick => (40, 64),
        Level::Full => (96, 256),
    };
    let mut files: Vec<_> = std::fs::read_dir(scenes)
        .with_context(|| format!("cannot list the bundled scenes in {}", scenes.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut rows = Vec::new();
    for path in files {
        let mut scene = load_scene(&path)?;
        shrink(&mut scene, longest)?;
        scene.render.spp = spp;
        let tuned = render(&scene, Strategy::Mis, IntegratorKind::Path)?;
        let mut other = scene.clone();
        other.render.seed = other.render.seed.wrapping_add(0x5eed);
        let simple = render(&other, Strategy::Mis, IntegratorKind::Simple)?;
        let name = format!(
            "{}: path vs simple",
            path.file_name().unwrap_or_default().to_string_lossy()
        );
        rows.push(pair_row("integrator", &name, &tuned, &simple, 8).0);
    }
    Ok(rows)
}
