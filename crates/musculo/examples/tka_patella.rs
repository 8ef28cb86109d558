//! The patellofemoral joint of the TKA model against lenhart2015's native one, at the native
//! knee's passive-flexion poses (muscles at 2 %, 0-90 deg every 10 deg, every coordinate as the
//! native sweep settles it).
//!
//! At each pose, along the line through the native patellofemoral centre of pressure in the
//! direction of the native contact force on the patella (from the trochlea toward the patella),
//! each surface's crossing nearest the centre of pressure is found (ray casts, ground frame,
//! mm): the native femoral cartilage and the femoral component, the native patellar cartilage and
//! the dome button. `trochlea` is the component's crossing minus the native cartilage's (positive:
//! the component stands proud of the native trochlea, toward the patella), `button` the native
//! patellar cartilage's crossing minus the button's (positive: the button stands proud of the
//! native patellar surface, toward the femur); their sum is how much more the TKA joint overlaps
//! than the native one there (positive: overstuffed, negative: a gap where the native surfaces
//! touch). The last columns evaluate both models' `pf_contact` at the same pose: the native
//! pair's force and deepest overlap, the TKA pair's force, elements in contact and deepest
//! depth (negative: the smallest gap). Printed first: the anterior-most points of the native
//! femoral cartilage and of the component, and the button's apex against the native patellar
//! surface on the button's axis.
//!
//! `cargo run --release -p arthro-musculo --example tka_patella [lenhart2015.osim [cams-dir]]`
use std::path::PathBuf;

use arthro_geometry::TriMesh;
use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl};
use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::model::Model;
use arthro_musculo::passive::{PassiveFlexion, PassiveFlexionOptions};
use arthro_musculo::tka::{TkaImplant, TkaPlacement, build_tka_model, default_button};
use arthro_musculo::{Kinematics, read_model};
use nalgebra::{Isometry3, Point3, Vector3};

/// A contact mesh of `model` (the casting or target mesh of the force `force`) in ground at
/// `kin`, mm.
fn mesh_in_ground(
    model: &Model,
    pair: &ArticularContactModel,
    kin: &Kinematics,
    casting: bool,
) -> TriMesh {
    let c = model
        .contacts
        .iter()
        .find(|c| c.name == pair.name)
        .expect("the contact force");
    let m = &model.contact_meshes[if casting {
        c.casting_mesh
    } else {
        c.target_mesh
    }];
    let path = m
        .mesh_file
        .resolved
        .as_ref()
        .expect("mesh file beside the model");
    // read_stl with LengthUnit::Metre returns millimetres.
    let (mesh, _) = read_stl(path, &StlOptions::new(LengthUnit::Metre)).expect("stl");
    let (pc, pt) = pair.mesh_poses(kin);
    let pose: Isometry3<f64> = if casting { pc } else { pt };
    let v = mesh
        .vertices()
        .iter()
        .map(|p| {
            let q = p.coords.component_mul(&m.scale_factors);
            Point3::from(pose.rotation * q + pose.translation.vector * 1000.0)
        })
        .collect();
    TriMesh::new(v, mesh.triangles().to_vec()).expect("mesh")
}

/// The parameter `t` of the crossing of `o + t d` with `mesh` nearest `t = 0` (Moller-Trumbore
/// on every triangle), or `None`.
fn nearest_crossing(mesh: &TriMesh, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let mut best: Option<f64> = None;
    for t in 0..mesh.len() {
        let [a, b, c] = mesh.corners(t);
        let (e1, e2) = (b.coords - a.coords, c.coords - a.coords);
        let p = d.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-14 {
            continue;
        }
        let s = o - a.coords;
        let u = s.dot(&p) / det;
        let q = s.cross(&e1);
        let v = d.dot(&q) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 {
            continue;
        }
        let tt = e2.dot(&q) / det;
        if best.is_none_or(|b| tt.abs() < b.abs()) {
            best = Some(tt);
        }
    }
    best
}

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
    let native = read_model(&osim).expect("model reads");
    let implant = TkaImplant::read_dir(&cams, default_button()).expect("implant");
    let placement = TkaPlacement::from_native(&native, &implant).expect("placement");
    let dir = std::env::temp_dir().join(format!("arthro-tka-patella-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let built = build_tka_model(&osim, &implant, &placement, &dir, "tka.osim").expect("TKA model");
    let tka = read_model(&built.osim).expect("TKA model reads");
    let pf_native = ArticularContactModel::from_model(&native, "pf_contact").expect("pf_contact");
    let pf_tka = ArticularContactModel::from_model(&tka, "pf_contact").expect("pf_contact");
    let frames = PassiveFlexion::new(
        &native,
        PassiveFlexionOptions {
            step: 10f64.to_radians(),
            ..PassiveFlexionOptions::default()
        },
    )
    .expect("sweep")
    .run(|_, _, _| {})
    .expect("native sweep");
    println!("button placement in patella_r: {:?}", placement.patellar);
    // The anterior-most points (femur_distal_r x, mm) of the native femoral cartilage and of the
    // placed component, each at the default pose (the femur's frame does not move with q).
    {
        let kin0 = Kinematics::new(&native, &native.default_coordinates()).expect("pose");
        let kin1 = Kinematics::new(&tka, &tka.default_coordinates()).expect("pose");
        let femur_frame = |model: &Model, kin: &Kinematics| {
            let b = model.body_index("femur_distal_r").expect("femur_distal_r");
            *kin.body_pose(b)
        };
        let reach = |model: &Model, pair: &ArticularContactModel, kin: &Kinematics| {
            let f = femur_frame(model, kin);
            let m = mesh_in_ground(model, pair, kin, false);
            m.vertices()
                .iter()
                .map(|p| (f.inverse() * Point3::from(p.coords / 1000.0)).x * 1000.0)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let (rn, rc) = (
            reach(&native, &pf_native, &kin0),
            reach(&tka, &pf_tka, &kin1),
        );
        println!(
            "anterior-most point, femur_distal_r x (mm): native cartilage {rn:.2}, component {rc:.2} ({:+.2})",
            rc - rn
        );
        // The button's apex against the native patellar surface on the button's axis: the
        // apex's height above the native surface's crossing of that axis (mm).
        let b = native.body_index("patella_r").expect("patella_r");
        let patella = kin0.body_pose(b);
        let axis = patella.rotation * (placement.patellar.isometry().rotation * Vector3::z());
        let origin = patella * Point3::from(placement.patellar.translation_m);
        let apex = origin.coords * 1000.0 + axis * implant.button.params().thickness_mm;
        let surface = mesh_in_ground(&native, &pf_native, &kin0, true);
        let t = nearest_crossing(&surface, &apex, &axis).expect("the axis crosses the cartilage");
        println!(
            "button apex above the native patellar surface on the button's axis: {:+.2} mm",
            -t
        );
    }
    println!(
        "flex_deg  trochlea_mm  button_mm  sum_mm | native: force_N overlap_mm | tka: force_N elements depth_mm"
    );
    for f in &frames {
        let kin_n = Kinematics::new(&native, &f.q).expect("native pose");
        // The same coordinate values on the TKA model (same names).
        let mut q_t = tka.default_coordinates();
        for (i, c) in tka.coordinates.iter().enumerate() {
            if let Some(j) = native.coordinate_index(&c.name) {
                q_t[i] = f.q[j];
            }
        }
        let kin_t = Kinematics::new(&tka, &q_t).expect("TKA pose");
        let rn = pf_native
            .evaluate(&kin_n, &mut pf_native.new_cache())
            .expect("native contact");
        let rt = pf_tka
            .evaluate(&kin_t, &mut pf_tka.new_cache())
            .expect("TKA contact");
        let overlap = rn
            .in_casting_frame
            .detail
            .cartilage()
            .map_or(f64::NAN, |c| {
                c.proximity.iter().copied().fold(0.0, f64::max)
            });
        let depth = rt
            .in_casting_frame
            .detail
            .rigid_on_layer()
            .map_or(f64::NAN, |r| {
                r.depth.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            });
        let offsets = rn.centre_of_pressure.map(|cop| {
            let o = cop * 1000.0;
            let d = rn.force.normalize();
            let start = o - d * 20.0;
            let cross = |m: &TriMesh| nearest_crossing(m, &start, &d).map(|t| t - 20.0);
            let fc = cross(&mesh_in_ground(&native, &pf_native, &kin_n, false));
            let pc = cross(&mesh_in_ground(&native, &pf_native, &kin_n, true));
            let fk = cross(&mesh_in_ground(&tka, &pf_tka, &kin_t, false));
            let bk = cross(&mesh_in_ground(&tka, &pf_tka, &kin_t, true));
            match (fc, pc, fk, bk) {
                (Some(fc), Some(pc), Some(fk), Some(bk)) => (fk - fc, pc - bk),
                _ => (f64::NAN, f64::NAN),
            }
        });
        let (tr, bu) = offsets.unwrap_or((f64::NAN, f64::NAN));
        println!(
            "{:6.0}    {tr:+8.2}    {bu:+8.2}   {:+7.2} | {:8.1} {overlap:8.3} | {:8.1} {:6} {depth:+8.3}",
            f.flexion.to_degrees(),
            tr + bu,
            rn.force.norm(),
            rt.force.norm(),
            rt.in_casting_frame.contacting,
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
