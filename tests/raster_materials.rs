//! The rasterizer's material inputs derived from scene materials: Lambert,
//! the Phong family, diffuse textures, k_amb, emission and the environment.

mod common;

use std::path::Path;

use common::SceneBuilder;
use glam::{Vec2, Vec3A};
use rendeq::raster::RasterScene;
use rendeq::scene::{load_scene, parse_scene};

#[test]
fn lambert_and_phong_family_give_kd_ks_shininess_k_amb_and_m_em() {
    let scene = parse_scene(
        &SceneBuilder::camera([0.0, 0.0, 5.0], [0.0; 3], 40.0, [4, 4])
            .lambert("l", [0.2, 0.4, 0.6])
            .set("emission", [1.0, 2.0, 3.0])
            .material("phong", "p")
            .set("kd", [0.3, 0.2, 0.1])
            .set("ks", [0.4, 0.5, 0.6])
            .set("shininess", 20.0)
            .set("k_amb", [0.05; 3])
            .material("blinn_phong_classic", "bc")
            .set("kd", [0.3, 0.6, 0.9])
            .set("ks", [0.4; 3])
            .set("shininess", 10.0)
            .set("allow_energy_gain", true)
            .text(),
        Path::new("m.toml"),
        Path::new("."),
    )
    .unwrap();
    let rs = RasterScene::from_scene(&scene).unwrap();
    let [l, p, bc] = [&rs.materials[0], &rs.materials[1], &rs.materials[2]];
    assert_eq!(
        (l.kd, l.ks, l.k_amb),
        (Vec3A::new(0.2, 0.4, 0.6), Vec3A::ZERO, None)
    );
    assert_eq!(l.m_em, Vec3A::new(1.0, 2.0, 3.0));
    assert_eq!(l.specular_exponent(), None, "Lambert has no specular term");
    assert_eq!(
        (p.kd, p.ks, p.shininess),
        (Vec3A::new(0.3, 0.2, 0.1), Vec3A::new(0.4, 0.5, 0.6), 20.0)
    );
    assert_eq!(p.k_amb, Some(Vec3A::splat(0.05)));
    // the lecture's exercise 3 material (kd + ks > 1) is accepted as is
    assert_eq!(
        (bc.kd, bc.ks, bc.shininess),
        (Vec3A::new(0.3, 0.6, 0.9), Vec3A::splat(0.4), 10.0)
    );
    // no environment: nothing is mirrored
    assert!(rs.materials.iter().all(|m| m.k_refl == Vec3A::ZERO));
}

#[test]
fn diffuse_textures_become_mipmapped_colour_maps_and_the_environment_is_mirrored_with_ks() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = load_scene(root.join("scenes/textured.toml")).unwrap();
    let rs = RasterScene::from_scene(&scene).unwrap();
    assert!(scene.environment.is_some());
    for (m, src) in rs.materials.iter().zip(&scene.materials) {
        assert_eq!(m.k_refl, m.ks, "material {}", src.name);
        let (Some(map), Some(tex)) = (&m.color_map, &src.diffuse_texture) else {
            assert!(m.color_map.is_none() && src.diffuse_texture.is_none());
            continue;
        };
        // level 0 of the pyramid is the path tracer's texture, same addressing
        assert_eq!(map.size(), (tex.width as usize, tex.height as usize));
        for uv in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.73, 0.41),
            Vec2::new(0.5, 0.99),
        ] {
            let a = Vec3A::from(map.bilinear_premultiplied(0, uv).truncate());
            assert!(
                (a - tex.lookup_uv(uv)).abs().max_element() < 1e-5,
                "{a} vs {}",
                tex.lookup_uv(uv)
            );
        }
        assert!(!map.is_transparent());
    }
    assert!(rs.materials.iter().any(|m| m.color_map.is_some()));
}
