//! `[[material]]` entries: their BSDF, diffuse texture (with an optional
//! alpha mask), emission, and what only the rasterizer reads (`k_amb`, normal
//! and bump maps).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail, ensure};
use glam::{Vec3, Vec3A};

use super::RasterMaterialInputs;
use super::energy::check_energy;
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
    let kd_name = if tex.is_some() {
        "kd (times the largest kd_texture value)"
    } else {
        "kd"
    };
    check_energy(
        kd,
        &tex,
        ks,
        p.shininess,
        model,
        p.allow_energy_gain,
        [kd_name, "ks"],
    )?;
    Ok((
        Material {
            name: p.name.clone(),
            bsdf: Bsdf::Phong(PhongBrdf::new(kd, ks, p.shininess, model)),
            diffuse_texture: tex,
            emission: nonneg_rgb(p.emission.unwrap_or([0.0; 3]), "emission")?,
            two_sided: p.two_sided,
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
                    emission: nonneg_rgb(emission.unwrap_or([0.0; 3]), "emission")?,
                    two_sided: *two_sided,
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
