//! Mitsuba's `<transform>`: `lookat`, `matrix`, `translate`, `rotate` and
//! `scale`, each applied after the ones before it (M = T_n ... T_1), as
//! Mitsuba 3's parser composes them.

use anyhow::{Result, anyhow, bail};
use glam::{Affine3A, Mat4, Vec3};

use super::xml::{Node, parse_f32, parse_list, point_of};

/// The affine map of a `<transform>` element.
pub fn to_world(t: &Node) -> Result<Affine3A> {
    let mut m = Affine3A::IDENTITY;
    for c in &t.children {
        let step = match c.tag.as_str() {
            "lookat" => look_at(c)?,
            "matrix" => {
                let v = c
                    .attr("value")
                    .ok_or_else(|| anyhow!("{}: <matrix> needs value", c.place))?;
                let n = parse_list(v).map_err(|e| anyhow!("{}: {e}", c.place))?;
                let rows: [f32; 16] = match n.len() {
                    16 => n.try_into().expect("16 numbers"),
                    9 => [
                        n[0], n[1], n[2], 0.0, n[3], n[4], n[5], 0.0, n[6], n[7], n[8], 0.0, 0.0,
                        0.0, 0.0, 1.0,
                    ],
                    k => bail!("{}: <matrix> needs 16 (or 9) numbers, got {k}", c.place),
                };
                let m4 = Mat4::from_cols_array(&rows).transpose();
                if m4.row(3) != glam::Vec4::W {
                    bail!(
                        "{}: a projective <matrix> (its last row is not 0 0 0 1) is not an object transform",
                        c.place
                    );
                }
                Affine3A::from_mat4(m4)
            }
            "translate" => Affine3A::from_translation(vector(c, 0.0)?),
            "scale" => {
                let s = if c.attr("value").is_some() {
                    vector(c, 1.0)?
                } else {
                    let k = |a: &str| c.attr(a).map_or(Ok(1.0), parse_f32);
                    Vec3::new(k("x")?, k("y")?, k("z")?)
                };
                Affine3A::from_scale(s)
            }
            "rotate" => {
                let axis = vector(c, 0.0)?;
                let angle = c
                    .attr("angle")
                    .ok_or_else(|| anyhow!("{}: <rotate> needs angle (degrees)", c.place))
                    .and_then(parse_f32)?;
                if axis.length_squared() == 0.0 {
                    bail!("{}: <rotate> needs a non-zero axis", c.place);
                }
                Affine3A::from_axis_angle(axis.normalize(), angle.to_radians())
            }
            other => bail!(
                "{}: <{other}> in a <transform> is not one of lookat, matrix, translate, rotate, scale",
                c.place
            ),
        };
        m = step * m;
    }
    Ok(m)
}

/// `value="x, y, z"` or `x`, `y`, `z` attributes, each `default` when absent.
fn vector(c: &Node, default: f32) -> Result<Vec3> {
    if c.attr("value").is_some() {
        return point_of(c).map(Vec3::from);
    }
    let k = |a: &str| c.attr(a).map_or(Ok(default), parse_f32);
    Ok(Vec3::new(k("x")?, k("y")?, k("z")?))
}

/// The point `attr` (`origin`, `target`, `up`) of a `<lookat>`, if given.
pub fn lookat_point(c: &Node, attr: &str) -> Result<Option<Vec3>> {
    let Some(v) = c.attr(attr) else {
        return Ok(None);
    };
    let n = parse_list(v).map_err(|e| anyhow!("{}: {attr}: {e}", c.place))?;
    match n.as_slice() {
        [x, y, z] => Ok(Some(Vec3::new(*x, *y, *z))),
        _ => bail!("{}: {attr}: expected 3 numbers, got \"{v}\"", c.place),
    }
}

/// A `<lookat>`'s `up`; absent (or zero), Mitsuba's choice: the first
/// tangent of `coordinate_system` at the view direction.
pub fn lookat_up(c: &Node, origin: Vec3, target: Vec3) -> Result<Vec3> {
    match lookat_point(c, "up")? {
        Some(up) if up != Vec3::ZERO => Ok(up),
        _ => Ok(first_tangent((target - origin).normalize_or_zero())),
    }
}

/// The first vector of Mitsuba 3's `coordinate_system(n)` (Duff et al.,
/// "Building an Orthonormal Basis, Revisited", JCGT 2017).
fn first_tangent(n: Vec3) -> Vec3 {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x)
}

/// Mitsuba 3's `Transform4f::look_at`: columns (left, up, dir, origin), with
/// dir = normalize(target - origin), left = normalize(up x dir) and
/// up = dir x left.
fn look_at(c: &Node) -> Result<Affine3A> {
    let p = |a: &str| -> Result<Vec3> {
        lookat_point(c, a)?.ok_or_else(|| anyhow!("{}: <lookat> needs {a}", c.place))
    };
    let origin = p("origin")?;
    let target = p("target")?;
    let up = lookat_up(c, origin, target)?;
    let dir = (target - origin).normalize_or_zero();
    let left = up.cross(dir).normalize_or_zero();
    if dir == Vec3::ZERO || left == Vec3::ZERO {
        bail!(
            "{}: <lookat> with origin = target or up parallel to the view",
            c.place
        );
    }
    let new_up = dir.cross(left);
    Ok(Affine3A::from_cols(
        left.into(),
        new_up.into(),
        dir.into(),
        origin.into(),
    ))
}
