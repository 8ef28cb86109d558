//! The implant a study runs on: the parametric ultra-congruent preset of arthro-geometry, or a
//! directory with two STL surfaces and a manifest.
//!
//! ## The implant directory
//!
//! ```text
//! DIR/femur.stl      the femoral component's contact surface (femoral frame)
//! DIR/insert.stl     the insert's articular surface (tibial implant frame)
//! DIR/implant.toml   the manifest
//! ```
//!
//! The manifest (TOML):
//!
//! ```toml
//! unit = "m"                  # length unit of both STL files: "m" or "mm" (required)
//! insert_thickness_mm = 6.0   # polyethylene thickness under every insert element, mm (required)
//!
//! [femur]                     # optional: placement of femur.stl in the femoral frame
//! translation_mm = [0.0, -8.0, -15.0]
//! rotation_deg = [0.0, 0.0, 0.0]
//!
//! [insert]                    # optional: placement of insert.stl in the tibial implant frame
//! translation_mm = [0.0, 0.0, 0.0]
//! rotation_deg = [0.0, 0.0, 0.0]
//! ```
//!
//! A placement maps a point `p` of the STL (after the unit conversion) to `R p + t`, with
//! `t = translation_mm` and `R = Rz(c) Ry(b) Rx(a)` for `rotation_deg = [a, b, c]` (rotations
//! about the fixed x, y, z axes, applied in that order; nalgebra's `from_euler_angles`).
//! The tibial implant frame is that of arthro (right knee): +x lateral, +y anterior,
//! +z superior; at zero joint coordinates the femoral frame coincides with it.
//!
//! Instead of a directory, `--implant` also takes the manifest file itself (a path ending in
//! `.toml`); its optional keys `femur_stl` and `insert_stl` then name the two STL files,
//! relative to the manifest's directory (default `femur.stl` and `insert.stl` there).
//! `reproductions/implants/cams-innex.toml` is such a manifest for the CAMS-Knee Innex FIXUC
//! surfaces in `../shared/data/implants/cams-innex/` (beside the checkout):
//! `--implant reproductions/implants/cams-innex.toml`.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use arthro::contact::nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
use arthro::contact::{
    ContactModel, ContactOptions, FemoralSurface, FreglyLaw, InsertLayer, Thickness,
};
use arthro::geometry::implant::{Implant, Preset};
use arthro::geometry::{LengthUnit, Pose, StlOptions, TriMesh, read_stl};
use serde::Deserialize;

use crate::Error;

/// Where the implant comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImplantSource {
    /// The parametric ultra-congruent preset of arthro-geometry (`ultra-congruent`).
    UltraCongruent,
    /// A directory with `femur.stl`, `insert.stl` and `implant.toml`, or a manifest file
    /// (`.toml`) naming its STL files.
    Dir(PathBuf),
}

impl FromStr for ImplantSource {
    type Err = Error;

    /// `ultra-congruent`, or any other text as a directory path.
    fn from_str(s: &str) -> Result<Self, Error> {
        if s == Preset::UltraCongruent.name() {
            Ok(Self::UltraCongruent)
        } else if s.is_empty() {
            Err(Error::Input(
                "empty implant: give ultra-congruent or a directory".into(),
            ))
        } else {
            Ok(Self::Dir(PathBuf::from(s)))
        }
    }
}

/// A rigid placement of an STL surface: translation (mm) and fixed-axis rotations (deg).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Translation, mm.
    #[serde(default)]
    pub translation_mm: [f64; 3],
    /// Rotations about x, y, z (applied in that order), degrees.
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

/// The `implant.toml` manifest of an implant directory (see the module docs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Length unit of both STL files: `m` or `mm`.
    pub unit: String,
    /// Polyethylene thickness under every insert element, mm.
    pub insert_thickness_mm: f64,
    /// Placement of `femur.stl` in the femoral frame.
    #[serde(default)]
    pub femur: Placement,
    /// Placement of `insert.stl` in the tibial implant frame.
    #[serde(default)]
    pub insert: Placement,
    /// The femoral STL, relative to the manifest's directory (default `femur.stl`).
    #[serde(default)]
    pub femur_stl: Option<PathBuf>,
    /// The insert STL, relative to the manifest's directory (default `insert.stl`).
    #[serde(default)]
    pub insert_stl: Option<PathBuf>,
}

impl Manifest {
    /// Parses and checks a manifest's text.
    ///
    /// # Errors
    /// [`Error::Manifest`] (path `implant.toml`) for bad TOML, an unknown unit, a thickness
    /// that is not positive and finite, or non-finite placements.
    pub fn parse(text: &str) -> Result<Self, Error> {
        Self::parse_at(text, Path::new("implant.toml"))
    }

    fn parse_at(text: &str, path: &Path) -> Result<Self, Error> {
        let bad = |message: String| Error::Manifest {
            path: path.to_path_buf(),
            message,
        };
        let m: Manifest = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        m.length_unit().map_err(bad)?;
        if !(m.insert_thickness_mm.is_finite() && m.insert_thickness_mm > 0.0) {
            return Err(bad(format!(
                "insert_thickness_mm = {} must be a positive number of mm",
                m.insert_thickness_mm
            )));
        }
        for (name, p) in [("femur", m.femur), ("insert", m.insert)] {
            if !p
                .translation_mm
                .iter()
                .chain(&p.rotation_deg)
                .all(|v| v.is_finite())
            {
                return Err(bad(format!("[{name}] placement values must be finite")));
            }
        }
        Ok(m)
    }

    /// Reads and checks `path`.
    ///
    /// # Errors
    /// [`Error::Io`] reading, else as [`Manifest::parse`].
    pub fn read(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse_at(&text, path)
    }

    /// The STL length unit.
    fn length_unit(&self) -> Result<LengthUnit, String> {
        match self.unit.as_str() {
            "m" => Ok(LengthUnit::Metre),
            "mm" => Ok(LengthUnit::Millimetre),
            other => Err(format!("unit = {other:?}: expected \"m\" or \"mm\"")),
        }
    }
}

/// Element sizes of the parametric preset, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementSizes {
    /// Femoral surface element size, mm.
    pub femur_mm: f64,
    /// Insert element size, mm.
    pub insert_mm: f64,
}

impl ElementSizes {
    /// The LDCS paper's element sizes: 0.5 mm femoral shell, 0.9 mm inlay (papers.md A).
    pub const PAPER: Self = Self {
        femur_mm: 0.5,
        insert_mm: 0.9,
    };
    /// A coarse mesh for quick runs (our choice: about a quarter of the paper's elements).
    pub const COARSE: Self = Self {
        femur_mm: 1.0,
        insert_mm: 1.8,
    };
}

/// A contact model ready for the solver, and what it is.
#[derive(Debug)]
pub struct LoadedImplant {
    /// Contact model: insert layer, femoral surface, the Fregly et al. 2008 law.
    pub model: ContactModel<FreglyLaw>,
    /// One line saying what the implant is (for the report).
    pub description: String,
}

/// The contact model of a parametric preset at `sizes` with the Fregly et al. (2008) law and
/// serial contact passes (studies parallelise over simulations), and the implant it is built
/// from.
///
/// # Errors
/// Building the meshes or the contact model.
pub fn preset_model(
    preset: Preset,
    sizes: ElementSizes,
) -> Result<(ContactModel<FreglyLaw>, Implant), Error> {
    let mut params = preset.params();
    params.femur.element_size_mm = sizes.femur_mm;
    params.insert.element_size_mm = sizes.insert_mm;
    let implant = Implant::build(params)?;
    let model = ContactModel::from_implant(&implant, FreglyLaw::default())?.with_options(
        ContactOptions {
            parallel: false,
            ..ContactOptions::default()
        },
    )?;
    Ok((model, implant))
}

/// Builds the contact model of `source` with the Fregly et al. (2008) UHMWPE law
/// ([`FreglyLaw::default`]). `sizes` applies to the parametric preset only; STL surfaces are
/// used as meshed. Contact passes run serially: studies parallelise over simulations instead.
///
/// # Errors
/// Reading the manifest or the STL files, or building the meshes and the contact model.
pub fn load(source: &ImplantSource, sizes: ElementSizes) -> Result<LoadedImplant, Error> {
    let serial = ContactOptions {
        parallel: false,
        ..ContactOptions::default()
    };
    match source {
        ImplantSource::UltraCongruent => {
            let (model, implant) = preset_model(Preset::UltraCongruent, sizes)?;
            let description = format!(
                "parametric ultra-congruent implant (arthro-geometry preset), elements {} mm \
                 femur ({} triangles), {} mm insert ({} triangles)",
                sizes.femur_mm,
                implant.femur().len(),
                sizes.insert_mm,
                implant.insert().len()
            );
            Ok(LoadedImplant { model, description })
        }
        ImplantSource::Dir(path) => {
            let (manifest_path, dir) = if path.extension().is_some_and(|e| e == "toml") {
                let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
                (path.clone(), dir)
            } else {
                (path.join("implant.toml"), path.clone())
            };
            let manifest = Manifest::read(&manifest_path)?;
            let unit = manifest.length_unit().map_err(|message| Error::Manifest {
                path: manifest_path.clone(),
                message,
            })?;
            let read = |name: &Path, placement: &Placement| -> Result<TriMesh, Error> {
                let (mesh, _) = read_stl(dir.join(name), &StlOptions::new(unit))?;
                Ok(mesh.transformed(&placement.pose()))
            };
            let femur_stl = manifest.femur_stl.clone().unwrap_or("femur.stl".into());
            let insert_stl = manifest.insert_stl.clone().unwrap_or("insert.stl".into());
            let femur = read(&femur_stl, &manifest.femur)?;
            let insert = read(&insert_stl, &manifest.insert)?;
            let mut layer =
                InsertLayer::new(&insert, Thickness::Uniform(manifest.insert_thickness_mm))?;
            layer.orient_toward(&Vector3::z());
            let model =
                ContactModel::new(layer, FemoralSurface::new(&femur)?, FreglyLaw::default())
                    .with_options(serial)?;
            let description = format!(
                "STL surfaces of {} ({} femoral, {} insert triangles, uniform {} mm layer)",
                manifest_path.display(),
                femur.len(),
                insert.len(),
                manifest.insert_thickness_mm
            );
            Ok(LoadedImplant { model, description })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_rejects_unknown_units_and_bad_thickness() {
        assert!(Manifest::parse("unit = \"in\"\ninsert_thickness_mm = 6\n").is_err());
        assert!(Manifest::parse("unit = \"mm\"\ninsert_thickness_mm = 0\n").is_err());
        assert!(Manifest::parse("unit = \"mm\"\ninsert_thickness_mm = 6\nfoo = 1\n").is_err());
    }

    #[test]
    fn the_cams_innex_example_manifest_parses() {
        let text = include_str!("../implants/cams-innex.toml");
        let m = Manifest::parse(text).unwrap();
        assert_eq!(m.unit, "m");
        assert_eq!(m.femur.translation_mm, [0.0, -8.0, -15.0]);
    }

    #[test]
    fn the_cams_innex_manifest_loads_the_shared_surfaces() {
        // Skipped without ../shared. Reference: the triangle counts in the binary STL headers of
        // the two files (28 532 femoral, 8 374 insert triangles).
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("implants/cams-innex.toml");
        let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/implants");
        if !shared.exists() {
            eprintln!("skipped: no {}", shared.display());
            return;
        }
        let sizes = ElementSizes {
            femur_mm: 0.5,
            insert_mm: 0.9,
        };
        let loaded = load(&ImplantSource::Dir(manifest), sizes).unwrap();
        assert_eq!(loaded.model.surface().len(), 28_532);
        assert_eq!(loaded.model.layer().len(), 8_374);
    }

    #[test]
    fn placement_rotates_about_fixed_axes_then_translates() {
        // 90 deg about z takes +x to +y (right-hand rule); then the translation is added.
        let p = Placement {
            translation_mm: [1.0, 2.0, 3.0],
            rotation_deg: [0.0, 0.0, 90.0],
        };
        let q = p.pose() * arthro::contact::nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((q - arthro::contact::nalgebra::Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12);
    }
}
