//! Path wrapping over OpenSim's analytic wrap surfaces, equal to OpenSim 4.6.
//!
//! A wrap object lives in its own frame: [`WrapCylinder`] (axis `z`, centred on the origin,
//! `radius` and `length`), [`WrapEllipsoid`] (semi-axes along `x`, `y`, `z`), [`WrapSphere`]
//! (`radius`). Each has a `wrap_line` taking the two path points next to the wrap, already
//! expressed in the wrap object's frame (metres), and returning a [`WrapResult`]: no wrap (the
//! straight line misses, or the [`Quadrant`] constraint says so), an end point inside the surface
//! (OpenSim then keeps the straight line too), or a [`WrapPath`] with the two tangent points, the
//! length of the wrapped part on the surface and points along it for display.
//!
//! Which segment of a path a wrap may act on is [`WrapRange`] (OpenSim's `PathWrap` `range`),
//! applied by the path module, which then lets [`choose_segment`] pick the segment OpenSim
//! would; the ellipsoid's choice of wrapping plane is the `PathWrap` [`WrapMethod`];
//! [`WrapSurface`] holds any of the three surfaces.
//!
//! ## Algorithms (learned from OpenSim 4.6's `Simulation/Wrap` sources, written anew)
//! - **Cylinder** (`WrapCylinder::wrapLine`): the end points are projected on the plane normal to
//!   the axis; the two tangent lines from each projection give four candidate tangent points, of
//!   which the pair with the most parallel radii is taken (or, with a quadrant, the pair on the
//!   active side). The candidates are slid along the axis to where they meet the plane through the
//!   end points and the "apex" of the cylinder; the wrap is a helix between them of length
//!   `sqrt((r theta)^2 + dz^2)`. On a path with two or more wraps OpenSim then moves each end
//!   axially (by 1.5 times the correction, at most 100 times) until the line from the end point
//!   meets the helix within 0.1 degree; on a path with one wrap it does not
//!   ([`CylinderTangency`]). No wrap if the infinite line misses the infinite cylinder
//!   (unconstrained) or both tangent points lie beyond the cylinder's length.
//! - **Sphere** (`WrapSphere::wrapLine`): wraps only if the segment crosses the sphere; the path
//!   is the great circle in the plane of the two end points and the centre, i.e. the geodesic.
//! - **Ellipsoid** (`WrapEllipsoid::wrapLine`): wraps only if the segment crosses the ellipsoid.
//!   A point `c1` on the surface is found from the segment (the "Frans" axial technique, a fan of
//!   300 closest points, or their blend, by [`WrapMethod`]); the wrapping plane holds `p1`, `p2`
//!   and `c1`. Each tangent point is found by OpenSim's damped Gauss-Newton iteration
//!   (`calcTangentPoint`) on four equations (in the plane, on the surface, tangent line from the
//!   end point). The wrapped length is that of a polyline of at most 499 chords of about 1 mm on
//!   the plane section (`CalcDistanceOnEllipsoid`): OpenSim's number, not the geodesic. The
//!   fan's closest points are computed 32 at a time with OpenSim's operations lane by lane, the
//!   same numbers bit for bit (`fan.rs`, hand-written for AVX-512F in `fan/avx512.rs` where the
//!   CPU has it; the axial technique's three closest points likewise side by side in AVX lanes,
//!   `ellipsoid/axial.rs`); [`FanSampling::Subsampled`] takes fewer of them, an
//!   option that is not OpenSim's numbers to rounding.
//!
//! `WrapTorus` is not implemented (its closest point on the torus circle comes from MINPACK's
//! `lmdif` at a 1e-4 tolerance, which would have to be reproduced step by step to agree); a path
//! module should list it as not understood.
//!
//! ## Checked against OpenSim 4.6
//! `scripts/wrap_reference.py` builds one-body models with the OpenSim API (random poses of the
//! wrap object, all quadrants, all ellipsoid methods, lines that miss, cross, start inside, or
//! lie on the inactive side) and writes `reference/wrap_*.csv`; `tests/wrap_opensim.rs` compares
//! whether the path wraps, the tangent points, the surface length and the path length: worst
//! differences 7e-15 m (cylinder, 400 cases with one or two wraps on the path), 3e-16 m
//! (ellipsoid, 160), 3e-14 m (sphere, 160); moment arms about a pin joint 1.1e-14 m and their
//! path lengths 7.5e-12 m (320). OpenSim behaviours kept so that the numbers
//! //! agree, which a caller may want to know:
//! - a quadrant-constrained cylinder wrap that goes the long way round uses `2 pi - theta` of a
//!   *signed* angle, so it can exceed a full turn; with a quadrant the cylinder's path can also
//!   differ when `p1` and `p2` are swapped (the candidate pair is chosen from `p1`'s side);
//! - OpenSim's sphere code gives a far-side wrap (quadrant-constrained, more than half a great
//!   circle) a negative `surface_length` (and the path a negative length), kept: checked against
//!   OpenSim 4.6 on the case proptest found (`tests/wrap_opensim.rs`);
//! - an ellipsoid wrap whose plane grazes the surface has a NaN `surface_length`;
//! - the ellipsoid's length jumps (by millimetres) where its wrapping plane flips, for lines
//!   passing close to the centre.
//!
//! The display points are this module's own (the surface path sampled every 1 to 2 mm, both
//! tangent points included); OpenSim's differ (its sphere samples an angle converted from
//! degrees twice, its cylinder leaves out the last point).
//!
//! ## Derivative of the length (moment arms)
//! The total length `L = |p1 - t1| + s(t1, t2) + |t2 - p2|` is, for a shortest path, the
//! minimum over the tangent points; by the envelope theorem its derivative with respect to an
//! end point is the partial derivative with the tangent points held fixed:
//! `dL/dp1 = (p1 - t1) / |p1 - t1|` and `dL/dp2 = (p2 - t2) / |p2 - t2|`
//! ([`WrapPath::length_gradient`]), the unit vectors from the tangent points towards the end
//! points. A path module gets a moment arm from it as `-(dL/dp . dp/dq)` summed over the end
//! points (and wrap bodies) that move with `q`.
//!
//! This is exactly how OpenSim 4.6 computes moment arms (its moment-arm solver applies the
//! tension along the path's straight parts): `tests/wrap_opensim.rs` reproduces
//! `GeometryPath::computeMomentArm` about a pin joint to 1e-14 m for all four settings. It is
//! the true derivative of the length where the wrap is a shortest path: the sphere, and the
//! cylinder for paths normal to its axis (`tests/wrap_derivative.rs`, against finite
//! differences). OpenSim's other paths are only near-shortest, so its moment arms differ from
//! `-dL/dq` of its own lengths; the envelope gradient against central differences of the length
//! (h = 1e-4 m, 500 cases with end points 5.5 to 12 cm from 3 cm objects, lines 1 to 2.7 cm from
//! their centre; `cargo test --release -p arthro-musculo --test wrap_derivative -- --ignored
//! --nocapture`):
//!
//! | wrap | median | 95th percentile | max |
//! |---|---|---|---|
//! | cylinder, one wrap on the path (no tangency iteration) | 7.2e-3 | 9.5e-2 | 4.6e-1 |
//! | cylinder, two or more wraps (0.1 degree tangency) | 5.5e-4 | 1.7e-3 | 2.4e-3 |
//! | ellipsoid, hybrid | 1.3e-2 | 2.3e-1 | 1.2 (a jump of its wrapping plane) |
//!
//! (dimensionless: multiply by the lever arm for a moment-arm error). A check that a moment arm
//! equals `-dL/dq` of the length therefore holds for OpenSim's numbers only as far as this table
//! says; matching OpenSim's moment arms needs this gradient, not a derivative of the length.

mod cylinder;
mod ellipsoid;
mod fan;
mod math;
mod segments;
mod sphere;

pub use cylinder::{CylinderTangency, WrapCylinder};
pub use ellipsoid::WrapEllipsoid;
pub use segments::choose_segment;
pub use sphere::WrapSphere;

use nalgebra::Vector3;

/// Any of OpenSim's wrap surfaces, in its own frame, for a path module that holds wrap objects
/// of several kinds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WrapSurface {
    /// `WrapCylinder`.
    Cylinder(WrapCylinder),
    /// `WrapEllipsoid`.
    Ellipsoid(WrapEllipsoid),
    /// `WrapSphere`.
    Sphere(WrapSphere),
}

impl WrapSurface {
    /// Wrap the segment `p1 -> p2` (wrap frame, m) as OpenSim 4.6 does for a path whose
    /// `PathWrapSet` holds `wraps_on_path` wraps (it settles a cylinder's tangent points only
    /// when there are two or more, see [`CylinderTangency`]). `method` is used by the ellipsoid
    /// only.
    pub fn wrap_line(
        &self,
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        quadrant: Quadrant,
        method: WrapMethod,
        wraps_on_path: usize,
    ) -> WrapResult {
        self.wrap_line_with(
            p1,
            p2,
            quadrant,
            method,
            wraps_on_path,
            WrapOptions::OPENSIM,
        )
    }

    /// [`wrap_line`](Self::wrap_line) with `options`: the display points left out with
    /// [`SurfacePoints::Skip`] (every other number the same), the ellipsoid's fan sampled as
    /// [`WrapOptions::fan`] says.
    pub(crate) fn wrap_line_with(
        &self,
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        quadrant: Quadrant,
        method: WrapMethod,
        wraps_on_path: usize,
        options: WrapOptions,
    ) -> WrapResult {
        match self {
            WrapSurface::Cylinder(c) => {
                let tangency = if wraps_on_path > 1 {
                    CylinderTangency::Iterated
                } else {
                    CylinderTangency::SingleWrap
                };
                c.wrap_line_with(p1, p2, quadrant, tangency, options.points)
            }
            WrapSurface::Ellipsoid(e) => e.wrap_line_with(p1, p2, quadrant, method, options),
            WrapSurface::Sphere(s) => s.wrap_line_with(p1, p2, quadrant, options.points),
        }
    }
}

/// Whether a wrap fills [`WrapPath::surface_points`] (for display) or leaves it empty (a path
/// pass needs only the tangent points and the surface length).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SurfacePoints {
    /// Fill them.
    Keep,
    /// Leave them empty.
    Skip,
}

/// How a wrap is computed beyond OpenSim's own properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WrapOptions {
    /// The display points.
    pub points: SurfacePoints,
    /// The ellipsoid's fan.
    pub fan: FanSampling,
}

impl WrapOptions {
    /// OpenSim's wrap with its display points.
    pub const OPENSIM: WrapOptions = WrapOptions {
        points: SurfacePoints::Keep,
        fan: FanSampling::OpenSim,
    };
}

/// How the ellipsoid's hybrid method samples its chord for the "fan" that chooses the wrapping
/// plane (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FanSampling {
    /// OpenSim's 298 closest points, with OpenSim's numbers (the default).
    #[default]
    OpenSim,
    /// OpenSim's closest points at every `stride`-th sample and wherever OpenSim's own point
    /// may be further than `tolerance` (dimensionless: of the unit vector from the sample) from
    /// the exact one, chiefly near where the chord crosses the plane of the ellipsoid's two
    /// longest semi-axes; the samples skipped in between accounted for by the Euler-Maclaurin
    /// formula. Where a sample needs one of OpenSim's special cases the wrap takes all 298.
    /// Fewer closest points, but not OpenSim's numbers to rounding: `docs/performance.md` gives
    /// the measured time and agreement with OpenSim 4.6 of some settings.
    Subsampled {
        /// Step between the samples taken where the fan is smooth (1: all of them).
        stride: usize,
        /// Largest possible error of OpenSim's unit vectors that may be skipped.
        tolerance: f64,
    },
}

/// What was wrong with a wrap object's or a path wrap's definition.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WrapError {
    /// A radius, length or semi-axis is negative, zero or not finite; give it a positive value in
    /// metres.
    #[error("{what} of the wrap object must be positive and finite, got {value}")]
    InvalidDimension {
        /// Which dimension (`radius`, `length`, `dimensions[1]`...).
        what: &'static str,
        /// The value given (metres).
        value: f64,
    },
    /// The `quadrant` string is none of OpenSim's spellings (`all`, `x`, `+x`, `-x`, ... `-Z`).
    #[error("quadrant '{0}' is not one of all, +x, -x, +y, -y, +z, -z")]
    InvalidQuadrant(String),
    /// The `method` string is none of `hybrid`, `midpoint`, `axial`.
    #[error("wrap method '{0}' is not one of hybrid, midpoint, axial")]
    InvalidMethod(String),
}

/// The half of the wrap object the path may wrap over (OpenSim's `quadrant` property).
///
/// `PosX` means the path may only wrap over the side with `x >= 0` of the wrap object's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Quadrant {
    /// No constraint (OpenSim's `all`, also its default when unassigned).
    #[default]
    All,
    /// `+x`.
    PosX,
    /// `-x`.
    NegX,
    /// `+y`.
    PosY,
    /// `-y`.
    NegY,
    /// `+z`.
    PosZ,
    /// `-z`.
    NegZ,
}

impl Quadrant {
    /// Parse OpenSim's spelling (`all`/`All`/`ALL`, `x`/`+x`/`X`/`+X`, `-x`/`-X`, and so on for
    /// `y`, `z`; `Unassigned` and the empty string mean `all`).
    pub fn parse(s: &str) -> Result<Self, WrapError> {
        Ok(match s.trim() {
            "all" | "All" | "ALL" | "Unassigned" | "" => Quadrant::All,
            "x" | "+x" | "X" | "+X" => Quadrant::PosX,
            "-x" | "-X" => Quadrant::NegX,
            "y" | "+y" | "Y" | "+Y" => Quadrant::PosY,
            "-y" | "-Y" => Quadrant::NegY,
            "z" | "+z" | "Z" | "+Z" => Quadrant::PosZ,
            "-z" | "-Z" => Quadrant::NegZ,
            other => return Err(WrapError::InvalidQuadrant(other.to_string())),
        })
    }

    /// The constrained axis (0, 1, 2 for x, y, z) and sign (+1 or -1), `None` for `All`.
    pub fn axis_sign(self) -> Option<(usize, i32)> {
        match self {
            Quadrant::All => None,
            Quadrant::PosX => Some((0, 1)),
            Quadrant::NegX => Some((0, -1)),
            Quadrant::PosY => Some((1, 1)),
            Quadrant::NegY => Some((1, -1)),
            Quadrant::PosZ => Some((2, 1)),
            Quadrant::NegZ => Some((2, -1)),
        }
    }
}

/// How the ellipsoid chooses its wrapping plane (OpenSim's `PathWrap` `method`; cylinders and
/// spheres ignore it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WrapMethod {
    /// Blend of the axial and fan techniques (OpenSim's default).
    #[default]
    Hybrid,
    /// The closest surface point to the midpoint of the chord through the ellipsoid.
    Midpoint,
    /// The axial ("Frans") technique alone.
    Axial,
}

impl WrapMethod {
    /// Parse OpenSim's spelling (`hybrid`, `midpoint`, `axial`, any case).
    pub fn parse(s: &str) -> Result<Self, WrapError> {
        // OpenSim's own spellings first (called for every wrap of every path pass).
        match s {
            "hybrid" => return Ok(WrapMethod::Hybrid),
            "midpoint" => return Ok(WrapMethod::Midpoint),
            "axial" => return Ok(WrapMethod::Axial),
            _ => {}
        }
        let t = s.trim();
        if t.is_empty() || t.eq_ignore_ascii_case("hybrid") {
            Ok(WrapMethod::Hybrid)
        } else if t.eq_ignore_ascii_case("midpoint") {
            Ok(WrapMethod::Midpoint)
        } else if t.eq_ignore_ascii_case("axial") {
            Ok(WrapMethod::Axial)
        } else {
            Err(WrapError::InvalidMethod(s.to_string()))
        }
    }
}

/// The path points a wrap may act between (OpenSim's `PathWrap` `range`, 1-based; a value below 1
/// means the first point for `start`, the last for `end`). The default `(-1, -1)` is the whole
/// path.
///
/// OpenSim maps the range to the active path points (skipping inactive conditional points from
/// each end), then tries every segment between consecutive points in it: the first segment whose
/// straight line crosses the surface (a [`WrapPath`] with `mandatory`) is taken; otherwise the
/// wrapped segment that lengthens the path least.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WrapRange {
    /// First path point, 1-based (`< 1`: the first point).
    pub start: i32,
    /// Last path point, 1-based (`< 1`: the last point).
    pub end: i32,
}

impl Default for WrapRange {
    fn default() -> Self {
        WrapRange { start: -1, end: -1 }
    }
}

impl WrapRange {
    /// The 0-based, inclusive indices `(first, last)` into a path's `n_points` defined points
    /// (active or not), as OpenSim computes them; `None` if the range holds no segment.
    pub fn point_indices(&self, n_points: usize) -> Option<(usize, usize)> {
        if n_points < 2 {
            return None;
        }
        let first = if self.start < 1 {
            0
        } else {
            self.start as usize - 1
        };
        let last = if self.end < 1 {
            n_points - 1
        } else {
            self.end as usize - 1
        };
        let last = last.min(n_points - 1);
        (first < last).then_some((first, last))
    }
}

/// The outcome of wrapping one straight segment `p1 -> p2` over a wrap object.
#[derive(Debug, Clone, PartialEq)]
pub enum WrapResult {
    /// The straight line stays (it misses the object, or the quadrant forbids the wrap).
    NoWrap,
    /// An end point lies inside the surface; OpenSim keeps the straight line.
    InsideSurface,
    /// The path wraps over the surface.
    Wrapped(WrapPath),
}

impl WrapResult {
    /// The wrap path, if the segment wraps.
    pub fn wrapped(&self) -> Option<&WrapPath> {
        match self {
            WrapResult::Wrapped(w) => Some(w),
            _ => None,
        }
    }
}

/// A wrapped segment: straight from `p1` to `tangent1`, over the surface to `tangent2`, straight
/// to `p2`. Positions in the wrap object's frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct WrapPath {
    /// The straight line `p1 -> p2` itself crosses the surface (OpenSim's `mandatoryWrap`): the
    /// path module must choose this segment over any other in the [`WrapRange`].
    pub mandatory: bool,
    /// Where the path leaves the straight line from `p1` and meets the surface (m).
    pub tangent1: Vector3<f64>,
    /// Where the path leaves the surface towards `p2` (m).
    pub tangent2: Vector3<f64>,
    /// Length of the part on the surface, from `tangent1` to `tangent2` (m).
    pub surface_length: f64,
    /// Points on the surface from `tangent1` to `tangent2` inclusive, for display (m).
    pub surface_points: Vec<Vector3<f64>>,
}

impl WrapPath {
    /// Length of the wrapped segment from `p1` to `p2` (m): both straight parts plus
    /// [`surface_length`](Self::surface_length).
    pub fn total_length(&self, p1: &Vector3<f64>, p2: &Vector3<f64>) -> f64 {
        (p1 - self.tangent1).norm() + self.surface_length + (p2 - self.tangent2).norm()
    }

    /// Change of the path length by the wrap (m): [`total_length`](Self::total_length) minus
    /// the straight distance (OpenSim's `calcPathLengthChange` for one segment).
    pub fn length_change(&self, p1: &Vector3<f64>, p2: &Vector3<f64>) -> f64 {
        self.total_length(p1, p2) - (p2 - p1).norm()
    }

    /// Derivative of [`total_length`](Self::total_length) with respect to `p1` and `p2`
    /// (dimensionless): the unit vectors from `tangent1` towards `p1` and from `tangent2`
    /// towards `p2` (envelope theorem, see the [module docs](self)).
    pub fn length_gradient(
        &self,
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let unit = |v: Vector3<f64>| {
            let n = v.norm();
            if n > 0.0 { v / n } else { Vector3::zeros() }
        };
        (unit(p1 - self.tangent1), unit(p2 - self.tangent2))
    }
}

/// The wrap tests' pseudo-random numbers: Knuth's MMIX linear congruential generator. The
/// tests need only varied, reproducible cases, not randomness in any strong sense, and the same
/// seed always gives the same cases.
#[cfg(test)]
pub(crate) struct TestLcg(u64);

#[cfg(test)]
impl TestLcg {
    /// A generator starting from `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        TestLcg(seed)
    }

    /// The next state (all 64 bits).
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0
    }

    /// The next number in `[0, 1)`: the state's top 53 bits.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrant_accepts_opensims_spellings_and_names_a_wrong_one() {
        for (s, q) in [
            ("all", Quadrant::All),
            ("Unassigned", Quadrant::All),
            ("x", Quadrant::PosX),
            ("+X", Quadrant::PosX),
            ("-x", Quadrant::NegX),
            ("y", Quadrant::PosY),
            ("-Y", Quadrant::NegY),
            ("+z", Quadrant::PosZ),
            ("-z", Quadrant::NegZ),
        ] {
            assert_eq!(Quadrant::parse(s), Ok(q), "{s}");
        }
        assert_eq!(Quadrant::PosY.axis_sign(), Some((1, 1)));
        assert_eq!(Quadrant::NegZ.axis_sign(), Some((2, -1)));
        let err = Quadrant::parse("xy").unwrap_err();
        assert_eq!(err, WrapError::InvalidQuadrant("xy".into()));
        assert!(err.to_string().contains("'xy'"));
    }

    #[test]
    fn method_parses_any_case_and_rejects_others() {
        assert_eq!(WrapMethod::parse("Hybrid"), Ok(WrapMethod::Hybrid));
        assert_eq!(WrapMethod::parse("MIDPOINT"), Ok(WrapMethod::Midpoint));
        assert_eq!(WrapMethod::parse("axial"), Ok(WrapMethod::Axial));
        assert!(matches!(
            WrapMethod::parse("fan"),
            Err(WrapError::InvalidMethod(_))
        ));
    }

    #[test]
    fn range_maps_opensims_one_based_bounds_to_point_indices() {
        assert_eq!(WrapRange::default().point_indices(5), Some((0, 4)));
        assert_eq!(
            WrapRange { start: 2, end: 4 }.point_indices(5),
            Some((1, 3))
        );
        assert_eq!(
            WrapRange { start: 3, end: -1 }.point_indices(5),
            Some((2, 4))
        );
        assert_eq!(
            WrapRange { start: -1, end: 2 }.point_indices(5),
            Some((0, 1))
        );
        // an end beyond the path is clamped; a range without a segment has none
        assert_eq!(
            WrapRange { start: 1, end: 9 }.point_indices(3),
            Some((0, 2))
        );
        assert_eq!(WrapRange { start: 3, end: 3 }.point_indices(5), None);
        assert_eq!(WrapRange::default().point_indices(1), None);
    }

    #[test]
    fn dimensions_must_be_positive_and_finite() {
        assert!(matches!(
            WrapCylinder::new(-0.01, 0.1),
            Err(WrapError::InvalidDimension { what: "radius", .. })
        ));
        assert!(matches!(
            WrapCylinder::new(0.01, f64::NAN),
            Err(WrapError::InvalidDimension { what: "length", .. })
        ));
        assert!(WrapSphere::new(0.0).is_err());
        let err = WrapEllipsoid::new(Vector3::new(0.01, 0.0, 0.02)).unwrap_err();
        assert_eq!(
            err,
            WrapError::InvalidDimension {
                what: "dimensions[1]",
                value: 0.0
            }
        );
    }

    #[test]
    fn surface_dispatch_follows_the_number_of_wraps_on_the_path() {
        let cylinder = WrapCylinder::new(0.03, 0.3).unwrap();
        let surface = WrapSurface::Cylinder(cylinder);
        let (p1, p2) = (
            Vector3::new(-0.08, 0.01, 0.03),
            Vector3::new(0.07, 0.02, -0.04),
        );
        let via = |n| surface.wrap_line(&p1, &p2, Quadrant::All, WrapMethod::Hybrid, n);
        let direct = |t| cylinder.wrap_line(&p1, &p2, Quadrant::All, t);
        assert_eq!(via(1), direct(CylinderTangency::SingleWrap));
        assert_eq!(via(3), direct(CylinderTangency::Iterated));
        assert_ne!(
            via(1),
            via(2),
            "the two settings give different tangent points here"
        );
    }

    #[test]
    fn skipping_the_display_points_changes_no_other_number() {
        let surfaces = [
            WrapSurface::Cylinder(WrapCylinder::new(0.03, 0.3).unwrap()),
            WrapSurface::Ellipsoid(WrapEllipsoid::new(Vector3::new(0.02, 0.035, 0.05)).unwrap()),
            WrapSurface::Sphere(WrapSphere::new(0.03).unwrap()),
        ];
        let quadrants = [
            Quadrant::All,
            Quadrant::PosX,
            Quadrant::NegY,
            Quadrant::PosZ,
        ];
        let mut rng = TestLcg::new(0x9e37_79b9_7f4a_7c15u64);
        let mut next = || rng.next_f64() - 0.5;
        let mut wrapped = 0;
        for k in 0..600 {
            let p1 = Vector3::new(next(), next(), next()) * 0.2;
            let p2 = Vector3::new(next(), next(), next()) * 0.2;
            let surface = surfaces[k % 3];
            let (q, n) = (quadrants[k / 3 % 4], 1 + k / 12 % 2);
            let keep = surface.wrap_line(&p1, &p2, q, WrapMethod::Hybrid, n);
            let options = WrapOptions {
                points: SurfacePoints::Skip,
                fan: FanSampling::OpenSim,
            };
            let skip = surface.wrap_line_with(&p1, &p2, q, WrapMethod::Hybrid, n, options);
            match (&keep, &skip) {
                (WrapResult::Wrapped(a), WrapResult::Wrapped(b)) => {
                    wrapped += 1;
                    assert!(b.surface_points.is_empty() && !a.surface_points.is_empty());
                    let bits = |v: &Vector3<f64>| v.map(f64::to_bits);
                    assert_eq!(bits(&a.tangent1), bits(&b.tangent1));
                    assert_eq!(bits(&a.tangent2), bits(&b.tangent2));
                    assert_eq!(a.surface_length.to_bits(), b.surface_length.to_bits());
                    assert_eq!(a.mandatory, b.mandatory);
                }
                _ => assert_eq!(keep, skip),
            }
        }
        assert!(wrapped > 100, "{wrapped} of 600 cases wrap");
    }

    #[test]
    fn length_gradient_is_the_unit_vectors_from_the_tangent_points() {
        let path = WrapPath {
            mandatory: true,
            tangent1: Vector3::new(0.0, 1.0, 0.0),
            tangent2: Vector3::new(1.0, 0.0, 0.0),
            surface_length: 1.5,
            surface_points: vec![],
        };
        let (p1, p2) = (Vector3::new(0.0, 1.0, 2.0), Vector3::new(4.0, 0.0, 0.0));
        let (g1, g2) = path.length_gradient(&p1, &p2);
        assert_eq!((g1, g2), (Vector3::z(), Vector3::x()));
        assert_eq!(path.total_length(&p1, &p2), 2.0 + 1.5 + 3.0);
        assert_eq!(path.length_change(&p1, &p2), 6.5 - (p2 - p1).norm());
    }
}
