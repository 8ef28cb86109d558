//! The joint-model specification: what a joint model is made of, in a form a TOML file holds.
//!
//! A [`JointModelSpec`] names the implant (a parametric [`ImplantPreset`], or two STL files
//! with their length unit, the insert's layer thickness and each file's placement), the
//! pressure law and its parameters, the contact search window, named Blankevoort ligaments and
//! an optional starting pose. [`JointModelSpec::from_path`] reads one from a file,
//! [`JointModelSpec::build`] turns it into the [`JointModel`] that [`crate::simulate_trial`]
//! runs. `arthro simulate --model` and the reproductions' `--implant` both read this type.
//!
//! The file format, with every key, its unit and default, is documented in
//! `docs/joint-model.md` of the repository. In short:
//!
//! ```toml
//! [implant]
//! kind = "stl"                      # or "preset" (preset = "ultra-congruent", ...)
//! femur = "femur.stl"               # relative to the model file
//! insert = "insert.stl"
//! unit = "m"                        # of both STL files: "m" or "mm"
//! insert_thickness_mm = 6.0
//!
//! [implant.femur_placement]         # optional: R p + t of each STL point p
//! translation_mm = [0.0, -8.0, -15.0]
//! rotation_deg = [0.0, 0.0, 0.0]
//!
//! [law]
//! kind = "fregly"                   # or "linear", "log"
//!
//! [contact]
//! window_mm = 3.0
//!
//! [[ligament]]
//! name = "MCL"
//! stiffness_N = 2000.0
//! transition_strain = 0.06
//! femoral_point_mm = [-40.0, 0.0, 0.0]
//! tibial_point_mm = [-38.0, -5.0, -30.0]
//! slack_length_mm = 45.0
//! ```
//!
//! An implant manifest of the earlier format (an `implant.toml` with top-level `unit`,
//! `insert_thickness_mm`, `[femur]` and `[insert]` placements and optional `femur_stl`,
//! `insert_stl`) is read as the STL implant it describes with the Fregly et al. (2008) law.
//!
//! Every error names the file (when read from one) and the key, for example
//! `ligament[1].stiffness_N`, with the line and column for errors found while reading:
//!
//! ```
//! use arthro_scenarios::JointModelSpec;
//!
//! let text = "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\n\n[law]\nkind = \"fregly\"\n";
//! let spec = JointModelSpec::from_toml_str(text).unwrap();
//! assert_eq!(JointModelSpec::from_toml_str(&spec.to_toml_string().unwrap()).unwrap(), spec);
//!
//! let bad = format!("{text}\n[[ligament]]\nname = \"MCL\"\nstiffness_N = -1.0\ntransition_strain = 0.06\nfemoral_point_mm = [0.0, 0.0, 0.0]\ntibial_point_mm = [0.0, 0.0, -30.0]\nslack_length_mm = 30.0\n");
//! let err = JointModelSpec::from_toml_str(&bad).unwrap_err();
//! assert_eq!(err.key(), "ligament[0].stiffness_N");
//! ```

use std::path::{Path, PathBuf};

use arthro_contact::nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
use arthro_contact::{
    AnyLaw, ContactError, ContactOptions, DEFAULT_ELASTIC_SLIP_MM, FreglyLaw, Friction, LinearLaw,
    LogLaw, MAX_WINDOW_MM,
};
use arthro_geometry::implant::MAX_ELEMENT_SIZE_MM;
use arthro_geometry::{
    GeometryError, Implant, ImplantPreset, JointCoordinates, LengthUnit, Pose, StlOptions, TriMesh,
    check_knee_size, read_stl,
};
use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::joint_model::JointModel;
use crate::ligament::{BlankevoortLaw, Ligament};

/// The largest accepted insert layer thickness (mm), as arthro-contact's layer accepts.
pub const MAX_LAYER_THICKNESS_MM: f64 = 500.0;

/// A joint model as a file describes it: implant, pressure law, contact options, ligaments and
/// an optional starting pose. Read with [`JointModelSpec::from_path`] or
/// [`JointModelSpec::from_toml_str`], write with [`JointModelSpec::to_toml_string`], build
/// with [`JointModelSpec::build`]. With serde, it reads and writes the current format (the
/// earlier implant manifest only through `from_toml_str` / `from_path`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawModel", into = "RawModel")]
pub struct JointModelSpec {
    /// The implant's surfaces.
    pub implant: ImplantSpec,
    /// The pressure law of the insert layer.
    pub law: LawSpec,
    /// Options of the contact pass.
    pub contact: ContactSpec,
    /// Named ligaments, in output order (TOML: `[[ligament]]`).
    pub ligaments: Vec<LigamentSpec>,
    /// The first frame's starting pose; `None`: the trial's first kinematics.
    pub start: Option<PoseSpec>,
}

/// The implant of a [`JointModelSpec`] (TOML: `[implant]` with `kind = "preset"` or `"stl"`).
#[derive(Debug, Clone, PartialEq)]
pub enum ImplantSpec {
    /// A parametric implant of arthro-geometry.
    Preset(PresetImplant),
    /// Two STL surfaces.
    Stl(StlImplant),
}

/// A parametric implant: a preset at chosen element sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetImplant {
    /// The design (TOML `preset`: `ultra-congruent` or `cruciate-retaining`).
    pub preset: ImplantPreset,
    /// Element size of femur and insert, mm (TOML `element_size_mm`); `None`: the preset's
    /// (0.5 mm femur, 0.9 mm insert).
    pub element_size_mm: Option<f64>,
    /// Femoral element size, mm, overriding `element_size_mm` (TOML `femur_element_size_mm`).
    pub femur_element_size_mm: Option<f64>,
    /// Insert element size, mm, overriding `element_size_mm` (TOML `insert_element_size_mm`).
    pub insert_element_size_mm: Option<f64>,
}

impl PresetImplant {
    /// The preset at its own element sizes.
    pub fn new(preset: ImplantPreset) -> Self {
        Self {
            preset,
            element_size_mm: None,
            femur_element_size_mm: None,
            insert_element_size_mm: None,
        }
    }

    /// The implant's parameters at the chosen element sizes.
    pub fn params(&self) -> arthro_geometry::ImplantParams {
        let mut params = self.preset.params();
        if let Some(size) = self.element_size_mm {
            params = params.with_element_size(size);
        }
        if let Some(size) = self.femur_element_size_mm {
            params.femur.element_size_mm = size;
        }
        if let Some(size) = self.insert_element_size_mm {
            params.insert.element_size_mm = size;
        }
        params
    }
}

/// An implant of two STL surfaces: the femoral component's contact surface (femoral frame)
/// and the insert's bearing surface (tibial implant frame), on a uniform layer.
#[derive(Debug, Clone, PartialEq)]
pub struct StlImplant {
    /// The femoral surface's STL file (TOML `femur`; relative paths are relative to the model
    /// file's folder).
    pub femur: PathBuf,
    /// The insert surface's STL file (TOML `insert`).
    pub insert: PathBuf,
    /// Length unit of both files (TOML `unit`: `"m"` or `"mm"`).
    pub unit: LengthUnit,
    /// Polyethylene thickness under every insert element, mm (TOML `insert_thickness_mm`).
    pub insert_thickness_mm: f64,
    /// Placement of the femoral surface in the femoral frame (TOML
    /// `[implant.femur_placement]`); `None`: as in the file.
    pub femur_placement: Option<Placement>,
    /// Placement of the insert surface in the tibial implant frame (TOML
    /// `[implant.insert_placement]`); `None`: as in the file.
    pub insert_placement: Option<Placement>,
}

/// A rigid placement of an STL surface: a point `p` of the file (after the unit conversion)
/// goes to `R p + t`, with `t = translation_mm` and `R = Rz(c) Ry(b) Rx(a)` for
/// `rotation_deg = [a, b, c]` (rotations about the fixed x, y, z axes, applied in that order).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Translation, mm.
    #[serde(default)]
    pub translation_mm: [f64; 3],
    /// Rotations about the fixed x, y, z axes (applied in that order), degrees.
    #[serde(default)]
    pub rotation_deg: [f64; 3],
}

impl Placement {
    /// The placement as a pose (mm, radians inside).
    pub fn pose(&self) -> Pose {
        let [a, b, c] = self.rotation_deg.map(f64::to_radians);
        let r = Rotation3::from_euler_angles(a, b, c);
        Pose::from_parts(
            Translation3::from(Vector3::from(self.translation_mm)),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }
}

/// The pressure law of a [`JointModelSpec`] (TOML: `[law]` with `kind`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawSpec {
    /// [`LinearLaw`] (`kind = "linear"`).
    Linear {
        /// Young's modulus, MPa (TOML `modulus_MPa`).
        modulus_mpa: f64,
        /// Poisson ratio (TOML `poisson`, default 0.46).
        poisson: f64,
    },
    /// [`LogLaw`] (`kind = "log"`).
    Log {
        /// Young's modulus, MPa (TOML `modulus_MPa`).
        modulus_mpa: f64,
        /// Poisson ratio (TOML `poisson`, default 0.46).
        poisson: f64,
    },
    /// [`FreglyLaw`] (`kind = "fregly"`): Fregly et al. 2008's UHMWPE power law.
    Fregly {
        /// Reference strain (TOML `eps0`, default 0.0257).
        eps0: f64,
        /// Reference pressure, MPa (TOML `p0_MPa`, default 15.9).
        p0_mpa: f64,
        /// Exponent (TOML `exponent`, default 3).
        exponent: f64,
        /// Poisson ratio (TOML `poisson`, default 0.46).
        poisson: f64,
    },
}

/// Fregly et al. 2008: nu = 0.46 for UHMWPE.
const DEFAULT_POISSON: f64 = 0.46;

impl Default for LawSpec {
    /// The Fregly et al. (2008) law with its paper's parameters ([`FreglyLaw::default`]).
    fn default() -> Self {
        let (eps0, p0_mpa, exponent, poisson) = FreglyLaw::default().parameters();
        LawSpec::Fregly {
            eps0,
            p0_mpa,
            exponent,
            poisson,
        }
    }
}

impl LawSpec {
    /// The law.
    ///
    /// # Errors
    /// The law's own [`ContactError::InvalidParameter`] for parameters out of range.
    pub fn build(&self) -> Result<AnyLaw, ContactError> {
        Ok(match *self {
            LawSpec::Linear {
                modulus_mpa,
                poisson,
            } => LinearLaw::new(modulus_mpa, poisson)?.into(),
            LawSpec::Log {
                modulus_mpa,
                poisson,
            } => LogLaw::new(modulus_mpa, poisson)?.into(),
            LawSpec::Fregly {
                eps0,
                p0_mpa,
                exponent,
                poisson,
            } => FreglyLaw::new(eps0, p0_mpa, exponent, poisson)?.into(),
        })
    }

    /// `linear`, `log` or `fregly`.
    pub fn kind(&self) -> &'static str {
        match self {
            LawSpec::Linear { .. } => "linear",
            LawSpec::Log { .. } => "log",
            LawSpec::Fregly { .. } => "fregly",
        }
    }
}

/// Options of the contact pass (TOML `[contact]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Half-width of the contact search along each insert normal, mm (TOML `window_mm`);
    /// `None`: arthro-contact's default (3 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_mm: Option<f64>,
    /// Coulomb friction coefficient of the regularised friction (TOML `friction`; arthro-contact's
    /// `Friction`, at most 2); `None`: frictionless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Slip below which an element sticks elastically, mm (TOML `elastic_slip_mm`); `None`:
    /// arthro-contact's `DEFAULT_ELASTIC_SLIP_MM` (0.005 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_slip_mm: Option<f64>,
}

/// A named Blankevoort (1991) ligament between a femoral and a tibial point (TOML
/// `[[ligament]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct LigamentSpec {
    /// Name (letters, digits, `-`, `_`); the output channel is `ligament_<name>_N`.
    pub name: String,
    /// Stiffness, N per unit strain (TOML `stiffness_N`).
    pub stiffness_n: f64,
    /// Transition strain of the toe region (TOML `transition_strain`).
    pub transition_strain: f64,
    /// Femoral insertion, femoral frame, mm (TOML `femoral_point_mm`).
    pub femoral_point_mm: [f64; 3],
    /// Tibial insertion, tibial frame, mm (TOML `tibial_point_mm`).
    pub tibial_point_mm: [f64; 3],
    /// How the slack length is given.
    pub slack: LigamentSlack,
}

/// How a ligament's slack length is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LigamentSlack {
    /// Directly, mm (TOML `slack_length_mm`).
    Length(f64),
    /// As the strain at a reference pose (TOML `reference_strain` and `reference_pose`,
    /// default the zero pose).
    ReferenceStrain {
        /// Strain at the reference pose.
        strain: f64,
        /// The reference pose.
        pose: PoseSpec,
    },
}

/// A pose in degrees and millimetres, as files write it; omitted keys are 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSpec {
    /// Flexion, degrees.
    pub fe_deg: f64,
    /// Adduction, degrees.
    pub aa_deg: f64,
    /// Internal rotation, degrees.
    pub ie_deg: f64,
    /// Medio-lateral, mm.
    pub ml_mm: f64,
    /// Anterior-posterior, mm.
    pub ap_mm: f64,
    /// Superior-inferior, mm.
    pub si_mm: f64,
}

impl PoseSpec {
    /// The joint coordinates (radians and mm).
    pub fn coordinates(&self) -> JointCoordinates {
        JointCoordinates::from_degrees_mm(
            self.fe_deg,
            self.aa_deg,
            self.ie_deg,
            self.ml_mm,
            self.ap_mm,
            self.si_mm,
        )
    }

    fn values(&self) -> [(&'static str, f64); 6] {
        [
            ("fe_deg", self.fe_deg),
            ("aa_deg", self.aa_deg),
            ("ie_deg", self.ie_deg),
            ("ml_mm", self.ml_mm),
            ("ap_mm", self.ap_mm),
            ("si_mm", self.si_mm),
        ]
    }
}

/// Options of [`JointModelSpec::build`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BuildOptions {
    /// Accept STL meshes whose largest bounding-box extent lies outside
    /// [`arthro_geometry::KNEE_EXTENT_RANGE_MM`] (by default such a size means the wrong
    /// `unit` and is refused).
    pub allow_any_size: bool,
}

/// A built joint model and what else the specification gave.
#[derive(Debug, Clone)]
pub struct BuiltJointModel {
    /// The joint model: contact (with the specified law) and ligaments.
    pub model: JointModel<AnyLaw>,
    /// The first frame's starting pose, if the specification gives one.
    pub start: Option<JointCoordinates>,
    /// The parametric implant the contact was built from (`None` for STL surfaces).
    pub implant: Option<Implant>,
    /// The femoral surface the contact was built from, placed in the femoral frame (mm): what a
    /// pressure map draws beside the insert.
    pub femur_mesh: TriMesh,
    /// The insert surface the contact was built from, placed in the tibial frame (mm), one
    /// triangle per contact element in the same order.
    pub insert_mesh: TriMesh,
}

/// What failed while building, with its own error type.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildFailure {
    /// Reading an STL file or building a parametric implant.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A mesh of implausible size for its unit (the extent and the unit in the message).
    #[error("{}: {source}", path.display())]
    Mesh {
        /// The STL file.
        path: PathBuf,
        /// The size check's error.
        source: GeometryError,
    },
    /// Building the contact model or the law.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// Building the joint model or a ligament.
    #[error(transparent)]
    Model(#[from] ScenarioError),
}

/// An error of reading, checking or building a [`JointModelSpec`]: it names the file (when
/// read from one) and the key.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelSpecError {
    /// The file could not be read.
    #[error("cannot read the joint model file {}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The text is not TOML, or a key is unknown, missing or of the wrong type or value.
    #[error("{}{}: {message}", origin(file.as_deref()), place(key, *line, *column))]
    Invalid {
        /// The file, `None` for a text or a specification built in code.
        file: Option<PathBuf>,
        /// The key, as a path: `implant.unit`, `ligament[1].stiffness_N` (empty for a syntax
        /// error outside any key).
        key: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// 1-based column, when known.
        column: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// Building the model from a valid specification failed (an STL file that cannot be read,
    /// a mesh arthro-contact refuses, a ligament too short for its slack length...).
    #[error("{}{}: {source}", origin(file.as_deref()), place(key, None, None))]
    Build {
        /// The model file, `None` for a text or a specification built in code.
        file: Option<PathBuf>,
        /// The key whose value failed: `implant.femur`, `ligament[0]`.
        key: String,
        /// What failed (boxed: it holds the geometry, contact or scenario error).
        #[source]
        source: Box<BuildFailure>,
    },
}

fn origin(file: Option<&Path>) -> String {
    match file {
        Some(f) => format!("joint model file {}", f.display()),
        None => "joint model".to_string(),
    }
}

fn place(key: &str, line: Option<usize>, column: Option<usize>) -> String {
    let mut s = String::new();
    if !key.is_empty() {
        s.push_str(&format!(", key `{key}`"));
    }
    match (line, column) {
        (Some(l), Some(c)) => s.push_str(&format!(" (line {l}, column {c})")),
        (Some(l), None) => s.push_str(&format!(" (line {l})")),
        _ => {}
    }
    s
}

impl ModelSpecError {
    /// The key the error is about (`implant.unit`, `ligament[1].stiffness_N`; empty for a
    /// file that cannot be read or a syntax error outside any key).
    pub fn key(&self) -> &str {
        match self {
            ModelSpecError::Io { .. } => "",
            ModelSpecError::Invalid { key, .. } | ModelSpecError::Build { key, .. } => key,
        }
    }

    /// The file the error is about, if any.
    pub fn file(&self) -> Option<&Path> {
        match self {
            ModelSpecError::Io { file, .. } => Some(file),
            ModelSpecError::Invalid { file, .. } | ModelSpecError::Build { file, .. } => {
                file.as_deref()
            }
        }
    }

    /// The same error, naming `path` as its file.
    pub fn in_file(mut self, path: &Path) -> Self {
        match &mut self {
            ModelSpecError::Io { .. } => {}
            ModelSpecError::Invalid { file, .. } | ModelSpecError::Build { file, .. } => {
                *file = Some(path.to_path_buf());
            }
        }
        self
    }

    fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        ModelSpecError::Invalid {
            file: None,
            key: key.into(),
            line: None,
            column: None,
            message: message.into(),
        }
    }

    fn build(key: impl Into<String>, source: impl Into<BuildFailure>) -> Self {
        ModelSpecError::Build {
            file: None,
            key: key.into(),
            source: Box::new(source.into()),
        }
    }
}

impl JointModelSpec {
    /// A parametric preset at its own element sizes with the Fregly et al. (2008) law, no
    /// ligaments and no start.
    pub fn preset(preset: ImplantPreset) -> Self {
        Self::new(ImplantSpec::Preset(PresetImplant::new(preset)))
    }

    /// `implant` with the Fregly et al. (2008) law, default contact options, no ligaments and
    /// no start.
    pub fn new(implant: ImplantSpec) -> Self {
        Self {
            implant,
            law: LawSpec::default(),
            contact: ContactSpec::default(),
            ligaments: Vec::new(),
            start: None,
        }
    }

    /// Reads and checks a model file; relative STL paths in it are taken relative to the
    /// file's folder (and stored so joined).
    ///
    /// # Errors
    /// [`ModelSpecError::Io`] reading, else as [`JointModelSpec::from_toml_str`], naming
    /// `path`.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ModelSpecError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelSpecError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let mut spec = Self::from_toml_str(&text).map_err(|e| e.in_file(path))?;
        if let ImplantSpec::Stl(stl) = &mut spec.implant {
            let base = path.parent().unwrap_or(Path::new(""));
            stl.femur = base.join(&stl.femur);
            stl.insert = base.join(&stl.insert);
        }
        Ok(spec)
    }

    /// Parses and checks a model file's text (the current format, or an implant manifest of
    /// the earlier format); STL paths stay as written.
    ///
    /// # Errors
    /// [`ModelSpecError::Invalid`] naming the key (and line and column where the text shows
    /// them): bad TOML, an unknown or missing key, a value of the wrong type, or a value out
    /// of range ([`JointModelSpec::validate`]).
    pub fn from_toml_str(text: &str) -> Result<Self, ModelSpecError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, e, ""))?;
        if !table.contains_key("implant") && table.contains_key("unit") {
            let manifest: RawManifest = deserialize(text)?;
            let spec = manifest.to_spec()?;
            spec.validate().map_err(|e| match e {
                ModelSpecError::Invalid { key, message, .. } => {
                    ModelSpecError::invalid(manifest_key(&key), message)
                }
                other => other,
            })?;
            return Ok(spec);
        }
        let raw: RawModel = deserialize(text)?;
        let spec = Self::try_from_raw(raw)?;
        spec.validate()?;
        Ok(spec)
    }

    /// The specification in the current TOML format (STL paths as stored).
    ///
    /// # Errors
    /// [`ModelSpecError::Invalid`] if the TOML writer refuses a value.
    pub fn to_toml_string(&self) -> Result<String, ModelSpecError> {
        toml::to_string(&RawModel::from(self.clone()))
            .map_err(|e| ModelSpecError::invalid("", e.to_string()))
    }

    /// Checks every value: finite numbers, positive sizes, thicknesses and windows within
    /// arthro-contact's bounds, valid law parameters, ligament names and parameters, finite
    /// poses. [`JointModelSpec::from_toml_str`] and [`JointModelSpec::build`] call it.
    ///
    /// # Errors
    /// [`ModelSpecError::Invalid`] naming the key.
    pub fn validate(&self) -> Result<(), ModelSpecError> {
        let positive = |key: &str, v: f64, max: f64, unit: &str| {
            if v.is_finite() && v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(ModelSpecError::invalid(
                    key,
                    format!("{v} must lie in (0, {max}] {unit}"),
                ))
            }
        };
        let finite = |key: &str, values: &[f64]| match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(ModelSpecError::invalid(
                key,
                format!("holds the non-finite value {v}; every value must be a finite number"),
            )),
            None => Ok(()),
        };
        match &self.implant {
            ImplantSpec::Preset(p) => {
                for (key, v) in [
                    ("implant.element_size_mm", p.element_size_mm),
                    ("implant.femur_element_size_mm", p.femur_element_size_mm),
                    ("implant.insert_element_size_mm", p.insert_element_size_mm),
                ] {
                    if let Some(v) = v {
                        positive(key, v, MAX_ELEMENT_SIZE_MM, "mm")?;
                    }
                }
            }
            ImplantSpec::Stl(s) => {
                for (key, p) in [("implant.femur", &s.femur), ("implant.insert", &s.insert)] {
                    if p.as_os_str().is_empty() {
                        return Err(ModelSpecError::invalid(key, "the STL path is empty"));
                    }
                }
                positive(
                    "implant.insert_thickness_mm",
                    s.insert_thickness_mm,
                    MAX_LAYER_THICKNESS_MM,
                    "mm",
                )?;
                for (name, p) in [
                    ("femur_placement", s.femur_placement),
                    ("insert_placement", s.insert_placement),
                ] {
                    if let Some(p) = p {
                        finite(&format!("implant.{name}.translation_mm"), &p.translation_mm)?;
                        finite(&format!("implant.{name}.rotation_deg"), &p.rotation_deg)?;
                    }
                }
            }
        }
        self.law.build().map_err(|e| law_error(&self.law, e))?;
        if let Some(w) = self.contact.window_mm {
            positive("contact.window_mm", w, MAX_WINDOW_MM, "mm")?;
        }
        self.friction()?;
        let mut names: Vec<&str> = Vec::new();
        for (i, l) in self.ligaments.iter().enumerate() {
            let key = |k: &str| format!("ligament[{i}].{k}");
            let valid = !l.name.is_empty()
                && l.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
            if !valid {
                return Err(ModelSpecError::invalid(
                    key("name"),
                    format!(
                        "{:?}: a name is letters, digits, - and _ (and not empty)",
                        l.name
                    ),
                ));
            }
            if names.contains(&l.name.as_str()) {
                return Err(ModelSpecError::invalid(
                    key("name"),
                    format!("{:?} is given to two ligaments", l.name),
                ));
            }
            names.push(&l.name);
            if !(l.stiffness_n.is_finite() && l.stiffness_n >= 0.0) {
                return Err(ModelSpecError::invalid(
                    key("stiffness_N"),
                    format!(
                        "{} must be finite and non-negative (N per unit strain)",
                        l.stiffness_n
                    ),
                ));
            }
            if !(l.transition_strain.is_finite() && l.transition_strain > 0.0) {
                return Err(ModelSpecError::invalid(
                    key("transition_strain"),
                    format!("{} must be finite and > 0", l.transition_strain),
                ));
            }
            finite(&key("femoral_point_mm"), &l.femoral_point_mm)?;
            finite(&key("tibial_point_mm"), &l.tibial_point_mm)?;
            match l.slack {
                LigamentSlack::Length(s) => {
                    if !(s.is_finite() && s > 0.0) {
                        return Err(ModelSpecError::invalid(
                            key("slack_length_mm"),
                            format!("{s} must be finite and > 0 mm"),
                        ));
                    }
                }
                LigamentSlack::ReferenceStrain { strain, pose } => {
                    if !(strain.is_finite() && strain > -1.0) {
                        return Err(ModelSpecError::invalid(
                            key("reference_strain"),
                            format!("{strain} must be finite and > -1"),
                        ));
                    }
                    for (k, v) in pose.values() {
                        finite(&key(&format!("reference_pose.{k}")), &[v])?;
                    }
                }
            }
        }
        if let Some(s) = &self.start {
            for (k, v) in s.values() {
                finite(&format!("start.{k}"), &[v])?;
            }
        }
        Ok(())
    }

    /// The friction of `[contact]`: `None` when neither `friction` nor `elastic_slip_mm` is
    /// given (frictionless).
    fn friction(&self) -> Result<Option<Friction>, ModelSpecError> {
        let c = &self.contact;
        if c.friction.is_none() && c.elastic_slip_mm.is_none() {
            return Ok(None);
        }
        let key = if c.friction.is_some() {
            "contact.friction"
        } else {
            "contact.elastic_slip_mm"
        };
        Friction::new(
            c.friction.unwrap_or(0.0),
            c.elastic_slip_mm.unwrap_or(DEFAULT_ELASTIC_SLIP_MM),
        )
        .map(Some)
        .map_err(|e| ModelSpecError::build(key, e))
    }

    /// Builds the joint model: the implant's contact with the law and contact options, then
    /// the ligaments in order. STL surfaces are read in their unit, placed, the insert wound
    /// consistently and turned toward +z ([`JointModel::from_meshes`]); a parametric implant
    /// is built at its element sizes ([`JointModel::from_implant`]).
    ///
    /// # Errors
    /// As [`JointModelSpec::validate`]; [`ModelSpecError::Build`] naming the key whose value
    /// could not be built (an STL file: `implant.femur`; a mesh of implausible size for its
    /// unit: `implant.unit`; a ligament: `ligament[i]`).
    pub fn build(&self, options: &BuildOptions) -> Result<BuiltJointModel, ModelSpecError> {
        self.validate()?;
        let law = self
            .law
            .build()
            .map_err(|e| ModelSpecError::build("law", e))?;
        let (mut model, implant, femur_mesh, insert_mesh) = match &self.implant {
            ImplantSpec::Preset(p) => {
                let implant =
                    Implant::build(p.params()).map_err(|e| ModelSpecError::build("implant", e))?;
                let model = JointModel::from_implant(&implant, law)
                    .map_err(|e| ModelSpecError::build("implant", e))?;
                let (femur, insert) = (implant.femur().clone(), implant.insert().clone());
                (model, Some(implant), femur, insert)
            }
            ImplantSpec::Stl(s) => {
                let opts = StlOptions::new(s.unit);
                let read = |key: &str, path: &Path, placement: Option<Placement>| {
                    let (mesh, _) =
                        read_stl(path, &opts).map_err(|e| ModelSpecError::build(key, e))?;
                    if !options.allow_any_size {
                        check_knee_size(&mesh, s.unit).map_err(|source| {
                            ModelSpecError::build(
                                "implant.unit",
                                BuildFailure::Mesh {
                                    path: path.to_path_buf(),
                                    source,
                                },
                            )
                        })?;
                    }
                    Ok::<_, ModelSpecError>(match placement {
                        Some(p) => mesh.transformed(&p.pose()),
                        None => mesh,
                    })
                };
                let femur = read("implant.femur", &s.femur, s.femur_placement)?;
                let insert = read("implant.insert", &s.insert, s.insert_placement)?;
                let model = JointModel::from_meshes(&femur, &insert, s.insert_thickness_mm, law)
                    .map_err(|e| ModelSpecError::build("implant", e))?;
                (model, None, femur, insert)
            }
        };
        if let Some(window) = self.contact.window_mm {
            let options = ContactOptions {
                window,
                ..ContactOptions::default()
            };
            model = model
                .with_contact_options(options)
                .map_err(|e| ModelSpecError::build("contact.window_mm", e))?;
        }
        if let Some(friction) = self.friction()? {
            model = model.with_friction(friction);
        }
        for (i, l) in self.ligaments.iter().enumerate() {
            let key = format!("ligament[{i}]");
            let blankevoort = BlankevoortLaw::new(l.stiffness_n, l.transition_strain)
                .map_err(|e| ModelSpecError::build(&key, e))?;
            let (f, t) = (
                Vector3::from(l.femoral_point_mm),
                Vector3::from(l.tibial_point_mm),
            );
            let ligament = match l.slack {
                LigamentSlack::Length(slack) => {
                    Ligament::with_slack_length(blankevoort, f, t, slack)
                }
                LigamentSlack::ReferenceStrain { strain, pose } => {
                    Ligament::with_reference_strain(blankevoort, f, t, strain, &pose.coordinates())
                }
            }
            .map_err(|e| ModelSpecError::build(&key, e))?;
            model = model
                .with_ligament(l.name.clone(), ligament)
                .map_err(|e| ModelSpecError::build(&key, e))?;
        }
        Ok(BuiltJointModel {
            model,
            start: self.start.map(|s| s.coordinates()),
            implant,
            femur_mesh,
            insert_mesh,
        })
    }

    /// Reads a model file and builds it ([`JointModelSpec::from_path`], then
    /// [`JointModelSpec::build`]); every error names `path`.
    ///
    /// # Errors
    /// As those two.
    pub fn load(
        path: impl AsRef<Path>,
        options: &BuildOptions,
    ) -> Result<BuiltJointModel, ModelSpecError> {
        let path = path.as_ref();
        Self::from_path(path)?
            .build(options)
            .map_err(|e| e.in_file(path))
    }

    fn try_from_raw(raw: RawModel) -> Result<Self, ModelSpecError> {
        let implant = raw.implant.into_spec()?;
        let law = raw.law.into_spec()?;
        let ligaments = raw
            .ligaments
            .into_iter()
            .enumerate()
            .map(|(i, l)| l.into_spec(i))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            implant,
            law,
            contact: raw.contact,
            ligaments,
            start: raw.start,
        })
    }
}

/// The key of the earlier manifest format that a key of the current format came from.
fn manifest_key(key: &str) -> String {
    let k = key.strip_prefix("implant.").unwrap_or(key);
    if let Some(rest) = k.strip_prefix("femur_placement") {
        format!("femur{rest}")
    } else if let Some(rest) = k.strip_prefix("insert_placement") {
        format!("insert{rest}")
    } else if k == "femur" || k == "insert" {
        format!("{k}_stl")
    } else {
        k.to_string()
    }
}

/// The law error as a key of `[law]`.
fn law_error(law: &LawSpec, e: ContactError) -> ModelSpecError {
    let key = match &e {
        ContactError::InvalidParameter { name, .. } => match *name {
            "youngs_modulus" => "modulus_MPa",
            "poisson_ratio" => "poisson",
            "eps0" => "eps0",
            "p0" => "p0_MPa",
            "n" => "exponent",
            _ => "",
        },
        _ => "",
    };
    let key = if key.is_empty() {
        "law".to_string()
    } else {
        format!("law.{key}")
    };
    ModelSpecError::invalid(key, format!("{} law: {e}", law.kind()))
}

/// Deserializes `text` as `T`, naming the key path of a failure.
fn deserialize<'de, T: Deserialize<'de>>(text: &'de str) -> Result<T, ModelSpecError> {
    let de = toml::Deserializer::parse(text).map_err(|e| toml_error(text, e, ""))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { String::new() } else { key };
        toml_error(text, e.into_inner(), &key)
    })
}

fn toml_error(text: &str, e: toml::de::Error, key: &str) -> ModelSpecError {
    let (line, column) = match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            (Some(line), Some(column))
        }
        None => (None, None),
    };
    ModelSpecError::Invalid {
        file: None,
        key: key.to_string(),
        line,
        column,
        message: e.message().to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// The file as written: every key optional where a kind may omit it, checked into the public
// types above with the key named.

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    implant: RawImplant,
    law: RawLaw,
    #[serde(default, skip_serializing_if = "is_default_contact")]
    contact: ContactSpec,
    #[serde(default, rename = "ligament", skip_serializing_if = "Vec::is_empty")]
    ligaments: Vec<RawLigament>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    start: Option<PoseSpec>,
}

fn is_default_contact(c: &ContactSpec) -> bool {
    *c == ContactSpec::default()
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImplant {
    kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    element_size_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    femur_element_size_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    insert_element_size_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    femur: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    insert: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    unit: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    insert_thickness_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    femur_placement: Option<Placement>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    insert_placement: Option<Placement>,
}

fn required<T>(v: Option<T>, key: &str, kind: &str) -> Result<T, ModelSpecError> {
    v.ok_or_else(|| ModelSpecError::invalid(key, format!("missing: a {kind} needs it")))
}

fn unused(given: bool, key: &str, kind: &str) -> Result<(), ModelSpecError> {
    if given {
        Err(ModelSpecError::invalid(
            key,
            format!("does not apply to a {kind}"),
        ))
    } else {
        Ok(())
    }
}

fn parse_unit(unit: &str, key: &str) -> Result<LengthUnit, ModelSpecError> {
    unit.parse().map_err(|_| {
        ModelSpecError::invalid(
            key,
            format!("unknown length unit {unit:?}: use \"m\" or \"mm\""),
        )
    })
}

impl RawImplant {
    fn into_spec(self) -> Result<ImplantSpec, ModelSpecError> {
        match self.kind.as_str() {
            "preset" => {
                let kind = "preset implant";
                for (given, key) in [
                    (self.femur.is_some(), "implant.femur"),
                    (self.insert.is_some(), "implant.insert"),
                    (self.unit.is_some(), "implant.unit"),
                    (
                        self.insert_thickness_mm.is_some(),
                        "implant.insert_thickness_mm",
                    ),
                    (self.femur_placement.is_some(), "implant.femur_placement"),
                    (self.insert_placement.is_some(), "implant.insert_placement"),
                ] {
                    unused(given, key, kind)?;
                }
                let name = required(self.preset, "implant.preset", kind)?;
                let preset = ImplantPreset::ALL
                    .into_iter()
                    .find(|p| p.name() == name)
                    .ok_or_else(|| {
                        ModelSpecError::invalid(
                            "implant.preset",
                            format!(
                                "unknown preset {name:?} (expected ultra-congruent or cruciate-retaining)"
                            ),
                        )
                    })?;
                Ok(ImplantSpec::Preset(PresetImplant {
                    preset,
                    element_size_mm: self.element_size_mm,
                    femur_element_size_mm: self.femur_element_size_mm,
                    insert_element_size_mm: self.insert_element_size_mm,
                }))
            }
            "stl" => {
                let kind = "stl implant";
                for (given, key) in [
                    (self.preset.is_some(), "implant.preset"),
                    (self.element_size_mm.is_some(), "implant.element_size_mm"),
                    (
                        self.femur_element_size_mm.is_some(),
                        "implant.femur_element_size_mm",
                    ),
                    (
                        self.insert_element_size_mm.is_some(),
                        "implant.insert_element_size_mm",
                    ),
                ] {
                    unused(given, key, kind)?;
                }
                let unit = required(self.unit, "implant.unit", kind)?;
                Ok(ImplantSpec::Stl(StlImplant {
                    femur: required(self.femur, "implant.femur", kind)?,
                    insert: required(self.insert, "implant.insert", kind)?,
                    unit: parse_unit(&unit, "implant.unit")?,
                    insert_thickness_mm: required(
                        self.insert_thickness_mm,
                        "implant.insert_thickness_mm",
                        kind,
                    )?,
                    femur_placement: self.femur_placement,
                    insert_placement: self.insert_placement,
                }))
            }
            other => Err(ModelSpecError::invalid(
                "implant.kind",
                format!("unknown implant kind {other:?} (expected preset or stl)"),
            )),
        }
    }
}

impl From<ImplantSpec> for RawImplant {
    fn from(spec: ImplantSpec) -> Self {
        match spec {
            ImplantSpec::Preset(p) => RawImplant {
                kind: "preset".into(),
                preset: Some(p.preset.name().into()),
                element_size_mm: p.element_size_mm,
                femur_element_size_mm: p.femur_element_size_mm,
                insert_element_size_mm: p.insert_element_size_mm,
                ..RawImplant::default()
            },
            ImplantSpec::Stl(s) => RawImplant {
                kind: "stl".into(),
                femur: Some(s.femur),
                insert: Some(s.insert),
                unit: Some(s.unit.symbol().into()),
                insert_thickness_mm: Some(s.insert_thickness_mm),
                femur_placement: s.femur_placement,
                insert_placement: s.insert_placement,
                ..RawImplant::default()
            },
        }
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaw {
    kind: String,
    #[serde(
        default,
        rename = "modulus_MPa",
        skip_serializing_if = "Option::is_none"
    )]
    modulus_mpa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    poisson: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eps0: Option<f64>,
    #[serde(default, rename = "p0_MPa", skip_serializing_if = "Option::is_none")]
    p0_mpa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    exponent: Option<f64>,
}

impl RawLaw {
    fn into_spec(self) -> Result<LawSpec, ModelSpecError> {
        let poisson = self.poisson.unwrap_or(DEFAULT_POISSON);
        match self.kind.as_str() {
            "linear" | "log" => {
                let kind = format!("{} law", self.kind);
                unused(self.eps0.is_some(), "law.eps0", &kind)?;
                unused(self.p0_mpa.is_some(), "law.p0_MPa", &kind)?;
                unused(self.exponent.is_some(), "law.exponent", &kind)?;
                let modulus_mpa = required(self.modulus_mpa, "law.modulus_MPa", &kind)?;
                Ok(if self.kind == "linear" {
                    LawSpec::Linear {
                        modulus_mpa,
                        poisson,
                    }
                } else {
                    LawSpec::Log {
                        modulus_mpa,
                        poisson,
                    }
                })
            }
            "fregly" => {
                unused(self.modulus_mpa.is_some(), "law.modulus_MPa", "fregly law")?;
                let (e0, p0, n, _) = FreglyLaw::default().parameters();
                Ok(LawSpec::Fregly {
                    eps0: self.eps0.unwrap_or(e0),
                    p0_mpa: self.p0_mpa.unwrap_or(p0),
                    exponent: self.exponent.unwrap_or(n),
                    poisson,
                })
            }
            other => Err(ModelSpecError::invalid(
                "law.kind",
                format!("unknown law {other:?} (expected linear, log or fregly)"),
            )),
        }
    }
}

impl From<LawSpec> for RawLaw {
    fn from(spec: LawSpec) -> Self {
        match spec {
            LawSpec::Linear {
                modulus_mpa,
                poisson,
            }
            | LawSpec::Log {
                modulus_mpa,
                poisson,
            } => RawLaw {
                kind: spec.kind().into(),
                modulus_mpa: Some(modulus_mpa),
                poisson: Some(poisson),
                ..RawLaw::default()
            },
            LawSpec::Fregly {
                eps0,
                p0_mpa,
                exponent,
                poisson,
            } => RawLaw {
                kind: "fregly".into(),
                eps0: Some(eps0),
                p0_mpa: Some(p0_mpa),
                exponent: Some(exponent),
                poisson: Some(poisson),
                ..RawLaw::default()
            },
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLigament {
    name: String,
    #[serde(rename = "stiffness_N")]
    stiffness_n: f64,
    transition_strain: f64,
    femoral_point_mm: [f64; 3],
    tibial_point_mm: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    slack_length_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reference_strain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reference_pose: Option<PoseSpec>,
}

impl RawLigament {
    fn into_spec(self, i: usize) -> Result<LigamentSpec, ModelSpecError> {
        let key = |k: &str| format!("ligament[{i}].{k}");
        let slack = match (self.slack_length_mm, self.reference_strain) {
            (Some(length), None) => {
                unused(
                    self.reference_pose.is_some(),
                    &key("reference_pose"),
                    "ligament given by its slack length",
                )?;
                LigamentSlack::Length(length)
            }
            (None, Some(strain)) => LigamentSlack::ReferenceStrain {
                strain,
                pose: self.reference_pose.unwrap_or_default(),
            },
            _ => {
                return Err(ModelSpecError::invalid(
                    format!("ligament[{i}]"),
                    "give exactly one of slack_length_mm and reference_strain",
                ));
            }
        };
        Ok(LigamentSpec {
            name: self.name,
            stiffness_n: self.stiffness_n,
            transition_strain: self.transition_strain,
            femoral_point_mm: self.femoral_point_mm,
            tibial_point_mm: self.tibial_point_mm,
            slack,
        })
    }
}

impl From<LigamentSpec> for RawLigament {
    fn from(l: LigamentSpec) -> Self {
        let (slack_length_mm, reference_strain, reference_pose) = match l.slack {
            LigamentSlack::Length(s) => (Some(s), None, None),
            LigamentSlack::ReferenceStrain { strain, pose } => (None, Some(strain), Some(pose)),
        };
        RawLigament {
            name: l.name,
            stiffness_n: l.stiffness_n,
            transition_strain: l.transition_strain,
            femoral_point_mm: l.femoral_point_mm,
            tibial_point_mm: l.tibial_point_mm,
            slack_length_mm,
            reference_strain,
            reference_pose,
        }
    }
}

impl From<JointModelSpec> for RawModel {
    fn from(spec: JointModelSpec) -> Self {
        RawModel {
            implant: spec.implant.into(),
            law: spec.law.into(),
            contact: spec.contact,
            ligaments: spec.ligaments.into_iter().map(Into::into).collect(),
            start: spec.start,
        }
    }
}

impl TryFrom<RawModel> for JointModelSpec {
    type Error = String;

    fn try_from(raw: RawModel) -> Result<Self, String> {
        let spec = JointModelSpec::try_from_raw(raw).map_err(|e| e.to_string())?;
        spec.validate().map_err(|e| e.to_string())?;
        Ok(spec)
    }
}

/// The implant manifest of the earlier format: an STL implant on the Fregly et al. (2008) law.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    unit: String,
    insert_thickness_mm: f64,
    #[serde(default)]
    femur: Placement,
    #[serde(default)]
    insert: Placement,
    #[serde(default)]
    femur_stl: Option<PathBuf>,
    #[serde(default)]
    insert_stl: Option<PathBuf>,
}

impl RawManifest {
    fn to_spec(&self) -> Result<JointModelSpec, ModelSpecError> {
        // The manifest's placements always applied (an absent table is the identity), as the
        // reproductions did.
        Ok(JointModelSpec::new(ImplantSpec::Stl(StlImplant {
            femur: self.femur_stl.clone().unwrap_or("femur.stl".into()),
            insert: self.insert_stl.clone().unwrap_or("insert.stl".into()),
            unit: parse_unit(&self.unit, "unit")?,
            insert_thickness_mm: self.insert_thickness_mm,
            femur_placement: Some(self.femur),
            insert_placement: Some(self.insert),
        })))
    }
}
