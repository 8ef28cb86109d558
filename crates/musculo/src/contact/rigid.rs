//! A pair evaluated as a rigid surface on a layer (module [`super::kind`]): arthro-contact's
//! [`ContactModel`] with the softer mesh as the [`InsertLayer`] (its triangles the elements,
//! its thickness, and [`LinearLaw`] with its modulus and Poisson ratio, without the thickness
//! bound, as OpenSim-JAM's formula has none: [`LinearLaw::without_thickness_bound`]) and the stiffer mesh as
//! the [`FemoralSurface`], and the conversion of its results to the pair's casting frame.
//!
//! The frames and the derivative's conversion are in the parent module's docs (`# Frames of
//! the rigid-on-layer kind`).

use arthro_contact::{
    Compartment, ContactCache, ContactModel, ContactOptions, ContactResult, FemoralSurface,
    InsertLayer, LinearLaw, MAX_WINDOW_MM, Thickness,
};
use arthro_geometry::TriMesh;
use nalgebra::{Isometry3, Matrix6, Point3, Vector3};

use super::kind::PairMesh;
use super::{CastingFrameResult, PairResult};

/// The rigid-on-layer model of a pair and which mesh is rigid.
#[derive(Debug, Clone)]
pub(crate) struct RigidOnLayer {
    pub model: ContactModel<LinearLaw>,
    pub rigid: PairMesh,
}

impl RigidOnLayer {
    /// The model from the layer mesh (own frame, mm, normals by winding out of the layer)
    /// with its thickness, modulus (MPa) and Poisson ratio, the rigid mesh (own frame, mm) and
    /// the search window (mm: the pair's `max_proximity`).
    pub fn new(
        layer: &TriMesh,
        thickness: Thickness,
        modulus: f64,
        poisson: f64,
        rigid_mesh: &TriMesh,
        rigid: PairMesh,
        window: f64,
    ) -> Result<Self, String> {
        let err = |e: arthro_contact::ContactError| e.to_string();
        // Compartments by the layer frame's z (lateral for a right knee's OpenSim frames).
        let tags: Vec<Compartment> = (0..layer.len())
            .map(|t| {
                if layer.centroid(t).z < 0.0 {
                    Compartment::Medial
                } else {
                    Compartment::Lateral
                }
            })
            .collect();
        let layer = InsertLayer::new(layer, thickness)
            .and_then(|l| l.with_compartments(&tags))
            .map_err(err)?;
        if !(window > 0.0 && window <= MAX_WINDOW_MM) {
            return Err(format!(
                "max_proximity must lie in (0, {}] m for a rigid-on-layer pair, got {} m",
                MAX_WINDOW_MM * 1e-3,
                window * 1e-3
            ));
        }
        let model = ContactModel::new(
            layer,
            FemoralSurface::new(rigid_mesh).map_err(err)?,
            LinearLaw::new(modulus, poisson)
                .map_err(err)?
                .without_thickness_bound(),
        )
        .with_options(ContactOptions {
            window,
            ..ContactOptions::default()
        })
        .map_err(err)?;
        Ok(Self { model, rigid })
    }

    /// The contact crate's pose (rigid frame in layer frame) from `P`, the target in the
    /// casting frame.
    fn rigid_in_layer(&self, p: &Isometry3<f64>) -> Isometry3<f64> {
        match self.rigid {
            PairMesh::Target => *p,
            PairMesh::Casting => p.inverse(),
        }
    }

    /// Evaluates at `P` (target in casting frame, mm); with `derivative`, also `D`, the
    /// casting-frame wrench's derivative by the twist of the target relative to the casting
    /// mesh (the cartilage pair's convention).
    pub fn evaluate(
        &self,
        p: &Isometry3<f64>,
        cache: &mut ContactCache,
        derivative: bool,
    ) -> Result<(CastingFrameResult, Option<Matrix6<f64>>), String> {
        let pose = self.rigid_in_layer(p);
        let (r, dl) = if derivative {
            let (r, d) = self
                .model
                .evaluate_with_twist_derivative(&pose, cache)
                .map_err(|e| e.to_string())?;
            (r, Some(d.wrench))
        } else {
            (
                self.model
                    .evaluate(&pose, cache)
                    .map_err(|e| e.to_string())?,
                None,
            )
        };
        if let Some(f) = r.failures.first() {
            return Err(format!(
                "layer element {}: {}{}",
                f.element,
                f.error,
                match r.failures.len() {
                    1 => String::new(),
                    n => format!(" (and {} more elements)", n - 1),
                }
            ));
        }
        Ok(match self.rigid {
            PairMesh::Target => (self.layer_casting(r), dl),
            PairMesh::Casting => self.layer_target(p, r, dl),
        })
    }

    /// The medial and lateral force on the casting mesh: per element with pressure, its force
    /// mapped by `force`, split by the sign of its centroid's casting-frame `z` from `centre`.
    fn split(
        &self,
        r: &ContactResult,
        force: impl Fn(Vector3<f64>) -> Vector3<f64>,
        centre: impl Fn(Vector3<f64>) -> f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let layer = self.model.layer();
        let (mut med, mut lat) = (Vector3::zeros(), Vector3::zeros());
        for (i, &p) in r.pressure.iter().enumerate() {
            if p <= 0.0 {
                continue;
            }
            let f = force(layer.normal(i) * (-p * layer.area(i)));
            if centre(layer.centroid(i)) < 0.0 {
                med += f;
            } else {
                lat += f;
            }
        }
        (med, lat)
    }

    /// The layer is the casting mesh: its frame is the casting frame.
    fn layer_casting(&self, r: ContactResult) -> CastingFrameResult {
        let (medial_force, lateral_force) = self.split(&r, |f| f, |c| c.z);
        CastingFrameResult {
            force: r.wrench.force,
            moment: r.wrench.moment,
            contact_area: r.total.area,
            peak_pressure: r.total.peak_pressure,
            centre_of_pressure: r.total.cop.map(|c| c.coords),
            energy: r.energy,
            contacting: r.total.active_elements,
            medial_force,
            lateral_force,
            detail: PairResult::RigidOnLayer(Box::new(r)),
        }
    }

    /// The layer is the target mesh (the casting mesh is rigid): the opposite wrench, moved
    /// to the casting frame, and its derivative (module docs).
    fn layer_target(
        &self,
        p: &Isometry3<f64>,
        r: ContactResult,
        dl: Option<Matrix6<f64>>,
    ) -> (CastingFrameResult, Option<Matrix6<f64>>) {
        let rot = p.rotation.to_rotation_matrix().into_inner();
        let t = p.translation.vector;
        let rf = rot * r.wrench.force;
        let rm = rot * r.wrench.moment;
        let force = -rf;
        let moment = -(rm + t.cross(&rf));
        let d = dl.map(|dl| {
            let mut d = Matrix6::zeros();
            for k in 0..6 {
                let (w, v) = if k < 3 {
                    (Vector3::ith(k, 1.0), Vector3::zeros())
                } else {
                    (Vector3::zeros(), Vector3::ith(k - 3, 1.0))
                };
                let wl = -(rot.transpose() * w);
                let vl = -(rot.transpose() * (w.cross(&t) + v));
                let xi = nalgebra::Vector6::new(wl.x, wl.y, wl.z, vl.x, vl.y, vl.z);
                let dw = dl * xi;
                let dfl = Vector3::new(dw[0], dw[1], dw[2]);
                let dml = Vector3::new(dw[3], dw[4], dw[5]);
                let rdf = rot * dfl;
                let dp = w.cross(&t) + v;
                let df = w.cross(&force) - rdf;
                let dm = -(w.cross(&rm)
                    + rot * dml
                    + dp.cross(&rf)
                    + t.cross(&w.cross(&rf))
                    + t.cross(&rdf));
                for i in 0..3 {
                    d[(i, k)] = df[i];
                    d[(i + 3, k)] = dm[i];
                }
            }
            d
        });
        let (medial_force, lateral_force) =
            self.split(&r, |f| -(rot * f), |c| (p * Point3::from(c)).z);
        (
            CastingFrameResult {
                force,
                moment,
                contact_area: r.total.area,
                peak_pressure: r.total.peak_pressure,
                centre_of_pressure: r.total.cop.map(|c| (p * c).coords),
                energy: r.energy,
                contacting: r.total.active_elements,
                medial_force,
                lateral_force,
                detail: PairResult::RigidOnLayer(Box::new(r)),
            },
            d,
        )
    }
}
