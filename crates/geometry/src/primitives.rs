//! Closed-form test surfaces as triangle meshes: plane patch, sphere cap, cylinder patch.
//!
//! These are the surfaces of the classical elastic-foundation closed forms (sphere on a layer,
//! cylinder on a layer), meshed at a target element size `h` (mm) so that contact code can be
//! verified against them.
//!
//! # Discretisation
//!
//! - **Plane patch:** a structured grid of `nu x nv` square-ish cells with
//!   `nu = ceil(2 a / h)`, `nv = ceil(2 b / h)` (half-extents `a`, `b`), every cell split into two
//!   right triangles with the diagonal alternating in a checkerboard (no directional bias).
//!   Cell sides are `<= h`; all vertices lie exactly on the plane.
//! - **Sphere cap:** rings of constant polar angle `theta_i = i alpha / nr`,
//!   `nr = ceil(R alpha / h)`, ring `i` holding `m_i = max(3, ceil(2 pi R sin(theta_i) / h))`
//!   equally spaced vertices (alternate rings staggered by half a step), one vertex at the pole,
//!   neighbouring rings zipped by increasing azimuth. Both the meridional and the azimuthal
//!   spacing are `<= h`, so triangles are close to equilateral and uniform over the cap (unlike a
//!   projected planar grid, which stretches towards the rim). All vertices lie exactly on the
//!   sphere; the flat facets make the meshed area smaller than `2 pi R^2 (1 - cos alpha)` by a
//!   relative amount of order `(h / R)^2`.
//! - **Cylinder patch:** a structured grid in (azimuth, axial position) with
//!   `n_phi = ceil(R span / h)` and `n_s = ceil(L / h)` cells, checkerboard diagonals as for the
//!   plane; a full `2 pi` span closes the seam (no duplicate vertices). All vertices lie exactly
//!   on the cylinder; the faceted area is `L n_phi 2 R sin(span / (2 n_phi))`.
//!
//! In-plane reference directions: where a surface needs a direction perpendicular to a given
//! normal or axis `n` and none is given, it is the projection of the global `x` axis onto the
//! plane normal to `n` if `|n . x| < 0.9`, otherwise the projection of the global `y` axis.
//!
//! The winding gives the normal (right-hand rule, see [`TriMesh`]).

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};

use crate::error::GeometryError;
use crate::mesh::TriMesh;

/// Which way the triangle normals of a curved surface point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Facing {
    /// Away from the centre (sphere) or the axis (cylinder): a convex indenter.
    #[default]
    Outward,
    /// Towards the centre or the axis: a concave (dished) surface seen from inside.
    Inward,
}

/// A rectangular plane patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanePatch {
    /// Centre of the patch (mm).
    pub centre: Point3<f64>,
    /// Normal of the patch (any length > 0; normalised). The triangles' winding normal.
    pub normal: Vector3<f64>,
    /// Half-extents `[a, b]` (mm) along the in-plane directions `u` and `v = n x u`, where `u`
    /// is the reference direction of the module docs (for `normal = z`: `u = x`, `v = y`).
    pub half_extents: [f64; 2],
}

/// How large a sphere cap is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CapSize {
    /// Polar half-angle `alpha` of the cap (radians, `0 < alpha < pi`).
    HalfAngle(f64),
    /// Radius of the cap's rim measured in the plane normal to the pole, `R sin(alpha)` (mm,
    /// `0 < r <= R`; the cap is then at most a hemisphere).
    PlanarRadius(f64),
}

/// A spherical cap: the points of the sphere within a polar angle of the pole direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereCap {
    /// Centre of the sphere (mm).
    pub centre: Point3<f64>,
    /// Radius of the sphere (mm).
    pub radius: f64,
    /// Direction from the centre to the pole of the cap (any length > 0). For an indenter
    /// resting on a layer below it, `-z`.
    pub pole: Vector3<f64>,
    /// Extent of the cap.
    pub size: CapSize,
}

/// A patch of a circular cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderPatch {
    /// Point on the axis at the middle of the patch (mm).
    pub centre: Point3<f64>,
    /// Axis direction (any length > 0).
    pub axis: Vector3<f64>,
    /// Direction from the axis to the middle of the angular span (projected onto the plane
    /// normal to the axis; must not be parallel to it). For an indenter on a layer below, `-z`.
    pub reference: Vector3<f64>,
    /// Radius (mm).
    pub radius: f64,
    /// Length along the axis (mm), centred on `centre`.
    pub length: f64,
    /// Angular span (radians, `0 < span <= 2 pi`), centred on `reference`.
    pub span: f64,
}

/// Largest number of triangles a primitive will generate (guards against a tiny element size).
pub const MAX_TRIANGLES: usize = 20_000_000;

/// Meshes a plane patch at element size `element_size` (mm). See the module docs.
pub fn plane_patch(spec: &PlanePatch, element_size: f64) -> Result<TriMesh, GeometryError> {
    positive("element_size", element_size)?;
    let [a, b] = spec.half_extents;
    positive("half_extents[0]", a)?;
    positive("half_extents[1]", b)?;
    let n = unit("normal", spec.normal)?;
    let u = reference_perpendicular(&n);
    let v = n.cross(&u);
    let nu = cells("half_extents[0]", 2.0 * a, element_size)?;
    let nv = cells("half_extents[1]", 2.0 * b, element_size)?;
    guard(2 * nu * nv)?;
    let mut vertices = Vec::with_capacity((nu + 1) * (nv + 1));
    for j in 0..=nv {
        let t = -b + 2.0 * b * j as f64 / nv as f64;
        for i in 0..=nu {
            let s = -a + 2.0 * a * i as f64 / nu as f64;
            vertices.push(spec.centre + u * s + v * t);
        }
    }
    TriMesh::new(vertices, grid_triangles(nu, nv, false))
}

/// Meshes a sphere cap at element size `element_size` (mm) with normals facing `facing`.
/// See the module docs for the ring discretisation.
pub fn sphere_cap(
    spec: &SphereCap,
    element_size: f64,
    facing: Facing,
) -> Result<TriMesh, GeometryError> {
    positive("element_size", element_size)?;
    positive("radius", spec.radius)?;
    let r = spec.radius;
    let alpha = match spec.size {
        CapSize::HalfAngle(a) => {
            if !(a > 0.0 && a < PI) {
                return Err(GeometryError::param(
                    "size",
                    format!("half-angle {a} rad is outside (0, pi)"),
                ));
            }
            a
        }
        CapSize::PlanarRadius(p) => {
            if !(p > 0.0 && p <= r) {
                return Err(GeometryError::param(
                    "size",
                    format!("planar radius {p} mm is outside (0, radius = {r} mm]"),
                ));
            }
            (p / r).asin()
        }
    };
    let k = unit("pole", spec.pole)?;
    let e1 = reference_perpendicular(&k);
    let e2 = k.cross(&e1);
    let nr = cells("size", r * alpha, element_size)?;
    let ring_count = |i: usize| -> Result<usize, GeometryError> {
        let theta = alpha * i as f64 / nr as f64;
        Ok(cells("size", 2.0 * PI * r * theta.sin(), element_size)?.max(3))
    };
    let mut total = 0usize;
    for i in 1..=nr {
        total += ring_count(i)?;
        guard(2 * total)?;
    }
    let point = |theta: f64, phi: f64| {
        spec.centre + (e1 * phi.cos() + e2 * phi.sin()) * (r * theta.sin()) + k * (r * theta.cos())
    };
    let mut vertices = vec![spec.centre + k * r];
    let mut triangles = Vec::with_capacity(2 * total);
    // (first vertex index, count, azimuth offset as a fraction of a step) of the previous ring
    let mut prev: Option<(usize, usize, f64)> = None;
    for i in 1..=nr {
        let theta = alpha * i as f64 / nr as f64;
        let m = ring_count(i)?;
        let offset = if i % 2 == 0 { 0.5 } else { 0.0 };
        let first = vertices.len();
        for j in 0..m {
            vertices.push(point(theta, 2.0 * PI * (j as f64 + offset) / m as f64));
        }
        match prev {
            None => {
                for j in 0..m {
                    triangles.push([0, idx(first + j), idx(first + (j + 1) % m)]);
                }
            }
            Some((pf, pm, poff)) => zip_rings((pf, pm, poff), (first, m, offset), &mut triangles),
        }
        prev = Some((first, m, offset));
    }
    let mut mesh = TriMesh::new(vertices, triangles)?;
    if facing == Facing::Inward {
        mesh.flip();
    }
    Ok(mesh)
}

/// Meshes a cylinder patch at element size `element_size` (mm) with normals facing `facing`.
/// See the module docs.
pub fn cylinder_patch(
    spec: &CylinderPatch,
    element_size: f64,
    facing: Facing,
) -> Result<TriMesh, GeometryError> {
    positive("element_size", element_size)?;
    positive("radius", spec.radius)?;
    positive("length", spec.length)?;
    if !(spec.span > 0.0 && spec.span <= 2.0 * PI + 1e-12) {
        return Err(GeometryError::param(
            "span",
            format!("angular span {} rad is outside (0, 2 pi]", spec.span),
        ));
    }
    let axis = unit("axis", spec.axis)?;
    let along = spec.reference - axis * axis.dot(&spec.reference);
    if along.norm() < 1e-9 * spec.reference.norm().max(1e-300) || !along.norm().is_finite() {
        return Err(GeometryError::param(
            "reference",
            "must be finite and not parallel to the axis",
        ));
    }
    let e1 = along.normalize();
    let e2 = axis.cross(&e1);
    let closed = (spec.span - 2.0 * PI).abs() < 1e-12;
    let span = if closed { 2.0 * PI } else { spec.span };
    let (r, len) = (spec.radius, spec.length);
    let nphi = cells("span", r * span, element_size)?.max(if closed { 3 } else { 1 });
    let ns = cells("length", len, element_size)?;
    guard(2 * nphi * ns)?;
    let columns = if closed { nphi } else { nphi + 1 };
    let mut vertices = Vec::with_capacity(columns * (ns + 1));
    for j in 0..=ns {
        let s = -0.5 * len + len * j as f64 / ns as f64;
        for i in 0..columns {
            let phi = -0.5 * span + span * i as f64 / nphi as f64;
            vertices.push(spec.centre + axis * s + (e1 * phi.cos() + e2 * phi.sin()) * r);
        }
    }
    // (phi, s) = (u, v): d/dphi x d/ds points away from the axis, so the grid winding is outward.
    let mut mesh = TriMesh::new(vertices, grid_triangles(nphi, ns, closed))?;
    if facing == Facing::Inward {
        mesh.flip();
    }
    Ok(mesh)
}

/// The in-plane reference direction for a unit normal `n` (see the module docs).
pub(crate) fn reference_perpendicular(n: &Vector3<f64>) -> Vector3<f64> {
    let g = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (g - n * n.dot(&g)).normalize()
}

/// Triangles of a structured grid of `nu x nv` cells, vertex `(i, j)` at `j * columns + i`,
/// counter-clockwise in (u, v); `wrap` closes the grid in u (columns = nu instead of nu + 1).
pub(crate) fn grid_triangles(nu: usize, nv: usize, wrap: bool) -> Vec<[u32; 3]> {
    let columns = if wrap { nu } else { nu + 1 };
    let id = |i: usize, j: usize| idx(j * columns + if wrap { i % nu } else { i });
    let mut t = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let (p00, p10, p01, p11) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                t.push([p00, p10, p11]);
                t.push([p00, p11, p01]);
            } else {
                t.push([p00, p10, p01]);
                t.push([p10, p11, p01]);
            }
        }
    }
    t
}

/// Zips two closed rings by increasing azimuth. `inner` and `outer` are
/// `(first index, count, offset in steps)`; triangles are counter-clockwise in (theta, phi).
pub(crate) fn zip_rings(
    inner: (usize, usize, f64),
    outer: (usize, usize, f64),
    out: &mut Vec<[u32; 3]>,
) {
    let (fa, ma, oa) = inner;
    let (fb, mb, ob) = outer;
    let angle_a = |j: usize| (j as f64 + oa) / ma as f64;
    let angle_b = |k: usize| (k as f64 + ob) / mb as f64;
    let (mut j, mut k) = (0usize, 0usize);
    while j < ma || k < mb {
        let advance_inner = k >= mb || (j < ma && angle_a(j + 1) < angle_b(k + 1));
        let a = idx(fa + j % ma);
        let b = idx(fb + k % mb);
        if advance_inner {
            out.push([a, b, idx(fa + (j + 1) % ma)]);
            j += 1;
        } else {
            out.push([a, b, idx(fb + (k + 1) % mb)]);
            k += 1;
        }
    }
}

fn idx(i: usize) -> u32 {
    // The triangle-count guard keeps every index far below u32::MAX.
    i as u32
}

fn positive(name: &'static str, v: f64) -> Result<(), GeometryError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::param(
            name,
            format!("{v} must be finite and > 0"),
        ))
    }
}

fn unit(name: &'static str, v: Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
    let n = v.norm();
    if n > 0.0 && n.is_finite() {
        Ok(v / n)
    } else {
        Err(GeometryError::param(
            name,
            format!("direction {v:?} must be finite and non-zero"),
        ))
    }
}

/// Number of cells of size at most `h` covering `extent` (at least 1).
fn cells(name: &'static str, extent: f64, h: f64) -> Result<usize, GeometryError> {
    let n = (extent / h).ceil();
    if !(n.is_finite() && n < MAX_TRIANGLES as f64) {
        return Err(GeometryError::param(
            name,
            format!("{extent} mm at element size {h} mm needs too many elements"),
        ));
    }
    Ok((n as usize).max(1))
}

fn guard(triangles: usize) -> Result<(), GeometryError> {
    if triangles > MAX_TRIANGLES {
        Err(GeometryError::param(
            "element_size",
            format!("would generate {triangles} triangles, more than {MAX_TRIANGLES}"),
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
#[path = "primitives_tests.rs"]
mod tests;
