//! OpenSim's `WrapSphere`: a sphere centred on the origin of its frame.

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::math::{closest_point_on_line, dsign, rotate, unit};
use super::{Quadrant, SurfacePoints, WrapError, WrapPath, WrapResult};

type V3 = Vector3<f64>;

/// Length of one display segment on the surface (m), as OpenSim samples the arc.
const SEGMENT_LENGTH: f64 = 0.002;

/// A sphere of `radius` (m) centred on the origin of its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapSphere {
    radius: f64,
}

impl WrapSphere {
    /// A sphere of `radius` (m), positive.
    pub fn new(radius: f64) -> Result<Self, WrapError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(WrapError::InvalidDimension {
                what: "radius",
                value: radius,
            });
        }
        Ok(WrapSphere { radius })
    }

    /// Radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Wrap the segment `p1 -> p2` (wrap frame, m) over the sphere, as OpenSim 4.6's
    /// `WrapSphere::wrapLine` does: only when the segment itself crosses the sphere, along the
    /// great circle in the plane of `p1`, `p2` and the centre.
    ///
    /// Two OpenSim behaviours are kept so that the numbers agree: an unconstrained wrap is never
    /// `mandatory` (OpenSim returns `wrapped` for it), and a quadrant-constrained wrap that goes
    /// the far way round (more than half a great circle) has a *negative* `surface_length`,
    /// `-r (2 pi - theta)`, as OpenSim computes it (so that the path's length can be negative:
    /// OpenSim 4.6 gives -0.0702 m for the case of `tests/wrap_opensim.rs`, and so does this). A line through the centre (within 1e-5 of
    /// the direction to `p2`), where OpenSim reuses the previous call's tangent points, is
    /// `NoWrap` here.
    pub fn wrap_line(&self, p1: &V3, p2: &V3, quadrant: Quadrant) -> WrapResult {
        self.wrap_line_with(p1, p2, quadrant, SurfacePoints::Keep)
    }

    /// [`wrap_line`](Self::wrap_line), the display points left out with
    /// [`SurfacePoints::Skip`].
    pub(crate) fn wrap_line_with(
        &self,
        p1: &V3,
        p2: &V3,
        quadrant: Quadrant,
        display: SurfacePoints,
    ) -> WrapResult {
        let r = self.radius;
        if p1.norm() < r || p2.norm() < r {
            return WrapResult::InsideSurface;
        }
        let ri = p1 - p2;
        let mp = -p2;
        let a = ri.dot(&ri);
        let b = -2.0 * mp.dot(&ri);
        let c = mp.dot(&mp) - r * r;
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return WrapResult::NoWrap;
        }
        let l1 = (-b + disc.sqrt()) / (2.0 * a);
        let l2 = (-b - disc.sqrt()) / (2.0 * a);
        if !(0.0 < l1 && l1 < 1.0 && 0.0 < l2 && l2 < 1.0) || l1 < l2 {
            return WrapResult::NoWrap;
        }

        let p1p2 = unit(&(p1 - p2));
        let hp2 = p1p2.cross(&unit(p2));
        if hp2.norm() < 0.00001 {
            return WrapResult::NoWrap;
        }
        let n = unit(&hp2);
        let (r1a, r1b) = self.tangent_candidates(p1, &n);
        let (r2a, r2b) = self.tangent_candidates(p2, &n);
        let (u1a, u1b, u2a, u2b) = (unit(&r1a), unit(&r1b), unit(&r2a), unit(&r2b));
        let j1 = u1a.dot(&u2a);
        let j2 = u1a.dot(&u2b);
        let j3 = u1b.dot(&u2a);
        let j4 = u1b.dot(&u2b);
        let (mut r1, mut r2) = if j1 > j2 && j1 > j3 && j1 > j4 {
            (r1a, r2a)
        } else if j2 > j3 && j2 > j4 {
            (r1a, r2b)
        } else if j3 > j4 {
            (r1b, r2a)
        } else {
            (r1b, r2b)
        };

        let mut mandatory = false;
        let mut far_side = false;
        if let Some((axis, sign)) = quadrant.axis_sign() {
            let on_side = |v: &V3| dsign(v[axis]) == sign;
            if on_side(p1) || on_side(p2) {
                let (mm, tt) = closest_point_on_line(&V3::zeros(), p1, &p1p2);
                // OpenSim's parameter is along the unit p2 -> p1 direction, in metres.
                let tt = -tt;
                if mm.norm_squared() < r * r && tt > 0.0 && tt < 1.0 {
                    mandatory = true;
                } else if dsign(p1[axis]) == dsign(p2[axis]) || on_side(&mm) {
                    return WrapResult::NoWrap;
                }
            }
            if !on_side(p1) || !on_side(p2) {
                let mut wrap_axis = V3::zeros();
                wrap_axis[axis] = sign as f64;
                let sum_musc = unit(&(-p1 - p2));
                let (r11, r22);
                (r1, r11) = if u1a.dot(&sum_musc) > u1b.dot(&sum_musc) {
                    (r1a, r1b)
                } else {
                    (r1b, r1a)
                };
                (r2, r22) = if u2a.dot(&sum_musc) > u2b.dot(&sum_musc) {
                    (r2a, r2b)
                } else {
                    (r2b, r2a)
                };
                if unit(&((r1 - p1) + (r2 - p2))).dot(&wrap_axis) < 0.0 {
                    (r1, r2) = (r11, r22);
                }
                let sum_musc = (r1 - p1) + (r2 - p2);
                far_side = (r1 + r2).dot(&sum_musc) < 0.0;
            }
        }

        let r1n = unit(&r1);
        let r2n = unit(&r2);
        let mut angle = r1n.dot(&r2n).acos();
        if far_side {
            angle = -(2.0 * PI - angle);
        }
        let surface_length = r * angle;
        let surface_points = match display {
            SurfacePoints::Skip => Vec::new(),
            SurfacePoints::Keep => {
                let axis = unit(&r1n.cross(&r2n));
                let segments = ((surface_length.abs() / SEGMENT_LENGTH) as usize).max(1);
                (0..=segments)
                    .map(|k| match k {
                        0 => r1,
                        k if k == segments => r2,
                        k => rotate(&r1, &axis, angle * k as f64 / segments as f64),
                    })
                    .collect()
            }
        };
        WrapResult::Wrapped(WrapPath {
            mandatory,
            tangent1: r1,
            tangent2: r2,
            surface_length,
            surface_points,
        })
    }

    /// The two tangent points of the lines from `p` in the plane normal to `n` through the
    /// centre (OpenSim's `r1a`, `r1b` construction).
    fn tangent_candidates(&self, p: &V3, n: &V3) -> (V3, V3) {
        let y = unit(&(-p));
        let z = n.cross(&y);
        let dist = p.norm();
        let a1 = (self.radius / dist).asin();
        let (s, c) = a1.sin_cos();
        let reach = dist * c;
        (p + (c * y - s * z) * reach, p + (c * y + s * z) * reach)
    }
}
