//! The rasterizer's pipeline against analytic answers: normal transformation,
//! the three shading methods, depth test, near-plane clipping,
//! perspective-correct texturing, environment mapping, the fill rule,
//! supersampling, culling, transparency, normal maps and determinism.

use std::sync::Arc;

use glam::{Affine3A, Quat, Vec2, Vec3, Vec3A, Vec4};
use rendeq::camera::Camera;
use rendeq::light::environment::{EnvMap, Environment, latlong_uv};
use rendeq::light::punctual::{PunctualKind, PunctualLight};
use rendeq::raster::lighting::{LitTerms, SurfaceInputs, light_terms, lighting};
use rendeq::raster::{
    DrawOptions, LightingModel, MipMap, RasterImage, RasterLight, RasterMaterial, RasterMesh,
    RasterScene, RasterSettings, ShadingMethod, no_environment, normal_matrix, rasterize,
};

fn camera(pos: Vec3, at: Vec3, up: Vec3, fov: f32, w: u32, h: u32) -> Camera {
    Camera::look_at(pos, at, up, fov, w, h).unwrap()
}

/// A quad `corner + s u + t v` with uv = (s, t) and the winding normal u x v.
fn quad(corner: Vec3A, u: Vec3A, v: Vec3A, material: u32) -> RasterMesh {
    let n = u.cross(v).normalize();
    RasterMesh::new(
        vec![corner, corner + u, corner + u + v, corner + v],
        vec![n; 4],
        vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        vec![[0, 1, 2], [0, 2, 3]],
        material,
        Affine3A::IDENTITY,
    )
}

/// A material that shows `c` unlit (emission only).
fn emissive(c: Vec3A) -> RasterMaterial {
    RasterMaterial {
        m_em: c,
        ..RasterMaterial::new(Vec3A::ZERO, Vec3A::ZERO, 1.0)
    }
}

fn scene(
    meshes: Vec<RasterMesh>,
    materials: Vec<RasterMaterial>,
    lights: Vec<RasterLight>,
    settings: RasterSettings,
) -> RasterScene {
    RasterScene {
        meshes,
        materials,
        lights,
        settings,
    }
}

fn draw(s: &RasterScene, cam: &Camera) -> RasterImage {
    rasterize(s, cam, &no_environment, &DrawOptions::default())
}

fn directional(direction: Vec3A, intensity: f32) -> RasterLight {
    RasterLight::from(PunctualLight {
        kind: PunctualKind::Directional {
            direction: direction.normalize(),
        },
        intensity: Vec3A::splat(intensity),
    })
}

fn point(position: Vec3A, intensity: f32) -> RasterLight {
    RasterLight::from(PunctualLight {
        kind: PunctualKind::Point {
            position,
            attenuation: [0.0, 0.0, 1.0],
        },
        intensity: Vec3A::splat(intensity),
    })
}

/// World point seen through the centre of pixel (x, y) on the plane y = 0, if any.
fn floor_point(cam: &Camera, x: u32, y: u32) -> Option<Vec3A> {
    let d = cam.direction(x as f32 + 0.5, y as f32 + 0.5);
    let t = -cam.position.y / d.y;
    (t > 0.0).then(|| cam.position + t * d)
}

#[test]
fn inverse_transpose_keeps_normals_perpendicular_and_the_matrix_itself_does_not() {
    let model = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.0, 4.0, 0.25),
        Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
        Vec3::new(3.0, -1.0, 2.0),
    );
    let view = Affine3A::from_mat4(
        camera(Vec3::new(2.0, 3.0, 9.0), Vec3::ZERO, Vec3::Y, 50.0, 8, 8).view_matrix(),
    );
    let mv = view * model;
    // a triangle whose normal is not along a principal axis
    let (a, b, c) = (
        Vec3A::new(0.0, 0.0, 0.0),
        Vec3A::new(1.0, 1.0, 0.0),
        Vec3A::new(0.0, 1.0, 1.0),
    );
    let n = (b - a).cross(c - a).normalize();
    let (ta, tb, tc) = (
        mv.transform_point3a(a),
        mv.transform_point3a(b),
        mv.transform_point3a(c),
    );
    let (e1, e2) = ((tb - ta).normalize(), (tc - ta).normalize());
    let good = (normal_matrix(&mv) * n).normalize();
    let bad = (mv.matrix3 * n).normalize();
    assert!(good.dot(e1).abs() < 1e-5 && good.dot(e2).abs() < 1e-5);
    assert!(
        bad.dot(e1).abs() > 0.1 || bad.dot(e2).abs() > 0.1,
        "the model-view matrix itself should tilt the normal: {} {}",
        bad.dot(e1),
        bad.dot(e2)
    );
}

#[test]
fn phong_shaded_vertex_normals_match_the_face_under_non_uniform_scale() {
    // a tilted quad with vertex normals = its face normal, scaled non-uniformly:
    // Phong shading (vertex normals through (M^-1)^T) must equal flat shading
    // (the face normal of the transformed vertices) under a directional light
    let mut q = quad(
        Vec3A::new(-1.0, -1.0, 1.0),
        Vec3A::new(2.0, 0.0, 0.0),
        Vec3A::new(0.0, 2.0, -2.0),
        0,
    );
    q.to_world = Affine3A::from_scale(Vec3::new(1.0, 3.0, 0.5));
    let cam = camera(Vec3::new(0.0, 1.0, 6.0), Vec3::ZERO, Vec3::Y, 60.0, 32, 32);
    let mut s = scene(
        vec![q],
        vec![RasterMaterial::new(Vec3A::ONE, Vec3A::ZERO, 1.0)],
        vec![directional(Vec3A::new(0.3, -0.5, -1.0), 1.0)],
        RasterSettings::default(),
    );
    let phong = draw(&s, &cam);
    s.settings.shading = ShadingMethod::Flat;
    let flat = draw(&s, &cam);
    let mut covered = 0;
    for (p, f) in phong.raw.iter().zip(&flat.raw) {
        if f[0] > 0.0 {
            covered += 1;
            assert!((p[0] - f[0]).abs() < 1e-5, "{} vs {}", p[0], f[0]);
        }
    }
    assert!(covered > 100);
}

/// An equilateral triangle of circumradius 20 on y = 0 centred at the origin,
/// seen from straight above, a point light 1 above its centre.
fn highlight_scene(shading: ShadingMethod) -> (RasterScene, Camera) {
    let r = 20.0;
    let verts: Vec<Vec3A> = [0.0f32, 120.0, 240.0]
        .iter()
        .map(|a| {
            let a = a.to_radians();
            Vec3A::new(r * a.sin(), 0.0, -r * a.cos())
        })
        .collect();
    // wind so the normal is +Y
    let mesh = RasterMesh::new(
        vec![verts[0], verts[2], verts[1]],
        vec![Vec3A::Y; 3],
        vec![],
        vec![[0, 1, 2]],
        0,
        Affine3A::IDENTITY,
    );
    let mat = RasterMaterial::new(Vec3A::splat(0.2), Vec3A::splat(0.8), 50.0);
    let s = scene(
        vec![mesh],
        vec![mat],
        vec![point(Vec3A::Y, 1.0)],
        RasterSettings {
            shading,
            ..Default::default()
        },
    );
    let cam = camera(
        Vec3::new(0.0, 4.0, 0.0),
        Vec3::ZERO,
        Vec3::NEG_Z,
        90.0,
        33,
        33,
    );
    (s, cam)
}

#[test]
fn phong_shading_shows_the_highlight_gouraud_misses_it_flat_is_constant() {
    let (s, cam) = highlight_scene(ShadingMethod::Phong);
    let phong = draw(&s, &cam);
    let (s, _) = highlight_scene(ShadingMethod::Gouraud);
    let gouraud = draw(&s, &cam);
    let (s, _) = highlight_scene(ShadingMethod::Flat);
    let flat = draw(&s, &cam);

    // Phong at the centre: n = l = v = h = +Y, d = 1: kd + ks = 1
    let c = phong.raw_pixel(16, 16);
    assert!(
        (c - Vec3A::ONE).abs().max_element() < 1e-4,
        "Phong centre {c}"
    );
    // and the highlight is local: at the image corner it has faded
    assert!(phong.raw_pixel(0, 0).x < 0.3);

    // Gouraud at the centroid is the mean of the three vertex colours (all
    // vertices at the same depth, so the interpolation is affine here)
    let m = SurfaceInputs {
        kd: Vec3A::splat(0.2),
        ks: Vec3A::splat(0.8),
        shininess: 50.0,
        k_amb: Vec3A::splat(0.2),
        m_em: Vec3A::ZERO,
    };
    let view = Affine3A::from_mat4(cam.view_matrix());
    let light = [point(Vec3A::Y, 1.0).transformed(&view)];
    let n_eye = view.transform_vector3a(Vec3A::Y);
    let mean: Vec3A = s.meshes[0]
        .positions
        .iter()
        .map(|&p| {
            let pe = view.transform_point3a(p);
            lighting(
                pe,
                n_eye,
                (-pe).normalize(),
                &light,
                Vec3A::ZERO,
                LightingModel::BlinnPhong,
                &m,
            )
        })
        .sum::<Vec3A>()
        / 3.0;
    let g = gouraud.raw_pixel(16, 16);
    assert!(
        (g - mean).abs().max_element() < 1e-5,
        "Gouraud centre {g} vs {mean}"
    );
    assert!(c.x - g.x > 0.9, "Gouraud should miss the highlight: {g}");

    // flat: one colour for the whole face, the lighting at its centroid
    let covered: Vec<Vec3A> = flat
        .raw
        .iter()
        .map(|p| Vec3A::from_array(*p))
        .filter(|p| p.x > 0.0)
        .collect();
    assert_eq!(covered.len(), 33 * 33, "the triangle covers the whole view");
    assert!(covered.iter().all(|p| *p == covered[0]));
    assert!((covered[0] - Vec3A::ONE).abs().max_element() < 1e-4);
}

#[test]
fn nearer_triangle_wins_whatever_the_draw_order() {
    let cam = camera(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 60.0, 24, 24);
    let near = quad(
        Vec3A::new(-1.0, -1.0, 1.0),
        Vec3A::X * 2.0,
        Vec3A::Y * 2.0,
        0,
    );
    let far = quad(
        Vec3A::new(-4.0, -4.0, -1.0),
        Vec3A::X * 8.0,
        Vec3A::Y * 8.0,
        1,
    );
    let mats = vec![emissive(Vec3A::X), emissive(Vec3A::Y)];
    let a = draw(
        &scene(
            vec![near.clone(), far.clone()],
            mats.clone(),
            vec![],
            Default::default(),
        ),
        &cam,
    );
    let mut b_mats = mats.clone();
    b_mats.swap(0, 1);
    let (mut near_b, mut far_b) = (near, far);
    near_b.material = 1;
    far_b.material = 0;
    let b = draw(
        &scene(vec![far_b, near_b], b_mats, vec![], Default::default()),
        &cam,
    );
    assert_eq!(a.color, b.color);
    assert_eq!(
        a.pixel(12, 12),
        Vec3A::X,
        "centre shows the near (red) quad"
    );
    assert_eq!(
        a.pixel(1, 12),
        Vec3A::Y,
        "outside the near quad the far one shows"
    );
}

/// Renders an emissive triangle and checks its coverage pixel by pixel against
/// ray casting: covered iff the ray through the pixel centre hits the triangle
/// at an eye depth >= near. Pixels within `margin` of the boundary are skipped.
fn check_coverage(tri: [Vec3A; 3], cam: &Camera, near: f32) -> (usize, usize) {
    let mesh = RasterMesh::new(
        tri.to_vec(),
        vec![],
        vec![],
        vec![[0, 1, 2]],
        0,
        Affine3A::IDENTITY,
    );
    let s = scene(
        vec![mesh],
        vec![emissive(Vec3A::ONE)],
        vec![],
        Default::default(),
    );
    let img = rasterize(
        &s,
        cam,
        &no_environment,
        &DrawOptions {
            near: Some(near),
            far: Some(100.0),
        },
    );
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let (mut inside, mut outside) = (0, 0);
    for y in 0..cam.height {
        for x in 0..cam.width {
            // classify the centre and a ring of nearby points; skip ambiguous pixels
            let classify = |fx: f32, fy: f32| {
                let d = cam.direction(fx, fy);
                let t = n.dot(tri[0] - cam.position) / n.dot(d);
                if t.is_nan() || t <= 0.0 {
                    return false;
                }
                let p = cam.position + t * d;
                let depth = (p - cam.position).dot(cam.forward);
                let in_tri = (0..3).all(|k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    (b - a).cross(p - a).dot(n) >= 0.0
                });
                in_tri && depth >= near
            };
            let c = classify(x as f32 + 0.5, y as f32 + 0.5);
            let ring = [(0.0, 0.3), (0.3, 0.0), (0.0, -0.3), (-0.3, 0.0)]
                .iter()
                .all(|(dx, dy)| classify(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy) == c);
            if !ring {
                continue;
            }
            let covered = img.pixel(x, y).x > 0.5;
            assert_eq!(covered, c, "pixel ({x}, {y})");
            if c { inside += 1 } else { outside += 1 }
        }
    }
    (inside, outside)
}

#[test]
fn triangles_crossing_the_near_plane_are_cut_not_dropped_or_wrapped() {
    // a floor triangle with two vertices behind the camera
    let cam = camera(
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.2, -5.0),
        Vec3::Y,
        90.0,
        48,
        48,
    );
    let floor = [
        Vec3A::new(0.0, 0.0, -20.0),
        Vec3A::new(-10.0, 0.0, 5.0),
        Vec3A::new(10.0, 0.0, 5.0),
    ];
    let floor = if (floor[1] - floor[0]).cross(floor[2] - floor[0]).y > 0.0 {
        floor
    } else {
        [floor[0], floor[2], floor[1]]
    };
    let (i, o) = check_coverage(floor, &cam, 0.1);
    assert!(i > 200 && o > 200, "inside {i}, outside {o}");

    // a wall triangle whose lower vertex is closer than the near plane (depth 1
    // < near 2): the part nearer than 2 is cut away, the rest is drawn
    let cam = camera(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y, 90.0, 48, 48);
    let wall = [
        Vec3A::new(-3.0, 2.0, -5.0),
        Vec3A::new(0.0, -0.5, -1.0),
        Vec3A::new(3.0, 2.0, -5.0),
    ];
    let (i, o) = check_coverage(wall, &cam, 2.0);
    assert!(i > 100 && o > 100, "inside {i}, outside {o}");
    // the same triangle with a near plane in front of all of it is drawn whole
    let (i_whole, _) = check_coverage(wall, &cam, 0.5);
    assert!(
        i_whole > i,
        "cutting at depth 2 must remove pixels: {i_whole} vs {i}"
    );
}

#[test]
fn checker_on_a_receding_quad_is_interpolated_perspective_correctly() {
    // 64x64 texels, 8x8 checker squares of 8 texels; lit by ambient 1 only, so
    // the pixel shows the texture colour
    let n = 64;
    let texels = (0..n * n)
        .map(|k| {
            let (x, y) = (k % n, k / n);
            if (x / 8 + y / 8) % 2 == 0 {
                Vec4::ONE
            } else {
                Vec4::new(0.0, 0.0, 0.0, 1.0)
            }
        })
        .collect();
    let tex = Arc::new(MipMap::from_linear_rgba(n, n, texels).unwrap());
    let mat = RasterMaterial {
        color_map: Some(tex),
        ..RasterMaterial::new(Vec3A::ONE, Vec3A::ZERO, 1.0)
    };
    // floor quad x in [-2, 2], z in [-1, -13]; u along +x, v along -z
    let q = quad(
        Vec3A::new(-2.0, 0.0, -1.0),
        Vec3A::new(4.0, 0.0, 0.0),
        Vec3A::new(0.0, 0.0, -12.0),
        0,
    );
    let cam = camera(
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, -6.0),
        Vec3::Y,
        60.0,
        96,
        96,
    );
    let s = scene(
        vec![q],
        vec![mat],
        vec![],
        RasterSettings {
            ambient: Vec3A::ONE,
            ..Default::default()
        },
    );
    let img = draw(&s, &cam);
    let uv_at = |p: Vec3A| Vec2::new((p.x + 2.0) / 4.0, (-1.0 - p.z) / 12.0);
    // white where (column square + row square) is even; rows count down from v = 1
    let square =
        |uv: Vec2| ((uv.x * 8.0).floor() as i32 + ((1.0 - uv.y) * 8.0).floor() as i32) % 2 == 0;
    // screen-affine interpolation would put the squares elsewhere: count how
    // often it disagrees, to show the test can tell the two apart
    let project = |p: Vec3A| {
        let e = Affine3A::from_mat4(cam.view_matrix()).transform_point3a(p);
        let t = (cam.fov_x.to_radians() * 0.5).tan();
        Vec2::new(
            (e.x / -e.z / t * 0.5 + 0.5) * 96.0,
            (0.5 - e.y / -e.z / t * 0.5) * 96.0,
        )
    };
    let corners = [
        Vec3A::new(-2.0, 0.0, -1.0),
        Vec3A::new(2.0, 0.0, -1.0),
        Vec3A::new(2.0, 0.0, -13.0),
        Vec3A::new(-2.0, 0.0, -13.0),
    ];
    let uv_corners = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
    let affine_uv = |s: Vec2| -> Option<Vec2> {
        for tri in [[0, 1, 2], [0, 2, 3]] {
            let [a, b, c] = tri.map(|i| project(corners[i]));
            let area = (b - a).perp_dot(c - a);
            let w0 = (b - s).perp_dot(c - s) / area;
            let w1 = (c - s).perp_dot(a - s) / area;
            let w2 = 1.0 - w0 - w1;
            if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                return Some(
                    uv_corners[tri[0]] * w0 + uv_corners[tri[1]] * w1 + uv_corners[tri[2]] * w2,
                );
            }
        }
        None
    };
    let (mut checked, mut affine_wrong) = (0, 0);
    for y in 0..96 {
        for x in 0..96 {
            let Some(p) = floor_point(&cam, x, y) else {
                continue;
            };
            let uv = uv_at(p);
            // the near part, where the level of detail stays <= about 1
            if !(0.0..1.0).contains(&uv.x) || !(0.0..1.0).contains(&uv.y) || p.z < -5.0 {
                continue;
            }
            // skip pixels within 2.5 texels (what LOD 1 blurs) of a square boundary
            let f = (uv * 8.0).fract();
            let margin = 2.5 / 8.0;
            if f.x < margin || f.x > 1.0 - margin || f.y < margin || f.y > 1.0 - margin {
                continue;
            }
            let want = if square(uv) { 1.0 } else { 0.0 };
            let got = img.pixel(x, y).x;
            assert!(
                (got - want).abs() < 1e-3,
                "pixel ({x}, {y}) uv {uv}: {got} vs {want}"
            );
            checked += 1;
            let affine = affine_uv(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            if affine.is_some_and(|a| square(a) != square(uv)) {
                affine_wrong += 1;
            }
        }
    }
    assert!(checked > 500, "checked {checked}");
    assert!(
        affine_wrong > 100,
        "affine interpolation disagrees at only {affine_wrong} pixels"
    );
}

#[test]
fn mirror_sphere_centre_pixel_reflects_what_is_behind_the_camera() {
    // a 15 x 7 lat-long map (the path tracer's environment and lookup), every
    // texel a different colour; odd sizes put the direction +Z, u = v = 1/2,
    // exactly on the centre of texel (7, 3)
    let (w, h) = (15u32, 7u32);
    let texel = |i: u32, j: u32| Vec3::new(i as f32 / w as f32, j as f32 / h as f32, 0.5);
    let texels = (0..w * h).map(|k| texel(k % w, k / w)).collect();
    let env = Environment::new(
        EnvMap::LatLong(rendeq::texture::Texture::new(w, h, texels).unwrap()),
        1.0,
        0.0,
    );
    assert_eq!(latlong_uv(Vec3A::Z), Vec2::new(0.5, 0.5));
    let sphere = RasterMesh::sphere(Vec3A::ZERO, 1.0, 96, 0);
    let mirror = RasterMaterial {
        k_refl: Vec3A::ONE,
        ..RasterMaterial::new(Vec3A::ZERO, Vec3A::ZERO, 1.0)
    };
    // camera on +Z looking at the sphere: "behind the camera" is +Z
    let cam = camera(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 40.0, 33, 33);
    let s = scene(vec![sphere], vec![mirror], vec![], Default::default());
    let img = rasterize(&s, &cam, &env, &DrawOptions::default());
    let c = img.raw_pixel(16, 16);
    let want = Vec3A::from(texel(7, 3));
    assert!(
        (c - want).abs().max_element() < 2e-3,
        "centre reflects {c}, texel (7, 3) is {want}"
    );
    // its neighbours differ by 1/15 in red or 1/7 in green: the lookup hit that texel
    assert!((Vec3A::from(texel(8, 3)) - c).abs().max_element() > 0.06);
    assert!((Vec3A::from(texel(7, 4)) - c).abs().max_element() > 0.06);
    // right of centre on the sphere the normal tilts to +X, so does the
    // reflection, which moves from +Z (u = 1/2) towards +X (u = 1/4)
    let r = img.raw_pixel(22, 16);
    assert!(
        r.x < c.x - 0.05 && (r.y - c.y).abs() < 0.02,
        "right of centre reflects {r}"
    );
    // above centre it tilts up, towards smaller v (rows nearer the top)
    assert!(img.raw_pixel(16, 10).y < c.y - 0.05);
    // where no surface is, the environment itself shows along the camera ray
    let bg = img.raw_pixel(0, 0);
    let dir = cam.direction(0.5, 0.5);
    assert!((bg - env.lookup(dir)).abs().max_element() < 1e-6, "{bg}");
}

#[test]
fn spot_outside_its_cone_lights_nothing_and_inside_follows_the_ramp() {
    let floor = quad(
        Vec3A::new(-6.0, 0.0, 6.0),
        Vec3A::new(12.0, 0.0, 0.0),
        Vec3A::new(0.0, 0.0, -12.0),
        0,
    );
    let cam = camera(
        Vec3::new(0.0, 6.0, 0.0),
        Vec3::ZERO,
        Vec3::NEG_Z,
        40.0,
        40,
        40,
    );
    let spot = |direction: Vec3A| RasterLight {
        light: PunctualLight {
            kind: PunctualKind::Spot {
                position: Vec3A::new(0.0, 2.0, 0.0),
                attenuation: [0.0, 0.0, 1.0],
                direction: direction.normalize(),
                beam_width: 15f32.to_radians(),
                cut_off: 35f32.to_radians(),
            },
            intensity: Vec3A::splat(3.0),
        },
        ambient: Vec3A::splat(0.5),
    };
    let mat = RasterMaterial::new(Vec3A::splat(0.5), Vec3A::ZERO, 1.0);
    // pointing up: the floor is outside the cone, and so gets no ambient either
    let s = scene(
        vec![floor.clone()],
        vec![mat.clone()],
        vec![spot(Vec3A::Y)],
        Default::default(),
    );
    let img = draw(&s, &cam);
    assert!(
        img.raw.iter().all(|p| *p == [0.0; 3]),
        "a spot outside its cone lights nothing"
    );

    // pointing down: every pixel matches the equation, ramp included
    let s = scene(
        vec![floor],
        vec![mat],
        vec![spot(Vec3A::NEG_Y)],
        Default::default(),
    );
    let img = draw(&s, &cam);
    let (mut lit, mut ramp, mut dark) = (0, 0, 0);
    for y in 0..40 {
        for x in 0..40 {
            let p = floor_point(&cam, x, y).unwrap();
            let to = Vec3A::new(0.0, 2.0, 0.0) - p;
            let r = to.length();
            let angle = (-to / r).dot(Vec3A::NEG_Y).acos().to_degrees();
            let c_spot = if angle >= 35.0 {
                0.0
            } else if angle <= 15.0 {
                1.0
            } else {
                (angle - 35.0) / (15.0 - 35.0)
            };
            let want = c_spot / (r * r) * (0.5 * 0.5 + 0.5 * 3.0 * (to.y / r));
            let got = img.raw_pixel(x, y).x;
            assert!(
                (got - want).abs() < 2e-3 * want.max(0.1),
                "pixel ({x}, {y}) angle {angle}: {got} vs {want}"
            );
            if c_spot == 0.0 {
                dark += 1;
            } else if c_spot == 1.0 {
                lit += 1;
            } else {
                ramp += 1;
            }
        }
    }
    assert!(lit > 20 && ramp > 50 && dark > 50, "{lit} {ramp} {dark}");
}

#[test]
fn backface_culling_drops_back_faces_and_two_sided_lighting_lights_them() {
    // a quad whose winding normal faces away from the camera
    let q = quad(
        Vec3A::new(-1.0, -1.0, 0.0),
        Vec3A::Y * 2.0,
        Vec3A::X * 2.0,
        0,
    );
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 60.0, 16, 16);
    let mat = RasterMaterial::new(Vec3A::splat(0.5), Vec3A::ZERO, 1.0);
    let settings = RasterSettings {
        headlight: true,
        ..Default::default()
    };
    let s = scene(vec![q.clone()], vec![mat.clone()], vec![], settings);
    let img = draw(&s, &cam);
    // lit from the viewer's side: headlight l = v = n at the centre -> kd
    let c = img.raw_pixel(8, 8);
    assert!((c.x - 0.5).abs() < 0.02, "{c}");
    let s = scene(
        vec![q],
        vec![mat],
        vec![],
        RasterSettings {
            backface_culling: true,
            ..settings
        },
    );
    assert!(draw(&s, &cam).raw.iter().all(|p| *p == [0.0; 3]));
}

#[test]
fn shared_edges_are_covered_exactly_once_and_supersampling_averages_coverage() {
    // a half-transparent quad (two triangles): a pixel blended twice would be
    // 0.75, a hole 0; the top-left rule makes every covered pixel exactly 0.5
    let half =
        Arc::new(MipMap::from_linear_rgba(1, 1, vec![Vec4::new(1.0, 1.0, 1.0, 0.5)]).unwrap());
    let mat = RasterMaterial {
        color_map: Some(half),
        m_em: Vec3A::ZERO,
        ..RasterMaterial::new(Vec3A::ONE, Vec3A::ZERO, 1.0)
    };
    // view [-1, 1]^2 on 16 x 16 pixels: 8 pixels per unit. The square's corners
    // sit on pixel centres (2.5, 2.5) and (12.5, 12.5), so its diagonal (the
    // shared edge) runs exactly through the centres of pixels (k, 14 - k)
    let cam = camera(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 90.0, 16, 16);
    let q = quad(
        Vec3A::new(-1.0 + 2.5 / 8.0, 1.0 - 12.5 / 8.0, 0.0),
        Vec3A::new(1.25, 0.0, 0.0),
        Vec3A::new(0.0, 1.25, 0.0),
        0,
    );
    let settings = RasterSettings {
        ambient: Vec3A::ONE,
        ..Default::default()
    };
    let s = scene(vec![q], vec![mat], vec![], settings);
    let img = draw(&s, &cam);
    for p in &img.color {
        assert!(p[0] == 0.0 || p[0] == 0.5, "{}", p[0]);
    }
    for k in 3..=11 {
        assert_eq!(
            img.pixel(k, 14 - k).x,
            0.5,
            "diagonal pixel ({k}, {})",
            14 - k
        );
    }
    // of the samples on the outer edges, only the top and left ones are covered:
    // columns 3..=12 and rows 3..=12 of the 2.5..12.5 square, 10 x 10 pixels
    let covered = img.color.iter().filter(|p| p[0] > 0.0).count();
    assert_eq!(covered, 100);

    // an opaque quad whose left edge runs through the centre of pixel column 8:
    // with 4 x 4 supersampling that column is exactly half covered
    let cam = camera(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, Vec3::Y, 90.0, 16, 16);
    let x_edge = -1.0 + 2.0 * 8.5 / 16.0; // view spans [-1, 1] at distance 1
    let q = quad(
        Vec3A::new(x_edge, -2.0, 0.0),
        Vec3A::new(4.0, 0.0, 0.0),
        Vec3A::new(0.0, 4.0, 0.0),
        0,
    );
    let s = scene(
        vec![q],
        vec![emissive(Vec3A::ONE)],
        vec![],
        RasterSettings {
            supersampling: 4,
            ..Default::default()
        },
    );
    let img = draw(&s, &cam);
    assert_eq!(img.pixel(7, 5).x, 0.0);
    assert!(
        (img.pixel(8, 5).x - 0.5).abs() < 1e-6,
        "{}",
        img.pixel(8, 5)
    );
    assert_eq!(img.pixel(9, 5).x, 1.0);
}

#[test]
fn transparent_pass_is_sorted_back_to_front_and_respects_opaque_depth() {
    let cam = camera(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 60.0, 24, 24);
    let tinted = |c: Vec3A| {
        let t = Arc::new(MipMap::from_linear_rgba(1, 1, vec![c.extend(0.5)]).unwrap());
        RasterMaterial {
            color_map: Some(t),
            ..RasterMaterial::new(Vec3A::ONE, Vec3A::ZERO, 1.0)
        }
    };
    let settings = RasterSettings {
        ambient: Vec3A::ONE,
        ..Default::default()
    };
    let red_near = quad(
        Vec3A::new(-2.0, -2.0, 1.0),
        Vec3A::X * 4.0,
        Vec3A::Y * 4.0,
        0,
    );
    let blue_far = quad(
        Vec3A::new(-2.0, -2.0, 0.0),
        Vec3A::X * 4.0,
        Vec3A::Y * 4.0,
        1,
    );
    // an opaque green strip between them, covering the left third
    let green = quad(
        Vec3A::new(-3.0, -3.0, 0.5),
        Vec3A::X * 2.0,
        Vec3A::Y * 6.0,
        2,
    );
    let mats = vec![tinted(Vec3A::X), tinted(Vec3A::Z), emissive(Vec3A::Y)];
    let a = draw(
        &scene(
            vec![red_near.clone(), blue_far.clone(), green.clone()],
            mats.clone(),
            vec![],
            settings,
        ),
        &cam,
    );
    let b = draw(
        &scene(vec![green, blue_far, red_near], mats, vec![], settings),
        &cam,
    );
    assert_eq!(a.color, b.color, "draw order must not matter");
    // red over blue over black: 0.5 red + 0.5 (0.5 blue)
    let c = a.pixel(18, 12);
    assert!(
        (c - Vec3A::new(0.5, 0.0, 0.25)).abs().max_element() < 1e-6,
        "{c}"
    );
    // in front of the green strip only red blends; blue is hidden behind it
    let c = a.pixel(3, 12);
    assert!(
        (c - Vec3A::new(0.5, 0.5, 0.0)).abs().max_element() < 1e-6,
        "{c}"
    );
}

#[test]
fn normal_maps_tilt_the_shading_normal_and_a_flat_map_changes_nothing() {
    let cam = camera(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 60.0, 16, 16);
    let q = quad(
        Vec3A::new(-2.0, -2.0, 0.0),
        Vec3A::X * 4.0,
        Vec3A::Y * 4.0,
        0,
    );
    let light = directional(Vec3A::new(0.0, 0.0, -1.0), 1.0);
    let base = RasterMaterial::new(Vec3A::ONE, Vec3A::ZERO, 1.0);
    let with_map = |map: MipMap| RasterMaterial {
        normal_map: Some(Arc::new(map)),
        ..base.clone()
    };
    let plain = draw(
        &scene(
            vec![q.clone()],
            vec![base.clone()],
            vec![light],
            Default::default(),
        ),
        &cam,
    );
    let flat_map = MipMap::from_linear_rgba(2, 2, vec![Vec4::new(0.0, 0.0, 1.0, 1.0); 4]).unwrap();
    let flat = draw(
        &scene(
            vec![q.clone()],
            vec![with_map(flat_map)],
            vec![light],
            Default::default(),
        ),
        &cam,
    );
    for (a, b) in plain.raw.iter().zip(&flat.raw) {
        assert!((a[0] - b[0]).abs() < 1e-6);
    }
    // bump map h = u with scale 1: tangent-space normal (-1, 0, 1)/sqrt 2, and
    // the tangent (u direction) is +X, so n = (-1, 0, 1)/sqrt 2: n.l = 1/sqrt 2
    let (w, h) = (32, 32);
    let heights: Vec<f32> = (0..w * h)
        .map(|k| ((k % w) as f32 + 0.5) / w as f32)
        .collect();
    let bump = MipMap::normal_map_from_height(w, h, &heights, 1.0).unwrap();
    let img = draw(
        &scene(
            vec![q.clone()],
            vec![with_map(bump)],
            vec![light],
            Default::default(),
        ),
        &cam,
    );
    let c = img.raw_pixel(8, 8).x;
    assert!((c - 0.5f32.sqrt()).abs() < 1e-3, "{c}");
    // with a light from -X the bump faces it: n.l = (1/sqrt 2)(cos 45 + sin 45) ... = 1 for l = (-1, 0, 1)/sqrt 2
    let side = directional(Vec3A::new(1.0, 0.0, -1.0), 1.0);
    let bump = MipMap::normal_map_from_height(w, h, &heights, 1.0).unwrap();
    let img = draw(
        &scene(
            vec![q],
            vec![with_map(bump)],
            vec![side],
            Default::default(),
        ),
        &cam,
    );
    assert!((img.raw_pixel(8, 8).x - 1.0).abs() < 1e-3);
}

#[test]
fn images_do_not_depend_on_the_thread_count() {
    let sphere = RasterMesh::sphere(Vec3A::ZERO, 1.0, 24, 0);
    let floor = quad(
        Vec3A::new(-3.0, -1.0, 3.0),
        Vec3A::X * 6.0,
        Vec3A::Z * -6.0,
        1,
    );
    let mats = vec![
        RasterMaterial::new(Vec3A::new(0.8, 0.3, 0.2), Vec3A::splat(0.5), 20.0),
        RasterMaterial::new(Vec3A::splat(0.6), Vec3A::ZERO, 1.0),
    ];
    let cam = camera(Vec3::new(0.0, 1.0, 4.0), Vec3::ZERO, Vec3::Y, 50.0, 40, 30);
    for shading in [
        ShadingMethod::Flat,
        ShadingMethod::Gouraud,
        ShadingMethod::Phong,
    ] {
        let s = scene(
            vec![sphere.clone(), floor.clone()],
            mats.clone(),
            vec![point(Vec3A::new(1.0, 3.0, 1.0), 8.0)],
            RasterSettings {
                shading,
                supersampling: 2,
                ..Default::default()
            },
        );
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| draw(&s, &cam))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
        assert!(one.raw.iter().any(|p| p[0] > 0.1));
    }
}

#[test]
fn gouraud_interpolates_light_terms_so_textures_modulate_per_pixel() {
    // with a constant material, interpolating the terms equals interpolating colours
    let t = LitTerms {
        ambient: Vec3A::splat(0.1),
        diffuse: Vec3A::new(0.5, 0.4, 0.3),
        specular: Vec3A::splat(0.2),
    };
    let kd = Vec3A::new(0.3, 0.6, 0.9);
    let c = t.combine(kd, Vec3A::splat(0.4), kd, Vec3A::ZERO);
    assert!(
        (c - (0.1 * kd + Vec3A::new(0.15, 0.24, 0.27) + Vec3A::splat(0.08)))
            .abs()
            .max_element()
            < 1e-6
    );
    // and light_terms with no lights is the global ambient alone
    let t = light_terms(
        Vec3A::ZERO,
        Vec3A::Z,
        Vec3A::Z,
        &[],
        Vec3A::splat(0.3),
        LightingModel::Phong,
        Some(5.0),
    );
    assert_eq!(
        t,
        LitTerms {
            ambient: Vec3A::splat(0.3),
            ..Default::default()
        }
    );
}

#[test]
fn a_light_added_to_a_loaded_scene_is_kept_by_the_rasterizer() {
    // A program that pushes a light onto `Scene::punctual_lights` gives it no ambient
    // entry; the rasterizer used to zip the two lists and drop the light.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = rendeq::scene::load_scene(root.join("scenes/cornell.toml")).unwrap();
    let before = s.punctual_lights.len();
    s.punctual_lights.push(PunctualLight {
        kind: PunctualKind::Point {
            position: Vec3A::new(278.0, 500.0, 279.0),
            attenuation: [0.0, 0.0, 1.0],
        },
        intensity: Vec3A::splat(60_000.0),
    });
    let rs = RasterScene::from_scene(&s).unwrap();
    assert_eq!(rs.lights.len(), before + 1, "the pushed light was dropped");
}
