//! `photonlab._photonlab`: the native half of the Python package. It builds an experiment
//! exactly as the command line does (`cli::commands::apply_common`, so `set=`, `shade=`,
//! `spp=` and the rest mean what the flags mean), runs it with the GIL released on a
//! thread of its own while the calling thread watches for Ctrl-C ([`watch`]), and hands
//! back the image as a numpy array and the report as JSON text (the bytes of
//! `report.json`). The Python half (`photonlab/__init__.py`) shapes the arguments and
//! wraps the results.
mod watch;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use photonlab::cli::Common;
use photonlab::cli::commands::{apply_common, render_experiment};
use photonlab::ecs::{Cancel, Cancelled};
use photonlab::error::ParseError;
use photonlab::experiment::Experiment;
use photonlab::film::Film;
use photonlab::run::{RunOptions, RunOutcome, run_in_memory, run_to_dir};
use photonlab::trace::Tracer;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Big blocks on transparent huge pages, as in the `photonlab` binary (see
/// `photonlab::huge_alloc`): the same render costs the same from Python.
#[global_allocator]
static ALLOC: photonlab::huge_alloc::HugePageAlloc = photonlab::huge_alloc::HugePageAlloc;

pyo3::create_exception!(
    photonlab,
    PhotonlabError,
    PyException,
    "An experiment or scene that cannot be read or run. The message is the command line's; for a problem in a file the user wrote it starts with file:line:col, and the exception's `file`, `line` and `column` attributes hold them (else None)."
);

/// The exception for a failed run: a cancellation is Python's KeyboardInterrupt, anything
/// else a [`PhotonlabError`] with the message the command line prints after `error:`.
fn to_py_err(py: Python<'_>, e: anyhow::Error) -> PyErr {
    if e.downcast_ref::<Cancelled>().is_some() {
        return PyKeyboardInterrupt::new_err(e.to_string());
    }
    let err = PhotonlabError::new_err(format!("{e:#}"));
    let (file, line, column) = match e.downcast_ref::<ParseError>() {
        Some(p) => (Some(p.file.display().to_string()), Some(p.line), Some(p.column)),
        None => (None, None, None),
    };
    let value = err.value(py);
    // Setting an attribute on a fresh exception object cannot fail in practice; if it
    // did, the message still carries the position.
    let _ = value.setattr("file", file);
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    err
}

/// Where an experiment comes from.
enum Source {
    File(PathBuf),
    Text(String),
    Scene(PathBuf),
}

/// The name RON text passed in place of a file is reported under (`<string>:3:7: ...`).
const TEXT_FILE: &str = "<string>";

fn load(source: &Source) -> anyhow::Result<Experiment> {
    match source {
        Source::File(p) => Experiment::load(p),
        Source::Text(t) => {
            let mut e = Experiment::from_str(t, Path::new(TEXT_FILE))?;
            // Paths in the text are relative to the working directory (the stand-in file
            // name has no directory); its name, unless the text gives one, is the default.
            if e.name.as_deref() == Some(TEXT_FILE) {
                e.name = None;
            }
            Ok(e)
        }
        Source::Scene(p) => render_experiment(p),
    }
}

/// The one tracing subscriber of the process, installed by the first run that writes a
/// trace; runs that write one take turns on it.
fn tracer() -> Option<&'static Mutex<Tracer>> {
    static TRACER: OnceLock<Option<Mutex<Tracer>>> = OnceLock::new();
    TRACER.get_or_init(|| Tracer::init().map(Mutex::new)).as_ref()
}

/// The film as a float32 (H, W, 3) array, row-major from the top row: the pixels
/// `image.exr` holds.
fn film_to_array<'py>(py: Python<'py>, film: &Film) -> PyResult<Bound<'py, PyAny>> {
    let data: Vec<f32> = film.pixels.iter().flat_map(|p| p.to_array()).collect();
    Ok(PyArray1::from_vec(py, data).reshape([film.height as usize, film.width as usize, 3])?.into_any())
}

fn array_to_film(a: &PyReadonlyArray3<'_, f32>) -> PyResult<Film> {
    let shape = a.shape();
    if shape[2] != 3 {
        return Err(PhotonlabError::new_err(format!("an image is an (H, W, 3) array of linear RGB, got shape {shape:?}")));
    }
    let (h, w) = (u32::try_from(shape[0]), u32::try_from(shape[1]));
    let (Ok(h), Ok(w)) = (h, w) else { return Err(PhotonlabError::new_err(format!("image of shape {shape:?} is too large"))) };
    let data = a.as_array();
    let data = data.as_standard_layout();
    let pixels = data.as_slice().map(|s| s.chunks_exact(3).map(|p| glam::Vec3::new(p[0], p[1], p[2])).collect()).unwrap_or_default();
    Ok(Film { width: w, height: h, pixels })
}

/// Runs an experiment (see `photonlab.run` and `photonlab.render` for the arguments).
/// Returns (image, report JSON, run directory or None, summary table).
#[pyfunction]
#[pyo3(signature = (kind, source, *, set, shade=None, spp=None, size=None, reference=None, threads=None, seed=None, out=None, name=None, no_sweep=false))]
#[allow(clippy::too_many_arguments)]
fn run_experiment<'py>(
    py: Python<'py>,
    kind: &str,
    source: String,
    set: Vec<String>,
    shade: Option<String>,
    spp: Option<u32>,
    size: Option<(u32, u32)>,
    reference: Option<PathBuf>,
    threads: Option<usize>,
    seed: Option<u64>,
    out: Option<PathBuf>,
    name: Option<String>,
    no_sweep: bool,
) -> PyResult<(Bound<'py, PyAny>, String, Option<String>, String)> {
    let source = match kind {
        "file" => Source::File(PathBuf::from(source)),
        "text" => Source::Text(source),
        "scene" => Source::Scene(PathBuf::from(source)),
        _ => return Err(PhotonlabError::new_err(format!("unknown experiment source kind `{kind}`"))),
    };
    let common = Common { threads, seed, size: size.map(|(w, h)| vec![w, h]), set, reference, shade, spp, quiet: true, ..Common::default() };
    let prepared = (|| -> anyhow::Result<Experiment> {
        let mut exp = load(&source)?;
        apply_common(&mut exp, &common)?;
        if let Some(r) = exp.reference.as_ref().filter(|r| !r.exists()) {
            anyhow::bail!("reference image {} not found", r.display());
        }
        match (&exp.sweep, no_sweep) {
            (Some(_), true) => exp.sweep = None,
            (Some(_), false) => anyhow::bail!(
                "{} has a `sweep`: photonlab.run runs one experiment; pass no_sweep=True for its base experiment, loop over set=... in Python, or run the sweep with `photonlab run`",
                exp.name()
            ),
            (None, _) => {}
        }
        Ok(exp)
    })();
    let exp = prepared.map_err(|e| to_py_err(py, e))?;
    let cancel = Cancel::default();
    let opts = RunOptions { progress: false, cancel: cancel.clone(), ..Default::default() };
    let result: anyhow::Result<(Option<PathBuf>, RunOutcome)> = watch::run_interruptible(py, &cancel, move || match out {
        // A run written to a directory measured FLIP and SSIM while writing its outputs;
        // one kept in memory measures them here, on the PNG it would have written.
        None => run_in_memory(&exp, &opts).and_then(|mut o| {
            photonlab::metrics::perceptual::add(&mut o, exp.output.exposure)?;
            Ok((None, o))
        }),
        Some(root) => {
            let traced = exp.output.trace.then(tracer).flatten();
            let guard = traced.map(|t| t.lock().unwrap_or_else(|e| e.into_inner()));
            run_to_dir(&exp, &root, name.as_deref(), guard.as_deref(), &opts).map(|(d, o)| (Some(d), o))
        }
    })?;
    let (dir, outcome) = result.map_err(|e| to_py_err(py, e))?;
    let report = serde_json::to_string_pretty(&outcome.report).map_err(|e| PhotonlabError::new_err(e.to_string()))?;
    Ok((film_to_array(py, &outcome.film)?, report, dir.map(|d| d.display().to_string()), outcome.report.summary()))
}

/// Reads an EXR file (as references are read) into a float32 (H, W, 3) array.
#[pyfunction]
fn read_exr<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let film = py.detach(|| photonlab::film::read_exr(&path)).map_err(|e| to_py_err(py, e))?;
    film_to_array(py, &film)
}

/// The library's error metrics of `image` against `reference` (RMSE, relMSE, ..., FLIP and
/// SSIM), as JSON text.
#[pyfunction]
fn compare(py: Python<'_>, image: PyReadonlyArray3<'_, f32>, reference: PyReadonlyArray3<'_, f32>) -> PyResult<String> {
    let (a, r) = (array_to_film(&image)?, array_to_film(&reference)?);
    let m = py
        .detach(|| -> anyhow::Result<serde_json::Value> {
            let mut m = serde_json::to_value(photonlab::metrics::compare(&a, &r)?)?;
            // FLIP and SSIM on the images as `image.png` shows them (exposure 0).
            let p = photonlab::metrics::perceptual::measure(&a, &r, 0.0)?;
            if let Some(obj) = m.as_object_mut() {
                obj.insert("flip".into(), p.flip.mean.into());
                obj.insert("ssim".into(), p.ssim.into());
            }
            Ok(m)
        })
        .map_err(|e| to_py_err(py, e))?;
    serde_json::to_string(&m).map_err(|e| PhotonlabError::new_err(e.to_string()))
}

/// The stage slots, their variants and defaults, and the experiment-wide choices, as JSON.
#[pyfunction]
fn catalogue() -> PyResult<String> {
    serde_json::to_string(&photonlab::experiment::catalogue::catalogue()).map_err(|e| PhotonlabError::new_err(e.to_string()))
}

/// `photonlab stages` as it prints.
#[pyfunction]
fn catalogue_text() -> String {
    photonlab::experiment::catalogue::print(&photonlab::experiment::catalogue::catalogue())
}

#[pymodule]
fn _photonlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PhotonlabError", m.py().get_type::<PhotonlabError>())?;
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(read_exr, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(catalogue, m)?)?;
    m.add_function(wrap_pyfunction!(catalogue_text, m)?)?;
    Ok(())
}
