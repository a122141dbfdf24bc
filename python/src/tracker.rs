//! `inhand.Tracker`: the filter of `inhand track` driven from Python, one `step` per
//! measurement. Built from `track`'s own flags (`inhand::cli::track`), fed through `track`'s
//! own JSON-lines decoder and answered by `track`'s own estimate line, so that a recording fed
//! line by line gives `track`'s estimates on the same file.

use std::ffi::OsString;
use std::sync::{Arc, Mutex, MutexGuard};

use inhand::cli::track;
use inhand::filter::Tracker as Filter;
use inhand::hand::HandModel;
use inhand::io::jsonl::JsonLinesDecoder;
use inhand::io::sink::Step;
use inhand::io::{EstimateSink, JsonLinesSink};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde_json::{Map, Value};

use crate::convert::{to_json, type_name};
use crate::{parse_args, value_error};

/// How errors of `step` name their input (`track` names its file): `step:<call>: field ...`.
const SOURCE: &str = "step";

/// What a step changes, behind one lock (a `pyclass` is shared between Python threads).
struct State {
    /// The filter.
    filter: Filter,
    /// `track`'s decoder of a JSON line: its checks, its palm and time memory.
    decoder: JsonLinesDecoder,
    /// Calls of `step` so far, refused ones included (the "line" of `track`'s messages and
    /// estimate lines).
    calls: usize,
}

/// The particle filter of `inhand track` for one hand and one object.
#[pyclass(module = "inhand")]
pub struct Tracker {
    /// The actuated joints, the order of a joint array.
    joint_names: Vec<String>,
    /// The tactile sensors (`sensors="hand"` or `"skin"`).
    sensor_names: Vec<String>,
    state: Mutex<State>,
}

impl Tracker {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic inside a step is a bug reported as such; the state stays usable to read.
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The line of `track`'s JSON-lines input that a call of `step` stands for.
    fn input_line(
        &self,
        t: &Bound<'_, PyAny>,
        joints: &Bound<'_, PyAny>,
        palm: Option<&Bound<'_, PyAny>>,
        tactile: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<String> {
        let mut line = Map::new();
        line.insert("t".into(), to_json(t, "t")?);
        line.insert("joints".into(), self.joints_json(joints)?);
        if let Some(palm) = palm.filter(|p| !p.is_none()) {
            line.insert("palm".into(), to_json(palm, "palm")?);
        }
        if let Some(tactile) = tactile.filter(|t| !t.is_none()) {
            line.insert("tactile".into(), to_json(tactile, "tactile")?);
        }
        serde_json::to_string(&Value::Object(line))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// `joints` as the JSON-lines `joints` object: a dict by name as given, an array (or a
    /// sequence) in `joint_names` order named here.
    fn joints_json(&self, joints: &Bound<'_, PyAny>) -> PyResult<Value> {
        if joints.is_instance_of::<PyDict>() {
            return to_json(joints, "joints");
        }
        let values: Vec<Value> = if let Ok(array) = joints.extract::<PyReadonlyArray1<'_, f64>>() {
            let mut values = Vec::with_capacity(self.joint_names.len());
            for (x, name) in array.as_array().iter().zip(&self.joint_names) {
                values.push(
                    serde_json::Number::from_f64(*x)
                        .map(Value::Number)
                        .ok_or_else(|| {
                            PyValueError::new_err(format!(
                                "joints.{name}: {x} is not a finite number"
                            ))
                        })?,
                );
            }
            values.extend((values.len()..array.as_array().len()).map(|_| Value::Null));
            values
        } else {
            match to_json(joints, "joints")? {
                Value::Array(values) => values,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "joints: expected a dict of joint name -> radians or an array in \
                         joint_names order, got {}",
                        type_name(joints)
                    )))
                }
            }
        };
        if values.len() != self.joint_names.len() {
            return Err(PyValueError::new_err(format!(
                "joints: expected {} values in joint_names order ({}), got {}",
                self.joint_names.len(),
                self.joint_names.join(", "),
                values.len()
            )));
        }
        Ok(Value::Object(
            self.joint_names.iter().cloned().zip(values).collect(),
        ))
    }
}

/// Decodes `text` as line `line` of `track`'s input, steps the filter on it and returns the
/// estimate line `track` would write; errors as `track` reports a bad line.
fn step_line(state: &mut State, line: usize, text: &str) -> inhand::Result<Vec<u8>> {
    // A step's line always has "t" and "joints", so it is never the blank line of `None`.
    let decoded = state
        .decoder
        .decode(line, text)?
        .ok_or_else(|| inhand::Error::invalid(format!("{SOURCE}:{line}"), "an empty step"))?;
    let estimate = state
        .filter
        .step(&decoded.reading.measurement())
        .map_err(|e| inhand::Error::invalid(format!("{SOURCE}:{line}"), e.to_string()))?;
    let reading = state.decoder.commit(decoded);
    let mut out = Vec::new();
    let mut sink = JsonLinesSink::new(&mut out, SOURCE);
    sink.write(&Step {
        reading: &reading,
        estimate: &estimate,
        particles: state.filter.particles(),
    })?;
    drop(sink);
    Ok(out)
}

/// `track`'s command line for `from_files`'s arguments (`--input -` stands for the calls).
fn track_command_line(
    hand: OsString,
    object: OsString,
    sensors: &str,
    init: Option<&Bound<'_, PyAny>>,
    backend: &str,
) -> PyResult<Vec<OsString>> {
    let mut argv: Vec<OsString> = ["inhand track", "--input", "-"].map(Into::into).to_vec();
    argv.extend(["--hand".into(), hand, "--object".into(), object]);
    argv.push(format!("--sensors={sensors}").into());
    argv.push(format!("--backend={backend}").into());
    if let Some(init) = init.filter(|i| !i.is_none()) {
        let numbers: Vec<f64> = init
            .try_iter()
            .and_then(|items| items.map(|x| x?.extract::<f64>()).collect())
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "init: expected seven numbers [x, y, z, qx, qy, qz, qw], got {}",
                    type_name(init)
                ))
            })?;
        // `track --init`'s text: Rust prints each f64 as the shortest decimal that reads back
        // as it, as Python's repr does.
        let text: Vec<String> = numbers.iter().map(|x| x.to_string()).collect();
        argv.push(format!("--init={}", text.join(" ")).into());
    }
    Ok(argv)
}

/// `config` as `track --config`'s JSON text: a JSON string or a dict; a path is refused.
fn config_text(config: &Bound<'_, PyAny>) -> PyResult<String> {
    let refused = || {
        PyValueError::new_err(
            "config: a tracker configuration as JSON text ('{\"particles\": 500, ...}') or a \
             dict, not a path: pass the file's text (open(path).read()) or json.load(file)",
        )
    };
    if config.hasattr("__fspath__")? {
        return Err(refused());
    }
    if let Ok(text) = config.cast::<PyString>() {
        let text = text.to_cow()?;
        return match text.trim_start().starts_with('{') {
            true => Ok(text.into_owned()),
            false => Err(refused()),
        };
    }
    if config.is_instance_of::<PyDict>() {
        return serde_json::to_string(&to_json(config, "config")?)
            .map_err(|e| PyValueError::new_err(e.to_string()));
    }
    Err(PyValueError::new_err(format!(
        "config: expected JSON text or a dict, got {}",
        type_name(config)
    )))
}

/// A path argument (str or os.PathLike) as the command line's text.
fn path_arg(value: &Bound<'_, PyAny>, what: &str) -> PyResult<OsString> {
    value
        .extract::<std::path::PathBuf>()
        .map(Into::into)
        .map_err(|_| {
            PyValueError::new_err(format!(
                "{what}: expected a path (str or os.PathLike), got {}",
                type_name(value)
            ))
        })
}

#[pymethods]
impl Tracker {
    /// A tracker for the URDF `hand` and the mesh `object` (OBJ or STL, metres), as
    /// `inhand track --hand --object --config --sensors --init --backend` builds it.
    #[staticmethod]
    #[pyo3(signature = (hand, object, config=None, sensors="hand", init=None, backend="cpu"))]
    fn from_files(
        py: Python<'_>,
        hand: &Bound<'_, PyAny>,
        object: &Bound<'_, PyAny>,
        config: Option<&Bound<'_, PyAny>>,
        sensors: &str,
        init: Option<&Bound<'_, PyAny>>,
        backend: &str,
    ) -> PyResult<Tracker> {
        let argv = track_command_line(
            path_arg(hand, "hand")?,
            path_arg(object, "object")?,
            sensors,
            init,
            backend,
        )?;
        let args: track::Args = parse_args("inhand track", argv)?;
        let config = match config.filter(|c| !c.is_none()) {
            Some(config) => Some(config_text(config)?),
            None => None,
        };
        let built = py.detach(|| -> inhand::Result<(Arc<HandModel>, Filter)> {
            let (hand, object) = track::models(&args)?;
            let config = track::configure(&args, config.as_deref().map(|text| (text, "config")))?;
            let backend = track::backend(&args)?;
            let filter = Filter::new(hand.clone(), object, config, backend)?;
            Ok((hand, filter))
        });
        let (hand, filter) = built.map_err(value_error)?;
        let decoder = JsonLinesDecoder::new(&hand, SOURCE, track::json_lines_options(&args));
        Ok(Tracker {
            joint_names: hand.joint_names().iter().map(|s| s.to_string()).collect(),
            sensor_names: hand.sensors.iter().map(|s| s.name.clone()).collect(),
            state: Mutex::new(State {
                filter,
                decoder,
                calls: 0,
            }),
        })
    }

    /// The actuated joints in the URDF's order: the order of a joint array given to `step`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// The tactile sensors (names for `step`'s `tactile`).
    #[getter]
    fn sensor_names(&self) -> Vec<String> {
        self.sensor_names.clone()
    }

    /// One filter step on the measurement at time `t` (seconds, never decreasing); returns
    /// the dict of `inhand track`'s estimate line. The GIL is released while the filter runs.
    #[pyo3(signature = (t, joints, palm=None, tactile=None, vision=None))]
    fn step(
        &self,
        py: Python<'_>,
        t: &Bound<'_, PyAny>,
        joints: &Bound<'_, PyAny>,
        palm: Option<&Bound<'_, PyAny>>,
        tactile: Option<&Bound<'_, PyAny>>,
        vision: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        // Every call counts, as every input line counts for `track`, refused ones included.
        let line = {
            let mut state = self.lock();
            state.calls += 1;
            state.calls
        };
        if vision.is_some_and(|v| !v.is_none()) {
            return Err(PyValueError::new_err(
                "vision: not read yet (reserved for vision measurements); pass None",
            ));
        }
        let text = self.input_line(t, joints, palm, tactile)?;
        let line = py.detach(|| step_line(&mut self.lock(), line, &text));
        let line = line.map_err(value_error)?;
        let json = py.import("json")?;
        Ok(json
            .call_method1("loads", (String::from_utf8_lossy(&line),))?
            .unbind())
    }

    /// The particles as the last step weighed them (before its resampling): an (N, 7) array
    /// of `[x, y, z, qx, qy, qz, qw]`, the object in the world; a copy.
    fn particles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<f64> = py.detach(|| {
            let state = self.lock();
            let (poses, _) = state.filter.weighed_cloud();
            poses
                .iter()
                .flat_map(|p| {
                    let (t, q) = (p.translation, p.rotation);
                    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::from)
                })
                .collect()
        });
        let n = rows.len() / 7;
        Array2::from_shape_vec((n, 7), rows)
            .expect("seven numbers per particle")
            .into_pyarray(py)
    }

    /// The log-weights of `particles()`, row by row (N,): accumulated since the last
    /// resampling, unnormalised; zeros before the first step. A copy.
    fn log_weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let weights: Vec<f64> = py.detach(|| {
            let state = self.lock();
            let (poses, log_weights) = state.filter.weighed_cloud();
            match log_weights.is_empty() {
                true => vec![0.0; poses.len()],
                false => log_weights.iter().map(|&w| f64::from(w)).collect(),
            }
        });
        PyArray1::from_vec(py, weights)
    }

    fn __repr__(&self) -> String {
        let state = self.lock();
        format!(
            "Tracker({} joints, {} sensors, {} particles, {} steps)",
            self.joint_names.len(),
            self.sensor_names.len(),
            state.filter.config().particles,
            state.calls
        )
    }
}
