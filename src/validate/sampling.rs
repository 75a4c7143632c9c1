//! Chi-square tests of every sampling routine against its pdf ([`super::chi2`]):
//! each BSDF model at several exponents and incidence angles, the light set
//! with quad, triangle-mesh and sphere lights (near, far, from inside), and
//! the lat-long and cubemap environments of the bundled scenes. The same
//! cases, with 10^6 samples, are the test suite's `tests/bsdf_sampling.rs`
//! and `tests/light_sampling.rs`.

use std::path::Path;

use anyhow::Result;
use glam::Vec3A;
use rayon::prelude::*;

use super::Level;
use super::check::Check;
use super::chi2::{Chi2Outcome, SphereGrid, chi2_test, seed_of, u2, uc};
use crate::bsdf::{Bsdf, PhongBrdf, PhongModel};
use crate::light::environment::Environment;
use crate::prepared::PreparedScene;
use crate::scene::{Scene, load_scene, parse_scene};

/// A chi-square row and its histogram along the grid's axis.
pub struct Chi2Row {
    pub check: Check,
    /// Observed and expected counts per theta bin.
    pub(crate) histogram: (Vec<f64>, Vec<f64>),
}

fn row(name: &str, grid: &SphereGrid, out: &Chi2Outcome) -> Chi2Row {
    let mut p = out.p_value;
    let mut detail = format!(
        "{} samples, accepted {:.4}, pdf mass {:.4}",
        out.samples,
        out.accepted as f64 / out.samples as f64,
        out.pdf_mass
    );
    if let Some(i) = out.impossible {
        p = 0.0;
        detail = format!(
            "{} samples in cell (theta {}, phi {}) where pdf() is zero; {detail}",
            i.count, i.theta_bin, i.phi_bin
        );
    } else if out.not_unit > 0 {
        p = 0.0;
        detail = format!("{} samples are not unit directions; {detail}", out.not_unit);
    } else if !out.is_consistent() {
        p = 0.0;
        detail = format!("pdf() integrates to {:.4} > 1; {detail}", out.pdf_mass);
    }
    Chi2Row {
        check: Check::chi2(name, out.statistic, out.dof, p, detail),
        histogram: out.theta_histogram(grid.res_phi),
    }
}

fn wo_at(deg: f32) -> Vec3A {
    let t = deg.to_radians();
    Vec3A::new(t.sin(), 0.0, t.cos())
}

fn mirror(wo: Vec3A) -> Vec3A {
    Vec3A::new(-wo.x, -wo.y, wo.z)
}

/// Samples per case and the quadrature points per cell side for lights.
fn sizes(level: Level) -> (usize, usize) {
    match level {
        Level::Quick => (300_000, 8),
        Level::Full => (1_000_000, 16),
    }
}

/// A BSDF case: `bsdf.sample` against `bsdf.pdf` for one wo.
pub(crate) fn bsdf_case(
    name: &str,
    bsdf: &Bsdf,
    wo: Vec3A,
    grid: &SphereGrid,
    ires: usize,
    samples: usize,
    seed: u64,
) -> Chi2Row {
    let out = chi2_test(
        grid,
        ires,
        samples,
        seed_of(name, seed),
        |u| bsdf.sample(wo, uc(u), u2(u)).map(|s| s.wi),
        |wi| bsdf.pdf(wo, wi) as f64,
    );
    row(name, grid, &out)
}

/// A light-set case: `LightSet::sample` from `p` against the density the set
/// reports for the direction (the emitter it hits plus the environment).
pub(crate) fn light_case(
    name: &str,
    scene: &Scene,
    p: Vec3A,
    grid: &SphereGrid,
    ires: usize,
    samples: usize,
    seed: u64,
) -> Chi2Row {
    let prepared = PreparedScene::new(scene);
    let (accel, lights) = (&prepared.accel, &prepared.lights);
    let out = chi2_test(
        grid,
        ires,
        samples,
        seed_of(name, seed),
        |u| lights.sample(p, u[2], [u[0], u[1]]).map(|ls| ls.wi),
        |d| {
            let area = accel
                .intersect(p, d, f32::INFINITY)
                .map_or(0.0, |h| lights.pdf(p, &h));
            (area + lights.environment_pdf(d)) as f64
        },
    );
    row(name, grid, &out)
}

/// An environment case: `Environment::sample` against `Environment::pdf`.
pub(crate) fn environment_case(
    name: &str,
    env: &Environment,
    samples: usize,
    seed: u64,
) -> Chi2Row {
    // the pdf is constant per texel and jumps between texels: a fine
    // sub-grid, and a finer one where it jumps by more than 4x (a small sun)
    let grid = SphereGrid {
        jump_ratio: Some(4.0),
        ..SphereGrid::about(Vec3A::Y, 1.0)
    };
    let out = chi2_test(
        &grid,
        32,
        samples,
        seed_of(name, seed),
        |u| env.sample([u[0], u[1]]).map(|s| s.wi),
        |d| env.pdf(d) as f64,
    );
    row(name, &grid, &out)
}

fn phong(kd: f32, ks: f32, n: f32, model: PhongModel) -> Bsdf {
    Bsdf::Phong(PhongBrdf::new(Vec3A::splat(kd), Vec3A::splat(ks), n, model))
}

type Case<'a> = Box<dyn Fn() -> Result<Chi2Row> + Send + Sync + 'a>;

/// Every case, run in parallel on the current thread pool.
pub fn all(scenes: &Path, level: Level, seed: u64) -> Result<Vec<Chi2Row>> {
    let (n, ires_light) = sizes(level);
    let full = level == Level::Full;
    let mut cases: Vec<Case> = Vec::new();
    let mut bsdf = |name: String, b: Bsdf, wo: Vec3A, grid: SphereGrid, ires: usize| {
        cases.push(Box::new(move || {
            Ok(bsdf_case(&name, &b, wo, &grid, ires, n, seed))
        }));
    };
    let ea = SphereGrid::equal_area();
    for deg in [0.0, 60.0] {
        bsdf(
            format!("lambert wo {deg}"),
            Bsdf::lambert(Vec3A::splat(0.7)),
            wo_at(deg),
            ea,
            4,
        );
    }
    let broad: &[f32] = if full {
        &[0.0, 30.0, 60.0, 80.0]
    } else {
        &[30.0, 80.0]
    };
    for n_exp in [1.0, 10.0] {
        for &deg in broad {
            bsdf(
                format!("phong n {n_exp} wo {deg}"),
                phong(0.0, 1.0, n_exp, PhongModel::Phong),
                wo_at(deg),
                ea,
                8,
            );
        }
    }
    let sharp: &[f32] = if full { &[0.0, 30.0, 60.0] } else { &[30.0] };
    for n_exp in [100.0, 1000.0] {
        for &deg in sharp {
            let wo = wo_at(deg);
            bsdf(
                format!("phong n {n_exp} wo {deg}"),
                phong(0.0, 1.0, n_exp, PhongModel::Phong),
                wo,
                SphereGrid::about(mirror(wo), 3.0),
                8,
            );
        }
    }
    if full {
        bsdf(
            "phong n 100 wo 80".into(),
            phong(0.0, 1.0, 100.0, PhongModel::Phong),
            wo_at(80.0),
            ea,
            16,
        );
    }
    bsdf(
        "phong kd 0.5 ks 0.5 n 10 wo 45".into(),
        phong(0.5, 0.5, 10.0, PhongModel::Phong),
        wo_at(45.0),
        ea,
        8,
    );
    let wo = wo_at(30.0);
    bsdf(
        "phong kd 0.3 ks 0.6 n 200 wo 30".into(),
        phong(0.3, 0.6, 200.0, PhongModel::Phong),
        wo,
        SphereGrid::about(mirror(wo), 3.0),
        8,
    );
    bsdf(
        "phong coloured n 20 wo 50".into(),
        Bsdf::Phong(PhongBrdf::new(
            Vec3A::new(0.6, 0.1, 0.05),
            Vec3A::new(0.1, 0.3, 0.4),
            20.0,
            PhongModel::Phong,
        )),
        wo_at(50.0),
        ea,
        8,
    );
    for deg in [30.0, 70.0] {
        bsdf(
            format!("blinn_phong n 10 wo {deg}"),
            phong(0.0, 1.0, 10.0, PhongModel::BlinnPhong),
            wo_at(deg),
            ea,
            8,
        );
    }
    bsdf(
        "blinn_phong n 1000 wo 30".into(),
        phong(0.0, 1.0, 1000.0, PhongModel::BlinnPhong),
        wo,
        SphereGrid::about(mirror(wo), 3.0),
        8,
    );
    bsdf(
        "blinn_phong kd 0.4 ks 0.6 n 50 wo 20".into(),
        phong(0.4, 0.6, 50.0, PhongModel::BlinnPhong),
        wo_at(20.0),
        ea,
        8,
    );
    bsdf(
        "phong_classic n 10 wo 45".into(),
        phong(0.2, 0.5, 10.0, PhongModel::PhongClassic),
        wo_at(45.0),
        ea,
        8,
    );
    bsdf(
        "blinn_phong_classic n 50 wo 45".into(),
        phong(0.2, 0.5, 50.0, PhongModel::BlinnPhongClassic),
        wo_at(45.0),
        ea,
        8,
    );

    // lights, through the light set of small scenes
    let dir = tempfile::tempdir()?;
    let base = dir.path().to_path_buf();
    let camera =
        "[camera]\nposition = [0, 0, 10]\nlook_at = [0, 0, 0]\nfov = 30\nresolution = [8, 8]\n";
    let quad = "[[material]]\nname = \"light\"\ntype = \"lambert\"\nalbedo = [0, 0, 0]\nemission = [4, 3, 2]\n\n[[shape]]\ntype = \"quad\"\ncorner = [-1, 2, -0.5]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 1.5]\nmaterial = \"light\"\n";
    let sphere = "[[material]]\nname = \"light\"\ntype = \"lambert\"\nalbedo = [0, 0, 0]\nemission = [1, 2, 3]\ntwo_sided = true\n\n[[shape]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.5\nmaterial = \"light\"\n";
    let text_scene = move |text: String, base: std::path::PathBuf| {
        parse_scene(&text, &base.join("chi2.toml"), &base)
    };
    let mut light = |name: &'static str, text: String, p: Vec3A, grid: SphereGrid| {
        let base = base.clone();
        cases.push(Box::new(move || {
            Ok(light_case(
                name,
                &text_scene(text.clone(), base.clone())?,
                p,
                &grid,
                ires_light,
                n,
                seed,
            ))
        }));
    };
    light(
        "quad light from below",
        format!("{camera}{quad}"),
        Vec3A::new(0.2, 0.0, 0.1),
        SphereGrid::about(Vec3A::Y, 1.0),
    );
    light(
        "quad light from the side",
        format!("{camera}{quad}"),
        Vec3A::new(3.0, 1.5, 0.0),
        SphereGrid::about(Vec3A::new(-3.0, 0.5, 0.0), 2.0),
    );
    light(
        "sphere light from outside (far)",
        format!("{camera}{sphere}"),
        Vec3A::new(0.0, -3.0, 0.5),
        SphereGrid::about(Vec3A::new(0.0, 4.0, -0.5), 3.0),
    );
    light(
        "sphere light from outside (near)",
        format!("{camera}{sphere}"),
        Vec3A::new(0.3, 0.3, 0.1),
        SphereGrid::about(Vec3A::new(-0.3, 0.7, -0.1), 1.0),
    );
    light(
        "sphere light from inside",
        format!("{camera}{sphere}"),
        Vec3A::new(0.1, 1.2, -0.2),
        SphereGrid::equal_area(),
    );
    light(
        "quad light + constant environment",
        format!("{camera}{quad}\n[environment]\ntype = \"constant\"\nradiance = [0.5, 0.5, 0.5]\n"),
        Vec3A::new(0.2, 0.0, 0.1),
        SphereGrid::about(Vec3A::Y, 1.0),
    );
    // a triangle-mesh light: the Cornell box's, from above the blocks (the
    // pdf() side traces the direction: nothing may stand in the way)
    let cornell = load_scene(scenes.join("cornell.toml"))?;
    let p = Vec3A::new(250.0, 420.0, 250.0);
    let to_light = Vec3A::new(278.0, 548.0, 280.0) - p;
    cases.push(Box::new(move || {
        Ok(light_case(
            "Cornell box light (triangle mesh) from below it",
            &cornell,
            p,
            &SphereGrid::about(to_light, 2.0),
            ires_light,
            n,
            seed,
        ))
    }));
    // the bundled skies, lat-long and cubemap
    for file in ["environment.toml", "environment_cubemap.toml"] {
        let scene = load_scene(scenes.join(file))?;
        if let Some(env) = scene.environment.clone() {
            let name = format!("{file} environment importance sampling");
            let compensated = env.mis_compensated();
            cases.push(Box::new(move || Ok(environment_case(&name, &env, n, seed))));
            // the density MIS renders with
            let name = format!("{file} environment importance sampling, MIS-compensated");
            cases.push(Box::new(move || {
                Ok(environment_case(&name, &compensated, n, seed))
            }));
        }
    }
    cases.par_iter().map(|c| c()).collect()
}
