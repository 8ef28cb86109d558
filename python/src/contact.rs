//! `arthro.ContactModel` and `arthro.ContactResult`: arthro-contact's elastic-foundation model of
//! a femoral and an insert surface, evaluated at a pose in degrees and millimetres.

use std::path::{Path, PathBuf};

use arthro_contact::nalgebra::{Point3, Vector3};
use arthro_contact::{
    CompartmentResult, ContactError, ContactModel, ContactOptions, ContactResult, FemoralSurface,
    FreglyLaw, InsertLayer, LinearLaw, LogLaw, Thickness,
};
use arthro_geometry::{Implant, ImplantPreset, JointCoordinates, LengthUnit, StlOptions, read_stl};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};

use crate::error::{arthro_error, message, to_py};

/// Registers the contact classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyContactModel>()?;
    m.add_class::<PyContactResult>()?;
    m.add_class::<PyCompartment>()?;
    Ok(())
}

/// The pressure laws a Python model can use: arthro-contact's one run-time choice of law
/// (one concrete type, so that models clone).
pub use arthro_contact::AnyLaw as Law;

/// The law called `name` with these parameters (MPa, dimensionless); Fregly's law takes only
/// the Poisson ratio (its modulus is the UHMWPE power law of Fregly et al. 2008).
fn law(name: &str, modulus: f64, poisson: f64) -> PyResult<Law> {
    let e = |e: ContactError| to_py(&e);
    match name {
        "linear" => Ok(Law::Linear(LinearLaw::new(modulus, poisson).map_err(e)?)),
        "log" => Ok(Law::Log(LogLaw::new(modulus, poisson).map_err(e)?)),
        "fregly" => {
            let (eps0, p0, n, _) = FreglyLaw::default().parameters();
            Ok(Law::Fregly(
                FreglyLaw::new(eps0, p0, n, poisson).map_err(e)?,
            ))
        }
        other => Err(arthro_error(format!(
            "unknown law {other:?}; use \"linear\", \"fregly\" or \"log\""
        ))),
    }
}

/// `what path: the error and its causes`.
fn in_context(what: &str, path: &Path, e: &(dyn std::error::Error + 'static)) -> String {
    format!("{what} {}: {}", path.display(), message(e))
}

/// `linear law (E 463 MPa, nu 0.46)`, for `repr`.
fn law_text(name: &str, modulus: f64, poisson: f64) -> String {
    if name == "fregly" {
        format!("fregly law (nu {poisson})")
    } else {
        format!("{name} law (E {modulus} MPa, nu {poisson})")
    }
}

const POSE_KEYS: [&str; 6] = ["fe", "aa", "ie", "ml", "ap", "si"];
const POSE_CHANNELS: [&str; 6] = ["fe_deg", "aa_deg", "ie_deg", "ml_mm", "ap_mm", "si_mm"];

/// A pose given as a mapping (`fe, aa, ie` in degrees, `ml, ap, si` in mm, or the channel names
/// `fe_deg` ... `si_mm`; omitted keys 0) or as six numbers in that order.
pub fn pose_from_py(pose: &Bound<'_, PyAny>) -> PyResult<JointCoordinates> {
    let mut v = [0.0f64; 6];
    if let Ok(map) = pose.cast::<PyMapping>() {
        for item in map.items()?.iter() {
            let (key, value): (String, f64) = item.extract().map_err(|_| {
                arthro_error(format!(
                    "pose entry {} is not a name and a number",
                    item.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?;
            let k = key.to_ascii_lowercase();
            let i = POSE_KEYS
                .iter()
                .position(|&n| n == k)
                .or_else(|| POSE_CHANNELS.iter().position(|&n| n == k))
                .ok_or_else(|| {
                    arthro_error(format!(
                        "unknown pose key {key:?}; use fe, aa, ie (degrees), ml, ap, si (mm)"
                    ))
                })?;
            v[i] = value;
        }
    } else {
        let values: Vec<f64> = pose.extract().map_err(|_| {
            arthro_error(
                "a pose is a mapping {\"fe\": deg, ..., \"si\": mm} or six numbers fe, aa, ie (deg), ml, ap, si (mm)",
            )
        })?;
        if values.len() != 6 {
            return Err(arthro_error(format!(
                "a pose has six numbers fe, aa, ie (deg), ml, ap, si (mm), got {}",
                values.len()
            )));
        }
        v.copy_from_slice(&values);
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(arthro_error(format!(
            "pose value of {} is not finite",
            POSE_KEYS[i]
        )));
    }
    Ok(JointCoordinates::from_degrees_mm(
        v[0], v[1], v[2], v[3], v[4], v[5],
    ))
}

/// An elastic-foundation contact model: a rigid femoral surface on a deformable insert layer
/// (one spring per insert triangle) with a pressure law (arthro-contact).
///
/// Build it with :meth:`from_preset` (the parametric implants of arthro-geometry) or
/// :meth:`from_stl` (your own surfaces); evaluate it at a pose with :meth:`evaluate`.
/// Frames: the femoral surface in the femoral frame, the insert in the tibial frame of a
/// right knee (+x lateral, +y anterior, +z superior); units mm, N, MPa.
#[pyclass(name = "ContactModel", module = "arthro", frozen)]
pub struct PyContactModel {
    /// The model.
    pub model: ContactModel<Law>,
    description: String,
}

#[pymethods]
impl PyContactModel {
    /// The contact of a parametric implant of arthro-geometry.
    ///
    /// Parameters
    /// ----------
    /// name : {"ultra-congruent", "cruciate-retaining"}
    ///     The preset (CAMS-Knee Innex-like, PFC Sigma CR-like; see docs/validation.md).
    /// law : {"linear", "fregly", "log"}
    ///     Pressure law: ``K d / h``; Fregly et al. 2008 UHMWPE (ignores ``modulus``);
    ///     ``-K ln(1 - d / h)``, with ``K = (1 - nu) E / ((1 + nu)(1 - 2 nu))``.
    /// modulus : float
    ///     Young's modulus E of the insert, MPa (linear and log laws).
    /// poisson : float
    ///     Poisson ratio nu of the insert.
    /// element_size : float or None
    ///     Femoral and insert element size, mm; None: 0.5 mm femur, 0.9 mm insert.
    /// window : float
    ///     Half-width of the contact search along each insert normal, mm; it must exceed the
    ///     deepest interpenetration.
    ///
    /// The insert thickness under each element and the compartments come from the generator.
    #[staticmethod]
    #[pyo3(signature = (name, law = "linear", modulus = 463.0, poisson = 0.46, element_size = None, window = 3.0))]
    fn from_preset(
        py: Python<'_>,
        name: &str,
        law: &str,
        modulus: f64,
        poisson: f64,
        element_size: Option<f64>,
        window: f64,
    ) -> PyResult<Self> {
        let preset = ImplantPreset::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                arthro_error(format!(
                    "unknown implant preset {name:?}; use \"ultra-congruent\" or \"cruciate-retaining\""
                ))
            })?;
        let law_name = law;
        let law = self::law(law, modulus, poisson)?;
        let mut params = preset.params();
        if let Some(size) = element_size {
            params = params.with_element_size(size);
        }
        let model = py.detach(|| -> Result<_, String> {
            let implant = Implant::build(params).map_err(|e| message(&e))?;
            ContactModel::from_implant(&implant, law)
                .and_then(|m| {
                    m.with_options(ContactOptions {
                        window,
                        ..ContactOptions::default()
                    })
                })
                .map_err(|e| message(&e))
        });
        let model = model.map_err(arthro_error)?;
        Ok(Self {
            description: format!("preset {name:?}, {}", law_text(law_name, modulus, poisson)),
            model,
        })
    }

    /// The contact of a femoral and an insert surface read from STL files, on a layer of
    /// uniform thickness (as ``arthro contact``).
    ///
    /// Parameters
    /// ----------
    /// femur : str or os.PathLike
    ///     Femoral component surface (STL, femoral frame).
    /// insert : str or os.PathLike
    ///     Insert bearing surface (STL, tibial frame); normals pointing down are turned toward
    ///     +z (with a warning).
    /// units : {"m", "mm"}
    ///     Length unit of both files (nothing guesses: OpenSim meshes are in metres).
    /// law, modulus, poisson, window
    ///     As in :meth:`from_preset`.
    /// thickness : float
    ///     Layer thickness, mm.
    ///
    /// Compartments: medial for x < 0.
    #[staticmethod]
    #[pyo3(signature = (femur, insert, units, law = "linear", modulus = 463.0, poisson = 0.46, thickness = 6.0, window = 3.0))]
    #[allow(clippy::too_many_arguments)]
    fn from_stl(
        py: Python<'_>,
        femur: PathBuf,
        insert: PathBuf,
        units: &str,
        law: &str,
        modulus: f64,
        poisson: f64,
        thickness: f64,
        window: f64,
    ) -> PyResult<Self> {
        let unit: LengthUnit = units.parse().map_err(|e| to_py(&e))?;
        let law_name = law;
        let law = self::law(law, modulus, poisson)?;
        let built = py.detach(|| -> Result<_, String> {
            let opts = StlOptions::new(unit);
            let (f, _) =
                read_stl(&femur, &opts).map_err(|e| in_context("reading the femur", &femur, &e))?;
            let (i, _) = read_stl(&insert, &opts)
                .map_err(|e| in_context("reading the insert", &insert, &e))?;
            let mut layer = InsertLayer::new(&i, Thickness::Uniform(thickness))
                .map_err(|e| in_context("insert", &insert, &e))?;
            let o = layer.orient_toward(&Vector3::z());
            if o.conflicts > 0 {
                return Err(format!(
                    "insert {}: the winding cannot be made consistent across {} shared edge(s) (a non-orientable surface); repair the mesh",
                    insert.display(),
                    o.conflicts
                ));
            }
            let surface = FemoralSurface::new(&f).map_err(|e| in_context("femur", &femur, &e))?;
            let model = ContactModel::new(layer, surface, law)
                .with_options(ContactOptions {
                    window,
                    ..ContactOptions::default()
                })
                .map_err(|e| message(&e))?;
            Ok((model, o))
        });
        let (model, o) = built.map_err(arthro_error)?;
        if o.rewound > 0 {
            PyErr::warn(
                py,
                &py.get_type::<PyUserWarning>(),
                &std::ffi::CString::new(format!(
                    "{} triangle(s) of {} were wound against their neighbours; turned to agree with them",
                    o.rewound,
                    insert.display()
                ))
                .unwrap_or_default(),
                1,
            )?;
        }
        if o.flipped > o.rewound {
            PyErr::warn(
                py,
                &py.get_type::<PyUserWarning>(),
                &std::ffi::CString::new(format!(
                    "insert normals of {} pointed down; flipped toward +z (the femur)",
                    insert.display()
                ))
                .unwrap_or_default(),
                1,
            )?;
        }
        Ok(Self {
            description: format!(
                "femur {:?}, insert {:?}, {thickness} mm, {}",
                femur.display().to_string(),
                insert.display().to_string(),
                law_text(law_name, modulus, poisson)
            ),
            model,
        })
    }

    /// Evaluates the contact with the femur at ``pose``.
    ///
    /// Parameters
    /// ----------
    /// pose : mapping or sequence of 6 floats
    ///     Grood-Suntay pose of the femur relative to the tibia: ``{"fe": deg, "aa": deg,
    ///     "ie": deg, "ml": mm, "ap": mm, "si": mm}`` (also ``fe_deg`` ... ``si_mm``; omitted
    ///     keys 0), or six numbers in that order.
    ///
    /// Returns
    /// -------
    /// ContactResult
    ///
    /// Raises
    /// ------
    /// ArthroError
    ///     An invalid pose, or insert elements the law cannot evaluate (interpenetration at or
    ///     beyond the layer thickness).
    fn evaluate(&self, py: Python<'_>, pose: &Bound<'_, PyAny>) -> PyResult<PyContactResult> {
        let q = pose_from_py(pose)?;
        let r = py
            .detach(|| {
                self.model
                    .evaluate(&q.to_pose(), &mut self.model.new_cache())
            })
            .map_err(|e| to_py(&e))?;
        if let Some(f) = r.failures.first() {
            return Err(arthro_error(format!(
                "{} insert elements could not be evaluated (first: element {}: {}); reduce the interpenetration",
                r.failures.len(),
                f.element,
                f.error
            )));
        }
        Ok(PyContactResult { r })
    }

    /// Number of insert elements (triangles): the length of the per-element arrays.
    #[getter]
    fn n_elements(&self) -> usize {
        self.model.layer().len()
    }

    /// Centroids of the insert elements, mm, shape (n_elements, 3), tibial frame.
    #[getter]
    fn element_centroids_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let layer = self.model.layer();
        Array2::from_shape_fn((layer.len(), 3), |(i, j)| layer.centroid(i)[j]).into_pyarray(py)
    }

    /// Areas of the insert elements, mm^2, shape (n_elements,).
    #[getter]
    fn element_areas_mm2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let layer = self.model.layer();
        (0..layer.len())
            .map(|i| layer.area(i))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// Layer thickness under each insert element, mm, shape (n_elements,).
    #[getter]
    fn element_thickness_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let layer = self.model.layer();
        (0..layer.len())
            .map(|i| layer.thickness(i))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "ContactModel({}, {} insert elements)",
            self.description,
            self.model.layer().len()
        )
    }
}

fn vec3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    vec![v.x, v.y, v.z].into_pyarray(py)
}

fn point<'py>(py: Python<'py>, p: &Option<Point3<f64>>) -> Option<Bound<'py, PyArray1<f64>>> {
    p.as_ref().map(|p| vec3(py, &p.coords))
}

/// The contact at one pose: the wrench on the tibial component, the whole insert's and each
/// compartment's centre of pressure, area and peak pressure, and the per-element pressure.
///
/// The wrench is what the femur exerts on the tibial component, at the tibial origin, in the
/// tibial frame (``force_N[2]`` negative in compression).
#[pyclass(name = "ContactResult", module = "arthro", frozen)]
pub struct PyContactResult {
    r: ContactResult,
}

#[pymethods]
impl PyContactResult {
    /// Contact force on the tibial component, N, shape (3,).
    #[getter(force_N)]
    fn force_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(py, &self.r.wrench.force)
    }

    /// Contact moment on the tibial component about the tibial origin, N*m, shape (3,).
    #[getter(moment_Nm)]
    fn moment_nm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(py, &(self.r.wrench.moment / 1000.0))
    }

    /// Centre of pressure of the whole insert, mm, shape (3,); None without contact.
    #[getter]
    fn cop_mm<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        point(py, &self.r.total.cop)
    }

    /// Contact area of the whole insert, mm^2.
    #[getter]
    fn area_mm2(&self) -> f64 {
        self.r.total.area
    }

    /// Peak pressure of the whole insert, MPa.
    #[getter(peak_pressure_MPa)]
    fn peak_pressure_mpa(&self) -> f64 {
        self.r.total.peak_pressure
    }

    /// Compressive axial force of the whole insert, ``-force_N[2]``, N.
    #[getter(axial_force_N)]
    fn axial_force_n(&self) -> f64 {
        self.r.total.axial_force()
    }

    /// Number of insert elements in contact.
    #[getter]
    fn active_elements(&self) -> usize {
        self.r.total.active_elements
    }

    /// Total elastic energy stored in the layer, N*mm.
    #[getter(energy_Nmm)]
    fn energy_nmm(&self) -> f64 {
        self.r.energy
    }

    /// Pressure of every insert element, MPa, shape (n_elements,); 0 out of contact.
    #[getter(pressure_MPa)]
    fn pressure_mpa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.r.pressure.clone().into_pyarray(py)
    }

    /// Depth of every insert element, mm, shape (n_elements,): positive in contact, negative
    /// for a gap, -inf where no femoral surface lies within the search window.
    #[getter]
    fn depth_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.r.depth.clone().into_pyarray(py)
    }

    /// The medial compartment (x < 0 for the STL models).
    #[getter]
    fn medial(&self) -> PyCompartment {
        PyCompartment { c: self.r.medial }
    }

    /// The lateral compartment.
    #[getter]
    fn lateral(&self) -> PyCompartment {
        PyCompartment { c: self.r.lateral }
    }

    /// The result as a dict with the keys and units of ``arthro contact --json`` (arrays as
    /// numpy arrays, a missing centre of pressure as None), plus ``pressure_MPa`` and
    /// ``depth_mm``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let r = &self.r;
        d.set_item("force_N", vec3(py, &r.wrench.force))?;
        d.set_item("moment_Nm", vec3(py, &(r.wrench.moment / 1000.0)))?;
        d.set_item("cop_mm", point(py, &r.total.cop))?;
        d.set_item("cop_medial_mm", point(py, &r.medial.cop))?;
        d.set_item("cop_lateral_mm", point(py, &r.lateral.cop))?;
        d.set_item("force_medial_N", vec3(py, &r.medial.force))?;
        d.set_item("force_lateral_N", vec3(py, &r.lateral.force))?;
        d.set_item("area_mm2", r.total.area)?;
        d.set_item("area_medial_mm2", r.medial.area)?;
        d.set_item("area_lateral_mm2", r.lateral.area)?;
        d.set_item("peak_pressure_MPa", r.total.peak_pressure)?;
        d.set_item("active_elements", r.total.active_elements)?;
        d.set_item("pressure_MPa", r.pressure.clone().into_pyarray(py))?;
        d.set_item("depth_mm", r.depth.clone().into_pyarray(py))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "ContactResult(axial {:.3} N, area {:.3} mm2, peak {:.4} MPa, {} active elements)",
            self.r.total.axial_force(),
            self.r.total.area,
            self.r.total.peak_pressure,
            self.r.total.active_elements
        )
    }
}

/// One compartment's (or the whole insert's) share of a contact result.
#[pyclass(name = "Compartment", module = "arthro", frozen)]
pub struct PyCompartment {
    c: CompartmentResult,
}

#[pymethods]
impl PyCompartment {
    /// Contact force of the compartment on the tibial component, N, shape (3,).
    #[getter(force_N)]
    fn force_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(py, &self.c.force)
    }

    /// Compressive axial force, ``-force_N[2]``, N.
    #[getter(axial_force_N)]
    fn axial_force_n(&self) -> f64 {
        self.c.axial_force()
    }

    /// Centre of pressure, mm, shape (3,); None without contact.
    #[getter]
    fn cop_mm<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        point(py, &self.c.cop)
    }

    /// Contact area, mm^2.
    #[getter]
    fn area_mm2(&self) -> f64 {
        self.c.area
    }

    /// Peak pressure, MPa.
    #[getter(peak_pressure_MPa)]
    fn peak_pressure_mpa(&self) -> f64 {
        self.c.peak_pressure
    }

    /// Number of elements in contact.
    #[getter]
    fn active_elements(&self) -> usize {
        self.c.active_elements
    }

    fn __repr__(&self) -> String {
        format!(
            "Compartment(axial {:.3} N, area {:.3} mm2, peak {:.4} MPa)",
            self.c.axial_force(),
            self.c.area,
            self.c.peak_pressure
        )
    }
}
