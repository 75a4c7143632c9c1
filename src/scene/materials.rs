//! `[[material]]` entries: their BSDF, textures (the diffuse one with an
//! optional alpha mask; the Phong family's `ks_texture` and
//! `shininess_texture`), emission, and what only the rasterizer reads (`k_amb`, normal
//! and bump maps).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail, ensure};
use glam::{Vec3, Vec3A};

use super::RasterMaterialInputs;
use super::energy::{check_energy, texture_max};
use super::file::{MaterialDesc, PhongDesc};
use super::textures::TextureCache;
use super::values::nonneg_rgb;
use crate::bsdf::{Bsdf, PhongBrdf, PhongModel};
use crate::material::Material;
use crate::normal_map::NormalMap;
use crate::texture::{Encoding, Texture};

/// The diffuse colour and texture of a material: the constant factor defaults
/// to `untextured` without a texture and to 1 with one. `alpha_texture`
/// replaces the texture's alpha ([`with_alpha_mask`]).
fn diffuse(
    constant: Option<[f32; 3]>,
    texture: &Option<String>,
    alpha_texture: &Option<String>,
    untextured: [f32; 3],
    field: &str,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<(Vec3A, Option<Arc<Texture>>)> {
    let tex = texture
        .as_ref()
        .map(|f| textures.get(&base.join(f), &format!("{field}_texture"), Encoding::Srgb))
        .transpose()?;
    let default = if tex.is_some() { [1.0; 3] } else { untextured };
    let c = nonneg_rgb(constant.unwrap_or(default), field)?;
    let tex = match alpha_texture {
        None => tex,
        Some(f) => {
            let path = base.join(f);
            let mask = textures.get(&path, "alpha_texture", Encoding::Linear)?;
            Some(
                with_alpha_mask(tex, &mask, &format!("{field}_texture"))
                    .with_context(|| format!("alpha_texture {}", path.display()))?,
            )
        }
    };
    Ok((c, tex))
}

/// `colour` with the alpha of `mask` (read linearly): the mask's own alpha
/// channel if it has one (an RGBA image), else its first channel (a grey
/// mask). Without a colour texture the colour is white, so the diffuse colour
/// stays the constant factor.
pub(super) fn with_alpha_mask(
    colour: Option<Arc<Texture>>,
    mask: &Texture,
    colour_field: &str,
) -> Result<Arc<Texture>> {
    let alpha = mask.alpha.clone().unwrap_or_else(|| mask.first_channel());
    let rgb = match colour {
        Some(c) => {
            ensure!(
                (c.width, c.height) == (mask.width, mask.height),
                "is {}x{} but {colour_field} is {}x{}; they must have the same size",
                mask.width,
                mask.height,
                c.width,
                c.height
            );
            Texture::clone(&c)
        }
        None => Texture::new(mask.width, mask.height, vec![Vec3::ONE; mask.texels.len()])?,
    };
    Ok(Arc::new(rgb.with_alpha(alpha)?))
}

/// The shading-normal perturbation of a material: `normal_map` or `bump_map`
/// (with `bump_scale`, default 1), both read linearly.
fn normal_map(
    normal: &Option<String>,
    bump: &Option<String>,
    bump_scale: Option<f32>,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<Option<NormalMap>> {
    let (file, field) = match (normal, bump) {
        (Some(_), Some(_)) => bail!("give either normal_map or bump_map, not both"),
        (None, None) => {
            ensure!(bump_scale.is_none(), "bump_scale is given without bump_map");
            return Ok(None);
        }
        (Some(f), None) => (f, "normal_map"),
        (None, Some(f)) => (f, "bump_map"),
    };
    let path = base.join(file);
    let tex = textures.get(&path, field, Encoding::Linear)?;
    let map = if bump.is_some() {
        NormalMap::bump(tex, bump_scale.unwrap_or(1.0))
    } else {
        ensure!(
            bump_scale.is_none(),
            "bump_scale is given without bump_map (a normal_map has no scale)"
        );
        NormalMap::tangent(tex)
    };
    map.map(Some)
        .with_context(|| format!("{field} {}", path.display()))
}

/// A scene material and what only the rasterizer reads of it.
pub(super) type MaterialParts = (Material, RasterMaterialInputs);

fn phong_material(
    p: &PhongDesc,
    model: PhongModel,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<MaterialParts> {
    let (kd, tex) = diffuse(
        p.kd,
        &p.kd_texture,
        &p.alpha_texture,
        [0.0; 3],
        "kd",
        base,
        textures,
    )?;
    let ks = nonneg_rgb(p.ks, "ks")?;
    ensure!(
        p.shininess.is_finite() && p.shininess >= 0.0,
        "shininess must be finite and >= 0, got {}",
        p.shininess
    );
    let ks_tex = p
        .ks_texture
        .as_ref()
        .map(|f| textures.get(&base.join(f), "ks_texture", Encoding::Srgb))
        .transpose()?;
    let shininess_tex = p
        .shininess_texture
        .as_ref()
        .map(|f| {
            let path = base.join(f);
            let t = textures.get(&path, "shininess_texture", Encoding::Linear)?;
            let values = t.first_channel();
            ensure!(
                values.iter().all(|v| v.is_finite() && *v >= 0.0),
                "shininess_texture {}: its first channel must be finite and >= 0 (it multiplies \
                 shininess)",
                path.display()
            );
            Ok(t)
        })
        .transpose()?;
    // the smallest exponent reflects the most (a_s falls as n grows)
    let shininess_min = shininess_tex.as_ref().map_or(p.shininess, |t| {
        p.shininess * t.first_channel().into_iter().fold(f32::INFINITY, f32::min)
    });
    let largest = |name: &str, textured: bool| {
        if textured {
            format!("{name} (times the largest {name}_texture value)")
        } else {
            name.to_string()
        }
    };
    check_energy(
        kd * texture_max(&tex),
        ks * texture_max(&ks_tex),
        shininess_min,
        model,
        p.allow_energy_gain,
        [
            &largest("kd", tex.is_some()),
            &largest("ks", ks_tex.is_some()),
        ],
    )?;
    Ok((
        Material {
            name: p.name.clone(),
            bsdf: Bsdf::Phong(PhongBrdf::new(kd, ks, p.shininess, model)),
            diffuse_texture: tex,
            specular_texture: ks_tex,
            shininess_texture: shininess_tex,
            emission: nonneg_rgb(p.emission.unwrap_or([0.0; 3]), "emission")?,
            two_sided: p.two_sided,
            one_sided_scattering: false,
        },
        RasterMaterialInputs {
            k_amb: p.k_amb.map(|k| nonneg_rgb(k, "k_amb")).transpose()?,
            normal_map: normal_map(&p.normal_map, &p.bump_map, p.bump_scale, base, textures)?,
        },
    ))
}

/// The material of a `[[material]]` entry; texture files are relative to `base`.
pub(super) fn material(
    desc: &MaterialDesc,
    base: &Path,
    textures: &mut TextureCache,
) -> Result<MaterialParts> {
    match desc {
        MaterialDesc::Lambert {
            name,
            albedo,
            albedo_texture,
            emission,
            two_sided,
            one_sided_scattering,
            k_amb,
            alpha_texture,
            normal_map: normal,
            bump_map,
            bump_scale,
        } => {
            let (albedo, tex) = diffuse(
                *albedo,
                albedo_texture,
                alpha_texture,
                [0.8; 3],
                "albedo",
                base,
                textures,
            )?;
            let max = albedo * tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value());
            ensure!(
                max.max_element() <= 1.0,
                "albedo must be <= 1 per channel (energy conservation), got {max}"
            );
            Ok((
                Material {
                    name: name.clone(),
                    bsdf: Bsdf::lambert(albedo),
                    diffuse_texture: tex,
                    specular_texture: None,
                    shininess_texture: None,
                    emission: nonneg_rgb(emission.unwrap_or([0.0; 3]), "emission")?,
                    two_sided: *two_sided,
                    one_sided_scattering: *one_sided_scattering,
                },
                RasterMaterialInputs {
                    k_amb: k_amb.map(|k| nonneg_rgb(k, "k_amb")).transpose()?,
                    normal_map: normal_map(normal, bump_map, *bump_scale, base, textures)?,
                },
            ))
        }
        MaterialDesc::Phong(p) => phong_material(p, PhongModel::Phong, base, textures),
        MaterialDesc::PhongClassic(p) => {
            phong_material(p, PhongModel::PhongClassic, base, textures)
        }
        MaterialDesc::BlinnPhong(p) => phong_material(p, PhongModel::BlinnPhong, base, textures),
        MaterialDesc::BlinnPhongClassic(p) => {
            phong_material(p, PhongModel::BlinnPhongClassic, base, textures)
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3A};

    use crate::bsdf::{Bsdf, PhongBrdf, PhongModel};
    use crate::scene::parse_scene;

    const CAMERA: &str = "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\nfov = 40\n\
                          resolution = [8, 8]\n\n";

    /// A 2x1 PNG, each texel grey: `left` and `right` (8-bit values).
    fn write_pair(path: &std::path::Path, left: u8, right: u8) {
        let bytes = [left, left, left, right, right, right];
        image::save_buffer(path, &bytes, 2, 1, image::ExtendedColorType::Rgb8).unwrap();
    }

    fn phong(extra: &str) -> String {
        format!(
            "{CAMERA}[[material]]\nname = \"m\"\ntype = \"phong\"\nkd = [0.2, 0.2, 0.2]\n\
             ks = [0.6, 0.6, 0.6]\nshininess = 40\n{extra}"
        )
    }

    /// `ks_texture` multiplies ks (sRGB-decoded) and `shininess_texture`
    /// the exponent (its first channel, read linearly), at the hit's uv:
    /// the BSDF there is the model built from those products.
    #[test]
    fn ks_and_shininess_textures_drive_the_bsdf_at_each_hit() {
        let dir = tempfile::tempdir().unwrap();
        write_pair(&dir.path().join("ks.png"), 255, 0);
        write_pair(&dir.path().join("n.png"), 255, 51);
        let text = phong("ks_texture = \"ks.png\"\nshininess_texture = \"n.png\"\n");
        let scene = parse_scene(&text, &dir.path().join("s.toml"), dir.path()).unwrap();
        let m = &scene.materials[0];
        let (left, right) = (Vec2::new(0.25, 0.5), Vec2::new(0.75, 0.5));
        let want = |ks: f32, n: f32| {
            Bsdf::Phong(PhongBrdf::new(
                Vec3A::splat(0.2),
                Vec3A::splat(ks),
                n,
                PhongModel::Phong,
            ))
        };
        // texel centres: bilinear lookups return the texels themselves
        assert_eq!(m.bsdf_at(left), want(0.6, 40.0));
        assert_eq!(m.bsdf_at(right), want(0.0, 40.0 * 0.2));
    }

    /// The energy check reads the textures' extremes: a ks map that reaches
    /// 1 times ks = 0.9 with kd = 0.2 gains energy; for a classic model the
    /// smallest exponent decides (2 pi / (n + 1) grows as n falls).
    #[test]
    fn the_energy_check_reads_the_textures_extremes() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path();
        write_pair(&base.join("ks.png"), 255, 0);
        write_pair(&base.join("n.png"), 255, 13);
        let err = |text: &str| {
            let e = parse_scene(text, &base.join("s.toml"), base).expect_err("energy gain");
            format!("{e:#}")
        };
        let gain = phong("ks_texture = \"ks.png\"\n").replace("[0.6, 0.6, 0.6]", "[0.9, 0.9, 0.9]");
        let e = err(&gain);
        assert!(e.contains("ks (times the largest ks_texture value)"), "{e}");
        // phong_classic with n = 40: 2 pi / 41 = 0.15 of ks = 0.6, fine; at
        // n = 40 * 0.051 = 2, 2 pi / 3 = 2.1 of it, a gain
        let classic = phong("").replace("\"phong\"", "\"phong_classic\"");
        assert!(parse_scene(&classic, &base.join("s.toml"), base).is_ok());
        let e = err(&format!("{classic}shininess_texture = \"n.png\"\n"));
        assert!(e.contains("gains energy"), "{e}");
    }

    /// A negative or missing shininess map is an error naming the field.
    #[test]
    fn bad_parameter_textures_are_errors_naming_the_field() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path();
        let e = parse_scene(
            &phong("shininess_texture = \"nope.png\"\n"),
            &base.join("s.toml"),
            base,
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("shininess_texture"), "{e:#}");
        let e = parse_scene(
            &phong("ks_texture = \"nope.png\"\n"),
            &base.join("s.toml"),
            base,
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("ks_texture"), "{e:#}");
    }
}
