//! The placement of the TKA components: [`TkaPlacement`] and its default rule (the module docs of
//! [`crate::tka`]).

use arthro_geometry::TriMesh;
use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{FEMUR_BODY, PATELLA_BODY, TIBIA_BODY, TkaImplant, body_frame};
use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::Model;
use crate::osim::xml::body_fixed_xyz;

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
pub(crate) fn component_to_bone() -> Matrix3<f64> {
    Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()])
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
