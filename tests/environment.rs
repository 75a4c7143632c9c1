//! Environment lighting end to end: file loading, lookup orientation (lat-long
//! and cubemap conventions, rotate_y), the environment furnace, the Phong
//! furnace against the quadrature albedo, and lat-long vs cubemap renders of
//! the same function.

mod common;

use std::path::Path;

use common::SceneBuilder;
use common::scenes::{pixel, pixel_dof, render_film, scene};
use glam::{DVec3, Vec2, Vec3, Vec3A};
use rendeq::bsdf::PhongModel;
use rendeq::bsdf::albedo::glossy_albedo;
use rendeq::image_io::write_exr;
use rendeq::light::environment::{
    EnvMap, Environment, cube_direction, cube_face_st, latlong_direction, latlong_uv,
};
use rendeq::texture::Texture;

const AXES: [Vec3A; 6] = [
    Vec3A::X,
    Vec3A::NEG_X,
    Vec3A::Y,
    Vec3A::NEG_Y,
    Vec3A::Z,
    Vec3A::NEG_Z,
];

/// A 32x16 lat-long map, black except a bright block around the texel where
/// the documented convention puts `d`.
fn latlong_block(d: Vec3A) -> Texture {
    let (w, h) = (32u32, 16u32);
    let uv = latlong_uv(d);
    let (ci, cj) = (uv.x * w as f32, uv.y * h as f32);
    let mut t = vec![Vec3::ZERO; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            // texel centre within 1.5 texels of the spot (u wraps)
            let mut di = (i as f32 + 0.5 - ci).abs();
            di = di.min(w as f32 - di);
            let dj = (j as f32 + 0.5 - cj).abs();
            if di < 1.5 && dj < 1.5 {
                t[(j * w + i) as usize] = Vec3::splat(10.0);
            }
        }
    }
    Texture::new(w, h, t).unwrap()
}

#[test]
fn latlong_block_appears_where_the_convention_says() {
    // the documented positions: -Z left edge, +X u = 0.25, +Z centre, -X u = 0.75, +Y top row
    let documented = [
        (Vec3A::NEG_Z, Vec2::new(0.0, 0.5)),
        (Vec3A::X, Vec2::new(0.25, 0.5)),
        (Vec3A::Z, Vec2::new(0.5, 0.5)),
        (Vec3A::NEG_X, Vec2::new(0.75, 0.5)),
    ];
    for (d, uv) in documented {
        assert!((latlong_uv(d) - uv).length() < 1e-6);
    }
    assert!(latlong_uv(Vec3A::Y).y < 1e-6 && latlong_uv(Vec3A::NEG_Y).y > 1.0 - 1e-6);
    for d in AXES {
        let env = Environment::new(EnvMap::LatLong(latlong_block(d)), 1.0, 0.0);
        for e in AXES {
            let l = env.lookup(e).x;
            if e == d {
                assert!(l > 5.0, "block for {d} not seen at {e}: {l}");
            } else {
                assert_eq!(l, 0.0, "block for {d} leaks to {e}");
            }
        }
    }
    // rotate_y = 90 turns +X into -Z (right-handed about +Y)
    let env = Environment::new(EnvMap::LatLong(latlong_block(Vec3A::X)), 1.0, 90.0);
    assert!(env.lookup(Vec3A::NEG_Z).x > 5.0);
    assert_eq!(env.lookup(Vec3A::X).x, 0.0);
}

/// Six black 8x8 faces with a bright 2x2 block at texels (col, row) of `face`.
fn cube_block(face: usize, col: u32, row: u32) -> Box<[Texture; 6]> {
    let w = 8u32;
    let faces: Vec<Texture> = (0..6)
        .map(|f| {
            let mut t = vec![Vec3::ZERO; (w * w) as usize];
            if f == face {
                for j in row..row + 2 {
                    for i in col..col + 2 {
                        t[(j * w + i) as usize] = Vec3::splat(10.0);
                    }
                }
            }
            Texture::new(w, w, t).unwrap()
        })
        .collect();
    Box::new(faces.try_into().unwrap())
}

#[test]
fn cubemap_block_appears_where_the_convention_says() {
    // a block at the centre of each face lights exactly that axis
    for (f, axis) in AXES.iter().enumerate() {
        let env = Environment::new(EnvMap::Cubemap(cube_block(f, 3, 3)), 1.0, 0.0);
        for e in AXES {
            let l = env.lookup(e).x;
            if e == *axis {
                assert!(l > 5.0, "face {f} centre not seen at {e}");
            } else {
                assert_eq!(l, 0.0, "face {f} leaks to {e}");
            }
        }
    }
    // OpenGL per-face orientation, checked at the centre of the top-right
    // quadrant (s = t... col 5-6, rows 1-2: s = 0.75, t = 0.25) of each face
    let expected = [
        Vec3A::new(1.0, 0.5, -0.5),  // +X: s -> -Z, t -> -Y
        Vec3A::new(-1.0, 0.5, 0.5),  // -X: s -> +Z, t -> -Y
        Vec3A::new(0.5, 1.0, -0.5),  // +Y: s -> +X, t -> +Z
        Vec3A::new(0.5, -1.0, 0.5),  // -Y: s -> +X, t -> -Z
        Vec3A::new(0.5, 0.5, 1.0),   // +Z: s -> +X, t -> -Y
        Vec3A::new(-0.5, 0.5, -1.0), // -Z: s -> -X, t -> -Y
    ];
    for (f, d) in expected.iter().enumerate() {
        let d = d.normalize();
        let (face, st) = cube_face_st(d);
        assert_eq!(face, f);
        assert!(
            (st - Vec2::new(0.75, 0.25)).length() < 1e-6,
            "face {f}: {st}"
        );
        let env = Environment::new(EnvMap::Cubemap(cube_block(f, 5, 1)), 1.0, 0.0);
        assert!(env.lookup(d).x > 5.0, "face {f}: block not at {d}");
        // mirrored in s: dark
        let (_, st2) = (f, Vec2::new(0.25, 0.25));
        assert_eq!(env.lookup(cube_direction(f, st2).normalize()).x, 0.0);
    }
}

/// A camera at the origin looking along +z, 16 x 16 pixels at 4 spp.
fn camera_at_origin() -> SceneBuilder {
    SceneBuilder::camera([0.0; 3], [0.0, 0.0, 1.0], 90.0, [16, 16])
        .table("camera", "up", [0.0, 1.0, 0.0])
        .spp_depth(4, -1)
}

fn write_rgb_exr(path: &Path, t: &Texture) {
    let ch = |c: usize| {
        t.texels
            .iter()
            .map(|p| p.to_array()[c])
            .collect::<Vec<f32>>()
    };
    write_exr(
        path,
        t.width,
        t.height,
        vec![
            ("R".into(), ch(0)),
            ("G".into(), ch(1)),
            ("B".into(), ch(2)),
        ],
        &[],
    )
    .unwrap();
}

fn write_png(path: &Path, t: &Texture) {
    let bytes: Vec<u8> = t
        .texels
        .iter()
        .flat_map(|p| {
            p.to_array()
                .map(|c| (rendeq::color::linear_to_srgb(c) * 255.0 + 0.5) as u8)
        })
        .collect();
    image::save_buffer(
        path,
        &bytes,
        t.width,
        t.height,
        image::ExtendedColorType::Rgb8,
    )
    .unwrap();
}

/// Which quadrant of a render is brightest: (right half?, bottom half?).
fn brightest_quadrant(film: &rendeq::film::Film) -> (bool, bool) {
    let (w, h) = (film.width, film.height);
    let mut sums = [[0.0f64; 2]; 2];
    for y in 0..h {
        for x in 0..w {
            sums[(y >= h / 2) as usize][(x >= w / 2) as usize] += pixel(film, x, y).0.x;
        }
    }
    let mut best = (false, false);
    let mut m = -1.0;
    for (by, row) in sums.iter().enumerate() {
        for (bx, s) in row.iter().enumerate() {
            if *s > m {
                m = *s;
                best = (bx == 1, by == 1);
            }
        }
    }
    best
}

#[test]
fn files_load_and_render_in_the_documented_orientation() {
    let dir = tempfile::tempdir().unwrap();
    // lat-long EXR: block at +X; a camera looking +X sees it in the centre
    write_rgb_exr(&dir.path().join("x.exr"), &latlong_block(Vec3A::X));
    let text = camera_at_origin()
        .table("camera", "look_at", [1.0, 0.0, 0.0])
        .latlong_sky("x.exr")
        .text();
    let film = render_film(&scene(&text, dir.path()));
    let centre = pixel(&film, 8, 8).0.x;
    assert!(centre > 5.0, "centre {centre}");
    assert_eq!(pixel(&film, 0, 0).0.x, 0.0);

    // the same map as Radiance .hdr
    let t = latlong_block(Vec3A::X);
    let rgb: Vec<image::Rgb<f32>> = t.texels.iter().map(|p| image::Rgb(p.to_array())).collect();
    let f = std::fs::File::create(dir.path().join("x.hdr")).unwrap();
    image::codecs::hdr::HdrEncoder::new(f)
        .encode(&rgb, t.width as usize, t.height as usize)
        .unwrap();
    let s = scene(&camera_at_origin().latlong_sky("x.hdr").text(), dir.path());
    let env = s.environment.as_ref().unwrap();
    assert!((env.lookup(Vec3A::X).x - 10.0).abs() < 0.1);

    // cubemap from six PNG files: block in the top-right quadrant of +Z, i.e. towards +X +Y.
    // A right-handed camera looking +Z has +X on its *left*: OpenGL cubemaps are
    // left-handed, so the block shows in the image's top-left quadrant.
    let faces = cube_block(4, 5, 1);
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    for (t, n) in faces.iter().zip(names) {
        let t = Texture::new(
            t.width,
            t.height,
            t.texels.iter().map(|p| p.min(Vec3::ONE)).collect(),
        )
        .unwrap();
        write_png(&dir.path().join(format!("{n}.png")), &t);
    }
    let text = camera_at_origin()
        .environment("cubemap")
        .set("files", names.map(|n| format!("{n}.png")))
        .text();
    let film = render_film(&scene(&text, dir.path()));
    assert_eq!(brightest_quadrant(&film), (false, false));
    let s = scene(&text, dir.path());
    let env = s.environment.as_ref().unwrap();
    assert!((env.lookup(Vec3A::new(0.5, 0.5, 1.0).normalize()).x - 1.0).abs() < 1e-3);
}

#[test]
fn bad_environment_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let err = |sky: SceneBuilder| {
        let text = sky.text();
        let e = rendeq::scene::parse_scene(&text, &dir.path().join("sky.toml"), dir.path())
            .expect_err("must fail");
        format!("{e:#}")
    };
    let sky = |ty: &str| camera_at_origin().environment(ty);
    let e = err(sky("latlong").set("file", "missing.exr"));
    assert!(
        e.contains("sky.toml") && e.contains("[environment]") && e.contains("missing.exr"),
        "{e}"
    );
    let e = err(sky("cubemap").set("files", ["a.png"]));
    assert!(e.contains("6 face images"), "{e}");
    let e = err(camera_at_origin().constant_sky([1.0; 3]).set("scale", -1.0));
    assert!(e.contains("scale"), "{e}");
    let e = err(camera_at_origin().constant_sky([1.0; 3]).set("rotate", 3));
    assert!(e.contains("rotate"), "{e}");
    // a non-square face
    write_png(
        &dir.path().join("wide.png"),
        &Texture::new(4, 2, vec![Vec3::ZERO; 8]).unwrap(),
    );
    let e = err(sky("cubemap").set("files", ["wide.png"; 6]));
    assert!(e.contains("square") && e.contains("+X"), "{e}");
}

/// The z-threshold for one check per pixel and channel of `film` (Sidak over
/// them all, at the suite's family-wise rate).
fn z_film(film: &rendeq::film::Film) -> f64 {
    common::z_threshold(common::ALPHA, film.pixels.len() * 3)
}

/// Pixel (x, y) must equal `expected` within `z` standard errors (the
/// caller's [`z_film`]) plus `tol` (a bound on the quadrature and
/// interpolation error of `expected`).
fn assert_pixel(
    film: &rendeq::film::Film,
    x: u32,
    y: u32,
    z: f64,
    expected: f64,
    tol: f64,
    what: &str,
) {
    let (m, se) = pixel(film, x, y);
    let dof = pixel_dof(film, x, y);
    for c in 0..3 {
        let (m, se) = (m[c], se[c]);
        assert!(
            common::within(m, expected, se, dof, z, tol),
            "{what}: pixel ({x}, {y}) channel {c} = {m:.5} +- {se:.5}, expected {expected:.5}"
        );
    }
}

/// A unit Lambert sphere (albedo `rho`) under a constant environment of
/// radiance 1, seen from z = 4 at `res` x `res` pixels, 64 spp, unlimited depth.
fn lambert_sphere_under_constant_sky(rho: f32, res: u32) -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, 4.0], [0.0; 3], 35.0, [res, res])
        .spp_depth(64, -1)
        .lambert("ball", [rho; 3])
        .sphere([0.0; 3], 1.0, "ball")
        .constant_sky([1.0; 3])
}

#[test]
fn environment_furnace() {
    // a Lambert sphere of albedo 1 under a constant environment of radiance 1:
    // every pixel is 1 (the sphere absorbs nothing), at unlimited depth
    let text = lambert_sphere_under_constant_sky(1.0, 24).text();
    let dir = tempfile::tempdir().unwrap();
    let film = render_film(&scene(&text, dir.path()));
    // every pixel, and the image mean with its standard error
    common::assert_film_equals(&film, Vec3A::ONE, 0.0, "furnace");
    // the sphere does cover pixels (the test would be empty otherwise)
    assert!(film.pixels[12 * 24 + 12].albedo.x > 0.99);
}

/// A white (albedo 1) Lambert sphere that fills the frame, under a uniform
/// lat-long map and a uniform cubemap of radiance 1, with light sampling
/// alone (the sampled map's densities are all the estimate divides by):
/// every pixel and the image mean must be 1. Each sample is 4 cos(theta)
/// or 0, so at 32 x 32 x 4096 samples the mean's standard error is 6e-4: a
/// density off by 0.5 % fails the mean at about 8 standard errors.
#[test]
fn latlong_and_cubemap_furnaces_with_light_sampling() {
    let dir = tempfile::tempdir().unwrap();
    write_rgb_exr(
        &dir.path().join("white.exr"),
        &Texture::new(64, 32, vec![Vec3::ONE; 64 * 32]).unwrap(),
    );
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    for n in names {
        write_rgb_exr(
            &dir.path().join(format!("{n}.exr")),
            &Texture::new(16, 16, vec![Vec3::ONE; 256]).unwrap(),
        );
    }
    let body = lambert_sphere_under_constant_sky(1.0, 32)
        .table("camera", "position", [0.0, 0.2, 2.0])
        .table("camera", "fov", 30.0)
        .render("spp", 4096);
    for (what, sky) in [
        (
            "lat-long",
            body.clone().latlong_sky("white.exr").set("rotate_y", 17.0),
        ),
        (
            "cubemap",
            body.clone()
                .environment("cubemap")
                .set("files", names.map(|n| format!("{n}.exr"))),
        ),
    ] {
        let s = sky.scene(dir.path());
        assert!(s.environment.is_some());
        let film = common::render_with(&s, rendeq::settings::Strategy::Nee, Some(2));
        assert!(
            film.pixels.iter().all(|p| p.albedo.x == 1.0),
            "the sphere fills the frame"
        );
        common::assert_film_equals(
            &film,
            Vec3A::ONE,
            0.0,
            &format!("{what} furnace, light sampling"),
        );
    }
}

#[test]
fn phong_furnace_matches_directional_albedo() {
    // camera on +Z looking at a unit sphere; pixel (x, y) sees the sphere at
    // view angles that the sub-pixel grid below samples analytically
    let (res, fov) = (24u32, 35.0f32);
    let cam_z = 4.0f64;
    let tan_half = (fov.to_radians() as f64 / 2.0).tan();
    for (kd, ks) in [(0.0f32, 1.0f32), (0.5, 0.5)] {
        for n in [1.0f32, 10.0, 100.0] {
            // the albedo kd + ks a_s (the lobe's formula integrated in f64,
            // bsdf::albedo, checked against eval in bsdf_sampling.rs) on a
            // table in cos(theta_o), interpolated linearly (error < 2e-5)
            let k = 256;
            let table: Vec<f64> = (0..=k)
                .map(|i| {
                    let a_s = glossy_albedo(PhongModel::Phong, n as f64, i as f64 / k as f64, 1024);
                    kd as f64 + ks as f64 * a_s
                })
                .collect();
            assert!(table.iter().all(|&a| a <= 1.0 + 1e-6), "albedo above 1");
            let a_of = |c: f64| {
                let x = c.clamp(0.0, 1.0) * k as f64;
                let i = (x as usize).min(k - 1);
                table[i] + (table[i + 1] - table[i]) * (x - i as f64)
            };
            let text = SceneBuilder::camera([0.0, 0.0, cam_z as f32], [0.0; 3], fov, [res, res])
                .spp_depth(128, -1)
                .phong("phong", "glossy", kd, ks, n)
                .sphere([0.0; 3], 1.0, "glossy")
                .constant_sky([1.0; 3])
                .text();
            let dir = tempfile::tempdir().unwrap();
            let film = render_film(&scene(&text, dir.path()));
            let z = z_film(&film);
            let mut tested = 0;
            let (mut sum_diff, mut sum_var) = (0.0f64, 0.0f64);
            for y in 0..res {
                for x in 0..res {
                    // mean albedo over a 6x6 sub-pixel grid; skip silhouette pixels
                    let mut sum = 0.0;
                    let mut all_hit = true;
                    for sy in 0..6 {
                        for sx in 0..6 {
                            let fx = x as f64 + (sx as f64 + 0.5) / 6.0;
                            let fy = y as f64 + (sy as f64 + 0.5) / 6.0;
                            let d = DVec3::new(
                                (2.0 * fx / res as f64 - 1.0) * tan_half,
                                (1.0 - 2.0 * fy / res as f64) * tan_half,
                                -1.0,
                            )
                            .normalize();
                            let o = DVec3::new(0.0, 0.0, cam_z);
                            let b = o.dot(d);
                            let disc = b * b - (o.length_squared() - 1.0);
                            if disc <= 0.0 {
                                all_hit = false;
                                continue;
                            }
                            let p = o + d * (-b - disc.sqrt());
                            sum += a_of(p.normalize().dot(-d));
                        }
                    }
                    if !all_hit {
                        continue;
                    }
                    let expected = sum / 36.0;
                    assert_pixel(
                        &film,
                        x,
                        y,
                        z,
                        expected,
                        1e-4,
                        &format!("phong furnace kd {kd} ks {ks} n {n}"),
                    );
                    let (m, se) = pixel(&film, x, y);
                    let dof = pixel_dof(&film, x, y);
                    assert!(
                        (0..3)
                            .all(|c| m[c] <= 1.0 || common::within(m[c], 1.0, se[c], dof, z, 0.0)),
                        "above 1"
                    );
                    sum_diff += m.x - expected;
                    sum_var += se.x * se.x;
                    tested += 1;
                }
            }
            assert!(tested > 200, "only {tested} interior pixels");
            // the mean over the tested pixels, whose standard error is some
            // 20 times smaller than a pixel's, against the mean expectation
            let (diff, se) = (sum_diff / tested as f64, sum_var.sqrt() / tested as f64);
            let z_mean = common::z_threshold(common::ALPHA, 6);
            assert!(
                diff.abs() <= z_mean * se + 1e-4,
                "phong furnace kd {kd} ks {ks} n {n}: mean - expected = {diff:.2e} +- {se:.2e}"
            );
        }
    }
}

/// The Phong family on a plane whose vertex normals all lean 20 degrees off
/// its geometric normal, under a uniform lat-long sky of 1, seen along one
/// direction (a 0.1 degree field of view from 10 m). Every pixel and the
/// image mean equal the albedo over the directions the geometry lets light
/// come from: the integral of f cos(theta_i), in the shading frame, over the
/// shading hemisphere above the geometric plane (by quadrature of `eval`,
/// on a grid about the mirror direction, its error bounded by a second
/// resolution). The lobe's tilted frame, the cut by the geometric plane and
/// the environment's densities all enter; MIS for the four models, light
/// sampling alone and BSDF sampling alone for normalized Phong. The image
/// mean's standard error is 0.07 % (0.3 % with light sampling alone).
#[test]
fn phong_family_furnaces_with_vertex_normals() {
    use rendeq::settings::Strategy;
    let dir = tempfile::tempdir().unwrap();
    write_rgb_exr(
        &dir.path().join("white.exr"),
        &Texture::new(64, 32, vec![Vec3::ONE; 64 * 32]).unwrap(),
    );
    let tilt = 20f32.to_radians();
    let ns = Vec3A::new(-tilt.sin(), tilt.cos(), 0.0);
    let mut obj = String::new();
    for (x, z) in [(-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (-20.0, 20.0)] {
        obj += &format!("v {x} 0 {z}\nvn {} {} 0\n", ns.x, ns.y);
    }
    // wound so that the geometric normal is +Y
    obj += "f 1//1 3//3 2//2\nf 1//1 4//4 3//3\n";
    std::fs::write(dir.path().join("plane.obj"), obj).unwrap();
    let wo = Vec3A::new(0.5, 0.8, 0.33).normalize();
    let cam = wo * 10.0;
    let frame = rendeq::frame::Frame::from_normal(ns);
    for (ty, kd, ks, n, strategies) in [
        (
            "phong",
            0.3,
            0.6,
            10.0,
            &[Strategy::Mis, Strategy::Nee, Strategy::Bsdf][..],
        ),
        ("blinn_phong", 0.3, 0.6, 30.0, &[Strategy::Mis][..]),
        ("phong_classic", 0.3, 0.5, 10.0, &[Strategy::Mis][..]),
        ("blinn_phong_classic", 0.2, 0.5, 30.0, &[Strategy::Mis][..]),
    ] {
        let text = SceneBuilder::camera(cam.to_array(), [0.0; 3], 0.1, [8, 8])
            .spp_depth(8192, -1)
            .phong(ty, "glossy", kd as f32, ks as f32, n as f32)
            .obj("plane.obj", Some("glossy"))
            .latlong_sky("white.exr")
            .text();
        let s = scene(&text, dir.path());
        let bsdf = s.materials[0].bsdf;
        let wo_local = frame.to_local(wo);
        let expected = |res: usize| {
            let axis = Vec3A::new(-wo_local.x, -wo_local.y, wo_local.z);
            let grid = common::chi2::SphereGrid {
                res_theta: res,
                res_phi: res / 2,
                ..common::chi2::SphereGrid::about(axis, 2.0)
            };
            grid.integrate(4, &|wi| {
                // light comes only from above the geometric plane
                if frame.to_world(wi).y <= 0.0 {
                    return 0.0;
                }
                (bsdf.eval(wo_local, wi).x * wi.z.max(0.0)) as f64
            })
        };
        let (fine, coarse) = (expected(320), expected(160));
        let err = 2.0 * (fine - coarse).abs() + 1e-5;
        for &strategy in strategies {
            let film = common::render_with(&s, strategy, Some(2));
            common::assert_film_equals(
                &film,
                Vec3A::splat(fine as f32),
                err / fine,
                &format!("{ty} with leaning vertex normals, {strategy:?}"),
            );
        }
    }
}

/// A smooth sky: a gradient, a horizon band and a soft sun.
fn sky(d: Vec3A) -> Vec3 {
    let sun = Vec3A::new(-0.4, 0.5, 0.77).normalize();
    let s = 3.0 * d.dot(sun).max(0.0).powi(4);
    Vec3::new(
        0.6 + 0.3 * d.y + s,
        0.7 + 0.2 * d.x + s,
        0.8 + 0.1 * d.z + 0.5 * s,
    )
}

#[test]
fn latlong_and_cubemap_of_one_function_render_alike() {
    let (w, h) = (256u32, 128u32);
    let mut ll = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            ll.push(sky(latlong_direction(uv)));
        }
    }
    let c = 64u32;
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    let dir = tempfile::tempdir().unwrap();
    write_rgb_exr(
        &dir.path().join("sky.exr"),
        &Texture::new(w, h, ll).unwrap(),
    );
    for (f, name) in names.iter().enumerate() {
        let mut t = Vec::new();
        for j in 0..c {
            for i in 0..c {
                let st = Vec2::new((i as f32 + 0.5) / c as f32, (j as f32 + 0.5) / c as f32);
                t.push(sky(cube_direction(f, st).normalize()));
            }
        }
        write_rgb_exr(
            &dir.path().join(format!("{name}.exr")),
            &Texture::new(c, c, t).unwrap(),
        );
    }
    let body = SceneBuilder::camera([0.0, 0.5, 4.0], [0.0; 3], 50.0, [24, 24])
        .spp_depth(64, -1)
        .lambert("matte", [0.8, 0.6, 0.4])
        .phong("phong", "glossy", 0.2, 0.7, 30.0)
        .sphere([-1.05, 0.0, 0.0], 1.0, "matte")
        .sphere([1.05, 0.0, 0.0], 1.0, "glossy");
    let a = render_film(
        &body
            .clone()
            .latlong_sky("sky.exr")
            .set("rotate_y", 40.0)
            .scene(dir.path()),
    );
    let b = render_film(
        &body
            .environment("cubemap")
            .set("files", names.map(|n| format!("{n}.exr")))
            .set("rotate_y", 40.0)
            .scene(dir.path()),
    );
    // 1e-3: both maps interpolate the same smooth function bilinearly
    common::assert_films_agree(&a, &b, 1e-3, 1, "latlong vs cubemap");
}

#[test]
fn escaped_rays_are_light_vertices_in_the_decomposition() {
    // a convex Lambert sphere (albedo 0.5) under a constant environment of 1:
    // background pixels are all `emitted` (the camera ray escapes: light vertex
    // 1), sphere pixels all `direct` (0.5; one bounce, then the escaped ray is
    // light vertex 2), and nothing is `indirect` (the sphere never sees itself)
    let text = lambert_sphere_under_constant_sky(0.5, 16);
    let dir = tempfile::tempdir().unwrap();
    let film = render_film(&text.scene(dir.path()));
    let corner = film.layer(0);
    assert_eq!(corner.emitted.mean, DVec3::ONE);
    assert_eq!(corner.direct.mean + corner.indirect.mean, DVec3::ZERO);
    let centre = film.layer(8 * 16 + 8);
    assert_eq!(centre.emitted.mean, DVec3::ZERO);
    assert_eq!(centre.indirect.mean, DVec3::ZERO);
    let se = centre.direct.variance.x.sqrt();
    let z = common::z_threshold(common::ALPHA, 1);
    assert!(common::within(
        centre.direct.mean.x,
        0.5,
        se,
        centre.direct.dof,
        z,
        1e-6
    ));
    // with max_depth 1 only the escaped camera rays remain
    let film = render_film(&text.render("max_depth", 1).scene(dir.path()));
    assert_eq!(film.pixels[8 * 16 + 8].beauty.mean, DVec3::ZERO);
    assert_eq!(film.pixels[0].beauty.mean, DVec3::ONE);
}

#[test]
fn light_bsdf_and_mis_strategies_agree_under_an_environment() {
    // three unbiased estimators of the same image: their per-pixel means must
    // agree within the combined standard error (escaped-ray MIS weights, the
    // environment's pdf and its selection probability all enter here)
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (64u32, 32u32);
    let mut t = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let d = latlong_direction(uv);
            // smooth, so that the BSDF-only estimator's variance is moderate
            // and its standard error estimate is trustworthy at 256 spp
            let sun = 2.0
                * d.dot(Vec3A::new(0.5, 0.7, 0.5).normalize())
                    .max(0.0)
                    .powi(2);
            t.push(Vec3::new(0.2 + sun, 0.3 + sun, 0.5 * d.y.max(0.0) + sun));
        }
    }
    write_rgb_exr(&dir.path().join("sky.exr"), &Texture::new(w, h, t).unwrap());
    let s = SceneBuilder::camera([0.0, 0.5, 4.0], [0.0; 3], 40.0, [12, 12])
        .spp_depth(256, 3)
        .phong("phong", "glossy", 0.3, 0.6, 5.0)
        .emitter("lamp", [2.0; 3])
        .sphere([0.0; 3], 1.0, "glossy")
        .sphere([-1.8, 1.5, 1.0], 0.5, "lamp")
        .latlong_sky("sky.exr")
        .scene(dir.path());
    let film = |strategy| {
        let mut s = s.clone();
        s.render.strategy = strategy;
        let opts = rendeq::render::RenderOptions {
            threads: Some(2),
            ..Default::default()
        };
        rendeq::render::path_trace_scene(&s, &opts).unwrap().0
    };
    use rendeq::settings::Strategy;
    let mis = film(Strategy::Mis);
    for (name, other) in [("nee", film(Strategy::Nee)), ("bsdf", film(Strategy::Bsdf))] {
        // two strategies against MIS
        common::assert_films_agree(&mis, &other, 0.0, 2, &format!("mis vs {name}"));
    }
}

/// Per-block means (`block` x `block` pixels) of `film` with their standard
/// errors, from the pixels' own (independent pixels: variances add).
fn block_means(film: &rendeq::film::Film, block: u32) -> Vec<(DVec3, DVec3)> {
    let mut out = Vec::new();
    for by in (0..film.height).step_by(block as usize) {
        for bx in (0..film.width).step_by(block as usize) {
            let (mut m, mut v) = (DVec3::ZERO, DVec3::ZERO);
            for y in by..by + block {
                for x in bx..bx + block {
                    let (pm, pse) = pixel(film, x, y);
                    m += pm;
                    v += pse * pse;
                }
            }
            let n = (block * block) as f64;
            out.push((m / n, (v / (n * n)).map(f64::sqrt)));
        }
    }
    out
}

/// A sun over a dim sky, reflected by a sharp Phong lobe (n = 200, about 5
/// degrees wide, a few texels of the map): light sampling alone, which draws
/// texels from the environment's distribution, and BSDF sampling alone, which
/// never does, must agree block by block and in the image mean. A texel
/// drawn at another frequency than the pmf the estimator divides by, or put
/// elsewhere than the texel the pdf is read from, shows here. (The 24-bit
/// draw's error, up to 1 % in the frequency of texels of 83 float steps,
/// would need some 1e10 light samples in such a texel to show above the noise:
/// the exact count in `distribution.rs` is its test.)
#[test]
fn light_and_bsdf_sampling_agree_on_a_sun_seen_in_a_sharp_lobe() {
    let (w, h) = (512u32, 256u32);
    let sun = latlong_uv(Vec3A::new(0.3, 0.8, -0.5).normalize());
    let (si, sj) = ((sun.x * w as f32) as u32, (sun.y * h as f32) as u32);
    let mut t = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let d = latlong_direction(Vec2::new(
                (i as f32 + 0.5) / w as f32,
                (j as f32 + 0.5) / h as f32,
            ));
            let sky = Vec3::new(0.5 + 0.5 * d.y.max(0.0), 0.7, 1.0 - 0.3 * d.y.abs());
            let in_sun = i.abs_diff(si) <= 1 && j.abs_diff(sj) <= 1;
            t.push(if in_sun { Vec3::splat(300.0) } else { sky });
        }
    }
    let dir = tempfile::tempdir().unwrap();
    write_rgb_exr(&dir.path().join("sun.exr"), &Texture::new(w, h, t).unwrap());
    // the camera looks down at the plane, whose mirror directions sweep over the sun
    let text = SceneBuilder::camera([0.0, 1.2, 2.2], [0.45, 0.0, 1.45], 45.0, [32, 32])
        .spp_depth(1, 2)
        .phong("phong", "glossy", 0.0, 0.9, 200.0)
        .quad(
            [-5.0, 0.0, 5.0],
            [10.0, 0.0, 0.0],
            [0.0, 0.0, -10.0],
            "glossy",
        )
        .latlong_sky("sun.exr")
        .text();
    let film = |strategy, spp| {
        let mut s = scene(&text, dir.path());
        s.render.spp = spp;
        s.render.strategy = strategy;
        let opts = rendeq::render::RenderOptions {
            threads: Some(2),
            ..Default::default()
        };
        rendeq::render::path_trace_scene(&s, &opts).unwrap().0
    };
    use rendeq::settings::Strategy;
    // light samples mostly miss so sharp a lobe: four times the samples (the
    // blocks' standard errors are then 2 to 4 % for both)
    let (nee, bsdf) = (film(Strategy::Nee, 2048), film(Strategy::Bsdf, 512));
    let (a, b) = (block_means(&nee, 8), block_means(&bsdf, 8));
    // half the false-alarm rate to the blocks, half to the mean
    let z = common::z_threshold(common::ALPHA / 2.0, a.len() * 3);
    let mut sun_blocks = 0;
    for (k, ((ma, sa), (mb, sb))) in a.iter().zip(&b).enumerate() {
        sun_blocks += (mb.x > 1.5) as u32;
        for c in 0..3 {
            let se = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
            assert!(
                (ma[c] - mb[c]).abs() <= z * se,
                "block {k} channel {c}: nee {:.4} +- {:.4}, bsdf {:.4} +- {:.4}",
                ma[c],
                sa[c],
                mb[c],
                sb[c]
            );
        }
    }
    assert!(sun_blocks >= 2, "the sun is seen in {sun_blocks} blocks");
    let ((ma, sa), (mb, sb)) = (
        common::image_mean_and_se(&nee),
        common::image_mean_and_se(&bsdf),
    );
    let z_mean = common::z_threshold(common::ALPHA / 2.0, 3);
    for c in 0..3 {
        let se = (sa[c] * sa[c] + sb[c] * sb[c]).sqrt();
        assert!(
            (ma[c] - mb[c]).abs() <= z_mean * se,
            "image mean channel {c}: nee {} +- {}, bsdf {} +- {}",
            ma[c],
            sa[c],
            mb[c],
            sb[c]
        );
    }
}

/// A small map of random-looking positive texels with one bright texel and a
/// black one: what the lookup returns varies across every cell.
fn speckled(w: u32, h: u32, salt: u32) -> Texture {
    let texels = (0..w * h)
        .map(|k| {
            let x = (k.wrapping_mul(2654435761) ^ salt) % 1000;
            let base = 0.05 + x as f32 / 1000.0;
            match k {
                5 => Vec3::splat(200.0),
                9 => Vec3::ZERO,
                _ => Vec3::new(base, 0.5 * base, 2.0 * base),
            }
        })
        .collect();
    Texture::new(w, h, texels).unwrap()
}

/// The density is the luminance of what the lookup returns times the
/// Jacobian of the parameterization (sin θ for lat-long, d ω / (ds dt) for a
/// cube face), up to one normalizing constant, exactly so at the texel
/// centres, where a bilinear density equals its node values. Per solid angle
/// the Jacobian cancels: pdf / luminance is the same at every centre. The
/// earlier density (the 3 × 3 neighbourhood maximum per texel, constant
/// inside it) fails this by the factor between a texel and its brightest
/// neighbour.
#[test]
fn the_sampling_density_is_the_lookup_times_the_jacobian() {
    let (w, h) = (12u32, 6u32);
    let latlong = Environment::new(EnvMap::LatLong(speckled(w, h, 7)), 1.0, 0.0);
    let latlong_centres: Vec<Vec3A> = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            latlong_direction(Vec2::new(
                (i as f32 + 0.5) / w as f32,
                (j as f32 + 0.5) / h as f32,
            ))
        })
        .collect();
    let n = 4u32;
    let faces: Vec<Texture> = (0..6).map(|f| speckled(n, n, f)).collect();
    let cube = Environment::new(
        EnvMap::Cubemap(Box::new(faces.try_into().unwrap())),
        1.0,
        0.0,
    );
    let cube_centres: Vec<Vec3A> = (0..6 * n * n)
        .map(|k| {
            let (f, i, j) = ((k / (n * n)) as usize, k % n, (k / n) % n);
            let st = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            cube_direction(f, st).normalize()
        })
        .collect();
    for (name, env, centres) in [
        ("lat-long", latlong, latlong_centres),
        ("cubemap", cube, cube_centres),
    ] {
        let mut lit = 0;
        let mut first = None;
        for (k, &d) in centres.iter().enumerate() {
            let l = rendeq::color::luminance(env.lookup(d)) as f64;
            let pdf = env.pdf(d) as f64;
            if l < 1e-3 {
                continue; // the black texel (its lookup picks up 1e-7 of a neighbour)
            }
            lit += 1;
            let r = pdf / l;
            let r0 = *first.get_or_insert(r);
            assert!(
                (r / r0 - 1.0).abs() < 1e-4,
                "{name}: centre {k}: pdf / luminance {r}, at the first lit centre {r0}"
            );
        }
        assert!(lit + 1 >= centres.len() / 6, "{name}: {lit} lit centres");
    }
}

/// Every direction drawn from a map with one lit texel on black sees
/// radiance: the density has the lookup's support (a tent two texels wide
/// about the texel's centre), where the 3 × 3 maximum put 5/9 of its samples
/// on black.
#[test]
fn samples_of_one_lit_texel_all_see_its_light() {
    let (w, h) = (16u32, 8u32);
    let mut texels = vec![Vec3::ZERO; (w * h) as usize];
    texels[(3 * w + 5) as usize] = Vec3::splat(1.0);
    let env = Environment::new(
        EnvMap::LatLong(Texture::new(w, h, texels).unwrap()),
        1.0,
        0.0,
    );
    // the density's largest value, at the lit texel's centre
    let peak = env.pdf(latlong_direction(Vec2::new(5.5 / w as f32, 3.5 / h as f32)));
    let mut black = 0;
    let n = 20_000u32;
    for k in 0..n {
        let u = [
            k.wrapping_mul(2654435761),
            k.wrapping_mul(0x9e3779b9).rotate_left(13) ^ 0x5bd1e995,
        ];
        let s = env.sample(u).expect("a lit map is sampled");
        if s.li == Vec3A::ZERO {
            black += 1;
        }
        // every sample's density is the density at its direction, up to the
        // f32 round trip direction -> (u, v): 1e-5 of the peak covers it (at
        // the tent's foot, where the density is 1e-5 of the peak, that is a
        // relative 1e-2; near the peak 1e-5)
        let p = env.pdf(s.wi);
        assert!(
            (s.pdf - p).abs() <= 1e-5 * peak,
            "sample {k}: pdf {} vs pdf(wi) {p} (peak {peak}), li {}",
            s.pdf,
            s.li
        );
    }
    assert_eq!(black, 0, "{black} of {n} samples on black");
}
