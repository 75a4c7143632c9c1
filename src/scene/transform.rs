//! A shape's `transform`: the object-to-world matrix, checked to be finite,
//! affine and not singular.

use anyhow::{Result, ensure};
use glam::{Affine3A, Mat4, Quat, Vec3};

use super::file::{Scale, TransformDesc};
use super::values::{finite3, v3};

/// Object-to-world transform: `matrix`, or scale, then rotate, then translate.
pub(crate) fn transform(t: &Option<TransformDesc>) -> Result<Affine3A> {
    let Some(t) = t else {
        return Ok(Affine3A::IDENTITY);
    };
    let m = if let Some(m) = t.matrix {
        ensure!(
            t.scale.is_none() && t.rotate.is_none() && t.translate.is_none(),
            "transform: give either `matrix` or scale/rotate/translate, not both"
        );
        ensure!(
            m.iter().all(|x| x.is_finite()),
            "transform.matrix must be finite"
        );
        let mat = Mat4::from_cols_array(&m).transpose(); // file is row-major
        ensure!(
            mat.row(3).abs_diff_eq(glam::Vec4::W, 1e-6),
            "transform.matrix must be affine (last row 0 0 0 1), got {}",
            mat.row(3)
        );
        Affine3A::from_mat4(mat)
    } else {
        let s = match &t.scale {
            None => Vec3::ONE,
            Some(Scale::Uniform(s)) => Vec3::splat(*s),
            Some(Scale::PerAxis(a)) => v3(*a),
        };
        let q = match &t.rotate {
            None => Quat::IDENTITY,
            Some(r) => {
                let axis = finite3(r.axis, "transform.rotate.axis")?.normalize_or_zero();
                ensure!(axis != Vec3::ZERO, "transform.rotate.axis must not be zero");
                ensure!(r.angle.is_finite(), "transform.rotate.angle must be finite");
                Quat::from_axis_angle(axis, r.angle.to_radians())
            }
        };
        let tr = finite3(t.translate.unwrap_or([0.0; 3]), "transform.translate")?;
        Affine3A::from_scale_rotation_translation(s, q, tr)
    };
    // Singular relative to its scale: |det| over the product of the column
    // lengths (at most 1, by Hadamard's inequality) measures how far the axes
    // are from collapsing, whatever the units (a scale of 1e-4 is fine).
    let det = m.matrix3.determinant();
    let lengths = m.matrix3.x_axis.length() * m.matrix3.y_axis.length() * m.matrix3.z_axis.length();
    ensure!(
        det.is_finite() && lengths > 0.0 && det.abs() / lengths > 1e-6,
        "transform is singular (determinant {det}, {:.1e} of its columns' length product)",
        det.abs() / lengths
    );
    Ok(m)
}
