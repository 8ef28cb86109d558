//! The synthetic squat for lenhart2015: its files read back with arthro-musculo's readers, and
//! what the trial claims (fixed feet, knee profile, body weight under the centre of mass,
//! pelvis residuals) recomputed from the written files, independently of the generator.

use std::path::{Path, PathBuf};

use arthro_data::read_storage;
use arthro_musculo::external_loads::ExternalLoads;
use arthro_musculo::model::Model;
use arthro_musculo::motion::CoordinateTrajectory;
use arthro_musculo::{Kinematics, read_model};
use datasets_synthetic::squat::{
    FOOT_POINTS, SQUAT_FILES, SquatOptions, generate_squat, pelvis_residuals, write_squat,
};
use datasets_synthetic::templates::GRAVITY;
use nalgebra::{Matrix3, Rotation3, Vector3};

fn lenhart_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../crates/musculo/data/lenhart2015")
}

fn lenhart() -> Model {
    read_model(lenhart_dir().join("lenhart2015.osim")).unwrap()
}

/// The squat written into a fresh temporary directory.
fn written(model: &Model) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let trial = generate_squat(model, &SquatOptions::default()).unwrap();
    write_squat(dir.path(), model, &trial).unwrap();
    dir
}

fn read_back(model: &Model, dir: &Path) -> (CoordinateTrajectory, ExternalLoads) {
    let traj = CoordinateTrajectory::read(model, dir.join(SQUAT_FILES[0])).unwrap();
    let loads = ExternalLoads::read(model, dir.join(SQUAT_FILES[2])).unwrap();
    (traj, loads)
}

/// Whole-body centre of mass from the body poses (its own sum, not the generator's).
fn com(model: &Model, kin: &Kinematics) -> Vector3<f64> {
    let mut s = Vector3::zeros();
    let mut m = 0.0;
    for (b, body) in model.bodies.iter().enumerate() {
        let pose = kin.body_pose(b);
        s += body.mass * (pose.translation.vector + pose.rotation * body.mass_center);
        m += body.mass;
    }
    s / m
}

#[test]
fn the_files_read_back_with_the_walking_trials_columns() {
    let model = lenhart();
    let dir = written(&model);
    let (traj, loads) = read_back(&model, dir.path());
    assert_eq!(traj.time.len(), 201);
    assert!((traj.time[200] - 4.0).abs() < 1e-12);
    assert!(traj.unmatched_columns.is_empty() && traj.defaulted.is_empty());
    // The columns of OpenSim-JAM's walking files, in their order.
    let walk = lenhart_dir().join("motion_data");
    let names = |p: &Path| -> Vec<String> {
        let (_, t) = read_storage(p).unwrap();
        t.channels().iter().map(|c| c.name().to_string()).collect()
    };
    assert_eq!(
        names(&dir.path().join(SQUAT_FILES[0])),
        names(&walk.join("overground_17_ik.mot"))
    );
    let grf = names(&dir.path().join(SQUAT_FILES[1]));
    assert_eq!(grf, names(&walk.join("overground_17_grf.mot"))[..18]);
    let (h, _) = read_storage(dir.path().join(SQUAT_FILES[0])).unwrap();
    assert_eq!(h.in_degrees, Some(true));
    let bodies: Vec<&str> = loads
        .forces
        .iter()
        .map(|f| model.bodies[f.body].name.as_str())
        .collect();
    assert_eq!(bodies, ["calcn_l", "calcn_r"]);
}

#[test]
fn feet_stay_on_the_ground_and_the_knee_follows_5_80_5_deg() {
    let model = lenhart();
    let dir = written(&model);
    let (traj, _) = read_back(&model, dir.path());
    let deg = 180.0 / std::f64::consts::PI;
    let c = |n| model.coordinate_index(n).unwrap();
    for knee in [c("knee_flex_r"), c("knee_flex_l")] {
        let k: Vec<f64> = traj.frames.iter().map(|q| q[knee] * deg).collect();
        assert!((k[0] - 5.0).abs() < 1e-9 && (k[200] - 5.0).abs() < 1e-9);
        assert!((k[100] - 80.0).abs() < 1e-9, "{}", k[100]);
        let peak = k.iter().cloned().fold(f64::MIN, f64::max);
        assert!((peak - 80.0).abs() < 1e-9);
    }
    // Every calcaneus point and the toes' origins, against their place at the first frame.
    let mut points: Vec<(usize, Vector3<f64>)> = Vec::new();
    for side in ["r", "l"] {
        let calcn = model.body_index(&format!("calcn_{side}")).unwrap();
        points.extend(FOOT_POINTS.iter().map(|p| (calcn, Vector3::from(*p))));
        points.push((
            model.body_index(&format!("toes_{side}")).unwrap(),
            Vector3::zeros(),
        ));
    }
    let place = |q: &[f64]| -> Vec<Vector3<f64>> {
        let kin = Kinematics::new(&model, q).unwrap();
        points
            .iter()
            .map(|(b, p)| kin.body_pose(*b) * nalgebra::Point3::from(*p))
            .map(|p| p.coords)
            .collect()
    };
    let first = place(&traj.frames[0]);
    let slip = traj
        .frames
        .iter()
        .flat_map(|q| {
            place(q)
                .into_iter()
                .zip(&first)
                .map(|(a, b)| (a - b).norm())
        })
        .fold(0.0, f64::max);
    // The stated tolerance of the trial (README): 1 mm, the in-plane accuracy of the
    // CAMS-Knee kinematics (Taylor et al. 2017) that the data set's error model takes.
    assert!(slip < 1e-3, "largest foot slip {slip} m");
    // The heels start on the floor, y = 0, within the same tolerance.
    for p in [first[0], first[4]] {
        assert!(p.y.abs() < 1e-3, "heel height {} m", p.y);
    }
    eprintln!(
        "largest foot slip {slip} m; heels at {} and {} m",
        first[0].y, first[4].y
    );
}

#[test]
fn body_weight_acts_under_the_centre_of_mass() {
    let model = lenhart();
    let dir = written(&model);
    let (traj, loads) = read_back(&model, dir.path());
    let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
    // lenhart2015's bodies sum to its 62 kg.
    assert!((mass - 62.0).abs() < 1e-6, "{mass}");
    for (t, q) in traj.time.iter().zip(&traj.frames) {
        let kin = Kinematics::new(&model, q).unwrap();
        let applied = loads.at(*t, &kin);
        let force: Vector3<f64> = applied.iter().map(|l| l.force).sum();
        assert!((force - Vector3::new(0.0, mass * GRAVITY, 0.0)).norm() < 1e-9);
        for l in &applied {
            assert!((l.force.y - 0.5 * mass * GRAVITY).abs() < 1e-9);
            assert_eq!(l.torque, Vector3::zeros());
        }
        let cop: Vector3<f64> = applied
            .iter()
            .map(|l| l.force.y * l.point)
            .sum::<Vector3<f64>>()
            / force.y;
        let g = com(&model, &kin);
        assert!((cop.x - g.x).abs() < 1e-9 && (cop.z - g.z).abs() < 1e-9);
        assert!(cop.y.abs() < 1e-12);
    }
}

/// The residual wrench the pelvis coordinates must carry, by Newton-Euler on the written
/// poses: body accelerations and angular velocities by central differences of the poses, not
/// arthro-musculo's recursive accelerations. Returns per inner frame the six pelvis residuals.
fn newton_euler_pelvis(
    model: &Model,
    traj: &CoordinateTrajectory,
    loads: &ExternalLoads,
) -> Vec<(usize, [f64; 6])> {
    let h = traj.time[1] - traj.time[0];
    let kins: Vec<Kinematics> = traj
        .frames
        .iter()
        .map(|q| Kinematics::new(model, q).unwrap())
        .collect();
    let nb = model.bodies.len();
    let cm = |i: usize, b: usize| {
        let p = kins[i].body_pose(b);
        p.translation.vector + p.rotation * model.bodies[b].mass_center
    };
    let rot = |i: usize, b: usize| kins[i].body_pose(b).rotation.to_rotation_matrix();
    // Angular velocity at frame i by the central difference of the rotation.
    let omega = |i: usize, b: usize| -> Vector3<f64> {
        let d: Rotation3<f64> = rot(i + 1, b) * rot(i - 1, b).inverse();
        d.scaled_axis() / (2.0 * h)
    };
    let pelvis = model.body_index("pelvis").unwrap();
    let coords: Vec<usize> = [
        "pelvis_tilt",
        "pelvis_list",
        "pelvis_rot",
        "pelvis_tx",
        "pelvis_ty",
        "pelvis_tz",
    ]
    .iter()
    .map(|n| model.coordinate_index(n).unwrap())
    .collect();
    let mut out = Vec::new();
    let n = traj.time.len();
    for (i, kin) in kins.iter().enumerate().take(n - 2).skip(2) {
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for b in 1..nb {
            let body = &model.bodies[b];
            let a = (cm(i + 1, b) - 2.0 * cm(i, b) + cm(i - 1, b)) / (h * h);
            let w = omega(i, b);
            let al = (omega(i + 1, b) - omega(i - 1, b)) / (2.0 * h);
            let r = rot(i, b);
            let ig: Matrix3<f64> = r.matrix() * body.inertia * r.matrix().transpose();
            let fb = body.mass * (a - model.gravity);
            f += fb;
            m += cm(i, b).cross(&fb) + ig * al + w.cross(&(ig * w));
        }
        for l in loads.at(traj.time[i], kin) {
            f -= l.force;
            m -= l.point.cross(&l.force) + l.torque;
        }
        let tau = coords
            .iter()
            .map(|&c| {
                let (w, v0) = kin.body_velocity_column(pelvis, c);
                w.dot(&m) + v0.dot(&f)
            })
            .collect::<Vec<f64>>();
        out.push((i, [tau[0], tau[1], tau[2], tau[3], tau[4], tau[5]]));
    }
    out
}

#[test]
fn pelvis_residuals_are_the_inertial_wrench_the_quasi_static_force_leaves_out() {
    let model = lenhart();
    let dir = written(&model);
    let (traj, loads) = read_back(&model, dir.path());
    let id = pelvis_residuals(&model, dir.path()).unwrap();
    assert_eq!(
        id.names,
        [
            "pelvis_tilt_moment",
            "pelvis_list_moment",
            "pelvis_rot_moment",
            "pelvis_tx_force",
            "pelvis_ty_force",
            "pelvis_tz_force"
        ]
    );
    let ne = newton_euler_pelvis(&model, &traj, &loads);
    let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
    let h = traj.time[1] - traj.time[0];
    let g: Vec<Vector3<f64>> = traj
        .frames
        .iter()
        .map(|q| com(&model, &Kinematics::new(&model, q).unwrap()))
        .collect();
    // Tolerance: the second-order differences' truncation, M h^2 / 12 max |d4 g / dt4| for the
    // centre of mass g (its fourth derivative by fourth differences, away from the bottom; the
    // fourth-order differences of inverse dynamics err by O(h^4)), and for the moments that
    // force times 1.5 m, the height of the highest body's centre of mass above the floor.
    let mut d4 = 0.0_f64;
    for i in 2..g.len() - 2 {
        if i.abs_diff(100) > 2 {
            let d =
                (g[i + 2] - 4.0 * g[i + 1] + 6.0 * g[i] - 4.0 * g[i - 1] + g[i - 2]) / h.powi(4);
            d4 = d4.max(d.amax());
        }
    }
    // The leading truncation term alone measures 0.0124 N, the whole difference too: twice it
    // leaves room for the O(h^4) terms.
    let tol_f = 2.0 * mass * h * h / 12.0 * d4;
    let tol = [1.5 * tol_f, 1.5 * tol_f, 1.5 * tol_f, tol_f, tol_f, tol_f];
    // Away from the bottom (frame 100), where the jerk of the minimum-jerk profile jumps and
    // the two difference stencils (second order here, fourth order in inverse dynamics) differ
    // by M J h / 18 for a jump J of the third derivative (0.28 N measured there).
    let mut worst = [0.0_f64; 6];
    for (i, tau) in ne.iter().filter(|(i, _)| i.abs_diff(100) > 2) {
        for k in 0..6 {
            worst[k] = worst[k].max((tau[k] - id.values[*i][k]).abs());
        }
    }
    for k in 0..6 {
        assert!(
            worst[k] < tol[k],
            "{}: {} vs tolerance {}",
            id.names[k],
            worst[k],
            tol[k]
        );
    }
    // The bound: gravity and the quasi-static load cancel (the still pose below), so the
    // residual forces are the body mass times the centre of mass's acceleration, by central
    // differences of the centre of mass recomputed from the written poses, within the
    // tolerance above.
    let mut a_max = Vector3::<f64>::zeros();
    for i in 1..g.len() - 1 {
        a_max = a_max.sup(&((g[i + 1] - 2.0 * g[i] + g[i - 1]) / (h * h)).abs());
    }
    let max = id.max_abs();
    eprintln!(
        "ID vs Newton-Euler: {worst:?} (tolerance {tol:?}); ID max {max:?}; M a_max {:?}",
        mass * a_max
    );
    for k in 0..3 {
        assert!(
            max[3 + k] <= mass * a_max[k] + tol[3 + k],
            "{}",
            id.names[3 + k]
        );
    }
    assert!(max[3] < 1e-3, "antero-posterior residual {}", max[3]);
}

#[test]
fn a_still_pose_under_its_quasi_static_load_leaves_no_residual() {
    // A perfectly consistent quasi-static squat: every frame the bottom pose, with its load.
    let model = lenhart();
    let mut trial = generate_squat(&model, &SquatOptions::default()).unwrap();
    let n = trial.time.len();
    trial.coordinates = vec![trial.coordinates[100].clone(); n];
    trial.feet = vec![trial.feet[100]; n];
    let dir = tempfile::tempdir().unwrap();
    write_squat(dir.path(), &model, &trial).unwrap();
    let id = pelvis_residuals(&model, dir.path()).unwrap();
    let max = id.max_abs();
    // Rounding of 600 N forces and of degrees written in shortest round-trip form.
    assert!(max.iter().all(|&v| v < 1e-8), "{max:?}");
}

#[test]
fn a_model_without_lenhart2015s_names_is_refused_by_name() {
    let osim = r#"<OpenSimDocument Version="40000"><Model name="arm">
      <BodySet><objects>
        <Body name="forearm"><mass>1</mass><mass_center>0 -0.2 0</mass_center>
          <inertia>0.01 0.001 0.01 0 0 0</inertia></Body>
      </objects></BodySet>
      <JointSet><objects>
        <PinJoint name="elbow">
          <socket_parent_frame>/ground</socket_parent_frame>
          <socket_child_frame>/bodyset/forearm</socket_child_frame>
          <coordinates><Coordinate name="flex"><range>0 2.5</range></Coordinate></coordinates>
        </PinJoint>
      </objects></JointSet>
    </Model></OpenSimDocument>"#;
    let model = arthro_musculo::parse_model(osim, Path::new("arm.osim")).unwrap();
    let e = generate_squat(&model, &SquatOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("arm.osim") && e.contains("`pelvis_tilt`"), "{e}");
}
