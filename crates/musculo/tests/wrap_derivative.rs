//! The envelope-theorem derivative of the wrapped length (`WrapPath::length_gradient`: the unit
//! vectors from the tangent points towards the end points) against central finite differences
//! of the length, where the wrap is a shortest path (see the module docs of `wrap` for where
//! OpenSim's paths are not).

use arthro_musculo::wrap::{
    CylinderTangency, Quadrant, WrapCylinder, WrapEllipsoid, WrapMethod, WrapResult, WrapSphere,
};
use nalgebra::Vector3;
use proptest::prelude::*;

type V3 = Vector3<f64>;

/// Central differences of `length` with respect to `p1` and `p2`, step `h` (m).
fn finite_difference(length: impl Fn(&V3, &V3) -> f64, p1: &V3, p2: &V3, h: f64) -> (V3, V3) {
    let mut g1 = V3::zeros();
    let mut g2 = V3::zeros();
    for k in 0..3 {
        let mut e = V3::zeros();
        e[k] = h;
        g1[k] = (length(&(p1 + e), p2) - length(&(p1 - e), p2)) / (2.0 * h);
        g2[k] = (length(p1, &(p2 + e)) - length(p1, &(p2 - e))) / (2.0 * h);
    }
    (g1, g2)
}

fn total(result: &WrapResult, p1: &V3, p2: &V3) -> f64 {
    match result {
        WrapResult::Wrapped(w) => w.total_length(p1, p2),
        _ => (p2 - p1).norm(),
    }
}

/// Distance of the line through `p1`, `p2` from the origin (m).
fn offset(p1: &V3, p2: &V3) -> f64 {
    p1.cross(&(p2 - p1)).norm() / (p2 - p1).norm()
}

/// End points 5.5 to 12 cm from the middle of a 3 cm object, on a line passing 1 to 2.7 cm
/// from its centre (so that most lines cross it, and none passes through the centre).
fn end_points() -> impl Strategy<Value = (V3, V3)> {
    let unit = || {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("a direction", |(x, y, z)| x * x + y * y + z * z > 0.01)
            .prop_map(|(x, y, z)| V3::new(x, y, z).normalize())
    };
    (
        unit(),
        unit(),
        0.01..0.027f64,
        0.055..0.12f64,
        0.055..0.12f64,
    )
        .prop_filter("independent directions", |(d, e, ..)| {
            d.cross(e).norm() > 0.1
        })
        .prop_map(|(d, e, off, a, b)| {
            let e = (e - d * d.dot(&e)).normalize() * off;
            (e - d * a, e + d * b)
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        max_global_rejects: 100_000,
        ..ProptestConfig::default()
    })]

    /// The sphere's wrap is the geodesic, so the envelope theorem is exact. With h = 1e-6 m the
    /// central difference errs by `h^2 L''' / 6` (curvature 1/r = 33 /m: ~1e-8) plus rounding
    /// `eps L / h` (~1e-10): 1e-6 bounds both. The third derivative grows as the line nears the
    /// centre (the plane of the great circle then turns quickly), so lines within 1 cm of the
    /// centre are left out.
    #[test]
    fn sphere_gradient_matches_finite_differences((p1, p2) in end_points()) {
        prop_assume!(offset(&p1, &p2) > 0.01);
        let sphere = WrapSphere::new(0.03).unwrap();
        let result = sphere.wrap_line(&p1, &p2, Quadrant::All);
        let Some(w) = result.wrapped() else { return Ok(()) };
        let (g1, g2) = w.length_gradient(&p1, &p2);
        let length = |a: &V3, b: &V3| total(&sphere.wrap_line(a, b, Quadrant::All), a, b);
        let (f1, f2) = finite_difference(length, &p1, &p2, 1e-6);
        prop_assert!((g1 - f1).norm() < 1e-6 && (g2 - f2).norm() < 1e-6, "{g1} vs {f1}, {g2} vs {f2}");
    }

    /// A path in a plane normal to the cylinder axis is a shortest path whichever way OpenSim
    /// settles its tangent points (they are the exact tangents of the circle): the envelope
    /// theorem is exact, as for the sphere (lines within 1 cm of the axis left out likewise).
    #[test]
    fn cylinder_gradient_is_exact_for_paths_normal_to_the_axis(
        (p1, p2) in end_points(), z in -0.05..0.05f64, t in 0..2usize,
    ) {
        let (p1, p2) = (V3::new(p1.x, p1.y, z), V3::new(p2.x, p2.y, z));
        prop_assume!(offset(&V3::new(p1.x, p1.y, 0.0), &V3::new(p2.x, p2.y, 0.0)) > 0.01);
        // Dropping z can bring an end point next to the surface, where the tangent length
        // sqrt(rho^2 - R^2) has an unbounded third derivative and the central difference's
        // error h^2 L'''/6 exceeds the bound (an end 3e-5 m off the surface: about 3e-3). Keep
        // both ends at least 1 cm off the surface, as the sphere's are by construction.
        prop_assume!(p1.xy().norm() > 0.04 && p2.xy().norm() > 0.04);
        let tangency = [CylinderTangency::SingleWrap, CylinderTangency::Iterated][t];
        let cylinder = WrapCylinder::new(0.03, 0.2).unwrap();
        let result = cylinder.wrap_line(&p1, &p2, Quadrant::All, tangency);
        let Some(w) = result.wrapped() else { return Ok(()) };
        let (g1, g2) = w.length_gradient(&p1, &p2);
        let length = |a: &V3, b: &V3| total(&cylinder.wrap_line(a, b, Quadrant::All, tangency), a, b);
        let (f1, f2) = finite_difference(length, &p1, &p2, 1e-6);
        prop_assert!((g1 - f1).norm() < 1e-6 && (g2 - f2).norm() < 1e-6, "{g1} vs {f1}, {g2} vs {f2}");
    }
}

/// How far the envelope gradient is from finite differences of OpenSim's own length where its
/// paths are not shortest paths (a measurement for the module docs, not a pass/fail test; run
/// with `cargo test --release -p arthro-musculo --test wrap_derivative -- --ignored
/// --nocapture`). OpenSim's moment arms are the envelope gradient at its tangent points
/// (`tests/wrap_opensim.rs` checks that to 1e-14 m), so these are also the gaps between
/// OpenSim's moment arms and `-dL/dq` of OpenSim's lengths.
#[test]
#[ignore = "a measurement, printed"]
fn report_envelope_gradient_error_of_opensims_approximate_paths() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let cylinder = WrapCylinder::new(0.03, 0.2).unwrap();
    let ellipsoid = WrapEllipsoid::new(V3::new(0.025, 0.035, 0.045)).unwrap();
    type Wrap<'a> = Box<dyn Fn(&V3, &V3) -> WrapResult + 'a>;
    let shapes: [(&str, Wrap); 3] = [
        (
            "cylinder, single wrap",
            Box::new(|a, b| cylinder.wrap_line(a, b, Quadrant::All, CylinderTangency::SingleWrap)),
        ),
        (
            "cylinder, iterated",
            Box::new(|a, b| cylinder.wrap_line(a, b, Quadrant::All, CylinderTangency::Iterated)),
        ),
        (
            "ellipsoid, hybrid",
            Box::new(|a, b| ellipsoid.wrap_line(a, b, Quadrant::All, WrapMethod::Hybrid)),
        ),
    ];
    let mut runner = TestRunner::deterministic();
    let strategy = end_points();
    let cases: Vec<(V3, V3)> = (0..500)
        .map(|_| strategy.new_tree(&mut runner).unwrap().current())
        .collect();
    for (name, wrap) in &shapes {
        let mut errors: Vec<f64> = Vec::new();
        for (p1, p2) in &cases {
            let result = wrap(p1, p2);
            let Some(w) = result.wrapped() else { continue };
            let (g1, g2) = w.length_gradient(p1, p2);
            let length = |a: &V3, b: &V3| total(&wrap(a, b), a, b);
            let (f1, f2) = finite_difference(length, p1, p2, 1e-4);
            errors.push((g1 - f1).norm().max((g2 - f2).norm()));
        }
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        let p95 = errors[errors.len() * 95 / 100];
        let max = errors[errors.len() - 1];
        eprintln!(
            "{name}: {} wrapped cases, gradient error median {median:.1e}, 95th percentile {p95:.1e}, max {max:.1e}",
            errors.len()
        );
        assert!(max.is_finite());
    }
}
