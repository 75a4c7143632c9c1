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
use crate::integrator::Strategy;
use crate::render::IntegratorKind;
use crate::scene::{Scene, load_scene};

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
    let w: Worst = Worst::of(tests).expect("a film has blocks");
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
    (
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
        ),
        stats,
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

/// A lat-long sky without a sharp sun (a gradient and a broad lobe) over a
/// ground, a Lambert sphere and a glossy one, with a small emitting sphere:
/// light sampling, BSDF sampling and MIS all have a variance small enough
/// here that 64 samples per pixel make their block means normal. (Under the
/// bundled `environment.toml`, whose sun is a few texels and whose mirror
/// sphere has n = 1000, light-only and BSDF-only estimates are so
/// heavy-tailed that blocks of a few thousand samples miss the rare large
/// values, and their z-tests are not to be trusted: docs/guide/validation.md.)
fn smooth_sky_scene(dir: &Path) -> Result<Scene> {
    let (w, h) = (64u32, 32u32);
    let mut t = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let d = crate::light::environment::latlong_direction(glam::Vec2::new(
                (i as f32 + 0.5) / w as f32,
                (j as f32 + 0.5) / h as f32,
            ));
            let sun = 2.0
                * d.dot(glam::Vec3A::new(0.5, 0.7, 0.5).normalize())
                    .max(0.0)
                    .powi(2);
            t.push([0.2 + sun, 0.3 + sun, 0.5 * d.y.max(0.0) + sun]);
        }
    }
    crate::image_io::write_exr(
        &dir.join("sky.exr"),
        w,
        h,
        crate::image_io::rgb_channels("", &t, ["R", "G", "B"]).to_vec(),
    )?;
    let text = r#"
[camera]
position = [0, 1.0, 5]
look_at = [0, 0.6, 0]
fov = 50
resolution = [48, 32]

[render]
max_depth = -1

[[material]]
name = "ground"
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[material]]
name = "matte"
type = "lambert"
albedo = [0.8, 0.4, 0.2]

[[material]]
name = "glossy"
type = "phong"
kd = [0.3, 0.3, 0.3]
ks = [0.6, 0.6, 0.6]
shininess = 10

[[material]]
name = "lamp"
type = "lambert"
albedo = [0, 0, 0]
emission = [3, 3, 3]

[[shape]]
type = "quad"
corner = [-6, 0, 6]
edge_u = [12, 0, 0]
edge_v = [0, 0, -12]
material = "ground"

[[shape]]
type = "sphere"
center = [-1.0, 0.7, 0]
radius = 0.7
material = "matte"

[[shape]]
type = "sphere"
center = [1.0, 0.7, 0]
radius = 0.7
material = "glossy"

[[shape]]
type = "sphere"
center = [0, 2.2, 1]
radius = 0.3
material = "lamp"

[environment]
type = "latlong"
file = "sky.exr"
"#;
    crate::scene::parse_scene(text, &dir.join("smooth_sky.toml"), dir)
}

/// mis, nee and bsdf on the Cornell box and on a scene under a lat-long sky.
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
    let dir = tempfile::tempdir()?;
    for file in ["cornell.toml", "smooth sky"] {
        let mut scene = match file {
            "cornell.toml" => load_scene(scenes.join(file))?,
            _ => smooth_sky_scene(dir.path())?,
        };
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
pub fn integrators(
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
