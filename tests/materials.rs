//! Phong-family and textured materials from scene files and MTL: fields,
//! energy checks, texture decoding and orientation, MTL map_Kd, and errors.

mod common;

use std::path::Path;

use common::SceneBuilder;
use common::scenes::{pixel, render_film, scene};
use glam::{Vec2, Vec3A};
use rendeq::bsdf::Bsdf;
use rendeq::bsdf::PhongModel;
use rendeq::color::srgb_to_linear;
use rendeq::scene::parse_scene;

/// The camera of the parse tests (nothing renders).
fn camera() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, 3.0], [0.0; 3], 40.0, [16, 16])
}

fn parse_err(text: &str, base: &Path) -> String {
    let e =
        parse_scene(text, &base.join("scene.toml"), base).expect_err("the scene must be rejected");
    format!("{e:#}")
}

/// A 2x2 sRGB PNG: top row red, green; bottom row blue, (200, 100, 50).
fn write_checker(path: &Path) {
    let px: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [200, 100, 50]];
    let bytes: Vec<u8> = px.iter().flatten().copied().collect();
    image::save_buffer(path, &bytes, 2, 2, image::ExtendedColorType::Rgb8).unwrap();
}

#[test]
fn phong_types_parse_with_their_fields() {
    let dir = tempfile::tempdir().unwrap();
    for (ty, model) in [
        ("phong", PhongModel::Phong),
        ("phong_classic", PhongModel::PhongClassic),
        ("blinn_phong", PhongModel::BlinnPhong),
        ("blinn_phong_classic", PhongModel::BlinnPhongClassic),
    ] {
        let text = camera()
            .material(ty, "m")
            .set("kd", [0.2, 0.3, 0.4])
            .set("ks", [0.5; 3])
            .set("shininess", 42.0)
            .text();
        let s = scene(&text, dir.path());
        let Bsdf::Phong(p) = s.materials[0].bsdf else {
            panic!("{ty}: not a Phong BSDF")
        };
        assert_eq!(p.model, model);
        assert_eq!(p.kd, Vec3A::new(0.2, 0.3, 0.4));
        assert_eq!(p.ks, Vec3A::splat(0.5));
        assert_eq!(p.exponent, 42.0);
    }
    // a typo is an error naming the field
    let e = parse_err(
        &camera()
            .material("phong", "m")
            .set("ks", [0.5; 3])
            .set("shinyness", 4.0)
            .text(),
        dir.path(),
    );
    assert!(e.contains("shinyness"), "{e}");
}

/// The classic models' lobes reflect more than ks: the check uses the real
/// largest directional albedo, kd + ks max a_s. blinn_phong_classic with
/// kd = ks = 0.5, n = 10 reflects 0.5 + 0.5 * 2.0617 = 1.53 at normal
/// incidence (kd + ks = 1 let it pass before), phong_classic with n = 1
/// reflects kd + pi ks; with n = 100 phong_classic's lobe reflects
/// 2 pi / 101 = 0.062, and kd = 0.9, ks = 0.5 conserves energy.
#[test]
fn classic_models_are_checked_with_their_real_albedo() {
    let dir = tempfile::tempdir().unwrap();
    let m = |ty: &str, kd: f32, ks: f32, n: f32| camera().phong(ty, "classic", kd, ks, n);
    let e = parse_err(&m("blinn_phong_classic", 0.5, 0.5, 10.0).text(), dir.path());
    assert!(
        e.contains("scene.toml")
            && e.contains("\"classic\"")
            && e.contains("blinn_phong_classic")
            && e.contains("1.5308")
            && e.contains("allow_energy_gain"),
        "{e}"
    );
    let e = parse_err(&m("phong_classic", 0.2, 0.3, 1.0).text(), dir.path());
    assert!(e.contains("1.1425") && e.contains("3.1416"), "{e}");
    m("blinn_phong_classic", 0.5, 0.5, 10.0)
        .set("allow_energy_gain", true)
        .scene(dir.path());
    m("phong_classic", 0.9, 0.5, 100.0).scene(dir.path());
}

#[test]
fn energy_gain_is_rejected_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let shiny = camera()
        .material("phong", "shiny")
        .set("kd", [0.6, 0.2, 0.2])
        .set("ks", [0.5; 3])
        .set("shininess", 10.0);
    let e = parse_err(&shiny.text(), dir.path());
    assert!(
        e.contains("scene.toml")
            && e.contains("\"shiny\"")
            && e.contains("kd + ks")
            && e.contains("allow_energy_gain"),
        "{e}"
    );
    shiny.set("allow_energy_gain", true).scene(dir.path());
    // exactly 1 per channel is fine
    camera()
        .phong("blinn_phong", "m", 0.5, 0.5, 10.0)
        .scene(dir.path());
    let e = parse_err(
        &camera()
            .material("phong", "m")
            .set("ks", [0.5; 3])
            .set("shininess", -1.0)
            .text(),
        dir.path(),
    );
    assert!(e.contains("shininess"), "{e}");
}

#[test]
fn textures_decode_srgb_and_follow_obj_uv() {
    let dir = tempfile::tempdir().unwrap();
    write_checker(&dir.path().join("checker.png"));
    let text = camera()
        .material("lambert", "tex")
        .set("albedo_texture", "checker.png")
        .material("phong", "half")
        .set("kd", [0.5; 3])
        .set("kd_texture", "checker.png")
        .set("ks", [0.4; 3])
        .set("shininess", 5.0)
        .text();
    let s = scene(&text, dir.path());
    let m = &s.materials[0];
    let lin = |c: u8| srgb_to_linear(c as f32 / 255.0);
    // uv (0, 0) is the bottom-left: the bottom-left texel is blue
    let at = |uv: Vec2| m.bsdf_at(uv).diffuse();
    assert!((at(Vec2::new(0.25, 0.25)) - Vec3A::Z).length() < 1e-6);
    assert!((at(Vec2::new(0.25, 0.75)) - Vec3A::X).length() < 1e-6);
    assert!((at(Vec2::new(0.75, 0.75)) - Vec3A::Y).length() < 1e-6);
    let c = at(Vec2::new(0.75, 0.25));
    assert!(
        (c - Vec3A::new(lin(200), lin(100), lin(50))).length() < 1e-6,
        "{c}"
    );
    // repeat wrapping and bilinear blending between texel centres
    assert!((at(Vec2::new(1.75, -0.75)) - c).length() < 1e-6);
    let mid = at(Vec2::new(0.5, 0.75));
    assert!((mid - Vec3A::new(0.5, 0.5, 0.0)).length() < 1e-6, "{mid}");
    // the Phong material multiplies the texture by kd
    let p = s.materials[1].bsdf_at(Vec2::new(0.25, 0.75));
    let Bsdf::Phong(p) = p else { panic!() };
    assert!((p.kd - Vec3A::new(0.5, 0.0, 0.0)).length() < 1e-6);
    assert_eq!(p.ks, Vec3A::splat(0.4));
}

#[test]
fn textured_quad_renders_its_texels_in_place() {
    // a quad filling the view, uv (0,0) at its bottom-left, under a constant
    // environment of radiance 1 at max_depth 2: each pixel shows its albedo
    let dir = tempfile::tempdir().unwrap();
    write_checker(&dir.path().join("checker.png"));
    let text = SceneBuilder::camera([0.0, 0.0, 2.0], [0.0; 3], 40.0, [16, 16])
        .spp_depth(64, 2)
        .material("lambert", "tex")
        .set("albedo_texture", "checker.png")
        .quad([-2.0, -2.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0], "tex")
        .constant_sky([1.0; 3])
        .text();
    let s = scene(&text, dir.path());
    let film = render_film(&s);
    // the view sees uv 0.32..0.68, inside one bilinear cell (between the texel
    // centres at 0.25 and 0.75), where albedo is bilinear in the film
    // coordinates; a box pixel's mean of a bilinear function is its value at
    // the pixel centre, so every pixel must equal the lookup there
    let half = 2.0 * 20f32.to_radians().tan();
    let m = &s.materials[0];
    let z = common::z_threshold(common::ALPHA, film.pixels.len() * 3);
    for y in 0..16u32 {
        for x in 0..16u32 {
            let wx = (2.0 * (x as f32 + 0.5) / 16.0 - 1.0) * half;
            let wy = (1.0 - 2.0 * (y as f32 + 0.5) / 16.0) * half;
            let uv = Vec2::new((wx + 2.0) / 4.0, (wy + 2.0) / 4.0);
            let expected = m.bsdf_at(uv).diffuse();
            let (mean, se) = pixel(&film, x, y);
            let dof = common::scenes::pixel_dof(&film, x, y);
            for c in 0..3 {
                assert!(
                    common::within(mean[c], expected[c] as f64, se[c], dof, z, 1e-4),
                    "pixel ({x}, {y}) channel {c}: {:.5} +- {:.5}, texture {:.5}",
                    mean[c],
                    se[c],
                    expected[c]
                );
            }
        }
    }
    // and the corners show the right texels: top-left red, top-right green, bottom-left blue
    let (tl, _) = pixel(&film, 0, 0);
    let (tr, _) = pixel(&film, 15, 0);
    let (bl, _) = pixel(&film, 0, 15);
    assert!(tl.x > tl.y && tl.x > tl.z, "top-left {tl}");
    assert!(tr.y > tr.x && tr.y > tr.z, "top-right {tr}");
    assert!(bl.z > bl.x && bl.z > bl.y, "bottom-left {bl}");
}

#[test]
fn missing_texture_names_scene_material_and_path() {
    let dir = tempfile::tempdir().unwrap();
    let e = parse_err(
        &camera()
            .material("lambert", "wood")
            .set("albedo_texture", "tex/wood.png")
            .text(),
        dir.path(),
    );
    assert!(
        e.contains("scene.toml")
            && e.contains("\"wood\"")
            && e.contains("albedo_texture")
            && e.contains("wood.png")
            && e.contains("not found"),
        "{e}"
    );
    let e = parse_err(
        &camera()
            .material("phong", "g")
            .set("ks", [0.1; 3])
            .set("shininess", 3.0)
            .set("kd_texture", "nope.jpg")
            .text(),
        dir.path(),
    );
    assert!(e.contains("kd_texture") && e.contains("nope.jpg"), "{e}");
    // a file that is not an image
    std::fs::write(dir.path().join("bad.png"), b"not a png").unwrap();
    let e = parse_err(
        &camera()
            .material("lambert", "b")
            .set("albedo_texture", "bad.png")
            .text(),
        dir.path(),
    );
    assert!(e.contains("bad.png") && e.contains("decode"), "{e}");
}

const QUAD_OBJ: &str = "mtllib mats/quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl painted\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";

fn obj_scene(dir: &Path, mtl: &str) -> Result<rendeq::scene::Scene, String> {
    std::fs::create_dir_all(dir.join("mats/tex")).unwrap();
    std::fs::write(dir.join("quad.obj"), QUAD_OBJ).unwrap();
    std::fs::write(dir.join("mats/quad.mtl"), mtl).unwrap();
    let text = camera().obj("quad.obj", None).text();
    parse_scene(&text, &dir.join("scene.toml"), dir).map_err(|e| format!("{e:#}"))
}

#[test]
fn mtl_maps_kd_ks_ns_and_map_kd() {
    let dir = tempfile::tempdir().unwrap();
    // the texture is relative to the MTL's directory (mats/), options stripped
    write_checker(&dir.path().join("mats/tex/checker.png").tap_mkdir());
    let s = obj_scene(
        dir.path(),
        "newmtl painted\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\nNs 25\nmap_Kd -blendu on -s 1 1 1 tex/checker.png\n",
    )
    .unwrap();
    let m = &s.materials[0];
    let Bsdf::Phong(p) = m.bsdf else {
        panic!("Ks > 0 must give a Phong material")
    };
    assert_eq!(p.model, PhongModel::Phong);
    assert_eq!((p.ks, p.exponent), (Vec3A::splat(0.3), 25.0));
    // map_Kd times Kd; the bottom-left texel is blue
    assert!(
        (m.bsdf_at(Vec2::new(0.25, 0.25)).diffuse() - Vec3A::new(0.0, 0.0, 0.5)).length() < 1e-6
    );

    // Ks = 0: Lambert with Kd
    let s = obj_scene(dir.path(), "newmtl painted\nKd 0.2 0.4 0.6\nKs 0 0 0\n").unwrap();
    assert_eq!(
        s.materials[0].bsdf,
        Bsdf::lambert(Vec3A::new(0.2, 0.4, 0.6))
    );

    // Kd + Ks > 1 is rejected, naming the MTL material
    let e = obj_scene(
        dir.path(),
        "newmtl painted\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\nNs 10\n",
    )
    .unwrap_err();
    assert!(e.contains("painted") && e.contains("Kd + Ks"), "{e}");
    // a missing map_Kd names the MTL material and the resolved path
    let e = obj_scene(
        dir.path(),
        "newmtl painted\nKd 1 1 1\nmap_Kd tex/missing.png\n",
    )
    .unwrap_err();
    assert!(
        e.contains("painted") && e.contains("map_Kd") && e.contains("mats/tex/missing.png"),
        "{e}"
    );
    // an option that would change the lookup is not silently ignored
    let e = obj_scene(
        dir.path(),
        "newmtl painted\nKd 1 1 1\nmap_Kd -o 0.5 0 0 tex/checker.png\n",
    )
    .unwrap_err();
    assert!(e.contains("-o"), "{e}");
}

trait TapMkdir {
    fn tap_mkdir(self) -> Self;
}

impl TapMkdir for std::path::PathBuf {
    /// Creates the parent directory and returns the path.
    fn tap_mkdir(self) -> Self {
        std::fs::create_dir_all(self.parent().unwrap()).unwrap();
        self
    }
}

/// `one_sided_scattering`: a Lambert patch under a quad light, seen from
/// above. Its front lit, one-sided and two-sided render the same bits;
/// turned over (seen and lit from behind), the one-sided patch is exactly
/// black where the two-sided one is lit.
#[test]
fn one_sided_scattering_is_black_from_behind_only() {
    let dir = tempfile::tempdir().unwrap();
    let patch = |one_sided: bool, flipped: bool| {
        let (u, v) = if flipped {
            ([4.0, 0.0, 0.0], [0.0, 0.0, 4.0])
        } else {
            ([0.0, 0.0, 4.0], [4.0, 0.0, 0.0])
        };
        let text = SceneBuilder::camera([0.0, 3.0, 0.01], [0.0, 0.0, 0.0], 30.0, [12, 12])
            .spp_depth(16, -1)
            .lambert("patch", [0.5, 0.5, 0.5])
            .set("one_sided_scattering", one_sided)
            .emitter("lamp", [2.0, 2.0, 2.0])
            .quad([-2.0, 0.0, -2.0], u, v, "patch")
            // beside the camera's view, shining down on the patch
            .quad([1.2, 1.0, -0.5], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], "lamp")
            .text();
        render_film(&scene(&text, dir.path()))
    };
    let (front_one, front_two) = (patch(true, false), patch(false, false));
    assert!(
        front_one.pixels == front_two.pixels,
        "the front scatters alike"
    );
    let (back_one, back_two) = (patch(true, true), patch(false, true));
    assert!(back_two.pixels.iter().all(|p| p.beauty.mean.x > 0.0));
    assert!(
        back_one
            .pixels
            .iter()
            .all(|p| p.beauty.mean == glam::DVec3::ZERO)
    );
}
