//! The TKA version of lenhart2015 (`arthro_musculo::tka`): written, read back by arthro's
//! reader, the contacts and meshes found, no cruciate left, and the components where the
//! placement rule says, checked against numbers taken from the source files (the native
//! cartilage meshes, the CAMS-Knee model's default seat), not against the placement code.

mod common;

use std::path::{Path, PathBuf};

use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl};
use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::model::ContactMesh;
use arthro_musculo::tka::{TkaImplant, TkaPlacement, build_tka_model, default_button};
use arthro_musculo::{Model, read_model};
use nalgebra::{Point3, Vector3};

fn cams_dir() -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let candidates = [
        manifest.join("data/cams-innex"),
        manifest.join("../../../shared/data/implants/cams-innex"),
    ];
    let found = candidates
        .iter()
        .find(|d| d.join("cams_Mplus_right_contact.osim").exists())
        .cloned();
    if found.is_none() {
        assert!(
            !std::env::var("CI").is_ok_and(|v| v == "true"),
            "the CAMS-Knee Innex surfaces are missing (CI=true: fails)"
        );
        println!("skipped: no CAMS-Knee Innex folder");
    }
    found
}

/// Vertices of a contact mesh in its body's frame (m), read from the file the model names.
fn in_body(model: &Model, m: &ContactMesh) -> Vec<Vector3<f64>> {
    let path = m.mesh_file.resolved.as_ref().expect("mesh resolves");
    // Read in millimetres-as-metres: LengthUnit::Millimetre keeps the file's numbers.
    let (mesh, _) = read_stl(path, &StlOptions::new(LengthUnit::Millimetre)).unwrap();
    let pose = model.frames[m.frame].in_body * m.in_frame;
    mesh.vertices()
        .iter()
        .map(|p| (pose * Point3::from(p.coords)).coords)
        .collect()
}

fn mesh<'a>(model: &'a Model, name: &str) -> &'a ContactMesh {
    model
        .contact_meshes
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no contact mesh {name}"))
}

fn min_by(v: &[Vector3<f64>], k: usize) -> f64 {
    v.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min)
}

fn max_by(v: &[Vector3<f64>], k: usize) -> f64 {
    v.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max)
}

struct Built {
    native: Model,
    tka: Model,
    placement: TkaPlacement,
    _dir: tempfile::TempDir,
    osim: PathBuf,
}

fn build(slope_rad: f64) -> Option<Built> {
    let lenhart = common::lenhart_osim()?;
    let cams = cams_dir()?;
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope(slope_rad);
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    println!(
        "slope {slope_rad} rad, initial gaps at the default pose: {:?}",
        built.gaps
    );
    let tka = read_model(&built.osim).unwrap();
    Some(Built {
        native,
        tka,
        placement,
        osim: built.osim,
        _dir: dir,
    })
}

#[test]
fn tka_model_reads_back_with_its_contacts_meshes_and_no_cruciates() {
    let Some(b) = build(0.0) else { return };
    let (native, tka) = (&b.native, &b.tka);
    // Contacts found by name, on the renamed meshes, non-lumped.
    for (force, target, casting) in [
        ("tf_contact", "femur_component", "tibia_inlay"),
        ("pf_contact", "femur_component", "patella_button"),
    ] {
        let c = tka.contacts.iter().find(|c| c.name == force).unwrap();
        assert_eq!(tka.contact_meshes[c.target_mesh].name, target);
        assert_eq!(tka.contact_meshes[c.casting_mesh].name, casting);
        assert!(!c.use_lumped_contact_model);
        ArticularContactModel::from_model(tka, force).unwrap();
    }
    // The meshes resolve next to the .osim; materials as the convention says.
    for (name, modulus, nu) in [
        ("femur_component", 210e9, 0.3),
        ("tibia_inlay", 463e6, 0.46),
        ("patella_button", 463e6, 0.46),
    ] {
        let m = mesh(tka, name);
        let resolved = m.mesh_file.resolved.as_ref().unwrap();
        assert_eq!(resolved.parent(), b.osim.parent());
        assert_eq!((m.elastic_modulus, m.poissons_ratio), (modulus, nu));
        assert!(!m.use_variable_thickness && m.mesh_back_file.is_none());
    }
    assert_eq!(mesh(tka, "tibia_inlay").thickness, 0.006);
    assert_eq!(mesh(tka, "patella_button").thickness, 0.009);
    // No cruciate; every other ligament, muscle and coordinate as in the native model.
    assert!(
        tka.ligaments
            .iter()
            .all(|l| !l.name.starts_with("ACL") && !l.name.starts_with("PCL"))
    );
    assert_eq!(tka.ligaments.len(), native.ligaments.len() - 22);
    assert_eq!(tka.muscles, native.muscles);
    assert_eq!(tka.coordinates, native.coordinates);
    assert_eq!(tka.bodies, native.bodies);
}

#[test]
fn femoral_component_sits_on_the_native_cartilage_extremes() {
    let Some(b) = build(0.0) else { return };
    let cartilage = in_body(&b.native, mesh(&b.native, "femur_cartilage"));
    let component = in_body(&b.tka, mesh(&b.tka, "femur_component"));
    // Distal-most (smallest y) and posterior-most (smallest x) points, ML centre (z): within
    // 0.5 mm (the STL's float32 rounding is far below).
    let tol = 0.5e-3;
    assert!((min_by(&component, 1) - min_by(&cartilage, 1)).abs() < tol);
    assert!((min_by(&component, 0) - min_by(&cartilage, 0)).abs() < tol);
    let centre = |v: &[Vector3<f64>]| 0.5 * (min_by(v, 2) + max_by(v, 2));
    assert!((centre(&component) - centre(&cartilage)).abs() < tol);
    // The component's superior axis (its +z) is the femur's +y, its lateral (+x) the femur's +z.
    let r = mesh(&b.tka, "femur_component").in_frame.rotation;
    assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12);
    assert!((r * Vector3::x() - Vector3::z()).norm() < 1e-12);
}

#[test]
fn inlay_sits_where_the_cams_model_seats_it_and_slopes_posteriorly() {
    let Some(flat) = build(0.0) else { return };
    // cams_Mplus_right_contact.osim: knee_ant_r = 0.008, knee_sup_r = -0.02 at its default pose,
    // along the component's y (anterior = femur +x) and z (superior = femur +y); lenhart2015's
    // tibia_proximal_r coincides with femur_distal_r at its defaults.
    let femoral = mesh(&flat.tka, "femur_component").in_frame;
    let inlay = mesh(&flat.tka, "tibia_inlay").in_frame;
    let expected = femoral.translation.vector + Vector3::new(0.008, -0.02, 0.0);
    assert!((inlay.translation.vector - expected).norm() < 1e-12);
    assert!(inlay.rotation.angle_to(&femoral.rotation) < 1e-12);
    // 10 deg of posterior slope: the same origin, the inlay's anterior axis rises by sin 10 deg.
    let slope = 10f64.to_radians();
    let Some(sloped) = build(slope) else { return };
    assert_eq!(sloped.placement.tibial_slope_rad, slope);
    let s = mesh(&sloped.tka, "tibia_inlay").in_frame;
    assert!((s.translation.vector - inlay.translation.vector).norm() < 1e-15);
    let anterior = s.rotation * Vector3::y();
    assert!((anterior.y - slope.sin()).abs() < 1e-12, "{anterior}");
    assert!((anterior.x - slope.cos()).abs() < 1e-12);
    assert!(
        (s.rotation * Vector3::x() - Vector3::z()).norm() < 1e-12,
        "slope about the ML axis"
    );
}

#[test]
fn button_faces_the_femur_from_the_native_articular_ridge() {
    let Some(b) = build(0.0) else { return };
    let cartilage = in_body(&b.native, mesh(&b.native, "patella_cartilage"));
    let m = mesh(&b.tka, "patella_button");
    let axis = m.in_frame.rotation * Vector3::z();
    // The patellar cartilage faces posteriorly (-x of patella_r), toward the femur.
    assert!(axis.x < -0.9, "{axis}");
    // The apex, T = 9 mm along the axis from the back's centre, is level with the cartilage's
    // farthest point along the axis.
    let apex = m.in_frame.translation.vector + axis * 0.009;
    let reach = cartilage
        .iter()
        .map(|v| axis.dot(v))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((axis.dot(&apex) - reach).abs() < 1e-9);
    // The dome written is the button's: its highest point along the axis is the apex.
    let dome = in_body(&b.tka, m);
    let top = dome
        .iter()
        .map(|v| axis.dot(v))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((top - axis.dot(&apex)).abs() < 1e-6);
}

#[test]
fn tka_model_is_deterministic() {
    let (Some(a), Some(b)) = (build(0.05), build(0.05)) else {
        return;
    };
    let text = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(text(&a.osim), text(&b.osim));
    assert_eq!(a.placement, b.placement);
}

#[test]
fn initial_gaps_match_the_scipy_reference_at_the_cams_seat() {
    // At slope 0 and the default pose the inlay sits under the component exactly as in
    // OpenSim-JAM's CAMS model, so the gaps are the seat's: reference/tka_cams_seat_gaps.csv
    // from scripts/tka_gap_reference.py (numpy + scipy cKDTree, its own STL reader and seat).
    // Tolerance: the same float32 vertices in other frames; 1e-6 mm is far above f64 rounding.
    let (Some(lenhart), Some(cams)) = (common::lenhart_osim(), cams_dir()) else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant).unwrap();
    let g = arthro_musculo::tka::initial_gaps(&native, &implant, &placement).unwrap();
    let csv = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference/tka_cams_seat_gaps.csv"),
    )
    .unwrap();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        let (gap, at) = match f[0] {
            "medial" => (g.medial_mm, g.medial_at_mm),
            "lateral" => (g.lateral_mm, g.lateral_at_mm),
            other => panic!("unknown side {other}"),
        };
        assert!(
            (gap - num(1)).abs() < 1e-6,
            "{}: {gap} against {}",
            f[0],
            num(1)
        );
        let expected = Vector3::new(num(2), num(3), num(4));
        assert!((at.coords - expected).norm() < 1e-5, "{}: at {at}", f[0]);
    }
}
