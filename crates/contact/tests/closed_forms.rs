//! Verification against the elastic-foundation closed forms: sphere on a layer, sphere in a
//! dish, cylinder on a layer (linear law).

mod common;

use arthro_contact::{ContactModel, FemoralSurface, InsertLayer, LinearLaw, Thickness};
use arthro_geometry::primitives::{cylinder_patch, plane_patch, sphere_cap};
use arthro_geometry::{CapSize, CylinderPatch, Facing, JointCoordinates, PlanePatch, SphereCap};
use common::*;
use nalgebra::{Point3, Vector3};
use std::f64::consts::PI;

/// Exact linear-EF force of a sphere pressed `delta` into a flat layer: (K/h) times the volume of
/// the spherical cap of height delta, (K/h) pi delta^2 (3R - delta) / 3.
fn cap_force(r: f64, h: f64, delta: f64) -> f64 {
    k() / h * PI * delta * delta * (3.0 * r - delta) / 3.0
}

/// Sphere R = 30 mm, 0.5 mm into an 8 mm layer; femur meshed at 0.1 mm, insert at `size`.
/// Returns (relative force error, contact-radius error in mm, relative peak-pressure error,
/// the largest distance of an active centroid from the axis).
fn sphere_errors(size: f64) -> (f64, f64, f64) {
    let (r, h, delta) = (30.0, 8.0, 0.5);
    let model = linear_model(&flat_insert(7.0, size), &sphere_femur(r, 7.0, 0.1), h);
    let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -delta);
    let res = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    let f_ref = cap_force(r, h, delta);
    let a = (2.0 * r * delta - delta * delta).sqrt();
    let rmax = (0..model.layer().len())
        .filter(|&i| res.pressure[i] > 0.0)
        .map(|i| model.layer().centroid(i).xy().norm())
        .fold(0.0, f64::max);
    let p_ref = k() * delta / h;
    (
        (res.total.axial_force() - f_ref) / f_ref,
        rmax - a,
        (res.total.peak_pressure - p_ref) / p_ref,
    )
}

#[test]
fn sphere_on_layer_matches_exact_cap() {
    // Error budget at 0.25 mm insert elements (docs/validation.md): the centroid rule's bias on
    // the quadratic pressure, s^2 / (9 R delta) = 4.6e-4; the 0.1 mm femoral facets lying up to
    // s_f^2 / (6 R) = 5.6e-5 mm inside the sphere, 2 x 2.8e-5 / delta = 1.1e-4 on average; and
    // the ring of boundary elements, each cut by the contact edge, of the same order. 1.5e-3
    // bounds their sum.
    let (ef, er, ep) = sphere_errors(0.25);
    assert!(ef.abs() < 1.5e-3, "force error {ef:e}");
    // The contact edge is resolved to one element: the outermost active centroid lies within
    // one element size inside the exact radius sqrt(2 R delta - delta^2).
    assert!(er <= 0.0 && er > -0.25, "radius error {er}");
    // Peak pressure K delta / h is sampled at the centroid nearest the axis; the axis passes
    // through a grid vertex and every triangle at a vertex has its centroid within
    // sqrt(5) s / 3 of it: a deficit below (5 s^2 / 9) / (2 R delta) = 1.16e-3, plus the
    // femoral facet sag 5.6e-5 / 0.5 = 1.1e-4.
    assert!(ep <= 0.0 && ep > -1.3e-3, "peak error {ep:e}");
}

#[test]
fn sphere_on_layer_mesh_convergence() {
    // The numbers of docs/validation.md. The force error is a sum of small terms of both signs
    // (see above), so it is not monotone in the element size; the radius and peak errors are.
    let mut last = (f64::INFINITY, f64::INFINITY);
    for size in [1.0, 0.5, 0.25] {
        let (ef, er, ep) = sphere_errors(size);
        println!("element {size} mm: force {ef:+.2e}, radius {er:+.3} mm, peak {ep:+.2e}");
        // Each error is bounded by its first-order estimate at that size (see above).
        assert!(ef.abs() < 1.5e-3 * (size / 0.25f64).powi(2).max(1.0));
        assert!(
            er.abs() < size && ep.abs() < (5.0 * size * size / 9.0) / (2.0 * 30.0 * 0.5) + 2e-4
        );
        assert!(er.abs() < last.0 + 1e-12 && ep.abs() < last.1 + 1e-12);
        last = (er.abs(), ep.abs());
    }
}

/// Rows of reference/dish.csv (scipy quad of the exact axisymmetric integral).
fn dish_reference() -> Vec<[f64; 6]> {
    include_str!("../reference/dish.csv")
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect()
}

#[test]
fn sphere_in_dish_matches_exact_integral_and_paraboloid_form() {
    let rows = dish_reference();
    assert_eq!(rows.len(), 2);
    for [r1, r2, h, delta, exact, parab] in rows {
        let size = 0.1;
        let dish = sphere_cap(
            &SphereCap {
                centre: Point3::new(0.0, 0.0, r2),
                radius: r2,
                pole: -Vector3::z(),
                size: CapSize::PlanarRadius(7.0),
            },
            size,
            Facing::Inward,
        )
        .unwrap();
        let model = linear_model(&dish, &sphere_femur(r1, 7.0, size), h);
        let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -delta);
        let res = model
            .evaluate(&q.to_pose(), &mut model.new_cache())
            .unwrap();
        let f = res.total.axial_force() / k();
        println!(
            "dish R1 {r1} R2 {r2} delta {delta}: EF/exact - 1 = {:+.2e}, paraboloid/exact - 1 = {:+.2e}",
            f / exact - 1.0,
            parab / exact - 1.0
        );
        // Both surfaces are faceted at 0.1 mm: element centroids sit up to s^2 / (6 R2) =
        // 5.6e-5 mm inside the dish sphere (less depth) and the femoral facets 5.6e-5 mm
        // inside theirs (less depth again), on average about half that: a depth deficit near
        // 6e-5 mm, i.e. 2 x 6e-5 / delta relative in force (1.2e-3 at 0.1 mm, 2.4e-3 at
        // 0.05 mm), plus the centroid-rule terms of the flat case (below 1e-4 here).
        let budget = 2.0 * 7e-5 / delta + 2e-4;
        assert!((f / exact - 1.0).abs() < budget, "EF {f} vs exact {exact}");
        // The paraboloid form neglects terms of order (a / R1)^2 with a^2 = 2 R_eff delta:
        // 2 R_eff delta / R1^2 = 4.8 % at delta = 0.1 (it is 2.8 % off).
        let reff = r1 * r2 / (r2 - r1);
        assert!((f / parab - 1.0).abs() < 2.0 * reff * delta / (r1 * r1));
    }
}

#[test]
fn cylinder_on_layer_matches_exact_segment_and_paraboloid_form() {
    let (r, len, h, delta) = (20.0, 10.0, 6.0, 0.2);
    // The insert spans exactly y in [-L/2, L/2]; the cylinder (axis y) is longer, so the
    // loaded length is exactly L.
    let insert = plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [5.0, 0.5 * len],
        },
        0.25,
    )
    .unwrap();
    let femur = cylinder_patch(
        &CylinderPatch {
            centre: Point3::new(0.0, 0.0, r),
            axis: Vector3::y(),
            reference: -Vector3::z(),
            radius: r,
            length: len + 4.0,
            span: 0.6,
        },
        0.1,
        Facing::Outward,
    )
    .unwrap();
    let model = ContactModel::new(
        InsertLayer::new(&insert, Thickness::Uniform(h)).unwrap(),
        FemoralSurface::new(&femur).unwrap(),
        LinearLaw::new(E, NU).unwrap(),
    );
    let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -delta);
    let res = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    let f = res.total.axial_force();
    // Exact: (K L / h) times the circular segment of height delta,
    // R^2 acos((R - delta) / R) - (R - delta) sqrt(2 R delta - delta^2).
    let segment =
        r * r * ((r - delta) / r).acos() - (r - delta) * (2.0 * r * delta - delta * delta).sqrt();
    let exact = k() * len / h * segment;
    let parab = 4.0 * 2f64.sqrt() / 3.0 * k() * len * r.sqrt() * delta.powf(1.5) / h;
    println!(
        "cylinder: EF/exact - 1 = {:+.2e}, paraboloid/exact - 1 = {:+.2e}",
        f / exact - 1.0,
        parab / exact - 1.0
    );
    // Facets of 0.1 mm across a 20 mm radius sag s^2 / (8 R) = 6.3e-5 mm at most, 2/3 of that
    // on average: 1.5 x 4.2e-5 / 0.2 = 3e-4 in a force that goes as delta^1.5; the 0.25 mm
    // centroid rule adds s^2 / (12 R delta) ~ 1.3e-3 at most (grid cells along x).
    assert!((f / exact - 1.0).abs() < 2e-3, "EF {f} vs exact {exact}");
    // The paraboloid form is the leading term in delta / R (1 %).
    assert!((parab / exact - 1.0).abs() < delta / r);
    // Zero moment about y by symmetry up to discretisation; no lateral force on a flat layer.
    assert!(res.wrench.force.x.abs() < 1e-9 * f && res.wrench.force.y.abs() < 1e-9 * f);
}
