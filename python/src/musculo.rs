//! `arthro.OsimModel`: an OpenSim `.osim` model read by arthro-musculo, with its path lengths and
//! moment arms and inverse dynamics, as `arthro model paths` and `arthro model id` compute them.
//! SI units, as OpenSim: metres, radians, newtons, newton-metres.

use std::path::PathBuf;

use arthro_data::Trial;
use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem, FrameSolution};
use arthro_musculo::comak_settings::ComakSettings;
use arthro_musculo::external_loads::ExternalLoads;
use arthro_musculo::inverse_dynamics::{IdSettings, inverse_dynamics};
use arthro_musculo::motion::{CoordinateTrajectory, path_tables};
use arthro_musculo::path::length_and_moment_arms;
use arthro_musculo::{Kinematics, Model, OpenSimWrapping, read_model};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{arthro_error, to_py};

/// Registers `OsimModel` and `comak` on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOsimModel>()?;
    m.add_function(wrap_pyfunction!(comak, m)?)?;
    Ok(())
}

/// Runs an OpenSim-JAM ``COMAKTool`` settings file as ``arthro comak --settings`` does (the
/// model, coordinates, external loads, time window and cost parameters from the file, paths
/// relative to it) and returns the per-frame solution; it writes no files.
///
/// Parameters
/// ----------
/// settings : str or os.PathLike
///     The ``COMAKTool`` XML file.
/// start, stop : float, optional
///     Override the file's start and stop time (s).
/// max_iterations : int, optional
///     Override the SQP iteration limit per frame.
/// physiological_muscles : bool, optional
///     Active force-length and passive force at the rigid-tendon fibre length instead of
///     COMAK's ``a F_max`` (off by default, as COMAK).
///
/// Returns
/// -------
/// dict
///     ``time_s`` (s); ``converged`` (bool), ``iterations``, ``kkt_residual``,
///     ``primary_residual_max`` and ``secondary_residual_max`` (N or N*m) per frame;
///     ``activation`` and ``muscle_force`` (N): dicts of muscle name to array;
///     ``reserve_control``: reserve name to array; ``coordinates``: coordinate name to array
///     (rad or m, the secondary coordinates as solved); ``contact``: per pair name a dict of
///     ``force_N`` (frames x 3, on the casting mesh's body, casting mesh frame),
///     ``medial_force_N``, ``lateral_force_N``, ``peak_pressure_MPa``, ``area_mm2``; and
///     ``settle``: the settle step's ``converged``, ``iterations``, ``residual_max``.
///
/// Raises
/// ------
/// ArthroError
///     An unreadable settings, model, coordinates or loads file, or a setup COMAK cannot
///     solve (the message says which). Frames that do not converge are returned, marked.
#[pyfunction]
#[pyo3(signature = (settings, start = None, stop = None, max_iterations = None, physiological_muscles = false))]
fn comak<'py>(
    py: Python<'py>,
    settings: PathBuf,
    start: Option<f64>,
    stop: Option<f64>,
    max_iterations: Option<u32>,
    physiological_muscles: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let run = py.detach(|| -> arthro_musculo::Result<_> {
        let mut settings = ComakSettings::read(&settings)?;
        if let Some(t) = start {
            settings.start_time = t;
        }
        if let Some(t) = stop {
            settings.stop_time = t;
        }
        let inputs = ComakInputs::read(&settings)?;
        let mut options = ComakOptions::from_settings(&settings);
        if let Some(n) = max_iterations {
            options.max_iterations = n.max(1);
        }
        options.physiological_muscles = physiological_muscles;
        let mut problem = ComakProblem::new(&inputs, &settings, options)?;
        let (settle, frames) = problem.run(|_, _, _: &FrameSolution| {})?;
        let names = (
            problem.muscle_names(),
            problem.reserve_names(),
            problem
                .model()
                .coordinates
                .iter()
                .map(|c| c.name.clone())
                .collect::<Vec<_>>(),
        );
        Ok((settle, frames, names))
    });
    let (settle, frames, (muscles, reserves, coordinates)) = run.map_err(|e| to_py(&e))?;
    let per_frame =
        |f: &dyn Fn(&FrameSolution) -> f64| -> Vec<f64> { frames.iter().map(f).collect() };
    let d = PyDict::new(py);
    d.set_item("time_s", per_frame(&|f| f.time).into_pyarray(py))?;
    d.set_item(
        "converged",
        frames.iter().map(|f| f.converged).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "iterations",
        frames.iter().map(|f| f.iterations).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "kkt_residual",
        per_frame(&|f| f.kkt_residual).into_pyarray(py),
    )?;
    d.set_item(
        "primary_residual_max",
        per_frame(&|f| f.primary_residual_max).into_pyarray(py),
    )?;
    d.set_item(
        "secondary_residual_max",
        per_frame(&|f| f.secondary_residual_max).into_pyarray(py),
    )?;
    let columns = |names: &[String],
                   pick: &dyn Fn(&FrameSolution, usize) -> f64|
     -> PyResult<Bound<'py, PyDict>> {
        let t = PyDict::new(py);
        for (i, n) in names.iter().enumerate() {
            let v: Vec<f64> = frames.iter().map(|f| pick(f, i)).collect();
            t.set_item(n, v.into_pyarray(py))?;
        }
        Ok(t)
    };
    d.set_item("activation", columns(&muscles, &|f, i| f.activations[i])?)?;
    d.set_item(
        "muscle_force",
        columns(&muscles, &|f, i| f.muscle_forces[i])?,
    )?;
    d.set_item(
        "reserve_control",
        columns(&reserves, &|f, i| f.reserve_controls[i])?,
    )?;
    d.set_item("coordinates", columns(&coordinates, &|f, i| f.q[i])?)?;
    let contact = PyDict::new(py);
    let pairs: Vec<String> = frames
        .first()
        .map(|f| f.contacts.iter().map(|c| c.name.clone()).collect())
        .unwrap_or_default();
    for (k, name) in pairs.iter().enumerate() {
        let xyz = |v: &dyn Fn(&FrameSolution) -> [f64; 3]| -> Vec<Vec<f64>> {
            frames.iter().map(|f| v(f).to_vec()).collect()
        };
        let c = PyDict::new(py);
        let f3 = xyz(&|f| {
            let v = &f.contacts[k].force;
            [v.x, v.y, v.z]
        });
        let m3 = xyz(&|f| {
            let v = &f.contacts[k].medial_force;
            [v.x, v.y, v.z]
        });
        let l3 = xyz(&|f| {
            let v = &f.contacts[k].lateral_force;
            [v.x, v.y, v.z]
        });
        let arr = |v: &[Vec<f64>]| {
            numpy::PyArray2::from_vec2(py, v).map_err(|e| arthro_error(e.to_string()))
        };
        c.set_item("force_N", arr(&f3)?)?;
        c.set_item("medial_force_N", arr(&m3)?)?;
        c.set_item("lateral_force_N", arr(&l3)?)?;
        c.set_item(
            "peak_pressure_MPa",
            per_frame(&|f| f.contacts[k].peak_pressure * 1e-6).into_pyarray(py),
        )?;
        c.set_item(
            "area_mm2",
            per_frame(&|f| f.contacts[k].area * 1e6).into_pyarray(py),
        )?;
        contact.set_item(name, c)?;
    }
    d.set_item("contact", contact)?;
    let s = PyDict::new(py);
    if let Some(r) = &settle {
        s.set_item("converged", r.converged)?;
        s.set_item("iterations", r.iterations)?;
        s.set_item("residual_max", r.residual_max)?;
    }
    d.set_item("settle", s)?;
    Ok(d)
}

/// A table's columns as a dict: ``time_s`` and one array per column.
fn table_dict<'py>(py: Python<'py>, t: &Trial) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time_s", t.time_s().to_vec().into_pyarray(py))?;
    for c in t.channels() {
        d.set_item(c.name(), c.values().to_vec().into_pyarray(py))?;
    }
    Ok(d)
}

/// An OpenSim model (``.osim``) as arthro reads it: bodies, joints, coordinates, muscles,
/// ligaments, wrap objects and contact meshes, in SI units.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     The ``.osim`` file. Mesh files are looked for as OpenSim looks for them; a missing one is
///     a warning (:attr:`warnings`), not an error: paths and inverse dynamics need none.
///
/// Raises
/// ------
/// ArthroError
///     An unreadable file or an element arthro cannot read (the message names the element
///     and its line). Elements arthro does not use are listed in :attr:`not_understood`.
#[pyclass(name = "OsimModel", module = "arthro", frozen)]
pub struct PyOsimModel {
    model: Model,
    path: PathBuf,
}

impl PyOsimModel {
    /// `q` as a vector of the model's coordinates, all finite.
    fn checked(&self, q: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Vec<f64>> {
        let q = q.as_array().to_vec();
        let n = self.model.coordinates.len();
        if q.len() != n {
            return Err(arthro_error(format!(
                "q has {} values, the model {n} coordinates",
                q.len()
            )));
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(arthro_error(format!("q[{i}] is not finite")));
        }
        Ok(q)
    }

    fn coordinate_indices(&self, names: &[String]) -> PyResult<Vec<usize>> {
        names
            .iter()
            .map(|n| {
                self.model.coordinate_index(n).ok_or_else(|| {
                    arthro_error(format!(
                        "{n:?} is not a coordinate of {}",
                        self.path.display()
                    ))
                })
            })
            .collect()
    }
}

#[pymethods]
impl PyOsimModel {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let model = py.detach(|| read_model(&path)).map_err(|e| to_py(&e))?;
        Ok(Self { model, path })
    }

    /// The coordinates' names, in model order (the order of every coordinate array).
    #[getter]
    fn coordinate_names(&self) -> Vec<String> {
        self.model
            .coordinates
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The names of the paths' owners (muscles and ligaments), in model order (the order of
    /// :meth:`paths`' arrays).
    #[getter]
    fn path_names(&self) -> Vec<String> {
        self.model.paths.iter().map(|p| p.owner.clone()).collect()
    }

    /// The muscles' names, in model order.
    #[getter]
    fn muscle_names(&self) -> Vec<String> {
        self.model.muscles.iter().map(|m| m.name.clone()).collect()
    }

    /// Warnings of the reader (a missing mesh file, ...), as ``"line N: element: message"``.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model
            .warnings
            .iter()
            .map(|w| format!("line {}: {}: {}", w.line, w.element, w.message))
            .collect()
    }

    /// Elements the reader does not understand and left out, as ``"line N: element (xCOUNT):
    /// message"``.
    #[getter]
    fn not_understood(&self) -> Vec<String> {
        self.model
            .not_understood
            .iter()
            .map(|n| {
                format!(
                    "line {}: {} (x{}): {}",
                    n.line, n.element, n.count, n.message
                )
            })
            .collect()
    }

    /// The coordinates' default values (rad or m), in :attr:`coordinate_names` order.
    fn default_coordinates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.model.default_coordinates().into_pyarray(py)
    }

    /// The length of every path at the coordinates ``q`` and, for each coordinate named in
    /// ``moment_arms``, every path's moment arm about it, with OpenSim's wrapping: exact, from
    /// the point Jacobians, not finite differences. It is OpenSim's moment arm (the generalized
    /// force of a unit tension along the path, as ``computeMomentArm``; equal to OpenSim 4.6 to
    /// 5e-10 m on lenhart2015), which is ``-dL/dq`` for a path without wraps; over a wrap
    /// object it differs from ``-dL/dq`` where OpenSim's wrapped path is not a shortest path
    /// (lenhart2015 at knee flexion 0.6 rad: up to 1 % for the capsule, patellar tendon and
    /// gastrocnemius paths). :meth:`active_wraps` tells which paths wrap.
    ///
    /// Parameters
    /// ----------
    /// q : array of float
    ///     All coordinates (rad or m), in :attr:`coordinate_names` order.
    /// moment_arms : list of str, optional
    ///     Coordinates to take moment arms about.
    ///
    /// Returns
    /// -------
    /// (numpy.ndarray, dict of str to numpy.ndarray)
    ///     Lengths (m) in :attr:`path_names` order, and per coordinate the moment arms (m for a
    ///     rotational coordinate, dimensionless for a translational one) in the same order.
    #[pyo3(signature = (q, moment_arms = Vec::new()))]
    fn paths<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        moment_arms: Vec<String>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let q = self.checked(q)?;
        let about = self.coordinate_indices(&moment_arms)?;
        let kin = Kinematics::new(&self.model, &q).map_err(|e| to_py(&e))?;
        let mut lengths = Vec::with_capacity(self.model.paths.len());
        let mut arms = vec![Vec::with_capacity(self.model.paths.len()); about.len()];
        for path in &self.model.paths {
            let (eval, a) = length_and_moment_arms(&kin, path, &about, &OpenSimWrapping);
            lengths.push(eval.length);
            for (k, v) in a.into_iter().enumerate() {
                arms[k].push(v);
            }
        }
        let d = PyDict::new(py);
        for (name, a) in moment_arms.iter().zip(arms) {
            d.set_item(name, a.into_pyarray(py))?;
        }
        Ok((lengths.into_pyarray(py), d))
    }

    /// How many wrap objects each path wraps over at the coordinates ``q`` (OpenSim's decision,
    /// as :meth:`paths` applies it), in :attr:`path_names` order.
    fn active_wraps(&self, q: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Vec<usize>> {
        let q = self.checked(q)?;
        let kin = Kinematics::new(&self.model, &q).map_err(|e| to_py(&e))?;
        Ok(self
            .model
            .paths
            .iter()
            .map(|p| {
                length_and_moment_arms(&kin, p, &[], &OpenSimWrapping)
                    .0
                    .active_wraps
            })
            .collect())
    }

    /// Path lengths and muscle moment arms over a coordinates file, as ``arthro model paths``
    /// writes them.
    ///
    /// Parameters
    /// ----------
    /// coordinates : str or os.PathLike
    ///     An OpenSim ``.mot``/``.sto`` of coordinates (``inDegrees`` as its header says).
    /// moment_arms : list of str, optional
    ///     Coordinates to take the muscles' moment arms about.
    ///
    /// Returns
    /// -------
    /// dict
    ///     ``"lengths"``: a dict of ``time_s`` and one array per path (m); ``"moment_arms"``: per
    ///     coordinate, a dict of ``time_s`` and one array per muscle (m).
    #[pyo3(signature = (coordinates, moment_arms = Vec::new()))]
    fn path_tables<'py>(
        &self,
        py: Python<'py>,
        coordinates: PathBuf,
        moment_arms: Vec<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tables = py
            .detach(|| {
                let traj = CoordinateTrajectory::read(&self.model, &coordinates)?;
                path_tables(&self.model, &traj, &moment_arms, &OpenSimWrapping)
            })
            .map_err(|e| to_py(&e))?;
        let out = PyDict::new(py);
        out.set_item("lengths", table_dict(py, &tables.lengths)?)?;
        let arms = PyDict::new(py);
        for (c, t) in &tables.moment_arms {
            arms.set_item(c, table_dict(py, t)?)?;
        }
        out.set_item("moment_arms", arms)?;
        Ok(out)
    }

    /// Inverse dynamics over a coordinates file, as ``arthro model id`` (and OpenSim's
    /// ``InverseDynamicsTool``) compute it: the generalized forces the motion needs from
    /// inertia, gravity and the external loads.
    ///
    /// Parameters
    /// ----------
    /// coordinates : str or os.PathLike
    ///     An OpenSim ``.mot``/``.sto`` of coordinates.
    /// external_loads : str or os.PathLike, optional
    ///     An OpenSim ``ExternalLoads`` XML file (its data file relative to it).
    /// lowpass_hz : float, optional
    ///     Low-pass cut-off of the coordinates (Hz), as OpenSim's tool filters them; None: none.
    /// start, end : float, optional
    ///     The time window reported (s).
    /// include_forces : bool, optional
    ///     Apply the model's passive forces (ligaments, springs, coordinate actuators at zero
    ///     control), OpenSim's ``forces_to_exclude = Muscles``; False excludes all forces.
    ///
    /// Returns
    /// -------
    /// dict of str to numpy.ndarray
    ///     ``time_s`` and one array per coordinate named as OpenSim's tool names it
    ///     (``<coordinate>_moment`` in N*m, ``<coordinate>_force`` in N).
    #[pyo3(signature = (coordinates, external_loads = None, lowpass_hz = None, start = None, end = None, include_forces = false))]
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        coordinates: PathBuf,
        external_loads: Option<PathBuf>,
        lowpass_hz: Option<f64>,
        start: Option<f64>,
        end: Option<f64>,
        include_forces: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if let Some(f) = lowpass_hz
            && !(f.is_finite() && f > 0.0)
        {
            return Err(arthro_error(format!(
                "lowpass_hz {f}: a positive frequency in Hz, or None"
            )));
        }
        let settings = IdSettings {
            lowpass_hz,
            start,
            end,
            include_forces,
        };
        let result = py
            .detach(|| {
                let traj = CoordinateTrajectory::read(&self.model, &coordinates)?;
                let loads = external_loads
                    .as_ref()
                    .map(|p| ExternalLoads::read(&self.model, p))
                    .transpose()?;
                inverse_dynamics(&self.model, &traj, loads.as_ref(), &settings)
            })
            .map_err(|e| to_py(&e))?;
        let d = PyDict::new(py);
        d.set_item("time_s", result.time.clone().into_pyarray(py))?;
        for (c, name) in result.names.iter().enumerate() {
            let v: Vec<f64> = result.forces.iter().map(|f| f[c]).collect();
            d.set_item(name, v.into_pyarray(py))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "OsimModel({:?}: {} coordinates, {} muscles, {} paths)",
            self.path.display().to_string(),
            self.model.coordinates.len(),
            self.model.muscles.len(),
            self.model.paths.len()
        )
    }
}
