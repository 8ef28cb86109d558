//! A dome patellar button: an all-UHMWPE button with a spherical articulating dome on a short
//! cylindrical rim and a flat back (the back is cemented to the resected patella).
//!
//! # Frame
//!
//! Millimetres. The origin is the centre of the flat back; `+z` is the button axis, from the
//! back toward the dome apex (the direction the articulating surface faces: toward the femoral
//! component once placed); `x` and `y` lie in the back plane (the button is axisymmetric, so
//! their azimuth carries no meaning). With `r = D / 2` the button radius, `R` the dome's
//! spherical radius (`R >= r`) and `T` the total thickness:
//!
//! ```text
//! dome height        h = R - sqrt(R^2 - r^2)
//! sphere centre      (0, 0, T - R)
//! apex               (0, 0, T)
//! rim (dome edge)    the circle of radius r at z = T - h
//! cylindrical wall   radius r, from z = 0 to z = T - h   (requires T > h)
//! back               the disc of radius r at z = 0
//! ```
//!
//! # Mesh
//!
//! One closed, consistently wound surface of revolution, normals outward. The profile runs from
//! the apex down the dome (polar angles `theta_i = i alpha / n_d`, `alpha = asin(r / R)`,
//! `n_d = ceil(R alpha / h_e)`), down the wall (`n_w = ceil((T - h) / h_e)` steps) and in along
//! the back (`n_b = ceil(r / h_e)` steps) to the centre of the back. Every profile point but the
//! two poles is a ring of `max(3, ceil(2 pi rho / h_e))` equally spaced vertices (`rho` its
//! radius; alternate rings staggered by half a step), and neighbouring rings are zipped by
//! increasing azimuth, as the sphere caps of [`crate::primitives`]. Dome vertices lie exactly on
//! the sphere, wall vertices on the cylinder, back vertices on the plane; the facets make the
//! meshed area and volume smaller than the closed forms by a relative amount of order
//! `(h_e / r)^2` (the button is convex and every vertex is on its surface).
//!
//! [`PatellarButton::dome`] is the articulating dome alone (an open surface, normals outward),
//! the contact surface a `Smith2018ContactMesh` or a contact model needs; [`PatellarButton::mesh`]
//! is the whole closed button.

use std::f64::consts::PI;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::GeometryError;
use crate::mesh::TriMesh;
use crate::primitives::{MAX_TRIANGLES, zip_rings};

/// Parameters of a dome patellar button (millimetres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PatellarButtonParams {
    /// Button diameter `D` at the back and at the dome's rim (mm).
    pub diameter_mm: f64,
    /// Spherical radius `R` of the dome (mm), at least `D / 2`.
    pub dome_radius_mm: f64,
    /// Total thickness `T` from the flat back to the dome apex (mm); more than the dome height.
    pub thickness_mm: f64,
    /// Target element size `h_e` (mm): the largest meridional and azimuthal vertex spacing.
    pub element_size_mm: f64,
}

impl Default for PatellarButtonParams {
    /// [`PatellarButtonParams::typical`].
    fn default() -> Self {
        Self::typical()
    }
}

impl PatellarButtonParams {
    /// A typical dome button, **our choice** within the sizes commercial all-polyethylene dome
    /// buttons come in: 35 mm diameter, 25 mm dome radius (dome height 7.15 mm), 9 mm total
    /// thickness (1.85 mm of cylindrical rim), 1 mm elements.
    pub fn typical() -> Self {
        Self {
            diameter_mm: 35.0,
            dome_radius_mm: 25.0,
            thickness_mm: 9.0,
            element_size_mm: 1.0,
        }
    }

    /// The button radius `r = D / 2` (mm).
    pub fn radius_mm(&self) -> f64 {
        0.5 * self.diameter_mm
    }

    /// The dome height `h = R - sqrt(R^2 - r^2)` (mm), written without cancellation as
    /// `r^2 / (R + sqrt(R^2 - r^2))`.
    pub fn dome_height_mm(&self) -> f64 {
        let (r, big) = (self.radius_mm(), self.dome_radius_mm);
        r * r / (big + (big * big - r * r).sqrt())
    }

    /// The height of the cylindrical rim between the back and the dome's edge, `T - h` (mm).
    pub fn rim_height_mm(&self) -> f64 {
        self.thickness_mm - self.dome_height_mm()
    }

    /// The dome's polar half-angle `alpha = asin(r / R)` (rad).
    pub fn dome_half_angle(&self) -> f64 {
        (self.radius_mm() / self.dome_radius_mm).asin()
    }

    /// The centre of the dome's sphere, `(0, 0, T - R)` (mm, button frame).
    pub fn sphere_centre(&self) -> Point3<f64> {
        Point3::new(0.0, 0.0, self.thickness_mm - self.dome_radius_mm)
    }

    /// The enclosed volume of the exact solid (mm^3): cylinder `pi r^2 (T - h)` plus the
    /// spherical cap `pi h^2 (3 R - h) / 3`.
    pub fn volume_mm3(&self) -> f64 {
        let (r, h, big) = (self.radius_mm(), self.dome_height_mm(), self.dome_radius_mm);
        PI * r * r * self.rim_height_mm() + PI * h * h * (3.0 * big - h) / 3.0
    }

    /// The exact surface area (mm^2): cap `2 pi R h`, wall `2 pi r (T - h)`, back `pi r^2`.
    pub fn surface_area_mm2(&self) -> f64 {
        let (r, h, big) = (self.radius_mm(), self.dome_height_mm(), self.dome_radius_mm);
        2.0 * PI * big * h + 2.0 * PI * r * self.rim_height_mm() + PI * r * r
    }

    /// The exact area of the articulating dome, `2 pi R h` (mm^2).
    pub fn dome_area_mm2(&self) -> f64 {
        2.0 * PI * self.dome_radius_mm * self.dome_height_mm()
    }

    /// Checks the ranges: every size finite and positive, `R >= r`, `T > h`, and the element size
    /// at most [`super::MAX_ELEMENT_SIZE_MM`].
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (name, v) in [
            ("patella.diameter_mm", self.diameter_mm),
            ("patella.dome_radius_mm", self.dome_radius_mm),
            ("patella.thickness_mm", self.thickness_mm),
            ("patella.element_size_mm", self.element_size_mm),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(GeometryError::param(
                    name,
                    format!("{v} must be finite and > 0"),
                ));
            }
        }
        super::check_element_size("patella.element_size_mm", self.element_size_mm)?;
        if self.dome_radius_mm < self.radius_mm() {
            return Err(GeometryError::param(
                "patella.dome_radius_mm",
                format!(
                    "{} mm is smaller than the button radius {} mm (the dome would be more than a hemisphere)",
                    self.dome_radius_mm,
                    self.radius_mm()
                ),
            ));
        }
        if self.rim_height_mm() <= 0.0 {
            return Err(GeometryError::param(
                "patella.thickness_mm",
                format!(
                    "{} mm does not exceed the dome height {:.3} mm",
                    self.thickness_mm,
                    self.dome_height_mm()
                ),
            ));
        }
        Ok(())
    }
}

/// A meshed dome patellar button (see the module docs for its frame and mesh).
#[derive(Debug, Clone)]
pub struct PatellarButton {
    params: PatellarButtonParams,
    mesh: TriMesh,
    dome: TriMesh,
}

impl PatellarButton {
    /// Meshes a button from its parameters (validated first).
    pub fn build(params: PatellarButtonParams) -> Result<Self, GeometryError> {
        params.validate()?;
        let (mesh, dome) = mesh(&params)?;
        Ok(Self { params, mesh, dome })
    }

    /// The parameters.
    pub fn params(&self) -> &PatellarButtonParams {
        &self.params
    }

    /// The closed button (dome, rim and back) in the button frame (mm), normals outward.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The articulating dome alone in the button frame (mm), normals outward (toward `+z`):
    /// the open contact surface.
    pub fn dome(&self) -> &TriMesh {
        &self.dome
    }
}

/// A profile point of the surface of revolution: radius `rho` and height `z` (mm).
#[derive(Clone, Copy)]
struct ProfilePoint {
    rho: f64,
    z: f64,
}

/// The closed button and its dome.
fn mesh(p: &PatellarButtonParams) -> Result<(TriMesh, TriMesh), GeometryError> {
    let he = p.element_size_mm;
    let (r, big, t) = (p.radius_mm(), p.dome_radius_mm, p.thickness_mm);
    let alpha = p.dome_half_angle();
    let steps = |extent: f64| ((extent / he).ceil() as usize).max(1);
    let (nd, nw, nb) = (steps(big * alpha), steps(p.rim_height_mm()), steps(r));
    // Profile from the apex (excluded: a pole) to the centre of the back (excluded).
    let centre_z = t - big;
    let mut profile = Vec::with_capacity(nd + nw + nb);
    for i in 1..=nd {
        let theta = alpha * i as f64 / nd as f64;
        profile.push(ProfilePoint {
            rho: big * theta.sin(),
            z: centre_z + big * theta.cos(),
        });
    }
    // The rim ring is the last dome ring: exactly radius r at z = T - h (set, not recomputed).
    let rim_z = p.rim_height_mm();
    if let Some(last) = profile.last_mut() {
        *last = ProfilePoint { rho: r, z: rim_z };
    }
    for i in 1..=nw {
        profile.push(ProfilePoint {
            rho: r,
            z: rim_z * (1.0 - i as f64 / nw as f64),
        });
    }
    for i in 1..nb {
        profile.push(ProfilePoint {
            rho: r * (1.0 - i as f64 / nb as f64),
            z: 0.0,
        });
    }
    let ring_count = |rho: f64| ((2.0 * PI * rho / he).ceil() as usize).max(3);
    let total: usize = profile.iter().map(|q| ring_count(q.rho)).sum();
    if 2 * total + 8 > MAX_TRIANGLES {
        return Err(GeometryError::param(
            "patella.element_size_mm",
            format!("{he} mm would generate about {} triangles", 2 * total),
        ));
    }
    let mut vertices = vec![Point3::new(0.0, 0.0, t)];
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(2 * total);
    let mut dome_triangles = 0;
    let mut prev: Option<(usize, usize, f64)> = None;
    for (i, q) in profile.iter().enumerate() {
        let m = ring_count(q.rho);
        let offset = if i % 2 == 1 { 0.5 } else { 0.0 };
        let first = vertices.len();
        for j in 0..m {
            let phi = 2.0 * PI * (j as f64 + offset) / m as f64;
            vertices.push(Point3::new(q.rho * phi.cos(), q.rho * phi.sin(), q.z));
        }
        match prev {
            None => {
                for j in 0..m {
                    triangles.push([0, (first + j) as u32, (first + (j + 1) % m) as u32]);
                }
            }
            Some(ring) => zip_rings(ring, (first, m, offset), &mut triangles),
        }
        prev = Some((first, m, offset));
        if i + 1 == nd {
            dome_triangles = triangles.len();
        }
    }
    // The centre of the back closes the last ring, wound the other way round.
    let back = vertices.len() as u32;
    vertices.push(Point3::origin());
    if let Some((first, m, _)) = prev {
        for j in 0..m {
            triangles.push([back, (first + (j + 1) % m) as u32, (first + j) as u32]);
        }
    }
    // The dome's vertices are the apex and the first nd rings: the leading block.
    let dome_vertex_count = 1 + profile[..nd]
        .iter()
        .map(|q| ring_count(q.rho))
        .sum::<usize>();
    let dome = TriMesh::new(
        vertices[..dome_vertex_count].to_vec(),
        triangles[..dome_triangles].to_vec(),
    )?;
    Ok((TriMesh::new(vertices, triangles)?, dome))
}

#[cfg(test)]
#[path = "patella_tests.rs"]
mod tests;
