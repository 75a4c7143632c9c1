//! Sampling micro-benchmarks (divan): the per-sample samplers, Phong-family
//! BSDF sampling and evaluation, and environment importance sampling and lookup.
//! Run: `cargo bench --bench sampling`. Each iteration handles 1024 samples,
//! so ns per sample = reported time / 1024.

use std::hint::black_box;

use glam::{Vec2, Vec3, Vec3A};
use rendeq::bsdf::Bsdf;
use rendeq::bsdf::{PhongBrdf, PhongModel};
use rendeq::light::environment::{EnvMap, Environment, cube_direction, latlong_direction};
use rendeq::sampler::{PixelSampler, SOBOL_DIMS, Sampler, SamplerKind};
use rendeq::texture::Texture;

const BATCH: usize = 1024;

fn main() {
    divan::main();
}

fn uniforms() -> Vec<(f32, Vec2)> {
    let mut s = Sampler::new(1, 2, 3);
    (0..BATCH).map(|_| (s.next_1d(), s.next_2d())).collect()
}

fn phong(model: PhongModel, n: f32) -> Bsdf {
    Bsdf::Phong(PhongBrdf::new(
        Vec3A::splat(0.3),
        Vec3A::splat(0.6),
        n,
        model,
    ))
}

/// One camera sample's sampler, as the render loop makes it: started from the
/// pixel's [`PixelSampler`], then `SOBOL_DIMS` values drawn (what a path of two
/// bounces uses).
#[divan::bench(args = [SamplerKind::Independent, SamplerKind::Sobol])]
fn sampler_create_and_draw(bencher: divan::Bencher, kind: SamplerKind) {
    let pixel = PixelSampler::new(kind, 7, black_box(1234));
    bencher.bench(|| {
        let mut acc = 0.0f32;
        for i in 0..BATCH as u64 {
            let mut s = pixel.sample(i);
            for _ in 0..SOBOL_DIMS {
                acc += s.next_1d();
            }
        }
        acc
    });
}

const WO: Vec3A = Vec3A::new(0.5, 0.0, 0.866_025_4);

/// Sums the sample weights of one BSDF over the fixed uniforms.
fn bench_sampling(bencher: divan::Bencher, b: Bsdf) {
    let u = uniforms();
    bencher.bench(|| {
        let mut acc = Vec3A::ZERO;
        for &(uc, u2) in &u {
            if let Some(s) = b.sample(black_box(WO), uc, u2) {
                acc += s.weight;
            }
        }
        acc
    });
}

#[divan::bench(args = [1.0, 100.0, 1000.0])]
fn phong_sample(bencher: divan::Bencher, n: f32) {
    bench_sampling(bencher, phong(PhongModel::Phong, n));
}

#[divan::bench(args = [1.0, 100.0])]
fn blinn_phong_sample(bencher: divan::Bencher, n: f32) {
    bench_sampling(bencher, phong(PhongModel::BlinnPhong, n));
}

#[divan::bench]
fn phong_eval_and_pdf(bencher: divan::Bencher) {
    let b = phong(PhongModel::Phong, 100.0);
    let dirs: Vec<Vec3A> = uniforms()
        .iter()
        .map(|&(_, u)| rendeq::warp::square_to_cosine_hemisphere(u))
        .collect();
    bencher.bench(|| {
        let mut acc = 0.0f32;
        for &wi in &dirs {
            acc += b.eval(black_box(WO), wi).x + b.pdf(WO, wi);
        }
        acc
    });
}

fn sky(d: Vec3A) -> Vec3 {
    let sun = Vec3A::new(0.4, 0.5, -0.77).normalize();
    Vec3::new(0.3 + 0.5 * d.y.max(0.0), 0.4, 0.8)
        + Vec3::splat(50.0 * d.dot(sun).max(0.0).powi(200))
}

fn latlong() -> Environment {
    let (w, h) = (1024u32, 512u32);
    let mut t = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            t.push(sky(latlong_direction(uv)));
        }
    }
    Environment::new(EnvMap::LatLong(Texture::new(w, h, t).unwrap()), 1.0, 30.0)
}

fn cubemap() -> Environment {
    let c = 256u32;
    let faces: Vec<Texture> = (0..6)
        .map(|f| {
            let mut t = Vec::with_capacity((c * c) as usize);
            for j in 0..c {
                for i in 0..c {
                    let st = Vec2::new((i as f32 + 0.5) / c as f32, (j as f32 + 0.5) / c as f32);
                    t.push(sky(cube_direction(f, st).normalize()));
                }
            }
            Texture::new(c, c, t).unwrap()
        })
        .collect();
    Environment::new(
        EnvMap::Cubemap(Box::new(faces.try_into().unwrap())),
        1.0,
        30.0,
    )
}

fn bench_sample(bencher: divan::Bencher, env: &Environment) {
    let mut s = Sampler::new(1, 2, 3);
    let u: Vec<[u32; 2]> = (0..BATCH).map(|_| s.next_2d_u32()).collect();
    bencher.bench(|| {
        let mut acc = 0.0f32;
        for &u2 in &u {
            if let Some(s) = env.sample(black_box(u2)) {
                acc += s.pdf + s.li.x;
            }
        }
        acc
    });
}

fn bench_lookup_pdf(bencher: divan::Bencher, env: &Environment) {
    let dirs: Vec<Vec3A> = uniforms()
        .iter()
        .map(|&(_, u)| rendeq::warp::square_to_uniform_sphere(u))
        .collect();
    bencher.bench(|| {
        let mut acc = 0.0f32;
        for &d in &dirs {
            acc += env.lookup(black_box(d)).x + env.pdf(d);
        }
        acc
    });
}

#[divan::bench]
fn latlong_1024x512_sample(bencher: divan::Bencher) {
    bench_sample(bencher, &latlong());
}

#[divan::bench]
fn latlong_1024x512_lookup_and_pdf(bencher: divan::Bencher) {
    bench_lookup_pdf(bencher, &latlong());
}

#[divan::bench]
fn cubemap_6x256_sample(bencher: divan::Bencher) {
    bench_sample(bencher, &cubemap());
}

#[divan::bench]
fn cubemap_6x256_lookup_and_pdf(bencher: divan::Bencher) {
    bench_lookup_pdf(bencher, &cubemap());
}

/// Building the importance-sampling distribution of a 1024x512 map.
#[divan::bench(sample_count = 10)]
fn latlong_1024x512_build(bencher: divan::Bencher) {
    let (w, h) = (1024u32, 512u32);
    let tex = Texture::new(w, h, vec![Vec3::splat(0.5); (w * h) as usize]).unwrap();
    bencher.bench(|| Environment::new(EnvMap::LatLong(black_box(tex.clone())), 1.0, 0.0));
}
