//! The real CAMS-Knee (Innex FIXUC) contact surfaces at a gait-like axial force.
//!
//! Skips with a printed reason when `/work/shared/data/implants/cams-innex/` is absent.

use std::path::Path;

use arthro_contact::{
    ContactModel, FemoralSurface, FreglyLaw, InsertLayer, LinearLaw, PressureLaw, Thickness,
};
use arthro_geometry::{JointCoordinates, LengthUnit, StlOptions, read_stl};
use nalgebra::Vector3;

const DIR: &str = "/work/shared/data/implants/cams-innex";

fn load<L: PressureLaw>(law: L) -> Option<ContactModel<L>> {
    let dir = Path::new(DIR);
    let femur = dir.join("femur_implant_Mplus_JWI_contact.stl");
    let insert = dir.join("tibia_inlay_JWI_contact.stl");
    if !femur.exists() || !insert.exists() {
        println!("skipped: CAMS-Knee surfaces not found in {DIR}");
        return None;
    }
    let opts = StlOptions::new(LengthUnit::Metre);
    let (femur, _) = read_stl(&femur, &opts).unwrap();
    let (insert, _) = read_stl(&insert, &opts).unwrap();
    let mut layer = InsertLayer::new(&insert, Thickness::Uniform(6.0)).unwrap();
    let flipped = layer.orient_toward(&Vector3::z());
    println!(
        "insert: {} triangles, normals flipped: {flipped:?}; femur: {} triangles",
        insert.len(),
        femur.len()
    );
    Some(ContactModel::new(
        layer,
        FemoralSurface::new(&femur).unwrap(),
        law,
    ))
}

/// The SI offset (mm) giving `target` N of axial force at flexion `fe` (deg), the .osim's
/// neutral AP (femoral origin 8 mm posterior of the tibial origin) and no other rotation, by
/// bisection on [18.5, 25] mm (clear of the insert at 25 mm; at 18.5 mm about 1 mm deep, within
/// the 3 mm search window, at 0 deg; raised in 0.25 mm steps where it is deeper than that).
fn si_for_force<L: PressureLaw>(
    model: &ContactModel<L>,
    fe: f64,
    target: f64,
) -> (f64, arthro_contact::ContactResult) {
    let mut cache = model.new_cache();
    let mut try_eval = |si: f64| {
        let q = JointCoordinates::from_degrees_mm(fe, 0.0, 0.0, 0.0, -8.0, si);
        model.evaluate(&q.to_pose(), &mut cache)
    };
    // At 30 deg of flexion, 18.5 mm puts parts of the femur more than the window deep
    // (ContactError::DeepOverlap): start the bracket at the first 0.25 mm step within reach.
    let mut lo = 18.5;
    while try_eval(lo).is_err() {
        lo += 0.25;
        assert!(lo < 25.0);
    }
    let mut eval = |si: f64| try_eval(si).unwrap();
    let mut hi = 25.0;
    assert!(eval(lo).total.axial_force() > target);
    assert!(eval(hi).total.axial_force() < target);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if eval(mid).total.axial_force() > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, eval(lo))
}

fn report(name: &str, fe: f64, si: f64, r: &arthro_contact::ContactResult) {
    let cop = |c: Option<nalgebra::Point3<f64>>| {
        c.map(|p| format!("({:.1}, {:.1}, {:.1})", p.x, p.y, p.z))
            .unwrap_or_else(|| "-".into())
    };
    println!(
        "| {name} | {fe} | {si:.3} | {:.0} / {:.0} | {:.0} / {:.0} | {:.1} / {:.1} | {} | {} | {} |",
        r.medial.axial_force(),
        r.lateral.axial_force(),
        r.medial.area,
        r.lateral.area,
        r.medial.peak_pressure,
        r.lateral.peak_pressure,
        cop(r.medial.cop),
        cop(r.lateral.cop),
        r.total.active_elements,
    );
}

fn check(r: &arthro_contact::ContactResult) {
    assert!((r.total.axial_force() - 2000.0).abs() < 1.0);
    // Plausibility band: the 10-30 MPa reported for gait, widened by the -40 % / +40 % by
    // which linear EF peaks differ from FE for conforming inserts (papers.md, CalculiX notes).
    assert!(
        r.total.peak_pressure > 6.0 && r.total.peak_pressure < 42.0,
        "peak {} MPa",
        r.total.peak_pressure
    );
    // Both condyles carry load on this symmetric placement.
    assert!(r.medial.axial_force() > 100.0 && r.lateral.axial_force() > 100.0);
}

#[test]
fn cams_knee_surfaces_give_gait_like_pressures_at_2000_n() {
    let Some(linear) = load(LinearLaw::new(463.0, 0.46).unwrap()) else {
        return;
    };
    let Some(fregly) = load(FreglyLaw::default()) else {
        return;
    };
    println!(
        "| law | fe deg | si mm | F med / lat N | area med / lat mm2 | peak med / lat MPa | CoP med mm | CoP lat mm | active |"
    );
    for fe in [0.0, 15.0, 30.0] {
        let (si, r) = si_for_force(&linear, fe, 2000.0);
        report("linear E 463", fe, si, &r);
        check(&r);
        let (si, r) = si_for_force(&fregly, fe, 2000.0);
        report("Fregly 2008", fe, si, &r);
        check(&r);
    }
}
