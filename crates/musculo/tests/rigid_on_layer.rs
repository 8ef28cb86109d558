//! A `Smith2018ArticularContactForce` between a CoCrMo femoral component and a UHMWPE inlay,
//! evaluated as a rigid surface on a layer (OpenSim-JAM's CAMS-Knee Innex contact model with the
//! TKA convention: femoral component 210 GPa, `use_lumped_contact_model` false): the kind and
//! its reason, a standalone arthro-contact model (the frame and unit plumbing), the cartilage
//! pair's layered formula as the modulus ratio grows (the series-spring limit), the exact
//! derivatives against central differences for both orientations of the pair, and a flat toy
//! pair against its closed form.

mod common;

use std::path::Path;

use arthro_contact::cartilage::{CartilageContact, CartilageLaw, CartilageMesh};
use arthro_contact::{
    ContactModel, ContactOptions, FemoralSurface, InsertLayer, LinearLaw, Thickness,
};
use arthro_geometry::stl::{LengthUnit, StlOptions, read_stl, write_stl_to};
use arthro_geometry::{PlanePatch, TriMesh, primitives::plane_patch};
use arthro_musculo::contact::{ArticularContactModel, ContactKind, PairMesh};
use arthro_musculo::{Kinematics, Model, read_model};
use nalgebra::{Matrix6xX, Point3, Vector3, Vector6};

/// `text` with the content of the first `<tag>` after `block` replaced by `value`.
fn set_in(text: &str, block: &str, tag: &str, value: &str) -> String {
    let start = text
        .find(block)
        .unwrap_or_else(|| panic!("{block} in the model"));
    let open = format!("<{tag}>");
    let a = start + text[start..].find(&open).unwrap() + open.len();
    let b = a + text[a..].find(&format!("</{tag}>")).unwrap();
    format!("{}{value}{}", &text[..a], &text[b..])
}

const FEMUR: &str = "<Smith2018ContactMesh name=\"femur_component\">";
const TF: &str = "<Smith2018ArticularContactForce name=\"tf_contact\">";

/// The CAMS model edited by `edit` (then the mesh files it still names as absolute paths into
/// `dir`), written to a temporary folder and read back.
fn cams_model(dir: &Path, tag: &str, edit: impl FnOnce(String) -> String) -> Model {
    let mut text =
        edit(std::fs::read_to_string(dir.join("cams_Mplus_right_contact.osim")).unwrap());
    for f in [
        "femur_implant_Mplus_JWI_contact.stl",
        "tibia_inlay_JWI_contact.stl",
    ] {
        let abs = dir.join(f).canonicalize().unwrap();
        text = text.replace(
            &format!("<mesh_file>{f}</mesh_file>"),
            &format!("<mesh_file>{}</mesh_file>", abs.display()),
        );
    }
    let out = std::env::temp_dir().join(format!("arthro-rigid-on-layer-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    // One file per call: the tests run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = out.join(format!("{tag}-{n}.osim"));
    std::fs::write(&path, text).unwrap();
    let model = read_model(&path).unwrap();
    std::fs::remove_file(&path).ok();
    model
}

/// The TKA convention: femoral component CoCrMo (2.1e11 Pa), the layered formula.
fn tka(text: String) -> String {
    let text = set_in(&text, FEMUR, "elastic_modulus", "210000000000");
    set_in(&text, TF, "use_lumped_contact_model", "false")
}

/// The rigid mesh as the casting mesh (the two sockets exchanged).
fn swapped(text: String) -> String {
    text.replace(
        "<socket_target_mesh>/contactgeometryset/femur_component</socket_target_mesh>",
        "<socket_target_mesh>/contactgeometryset/TMP</socket_target_mesh>",
    )
    .replace(
        "<socket_casting_mesh>/contactgeometryset/tibia_inlay</socket_casting_mesh>",
        "<socket_casting_mesh>/contactgeometryset/femur_component</socket_casting_mesh>",
    )
    .replace(
        "<socket_target_mesh>/contactgeometryset/TMP</socket_target_mesh>",
        "<socket_target_mesh>/contactgeometryset/tibia_inlay</socket_target_mesh>",
    )
}

/// `mesh` without the triangles `drop` (sorted indices): the layer the pair builds once its
/// folded triangles are left out (`ArticularContactModel::folded_layer_triangles`).
fn without(mesh: &TriMesh, drop: &[usize]) -> TriMesh {
    let kept = (0..mesh.len())
        .filter(|t| drop.binary_search(t).is_err())
        .map(|t| mesh.triangles()[t])
        .collect();
    TriMesh::new(mesh.vertices().to_vec(), kept).unwrap()
}

fn wrench6(f: &Vector3<f64>, m: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// A pose of the CAMS model with every knee coordinate off its default (20 deg of flexion,
/// 0.3 deg of adduction, -1 deg of rotation, 0.5 mm lateral, the femur's ground coordinates
/// off zero too) and `knee_sup_r` set by bisection so that the femur presses into the inlay
/// with about `newtons` (the contact force's norm).
fn pressed_pose(model: &Model, tf: &ArticularContactModel, newtons: f64) -> Vec<f64> {
    let mut q = model.default_coordinates();
    for (n, v) in [
        ("knee_flex_r", 10f64.to_radians()),
        ("knee_add_r", 0.3f64.to_radians()),
        ("knee_rot_r", -1f64.to_radians()),
        ("knee_lat_r", 0.5e-3),
        ("ground_femur_flex_r", 0.2),
        ("ground_femur_rot_r", -0.1),
        ("ground_femur_sup_r", 0.01),
    ] {
        q[model.coordinate_index(n).unwrap()] = v;
    }
    let sup = model.coordinate_index("knee_sup_r").unwrap();
    let force = |s: f64| {
        let mut qq = q.clone();
        qq[sup] = s;
        let kin = Kinematics::new(model, &qq).unwrap();
        tf.evaluate(&kin, &mut tf.new_cache()).unwrap().force.norm()
    };
    // The tibia moves up the femur's z (toward it) as knee_sup_r grows.
    let (mut lo, mut hi) = (q[sup] - 15e-3, q[sup] + 5e-3);
    assert!(force(lo) < newtons && force(hi) > newtons);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < newtons {
            lo = mid
        } else {
            hi = mid
        }
    }
    q[sup] = lo;
    q
}

/// As shipped the pair is lumped: cartilage on cartilage, whatever the moduli; with the TKA
/// convention it is rigid on layer, the femoral component rigid (ratio 210 GPa / 463 MPa);
/// non-lumped with equal moduli it stays cartilage on cartilage.
#[test]
fn the_kind_follows_the_convention_and_says_why() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    let shipped = cams_model(&dir, "shipped", |t| t);
    let tf = ArticularContactModel::from_model(&shipped, "tf_contact").unwrap();
    assert_eq!(tf.kind(), ContactKind::CartilageOnCartilage);
    assert!(
        tf.classification().reason.contains("lumped"),
        "{}",
        tf.classification().reason
    );
    let lumped_cocr = cams_model(&dir, "lumped-cocr", |t| {
        set_in(&t, FEMUR, "elastic_modulus", "210000000000")
    });
    let tf = ArticularContactModel::from_model(&lumped_cocr, "tf_contact").unwrap();
    assert_eq!(tf.kind(), ContactKind::CartilageOnCartilage);
    let layered = cams_model(&dir, "layered", |t| {
        set_in(&t, TF, "use_lumped_contact_model", "false")
    });
    let tf = ArticularContactModel::from_model(&layered, "tf_contact").unwrap();
    assert_eq!(tf.kind(), ContactKind::CartilageOnCartilage);
    assert!(
        tf.classification().reason.contains("ratio 1.0 < 100"),
        "{}",
        tf.classification().reason
    );
    // Just below and at the threshold (the inlay at 463 MPa).
    for (e, rigid) in [("46299000000", false), ("46300000000", true)] {
        let m = cams_model(&dir, "threshold", |t| {
            let t = set_in(&t, FEMUR, "elastic_modulus", e);
            set_in(&t, TF, "use_lumped_contact_model", "false")
        });
        let tf = ArticularContactModel::from_model(&m, "tf_contact").unwrap();
        assert_eq!(tf.rigid_on_layer().is_some(), rigid, "E {e}");
    }
    let model = cams_model(&dir, "tka", tka);
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let c = tf.classification();
    println!("{}", c.reason);
    assert_eq!(
        c.kind,
        ContactKind::RigidOnLayer {
            rigid: PairMesh::Target
        }
    );
    assert!((c.modulus_ratio - 210e9 / 463e6).abs() < 1e-9);
    assert!(
        c.reason
            .contains("rigid femur_component on layer tibia_inlay"),
        "{}",
        c.reason
    );
    let layer = tf.rigid_on_layer().unwrap().layer();
    assert!((0..layer.len()).all(|i| layer.thickness(i) == 3.0));
    let model = cams_model(&dir, "tka-swapped", |t| swapped(tka(t)));
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    assert_eq!(
        tf.kind(),
        ContactKind::RigidOnLayer {
            rigid: PairMesh::Casting
        }
    );
    assert_eq!(tf.casting_mesh, "femur_component");
}

/// The pair's results equal those of an arthro-contact `ContactModel` built here from the same
/// STL files (metres read as millimetres; the inlay without its two folded triangles), the inlay's 3 mm, 463 MPa and Poisson 0.45 (the
/// linear law without the thickness bound, as OpenSim-JAM's), the 20 mm window, at the relative pose computed here from the model's body poses: a check of
/// the frame and unit plumbing (the contact pass itself is the same code by construction).
#[test]
fn rigid_on_layer_equals_a_standalone_contact_model() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    let model = cams_model(&dir, "tka", tka);
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let q = pressed_pose(&model, &tf, 2000.0);
    let kin = Kinematics::new(&model, &q).unwrap();
    let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
    let read = |n: &str| {
        read_stl(dir.join(n), &StlOptions::new(LengthUnit::Metre))
            .unwrap()
            .0
    };
    // The CAMS inlay's two folded triangles (1449, 7543) are left out, as the pair does.
    assert_eq!(tf.folded_layer_triangles(), &[1449, 7543]);
    let standalone = ContactModel::new(
        InsertLayer::new(
            &without(
                &read("tibia_inlay_JWI_contact.stl"),
                tf.folded_layer_triangles(),
            ),
            Thickness::Uniform(3.0),
        )
        .unwrap(),
        FemoralSurface::new(&read("femur_implant_Mplus_JWI_contact.stl")).unwrap(),
        LinearLaw::new(463.0, 0.45)
            .unwrap()
            .without_thickness_bound(),
    )
    .with_options(ContactOptions {
        window: 20.0,
        parallel: false,
    })
    .unwrap();
    // Both meshes sit at their bodies' origins (location and orientation 0 in the .osim).
    let frame = |name: &str| {
        let i = model.frames.iter().position(|fr| fr.name == name).unwrap();
        kin.frame_pose(i)
    };
    let (tibia, femur) = (frame("tibia_proximal_r"), frame("femur_distal_r"));
    let mut pose = tibia.inverse() * femur;
    pose.translation.vector *= 1000.0;
    let r = standalone
        .evaluate(&pose, &mut standalone.new_cache())
        .unwrap();
    let rel = |a: f64, b: f64, scale: f64| (a - b).abs() / scale;
    let fs = r.wrench.force.norm();
    println!(
        "|F| {fs:.3} N, {} elements, area {:.1} mm^2, peak {:.2} MPa",
        r.total.active_elements, r.total.area, r.total.peak_pressure
    );
    assert!(r.total.active_elements > 50 && (fs - 2000.0).abs() < 1e-6 * 2000.0);
    let c = &f.in_casting_frame;
    // Rounding of sums over ~1e3 elements of a pose computed along another path: 1e-12.
    assert!((c.force - r.wrench.force).norm() < 1e-12 * fs);
    assert!((c.moment - r.wrench.moment).norm() < 1e-12 * r.wrench.moment.norm());
    assert!(rel(c.contact_area, r.total.area, r.total.area) < 1e-12);
    assert!(
        rel(
            c.peak_pressure,
            r.total.peak_pressure,
            r.total.peak_pressure
        ) < 1e-12
    );
    assert!(rel(c.energy, r.energy, r.energy) < 1e-12);
    assert_eq!(c.contacting, r.total.active_elements);
    // The SI outputs: ground frame, metres, pascals, joules.
    let rt = tibia.rotation;
    assert!((f.force - rt * r.wrench.force).norm() < 1e-12 * fs);
    assert!((f.moment - rt * r.wrench.moment / 1000.0).norm() < 1e-12 * r.wrench.moment.norm());
    assert!((f.point - tibia.translation.vector).norm() < 1e-15);
    assert!(rel(f.contact_area, r.total.area * 1e-6, f.contact_area) < 1e-12);
    assert!(
        rel(
            f.peak_pressure,
            r.total.peak_pressure * 1e6,
            f.peak_pressure
        ) < 1e-12
    );
    assert!(rel(f.energy, r.energy * 1e-3, f.energy) < 1e-12);
    let cop = tibia * Point3::from(r.total.cop.unwrap().coords / 1000.0);
    assert!((f.centre_of_pressure.unwrap() - cop.coords).norm() < 1e-12);
    // The two shares (by the casting frame's z, which in the CAMS frames is superior, not
    // lateral as in lenhart2015's) add up to the total.
    assert!((c.medial_force + c.lateral_force - c.force).norm() < 1e-9 * fs);
}

/// OpenSim-JAM's layered formula through the cartilage pair, with the femoral component's
/// modulus 1e2, 1e3 and 1e4 times the inlay's, tends to the rigid-on-layer result. Both pairs
/// take the inlay's triangles as elements and cast against the same surface, so per element the
/// series springs give `p = k_l k_r / (k_l + k_r) d` with `k_r = ratio k_l` (equal thickness and
/// Poisson ratio): the force is the rigid-on-layer force times `ratio / (1 + ratio)`, a relative
/// difference of `1 / (1 + ratio)`. (1e5 would need 4.6e7 MPa, above the contact crate's
/// modulus bound `MAX_MODULUS_MPA` = 1e7.)
#[test]
fn cartilage_pair_tends_to_rigid_on_layer_as_the_modulus_ratio_grows() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    let model = cams_model(&dir, "tka", tka);
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let q = pressed_pose(&model, &tf, 2000.0);
    let kin = Kinematics::new(&model, &q).unwrap();
    let rigid = tf
        .evaluate(&kin, &mut tf.new_cache())
        .unwrap()
        .in_casting_frame;
    let pose = tf.relative_pose_mm(&kin);
    let read = |n: &str| {
        read_stl(dir.join(n), &StlOptions::new(LengthUnit::Metre))
            .unwrap()
            .0
    };
    let (inlay, femur) = (
        without(
            &read("tibia_inlay_JWI_contact.stl"),
            tf.folded_layer_triangles(),
        ),
        read("femur_implant_Mplus_JWI_contact.stl"),
    );
    let mut last = f64::INFINITY;
    for ratio in [1e2, 1e3, 1e4] {
        let pair = CartilageContact::new(
            CartilageMesh::new(&inlay, Thickness::Uniform(3.0), 463.0, 0.45).unwrap(),
            CartilageMesh::new(&femur, Thickness::Uniform(3.0), 463.0 * ratio, 0.45).unwrap(),
            CartilageLaw::LayeredLinear,
            [0.0, 20.0],
        )
        .unwrap();
        let r = pair.evaluate(&pose, &mut pair.new_cache()).unwrap();
        let diff = (r.force - rigid.force).norm() / rigid.force.norm();
        let series = 1.0 / (1.0 + ratio);
        println!(
            "ratio {ratio:e}: |F_cart - F_rigid| / |F_rigid| = {diff:.6e} (1/(1+ratio) = {series:.6e})"
        );
        assert_eq!(r.contacting, rigid.contacting);
        // The series-spring formula, to rounding (depths along two ray origins: ~1e-12).
        assert!(
            (diff - series).abs() < 1e-9 * series.max(1e-6),
            "ratio {ratio}"
        );
        assert!(
            (r.force * (1.0 + series / (1.0 - series)) - rigid.force).norm()
                < 1e-10 * rigid.force.norm()
        );
        assert!(diff < last);
        last = diff;
    }
}

/// `D T` against central differences of the casting-frame wrench, and the derivative of the
/// generalized forces, `-(T^T D T_k + (dT/dq_k)^T W) / 1000` (the form the COMAK Jacobian
/// uses; `dT/dq_k` by central differences of the exact twist Jacobian), against central
/// differences of the generalized forces, for every coordinate, with the inlay casting (the
/// usual TKA pair) and with the rigid component casting.
#[test]
fn derivatives_by_the_coordinates_equal_central_differences() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    for (tag, edit) in [
        ("tka", tka as fn(String) -> String),
        ("tka-swapped", |t| swapped(tka(t))),
    ] {
        let model = cams_model(&dir, tag, edit);
        let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
        let q = pressed_pose(&model, &tf, 2000.0);
        let kin = Kinematics::new(&model, &q).unwrap();
        let (f, d, t) = tf
            .evaluate_with_derivative(&kin, &mut tf.new_cache())
            .unwrap();
        let w = wrench6(&f.in_casting_frame.force, &f.in_casting_frame.moment);
        // The generalized forces are the pairing of the twist Jacobian with the wrench.
        let pairing = |t: &Matrix6xX<f64>, k: usize, w: &Vector6<f64>| {
            let c = t.column(k);
            (c[0] * w[3] + c[1] * w[4] + c[2] * w[5] + c[3] * w[0] + c[4] * w[1] + c[5] * w[2])
                / 1000.0
        };
        let n = q.len();
        let qscale = f
            .generalized_forces
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        for k in 0..n {
            assert!((f.generalized_forces[k] + pairing(&t, k, &w)).abs() < 1e-9 * qscale);
        }
        let dw = d * &t;
        let scale = dw.abs().max();
        let at = |q: &[f64]| {
            let kin = Kinematics::new(&model, q).unwrap();
            let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
            (
                wrench6(&f.in_casting_frame.force, &f.in_casting_frame.moment),
                f.generalized_forces,
                tf.relative_twist_jacobian(&kin),
            )
        };
        let mut dq_analytic = nalgebra::DMatrix::zeros(n, n);
        let mut dq_fd = nalgebra::DMatrix::zeros(n, n);
        let mut worst: f64 = 0.0;
        for k in 0..n {
            // Step 1e-9 (rad, m): a 1e-6 mm motion, so that an element entering contact
            // inside the step (a kink of one element's stiffness, ~1e-3 of the column) is
            // unlikely; rounding of the depths (~1e-14 mm over ~1e3 elements) is then ~1e-7 of
            // a column.
            let h = 1e-9;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let (wp, gp, tp) = at(&qp);
            let (wm, gm, tm) = at(&qm);
            let fd = (wp - wm) / (2.0 * h);
            let col = dw.column(k).into_owned();
            worst = worst.max((fd - col).norm() / scale);
            assert!(
                (fd - col).norm() < 1e-6 * scale,
                "{tag} {}: {fd:?} vs {col:?}",
                model.coordinates[k].name
            );
            let dt = (tp - tm) / (2.0 * h);
            let dwk = dw.column(k).into_owned();
            for c in 0..n {
                dq_analytic[(c, k)] = -(pairing(&t, c, &dwk) + pairing(&dt, c, &w));
                dq_fd[(c, k)] = (gp[c] - gm[c]) / (2.0 * h);
            }
        }
        let gscale = dq_analytic.abs().max();
        let gworst = (&dq_fd - &dq_analytic).abs().max() / gscale;
        println!(
            "{tag}: wrench derivative worst {worst:.2e}, generalized-force derivative worst {gworst:.2e} (of the largest entry)"
        );
        assert!(
            gworst < 1e-6,
            "{tag}: generalized-force derivative {gworst:e}"
        );
    }
}

/// A flat rigid plate (femur frame, facing -z) pressed 0.01 mm into a flat 20 x 20 mm layer
/// (tibia frame, facing +z, 3 mm, 463 MPa, Poisson 0.45) by `knee_sup_r`: every element at
/// the same depth, so the closed form `F = K d / h A` with
/// `K = (1 - nu) E / ((1 + nu)(1 - 2 nu))` holds to rounding, with no moment about the centred
/// layer; the same with the plate casting (the force on the femur the opposite, the
/// generalized forces the same).
#[test]
fn flat_plate_on_flat_layer_matches_the_closed_form() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    let out = std::env::temp_dir().join(format!("arthro-rigid-on-layer-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let write = |name: &str, mesh: &TriMesh| {
        let path = out.join(name);
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, mesh, LengthUnit::Metre).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let patch = |normal: Vector3<f64>, half: f64, size: f64| {
        plane_patch(
            &PlanePatch {
                centre: Point3::origin(),
                normal,
                half_extents: [half, half],
            },
            size,
        )
        .unwrap()
    };
    let layer = write("toy_layer.stl", &patch(Vector3::z(), 10.0, 1.0));
    let plate = write("toy_plate.stl", &patch(-Vector3::z(), 15.0, 0.7));
    let toy = |t: String| {
        tka(t)
            .replace(
                "<mesh_file>femur_implant_Mplus_JWI_contact.stl</mesh_file>",
                &format!("<mesh_file>{}</mesh_file>", plate.display()),
            )
            .replace(
                "<mesh_file>tibia_inlay_JWI_contact.stl</mesh_file>",
                &format!("<mesh_file>{}</mesh_file>", layer.display()),
            )
    };
    let depth = 0.01; // mm
    let k = 0.55 * 463.0 / (1.45 * 0.1); // MPa
    let mut q_forces = Vec::new();
    for (tag, swap) in [("toy", false), ("toy-swapped", true)] {
        let model = cams_model(&dir, tag, |t| if swap { swapped(toy(t)) } else { toy(t) });
        let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
        let mut q = vec![0.0; model.coordinates.len()];
        // The tibia at z = knee_sup_r in the femur frame: the plate at tibial z = -d.
        q[model.coordinate_index("knee_sup_r").unwrap()] = depth * 1e-3;
        let kin = Kinematics::new(&model, &q).unwrap();
        let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
        let c = &f.in_casting_frame;
        // The layer's area as read: STL stores float32 coordinates (400 mm^2 to ~1e-7).
        let area = tf.rigid_on_layer().unwrap().layer().total_area();
        assert!((area - 400.0).abs() < 1e-4);
        let expected = k * depth / 3.0 * area; // N
        println!(
            "{tag}: F {:?} N (closed form {expected:.6} N), M {:?} N mm",
            c.force, c.moment
        );
        let sign = if tag == "toy" { -1.0 } else { 1.0 };
        assert!((c.force - Vector3::z() * (sign * expected)).norm() < 1e-10 * expected);
        assert!(c.moment.norm() < 1e-9 * expected * 10.0, "{:?}", c.moment);
        assert_eq!(c.contacting, 800);
        assert!((c.contact_area - area).abs() < 1e-12 * area);
        assert!((c.peak_pressure - k * depth / 3.0).abs() < 1e-10 * k);
        assert!((c.energy - 0.5 * k * depth * depth / 3.0 * area).abs() < 1e-10 * expected);
        q_forces.push(f.generalized_forces);
    }
    // One physical interaction: the same generalized forces whichever mesh casts.
    let scale = q_forces[0].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(scale > 0.0);
    for (a, b) in q_forces[0].iter().zip(&q_forces[1]) {
        assert!((a - b).abs() < 1e-9 * scale);
    }
}
