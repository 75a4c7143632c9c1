//! `rendeq.Render`: a path-traced film with what made it, its arrays for
//! numpy, the EXR the CLI writes, and exact merges.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use numpy::ndarray::{Array2, Array3};
use numpy::{PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rendeq::film::{Film, Pixel};
use rendeq::image_io::{Plane, write_png};
use rendeq::render::RenderStats;
use rendeq::render_state::{Part, RenderState, merge as merge_states, write_render_exr};

use crate::convert::{OrRaise, error};

/// A path-traced image: the pixel means, the variance of each mean, the
/// first-hit AOVs, the sample range and what made it. Made by
/// `Scene.render` and `rendeq.merge`.
#[pyclass(module = "rendeq", frozen)]
pub struct Render {
    pub(crate) state: RenderState,
    pub(crate) film: Film,
    stats: Option<RenderStats>,
}

impl Render {
    pub(crate) fn new(state: RenderState, stats: Option<RenderStats>) -> PyResult<Self> {
        let film = state.film.film().or_raise()?;
        Ok(Self { state, film, stats })
    }

    fn shape(&self) -> (usize, usize) {
        (self.film.height as usize, self.film.width as usize)
    }

    /// A plane as an (H, W, 3) float32 array: the buffer is handed to numpy,
    /// not copied.
    fn rgb<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Pixel) -> glam::DVec3,
    ) -> Bound<'py, PyArray3<f32>> {
        plane_array(py, self.shape(), self.film.plane(f))
    }
}

/// An (H, W, 3) float32 array that owns `plane`'s buffer.
pub(crate) fn plane_array<'py>(
    py: Python<'py>,
    (h, w): (usize, usize),
    plane: Plane,
) -> Bound<'py, PyArray3<f32>> {
    let flat: Vec<f32> = plane.into_flattened();
    let a = Array3::from_shape_vec((h, w, 3), flat).expect("a plane has h * w pixels");
    PyArray3::from_owned_array(py, a)
}

#[pymethods]
impl Render {
    /// The pixel means (the estimates of the pixel integrals), an (H, W, 3)
    /// float32 array of linear RGB radiance: the EXR's R, G, B.
    #[getter]
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        self.rgb(py, |p| p.beauty.mean)
    }

    /// The variance of each pixel's mean (its squared standard error), an
    /// (H, W, 3) float32 array: the EXR's variance.R/G/B. NaN where it is
    /// unknown: fewer than two samples, or an empty replicate of the Sobol
    /// sampler (fewer than 4).
    #[getter]
    fn variance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        self.rgb(py, |p| p.beauty.variance)
    }

    /// The other layers, as arrays: `albedo` and `normal` (first-hit means,
    /// (H, W, 3) float32), `samples` (the sample count of each pixel, (H, W)
    /// uint32), and with `layers=True` `emitted`, `direct`, `indirect` and
    /// their `*_variance`.
    #[getter]
    fn aovs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("albedo", self.rgb(py, |p| p.albedo))?;
        d.set_item("normal", self.rgb(py, |p| p.normal))?;
        let counts: Vec<u32> = self.film.pixels.iter().map(|p| p.n).collect();
        let counts = Array2::from_shape_vec(self.shape(), counts).expect("h * w pixels");
        d.set_item("samples", PyArray2::from_owned_array(py, counts))?;
        if self.state.identity.settings.layers {
            type Get = fn(&rendeq::film::PixelLayers) -> &rendeq::film::Moments;
            let layers: [(&str, Get); 3] = [
                ("emitted", |p| &p.emitted),
                ("direct", |p| &p.direct),
                ("indirect", |p| &p.indirect),
            ];
            for (name, get) in layers {
                let plane = |f: fn(&rendeq::film::Moments) -> glam::DVec3| {
                    plane_array(py, self.shape(), self.film.layer_plane(|l| f(get(l))))
                };
                d.set_item(name, plane(|m| m.mean))?;
                d.set_item(format!("{name}_variance"), plane(|m| m.variance))?;
            }
        }
        Ok(d)
    }

    /// The sample indices this image holds in every pixel, `(start, end)`
    /// with `end` exclusive (as `render --samples A..B`).
    #[getter]
    fn samples(&self) -> (u32, u32) {
        let r = &self.state.ranges;
        (r[0].start, r[r.len() - 1].end)
    }

    /// Image width and height in pixels.
    #[getter]
    fn resolution(&self) -> (u32, u32) {
        (self.film.width, self.film.height)
    }

    /// What made the image, as the EXR header's `provenance` holds it:
    /// `rendeq.version`, `rendeq.commit`, `rendeq.scene`, `rendeq.scene_hash`,
    /// `rendeq.files`, `rendeq.seed`, `rendeq.samples`, `rendeq.sampler`, ...
    #[getter]
    fn provenance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.state.identity.provenance(&self.state.ranges).entries {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The mean of the image over the pixels with samples, (R, G, B).
    #[getter]
    fn image_mean(&self) -> (f64, f64, f64) {
        self.film.image_mean().into()
    }

    /// The standard error of `image_mean`, (R, G, B): NaN when a pixel has
    /// fewer than two samples.
    #[getter]
    fn image_mean_standard_error(&self) -> (f64, f64, f64) {
        self.film.image_mean_standard_error().into()
    }

    /// How the render ran (not part of the image): `wall_seconds` of the
    /// sampling, `bvh_build_seconds`, `samples`, `rays`, and the paths
    /// `truncated` at the vertex limit and samples `nonfinite` (both
    /// warnings of `rendeq render`). None for a merge.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.stats else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("wall_seconds", s.wall.as_secs_f64())?;
        d.set_item("bvh_build_seconds", s.bvh_build.as_secs_f64())?;
        d.set_item("samples", s.samples)?;
        d.set_item("rays", s.rays)?;
        d.set_item("truncated", s.truncated)?;
        d.set_item("nonfinite", s.nonfinite)?;
        Ok(Some(d))
    }

    /// Writes the image: `.exr`, the file `rendeq render` writes (every
    /// channel, the provenance in its header); `.png`, the tone-mapped
    /// means at `exposure` stops. Whole or not at all.
    #[pyo3(signature = (path, exposure = 0.0))]
    fn save(&self, py: Python<'_>, path: PathBuf, exposure: f32) -> PyResult<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let (state, film) = (&self.state, &self.film);
        match ext.as_deref() {
            Some("exr") => py
                .detach(|| write_render_exr(&path, film, &state.identity, &state.ranges))
                .or_raise(),
            Some("png") => py
                .detach(|| write_png(&path, film.width, film.height, &film.beauty(), exposure))
                .or_raise(),
            _ => Err(error(format!(
                "{}: give a path ending in .exr or .png",
                path.display()
            ))),
        }
    }

    fn __repr__(&self) -> String {
        let (a, b) = self.samples();
        format!(
            "<rendeq.Render {}x{} samples {a}..{b} of {}>",
            self.film.width,
            self.film.height,
            self.state
                .identity
                .origin
                .get("rendeq.scene")
                .unwrap_or("?")
        )
    }
}

/// Merges renders of sample ranges of one render (same scene, seed and
/// settings; ranges that neither overlap nor leave a gap) into one: the
/// same bits as one render of the union, as `rendeq merge` does.
#[pyfunction]
pub fn merge(py: Python<'_>, renders: Vec<Bound<'_, Render>>) -> PyResult<Render> {
    let parts: Vec<Part> = renders
        .iter()
        .enumerate()
        .map(|(i, r)| Part {
            path: PathBuf::from(format!("renders[{i}]")),
            state: r.get().state.clone(),
        })
        .collect();
    let merged = py.detach(|| merge_states(parts, false)).or_raise()?;
    Render::new(merged, None)
}

/// Runs `work` on another thread with the GIL released, checking for
/// Python signals every 50 ms: on Ctrl-C it sets `stop` (the render ends
/// after the rows in flight), waits for the work, and raises
/// KeyboardInterrupt.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &Arc<AtomicBool>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let done = AtomicBool::new(false);
    let waiter = std::thread::current();
    std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let out = work();
            done.store(true, Ordering::Release);
            waiter.unpark();
            out
        });
        loop {
            py.detach(|| {
                if !done.load(Ordering::Acquire) {
                    std::thread::park_timeout(Duration::from_millis(50));
                }
            });
            if done.load(Ordering::Acquire) {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                // the rows in flight finish; nothing is written
                py.detach(|| {
                    let _ = handle.join();
                });
                return Err(e);
            }
        }
        match handle.join() {
            Ok(out) => Ok(out),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}
