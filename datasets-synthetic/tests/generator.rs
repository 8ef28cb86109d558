//! The generator's specification: determinism, magnitudes, error statistics, and the truth
//! model reproducing its own kinematics.

use arthro_data::{CanonicalChannel, Trial};
use arthro_geometry::{Dof, JointCoordinates};
use arthro_scenarios::{ContactJointModel, JointForceModel, Wrench};
use datasets_synthetic::generate::{generate_trial, subject_draws};
use datasets_synthetic::measurement::{
    BIAS_FRACTION, LOAD_FRACTION, SLOW_FRACTION, SLOW_HARMONICS, measure, noise_fraction, range,
};
use datasets_synthetic::templates::{GRAVITY, SubjectFactors, Template};
use datasets_synthetic::truth::TruthModel;
use datasets_synthetic::{Activity, ErrorModel, Options, SUBJECTS, generate_all};

fn k5r_walk_options() -> Options {
    Options {
        only: Some(vec![("K5R", Activity::LevelWalking)]),
        ..Options::default()
    }
}

#[test]
fn same_seed_gives_the_same_bytes() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let opts = k5r_walk_options();
    let sa = generate_all(a.path(), &opts).unwrap();
    let sb = generate_all(b.path(), &opts).unwrap();
    assert_eq!(sa.files.len(), 4);
    for (fa, fb) in sa.files.iter().zip(&sb.files) {
        let (x, y) = (std::fs::read(fa).unwrap(), std::fs::read(fb).unwrap());
        assert!(!x.is_empty());
        assert_eq!(x, y, "{} differs", fa.display());
    }
    // A different seed changes the measured trial.
    let c = tempfile::tempdir().unwrap();
    let sc = generate_all(
        c.path(),
        &Options {
            seed: 7,
            ..k5r_walk_options()
        },
    )
    .unwrap();
    let measured = |s: &datasets_synthetic::Summary| {
        s.files
            .iter()
            .find(|f| f.to_string_lossy().contains("measured") && f.extension().unwrap() == "csv")
            .map(|f| std::fs::read(f).unwrap())
            .unwrap()
    };
    assert_ne!(measured(&sa), measured(&sc));
}

fn peak(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn template_magnitudes_are_those_documented() {
    let mass = 95.6;
    let bw = mass * GRAVITY;
    // Kutzner et al. 2010 peaks (walking 2.6, stair descent 3.5, squat and sit-to-stand 2.5 BW),
    // downhill 3.0 BW (our choice between walking and stair descent).
    let expected = [
        (Activity::LevelWalking, 2.6),
        (Activity::DownhillWalking, 3.0),
        (Activity::StairDescent, 3.5),
        (Activity::SitToStand, 2.5),
        (Activity::Squat, 2.5),
    ];
    for (activity, bw_peak) in expected {
        let t = Template {
            activity,
            body_mass_kg: mass,
            factors: SubjectFactors::NOMINAL,
        };
        let n = 2001;
        let loads: Vec<_> = (0..n).map(|i| t.loads(i as f64 / (n - 1) as f64)).collect();
        let axial = peak(loads.iter().map(|l| -l.force_si_n)) / bw;
        // The template is normalised to its peak on 2001 samples: equal to rounding.
        assert!((axial - bw_peak).abs() < 1e-9, "{activity:?}: {axial} BW");
        assert!(
            loads.iter().all(|l| l.force_si_n < 0.0),
            "{activity:?}: compression"
        );
        // Shear about a tenth of the axial force (Kutzner 2010: 10-20 times smaller).
        for l in &loads {
            let f = -l.force_si_n;
            assert!(l.force_ap_n.abs() <= 0.1 * f + 1e-9, "{activity:?} AP");
            assert!(l.force_ml_n.abs() <= 0.1 * f + 1e-9, "{activity:?} ML");
        }
        let ap_peak = peak(loads.iter().map(|l| l.force_ap_n.abs())) / bw;
        assert!(
            ap_peak > 0.05 * bw_peak,
            "{activity:?}: AP shear {ap_peak} BW"
        );
        // Moments in % BW m inside Kutzner 2010's ranges: AA up to 2.91 (adduction) and
        // FE -0.44 .. 3.16 % BW m.
        let pct = |nm: f64| 100.0 * nm / bw;
        let aa = peak(loads.iter().map(|l| pct(l.moment_aa_nm.abs())));
        let fe_max = peak(loads.iter().map(|l| pct(l.moment_fe_nm)));
        let fe_min = -peak(loads.iter().map(|l| -pct(l.moment_fe_nm)));
        assert!(aa > 0.5 && aa <= 2.91, "{activity:?}: AA {aa} % BW m");
        assert!(
            fe_max <= 3.16 && fe_min >= -0.44,
            "{activity:?}: FE {fe_min}..{fe_max}"
        );
        // Cyclic: the last sample equals the first (periodic shapes), up to rounding.
        let (a, b) = (t.loads(0.0), t.loads(1.0));
        for (x, y) in a.to_array().iter().zip(b.to_array()) {
            assert!((x - y).abs() < 1e-9 * bw, "{activity:?}: not periodic");
        }
        assert!((t.flexion_deg(0.0) - t.flexion_deg(1.0)).abs() < 1e-9);
    }
    // Walking IE moment: about 10 N*m (issue 6).
    let walk = Template {
        activity: Activity::LevelWalking,
        body_mass_kg: mass,
        factors: SubjectFactors::NOMINAL,
    };
    let ie = peak((0..=1000).map(|i| walk.loads(i as f64 / 1000.0).moment_ie_nm.abs()));
    assert!((8.0..=11.0).contains(&ie), "walking IE {ie} N*m");
}

#[test]
fn subject_factors_stay_in_their_ranges() {
    let opts = Options::default();
    for i in 0..SUBJECTS.len() {
        let (f, p) = subject_draws(opts.seed, i, &opts);
        let r = SubjectFactors::RANGES;
        for (v, (lo, hi)) in [f.axial, f.shear, f.moment, f.flexion].into_iter().zip(r) {
            assert!(v >= lo && v <= hi, "subject {i}: {v} outside {lo}..{hi}");
        }
        assert!((0.15..=0.30).contains(&p.wear[0].depth_mm));
        assert!((0.10..=0.20).contains(&p.wear[1].depth_mm));
        // The misregistration is 0.5 deg and 0.5 mm by construction.
        let angle = p.misregistration.rotation.angle().to_degrees();
        assert!((angle - 0.5).abs() < 1e-9, "{angle}");
        assert!((p.misregistration.origin_mm.norm() - 0.5).abs() < 1e-12);
    }
}

/// A true trial with constant channels, for error statistics without a truth solve.
fn flat_trial(frames: usize) -> Trial {
    let time: Vec<f64> = (0..frames).map(|i| i as f64 / 100.0).collect();
    let mut t = Trial::new(time).unwrap();
    for (k, ch) in CanonicalChannel::ALL.into_iter().enumerate() {
        // Loads get a range of 1000 N or N*m: a ramp, so that the range is known exactly.
        let values: Vec<f64> = if k >= 6 {
            (0..frames)
                .map(|i| 1000.0 * i as f64 / (frames - 1) as f64)
                .collect()
        } else {
            vec![k as f64; frames]
        };
        t = t.with_canonical(ch, values).unwrap();
    }
    t
}

#[test]
fn measured_minus_true_matches_the_error_model() {
    let frames = 111;
    let truth = flat_trial(frames);
    let model = ErrorModel::default();
    let seeds = 2000;
    let mut sum = [0.0; 12];
    let mut sum2 = [0.0; 12];
    let mut diff2 = [0.0; 6];
    for seed in 0..seeds {
        let m = measure(&truth, &model, seed).unwrap();
        for (j, ch) in CanonicalChannel::ALL.into_iter().enumerate() {
            let e: Vec<f64> = m
                .canonical(ch)
                .unwrap()
                .iter()
                .zip(truth.canonical(ch).unwrap())
                .map(|(a, b)| a - b)
                .collect();
            sum[j] += e.iter().sum::<f64>() / frames as f64;
            sum2[j] += e.iter().map(|v| v * v).sum::<f64>() / frames as f64;
            if j < 6 {
                diff2[j] +=
                    e.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / (frames - 1) as f64;
            }
        }
    }
    let m = seeds as f64;
    for j in 0..12 {
        let sd = if j < 6 {
            model.kinematic_sd[j]
        } else {
            // Bias and noise, each 1 % of the range (1000).
            (2.0f64).sqrt()
                * LOAD_FRACTION
                * range(truth.canonical(CanonicalChannel::ALL[j]).unwrap())
        };
        let var = sd * sd;
        // Mean: each seed's frame-mean has variance <= var (a mean of correlated N(0, var)
        // variables), so the grand mean has SE <= sd / sqrt(M); allow 4 SE.
        let mean = sum[j] / m;
        assert!(mean.abs() < 4.0 * sd / m.sqrt(), "channel {j}: mean {mean}");
        // Variance: each seed's mean of e^2 has variance <= Var(e^2) = 2 var^2 (Gaussian), so
        // the estimate has SE <= sqrt(2 / M) var; allow 4 SE.
        let v = sum2[j] / m;
        assert!(
            (v - var).abs() < 4.0 * (2.0 / m).sqrt() * var,
            "channel {j}: variance {v} vs {var}"
        );
    }
    // Frame-to-frame differences: Var(de) = 2 sigma_w^2 + sum_k (sigma_s^2 / K) 2 (1 - cos(2 pi k
    // dt / T)) from the model definition (bias cancels), with dt / T = 1 / (frames - 1).
    for (j, (&sd, &d2)) in model.kinematic_sd.iter().zip(&diff2).enumerate() {
        let k = SLOW_HARMONICS as f64;
        let slow: f64 = (1..=SLOW_HARMONICS)
            .map(|h| {
                2.0 * (1.0 - (2.0 * std::f64::consts::PI * h as f64 / (frames - 1) as f64).cos())
            })
            .sum::<f64>()
            * (SLOW_FRACTION * sd).powi(2)
            / k;
        let expected = 2.0 * (noise_fraction() * sd).powi(2) + slow;
        let v = d2 / m;
        assert!(
            (v - expected).abs() < 4.0 * (2.0 / m).sqrt() * expected,
            "dof {j}: difference variance {v} vs {expected}"
        );
    }
    // The split is a partition of the variance.
    let total = BIAS_FRACTION.powi(2) + SLOW_FRACTION.powi(2) + noise_fraction().powi(2);
    assert!((total - 1.0).abs() < 1e-12);
}

#[test]
fn kinematic_scale_scales_the_same_realisation() {
    let truth = flat_trial(50);
    let one = measure(&truth, &ErrorModel::default(), 3).unwrap();
    let two = measure(&truth, &ErrorModel::with_kinematic_scale(2.0), 3).unwrap();
    for ch in CanonicalChannel::ALL {
        for ((a, b), t) in one
            .canonical(ch)
            .unwrap()
            .iter()
            .zip(two.canonical(ch).unwrap())
            .zip(truth.canonical(ch).unwrap())
        {
            let factor = if CanonicalChannel::KINEMATICS.contains(&ch) {
                2.0
            } else {
                1.0
            };
            // Same draws times the factor; 1e-12 is a few ulps of values of order 1000.
            assert!(
                (b - t - factor * (a - t)).abs() < 1e-12 * (1.0 + t.abs()),
                "{ch:?}"
            );
        }
    }
}

#[test]
fn the_true_trial_rerun_in_load_control_reproduces_its_kinematics() {
    let opts = Options::default();
    let k5r = SUBJECTS.iter().position(|s| s.name == "K5R").unwrap();
    let (factors, params) = subject_draws(opts.seed, k5r, &opts);
    let truth = TruthModel::new(params).unwrap();
    let trial = generate_trial(k5r, Activity::LevelWalking, factors, &truth, &opts).unwrap();
    // K5R is a right knee: the written trial is in the implant (right-knee) frame.
    let t = &trial.truth;
    let ch = |c: CanonicalChannel| t.canonical(c).unwrap();
    let fe: Vec<f64> = ch(CanonicalChannel::Fe)
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let loads: Vec<Wrench> = (0..t.len())
        .map(|i| {
            Wrench::from_newton_and_newton_metres(
                [
                    ch(CanonicalChannel::ForceMl)[i],
                    ch(CanonicalChannel::ForceAp)[i],
                    ch(CanonicalChannel::ForceSi)[i],
                ],
                [
                    ch(CanonicalChannel::MomentFe)[i],
                    ch(CanonicalChannel::MomentAa)[i],
                    ch(CanonicalChannel::MomentIe)[i],
                ],
            )
        })
        .collect();
    let rerun = truth.solve_lc(&fe, &loads, "rerun").unwrap();
    let tol = truth.params().solver;
    let mut model = ContactJointModel::new(truth.contact());
    let mut worst = [0.0f64; 6];
    for (i, q) in rerun.coordinates.iter().enumerate() {
        let mut q_true = JointCoordinates::from_degrees_mm(
            ch(CanonicalChannel::Fe)[i],
            ch(CanonicalChannel::Aa)[i],
            ch(CanonicalChannel::Ie)[i],
            ch(CanonicalChannel::Ml)[i],
            ch(CanonicalChannel::Ap)[i],
            ch(CanonicalChannel::Si)[i],
        );
        // The true pose's own residual under the re-run's lc scenario: zero in AA, IE, AP,
        // SI (its loads are its contact wrench, up to rounding) and the contact's ML
        // generalized force in ML (free), which is within the truth's acceptance. Newton's
        // linearisation, dq = K^-1 r with K = -dQ/dq over the five unknowns, predicts the
        // offset of the re-run's equilibrium; the re-run's own residual (within the solver
        // tolerance tol_i) adds about tol_i / k_ii. Allowed: 10x their sum, the margin
        // covering the nonlinearity of the contact over that offset.
        // Revision 3: the contact sits above the support's sink (the truth's SI plus the
        // compliance times the axial force), and its friction state is the one committed at
        // the previous frame's contact pose, as in the truth's own solve.
        let w_implant = truth.params().misregistration.to_implant_frame(&loads[i]);
        let sink = truth.params().support_compliance_mm_per_n * (-w_implant.force.z).max(0.0);
        q_true.si += sink;
        let resp = model.evaluate(&q_true).unwrap();
        let applied = w_implant.generalized_force(&q_true.jacobian());
        let unknowns = [Dof::Aa, Dof::Ie, Dof::Ml, Dof::Ap, Dof::Si];
        let mut r = nalgebra::SVector::<f64, 5>::zeros();
        let mut kk = nalgebra::SMatrix::<f64, 5, 5>::zeros();
        for (a, da) in unknowns.iter().enumerate() {
            let ia = da.index();
            r[a] = resp.generalized_force[ia] + if *da == Dof::Ml { 0.0 } else { applied[ia] };
            for (b, db) in unknowns.iter().enumerate() {
                kk[(a, b)] = -resp.derivative[(ia, db.index())];
            }
        }
        let dq = kk.lu().solve(&r).unwrap();
        for (a, dof) in unknowns.iter().enumerate() {
            let d = dof.index();
            let allowed = 10.0 * (dq[a].abs() + tol.tolerance(*dof) / kk[(a, a)].abs());
            let mut q = *q;
            q.si += sink;
            let diff = (q.to_array()[d] - q_true.to_array()[d]).abs();
            worst[d] = worst[d].max(diff / allowed);
            assert!(
                diff <= allowed,
                "frame {i} {dof:?}: {diff} > {allowed} (residual {}, stiffness {})",
                r[a],
                kk[(a, a)]
            );
        }
        model.commit_friction(&q_true).unwrap();
    }
    println!("worst difference / allowed per DOF: {worst:?}");
}

#[test]
fn ensure_dataset_generates_once_and_again_when_the_options_change() {
    let dir = tempfile::tempdir().unwrap();
    let opts = k5r_walk_options();
    let csv = dir.path().join("true").join("K5R_level_walking.csv");
    datasets_synthetic::ensure_dataset_with(dir.path(), &opts).unwrap();
    assert!(csv.exists());
    // A matching stamp means no regeneration: a removed file stays removed.
    std::fs::remove_file(&csv).unwrap();
    datasets_synthetic::ensure_dataset_with(dir.path(), &opts).unwrap();
    assert!(!csv.exists());
    // Another error model (another stamp) regenerates.
    let half = Options {
        error: ErrorModel::with_kinematic_scale(0.5),
        ..k5r_walk_options()
    };
    datasets_synthetic::ensure_dataset_with(dir.path(), &half).unwrap();
    assert!(csv.exists());
    let stamp =
        std::fs::read_to_string(dir.path().join(datasets_synthetic::generate::STAMP_FILE)).unwrap();
    assert_eq!(stamp, half.stamp());
}

#[test]
fn true_walking_loads_follow_the_template_and_left_knees_are_mirrored() {
    let opts = Options::default();
    let k5r = SUBJECTS.iter().position(|s| s.name == "K5R").unwrap();
    let k1l = SUBJECTS.iter().position(|s| s.name == "K1L").unwrap();
    for i in [k5r, k1l] {
        let (factors, params) = subject_draws(opts.seed, i, &opts);
        let truth = TruthModel::new(params).unwrap();
        let trial = generate_trial(i, Activity::LevelWalking, factors, &truth, &opts).unwrap();
        let template = Template {
            activity: Activity::LevelWalking,
            body_mass_kg: SUBJECTS[i].mass_kg,
            factors,
        };
        let t = trial.truth.to_right_knee_frame();
        let fz = t.canonical(CanonicalChannel::ForceSi).unwrap();
        for (k, &f) in fz.iter().enumerate() {
            let target = template.loads(template.normalised_time(k)).force_si_n;
            // The axial force is load-controlled: equal to the template up to the truth's
            // acceptance (2 % of the force) plus the 0.5 deg misregistration mixing in at most
            // sin(0.5 deg) of the shear and the moment arm change (< 0.1 %).
            assert!(
                (f - target).abs() <= 0.021 * target.abs() + 5.0,
                "{} frame {k}: {f} vs {target}",
                SUBJECTS[i].name
            );
        }
        // Left knees are written in their own frame: ML, AA, IE and their loads change sign.
        let written = trial.truth.canonical(CanonicalChannel::Ie).unwrap();
        let right = t.canonical(CanonicalChannel::Ie).unwrap();
        let sign = if SUBJECTS[i].name.ends_with('L') {
            -1.0
        } else {
            1.0
        };
        for (a, b) in written.iter().zip(right) {
            assert_eq!(*a, sign * b);
        }
    }
}

#[test]
fn ensure_measured_shares_the_truth_and_matches_a_full_generation() {
    // A right and a left knee (the left one is measured through the mirroring).
    let only = Some(vec![
        ("K5R", Activity::LevelWalking),
        ("K1L", Activity::LevelWalking),
    ]);
    let with = |scale: f64| Options {
        error: ErrorModel::with_kinematic_scale(scale),
        only: only.clone(),
        ..Options::default()
    };
    let shared = tempfile::tempdir().unwrap();
    let stems = ["K5R_level_walking", "K1L_level_walking"];
    let files = |dir: &std::path::Path| -> Vec<(String, Vec<u8>)> {
        let mut v = Vec::new();
        for stem in stems {
            for ext in ["csv", "sto"] {
                let p = dir.join(format!("{stem}.{ext}"));
                v.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
        v
    };
    let same = |a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)]| {
        for ((pa, x), (pb, y)) in a.iter().zip(b) {
            assert!(!x.is_empty(), "{pa}");
            assert!(x == y, "{pa} and {pb} differ");
        }
    };
    for scale in [0.5, 2.0] {
        // The reference: a full generation with that error model (truth solved again).
        let full = tempfile::tempdir().unwrap();
        generate_all(full.path(), &with(scale)).unwrap();
        let dirs = datasets_synthetic::ensure_measured(shared.path(), &with(scale)).unwrap();
        assert_eq!(dirs.truth, shared.path().join("true"));
        assert_eq!(
            dirs.measured,
            shared.path().join(format!("measured-kinematic-x{scale}"))
        );
        same(
            &files(&full.path().join("measured")),
            &files(&dirs.measured),
        );
        same(&files(&full.path().join("true")), &files(&dirs.truth));
    }
    // The nominal measured trials are there too (the truth's own data set), and a second call
    // neither solves nor writes again: a removed file stays removed.
    let nominal = datasets_synthetic::ensure_measured(shared.path(), &with(1.0)).unwrap();
    assert_eq!(nominal.measured, shared.path().join("measured"));
    let half = datasets_synthetic::ensure_measured(shared.path(), &with(0.5)).unwrap();
    let csv = half.measured.join("K5R_level_walking.csv");
    std::fs::remove_file(&csv).unwrap();
    datasets_synthetic::ensure_measured(shared.path(), &with(0.5)).unwrap();
    assert!(!csv.exists());
    // A stale stamp (another seed wrote it) rewrites the measured set.
    let stamp = half.measured.join(datasets_synthetic::generate::STAMP_FILE);
    std::fs::write(&stamp, "stale").unwrap();
    datasets_synthetic::ensure_measured(shared.path(), &with(0.5)).unwrap();
    assert!(csv.exists());
    assert_eq!(std::fs::read_to_string(&stamp).unwrap(), with(0.5).stamp());
}

#[test]
fn the_truth_foundation_follows_the_calculix_fe_against_the_elastic_foundation() {
    // papers.md, CalculiX on the ultra-congruent dish, FE / linear EF at 1000 / 2000 N:
    // indentation 1.67 / 1.82, peak pressure 0.72 / 0.78. The truth's foundation against the
    // analysis model's, on the same (unworn) dish: each ratio within 5 % of the FE's.
    use datasets_synthetic::truth::{
        FOUNDATION_PRESSURE_SCALE, SUPPORT_COMPLIANCE_MM_PER_N, foundation_at_load,
    };
    for (load, indentation_fe, peak_fe) in [(1000.0, 1.67, 0.72), (2000.0, 1.82, 0.78)] {
        let (d_ef, p_ef) = foundation_at_load(1.0, 0.0, load).unwrap();
        let (d, p) =
            foundation_at_load(FOUNDATION_PRESSURE_SCALE, SUPPORT_COMPLIANCE_MM_PER_N, load)
                .unwrap();
        let (ri, rp) = (d / d_ef, p / p_ef);
        assert!(
            (ri / indentation_fe - 1.0).abs() < 0.05,
            "{load} N: indentation ratio {ri}"
        );
        assert!(
            (rp / peak_fe - 1.0).abs() < 0.05,
            "{load} N: peak ratio {rp}"
        );
    }
}
