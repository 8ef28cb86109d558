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
use super::{CastingFrameResult, PairResult, SideSplit};

/// The rigid-on-layer model of a pair and which mesh is rigid.
#[derive(Debug, Clone)]
pub(crate) struct RigidOnLayer {
    pub model: ContactModel<LinearLaw>,
    pub rigid: PairMesh,
    /// The layer mesh's triangles left out of the elements ([`folded_triangles`]), as
    /// indices into the mesh file.
    pub folded: Vec<usize>,
}

/// The triangles of a layer mesh that face against the layer: whose normal (by winding) has
/// a negative component along the mesh's area-weighted mean normal `sum_t A_t n_t`, or that
/// are degenerate ([`arthro_geometry::mesh::is_degenerate`]).
///
/// Why they are left out of the elements: an insert's or a button's contact surface is a
/// height field seen from the component (its elements face the rigid surface, out of the
/// layer), so a triangle facing away from it is a fold of the mesh, not a surface the
/// component can press on; the elastic foundation casts each element along its own normal,
/// and along a fold's normal it finds the component's far side, a depth not of the layer
/// (the CAMS-Knee Innex inlay has two such triangles on its anterior rim, 0.001 and 0.002
/// mm^2, which alone set the peak pressure there at thousands of MPa).
pub(crate) fn folded_triangles(layer: &TriMesh) -> Vec<usize> {
    let mean: Vector3<f64> = (0..layer.len()).map(|t| layer.area_vector(t)).sum();
    (0..layer.len())
        .filter(|&t| {
            arthro_geometry::mesh::is_degenerate(&layer.corners(t))
                || layer.area_vector(t).dot(&mean) < 0.0
        })
        .collect()
}

impl RigidOnLayer {
    /// The model from the layer mesh (own frame, mm, normals by winding out of the layer)
    /// and its side split, with its thickness, modulus (MPa) and Poisson ratio, the rigid mesh (own frame, mm) and
    /// the search window (mm: the pair's `max_proximity`).
    pub fn new(
        (layer, layer_sides): (&TriMesh, SideSplit),
        thickness: Thickness,
        modulus: f64,
        poisson: f64,
        rigid_mesh: &TriMesh,
        rigid: PairMesh,
        window: f64,
    ) -> Result<Self, String> {
        let err = |e: arthro_contact::ContactError| e.to_string();
        let folded = folded_triangles(layer);
        let kept = if folded.is_empty() {
            layer.clone()
        } else {
            let mut drop = folded.iter().copied().peekable();
            let triangles = (0..layer.len())
                .filter(|&t| {
                    let f = drop.peek() == Some(&t);
                    if f {
                        drop.next();
                    }
                    !f
                })
                .map(|t| layer.triangles()[t])
                .collect();
            TriMesh::new(layer.vertices().to_vec(), triangles).map_err(|e| e.to_string())?
        };
        let layer = &kept;
        // Compartments by the z of the layer's body frame (lateral for a right knee's
        // OpenSim frames).
        let tags: Vec<Compartment> = (0..layer.len())
            .map(|t| {
                if layer_sides.body_z(&layer.centroid(t).coords) < 0.0 {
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
        Ok(Self {
            model,
            rigid,
            folded,
        })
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
        sides: &SideSplit,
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
            PairMesh::Target => (self.layer_casting(r, sides), dl),
            PairMesh::Casting => self.layer_target(p, r, dl, sides),
        })
    }

    /// The medial and lateral force on the casting mesh: per element with pressure, its force
    /// mapped by `force`, split by the sign of its centroid's casting-body-frame `z` from
    /// `centre` ([`SideSplit`]).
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
    fn layer_casting(&self, r: ContactResult, sides: &SideSplit) -> CastingFrameResult {
        let (medial_force, lateral_force) = self.split(&r, |f| f, |c| sides.body_z(&c));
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
        sides: &SideSplit,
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
        let (medial_force, lateral_force) = self.split(
            &r,
            |f| -(rot * f),
            |c| sides.body_z(&(p * Point3::from(c)).coords),
        );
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 x 2 grid of squares in z = 0 facing +z (8 triangles), one of them wound the other
    /// way and one a sliver: the flipped one and the zero-area one are the folded ones, by
    /// their normals (not by their size).
    #[test]
    fn folded_triangles_are_the_ones_facing_against_the_layer() {
        let mut v = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                v.push(Point3::new(i as f64, j as f64, 0.0));
            }
        }
        let mut t = Vec::new();
        for j in 0..2u32 {
            for i in 0..2u32 {
                let a = j * 3 + i;
                t.push([a, a + 1, a + 4]);
                t.push([a, a + 4, a + 3]);
            }
        }
        t[5].swap(1, 2);
        let flat = TriMesh::new(v.clone(), t.clone()).unwrap();
        assert_eq!(folded_triangles(&flat), vec![5]);
        // A thin but properly wound triangle stays; a collinear one goes.
        v.push(Point3::new(0.5, 1e-4, 0.0));
        v.push(Point3::new(1.5, 0.0, 0.0));
        let n = v.len() as u32;
        t.push([0, n - 1, n - 2]);
        t.push([0, 1, 2]);
        let m = TriMesh::new(v, t).unwrap();
        assert_eq!(folded_triangles(&m), vec![5, 9]);
    }
}
