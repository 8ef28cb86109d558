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

use std::path::{Path, PathBuf};

use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl, write_stl_to};
use arthro_geometry::{PatellarButton, PatellarButtonParams, TriMesh};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::Model;
use crate::osim::read_model;
use crate::osim::write::{ComponentRef, ContactMeshEdit, EditReport, OsimEdit, write_edited_model};
use crate::osim::xml::body_fixed_xyz;

/// File names of the CAMS-Knee Innex surfaces and OpenSim-JAM's model of them in an implant folder.
pub const CAMS_FEMUR_STL: &str = "femur_implant_Mplus_JWI_contact.stl";
/// The inlay's surface.
pub const CAMS_INLAY_STL: &str = "tibia_inlay_JWI_contact.stl";
/// OpenSim-JAM's tibiofemoral model of the components.
pub const CAMS_OSIM: &str = "cams_Mplus_right_contact.osim";
/// The button's dome, as written next to the TKA model.
pub const BUTTON_STL: &str = "patella_button_dome.stl";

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

/// The bodies the components go on.
const FEMUR_BODY: &str = "femur_distal_r";
const TIBIA_BODY: &str = "tibia_proximal_r";
const PATELLA_BODY: &str = "patella_r";

/// Where one component's mesh frame sits in its body: what the `Smith2018ContactMesh`'s
/// `location` and `orientation` hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComponentPlacement {
    /// The mesh frame's origin in the body frame (m).
    pub translation_m: Vector3<f64>,
    /// The mesh frame's orientation in the body frame: OpenSim's body-fixed x-y-z angles (rad).
    pub rotation_rad: Vector3<f64>,
}

impl ComponentPlacement {
    /// The placement of a rigid transform (m).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            translation_m: iso.translation.vector,
            rotation_rad: xyz_angles(&iso.rotation.to_rotation_matrix()),
        }
    }

    /// The mesh frame in the body frame (m).
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation_m),
            body_fixed_xyz(self.rotation_rad),
        )
    }
}

/// Body-fixed x-y-z angles `(a, b, c)` with `R = Rx(a) Ry(b) Rz(c)` (rad); `b` in
/// `[-pi/2, pi/2]`.
pub fn xyz_angles(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let b = m[(0, 2)].clamp(-1.0, 1.0).asin();
    let a = (-m[(1, 2)]).atan2(m[(2, 2)]);
    let c = (-m[(0, 1)]).atan2(m[(0, 0)]);
    Vector3::new(a, b, c)
}

/// The placement of the three components (see the module docs for the default rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TkaPlacement {
    /// The femoral component in `femur_distal_r`.
    pub femoral: ComponentPlacement,
    /// The inlay in `tibia_proximal_r`, before the slope.
    pub tibial: ComponentPlacement,
    /// Rotation of the inlay about its medio-lateral axis (component `+x`) through its origin
    /// (rad); posterior slope positive.
    pub tibial_slope_rad: f64,
    /// The button in `patella_r`.
    pub patellar: ComponentPlacement,
}

impl TkaPlacement {
    /// The default placement for `model` (its native cartilage meshes) and `implant` (module docs).
    ///
    /// # Errors
    /// [`MusculoError::UnknownName`] if a body or cartilage mesh the rule needs is missing;
    /// [`MusculoError::InvalidInput`] if a mesh cannot be read.
    pub fn from_native(model: &Model, implant: &TkaImplant) -> Result<Self> {
        let native = NativeSurfaces::of(model)?;
        let perm = component_to_bone();
        // 1. Femoral component.
        let rotated: Vec<Vector3<f64>> = implant
            .femoral_mm
            .vertices()
            .iter()
            .map(|p| perm * p.coords)
            .collect();
        let (lo, hi) = bounds(&rotated);
        let (nlo, nhi) = bounds_of(&native.femur_mm);
        let t_mm = Vector3::new(
            nlo.x - lo.x,
            nlo.y - lo.y,
            0.5 * (nlo.z + nhi.z) - 0.5 * (lo.z + hi.z),
        );
        let femoral = Isometry3::from_parts(
            Translation3::from(t_mm / 1000.0),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(perm)),
        );
        // 2. Inlay: the design's seat relative to the femoral component, carried into the tibia
        // through the native default pose.
        let kin = Kinematics::new(model, &model.default_coordinates())?;
        let femur = body_frame(model, FEMUR_BODY)?;
        let tibia = body_frame(model, TIBIA_BODY)?;
        let femur_in_tibia = kin.frame_pose(tibia).inverse() * kin.frame_pose(femur);
        let tibial = femur_in_tibia * femoral * implant.inlay_in_femoral;
        // 4. Button.
        let (axis, centroid) = facing(&native.patella_mm);
        let reach = native
            .patella_mm
            .vertices()
            .iter()
            .map(|v| axis.dot(&(v.coords - centroid)))
            .fold(f64::NEG_INFINITY, f64::max);
        let apex = centroid + axis * reach;
        let sup = Vector3::y();
        let bx = (sup - axis * axis.dot(&sup)).normalize();
        let by = axis.cross(&bx);
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[bx, by, axis]));
        let origin = apex - axis * implant.button.params().thickness_mm;
        let patellar = Isometry3::from_parts(
            Translation3::from(origin / 1000.0),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        Ok(Self {
            femoral: ComponentPlacement::from_isometry(&femoral),
            tibial: ComponentPlacement::from_isometry(&tibial),
            tibial_slope_rad: 0.0,
            patellar: ComponentPlacement::from_isometry(&patellar),
        })
    }

    /// The same placement with the tibial slope set (rad, posterior slope positive).
    pub fn with_tibial_slope(mut self, slope_rad: f64) -> Self {
        self.tibial_slope_rad = slope_rad;
        self
    }

    /// The inlay's placement with the slope applied: orientation `R_tibial Rx(slope)`, the same
    /// origin.
    pub fn tibial_with_slope(&self) -> ComponentPlacement {
        let iso = self.tibial.isometry()
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.tibial_slope_rad);
        ComponentPlacement {
            translation_m: self.tibial.translation_m,
            rotation_rad: xyz_angles(&iso.rotation.to_rotation_matrix()),
        }
    }

    /// The placement as a small TOML document (m, rad; the slope also in degrees), every number
    /// a float in its shortest round-trip spelling.
    pub fn to_toml(&self) -> String {
        let mut s = String::from(
            "# arthro TKA placement: each mesh frame in its body, translation_m in metres, \
             rotation_rad as OpenSim's body-fixed x-y-z angles in radians\n",
        );
        s.push_str(&format!(
            "tibial_slope_rad = {:?}\ntibial_slope_deg = {:?}\n",
            self.tibial_slope_rad,
            self.tibial_slope_rad.to_degrees()
        ));
        let sloped = self.tibial_with_slope();
        for (name, body, p) in [
            ("femoral", FEMUR_BODY, &self.femoral),
            ("tibial", TIBIA_BODY, &self.tibial),
            ("tibial_with_slope", TIBIA_BODY, &sloped),
            ("patellar", PATELLA_BODY, &self.patellar),
        ] {
            // `{:?}` keeps a decimal point (`0.0`), so every number is a TOML float.
            let v = |x: &Vector3<f64>| format!("[{:?}, {:?}, {:?}]", x.x, x.y, x.z);
            s.push_str(&format!(
                "\n[{name}]\nbody = \"{body}\"\ntranslation_m = {}\nrotation_rad = {}\n",
                v(&p.translation_m),
                v(&p.rotation_rad)
            ));
        }
        s
    }
}

/// Rotation from the CAMS-Knee component frame (x lateral, y anterior, z superior) to the
/// OpenSim bone frame (x anterior, y superior, z lateral), right knee.
fn component_to_bone() -> Matrix3<f64> {
    Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()])
}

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

/// The native cartilage surfaces in their bodies' frames (mm).
struct NativeSurfaces {
    femur_mm: TriMesh,
    patella_mm: TriMesh,
}

impl NativeSurfaces {
    fn of(model: &Model) -> Result<Self> {
        let contact_mesh = |force: &str, target: bool| -> Result<TriMesh> {
            let c = model
                .contacts
                .iter()
                .find(|c| c.name == force)
                .ok_or_else(|| MusculoError::UnknownName {
                    kind: "articular contact",
                    name: force.into(),
                })?;
            let m = &model.contact_meshes[if target {
                c.target_mesh
            } else {
                c.casting_mesh
            }];
            let path = m.mesh_file.resolved.as_ref().ok_or_else(|| {
                MusculoError::InvalidInput(format!(
                    "contact mesh `{}`: mesh file `{}` not found beside the model",
                    m.name, m.mesh_file.given
                ))
            })?;
            let (mesh, _) = read_stl(path, &StlOptions::new(LengthUnit::Metre))
                .map_err(|e| MusculoError::InvalidInput(format!("{}: {e}", path.display())))?;
            // Into the body frame: the frame's pose in its body, then the mesh's in the frame.
            let pose = model.frames[m.frame].in_body * m.in_frame;
            let mm = Isometry3::from_parts(
                Translation3::from(pose.translation.vector * 1000.0),
                pose.rotation,
            );
            let v = mesh
                .vertices()
                .iter()
                .map(|p| mm * Point3::from(p.coords.component_mul(&m.scale_factors)))
                .collect();
            TriMesh::new(v, mesh.triangles().to_vec())
                .map_err(|e| MusculoError::InvalidInput(format!("{}: {e}", path.display())))
        };
        Ok(Self {
            femur_mm: contact_mesh("tf_contact", true)?,
            patella_mm: contact_mesh("pf_contact", false)?,
        })
    }
}

fn body_frame(model: &Model, body: &str) -> Result<usize> {
    model
        .frame_index(&format!("/bodyset/{body}"))
        .ok_or_else(|| MusculoError::UnknownName {
            kind: "body",
            name: body.into(),
        })
}

fn bounds(points: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

fn bounds_of(m: &TriMesh) -> (Vector3<f64>, Vector3<f64>) {
    let v: Vec<Vector3<f64>> = m.vertices().iter().map(|p| p.coords).collect();
    bounds(&v)
}

/// The unit area-weighted mean normal of a surface and its area centroid (mm).
fn facing(m: &TriMesh) -> (Vector3<f64>, Vector3<f64>) {
    let (mut n, mut c, mut a) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for t in 0..m.len() {
        let av = m.area_vector(t);
        n += av;
        c += m.centroid(t).coords * av.norm();
        a += av.norm();
    }
    (n.normalize(), c / a)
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

/// The initial gaps between the components at the model's default pose (mm; negative is
/// overlap): for each tibiofemoral compartment the smallest signed distance from an inlay vertex
/// of that side (component `x < 0` medial, `x > 0` lateral, right knee) to the femoral surface,
/// and the same from the button's dome to the femoral surface. The signed distance of a point is
/// its height above the plane of the nearest femoral triangle (by centroid), along that
/// triangle's outward normal: exact on a flat patch, within the triangles' sagitta elsewhere.
/// Each gap comes with the point where it is smallest, in its component's frame (mm): with the
/// CAMS-Knee Innex inlay at zero slope that is on the raised anterior rim, not in the dish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TkaGaps {
    /// Medial tibiofemoral gap (mm).
    pub medial_mm: f64,
    /// Where it is smallest: an inlay vertex in the inlay's frame (mm).
    pub medial_at_mm: Point3<f64>,
    /// Lateral tibiofemoral gap (mm).
    pub lateral_mm: f64,
    /// Where it is smallest: an inlay vertex in the inlay's frame (mm).
    pub lateral_at_mm: Point3<f64>,
    /// Patellofemoral gap (mm).
    pub patellofemoral_mm: f64,
    /// Where it is smallest: a dome vertex in the button's frame (mm).
    pub patellofemoral_at_mm: Point3<f64>,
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

/// The initial gaps of the placed components at `model`'s default pose ([`TkaGaps`]).
///
/// # Errors
/// [`MusculoError::UnknownName`] if the model lacks `femur_distal_r`, `tibia_proximal_r` or
/// `patella_r`.
pub fn initial_gaps(
    model: &Model,
    implant: &TkaImplant,
    placement: &TkaPlacement,
) -> Result<TkaGaps> {
    let kin = Kinematics::new(model, &model.default_coordinates())?;
    let pose = |body: &str, p: &ComponentPlacement| -> Result<Isometry3<f64>> {
        Ok(kin.frame_pose(body_frame(model, body)?) * p.isometry())
    };
    let to_mm = |iso: Isometry3<f64>| {
        Isometry3::from_parts(
            Translation3::from(iso.translation.vector * 1000.0),
            iso.rotation,
        )
    };
    let femur = to_mm(pose(FEMUR_BODY, &placement.femoral)?);
    let inlay = to_mm(pose(TIBIA_BODY, &placement.tibial_with_slope())?);
    let button = to_mm(pose(PATELLA_BODY, &placement.patellar)?);
    // Femoral triangle centroids and outward normals in ground (mm).
    let f = &implant.femoral_mm;
    let planes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..f.len())
        .filter_map(|t| {
            let n = f.normal(t)?;
            Some(((femur * f.centroid(t)).coords, femur.rotation * n))
        })
        .collect();
    let gap = |p: Vector3<f64>| -> f64 {
        let (c, n) = planes
            .iter()
            .min_by(|a, b| {
                (a.0 - p)
                    .norm_squared()
                    .total_cmp(&(b.0 - p).norm_squared())
            })
            .expect("a femoral component has triangles");
        (p - c).dot(n)
    };
    let smallest = |points: &mut dyn Iterator<Item = &Point3<f64>>, pose: &Isometry3<f64>| {
        points.map(|v| (gap((pose * v).coords), *v)).fold(
            (f64::INFINITY, Point3::origin()),
            |a, b| {
                if b.0 < a.0 { b } else { a }
            },
        )
    };
    let side = |sign: f64| {
        smallest(
            &mut implant
                .inlay_mm
                .vertices()
                .iter()
                .filter(|v| v.x * sign > 0.0),
            &inlay,
        )
    };
    let (medial_mm, medial_at_mm) = side(-1.0);
    let (lateral_mm, lateral_at_mm) = side(1.0);
    let (patellofemoral_mm, patellofemoral_at_mm) =
        smallest(&mut implant.button.dome().vertices().iter(), &button);
    Ok(TkaGaps {
        medial_mm,
        medial_at_mm,
        lateral_mm,
        lateral_at_mm,
        patellofemoral_mm,
        patellofemoral_at_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xyz_angles_invert_opensims_body_fixed_sequence() {
        for a in [-2.5, -0.3, 0.0, 0.7, 3.0] {
            for b in [-1.2, 0.0, 0.4, 1.5] {
                for c in [-3.0, -0.9, 0.0, 1.1] {
                    let q = body_fixed_xyz(Vector3::new(a, b, c));
                    let back = body_fixed_xyz(xyz_angles(&q.to_rotation_matrix()));
                    assert!(q.angle_to(&back) < 1e-12, "{a} {b} {c}");
                }
            }
        }
        // The component-to-bone permutation is (-pi/2, 0, -pi/2).
        let r = Rotation3::from_matrix_unchecked(component_to_bone());
        let e = xyz_angles(&r);
        let h = std::f64::consts::FRAC_PI_2;
        assert!((e - Vector3::new(-h, 0.0, -h)).norm() < 1e-15, "{e}");
    }
}
