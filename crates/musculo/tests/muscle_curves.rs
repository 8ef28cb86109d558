//! The Millard 2012 curves and the rigid-tendon fibre against OpenSim 4.6
//! (`scripts/muscle_curves_reference.py`): `reference/millard_curves.csv` (the active and
//! passive force-length curves' values and slopes, OpenSim's defaults, lenhart2015's active
//! curve with `minimum_value` 0, a passive curve with every optional property given) and
//! `reference/lenhart2015_fibers.csv` (every lenhart2015 muscle at three poses with the tendon
//! rigid: normalised fibre length, pennation, both multipliers at OpenSim's path length).

mod common;

use std::path::PathBuf;

use arthro_musculo::muscle_curves::{
    ActiveForceLengthCurve, FiberForceLengthCurve, RigidTendonFiber,
};

fn reference(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("reference")
        .join(name);
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn curves_equal_opensim() {
    let curve = |name: &str| match name {
        "active_default" => ActiveForceLengthCurve::default().curve(),
        "active_min0" => ActiveForceLengthCurve {
            minimum_value: 0.0,
            ..Default::default()
        }
        .curve(),
        "passive_default" => FiberForceLengthCurve::default().curve(),
        "passive_given" => FiberForceLengthCurve {
            strain_at_zero_force: 0.05,
            strain_at_one_norm_force: 0.6,
            stiffness_at_low_force: Some(0.3),
            stiffness_at_one_norm_force: Some(3.5),
            curviness: Some(0.6),
        }
        .curve(),
        other => panic!("unknown curve {other}"),
    };
    let text = reference("millard_curves.csv");
    let (mut worst_value, mut worst_slope, mut n) = (0.0f64, 0.0f64, 0);
    for line in text.lines().skip(1).filter(|l| !l.is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let x: f64 = f[1].parse().unwrap();
        let (value, slope): (f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        let (y, s) = curve(f[0]).value_and_slope(x);
        worst_value = worst_value.max((y - value).abs());
        worst_slope = worst_slope.max((s - slope).abs() / (1.0 + slope.abs()));
        n += 1;
    }
    assert_eq!(n, 404);
    println!("{n} points: value {worst_value:.1e}, slope {worst_slope:.1e} relative");
    // Both are the same Bézier curves evaluated to rounding: the parameter u solved by Newton's
    // method to 1e-15 in either code.
    assert!(worst_value < 1e-12, "{worst_value}");
    assert!(worst_slope < 1e-9, "{worst_slope}");
}

#[test]
fn rigid_tendon_fibres_equal_opensim_on_lenhart2015() {
    let Some(osim) = common::lenhart_osim() else {
        return;
    };
    let model = arthro_musculo::read_model(&osim).unwrap();
    let text = reference("lenhart2015_fibers.csv");
    let mut worst = [0.0f64; 4];
    let mut n = 0;
    for line in text.lines().skip(1).filter(|l| !l.is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let muscle = model.muscles.iter().find(|m| m.name == f[2]).unwrap();
        let v: Vec<f64> = f[3..].iter().map(|s| s.parse().unwrap()).collect();
        let fiber = RigidTendonFiber::new(muscle, v[0]);
        let ours = [
            fiber.norm_fiber_length,
            fiber.cos_pennation,
            fiber.active_multiplier,
            fiber.passive_multiplier,
        ];
        for k in 0..4 {
            let d = (ours[k] - v[k + 1]).abs();
            worst[k] = worst[k].max(d);
            assert!(
                d < 1e-12,
                "{} pose {}: quantity {k}: {} vs {}",
                f[2],
                f[0],
                ours[k],
                v[k + 1]
            );
        }
        n += 1;
    }
    assert_eq!(n, 3 * 44);
    println!("{n} muscle poses: fibre length, cos pennation, active, passive: {worst:?}");
}
