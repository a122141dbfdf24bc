//! The Python module `inhand` (PyO3, built by maturin from `python/pyproject.toml`).
//!
//! Every entry point runs the command line's own code (`inhand::cli`): `Tracker.from_files`
//! parses `inhand track`'s flags and configuration, `Tracker.step` decodes its arguments as a
//! line of `track`'s JSON-lines input and returns the estimate line `track` writes, and
//! `simulate` / `evaluate` run the subcommands on flags turned into arguments and return their
//! `--json` object. So a script gets the CLI's estimates and the CLI's error messages (raised
//! as `ValueError`). The GIL is released while Rust works.
//!
//! - [`convert`]: Python values -> JSON values, arguments -> command lines;
//! - [`tracker`]: the `Tracker` class.

mod convert;
mod tracker;

use std::ffi::OsString;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A refusal of the library (bad input, a file that cannot be read) as Python's
/// `ValueError`, with the message the CLI prints after `error: `.
pub(crate) fn value_error(error: inhand::Error) -> PyErr {
    PyValueError::new_err(error.to_string())
}

/// Parses `argv` (the command's name first) as the clap arguments `A` of a subcommand: the
/// CLI's parser, its defaults and its messages (a bad flag: `ValueError` with clap's text).
pub(crate) fn parse_args<A: clap::Args + clap::FromArgMatches>(
    name: &'static str,
    argv: Vec<OsString>,
) -> PyResult<A> {
    let command = A::augment_args(clap::Command::new(name));
    let matches = command
        .try_get_matches_from(argv)
        .map_err(|e| PyValueError::new_err(e.render().to_string()))?;
    A::from_arg_matches(&matches).map_err(|e| PyValueError::new_err(e.render().to_string()))
}

/// Runs a subcommand's `run` on `args` with the GIL released and returns the `--json` object
/// it wrote, parsed by Python's `json` (as a script reading `inhand ... --json` would).
fn run_json<A: Send>(
    py: Python<'_>,
    name: &str,
    args: A,
    run: fn(A) -> inhand::Result<std::process::ExitCode>,
) -> PyResult<Py<PyAny>> {
    let (result, text) = py.detach(move || inhand::cli::common::capture_json(move || run(args)));
    result.map_err(value_error)?;
    if text.trim().is_empty() {
        return Err(PyValueError::new_err(format!(
            "{name} wrote no --json object (list_conditions and help print text instead)"
        )));
    }
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (text,))?.unbind())
}

/// `inhand simulate` in-process: `flags` as its command-line flags (`particles=50` for
/// `--particles 50`, underscores for hyphens, `True` for a switch, lists for comma-separated
/// values; `None` and `False` leave a flag out); returns the `--json` object as a dict.
#[pyfunction]
#[pyo3(signature = (**flags))]
fn simulate(py: Python<'_>, flags: Option<&Bound<'_, PyDict>>) -> PyResult<Py<PyAny>> {
    let argv = convert::command_line("inhand simulate", flags)?;
    let args: inhand::cli::simulate::Args = parse_args("inhand simulate", argv)?;
    run_json(py, "inhand simulate", args, inhand::cli::simulate::run)
}

/// `inhand evaluate` in-process, flags as for `simulate`; returns the `--json` object.
#[pyfunction]
#[pyo3(signature = (**flags))]
fn evaluate(py: Python<'_>, flags: Option<&Bound<'_, PyDict>>) -> PyResult<Py<PyAny>> {
    let argv = convert::command_line("inhand evaluate", flags)?;
    let args: inhand::cli::evaluate::Args = parse_args("inhand evaluate", argv)?;
    run_json(py, "inhand evaluate", args, inhand::cli::evaluate::run)
}

/// The module: `Tracker`, `simulate`, `evaluate`.
#[pymodule]
#[pyo3(name = "inhand")]
fn inhand_module(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<tracker::Tracker>()?;
    module.add_function(wrap_pyfunction!(simulate, module)?)?;
    module.add_function(wrap_pyfunction!(evaluate, module)?)?;
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
