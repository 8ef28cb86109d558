//! The contact pass: per insert element, the depth into the femoral surface along the element
//! normal, the pressure from the law, and the sums that make the wrench, centres of pressure,
//! areas and energy.
//!
//! # Definitions
//!
//! For element `e` with centroid `c`, unit normal `n` (toward the femur), area `A` and layer
//! thickness `h`, the line `c + t n` is intersected with the femoral surface within the search
//! window `-w <= t <= w` (a ray cast from `c - w n` along `n`, first hit). A hit at `t` gives the
//! depth `d = -t`: positive when the femoral surface lies below the insert element along its
//! normal (the undeformed surfaces interpenetrate). With `d > 0` the law gives `p(d, h)`, and the
//! femur pushes the insert away from itself with the force `f = -p A n` at `c`.
//!
//! The outputs, all in the tibial frame (mm, N, N*mm, MPa):
//! - wrench on the tibial component at the tibial origin: `F = sum f`, `M = sum c x f`;
//! - per compartment and in total: the force vector, its compressive axial component `-F_z`,
//!   the centre of pressure as the pressure-weighted centroid of the active elements,
//!   `CoP = sum p A c / sum p A` (a point on, or for a curved insert just under, the bearing
//!   surface; it is also the point where the resultant of the element forces meets the
//!   element-centroid cloud, and for a flat insert the classical CoP), the contact area
//!   (sum of `A` over elements with `p > 0`), the peak pressure and the active-element count;
//! - total elastic energy `E = sum A U(d)` (N*mm).
//!
//! The sums run over the elements in index order whatever the thread count, so results are
//! bit-for-bit identical in serial and parallel runs.

use arthro_geometry::{Implant, Pose, ToPose, Wrench};
use nalgebra::{Matrix3, Matrix6, Point3, Vector3};
use rayon::prelude::*;

use crate::ContactError;
use crate::derivative::VelocityBasis;
use crate::friction::Friction;
use crate::law::{LawPoint, LawVisitor, PressureLaw};
use crate::layer::InsertLayer;
use crate::surface::{FemoralSurface, NO_TRIANGLE};

/// Largest search window (mm): half a metre, beyond the size of any knee component.
pub const MAX_WINDOW_MM: f64 = 500.0;

/// Options of the contact pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOptions {
    /// Half-width `w` of the search window along each element normal (mm). Depths beyond `w`
    /// are not measured, so `w` must exceed the largest interpenetration expected; an element
    /// that lies inside the femur (by the surface's winding) farther than `w` from its surface
    /// makes the evaluation fail with [`ContactError::DeepOverlap`] instead of reading as no
    /// contact. Gaps up to `w` are still tracked by the cache.
    pub window: f64,
    /// Evaluate the elements on the current rayon thread pool. The results do not depend on it.
    pub parallel: bool,
}

impl Default for ContactOptions {
    /// `window = 3 mm`, parallel.
    fn default() -> Self {
        Self {
            window: 3.0,
            parallel: true,
        }
    }
}

/// Per-element memory between poses: the femoral triangle each element's ray hit last time,
/// and for elements whose ray found no surface, a clearance certificate.
///
/// The caller keeps one cache per (layer, surface) pair and passes it to every evaluation.
/// - An element that hit a femoral triangle first walks from that triangle across triangle
///   edges, then tries its vertex neighbours with direct ray-triangle tests, and falls back to
///   the BVH.
/// - An element that found no surface records its centroid `a` in the femoral frame and a
///   lower bound `D` on the distance from `a` to the femoral surface (capped at `4 w`; from a
///   grid of exact distances at nodes 1 mm apart, filled as queries reach them, through the
///   distance's 1-Lipschitz bound). The distance to a surface changes by at most the distance
///   moved, and every point of an element's search segment lies within `w` of its centroid
///   `c`; so while `|c - a| < D - w` (femoral frame) the segment cannot reach the surface and
///   the cast is skipped. Where `D <= w` (the surface near, the ray passing beside it) the
///   certificate is for the segment alone: a lower bound `D_s` on its distance to the surface
///   (from the grid, piece by piece), kept with the normal `n_a`, skips the cast while
///   `|c - a| + w |n - n_a| < D_s`. Both are exact, not heuristics. A new bound (and
///   certificate) is made only after the element has moved w / 2 from the last one's anchor:
///   near `D = w` new bounds would give no or short-lived certificates.
///
/// A fresh cache (or [`ContactCache::clear`]) gives the same contact as a warm one wherever the
/// femoral surface crosses each element's search segment once (true of articular surfaces within
/// a few-mm window); where it crosses more than once a warm cache may follow the crossing it saw
/// last.
///
/// The cache also holds the friction state ([`ContactModel::commit_friction`]): per element the
/// femoral material point from which its slip is measured ([`crate::friction`]). It is a state
/// of the trial, not a speed-up, and [`ContactCache::clear`] keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactCache {
    pub(crate) entries: Vec<CacheEntry>,
    /// The friction state: per element, the femoral material point (femoral frame, mm) from
    /// which its slip is measured ([`crate::friction`]); `None` before any reference.
    pub(crate) friction_anchors: Option<Vec<Vector3<f64>>>,
}

/// One element's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CacheEntry {
    /// The femoral triangle hit last, or `NO_TRIANGLE`.
    pub hint: u32,
    /// Whether `anchor` and `margin` come from a distance query (else the entry is empty).
    pub queried: bool,
    /// Whether the certificate is for the search segment (`margin` its clearance, made along
    /// `seg_dir`) rather than for the ball of radius `w` about the centroid (`margin` is then
    /// `D - w`).
    pub segment: bool,
    /// The certificate's margin (mm); 0 when there is none.
    pub margin: f64,
    /// The centroid in the femoral frame when the certificate was made (mm).
    pub anchor: Vector3<f64>,
    /// The element normal in the femoral frame when a segment certificate was made.
    pub seg_dir: Vector3<f64>,
}

impl CacheEntry {
    const EMPTY: Self = Self {
        hint: NO_TRIANGLE,
        queried: false,
        segment: false,
        margin: 0.0,
        anchor: Vector3::new(0.0, 0.0, 0.0),
        seg_dir: Vector3::new(0.0, 0.0, 0.0),
    };
}

impl ContactCache {
    /// An empty cache for a layer of `elements` elements.
    pub fn new(elements: usize) -> Self {
        Self {
            entries: vec![CacheEntry::EMPTY; elements],
            friction_anchors: None,
        }
    }

    /// Number of elements the cache was built for.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the cache has no elements.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Whether the cache holds a friction state (set by [`ContactModel::reset_friction`] or
    /// [`ContactModel::commit_friction`]); without one there is no friction force.
    pub fn has_friction_state(&self) -> bool {
        self.friction_anchors.is_some()
    }

    /// Forgets the friction state: the next evaluation has no slip history (no friction force).
    pub fn clear_friction(&mut self) {
        self.friction_anchors = None;
    }

    /// Forgets the search memory (the friction state is kept: it is the trial's state, not a
    /// speed-up; [`ContactCache::clear_friction`] forgets it).
    pub fn clear(&mut self) {
        self.entries.iter_mut().for_each(|e| *e = CacheEntry::EMPTY);
    }
}

/// The contact quantities of one compartment (or of the whole insert), tibial frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CompartmentResult {
    /// Force on the tibial component (N).
    pub force: Vector3<f64>,
    /// Pressure-weighted centroid of the active elements (mm); `None` without contact.
    pub cop: Option<Point3<f64>>,
    /// Contact area: summed area of the elements with `p > 0` (mm^2).
    pub area: f64,
    /// Largest element pressure (MPa); 0 without contact.
    pub peak_pressure: f64,
    /// Number of elements with `p > 0`.
    pub active_elements: usize,
}

impl CompartmentResult {
    /// Compressive axial force `-F_z` (N): positive when the femur presses down on the insert.
    pub fn axial_force(&self) -> f64 {
        -self.force.z
    }
}

/// An element whose law could not be evaluated (it is left out of every sum).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementFailure {
    /// Index of the insert element.
    pub element: usize,
    /// What went wrong (for the large-strain law, [`ContactError::Overclosed`]).
    pub error: ContactError,
}

/// The result of one contact evaluation (tibial frame; mm, N, N*mm, MPa).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactResult {
    /// The resultant of the femur on the tibial component: force (N) and its moment about the
    /// tibial origin (N*mm), tibial frame.
    pub wrench: Wrench,
    /// The whole insert: force, CoP, area, peak pressure, active elements.
    pub total: CompartmentResult,
    /// The medial compartment.
    pub medial: CompartmentResult,
    /// The lateral compartment.
    pub lateral: CompartmentResult,
    /// Total elastic energy `sum A U(d)` (N*mm).
    pub energy: f64,
    /// Pressure of every element (MPa), 0 out of contact (for pressure maps).
    pub pressure: Vec<f64>,
    /// Depth of every element (mm): positive in contact, negative for a gap, and
    /// `f64::NEG_INFINITY` where no femoral surface lies within the search window.
    pub depth: Vec<f64>,
    /// Elements whose law failed (left out of the sums); empty for a valid evaluation.
    pub failures: Vec<ElementFailure>,
    /// The friction part of [`ContactResult::wrench`] (N, N*mm at the tibial origin); zero
    /// without friction or without a friction reference ([`crate::friction`]).
    pub friction: Wrench,
    /// The friction potential at frozen pressure, `sum mu p A phi(|s|)` (N*mm; 0 without
    /// friction), for a solver's merit function ([`crate::friction`]).
    pub friction_potential: f64,
    /// The work the femur does against friction over the slip since the reference,
    /// `sum f . s` (N*mm, never negative; 0 without friction).
    pub friction_dissipation: f64,
}

impl ContactResult {
    /// Whether every element's law could be evaluated.
    pub fn is_valid(&self) -> bool {
        self.failures.is_empty()
    }
}

/// An element in contact, as the element pass found it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Contact {
    /// Index of the insert element.
    pub element: usize,
    /// Depth (mm), positive.
    pub depth: f64,
    /// Law values.
    pub law: LawPoint,
    /// Unit normal of the femoral triangle hit, tibial frame (for the derivative).
    pub hit_normal: Vector3<f64>,
}

/// What the element pass found: per element its depth and pressure (the vectors of
/// [`ContactResult`]), and in index order the elements in contact and those whose law failed.
/// The sums run over `contacts` only, in index order, as they ran over every element before.
#[derive(Debug, Clone, Default)]
pub(crate) struct ElementPass {
    pub depth: Vec<f64>,
    pub pressure: Vec<f64>,
    pub contacts: Vec<Contact>,
    pub failed: Vec<usize>,
}

/// The elements of one stretch of the layer, as [`ElementPass`] keeps them, and the deep
/// overlaps (element, depth).
#[derive(Debug, Default)]
struct Sparse {
    contacts: Vec<Contact>,
    failed: Vec<usize>,
    deep: Vec<(usize, f64)>,
}

impl Sparse {
    fn append(&mut self, mut other: Sparse) {
        self.contacts.append(&mut other.contacts);
        self.failed.append(&mut other.failed);
        self.deep.append(&mut other.deep);
    }
}

/// An elastic-foundation contact model: an insert layer, a rigid femoral surface and a law.
///
/// ```
/// use arthro_contact::{ContactModel, FemoralSurface, InsertLayer, LinearLaw, Thickness};
/// use arthro_geometry::primitives::{plane_patch, sphere_cap};
/// use arthro_geometry::{CapSize, Facing, JointCoordinates, PlanePatch, SphereCap};
/// use nalgebra::{Point3, Vector3};
///
/// // A 30 mm sphere (femoral frame: centre 30 mm above the origin) 0.1 mm into a flat layer.
/// let insert = plane_patch(
///     &PlanePatch { centre: Point3::origin(), normal: Vector3::z(), half_extents: [6.0, 6.0] },
///     0.5,
/// )
/// .unwrap();
/// let cap = SphereCap {
///     centre: Point3::new(0.0, 0.0, 30.0),
///     radius: 30.0,
///     pole: -Vector3::z(),
///     size: CapSize::PlanarRadius(6.0),
/// };
/// let model = ContactModel::new(
///     InsertLayer::new(&insert, Thickness::Uniform(8.0)).unwrap(),
///     FemoralSurface::new(&sphere_cap(&cap, 0.5, Facing::Outward).unwrap()).unwrap(),
///     LinearLaw::new(463.0, 0.46).unwrap(),
/// );
/// let mut cache = model.new_cache();
/// let pose = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -0.1).to_pose();
/// let r = model.evaluate(&pose, &mut cache).unwrap();
/// assert!(r.total.axial_force() > 0.0 && r.wrench.force.z < 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct ContactModel<L> {
    layer: InsertLayer,
    surface: FemoralSurface,
    law: L,
    options: ContactOptions,
    friction: Friction,
}

/// Pose data the element pass needs, precomputed once per evaluation.
struct Frame {
    rot: Matrix3<f64>,
    rot_t: Matrix3<f64>,
    origin: Vector3<f64>,
    /// The femur's bounding box grown by the window (femoral frame).
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    window: f64,
}

impl<L: PressureLaw> ContactModel<L> {
    /// A model with the default [`ContactOptions`].
    pub fn new(layer: InsertLayer, surface: FemoralSurface, law: L) -> Self {
        Self {
            layer,
            surface,
            law,
            options: ContactOptions::default(),
            friction: Friction::NONE,
        }
    }

    /// The contact of a parametric implant of arthro-geometry: its insert bearing surface as
    /// the layer, with the implant's per-element polyethylene thickness and compartments, its
    /// femoral surface, and `law`; default options.
    ///
    /// # Errors
    /// Those of [`InsertLayer::new`], [`InsertLayer::with_compartments`] and
    /// [`FemoralSurface::new`].
    pub fn from_implant(implant: &Implant, law: L) -> Result<Self, ContactError> {
        let layer = InsertLayer::new(
            implant.insert(),
            crate::Thickness::PerElement(implant.insert_thickness_mm().to_vec()),
        )?
        .with_compartments(implant.insert_compartments())?;
        Ok(Self::new(layer, FemoralSurface::new(implant.femur())?, law))
    }

    /// Replaces the options.
    ///
    /// # Errors
    /// [`ContactError::InvalidParameter`] unless `0 < window <= MAX_WINDOW_MM`.
    pub fn with_options(mut self, options: ContactOptions) -> Result<Self, ContactError> {
        if !(options.window > 0.0 && options.window <= MAX_WINDOW_MM) {
            return Err(ContactError::param(
                "window",
                format!(
                    "must lie in (0, {MAX_WINDOW_MM}] mm (no knee component is larger), got {}",
                    options.window
                ),
            ));
        }
        self.options = options;
        Ok(self)
    }

    /// Replaces the friction ([`crate::friction`]; frictionless by default).
    pub fn with_friction(mut self, friction: Friction) -> Self {
        self.friction = friction;
        self
    }

    /// The friction ([`Friction::NONE`] unless set).
    pub fn friction(&self) -> &Friction {
        &self.friction
    }

    /// The insert layer.
    pub fn layer(&self) -> &InsertLayer {
        &self.layer
    }

    /// The femoral surface.
    pub fn surface(&self) -> &FemoralSurface {
        &self.surface
    }

    /// The pressure law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The options.
    pub fn options(&self) -> &ContactOptions {
        &self.options
    }

    /// An empty cache sized for this model's layer.
    pub fn new_cache(&self) -> ContactCache {
        ContactCache::new(self.layer.len())
    }

    /// Evaluates the contact with the femur at `pose` (femoral frame to tibial frame): a
    /// [`Pose`], or [`JointCoordinates`](arthro_geometry::JointCoordinates) as
    /// [`ContactModel::evaluate_with_derivative`] takes them (any [`ToPose`]).
    ///
    /// # Errors
    /// [`ContactError::CacheMismatch`] when `cache` was built for another layer;
    /// [`ContactError::DeepOverlap`] when the femur lies deeper in the insert than the search
    /// window. Law failures are reported per element in [`ContactResult::failures`], not as an
    /// error.
    pub fn evaluate<P: ToPose + ?Sized>(
        &self,
        pose: &P,
        cache: &mut ContactCache,
    ) -> Result<ContactResult, ContactError> {
        let pose = pose.to_pose();
        let mut pass = self.element_pass(&pose, cache)?;
        let mut result = self.reduce(&mut pass);
        if let (true, Some(anchors)) = (self.friction.is_active(), &cache.friction_anchors) {
            let f = self.friction_pass::<arthro_geometry::JointJacobian>(
                &pose,
                anchors,
                &pass.contacts,
                None,
            );
            f.add_to(&mut result);
        }
        Ok(result)
    }

    /// Starts the friction state at `pose` (femoral frame to tibial frame): every element's slip
    /// is measured from the femoral point that lies at its centroid at `pose`, with no stored
    /// slip ([`crate::friction`]). Without friction in the model it does nothing.
    ///
    /// # Errors
    /// [`ContactError::CacheMismatch`] when `cache` was built for another layer.
    pub fn reset_friction(
        &self,
        pose: &Pose,
        cache: &mut ContactCache,
    ) -> Result<(), ContactError> {
        if cache.len() != self.layer.len() {
            return Err(ContactError::CacheMismatch {
                cache: cache.len(),
                layer: self.layer.len(),
            });
        }
        if !self.friction.is_active() {
            return Ok(());
        }
        let rot_t = pose.rotation.to_rotation_matrix().matrix().transpose();
        let origin = pose.translation.vector;
        let anchors = self
            .layer
            .centroids
            .iter()
            .map(|c| rot_t * (c - origin))
            .collect();
        cache.friction_anchors = Some(anchors);
        Ok(())
    }

    /// Commits the friction state at `pose`, a converged frame's pose: the slips of the next
    /// frames are measured from it ([`crate::friction`]). An element in contact that slid
    /// beyond the elastic slip keeps a slip of exactly `s_e` along its sliding (its anchor is
    /// dragged behind it); one that sticks keeps its anchor (and its stored elastic slip); one
    /// out of contact starts afresh at `pose`. Without a state yet, as
    /// [`ContactModel::reset_friction`]. Without friction in the model it does nothing.
    ///
    /// # Errors
    /// Those of [`ContactModel::evaluate`] at `pose`.
    pub fn commit_friction(
        &self,
        pose: &Pose,
        cache: &mut ContactCache,
    ) -> Result<(), ContactError> {
        if !self.friction.is_active() {
            return Ok(());
        }
        let pass = self.element_pass(pose, cache)?;
        let Some(mut anchors) = cache.friction_anchors.take() else {
            return self.reset_friction(pose, cache);
        };
        let rot = *pose.rotation.to_rotation_matrix().matrix();
        let rot_t = rot.transpose();
        let origin = pose.translation.vector;
        let slip_e = self.friction.elastic_slip_mm();
        let mut contacts = pass.contacts.iter().peekable();
        for (i, anchor) in anchors.iter_mut().enumerate() {
            let c = self.layer.centroids[i];
            if contacts.next_if(|k| k.element == i).is_none() {
                *anchor = rot_t * (c - origin);
                continue;
            }
            let n = self.layer.normals[i];
            let x = rot * *anchor + origin;
            let dx = x - c;
            let slip = dx - n * n.dot(&dx);
            let r = slip.norm();
            if r > slip_e {
                // Drag the anchor back along the slip until it is s_e behind.
                *anchor = rot_t * (x - slip * ((r - slip_e) / r) - origin);
            }
        }
        cache.friction_anchors = Some(anchors);
        Ok(())
    }

    /// The friction forces of the elements in contact (module [`crate::friction`]), in index
    /// order; with `jac`, also their wrench derivative with respect to the six variables of
    /// the velocity basis (the joint coordinates, or a twist of the femur).
    pub(crate) fn friction_pass<V: VelocityBasis>(
        &self,
        pose: &Pose,
        anchors: &[Vector3<f64>],
        contacts: &[Contact],
        jac: Option<&V>,
    ) -> FrictionSums {
        let fr = &self.friction;
        let mu = fr.mu();
        let rot = *pose.rotation.to_rotation_matrix().matrix();
        let origin = pose.translation.vector;
        let mut sums = FrictionSums::default();
        for s in contacts {
            let i = s.element;
            let c = self.layer.centroids[i];
            let n = self.layer.normals[i];
            let a = self.layer.areas[i];
            let p = s.law.pressure;
            let x = rot * anchors[i] + origin;
            let dx = x - c;
            let slip = dx - n * n.dot(&dx);
            let gain = fr.gain(&slip);
            let f = slip * (mu * p * a * gain);
            sums.force += f;
            sums.moment += c.cross(&f);
            sums.potential += mu * p * a * fr.potential(&slip);
            sums.dissipation += f.dot(&slip);
            if let Some(jac) = jac {
                let m = s.hit_normal;
                let mn = m.dot(&n);
                let y = c - n * s.depth;
                for k in 0..6 {
                    let dd = -m.dot(&jac.point_velocity(k, &y)) / mn;
                    let u = jac.point_velocity(k, &x);
                    let ds = u - n * n.dot(&u);
                    let df = (slip * (s.law.stiffness * dd * gain)
                        + fr.direction_derivative(&slip, &ds) * p)
                        * (mu * a);
                    let dm = c.cross(&df);
                    for r in 0..3 {
                        sums.derivative[(r, k)] += df[r];
                        sums.derivative[(r + 3, k)] += dm[r];
                    }
                }
            }
        }
        sums
    }

    /// Runs the per-element pass (in parallel if asked), one state per element.
    pub(crate) fn element_pass(
        &self,
        pose: &Pose,
        cache: &mut ContactCache,
    ) -> Result<ElementPass, ContactError> {
        let n = self.layer.len();
        if cache.len() != n {
            return Err(ContactError::CacheMismatch {
                cache: cache.len(),
                layer: n,
            });
        }
        let rot = *pose.rotation.to_rotation_matrix().matrix();
        let (lo, hi) = self.surface.bounding_box();
        let frame = Frame {
            rot,
            rot_t: rot.transpose(),
            origin: pose.translation.vector,
            lo: lo.coords.add_scalar(-self.options.window),
            hi: hi.coords.add_scalar(self.options.window),
            window: self.options.window,
        };
        // One dispatch on the law per pass (for AnyLaw, a match on its variant), then the
        // element loop compiled for the concrete law.
        let (pass, deep) = self.law.visit_concrete(ElementLoop {
            model: self,
            frame: &frame,
            entries: &mut cache.entries,
        });
        let deep = deep
            .iter()
            .fold((0, None::<(usize, f64)>), |(count, worst), &(i, depth)| {
                let worst = match worst {
                    Some((_, d)) if d >= depth => worst,
                    _ => Some((i, depth)),
                };
                (count + 1, worst)
            });
        if let (elements, Some((element, depth))) = deep {
            return Err(ContactError::DeepOverlap {
                element,
                depth,
                window: self.options.window,
                elements,
            });
        }
        Ok(pass)
    }

    /// One element: cull, cast, law (`law` is the model's, or the concrete law it holds). Writes
    /// the element's depth and pressure where they differ from those of an element with no
    /// surface in reach (`-inf`, 0), and records it in `out` if it is in contact, its law
    /// failed or it lies deeper in the femur than the window.
    #[inline]
    fn element<M: PressureLaw>(
        &self,
        law: &M,
        i: usize,
        f: &Frame,
        memory: &mut CacheEntry,
        out: &mut Sparse,
        (depth_out, pressure_out): (&mut f64, &mut f64),
    ) {
        let w = f.window;
        let c = f.rot_t * (self.layer.centroids[i] - f.origin);
        // The search segment stays within w of the centroid in every coordinate: an element
        // whose centroid is farther than w outside the femur's box cannot touch it.
        if (0..3).any(|k| c[k] < f.lo[k] || c[k] > f.hi[k]) {
            return;
        }
        // The clearance certificates (see ContactCache).
        let certified = memory.margin > 0.0
            && (c - memory.anchor).norm_squared() < memory.margin * memory.margin;
        if certified && !memory.segment {
            return;
        }
        let n = f.rot_t * self.layer.normals[i];
        // A segment certificate: no point of the segment has moved as far as its clearance.
        if certified && {
            // Each part below half the margin suffices, and needs no root.
            let dc = (c - memory.anchor).norm_squared();
            let dn = w * w * (n - memory.seg_dir).norm_squared();
            let half = 0.25 * memory.margin * memory.margin;
            (dc < half && dn < half) || dc.sqrt() + dn.sqrt() < memory.margin
        } {
            return;
        }
        let Some(hit) = self.surface.cast(&(c - n * w), &n, 2.0 * w, memory.hint) else {
            // No surface on the segment: certify how far the surface is, up to 4 w (margin
            // D - w, none for a near miss with D <= w). An element that missed before and has
            // moved less than w / 2 since its last distance query keeps that query's entry
            // instead of a new one: near the threshold D = w a new query would give no or a
            // short-lived certificate, and repeating it every evaluation costs more than the
            // casts it saves. This only decides when certificates are made; each one is exact.
            let recent = memory.hint == NO_TRIANGLE
                && memory.queried
                && (c - memory.anchor).norm_squared() < 0.25 * w * w;
            if !recent {
                // Whether the element lies inside the femur deeper than the window: the line
                // continued below the window meets the surface from its inside (the surface's
                // outward normal opposes the element's). Such an element gets no certificate, so
                // it is tested again at every evaluation.
                if let Some(depth) = self.surface.overlap_below(&c, &n, w) {
                    *memory = CacheEntry::EMPTY;
                    *depth_out = depth;
                    out.deep.push((i, depth));
                    return;
                }
                let d = self.surface.distance_lower_bound(&c, 4.0 * w);
                let margin = (d - w).max(0.0);
                // Without a ball certificate (the surface within w of the centroid), one for
                // the segment alone: its clearance, while every point of it moves less. Made
                // here only, after the deep-overlap test: a segment wholly inside the femur is
                // clear of its surface too.
                let (margin, segment) = if margin > 0.0 {
                    (margin, false)
                } else {
                    (self.surface.segment_clearance(&c, &n, w).max(0.0), true)
                };
                *memory = CacheEntry {
                    hint: NO_TRIANGLE,
                    queried: true,
                    segment,
                    margin,
                    anchor: c,
                    seg_dir: n,
                };
            }
            return;
        };
        memory.hint = hit.triangle;
        memory.margin = 0.0;
        let depth = w - hit.toi;
        *depth_out = depth;
        if depth <= 0.0 {
            // A gap: its hit normal serves nothing (only elements in contact keep theirs).
            return;
        }
        match law.evaluate(depth, self.layer.thickness[i]) {
            Ok(law) => {
                *pressure_out = law.pressure;
                if law.pressure > 0.0 {
                    out.contacts.push(Contact {
                        element: i,
                        depth,
                        law,
                        hit_normal: f.rot * self.surface.hit_normal(&hit),
                    });
                }
            }
            Err(_) => out.failed.push(i),
        }
    }

    /// Sums the element states in index order.
    /// Sums the elements in contact in index order; takes the pass's depth and pressure
    /// vectors.
    pub(crate) fn reduce(&self, pass: &mut ElementPass) -> ContactResult {
        let mut acc = [Accumulator::default(), Accumulator::default()];
        let mut moment = Vector3::zeros();
        let mut energy = 0.0;
        for s in &pass.contacts {
            let i = s.element;
            let c = self.layer.centroids[i];
            let a = self.layer.areas[i];
            let pa = s.law.pressure * a;
            let f = self.layer.normals[i] * -pa;
            moment += c.cross(&f);
            energy += a * s.law.energy;
            acc[self.layer.lateral[i] as usize].add(f, pa, c, a, s.law.pressure);
        }
        let failures = pass
            .failed
            .iter()
            .map(|&i| {
                let (depth, thickness) = (pass.depth[i], self.layer.thickness[i]);
                let error = self
                    .law
                    .evaluate(depth, thickness)
                    .err()
                    .unwrap_or(ContactError::Overclosed { depth, thickness });
                ElementFailure { element: i, error }
            })
            .collect();
        let pressure = std::mem::take(&mut pass.pressure);
        let depth = std::mem::take(&mut pass.depth);
        let [medial, lateral] = acc;
        let mut total = medial;
        total.merge(&lateral);
        ContactResult {
            wrench: Wrench::new(total.force, moment),
            total: total.finish(),
            medial: medial.finish(),
            lateral: lateral.finish(),
            energy,
            pressure,
            depth,
            failures,
            friction: Wrench::default(),
            friction_potential: 0.0,
            friction_dissipation: 0.0,
        }
    }
}

/// The element loop of [`ContactModel::element_pass`], run on the concrete law.
struct ElementLoop<'a, L> {
    model: &'a ContactModel<L>,
    frame: &'a Frame,
    entries: &'a mut [CacheEntry],
}

impl<L: PressureLaw> LawVisitor for ElementLoop<'_, L> {
    type Output = (ElementPass, Vec<(usize, f64)>);

    fn visit<M: PressureLaw>(self, law: &M) -> Self::Output {
        /// Elements per task of the parallel pass.
        const CHUNK: usize = 256;
        let Self {
            model,
            frame,
            entries,
        } = self;
        let n = entries.len();
        // An element with no surface in reach keeps these.
        let mut depth = vec![f64::NEG_INFINITY; n];
        let mut pressure = vec![0.0; n];
        let sparse = if model.options.parallel {
            let parts: Vec<Sparse> = entries
                .par_chunks_mut(CHUNK)
                .zip(depth.par_chunks_mut(CHUNK))
                .zip(pressure.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(k, ((entries, depth), pressure))| {
                    let mut part = Sparse::default();
                    for (j, memory) in entries.iter_mut().enumerate() {
                        let i = k * CHUNK + j;
                        model.element(
                            law,
                            i,
                            frame,
                            memory,
                            &mut part,
                            (&mut depth[j], &mut pressure[j]),
                        );
                    }
                    part
                })
                .collect();
            parts.into_iter().fold(Sparse::default(), |mut all, part| {
                all.append(part);
                all
            })
        } else {
            let mut all = Sparse::default();
            for (i, memory) in entries.iter_mut().enumerate() {
                model.element(
                    law,
                    i,
                    frame,
                    memory,
                    &mut all,
                    (&mut depth[i], &mut pressure[i]),
                );
            }
            all
        };
        let pass = ElementPass {
            depth,
            pressure,
            contacts: sparse.contacts,
            failed: sparse.failed,
        };
        (pass, sparse.deep)
    }
}

/// The sums of [`ContactModel::friction_pass`].
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FrictionSums {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    pub potential: f64,
    pub dissipation: f64,
    /// Rows `F, M`, columns the velocity basis's six variables (zero unless asked for).
    pub derivative: Matrix6<f64>,
}

impl FrictionSums {
    /// Adds the friction wrench to `result`'s wrench and records its parts.
    pub fn add_to(&self, result: &mut ContactResult) {
        result.wrench = Wrench::new(
            result.wrench.force + self.force,
            result.wrench.moment + self.moment,
        );
        result.friction = Wrench::new(self.force, self.moment);
        result.friction_potential = self.potential;
        result.friction_dissipation = self.dissipation;
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Accumulator {
    force: Vector3<f64>,
    weight: f64,
    weighted_centroid: Vector3<f64>,
    area: f64,
    peak: f64,
    count: usize,
}

impl Accumulator {
    fn add(&mut self, f: Vector3<f64>, pa: f64, c: Vector3<f64>, a: f64, p: f64) {
        self.force += f;
        self.weight += pa;
        self.weighted_centroid += c * pa;
        self.area += a;
        self.peak = self.peak.max(p);
        self.count += 1;
    }

    fn merge(&mut self, o: &Accumulator) {
        self.force += o.force;
        self.weight += o.weight;
        self.weighted_centroid += o.weighted_centroid;
        self.area += o.area;
        self.peak = self.peak.max(o.peak);
        self.count += o.count;
    }

    fn finish(&self) -> CompartmentResult {
        CompartmentResult {
            force: self.force,
            cop: (self.weight > 0.0).then(|| Point3::from(self.weighted_centroid / self.weight)),
            area: self.area,
            peak_pressure: self.peak,
            active_elements: self.count,
        }
    }
}
