//! Per-side geometry of the placed CAMS-Knee Innex femoral component against lenhart2015's native
//! femoral cartilage, both in `femur_distal_r` (mm): for each condyle (split at the native
//! cartilage's medio-lateral midpoint, body `z`; `+z` lateral, right knee) and each flexion angle
//! `t`, the surface's extreme point along `d(t) = (-sin t, -cos t, 0)` (distal at 0 deg, posterior
//! at 90 deg: where the tibia meets the condyle at that flexion, to first order), its reach `p.d`
//! and its `z`. The difference component minus native per side shows whether the component stands
//! proud of (or short of) one condyle relative to the other; the line through the two posterior
//! condyle extremes gives the posterior condylar axis's angle to body `z` (internal/external
//! rotation) and, with the distal extremes, the distal condylar line's angle (varus/valgus).
//!
//! `cargo run --release -p arthro-musculo --example tka_condyles [lenhart2015.osim [cams-dir]]`
use std::path::PathBuf;

use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl};
use arthro_musculo::read_model;
use arthro_musculo::tka::{TkaImplant, TkaPlacement, default_button};
use nalgebra::Vector3;

fn main() {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().collect();
    let osim = args.get(1).map_or_else(
        || manifest.join("data/lenhart2015/lenhart2015.osim"),
        PathBuf::from,
    );
    let cams = args
        .get(2)
        .map_or_else(|| manifest.join("data/cams-innex"), PathBuf::from);
    let model = read_model(&osim).expect("model reads");
    let implant = TkaImplant::read_dir(&cams, default_button()).expect("implant");
    let placement = TkaPlacement::from_native(&model, &implant).expect("placement");
    // Native femoral cartilage (target of tf_contact) in the body frame (mm).
    let tf = model
        .contacts
        .iter()
        .find(|c| c.name == "tf_contact")
        .expect("tf_contact");
    let m = &model.contact_meshes[tf.target_mesh];
    let path = m.mesh_file.resolved.as_ref().expect("native femoral mesh");
    let (mesh, _) = read_stl(path, &StlOptions::new(LengthUnit::Metre)).expect("stl");
    let pose = model.frames[m.frame].in_body * m.in_frame;
    let native: Vec<Vector3<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| {
            // read_stl with LengthUnit::Metre returns millimetres.
            let q = p.coords.component_mul(&m.scale_factors);
            pose.rotation * q + pose.translation.vector * 1000.0
        })
        .collect();
    let fem = placement.femoral.isometry();
    let comp: Vec<Vector3<f64>> = implant
        .femoral_mm
        .vertices()
        .iter()
        .map(|p| fem.rotation * p.coords + fem.translation.vector * 1000.0)
        .collect();
    let zmid = |v: &[Vector3<f64>]| {
        let lo = v.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let hi = v.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi, 0.5 * (lo + hi))
    };
    let (nlo, nhi, split) = zmid(&native);
    let (clo, chi, cmid) = zmid(&comp);
    println!("femoral placement: {:?}", placement.femoral);
    println!(
        "medio-lateral extent z (mm): native cartilage {nlo:.1}..{nhi:.1}, component {clo:.1}..{chi:.1} (mid {cmid:.1}); split at z = {split:.1}"
    );
    // Extreme point along d restricted to one side.
    let extreme = |v: &[Vector3<f64>], lateral: bool, d: &Vector3<f64>| {
        v.iter()
            .filter(|p| (p.z > split) == lateral)
            .map(|p| (p.dot(d), *p))
            .fold((f64::NEG_INFINITY, Vector3::zeros()), |a, b| {
                if b.0 > a.0 { b } else { a }
            })
    };
    println!(
        "flex_deg side   native_reach  native_xyz              comp_reach  comp_xyz                comp-native"
    );
    let mut axis = Vec::new();
    for deg in [0.0_f64, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0] {
        let t = deg.to_radians();
        let d = Vector3::new(-t.sin(), -t.cos(), 0.0);
        let mut row = Vec::new();
        for lateral in [false, true] {
            let (rn, pn) = extreme(&native, lateral, &d);
            let (rc, pc) = extreme(&comp, lateral, &d);
            println!(
                "{deg:6.0}   {}  {rn:8.2}  ({:6.1} {:6.1} {:6.1})  {rc:8.2}  ({:6.1} {:6.1} {:6.1})  {:+6.2}",
                if lateral { "lat" } else { "med" },
                pn.x,
                pn.y,
                pn.z,
                pc.x,
                pc.y,
                pc.z,
                rc - rn
            );
            row.push((pn, pc));
        }
        axis.push((deg, row));
    }
    // Condylar lines: angle of (lateral - medial) extreme to body z, in the plane normal to d.
    println!("condylar line through the two extremes at each angle (deg):");
    println!("flex_deg  native: rot_about_d  component: rot_about_d  difference");
    for (deg, row) in &axis {
        let t = deg.to_radians();
        // In-plane direction perpendicular to z and d: e = d x z.
        let d = Vector3::new(-t.sin(), -t.cos(), 0.0);
        let ang = |m: &Vector3<f64>, l: &Vector3<f64>| {
            let v = l - m;
            // rise along d per medio-lateral run (positive: lateral stands farther along d)
            v.dot(&d).atan2(v.z).to_degrees()
        };
        let an = ang(&row[0].0, &row[1].0);
        let ac = ang(&row[0].1, &row[1].1);
        println!(
            "{deg:6.0}    {an:+8.2}             {ac:+8.2}               {:+6.2}",
            ac - an
        );
    }
}
