//! Area lights as local lighting sees them. The local model knows only
//! punctual lights, so an emitter is "als punktförmig angenommen" (the
//! lecture): a point light at the emitter's centroid with the emitter's
//! far-field intensity, or N virtual point lights (VPLs) spread over it.
//!
//! A planar Lambertian emitter of radiance L and area A has the radiant
//! intensity I(theta_e) = L A cos(theta_e) about its normal (|cos| for a
//! two-sided one): a [`PunctualKind::Cosine`] light of intensity L A. An
//! emissive sphere of radius R is an isotropic point light of intensity
//! L pi R^2 at its centre. A non-planar emissive mesh becomes one cosine light
//! per triangle, all at the mesh's centroid, so their sum has the mesh's
//! far-field intensity (exact for convex meshes). VPLs put N cosine lights of
//! intensity L A / N on the emitter at stratified points (a Hammersley set,
//! mapped through the triangles' area distribution; a Fibonacci lattice on
//! spheres). Both converge to the area light far from it (error O((a/d)^2) for
//! an emitter of size a at distance d); near it they miss the penumbra.

use std::f32::consts::PI;

use glam::{Vec2, Vec3A};

use crate::distribution::Distribution1D;
use crate::light::punctual::{PunctualKind, PunctualLight};
use crate::scene::Scene;
use crate::warp::square_to_triangle;

/// One emissive triangle in world space.
#[derive(Debug, Clone, Copy)]
struct Tri {
    p0: Vec3A,
    e1: Vec3A,
    e2: Vec3A,
    n: Vec3A,
    area: f32,
}

#[derive(Debug, Clone)]
enum Geometry {
    Triangles(Vec<Tri>),
    Sphere { center: Vec3A, radius: f32 },
}

/// An emissive shape of the scene (a mesh or a sphere).
#[derive(Debug, Clone)]
pub struct Emitter {
    /// The shape, as the scene names it ([`crate::scene::Mesh::name`]).
    pub name: String,
    pub radiance: Vec3A,
    pub two_sided: bool,
    pub area: f32,
    /// Area-weighted centroid.
    pub centroid: Vec3A,
    /// Unit normal of a planar emitter; `None` for spheres and curved meshes.
    pub normal: Option<Vec3A>,
    geometry: Geometry,
}

/// Cosine-weighted normals of a planar emitter agree to this (|sum A n| / sum A).
const PLANAR: f32 = 1.0 - 1e-4;

/// Every emissive mesh and sphere of `scene`, in scene order.
pub fn emitters(scene: &Scene) -> Vec<Emitter> {
    let mut out = Vec::new();
    for mesh in &scene.meshes {
        let mat = &scene.materials[mesh.material as usize];
        if !mat.is_emissive() {
            continue;
        }
        let p: Vec<Vec3A> = mesh.world_positions().collect();
        let tris: Vec<Tri> = mesh
            .indices
            .iter()
            .filter_map(|&[a, b, c]| {
                let p0 = p[a as usize];
                let (e1, e2) = (p[b as usize] - p0, p[c as usize] - p0);
                let cross = e1.cross(e2);
                let area = 0.5 * cross.length();
                (area > 0.0).then(|| Tri {
                    p0,
                    e1,
                    e2,
                    n: cross / (2.0 * area),
                    area,
                })
            })
            .collect();
        let area: f32 = tris.iter().map(|t| t.area).sum();
        if !(area > 0.0) {
            continue;
        }
        let centroid = tris
            .iter()
            .map(|t| t.area * (t.p0 + (t.e1 + t.e2) / 3.0))
            .sum::<Vec3A>()
            / area;
        let sum_n: Vec3A = tris.iter().map(|t| t.area * t.n).sum();
        let normal = (sum_n.length() >= PLANAR * area).then(|| sum_n.normalize());
        out.push(Emitter {
            name: mesh.name.clone(),
            radiance: mat.emission,
            two_sided: mat.two_sided,
            area,
            centroid,
            normal,
            geometry: Geometry::Triangles(tris),
        });
    }
    for s in &scene.spheres {
        let mat = &scene.materials[s.material as usize];
        if mat.is_emissive() {
            out.push(Emitter {
                name: s.name.clone(),
                radiance: mat.emission,
                two_sided: mat.two_sided,
                area: 4.0 * PI * s.radius * s.radius,
                centroid: s.center,
                normal: None,
                geometry: Geometry::Sphere {
                    center: s.center,
                    radius: s.radius,
                },
            });
        }
    }
    out
}

fn cosine_light(
    position: Vec3A,
    normal: Vec3A,
    two_sided: bool,
    intensity: Vec3A,
) -> PunctualLight {
    PunctualLight {
        kind: PunctualKind::Cosine {
            position,
            normal,
            two_sided,
        },
        intensity,
    }
}

/// Van der Corput radical inverse in base 2 (the Hammersley set's second coordinate).
fn radical_inverse_2(k: u32) -> f32 {
    (k.reverse_bits() as f64 / 4_294_967_296.0) as f32
}

impl Emitter {
    /// The lecture's approximation: the emitter as point light(s) at its centroid.
    pub(crate) fn centroid_lights(&self) -> Vec<PunctualLight> {
        match (&self.geometry, self.normal) {
            (Geometry::Sphere { center, radius }, _) => vec![PunctualLight {
                kind: PunctualKind::Point {
                    position: *center,
                    attenuation: [0.0, 0.0, 1.0],
                },
                intensity: self.radiance * (PI * radius * radius),
            }],
            (Geometry::Triangles(_), Some(n)) => vec![cosine_light(
                self.centroid,
                n,
                self.two_sided,
                self.radiance * self.area,
            )],
            (Geometry::Triangles(tris), None) => tris
                .iter()
                .map(|t| cosine_light(self.centroid, t.n, self.two_sided, self.radiance * t.area))
                .collect(),
        }
    }

    /// `n` virtual point lights of intensity L A / n at stratified points of the emitter.
    pub(crate) fn virtual_point_lights(&self, n: u32) -> Vec<PunctualLight> {
        let n = n.max(1);
        let intensity = self.radiance * (self.area / n as f32);
        let u = |k: u32| Vec2::new((k as f32 + 0.5) / n as f32, radical_inverse_2(k));
        match &self.geometry {
            Geometry::Triangles(tris) => {
                let areas: Vec<f32> = tris.iter().map(|t| t.area).collect();
                let dist = Distribution1D::new(&areas).expect("an emitter has area");
                (0..n)
                    .map(|k| {
                        let u = u(k);
                        let bin = dist.sample((u.x as f64 * 4_294_967_296.0) as u32);
                        let t = &tris[bin.index];
                        let b = square_to_triangle(Vec2::new(bin.offset(), u.y));
                        let p = t.p0 + b.x * t.e1 + b.y * t.e2;
                        cosine_light(p, t.n, self.two_sided, intensity)
                    })
                    .collect()
            }
            Geometry::Sphere { center, radius } => {
                // Fibonacci lattice: equal-area bands in z, golden-angle turns in phi
                let golden = PI * (3.0 - 5f32.sqrt());
                (0..n)
                    .map(|k| {
                        let z = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
                        let r = (1.0 - z * z).max(0.0).sqrt();
                        let phi = golden * k as f32;
                        let nrm = Vec3A::new(r * phi.cos(), r * phi.sin(), z);
                        cosine_light(*center + *radius * nrm, nrm, self.two_sided, intensity)
                    })
                    .collect()
            }
        }
    }
}

/// The punctual stand-ins of every emitter: centroid lights, or `vpls` VPLs each.
pub fn proxy_lights(emitters: &[Emitter], vpls: Option<u32>) -> Vec<PunctualLight> {
    emitters
        .iter()
        .flat_map(|e| match vpls {
            Some(n) => e.virtual_point_lights(n),
            None => e.centroid_lights(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::parse_scene;

    fn square_light(side: f32, height: f32) -> Scene {
        let h = side / 2.0;
        parse_scene(
            &format!(
                "[camera]
                position = [0, 0, 5]
                look_at = [0, 0, 0]
                fov = 40
                resolution = [8, 8]
                [[material]]
                name = \"lamp\"
                type = \"lambert\"
                albedo = [0, 0, 0]
                emission = [2, 3, 4]
                [[shape]]
                type = \"quad\"
                corner = [{}, {height}, {}]
                edge_u = [{side}, 0, 0]
                edge_v = [0, 0, {side}]
                material = \"lamp\"",
                -h, -h
            ),
            std::path::Path::new("square.toml"),
            std::path::Path::new("."),
        )
        .unwrap()
    }

    /// Irradiance at distance d on the axis of a square of side a and radiance
    /// L, facing it: four corner rectangles of the classic formula
    /// E = 4 L X/sqrt(1+X^2) atan(X/sqrt(1+X^2)), X = a / (2 d).
    fn square_on_axis(l: f64, a: f64, d: f64) -> f64 {
        let x = a / (2.0 * d);
        let s = x / (1.0 + x * x).sqrt();
        4.0 * l * s * s.atan()
    }

    #[test]
    fn centroid_light_of_a_quad_has_intensity_l_times_a_and_the_emitters_far_field() {
        let scene = square_light(0.5, 3.0);
        let e = emitters(&scene);
        assert_eq!(e.len(), 1);
        assert!((e[0].area - 0.25).abs() < 1e-6);
        assert!((e[0].centroid - Vec3A::new(0.0, 3.0, 0.0)).length() < 1e-6);
        assert!((e[0].normal.unwrap() - Vec3A::NEG_Y).length() < 1e-6);
        let lights = e[0].centroid_lights();
        assert_eq!(lights.len(), 1);
        assert!((lights[0].intensity - Vec3A::new(2.0, 3.0, 4.0) * 0.25).length() < 1e-6);
        // on the axis the point light overestimates by 1 + (4/3) X^2 + O(X^4)
        for d in [1.0f32, 2.5, 10.0] {
            let inc = lights[0].incidence(Vec3A::new(0.0, 3.0 - d, 0.0)).unwrap();
            let point = (2.0 * 0.25 * inc.factor) as f64;
            let exact = square_on_axis(2.0, 0.5, d as f64);
            let x2 = (0.25 / d as f64).powi(2);
            let rel = point / exact - 1.0;
            assert!(
                (rel - 4.0 / 3.0 * x2).abs() < 2.0 * x2 * x2 + 1e-6,
                "d = {d}: {rel} vs {}",
                4.0 / 3.0 * x2
            );
        }
    }

    #[test]
    fn vpls_share_the_power_lie_on_the_emitter_and_converge_to_it() {
        let scene = square_light(1.0, 2.0);
        let e = &emitters(&scene)[0];
        let exact = square_on_axis(1.0, 1.0, 1.0);
        let mut prev_err = f64::INFINITY;
        for n in [4u32, 16, 64, 256] {
            let vpls = e.virtual_point_lights(n);
            assert_eq!(vpls.len(), n as usize);
            let total: Vec3A = vpls.iter().map(|l| l.intensity).sum();
            assert!((total - e.radiance * e.area).length() < 1e-4 * e.radiance.length());
            let mut e_vpl = 0.0f64;
            for l in &vpls {
                let p = l.position().unwrap();
                assert!((p.y - 2.0).abs() < 1e-6 && p.x.abs() <= 0.5 && p.z.abs() <= 0.5);
                let inc = l.incidence(Vec3A::new(0.0, 1.0, 0.0)).unwrap();
                // the receiver faces up: cos = l.y
                e_vpl += (l.intensity.x / e.radiance.x * inc.factor * inc.l.y) as f64;
            }
            let err = (e_vpl / exact - 1.0).abs();
            assert!(err < prev_err, "n = {n}: error {err} did not shrink");
            prev_err = err;
        }
        assert!(prev_err < 5e-3, "256 VPLs: {prev_err}");
    }

    #[test]
    fn spheres_become_isotropic_point_lights_and_fibonacci_vpls() {
        let mut scene = square_light(1.0, 2.0);
        scene.meshes.clear();
        scene.spheres.push(crate::scene::SphereDesc {
            name: "ball".into(),
            center: Vec3A::ZERO,
            radius: 0.5,
            material: 0,
        });
        let e = emitters(&scene);
        assert_eq!((e.len(), e[0].normal), (1, None));
        let c = e[0].centroid_lights();
        assert!((c[0].intensity - e[0].radiance * (PI * 0.25)).length() < 1e-5);
        let v = e[0].virtual_point_lights(100);
        assert!(
            v.iter()
                .all(|l| (l.position().unwrap().length() - 0.5).abs() < 1e-5)
        );
        // far away, the VPLs' total irradiance matches the sphere's, L pi R^2 / d^2
        let p = Vec3A::new(0.0, 0.0, 50.0);
        let e_vpl: f32 = v
            .iter()
            .filter_map(|l| l.incidence(p).map(|i| l.intensity.x * i.factor))
            .sum();
        let want = e[0].radiance.x * PI * 0.25 / 2500.0;
        assert!((e_vpl / want - 1.0).abs() < 0.02, "{e_vpl} vs {want}");
    }
}
