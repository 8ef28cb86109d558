//! The solver on arthro-contact's elastic-foundation model: sphere on a flat layer and sphere in
//! a dish, checked against the closed forms (linear law).

use arthro_contact::{ContactModel, FemoralSurface, InsertLayer, LinearLaw, Thickness};
use arthro_geometry::primitives::{plane_patch, sphere_cap};
use arthro_geometry::{CapSize, Dof, Facing, JointCoordinates, PlanePatch, SphereCap, TriMesh};
use arthro_scenarios::{
    ContactJointModel, Control, FrameStatus, FrameTargets, JointForceModel, Scenario,
    SolverOptions, Wrench, solve_frame,
};
use nalgebra::{Point3, Vector3};
use std::f64::consts::PI;

const E: f64 = 463.0;
const NU: f64 = 0.46;

/// Foundation modulus (1 - nu) E / ((1 + nu)(1 - 2 nu)), MPa, by hand (Fregly 2008 eq. 1).
fn k() -> f64 {
    (1.0 - NU) * E / ((1.0 + NU) * (1.0 - 2.0 * NU))
}

fn sphere(r: f64, cap: f64, size: f64, facing: Facing) -> TriMesh {
    sphere_cap(
        &SphereCap {
            centre: Point3::new(0.0, 0.0, r),
            radius: r,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(cap),
        },
        size,
        facing,
    )
    .unwrap()
}

fn model(insert: &TriMesh, femur: &TriMesh, h: f64) -> ContactModel<LinearLaw> {
    ContactModel::new(
        InsertLayer::new(insert, Thickness::Uniform(h)).unwrap(),
        FemoralSurface::new(femur).unwrap(),
        LinearLaw::new(E, NU).unwrap(),
    )
}

fn flat(half: f64, size: f64) -> TriMesh {
    plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [half, half],
        },
        size,
    )
    .unwrap()
}

#[test]
fn generalized_force_derivative_matches_central_differences() {
    // Sphere R1 = 25 in a dish R2 = 30, off-centre and tilted so every DOF is loaded.
    let m = model(
        &sphere(30.0, 7.0, 0.4, Facing::Inward),
        &sphere(25.0, 7.0, 0.4, Facing::Outward),
        6.0,
    );
    let mut cm = ContactJointModel::new(&m);
    let q = JointCoordinates::from_degrees_mm(3.0, 1.0, -2.0, 0.3, -0.4, -0.15);
    let r = cm.evaluate(&q).unwrap();
    let h = 1e-7;
    for j in 0..6 {
        let mut qp = q.to_array();
        let mut qm = q.to_array();
        qp[j] += h;
        qm[j] -= h;
        let fp = cm
            .evaluate(&JointCoordinates::from_array(qp))
            .unwrap()
            .generalized_force;
        let fm = cm
            .evaluate(&JointCoordinates::from_array(qm))
            .unwrap()
            .generalized_force;
        let fd = (fp - fm) / (2.0 * h);
        let col = r.derivative.column(j);
        // The wrench is piecewise smooth between events (a ray crossing a femoral facet edge,
        // an element entering contact). Spans of 2e-5 cross some (the near-null IE column then
        // differs by 6 of 726; the error falls in proportion to h, as kinks do), a 2e-7 span
        // practically none. Left: truncation ~h^2, negligible; round-off ~2e-16 |Q| / h with
        // |Q| up to ~5e4 N*mm, 1e-4, summed over thousands of elements: 2e-3 absolute.
        let err = (fd - col).norm();
        assert!(
            err < 1e-6 * col.norm() + 2e-3,
            "column {j}: {err} of {}",
            col.norm()
        );
    }
    assert!(
        r.generalized_force[Dof::Si.index()] > 0.0,
        "contact pushes the femur up"
    );
}

#[test]
fn sphere_on_layer_under_axial_load_sinks_to_the_closed_form_depth() {
    // R = 30 mm, h = 8 mm: the exact linear-EF force at depth delta is (K/h) times the cap
    // volume, pi delta^2 (3R - delta) / 3. Apply that force for delta = 0.5 mm, SI load
    // controlled, everything else prescribed at zero.
    let (r, h, delta) = (30.0, 8.0, 0.5);
    let m = model(&flat(7.0, 0.25), &sphere(r, 7.0, 0.1, Facing::Outward), h);
    let f = k() / h * PI * delta * delta * (3.0 * r - delta) / 3.0;
    let load = Wrench::new(Vector3::new(0.0, 0.0, -f), Vector3::zeros());
    let mut controls = [0.0; 6].map(Control::Displacement);
    controls[Dof::Si.index()] = Control::Load(load);
    let scenario = Scenario::new(controls);
    let opts = SolverOptions::default();
    let start = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, 0.2);
    let mut cm = ContactJointModel::new(&m);
    let sol = solve_frame(&mut cm, &scenario, &start, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    assert!(sol.residual[Dof::Si.index()].abs() <= opts.force_tolerance);
    // arthro-contact's sphere test bounds this mesh's force error by 1.5e-3 relative; with
    // F ~ delta^2 the depth error is half of it: 0.5 * 1.5e-3 * 0.5 mm = 3.75e-4 mm.
    let got = -sol.coordinates.si;
    assert!((got - delta).abs() < 3.75e-4, "depth {got}");
    let res = cm.contact_at(&sol.coordinates).unwrap();
    assert!((res.wrench.force.z + f).abs() <= opts.force_tolerance);
}

#[test]
fn sphere_in_dish_under_load_control_centres_and_sinks_to_the_exact_depth() {
    // reference/dish.csv of arthro-contact (scipy quad of the exact axisymmetric integral):
    // R1 = 25, R2 = 30, h = 6, delta = 0.1 mm gives F / K = 0.7639438998413466 mm^2.
    let (r1, r2, h, delta) = (25.0, 30.0, 6.0, 0.1);
    let f = 0.7639438998413466 * k();
    let m = model(
        &sphere(r2, 7.0, 0.1, Facing::Inward),
        &sphere(r1, 7.0, 0.1, Facing::Outward),
        h,
    );
    let frame = FrameTargets {
        loads: Wrench::new(Vector3::new(0.0, 0.0, -f), Vector3::zeros()),
        coordinates: JointCoordinates::default(),
    };
    // LDCS paper LC: FE prescribed (0), SI/AA/AP/IE under the axial load, ML free. A sphere in
    // a spherical dish has zero stiffness in IE and in rotations about its centre (AA combined
    // with ML): the regularised directions.
    let opts = SolverOptions::default();
    let start = JointCoordinates::from_degrees_mm(0.0, 0.5, 1.0, 0.3, -0.4, 0.1);
    let mut cm = ContactJointModel::new(&m);
    let sol = solve_frame(&mut cm, &Scenario::lc(&frame), &start, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::Converged, "{sol:?}");
    for dof in Dof::ALL {
        assert!(
            sol.residual[dof.index()].abs() <= opts.tolerance(dof),
            "{dof:?}"
        );
    }
    // The sphere centre (femoral (0, 0, R1)) must sit on the dish axis at height R1 - delta.
    // Depth: arthro-contact's budget at 0.1 mm facets is 2 x 7e-5 / delta + 2e-4 = 1.6e-3
    // relative in force, F ~ delta^2, so 0.8e-3 * 0.1 mm = 8e-5 mm. Centring: the restoring
    // stiffness F / (R2 - R1) ~ 80 N/mm against facet asymmetry; 0.01 mm.
    let centre = sol.coordinates.to_pose() * Point3::new(0.0, 0.0, r1);
    assert!(
        (centre.z - (r1 - delta)).abs() < 8e-5,
        "centre z {}",
        centre.z
    );
    assert!(
        centre.x.abs() < 0.01 && centre.y.abs() < 0.01,
        "centre {centre}"
    );
}
