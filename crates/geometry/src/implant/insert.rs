//! The tibial insert's bearing surface: two dished compartments over a flat backside.
//!
//! Each dish (centred at `x_k = -+s/2`, lowest point at `(x_k, 0, 0)`) is the inside of a
//! torus with sagittal radius `R_s` and frontal radius `R_fr`, written as a height field over
//! the plan-view rectangle `|x - x_k| <= w/2`, `-l_p <= y <= l_a`:
//!
//! ```text
//! rho(dx)  = R_s - R_fr + sqrt(R_fr^2 - dx^2)         (R_s when the dish is flat frontally)
//! z(x, y)  = R_s - sqrt(rho(dx)^2 - y^2) + lip(y),    dx = x - x_k
//! ```
//!
//! which is the same swept-circle construction as the femur (see [`super::femur`]): a frontal
//! circle of radius `R_fr` tangent to the sagittal circle of radius `R_s`; for `R_fr = R_s` it is
//! a sphere. The optional posterior lip adds `lip(y) = H ((y_0 - y) / L)^2` for
//! `y < y_0 = -l_p + L` (zero elsewhere; value and slope continuous at `y_0`), rising by `H` at
//! the posterior edge.
//!
//! The backside is the plane `z = -t0`, `t0` the polyethylene thickness under the dish lowest
//! points; the thickness under a triangle is the distance from its centroid down to that plane,
//! `z_c + t0` (the shortest distance to a flat backing).
//!
//! Meshing: a structured plan-view grid with spacing at most `h` (so element sizes are plan-view
//! sizes; the dish slopes make the 3D edges longer by `1 / cos(slope)`), the lines `x = x_k`
//! and `y = 0` always grid lines, so each dish lowest point is a vertex; checkerboard diagonals;
//! normals up (+z component positive).

use serde::{Deserialize, Serialize};

use nalgebra::Point3;

use super::Compartment;
use crate::error::GeometryError;
use crate::mesh::TriMesh;
use crate::primitives::grid_triangles;

/// A raised posterior rim of the dish.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PosteriorLip {
    /// Extra height `H` at the posterior edge (mm).
    pub height_mm: f64,
    /// AP length `L` over which it rises, from the posterior edge forward (mm).
    pub length_mm: f64,
}

/// Parameters of the insert (millimetres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InsertParams {
    /// Sagittal radius `R_s` of each dish (mm).
    pub sagittal_radius_mm: f64,
    /// Frontal radius `R_fr` of each dish (mm); `None` for flat frontally.
    pub frontal_radius_mm: Option<f64>,
    /// Medio-lateral width `w` of each dish's bearing surface (mm).
    pub width_mm: f64,
    /// Extent `l_a` anterior of the lowest point (mm).
    pub anterior_mm: f64,
    /// Extent `l_p` posterior of the lowest point (mm).
    pub posterior_mm: f64,
    /// Polyethylene thickness `t0` under the dish lowest points (mm).
    pub thickness_mm: f64,
    /// Optional posterior lip.
    pub posterior_lip: Option<PosteriorLip>,
    /// Target (plan-view) element size (mm).
    pub element_size_mm: f64,
}

impl InsertParams {
    /// Checks ranges and that the height field is defined over the whole footprint.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let mut checks = vec![
            ("insert.sagittal_radius_mm", self.sagittal_radius_mm),
            ("insert.width_mm", self.width_mm),
            ("insert.anterior_mm", self.anterior_mm),
            ("insert.posterior_mm", self.posterior_mm),
            ("insert.thickness_mm", self.thickness_mm),
            ("insert.element_size_mm", self.element_size_mm),
        ];
        if let Some(r) = self.frontal_radius_mm {
            checks.push(("insert.frontal_radius_mm", r));
        }
        if let Some(lip) = self.posterior_lip {
            checks.push(("insert.posterior_lip.height_mm", lip.height_mm));
            checks.push(("insert.posterior_lip.length_mm", lip.length_mm));
            if lip.length_mm > self.posterior_mm {
                return Err(GeometryError::param(
                    "insert.posterior_lip.length_mm",
                    "must not exceed the posterior extent",
                ));
            }
        }
        super::check_element_size("insert.element_size_mm", self.element_size_mm)?;
        for (name, v) in checks {
            if !(v > 0.0 && v.is_finite()) {
                return Err(GeometryError::param(
                    name,
                    format!("{v} must be finite and > 0"),
                ));
            }
        }
        if let Some(r) = self.frontal_radius_mm
            && 2.0 * r <= self.width_mm
        {
            return Err(GeometryError::param(
                "insert.frontal_radius_mm",
                "must exceed half the dish width",
            ));
        }
        let rho = self.rho(0.5 * self.width_mm);
        if rho <= self.anterior_mm.max(self.posterior_mm) {
            return Err(GeometryError::param(
                "insert.sagittal_radius_mm",
                format!("the dish is undefined at its corners (effective radius {rho} mm)"),
            ));
        }
        Ok(())
    }

    /// `rho(dx)`: the sagittal radius of the dish at medio-lateral offset `dx` (mm).
    fn rho(&self, dx: f64) -> f64 {
        let rs = self.sagittal_radius_mm;
        match self.frontal_radius_mm {
            // R_fr - sqrt(R_fr^2 - dx^2) rewritten without cancellation (exactly 0 at dx = 0).
            Some(rf) => rs - dx * dx / (rf + (rf * rf - dx * dx).sqrt()),
            None => rs,
        }
    }

    /// Height of the bearing surface (mm) at `dx = x - x_k`, `y` (mm) in the tibial frame;
    /// `NaN` outside the domain where the torus is defined.
    pub fn height(&self, dx: f64, y: f64) -> f64 {
        let rho = self.rho(dx);
        let mut z = self.sagittal_radius_mm - (rho * rho - y * y).sqrt();
        if let Some(lip) = self.posterior_lip {
            let y0 = -self.posterior_mm + lip.length_mm;
            if y < y0 {
                z += lip.height_mm * ((y0 - y) / lip.length_mm).powi(2);
            }
        }
        z
    }
}

/// Grid nodes from `a` to `b` through 0 (a < 0 < b), spacing at most `h`.
fn nodes_through_zero(a: f64, b: f64, h: f64) -> Vec<f64> {
    let na = ((-a / h).ceil() as usize).max(1);
    let nb = ((b / h).ceil() as usize).max(1);
    let mut v: Vec<f64> = (0..na).map(|i| a - a * i as f64 / na as f64).collect();
    v.extend((0..=nb).map(|i| b * i as f64 / nb as f64));
    v
}

/// Meshes both dishes (medial then lateral) in the tibial frame.
pub(crate) fn mesh(
    p: &InsertParams,
    spacing: f64,
) -> Result<(TriMesh, Vec<Compartment>), GeometryError> {
    let h = p.element_size_mm;
    let half = 0.5 * p.width_mm;
    // Check the size before allocating: two dishes of 2 nu nv triangles.
    let (nu, nv) = (
        2.0 * (half / h).ceil(),
        (p.posterior_mm / h).ceil() + (p.anterior_mm / h).ceil(),
    );
    if 4.0 * nu * nv > crate::primitives::MAX_TRIANGLES as f64 {
        return Err(GeometryError::param(
            "insert.element_size_mm",
            format!("{h} mm would generate {} triangles", 4.0 * nu * nv),
        ));
    }
    let xs = nodes_through_zero(-half, half, h);
    let ys = nodes_through_zero(-p.posterior_mm, p.anterior_mm, h);
    let (nu, nv) = (xs.len() - 1, ys.len() - 1);
    // u = x, v = y: counter-clockwise in plan view, so normals have a positive z component.
    let grid = grid_triangles(nu, nv, false);
    let mut vertices = Vec::with_capacity(2 * xs.len() * ys.len());
    let mut triangles = Vec::with_capacity(2 * grid.len());
    let mut tags = Vec::with_capacity(2 * grid.len());
    for comp in Compartment::BOTH {
        let base = vertices.len() as u32;
        let x_k = 0.5 * spacing * comp.sign();
        for &y in &ys {
            for &dx in &xs {
                vertices.push(Point3::new(x_k + dx, y, p.height(dx, y)));
            }
        }
        triangles.extend(grid.iter().map(|t| t.map(|i| i + base)));
        tags.extend(std::iter::repeat_n(comp, grid.len()));
    }
    Ok((TriMesh::new(vertices, triangles)?, tags))
}

/// Thickness under every triangle: centroid height above the backside `z = -t0` (mm).
pub(crate) fn thickness(p: &InsertParams, mesh: &TriMesh) -> Vec<f64> {
    (0..mesh.len())
        .map(|t| mesh.centroid(t).z + p.thickness_mm)
        .collect()
}
