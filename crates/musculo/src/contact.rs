//! A model's `Smith2018ArticularContactForce`s evaluated with arthro-contact's cartilage pair
//! ([`arthro_contact::cartilage`]): the meshes read from their STL files, every property as the
//! model sets it, and the SI model converted at this boundary to the contact crate's
//! millimetres (lengths x 1000, pascals x 1e-6) and back.
//!
//! ```no_run
//! use arthro_musculo::contact::ArticularContactModel;
//! use arthro_musculo::{Kinematics, read_model};
//!
//! let model = read_model("lenhart2015.osim")?;
//! let tf = ArticularContactModel::from_model(&model, "tf_contact")?;
//! let kin = Kinematics::new(&model, &model.default_coordinates())?;
//! let f = tf.evaluate(&kin, &mut tf.new_cache())?;
//! println!("{:.1} N on the tibia over {:.0} mm^2", f.force.norm(), f.contact_area * 1e6);
//! # Ok::<(), arthro_musculo::MusculoError>(())
//! ```

use arthro_contact::Thickness;
use arthro_contact::cartilage::{
    CartilageCache, CartilageContact, CartilageLaw, CartilageMesh, CartilageResult,
    back_mesh_thickness,
};
use arthro_geometry::TriMesh;
use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl};
use nalgebra::{Isometry3, Matrix6, Matrix6xX, Point3, Vector3};

use crate::error::{MusculoError, Result};
use crate::kinematics::Kinematics;
use crate::model::{ContactMesh, MeshFile, Model};

/// Millimetres per metre.
const MM: f64 = 1000.0;

/// One `Smith2018ArticularContactForce` of a model, ready to evaluate.
#[derive(Debug, Clone)]
pub struct ArticularContactModel {
    /// The force's name (`tf_contact`).
    pub name: String,
    /// The casting mesh's name and frame (index into [`Model::frames`]).
    pub casting_mesh: String,
    /// The target mesh's name.
    pub target_mesh: String,
    casting_frame: usize,
    casting_in_frame: Isometry3<f64>,
    target_frame: usize,
    target_in_frame: Isometry3<f64>,
    pair: CartilageContact,
}

/// The contact forces at one pose (SI, ground frame unless stated).
#[derive(Debug, Clone, PartialEq)]
pub struct ArticularContactForces {
    /// Force on the casting mesh's body (N); the target's body receives its opposite.
    pub force: Vector3<f64>,
    /// Moment on the casting body about [`Self::point`] (N m); the target's body receives its
    /// opposite about the same point.
    pub moment: Vector3<f64>,
    /// The casting mesh frame's origin (m).
    pub point: Vector3<f64>,
    /// The generalized forces of the pair on the model's coordinates (N or N m per coordinate).
    pub generalized_forces: Vec<f64>,
    /// Area of the contacting casting triangles (m^2).
    pub contact_area: f64,
    /// Largest triangle pressure (Pa).
    pub peak_pressure: f64,
    /// Centre of pressure (m), `None` without contact.
    pub centre_of_pressure: Option<Vector3<f64>>,
    /// Elastic energy (J).
    pub energy: f64,
    /// The contact crate's result in the casting mesh frame (mm, N, N*mm, MPa).
    pub in_casting_frame: CartilageResult,
}

fn contact_error(name: &str, e: impl std::fmt::Display) -> MusculoError {
    MusculoError::InvalidInput(format!("contact `{name}`: {e}"))
}

/// The mesh file in millimetres with the model's scale factors applied.
fn load(owner: &str, file: &MeshFile, scale: &Vector3<f64>) -> Result<TriMesh> {
    let path = file.resolved.as_ref().ok_or_else(|| {
        contact_error(
            owner,
            format!("mesh file `{}` was not found beside the model", file.given),
        )
    })?;
    let (mesh, _) = read_stl(path, &StlOptions::new(LengthUnit::Metre))
        .map_err(|e| contact_error(owner, format!("{}: {e}", path.display())))?;
    if (scale - Vector3::repeat(1.0)).norm() == 0.0 {
        return Ok(mesh);
    }
    let vertices = mesh
        .vertices()
        .iter()
        .map(|p| Point3::from(p.coords.component_mul(scale)))
        .collect();
    TriMesh::new(vertices, mesh.triangles().to_vec()).map_err(|e| contact_error(owner, e))
}

/// The contact crate's layer for a `Smith2018ContactMesh` (mm, MPa).
fn layer(m: &ContactMesh) -> Result<CartilageMesh> {
    let mesh = load(&m.name, &m.mesh_file, &m.scale_factors)?;
    let thickness = if m.use_variable_thickness {
        let back = m.mesh_back_file.as_ref().ok_or_else(|| {
            contact_error(
                &m.name,
                "use_variable_thickness is true but no mesh_back_file",
            )
        })?;
        let back = load(&m.name, back, &m.scale_factors)?;
        Thickness::PerElement(
            back_mesh_thickness(
                &mesh,
                &back,
                m.thickness_range[0] * MM,
                m.thickness_range[1] * MM,
            )
            .map_err(|e| contact_error(&m.name, e))?,
        )
    } else {
        Thickness::Uniform(m.thickness * MM)
    };
    CartilageMesh::new(&mesh, thickness, m.elastic_modulus * 1e-6, m.poissons_ratio)
        .map_err(|e| contact_error(&m.name, e))
}

impl ArticularContactModel {
    /// Builds the contact force named `name` of `model`, reading its two meshes.
    ///
    /// # Errors
    /// [`MusculoError::UnknownName`] when the model has no such contact;
    /// [`MusculoError::InvalidInput`] naming the contact or mesh when a mesh file is missing or
    /// unreadable or a property is out of range.
    pub fn from_model(model: &Model, name: &str) -> Result<Self> {
        let c = model
            .contacts
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| MusculoError::UnknownName {
                kind: "contact force",
                name: name.to_string(),
            })?;
        let law = CartilageLaw::from_opensim(
            &c.elastic_foundation_formulation,
            c.use_lumped_contact_model,
        )
        .map_err(|e| contact_error(name, e))?;
        let casting = &model.contact_meshes[c.casting_mesh];
        let target = &model.contact_meshes[c.target_mesh];
        let pair = CartilageContact::new(
            layer(casting)?,
            layer(target)?,
            law,
            [c.proximity_range[0] * MM, c.proximity_range[1] * MM],
        )
        .map_err(|e| contact_error(name, e))?;
        Ok(Self {
            name: c.name.clone(),
            casting_mesh: casting.name.clone(),
            target_mesh: target.name.clone(),
            casting_frame: casting.frame,
            casting_in_frame: casting.in_frame,
            target_frame: target.frame,
            target_in_frame: target.in_frame,
            pair,
        })
    }

    /// The contact crate's pair (mm, MPa).
    pub fn pair(&self) -> &CartilageContact {
        &self.pair
    }

    /// A fresh warm-start cache.
    pub fn new_cache(&self) -> CartilageCache {
        self.pair.new_cache()
    }

    /// The casting and target mesh frames' poses in ground (m).
    pub fn mesh_poses(&self, kin: &Kinematics) -> (Isometry3<f64>, Isometry3<f64>) {
        (
            kin.frame_pose(self.casting_frame) * self.casting_in_frame,
            kin.frame_pose(self.target_frame) * self.target_in_frame,
        )
    }

    /// The target mesh frame in the casting mesh frame, in millimetres (the contact crate's
    /// pose).
    pub fn relative_pose_mm(&self, kin: &Kinematics) -> Isometry3<f64> {
        let (c, t) = self.mesh_poses(kin);
        let mut rel = c.inverse() * t;
        rel.translation.vector *= MM;
        rel
    }

    /// Evaluates the contact at the model's pose.
    ///
    /// # Errors
    /// [`MusculoError::InvalidInput`] naming the contact when the contact crate refuses (a
    /// cache of another pair, an overclosed nonlinear layer).
    pub fn evaluate(
        &self,
        kin: &Kinematics,
        cache: &mut CartilageCache,
    ) -> Result<ArticularContactForces> {
        let r = self
            .pair
            .evaluate(&self.relative_pose_mm(kin), cache)
            .map_err(|e| contact_error(&self.name, e))?;
        Ok(self.forces(kin, r))
    }

    /// The SI forces and generalized forces of a contact-crate result at this pose.
    fn forces(&self, kin: &Kinematics, r: CartilageResult) -> ArticularContactForces {
        let (xc, _) = self.mesh_poses(kin);
        let force = xc.rotation * r.force;
        let moment = xc.rotation * r.moment / MM;
        let point = xc.translation.vector;
        // Generalized forces: the wrench on the casting body at `point` and its opposite on
        // the target body at the same point (Q = J_c^T W - J_t^T W).
        let model = kin.model();
        let cb = model.frames[self.casting_frame].body;
        let tb = model.frames[self.target_frame].body;
        let local = |f: usize| (kin.frame_pose(f).inverse() * Point3::from(point)).coords;
        let jc = kin.point_jacobian(self.casting_frame, &local(self.casting_frame));
        let jt = kin.point_jacobian(self.target_frame, &local(self.target_frame));
        let wc = kin.angular_jacobian(cb);
        let wt = kin.angular_jacobian(tb);
        let generalized_forces = (0..kin.coordinates().len())
            .map(|k| {
                (jc.column(k) - jt.column(k)).dot(&force)
                    + (wc.column(k) - wt.column(k)).dot(&moment)
            })
            .collect();
        ArticularContactForces {
            force,
            moment,
            point,
            generalized_forces,
            contact_area: r.contact_area / (MM * MM),
            peak_pressure: r.peak_pressure * 1e6,
            centre_of_pressure: r
                .centre_of_pressure
                .map(|p| (xc * Point3::from(p / MM)).coords),
            energy: r.energy / MM,
            in_casting_frame: r,
        }
    }

    /// The relative twist Jacobian `T` (6 x coordinates): per unit rate of each coordinate,
    /// the angular velocity (rad) and the velocity at the casting mesh origin (mm) of the target
    /// mesh relative to the casting mesh, in the casting mesh frame, i.e. the twist that
    /// [`CartilageContact::evaluate_with_derivative`] differentiates by. The wrench on the
    /// casting mesh in its own frame (mm, N, N*mm) then has `dW/dq = D T`.
    pub fn relative_twist_jacobian(&self, kin: &Kinematics) -> Matrix6xX<f64> {
        let (xc, _) = self.mesh_poses(kin);
        let point = xc.translation.vector;
        let model = kin.model();
        let local = |f: usize| (kin.frame_pose(f).inverse() * Point3::from(point)).coords;
        let jc = kin.point_jacobian(self.casting_frame, &local(self.casting_frame));
        let jt = kin.point_jacobian(self.target_frame, &local(self.target_frame));
        let wc = kin.angular_jacobian(model.frames[self.casting_frame].body);
        let wt = kin.angular_jacobian(model.frames[self.target_frame].body);
        let rt = xc.rotation.inverse();
        let n = kin.coordinates().len();
        let mut t = Matrix6xX::zeros(n);
        for k in 0..n {
            let w = rt * (wt.column(k) - wc.column(k));
            let v = rt * (jt.column(k) - jc.column(k)) * MM;
            for r in 0..3 {
                t[(r, k)] = w[r];
                t[(r + 3, k)] = v[r];
            }
        }
        t
    }

    /// [`Self::evaluate`] with the exact derivative `D` of the casting-frame wrench
    /// ([`ArticularContactForces::in_casting_frame`]: `F` N, `M` N*mm) with respect to the
    /// relative twist (per rad, per mm) and the twist Jacobian `T`
    /// ([`Self::relative_twist_jacobian`]); `D T` is the wrench's derivative with respect to
    /// the coordinates (per rad or per m of each).
    ///
    /// # Errors
    /// As [`Self::evaluate`].
    pub fn evaluate_with_derivative(
        &self,
        kin: &Kinematics,
        cache: &mut CartilageCache,
    ) -> Result<(ArticularContactForces, Matrix6<f64>, Matrix6xX<f64>)> {
        let (r, d, _) = self
            .pair
            .evaluate_with_derivative(&self.relative_pose_mm(kin), cache)
            .map_err(|e| contact_error(&self.name, e))?;
        Ok((self.forces(kin, r), d, self.relative_twist_jacobian(kin)))
    }
}
