//! The inputs of the study: the implant, the level-walking trial, and the loads the nominal
//! simulation applies (the trial's axial force at its centre of pressure).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use arthro::contact::nalgebra::Vector3;
use arthro::contact::{AnyLaw, ContactModel};
use arthro::data::Trial;
use arthro::geometry::implant::ImplantPreset;
use arthro::scenarios::{FrameTargets, Wrench, frame_targets};
use datasets_synthetic as synth;

use crate::Error;
use crate::implant::{ElementSizes, ImplantSource};
use crate::lc_dc_ldcs::{FilterReading, TrialInput, load_trials};

/// Where the implant of the study comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FreglyImplant {
    /// The parametric cruciate-retaining preset of arthro-geometry (`cruciate-retaining`), a
    /// PFC Sigma CR look-alike: the design of Fregly et al. 2008.
    CruciateRetaining,
    /// A directory with `femur.stl`, `insert.stl` and `implant.toml` (see
    /// [`crate::implant`]), placed in the frame of the trial's kinematics: the nominal run
    /// starts from the trial's first SI (for the synthetic trials, the ultra-congruent
    /// preset's frame, as `reproductions/implants/cams-innex.toml` places the CAMS-Knee
    /// surfaces).
    Dir(PathBuf),
}

impl FromStr for FreglyImplant {
    type Err = Error;

    /// `cruciate-retaining` (or `cr`), or any other text as a directory path.
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "" => Err(Error::Input(
                "empty implant: give cruciate-retaining or a directory".into(),
            )),
            "cruciate-retaining" | "cr" => Ok(Self::CruciateRetaining),
            dir => Ok(Self::Dir(PathBuf::from(dir))),
        }
    }
}

/// The contact model of the study and what it is.
#[derive(Debug)]
pub(crate) struct StudyImplant {
    /// Insert layer, femoral surface, Fregly et al. 2008 law (nu = 0.46).
    pub model: ContactModel<AnyLaw>,
    /// One line for the report.
    pub description: String,
    /// Where the first frame of the nominal simulation starts in SI (mm), when the trial's
    /// own SI belongs to another implant; `None`: the trial's SI.
    pub start_si_mm: Option<f64>,
}

/// How far below the contact height the nominal simulation starts, mm (our choice: a little
/// interpenetration, so that the first iterate already has contact stiffness).
const START_PRESS_MM: f64 = 0.05;

/// Builds the implant: the preset at `sizes` (contact passes serial: the study parallelises
/// over simulations), or the directory's STL surfaces as meshed.
pub(crate) fn load_implant(
    source: &FreglyImplant,
    sizes: ElementSizes,
) -> Result<StudyImplant, Error> {
    match source {
        FreglyImplant::CruciateRetaining => {
            let (model, implant) =
                crate::implant::preset_model(ImplantPreset::CruciateRetaining, sizes)?;
            let p = implant.params();
            let description = format!(
                "parametric cruciate-retaining implant (arthro-geometry preset, PFC Sigma CR-like): \
                 sagittal conformity {:.2}, frontal conformity {:.2}, condylar spacing {} mm, \
                 {} mm minimum polyethylene, posterior lip; elements {} mm femur ({} triangles), \
                 {} mm insert ({} triangles)",
                p.sagittal_conformity(),
                p.frontal_conformity(),
                p.condyle_spacing_mm,
                p.insert.thickness_mm,
                sizes.femur_mm,
                implant.femur().len(),
                sizes.insert_mm,
                implant.insert().len()
            );
            Ok(StudyImplant {
                model,
                description,
                start_si_mm: Some(implant.contact_height_mm() - START_PRESS_MM),
            })
        }
        FreglyImplant::Dir(dir) => {
            let loaded = crate::implant::load(&ImplantSource::Dir(dir.clone()), sizes)?;
            Ok(StudyImplant {
                model: loaded.model,
                description: loaded.description,
                start_si_mm: None,
            })
        }
    }
}

/// The nominal trial of the synthetic data set: a right knee's level walking (our choice:
/// K5R, a right knee like the paper's patient, and the subject whose body mass is published,
/// Guo et al. 2024).
pub const SYNTHETIC_TRIAL: &str = "K5R_level_walking";

/// The synthetic data set holding [`SYNTHETIC_TRIAL`]: the full default data set in
/// `cache` when it is there and current, else that one trial generated into a `-fregly`
/// sibling of `cache` (seeds are per subject and trial, so it is the same trial).
fn synthetic_dir(cache: &Path) -> Result<PathBuf, Error> {
    let full = synth::Options::default();
    let stamp = cache.join(synth::generate::STAMP_FILE);
    if std::fs::read_to_string(&stamp).is_ok_and(|s| s == full.stamp()) {
        return Ok(cache.to_path_buf());
    }
    let options = synth::Options {
        only: Some(vec![("K5R", synth::Activity::LevelWalking)]),
        ..full
    };
    let name = cache
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = cache.with_file_name(format!("{name}-fregly"));
    Ok(synth::ensure_dataset_with(&dir, &options)?)
}

/// The nominal input trial and a line about where it came from.
pub(crate) struct NominalInput {
    /// Trial name (file stem).
    pub name: String,
    /// The trial (right knee; all twelve canonical channels).
    pub trial: Trial,
    /// Provenance for the report.
    pub provenance: String,
    /// Whether the trial is a synthetic truth (datasets-synthetic's ultra-congruent truth
    /// implant produced its kinematics).
    pub synthetic_truth: bool,
}

fn is_level_walking(t: &TrialInput) -> bool {
    t.name.contains("level_walking")
        || t.activity()
            .is_some_and(|a| a.replace('_', " ").eq_ignore_ascii_case("level walking"))
}

/// Picks the trial: `wanted` by name, else [`SYNTHETIC_TRIAL`], else the first level-walking
/// trial. For synthetic data (a true trial exists) the error-free true trial is used, since
/// the study imposes its own kinematic errors; otherwise the measured trial low-passed as in
/// the LDCS reproduction (6 Hz, `butter(4)` zero-phase).
pub(crate) fn nominal_input(
    data: Option<&Path>,
    wanted: Option<&str>,
) -> Result<NominalInput, Error> {
    let (dir, source) = match data {
        Some(d) => {
            if !d.is_dir() {
                return Err(Error::Input(format!("{}: not a directory", d.display())));
            }
            (d.to_path_buf(), format!("trials in {}", d.display()))
        }
        None => {
            let dir = synthetic_dir(&synth::generate::default_cache_dir())?;
            let source = format!(
                "datasets-synthetic (seed {}), cached in {}",
                synth::generate::DEFAULT_SEED,
                dir.display()
            );
            (dir, source)
        }
    };
    let trials = load_trials(&dir)?;
    let pick = match wanted {
        Some(w) => trials
            .iter()
            .position(|t| t.name == w)
            .ok_or_else(|| Error::Input(format!("no trial named {w:?} in {}", dir.display())))?,
        None => trials
            .iter()
            .position(|t| t.name == SYNTHETIC_TRIAL)
            .or_else(|| trials.iter().position(is_level_walking))
            .ok_or_else(|| {
                Error::Input(format!(
                    "no level-walking trial in {} (name one with --trial)",
                    dir.display()
                ))
            })?,
    };
    let chosen = trials[pick].clone();
    let name = chosen.name.clone();
    match chosen.truth {
        Some(truth) => Ok(NominalInput {
            provenance: format!("{source}: the true (error-free) trial {name}"),
            synthetic_truth: true,
            name,
            trial: truth,
        }),
        None => {
            let filtered = chosen.filtered(FilterReading::Scipy)?;
            Ok(NominalInput {
                provenance: format!(
                    "{source}: the measured trial {name}, low-passed at 6 Hz (butter(4), zero phase)"
                ),
                synthetic_truth: false,
                name,
                trial: filtered.measured,
            })
        }
    }
}

/// The axial force (N, compressive positive) and the centre of pressure `(x, y)` (mm, on the
/// plane `z = 0` of the tibial frame) of a measured wrench.
///
/// A force `F` at `r = (x, y, 0)` has the moment `r x F`, whose x and y components are
/// `y F_z` and `-x F_z` whatever the shear; so `x = -M_y / F_z`, `y = M_x / F_z`. This is how an
/// instrumented tibial tray reads its CoP (Fregly et al. 2008 measured the axial force and CoP
/// with four uniaxial load cells).
///
/// # Errors
/// [`Error::Input`] when the axial force is not compressive (`F_z >= 0`).
pub fn axial_and_cop(w: &Wrench) -> Result<(f64, [f64; 2]), Error> {
    let fz = w.force.z;
    if fz.is_nan() || fz >= 0.0 {
        return Err(Error::Input(format!(
            "axial force F_z = {fz} N is not compressive: no centre of pressure"
        )));
    }
    let cop = w
        .centre_of_pressure(&Vector3::zeros(), &Vector3::z())
        .ok_or_else(|| Error::Input(format!("no centre of pressure for F_z = {fz} N")))?;
    Ok((-fz, [cop.x, cop.y]))
}

/// The wrench the nominal simulation applies: the axial force alone at the centre of
/// pressure ([`Wrench::force_at_point`]), as the paper applies its measured force (papers.md B).
pub fn axial_at_cop(axial_n: f64, cop: [f64; 2]) -> Wrench {
    Wrench::force_at_point(
        Vector3::new(0.0, 0.0, -axial_n),
        Vector3::new(cop[0], cop[1], 0.0),
    )
}

/// Per frame of `trial`: its targets, axial force (N) and CoP (mm).
pub(crate) struct MeasuredLoads {
    /// The trial's frame targets (measured coordinates and loads).
    pub targets: Vec<FrameTargets>,
    /// Compressive axial force, N.
    pub axial_n: Vec<f64>,
    /// Centre of pressure `(x, y)`, mm.
    pub cop_mm: Vec<[f64; 2]>,
}

/// The trial's axial force and CoP per frame.
pub(crate) fn measured_loads(trial: &Trial) -> Result<MeasuredLoads, Error> {
    let targets = frame_targets(trial).map_err(|e| Error::Input(e.to_string()))?;
    let mut axial_n = Vec::with_capacity(targets.len());
    let mut cop_mm = Vec::with_capacity(targets.len());
    for (k, t) in targets.iter().enumerate() {
        let (a, c) = axial_and_cop(&t.loads)
            .map_err(|e| Error::Input(format!("nominal trial, frame {k}: {e}")))?;
        axial_n.push(a);
        cop_mm.push(c);
    }
    Ok(MeasuredLoads {
        targets,
        axial_n,
        cop_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cop_of_a_force_at_a_point_is_that_point() {
        // 1500 N down at (-6, 3, 0) with shear: r x F = (y Fz - 0, 0 - x Fz, x Fy - y Fx).
        let f = Vector3::new(20.0, -80.0, -1500.0);
        let r = Vector3::new(-6.0, 3.0, 0.0);
        let w = Wrench::force_at_point(f, r);
        let (axial, cop) = axial_and_cop(&w).unwrap();
        assert_eq!(axial, 1500.0);
        assert!((cop[0] + 6.0).abs() < 1e-12 && (cop[1] - 3.0).abs() < 1e-12);
        // The applied wrench: moment (y Fz, -x Fz, 0) = (-4500, -9000, 0) N*mm.
        let a = axial_at_cop(axial, cop);
        assert!((a.moment - Vector3::new(-4500.0, -9000.0, 0.0)).norm() < 1e-9);
        assert!(axial_and_cop(&Wrench::default()).is_err());
    }

    #[test]
    fn implant_names_parse() {
        assert_eq!(
            "cruciate-retaining".parse::<FreglyImplant>().unwrap(),
            FreglyImplant::CruciateRetaining
        );
        assert_eq!(
            "some/dir".parse::<FreglyImplant>().unwrap(),
            FreglyImplant::Dir("some/dir".into())
        );
        assert!("".parse::<FreglyImplant>().is_err());
    }
}
