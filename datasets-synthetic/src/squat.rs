//! A synthetic double-leg squat for an OpenSim model with lenhart2015's coordinate names
//! (`knee_flex_r/l`, `hip_flex_r/l`, `ankle_flex_r/l`, the six `pelvis_*` coordinates, bodies
//! `calcn_r/l`): the coordinates file, the ground reaction forces and the external-loads file in
//! the layout of OpenSim-JAM's walking files (`overground_17_ik.mot`, `overground_17_grf.mot`,
//! `overground_17_ext_loads.xml`), and the pelvis residuals of inverse dynamics on them.
//!
//! Per frame (0 to 4 s every 0.02 s):
//!
//! 1. knee flexion `k(t)` from 5 to 80 to 5 deg, a minimum-jerk descent and ascent of 2 s each
//!    (Flash and Hogan 1985: zero speed and acceleration at the start, the bottom and the end);
//! 2. ankle dorsiflexion `0.3 (k - 5 deg)` on both sides (our choice, 22.5 deg at the bottom);
//! 3. the two hip flexions (equal), the hip adductions and rotations (each side its own) and
//!    the six pelvis coordinates solved by Gauss-Newton least squares so that four points of
//!    each foot (the calcaneus origin, 5 cm along its x and along its z, the toes' origin) stay
//!    where they are in the model's default pose, and the whole-body centre of mass stays
//!    above the point it is above in that pose (balance: the quasi-static centre of pressure
//!    cannot leave the feet). The adductions and rotations absorb the difference between the
//!    two legs (lenhart2015's right knee has six coordinates, its left a one-coordinate knee);
//!    what they cannot absorb is the foot slip [`SquatTrial::max_foot_slip_m`] reports;
//! 4. every other coordinate at the model's default (the secondary knee coordinates, which
//!    COMAK solves, the patellae, subtalar and toe joints, trunk and arms).
//!
//! The ground reaction force under each foot is half the body weight, vertical (quasi-static:
//! the centre of mass's acceleration is left out, so the pelvis residuals show it), applied at
//! the centre of pressure: at the whole-body centre of mass's antero-posterior position, on the
//! floor, and medio-laterally at the foot's calcaneus origin shifted so that the two feet's
//! resultant lies under the centre of mass. The trial is deterministic (no random part).

use std::path::{Path, PathBuf};

use arthro_data::{StorageFormat, StorageHeader, Trial, write_storage, write_text_atomic};
use arthro_musculo::Kinematics;
use arthro_musculo::external_loads::ExternalLoads;
use arthro_musculo::inverse_dynamics::{IdSettings, inverse_dynamics};
use arthro_musculo::model::{Model, MotionType};
use arthro_musculo::motion::CoordinateTrajectory;
use nalgebra::{DMatrix, DVector, Vector3};

use crate::error::Error;
use crate::templates::GRAVITY;

/// The squat's shape and sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquatOptions {
    /// Knee flexion standing, at the start and the end, deg.
    pub knee_standing_deg: f64,
    /// Knee flexion at the bottom (at half the duration), deg.
    pub knee_bottom_deg: f64,
    /// Duration of the squat, s.
    pub duration_s: f64,
    /// Sampling interval, s.
    pub step_s: f64,
    /// Ankle dorsiflexion per degree of knee flexion beyond standing (deg/deg).
    pub ankle_per_knee: f64,
}

impl Default for SquatOptions {
    /// 5 -> 80 -> 5 deg over 4 s every 0.02 s, ankle 0.3 deg per knee degree.
    fn default() -> Self {
        Self {
            knee_standing_deg: 5.0,
            knee_bottom_deg: 80.0,
            duration_s: 4.0,
            step_s: 0.02,
            ankle_per_knee: 0.3,
        }
    }
}

impl SquatOptions {
    /// Knee flexion at time `t` (s), deg: minimum-jerk `10u^3 - 15u^4 + 6u^5` down over the
    /// first half (`u = 2t / duration`), mirrored back up over the second (Flash and Hogan
    /// 1985's point-to-point profile: zero speed and acceleration at the start, the bottom and
    /// the end).
    pub fn knee_deg(&self, t: f64) -> f64 {
        let half = 0.5 * self.duration_s;
        let u = if t <= half {
            t / half
        } else {
            (self.duration_s - t) / half
        }
        .clamp(0.0, 1.0);
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        self.knee_standing_deg + (self.knee_bottom_deg - self.knee_standing_deg) * s
    }

    /// Number of frames, both ends included.
    pub fn frames(&self) -> usize {
        (self.duration_s / self.step_s).round() as usize + 1
    }
}

/// One foot's ground reaction at one frame, in ground: force (N) and centre of pressure (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootLoad {
    /// Force on the foot, N (vertical, half the body weight).
    pub force: Vector3<f64>,
    /// Centre of pressure, m (on the floor, `y = 0`).
    pub point: Vector3<f64>,
}

/// A generated squat: coordinates and ground reactions per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SquatTrial {
    /// Times, s.
    pub time: Vec<f64>,
    /// All model coordinates per frame (radians, metres), in model order.
    pub coordinates: Vec<Vec<f64>>,
    /// Whole-body centre of mass per frame, m.
    pub com: Vec<Vector3<f64>>,
    /// Per frame, the right and the left foot's load.
    pub feet: Vec<[FootLoad; 2]>,
    /// Body mass, kg (sum of the model's bodies).
    pub mass_kg: f64,
    /// Largest distance of a foot point from its place, over the frames and points, m (the
    /// solver's own residual; the tests recompute it from the written file).
    pub max_foot_slip_m: f64,
    /// Largest antero-posterior distance of the centre of mass from its target, m.
    pub max_com_offset_m: f64,
}

/// The model's indices the squat uses.
struct Indices {
    pelvis: [usize; 6],
    knee: [usize; 2],
    hip: [usize; 2],
    hip_add_rot: [usize; 4],
    ankle: [usize; 2],
    calcn: [usize; 2],
    toes: [usize; 2],
}

fn missing(model: &Model, kind: &str, name: &str) -> Error {
    Error::InvalidOption {
        name: "model",
        message: format!(
            "{}: the squat needs the {kind} `{name}` (lenhart2015's names), which the model lacks",
            model.source.display()
        ),
    }
}

fn coordinate(model: &Model, name: &str) -> Result<usize, Error> {
    model
        .coordinate_index(name)
        .ok_or_else(|| missing(model, "coordinate", name))
}

fn body(model: &Model, name: &str) -> Result<usize, Error> {
    let b = model
        .body_index(name)
        .ok_or_else(|| missing(model, "body", name))?;
    // Frames: 0 is the ground, then one per body in body order (arthro-musculo's `Model`).
    debug_assert_eq!(model.frames[b].body, b);
    Ok(b)
}

impl Indices {
    fn new(model: &Model) -> Result<Self, Error> {
        let c = |n| coordinate(model, n);
        Ok(Self {
            pelvis: [
                c("pelvis_tilt")?,
                c("pelvis_list")?,
                c("pelvis_rot")?,
                c("pelvis_tx")?,
                c("pelvis_ty")?,
                c("pelvis_tz")?,
            ],
            knee: [c("knee_flex_r")?, c("knee_flex_l")?],
            hip: [c("hip_flex_r")?, c("hip_flex_l")?],
            hip_add_rot: [
                c("hip_add_r")?,
                c("hip_rot_r")?,
                c("hip_add_l")?,
                c("hip_rot_l")?,
            ],
            ankle: [c("ankle_flex_r")?, c("ankle_flex_l")?],
            calcn: [body(model, "calcn_r")?, body(model, "calcn_l")?],
            toes: [body(model, "toes_r")?, body(model, "toes_l")?],
        })
    }
}

/// The points of a calcaneus held fixed in ground (its frame, m): the origin and 5 cm along its
/// x and z axes (our choice: three points fix the foot's six degrees of freedom); the toes'
/// origin is held too.
pub const FOOT_POINTS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.0, 0.05]];

/// Whole-body centre of mass (m) and total mass (kg) at a pose.
pub fn centre_of_mass(kin: &Kinematics) -> (Vector3<f64>, f64) {
    let model = kin.model();
    let (mut sum, mut mass) = (Vector3::zeros(), 0.0);
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        sum += body.mass * kin.point_in_ground(b, &body.mass_center);
        mass += body.mass;
    }
    (sum / mass, mass)
}

fn com_x_jacobian(kin: &Kinematics, mass: f64) -> Vec<f64> {
    let model = kin.model();
    let mut row = vec![0.0; model.coordinates.len()];
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if body.mass == 0.0 {
            continue;
        }
        let j = kin.point_jacobian(b, &body.mass_center);
        for (r, c) in row.iter_mut().zip(j.row(0).iter()) {
            *r += body.mass * c / mass;
        }
    }
    row
}

/// Generates the squat for `model`.
///
/// # Errors
/// [`Error::InvalidOption`] for a coordinate or body the squat needs that the model lacks (the
/// message names the model file and the name), a non-positive duration or step, or a frame
/// whose least-squares fit does not converge (the message names the frame and the residual);
/// [`Error::Musculo`] if the model's kinematics fail.
pub fn generate_squat(model: &Model, options: &SquatOptions) -> Result<SquatTrial, Error> {
    if !(options.duration_s > 0.0 && options.step_s > 0.0) {
        return Err(Error::InvalidOption {
            name: "squat duration and step",
            message: format!(
                "{} s and {} s must be positive",
                options.duration_s, options.step_s
            ),
        });
    }
    let ix = Indices::new(model)?;
    let deg = std::f64::consts::PI / 180.0;
    // The default pose, moved so that the calcaneus origins' midpoint lies at the ground origin.
    let mut q = model.default_coordinates();
    let kin = Kinematics::new(model, &q)?;
    let mid = 0.5
        * (kin.point_in_ground(ix.calcn[0], &Vector3::zeros())
            + kin.point_in_ground(ix.calcn[1], &Vector3::zeros()));
    for (k, &c) in ix.pelvis[3..].iter().enumerate() {
        q[c] -= mid[k];
    }
    let kin = Kinematics::new(model, &q)?;
    let points: Vec<(usize, Vector3<f64>)> = (0..2)
        .flat_map(|s| {
            let calcn = ix.calcn[s];
            FOOT_POINTS
                .iter()
                .map(move |p| (calcn, Vector3::from(*p)))
                .chain(std::iter::once((ix.toes[s], Vector3::zeros())))
        })
        .collect();
    let anchors: Vec<Vector3<f64>> = points
        .iter()
        .map(|(b, p)| kin.point_in_ground(*b, p))
        .collect();
    let (com0, mass) = centre_of_mass(&kin);
    let target_x = com0.x;
    // Unknowns: the six pelvis coordinates and the two hip flexions moved together.
    let unknowns: Vec<Vec<usize>> = ix
        .pelvis
        .iter()
        .map(|&c| vec![c])
        .chain(std::iter::once(ix.hip.to_vec()))
        .chain(ix.hip_add_rot.iter().map(|&c| vec![c]))
        .collect();
    let n = options.frames();
    let mut out = SquatTrial {
        time: Vec::with_capacity(n),
        coordinates: Vec::with_capacity(n),
        com: Vec::with_capacity(n),
        feet: Vec::with_capacity(n),
        mass_kg: mass,
        max_foot_slip_m: 0.0,
        max_com_offset_m: 0.0,
    };
    let calcn_z = [anchors[0].z, anchors[FOOT_POINTS.len() + 1].z];
    let weight = mass * GRAVITY;
    for i in 0..n {
        let t = i as f64 * options.step_s;
        let knee = options.knee_deg(t);
        let ankle = options.ankle_per_knee * (knee - options.knee_standing_deg);
        for s in 0..2 {
            q[ix.knee[s]] = knee * deg;
            q[ix.ankle[s]] = ankle * deg;
        }
        let mut residual = f64::INFINITY;
        let mut last_step = f64::INFINITY;
        for _ in 0..50 {
            let kin = Kinematics::new(model, &q)?;
            let m = points.len() * 3 + 1;
            let mut r = DVector::zeros(m);
            let mut jac = DMatrix::zeros(m, unknowns.len());
            for (k, ((b, p), a)) in points.iter().zip(&anchors).enumerate() {
                let e = kin.point_in_ground(*b, p) - a;
                let jp = kin.point_jacobian(*b, p);
                for d in 0..3 {
                    r[3 * k + d] = e[d];
                    for (u, cols) in unknowns.iter().enumerate() {
                        jac[(3 * k + d, u)] = cols.iter().map(|&c| jp[(d, c)]).sum::<f64>();
                    }
                }
            }
            let (com, _) = centre_of_mass(&kin);
            r[m - 1] = com.x - target_x;
            let jc = com_x_jacobian(&kin, mass);
            for (u, cols) in unknowns.iter().enumerate() {
                jac[(m - 1, u)] = cols.iter().map(|&c| jc[c]).sum::<f64>();
            }
            residual = r.amax();
            if residual < 1e-13 {
                break;
            }
            let step =
                jac.svd(true, true)
                    .solve(&(-&r), 1e-12)
                    .map_err(|e| Error::InvalidOption {
                        name: "squat",
                        message: format!("frame {i}: least-squares step failed: {e}"),
                    })?;
            for (u, cols) in unknowns.iter().enumerate() {
                for &c in cols {
                    q[c] += step[u];
                }
            }
            last_step = step.amax();
            if last_step < 1e-12 {
                break;
            }
        }
        if last_step >= 1e-12 && residual > 1e-13 {
            return Err(Error::InvalidOption {
                name: "squat",
                message: format!(
                    "frame {i} (t = {t} s): the least-squares fit of the feet and the centre \
                     of mass did not converge in 50 steps (last step {last_step:e}, largest \
                     residual {residual:e} m)"
                ),
            });
        }
        let kin = Kinematics::new(model, &q)?;
        for ((b, p), a) in points.iter().zip(&anchors) {
            out.max_foot_slip_m = out
                .max_foot_slip_m
                .max((kin.point_in_ground(*b, p) - a).norm());
        }
        let (com, _) = centre_of_mass(&kin);
        out.max_com_offset_m = out.max_com_offset_m.max((com.x - target_x).abs());
        let mid_z = 0.5 * (calcn_z[0] + calcn_z[1]);
        let feet = [0, 1].map(|s| FootLoad {
            force: Vector3::new(0.0, 0.5 * weight, 0.0),
            point: Vector3::new(com.x, 0.0, com.z + calcn_z[s] - mid_z),
        });
        out.time.push(t);
        out.coordinates.push(q.clone());
        out.com.push(com);
        out.feet.push(feet);
    }
    Ok(out)
}

/// The file names [`write_squat`] writes, in its output directory.
pub const SQUAT_FILES: [&str; 3] = ["squat_ik.mot", "squat_grf.mot", "squat_ext_loads.xml"];

/// Writes `squat_ik.mot` (every coordinate, rotational ones in degrees, as the walking IK file),
/// `squat_grf.mot` (`ground_force_1_*` the left foot, `ground_force_2_*` the right, as
/// `overground_17_grf.mot`'s first two plates) and `squat_ext_loads.xml` (FP1 on `calcn_l`,
/// FP2 on `calcn_r`, in ground) into `dir`; returns their paths.
///
/// # Errors
/// [`Error::Io`] if `dir` cannot be created; [`Error::Data`] if a file cannot be written.
pub fn write_squat(dir: &Path, model: &Model, trial: &SquatTrial) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let to_deg = 180.0 / std::f64::consts::PI;
    let mut ik = Trial::new(trial.time.clone())?;
    for (c, coord) in model.coordinates.iter().enumerate() {
        let scale = if coord.motion_type == MotionType::Rotational {
            to_deg
        } else {
            1.0
        };
        let values = trial.coordinates.iter().map(|q| q[c] * scale).collect();
        ik.push_channel(&coord.name, "", values)?;
    }
    let ik_path = dir.join(SQUAT_FILES[0]);
    write_storage(
        &ik_path,
        &StorageHeader::new(StorageFormat::Legacy, "Coordinates", true),
        &ik,
    )?;
    let mut grf = Trial::new(trial.time.clone())?;
    // Plate 1 under the left foot, plate 2 under the right, as in the walking trial.
    for (plate, side) in [(1, 1), (2, 0)] {
        let column = |f: &dyn Fn(&[FootLoad; 2]) -> f64| trial.feet.iter().map(f).collect();
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            grf.push_channel(
                format!("ground_force_{plate}_v{axis}"),
                "N",
                column(&|f| f[side].force[k]),
            )?;
        }
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            grf.push_channel(
                format!("ground_force_{plate}_p{axis}"),
                "m",
                column(&|f| f[side].point[k]),
            )?;
        }
        for axis in ["x", "y", "z"] {
            grf.push_channel(
                format!("ground_torque_{plate}_{axis}"),
                "N m",
                vec![0.0; trial.time.len()],
            )?;
        }
    }
    let grf_path = dir.join(SQUAT_FILES[1]);
    write_storage(
        &grf_path,
        &StorageHeader::new(StorageFormat::Legacy, SQUAT_FILES[1], false),
        &grf,
    )?;
    let xml_path = dir.join(SQUAT_FILES[2]);
    write_text_atomic(&xml_path, &external_loads_xml(SQUAT_FILES[1]))?;
    Ok(vec![ik_path, grf_path, xml_path])
}

/// The external-loads file of the squat, OpenSim-JAM's walking layout with two plates.
fn external_loads_xml(datafile: &str) -> String {
    let force = |name: &str, body: &str, plate: u32| {
        format!(
            "\t\t\t<ExternalForce name=\"{name}\">\n\
             \t\t\t\t<!--Name of the body the force is applied to.-->\n\
             \t\t\t\t<applied_to_body>{body}</applied_to_body>\n\
             \t\t\t\t<!--Name of the body the force is expressed in (default is ground).-->\n\
             \t\t\t\t<force_expressed_in_body>ground</force_expressed_in_body>\n\
             \t\t\t\t<!--Name of the body the point is expressed in (default is ground).-->\n\
             \t\t\t\t<point_expressed_in_body>ground</point_expressed_in_body>\n\
             \t\t\t\t<!--Identifier (string) to locate the force to be applied in the data source.-->\n\
             \t\t\t\t<force_identifier>ground_force_{plate}_v</force_identifier>\n\
             \t\t\t\t<!--Identifier (string) to locate the point to be applied in the data source.-->\n\
             \t\t\t\t<point_identifier>ground_force_{plate}_p</point_identifier>\n\
             \t\t\t\t<!--Identifier (string) to locate the torque to be applied in the data source.-->\n\
             \t\t\t\t<torque_identifier>ground_torque_{plate}_</torque_identifier>\n\
             \t\t\t</ExternalForce>\n"
        )
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n\
         <OpenSimDocument Version=\"40000\">\n\
         \t<ExternalLoads>\n\
         \t\t<objects>\n\
         {}{}\
         \t\t</objects>\n\
         \t\t<groups />\n\
         \t\t<datafile>{datafile}</datafile>\n\
         \t\t<external_loads_model_kinematics_file />\n\
         \t\t<lowpass_cutoff_frequency_for_load_kinematics>-1</lowpass_cutoff_frequency_for_load_kinematics>\n\
         \t</ExternalLoads>\n\
         </OpenSimDocument>\n",
        force("FP1", "calcn_l", 1),
        force("FP2", "calcn_r", 2)
    )
}

/// The six pelvis coordinates' residuals of inverse dynamics over the written squat.
#[derive(Debug, Clone, PartialEq)]
pub struct PelvisResiduals {
    /// Times, s.
    pub time: Vec<f64>,
    /// Column names as inverse dynamics names them (`pelvis_tilt_moment`, ...,
    /// `pelvis_tz_force`), in the model's pelvis coordinate order.
    pub names: Vec<String>,
    /// Per frame, the six residuals (N m for rotations, N for translations).
    pub values: Vec<[f64; 6]>,
}

impl PelvisResiduals {
    /// Largest absolute value of each of the six columns.
    pub fn max_abs(&self) -> [f64; 6] {
        let mut m = [0.0_f64; 6];
        for v in &self.values {
            for k in 0..6 {
                m[k] = m[k].max(v[k].abs());
            }
        }
        m
    }
}

/// Runs arthro-musculo's inverse dynamics (no low-pass, no passive forces: OpenSim's
/// `forces_to_exclude = All`) on the squat files in `dir` (read back with arthro-musculo's
/// readers) and returns the pelvis residuals.
///
/// # Errors
/// [`Error::Musculo`] if the files do not read or inverse dynamics fails.
pub fn pelvis_residuals(model: &Model, dir: &Path) -> Result<PelvisResiduals, Error> {
    let ix = Indices::new(model)?;
    let traj = CoordinateTrajectory::read(model, dir.join(SQUAT_FILES[0]))?;
    let loads = ExternalLoads::read(model, dir.join(SQUAT_FILES[2]))?;
    let settings = IdSettings {
        lowpass_hz: None,
        start: None,
        end: None,
        include_forces: false,
    };
    let id = inverse_dynamics(model, &traj, Some(&loads), &settings)?;
    Ok(PelvisResiduals {
        time: id.time,
        names: ix.pelvis.iter().map(|&c| id.names[c].clone()).collect(),
        values: id.forces.iter().map(|f| ix.pelvis.map(|c| f[c])).collect(),
    })
}

/// Writes the residuals as CSV (`time_s`, then `<name>_Nm` or `<name>_N` per column) to `path`.
///
/// # Errors
/// [`Error::Data`] if the file cannot be written.
pub fn write_pelvis_residuals(path: &Path, r: &PelvisResiduals) -> Result<(), Error> {
    let mut text = String::from("time_s");
    for n in &r.names {
        text.push(',');
        text.push_str(n);
        text.push_str(if n.ends_with("_moment") { "_Nm" } else { "_N" });
    }
    text.push('\n');
    for (t, v) in r.time.iter().zip(&r.values) {
        text.push_str(&format!("{t}"));
        for x in v {
            text.push_str(&format!(",{x}"));
        }
        text.push('\n');
    }
    Ok(write_text_atomic(path, &text)?)
}

/// The name of the pelvis residuals file `datasets-synthetic --squat` writes (with
/// [`write_pelvis_residuals`]) beside the trial's files.
pub const RESIDUALS_FILE: &str = "squat_pelvis_residuals.csv";
