//! Geometry paths: length, lengthening speed and moment arms, exact (the moment arm is
//! `-dL/dq` from the points' Jacobians, not a finite difference).
//!
//! A path is the polyline through its active points (a `ConditionalPathPoint` counts while its
//! coordinate is inside its range; a `MovingPathPoint` moves with its coordinates). Wrapping
//! enters through one seam, [`WrapSolver`]: for each `PathWrap` the solver is given the wrap
//! object and a segment's end points in the object's frame and returns the tangent points and
//! the length on the surface when the wrap is active. [`OpenSimWrapping`] applies the geometry
//! of [`crate::wrap`] (OpenSim 4.6's cylinder, ellipsoid and sphere); [`Straight`] wraps nothing.
//!
//! The wraps are applied as OpenSim's `GeometryPath::applyWrapObjects` does: in order, each to
//! the segment of the current path (with the tangent points of earlier wraps) within its
//! `range` whose straight line crosses the object, else to the wrapped segment that lengthens
//! the path least; its two tangent points are then inserted, fixed to the wrap object's body.
//! The moment arm is `-dL/dq` with the tangent points held fixed on the wrap body (the envelope
//! gradient of the wrap module), which is what OpenSim's moment-arm solver computes.

use nalgebra::{Isometry3, Vector3};

use crate::kinematics::Kinematics;
use crate::model::{GeometryPath, PathPointKind, PathWrap, Quadrant, WrapObject, WrapShape};
use crate::wrap as w;

/// What a wrap does to one straight segment, in the wrap object's frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapContact {
    /// Where the path meets the object, coming from the segment's first point.
    pub tangent_in: Vector3<f64>,
    /// Where it leaves the object towards the segment's second point.
    pub tangent_out: Vector3<f64>,
    /// Length along the object's surface between the two, m.
    pub arc_length: f64,
    /// The straight segment itself crosses the object (OpenSim's mandatory wrap): this segment
    /// is chosen over any other in the wrap's range.
    pub mandatory: bool,
}

/// The seam through which wrapping geometry is applied to paths.
pub trait WrapSolver {
    /// The contact of the segment `from -> to` (both in `object`'s frame, m) with the object,
    /// or `None` when the wrap is not active (the straight segment clears the object, or the
    /// quadrant excludes it).
    fn wrap(
        &self,
        object: &WrapObject,
        wrap: &PathWrap,
        wraps_on_path: usize,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Option<WrapContact>;

    /// Whether this solver evaluates wraps at all ([`Straight`] does not).
    fn evaluates_wraps(&self) -> bool {
        true
    }
}

/// The solver that wraps nothing: every path is the straight polyline through its points.
#[derive(Debug, Clone, Copy, Default)]
pub struct Straight;

impl WrapSolver for Straight {
    fn wrap(
        &self,
        _: &WrapObject,
        _: &PathWrap,
        _: usize,
        _: &Vector3<f64>,
        _: &Vector3<f64>,
    ) -> Option<WrapContact> {
        None
    }

    fn evaluates_wraps(&self) -> bool {
        false
    }
}

/// OpenSim 4.6's wrapping ([`crate::wrap`]): cylinders, ellipsoids and spheres. A `WrapTorus`
/// (not implemented by the wrap module) never wraps; the reader lists no torus in lenhart2015.
#[derive(Debug, Clone, Copy, Default)]
pub struct OpenSimWrapping;

impl WrapSolver for OpenSimWrapping {
    fn wrap(
        &self,
        object: &WrapObject,
        wrap: &PathWrap,
        wraps_on_path: usize,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Option<WrapContact> {
        opensim_wrap(
            object,
            wrap,
            wraps_on_path,
            from,
            to,
            w::FanSampling::OpenSim,
        )
    }
}

/// [`OpenSimWrapping`] with the ellipsoid's fan subsampled
/// ([`FanSampling::Subsampled`](w::FanSampling::Subsampled)): the same algorithms, fewer of
/// OpenSim's closest points for the ellipsoid's wrapping plane. Faster, and not OpenSim's
/// numbers to rounding: `docs/performance.md` gives the measured time and agreement with
/// OpenSim 4.6 of some settings on lenhart2015. The default (`stride` 8, `tolerance` 1e-6)
/// took lenhart2015's 120 paths and their knee moment arms from 71 to 57 us and agreed with
/// OpenSim 4.6 to 1.1e-8 m (wrapped lengths) and 1.0e-6 m (moment arms), where
/// [`OpenSimWrapping`] agrees to 6.2e-13 m and 5.0e-10 m.
#[derive(Debug, Clone, Copy)]
pub struct SubsampledFanWrapping {
    /// Step between the samples taken where the fan is smooth (1: all of them).
    pub stride: usize,
    /// Largest possible error of an OpenSim unit vector that may be skipped (dimensionless).
    pub tolerance: f64,
}

impl Default for SubsampledFanWrapping {
    fn default() -> Self {
        SubsampledFanWrapping {
            stride: 8,
            tolerance: 1e-6,
        }
    }
}

impl WrapSolver for SubsampledFanWrapping {
    fn wrap(
        &self,
        object: &WrapObject,
        wrap: &PathWrap,
        wraps_on_path: usize,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Option<WrapContact> {
        let fan = w::FanSampling::Subsampled {
            stride: self.stride,
            tolerance: self.tolerance,
        };
        opensim_wrap(object, wrap, wraps_on_path, from, to, fan)
    }
}

fn opensim_wrap(
    object: &WrapObject,
    wrap: &PathWrap,
    wraps_on_path: usize,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    fan: w::FanSampling,
) -> Option<WrapContact> {
    let surface = match object.shape {
        WrapShape::Cylinder { radius, length } => {
            w::WrapSurface::Cylinder(w::WrapCylinder::new(radius, length).ok()?)
        }
        WrapShape::Ellipsoid { dimensions } => {
            w::WrapSurface::Ellipsoid(w::WrapEllipsoid::new(dimensions).ok()?)
        }
        WrapShape::Sphere { radius } => w::WrapSurface::Sphere(w::WrapSphere::new(radius).ok()?),
        WrapShape::Torus { .. } => return None,
    };
    let quadrant = match object.quadrant {
        Quadrant::All => w::Quadrant::All,
        Quadrant::PosX => w::Quadrant::PosX,
        Quadrant::NegX => w::Quadrant::NegX,
        Quadrant::PosY => w::Quadrant::PosY,
        Quadrant::NegY => w::Quadrant::NegY,
        Quadrant::PosZ => w::Quadrant::PosZ,
        Quadrant::NegZ => w::Quadrant::NegZ,
    };
    let method = w::WrapMethod::parse(&wrap.method).unwrap_or_default();
    // The display points are not part of a path; their computation is skipped.
    let options = w::WrapOptions {
        points: w::SurfacePoints::Skip,
        fan,
    };
    match surface.wrap_line_with(from, to, quadrant, method, wraps_on_path, options) {
        w::WrapResult::Wrapped(p) => Some(WrapContact {
            tangent_in: p.tangent1,
            tangent_out: p.tangent2,
            arc_length: p.surface_length,
            mandatory: p.mandatory,
        }),
        _ => None,
    }
}

/// A point of the current path at one pose: where it is and how it moves with each coordinate.
#[derive(Debug, Clone)]
struct PointState {
    body: usize,
    position: Vector3<f64>,
    /// `d position / d q_c` contributed by a moving point's own functions: the range of them
    /// in the pass's `own` buffer (empty for other points).
    own: std::ops::Range<u32>,
    /// Index of the defined path point (`None` for a tangent point).
    defined: Option<usize>,
    /// For a tangent point: the `PathWrap` it belongs to.
    wrap: Option<usize>,
}

/// A path evaluated at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PathEval {
    /// Length, m.
    pub length: f64,
    /// The current path in ground (m): active points with the tangent points of active wraps.
    pub points: Vec<Vector3<f64>>,
    /// How many wraps were active.
    pub active_wraps: usize,
    /// Whether the path has wraps that were not evaluated (the solver was [`Straight`]).
    pub wraps_skipped: bool,
}

/// A path's length at one pose, as [`PathEval`] without the points (nothing allocated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLength {
    /// Length, m.
    pub length: f64,
    /// How many wraps were active.
    pub active_wraps: usize,
    /// Whether the path has wraps that were not evaluated (the solver was [`Straight`]).
    pub wraps_skipped: bool,
}

/// Ground poses of the frames and wrap objects that a pass's paths use, each computed the first
/// time it is asked for (the same numbers as [`Kinematics::frame_pose`]); the slots are small so
/// that a pass for one path costs little.
#[derive(Debug, Clone)]
struct Poses {
    /// Per frame: its place in `frames` (`u32::MAX`: not computed yet).
    frame_slot: Vec<u32>,
    frames: Vec<Isometry3<f64>>,
    /// Per wrap object: its place in `wraps`, which holds its pose in ground and the inverse.
    wrap_slot: Vec<u32>,
    wraps: Vec<(Isometry3<f64>, Isometry3<f64>)>,
}

impl Poses {
    fn new(kin: &Kinematics) -> Self {
        let model = kin.model();
        Self {
            frame_slot: vec![u32::MAX; model.frames.len()],
            frames: Vec::new(),
            wrap_slot: vec![u32::MAX; model.wrap_objects.len()],
            wraps: Vec::new(),
        }
    }

    fn frame(&mut self, kin: &Kinematics, f: usize) -> Isometry3<f64> {
        *self.frame_ref(kin, f)
    }

    /// The frame's pose by reference: read where it is kept, not copied through the stack
    /// (a copy read back with other offsets than it was written stalls the load).
    fn frame_ref(&mut self, kin: &Kinematics, f: usize) -> &Isometry3<f64> {
        let slot = self.frame_slot[f];
        if slot != u32::MAX {
            return &self.frames[slot as usize];
        }
        let x = kin.frame_pose(f);
        self.frame_slot[f] = self.frames.len() as u32;
        self.frames.push(x);
        &self.frames[self.frames.len() - 1]
    }

    fn wrap_object(&mut self, kin: &Kinematics, o: usize) -> (Isometry3<f64>, Isometry3<f64>) {
        let slot = self.wrap_slot[o];
        if slot != u32::MAX {
            return self.wraps[slot as usize];
        }
        let obj = &kin.model().wrap_objects[o];
        let x = self.frame(kin, obj.frame) * obj.in_frame;
        let pair = (x, x.inverse());
        self.wrap_slot[o] = self.wraps.len() as u32;
        self.wraps.push(pair);
        pair
    }
}

fn active_points(
    kin: &Kinematics,
    poses: &mut Poses,
    path: &GeometryPath,
    out: &mut Vec<PointState>,
    own_buf: &mut Vec<(usize, Vector3<f64>)>,
) {
    let model = kin.model();
    let q = kin.coordinates();
    out.clear();
    own_buf.clear();
    for (k, p) in path.points.iter().enumerate() {
        let frame = &model.frames[p.frame];
        let pose = poses.frame_ref(kin, p.frame);
        let mut location = p.location;
        let own_start = own_buf.len() as u32;
        match &p.kind {
            PathPointKind::Fixed => {}
            PathPointKind::Conditional { coordinate, range } => {
                let v = q[*coordinate];
                if v < range[0] || v > range[1] {
                    continue;
                }
            }
            PathPointKind::Moving { components } => {
                for (i, comp) in components.iter().enumerate() {
                    if let Some((f, c)) = comp {
                        let (v, d, _) = f.eval(q[*c]);
                        location[i] = v;
                        let mut dir = Vector3::zeros();
                        dir[i] = d;
                        own_buf.push((*c, pose.rotation * dir));
                    }
                }
            }
        }
        out.push(PointState {
            body: frame.body,
            position: (pose * nalgebra::Point3::from(location)).coords,
            own: own_start..own_buf.len() as u32,
            defined: Some(k),
            wrap: None,
        });
    }
}

/// The current path into `pts`: active points with the tangent points of the active wraps
/// inserted, and the surface length of each wrap into `surface` (indexed like `path.wraps`).
fn current_path(
    kin: &Kinematics,
    poses: &mut Poses,
    path: &GeometryPath,
    wraps: &dyn WrapSolver,
    pts: &mut Vec<PointState>,
    own: &mut Vec<(usize, Vector3<f64>)>,
    surface: &mut Vec<f64>,
) {
    active_points(kin, poses, path, pts, own);
    surface.clear();
    surface.resize(path.wraps.len(), 0.0);
    if !wraps.evaluates_wraps() {
        return;
    }
    let model = kin.model();
    let n_defined = path.points.len();
    for (k, wrap) in path.wraps.iter().enumerate() {
        let obj = &model.wrap_objects[wrap.wrap_object];
        if !obj.active {
            continue;
        }
        let Some((first, last)) = (w::WrapRange {
            start: wrap.range[0],
            end: wrap.range[1],
        })
        .point_indices(n_defined) else {
            continue;
        };
        let (x, inv) = poses.wrap_object(kin, wrap.wrap_object);
        // Segments of the current path between the defined points `first..=last`.
        let pos_first = pts
            .iter()
            .position(|p| p.defined.is_some_and(|d| d >= first));
        let pos_last = pts
            .iter()
            .rposition(|p| p.defined.is_some_and(|d| d <= last));
        let (Some(a), Some(b)) = (pos_first, pos_last) else {
            continue;
        };
        let mut best: Option<(usize, WrapContact, f64)> = None;
        for s in a..b {
            if pts[s].wrap.is_some() && pts[s].wrap == pts[s + 1].wrap {
                continue; // on the surface of an earlier wrap
            }
            let p1 = (inv * nalgebra::Point3::from(pts[s].position)).coords;
            let p2 = (inv * nalgebra::Point3::from(pts[s + 1].position)).coords;
            if let Some(c) = wraps.wrap(obj, wrap, path.wraps.len(), &p1, &p2) {
                let change =
                    (c.tangent_in - p1).norm() + c.arc_length + (p2 - c.tangent_out).norm()
                        - (p2 - p1).norm();
                if c.mandatory {
                    best = Some((s, c, change));
                    break;
                }
                if best.as_ref().is_none_or(|(_, _, b)| change < *b) {
                    best = Some((s, c, change));
                }
            }
        }
        if let Some((s, c, _)) = best {
            let body = model.frames[obj.frame].body;
            let to_ground = |t: Vector3<f64>| (x * nalgebra::Point3::from(t)).coords;
            let t = |p: Vector3<f64>| PointState {
                body,
                position: to_ground(p),
                own: 0..0,
                defined: None,
                wrap: Some(k),
            };
            pts.insert(s + 1, t(c.tangent_out));
            pts.insert(s + 1, t(c.tangent_in));
            surface[k] = c.arc_length;
        }
    }
}

fn summarize(
    path: &GeometryPath,
    pts: &[PointState],
    surface: &[f64],
    wraps: &dyn WrapSolver,
) -> PathLength {
    let mut length = 0.0;
    let mut active = 0;
    for seg in pts.windows(2) {
        match (seg[0].wrap, seg[1].wrap) {
            (Some(a), Some(b)) if a == b => {
                length += surface[a];
                active += 1;
            }
            _ => length += (seg[1].position - seg[0].position).norm(),
        }
    }
    PathLength {
        length,
        active_wraps: active,
        wraps_skipped: !path.wraps.is_empty() && !wraps.evaluates_wraps(),
    }
}

fn with_points(length: PathLength, pts: &[PointState]) -> PathEval {
    PathEval {
        length: length.length,
        points: pts.iter().map(|p| p.position).collect(),
        active_wraps: length.active_wraps,
        wraps_skipped: length.wraps_skipped,
    }
}

/// Lengths and moment arms of any number of paths at one pose, about a fixed list of
/// coordinates: the pose's work shared between the paths. Each body's motion per unit rate of
/// each coordinate ([`Kinematics::body_velocity_column`]) is computed once, the first time a
/// path point on that body needs it; the current path and the moment arms live in buffers
/// reused from path to path. [`length_and_moment_arms`] is one path through a fresh pass.
///
/// ```
/// # use arthro_musculo::{Kinematics, OpenSimWrapping, parse_model, path::PathPass};
/// # let osim = r#"<OpenSimDocument Version="40000"><Model name="arm">
/// #   <BodySet><objects>
/// #     <Body name="forearm"><mass>1</mass><mass_center>0 -0.2 0</mass_center>
/// #       <inertia>0.01 0.001 0.01 0 0 0</inertia></Body>
/// #   </objects></BodySet>
/// #   <JointSet><objects>
/// #     <PinJoint name="elbow">
/// #       <socket_parent_frame>/ground</socket_parent_frame>
/// #       <socket_child_frame>/bodyset/forearm</socket_child_frame>
/// #       <coordinates><Coordinate name="flex"><range>0 2.5</range></Coordinate></coordinates>
/// #     </PinJoint>
/// #   </objects></JointSet>
/// #   <ForceSet><objects>
/// #     <Blankevoort1991Ligament name="band">
/// #       <GeometryPath name="path"><PathPointSet><objects>
/// #         <PathPoint name="a"><socket_parent_frame>/ground</socket_parent_frame>
/// #           <location>0.05 0 0</location></PathPoint>
/// #         <PathPoint name="b"><socket_parent_frame>/bodyset/forearm</socket_parent_frame>
/// #           <location>0 -0.1 0</location></PathPoint>
/// #       </objects></PathPointSet></GeometryPath>
/// #       <linear_stiffness>1000</linear_stiffness><slack_length>0.1</slack_length>
/// #     </Blankevoort1991Ligament>
/// #   </objects></ForceSet>
/// # </Model></OpenSimDocument>"#;
/// let model = parse_model(osim, std::path::Path::new("arm.osim"))?;
/// let kin = Kinematics::new(&model, &[0.0])?;
/// let mut pass = PathPass::new(&kin, &[0]);
/// for path in &model.paths {
///     let (length, arms) = pass.length_and_moment_arms(path, &OpenSimWrapping);
///     // From (0.05, 0) to (0, -0.1) turning about z: L = sqrt(0.05^2 + 0.1^2), -dL/dq = 0.005 / L.
///     let l = (0.05f64.powi(2) + 0.1f64.powi(2)).sqrt();
///     assert!((length.length - l).abs() < 1e-15);
///     assert!((arms[0] - 0.005 / l).abs() < 1e-15);
/// }
/// # Ok::<(), arthro_musculo::MusculoError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PathPass<'k, 'm> {
    kin: &'k Kinematics<'m>,
    /// The coordinates whose `-dL/dq_j` are computed: the first `requested` are those the
    /// moment arms are about, then those the coupler constraints tie to them.
    partial: Vec<usize>,
    requested: usize,
    /// Per coordinate of `coordinates`, OpenSim's coupling as `(index into partial, weight)`;
    /// `None` where the moment arms are the partial derivatives themselves.
    combine: Option<Vec<Vec<(usize, f64)>>>,
    /// Per body: where its columns start in `columns` (`usize::MAX`: not computed yet).
    slot: Vec<usize>,
    /// Per body computed so far, per coordinate of `partial`: `(omega, v0)`.
    columns: Vec<(Vector3<f64>, Vector3<f64>)>,
    poses: Poses,
    points: Vec<PointState>,
    /// The moving points' own derivatives of the current path (`PointState::own`).
    own: Vec<(usize, Vector3<f64>)>,
    surface: Vec<f64>,
    /// `-dL/dq_j` per coordinate of `partial`.
    partial_arms: Vec<f64>,
    arms: Vec<f64>,
}

impl<'k, 'm> PathPass<'k, 'm> {
    /// A pass at the pose of `kin` for moment arms about `coordinates` (indices into
    /// [`Model::coordinates`](crate::Model::coordinates); empty for lengths alone), as
    /// OpenSim's `computeMomentArm` takes them: about a coordinate that a
    /// `CoordinateCouplerConstraint` ties to others, `-sum_j C_j dL/dq_j` with OpenSim's
    /// coupling ([`Kinematics::coupling`]); `-dL/dq_c` otherwise.
    pub fn new(kin: &'k Kinematics<'m>, coordinates: &[usize]) -> Self {
        if kin.model().couplers.iter().all(|c| !c.enforced) {
            return Self::mobility(kin, coordinates);
        }
        let couplings: Vec<Vec<(usize, f64)>> =
            coordinates.iter().map(|&c| kin.coupling(c)).collect();
        if couplings.iter().all(|cp| cp.len() == 1) {
            return Self::mobility(kin, coordinates);
        }
        let mut partial = coordinates.to_vec();
        let combine = couplings
            .iter()
            .map(|cp| {
                cp.iter()
                    .map(|&(j, w)| {
                        let at = partial.iter().position(|&p| p == j).unwrap_or_else(|| {
                            partial.push(j);
                            partial.len() - 1
                        });
                        (at, w)
                    })
                    .collect()
            })
            .collect();
        let mut pass = Self::mobility(kin, &partial);
        pass.requested = coordinates.len();
        pass.arms = vec![0.0; coordinates.len()];
        pass.combine = Some(combine);
        pass
    }

    /// A pass whose "moment arms" are the partial derivatives `-dL/dq_c` about `coordinates`,
    /// the coupler constraints left out: the generalized forces of a unit tension, as a force
    /// enters inverse dynamics (OpenSim's, which ignores constraints). The same as
    /// [`new`](Self::new) where no coupler involves the coordinates.
    pub fn mobility(kin: &'k Kinematics<'m>, coordinates: &[usize]) -> Self {
        let nb = kin.model().bodies.len();
        Self {
            kin,
            partial: coordinates.to_vec(),
            requested: coordinates.len(),
            combine: None,
            slot: vec![usize::MAX; nb],
            columns: Vec::new(),
            poses: Poses::new(kin),
            points: Vec::new(),
            own: Vec::new(),
            surface: Vec::new(),
            partial_arms: vec![0.0; coordinates.len()],
            // Filled by the first path (the partial derivatives' buffer, swapped in).
            arms: Vec::new(),
        }
    }

    /// The coordinates the moment arms are about.
    pub fn coordinates(&self) -> &[usize] {
        &self.partial[..self.requested]
    }

    /// Length of `path` (wraps applied by `wraps`) and its moment arms `-dL/dq_c` about each
    /// of [`coordinates`](Self::coordinates) (m, or dimensionless for translational
    /// coordinates), as [`length_and_moment_arms`] computes them.
    pub fn length_and_moment_arms(
        &mut self,
        path: &GeometryPath,
        wraps: &dyn WrapSolver,
    ) -> (PathLength, &[f64]) {
        let length = self.run(path, wraps);
        (length, &self.arms)
    }

    /// Length of `path` alone (wraps applied by `wraps`).
    pub fn length(&mut self, path: &GeometryPath, wraps: &dyn WrapSolver) -> PathLength {
        current_path(
            self.kin,
            &mut self.poses,
            path,
            wraps,
            &mut self.points,
            &mut self.own,
            &mut self.surface,
        );
        summarize(path, &self.points, &self.surface, wraps)
    }

    fn body_columns(&mut self, b: usize) {
        if self.slot[b] != usize::MAX {
            return;
        }
        self.slot[b] = self.columns.len();
        for &c in &self.partial {
            self.columns.push(self.kin.body_velocity_column(b, c));
        }
    }

    /// The current path into `points`, the partial derivatives into `partial_arms` and the
    /// moment arms into `arms`.
    fn run(&mut self, path: &GeometryPath, wraps: &dyn WrapSolver) -> PathLength {
        current_path(
            self.kin,
            &mut self.poses,
            path,
            wraps,
            &mut self.points,
            &mut self.own,
            &mut self.surface,
        );
        let n = self.partial.len();
        self.partial_arms.clear();
        self.partial_arms.resize(n, 0.0);
        if n > 0 {
            for i in 0..self.points.len() {
                self.body_columns(self.points[i].body);
            }
        }
        // The length is summed here in `summarize`'s order, each straight segment's norm
        // shared with its moment-arm terms.
        let mut length = 0.0;
        let mut active = 0;
        for seg in self.points.windows(2) {
            let (a, b) = (&seg[0], &seg[1]);
            if let Some(k) = a.wrap
                && a.wrap == b.wrap
            {
                length += self.surface[k];
                active += 1;
                continue;
            }
            let d = b.position - a.position;
            let len = d.norm();
            length += len;
            // Two points fixed to one body keep their distance.
            if n == 0 || (a.body == b.body && a.own.is_empty() && b.own.is_empty()) {
                continue;
            }
            if len == 0.0 {
                continue;
            }
            let u = d / len;
            let (sa, sb) = (self.slot[a.body], self.slot[b.body]);
            let (ca, cb) = (&self.columns[sa..sa + n], &self.columns[sb..sb + n]);
            let own_a = &self.own[a.own.start as usize..a.own.end as usize];
            let own_b = &self.own[b.own.start as usize..b.own.end as usize];
            for (((arm, &c), &(wa, va)), &(wb, vb)) in self
                .partial_arms
                .iter_mut()
                .zip(&self.partial)
                .zip(ca)
                .zip(cb)
            {
                let mut dv = wb.cross(&b.position) + vb - wa.cross(&a.position) - va;
                for (cc, v) in own_b {
                    if *cc == c {
                        dv += v;
                    }
                }
                for (cc, v) in own_a {
                    if *cc == c {
                        dv -= v;
                    }
                }
                *arm -= u.dot(&dv);
            }
        }
        match &self.combine {
            None => std::mem::swap(&mut self.arms, &mut self.partial_arms),
            Some(combine) => {
                for (arm, terms) in self.arms.iter_mut().zip(combine) {
                    *arm = terms.iter().map(|&(j, w)| w * self.partial_arms[j]).sum();
                }
            }
        }
        PathLength {
            length,
            active_wraps: active,
            wraps_skipped: !path.wraps.is_empty() && !wraps.evaluates_wraps(),
        }
    }
}

/// Length of `path` at the pose of `kin`, wraps applied by `wraps`.
pub fn evaluate(kin: &Kinematics, path: &GeometryPath, wraps: &dyn WrapSolver) -> PathEval {
    let mut pass = PathPass::new(kin, &[]);
    let length = pass.length(path, wraps);
    with_points(length, &pass.points)
}

/// Length and moment arms `-dL/dq_c` (m, or dimensionless for translational coordinates) of
/// `path` about each coordinate in `coordinates`: the straight parts' unit vectors against the
/// motion of their end points, tangent points moving with the wrap object's body. For many
/// paths at one pose, a [`PathPass`] shares the work.
pub fn length_and_moment_arms(
    kin: &Kinematics,
    path: &GeometryPath,
    coordinates: &[usize],
    wraps: &dyn WrapSolver,
) -> (PathEval, Vec<f64>) {
    let mut pass = PathPass::new(kin, coordinates);
    let length = pass.run(path, wraps);
    (with_points(length, &pass.points), pass.arms)
}

/// Lengthening speed `dL/dt = sum_c dL/dq_c q_dot_c` (m/s), the partial derivatives of
/// [`PathPass::mobility`] with the speeds `q_dot` of every coordinate as given (for a model with
/// coupler constraints, speeds that satisfy them).
pub fn lengthening_speed(
    kin: &Kinematics,
    path: &GeometryPath,
    q_dot: &[f64],
    wraps: &dyn WrapSolver,
) -> f64 {
    let all: Vec<usize> = (0..q_dot.len()).collect();
    let mut pass = PathPass::mobility(kin, &all);
    let (_, arms) = pass.length_and_moment_arms(path, wraps);
    -arms.iter().zip(q_dot).map(|(a, v)| a * v).sum::<f64>()
}
