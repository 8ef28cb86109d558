//! Invariants: no contact no force, monotone in depth, mirror symmetry, thread-count and cache
//! independence, law failures reported per element.

mod common;

use std::sync::OnceLock;

use arthro_contact::{
    Compartment, ContactError, ContactModel, ContactOptions, FemoralSurface, InsertLayer,
    LinearLaw, LogLaw, Thickness,
};
use arthro_geometry::{JointCoordinates, TriMesh};
use common::*;
use nalgebra::Point3;
use proptest::prelude::*;

fn small_model() -> &'static ContactModel<LinearLaw> {
    static MODEL: OnceLock<ContactModel<LinearLaw>> = OnceLock::new();
    MODEL.get_or_init(|| linear_model(&flat_insert(8.0, 0.5), &sphere_femur(25.0, 8.0, 0.5), 6.0))
}

fn axial(model: &ContactModel<LinearLaw>, q: &JointCoordinates) -> f64 {
    model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap()
        .total
        .axial_force()
}

#[test]
fn no_force_out_of_contact() {
    let model = small_model();
    let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, 0.05);
    let r = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    assert_eq!(r.wrench.force, nalgebra::Vector3::zeros());
    assert_eq!(r.wrench.moment, nalgebra::Vector3::zeros());
    assert_eq!(
        (r.total.area, r.total.active_elements, r.energy),
        (0.0, 0, 0.0)
    );
    assert!(r.total.cop.is_none() && r.medial.cop.is_none());
    // The gap is seen: the element under the pole is 0.05 mm away (within the window), plus
    // the sphere's rise at the nearest centroid (within sqrt(5) s / 3 of the axis:
    // (5 s^2 / 9) / (2 R) = 2.8e-3 mm) and the facet sag (s^2 / (6 R) = 1.7e-3 mm).
    let gap = r.depth.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(gap < -0.05 && gap > -0.05 - 4.5e-3, "largest depth {gap}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    /// Deeper is never lighter: every element's depth grows with the SI offset and the law is
    /// monotone.
    #[test]
    fn force_grows_monotonically_with_depth(a in 0.0f64..1.0, b in 0.0f64..1.0, x in -2.0f64..2.0) {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let m = small_model();
        let f_lo = axial(m, &JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, x, 0.0, -lo));
        let f_hi = axial(m, &JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, x, 0.0, -hi));
        prop_assert!(f_lo <= f_hi, "F({lo}) = {f_lo} > F({hi}) = {f_hi}");
    }
}

fn mirror(mesh: &TriMesh) -> TriMesh {
    let v = mesh
        .vertices()
        .iter()
        .map(|p| Point3::new(-p.x, p.y, p.z))
        .collect();
    let mut m = TriMesh::new(v, mesh.triangles().to_vec()).unwrap();
    m.flip(); // a reflection reverses the winding; flip it back so normals still face out
    m
}

#[test]
fn mirroring_the_geometry_mirrors_the_wrench() {
    // An off-centre sphere in a dish (normals not all along z) so that every wrench
    // component is non-zero.
    let insert = arthro_geometry::primitives::sphere_cap(
        &arthro_geometry::SphereCap {
            centre: Point3::new(0.0, 0.0, 30.0),
            radius: 30.0,
            pole: -nalgebra::Vector3::z(),
            size: arthro_geometry::CapSize::PlanarRadius(12.0),
        },
        0.5,
        arthro_geometry::Facing::Inward,
    )
    .unwrap();
    let femur = sphere_femur(25.0, 8.0, 0.5);
    let a = linear_model(&insert, &femur, 6.0);
    let b = linear_model(&mirror(&insert), &mirror(&femur), 6.0);
    let q = JointCoordinates::from_degrees_mm(2.0, 1.0, 3.0, 1.5, -1.0, -0.3);
    // Mirroring x maps Rz(-ie) Ry(-aa) Rx(fe) to Rz(ie) Ry(aa) Rx(fe) and e1 to -e1.
    let qm = JointCoordinates::from_degrees_mm(2.0, -1.0, -3.0, -1.5, -1.0, -0.3);
    let ra = a.evaluate(&q.to_pose(), &mut a.new_cache()).unwrap();
    let rb = b.evaluate(&qm.to_pose(), &mut b.new_cache()).unwrap();
    let f = ra.wrench.force.norm();
    let m = ra.wrench.moment.norm();
    assert!(ra.wrench.force.x.abs() > 1e-3 * f && ra.wrench.moment.y.abs() > 1e-3 * m);
    // Force is a vector (x flips), moment a pseudovector (y and z flip). The element sums run
    // in another order on the mirrored mesh (reversed windings), so allow rounding: 1e-10.
    let fm = nalgebra::Vector3::new(-ra.wrench.force.x, ra.wrench.force.y, ra.wrench.force.z);
    let mm = nalgebra::Vector3::new(ra.wrench.moment.x, -ra.wrench.moment.y, -ra.wrench.moment.z);
    assert!(
        (rb.wrench.force - fm).norm() < 1e-10 * f,
        "{:?} vs {:?}",
        rb.wrench.force,
        fm
    );
    assert!(
        (rb.wrench.moment - mm).norm() < 1e-10 * m,
        "{:?} vs {:?}",
        rb.wrench.moment,
        mm
    );
    assert!((rb.medial.area - ra.lateral.area).abs() < 1e-10 * ra.total.area);
    assert!((rb.lateral.axial_force() - ra.medial.axial_force()).abs() < 1e-10 * f);
}

#[test]
fn wrench_is_independent_of_thread_count_bit_for_bit() {
    let model = linear_model(&flat_insert(8.0, 0.25), &sphere_femur(25.0, 8.0, 0.25), 6.0);
    let q = JointCoordinates::from_degrees_mm(2.0, 1.0, 3.0, 1.5, -1.0, -0.3);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            model
                .evaluate_with_derivative(&q, &mut model.new_cache())
                .unwrap()
        })
    };
    let (r1, d1) = run(1);
    let (r2, d2) = run(2);
    assert!(r1.total.active_elements > 100);
    assert_eq!(r1, r2);
    assert_eq!(d1, d2);
    let serial = model
        .clone()
        .with_options(ContactOptions {
            parallel: false,
            ..ContactOptions::default()
        })
        .unwrap();
    assert_eq!(
        serial
            .evaluate(&q.to_pose(), &mut serial.new_cache())
            .unwrap(),
        r1
    );
}

#[test]
fn warm_cache_gives_the_same_contact_as_a_cold_one() {
    let model = linear_model(&flat_insert(8.0, 0.5), &sphere_femur(25.0, 8.0, 0.25), 6.0);
    let mut warm = model.new_cache();
    for k in 0..20 {
        let t = k as f64 / 19.0;
        let q = JointCoordinates::from_degrees_mm(
            5.0 * t,
            1.0 * t,
            -3.0 * t,
            t,
            -2.0 * t,
            -0.2 - 0.2 * t,
        );
        let a = model.evaluate(&q.to_pose(), &mut warm).unwrap();
        let b = model
            .evaluate(&q.to_pose(), &mut model.new_cache())
            .unwrap();
        // Same triangle routine on both paths; a ray exactly through a shared edge could pick
        // either neighbour (same depth to rounding), hence 1e-12 rather than bits.
        assert!(
            (a.wrench.force - b.wrench.force).norm() <= 1e-12 * b.wrench.force.norm(),
            "frame {k}"
        );
        assert_eq!(
            a.total.active_elements, b.total.active_elements,
            "frame {k}"
        );
    }
}

#[test]
fn clearance_certificates_never_hide_an_approaching_surface() {
    // The femur comes down from 8 mm above the layer (every element out of the 3 mm window,
    // so every element gets a clearance certificate) into contact, 0.25 mm per frame.
    let model = linear_model(&flat_insert(8.0, 0.5), &sphere_femur(25.0, 8.0, 0.25), 6.0);
    let mut warm = model.new_cache();
    let mut touched = false;
    for k in 0..36 {
        let si = 8.0 - 0.25 * k as f64;
        let q = JointCoordinates::from_degrees_mm(2.0, 0.5, -1.0, 0.3, -0.2, si);
        let a = model.evaluate(&q.to_pose(), &mut warm).unwrap();
        let b = model
            .evaluate(&q.to_pose(), &mut model.new_cache())
            .unwrap();
        assert_eq!(a.total.active_elements, b.total.active_elements, "si {si}");
        assert_eq!(
            a.depth.iter().filter(|d| d.is_finite()).count(),
            b.depth.iter().filter(|d| d.is_finite()).count(),
            "si {si}: elements seeing the surface"
        );
        assert!(
            (a.wrench.force - b.wrench.force).norm() <= 1e-12 * b.wrench.force.norm(),
            "si {si}"
        );
        touched |= a.total.active_elements > 0;
    }
    assert!(touched);
}

#[test]
fn compartments_split_at_the_sagittal_plane_or_by_tags() {
    let model = small_model();
    // Sphere pushed 2 mm lateral (+x): most of the force is lateral.
    let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 2.0, 0.0, -0.3);
    let r = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    assert!(r.lateral.axial_force() > r.medial.axial_force());
    assert!(r.medial.cop.unwrap().x < 0.0 && r.lateral.cop.unwrap().x >= 0.0);
    let sum = r.medial.force + r.lateral.force;
    assert!((sum - r.wrench.force).norm() < 1e-12 * r.wrench.force.norm());
    assert!((r.medial.area + r.lateral.area - r.total.area).abs() < 1e-12 * r.total.area);
    // CoP of the whole: the pressure-weighted mean of the compartments' CoPs.
    let (wm, wl) = (r.medial.axial_force(), r.lateral.axial_force());
    let cop = (r.medial.cop.unwrap().coords * wm + r.lateral.cop.unwrap().coords * wl) / (wm + wl);
    assert!((cop - r.total.cop.unwrap().coords).norm() < 1e-9);
    // All tagged medial.
    let insert = flat_insert(8.0, 0.5);
    let tags = vec![Compartment::Medial; insert.len()];
    let layer = InsertLayer::new(&insert, Thickness::Uniform(6.0))
        .unwrap()
        .with_compartments(&tags)
        .unwrap();
    let tagged = ContactModel::new(
        layer,
        FemoralSurface::new(&sphere_femur(25.0, 8.0, 0.5)).unwrap(),
        LinearLaw::new(E, NU).unwrap(),
    );
    let rt = tagged
        .evaluate(&q.to_pose(), &mut tagged.new_cache())
        .unwrap();
    assert_eq!(rt.lateral.active_elements, 0);
    assert_eq!(rt.medial.active_elements, r.total.active_elements);
}

#[test]
fn overclosed_log_law_elements_are_reported_not_nan() {
    let insert = flat_insert(6.0, 0.5);
    let model = ContactModel::new(
        InsertLayer::new(&insert, Thickness::Uniform(0.5)).unwrap(),
        FemoralSurface::new(&sphere_femur(25.0, 6.0, 0.5)).unwrap(),
        LogLaw::new(E, NU).unwrap(),
    );
    // 0.8 mm into a 0.5 mm layer: the central elements are overclosed.
    let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -0.8);
    let r = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    assert!(!r.is_valid());
    assert!(
        r.failures
            .iter()
            .all(|f| matches!(f.error, ContactError::Overclosed { .. }))
    );
    assert!(
        r.wrench.force.iter().all(|c| c.is_finite()) && r.pressure.iter().all(|p| p.is_finite())
    );
    assert!(r.total.active_elements > 0);
}

#[test]
fn mismatched_cache_is_an_error() {
    let model = small_model();
    let mut cache = arthro_contact::ContactCache::new(3);
    let q = JointCoordinates::default();
    assert!(matches!(
        model.evaluate(&q.to_pose(), &mut cache),
        Err(ContactError::CacheMismatch { cache: 3, .. })
    ));
}

#[test]
fn near_misses_at_the_rim_match_a_cold_cache() {
    // The layer reaches 4 mm beyond the cap's 8 mm rim, so the rays of the elements near the
    // rim just miss (no clearance certificate, D <= w); the cap slides 0.1 mm and turns 0.2 deg
    // per frame until its rim has swept over them. Warm and cold caches must see the same
    // elements.
    let model = linear_model(&flat_insert(12.0, 0.5), &sphere_femur(25.0, 8.0, 0.25), 6.0);
    let mut warm = model.new_cache();
    let mut newly_seen = 0;
    let mut seen_before = 0;
    for k in 0..40 {
        let t = k as f64;
        let q =
            JointCoordinates::from_degrees_mm(0.2 * t, -0.1 * t, 0.2 * t, 0.1 * t, -0.05 * t, -0.2);
        let a = model.evaluate(&q.to_pose(), &mut warm).unwrap();
        let b = model
            .evaluate(&q.to_pose(), &mut model.new_cache())
            .unwrap();
        let seen: Vec<bool> = b.depth.iter().map(|d| d.is_finite()).collect();
        assert_eq!(
            a.depth.iter().map(|d| d.is_finite()).collect::<Vec<_>>(),
            seen,
            "frame {k}: elements seeing the surface"
        );
        assert_eq!(
            a.total.active_elements, b.total.active_elements,
            "frame {k}"
        );
        assert!(
            (a.wrench.force - b.wrench.force).norm() <= 1e-12 * b.wrench.force.norm(),
            "frame {k}"
        );
        let count = seen.iter().filter(|&&s| s).count();
        if k > 0 && count != seen_before {
            newly_seen += 1;
        }
        seen_before = count;
    }
    // The rim did cross elements during the sweep (the test exercised the near misses).
    assert!(newly_seen > 10, "{newly_seen}");
}

#[test]
fn slowly_approaching_rims_match_a_cold_cache() {
    // As near_misses_at_the_rim_match_a_cold_cache, with the cap sliding 0.02 mm per frame
    // toward the elements beyond its rim: their segment certificates (the surface within w of
    // the centroid, the segment clear of it) outlive several frames before the rim reaches
    // them, and must expire in time.
    let model = linear_model(&flat_insert(12.0, 0.5), &sphere_femur(25.0, 8.0, 0.25), 6.0);
    let mut warm = model.new_cache();
    let mut seen_first = None;
    let mut seen_last = 0;
    for k in 0..120 {
        let t = k as f64;
        let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.01 * t, 0.02 * t, 0.0, -0.2);
        let a = model.evaluate(&q.to_pose(), &mut warm).unwrap();
        let b = model
            .evaluate(&q.to_pose(), &mut model.new_cache())
            .unwrap();
        assert_eq!(a.depth, b.depth, "frame {k}: depths");
        assert_eq!(a.wrench, b.wrench, "frame {k}");
        let seen = b.depth.iter().filter(|d| d.is_finite()).count();
        seen_first.get_or_insert(seen);
        seen_last = seen;
    }
    // The rim did reach new elements on its side and leave others on the far side.
    assert_ne!(seen_first, Some(seen_last));
}
