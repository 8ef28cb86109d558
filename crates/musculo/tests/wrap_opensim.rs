//! Wrapping against OpenSim 4.6: the cases of `reference/wrap_*.csv`, written by
//! `scripts/wrap_reference.py` with the OpenSim API (a wrap object on ground with a random pose
//! and quadrant, a two-point path with one PathWrap over it).

use std::collections::HashMap;

use arthro_musculo::wrap::{
    CylinderTangency, Quadrant, WrapCylinder, WrapEllipsoid, WrapMethod, WrapResult, WrapSphere,
};
use nalgebra::{Matrix3, Vector3};

/// One reference case: the CSV row by column name.
struct Case(HashMap<String, String>);

impl Case {
    fn f(&self, key: &str) -> f64 {
        self.0[key]
            .parse()
            .unwrap_or_else(|_| panic!("column {key}: {}", self.0[key]))
    }
    fn v(&self, prefix: &str) -> Vector3<f64> {
        Vector3::new(
            self.f(&format!("{prefix}_x")),
            self.f(&format!("{prefix}_y")),
            self.f(&format!("{prefix}_z")),
        )
    }
    fn quadrant(&self) -> Quadrant {
        Quadrant::parse(&self.0["quadrant"]).unwrap()
    }
    fn wrapped(&self) -> bool {
        self.0["wrapped"] == "1"
    }
    fn id(&self) -> String {
        format!(
            "case {} (quadrant {}, method {})",
            self.0["case"], self.0["quadrant"], self.0["method"]
        )
    }
}

fn read_cases(kind: &str) -> Vec<Case> {
    let path = format!("{}/reference/wrap_{kind}.csv", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            Case(
                header
                    .iter()
                    .cloned()
                    .zip(l.split(',').map(str::to_string))
                    .collect(),
            )
        })
        .collect()
}

/// SimTK's `setRotationToBodyFixedXYZ`: `R = Rx(a) Ry(b) Rz(c)`.
fn body_fixed_xyz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), b);
    let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), c);
    (rx * ry * rz).into_inner()
}

/// Compare one case: wrap or not, tangent points and total length within `tol` (m).
fn check(case: &Case, result: &WrapResult, tol: f64, worst: &mut f64, failures: &mut Vec<String>) {
    let (p1, p2) = (case.v("p1"), case.v("p2"));
    let opensim_length = case.f("length");
    match (case.wrapped(), result) {
        (true, WrapResult::Wrapped(w)) => {
            let d1 = (w.tangent1 - case.v("r1")).norm();
            let d2 = (w.tangent2 - case.v("r2")).norm();
            // OpenSim's ellipsoid polyline is NaN in rare cases (see `WrapEllipsoid::wrap_line`);
            // agreeing on NaN counts as agreeing.
            let diff = |a: f64, b: f64| {
                if a.is_nan() && b.is_nan() {
                    0.0
                } else {
                    (a - b).abs()
                }
            };
            let dl = diff(w.total_length(&p1, &p2), opensim_length);
            let ds = diff(w.surface_length, case.f("surface_length"));
            *worst = worst.max(d1).max(d2).max(dl).max(ds);
            if !(d1 < tol && d2 < tol && dl < tol && ds < tol) {
                failures.push(format!(
                    "{}: tangent points off by {d1:.3e}, {d2:.3e} m, length by {dl:.3e} m, surface by {ds:.3e} m",
                    case.id()
                ));
            }
        }
        (false, WrapResult::NoWrap | WrapResult::InsideSurface) => {
            let dl = ((p2 - p1).norm() - opensim_length).abs();
            *worst = worst.max(dl);
            if dl >= tol {
                failures.push(format!("{}: straight length off by {dl:.3e} m", case.id()));
            }
        }
        (expected, got) => failures.push(format!(
            "{}: OpenSim wrapped = {expected}, arthro gave {got:?}",
            case.id()
        )),
    }
}

#[test]
fn reference_frames_follow_opensim_body_fixed_xyz() {
    for kind in ["cylinder", "sphere"] {
        for case in read_cases(kind) {
            let r = body_fixed_xyz(case.f("rot_x"), case.f("rot_y"), case.f("rot_z"));
            let t = case.v("trans");
            for p in ["p1", "p2"] {
                let local = r.transpose() * (case.v(&format!("{p}_ground")) - t);
                assert!((local - case.v(p)).norm() < 1e-14, "{kind} {}", case.id());
            }
        }
    }
}

#[test]
fn cylinder_matches_opensim_within_1e_6_m() {
    let cases = read_cases("cylinder");
    let mut worst = 0.0f64;
    let mut wrapped = 0;
    let mut failures = Vec::new();
    for case in &cases {
        let cylinder = WrapCylinder::new(case.f("dim0"), case.f("dim1")).unwrap();
        let result = cylinder.wrap_line(
            &case.v("p1"),
            &case.v("p2"),
            case.quadrant(),
            CylinderTangency::SingleWrap,
        );
        check(case, &result, 1e-6, &mut worst, &mut failures);
        wrapped += usize::from(case.wrapped());
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(
        wrapped > 50 && cases.len() - wrapped > 10,
        "reference covers both outcomes"
    );
    eprintln!(
        "cylinder: {} cases, {wrapped} wrapped, worst difference {worst:.2e} m",
        cases.len()
    );
}

#[test]
fn cylinder_on_a_path_with_two_wraps_matches_opensim_within_1e_6_m() {
    let cases = read_cases("cylinder_two_wraps");
    let mut worst = 0.0f64;
    let mut wrapped = 0;
    let mut failures = Vec::new();
    for case in &cases {
        let cylinder = WrapCylinder::new(case.f("dim0"), case.f("dim1")).unwrap();
        let result = cylinder.wrap_line(
            &case.v("p1"),
            &case.v("p2"),
            case.quadrant(),
            CylinderTangency::Iterated,
        );
        check(case, &result, 1e-6, &mut worst, &mut failures);
        wrapped += usize::from(case.wrapped());
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(
        wrapped > 50 && cases.len() - wrapped > 10,
        "reference covers both outcomes"
    );
    eprintln!(
        "cylinder, two wraps: {} cases, {wrapped} wrapped, worst difference {worst:.2e} m",
        cases.len()
    );
}

/// OpenSim 4.6's far-side branch of `WrapSphere::wrapLine`: with a quadrant constraint that
/// sends the path the far way round, OpenSim sets the surface length to `-r (2 pi - theta)`, and
/// the path's total length comes out negative. arthro keeps that number (its `wrap_line` docs
/// say so); the reference is OpenSim's own, printed by `scripts/sphere_far_side_reference.py`
/// for the case proptest found in `tests/wrap_properties.rs`.
#[test]
fn sphere_far_side_wrap_is_opensims_negative_length() {
    const OPENSIM_LENGTH_M: f64 = -0.07015757931066055;
    let p1 = Vector3::new(
        -0.015901980117925013,
        0.0019287100113390687,
        -0.026702985364955988,
    );
    let p2 = Vector3::new(
        0.015901980117925013,
        0.034198543063157436,
        0.007945266737321804,
    );
    let result = WrapSphere::new(0.03)
        .unwrap()
        .wrap_line(&p1, &p2, Quadrant::NegY);
    let WrapResult::Wrapped(w) = &result else {
        panic!("OpenSim wraps this path: {result:?}");
    };
    assert!(w.surface_length < 0.0, "{w:?}");
    let length = w.total_length(&p1, &p2);
    assert!(
        (length - OPENSIM_LENGTH_M).abs() <= 1e-12,
        "arthro {length} m, OpenSim 4.6 {OPENSIM_LENGTH_M} m"
    );
}

#[test]
fn sphere_matches_opensim_within_1e_6_m() {
    let cases = read_cases("sphere");
    let mut worst = 0.0f64;
    let mut wrapped = 0;
    let mut failures = Vec::new();
    for case in &cases {
        let sphere = WrapSphere::new(case.f("dim0")).unwrap();
        let result = sphere.wrap_line(&case.v("p1"), &case.v("p2"), case.quadrant());
        check(case, &result, 1e-6, &mut worst, &mut failures);
        wrapped += usize::from(case.wrapped());
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(
        wrapped > 50 && cases.len() - wrapped > 10,
        "reference covers both outcomes"
    );
    eprintln!(
        "sphere: {} cases, {wrapped} wrapped, worst difference {worst:.2e} m",
        cases.len()
    );
}

/// The issue allows 1e-4 m for the ellipsoid (an iterative method); this code follows OpenSim's
/// iterations step by step and agrees to rounding, so the test holds it to 1e-6 m as well.
#[test]
fn ellipsoid_matches_opensim_within_1e_6_m() {
    let cases = read_cases("ellipsoid");
    let mut worst = 0.0f64;
    let mut wrapped = 0;
    let mut failures = Vec::new();
    for case in &cases {
        let radii = Vector3::new(case.f("dim0"), case.f("dim1"), case.f("dim2"));
        let ellipsoid = WrapEllipsoid::new(radii).unwrap();
        let result = ellipsoid.wrap_line(
            &case.v("p1"),
            &case.v("p2"),
            case.quadrant(),
            WrapMethod::parse(&case.0["method"]).unwrap(),
        );
        check(case, &result, 1e-6, &mut worst, &mut failures);
        wrapped += usize::from(case.wrapped());
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(
        wrapped > 50 && cases.len() - wrapped > 10,
        "reference covers both outcomes"
    );
    eprintln!(
        "ellipsoid: {} cases, {wrapped} wrapped, worst difference {worst:.2e} m",
        cases.len()
    );
}

/// OpenSim's moment arm of a path from ground over the wrap object to a body turning about a
/// pin, against `-dL/dq` from the envelope gradient: `-(g2 . (axis x (p2 - pivot)))`.
fn check_moment_arms(name: &str, wrap: impl Fn(&Case, &Vector3<f64>, &Vector3<f64>) -> WrapResult) {
    let cases = read_cases(&format!("{name}_moment_arms"));
    let (mut worst_length, mut worst_arm) = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for case in &cases {
        let (p1, p2) = (case.v("p1"), case.v("p2"));
        let velocity = case.v("axis").cross(&(p2 - case.v("pivot")));
        let result = wrap(case, &p1, &p2);
        let (length, g2) = match &result {
            WrapResult::Wrapped(w) => (w.total_length(&p1, &p2), w.length_gradient(&p1, &p2).1),
            _ => ((p2 - p1).norm(), (p2 - p1).normalize()),
        };
        if result.wrapped().is_some() != case.wrapped() {
            failures.push(format!(
                "{}: OpenSim wrapped = {}, arthro gave {result:?}",
                case.id(),
                case.wrapped()
            ));
            continue;
        }
        let dl = (length - case.f("length")).abs();
        let da = (-g2.dot(&velocity) - case.f("moment_arm")).abs();
        worst_length = worst_length.max(dl);
        worst_arm = worst_arm.max(da);
        if dl >= 1e-6 || da >= 1e-6 {
            failures.push(format!(
                "{}: length off by {dl:.3e} m, moment arm by {da:.3e} m",
                case.id()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    eprintln!(
        "{name} moment arms: {} cases, worst length {worst_length:.2e} m, moment arm {worst_arm:.2e} m",
        cases.len()
    );
}

#[test]
fn moment_arms_are_opensims_within_1e_6_m() {
    check_moment_arms("cylinder", |c, p1, p2| {
        let cylinder = WrapCylinder::new(c.f("dim0"), c.f("dim1")).unwrap();
        cylinder.wrap_line(p1, p2, c.quadrant(), CylinderTangency::SingleWrap)
    });
    check_moment_arms("cylinder_two_wraps", |c, p1, p2| {
        let cylinder = WrapCylinder::new(c.f("dim0"), c.f("dim1")).unwrap();
        cylinder.wrap_line(p1, p2, c.quadrant(), CylinderTangency::Iterated)
    });
    check_moment_arms("ellipsoid", |c, p1, p2| {
        let radii = Vector3::new(c.f("dim0"), c.f("dim1"), c.f("dim2"));
        WrapEllipsoid::new(radii)
            .unwrap()
            .wrap_line(p1, p2, c.quadrant(), WrapMethod::Hybrid)
    });
    check_moment_arms("sphere", |c, p1, p2| {
        WrapSphere::new(c.f("dim0"))
            .unwrap()
            .wrap_line(p1, p2, c.quadrant())
    });
}
