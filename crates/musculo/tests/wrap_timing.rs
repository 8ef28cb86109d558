//! Time per `wrap_line` call (a measurement, not a pass/fail test; run with
//! `cargo test --release -p arthro-musculo --test wrap_timing -- --ignored --nocapture`).

use std::hint::black_box;
use std::time::Instant;

use arthro_musculo::wrap::{
    CylinderTangency, Quadrant, WrapCylinder, WrapEllipsoid, WrapMethod, WrapResult, WrapSphere,
};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// 1000 wrapped segments over a 3 cm object: end points 6 to 10 cm out, lines 1 cm from the
/// centre, in turning directions.
fn segments() -> Vec<(V3, V3)> {
    (0..1000)
        .map(|i| {
            let a = i as f64 * 0.7;
            let b = i as f64 * 0.31;
            let d = V3::new(a.cos() * b.cos(), a.sin() * b.cos(), b.sin());
            let e = d.cross(&V3::new(0.3, 0.5, 0.8)).normalize() * 0.01;
            (e - d * (0.06 + 0.04 * (a.sin() * 0.5 + 0.5)), e + d * 0.08)
        })
        .collect()
}

fn time(name: &str, f: impl Fn(&V3, &V3) -> WrapResult) {
    let segs = segments();
    let start = Instant::now();
    let mut wrapped = 0;
    for (p1, p2) in &segs {
        wrapped += usize::from(black_box(f(p1, p2)).wrapped().is_some());
    }
    let per = start.elapsed().as_secs_f64() / segs.len() as f64;
    eprintln!(
        "{name}: {:.2} us per call ({wrapped} of {} wrapped)",
        per * 1e6,
        segs.len()
    );
    assert!(wrapped > 0);
}

#[test]
#[ignore = "a measurement, printed"]
fn report_time_per_wrap() {
    let cylinder = WrapCylinder::new(0.03, 0.3).unwrap();
    let ellipsoid = WrapEllipsoid::new(V3::new(0.025, 0.03, 0.035)).unwrap();
    let sphere = WrapSphere::new(0.03).unwrap();
    time("cylinder, single wrap", |a, b| {
        cylinder.wrap_line(a, b, Quadrant::All, CylinderTangency::SingleWrap)
    });
    time("cylinder, iterated", |a, b| {
        cylinder.wrap_line(a, b, Quadrant::All, CylinderTangency::Iterated)
    });
    for m in [WrapMethod::Hybrid, WrapMethod::Midpoint, WrapMethod::Axial] {
        time(&format!("ellipsoid, {m:?}"), |a, b| {
            ellipsoid.wrap_line(a, b, Quadrant::All, m)
        });
    }
    time("sphere", |a, b| sphere.wrap_line(a, b, Quadrant::All));
}
