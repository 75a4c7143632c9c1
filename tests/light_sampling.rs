//! Light sampling against its pdf (chi-square): triangle (quad) and sphere
//! area lights through `LightSet`, sphere lights seen from outside and from
//! inside, lat-long and cubemap environment importance sampling of non-uniform
//! maps, and the light set mixing area lights with an environment.

mod common;

use common::SceneBuilder;
use common::chi2::{SphereGrid, assert_chi2};
use glam::{Vec2, Vec3, Vec3A};
use rendeq::light::environment::{EnvMap, Environment, cube_direction, latlong_direction};
use rendeq::prepared::PreparedScene;
use rendeq::sampler::Sampler;
use rendeq::texture::Texture;

/// The camera every light-set case's scene has (its view is not used).
fn camera() -> SceneBuilder {
    SceneBuilder::camera([0.0, 0.0, 10.0], [0.0; 3], 30.0, [8, 8])
}

/// Chi-square of `LightSet::sample` from `p` against the density the light set
/// reports for the direction: `pdf(p, hit)` for the emitter the direction hits
/// plus `environment_pdf(d)`. Each sample's own density must be one of the two
/// parts: that of the strategy (area light or environment) that drew it.
fn check_light_set(name: &str, scene: &SceneBuilder, p: Vec3A, grid: SphereGrid) {
    let dir = tempfile::tempdir().unwrap();
    let s = scene.scene(dir.path());
    let prepared = PreparedScene::new(&s);
    let (accel, lights) = (&prepared.accel, &prepared.lights);
    // Samples whose reported density differs from the one recomputed by
    // tracing their direction. A direction sampled within rounding of a
    // sphere's silhouette can miss the sphere when traced in f32 (seen at
    // about one sample in a million); a wrong density would differ far more often.
    let mut mismatches = Vec::new();
    let out = assert_chi2(
        name,
        &grid,
        // the pdf jumps at a light's outline: a sub-grid fine enough that the
        // expected counts of the cells it crosses are right (at 6 x 6 their
        // error gave p-values of 1e-3 to 2e-2 whatever the seed)
        16,
        |u| {
            let ls = lights.sample(p, u[2], [u[0], u[1]])?;
            let d = ls.wi;
            let area = accel
                .intersect(p, d, f32::INFINITY)
                .map_or(0.0, |h| lights.pdf(p, &h));
            // the sample reports its own strategy's density (with its selection
            // probability): the area light's, or the environment's
            let env = lights.environment_pdf(d);
            let close = |x: f32| (x - ls.pdf).abs() <= 2e-3 * ls.pdf;
            if !(close(area) || (lights.environment().is_some() && close(env))) {
                mismatches.push((ls.pdf, area, env, d));
            }
            Some(d)
        },
        |d| {
            let area = accel
                .intersect(p, d, f32::INFINITY)
                .map_or(0.0, |h| lights.pdf(p, &h));
            (area + lights.environment_pdf(d)) as f64
        },
    );
    out.assert_mass_consistent(name, 2e-3);
    assert_rare(
        name,
        "(pdf, area pdf, environment pdf, dir)",
        &mismatches,
        out.samples,
    );
}

/// At most 1e-5 of `samples` may be in `mismatches` (samples within rounding
/// of an edge of the light or the map; see the callers).
fn assert_rare<T: std::fmt::Debug>(name: &str, what: &str, mismatches: &[T], samples: usize) {
    assert!(
        mismatches.len() as f64 <= 1e-5 * samples as f64,
        "{name}: {} of {samples} samples disagree with the recomputed values, e.g. {what} {:?}",
        mismatches.len(),
        &mismatches[..mismatches.len().min(3)]
    );
}

/// `scene` with a `[[material]]` named `name` emitting `emission` and a
/// `[[shape]]` quad (`corner`, `edge_u`, `edge_v`) made of it.
fn quad_light(
    scene: SceneBuilder,
    name: &str,
    emission: [f32; 3],
    corner: [f32; 3],
    edge_u: [f32; 3],
    edge_v: [f32; 3],
) -> SceneBuilder {
    scene
        .emitter(name, emission)
        .quad(corner, edge_u, edge_v, name)
}

/// The quad light most cases use: 2 x 1.5 at y = 2, emitting downwards.
fn quad_light_above() -> SceneBuilder {
    quad_light(
        camera(),
        "light",
        [4.0, 3.0, 2.0],
        [-1.0, 2.0, -0.5],
        [2.0, 0.0, 0.0],
        [0.0, 0.0, 1.5],
    )
}

/// One chi-square case of `LightSet::sample` from `p` in `scene` (see
/// [`check_light_set`]).
struct SetCase {
    name: &'static str,
    scene: SceneBuilder,
    p: Vec3A,
    grid: SphereGrid,
}

fn check_set_case(c: &SetCase) {
    check_light_set(c.name, &c.scene, c.p, c.grid);
}

fn triangle_light_cases() -> Vec<SetCase> {
    let text = quad_light_above();
    // a second, smaller and dimmer quad: four triangles of unequal power, so
    // the alias table's bins split between a light and its alias
    let two = quad_light(
        text.clone(),
        "dim",
        [0.5, 1.0, 0.25],
        [-2.0, 1.0, 1.0],
        [0.7, 0.0, 0.0],
        [0.0, 0.0, 0.4],
    );
    vec![
        // below the quad (it emits on the side of edge_u x edge_v = -Y), near and off-centre
        SetCase {
            name: "quad light from below",
            scene: text.clone(),
            p: Vec3A::new(0.2, 0.0, 0.1),
            grid: SphereGrid::about(Vec3A::Y, 1.0),
        },
        SetCase {
            name: "quad light from the side",
            scene: text.clone(),
            p: Vec3A::new(3.0, 1.5, 0.0),
            grid: SphereGrid::about(Vec3A::new(-3.0, 0.5, 0.0), 2.0),
        },
        // 0.01 below the quad: the triangle above p subtends 6.16 sr, near
        // the bound of solid-angle sampling (6.22), where Arvo's map is least
        // accurate. (Closer, where it is sampled by area, the grid cannot
        // integrate the area density at grazing angles: see the unit tests
        // of `src/light/triangle.rs`.)
        SetCase {
            name: "quad light almost touching",
            scene: text.clone(),
            p: Vec3A::new(0.2, 1.99, 0.1),
            grid: SphereGrid::about(Vec3A::Y, 1.0),
        },
        SetCase {
            name: "two unequal quad lights",
            scene: two,
            p: Vec3A::new(0.2, 0.0, 0.1),
            grid: SphereGrid::about(Vec3A::Y, 1.0),
        },
    ]
}

#[test]
fn chi2_triangle_lights() {
    triangle_light_cases().iter().for_each(check_set_case);
}

/// The camera and an emitting sphere of radius 0.5 at (0, 1, 0).
fn sphere_light_scene(two_sided: bool) -> SceneBuilder {
    camera()
        .emitter("light", [1.0, 2.0, 3.0])
        .set("two_sided", two_sided)
        .sphere([0.0, 1.0, 0.0], 0.5, "light")
}

/// 1 - cos(theta_max) of the cone a sphere of radius `r` at distance `dc`
/// subtends, in f64 and without cancellation.
fn one_minus_cos_max(r: f64, dc: f64) -> f64 {
    let sin2 = (r / dc) * (r / dc);
    sin2 / (1.0 + (1.0 - sin2).sqrt())
}

/// The density a sphere light reports from outside, for its samples and
/// through `LightSet::pdf`, is the uniform cone's 1 / (2 pi (1 - cos
/// theta_max)), computed here in f64, to 1e-5 relative, from 1.5 to 10^5
/// radii. (pbrt-v4's small-cone series sin^2/2 for 1 - cos, used below 1.5
/// degrees, is 1e-4 off at 50 radii; and 1 - sqrt(1 - sin^2) in f32 is
/// 2e-4 off just above 1.5 degrees.)
#[test]
fn sphere_light_pdf_is_the_uniform_cone_density_at_any_distance() {
    let dir = tempfile::tempdir().unwrap();
    let s = sphere_light_scene(false).scene(dir.path());
    let prepared = PreparedScene::new(&s);
    let (accel, lights) = (&prepared.accel, &prepared.lights);
    let (center, r) = (glam::DVec3::new(0.0, 1.0, 0.0), 0.5f64);
    let mut rng = Sampler::new(23, 0, 0);
    for radii in [1.5f64, 10.0, 38.0, 50.0, 100.0, 1e3, 1e5] {
        let dir = glam::DVec3::new(0.3, -1.0, 0.2).normalize();
        let p = (center + dir * radii * r).as_vec3a();
        let dc = (center - p.as_dvec3()).length();
        let want = 1.0 / (2.0 * std::f64::consts::PI * one_minus_cos_max(r, dc));
        for _ in 0..200 {
            let ls = lights
                .sample(p, rng.next_u32(), rng.next_2d_u32())
                .expect("a sample");
            let rel = |x: f32| (x as f64 - want).abs() / want;
            assert!(
                rel(ls.pdf) < 1e-5,
                "{radii} radii: sample pdf {} vs uniform cone {want} (rel. {:.2e})",
                ls.pdf,
                rel(ls.pdf)
            );
            if let Some(hit) = accel.intersect(p, ls.wi, f32::INFINITY) {
                let pdf = lights.pdf(p, &hit);
                assert!(rel(pdf) < 1e-5, "{radii} radii: pdf() {pdf} vs {want}");
            }
        }
    }
}

/// Sphere sampling from 100 radii away, where the cone is 0.57 degrees:
/// uniform in the cone means 1 - cos(theta) uniform on [0, 1 - cos
/// theta_max]. A chi-square on 50 bins of that fraction (a 2D grid fine enough
/// to resolve so small a cone would also resolve the f32 steps of the
/// directions near its axis, about 4e-6 rad here, and reject any float
/// implementation), and every sample's density is the uniform cone's.
/// The name of [`chi2_small_cone_sphere_light`]'s case in the Sidak count.
const SMALL_CONE: &str = "small cone sphere light";

#[test]
fn chi2_small_cone_sphere_light() {
    let dir = tempfile::tempdir().unwrap();
    let s = sphere_light_scene(false).scene(dir.path());
    let lights = PreparedScene::new(&s).lights;
    let center = glam::DVec3::new(0.0, 1.0, 0.0);
    let p = Vec3A::new(0.0, -49.0, 1.0);
    let axis = (center - p.as_dvec3()).normalize();
    let one_minus_cos_max = one_minus_cos_max(0.5, (center - p.as_dvec3()).length());
    let cone_pdf = 1.0 / (2.0 * std::f64::consts::PI * one_minus_cos_max);
    const BINS: usize = 50;
    const N: usize = 200_000;
    let mut counts = [0u32; BINS];
    let mut rng = Sampler::new(
        std::env::var("RENDEQ_TEST_SEED").map_or(17, |v| v.parse().unwrap()),
        0,
        0,
    );
    for _ in 0..N {
        let ls = lights
            .sample(p, rng.next_u32(), rng.next_2d_u32())
            .expect("a sample");
        assert!(
            (ls.pdf as f64 - cone_pdf).abs() < 1e-5 * cone_pdf,
            "pdf {} vs {cone_pdf}",
            ls.pdf
        );
        // normalized in f64: the f32 unit vector's length error alone is 2e-3 of the cone
        let t = (1.0 - ls.wi.as_dvec3().normalize().dot(axis)) / one_minus_cos_max;
        assert!((-1e-3..=1.0 + 1e-3).contains(&t), "outside the cone: {t}");
        counts[((t * BINS as f64) as usize).min(BINS - 1)] += 1;
    }
    let expected = N as f64 / BINS as f64;
    let x2: f64 = counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    let p_value = statrs::function::gamma::gamma_ur((BINS - 1) as f64 / 2.0, x2 / 2.0);
    assert!(
        p_value > common::chi2::case_alpha(SMALL_CONE),
        "small cone: X^2 = {x2:.1} with {} dof, p = {p_value:.2e}",
        BINS - 1
    );
}

/// The names of [`chi2_far_quad_light_on_its_plane`]'s cases in the Sidak
/// count, with the distance below the quad light's centre.
const FAR_QUAD: [(&str, f64); 2] = [
    ("quad light far, on its plane (0.054 sr)", 5.2),
    ("quad light far, on its plane (0.089 sr)", 4.0),
];

/// Far from the quad light, where each of its triangles subtends 0.054 sr
/// (just above the bound below which triangles are sampled by area) or
/// 0.089 sr, Arvo's map must still be uniform in solid angle: its formulas
/// cancel digits as the triangle shrinks. A direction grid resolves so small
/// a light poorly (cos(theta) in f32 has 3.5e-4 rad steps at the pole), so the
/// samples are binned by where they land on the quad, 16 x 16 cells, against
/// the density that uniform in each triangle's solid angle gives the plane,
/// cos / (d^2 omega_k) times the triangle's selection probability 1/2, with
/// omega_k by quadrature of cos / d^2 in f64 (not the code's formula); and
/// every sample's density must be 1 / (2 omega_k).
#[test]
fn chi2_far_quad_light_on_its_plane() {
    let dir = tempfile::tempdir().unwrap();
    let s = quad_light_above().scene(dir.path());
    let lights = PreparedScene::new(&s).lights;
    let corner = glam::DVec3::new(-1.0, 2.0, -0.5);
    let (w, h) = (2.0, 1.5);
    const CELLS: usize = 16;
    const SUB: usize = 16;
    const N: usize = 200_000;
    for (case, dist) in FAR_QUAD {
        let p = glam::DVec3::new(0.0, 2.0 - dist, 0.25);
        // the quad is (c, c+u, c+u+v) and (c, c+u+v, c+v): triangle 0 below
        // the diagonal, where u (0..1 along x) exceeds v (along z)
        let triangle_of = |u: f64, v: f64| usize::from(v > u);
        // cos / d^2 at the point (u, v) of the quad, whose normal is -Y
        let solid_angle_density = |u: f64, v: f64| {
            let d = corner + glam::DVec3::new(u * w, 0.0, v * h) - p;
            (d.y / d.length()) / d.length_squared()
        };
        // per cell and triangle, the integral of cos / d^2 dA (midpoints)
        let n_sub = CELLS * SUB;
        let da = w * h / (n_sub * n_sub) as f64;
        let mut cell_omega = vec![[0.0f64; 2]; CELLS * CELLS];
        for i in 0..n_sub {
            for j in 0..n_sub {
                let (u, v) = (
                    (i as f64 + 0.5) / n_sub as f64,
                    (j as f64 + 0.5) / n_sub as f64,
                );
                let c = &mut cell_omega[(j / SUB) * CELLS + i / SUB];
                let f = solid_angle_density(u, v) * da;
                if i == j {
                    // the diagonal halves the sub-cell
                    c[0] += 0.5 * f;
                    c[1] += 0.5 * f;
                } else {
                    c[triangle_of(u, v)] += f;
                }
            }
        }
        let omega: [f64; 2] = [0, 1].map(|k| cell_omega.iter().map(|c| c[k]).sum());
        let mut counts = vec![0u64; CELLS * CELLS];
        let base = std::env::var("RENDEQ_TEST_SEED").map_or(0, |v| v.parse().unwrap());
        let mut rng = Sampler::new(rendeq::validate::chi2::seed_of(case, base), 0, 0);
        for _ in 0..N {
            let ls = lights
                .sample(p.as_vec3a(), rng.next_u32(), rng.next_2d_u32())
                .expect("a sample");
            let rendeq::light::ShadowEnd::Point { p: x, .. } = ls.end else {
                panic!("{case}: a shadow ray to nowhere");
            };
            let q = x.as_dvec3() - corner;
            let (u, v) = (q.x / w, q.z / h);
            assert!(
                (-1e-6..=1.0 + 1e-6).contains(&u) && (-1e-6..=1.0 + 1e-6).contains(&v),
                "{case}: a sample off the quad, {x}"
            );
            // the light set's density includes the triangle's selection, 1/2
            let want = 0.5 / omega[triangle_of(u, v)];
            assert!(
                (ls.pdf as f64 / want - 1.0).abs() < 1e-3,
                "{case}: density {} where 1/2 times uniform in solid angle is {want}",
                ls.pdf
            );
            let cell = |t: f64| ((t * CELLS as f64) as usize).min(CELLS - 1);
            counts[cell(v) * CELLS + cell(u)] += 1;
        }
        let x2: f64 = (counts.iter().zip(&cell_omega))
            .map(|(&o, c)| {
                let e = N as f64 * 0.5 * (c[0] / omega[0] + c[1] / omega[1]);
                (o as f64 - e).powi(2) / e
            })
            .sum();
        let dof = (CELLS * CELLS - 1) as f64;
        let p_value = statrs::function::gamma::gamma_ur(dof / 2.0, x2 / 2.0);
        eprintln!("chi2 {case}: X^2 = {x2:.1}, dof = {dof}, p = {p_value:.4}, omega = {omega:?}");
        assert!(
            p_value > common::chi2::case_alpha(case),
            "{case}: X^2 = {x2:.1} with {dof} dof, p = {p_value:.2e}"
        );
    }
}

fn sphere_light_cases() -> Vec<SetCase> {
    let text = sphere_light_scene(true);
    vec![
        // from outside: uniform in the subtended cone (far and near)
        SetCase {
            name: "sphere light from outside (far)",
            scene: text.clone(),
            p: Vec3A::new(0.0, -3.0, 0.5),
            grid: SphereGrid::about(Vec3A::new(0.0, 4.0, -0.5), 3.0),
        },
        // near: 1.5 radii from the centre, a cone of 42 degrees half-angle
        SetCase {
            name: "sphere light from outside (near)",
            scene: text.clone(),
            p: Vec3A::new(0.3, 0.3, 0.1),
            grid: SphereGrid::about(Vec3A::new(-0.3, 0.7, -0.1), 1.0),
        },
        // from inside (the two-sided emitter lights its interior): uniform by area over the whole sphere
        SetCase {
            name: "sphere light from inside",
            scene: text,
            p: Vec3A::new(0.1, 1.2, -0.2),
            grid: SphereGrid::equal_area(),
        },
    ]
}

#[test]
fn chi2_sphere_lights() {
    sphere_light_cases().iter().for_each(check_set_case);
}

/// A non-uniform test map with black regions, a gradient and a bright spot,
/// as a function of direction.
fn test_radiance(d: Vec3A) -> Vec3 {
    let sun = Vec3A::new(0.5, 0.6, -0.62).normalize();
    let spot = 40.0 * d.dot(sun).max(0.0).powi(64);
    if d.y < -0.3 {
        return Vec3::ZERO; // black ground
    }
    Vec3::new(
        0.3 + 0.2 * d.x.max(0.0) + spot,
        0.5 + spot,
        0.9 * (d.y + 0.3) + spot,
    )
}

fn latlong_map(w: u32, h: u32) -> Texture {
    let mut t = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            t.push(test_radiance(latlong_direction(uv)));
        }
    }
    Texture::new(w, h, t).unwrap()
}

fn cube_faces(w: u32) -> Box<[Texture; 6]> {
    let faces: Vec<Texture> = (0..6)
        .map(|f| {
            let mut t = Vec::new();
            for j in 0..w {
                for i in 0..w {
                    let st = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / w as f32);
                    t.push(test_radiance(cube_direction(f, st).normalize()));
                }
            }
            Texture::new(w, w, t).unwrap()
        })
        .collect();
    Box::new(faces.try_into().unwrap())
}

fn check_environment(name: &str, env: &Environment) {
    // Samples whose radiance or density is not the lookup's and pdf()'s at
    // their direction. A sample that lands within rounding of a texel's edge
    // (or, on a cubemap, of a seam) may be looked up in the neighbouring texel
    // (seen at about one sample in a million); a wrong density would differ far
    // more often.
    let mut mismatches = Vec::new();
    // the pdf is constant per texel and jumps between texels: a fine sub-grid
    let out = assert_chi2(
        name,
        &SphereGrid::about(Vec3A::Y, 1.0),
        32,
        |u| {
            let s = env.sample([u[0], u[1]])?;
            let l = env.lookup(s.wi);
            let p = env.pdf(s.wi);
            if (s.li - l).abs().max_element() > 2e-3 * l.max_element() + 1e-6
                || (s.pdf - p).abs() > 1e-3 * p
            {
                mismatches.push((s.li, l, s.pdf, p, s.wi));
            }
            Some(s.wi)
        },
        |d| env.pdf(d) as f64,
    );
    assert_rare(
        name,
        "(radiance, lookup, pdf, pdf(), dir)",
        &mismatches,
        out.samples,
    );
    out.assert_mass_consistent(name, 2e-3);
    // every direction the lookup lights up can be sampled (light sampling alone is unbiased)
    let mut rng = Sampler::new(3, 1, 4);
    for _ in 0..20_000 {
        let d = rendeq::warp::square_to_uniform_sphere(rng.next_2d());
        if env.lookup(d).max_element() > 0.0 {
            assert!(env.pdf(d) > 0.0, "{name}: radiance at {d} but zero density");
        }
    }
}

/// One chi-square case of an environment's importance sampling (see
/// [`check_environment`]).
struct EnvCase {
    name: &'static str,
    env: Environment,
}

fn check_env_case(c: &EnvCase) {
    check_environment(c.name, &c.env);
}

fn latlong_cases() -> Vec<EnvCase> {
    vec![
        EnvCase {
            name: "latlong 64x32",
            env: Environment::new(EnvMap::LatLong(latlong_map(64, 32)), 1.0, 0.0),
        },
        EnvCase {
            name: "latlong 48x20 rotated 30 deg, scale 2",
            env: Environment::new(EnvMap::LatLong(latlong_map(48, 20)), 2.0, 30.0),
        },
    ]
}

fn cubemap_cases() -> Vec<EnvCase> {
    vec![
        EnvCase {
            name: "cubemap 6x16^2",
            env: Environment::new(EnvMap::Cubemap(cube_faces(16)), 1.0, 0.0),
        },
        EnvCase {
            name: "cubemap 6x7^2 rotated -75 deg",
            env: Environment::new(EnvMap::Cubemap(cube_faces(7)), 1.0, -75.0),
        },
    ]
}

fn constant_environment_cases() -> Vec<EnvCase> {
    vec![EnvCase {
        name: "constant environment",
        env: Environment::new(EnvMap::Constant(Vec3A::new(1.0, 0.5, 0.2)), 1.0, 0.0),
    }]
}

fn light_and_environment_cases() -> Vec<SetCase> {
    vec![SetCase {
        name: "quad light + constant environment",
        scene: quad_light_above().constant_sky([0.5; 3]),
        p: Vec3A::new(0.2, 0.0, 0.1),
        grid: SphereGrid::about(Vec3A::Y, 1.0),
    }]
}

#[test]
fn chi2_latlong_importance_sampling() {
    latlong_cases().iter().for_each(check_env_case);
}

#[test]
fn chi2_cubemap_importance_sampling() {
    cubemap_cases().iter().for_each(check_env_case);
}

#[test]
fn chi2_constant_environment() {
    constant_environment_cases().iter().for_each(check_env_case);
}

#[test]
fn chi2_area_lights_and_environment_together() {
    light_and_environment_cases()
        .iter()
        .for_each(check_set_case);
}

/// The suite's Sidak count lists exactly the cases of this file
/// ([`common::chi2::LIGHT_CASES`]).
#[test]
fn the_sidak_count_lists_every_light_case() {
    let sets = [
        triangle_light_cases(),
        sphere_light_cases(),
        light_and_environment_cases(),
    ];
    let envs = [
        latlong_cases(),
        cubemap_cases(),
        constant_environment_cases(),
    ];
    let names: Vec<String> = (sets.iter().flatten().map(|c| c.name))
        .chain(envs.iter().flatten().map(|c| c.name))
        .chain([SMALL_CONE])
        .chain(FAR_QUAD.map(|(name, _)| name))
        .map(String::from)
        .collect();
    common::chi2::assert_cases_listed(&names, common::chi2::LIGHT_CASES);
}
