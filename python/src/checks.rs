//! The verdicts and files: `rendeq.diff`, `rendeq.validate`, and reading
//! rendeq's EXRs (`read_exr`, `info`).

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{PyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rendeq::bundled::BundledScenes;
use rendeq::image_io::{read_exr, read_exr_header};
use rendeq::provenance::Provenance;
use rendeq::validate::image_diff::{DiffOptions, Side, diff as diff_sides};
use rendeq::validate::{Level, SuiteOptions, run_suite};

use crate::convert::{OrRaise, error, report_to_py};
use crate::render::Render;

/// One side of a comparison from what Python gives: a Render (its means
/// and their variances), an EXR path (its R, G, B and rendeq's variance
/// layer, if any), or an (H, W, 3) array (of unknown noise, taken as exact).
fn side(py: Python<'_>, obj: &Bound<'_, PyAny>, label: &str) -> PyResult<Side> {
    if let Ok(r) = obj.cast::<Render>() {
        return Ok(Side::from_film(&r.get().film, label));
    }
    if obj.is_instance_of::<pyo3::types::PyString>() || obj.hasattr("__fspath__")? {
        let path: PathBuf = obj.extract()?;
        return py.detach(|| Side::from_exr(&path)).or_raise();
    }
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("ascontiguousarray", (obj, "float32"))?;
    let a: PyReadonlyArray3<'_, f32> = array.extract().map_err(|_| {
        error(format!(
            "{label}: give a Render, an EXR path or an (H, W, 3) array"
        ))
    })?;
    let shape = a.shape();
    if shape[2] != 3 {
        return Err(error(format!(
            "{label}: an image array is (H, W, 3), got {shape:?}"
        )));
    }
    let flat = a.as_slice().map_err(|e| error(format!("{label}: {e}")))?;
    Ok(Side {
        label: label.to_string(),
        width: shape[1] as u32,
        height: shape[0] as u32,
        rgb: flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        variance: None,
    })
}

/// `rendeq diff`: the error of `image` against `reference` (RMSE, relative
/// MSE, FLIP, ...) and, where either side's noise is known, per-block
/// z-tests at a family-wise false-alarm rate `alpha`. Each side is a
/// Render, an EXR path or an (H, W, 3) array. Returns the fields of
/// `diff --json`, a dict; its `agree` is the verdict.
#[pyfunction]
#[pyo3(signature = (image, reference, *, block = 16, alpha = 0.01, exposure = 0.0))]
pub fn diff<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    block: u32,
    alpha: f64,
    exposure: f32,
) -> PyResult<Bound<'py, PyAny>> {
    if block < 1 {
        return Err(error("block must be >= 1"));
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(error(format!("alpha must be in (0, 1), got {alpha}")));
    }
    let a = side(py, image, "image")?;
    let b = side(py, reference, "reference")?;
    let opts = DiffOptions {
        block,
        alpha,
        exposure,
    };
    let report = py.detach(|| diff_sides(&a, &b, &opts)).or_raise()?;
    report_to_py(py, &report)
}

/// `rendeq validate`: the physics suite on the bundled scenes (or the
/// scene files in `scenes`), quick (at most a minute on 2 cores) or
/// `full=True` (at most 15 minutes). Returns the rows of `--json`'s
/// `checks`, a list of dicts; a row's `pass` and `inconclusive` are its verdict. The GIL is
/// released; Ctrl-C is honoured when the suite ends.
#[pyfunction]
#[pyo3(signature = (*, quick = true, full = false, seed = 0, threads = None, scenes = None))]
pub fn validate<'py>(
    py: Python<'py>,
    quick: bool,
    full: bool,
    seed: u64,
    threads: Option<usize>,
    scenes: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let level = match (quick, full) {
        (_, true) => Level::Full,
        (true, false) => Level::Quick,
        (false, false) => {
            return Err(error(
                "quick=False: give full=True for the full suite (quick is the default)",
            ));
        }
    };
    let report = py
        .detach(|| -> anyhow::Result<_> {
            let bundled = match &scenes {
                Some(_) => None,
                None => Some(BundledScenes::extract()?),
            };
            let dir = match (&scenes, &bundled) {
                (Some(d), _) => d.clone(),
                (None, b) => b.as_ref().expect("extracted").path().to_path_buf(),
            };
            run_suite(&SuiteOptions {
                level,
                seed,
                threads,
                scenes: dir,
                progress: None,
            })
        })
        .or_raise()?;
    report_to_py(py, &report.checks)
}

/// Every channel of an EXR, as (H, W) float32 arrays by name (`R`,
/// `variance.G`, `samples.Y`, ...).
#[pyfunction]
#[pyo3(name = "read_exr")]
pub fn read_exr_channels<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let (w, h, channels) = py.detach(|| read_exr(&path)).or_raise()?;
    let d = PyDict::new(py);
    for (name, values) in channels {
        let a = Array2::from_shape_vec((h as usize, w as usize), values)
            .map_err(|e| error(format!("{}: channel {name}: {e}", path.display())))?;
        d.set_item(name, PyArray2::from_owned_array(py, a))?;
    }
    Ok(d)
}

/// `rendeq info FILE.exr`: what made the image, the header's provenance
/// entries by key (`rendeq.scene`, `rendeq.seed`, ...); empty for an EXR
/// another renderer wrote.
#[pyfunction]
pub fn info<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let header = py.detach(|| read_exr_header(&path)).or_raise()?;
    let d = PyDict::new(py);
    for (k, v) in Provenance::from_attributes(&header.text).entries {
        d.set_item(k, v)?;
    }
    Ok(d)
}
