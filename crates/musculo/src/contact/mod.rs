//! A model's `Smith2018ArticularContactForce`s evaluated with arthro-contact, by the kind of
//! pair ([`ContactClassification`], which states the rule and why):
//!
//! - **cartilage on cartilage** ([`arthro_contact::cartilage`]): both meshes deformable, every
//!   property as the model sets it;
//! - **rigid on a layer** ([`arthro_contact::ContactModel`]), for a non-lumped linear pair whose
//!   one mesh's elastic modulus is at least [`RIGID_MODULUS_RATIO`] times the other's (a
//!   CoCrMo femoral component on a UHMWPE insert or patellar button): the stiffer mesh is the
//!   rigid surface, the softer one the layer (its triangles are the elements; its thickness,
//!   modulus and Poisson ratio; [`arthro_contact::LinearLaw`]), the limit of OpenSim-JAM's
//!   layered formula as the modulus ratio grows.
//!
//! The meshes are read from their STL files and the SI model is converted at this boundary to
//! the contact crate's millimetres (lengths x 1000, pascals x 1e-6) and back. Both kinds are
//! given the same pose (the target mesh frame in the casting mesh frame, mm) and return the
//! same [`CastingFrameResult`] (the wrench on the casting mesh about its frame's origin, in
//! that frame) and the same derivative (by a twist of the target relative to the casting mesh,
//! casting frame, about its origin), so that a solver uses both alike (the frame changes
//! below). The rigid-on-layer pass counts every element with a positive depth within
//! `max_proximity` (as OpenSim-JAM with `min_proximity` 0; a positive `min_proximity` is
//! refused for such a pair), with
//! `p = K d / h` at every depth as OpenSim-JAM's formula (no thickness bound), and an element
//! deeper inside the rigid surface than `max_proximity` is an error
//! ([`arthro_contact::ContactError::DeepOverlap`]) rather than no contact.
//!
//! # Frames of the rigid-on-layer kind
//!
//! `P = (R, p)` is the target mesh frame in the casting mesh frame (mm), the pose every pair
//! kind is given. The contact crate's pose is the rigid mesh frame in the layer mesh frame:
//! `P` when the target is rigid (the usual TKA pair: the insert or button casts, the femoral
//! component is the target), `P^-1` when the casting mesh is rigid. Its wrench `W_l` acts on
//! the layer about the layer frame's origin, in that frame, and its derivative is by a twist
//! of the rigid mesh relative to the layer ([`ContactModel::evaluate_with_twist_derivative`]).
//!
//! - Layer casting: the casting-frame wrench is `W_l` itself and the twist the one the
//!   cartilage pair differentiates by (the target relative to the casting mesh): `D = D_l`.
//! - Layer target: the wrench on the casting mesh is the opposite of the layer's, moved to the
//!   casting frame, `F_c = -R F_l`, `M_c = -(R M_l + p x R F_l)`, and a twist `(omega, v)` of
//!   the target relative to the casting mesh (casting frame, about its origin) is the twist
//!   `(-R^T omega, -R^T (omega x p + v))` of the casting mesh relative to the target (target
//!   frame); with `dR = [omega]x R` and `dp = omega x p + v`, `dF_c = omega x F_c - R dF_l` and
//!   `dM_c = -(omega x R M_l + R dM_l + dp x R F_l + p x (omega x R F_l) + p x R dF_l)`.
//!
//! Both are exact (the chain rule through exact derivatives); the tests compare `D T` and the
//! generalized forces' derivative with central differences for both orientations.
//!
//! # Example
//!
//! ```no_run
//! use arthro_musculo::contact::ArticularContactModel;
//! use arthro_musculo::{Kinematics, read_model};
//!
//! let model = read_model("lenhart2015.osim")?;
//! let tf = ArticularContactModel::from_model(&model, "tf_contact")?;
//! println!("{}", tf.classification().reason);
//! let kin = Kinematics::new(&model, &model.default_coordinates())?;
//! let f = tf.evaluate(&kin, &mut tf.new_cache())?;
//! println!("{:.1} N on the tibia over {:.0} mm^2", f.force.norm(), f.contact_area * 1e6);
//! # Ok::<(), arthro_musculo::MusculoError>(())
//! ```

mod kind;
mod rigid;

pub use kind::{ContactClassification, ContactKind, PairMesh, RIGID_MODULUS_RATIO};

use arthro_contact::cartilage::{
    CartilageCache, CartilageContact, CartilageLaw, CartilageMesh, CartilageResult,
    back_mesh_thickness,
};
use arthro_contact::{ContactCache, ContactModel, ContactResult, LinearLaw, Thickness};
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
    classification: ContactClassification,
    pair: Pair,
    sides: SideSplit,
}

/// How a pair's elements are split into medial and lateral: by the sign of the element
/// centroid's `z` in the casting mesh's **body** frame (OpenSim's right-leg body frames have
/// `z` lateral; a mesh frame may be turned in its body, as the CAMS-Knee components are).
/// In casting-mesh-frame millimetres, `z_body = axis . c + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SideSplit {
    axis: Vector3<f64>,
    offset: f64,
}

impl SideSplit {
    /// From a mesh frame's pose in its body (m).
    fn of_mesh(mesh_in_body: &Isometry3<f64>) -> Self {
        Self {
            axis: mesh_in_body.rotation.inverse() * Vector3::z(),
            offset: mesh_in_body.translation.vector.z * MM,
        }
    }

    /// The body-frame `z` (mm) of a point `c` of the mesh frame (mm): medial below 0.
    pub(crate) fn body_z(&self, c: &Vector3<f64>) -> f64 {
        self.axis.dot(c) + self.offset
    }
}

/// The contact crate's model of a pair, by kind.
#[derive(Debug, Clone)]
enum Pair {
    Cartilage(Box<CartilageContact>),
    RigidOnLayer(Box<rigid::RigidOnLayer>),
}

/// The warm-start memory of one pair (one per pair, kept between evaluations).
#[derive(Debug, Clone, PartialEq)]
pub enum ArticularContactCache {
    /// A cartilage pair's.
    Cartilage(CartilageCache),
    /// A rigid-on-layer pair's.
    RigidOnLayer(ContactCache),
}

/// The contact crate's own result of a pair, by kind (its frames and units).
#[derive(Debug, Clone, PartialEq)]
pub enum PairResult {
    /// The cartilage pair's (casting frame; per casting triangle).
    Cartilage(CartilageResult),
    /// The rigid-on-layer model's (layer mesh frame, wrench on the layer; per layer triangle;
    /// compartments by the `z` of the layer's body frame: medial below 0).
    RigidOnLayer(Box<ContactResult>),
}

impl PairResult {
    /// The cartilage pair's result, if this is one.
    pub fn cartilage(&self) -> Option<&CartilageResult> {
        match self {
            Self::Cartilage(r) => Some(r),
            Self::RigidOnLayer(_) => None,
        }
    }

    /// The rigid-on-layer result, if this is one.
    pub fn rigid_on_layer(&self) -> Option<&ContactResult> {
        match self {
            Self::RigidOnLayer(r) => Some(r.as_ref()),
            Self::Cartilage(_) => None,
        }
    }
}

/// A pair's result in the casting mesh frame, in the contact crate's units (mm, N, N*mm,
/// MPa), with the same meaning for both kinds of pair.
///
/// (A musculo type rather than one of the contact crate's: [`CartilageResult`] holds values
/// per casting triangle, which a rigid casting mesh does not have, and [`ContactResult`] is in
/// the layer's frame with the wrench on the layer; what a solver reads is the same for both,
/// and each kind's own result is kept in [`CastingFrameResult::detail`].)
#[derive(Debug, Clone, PartialEq)]
pub struct CastingFrameResult {
    /// Total force on the casting mesh (N).
    pub force: Vector3<f64>,
    /// Total moment on the casting mesh about the casting frame's origin (N*mm).
    pub moment: Vector3<f64>,
    /// Area of the elements in contact (mm^2): casting triangles for a cartilage pair, layer
    /// triangles for rigid on layer.
    pub contact_area: f64,
    /// Largest element pressure (MPa).
    pub peak_pressure: f64,
    /// Pressure-weighted mean of the contacting element centroids (mm), `None` without
    /// contact.
    pub centre_of_pressure: Option<Vector3<f64>>,
    /// Elastic energy (N*mm).
    pub energy: f64,
    /// Number of elements in contact.
    pub contacting: usize,
    /// The share of [`Self::force`] of the elements whose centroid has `z < 0` in the casting
    /// mesh's body frame (medial for a right knee, whose OpenSim body frames have `z`
    /// lateral; the mesh frame may be turned in its body) (N).
    pub medial_force: Vector3<f64>,
    /// The share of the elements with centroid `z >= 0` (lateral for a right knee) (N).
    pub lateral_force: Vector3<f64>,
    /// The contact crate's own result.
    pub detail: PairResult,
}

impl CastingFrameResult {
    /// From a cartilage pair's result (its casting mesh for the split).
    fn from_cartilage(r: CartilageResult, casting: &CartilageMesh, sides: &SideSplit) -> Self {
        let (mut medial_force, mut lateral_force) = (Vector3::zeros(), Vector3::zeros());
        for (i, &p) in r.pressure.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            let f = casting.normal(i) * (-p * casting.area(i));
            if sides.body_z(&casting.centroid(i)) < 0.0 {
                medial_force += f;
            } else {
                lateral_force += f;
            }
        }
        Self {
            force: r.force,
            moment: r.moment,
            contact_area: r.contact_area,
            peak_pressure: r.peak_pressure,
            centre_of_pressure: r.centre_of_pressure,
            energy: r.energy,
            contacting: r.contacting,
            medial_force,
            lateral_force,
            detail: PairResult::Cartilage(r),
        }
    }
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
    /// The result in the casting mesh frame (mm, N, N*mm, MPa).
    pub in_casting_frame: CastingFrameResult,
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

/// The thickness of a `Smith2018ContactMesh` over `mesh`, its surface in millimetres (mm).
fn thickness(m: &ContactMesh, mesh: &TriMesh) -> Result<Thickness> {
    if !m.use_variable_thickness {
        return Ok(Thickness::Uniform(m.thickness * MM));
    }
    let back = m.mesh_back_file.as_ref().ok_or_else(|| {
        contact_error(
            &m.name,
            "use_variable_thickness is true but no mesh_back_file",
        )
    })?;
    let back = load(&m.name, back, &m.scale_factors)?;
    Ok(Thickness::PerElement(
        back_mesh_thickness(
            mesh,
            &back,
            m.thickness_range[0] * MM,
            m.thickness_range[1] * MM,
        )
        .map_err(|e| contact_error(&m.name, e))?,
    ))
}

/// The contact crate's cartilage layer for a `Smith2018ContactMesh` (mm, MPa).
fn layer(m: &ContactMesh) -> Result<CartilageMesh> {
    let mesh = load(&m.name, &m.mesh_file, &m.scale_factors)?;
    let thickness = thickness(m, &mesh)?;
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
        let casting = &model.contact_meshes[c.casting_mesh];
        let target = &model.contact_meshes[c.target_mesh];
        let classification = ContactClassification::of(model, c);
        let proximity = [c.proximity_range[0] * MM, c.proximity_range[1] * MM];
        let in_body = |m: &ContactMesh| model.frames[m.frame].in_body * m.in_frame;
        let sides = SideSplit::of_mesh(&in_body(casting));
        let pair = match classification.kind {
            ContactKind::CartilageOnCartilage => {
                let law = CartilageLaw::from_opensim(
                    &c.elastic_foundation_formulation,
                    c.use_lumped_contact_model,
                )
                .map_err(|e| contact_error(name, e))?;
                Pair::Cartilage(Box::new(
                    CartilageContact::new(layer(casting)?, layer(target)?, law, proximity)
                        .map_err(|e| contact_error(name, e))?,
                ))
            }
            ContactKind::RigidOnLayer { rigid } => {
                if c.proximity_range[0] > 0.0 {
                    return Err(contact_error(
                        name,
                        format!(
                            "min_proximity {} m > 0 is not supported for a rigid-on-layer pair \
                             (every positive depth is counted); set it to 0",
                            c.proximity_range[0]
                        ),
                    ));
                }
                let (l, r) = match rigid {
                    PairMesh::Target => (casting, target),
                    PairMesh::Casting => (target, casting),
                };
                let layer_mesh = load(&l.name, &l.mesh_file, &l.scale_factors)?;
                let h = thickness(l, &layer_mesh)?;
                let rigid_mesh = load(&r.name, &r.mesh_file, &r.scale_factors)?;
                Pair::RigidOnLayer(Box::new(
                    rigid::RigidOnLayer::new(
                        (&layer_mesh, SideSplit::of_mesh(&in_body(l))),
                        h,
                        l.elastic_modulus * 1e-6,
                        l.poissons_ratio,
                        &rigid_mesh,
                        rigid,
                        proximity[1],
                    )
                    .map_err(|e| contact_error(name, format!("layer {}: {e}", l.name)))?,
                ))
            }
        };
        Ok(Self {
            name: c.name.clone(),
            casting_mesh: casting.name.clone(),
            target_mesh: target.name.clone(),
            casting_frame: casting.frame,
            casting_in_frame: casting.in_frame,
            target_frame: target.frame,
            target_in_frame: target.in_frame,
            classification,
            pair,
            sides,
        })
    }

    /// The pair's kind and why ([`ContactClassification::of`]).
    pub fn classification(&self) -> &ContactClassification {
        &self.classification
    }

    /// The pair's kind.
    pub fn kind(&self) -> ContactKind {
        self.classification.kind
    }

    /// The contact crate's cartilage pair (mm, MPa), for a cartilage-on-cartilage pair.
    pub fn cartilage(&self) -> Option<&CartilageContact> {
        match &self.pair {
            Pair::Cartilage(p) => Some(p.as_ref()),
            Pair::RigidOnLayer(_) => None,
        }
    }

    /// The contact crate's rigid-on-layer model (layer and rigid mesh in their own frames,
    /// mm, MPa), for a rigid-on-layer pair.
    pub fn rigid_on_layer(&self) -> Option<&ContactModel<LinearLaw>> {
        match &self.pair {
            Pair::RigidOnLayer(p) => Some(&p.model),
            Pair::Cartilage(_) => None,
        }
    }

    /// The layer mesh's triangles left out of a rigid-on-layer pair's elements (indices into
    /// the layer's mesh file): the folded and degenerate ones, which face against the layer
    /// (the rule and why: `contact::rigid::folded_triangles`). Empty for a cartilage pair.
    pub fn folded_layer_triangles(&self) -> &[usize] {
        match &self.pair {
            Pair::RigidOnLayer(p) => &p.folded,
            Pair::Cartilage(_) => &[],
        }
    }

    /// A fresh warm-start cache.
    pub fn new_cache(&self) -> ArticularContactCache {
        match &self.pair {
            Pair::Cartilage(p) => ArticularContactCache::Cartilage(p.new_cache()),
            Pair::RigidOnLayer(p) => ArticularContactCache::RigidOnLayer(p.model.new_cache()),
        }
    }

    /// Evaluates the pair at `pose` (target in casting frame, mm), with the derivative by the
    /// relative twist when `derivative`.
    fn evaluate_pair(
        &self,
        pose: &Isometry3<f64>,
        cache: &mut ArticularContactCache,
        derivative: bool,
    ) -> Result<(CastingFrameResult, Option<Matrix6<f64>>)> {
        let e = |e: &dyn std::fmt::Display| contact_error(&self.name, e);
        match (&self.pair, cache) {
            (Pair::Cartilage(p), ArticularContactCache::Cartilage(cache)) => {
                let (r, d) = if derivative {
                    let (r, d, _) = p.evaluate_with_derivative(pose, cache).map_err(|x| e(&x))?;
                    (r, Some(d))
                } else {
                    (p.evaluate(pose, cache).map_err(|x| e(&x))?, None)
                };
                Ok((
                    CastingFrameResult::from_cartilage(r, p.casting(), &self.sides),
                    d,
                ))
            }
            (Pair::RigidOnLayer(p), ArticularContactCache::RigidOnLayer(cache)) => p
                .evaluate(pose, cache, derivative, &self.sides)
                .map_err(|x| e(&x)),
            _ => Err(e(
                &"the cache is of the other kind of pair (use this pair's new_cache)",
            )),
        }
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
    /// cache of another pair, an overclosed nonlinear layer, a rigid-on-layer element deeper
    /// in the rigid surface than `max_proximity`).
    pub fn evaluate(
        &self,
        kin: &Kinematics,
        cache: &mut ArticularContactCache,
    ) -> Result<ArticularContactForces> {
        let (r, _) = self.evaluate_pair(&self.relative_pose_mm(kin), cache, false)?;
        Ok(self.forces(kin, r))
    }

    /// The SI forces and generalized forces of a contact-crate result at this pose.
    fn forces(&self, kin: &Kinematics, r: CastingFrameResult) -> ArticularContactForces {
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
    /// [`Self::evaluate_with_derivative`]'s `D` is by (for both kinds of pair). The wrench on the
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
        cache: &mut ArticularContactCache,
    ) -> Result<(ArticularContactForces, Matrix6<f64>, Matrix6xX<f64>)> {
        let (r, d) = self.evaluate_pair(&self.relative_pose_mm(kin), cache, true)?;
        let d = d.expect("asked for the derivative");
        Ok((self.forces(kin, r), d, self.relative_twist_jacobian(kin)))
    }
}
