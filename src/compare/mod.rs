//! `rendeq compare`: what local lighting with an ambient term gets right and
//! wrong against the full solution of the rendering equation.
//!
//! Data flows one way: scene -> path-traced film (light decomposition) and
//! delta-light direct renders -> radiometric raster images -> `analysis`
//! (fits, errors, shares, probes) -> [`report`] (PNG, EXR, HTML, markdown, JSON).
//!
//! The conventions that make the two renderers comparable (derived in
//! `docs/theory/compare-radiometry.md`):
//! - the raster runs in its radiometric mode
//!   ([`crate::raster::RasterSettings::radiometric`]), without the headlight,
//!   with `supersampling` x `supersampling` samples per pixel (a box filter
//!   like the film's);
//! - area lights become punctual stand-ins ([`crate::raster::area_lights`]):
//!   centroid lights, or VPLs with `--vpls N`;
//! - the **ambient target**, the light the ambient term has to fake, is what
//!   local lighting cannot compute: the path tracer's indirect light plus, in a
//!   scene with an `[environment]`, the sky's direct light (the direct layer
//!   minus the direct layer of the same scene without its environment). For a
//!   convex object under a uniform sky that target is exactly k_d L_sky, a
//!   constant ambient I_amb = pi L_sky: the ambient's best case;
//! - the ambient's reflectance image k_amb comes from the raster itself (no
//!   lights, a_glob = pi, emission off), so the fit uses exactly what the
//!   raster's ambient term multiplies, textures and coverage included.

pub mod ambient;
pub(crate) mod analysis;
pub(crate) mod coverage;
pub(crate) mod estimate;
pub mod pixels;
pub(crate) mod probes;
pub mod report;

use std::f64::consts::PI;
use std::time::Instant;

use anyhow::Result;
use glam::{DVec3, Vec3A};

use crate::film::Film;
use crate::light::punctual::PunctualLight;
use crate::parallel::with_threads;
use crate::prepared::PreparedScene;
use crate::provenance::Provenance;
use crate::raster::area_lights::{self, proxy_lights};
use crate::raster::{DrawOptions, RasterLight, RasterScene, no_environment};
use crate::render::{RenderOptions, path_trace};
use crate::sampler::SampleRange;
use crate::scene::Scene;
use crate::settings::{IntegratorKind, Strategy};
use ambient::fit_ambient;
use analysis::{
    EmitterInfo, Metrics, Planes, Timings, error_row, from_plane, lum, material_labels,
    object_labels, region_fits,
};
use estimate::ImageEstimate;

/// Options of `rendeq compare` beyond the scene's own settings.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Also approximate every emitter by this many virtual point lights.
    pub vpls: Option<u32>,
    /// The raster's samples per pixel along each axis.
    pub supersampling: u32,
    /// PNG exposure of the radiance images in stops; `None` picks one
    /// (`auto_exposure`).
    pub exposure: Option<f32>,
    /// Progress messages and bars on stderr.
    pub progress: bool,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            threads: None,
            vpls: None,
            supersampling: 4,
            exposure: None,
            progress: false,
        }
    }
}

/// What the values of an [`Image`] are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageKind {
    /// Radiance, shown with the report's exposure.
    Radiance,
    /// A reflectance in [0, 1], shown as is.
    Reflectance,
    /// A signed radiance difference, shown in false colour.
    Signed,
}

/// One image of the report: linear RGB, rows top to bottom.
#[derive(Debug, Clone)]
pub struct Image {
    /// File stem: the image is written as `<stem>.png` and `<stem>.exr`.
    pub stem: &'static str,
    pub title: &'static str,
    /// What it shows, in plain words.
    pub(crate) caption: String,
    pub kind: ImageKind,
    pub rgb: Vec<DVec3>,
    /// Variance of each pixel's mean, for path-traced images.
    pub variance: Option<Vec<DVec3>>,
    /// Signed images: the false colour saturates at +-range (luminance).
    pub range: f64,
    /// One of the eight images of the main grid.
    pub main: bool,
}

/// Everything `rendeq compare` computed.
pub struct Comparison {
    pub metrics: Metrics,
    /// The full path-traced film (all layers).
    pub film: Film,
    /// In report order.
    pub images: Vec<Image>,
    /// What made the report: the scene and the path tracer's settings
    /// (every EXR of the report carries it).
    pub provenance: Provenance,
}

impl Comparison {
    pub fn image(&self, stem: &str) -> Option<&Image> {
        self.images.iter().find(|i| i.stem == stem)
    }
}

fn add(a: &[DVec3], b: &[DVec3]) -> Vec<DVec3> {
    a.iter().zip(b).map(|(a, b)| *a + *b).collect()
}

fn sub(a: &[DVec3], b: &[DVec3]) -> Vec<DVec3> {
    a.iter().zip(b).map(|(a, b)| *a - *b).collect()
}

/// A choice's name in the scene file and on the command line (`blinn-phong`).
fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
}

/// The exposure (in half stops) that maps the 99th percentile of the
/// beauty's luminance over reflecting surfaces (not emitters, not background)
/// to 1, so the brightest lit surfaces are just not clipped.
pub(crate) fn auto_exposure(beauty: &[DVec3], reflecting: impl Fn(usize) -> bool) -> f32 {
    let mut l: Vec<f64> = (0..beauty.len())
        .filter(|&i| reflecting(i))
        .map(|i| lum(beauty[i]))
        .filter(|v| v.is_finite())
        .collect();
    if l.is_empty() {
        return 0.0;
    }
    l.sort_by(f64::total_cmp);
    let p99 = l[((l.len() - 1) as f64 * 0.99) as usize];
    if p99 > 0.0 {
        ((-p99.log2() * 2.0).floor() / 2.0).clamp(-16.0, 16.0) as f32
    } else {
        0.0
    }
}

/// Runs the comparison of `scene` (with its `[render]` and `[raster]` settings).
pub fn compare(scene: &Scene, opts: &CompareOptions) -> Result<Comparison> {
    with_threads(opts.threads, || compare_in_pool(scene, opts))?
}

/// The scene reduced to its direct light from `lights` alone: no environment,
/// no emissive shapes (their punctual stand-ins replace them and must not be
/// shadowed by them), max_depth 2.
fn delta_light_scene(scene: &Scene, lights: &[PunctualLight], spp: u32) -> Scene {
    let mut s = scene.clone();
    s.environment = None;
    s.render.max_depth = 2;
    s.render.spp = spp;
    let emissive = |m: u32| scene.materials[m as usize].is_emissive();
    s.meshes.retain(|m| !emissive(m.material));
    s.spheres.retain(|sp| !emissive(sp.material));
    s.punctual_lights.extend_from_slice(lights);
    s.raster
        .light_ambient
        .resize(s.punctual_lights.len(), Vec3A::ZERO);
    s
}

/// Lights for the raster, without ambient contributions.
fn plain(lights: &[PunctualLight]) -> Vec<RasterLight> {
    lights.iter().map(|&l| RasterLight::from(l)).collect()
}

fn compare_in_pool(scene: &Scene, opts: &CompareOptions) -> Result<Comparison> {
    // the decomposition needs the layers; MIS and the tuned path tracer
    // whatever the scene's settings, so that reports of a scene agree
    let mut scene = scene.clone();
    scene.render.strategy = Strategy::Mis;
    scene.render.integrator = IntegratorKind::Path;
    scene.render.layers = true;
    let scene = &scene;
    let say = |msg: &str| {
        if opts.progress {
            eprintln!("compare: {msg}");
        }
    };
    let (w, h) = scene.resolution();
    let ro = RenderOptions {
        threads: opts.threads,
        progress: opts.progress,
        stop: None,
    };
    let has_env = scene.environment.is_some();

    // 1. the path tracer: the full solution and its light decomposition
    let t = Instant::now();
    say(&format!(
        "path tracing {w}x{h} at {} spp, max_depth {}",
        scene.render.spp, scene.render.max_depth
    ));
    // one BVH for the scene and its variants with other lights, one more for
    // the scene without its emitters (whose punctual stand-ins they would shadow)
    let prepared = PreparedScene::new(scene);
    let (film, _) = path_trace(&prepared, &ro)?;
    let beauty = ImageEstimate::of_beauty(&film);
    let emitted = ImageEstimate::of_layer(&film, |p| &p.emitted);
    let direct = ImageEstimate::of_layer(&film, |p| &p.direct);
    let indirect = ImageEstimate::of_layer(&film, |p| &p.indirect);
    // the direct light of the scene's own lights, rendered apart under a sky
    let direct_without_sky = if has_env {
        say("path tracing the direct light without the environment");
        let mut s = scene.clone();
        s.environment = None;
        s.render.max_depth = 2;
        let variant = PreparedScene::with_accel(&s, prepared.accel.clone());
        Some(ImageEstimate::of_layer(
            &path_trace(&variant, &ro)?.0,
            |p| &p.direct,
        ))
    } else {
        None
    };
    // the indirect light, plus the sky's direct light when there is a sky
    let target = match &direct_without_sky {
        Some(local) => indirect.plus(&direct.minus(local)),
        None => indirect.clone(),
    };
    let direct_local = direct_without_sky.as_ref().unwrap_or(&direct);
    let path_traced = t.elapsed().as_secs_f64();

    // 2. the area lights' punctual stand-ins, path traced (hard shadows)
    let t = Instant::now();
    let ems = area_lights::emitters(scene);
    let centroid = proxy_lights(&ems, None);
    let vpl_lights = opts.vpls.map(|n| proxy_lights(&ems, Some(n)));
    let delta_spp = scene.render.spp.min(64);
    let mut delta_accel = None;
    let mut delta_direct = |lights: &[PunctualLight], what: &str| -> Result<ImageEstimate> {
        say(&format!(
            "path tracing the direct light of {what} ({delta_spp} spp)"
        ));
        let s = delta_light_scene(scene, lights, delta_spp);
        let accel = delta_accel.get_or_insert_with(|| PreparedScene::new(&s).accel);
        let variant = PreparedScene::with_accel(&s, accel.clone());
        Ok(ImageEstimate::of_layer(
            &path_trace(&variant, &ro)?.0,
            |p| &p.direct,
        ))
    };
    let direct_point = if ems.is_empty() {
        direct_local.clone()
    } else {
        delta_direct(&centroid, "the centroid point lights")?
    };
    let direct_vpl = match &vpl_lights {
        Some(l) => Some(delta_direct(l, "the virtual point lights")?),
        None => None,
    };
    let delta_light_renders = t.elapsed().as_secs_f64();

    // 3. the raster in radiometric mode
    let t = Instant::now();
    say("rasterizing");
    let mut base = RasterScene::from_scene(scene)?;
    base.settings.radiometric = true;
    base.settings.headlight = false;
    base.settings.supersampling = opts.supersampling;
    let lights_plain = plain(&scene.punctual_lights);
    let with_plain = |extra: &[PunctualLight]| [lights_plain.clone(), plain(extra)].concat();
    let draw = |rs: &RasterScene, env: bool| {
        let fo = DrawOptions::default();
        let img = match (&scene.environment, env) {
            (Some(e), true) => crate::raster::rasterize(rs, &scene.camera, e.as_ref(), &fo),
            _ => crate::raster::rasterize(rs, &scene.camera, &no_environment, &fo),
        };
        from_plane(&img.raw)
    };
    // `base` with `lights`, the global ambient `ambient`, with or without emission
    let with = |lights: Vec<RasterLight>, ambient: Vec3A, emission: bool| {
        let mut rs = base.clone();
        rs.lights = lights;
        rs.settings.ambient = ambient;
        if !emission {
            rs.materials.iter_mut().for_each(|m| m.m_em = Vec3A::ZERO);
        }
        rs
    };
    let raster = |lights: Vec<RasterLight>, ambient: Vec3A, emission: bool, env: bool| {
        draw(&with(lights, ambient, emission), env)
    };
    let r_none = raster(with_plain(&centroid), Vec3A::ZERO, true, true);
    let r_scene = raster(
        [base.lights.clone(), plain(&centroid)].concat(),
        scene.raster.settings.ambient,
        true,
        true,
    );
    let r_direct = raster(with_plain(&centroid), Vec3A::ZERO, false, false);
    // radiometric ambient = k_amb a_glob / pi, so a_glob = pi shows k_amb
    let reflectance = with(Vec::new(), Vec3A::splat(PI as f32), false);
    let k_amb = draw(&reflectance, false);
    let k_over_pi: Vec<DVec3> = k_amb.iter().map(|k| *k / PI).collect();

    // 4. what each pixel shows, and the fits
    let accel = &prepared.accel;
    let hits = pixels::primary_hits(scene, accel);
    let objects = object_labels(&hits);
    let materials = material_labels(&hits);
    let object_names = pixels::object_names(scene);
    let material_names: Vec<String> = scene.materials.iter().map(|m| m.name.clone()).collect();
    let fitted = fit_ambient(&target.mean, &k_over_pi, |i| hits[i].is_some());
    let r_fit = raster(
        with_plain(&centroid),
        fitted.intensity.as_vec3a(),
        true,
        true,
    );
    let by_object = region_fits(&object_names, &target.mean, &k_over_pi, |i| objects[i]);
    let by_material = region_fits(&material_names, &target.mean, &k_over_pi, |i| materials[i]);
    // an object that no pixel centre sees has no fit of its own: it gets the global one
    let object_intensity = |o: usize| {
        by_object
            .iter()
            .find(|(r, _)| *r as usize == o)
            .map_or(fitted.intensity, |(_, f)| {
                DVec3::from_array(f.fit.intensity)
            })
    };
    let ambient_fitted: Vec<DVec3> = k_over_pi.iter().map(|k| *k * fitted.intensity).collect();
    let ambient_region =
        coverage::ambient_by_object(&reflectance, k_amb.len(), object_intensity, |rs| {
            draw(rs, false).iter().map(|k| *k / PI).collect()
        });
    let ambient_scene = sub(&r_scene, &r_none);
    let r_regions = add(&r_none, &ambient_region);
    let vpl_images = vpl_lights.as_ref().map(|l| {
        (
            raster(with_plain(l), Vec3A::ZERO, true, true),
            raster(with_plain(l), Vec3A::ZERO, false, false),
        )
    });
    let raster_secs = t.elapsed().as_secs_f64();

    // 5. numbers
    let t = Instant::now();
    say("measuring");
    let planes = Planes {
        beauty: &beauty.mean,
        direct: &direct.mean,
        indirect: &indirect.mean,
        target: &target,
        ambient_scene: &ambient_scene,
        ambient_fitted: &ambient_fitted,
        ambient_region: &ambient_region,
    };
    let mut errors = vec![
        error_row("raster_no_ambient", &r_none, "path_traced", &beauty.mean),
        error_row(
            "raster_ambient_scene",
            &r_scene,
            "path_traced",
            &beauty.mean,
        ),
        error_row("raster_ambient_fitted", &r_fit, "path_traced", &beauty.mean),
        error_row(
            "raster_ambient_regions",
            &r_regions,
            "path_traced",
            &beauty.mean,
        ),
    ];
    let mut direct_errors = vec![
        error_row(
            "raster_direct",
            &r_direct,
            "direct_local",
            &direct_local.mean,
        ),
        error_row(
            "direct_point_light",
            &direct_point.mean,
            "direct_local",
            &direct_local.mean,
        ),
        error_row(
            "raster_direct",
            &r_direct,
            "direct_point_light",
            &direct_point.mean,
        ),
    ];
    if let (Some((rv, rvd)), Some(dv)) = (&vpl_images, &direct_vpl) {
        errors.push(error_row("raster_vpl", rv, "path_traced", &beauty.mean));
        direct_errors.push(error_row(
            "raster_vpl_direct",
            rvd,
            "direct_local",
            &direct_local.mean,
        ));
        direct_errors.push(error_row(
            "direct_vpl",
            &dv.mean,
            "direct_local",
            &direct_local.mean,
        ));
    }
    let ambient_errors = vec![
        error_row(
            "ambient_scene",
            &ambient_scene,
            "ambient_target",
            &target.mean,
        ),
        error_row(
            "ambient_fitted",
            &ambient_fitted,
            "ambient_target",
            &target.mean,
        ),
        error_row(
            "ambient_regions",
            &ambient_region,
            "ambient_target",
            &target.mean,
        ),
    ];
    let energy = planes.share("whole image", |_| true);
    let region_shares = |names: &[String], labels: &[Option<u32>]| {
        (0..names.len() as u32)
            .map(|r| planes.share(&names[r as usize], |i| labels[i] == Some(r)))
            .filter(|s| s.pixels > 0)
            .collect::<Vec<_>>()
    };
    let energy_by_object = region_shares(&object_names, &objects);
    let energy_by_material = region_shares(&material_names, &materials);

    let interior = pixels::interior_mask(&hits, w);
    let radius = pixels::OPENNESS_RADIUS * pixels::scene_diagonal(scene);
    let cands = probes::candidates(w, h, &interior, &target.mean, &k_amb, |i| {
        hits[i].map_or(0.0, |hit| pixels::openness(accel, &hit, radius))
    });
    let sites = probes::choose(&cands, w, h, fitted.intensity);
    let probe_list: Vec<analysis::Probe> = sites
        .iter()
        .map(|s| {
            let i = (s.y * w + s.x) as usize;
            let name = hits[i].map_or(String::new(), |h| object_names[h.object as usize].clone());
            planes.probe(s, w, name)
        })
        .collect();
    let scanline = match sites.iter().find(|s| s.kind == "crevice") {
        Some(s) => planes.scanline(s.y, w, "the row through the crevice probe"),
        None => planes.scanline(h / 2, w, "the middle row"),
    };
    let reflecting =
        |i: usize| hits[i].is_some_and(|hit| !scene.materials[hit.material as usize].is_emissive());
    let exposure = opts
        .exposure
        .unwrap_or_else(|| auto_exposure(&beauty.mean, reflecting));
    let analysis_secs = t.elapsed().as_secs_f64();

    let residual = sub(&target.mean, &ambient_fitted);
    let shadows_missing = sub(&direct_local.mean, &r_direct);
    let hard_shadows = sub(&direct_point.mean, &r_direct);
    let area_vs_point = sub(&direct_local.mean, &direct_point.mean);

    let metrics = Metrics {
        scene: scene.source.display().to_string(),
        width: w,
        height: h,
        spp: scene.render.spp,
        delta_light_spp: delta_spp,
        max_depth: scene.render.max_depth,
        seed: scene.render.seed,
        // as the scene file and the command line spell them
        raster_shading: value_name(base.settings.shading),
        raster_model: value_name(base.settings.model),
        raster_supersampling: opts.supersampling,
        exposure,
        environment: has_env,
        emitters: ems
            .iter()
            .map(|e| EmitterInfo {
                name: e.name.clone(),
                radiance: e.radiance.as_dvec3().to_array(),
                area: e.area as f64,
                centroid: e.centroid.as_dvec3().to_array(),
                normal: e.normal.map(|n| n.as_dvec3().to_array()),
                intensity: (e.radiance * e.area).as_dvec3().to_array(),
            })
            .collect(),
        vpls: opts.vpls,
        scene_ambient: scene.raster.settings.ambient.as_dvec3().to_array(),
        scene_light_ambients: scene.raster.light_ambient.iter().any(|&a| a != Vec3A::ZERO),
        fitted_ambient: fitted.into(),
        fitted_by_object: by_object.into_iter().map(|(_, f)| f).collect(),
        fitted_by_material: by_material.into_iter().map(|(_, f)| f).collect(),
        errors,
        direct_errors,
        ambient_errors,
        energy,
        energy_by_object,
        energy_by_material,
        probes: probe_list,
        openness_radius: radius,
        scanline,
        seconds: Timings {
            path_traced,
            delta_light_renders,
            raster: raster_secs,
            analysis: analysis_secs,
        },
    };

    let has_emitters = !ems.is_empty();
    let images = report::images(report::ImageSet {
        metrics: &metrics,
        main: report::MainImages {
            beauty,
            direct,
            indirect,
            raster_scene: r_scene,
            raster_none: r_none,
            raster_fitted: r_fit,
            residual,
            shadows_missing,
        },
        lights: report::LightImages {
            direct_local: direct_without_sky,
            target,
            emitted,
            raster_direct: r_direct,
            direct_point: has_emitters.then_some(direct_point),
            hard_shadows: has_emitters.then_some(hard_shadows),
            area_vs_point: has_emitters.then_some(area_vs_point),
            direct_vpl,
            raster_vpl: vpl_images,
        },
        ambient: report::AmbientImages {
            raster_regions: r_regions,
            fitted: ambient_fitted,
            region: ambient_region,
            scene: ambient_scene,
            k_amb,
        },
    });
    let provenance = Provenance::of_scene(scene)?
        .0
        .with_render(
            &scene.render,
            scene.resolution(),
            &[SampleRange {
                start: 0,
                end: scene.render.spp,
            }],
        )
        .with_command();
    Ok(Comparison {
        metrics,
        film,
        images,
        provenance,
    })
}
