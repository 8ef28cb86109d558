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
use crate::surface::{FemoralSurface, NO_TRIANGLE, SurfaceHit};

/// How little a near miss's search segment must have moved since its last distance query
/// (mm) to be given an exact segment certificate ([`ContactCache`]).
const AT_REST_MM: f64 = 1e-5;
/// The smallest exact segment clearance that makes a certificate (mm): well above the
/// rounding of a ray-triangle test and of the distance query.
const MIN_EXACT_CLEARANCE_MM: f64 = 1e-6;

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
/// - A near miss the grid cannot certify (its segment passes within about a node spacing of
///   the surface) and whose segment has moved less than 1e-5 mm since that query (at rest:
///   repeated evaluations of one pose, the last iterations of a solve) gets, once per query,
///   a segment certificate from the segment's exact distance `D_e` to the surface (parry's
///   segment-mesh distance), with margin `D_e / 2`.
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
    /// The elements' memories, [`LANES`] to a block (element `i` in lane `i % LANES` of block
    /// `i / LANES`; the lanes past the last element stay empty).
    pub(crate) blocks: Vec<CacheBlock>,
    /// Number of elements.
    elements: usize,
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
    /// Whether the element was given an exact segment certificate since its last distance
    /// query (at most one per query).
    pub exact: bool,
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
        exact: false,
        segment: false,
        margin: 0.0,
        anchor: Vector3::new(0.0, 0.0, 0.0),
        seg_dir: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// Elements per block of the pass: the lanes whose transform and culling tests run side by side
/// (vectorised), structure of arrays.
pub(crate) const LANES: usize = 4;

/// The memories ([`CacheEntry`]) of [`LANES`] consecutive elements, structure of arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CacheBlock {
    hint: [u32; LANES],
    queried: [bool; LANES],
    exact: [bool; LANES],
    segment: [bool; LANES],
    margin: [f64; LANES],
    /// `anchor` by coordinate.
    anchor: [[f64; LANES]; 3],
    /// `seg_dir` by coordinate.
    seg_dir: [[f64; LANES]; 3],
}

impl CacheBlock {
    const EMPTY: Self = Self {
        hint: [NO_TRIANGLE; LANES],
        queried: [false; LANES],
        exact: [false; LANES],
        segment: [false; LANES],
        margin: [0.0; LANES],
        anchor: [[0.0; LANES]; 3],
        seg_dir: [[0.0; LANES]; 3],
    };

    /// Lane `l`'s memory.
    #[inline(always)]
    fn get(&self, l: usize) -> CacheEntry {
        CacheEntry {
            hint: self.hint[l],
            queried: self.queried[l],
            exact: self.exact[l],
            segment: self.segment[l],
            margin: self.margin[l],
            anchor: Vector3::new(self.anchor[0][l], self.anchor[1][l], self.anchor[2][l]),
            seg_dir: Vector3::new(self.seg_dir[0][l], self.seg_dir[1][l], self.seg_dir[2][l]),
        }
    }

    /// Stores lane `l`'s memory.
    #[inline(always)]
    fn set(&mut self, l: usize, e: &CacheEntry) {
        self.hint[l] = e.hint;
        self.queried[l] = e.queried;
        self.exact[l] = e.exact;
        self.segment[l] = e.segment;
        self.margin[l] = e.margin;
        for k in 0..3 {
            self.anchor[k][l] = e.anchor[k];
            self.seg_dir[k][l] = e.seg_dir[k];
        }
    }
}

/// The layer's centroids and normals (tibial frame) of [`LANES`] consecutive elements, by
/// coordinate (the lanes past the last element hold zeros and are never read back).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LayerBlock {
    c: [[f64; LANES]; 3],
    n: [[f64; LANES]; 3],
}

impl LayerBlock {
    /// The centroids and normals in the femoral frame, `m (c - o)` and `m n` by coordinate,
    /// for `m` the rotation from the tibial to the femoral frame (rows) and `o` the femoral
    /// origin in the tibial frame: as nalgebra's `m * (c - o)` and `m * n` compute them,
    /// `(m_r0 x + m_r1 y) + m_r2 z` for row `r`, so the same bits.
    #[inline(always)]
    fn in_femoral_frame(
        &self,
        m: &[[f64; 3]; 3],
        o: &Vector3<f64>,
    ) -> ([[f64; LANES]; 3], [[f64; LANES]; 3]) {
        let mut c = [[0.0; LANES]; 3];
        let mut n = [[0.0; LANES]; 3];
        for l in 0..LANES {
            let x = [self.c[0][l] - o.x, self.c[1][l] - o.y, self.c[2][l] - o.z];
            let v = [self.n[0][l], self.n[1][l], self.n[2][l]];
            for r in 0..3 {
                c[r][l] = m[r][0] * x[0] + m[r][1] * x[1] + m[r][2] * x[2];
                n[r][l] = m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2];
            }
        }
        (c, n)
    }
}

/// The layer's centroids and normals in blocks of [`LANES`].
fn layer_blocks(layer: &InsertLayer) -> Vec<LayerBlock> {
    let n = layer.len();
    (0..n.div_ceil(LANES))
        .map(|b| {
            let mut block = LayerBlock {
                c: [[0.0; LANES]; 3],
                n: [[0.0; LANES]; 3],
            };
            for l in 0..LANES.min(n - b * LANES) {
                let i = b * LANES + l;
                for k in 0..3 {
                    block.c[k][l] = layer.centroids[i][k];
                    block.n[k][l] = layer.normals[i][k];
                }
            }
            block
        })
        .collect()
}

impl ContactCache {
    /// An empty cache for a layer of `elements` elements.
    pub fn new(elements: usize) -> Self {
        Self {
            blocks: vec![CacheBlock::EMPTY; elements.div_ceil(LANES)],
            elements,
            friction_anchors: None,
        }
    }

    /// Number of elements the cache was built for.
    pub fn len(&self) -> usize {
        self.elements
    }

    /// Whether the cache has no elements.
    pub fn is_empty(&self) -> bool {
        self.elements == 0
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
        self.blocks.iter_mut().for_each(|b| *b = CacheBlock::EMPTY);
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
    /// The layer's centroids and normals by blocks of lanes, for the element pass.
    blocks: Vec<LayerBlock>,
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
            blocks: layer_blocks(&layer),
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
            blocks: &mut cache.blocks,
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

    /// The elements of block `b` (`depth` and `pressure` its elements' slots): first, side by
    /// side in lanes, each element's centroid and normal in the femoral frame and the tests
    /// that skip it (outside the femur's box grown by the window; a clearance certificate that
    /// holds), then [`Self::element`] for each element they do not skip. The lanes compute
    /// what the element-by-element code computed, with the same operations in the same order
    /// (nalgebra's `Matrix3 * Vector3` is `(m0 x + m1 y) + m2 z` by row, its `norm_squared`
    /// `(x x + y y) + z z`), so the same bits and the same decisions.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn block<M: PressureLaw>(
        &self,
        law: &M,
        b: usize,
        f: &Frame,
        memory: &mut CacheBlock,
        out: &mut Sparse,
        depth: &mut [f64],
        pressure: &mut [f64],
    ) {
        let geo = &self.blocks[b];
        let w = f.window;
        let m: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|k| f.rot_t[(r, k)]));
        let (o, lo, hi) = (f.origin, f.lo, f.hi);
        let ww = w * w;
        let (c, n) = geo.in_femoral_frame(&m, &o);
        let mut skip = [false; LANES];
        for l in 0..LANES {
            // The search segment stays within w of the centroid in every coordinate: an
            // element whose centroid is farther than w outside the femur's box cannot touch it.
            let outside = (c[0][l] < lo[0])
                | (c[0][l] > hi[0])
                | (c[1][l] < lo[1])
                | (c[1][l] > hi[1])
                | (c[2][l] < lo[2])
                | (c[2][l] > hi[2]);
            // The clearance certificates (see ContactCache).
            let d = [
                c[0][l] - memory.anchor[0][l],
                c[1][l] - memory.anchor[1][l],
                c[2][l] - memory.anchor[2][l],
            ];
            let e = [
                n[0][l] - memory.seg_dir[0][l],
                n[1][l] - memory.seg_dir[1][l],
                n[2][l] - memory.seg_dir[2][l],
            ];
            let dc = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let margin = memory.margin[l];
            let certified = (margin > 0.0) & (dc < margin * margin);
            // A segment certificate: no point of the segment has moved as far as its
            // clearance. Each part below half the margin suffices, and needs no root.
            let dn = ww * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            let half = 0.25 * margin * margin;
            let segment_clear = ((dc < half) & (dn < half)) | (dc.sqrt() + dn.sqrt() < margin);
            skip[l] = outside | (certified & (!memory.segment[l] | segment_clear));
        }
        // The elements with a hint from the last evaluation: the first step of their walk side
        // by side ([`FemoralSurface::first_steps`]); where it hits, that is the cast's hit.
        let triangles = self.surface.len();
        let walk: [bool; LANES] = std::array::from_fn(|l| {
            !skip[l] && memory.hint[l] != NO_TRIANGLE && (memory.hint[l] as usize) < triangles
        });
        let (hit, toi, reversed) = if walk.iter().any(|&x| x) {
            let mut origin = [[0.0; LANES]; 3];
            for k in 0..3 {
                for l in 0..LANES {
                    origin[k][l] = c[k][l] - n[k][l] * w;
                }
            }
            self.surface
                .first_steps(&origin, &n, 2.0 * w, &memory.hint, &walk)
        } else {
            ([false; LANES], [0.0; LANES], [false; LANES])
        };
        for l in 0..depth.len() {
            if skip[l] {
                continue;
            }
            if hit[l] {
                memory.margin[l] = 0.0;
                let hit = SurfaceHit {
                    toi: toi[l],
                    triangle: memory.hint[l],
                    reversed: reversed[l],
                };
                self.on_hit(
                    law,
                    b * LANES + l,
                    &hit,
                    f,
                    out,
                    (&mut depth[l], &mut pressure[l]),
                );
                continue;
            }
            let mut entry = memory.get(l);
            self.element(
                law,
                b * LANES + l,
                &Vector3::new(c[0][l], c[1][l], c[2][l]),
                &Vector3::new(n[0][l], n[1][l], n[2][l]),
                f,
                &mut entry,
                out,
                (&mut depth[l], &mut pressure[l]),
            );
            memory.set(l, &entry);
        }
    }

    /// One element that no culling test skipped ([`Self::block`]; `c` and `n` its centroid
    /// and normal in the femoral frame): cast, certificate, law (`law` is the model's, or the
    /// concrete law it holds). Writes the element's depth and pressure where they differ from
    /// those of an element with no surface in reach (`-inf`, 0), and records it in `out` if it
    /// is in contact, its law failed or it lies deeper in the femur than the window.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn element<M: PressureLaw>(
        &self,
        law: &M,
        i: usize,
        c: &Vector3<f64>,
        n: &Vector3<f64>,
        f: &Frame,
        memory: &mut CacheEntry,
        out: &mut Sparse,
        (depth_out, pressure_out): (&mut f64, &mut f64),
    ) {
        let (c, n, w) = (*c, *n, f.window);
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
                    exact: false,
                    segment,
                    margin,
                    anchor: c,
                    seg_dir: n,
                };
            } else if !memory.exact
                && (c - memory.anchor).norm() + w * (n - memory.seg_dir).norm() < AT_REST_MM
            {
                // A near miss at rest (its segment within AT_REST_MM of where it was at the
                // last distance query, whose bound could not certify it): once per query, the
                // segment's exact distance to the surface, half of which is its certificate.
                // Made only at rest, where it outlives the evaluation.
                memory.exact = true;
                let d = self.surface.segment_distance(&c, &n, w);
                if d > MIN_EXACT_CLEARANCE_MM {
                    memory.segment = true;
                    memory.margin = 0.5 * d;
                    memory.anchor = c;
                    memory.seg_dir = n;
                }
            }
            return;
        };
        memory.hint = hit.triangle;
        memory.margin = 0.0;
        self.on_hit(law, i, &hit, f, out, (depth_out, pressure_out));
    }

    /// What an element whose ray hit the femoral surface (`hit`) records: its depth, and in
    /// contact its pressure and state ([`Self::element`]).
    #[inline(always)]
    fn on_hit<M: PressureLaw>(
        &self,
        law: &M,
        i: usize,
        hit: &SurfaceHit,
        f: &Frame,
        out: &mut Sparse,
        (depth_out, pressure_out): (&mut f64, &mut f64),
    ) {
        let depth = f.window - hit.toi;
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
                        hit_normal: f.rot * self.surface.hit_normal(hit),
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
    blocks: &'a mut [CacheBlock],
}

impl<L: PressureLaw> LawVisitor for ElementLoop<'_, L> {
    type Output = (ElementPass, Vec<(usize, f64)>);

    fn visit<M: PressureLaw>(self, law: &M) -> Self::Output {
        /// Blocks of [`LANES`] elements per task of the parallel pass (256 elements).
        const CHUNK: usize = 256 / LANES;
        let Self {
            model,
            frame,
            blocks,
        } = self;
        let n = model.layer.len();
        // An element with no surface in reach keeps these.
        let mut depth = vec![f64::NEG_INFINITY; n];
        let mut pressure = vec![0.0; n];
        // The blocks of one stretch of the layer, `first` the index of its first block.
        let run =
            |first: usize, blocks: &mut [CacheBlock], depth: &mut [f64], pressure: &mut [f64]| {
                pulp::Arch::new().dispatch(Stretch {
                    model,
                    law,
                    frame,
                    first,
                    blocks,
                    depth,
                    pressure,
                })
            };
        let sparse = if model.options.parallel {
            let parts: Vec<Sparse> = blocks
                .par_chunks_mut(CHUNK)
                .zip(depth.par_chunks_mut(CHUNK * LANES))
                .zip(pressure.par_chunks_mut(CHUNK * LANES))
                .enumerate()
                .map(|(k, ((blocks, depth), pressure))| run(k * CHUNK, blocks, depth, pressure))
                .collect();
            parts.into_iter().fold(Sparse::default(), |mut all, part| {
                all.append(part);
                all
            })
        } else {
            run(0, blocks, &mut depth, &mut pressure)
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

/// The blocks of one stretch of the layer through [`ContactModel::block`], compiled by
/// [`pulp`] for the widest instruction set of the machine (AVX2 on x86-64 where present) so
/// that the lanes run side by side. The same operations in any instruction set (Rust neither
/// fuses multiply-adds nor reorders), so the same bits.
struct Stretch<'a, L, M> {
    model: &'a ContactModel<L>,
    law: &'a M,
    frame: &'a Frame,
    /// Index of the stretch's first block.
    first: usize,
    blocks: &'a mut [CacheBlock],
    depth: &'a mut [f64],
    pressure: &'a mut [f64],
}

impl<L: PressureLaw, M: PressureLaw> pulp::WithSimd for Stretch<'_, L, M> {
    type Output = Sparse;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Sparse {
        let mut part = Sparse::default();
        for (j, (memory, (depth, pressure))) in self
            .blocks
            .iter_mut()
            .zip(
                self.depth
                    .chunks_mut(LANES)
                    .zip(self.pressure.chunks_mut(LANES)),
            )
            .enumerate()
        {
            self.model.block(
                self.law,
                self.first + j,
                self.frame,
                memory,
                &mut part,
                depth,
                pressure,
            );
        }
        part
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

#[cfg(test)]
mod tests {
    use super::*;
    use arthro_geometry::primitives::plane_patch;
    use arthro_geometry::{JointCoordinates, PlanePatch};
    use nalgebra::Point3;

    #[test]
    fn lanes_transform_as_nalgebra_to_the_bit() {
        // The reference is nalgebra's own `rot_t * (c - origin)` and `rot_t * n`, as the
        // element-by-element pass computed them: at scattered poses, every lane of every block
        // of a tilted layer must give the same bits.
        let mesh = plane_patch(
            &PlanePatch {
                centre: Point3::new(1.3, -0.7, 2.1),
                normal: Vector3::new(0.2, -0.3, 1.0).normalize(),
                half_extents: [7.0, 5.0],
            },
            0.7,
        )
        .unwrap();
        let layer = InsertLayer::new(&mesh, crate::Thickness::Uniform(6.0)).unwrap();
        let blocks = layer_blocks(&layer);
        assert_eq!(blocks.len(), layer.len().div_ceil(LANES));
        for k in 0..40 {
            let t = k as f64;
            let pose = JointCoordinates::from_degrees_mm(
                40.0 * (0.37 * t).sin(),
                7.0 * (0.23 * t).cos(),
                11.0 * (0.13 * t).sin(),
                3.0 * (0.31 * t).cos(),
                -4.0 * (0.19 * t).sin(),
                -0.2 + (0.29 * t).cos(),
            )
            .to_pose();
            let rot_t = pose.rotation.to_rotation_matrix().matrix().transpose();
            let origin = pose.translation.vector;
            let m: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|q| rot_t[(r, q)]));
            for (b, block) in blocks.iter().enumerate() {
                let (c, n) = block.in_femoral_frame(&m, &origin);
                for l in 0..LANES.min(layer.len() - b * LANES) {
                    let i = b * LANES + l;
                    let rc = rot_t * (layer.centroid(i) - origin);
                    let rn = rot_t * layer.normal(i);
                    for q in 0..3 {
                        assert_eq!(c[q][l].to_bits(), rc[q].to_bits(), "pose {k} element {i}");
                        assert_eq!(n[q][l].to_bits(), rn[q].to_bits(), "pose {k} element {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn exact_certificates_at_rest_match_a_cold_cache() {
        // A cap (R 25 mm, rim radius 8 mm) on a flat layer reaching 4 mm beyond its rim: the
        // elements just beyond the rim are near misses the grid cannot certify. The cap rests
        // for three evaluations at each pose (so those elements get exact certificates), then
        // slides 0.02 mm toward them, 60 times, until the rim has crossed some. The reference is
        // a cold cache at every evaluation: depths and wrench bit for bit.
        use arthro_geometry::primitives::sphere_cap;
        use arthro_geometry::{CapSize, Facing, SphereCap};
        let insert = plane_patch(
            &PlanePatch {
                centre: Point3::origin(),
                normal: Vector3::z(),
                half_extents: [12.0, 12.0],
            },
            0.5,
        )
        .unwrap();
        let cap = SphereCap {
            centre: Point3::new(0.0, 0.0, 25.0),
            radius: 25.0,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(8.0),
        };
        let model = ContactModel::new(
            InsertLayer::new(&insert, crate::Thickness::Uniform(6.0)).unwrap(),
            FemoralSurface::new(&sphere_cap(&cap, 0.25, Facing::Outward).unwrap()).unwrap(),
            crate::LinearLaw::new(463.0, 0.46).unwrap(),
        );
        let mut warm = model.new_cache();
        let (mut certified, mut seen) = (0, Vec::new());
        for k in 0..60 {
            let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.02 * k as f64, 0.0, -0.2)
                .to_pose();
            for _ in 0..3 {
                let a = model.evaluate(&q, &mut warm).unwrap();
                let b = model.evaluate(&q, &mut model.new_cache()).unwrap();
                assert_eq!(a.depth, b.depth, "pose {k}: depths");
                assert_eq!(a.wrench, b.wrench, "pose {k}");
            }
            certified += warm
                .blocks
                .iter()
                .flat_map(|b| {
                    (0..LANES).map(move |l| b.exact[l] && b.segment[l] && b.margin[l] > 0.0)
                })
                .filter(|&x| x)
                .count();
            let r = model.evaluate(&q, &mut model.new_cache()).unwrap();
            seen.push(r.depth.iter().filter(|d| d.is_finite()).count());
        }
        // Exact certificates were made (and held while at rest), and the rim reached new
        // elements on its side and left others.
        assert!(
            certified > 1000,
            "{certified} exact certificates over the poses"
        );
        assert_ne!(seen.first(), seen.last());
    }
}
