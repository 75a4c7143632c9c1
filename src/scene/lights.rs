//! Reading `[[light]]` entries and the `[raster]` table into their validated forms.

use anyhow::{Result, ensure};
use glam::Vec3A;

use super::file::{AmbientDesc, LightDesc, RasterDesc};
use super::raster_inputs::{OutputMode, RasterSettings};
use crate::light::punctual::{PunctualKind, PunctualLight};

fn rgb(a: [f32; 3], what: &str) -> Result<Vec3A> {
    ensure!(
        a.iter().all(|x| x.is_finite() && *x >= 0.0),
        "{what} must be finite and >= 0, got {a:?}"
    );
    Ok(Vec3A::from_array(a))
}

fn unit(a: [f32; 3], what: &str) -> Result<Vec3A> {
    let v = Vec3A::from_array(a);
    ensure!(
        v.is_finite() && v.length_squared() > 0.0,
        "{what} must be a finite, non-zero vector, got {a:?}"
    );
    Ok(v.normalize())
}

fn point(a: [f32; 3], what: &str) -> Result<Vec3A> {
    ensure!(
        a.iter().all(|x| x.is_finite()),
        "{what} must be finite, got {a:?}"
    );
    Ok(Vec3A::from_array(a))
}

fn attenuation(a: [f32; 3]) -> Result<[f32; 3]> {
    ensure!(
        a.iter().all(|x| x.is_finite() && *x >= 0.0) && a.iter().any(|x| *x > 0.0),
        "attenuation [sc, sl, sq] must be finite, >= 0 and not all zero, got {a:?}"
    );
    Ok(a)
}

fn ambient(a: &Option<AmbientDesc>, color: Vec3A) -> Result<Vec3A> {
    match *a {
        None => Ok(Vec3A::ZERO),
        Some(AmbientDesc::Scalar(s)) => {
            ensure!(
                s.is_finite() && s >= 0.0,
                "ambient must be finite and >= 0, got {s}"
            );
            Ok(s * color)
        }
        Some(AmbientDesc::Rgb(c)) => rgb(c, "ambient"),
    }
}

fn intensity(color: [f32; 3], intensity: f32) -> Result<(Vec3A, Vec3A)> {
    let color = rgb(color, "color")?;
    ensure!(
        intensity.is_finite() && intensity >= 0.0,
        "intensity must be finite and >= 0, got {intensity}"
    );
    Ok((color, color * intensity))
}

/// Validates one `[[light]]`: the light and its ambient intensity I_amb
/// (the rasterizer's).
pub(super) fn punctual_light(d: &LightDesc) -> Result<(PunctualLight, Vec3A)> {
    match d {
        LightDesc::Directional {
            direction,
            color,
            intensity: i,
            ambient: a,
            ..
        } => {
            let (color, intensity) = intensity(*color, *i)?;
            Ok((
                PunctualLight {
                    kind: PunctualKind::Directional {
                        direction: unit(*direction, "direction")?,
                    },
                    intensity,
                },
                ambient(a, color)?,
            ))
        }
        LightDesc::Point {
            position,
            color,
            intensity: i,
            attenuation: att,
            ambient: a,
            ..
        } => {
            let (color, intensity) = intensity(*color, *i)?;
            Ok((
                PunctualLight {
                    kind: PunctualKind::Point {
                        position: point(*position, "position")?,
                        attenuation: attenuation(*att)?,
                    },
                    intensity,
                },
                ambient(a, color)?,
            ))
        }
        LightDesc::Spot {
            position,
            direction,
            color,
            intensity: i,
            attenuation: att,
            beam_width,
            cut_off_angle,
            ambient: a,
            ..
        } => {
            let (color, intensity) = intensity(*color, *i)?;
            ensure!(
                cut_off_angle.is_finite() && *cut_off_angle > 0.0 && *cut_off_angle <= 180.0,
                "cut_off_angle must be in (0, 180] degrees, got {cut_off_angle}"
            );
            ensure!(
                beam_width.is_finite() && *beam_width >= 0.0 && beam_width <= cut_off_angle,
                "beam_width must be in [0, cut_off_angle = {cut_off_angle}] degrees, got {beam_width}"
            );
            Ok((
                PunctualLight {
                    kind: PunctualKind::Spot {
                        position: point(*position, "position")?,
                        attenuation: attenuation(*att)?,
                        direction: unit(*direction, "direction")?,
                        beam_width: beam_width.to_radians(),
                        cut_off: cut_off_angle.to_radians(),
                    },
                    intensity,
                },
                ambient(a, color)?,
            ))
        }
    }
}

/// Validates the `[raster]` table.
pub(super) fn raster_settings(d: &RasterDesc) -> Result<RasterSettings> {
    ensure!(
        (1..=16).contains(&d.supersampling),
        "[raster] supersampling must be in 1..=16 (samples per axis), got {}",
        d.supersampling
    );
    ensure!(
        (3..=4096).contains(&d.sphere_segments),
        "[raster] sphere_segments must be in 3..=4096, got {}",
        d.sphere_segments
    );
    Ok(RasterSettings {
        headlight: d.headlight,
        ambient: rgb(d.ambient, "[raster] ambient")?,
        model: d.model,
        shading: d.shading,
        output: if d.clamp {
            OutputMode::Clamp
        } else {
            OutputMode::Scale
        },
        backface_culling: d.backface_culling,
        supersampling: d.supersampling,
        sphere_segments: d.sphere_segments,
        radiometric: false,
    })
}
