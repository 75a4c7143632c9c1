//! MTL materials, as tobj reads them: their conversion to rendeq's materials
//! and the options of their texture statements.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail, ensure};
use glam::Vec3A;

use super::energy::{check_energy, texture_max};
use super::materials::with_alpha_mask;
use super::textures::TextureCache;
use super::values::nonneg_rgb;
use crate::bsdf::{Bsdf, PhongBrdf, PhongModel};
use crate::material::Material;
use crate::texture::{Encoding, Texture};

/// The file name of an MTL texture statement such as `map_Kd -s 1 1 1 tex/a.png`
/// (tobj passes the options through; `map` names the statement in messages).
/// Options that only affect mipmapping or bump maps are ignored; options that
/// would change the lookup and are not implemented are errors rather than a
/// silently different image.
fn mtl_map_file(statement: &str, map: &str) -> Result<String> {
    let tokens: Vec<&str> = statement.split_whitespace().collect();
    let mut i = 0;
    let number = |t: &str| t.parse::<f32>().ok();
    while i < tokens.len() && tokens[i].starts_with('-') && number(tokens[i]).is_none() {
        let opt = tokens[i];
        i += 1;
        match opt {
            "-blendu" | "-blendv" | "-bm" | "-texres" | "-boost" => i += 1,
            "-o" | "-s" | "-t" => {
                // up to three numbers; only the identity is supported
                let identity = if opt == "-s" { 1.0 } else { 0.0 };
                let mut k = 0;
                while k < 3 && i < tokens.len() {
                    let Some(v) = number(tokens[i]) else { break };
                    ensure!(
                        v == identity,
                        "{map} option {opt} {v} is not supported (only {opt} {identity})"
                    );
                    i += 1;
                    k += 1;
                }
            }
            "-clamp" => {
                let v = tokens.get(i).copied().unwrap_or("");
                ensure!(
                    v == "off",
                    "{map} option -clamp {v} is not supported (textures repeat)"
                );
                i += 1;
            }
            _ => bail!("{map} option {opt} is not supported"),
        }
    }
    ensure!(i < tokens.len(), "{map} names no file: \"{statement}\"");
    Ok(tokens[i..].join(" "))
}

/// A material from an MTL entry: Kd -> kd (Lambert `albedo`), Ks -> ks,
/// Ns -> shininess (normalized Phong when Ks > 0), Ke -> emission, map_Kd ->
/// diffuse texture (multiplied by Kd, which then defaults to 1, as in the MTL spec).
pub(super) fn mtl_material(
    m: &tobj::Material,
    mtl_dirs: &[PathBuf],
    textures: &mut TextureCache,
) -> Result<Material> {
    let mut texture = |stmt: &String, map: &str, encoding| -> Result<Arc<Texture>> {
        let file = mtl_map_file(stmt, map)?;
        let path = mtl_dirs
            .iter()
            .map(|d| d.join(&file))
            .find(|p| p.is_file())
            .unwrap_or_else(|| mtl_dirs[0].join(&file));
        textures.get(&path, map, encoding)
    };
    let tex = m
        .diffuse_texture
        .as_ref()
        .map(|stmt| texture(stmt, "map_Kd", Encoding::Srgb))
        .transpose()?;
    let default_kd = if tex.is_some() { [1.0; 3] } else { [0.8; 3] };
    // map_d: the rasterizer's alpha, as `alpha_texture` (after Kd's default)
    let tex = match &m.dissolve_texture {
        None => tex,
        Some(stmt) => {
            let mask = texture(stmt, "map_d", Encoding::Linear)?;
            Some(with_alpha_mask(tex, &mask, "map_Kd").with_context(|| format!("map_d {stmt}"))?)
        }
    };
    if m.normal_texture.is_some() {
        eprintln!(
            "warning: MTL material \"{}\": map_Bump/bump is ignored; give the shape a scene \
             `material` with `bump_map` or `normal_map`",
            m.name
        );
    }
    let kd = nonneg_rgb(m.diffuse.unwrap_or(default_kd), "Kd")?;
    let ks = nonneg_rgb(m.specular.unwrap_or([0.0; 3]), "Ks")?;
    let emission = nonneg_rgb(m.emissive.unwrap_or([0.0; 3]), "Ke")?;
    let bsdf = if ks.max_element() > 0.0 {
        let n = m.shininess.unwrap_or(0.0);
        ensure!(
            n.is_finite() && n >= 0.0,
            "Ns must be finite and >= 0, got {n}"
        );
        check_energy(
            kd * texture_max(&tex),
            ks,
            n,
            PhongModel::Phong,
            false,
            ["Kd", "Ks"],
        )
        .map_err(|e| anyhow!("{e}; give the shape a scene `material` to override it"))?;
        Bsdf::Phong(PhongBrdf::new(kd, ks, n, PhongModel::Phong))
    } else {
        let max = kd * tex.as_ref().map_or(Vec3A::ONE, |t| t.max_value());
        ensure!(
            max.max_element() <= 1.0,
            "Kd must be <= 1 per channel, got {max}"
        );
        Bsdf::lambert(kd)
    };
    Ok(Material {
        name: m.name.clone(),
        bsdf,
        diffuse_texture: tex,
        specular_texture: None,
        shininess_texture: None,
        emission,
        two_sided: false,
        one_sided_scattering: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one material of `mtl`, as tobj parses it, with textures looked up
    /// in `scenes/textured/` (which holds `grid.png`).
    fn material(mtl: &str) -> Result<Material> {
        let (mtls, _) = tobj::load_mtl_buf(&mut mtl.as_bytes()).unwrap();
        let [m] = &mtls[..] else {
            panic!("{} materials", mtls.len())
        };
        let dirs = [PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/textured"
        ))];
        mtl_material(m, &dirs, &mut TextureCache::default())
    }

    fn error(mtl: &str) -> String {
        format!("{:#}", material(mtl).unwrap_err())
    }

    #[test]
    fn kd_alone_is_lambert_and_defaults_to_0_8() {
        let m = material("newmtl clay\nKd 0.2 0.4 0.6\n").unwrap();
        assert!(matches!(m.bsdf, Bsdf::Lambert(_)));
        assert_eq!(m.bsdf.diffuse(), Vec3A::new(0.2, 0.4, 0.6));
        assert_eq!(
            (m.name.as_str(), m.emission, m.two_sided),
            ("clay", Vec3A::ZERO, false)
        );
        let m = material("newmtl plain\nNs 10\n").unwrap();
        assert_eq!(m.bsdf.diffuse(), Vec3A::splat(0.8));
    }

    #[test]
    fn ks_makes_normalized_phong_with_ns_as_its_exponent() {
        let m = material("newmtl gloss\nKd 0.3 0.3 0.3\nKs 0.5 0.4 0.5\nNs 40\n").unwrap();
        let Bsdf::Phong(p) = m.bsdf else {
            panic!("not Phong")
        };
        assert_eq!((p.kd, p.ks), (Vec3A::splat(0.3), Vec3A::new(0.5, 0.4, 0.5)));
        assert_eq!((p.exponent, p.model), (40.0, PhongModel::Phong));
        // no Ns: exponent 0
        let m = material("newmtl dull\nKd 0.3 0.3 0.3\nKs 0.5 0.5 0.5\n").unwrap();
        assert!(matches!(m.bsdf, Bsdf::Phong(p) if p.exponent == 0.0));
        // Ks 0 stays Lambert
        let m = material("newmtl matte\nKd 0.3 0.3 0.3\nKs 0 0 0\nNs 40\n").unwrap();
        assert!(matches!(m.bsdf, Bsdf::Lambert(_)));
    }

    #[test]
    fn ke_is_the_emission() {
        let m = material("newmtl lamp\nKd 0 0 0\nKe 5 4 3\n").unwrap();
        assert_eq!(m.emission, Vec3A::new(5.0, 4.0, 3.0));
    }

    #[test]
    fn map_kd_is_the_diffuse_texture_and_kd_then_defaults_to_1() {
        let m = material("newmtl t\nmap_Kd grid.png\n").unwrap();
        assert!(m.diffuse_texture.is_some());
        assert_eq!(m.bsdf.diffuse(), Vec3A::ONE);
        let m = material("newmtl t\nKd 0.5 0.5 0.5\nmap_Kd -bm 0.2 grid.png\n").unwrap();
        assert!(m.diffuse_texture.is_some());
        assert_eq!(m.bsdf.diffuse(), Vec3A::splat(0.5));
        let e = error("newmtl t\nmap_Kd nope.png\n");
        assert!(
            e.contains("map_Kd: texture file ") && e.contains("nope.png not found"),
            "{e}"
        );
    }

    #[test]
    fn materials_that_gain_energy_or_have_bad_values_are_errors() {
        assert_eq!(
            error("newmtl a\nKd 1.2 0 0\n"),
            "Kd must be <= 1 per channel, got [1.2, 0, 0]"
        );
        assert_eq!(
            error("newmtl a\nKd -0.1 0 0\n"),
            "Kd must be finite and >= 0, got [-0.1, 0.0, 0.0]"
        );
        assert_eq!(
            error("newmtl a\nKs 0.1 0.1 0.1\nNs -1\n"),
            "Ns must be finite and >= 0, got -1"
        );
        let e = error("newmtl a\nKd 0.6 0.6 0.6\nKs 0.6 0.6 0.6\nNs 10\n");
        assert!(e.contains("gains energy"), "{e}");
        assert!(
            e.ends_with("give the shape a scene `material` to override it"),
            "{e}"
        );
    }

    #[test]
    fn texture_statements_give_their_file_and_ignore_lookup_neutral_options() {
        let file = |s: &str| mtl_map_file(s, "map_Kd");
        assert_eq!(file("a.png").unwrap(), "a.png");
        assert_eq!(file("tex/my file.png").unwrap(), "tex/my file.png");
        assert_eq!(
            file("-bm 0.5 -blendu on -blendv off -texres 512 -boost 2 a.png").unwrap(),
            "a.png"
        );
        // scale, offset and turbulence only at the identity, with 1 to 3 numbers
        assert_eq!(file("-s 1 1 1 -o 0 0 0 -t 0 a.png").unwrap(), "a.png");
        assert_eq!(file("-clamp off a.png").unwrap(), "a.png");
    }

    #[test]
    fn texture_options_that_would_change_the_lookup_are_errors() {
        let error = |s: &str| mtl_map_file(s, "map_Kd").unwrap_err().to_string();
        assert_eq!(
            error("-s 2 1 1 a.png"),
            "map_Kd option -s 2 is not supported (only -s 1)"
        );
        assert_eq!(
            error("-o 0 0.5 a.png"),
            "map_Kd option -o 0.5 is not supported (only -o 0)"
        );
        assert_eq!(
            error("-clamp on a.png"),
            "map_Kd option -clamp on is not supported (textures repeat)"
        );
        assert_eq!(error("-mm 0 1 a.png"), "map_Kd option -mm is not supported");
        assert_eq!(error("-bm 0.5"), "map_Kd names no file: \"-bm 0.5\"");
    }
}
