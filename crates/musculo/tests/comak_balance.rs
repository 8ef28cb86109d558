//! OpenSim 4.6 closes the equations of motion at arthro's COMAK solution of the lenhart2015
//! walking example: `scripts/comak_balance.py` put OpenSim's model in arthro's state at eight
//! frames (1.21-2.25 s) and wrote `reference/comak_balance.csv` (OpenSim's inverse dynamics
//! with the external loads, ligaments and springs, muscles excluded; OpenSim's moment arms
//! times arthro's muscle forces; OpenSim's ligament and spring generalized forces alone) and
//! the state, `reference/comak_balance_state.csv`.
//!
//! What OpenSim 4.6 cannot compute comes from arthro: the cartilage contact
//! (`Smith2018ArticularContactForce` is an OpenSim-JAM component), the reserve actuators at
//! arthro's controls and COMAK's damping (a term of COMAK's problem, not a model force).
//!
//! Two checks. (1) The committed imbalance `muscles + contact + reserves + damping - tau`, as
//! the script computed it from OpenSim and arthro's `_generalized_forces.sto`. (2) With the
//! current code, arthro's generalized forces re-evaluated at the stored state
//! ([`ComakProblem::generalized_forces`]): each group OpenSim computes equals OpenSim's, and
//! the imbalance with arthro's current contact, reserves and damping and OpenSim's other
//! terms stays within the bound.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem, FrameSolution};
use arthro_musculo::comak_settings::ComakSettings;

/// The bound on the imbalance, N m or N: arthro's force tolerance (a converged frame's
/// residual is at most 1e-3 N or N m), since OpenSim's terms differ from arthro's by far less
/// (below 1e-10 N m, see [`AGREE`]). It is 1e-5 of the primary coordinates' largest
/// inverse-dynamics moment (86.8 N m at the knee), far inside 1 % of it.
const IMBALANCE: f64 = 1e-3;
/// How closely a group OpenSim computes must equal arthro's at the same state, N or N m: the
/// reference's 12 significant digits of terms up to 1.5e3 N (1.5e-9 N) with a margin of 100;
/// measured 1e-11.
const AGREE: f64 = 1.5e-7;

fn reference(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("reference")
        .join(name)
}

/// A reference CSV as header and rows of strings.
fn read_csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(reference(name)).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

struct Row {
    time: f64,
    coordinate: String,
    values: HashMap<String, f64>,
}

fn balance_rows() -> Vec<Row> {
    let (header, rows) = read_csv("comak_balance.csv");
    rows.into_iter()
        .map(|r| Row {
            time: r[0].parse().unwrap(),
            coordinate: r[1].clone(),
            values: header[3..]
                .iter()
                .zip(&r[3..])
                .map(|(h, v)| (h.clone(), v.parse().unwrap()))
                .collect(),
        })
        .collect()
}

#[test]
fn opensim_closes_the_balance_at_arthros_solution() {
    let rows = balance_rows();
    assert_eq!(rows.len(), 8 * 16, "eight frames, 5 primary + 11 secondary");
    let mut worst = (0.0f64, 0.0, String::new());
    for r in &rows {
        let imb = r.values["imbalance"];
        assert!(imb.is_finite());
        if imb.abs() > worst.0 {
            worst = (imb.abs(), r.time, r.coordinate.clone());
        }
        assert!(
            imb.abs() <= IMBALANCE,
            "t {} {}: imbalance {imb}",
            r.time,
            r.coordinate
        );
    }
    let peak = rows
        .iter()
        .map(|r| r.values["tau_osim"].abs())
        .fold(0.0, f64::max);
    assert!(peak > 1e3 * IMBALANCE);
    println!(
        "largest imbalance {:.2e} at {} s {}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn current_generalized_forces_agree_with_opensim_at_the_reference_state() {
    let Some(dir) = common::lenhart_dir() else {
        return;
    };
    let settings = ComakSettings::read(dir.join("walking_comak_settings.xml")).unwrap();
    let inputs = ComakInputs::read(&settings).unwrap();
    let problem =
        ComakProblem::new(&inputs, &settings, ComakOptions::from_settings(&settings)).unwrap();
    let model = &inputs.model;
    let muscles = problem.muscle_names();
    let reserves = problem.reserve_names();
    // The stored states, per frame.
    let (_, state_rows) = read_csv("comak_balance_state.csv");
    let mut frames: Vec<(f64, FrameSolution)> = Vec::new();
    for r in &state_rows {
        let time: f64 = r[0].parse().unwrap();
        let value: f64 = r[3].parse().unwrap();
        if frames.last().is_none_or(|f| f.0 != time) {
            let nc = model.coordinates.len();
            frames.push((
                time,
                FrameSolution {
                    time,
                    converged: true,
                    iterations: 0,
                    kkt_residual: 0.0,
                    primary_residual_max: 0.0,
                    secondary_residual_max: 0.0,
                    reserve_max: 0.0,
                    unsettled_subproblems: 0,
                    activations: vec![f64::NAN; muscles.len()],
                    muscle_forces: Vec::new(),
                    reserve_controls: vec![f64::NAN; reserves.len()],
                    q: vec![f64::NAN; nc],
                    qd: vec![f64::NAN; nc],
                    qdd: vec![f64::NAN; nc],
                    contacts: Vec::new(),
                    seconds: 0.0,
                },
            ));
        }
        let f = &mut frames.last_mut().unwrap().1;
        let name = r[2].as_str();
        let coord = || model.coordinate_index(name).unwrap();
        match r[1].as_str() {
            "value" => f.q[coord()] = value,
            "speed" => f.qd[coord()] = value,
            "acc" => f.qdd[coord()] = value,
            "activation" => f.activations[muscles.iter().position(|m| m == name).unwrap()] = value,
            "reserve" => {
                f.reserve_controls[reserves.iter().position(|m| m == name).unwrap()] = value
            }
            other => panic!("unknown kind {other}"),
        }
    }
    assert_eq!(frames.len(), 8);
    let rows = balance_rows();
    let mut worst_agree = 0.0f64;
    let mut worst_imbalance = 0.0f64;
    for (time, f) in &frames {
        assert!(f.q.iter().chain(&f.qd).chain(&f.qdd).all(|v| v.is_finite()));
        assert!(
            f.activations
                .iter()
                .chain(&f.reserve_controls)
                .all(|v| v.is_finite())
        );
        let g = problem.generalized_forces(f).unwrap();
        for r in rows.iter().filter(|r| r.time == *time) {
            let c = model.coordinate_index(&r.coordinate).unwrap();
            let v = &r.values;
            let pairs = [
                (
                    "inverse dynamics with ligaments and springs",
                    g.inverse_dynamics[c] - g.ligaments[c] - g.springs[c],
                    v["tau_osim"],
                ),
                ("muscles", g.muscles[c], v["muscles_osim"]),
                ("ligaments", g.ligaments[c], v["ligaments_osim"]),
                ("springs", g.springs[c], v["springs_osim"]),
            ];
            for (what, ours, theirs) in pairs {
                let d = (ours - theirs).abs();
                worst_agree = worst_agree.max(d);
                assert!(
                    d <= AGREE,
                    "t {time} {}: {what}: arthro {ours}, OpenSim {theirs}",
                    r.coordinate
                );
            }
            let imbalance =
                v["muscles_osim"] + g.contact[c] + g.reserves[c] + g.damping[c] - v["tau_osim"];
            worst_imbalance = worst_imbalance.max(imbalance.abs());
            assert!(
                imbalance.abs() <= IMBALANCE,
                "t {time} {}: imbalance {imbalance} with the current contact",
                r.coordinate
            );
        }
    }
    println!(
        "largest difference from OpenSim {worst_agree:.2e}; largest imbalance {worst_imbalance:.2e}"
    );
}
