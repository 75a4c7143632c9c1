//! Probe pixels, chosen from the scene rather than by hand, so every scene
//! gets them and nobody picks the pixels that flatter the ambient term.
//!
//! Candidates are pixels away from object edges ([`super::pixels::interior_mask`])
//! on a grid of stride max(1, max(W, H) / 64), whose surface reflects in every
//! channel (k_amb >= 0.05). For each, the incident indirect light
//! E = mean(target) / mean(k_amb / pi) over its 3x3 block (what I_amb would
//! have to be there) and its openness ([`super::pixels::openness`]) are
//! measured. Then, each at least 4 pixels from the ones before:
//! - `crevice`: the least open candidate (a corner or crevice), darker E first;
//! - `open`: the most open candidate, nearest the image centre first;
//! - `colour bleeding`: the candidate whose E differs most in hue from the
//!   fitted global ambient (largest angle between the RGB vectors), among
//!   surfaces with k_amb >= 0.2 in every channel (so E is not noise over a
//!   tiny reflectance);
//! - `brightest indirect`: the largest luminance of E.

use glam::DVec3;

use super::analysis::{ProbeSite, lum};

/// Stride of the candidate grid for an image of `w` x `h` pixels.
pub(crate) fn stride(w: u32, h: u32) -> u32 {
    (w.max(h) / 64).max(1)
}

/// One candidate pixel and what was measured there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    pub x: u32,
    pub y: u32,
    pub(crate) openness: f32,
    /// Incident indirect light (I_amb units).
    pub(crate) incident: DVec3,
    /// Smallest channel of k_amb.
    pub(crate) k_min: f64,
}

/// The mean of `v` over the 3x3 block around (x, y), clipped to the image.
fn block_mean(v: &[DVec3], width: u32, height: u32, x: u32, y: u32) -> DVec3 {
    let mut s = DVec3::ZERO;
    let mut n = 0.0;
    for yy in y.saturating_sub(1)..=(y + 1).min(height - 1) {
        for xx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
            s += v[(yy * width + xx) as usize];
            n += 1.0;
        }
    }
    s / n
}

/// The candidates of an image, with `openness(i)` measured only for them.
pub(crate) fn candidates(
    width: u32,
    height: u32,
    interior: &[bool],
    target: &[DVec3],
    k_amb: &[DVec3],
    openness: impl Fn(usize) -> f32 + Sync,
) -> Vec<Candidate> {
    use rayon::prelude::*;
    let s = stride(width, height);
    let sites: Vec<(u32, u32)> = (0..height)
        .step_by(s as usize)
        .flat_map(|y| (0..width).step_by(s as usize).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let i = (y * width + x) as usize;
            interior[i] && k_amb[i].min_element() >= 0.05
        })
        .collect();
    sites
        .into_par_iter()
        .map(|(x, y)| {
            let t = block_mean(target, width, height, x, y);
            let k = block_mean(k_amb, width, height, x, y) / std::f64::consts::PI;
            let i = (y * width + x) as usize;
            Candidate {
                x,
                y,
                openness: openness(i),
                incident: t / k,
                k_min: k_amb[i].min_element(),
            }
        })
        .collect()
}

/// Angle between two colours as RGB vectors (0 for black).
fn hue_angle(a: DVec3, b: DVec3) -> f64 {
    let d = a.length() * b.length();
    if d > 0.0 {
        (a.dot(b) / d).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    }
}

/// Picks the probes (see the module docs); `fitted` is the global ambient.
pub(crate) fn choose(
    cands: &[Candidate],
    width: u32,
    height: u32,
    fitted: DVec3,
) -> Vec<ProbeSite> {
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let centre = |c: &Candidate| (c.x as f64 + 0.5 - cx).hypot(c.y as f64 + 0.5 - cy);
    let mut out: Vec<ProbeSite> = Vec::new();
    type Key = fn(&Candidate, f64, DVec3) -> (f64, f64);
    // (primary, tie-break): the smallest key wins
    let rules: [(&str, &str, bool, Key); 4] = [
        (
            "crevice",
            "least open surface (most occluded hemisphere within the openness radius)",
            false,
            |c, _, _| (c.openness as f64, lum(c.incident)),
        ),
        (
            "open",
            "most open surface (least occluded hemisphere), nearest the image centre",
            false,
            |c, d, _| (-(c.openness as f64), d),
        ),
        (
            "colour bleeding",
            "incident indirect light most different in hue from the fitted ambient",
            true,
            |c, _, f| (-hue_angle(c.incident, f), 0.0),
        ),
        (
            "brightest indirect",
            "brightest incident indirect light",
            false,
            |c, _, _| (-lum(c.incident), 0.0),
        ),
    ];
    for (kind, rule, needs_white, key) in rules {
        let best = cands
            .iter()
            .filter(|c| !needs_white || c.k_min >= 0.2)
            .filter(|c| {
                out.iter()
                    .all(|p| p.x.abs_diff(c.x).max(p.y.abs_diff(c.y)) >= 4)
            })
            .min_by(|a, b| {
                key(a, centre(a), fitted)
                    .partial_cmp(&key(b, centre(b), fitted))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
        if let Some(c) = best {
            out.push(ProbeSite {
                kind,
                rule,
                x: c.x,
                y: c.y,
                openness: c.openness,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(x: u32, openness: f32, incident: DVec3) -> Candidate {
        Candidate {
            x,
            y: 0,
            openness,
            incident,
            k_min: 0.5,
        }
    }

    #[test]
    fn each_rule_picks_its_pixel_and_probes_stay_apart() {
        let grey = DVec3::splat(1.0);
        let c = vec![
            cand(0, 0.2, grey),
            cand(2, 0.1, grey), // crevice
            cand(10, 1.0, grey),
            cand(20, 1.0, grey), // open: nearer the centre (x = 16)
            cand(30, 0.8, DVec3::new(2.0, 0.5, 0.5)), // colour bleeding
            cand(40, 0.8, DVec3::splat(3.0)),
            cand(41, 0.8, DVec3::splat(3.5)), // brightest
        ];
        let p = choose(&c, 32, 1, grey);
        let got: Vec<(&str, u32)> = p.iter().map(|p| (p.kind, p.x)).collect();
        assert_eq!(
            got,
            vec![
                ("crevice", 2),
                ("open", 20),
                ("colour bleeding", 30),
                ("brightest indirect", 41)
            ]
        );
        // a pixel next to a chosen one is never chosen
        let close = vec![cand(0, 0.1, grey), cand(1, 1.0, grey), cand(9, 0.9, grey)];
        let p = choose(&close, 32, 1, grey);
        assert_eq!((p[0].x, p[1].x), (0, 9));
    }
}
