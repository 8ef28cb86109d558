//! The implant a study runs on: the parametric ultra-congruent preset of arthro-geometry, or a
//! joint-model file (arthro-scenarios' `JointModelSpec`, the format of `arthro simulate
//! --model`, `docs/joint-model.md`) in a directory or given itself.
//!
//! ## The implant directory
//!
//! ```text
//! DIR/femur.stl      the femoral component's contact surface (femoral frame)
//! DIR/insert.stl     the insert's articular surface (tibial implant frame)
//! DIR/implant.toml   the joint-model file
//! ```
//!
//! `implant.toml` is a joint-model file, or an implant manifest of the earlier format, which
//! arthro-scenarios still reads (an STL implant on the Fregly et al. 2008 law):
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
//! (in the current format: `[implant]` with `kind = "stl"`, `femur`, `insert`, `unit`,
//! `insert_thickness_mm` and the tables `[implant.femur_placement]`,
//! `[implant.insert_placement]`). A placement maps a point `p` of the STL (after the unit
//! conversion) to `R p + t`, with `t = translation_mm` and `R = Rz(c) Ry(b) Rx(a)` for
//! `rotation_deg = [a, b, c]` (`arthro_scenarios::Placement`). The tibial implant frame is
//! that of arthro (right knee): +x lateral, +y anterior, +z superior; at zero joint
//! coordinates the femoral frame coincides with it.
//!
//! Instead of a directory, `--implant` also takes the file itself (a path ending in `.toml`);
//! in the earlier format its optional keys `femur_stl` and `insert_stl` then name the two STL
//! files, relative to the file's directory (default `femur.stl` and `insert.stl` there).
//! `reproductions/implants/cams-innex.toml` is such a manifest for the CAMS-Knee Innex FIXUC
//! surfaces in `../shared/data/implants/cams-innex/` (beside the checkout):
//! `--implant reproductions/implants/cams-innex.toml`. The studies take the implant, the law
//! and the contact options of the file; a file with ligaments or a start pose is refused
//! (those are `arthro simulate`'s).

use std::path::{Path, PathBuf};
use std::str::FromStr;

use arthro::contact::{AnyLaw, ContactModel, ContactOptions};
use arthro::geometry::TriMesh;
use arthro::geometry::implant::{Implant, ImplantPreset};
use arthro::scenarios::{BuildOptions, ImplantSpec, JointModelSpec, LawSpec, PresetImplant};

use crate::Error;

/// Where the implant comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImplantSource {
    /// The parametric ultra-congruent preset of arthro-geometry (`ultra-congruent`).
    UltraCongruent,
    /// A directory with `femur.stl`, `insert.stl` and `implant.toml`, or a joint-model file
    /// (`.toml`).
    Dir(PathBuf),
}

impl FromStr for ImplantSource {
    type Err = Error;

    /// `ultra-congruent`, or any other text as a directory path.
    fn from_str(s: &str) -> Result<Self, Error> {
        if s == ImplantPreset::UltraCongruent.name() {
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
    /// Contact model: insert layer, femoral surface, the pressure law (the Fregly et al. 2008
    /// law unless a joint-model file names another).
    pub model: ContactModel<AnyLaw>,
    /// One line saying what the implant is (for the report).
    pub description: String,
    /// The insert surface of the contact (tibial frame, mm), one triangle per contact element:
    /// what the pressure maps draw.
    pub insert_mesh: TriMesh,
}

/// The joint-model specification of a parametric preset at `sizes` (Fregly et al. 2008 law).
pub fn preset_spec(preset: ImplantPreset, sizes: ElementSizes) -> JointModelSpec {
    JointModelSpec::new(ImplantSpec::Preset(PresetImplant {
        femur_element_size_mm: Some(sizes.femur_mm),
        insert_element_size_mm: Some(sizes.insert_mm),
        ..PresetImplant::new(preset)
    }))
}

/// `model` with serial contact passes: studies parallelise over simulations instead (the
/// results are the same bits either way).
fn serial(model: &ContactModel<AnyLaw>) -> Result<ContactModel<AnyLaw>, Error> {
    let options = ContactOptions {
        parallel: false,
        ..*model.options()
    };
    Ok(model.clone().with_options(options)?)
}

/// The contact model of a parametric preset at `sizes` with the Fregly et al. (2008) law and
/// serial contact passes (studies parallelise over simulations), and the implant it is built
/// from.
///
/// # Errors
/// Building the meshes or the contact model.
pub fn preset_model(
    preset: ImplantPreset,
    sizes: ElementSizes,
) -> Result<(ContactModel<AnyLaw>, Implant), Error> {
    let built = preset_spec(preset, sizes).build(&BuildOptions::default())?;
    let implant = built
        .implant
        .ok_or_else(|| Error::Input("a preset builds its implant".into()))?;
    Ok((serial(built.model.contact())?, implant))
}

/// The joint-model file of an implant directory (`DIR/implant.toml`), or the file itself.
fn model_file(path: &Path) -> PathBuf {
    if path.extension().is_some_and(|e| e == "toml") {
        path.to_path_buf()
    } else {
        path.join("implant.toml")
    }
}

/// Builds the contact model of `source`: the preset with the Fregly et al. (2008) UHMWPE law
/// at `sizes`, or the joint-model file's implant, law and contact options (`sizes` applies to
/// a preset in the file whose element sizes it does not give; STL surfaces are used as
/// meshed). Contact passes run serially: studies parallelise over simulations instead.
///
/// # Errors
/// Reading the file or the STL files, a file with ligaments, a start pose or friction, or
/// building the meshes and the contact model.
pub fn load(source: &ImplantSource, sizes: ElementSizes) -> Result<LoadedImplant, Error> {
    match source {
        ImplantSource::UltraCongruent => {
            let (model, implant) = preset_model(ImplantPreset::UltraCongruent, sizes)?;
            let description = format!(
                "parametric ultra-congruent implant (arthro-geometry preset), elements {} mm \
                 femur ({} triangles), {} mm insert ({} triangles)",
                sizes.femur_mm,
                implant.femur().len(),
                sizes.insert_mm,
                implant.insert().len()
            );
            Ok(LoadedImplant {
                model,
                description,
                insert_mesh: implant.insert().clone(),
            })
        }
        ImplantSource::Dir(path) => {
            let file = model_file(path);
            let mut spec = JointModelSpec::from_path(&file)?;
            if !spec.ligaments.is_empty() || spec.start.is_some() {
                return Err(Error::Input(format!(
                    "{}: the studies take the implant, law and contact of a joint-model file; \
                     its ligaments and start pose are arthro simulate's (remove them)",
                    file.display()
                )));
            }
            if spec.contact.friction.is_some() || spec.contact.elastic_slip_mm.is_some() {
                return Err(Error::Input(format!(
                    "{}: a study's friction is its --friction flag, which the report names; \
                     remove [contact] friction and elastic_slip_mm from the file",
                    file.display()
                )));
            }
            if let ImplantSpec::Preset(p) = &mut spec.implant
                && p.element_size_mm.is_none()
            {
                p.femur_element_size_mm.get_or_insert(sizes.femur_mm);
                p.insert_element_size_mm.get_or_insert(sizes.insert_mm);
            }
            let built = spec
                .build(&BuildOptions::default())
                .map_err(|e| e.in_file(&file))?;
            let model = serial(built.model.contact())?;
            let mut description = match &spec.implant {
                ImplantSpec::Stl(stl) => format!(
                    "STL surfaces of {} ({} femoral, {} insert triangles, uniform {} mm layer)",
                    file.display(),
                    model.surface().len(),
                    model.layer().len(),
                    stl.insert_thickness_mm
                ),
                ImplantSpec::Preset(p) => {
                    let params = p.params();
                    format!(
                        "parametric {} implant (arthro-geometry preset) of {}, elements {} mm \
                         femur ({} triangles), {} mm insert ({} triangles)",
                        p.preset.name(),
                        file.display(),
                        params.femur.element_size_mm,
                        model.surface().len(),
                        params.insert.element_size_mm,
                        model.layer().len()
                    )
                }
            };
            if spec.law != LawSpec::default() {
                description.push_str(&format!(", {} law {:?}", spec.law.kind(), spec.law));
            }
            Ok(LoadedImplant {
                model,
                description,
                insert_mesh: built.insert_mesh,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cams_innex_example_manifest_parses() {
        let text = include_str!("../implants/cams-innex.toml");
        let m = JointModelSpec::from_toml_str(text).unwrap();
        let ImplantSpec::Stl(stl) = m.implant else {
            panic!("an STL implant")
        };
        assert_eq!(stl.unit, arthro::geometry::LengthUnit::Metre);
        assert_eq!(
            stl.femur_placement.unwrap().translation_mm,
            [0.0, -8.0, -15.0]
        );
        assert_eq!(m.law, LawSpec::default());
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
        let p = arthro::scenarios::Placement {
            translation_mm: [1.0, 2.0, 3.0],
            rotation_deg: [0.0, 0.0, 90.0],
        };
        let q = p.pose() * arthro::contact::nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((q - arthro::contact::nalgebra::Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12);
    }

    #[test]
    fn the_studies_and_arthro_simulate_run_one_model_file_to_the_same_bits() {
        // One model file (STL surfaces of the coarse preset, placed, Fregly law) read by the
        // studies' loader (serial contact passes) and as `arthro simulate --model` reads it
        // (arthro-scenarios' `JointModelSpec::load`, parallel passes): the LDCS run of the
        // documented six-frame trial (docs/simulate.md) writes the same CSV bytes.
        use arthro::data::Trial;
        use arthro::geometry::{LengthUnit, write_stl_to};
        use arthro::scenarios::{DriverOptions, ScenarioPreset, simulate_trial};
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let implant = Implant::build(
            ImplantPreset::UltraCongruent
                .params()
                .with_element_size(2.0),
        )
        .unwrap();
        arthro::data::write_atomic(&d.join("femur.stl"), |w| {
            write_stl_to(w, implant.femur(), LengthUnit::Millimetre)
        })
        .unwrap();
        arthro::data::write_atomic(&d.join("insert.stl"), |w| {
            write_stl_to(w, implant.insert(), LengthUnit::Millimetre)
        })
        .unwrap();
        std::fs::write(
            d.join("implant.toml"),
            "[implant]\nkind = \"stl\"\nfemur = \"femur.stl\"\ninsert = \"insert.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[implant.insert_placement]\nrotation_deg = [0.0, 0.0, 0.5]\n\n[law]\nkind = \"fregly\"\n",
        )
        .unwrap();
        std::fs::write(
            d.join("trial.csv"),
            "time_s,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm,force_ml_N,force_ap_N,force_si_N,moment_fe_Nm,moment_aa_Nm,moment_ie_Nm\n0,0,0,0,0,0,37.2,0,-20,-800,0,0.5,-0.5\n0.01,5,0,0.5,0,-0.2,37.2,0,-15,-1000,0,1,-0.3\n0.02,10,0,1,0,-0.4,37.2,0,-10,-1200,0,1.5,0\n0.03,15,0,1.5,0,-0.6,37.2,0,-5,-1300,0,1.5,0.3\n",
        )
        .unwrap();
        let trial = Trial::read_csv(d.join("trial.csv")).unwrap();
        let study = load(&ImplantSource::Dir(d.to_path_buf()), ElementSizes::COARSE).unwrap();
        assert!(!study.model.options().parallel);
        let study_model = arthro::scenarios::JointModel::new(study.model);
        let cli = JointModelSpec::load(d.join("implant.toml"), &BuildOptions::default()).unwrap();
        assert!(cli.model.contact().options().parallel);
        let run = |model: &arthro::scenarios::JointModel<AnyLaw>, out: &str| {
            let sim = simulate_trial(
                model,
                &trial,
                &ScenarioPreset::Ldcs,
                &DriverOptions::default(),
            )
            .unwrap();
            assert!(sim.failures().is_empty());
            sim.output.write_csv_atomic(d.join(out)).unwrap();
            std::fs::read(d.join(out)).unwrap()
        };
        assert_eq!(run(&study_model, "study.csv"), run(&cli.model, "cli.csv"));
    }
}
