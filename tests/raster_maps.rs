//! Normal maps, bump maps and alpha textures reached through scene files
//! (`normal_map`, `bump_map`, `bump_scale`, `alpha_texture`, the alpha of
//! `albedo_texture` / `kd_texture` / MTL `map_Kd`, MTL `map_d`), against the
//! lighting equation, the blend equation and the loader's error messages. The
//! test images are written to a temporary directory with the `image` crate.
//!
//! Tolerances: the analytic values are computed in f32 like the renderer, so
//! pixels may differ by rounding only (1e-5 on values <= 1, a few ulp times
//! the few dozen operations between them), except where a bound is derived
//! from the quantization of the stored texels.

mod common;

use std::path::{Path, PathBuf};

use common::builder::{Raw, SceneBuilder};
use common::write_file;
use glam::{Quat, Vec2, Vec3, Vec3A};
use rendeq::color::srgb_to_linear;
use rendeq::raster::lighting::{SurfaceInputs, lighting};
use rendeq::raster::{
    DrawOptions, LightingModel, RasterImage, RasterLight, RasterScene, no_environment, rasterize,
};
use rendeq::scene::{Scene, load_scene};

/// f32 rounding between the renderer's and the test's evaluation.
const ROUNDING: f32 = 1e-5;

fn save_rgb16(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u16; 3]) {
    image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_fn(w, h, |x, y| image::Rgb(f(x, y)))
        .save(path)
        .unwrap();
}

fn save_rgb8(path: &Path, w: u32, h: u32, c: [u8; 3]) {
    image::RgbImage::from_pixel(w, h, image::Rgb(c))
        .save(path)
        .unwrap();
}

fn save_rgba16(path: &Path, w: u32, h: u32, c: [u16; 4]) {
    image::ImageBuffer::<image::Rgba<u16>, Vec<u16>>::from_pixel(w, h, image::Rgba(c))
        .save(path)
        .unwrap();
}

fn load(path: &Path) -> Scene {
    load_scene(path).unwrap_or_else(|e| panic!("{e:#}"))
}

fn raster(scene: &Scene) -> RasterImage {
    let rs = RasterScene::from_scene(scene).unwrap();
    rasterize(&rs, &scene.camera, &no_environment, &DrawOptions::default())
}

/// A camera at z = 3 looking at a 20 x 20 quad in the xy plane (u along +x,
/// v along +y, so T = +x, B = +y, N = +z in object space), rotated 30 degrees
/// about +y so the tangent frame is not the world axes; it fills the image.
/// One directional light, travelling along -(0.3, 1, 0.8). `material` is the
/// body of a `[[material]]` named "m".
fn quad_scene(dir: &Path, name: &str, material: &str) -> PathBuf {
    SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 50.0, [12, 12])
        .light("directional")
        .set("direction", [-0.3, -1.0, -0.8])
        .set("intensity", 1.5)
        .untyped("material")
        .set("name", "m")
        .lines(material)
        .quad([-10.0, -10.0, 0.0], [20.0, 0.0, 0.0], [0.0, 20.0, 0.0], "m")
        .set(
            "transform",
            Raw("{ rotate = { axis = [0, 1, 0], angle = 30 } }"),
        )
        .write(dir, name)
}

fn rotation() -> Quat {
    Quat::from_axis_angle(Vec3::Y, 30f32.to_radians())
}

/// The lecture's equation for the quad's Lambert material (kd = `kd`) with
/// world-space shading normal `n`: kd L max(n.l, 0) for the directional light.
fn lit(scene: &Scene, kd: f32, n: Vec3A) -> f32 {
    let m = SurfaceInputs {
        kd: Vec3A::splat(kd),
        ks: Vec3A::ZERO,
        shininess: 1.0,
        k_amb: Vec3A::splat(kd),
        m_em: Vec3A::ZERO,
    };
    // a directional light's diffuse term depends on neither p nor v
    let lights: Vec<RasterLight> = scene.punctual_lights.iter().map(|&l| l.into()).collect();
    lighting(
        Vec3A::ZERO,
        n,
        Vec3A::Z,
        &lights,
        Vec3A::ZERO,
        LightingModel::BlinnPhong,
        &m,
    )
    .x
}

/// Every pixel's raw red channel.
fn reds(img: &RasterImage) -> Vec<f32> {
    img.raw.iter().map(|p| p[0]).collect()
}

#[test]
fn a_flat_normal_map_renders_as_no_map() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plain_scene = load(&quad_scene(
        d,
        "plain.toml",
        "type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]",
    ));
    let plain = raster(&plain_scene);
    let flat_quad_normal = lit(&plain_scene, 0.5, (rotation() * Vec3::Z).into());
    for v in reds(&plain) {
        assert!(
            (v - flat_quad_normal).abs() < ROUNDING,
            "{v} vs {flat_quad_normal}"
        );
    }
    // (0.5, 0.5, 1) exactly, as float EXR: the decoded normal is exactly +z
    let half = |n: usize| vec![0.5f32; n];
    rendeq::image_io::write_exr(
        &d.join("flat.exr"),
        4,
        4,
        vec![
            ("R".into(), half(16)),
            ("G".into(), half(16)),
            ("B".into(), vec![1.0; 16]),
        ],
        &[],
    )
    .unwrap();
    // and the nearest 16- and 8-bit values: 2c - 1 = eps = 1/65535 or 1/255 in
    // x and y, which tilts n by at most |(eps, eps)| = sqrt(2) eps, so the
    // diffuse term kd L (n.l) moves by at most kd L sqrt(2) eps
    save_rgb16(&d.join("flat16.png"), 4, 4, |_, _| [32768, 32768, 65535]);
    save_rgb8(&d.join("flat8.png"), 4, 4, [128, 128, 255]);
    for (file, eps) in [
        ("flat.exr", 0.0),
        ("flat16.png", 1.0 / 65535.0),
        ("flat8.png", 1.0 / 255.0),
    ] {
        let scene = load(&quad_scene(
            d,
            "mapped.toml",
            &format!("type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\nnormal_map = \"{file}\""),
        ));
        let bound = 0.5 * 1.5 * 2f32.sqrt() * eps + ROUNDING;
        let img = raster(&scene);
        for (a, b) in reds(&img).iter().zip(reds(&plain)) {
            assert!((a - b).abs() <= bound, "{file}: {a} vs {b} (bound {bound})");
        }
        if eps == 0.0 {
            let worst = reds(&img)
                .iter()
                .zip(reds(&plain))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            assert!(
                worst <= 1e-6,
                "an exactly flat map changed a pixel by {worst}"
            );
        }
    }
}

#[test]
fn a_tilted_normal_map_lights_by_the_equation_with_green_up() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // about (0.36, 0.48, 0.8): tilted towards +u and +v
    let bytes = [173u8, 189, 230];
    save_rgb8(&d.join("tilt.png"), 8, 8, bytes);
    for body in [
        "type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]",
        "type = \"blinn_phong\"\nkd = [0.5, 0.5, 0.5]\nks = [0, 0, 0]\nshininess = 1",
    ] {
        tilted(d, &format!("{body}\nnormal_map = \"tilt.png\""), bytes);
    }
}

fn tilted(d: &Path, body: &str, bytes: [u8; 3]) {
    let scene = load(&quad_scene(d, "tilt.toml", body));
    // linear decoding (not sRGB) of the stored bytes, then the tangent frame
    // (T, B, N) = R (x, y, z) of the rotated quad
    let c = Vec3::from_array(bytes.map(|b| b as f32 / 255.0));
    // the documented encoding: n = normalize(2c - 1), x along u, y along v
    let decode = |c: Vec3| (2.0 * c - Vec3::ONE).normalize();
    let n_t = decode(c);
    let want = lit(&scene, 0.5, (rotation() * n_t).into());
    let img = raster(&scene);
    for v in reds(&img) {
        assert!((v - want).abs() < ROUNDING, "{v} vs {want}");
    }
    // the map matters, and a green-down (DirectX) reading would be visibly off
    let flat = lit(&scene, 0.5, (rotation() * Vec3::Z).into());
    let green_down = lit(
        &scene,
        0.5,
        (rotation() * Vec3::new(n_t.x, -n_t.y, n_t.z)).into(),
    );
    assert!((want - flat).abs() > 0.05 && (want - green_down).abs() > 0.05);
    // sRGB-decoding the normal map would also be visibly off
    let srgb = decode(c.map(srgb_to_linear));
    assert!((want - lit(&scene, 0.5, (rotation() * srgb).into())).abs() > 0.05);
}

#[test]
fn a_bump_map_of_a_linear_ramp_gives_the_analytic_tilted_normal() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 16-bit grey, h = (1000 x + 2000 (15 - y)) / 65535 over 16 x 16 texels:
    // rows go down while v goes up, so dh/du = 16 * 1000/65535 and
    // dh/dv = 16 * 2000/65535 (texel spacing 1/16)
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(16, 16, |x, y| {
        image::Luma([(1000 * x + 2000 * (15 - y)) as u16])
    })
    .save(d.join("ramp.png"))
    .unwrap();
    // s = 65535/64000 makes s dh/du = 0.25 and s dh/dv = 0.5
    let scene = load(&quad_scene(
        d,
        "bump.toml",
        "type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\nbump_map = \"ramp.png\"\nbump_scale = 1.023984375",
    ));
    let n_t = Vec3::new(-0.25, -0.5, 1.0).normalize();
    let rs = RasterScene::from_scene(&scene).unwrap();
    let map = rs.materials[0].normal_map.as_ref().unwrap();
    for uv in [
        Vec2::new(0.5, 0.5),
        Vec2::new(0.01, 0.97),
        Vec2::new(0.9, 0.1),
    ] {
        let n = map.bilinear_premultiplied(0, uv).truncate();
        assert!((n - n_t).length() < ROUNDING, "{n} at {uv}");
    }
    let want = lit(&scene, 0.5, (rotation() * n_t).into());
    for v in reds(&raster(&scene)) {
        assert!((v - want).abs() < ROUNDING, "{v} vs {want}");
    }
    // the slopes are told apart: flat, or u and v swapped, would be visibly off
    for wrong in [Vec3::Z, Vec3::new(n_t.y, n_t.x, n_t.z)] {
        assert!((want - lit(&scene, 0.5, (rotation() * wrong).into())).abs() > 0.05);
    }
    // a negative scale turns bumps into dents: the opposite tilt
    let dents = load(&quad_scene(
        d,
        "dents.toml",
        "type = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\nbump_map = \"ramp.png\"\nbump_scale = -1.023984375",
    ));
    let want = lit(
        &dents,
        0.5,
        (rotation() * Vec3::new(0.25, 0.5, 1.0).normalize()).into(),
    );
    for v in reds(&raster(&dents)) {
        assert!((v - want).abs() < ROUNDING, "{v} vs {want}");
    }
}

/// Camera at z = 5 looking down -z at planes z = 1 (near), z = 0 (far) and an
/// opaque emissive background at z = -1; lit by `[raster] ambient = 1` only,
/// so a textured Lambert surface shows I = k_amb = albedo x texture. `add`
/// adds the test's materials and shapes after the background's.
fn blend_scene(dir: &Path, name: &str, add: impl FnOnce(SceneBuilder) -> SceneBuilder) -> PathBuf {
    let background = SceneBuilder::camera([0.0, 0.0, 5.0], [0.0; 3], 40.0, [32, 8])
        .raster("ambient", [1.0; 3])
        .emitter("background", [0.2, 0.4, 0.8])
        .quad(
            [-20.0, -20.0, -1.0],
            [40.0, 0.0, 0.0],
            [0.0, 40.0, 0.0],
            "background",
        );
    add(background).write(dir, name)
}

/// [`blend_scene`] with one material "glass" (`body`) on a quad at z = 1
/// that fills the image.
fn glass_scene(dir: &Path, body: &str) -> Scene {
    load(&blend_scene(dir, "glass.toml", |b| {
        b.untyped("material").set("name", "glass").lines(body).quad(
            [-20.0, -20.0, 1.0],
            [40.0, 0.0, 0.0],
            [0.0, 40.0, 0.0],
            "glass",
        )
    }))
}

fn stored16(v: u16) -> f32 {
    v as f32 / 65535.0
}

#[test]
fn an_rgba_texture_blends_over_the_background_by_its_alpha() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // colour 40000 (sRGB) at alpha 32768 (0.500008)
    save_rgba16(&d.join("glass.png"), 4, 4, [40000, 40000, 40000, 32768]);
    for kind in [
        "type = \"lambert\"\nalbedo = [0.6, 0.6, 0.6]\nalbedo_texture",
        "type = \"phong\"\nkd = [0.6, 0.6, 0.6]\nks = [0, 0, 0]\nshininess = 1\nkd_texture",
    ] {
        let scene = glass_scene(d, &format!("{kind} = \"glass.png\""));
        let rs = RasterScene::from_scene(&scene).unwrap();
        assert!(rs.materials[1].is_transparent(), "{kind}");
        let a = stored16(32768);
        let src = 0.6 * srgb_to_linear(stored16(40000));
        let want = Vec3A::new(0.2, 0.4, 0.8) * (1.0 - a) + Vec3A::splat(src * a);
        let img = raster(&scene);
        for p in img.color.iter().chain(&img.raw) {
            assert!(
                (Vec3A::from_array(*p) - want).abs().max_element() < ROUNDING,
                "{p:?} vs {want}"
            );
        }
        // the path tracer ignores alpha: its diffuse colour is the texture's RGB
        let bsdf = scene.materials[1].bsdf_at(Vec2::splat(0.3));
        assert!((bsdf.diffuse() - Vec3A::splat(src)).abs().max_element() < 1e-6);
    }
}

#[test]
fn transparent_quads_blend_back_to_front_whatever_the_file_order() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // red at alpha 0.6 near (x in [-2, 0.5]), blue at alpha 0.3 far (x in [-0.5, 2])
    let (a_near, a_far) = (39321u16, 19661u16);
    save_rgba16(&d.join("red.png"), 2, 2, [65535, 0, 0, a_near]);
    save_rgba16(&d.join("blue.png"), 2, 2, [0, 0, 65535, a_far]);
    let textured = |b: SceneBuilder| {
        b.lambert("red", [1.0; 3])
            .set("albedo_texture", "red.png")
            .lambert("blue", [1.0; 3])
            .set("albedo_texture", "blue.png")
    };
    let near =
        |b: SceneBuilder| b.quad([-2.0, -5.0, 1.0], [2.5, 0.0, 0.0], [0.0, 10.0, 0.0], "red");
    let far =
        |b: SceneBuilder| b.quad([-0.5, -5.0, 0.0], [2.5, 0.0, 0.0], [0.0, 10.0, 0.0], "blue");
    let a = raster(&load(&blend_scene(d, "a.toml", |b| far(near(textured(b))))));
    let b = raster(&load(&blend_scene(d, "b.toml", |b| near(far(textured(b))))));
    assert_eq!(a.color, b.color, "file order must not matter");
    let scene = load(&d.join("a.toml"));
    let (an, af) = (stored16(a_near), stored16(a_far));
    let bg = Vec3A::new(0.2, 0.4, 0.8);
    let (red, blue) = (Vec3A::X, Vec3A::Z);
    let (mut both, mut near_only, mut far_only) = (0, 0, 0);
    for y in 0..a.height {
        for x in 0..a.width {
            // where the pixel centre's ray meets each plane; skip pixels whose
            // footprint (1 pixel at that depth) straddles an edge
            let dir = scene.camera.direction(x as f32 + 0.5, y as f32 + 0.5);
            let at = |z: f32| (z - 5.0) / dir.z * dir.x;
            let px = |z: f32| (5.0 - z) * 2.0 * 20f32.to_radians().tan() / 32.0;
            let (xn, xf) = (at(1.0), at(0.0));
            if [
                (xn, -2.0, 1.0),
                (xn, 0.5, 1.0),
                (xf, -0.5, 0.0),
                (xf, 2.0, 0.0),
            ]
            .iter()
            .any(|&(v, e, z)| (v - e).abs() < px(z))
            {
                continue;
            }
            let in_near = (-2.0..0.5).contains(&xn);
            let in_far = (-0.5..2.0).contains(&xf);
            let behind = if in_far {
                blue * af + bg * (1.0 - af)
            } else {
                bg
            };
            let want = if in_near {
                red * an + behind * (1.0 - an)
            } else {
                behind
            };
            let got = a.pixel(x, y);
            assert!(
                (got - want).abs().max_element() < ROUNDING,
                "({x}, {y}): {got} vs {want}"
            );
            match (in_near, in_far) {
                (true, true) => both += 1,
                (true, false) => near_only += 1,
                (false, true) => far_only += 1,
                _ => {}
            }
        }
    }
    assert!(
        both > 0 && near_only > 0 && far_only > 0,
        "{both} {near_only} {far_only}"
    );
    // drawing them in the wrong order would give another colour
    let over = blue * af + (red * an + bg * (1.0 - an)) * (1.0 - af);
    let right = red * an + (blue * af + bg * (1.0 - af)) * (1.0 - an);
    assert!((over - right).abs().max_element() > 0.05);
}

#[test]
fn alpha_textures_and_mtl_map_d_replace_the_alpha() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // a grey mask: alpha = its first channel, read linearly (not sRGB)
    image::GrayImage::from_pixel(4, 4, image::Luma([51]))
        .save(d.join("mask.png"))
        .unwrap();
    save_rgb8(&d.join("colour.png"), 4, 4, [255, 255, 255]);
    for body in [
        "albedo = [0.6, 0.6, 0.6]\nalbedo_texture = \"colour.png\"\nalpha_texture = \"mask.png\"",
        // without a colour texture the colour is the constant albedo
        "albedo = [0.6, 0.6, 0.6]\nalpha_texture = \"mask.png\"",
    ] {
        let scene = glass_scene(d, &format!("type = \"lambert\"\n{body}"));
        let want = Vec3A::new(0.2, 0.4, 0.8) * 0.8 + Vec3A::splat(0.6 * 0.2);
        let got = raster(&scene).pixel(16, 4);
        assert!(
            (got - want).abs().max_element() < ROUNDING,
            "{body}: {got} vs {want}"
        );
        // the path tracer's albedo is unchanged by the mask
        assert!(
            (scene.materials[1].bsdf_at(Vec2::ZERO).diffuse() - Vec3A::splat(0.6))
                .abs()
                .max_element()
                < 1e-6
        );
    }
    // OBJ/MTL: map_Kd's own alpha, and map_d
    save_rgba16(&d.join("rgba.png"), 2, 2, [65535, 65535, 65535, 16384]);
    let obj = "mtllib q.mtl\nv -20 -20 1\nv 20 -20 1\nv 20 20 1\nv -20 20 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    write_file(d, "q.obj", obj);
    for (mtl, alpha) in [
        (
            "newmtl m\nKd 0.6 0.6 0.6\nmap_Kd rgba.png\n",
            stored16(16384),
        ),
        (
            "newmtl m\nKd 0.6 0.6 0.6\nmap_Kd colour.png\nmap_d mask.png\n",
            0.2,
        ),
    ] {
        write_file(d, "q.mtl", mtl);
        let scene = load(&blend_scene(d, "obj.toml", |b| b.obj("q.obj", None)));
        let want = Vec3A::new(0.2, 0.4, 0.8) * (1.0 - alpha) + Vec3A::splat(0.6 * alpha);
        let got = raster(&scene).pixel(16, 4);
        assert!(
            (got - want).abs().max_element() < ROUNDING,
            "{mtl}: {got} vs {want}"
        );
    }
}

/// The error of loading a scene with one material `body` and the images of
/// the other tests; it must name the scene file, the material and `needles`.
fn load_error(dir: &Path, body: &str, needles: &[&str]) {
    let path = quad_scene(dir, "bad.toml", body);
    let e = format!("{:#}", load_scene(&path).unwrap_err());
    for n in [path.to_str().unwrap(), "material #1 \"m\""]
        .iter()
        .chain(needles)
    {
        assert!(e.contains(n), "error {e:?} does not name {n:?}");
    }
}

#[test]
fn bad_maps_are_errors_naming_the_scene_material_field_and_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let missing = d.join("nope.png");
    load_error(
        d,
        "type = \"lambert\"\nnormal_map = \"nope.png\"",
        &["normal_map", "not found", missing.to_str().unwrap()],
    );
    std::fs::write(d.join("garbage.png"), b"not a png").unwrap();
    let garbage = d.join("garbage.png");
    load_error(
        d,
        "type = \"phong\"\nks = [0.1, 0.1, 0.1]\nshininess = 5\nbump_map = \"garbage.png\"",
        &["bump_map", "cannot decode", garbage.to_str().unwrap()],
    );
    save_rgb8(&d.join("n.png"), 2, 2, [128, 128, 255]);
    load_error(
        d,
        "type = \"lambert\"\nnormal_map = \"n.png\"\nbump_map = \"n.png\"",
        &["either normal_map or bump_map"],
    );
    load_error(
        d,
        "type = \"lambert\"\nnormal_map = \"n.png\"\nbump_scale = 2",
        &["bump_scale", "without bump_map"],
    );
    load_error(d, "type = \"lambert\"\nbump_scale = 2", &["bump_scale"]);
    load_error(
        d,
        "type = \"lambert\"\nbump_map = \"n.png\"\nbump_scale = nan",
        &["bump_map", "bump_scale must be finite"],
    );
    save_rgb8(&d.join("one.png"), 1, 1, [0, 0, 0]);
    load_error(
        d,
        "type = \"lambert\"\nbump_map = \"one.png\"",
        &[
            "bump_map",
            "at least 2x2",
            d.join("one.png").to_str().unwrap(),
        ],
    );
    // a height map given as a normal map
    image::GrayImage::from_pixel(4, 4, image::Luma([90]))
        .save(d.join("h.png"))
        .unwrap();
    load_error(
        d,
        "type = \"lambert\"\nnormal_map = \"h.png\"",
        &["normal_map", "not a tangent-space normal", "texel (0, 0)"],
    );
    load_error(
        d,
        "type = \"lambert\"\nalbedo_texture = \"n.png\"\nalpha_texture = \"h.png\"",
        &[
            "alpha_texture",
            "same size",
            d.join("h.png").to_str().unwrap(),
        ],
    );
    load_error(
        d,
        "type = \"lambert\"\nalpha_texture = \"nope.png\"",
        &["alpha_texture", "not found", missing.to_str().unwrap()],
    );
}

#[test]
fn the_bundled_maps_scene_uses_every_kind_of_map() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/maps.toml");
    let mut scene = load(&path);
    scene.set_resolution(48, 36).unwrap();
    scene.raster.settings.supersampling = 1;
    let rs = RasterScene::from_scene(&scene).unwrap();
    let by_name = |n: &str| {
        let i = scene.materials.iter().position(|m| m.name == n).unwrap();
        &rs.materials[i]
    };
    assert!(by_name("bricks").normal_map.is_some(), "bump map");
    assert!(by_name("plate").normal_map.is_some(), "normal map");
    assert!(by_name("glass").is_transparent(), "alpha texture");
    let mapped = rasterize(&rs, &scene.camera, &no_environment, &DrawOptions::default());
    // without the maps the wall, the floor and the glass change
    let mut plain = rs.clone();
    for m in &mut plain.materials {
        m.normal_map = None;
        m.color_map = None;
    }
    let unmapped = rasterize(
        &plain,
        &scene.camera,
        &no_environment,
        &DrawOptions::default(),
    );
    let changed = mapped
        .color
        .iter()
        .zip(&unmapped.color)
        .filter(|(a, b)| {
            (Vec3A::from_array(**a) - Vec3A::from_array(**b))
                .abs()
                .max_element()
                > 0.02
        })
        .count();
    assert!(changed > mapped.color.len() / 4, "{changed} pixels changed");
}
