//! The COMAK solver on lenhart2015's walking trial (OpenSim-JAM's example settings,
//! `data/lenhart2015/walking_comak_settings.xml`): a few frames from the start of the window,
//! each converged to the stated tolerances; the residual, the solver's secondary Jacobian and
//! first-order optimality (KKT) re-checked against a residual assembled here from the crate's
//! public pieces (not the solver's evaluation code) and its central differences; and the window
//! through the swing frames 2.09-2.12 s, each converged.

mod common;

use arthro_musculo::Kinematics;
use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem, FrameSolution};
use arthro_musculo::comak_settings::ComakSettings;
use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::inverse_dynamics::{generalized_forces, passive_generalized_forces};
use arthro_musculo::path::{OpenSimWrapping, length_and_moment_arms};

/// The equations of motion's residual at a reported frame, assembled here from the crate's
/// public pieces (inverse dynamics, its passive forces, the contact models, path moment arms),
/// not from the solver's evaluation code: per primary and secondary coordinate (N or N m).
struct Check<'a> {
    inputs: &'a ComakInputs,
    contacts: Vec<ArticularContactModel>,
    cons: Vec<usize>,
    secondary: Vec<usize>,
    damping: Vec<f64>,
    muscles: Vec<usize>,
    reserves: Vec<(usize, f64)>,
}

impl Check<'_> {
    /// `x` = activations, reserve controls, secondary values; `f` gives the rest of the state.
    fn residual(&self, f: &FrameSolution, x: &[f64], s_prev: &[f64], dt: f64) -> Vec<f64> {
        let model = &self.inputs.model;
        let (nm, nr) = (self.muscles.len(), self.reserves.len());
        let (mut q, mut qd, qdd) = (f.q.clone(), f.qd.clone(), f.qdd.clone());
        for (k, &c) in self.secondary.iter().enumerate() {
            q[c] = x[nm + nr + k];
            qd[c] = (q[c] - s_prev[k]) / dt;
        }
        let kin = Kinematics::new(model, &q).unwrap();
        let loads = self.inputs.loads.as_ref().unwrap().at(f.time, &kin);
        let tau = generalized_forces(&kin, &qd, &qdd, &loads);
        let passive = passive_generalized_forces(&kin, &qd).unwrap();
        let mut r: Vec<f64> = self.cons.iter().map(|&c| passive[c] - tau[c]).collect();
        for pair in &self.contacts {
            let g = pair.evaluate(&kin, &mut pair.new_cache()).unwrap();
            for (i, &c) in self.cons.iter().enumerate() {
                r[i] += g.generalized_forces[c];
            }
        }
        for (k, &m) in self.muscles.iter().enumerate() {
            let mus = &model.muscles[m];
            let (_, arms) =
                length_and_moment_arms(&kin, &model.paths[mus.path], &self.cons, &OpenSimWrapping);
            for i in 0..r.len() {
                r[i] += x[k] * mus.max_isometric_force * arms[i];
            }
        }
        for (k, &(c, fo)) in self.reserves.iter().enumerate() {
            let i = self.cons.iter().position(|&cc| cc == c).unwrap();
            r[i] += x[nm + k] * fo;
        }
        for (k, &c) in self.secondary.iter().enumerate() {
            let i = self.cons.iter().position(|&cc| cc == c).unwrap();
            r[i] -= self.damping[k] * (q[c] - s_prev[k]) / dt;
        }
        r
    }
}

#[test]
fn walking_frames_converge() {
    let Some(dir) = common::lenhart_dir() else {
        return;
    };
    let mut settings = ComakSettings::read(dir.join("walking_comak_settings.xml")).unwrap();
    let frames: usize = std::env::var("ARTHRO_COMAK_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    if let Some(t) = std::env::var("ARTHRO_COMAK_START")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        settings.start_time = t;
    }
    settings.stop_time = settings.start_time + (frames as f64 - 0.5) * 0.01;
    let inputs = ComakInputs::read(&settings).unwrap();
    let options = ComakOptions::from_settings(&settings);
    let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
    let settle = problem.settle().unwrap();
    let model = &inputs.model;
    let reserves = problem
        .reserves()
        .iter()
        .map(|r| (r.coordinate, r.optimal_force))
        .collect();
    let cons: Vec<usize> = settings
        .primary_coordinates
        .iter()
        .chain(settings.secondary_coordinates.iter().map(|s| &s.coordinate))
        .map(|n| model.coordinate_index(n).unwrap())
        .collect();
    let check = Check {
        inputs: &inputs,
        contacts: ["tf_contact", "pf_contact"]
            .iter()
            .map(|n| ArticularContactModel::from_model(model, n).unwrap())
            .collect(),
        secondary: problem.secondary_coordinates().to_vec(),
        cons,
        damping: settings
            .secondary_coordinates
            .iter()
            .map(|s| s.comak_damping)
            .collect(),
        muscles: (0..model.muscles.len())
            .filter(|&m| model.muscles[m].applies_force)
            .collect(),
        reserves,
    };
    println!("settle: {settle:?}");
    let (_, sols) = problem
        .run(|k, n, s| {
            println!(
                "frame {}/{} t {:.2}: converged {} it {} kkt {:.2e} prim {:.2e} sec {:.2e} reserve {:.2e} tf {:.1} N pf {:.1} N ({:.2} s)",
                k + 1,
                n,
                s.time,
                s.converged,
                s.iterations,
                s.kkt_residual,
                s.primary_residual_max,
                s.secondary_residual_max,
                s.reserve_max,
                s.contacts[0].force.norm(),
                s.contacts[1].force.norm(),
                s.seconds
            )
        })
        .unwrap();
    assert_eq!(sols.len(), frames);
    assert!(settle.converged, "{settle:?}");
    let names = problem.muscle_names();
    let secondary = problem.secondary_coordinates().to_vec();
    let mut prev: Vec<f64> = settle.secondary.clone();
    for s in &sols {
        assert!(s.converged, "t {}: {s:?}", s.time);
        assert!(s.primary_residual_max <= 1e-3 && s.secondary_residual_max <= 1e-3);
        assert!(s.kkt_residual <= 1e-3);
        assert_eq!(s.activations.len(), names.len());
        assert!(
            s.activations
                .iter()
                .all(|a| (-1e-12..=1.0 + 1e-12).contains(a))
        );
        // The secondary coordinates move at most `max_change` (0.05) from frame to frame.
        for (k, &c) in secondary.iter().enumerate() {
            assert!((s.q[c] - prev[k]).abs() <= 0.05 + 1e-12);
        }
        prev = secondary.iter().map(|&c| s.q[c]).collect();
        // Independently of the solver's evaluation code: the residual assembled from the
        // crate's public pieces at the reported activations, reserves and pose, and first-order
        // optimality with its Jacobian by central differences.
        let k = problem.times().iter().position(|t| *t == s.time).unwrap();
        let prev_s: Vec<f64> = if k == 0 {
            settle.secondary.clone()
        } else {
            secondary.iter().map(|&c| sols[k - 1].q[c]).collect()
        };
        let x: Vec<f64> = s
            .activations
            .iter()
            .chain(&s.reserve_controls)
            .copied()
            .chain(secondary.iter().map(|&c| s.q[c]))
            .collect();
        let r = check.residual(s, &x, &prev_s, 0.01);
        let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst <= 1e-3, "t {}: recomputed residual {worst}", s.time);
        // The generalized forces by group (the `_generalized_forces.sto` columns) add up to the
        // same residual on the constrained coordinates.
        let groups = problem.generalized_forces(s).unwrap().residual();
        for (i, &c) in check.cons.iter().enumerate() {
            assert!(
                (groups[c] - r[i]).abs() <= 1e-6,
                "t {}: coordinate {c}: groups {} vs {}",
                s.time,
                groups[c],
                r[i]
            );
        }
        // The solver's secondary Jacobian against central differences of the independent
        // residual, column by column relative to the column's largest entry.
        let js = problem.secondary_jacobian_at(k, &prev_s, s).unwrap();
        let (nm, nr) = (s.activations.len(), s.reserve_controls.len());
        for j in 0..js.ncols() {
            let h = 1e-7;
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[nm + nr + j] += h;
            xm[nm + nr + j] -= h;
            let rp = check.residual(s, &xp, &prev_s, 0.01);
            let rm = check.residual(s, &xm, &prev_s, 0.01);
            let fd: Vec<f64> = rp
                .iter()
                .zip(&rm)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            let err = (0..fd.len())
                .map(|r| (fd[r] - js[(r, j)]).abs())
                .fold(0.0, f64::max);
            let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            println!(
                "t {}: dR/ds column {j}: |fd - J| {err:.2e} of {scale:.2e}",
                s.time
            );
            assert!(
                err <= 2e-3 * scale,
                "t {} column {j}: {err} of {scale}",
                s.time
            );
        }
        kkt_check(&check, s, &x, &prev_s);
        // Stance: the tibiofemoral contact carries load, below five body weights (62 kg).
        let f = s.contacts[0].force.norm();
        assert!(
            f > 0.5 * 62.0 * 9.80665 && f < 5.0 * 62.0 * 9.80665,
            "t {}: {f} N",
            s.time
        );
    }
}

/// First-order optimality at a reported frame, from the cost as OpenSim-JAM's `COMAKTarget`
/// defines it (`1e6 V |a|^2`, `V = l_opt F_max` normalised by the largest; `1000 |u F|^2`) and
/// the Jacobian of [`Check::residual`] by central differences, the secondary translations in
/// millimetres: with least-squares multipliers over the variables off their bounds, the
/// projected gradient of the Lagrangian relative to the cost gradient's largest entry.
fn kkt_check(check: &Check, f: &FrameSolution, x: &[f64], s_prev: &[f64]) {
    let model = &check.inputs.model;
    let (nm, nr, ns) = (
        check.muscles.len(),
        check.reserves.len(),
        check.secondary.len(),
    );
    let n = nm + nr + ns;
    let vols: Vec<f64> = check
        .muscles
        .iter()
        .map(|&m| model.muscles[m].optimal_fiber_length * model.muscles[m].max_isometric_force)
        .collect();
    let vmax = vols.iter().copied().fold(0.0, f64::max);
    let mut grad = vec![0.0; n];
    for m in 0..nm {
        grad[m] = 2.0 * 1e6 * vols[m] / vmax * x[m];
    }
    for (k, &(_, fo)) in check.reserves.iter().enumerate() {
        grad[nm + k] = 2000.0 * fo * fo * x[nm + k];
    }
    let unit: Vec<f64> = (0..n)
        .map(|i| {
            if i >= nm + nr
                && model.coordinates[check.secondary[i - nm - nr]].motion_type
                    == arthro_musculo::model::MotionType::Translational
            {
                1e-3
            } else {
                1.0
            }
        })
        .collect();
    let rows = check.cons.len();
    let mut jac = vec![vec![0.0; n]; rows];
    for i in 0..n {
        let h = if i < nm + nr { 1e-4 } else { 1e-7 };
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[i] += h;
        xm[i] -= h;
        let rp = check.residual(f, &xp, s_prev, 0.01);
        let rm = check.residual(f, &xm, s_prev, 0.01);
        for r in 0..rows {
            jac[r][i] = (rp[r] - rm[r]) / (2.0 * h) * unit[i];
        }
    }
    let free: Vec<usize> = (0..n)
        .filter(|&i| {
            if i < nm {
                x[i] > 1e-10 && x[i] < 1.0 - 1e-10
            } else if i < nm + nr {
                true
            } else {
                (x[i] - s_prev[i - nm - nr]).abs() < 0.05 - 1e-10
            }
        })
        .collect();
    let mut a = vec![vec![0.0; rows + 1]; rows];
    for r in 0..rows {
        for c in 0..rows {
            a[r][c] = free.iter().map(|&i| jac[r][i] * jac[c][i]).sum();
        }
        a[r][rows] = -free.iter().map(|&i| jac[r][i] * grad[i]).sum::<f64>();
    }
    for p in 0..rows {
        let piv = (p..rows)
            .max_by(|&i, &j| a[i][p].abs().total_cmp(&a[j][p].abs()))
            .unwrap();
        a.swap(p, piv);
        let prow = a[p].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != p {
                let fct = row[p] / prow[p];
                for (v, pv) in row.iter_mut().zip(&prow).skip(p) {
                    *v -= fct * pv;
                }
            }
        }
    }
    let lambda: Vec<f64> = (0..rows).map(|r| a[r][rows] / a[r][r]).collect();
    let gscale = grad.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    let mut at = 0;
    for i in 0..n {
        let z = grad[i] + (0..rows).map(|r| jac[r][i] * lambda[r]).sum::<f64>();
        let v = if free.contains(&i) {
            z.abs()
        } else if i < nm && x[i] <= 1e-10 {
            (-z).max(0.0)
        } else if i < nm {
            z.max(0.0)
        } else {
            0.0
        };
        if v / gscale > worst {
            worst = v / gscale;
            at = i;
        }
    }
    println!(
        "t {}: independent KKT residual {worst:.2e} at variable {at} (solver: {:.2e})",
        f.time, f.kkt_residual
    );
    assert!(
        worst <= 2e-3,
        "t {}: independent KKT residual {worst}",
        f.time
    );
}

/// The window from its start through the swing frames 2.09-2.12 s, warm-started frame to frame
/// as the command runs it: every frame converges and no quadratic subproblem stops at its
/// iteration limit. Before the primal active-set method tested its multipliers right after a
/// full, unblocked step, those four frames ended at the SQP iteration limit with KKT residuals
/// of 3e-2 to 0.27, their subproblems unfinished.
#[test]
fn walking_swing_frames_converge() {
    let Some(dir) = common::lenhart_dir() else {
        return;
    };
    let mut settings = ComakSettings::read(dir.join("walking_comak_settings.xml")).unwrap();
    settings.stop_time = 2.125;
    let inputs = ComakInputs::read(&settings).unwrap();
    let options = ComakOptions::from_settings(&settings);
    let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
    let (settle, sols) = problem.run(|_, _, _| {}).unwrap();
    assert!(settle.is_some_and(|s| s.converged));
    assert!(sols.last().is_some_and(|s| (s.time - 2.12).abs() < 1e-9));
    for s in &sols {
        assert!(
            s.converged && s.kkt_residual <= 1e-3,
            "t {}: converged {} it {} kkt {:.2e}",
            s.time,
            s.converged,
            s.iterations,
            s.kkt_residual
        );
        assert_eq!(s.unsettled_subproblems, 0, "t {}", s.time);
    }
}
