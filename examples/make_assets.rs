//! Regenerates the small assets the example scenes ship with:
//!
//! - `scenes/env/sky.exr`: a 128x64 lat-long HDR sky (float RGB), made from
//!   [`sky`] below: a blue gradient, a warm haze at the horizon, a sun of
//!   radiance 600 and 2.5 degrees radius at azimuth/elevation given by `SUN`,
//!   and a dim brown ground;
//! - `scenes/env/cube/{px,nx,py,ny,pz,nz}.exr`: the same function as a
//!   32x32-per-face OpenGL cubemap;
//! - `scenes/textured/grid.png`: a 64x64 sRGB texture whose quadrants are red
//!   (top-left), green (top-right), blue (bottom-left) and yellow
//!   (bottom-right), with a white grid, so orientation is visible;
//! - `scenes/textured/cube.obj` + `cube.mtl`: a unit cube with per-face uvs
//!   whose MTL uses `map_Kd grid.png`.
//!
//! Each texel holds the function's value at the texel centre (point sampled).
//! Run: `cargo run --release --example make_assets`.

use std::path::Path;

use glam::{Vec2, Vec3, Vec3A};
use rendeq::environment::{cube_direction, latlong_direction};
use rendeq::output::write_exr;

/// Unit direction towards the sun.
fn sun_dir() -> Vec3A {
    let (az, el) = (35f32.to_radians(), 25f32.to_radians());
    // azimuth measured from -Z towards +X (the lat-long u direction)
    Vec3A::new(az.sin() * el.cos(), el.sin(), -az.cos() * el.cos())
}

/// The sky's radiance along unit direction d (linear RGB).
fn sky(d: Vec3A) -> Vec3 {
    let sun_cos = 2.5f32.to_radians().cos();
    if d.dot(sun_dir()) >= sun_cos {
        return Vec3::new(600.0, 560.0, 500.0);
    }
    if d.y < 0.0 {
        // ground: dim, darker straight down
        let t = (-d.y).min(1.0);
        return Vec3::new(0.16, 0.12, 0.08) * (1.0 - 0.5 * t);
    }
    let zenith = Vec3::new(0.15, 0.3, 0.8);
    let horizon = Vec3::new(0.9, 0.8, 0.65);
    let t = d.y.powf(0.4);
    let glow = 2.0 * d.dot(sun_dir()).max(0.0).powi(32);
    horizon * (1.0 - t) + zenith * t + Vec3::new(1.0, 0.8, 0.5) * glow
}

fn write_rgb(path: &Path, w: u32, h: u32, px: &[Vec3]) {
    let ch = |c: usize| px.iter().map(|p| p.to_array()[c]).collect::<Vec<f32>>();
    write_exr(
        path,
        w,
        h,
        vec![
            ("R".into(), ch(0)),
            ("G".into(), ch(1)),
            ("B".into(), ch(2)),
        ],
    )
    .expect("write EXR");
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    std::fs::create_dir_all(root.join("env/cube")).unwrap();
    std::fs::create_dir_all(root.join("textured")).unwrap();

    let (w, h) = (128u32, 64u32);
    let mut px = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            px.push(sky(latlong_direction(uv)));
        }
    }
    write_rgb(&root.join("env/sky.exr"), w, h, &px);

    let c = 32u32;
    for (f, name) in ["px", "nx", "py", "ny", "pz", "nz"].iter().enumerate() {
        let mut px = Vec::new();
        for j in 0..c {
            for i in 0..c {
                let st = Vec2::new((i as f32 + 0.5) / c as f32, (j as f32 + 0.5) / c as f32);
                px.push(sky(cube_direction(f, st).normalize()));
            }
        }
        write_rgb(&root.join(format!("env/cube/{name}.exr")), c, c, &px);
    }

    let t = 64u32;
    let mut bytes = Vec::new();
    for y in 0..t {
        for x in 0..t {
            let q = [
                [[220, 40, 40], [40, 180, 60]],
                [[40, 70, 220], [230, 200, 40]],
            ];
            let mut rgb: [u8; 3] = q[(y >= t / 2) as usize][(x >= t / 2) as usize];
            if x % 8 == 0 || y % 8 == 0 {
                rgb = [235, 235, 235];
            }
            bytes.extend_from_slice(&rgb);
        }
    }
    image::save_buffer(
        root.join("textured/grid.png"),
        &bytes,
        t,
        t,
        image::ExtendedColorType::Rgb8,
    )
    .unwrap();

    // a unit cube centred at the origin, each face mapped to the full texture
    // with the texture upright when seen from outside (v up = +Y on the sides)
    let mut obj = String::from(
        "# unit cube with per-face uvs; made by examples/make_assets.rs\nmtllib cube.mtl\n",
    );
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        // (normal, right, up) as seen from outside
        ([0., 0., 1.], [1., 0., 0.], [0., 1., 0.]),
        ([0., 0., -1.], [-1., 0., 0.], [0., 1., 0.]),
        ([1., 0., 0.], [0., 0., -1.], [0., 1., 0.]),
        ([-1., 0., 0.], [0., 0., 1.], [0., 1., 0.]),
        ([0., 1., 0.], [1., 0., 0.], [0., 0., -1.]),
        ([0., -1., 0.], [1., 0., 0.], [0., 0., 1.]),
    ];
    obj.push_str("vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n");
    for (k, (n, r, u)) in faces.iter().enumerate() {
        let (n, r, u) = (Vec3::from(*n), Vec3::from(*r), Vec3::from(*u));
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = 0.5 * (n + r * a + u * b);
            obj.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        obj.push_str(&format!("vn {} {} {}\n", n.x, n.y, n.z));
        let v = 4 * k + 1;
        let vn = k + 1;
        obj.push_str("usemtl grid\n");
        obj.push_str(&format!(
            "f {}/1/{vn} {}/2/{vn} {}/3/{vn}\nf {}/1/{vn} {}/3/{vn} {}/4/{vn}\n",
            v,
            v + 1,
            v + 2,
            v,
            v + 2,
            v + 3
        ));
    }
    std::fs::write(root.join("textured/cube.obj"), obj).unwrap();
    std::fs::write(
        root.join("textured/cube.mtl"),
        "# made by examples/make_assets.rs\nnewmtl grid\nKd 0.9 0.9 0.9\nKs 0 0 0\nmap_Kd grid.png\n",
    )
    .unwrap();
    eprintln!("wrote assets under {}", root.display());
}
