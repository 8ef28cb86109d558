//! Properties of the wrap geometry that hold whatever OpenSim's numbers are: a wrapped path is
//! never shorter than the straight line (but for the sphere's far-side branch, where OpenSim's
//! length is negative), swapping the end points gives the same path backwards,
//! and the length is continuous where a wrap engages.

use arthro_musculo::wrap::{
    CylinderTangency, Quadrant, WrapCylinder, WrapEllipsoid, WrapMethod, WrapResult, WrapSphere,
};
use nalgebra::Vector3;
use proptest::prelude::*;

type V3 = Vector3<f64>;

const QUADRANTS: [Quadrant; 7] = [
    Quadrant::All,
    Quadrant::PosX,
    Quadrant::NegX,
    Quadrant::PosY,
    Quadrant::NegY,
    Quadrant::PosZ,
    Quadrant::NegZ,
];
const METHODS: [WrapMethod; 3] = [WrapMethod::Hybrid, WrapMethod::Midpoint, WrapMethod::Axial];
const TANGENCIES: [CylinderTangency; 2] =
    [CylinderTangency::SingleWrap, CylinderTangency::Iterated];

/// Total length of the segment `p1 -> p2` (m), wrapped or straight.
fn total(result: &WrapResult, p1: &V3, p2: &V3) -> f64 {
    match result {
        WrapResult::Wrapped(w) => w.total_length(p1, p2),
        _ => (p2 - p1).norm(),
    }
}

/// End points a few centimetres from a wrap object of about 3 cm, roughly on opposite sides so
/// that most lines cross it.
fn end_points() -> impl Strategy<Value = (V3, V3)> {
    let unit = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("a direction", |(x, y, z)| x * x + y * y + z * z > 0.01)
        .prop_map(|(x, y, z)| V3::new(x, y, z).normalize());
    let jitter =
        (-0.02..0.02f64, -0.02..0.02f64, -0.02..0.02f64).prop_map(|(x, y, z)| V3::new(x, y, z));
    (unit, 0.035..0.12f64, 0.035..0.12f64, jitter.clone(), jitter)
        .prop_map(|(d, r1, r2, j1, j2)| (d * r1 + j1, -d * r2 + j2))
}

fn cylinder() -> WrapCylinder {
    WrapCylinder::new(0.03, 0.2).unwrap()
}
fn ellipsoid() -> WrapEllipsoid {
    WrapEllipsoid::new(V3::new(0.025, 0.035, 0.045)).unwrap()
}
fn sphere() -> WrapSphere {
    WrapSphere::new(0.03).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The wrapped path is a connected curve from `p1` to `p2` (straight, on the surface,
    /// straight), so the triangle inequality bounds it below by the straight distance.
    #[test]
    fn wrapped_length_is_at_least_the_straight_distance(
        (p1, p2) in end_points(), q in 0..7usize, m in 0..3usize, t in 0..2usize,
    ) {
        let straight = (p2 - p1).norm();
        let cyl = cylinder().wrap_line(&p1, &p2, QUADRANTS[q], TANGENCIES[t]);
        prop_assert!(total(&cyl, &p1, &p2) >= straight - 1e-12, "cylinder {cyl:?}");
        let sph = sphere().wrap_line(&p1, &p2, QUADRANTS[q]);
        // OpenSim's far-side branch: a quadrant-constrained wrap the far way round has a
        // negative surface length, as OpenSim 4.6 computes it (`tests/wrap_opensim.rs`,
        // `sphere_far_side_wrap_is_opensims_negative_length`); only there may the bound fail.
        let far_side = matches!(&sph, WrapResult::Wrapped(w) if w.surface_length < 0.0);
        prop_assert!(!far_side || q != 0, "an unconstrained sphere went the far way: {sph:?}");
        prop_assert!(far_side || total(&sph, &p1, &p2) >= straight - 1e-12, "sphere {sph:?}");
        let ell = ellipsoid().wrap_line(&p1, &p2, QUADRANTS[q], METHODS[m]);
        let l = total(&ell, &p1, &p2);
        // NaN: OpenSim's polyline fails for grazing planes (documented on `wrap_line`).
        prop_assert!(l.is_nan() || l >= straight - 1e-12, "ellipsoid {ell:?}");
    }

    /// Swapping the end points gives the same path backwards: the same length and the tangent
    /// points exchanged. Exact (to rounding) for the sphere and the single-wrap cylinder; the
    /// iterated cylinder adjusts its two ends in turn and stops within 0.1 degree of tangency,
    /// which changes the length only at second order, `L (0.1 deg)^2 / 2 ~ 1.5e-7 m` for these
    /// paths of at most 0.3 m, so it is held to 1e-6 m. Unconstrained only: with a quadrant,
    /// OpenSim's cylinder picks the candidate pair from the side the first tangent point is on,
    /// and may then go round the other way when the ends are swapped.
    #[test]
    fn swapping_the_end_points_reverses_the_path((p1, p2) in end_points()) {
        for (tangency, tol) in [(CylinderTangency::SingleWrap, 1e-12), (CylinderTangency::Iterated, 1e-6)] {
            let fwd = cylinder().wrap_line(&p1, &p2, Quadrant::All, tangency);
            let back = cylinder().wrap_line(&p2, &p1, Quadrant::All, tangency);
            prop_assert!((total(&fwd, &p1, &p2) - total(&back, &p2, &p1)).abs() < tol, "{fwd:?} vs {back:?}");
        }
        let fwd = sphere().wrap_line(&p1, &p2, Quadrant::All);
        let back = sphere().wrap_line(&p2, &p1, Quadrant::All);
        prop_assert!((total(&fwd, &p1, &p2) - total(&back, &p2, &p1)).abs() < 1e-12);
        if let (Some(f), Some(b)) = (fwd.wrapped(), back.wrapped()) {
            prop_assert!((f.tangent1 - b.tangent2).norm() < 1e-12 && (f.tangent2 - b.tangent1).norm() < 1e-12);
        }
    }

    /// Where the wrap engages (the line just touches the surface) the wrapped length meets the
    /// straight one: a line passing `eps` inside the surface lengthens the path by
    /// `O(r eps^1.5)`; for `eps = 1e-6 r` that is below 1e-9 m for a 3 cm object.
    #[test]
    fn length_is_continuous_where_the_wrap_engages(
        theta in 0.0..std::f64::consts::TAU, z1 in -0.05..0.05f64,
        a in 0.04..0.12f64, b in 0.04..0.12f64, t in 0..2usize,
    ) {
        let r = 0.03;
        let grazing = r * (1.0 - 1e-6);
        let (n, along) = (V3::new(theta.cos(), theta.sin(), 0.0), V3::new(-theta.sin(), theta.cos(), 0.0));
        // A line in a plane normal to the cylinder axis at distance `grazing` from it.
        let (p1, p2) = (n * grazing - along * a + V3::z() * z1, n * grazing + along * b + V3::z() * z1);
        let cyl = cylinder().wrap_line(&p1, &p2, Quadrant::All, TANGENCIES[t]);
        let w = cyl.wrapped().expect("the line crosses the cylinder");
        prop_assert!(w.length_change(&p1, &p2) < 1e-9, "cylinder excess {}", w.length_change(&p1, &p2));
        // The same for the sphere (a line at distance `grazing` from its centre).
        let (p1, p2) = (n * grazing - along * a, n * grazing + along * b);
        let sph = sphere().wrap_line(&p1, &p2, Quadrant::All);
        let w = sph.wrapped().expect("the line crosses the sphere");
        prop_assert!(w.length_change(&p1, &p2) < 1e-9, "sphere excess {}", w.length_change(&p1, &p2));
    }

    /// The length is 1-Lipschitz in each end point for the sphere (its gradient is a unit
    /// vector, `WrapPath::length_gradient`), including across the point where the wrap engages.
    #[test]
    fn sphere_length_is_one_lipschitz_across_engagement(
        (p1, p2) in end_points(), dx in -1e-3..1e-3f64, dy in -1e-3..1e-3f64, dz in -1e-3..1e-3f64,
    ) {
        // End points that stay outside (an end point inside the surface drops the wrap).
        prop_assume!(p1.norm() > 0.032 && p2.norm() > 0.032);
        let dp = V3::new(dx, dy, dz);
        let l0 = total(&sphere().wrap_line(&p1, &p2, Quadrant::All), &p1, &p2);
        let p1b = p1 + dp;
        let l1 = total(&sphere().wrap_line(&p1b, &p2, Quadrant::All), &p1b, &p2);
        prop_assert!((l1 - l0).abs() <= dp.norm() * (1.0 + 1e-9) + 1e-15);
    }
}
