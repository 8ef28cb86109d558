//! The femoral component's condylar contact surface.
//!
//! Each condyle (centred at `x_k = -+s/2`) is a sagittal **J-curve** swept by a frontal circle.
//! The J-curve, in the plane `x = x_k` of the femoral frame, is made of two tangent circular arcs
//! parametrised by the angle `theta` from the distal direction (`theta > 0` posterior):
//!
//! ```text
//! d(theta) = (0, -sin theta, -cos theta)                         outward unit normal
//! C(theta) = c_d + R_d d(theta)                 theta_min <= theta <= theta_t   (distal arc)
//! C(theta) = c_p + R_p d(theta),  c_p = c_d + (R_d - R_p) d(theta_t)
//!                                               theta_t <= theta <= theta_max   (posterior arc)
//! ```
//!
//! with `c_d = (x_k, 0, 0)`. The curve is tangent-continuous at the transition `theta_t`
//! (both arcs share the normal `d(theta_t)` there). A frontal profile, tangent to the J-curve,
//! sweeps it across the condyle width `w`. The profile is parametrised by the angle `phi` of its
//! outward normal from `d(theta)` toward `+x`: a central circle of radius `R_f` for
//! `|phi| <= phi_c`, then, if the edge radius `r_e` is positive, a tangent edge fillet of radius
//! `r_e` for `phi_c < |phi| <= 90 deg`, whose end (normal along `+-x`) is at `|x| = w / 2`:
//!
//! ```text
//! sin phi_c = (w / 2 - r_e) / (R_f - r_e)
//! S(theta, phi) = c(theta) + (R(theta) - rise(phi)) d(theta) + lat(phi) x
//!   |phi| <= phi_c:  rise = R_f (1 - cos phi),                    lat = R_f sin phi
//!   |phi| >  phi_c:  rise = R_f - (R_f - r_e) cos phi_c - r_e cos phi,
//!                    lat  = sign(phi) ((R_f - r_e) sin phi_c + r_e sin |phi|)
//! ```
//!
//! (`c`, `R` the current arc's centre and radius), whose outward normal is
//! `cos phi d(theta) + sin phi x`; with `r_e = 0` the profile is the circle alone, ending at
//! `phi_max = asin(w / (2 R_f))` with a sharp edge. With `R_f = R_d` the distal central part is a
//! sphere, as in the CAMS-Knee Innex component (see [`super::ImplantPreset::UltraCongruent`]). The
//! surface is regular as long as `R_p - rise(phi_max) > 0`, which [`FemurParams::validate`]
//! checks.
//!
//! Why the fillet: in an elastic foundation an insert element is loaded only while its ray meets
//! the femoral surface. Where a sharp condyle edge lies inside the contact patch (a conforming
//! insert under load), an element crossing the edge jumps from full pressure to none, and the
//! equilibrium residual jumps by several newtons: Newton's method then cycles. A rounded edge
//! lifts the surface away before it ends, so depth, pressure and residual stay continuous, as on
//! a real component (whose condyle edges are rounded).
//!
//! The flexion range covered is `theta_min..theta_max`: at flexion `fe` (other coordinates
//! zero) the lowest femoral point is the one at `theta = fe`, since `Rx(fe) d(theta)` points
//! straight down exactly when `theta = fe`.
//!
//! Meshing: a structured grid in `(phi, theta)` with an even number of cells across, evenly
//! spaced in the profile's arc length (`ceil(L / h)` for a profile of length `L`) and nodes in theta at spacing at most `h / R` on each arc, with
//! `theta = 0` and `theta_t` always nodes; so the distal lowest point `(x_k, 0, -R_d)` is a
//! vertex. Checkerboard diagonals as in [`crate::primitives`].

use serde::{Deserialize, Serialize};

use nalgebra::{Point3, Vector3};

use super::Compartment;
use crate::error::GeometryError;
use crate::mesh::TriMesh;
use crate::primitives::grid_triangles;

/// Parameters of the femoral condyles (millimetres, degrees).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FemurParams {
    /// Distal sagittal radius `R_d` (mm).
    pub distal_radius_mm: f64,
    /// Posterior sagittal radius `R_p` (mm), `<= R_d`.
    pub posterior_radius_mm: f64,
    /// Flexion angle `theta_t` where the distal arc hands over to the posterior arc (deg).
    pub transition_deg: f64,
    /// Frontal radius `R_f` of the condyles (mm).
    pub frontal_radius_mm: f64,
    /// Medio-lateral width `w` of each condyle's surface, edge fillets included (mm).
    pub condyle_width_mm: f64,
    /// Radius `r_e` of the fillet that rounds each condyle's medial and lateral edge (mm); 0
    /// for a sharp edge (the surface then ends where the frontal circle reaches `w / 2`).
    #[serde(default)]
    pub edge_radius_mm: f64,
    /// Most anterior point of the surface, as a (negative) flexion angle `theta_min` (deg).
    pub flexion_min_deg: f64,
    /// Most posterior point of the surface, as a flexion angle `theta_max` (deg).
    pub flexion_max_deg: f64,
    /// Target element size (mm).
    pub element_size_mm: f64,
}

impl FemurParams {
    /// Checks ranges and the regularity of the swept surface.
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (name, v) in [
            ("femur.distal_radius_mm", self.distal_radius_mm),
            ("femur.posterior_radius_mm", self.posterior_radius_mm),
            ("femur.frontal_radius_mm", self.frontal_radius_mm),
            ("femur.condyle_width_mm", self.condyle_width_mm),
            ("femur.element_size_mm", self.element_size_mm),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(GeometryError::param(
                    name,
                    format!("{v} must be finite and > 0"),
                ));
            }
        }
        super::check_element_size("femur.element_size_mm", self.element_size_mm)?;
        if self.posterior_radius_mm > self.distal_radius_mm {
            return Err(GeometryError::param(
                "femur.posterior_radius_mm",
                "must not exceed the distal radius (a J-curve tightens posteriorly)",
            ));
        }
        let (lo, t, hi) = (
            self.flexion_min_deg,
            self.transition_deg,
            self.flexion_max_deg,
        );
        let ordered = (-90.0..=0.0).contains(&lo) && (0.0..=180.0).contains(&hi) && t >= 0.0;
        if !ordered {
            return Err(GeometryError::param(
                "femur.flexion_min_deg",
                format!(
                    "need -90 <= flexion_min ({lo}) <= 0 <= transition ({t}), flexion_max ({hi}) <= 180"
                ),
            ));
        }
        if 2.0 * self.frontal_radius_mm <= self.condyle_width_mm {
            return Err(GeometryError::param(
                "femur.frontal_radius_mm",
                "must exceed half the condyle width",
            ));
        }
        let re = self.edge_radius_mm;
        if !(re.is_finite() && (0.0..0.5 * self.condyle_width_mm).contains(&re)) {
            return Err(GeometryError::param(
                "femur.edge_radius_mm",
                format!("{re} must be finite, >= 0 and below half the condyle width"),
            ));
        }
        let rho = self.posterior_radius_mm - self.frontal_drop();
        if rho <= 0.0 {
            return Err(GeometryError::param(
                "femur.posterior_radius_mm",
                format!("the swept surface folds over: R_p - rise at the condyle edge = {rho} mm"),
            ));
        }
        Ok(())
    }

    /// `phi_c`: where the central frontal circle ends (rad); the surface's edge when there is no
    /// fillet.
    fn phi_c(&self) -> f64 {
        let (rf, re) = (self.frontal_radius_mm, self.edge_radius_mm);
        ((0.5 * self.condyle_width_mm - re) / (rf - re)).asin()
    }

    /// The normal angle of the surface's edge (rad): `phi_c` when sharp, 90 deg when rounded.
    fn phi_max(&self) -> f64 {
        if self.edge_radius_mm > 0.0 {
            std::f64::consts::FRAC_PI_2
        } else {
            self.phi_c()
        }
    }

    /// `(rise, lat)` of the frontal profile at normal angle `phi` (rad): how far the surface
    /// rises along `-d(theta)` and how far it lies along `+x` from the profile's lowest point (mm).
    fn profile(&self, phi: f64) -> (f64, f64) {
        let (rf, re, pc) = (self.frontal_radius_mm, self.edge_radius_mm, self.phi_c());
        let a = phi.abs();
        if a <= pc {
            (rf * (1.0 - phi.cos()), rf * phi.sin())
        } else {
            (
                rf - (rf - re) * pc.cos() - re * a.cos(),
                phi.signum() * ((rf - re) * pc.sin() + re * a.sin()),
            )
        }
    }

    /// Arc length of the frontal profile from its lowest point to normal angle `phi >= 0` (mm).
    fn profile_length(&self, phi: f64) -> f64 {
        let (rf, re, pc) = (self.frontal_radius_mm, self.edge_radius_mm, self.phi_c());
        if phi <= pc {
            rf * phi
        } else {
            rf * pc + re * (phi - pc)
        }
    }

    /// The normal angle at arc length `s >= 0` from the profile's lowest point (rad).
    fn profile_angle(&self, s: f64) -> f64 {
        let (rf, re, pc) = (self.frontal_radius_mm, self.edge_radius_mm, self.phi_c());
        if s <= rf * pc {
            s / rf
        } else {
            pc + (s - rf * pc) / re
        }
    }

    /// `rise` at the edge: how far the frontal profile rises at the condyle edge (mm).
    fn frontal_drop(&self) -> f64 {
        self.profile(self.phi_max()).0
    }

    /// Centre and radius of the sagittal arc at angle `theta` (rad), for `c_d = 0`.
    fn arc(&self, theta: f64) -> (Vector3<f64>, f64) {
        let tt = self.transition_deg.to_radians();
        if theta <= tt {
            (Vector3::zeros(), self.distal_radius_mm)
        } else {
            let cp = dir(tt) * (self.distal_radius_mm - self.posterior_radius_mm);
            (cp, self.posterior_radius_mm)
        }
    }

    /// The surface point (femoral frame, condyle centre `x_k`) at `(theta, phi)` (rad).
    /// `phi` is the frontal profile's normal angle, `|phi|` at most 90 deg with an edge fillet
    /// and `asin(w / (2 R_f))` without.
    pub fn point(&self, x_k: f64, theta: f64, phi: f64) -> Point3<f64> {
        let (c, r) = self.arc(theta);
        let (rise, lat) = self.profile(phi);
        Point3::from(Vector3::new(x_k, 0.0, 0.0) + c + dir(theta) * (r - rise) + Vector3::x() * lat)
    }

    /// The outward unit normal at `(theta, phi)` (rad).
    pub fn normal(&self, theta: f64, phi: f64) -> Vector3<f64> {
        dir(theta) * phi.cos() + Vector3::x() * phi.sin()
    }

    /// Theta nodes (rad): each piece split at spacing at most `h / R`, with 0 and theta_t nodes;
    /// fails before allocating if there would be more than `max_cells` intervals.
    fn theta_nodes(&self, max_cells: usize) -> Result<Vec<f64>, GeometryError> {
        let h = self.element_size_mm;
        let (lo, tt, hi) = (
            self.flexion_min_deg.to_radians(),
            self.transition_deg.to_radians(),
            self.flexion_max_deg.to_radians(),
        );
        let mut breaks = vec![lo, 0.0];
        if tt < hi {
            breaks.push(tt);
        }
        breaks.push(hi);
        breaks.dedup();
        let pieces: Vec<(f64, f64, f64)> = breaks
            .windows(2)
            .filter(|w| w[1] > w[0])
            .map(|w| {
                let r = self.arc(0.5 * (w[0] + w[1])).1;
                (w[0], w[1], (r * (w[1] - w[0]) / h).ceil().max(1.0))
            })
            .collect();
        let total: f64 = pieces.iter().map(|p| p.2).sum();
        if total > max_cells as f64 {
            return Err(GeometryError::param(
                "femur.element_size_mm",
                format!("{h} mm needs {total} sagittal cells, more than {max_cells}"),
            ));
        }
        let mut nodes = vec![lo];
        for (a, b, n) in pieces {
            let n = n as usize;
            nodes.extend((1..=n).map(|i| a + (b - a) * i as f64 / n as f64));
        }
        Ok(nodes)
    }
}

/// `d(theta) = (0, -sin theta, -cos theta)`.
fn dir(theta: f64) -> Vector3<f64> {
    Vector3::new(0.0, -theta.sin(), -theta.cos())
}

/// Meshes both condyles (medial then lateral) in the femoral frame.
pub(crate) fn mesh(
    p: &FemurParams,
    spacing: f64,
) -> Result<(TriMesh, Vec<Compartment>), GeometryError> {
    let max = crate::primitives::MAX_TRIANGLES;
    let half_length = p.profile_length(p.phi_max());
    let n_phi = (2.0 * half_length / p.element_size_mm).ceil();
    if n_phi > max as f64 / 8.0 {
        return Err(GeometryError::param(
            "femur.element_size_mm",
            format!("{} mm needs {n_phi} frontal cells", p.element_size_mm),
        ));
    }
    let mut n_phi = (n_phi as usize).max(2);
    n_phi += n_phi % 2;
    // Two condyles of 2 n_phi n_theta triangles each, at most MAX_TRIANGLES in all.
    let thetas = p.theta_nodes(max / (4 * n_phi))?;
    let n_theta = thetas.len() - 1;
    let grid = grid_triangles(n_phi, n_theta, false);
    let mut vertices = Vec::with_capacity(2 * (n_phi + 1) * thetas.len());
    let mut triangles = Vec::with_capacity(2 * grid.len());
    let mut tags = Vec::with_capacity(2 * grid.len());
    for comp in Compartment::BOTH {
        let base = vertices.len() as u32;
        let x_k = 0.5 * spacing * comp.sign();
        for &theta in &thetas {
            // Nodes evenly spaced in arc length across the profile (the lowest point is one).
            for i in 0..=n_phi {
                let s = -half_length + 2.0 * half_length * i as f64 / n_phi as f64;
                let phi = p.profile_angle(s.abs()).copysign(s);
                vertices.push(p.point(x_k, theta, phi));
            }
        }
        // u = phi, v = theta: dS/dphi x dS/dtheta points along +d(theta), i.e. outward.
        triangles.extend(grid.iter().map(|t| t.map(|i| i + base)));
        tags.extend(std::iter::repeat_n(comp, grid.len()));
    }
    Ok((TriMesh::new(vertices, triangles)?, tags))
}

#[cfg(test)]
mod tests {

    use crate::implant::ImplantPreset;

    #[test]
    fn edge_fillet_is_tangent_and_ends_at_half_the_width() {
        // Closed forms of the module docs: the fillet meets the central circle with the same
        // point and the same normal at phi_c, its points lie at r_e from its centre
        // ((R_f - r_e) sin phi_c, rise R_f - (R_f - r_e) cos phi_c), and it ends at |x| = w / 2
        // with a horizontal normal. 1e-12 mm: rounding of 40 mm lengths.
        for preset in ImplantPreset::ALL {
            let p = preset.params().femur;
            let (rf, re, pc) = (p.frontal_radius_mm, p.edge_radius_mm, p.phi_c());
            assert!(re > 0.0, "{preset:?} has a fillet");
            let circle = (rf * (1.0 - pc.cos()), rf * pc.sin());
            let fillet = p.profile(pc + 1e-15);
            assert!((circle.0 - fillet.0).abs() < 1e-12 && (circle.1 - fillet.1).abs() < 1e-12);
            let centre = ((rf - re) * pc.sin(), rf - (rf - re) * pc.cos());
            for k in 1..=10 {
                let phi = pc + (std::f64::consts::FRAC_PI_2 - pc) * k as f64 / 10.0;
                let (rise, lat) = p.profile(phi);
                let r = ((lat - centre.0).powi(2) + (rise - centre.1).powi(2)).sqrt();
                assert!((r - re).abs() < 1e-12, "{preset:?} phi {phi}: {r}");
                // Mirror symmetry of the profile.
                let (rise_m, lat_m) = p.profile(-phi);
                assert!((rise_m - rise).abs() < 1e-12 && (lat_m + lat).abs() < 1e-12);
            }
            let (_, edge) = p.profile(std::f64::consts::FRAC_PI_2);
            assert!((edge - 0.5 * p.condyle_width_mm).abs() < 1e-12);
            // Arc length and angle are inverse maps.
            for s in [0.0, 1.0, 0.5 * rf * pc, rf * pc + 0.3 * re] {
                let back = p.profile_length(p.profile_angle(s));
                assert!((back - s).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_sharp_edge_is_still_available_and_a_bad_radius_is_an_error() {
        let mut p = ImplantPreset::UltraCongruent.params().femur;
        p.edge_radius_mm = 0.0;
        p.validate().unwrap();
        assert!((p.phi_max() - (11.0f64 / 37.0).asin()).abs() < 1e-15);
        for bad in [-1.0, 11.0, f64::NAN] {
            p.edge_radius_mm = bad;
            assert!(p.validate().is_err(), "{bad}");
        }
    }
}
