//! The slab-and-cap problem of issue 16, shared by the `slab_cap` bench and example: a 20 x 20 mm
//! flat layer 8 mm thick (linear law, E = 463 MPa, nu = 0.46) under an R = 30 mm spherical cap
//! (rim radius 8 mm, 0.25 mm elements: 6 714 triangles) pressed 0.1 mm deep.

use arthro_contact::{ContactModel, FemoralSurface, InsertLayer, LinearLaw, Thickness};
use arthro_geometry::primitives::{plane_patch, sphere_cap};
use arthro_geometry::{CapSize, Facing, JointCoordinates, PlanePatch, SphereCap, TriMesh};
use nalgebra::{Point3, Vector3};

/// Layer element sizes of the comparison (mm): 3 200, 12 800 and 80 000 elements.
pub const ELEMENT_SIZES: [f64; 3] = [0.5, 0.25, 0.1];
/// Sphere radius (mm).
pub const RADIUS: f64 = 30.0;
/// Indentation depth of the cap's pole below the layer's surface (mm).
pub const DEPTH: f64 = 0.1;
/// Layer thickness (mm).
pub const THICKNESS: f64 = 8.0;
/// Young's modulus (MPa) and Poisson's ratio of the layer.
pub const E_NU: (f64, f64) = (463.0, 0.46);
/// Rim radius of the cap (mm) and its element size (mm).
pub const CAP_RIM: f64 = 8.0;
/// Element size of the cap mesh (mm).
pub const CAP_ELEMENT: f64 = 0.25;

/// The layer's top surface: z = 0, normal +z, 20 x 20 mm centred on the origin.
pub fn layer_mesh(element_size: f64) -> TriMesh {
    plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [10.0, 10.0],
        },
        element_size,
    )
    .unwrap()
}

/// The cap, outward normals, its pole touching the origin at the zero pose.
pub fn cap_mesh() -> TriMesh {
    sphere_cap(
        &SphereCap {
            centre: Point3::new(0.0, 0.0, RADIUS),
            radius: RADIUS,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(CAP_RIM),
        },
        CAP_ELEMENT,
        Facing::Outward,
    )
    .unwrap()
}

/// The contact model at one layer element size.
pub fn model(element_size: f64) -> ContactModel<LinearLaw> {
    ContactModel::new(
        InsertLayer::new(&layer_mesh(element_size), Thickness::Uniform(THICKNESS)).unwrap(),
        FemoralSurface::new(&cap_mesh()).unwrap(),
        LinearLaw::new(E_NU.0, E_NU.1).unwrap(),
    )
}

/// The pose of the problem: the cap `DEPTH` into the layer.
pub fn coordinates() -> JointCoordinates {
    JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -DEPTH)
}

/// The closed form for a linear foundation: `F = k * integral of depth over the footprint`,
/// `k = E (1 - nu) / ((1 + nu)(1 - 2 nu) h)`, footprint radius `a^2 = 2 R d - d^2` (N).
pub fn closed_form_force() -> f64 {
    let (e, nu) = E_NU;
    let k = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * THICKNESS);
    let (r, d) = (RADIUS, DEPTH);
    let a2 = 2.0 * r * d - d * d;
    let pi = std::f64::consts::PI;
    let volume = pi * a2 * (d - r) + 2.0 * pi / 3.0 * (r.powi(3) - (r - d).powi(3));
    k * volume
}
