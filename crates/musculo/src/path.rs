//! Geometry paths: length, lengthening speed and moment arms, exact (the moment arm is
//! `-dL/dq` from the points' Jacobians, not a finite difference).
//!
//! A path is the polyline through its active points (a `ConditionalPathPoint` counts while its
//! coordinate is inside its range; a `MovingPathPoint` moves with its coordinates). Wrapping
//! enters through one seam, [`WrapSolver`]: for each `PathWrap` the solver is given the wrap
//! object and the segment's end points in the object's frame and returns the tangent points
//! and the arc length when the wrap is active. [`Straight`] wraps nothing; the wrapping
//! geometry lives in its own module and is passed in by the caller.

use nalgebra::Vector3;

use crate::kinematics::Kinematics;
use crate::model::{GeometryPath, PathPointKind, PathWrap, WrapObject};

/// What a wrap does to one straight segment, in the wrap object's frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapContact {
    /// Where the path meets the object, coming from the segment's first point.
    pub tangent_in: Vector3<f64>,
    /// Where it leaves the object towards the segment's second point.
    pub tangent_out: Vector3<f64>,
    /// Length along the object's surface between the two, m.
    pub arc_length: f64,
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
        _: &Vector3<f64>,
        _: &Vector3<f64>,
    ) -> Option<WrapContact> {
        None
    }

    fn evaluates_wraps(&self) -> bool {
        false
    }
}

/// A path point at one pose: where it is and how it moves with each coordinate.
#[derive(Debug, Clone)]
struct PointState {
    body: usize,
    position: Vector3<f64>,
    /// `d position / d q_c` contributed by a moving point's own functions.
    own: Vec<(usize, Vector3<f64>)>,
}

/// A path evaluated at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PathEval {
    /// Length, m.
    pub length: f64,
    /// Active points in ground (m), in order, wrap tangent points not included.
    pub points: Vec<Vector3<f64>>,
    /// How many wraps were active.
    pub active_wraps: usize,
    /// Whether the path has wraps that were not evaluated (the solver was [`Straight`]).
    pub wraps_skipped: bool,
}

fn active_points(kin: &Kinematics, path: &GeometryPath) -> Vec<PointState> {
    let model = kin.model();
    let q = kin.coordinates();
    let mut out = Vec::with_capacity(path.points.len());
    for p in &path.points {
        let frame = &model.frames[p.frame];
        let pose = kin.frame_pose(p.frame);
        let mut location = p.location;
        let mut own = Vec::new();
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
                        own.push((*c, pose.rotation * dir));
                    }
                }
            }
        }
        out.push(PointState {
            body: frame.body,
            position: (pose * nalgebra::Point3::from(location)).coords,
            own,
        });
    }
    out
}

/// Length of `path` at the pose of `kin`, wraps applied by `wraps`.
pub fn evaluate(kin: &Kinematics, path: &GeometryPath, wraps: &dyn WrapSolver) -> PathEval {
    let pts = active_points(kin, path);
    let (length, active) = apply_wraps(kin, path, &pts, wraps);
    PathEval {
        length,
        points: pts.iter().map(|p| p.position).collect(),
        active_wraps: active,
        wraps_skipped: !path.wraps.is_empty() && !wraps.evaluates_wraps(),
    }
}

/// Length and moment arms `-dL/dq_c` (m, or dimensionless for translational coordinates) of
/// `path` about each coordinate in `coordinates`, straight segments only: with an active wrap
/// the wrapped segment's moment arm is that of its straight chord (the lead of the wrap module
/// replaces this where the tangent points are known).
pub fn length_and_moment_arms(
    kin: &Kinematics,
    path: &GeometryPath,
    coordinates: &[usize],
    wraps: &dyn WrapSolver,
) -> (PathEval, Vec<f64>) {
    let pts = active_points(kin, path);
    let (length, active) = apply_wraps(kin, path, &pts, wraps);
    let mut arms = vec![0.0; coordinates.len()];
    for w in pts.windows(2) {
        let d = w[1].position - w[0].position;
        let n = d.norm();
        if n == 0.0 {
            continue;
        }
        let u = d / n;
        for (k, &c) in coordinates.iter().enumerate() {
            let dv = point_column(kin, &w[1], c) - point_column(kin, &w[0], c);
            arms[k] -= u.dot(&dv);
        }
    }
    (
        PathEval {
            length,
            points: pts.iter().map(|p| p.position).collect(),
            active_wraps: active,
            wraps_skipped: !path.wraps.is_empty() && !wraps.evaluates_wraps(),
        },
        arms,
    )
}

/// Lengthening speed `dL/dt = sum_c dL/dq_c q_dot_c` (m/s).
pub fn lengthening_speed(
    kin: &Kinematics,
    path: &GeometryPath,
    q_dot: &[f64],
    wraps: &dyn WrapSolver,
) -> f64 {
    let all: Vec<usize> = (0..q_dot.len()).collect();
    let (_, arms) = length_and_moment_arms(kin, path, &all, wraps);
    -arms.iter().zip(q_dot).map(|(a, v)| a * v).sum::<f64>()
}

fn point_column(kin: &Kinematics, p: &PointState, c: usize) -> Vector3<f64> {
    let mut v = kin.point_velocity_column(p.body, &p.position, c);
    for (cc, d) in &p.own {
        if *cc == c {
            v += d;
        }
    }
    v
}

/// The seam where wraps are applied: the straight length, with each active wrap's chord
/// replaced by its tangent segments and arc. Returns the length and the number of active
/// wraps. OpenSim applies the wraps in order, each to the segment (within its `range`) it
/// acts on; until the wrap module is wired in, a wrap is tried on every segment in its range
/// and the first active contact is used.
fn apply_wraps(
    kin: &Kinematics,
    path: &GeometryPath,
    pts: &[PointState],
    wraps: &dyn WrapSolver,
) -> (f64, usize) {
    let mut seg: Vec<f64> = pts
        .windows(2)
        .map(|w| (w[1].position - w[0].position).norm())
        .collect();
    let mut active = 0;
    if wraps.evaluates_wraps() {
        let model = kin.model();
        for wrap in &path.wraps {
            let obj = &model.wrap_objects[wrap.wrap_object];
            if !obj.active {
                continue;
            }
            let x = kin.frame_pose(obj.frame) * obj.in_frame;
            let inv = x.inverse();
            let (first, last) = segment_range(wrap, pts.len());
            for s in first..last {
                let a = (inv * nalgebra::Point3::from(pts[s].position)).coords;
                let b = (inv * nalgebra::Point3::from(pts[s + 1].position)).coords;
                if let Some(c) = wraps.wrap(obj, wrap, &a, &b) {
                    seg[s] = (c.tangent_in - a).norm() + c.arc_length + (b - c.tangent_out).norm();
                    active += 1;
                    break;
                }
            }
        }
    }
    (seg.iter().sum(), active)
}

/// Segments `first..last` (0-based segment indices) a wrap may act on: OpenSim's `range` is
/// 1-based points, `-1` meaning the path's end.
fn segment_range(wrap: &PathWrap, n_points: usize) -> (usize, usize) {
    let n_seg = n_points.saturating_sub(1);
    let first = if wrap.range[0] >= 1 {
        (wrap.range[0] as usize - 1).min(n_seg)
    } else {
        0
    };
    let last = if wrap.range[1] >= 1 {
        (wrap.range[1] as usize - 1).min(n_seg)
    } else {
        n_seg
    };
    (first, last.max(first))
}
