//! Furnace checks: scenes whose solution of the rendering equation is known
//! in closed form or by quadrature.
//!
//! - Inside a closed sphere and a closed box of albedo rho emitting L_e,
//!   every pixel is L_e / (1 - rho) (`tests/furnace.rs` tests the same scenes).
//! - A convex object (a large quad) under a constant sky of radiance 1 seen
//!   at one angle (a 0.5 degree field of view): every pixel is the material's
//!   directional albedo at that angle, for each material model. With vertex
//!   normals tilted away from the geometric normal, the expected value is the
//!   same integral in the shading frame, clipped to the geometric hemisphere
//!   (the integrator's convention: `docs/theory/rendering-equation.md#shading-normals`).
//!
//! No expected value comes from the BSDF code under test: Lambert's are
//! closed forms (rho; rho (1 + cos t) / 2 with the normals tilted by t), the
//! Phong family's the f64 quadrature of the lobe formulas
//! ([`crate::bsdf::albedo::formula_directional_albedo`],
//! [`crate::bsdf::albedo::formula_reflectance_clipped`]), so a wrong
//! normalization in `eval` fails the rows instead of moving their expectation.

use std::path::Path;

use anyhow::Result;
use glam::{DVec3, Vec3A};

use super::Level;
use super::check::Check;
use super::stats::film_equals;
use crate::bsdf::albedo::{formula_directional_albedo, formula_reflectance_clipped};
use crate::bsdf::{Bsdf, PhongBrdf, PhongModel};
use crate::film::Film;
use crate::frame::Frame;
use crate::scene::{Scene, load_scene, parse_scene};

/// The rows of a film that must equal `expected` everywhere: its image mean
/// (3 channel tests) and its worst pixel (3 per pixel).
pub(crate) fn film_rows(
    family: &'static str,
    name: &str,
    expected_from: &str,
    film: &Film,
    expected: DVec3,
    rel_floor: f64,
) -> [Check; 2] {
    let f = film_equals(film, expected, rel_floor, 0.01);
    let (m, p) = (f.mean, f.worst_pixel);
    let ch = ["R", "G", "B"];
    [
        Check::z(
            family,
            format!("{name}: image mean"),
            expected_from,
            m.test.expected,
            m.test.measured,
            m.test.stderr,
            m.test.z,
            3,
            format!("channel {}", ch[m.channel]),
        ),
        Check::z(
            family,
            format!("{name}: every pixel"),
            expected_from,
            p.test.expected,
            p.test.measured,
            p.test.stderr,
            p.test.z,
            p.tests,
            format!(
                "worst: pixel {} channel {} of {} tests",
                p.index, ch[p.channel], p.tests
            ),
        ),
    ]
}

/// The image mean row alone (all pixels share one expected value).
pub(crate) fn mean_row(
    family: &'static str,
    name: &str,
    expected_from: &str,
    film: &Film,
    expected: DVec3,
    rel_floor: f64,
) -> Check {
    let [mean, _] = film_rows(family, name, expected_from, film, expected, rel_floor);
    Check {
        name: name.to_string(),
        ..mean
    }
}

/// Closed sphere and box furnaces.
pub fn closed(
    scenes: &Path,
    level: Level,
    render: &dyn Fn(&Scene) -> Result<Film>,
) -> Result<Vec<Check>> {
    let mut rows = Vec::new();
    let cases: &[(f32, f32)] = match level {
        Level::Quick => &[(0.5, 0.5), (0.9, 0.3)],
        Level::Full => &[(0.5, 0.5), (0.9, 0.3), (0.99, 0.01)],
    };
    for file in ["furnace_sphere.toml", "furnace_box.toml"] {
        for &(rho, le) in cases {
            let mut scene = lambert_furnace(scenes, file, rho, le)?;
            // Russian roulette skews the per-sample distribution: a few
            // hundred spp per pixel before a per-pixel z-test is fair
            scene.render.spp = match level {
                Level::Quick => 1024,
                Level::Full => 4096,
            };
            scene.render.max_depth = -1;
            let film = render(&scene)?;
            let l = (le / (1.0 - rho)) as f64;
            rows.extend(film_rows(
                "furnace",
                &format!("{file} rho {rho} Le {le}"),
                "closed form Le/(1-rho)",
                &film,
                DVec3::splat(l),
                0.0,
            ));
        }
    }
    // a path cut at max_depth = d vertices sums the first d bounces:
    // Le (1 + rho + ... + rho^(d-1)), so the depth rule shows in the value
    let (rho, le, depth) = (0.5f32, 0.5f32, 3);
    let mut scene = lambert_furnace(scenes, "furnace_sphere.toml", rho, le)?;
    scene.render.spp = match level {
        Level::Quick => 256,
        Level::Full => 1024,
    };
    scene.render.max_depth = depth;
    let film = render(&scene)?;
    let l = le as f64 * (1.0 - (rho as f64).powi(depth)) / (1.0 - rho as f64);
    rows.extend(film_rows(
        "furnace",
        &format!("furnace_sphere.toml rho {rho} Le {le}, max_depth {depth}"),
        "closed form Le (1 - rho^d)/(1 - rho)",
        &film,
        DVec3::splat(l),
        // without roulette the noise is small enough (stderr 1e-6) to show
        // the f32 rounding of the path's products, 1e-5 here; the analytic
        // rows allow the same
        3e-5,
    ));
    // a point light 5e-5 outside the box's x = 1 wall: a closed room stays
    // dark, however close to its wall the light outside is
    let mut scene = lambert_furnace(scenes, "furnace_box.toml", 0.5, 0.0)?;
    scene
        .punctual_lights
        .push(point_light(Vec3A::new(1.0 + 5e-5, 0.1, -0.2), 10.0));
    scene.render.spp = 64;
    scene.render.max_depth = -1;
    let film = render(&scene)?;
    rows.extend(film_rows(
        "furnace",
        "furnace_box.toml, no emission, a point light 5e-5 outside a wall",
        "closed form: 0 (no light gets in)",
        &film,
        DVec3::ZERO,
        0.0,
    ));
    Ok(rows)
}

/// The bundled furnace `file` with every surface Lambertian of albedo
/// `rho` and emitting `le`, at 8x8 pixels.
fn lambert_furnace(scenes: &Path, file: &str, rho: f32, le: f32) -> Result<Scene> {
    let mut scene = load_scene(scenes.join(file))?;
    for m in &mut scene.materials {
        m.bsdf = Bsdf::lambert(Vec3A::splat(rho));
        m.emission = Vec3A::splat(le);
    }
    scene.set_resolution(8, 8)?;
    Ok(scene)
}

/// An isotropic white point light of intensity `i` (inverse-square falloff).
fn point_light(position: Vec3A, i: f32) -> crate::light::punctual::PunctualLight {
    use crate::light::punctual::{PunctualKind, PunctualLight};
    PunctualLight {
        kind: PunctualKind::Point {
            position,
            attenuation: [0.0, 0.0, 1.0],
        },
        intensity: Vec3A::splat(i),
    }
}

/// A material to put in the sky furnace: its scene-file table and its BSDF.
pub struct FurnaceMaterial {
    pub label: String,
    pub toml: String,
    pub bsdf: Bsdf,
}

fn phong_material(model: PhongModel, kd: f32, ks: f32, n: f32) -> FurnaceMaterial {
    // the classic models gain energy (the loader's check says by how much):
    // one bounce under the sky is still a finite, known answer
    let gain = if model.is_physical() {
        ""
    } else {
        "allow_energy_gain = true\n"
    };
    FurnaceMaterial {
        label: format!("{} kd {kd} ks {ks} n {n}", model.type_name()),
        toml: format!(
            "type = \"{}\"\nkd = [{kd}, {kd}, {kd}]\nks = [{ks}, {ks}, {ks}]\nshininess = {n}\n{gain}",
            model.type_name()
        ),
        bsdf: Bsdf::Phong(PhongBrdf::new(Vec3A::splat(kd), Vec3A::splat(ks), n, model)),
    }
}

/// The 8-bit sRGB value of the uniform texture of the textured furnace
/// ([`UNIFORM_TEXTURE`], written by [`sky`]).
const TEXTURE_BYTE: u8 = 200;
const UNIFORM_TEXTURE: &str = "uniform.png";

/// Every material type at several exponents and kd/ks splits, and a
/// Lambert whose albedo is a constant times a uniform texture: its
/// expected albedo is the product, the texel decoded by the sRGB formula
/// (IEC 61966-2-1) here, in f64.
pub fn materials(level: Level) -> Vec<FurnaceMaterial> {
    let c = TEXTURE_BYTE as f64 / 255.0;
    let texel = ((c + 0.055) / 1.055).powf(2.4);
    let mut v = vec![
        FurnaceMaterial {
            label: "lambert 0.8".into(),
            toml: "type = \"lambert\"\nalbedo = [0.8, 0.8, 0.8]\n".into(),
            bsdf: Bsdf::lambert(Vec3A::splat(0.8)),
        },
        FurnaceMaterial {
            label: format!("textured lambert 0.9 x {TEXTURE_BYTE}/255"),
            toml: format!(
                "type = \"lambert\"\nalbedo = [0.9, 0.9, 0.9]\nalbedo_texture = \"{UNIFORM_TEXTURE}\"\n"
            ),
            bsdf: Bsdf::lambert(Vec3A::splat((0.9 * texel) as f32)),
        },
    ];
    let phong: &[(f32, f32, f32)] = match level {
        Level::Quick => &[
            (0.0, 1.0, 1.0),
            (0.0, 1.0, 10.0),
            (0.5, 0.5, 100.0),
            (0.2, 0.7, 1000.0),
        ],
        Level::Full => &[
            (0.0, 1.0, 1.0),
            (0.0, 1.0, 10.0),
            (0.0, 1.0, 100.0),
            (0.5, 0.5, 10.0),
            (0.5, 0.5, 100.0),
            (0.2, 0.7, 1000.0),
        ],
    };
    for &(kd, ks, n) in phong {
        v.push(phong_material(PhongModel::Phong, kd, ks, n));
    }
    let blinn: &[(f32, f32, f32)] = match level {
        Level::Quick => &[(0.0, 1.0, 10.0), (0.4, 0.6, 100.0)],
        Level::Full => &[
            (0.0, 1.0, 10.0),
            (0.0, 1.0, 100.0),
            (0.4, 0.6, 100.0),
            (0.3, 0.6, 1000.0),
        ],
    };
    for &(kd, ks, n) in blinn {
        v.push(phong_material(PhongModel::BlinnPhong, kd, ks, n));
    }
    v.push(phong_material(PhongModel::PhongClassic, 0.3, 0.5, 10.0));
    v.push(phong_material(
        PhongModel::BlinnPhongClassic,
        0.3,
        0.5,
        10.0,
    ));
    v
}

/// The quad under a constant sky, seen from `view_deg` off its normal (+Y),
/// as a scene file; with `tilt_deg` the quad is an OBJ whose vertex normals
/// lean by that angle towards the camera's side (+X), written into `dir`.
fn sky_furnace_scene(
    m: &FurnaceMaterial,
    view_deg: f64,
    tilt_deg: Option<f64>,
    spp: u32,
    dir: &Path,
) -> Result<Scene> {
    let t = view_deg.to_radians();
    let cam = DVec3::new(t.sin(), t.cos(), 0.0) * 10.0;
    let shape = match tilt_deg {
        None => "[[shape]]\ntype = \"quad\"\ncorner = [-50, 0, -50]\nedge_u = [0, 0, 100]\nedge_v = [100, 0, 0]\nmaterial = \"m\"\n".to_string(),
        Some(tilt) => {
            let n = tilted_normal(tilt);
            let obj = format!(
                // uvs too: a textured material needs them (its texture is uniform)
                "v -50 0 -50\nv 50 0 -50\nv 50 0 50\nv -50 0 50\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn {} {} {}\nf 1/1/1 4/4/1 3/3/1\nf 1/1/1 3/3/1 2/2/1\n",
                n.x, n.y, n.z
            );
            std::fs::write(dir.join("tilted.obj"), obj)?;
            "[[shape]]\ntype = \"obj\"\nfile = \"tilted.obj\"\nmaterial = \"m\"\n".to_string()
        }
    };
    let text = format!(
        "[camera]\nposition = [{}, {}, {}]\nlook_at = [0, 0, 0]\nfov = 0.5\nresolution = [4, 4]\n\n[render]\nspp = {spp}\nmax_depth = -1\n\n[[material]]\nname = \"m\"\n{}\n{shape}\n[environment]\ntype = \"constant\"\nradiance = [1, 1, 1]\n",
        cam.x, cam.y, cam.z, m.toml
    );
    parse_scene(&text, &dir.join("sky_furnace.toml"), dir)
}

/// The vertex normal tilted by `deg` from +Y towards +X.
fn tilted_normal(deg: f64) -> DVec3 {
    let t = deg.to_radians();
    DVec3::new(t.sin(), t.cos(), 0.0)
}

/// The expected radiance of [`sky_furnace_scene`] and where it comes from:
/// the directional albedo, or with tilted normals the reflectance clipped to
/// the geometric hemisphere, in the shading frame the integrator builds;
/// closed forms for Lambert, the formula's quadrature for the Phong family.
fn sky_furnace_expected(
    bsdf: &Bsdf,
    view_deg: f64,
    tilt_deg: Option<f64>,
) -> (DVec3, &'static str) {
    let t = view_deg.to_radians();
    let wo = DVec3::new(t.sin(), t.cos(), 0.0);
    match (bsdf, tilt_deg) {
        (Bsdf::Lambert(l), None) => (l.albedo.as_dvec3(), "closed form: the albedo rho"),
        // the cosine lobe about the shading normal over the half-space above
        // the geometric plane, at an angle t to it: (1 + cos t) / 2 of it
        (Bsdf::Lambert(l), Some(tilt)) => (
            l.albedo.as_dvec3() * (1.0 + tilt.to_radians().cos()) / 2.0,
            "closed form: rho (1 + cos t) / 2",
        ),
        (_, None) => (
            DVec3::from_array(formula_directional_albedo(bsdf, wo.y)),
            "formula in f64: kd + ks a_s(theta_o), a_s by quadrature",
        ),
        (_, Some(tilt)) => {
            let frame = Frame::from_normal(tilted_normal(tilt).as_vec3a());
            let local = |v: DVec3| frame.to_local(v.as_vec3a()).as_dvec3();
            (
                DVec3::from_array(formula_reflectance_clipped(
                    bsdf,
                    local(wo),
                    local(DVec3::Y),
                )),
                "formula in f64, quadrature over the clipped hemisphere",
            )
        }
    }
}

/// Material label, measured and expected albedo: the report's bar plot.
pub(crate) type FurnaceBar = (String, f64, f64);

/// Sky furnaces: every material at two view angles, and a few with vertex normals.
pub fn sky(
    level: Level,
    render: &dyn Fn(&Scene) -> Result<Film>,
) -> Result<(Vec<Check>, Vec<FurnaceBar>)> {
    let dir = tempfile::tempdir()?;
    crate::image_io::write_rgb8_png(&dir.path().join(UNIFORM_TEXTURE), 2, 2, &[TEXTURE_BYTE; 12])?;
    let spp = match level {
        Level::Quick => 1024,
        Level::Full => 8192,
    };
    let mut rows = Vec::new();
    let mut bars = Vec::new();
    for m in materials(level) {
        let physical = match m.bsdf {
            Bsdf::Phong(p) => p.model.is_physical(),
            Bsdf::Lambert(_) => true,
        };
        let mut cases = vec![(30.0, None), (70.0, None)];
        // vertex normals leaning 20 degrees from the geometric normal
        if physical
            && (level == Level::Full || m.label.starts_with("lambert") || m.label.contains("n 10"))
        {
            cases.push((50.0, Some(20.0)));
        }
        for (view, tilt) in cases {
            let scene = sky_furnace_scene(&m, view, tilt, spp, dir.path())?;
            let film = render(&scene)?;
            let (expected, expected_from) = sky_furnace_expected(&m.bsdf, view, tilt);
            let name = match tilt {
                None => format!("sky furnace {} at {view} deg", m.label),
                Some(t) => format!(
                    "sky furnace {} at {view} deg, vertex normals tilted {t} deg",
                    m.label
                ),
            };
            if m.label.starts_with("lambert") && tilt.is_none() && view == 30.0 {
                let mut layered = scene.clone();
                layered.render.layers = true;
                rows.push(direct_only_row(
                    "furnace",
                    format!(
                        "sky furnace {} at 30 deg: emitted and indirect layers",
                        m.label
                    ),
                    "closed form: 0 (the sky is one bounce away)",
                    &render(&layered)?,
                ));
            }
            let row = mean_row("furnace", &name, expected_from, &film, expected, 2e-4);
            if tilt.is_none() && view == 30.0 {
                bars.push((m.label.clone(), row.measured, row.expected));
            }
            rows.push(row);
        }
    }
    Ok((rows, bars))
}

/// The light decomposition of a scene whose light is all direct (light
/// vertex 2: a plane under the sky sees nothing but the sky, one bounce
/// away; a patch lit by a point light at max_depth 2): its emitted and
/// indirect layers are exactly 0 in every pixel.
pub(crate) fn direct_only_row(
    family: &'static str,
    name: String,
    expected_from: &str,
    film: &Film,
) -> Check {
    let (worst, at) = (0..film.pixels.len())
        .map(|i| {
            let l = film.layer(i);
            let off = l.emitted.mean.abs() + l.indirect.mean.abs();
            (off.max_element(), i)
        })
        .fold((0.0f64, 0), |a, b| if b.0 > a.0 { b } else { a });
    Check::exact(
        family,
        name,
        expected_from,
        0.0,
        worst,
        format!(
            "largest |emitted| + |indirect| over {} pixels, at pixel {at}",
            film.pixels.len()
        ),
    )
}
