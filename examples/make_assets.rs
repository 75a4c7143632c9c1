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
//!   whose MTL uses `map_Kd grid.png`;
//! - `scenes/maps/` for `scenes/maps.toml` ([`map_assets`]): `bricks_height.png`
//!   (16-bit grey height map of a brick wall, for `bump_map`),
//!   `rivets_normal.png` (8-bit tangent-space normal map of a 4 x 4 grid of
//!   domes, OpenGL convention) and `glass.png` (8-bit RGBA stained-glass
//!   disc: tinted panes of alpha 0.55, an opaque lead frame, fully
//!   transparent outside).
//!
//! Each texel holds the function's value at the texel centre (point sampled).
//! Run: `cargo run --release --example make_assets`.

use std::path::Path;

use glam::{Vec2, Vec3, Vec3A};
use rendeq::image_io::write_exr;
use rendeq::light::environment::{cube_direction, latlong_direction};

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
        &[],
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
    map_assets(&root.join("maps"));
    eprintln!("wrote assets under {}", root.display());
}

/// The height, normal and alpha maps of `scenes/maps.toml`, each texel the
/// analytic function at its centre.
fn map_assets(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    // bricks: 4 courses of 2 bricks, every other course offset by half a
    // brick; mortar joints of height 0, brick faces of height 1, joined by a
    // smoothstep bevel (so the slopes, and the bump normals, stay finite)
    let n = 128u32;
    let bricks = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(n, n, |x, y| {
        let (u, v) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
        let row = (v * 4.0).floor();
        let fu = (u * 2.0 + 0.5 * (row % 2.0)).fract();
        let fv = (v * 4.0).fract();
        // distance to the nearest joint, in texture units
        let d = (fu.min(1.0 - fu) / 2.0).min(fv.min(1.0 - fv) / 4.0);
        let t = ((d - 0.006) / 0.02).clamp(0.0, 1.0);
        image::Luma([(t * t * (3.0 - 2.0 * t) * 65535.0).round() as u16])
    });
    bricks.save(dir.join("bricks_height.png")).unwrap();

    // domes of radius r on a 4 x 4 grid; y up the texture (+v), so a texel
    // row below the centre has a normal tilted towards -v
    let rivets = image::RgbImage::from_fn(n, n, |x, y| {
        let cell = n as f32 / 4.0;
        let dx = ((x as f32 + 0.5) % cell) / cell - 0.5;
        let dy = 0.5 - ((y as f32 + 0.5) % cell) / cell;
        let r = 0.32f32;
        let q = dx * dx + dy * dy;
        let nrm = if q < r * r {
            Vec3::new(dx, dy, (r * r - q).sqrt()) / r
        } else {
            Vec3::Z
        };
        let c = (nrm * 0.5 + Vec3::splat(0.5)) * 255.0;
        image::Rgb([c.x.round() as u8, c.y.round() as u8, c.z.round() as u8])
    });
    rivets.save(dir.join("rivets_normal.png")).unwrap();

    // stained glass: a disc of 6 tinted sectors (alpha 0.55) with a lead
    // frame (opaque, dark) along the rim and the sector borders
    let g = 64u32;
    let panes: [[u8; 3]; 6] = [
        [230, 60, 50],
        [240, 190, 40],
        [70, 180, 80],
        [60, 150, 230],
        [150, 80, 210],
        [240, 120, 170],
    ];
    let glass = image::RgbaImage::from_fn(g, g, |x, y| {
        let p = Vec2::new(
            (x as f32 + 0.5) / g as f32 - 0.5,
            0.5 - (y as f32 + 0.5) / g as f32,
        );
        let (r, a) = (p.length(), p.y.atan2(p.x).rem_euclid(std::f32::consts::TAU));
        let sector = a / std::f32::consts::TAU * 6.0;
        // distance to the nearest sector border, along the arc
        let border = sector.fract().min(1.0 - sector.fract()) * std::f32::consts::TAU / 6.0 * r;
        if r > 0.48 {
            image::Rgba([0, 0, 0, 0])
        } else if r > 0.44 || border < 0.015 || r < 0.05 {
            image::Rgba([40, 40, 45, 255])
        } else {
            let [red, green, blue] = panes[sector as usize % 6];
            image::Rgba([red, green, blue, 140])
        }
    });
    glass.save(dir.join("glass.png")).unwrap();
}
