//! arthro's COMAK solver against scipy's SLSQP on a reduced problem: the planar knee of
//! `scripts/comak_planar_slsqp.py` (`reference/comak_planar_knee.osim`, built with the
//! OpenSim 4.6 API: a tibia on a `CustomJoint` with the flexion prescribed and the anterior and
//! superior translations secondary, each held by a `SpringGeneralizedForce`; three
//! `Millard2012EquilibriumMuscle`s on straight paths; a reserve per coordinate). The script
//! writes the same problem out in closed form (checked there against OpenSim's moment arms
//! and inverse dynamics to 2e-16), solves it with COMAK's cost and constraints by
//! `scipy.optimize.minimize(method="SLSQP", ftol=1e-12)` at five flexion angles, and records
//! the activations, reserve controls, translations, objective and its own first-order
//! optimality residual in `reference/comak_planar_slsqp.csv`.
//!
//! Tolerances, from both solvers' first-order optimality residuals (relative to the cost
//! gradient's largest entry `|g|`, as [`arthro_musculo::comak::FrameSolution::kkt_residual`]
//! measures it, the unknowns in activations, reserve controls and millimetres): with
//! `eps = eps_slsqp + eps_arthro` (SLSQP's recorded residual, at most 2.3e-8 with
//! `ftol = 1e-12`, plus arthro's tolerance, set to 1e-8 here), the Lagrangian's gradient at
//! either point is within `sqrt(8) eps |g|` (2-norm over the 8 unknowns) of zero, so the two
//! points differ by at most `S sqrt(8) eps |g|`, `S` the sensitivity the script records (the
//! 2-norm of `Z (Z^T W Z)^-1 Z^T`, `W` the Lagrangian's Hessian, `Z` the null space of the
//! constraints and active bounds; 5e-4 here, set by the reserves' curvature 2000), taken
//! twice for the second-order terms; the objective within the first-order change
//! `sum_i |g_i| tol + 1/2 sum_i H_ii tol^2`.

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem, FrameSolution};
use arthro_musculo::comak_settings::ComakSettings;
use std::path::PathBuf;

/// (F_max N, l_opt m) of vasti, rectus, hamstring, as in the script and the model.
const MUSCLES: [(f64, f64); 3] = [(3000.0, 0.09), (1200.0, 0.11), (2000.0, 0.10)];
/// arthro's optimality tolerance in this test (relative, as `kkt_residual`): the residual is
/// evaluated with the secondary Jacobian's central differences (step 1e-6, rounding about
/// 1e-10 relative), and stalls near 1.2e-9 at 35 deg, so 1e-8 and not tighter.
const ARTHRO_KKT: f64 = 1e-8;

fn reference(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("reference")
        .join(name)
}

fn settings_xml(model: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><COMAKTool>
  <model_file>{model}</model_file>
  <coordinates_file>knee.mot</coordinates_file>
  <results_directory>results</results_directory>
  <start_time>0.02</start_time><stop_time>0.04</stop_time>
  <time_step>-1</time_step><lowpass_filter_frequency>-1</lowpass_filter_frequency>
  <prescribed_coordinates></prescribed_coordinates>
  <primary_coordinates>/jointset/knee/knee_flex</primary_coordinates>
  <COMAKSecondaryCoordinateSet><objects>
    <COMAKSecondaryCoordinate name="knee_tx"><coordinate>/jointset/knee/knee_tx</coordinate>
      <comak_damping>0</comak_damping><max_change>0.05</max_change></COMAKSecondaryCoordinate>
    <COMAKSecondaryCoordinate name="knee_ty"><coordinate>/jointset/knee/knee_ty</coordinate>
      <comak_damping>0</comak_damping><max_change>0.05</max_change></COMAKSecondaryCoordinate>
  </objects></COMAKSecondaryCoordinateSet>
  <settle_secondary_coordinates_at_start>true</settle_secondary_coordinates_at_start>
  <settle_threshold>1e-9</settle_threshold>
  <max_iterations>100</max_iterations>
</COMAKTool></OpenSimDocument>"#
    )
}

#[test]
fn planar_knee_matches_scipy_slsqp() {
    let frames = compare("comak_planar_slsqp.csv", false);
    // The hamstring at its lower bound at the small angles, active at the large ones.
    for (deg, f) in frames {
        if deg < 40.0 {
            assert_eq!(f.activations[2], 0.0, "{deg} deg");
        } else {
            assert!(f.activations[2] > 1e-3, "{deg} deg");
        }
    }
}

/// The physiological muscle (`ComakOptions::physiological_muscles`) against the script's
/// closed form with OpenSim 4.6's own curves (`calcValue`), at 35, 55 and 75 deg: at 35 deg the
/// vasti's passive force is large, both anterior muscles sit at their zero bound and the
/// hamstring and the flexion reserve hold the knee.
#[test]
fn planar_knee_with_physiological_muscles_matches_scipy_slsqp() {
    let frames = compare("comak_planar_slsqp_physiological.csv", true);
    let (_, f35) = &frames[0];
    assert_eq!(f35.activations[0], 0.0);
    assert!(f35.activations[2] > 0.4);
    // The reported tendon force includes the passive force.
    assert!(f35.muscle_forces[0] > 100.0, "{:?}", f35.muscle_forces);
}

/// Runs arthro's COMAK on the planar knee at every angle of the reference `name` and compares
/// (the tolerances of the module documentation); returns each angle's last frame.
fn compare(name: &str, physiological: bool) -> Vec<(f64, FrameSolution)> {
    let text = std::fs::read_to_string(reference(name)).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let dir = std::env::temp_dir().join(format!(
        "arthro-comak-planar-{}-{physiological}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let model = reference("comak_planar_knee.osim");
    std::fs::write(
        dir.join("comak.xml"),
        settings_xml(&model.display().to_string()),
    )
    .unwrap();
    let vmax = MUSCLES.iter().map(|m| m.0 * m.1).fold(0.0, f64::max);
    let h_a: Vec<f64> = MUSCLES.iter().map(|m| 2e6 * m.0 * m.1 / vmax).collect();
    let h_u = 2000.0; // reserves: optimal force 1
    let mut worst = [0.0f64; 4];
    let mut out = Vec::new();
    for row in &rows {
        let deg = row[col("flexion_deg")];
        let mut mot = String::from(
            "Coordinates\nversion=1\nnRows=7\nnColumns=4\ninDegrees=yes\nendheader\n\
             time\tknee_flex\tknee_tx\tknee_ty\n",
        );
        for k in 0..7 {
            mot.push_str(&format!("{:.2}\t{deg}\t0\t0\n", k as f64 * 0.01));
        }
        std::fs::write(dir.join("knee.mot"), mot).unwrap();
        let settings = ComakSettings::read(dir.join("comak.xml")).unwrap();
        let inputs = ComakInputs::read(&settings).unwrap();
        let mut options = ComakOptions::from_settings(&settings);
        options.optimality_tolerance = ARTHRO_KKT;
        options.force_tolerance = 1e-9;
        options.physiological_muscles = physiological;
        let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
        assert_eq!(problem.muscle_names(), ["vasti", "rectus", "hamstring"]);
        let reserves = problem.reserve_names();
        let (_, frames) = problem.run(|_, _, _| {}).unwrap();
        let model = &inputs.model;
        let tx = model.coordinate_index("knee_tx").unwrap();
        let ty = model.coordinate_index("knee_ty").unwrap();

        // The tolerances of the module documentation, from SLSQP's point.
        let a_ref = [
            row[col("a_vasti")],
            row[col("a_rectus")],
            row[col("a_hamstring")],
        ];
        let u_ref = [
            row[col("u_knee_flex")],
            row[col("u_knee_tx")],
            row[col("u_knee_ty")],
        ];
        let g: Vec<f64> = (0..3)
            .map(|m| h_a[m] * a_ref[m])
            .chain(u_ref.iter().map(|u| h_u * u))
            .collect();
        let g_inf = g.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let eps = row[col("kkt_residual")] + ARTHRO_KKT;
        // The gradient error's 2-norm is at most sqrt(8) eps |g| over the 8 unknowns.
        let tol = 2.0 * row[col("sensitivity")] * 8f64.sqrt() * eps * g_inf;
        let (tol_a, tol_u, tol_s) = ([tol; 3], tol, tol * 1e-3);
        let curvature: f64 = h_a.iter().sum::<f64>() + 3.0 * h_u;
        let tol_f = g.iter().map(|g| g.abs() * tol).sum::<f64>() + 0.5 * curvature * tol * tol;
        for f in &frames {
            assert!(f.converged, "{deg} deg: {f:?}");
            assert!(f.kkt_residual <= ARTHRO_KKT);
            for m in 0..3 {
                let d = (f.activations[m] - a_ref[m]).abs();
                worst[0] = worst[0].max(d);
                assert!(
                    d <= tol_a[m],
                    "{deg} deg, muscle {m}: arthro {} SLSQP {} (tolerance {:.1e})",
                    f.activations[m],
                    a_ref[m],
                    tol_a[m]
                );
            }
            for (name, u) in ["knee_flex_reserve", "knee_tx_reserve", "knee_ty_reserve"]
                .iter()
                .zip(u_ref)
            {
                let r = reserves.iter().position(|n| n == name).unwrap();
                let d = (f.reserve_controls[r] - u).abs();
                worst[1] = worst[1].max(d);
                assert!(
                    d <= tol_u,
                    "{deg} deg, {name}: arthro {} SLSQP {u} (tolerance {tol_u:.1e})",
                    f.reserve_controls[r]
                );
            }
            for (c, name) in [(tx, "knee_tx_m"), (ty, "knee_ty_m")] {
                let d = (f.q[c] - row[col(name)]).abs();
                worst[2] = worst[2].max(d);
                assert!(
                    d <= tol_s,
                    "{deg} deg, {name}: arthro {} SLSQP {} (tolerance {tol_s:.1e})",
                    f.q[c],
                    row[col(name)]
                );
            }
            // COMAK's objective at arthro's point, from the definitions.
            let objective: f64 = (0..3)
                .map(|m| h_a[m] / 2.0 * f.activations[m].powi(2))
                .sum::<f64>()
                + f.reserve_controls
                    .iter()
                    .map(|u| 1000.0 * u * u)
                    .sum::<f64>();
            let d = (objective - row[col("objective")]).abs();
            worst[3] = worst[3].max(d / row[col("objective")]);
            assert!(
                d <= tol_f,
                "{deg} deg: objective arthro {objective} SLSQP {} (tolerance {tol_f:.1e})",
                row[col("objective")]
            );
        }
        out.push((deg, frames.last().unwrap().clone()));
    }
    std::fs::remove_dir_all(&dir).ok();
    println!("{name}: {} angles", rows.len());
    println!(
        "largest differences from SLSQP: activation {:.1e}, reserve control {:.1e}, \
         translation {:.1e} m, objective {:.1e} relative",
        worst[0], worst[1], worst[2], worst[3]
    );
    out
}
