//! The total-knee-replacement (TKA) version of a native-knee model such as lenhart2015: the
//! CAMS-Knee Innex femoral component on `femur_distal_r`, its inlay on `tibia_proximal_r`, a dome
//! patellar button on `patella_r`, the cruciate ligaments removed, written as an `.osim` that
//! keeps OpenSim-JAM's `Smith2018ArticularContactForce` / `Smith2018ContactMesh` elements (so
//! OpenSim-JAM reads it too) and every other byte of the source model ([`crate::osim::write`]).
//!
//! # What changes in the model
//!
//! - The three cartilage meshes of `tf_contact` and `pf_contact` (the forces keep their names)
//!   are renamed and replaced: `femur_component` (the component's surface, CoCrMo: elastic
//!   modulus 210 GPa, Poisson's ratio 0.3; its thickness is kept and does not matter),
//!   `tibia_inlay` and `patella_button` (UHMWPE: 463 MPa, Poisson's ratio 0.46; uniform
//!   thickness 6 mm under the inlay's dishes, as the ultra-congruent preset of arthro-geometry,
//!   and the button's total thickness), no back meshes, `use_variable_thickness` false. Both
//!   forces set `use_lumped_contact_model` false: OpenSim-JAM's layered formula, which arthro
//!   evaluates as a rigid surface on a layer when one modulus is at least 100 times the other.
//! - The cruciate bundles ([`cruciate_ligaments`]: every `Blankevoort1991Ligament` whose name
//!   starts with `ACL` or `PCL`) are removed, with anything that refers to them: the tibial-slope
//!   study's knee is cruciate-sacrificing (Guo et al. 2024).
//! - The meshes are written next to the `.osim` in metres (what `Smith2018ContactMesh` reads),
//!   each in its own component frame; the placement is the meshes' `location` and `orientation`
//!   in their bodies, so changing it (the tibial slope) changes only those two properties.
//!
//! # The placement rule (our choice, deterministic)
//!
//! Frames: the CAMS-Knee component frame (`+x` lateral, `+y` anterior, `+z` superior, right knee:
//! OpenSim-JAM's `cams_Mplus_right_contact.osim` names its knee translations `knee_lat_r`,
//! `knee_ant_r`, `knee_sup_r` along x, y, z) and lenhart2015's bone frames (OpenSim's `+x`
//! anterior, `+y` superior, `+z` lateral for the right leg). [`TkaPlacement::from_native`]:
//!
//! 1. **Femoral component**: rotated by the axis permutation (component x, y, z to body z, x, y:
//!    body-fixed x-y-z angles `(-pi/2, 0, -pi/2)`), then translated so that its distal-most point
//!    (smallest body y) is at the height of the native femoral cartilage's distal-most point, its
//!    posterior-most point (smallest x) at the cartilage's posterior-most, and the midpoint of its
//!    medio-lateral extent (z) at the cartilage's.
//! 2. **Inlay**: where OpenSim-JAM's CAMS model seats it relative to the femoral component at its
//!    default pose (8 mm anterior, 20 mm inferior of the component frame, no rotation; read from
//!    the `.osim`, not typed in), carried into `tibia_proximal_r` through the native model's
//!    default pose (lenhart2015's `knee_r` puts `tibia_proximal_r` on `femur_distal_r` at its
//!    default coordinates). The condyles then sit on the dishes (the initial gaps are
//!    [`TkaGaps`]).
//! 3. **Tibial slope** ([`TkaPlacement::tibial_slope_rad`], default 0): a rotation of the inlay
//!    about its own medio-lateral axis (component `+x`) through its origin; **posterior slope
//!    positive** (the posterior edge goes down, the anterior edge up). At 0 the inlay keeps the
//!    seat of step 2, its base plane perpendicular to `tibia_proximal_r`'s `y` (in lenhart2015
//!    the tibia's long axis). The inlay's origin is OpenSim-JAM's: at the level of the dish
//!    lowest points, about midway between them, 5.8 mm anterior of them; a posterior slope
//!    therefore lowers the dishes a little and raises the anterior rim (at full extension, 7 deg
//!    puts 2.4 mm of the rim into the component until the knee settles).
//! 4. **Patellar button**: its axis (button `+z`, toward the apex) along the area-weighted mean
//!    normal of the native patellar cartilage (the direction the articular surface faces, toward
//!    the femur), its button `x` along the patella's superior axis (`+y`) made perpendicular to
//!    it; its apex on that axis through the cartilage's area centroid, at the cartilage's
//!    farthest extent along it (where the median ridge was).
mod gaps;
mod placement;

use std::path::{Path, PathBuf};

use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl, write_stl_to};
use arthro_geometry::{PatellarButton, PatellarButtonParams, TriMesh};
use nalgebra::Isometry3;

use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::Model;
use crate::osim::read_model;
use crate::osim::write::{ComponentRef, ContactMeshEdit, EditReport, OsimEdit, write_edited_model};

pub use gaps::{TkaGaps, initial_gaps};
pub use placement::{ComponentPlacement, TkaPlacement, xyz_angles};

/// File names of the CAMS-Knee Innex surfaces and OpenSim-JAM's model of them in an implant folder.
pub const CAMS_FEMUR_STL: &str = "femur_implant_Mplus_JWI_contact.stl";
/// The inlay's surface.
pub const CAMS_INLAY_STL: &str = "tibia_inlay_JWI_contact.stl";
/// OpenSim-JAM's tibiofemoral model of the components.
pub const CAMS_OSIM: &str = "cams_Mplus_right_contact.osim";
/// The button's dome, as written next to the TKA model.
pub const BUTTON_STL: &str = "patella_button_dome.stl";

/// Element size of the TKA model's dome button (mm): 0.7 mm gives 4664 dome triangles of median
/// area 0.24 mm^2, lenhart2015's patellar cartilage resolution (6052 triangles, median 0.23
/// mm^2; the femoral cartilage's median is 0.23 mm^2 too). Why not the geometry crate's 1 mm
/// (2338 triangles, median 0.48 mm^2): a dome on the component's trochlea touches over 1 to 20
/// mm^2 at the 1 to 300 N of walking, so at 1 mm a handful of elements carries the
/// patellofemoral force and each element entering contact changes its stiffness by a large
/// fraction, a kink COMAK's optimisation has to step across (crate README, "The TKA model end to
/// end").
pub const BUTTON_ELEMENT_SIZE_MM: f64 = 0.7;

/// The TKA model's dome button: [`PatellarButtonParams::typical`]'s shape (35 mm diameter, 25
/// mm dome radius, 9 mm thick) meshed at [`BUTTON_ELEMENT_SIZE_MM`].
pub fn default_button() -> PatellarButtonParams {
    PatellarButtonParams {
        element_size_mm: BUTTON_ELEMENT_SIZE_MM,
        ..PatellarButtonParams::typical()
    }
}

/// Elastic modulus of CoCrMo (Pa), the femoral component's.
pub const COCRMO_MODULUS_PA: f64 = 210e9;
/// Poisson's ratio of CoCrMo (a handbook value; it does not enter a rigid surface's contact).
pub const COCRMO_POISSON: f64 = 0.3;
/// Elastic modulus of UHMWPE (Pa), the inlay's and the button's.
pub const UHMWPE_MODULUS_PA: f64 = 463e6;
/// Poisson's ratio of UHMWPE.
pub const UHMWPE_POISSON: f64 = 0.46;
/// Polyethylene thickness under the inlay's dishes (m): the ultra-congruent preset's 6 mm
/// (arthro-geometry's `ImplantPreset::UltraCongruent`).
pub const INLAY_THICKNESS_M: f64 = 0.006;

/// The bodies the components go on (lenhart2015's and OpenSim-JAM's names).
pub(crate) const FEMUR_BODY: &str = "femur_distal_r";
pub(crate) const TIBIA_BODY: &str = "tibia_proximal_r";
pub(crate) const PATELLA_BODY: &str = "patella_r";

/// The implant: the two CAMS-Knee surfaces, OpenSim-JAM's seat of the inlay and the button.
#[derive(Debug, Clone)]
pub struct TkaImplant {
    /// The femoral component's surface in its frame (mm).
    pub femoral_mm: TriMesh,
    /// The inlay's surface in its frame (mm).
    pub inlay_mm: TriMesh,
    /// The inlay's frame in the femoral component's frame at the CAMS model's default pose (m).
    pub inlay_in_femoral: Isometry3<f64>,
    /// The dome patellar button.
    pub button: PatellarButton,
    /// Where the surfaces were read.
    pub dir: PathBuf,
}

impl TkaImplant {
    /// Reads [`CAMS_FEMUR_STL`], [`CAMS_INLAY_STL`] (metres) and [`CAMS_OSIM`] from `dir`, and
    /// meshes the button.
    ///
    /// # Errors
    /// [`MusculoError::Io`] or [`MusculoError::InvalidInput`] naming the file that cannot be
    /// read; the `.osim` reader's errors; [`MusculoError::UnknownName`] if the CAMS model lacks
    /// the bodies or meshes named in the module docs.
    pub fn read_dir(dir: &Path, button: PatellarButtonParams) -> Result<Self> {
        let stl = |name: &str| -> Result<TriMesh> {
            let p = dir.join(name);
            read_stl(&p, &StlOptions::new(LengthUnit::Metre))
                .map(|(m, _)| m)
                .map_err(|e| MusculoError::InvalidInput(format!("{}: {e}", p.display())))
        };
        let femoral_mm = stl(CAMS_FEMUR_STL)?;
        let inlay_mm = stl(CAMS_INLAY_STL)?;
        let cams = read_model(dir.join(CAMS_OSIM))?;
        let kin = Kinematics::new(&cams, &cams.default_coordinates())?;
        let mesh_pose = |file: &str| -> Result<Isometry3<f64>> {
            let m = cams
                .contact_meshes
                .iter()
                .find(|m| m.mesh_file.given == file)
                .ok_or_else(|| MusculoError::UnknownName {
                    kind: "contact mesh with mesh_file",
                    name: format!("{file} (in {})", dir.join(CAMS_OSIM).display()),
                })?;
            Ok(kin.frame_pose(m.frame) * m.in_frame)
        };
        let inlay_in_femoral = mesh_pose(CAMS_FEMUR_STL)?.inverse() * mesh_pose(CAMS_INLAY_STL)?;
        let button = PatellarButton::build(button)
            .map_err(|e| MusculoError::InvalidInput(format!("patellar button: {e}")))?;
        Ok(Self {
            femoral_mm,
            inlay_mm,
            inlay_in_femoral,
            button,
            dir: dir.to_path_buf(),
        })
    }
}
pub(crate) fn body_frame(model: &Model, body: &str) -> Result<usize> {
    model
        .frame_index(&format!("/bodyset/{body}"))
        .ok_or_else(|| MusculoError::UnknownName {
            kind: "body",
            name: body.into(),
        })
}
/// The cruciate ligament bundles of a model: every ligament whose name starts with `ACL` or
/// `PCL` (lenhart2015: `ACLpl1-6`, `ACLam1-6`, `PCLal1-5`, `PCLpm1-5`).
pub fn cruciate_ligaments(model: &Model) -> Vec<String> {
    model
        .ligaments
        .iter()
        .filter(|l| l.name.starts_with("ACL") || l.name.starts_with("PCL"))
        .map(|l| l.name.clone())
        .collect()
}
/// A TKA model written to a folder.
#[derive(Debug, Clone)]
pub struct TkaModel {
    /// The `.osim` written.
    pub osim: PathBuf,
    /// The meshes written beside it: femoral component, inlay, button dome.
    pub meshes: [PathBuf; 3],
    /// The placement used.
    pub placement: TkaPlacement,
    /// The cruciate bundles removed (and anything removed with them).
    pub edits: EditReport,
    /// The initial gaps at the model's default pose.
    pub gaps: TkaGaps,
}

/// Builds the TKA model of `source` (a lenhart2015-like `.osim`) with `implant` placed by
/// `placement` and writes it to `out_dir` as `osim_name` with its three meshes.
///
/// # Errors
/// The reader's and the writer's errors (each names the file), [`MusculoError::Data`] if an
/// output cannot be written.
pub fn build_tka_model(
    source: &Path,
    implant: &TkaImplant,
    placement: &TkaPlacement,
    out_dir: &Path,
    osim_name: &str,
) -> Result<TkaModel> {
    let model = read_model(source)?;
    std::fs::create_dir_all(out_dir).map_err(|e| MusculoError::Io {
        path: out_dir.to_path_buf(),
        source: e,
    })?;
    let meshes = [
        out_dir.join(CAMS_FEMUR_STL),
        out_dir.join(CAMS_INLAY_STL),
        out_dir.join(BUTTON_STL),
    ];
    for (path, mesh) in meshes.iter().zip([
        &implant.femoral_mm,
        &implant.inlay_mm,
        implant.button.dome(),
    ]) {
        arthro_data::write_atomic(path, |w| write_stl_to(w, mesh, LengthUnit::Metre))?;
    }
    let tf = contact(&model, "tf_contact")?;
    let pf = contact(&model, "pf_contact")?;
    let femur_mesh = model.contact_meshes[tf.target_mesh].name.clone();
    let tibia_mesh = model.contact_meshes[tf.casting_mesh].name.clone();
    let patella_mesh = model.contact_meshes[pf.casting_mesh].name.clone();
    if model.contact_meshes[pf.target_mesh].name != femur_mesh {
        return Err(MusculoError::InvalidInput(format!(
            "{}: pf_contact's target mesh is not tf_contact's ({femur_mesh}): one femoral component serves both",
            source.display()
        )));
    }
    let tibial = placement.tibial_with_slope();
    let mesh_edit =
        |file: &str, body: &str, p: &ComponentPlacement, e: f64, nu: f64, t: Option<f64>| {
            ContactMeshEdit {
                mesh_file: Some(file.into()),
                frame: Some(format!("/bodyset/{body}")),
                location: Some(p.translation_m),
                orientation: Some(p.rotation_rad),
                elastic_modulus: Some(e),
                poissons_ratio: Some(nu),
                thickness: t,
                use_variable_thickness: Some(false),
                mesh_back_file: Some(String::new()),
            }
        };
    let button_t = implant.button.params().thickness_mm / 1000.0;
    let mut edits = vec![
        OsimEdit::ReplaceContactMesh {
            mesh: femur_mesh.clone(),
            with: mesh_edit(
                CAMS_FEMUR_STL,
                FEMUR_BODY,
                &placement.femoral,
                COCRMO_MODULUS_PA,
                COCRMO_POISSON,
                None,
            ),
        },
        OsimEdit::ReplaceContactMesh {
            mesh: tibia_mesh.clone(),
            with: mesh_edit(
                CAMS_INLAY_STL,
                TIBIA_BODY,
                &tibial,
                UHMWPE_MODULUS_PA,
                UHMWPE_POISSON,
                Some(INLAY_THICKNESS_M),
            ),
        },
        OsimEdit::ReplaceContactMesh {
            mesh: patella_mesh.clone(),
            with: mesh_edit(
                BUTTON_STL,
                PATELLA_BODY,
                &placement.patellar,
                UHMWPE_MODULUS_PA,
                UHMWPE_POISSON,
                Some(button_t),
            ),
        },
    ];
    for (old, new) in [
        (femur_mesh, "femur_component"),
        (tibia_mesh, "tibia_inlay"),
        (patella_mesh, "patella_button"),
    ] {
        if old != new {
            edits.push(OsimEdit::Rename {
                component: ComponentRef::typed("Smith2018ContactMesh", old),
                to: new.into(),
            });
        }
    }
    for force in ["tf_contact", "pf_contact"] {
        edits.push(OsimEdit::SetProperty {
            component: ComponentRef::typed("Smith2018ArticularContactForce", force),
            property: "use_lumped_contact_model".into(),
            value: "false".into(),
        });
    }
    edits.extend(
        cruciate_ligaments(&model)
            .into_iter()
            .map(|n| OsimEdit::Remove(ComponentRef::typed("Blankevoort1991Ligament", n))),
    );
    let osim = out_dir.join(osim_name);
    let report = write_edited_model(source, &osim, &edits)?;
    let gaps = initial_gaps(&model, implant, placement)?;
    Ok(TkaModel {
        osim,
        meshes,
        placement: *placement,
        edits: report,
        gaps,
    })
}

fn contact<'m>(model: &'m Model, name: &str) -> Result<&'m crate::model::ArticularContact> {
    model
        .contacts
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| MusculoError::UnknownName {
            kind: "articular contact",
            name: name.into(),
        })
}
