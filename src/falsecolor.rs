//! Signed false colour for residual maps: a diverging blue-white-red ramp
//! (the end colours of ColorBrewer's RdBu), symmetric about zero, so a reader
//! sees at once where a value is too high (red) and too low (blue).

use glam::Vec3;

/// ColorBrewer RdBu end points and centre, in display sRGB.
const BLUE: Vec3 = Vec3::new(0.019_6, 0.188, 0.380);
const WHITE: Vec3 = Vec3::new(0.969, 0.969, 0.969);
const RED: Vec3 = Vec3::new(0.404, 0.0, 0.122);
const MID_BLUE: Vec3 = Vec3::new(0.263, 0.576, 0.765);
const MID_RED: Vec3 = Vec3::new(0.839, 0.376, 0.302);

/// Display colour (sRGB in [0, 1]) of `value` on a scale of +-`range`.
pub(crate) fn diverging(value: f64, range: f64) -> Vec3 {
    let t = if range > 0.0 {
        (value / range).clamp(-1.0, 1.0) as f32
    } else {
        0.0
    };
    let (a, b, c, s) = if t < 0.0 {
        (WHITE, MID_BLUE, BLUE, -t)
    } else {
        (WHITE, MID_RED, RED, t)
    };
    if s < 0.5 {
        a.lerp(b, s * 2.0)
    } else {
        b.lerp(c, (s - 0.5) * 2.0)
    }
}

/// An RGB8 image of `values` (row-major, `width` wide) in false colour, with a
/// scale bar (the ramp from -range to +range, left to right) appended below.
pub(crate) fn signed_map_with_bar(values: &[f64], width: u32, range: f64) -> (u32, u32, Vec<u8>) {
    let height = (values.len() / width as usize) as u32;
    let bar_gap = 4u32.max(height / 40);
    let bar_h = 10u32.max(height / 16);
    let total_h = height + bar_gap + bar_h;
    let mut bytes = Vec::with_capacity((width * total_h * 3) as usize);
    let to8 = |c: Vec3| [c.x, c.y, c.z].map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
    for v in values {
        bytes.extend(to8(diverging(*v, range)));
    }
    bytes.extend(std::iter::repeat_n(255u8, (width * bar_gap * 3) as usize));
    for _ in 0..bar_h {
        for x in 0..width {
            let v = (2.0 * (x as f64 + 0.5) / width as f64 - 1.0) * range;
            bytes.extend(to8(diverging(v, range)));
        }
    }
    (width, total_h, bytes)
}

/// The symmetric range for a residual map: the 99th percentile of |value|, so
/// a few extreme pixels (noise on edges) do not wash out the rest.
pub(crate) fn robust_range(values: &[f64]) -> f64 {
    let mut a: Vec<f64> = values
        .iter()
        .map(|v| v.abs())
        .filter(|v| v.is_finite())
        .collect();
    if a.is_empty() {
        return 0.0;
    }
    a.sort_by(|x, y| x.total_cmp(y));
    a[((a.len() - 1) as f64 * 0.99) as usize].max(1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_white_at_zero_and_saturates_at_the_range() {
        assert_eq!(diverging(0.0, 1.0), WHITE);
        assert_eq!(diverging(5.0, 1.0), RED);
        assert_eq!(diverging(-1.0, 1.0), BLUE);
        assert!(
            diverging(0.3, 1.0).x > diverging(0.3, 1.0).z,
            "positive is red"
        );
        assert!(
            diverging(-0.3, 1.0).z > diverging(-0.3, 1.0).x,
            "negative is blue"
        );
    }

    #[test]
    fn map_has_the_bar_below_and_robust_range_ignores_outliers() {
        let values: Vec<f64> = (0..400)
            .map(|i| if i == 7 { 1e6 } else { (i % 10) as f64 / 10.0 })
            .collect();
        let r = robust_range(&values);
        assert!((r - 0.9).abs() < 1e-12, "{r}");
        let (w, h, bytes) = signed_map_with_bar(&values, 20, r);
        assert_eq!(w, 20);
        assert!(h > 20);
        assert_eq!(bytes.len(), (w * h * 3) as usize);
    }
}
