//! The suite's error-bar rows (`src/validate/error_bars.rs`): on the quick
//! suite's renders they pass, to the bit the same on the same films, and
//! with the films' variance of the mean planted wrong (scaled by 0.71
//! everywhere, by 0.5 at low spp, or the sample variance divided by n
//! instead of n - 1) the rows that can see it fail.

mod common;

use rendeq::film::Film;
use rendeq::render::{RenderOptions, path_trace_scene};
use rendeq::sampler::SamplerKind::{self, Independent, Sobol};
use rendeq::scene::Scene;
use rendeq::settings::Strategy;
use rendeq::validate::Level;
use rendeq::validate::check::Check;
use rendeq::validate::error_bars::{render_films, rows_of};

fn render(scene: &Scene) -> anyhow::Result<Film> {
    let mut s = common::reseed(scene.clone());
    s.render.seed = s.render.seed.wrapping_add(scene.render.seed);
    s.render.strategy = Strategy::Mis;
    let opts = RenderOptions {
        threads: Some(2),
        ..Default::default()
    };
    Ok(path_trace_scene(&s, &opts)?.0)
}

/// The films with every pixel's variance of the mean scaled by `f(n)` (n
/// its sample count).
fn planted(films: &[(u32, Vec<Film>)], f: impl Fn(f64) -> f64) -> Vec<(u32, Vec<Film>)> {
    replaced(films, |p| p.beauty.variance * f(p.n as f64))
}

/// The films with every pixel's variance of the mean replaced by `v(pixel)`.
fn replaced(
    films: &[(u32, Vec<Film>)],
    v: impl Fn(&rendeq::film::Pixel) -> glam::DVec3,
) -> Vec<(u32, Vec<Film>)> {
    films
        .iter()
        .map(|(spp, fs)| {
            let fs = fs
                .iter()
                .map(|film| {
                    let mut film = film.clone();
                    for p in &mut film.pixels {
                        p.beauty.variance = v(p);
                    }
                    film
                })
                .collect();
            (*spp, fs)
        })
        .collect()
}

/// Judged as in a suite of about 100 statistical rows.
fn judged(mut rows: Vec<Check>) -> Vec<Check> {
    let alpha_row = rendeq::validate::stats::sidak(rendeq::validate::ALPHA, 100);
    for r in &mut rows {
        r.judge(alpha_row);
    }
    rows
}

fn show(rows: &[Check]) -> String {
    rows.iter()
        .map(|r| {
            format!(
                "{}: measured {:.4} expected {:.4} z {:+.2} ({})\n",
                r.name,
                r.measured,
                r.expected,
                r.z,
                if r.pass { "pass" } else { "FAIL" }
            )
        })
        .collect()
}

/// The quick suite's renders with `sampler` and their rows, which must be
/// the four error-bar rows, all passing.
fn right_rows(sampler: SamplerKind) -> (Vec<(u32, Vec<Film>)>, Vec<Check>) {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let films = render_films(&dir, Level::Quick, sampler, &render).unwrap();
    let good = judged(rows_of(&films, sampler).unwrap());
    println!("right:\n{}", show(&good));
    assert_eq!(good.len(), 4, "{}", show(&good));
    assert!(good.iter().all(|r| r.pass), "{}", show(&good));
    (films, good)
}

#[test]
fn error_bars_pass_when_right_and_fail_when_planted_wrong() {
    let (films, good) = right_rows(Independent);
    assert!(good.iter().all(|r| !r.expected_from.is_empty()));
    // the same films give the same rows, to the bit
    let again = rows_of(&films, Independent).unwrap();
    for (a, b) in good.iter().zip(&again) {
        assert_eq!(a.measured.to_bits(), b.measured.to_bits(), "{}", a.name);
        assert_eq!(a.z.to_bits(), b.z.to_bits(), "{}", a.name);
    }

    // the variance of the mean 0.71 of the truth: error bars 16 % too small
    let scaled = judged(rows_of(&planted(&films, |_| 0.71), Independent).unwrap());
    println!("variance x 0.71:\n{}", show(&scaled));
    assert!(scaled.iter().all(|r| !r.pass), "{}", show(&scaled));

    // error bars 29 % too small (the variance x 0.5) at 2 and 4 spp only:
    // the spread rows at 2 and 4 spp fail, the 64-spp rows cannot see it
    let low = judged(
        rows_of(
            &planted(&films, |n| if n <= 4.0 { 0.5 } else { 1.0 }),
            Independent,
        )
        .unwrap(),
    );
    println!("variance x 0.5 at 4 spp and less:\n{}", show(&low));
    let pass: Vec<bool> = low.iter().map(|r| r.pass).collect();
    assert_eq!(pass, [false, false, true, true], "{}", show(&low));

    // M2 / n instead of M2 / (n - 1): 0.5 of the variance at 2 spp (error
    // bars 29 % too small), 0.75 at 4, 63 / 64 at 64
    let biased = judged(rows_of(&planted(&films, |n| (n - 1.0) / n), Independent).unwrap());
    println!("sample variance over n:\n{}", show(&biased));
    assert!(!biased[0].pass && !biased[1].pass, "{}", show(&biased));
}

/// The Sobol sampler's error bars, the spread of its replicate means, pass
/// against the spread of independent renders; scaled by 0.71 they fail, and
/// so does the samples' own spread M2 / (n (n - 1)), the variance this
/// sampler reported before it drew replicates (too large: the points of a
/// scrambled net are negatively correlated).
#[test]
fn sobol_error_bars_are_the_replicates_spread() {
    let (films, _) = right_rows(Sobol);
    assert!(
        films
            .iter()
            .all(|(_, fs)| fs[0].pixels[0].beauty.dof == 3.0)
    );

    let scaled = judged(rows_of(&planted(&films, |_| 0.71), Sobol).unwrap());
    println!("variance x 0.71:\n{}", show(&scaled));
    assert!(scaled.iter().all(|r| !r.pass), "{}", show(&scaled));

    let own = replaced(&films, |p| p.beauty.m2 / (p.n as f64 * (p.n as f64 - 1.0)));
    let own = judged(rows_of(&own, Sobol).unwrap());
    println!("the samples' own spread:\n{}", show(&own));
    assert!(!own[2].pass, "{}", show(&own));
    assert!(own[2].measured < 0.85, "{}", show(&own));
}
