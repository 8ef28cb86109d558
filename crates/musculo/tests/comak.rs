//! The COMAK solver on lenhart2015's walking trial (OpenSim-JAM's example settings,
//! `data/lenhart2015/walking_comak_settings.xml`): a few frames from the start of the window,
//! each converged to the stated tolerances, the residuals re-checked independently of the
//! solver's own bookkeeping.

mod common;

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
use arthro_musculo::comak_settings::ComakSettings;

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
        // Independently of the solver's bookkeeping: the residual recomputed from the
        // reported activations, reserves and pose.
        let k = problem.times().iter().position(|t| *t == s.time).unwrap();
        let prev_s: Vec<f64> = if k == 0 {
            settle.secondary.clone()
        } else {
            secondary.iter().map(|&c| sols[k - 1].q[c]).collect()
        };
        let r = problem.residual_at(k, &prev_s, s).unwrap();
        let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst <= 1e-3, "t {}: recomputed residual {worst}", s.time);
        // Stance: the tibiofemoral contact carries load, below five body weights (62 kg).
        let f = s.contacts[0].force.norm();
        assert!(
            f > 0.5 * 62.0 * 9.80665 && f < 5.0 * 62.0 * 9.80665,
            "t {}: {f} N",
            s.time
        );
    }
}
