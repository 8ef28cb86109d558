//! Cartilage on cartilage (OpenSim-JAM's `Smith2018ArticularContactForce` semantics) against
//! closed forms: two flat layers, a sphere on a flat layer (the depth integral over the
//! footprint, i.e. the cap volume), the layered law as two springs in series, the variable
//! thickness from a back mesh, and the exact wrench derivative against central differences.

use arthro_contact::Thickness;
use arthro_contact::cartilage::{
    CartilageContact, CartilageLaw, CartilageMesh, back_mesh_thickness,
};
use arthro_geometry::primitives::{plane_patch, sphere_cap};
use arthro_geometry::{CapSize, Facing, PlanePatch, SphereCap, TriMesh};
use nalgebra::{Isometry3, Point3, Vector3};

/// `(1 - nu) E / ((1 + nu)(1 - 2 nu))` written out (MPa).
fn k_of(e: f64, nu: f64) -> f64 {
    (1.0 - nu) * e / ((1.0 + nu) * (1.0 - 2.0 * nu))
}

fn plane(centre: [f64; 3], normal: Vector3<f64>, half: [f64; 2], size: f64) -> TriMesh {
    plane_patch(
        &PlanePatch {
            centre: Point3::from(centre),
            normal,
            half_extents: half,
        },
        size,
    )
    .unwrap()
}

fn layer(mesh: &TriMesh, h: f64) -> CartilageMesh {
    CartilageMesh::new(mesh, Thickness::Uniform(h), 10.0, 0.45).unwrap()
}

#[test]
fn two_flat_layers_give_k_over_h_times_overlap_times_area() {
    let casting = layer(&plane([0.0; 3], Vector3::z(), [10.0, 6.0], 1.0), 3.0);
    // The target is larger than the casting patch: every casting ray meets it.
    let target = layer(&plane([0.0; 3], -Vector3::z(), [15.0, 15.0], 1.5), 3.0);
    let pair =
        CartilageContact::new(casting, target, CartilageLaw::LumpedLinear, [0.0, 20.0]).unwrap();
    for overlap in [0.05, 0.1, 0.3] {
        let pose = Isometry3::translation(0.0, 0.0, -overlap);
        let r = pair.evaluate(&pose, &mut pair.new_cache()).unwrap();
        let expected = k_of(10.0, 0.45) * overlap / 6.0 * 240.0;
        assert!((r.force.z + expected).abs() < 1e-9 * expected, "{overlap}");
        assert!(r.force.x.abs() < 1e-9 && r.force.y.abs() < 1e-9);
        assert!(
            r.moment.norm() < 1e-8 * expected,
            "symmetric patch: no moment"
        );
        assert!((r.contact_area - 240.0).abs() < 1e-9);
        assert!((r.peak_pressure - k_of(10.0, 0.45) * overlap / 6.0).abs() < 1e-12);
        assert_eq!(r.contacting, pair.casting().len());
        // Energy: K d^2 / (2 h) per unit area.
        let u = 0.5 * k_of(10.0, 0.45) * overlap * overlap / 6.0 * 240.0;
        assert!((r.energy - u).abs() < 1e-9 * u);
    }
    // Apart: no contact; beyond the proximity window: none either.
    let r = pair
        .evaluate(
            &Isometry3::translation(0.0, 0.0, 0.1),
            &mut pair.new_cache(),
        )
        .unwrap();
    assert_eq!(r.contacting, 0);
    let r = pair
        .evaluate(
            &Isometry3::translation(0.0, 0.0, -25.0),
            &mut pair.new_cache(),
        )
        .unwrap();
    assert_eq!(r.contacting, 0);
}

#[test]
fn an_offset_patch_carries_the_moment_of_its_force() {
    let casting = layer(
        &plane([20.0, -5.0, 0.0], Vector3::z(), [4.0, 4.0], 0.5),
        3.0,
    );
    let target = layer(
        &plane([20.0, -5.0, 0.0], -Vector3::z(), [8.0, 8.0], 0.7),
        3.0,
    );
    let pair =
        CartilageContact::new(casting, target, CartilageLaw::LumpedLinear, [0.0, 20.0]).unwrap();
    let r = pair
        .evaluate(
            &Isometry3::translation(0.0, 0.0, -0.2),
            &mut pair.new_cache(),
        )
        .unwrap();
    let f = k_of(10.0, 0.45) * 0.2 / 6.0 * 64.0;
    // M = c x F with c = (20, -5, 0), F = (0, 0, -f).
    let m = Vector3::new(20.0, -5.0, 0.0).cross(&Vector3::new(0.0, 0.0, -f));
    assert!((r.moment - m).norm() < 1e-9 * m.norm());
    let cop = r.centre_of_pressure.unwrap();
    assert!((cop - Vector3::new(20.0, -5.0, 0.0)).norm() < 1e-9);
}

#[test]
fn the_layered_law_is_two_springs_in_series() {
    let casting = CartilageMesh::new(
        &plane([0.0; 3], Vector3::z(), [5.0, 5.0], 1.0),
        Thickness::Uniform(2.0),
        8.0,
        0.4,
    )
    .unwrap();
    let target = CartilageMesh::new(
        &plane([0.0; 3], -Vector3::z(), [9.0, 9.0], 1.0),
        Thickness::Uniform(4.0),
        12.0,
        0.3,
    )
    .unwrap();
    let pair =
        CartilageContact::new(casting, target, CartilageLaw::LayeredLinear, [0.0, 20.0]).unwrap();
    let d = 0.15;
    let r = pair
        .evaluate(&Isometry3::translation(0.0, 0.0, -d), &mut pair.new_cache())
        .unwrap();
    let (kc, kt) = (k_of(8.0, 0.4) / 2.0, k_of(12.0, 0.3) / 4.0);
    let p = d / (1.0 / kc + 1.0 / kt);
    assert!((r.peak_pressure - p).abs() < 1e-12);
    assert!((r.force.z + p * 100.0).abs() < 1e-9);
}

#[test]
fn lumped_nonlinear_law_is_the_logarithm_of_the_combined_thickness() {
    let casting = layer(&plane([0.0; 3], Vector3::z(), [2.0, 2.0], 1.0), 3.0);
    let target = layer(&plane([0.0; 3], -Vector3::z(), [4.0, 4.0], 1.0), 3.0);
    let pair =
        CartilageContact::new(casting, target, CartilageLaw::LumpedNonlinear, [0.0, 20.0]).unwrap();
    let d = 1.5;
    let r = pair
        .evaluate(&Isometry3::translation(0.0, 0.0, -d), &mut pair.new_cache())
        .unwrap();
    let p = -k_of(10.0, 0.45) * (1.0_f64 - d / 6.0).ln();
    assert!((r.peak_pressure - p).abs() < 1e-12 * p);
    assert!(
        CartilageLaw::from_opensim("nonlinear", false).is_err()
            && CartilageLaw::from_opensim("quadratic", true).is_err()
    );
    assert_eq!(
        CartilageLaw::from_opensim("linear", true).unwrap(),
        CartilageLaw::LumpedLinear
    );
}

/// A sphere of radius `R` pressed `delta` into a flat layer: the casting rays from the plane
/// meet the sphere's lower cap, so the force is `K / h` times the integral of the depth over
/// the footprint, which is the volume of the cap: `pi delta^2 (3 R - delta) / 3`.
#[test]
fn a_sphere_on_a_flat_layer_carries_k_over_h_times_the_cap_volume() {
    let (radius, delta) = (20.0, 0.2);
    let casting = layer(&plane([0.0; 3], Vector3::z(), [4.0, 4.0], 0.1), 3.0);
    let cap = SphereCap {
        centre: Point3::new(0.0, 0.0, radius),
        radius,
        pole: -Vector3::z(),
        size: CapSize::PlanarRadius(5.0),
    };
    let sphere = sphere_cap(&cap, 0.1, Facing::Outward).unwrap();
    let target = layer(&sphere, 3.0);
    let pair =
        CartilageContact::new(casting, target, CartilageLaw::LumpedLinear, [0.0, 20.0]).unwrap();
    let pose = Isometry3::translation(0.0, 0.0, -delta);
    let r = pair.evaluate(&pose, &mut pair.new_cache()).unwrap();
    let volume = std::f64::consts::PI * delta * delta * (3.0 * radius - delta) / 3.0;
    let expected = k_of(10.0, 0.45) / 6.0 * volume;
    let rel = (-r.force.z - expected).abs() / expected;
    assert!(rel < 0.01, "force {} vs {expected} ({rel:e})", -r.force.z);
    // Footprint area pi a^2 with a^2 = 2 R delta - delta^2.
    let area = std::f64::consts::PI * (2.0 * radius * delta - delta * delta);
    assert!(
        (r.contact_area - area).abs() / area < 0.02,
        "{}",
        r.contact_area
    );
    // Peak pressure at the pole: K delta / h.
    let p0 = k_of(10.0, 0.45) * delta / 6.0;
    assert!((r.peak_pressure - p0).abs() / p0 < 0.01);
}

#[test]
fn thickness_from_a_back_mesh_follows_opensim_jam() {
    let surface = plane([0.0; 3], Vector3::z(), [3.0, 3.0], 1.0);
    // A back plane 2.5 mm below: every triangle gets 2.5 mm.
    let back = plane([0.0, 0.0, -2.5], Vector3::z(), [5.0, 5.0], 1.0);
    let h = back_mesh_thickness(&surface, &back, 1.0, 10.0).unwrap();
    assert!(h.iter().all(|&t| (t - 2.5).abs() < 1e-12));
    // Farther than max_thickness, nearer than min, or missed: min_thickness.
    let far = plane([0.0, 0.0, -12.0], Vector3::z(), [5.0, 5.0], 1.0);
    assert!(
        back_mesh_thickness(&surface, &far, 1.0, 10.0)
            .unwrap()
            .iter()
            .all(|&t| t == 1.0)
    );
    let near = plane([0.0, 0.0, -0.5], Vector3::z(), [5.0, 5.0], 1.0);
    assert!(
        back_mesh_thickness(&surface, &near, 1.0, 10.0)
            .unwrap()
            .iter()
            .all(|&t| t == 1.0)
    );
    let above = plane([0.0, 0.0, 2.0], Vector3::z(), [5.0, 5.0], 1.0);
    assert!(
        back_mesh_thickness(&surface, &above, 1.0, 10.0)
            .unwrap()
            .iter()
            .all(|&t| t == 1.0)
    );
    assert!(back_mesh_thickness(&surface, &back, 0.0, 10.0).is_err());
}

#[test]
fn bad_parameters_are_refused() {
    let m = plane([0.0; 3], Vector3::z(), [1.0, 1.0], 1.0);
    assert!(CartilageMesh::new(&m, Thickness::Uniform(0.0), 10.0, 0.45).is_err());
    assert!(CartilageMesh::new(&m, Thickness::Uniform(3.0), -1.0, 0.45).is_err());
    assert!(CartilageMesh::new(&m, Thickness::Uniform(3.0), 10.0, 0.5).is_err());
    assert!(CartilageMesh::new(&m, Thickness::PerElement(vec![1.0]), 10.0, 0.45).is_err());
    let pair = || (layer(&m, 3.0), layer(&m, 3.0));
    let (a, b) = pair();
    assert!(CartilageContact::new(a, b, CartilageLaw::LumpedLinear, [0.0, 0.0]).is_err());
    let (a, b) = pair();
    let p = CartilageContact::new(a, b, CartilageLaw::LumpedLinear, [0.0, 1.0]).unwrap();
    let mut wrong = arthro_contact::cartilage::CartilageCache::new(3);
    assert!(p.evaluate(&Isometry3::identity(), &mut wrong).is_err());
}

/// Central differences of the wrench under a twist `exp(eps xi)` applied to the target pose in
/// the casting frame, against the analytic 6x6 derivative, for a sphere tilted and offset on a
/// flat layer (all six columns non-trivial) and for the nonlinear law.
#[test]
fn the_wrench_derivative_equals_central_differences() {
    let casting = layer(
        &plane([1.0, -2.0, 0.5], Vector3::z(), [5.0, 5.0], 0.25),
        3.0,
    );
    let cap = SphereCap {
        centre: Point3::new(0.0, 0.0, 15.0),
        radius: 15.0,
        pole: -Vector3::z(),
        size: CapSize::PlanarRadius(7.0),
    };
    let target = layer(&sphere_cap(&cap, 0.25, Facing::Outward).unwrap(), 3.0);
    for law in [CartilageLaw::LumpedLinear, CartilageLaw::LumpedNonlinear] {
        let pair =
            CartilageContact::new(casting.clone(), target.clone(), law, [0.0, 20.0]).unwrap();
        let pose = Isometry3::new(
            Vector3::new(1.3, -1.6, 0.5 - 0.4),
            Vector3::new(0.05, -0.08, 0.3),
        );
        let (r, jac, grad) = pair
            .evaluate_with_derivative(&pose, &mut pair.new_cache())
            .unwrap();
        assert!(r.contacting > 100);
        let wrench = |p: &Isometry3<f64>| {
            let r = pair.evaluate(p, &mut pair.new_cache()).unwrap();
            (
                nalgebra::Vector6::new(
                    r.force.x, r.force.y, r.force.z, r.moment.x, r.moment.y, r.moment.z,
                ),
                r.energy,
            )
        };
        // Small enough for the truncation error, large enough that few elements switch: the
        // wrench is piecewise smooth, so compare with a tolerance of a few elements' share.
        let eps = 1e-6;
        for k in 0..6 {
            let mut xi = nalgebra::Vector6::zeros();
            xi[k] = eps;
            let step = |s: f64| {
                Isometry3::new(xi.fixed_rows::<3>(3) * s, xi.fixed_rows::<3>(0) * s) * pose
            };
            let (wp, ep) = wrench(&step(1.0));
            let (wm, em) = wrench(&step(-1.0));
            let fd = (wp - wm) / (2.0 * eps);
            let col = jac.column(k);
            let scale = jac.abs().max();
            assert!(
                (fd - col).norm() < 1e-5 * scale,
                "{law:?} column {k}: fd {fd:?} vs {col:?}"
            );
            let fde = (ep - em) / (2.0 * eps);
            assert!(
                (fde - grad[k]).abs() < 1e-5 * grad.abs().max(),
                "{law:?} energy {k}: {fde} vs {}",
                grad[k]
            );
        }
    }
}
