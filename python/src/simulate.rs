//! `arthro.simulate`: arthro-scenarios' frame-by-frame driver on a contact model, as
//! `arthro simulate` runs it, with the output channels as numpy arrays (or a pandas DataFrame).

use std::path::{Path, PathBuf};

use arthro_contact::AnyLaw;
use arthro_data::{CanonicalChannel, Trial};
use arthro_geometry::JointCoordinates;
use arthro_scenarios::driver::channels;
use arthro_scenarios::{
    BuildOptions, DriverOptions, JointModel, JointModelSpec, ScenarioBuilder, ScenarioPreset,
    ScenarioSpec,
};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLike1};
use pyo3::exceptions::PyRuntimeWarning;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping, PyString};

use crate::contact::{PyContactModel, pose_from_py};
use crate::error::{arthro_error, to_py};

/// Registers `simulate` on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}

/// Output channels that are x components (change sign when a left knee is mirrored back), as
/// in `arthro simulate`.
const ODD_OUTPUTS: [&str; 4] = [
    channels::COP_ML,
    channels::COP_MEDIAL_ML,
    channels::COP_LATERAL_ML,
    channels::SPRING_IE,
];

/// A trial from a canonical CSV path, or from a mapping of column name to values (a dict of
/// arrays, a pandas DataFrame) with `time_s`.
fn trial_from_py(py: Python<'_>, trial: &Bound<'_, PyAny>) -> PyResult<Trial> {
    if trial.is_instance_of::<PyString>() || trial.hasattr("__fspath__")? {
        let path: PathBuf = trial.extract()?;
        return Trial::read_csv(&path).map_err(|e| to_py(&e));
    }
    let columns = py
        .import("builtins")?
        .getattr("dict")?
        .call1((trial,))
        .map_err(|_| {
            arthro_error(
                "a trial is a CSV path or a mapping of column names to arrays (dict, DataFrame)",
            )
        })?;
    let columns = columns.cast::<PyDict>()?;
    let time = columns
        .get_item(arthro_data::TIME_COLUMN)?
        .ok_or_else(|| arthro_error("the trial has no `time_s` column (s)"))?;
    let time: PyArrayLike1<'_, f64, AllowTypeChange> = time.extract()?;
    let mut out = Trial::new(time.as_array().to_vec()).map_err(|e| to_py(&e))?;
    for (name, values) in columns.iter() {
        let name: String = name.extract()?;
        if name == arthro_data::TIME_COLUMN {
            continue;
        }
        let values: PyArrayLike1<'_, f64, AllowTypeChange> = values.extract()?;
        let unit = CanonicalChannel::from_name(&name).map_or("", |c| c.unit());
        out.push_channel(name, unit, values.as_array().to_vec())
            .map_err(|e| to_py(&e))?;
    }
    Ok(out)
}

/// A preset name, a scenario file (TOML) or a mapping of DOF to control.
fn scenario_from_py(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
) -> PyResult<Box<dyn ScenarioBuilder>> {
    if scenario.is_instance_of::<PyString>() || scenario.hasattr("__fspath__")? {
        if let Ok(name) = scenario.extract::<String>()
            && let Ok(p) = name.parse::<ScenarioPreset>()
        {
            return Ok(Box::new(p));
        }
        let path: PathBuf = scenario.extract()?;
        if !path.exists() {
            return Err(arthro_error(format!(
                "scenario {:?} is neither a preset (lc, dc, ldcs, fregly-displacement, fregly-load) nor an existing file",
                path.display().to_string()
            )));
        }
        return read_scenario_file(&path);
    }
    if scenario.cast::<PyMapping>().is_ok() {
        let text: String = py
            .import("json")?
            .getattr("dumps")?
            .call1((scenario,))?
            .extract()?;
        let spec: ScenarioSpec = serde_json::from_str(&text)
            .map_err(|e| arthro_error(format!("scenario mapping: {e}")))?;
        return Ok(Box::new(spec));
    }
    Err(arthro_error(
        "a scenario is a preset name, a scenario file (TOML) or a mapping of DOF to control",
    ))
}

/// A `ContactModel` (contact only), or a joint-model file (TOML) built as `arthro simulate`
/// builds it, with its ligaments and its start pose.
fn joint_model_from_py(
    model: &Bound<'_, PyAny>,
) -> PyResult<(JointModel<AnyLaw>, Option<JointCoordinates>)> {
    if let Ok(contact) = model.cast::<PyContactModel>() {
        return Ok((JointModel::new(contact.get().model.clone()), None));
    }
    if model.is_instance_of::<PyString>() || model.hasattr("__fspath__")? {
        let path: PathBuf = model.extract()?;
        let built = JointModelSpec::load(&path, &BuildOptions::default()).map_err(|e| to_py(&e))?;
        return Ok((built.model, built.start));
    }
    Err(arthro_error(
        "a model is a ContactModel or a joint-model file (TOML, docs/joint-model.md)",
    ))
}

fn read_scenario_file(path: &Path) -> PyResult<Box<dyn ScenarioBuilder>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| arthro_error(format!("reading the scenario file {}: {e}", path.display())))?;
    let spec: ScenarioSpec = toml::from_str(&text)
        .map_err(|e| arthro_error(format!("scenario file {}: {e}", path.display())))?;
    Ok(Box::new(spec))
}

/// Simulates a trial frame by frame on a contact model under a control scenario, as
/// ``arthro simulate`` does (docs/simulate.md).
///
/// Each frame is solved for quasi-static equilibrium, started from the previous converged
/// frame. A frame that fails is returned anyway, marked in the ``status`` column, and reported
/// by a ``RuntimeWarning``.
///
/// Parameters
/// ----------
/// model : ContactModel, str or os.PathLike
///     The joint's contact (no ligaments), or a joint-model file (TOML, docs/joint-model.md:
///     the implant, the law, the contact options and the ligaments; its ``[start]`` is the
///     first frame's start unless ``start`` is given), as ``arthro simulate --model`` reads it.
/// trial : str, os.PathLike or mapping
///     A canonical trial CSV, or columns ``time_s`` (s) and the twelve canonical channels
///     ``fe_deg, aa_deg, ie_deg`` (deg), ``ml_mm, ap_mm, si_mm`` (mm), ``force_ml_N,
///     force_ap_N, force_si_N`` (N), ``moment_fe_Nm, moment_aa_Nm, moment_ie_Nm`` (N*m): a dict
///     of arrays or a pandas DataFrame (a right knee). A CSV whose metadata says
///     ``side = left`` is mirrored in and its results mirrored back.
/// scenario : str, os.PathLike or mapping
///     A preset (``"lc"``, ``"dc"``, ``"ldcs"``, ``"fregly-displacement"``,
///     ``"fregly-load"``), a scenario file (TOML), or the same as a mapping, e.g.
///     ``{"fe": {"control": "displacement"}, "ap": {"control": "tracked", "stiffness": 100,
///     "bound": 0.5}, ...}`` (stiffness N/mm or N*m/deg, bound mm or deg).
/// start : mapping or sequence of 6 floats, optional
///     The first frame's starting pose (as in :meth:`ContactModel.evaluate`); None: the first
///     frame's measured kinematics.
/// as_frame : bool, optional
///     True: a pandas DataFrame; False: a dict; None: a DataFrame if pandas is installed.
///
/// Returns
/// -------
/// pandas.DataFrame or dict of str to numpy.ndarray
///     One row per frame: ``time_s``, the kinematics the model ends at, the contact loads,
///     centres of pressure, forces, areas, peak pressures, spring loads, ``status`` (0
///     converged, 1 not converged, 2 no contact, 3 model error), ``iterations`` and
///     ``residual_ratio`` (the columns of ``arthro simulate``'s output CSV).
///
/// Raises
/// ------
/// ArthroError
///     An unreadable trial, scenario or model file, a trial without the canonical channels,
///     non-finite values.
#[pyfunction]
#[pyo3(signature = (model, trial, scenario, start = None, as_frame = None))]
fn simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    trial: &Bound<'py, PyAny>,
    scenario: &Bound<'py, PyAny>,
    start: Option<&Bound<'py, PyAny>>,
    as_frame: Option<bool>,
) -> PyResult<Bound<'py, PyAny>> {
    let (joint, file_start) = joint_model_from_py(model)?;
    let input = trial_from_py(py, trial)?;
    let scenario = scenario_from_py(py, scenario)?;
    let options = DriverOptions {
        start: start.map(pose_from_py).transpose()?.or(file_start),
        ..DriverOptions::default()
    };
    let pandas = match as_frame {
        Some(false) => None,
        Some(true) => Some(py.import("pandas")?),
        None => py.import("pandas").ok(),
    };
    // Models are right knees: a left knee is mirrored in and its results mirrored back.
    let left = input.is_unmirrored_left_knee();
    let trial = if left { input.mirrored_x() } else { input };
    let sim = py
        .detach(|| arthro_scenarios::simulate_trial(&joint, &trial, scenario.as_ref(), &options))
        .map_err(|e| to_py(&e))?;
    let output = if left {
        sim.output.mirrored_x_with(&ODD_OUTPUTS)
    } else {
        sim.output.clone()
    };
    let failures = sim.failures();
    if !failures.is_empty() {
        let lines: Vec<String> = failures.iter().map(|f| f.to_string()).collect();
        let msg = format!(
            "{} of {} frames failed (marked in the status column): {}",
            failures.len(),
            sim.frames.len(),
            lines.join("; ")
        );
        PyErr::warn(
            py,
            &py.get_type::<PyRuntimeWarning>(),
            &std::ffi::CString::new(msg).unwrap_or_default(),
            1,
        )?;
    }
    let columns = PyDict::new(py);
    columns.set_item(
        arthro_data::TIME_COLUMN,
        output.time_s().to_vec().into_pyarray(py),
    )?;
    for c in output.channels() {
        columns.set_item(c.name(), c.values().to_vec().into_pyarray(py))?;
    }
    match pandas {
        Some(pd) => pd.getattr("DataFrame")?.call1((columns,)),
        None => Ok(columns.into_any()),
    }
}
