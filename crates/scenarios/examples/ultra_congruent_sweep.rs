//! A 101-frame synthetic activity on the parametric ultra-congruent implant and, where the
//! files are present, on the CAMS-Knee Innex FIXUC surfaces (Fregly law):
//! LC from loads, then DC and LDCS from LC's kinematics and the same loads (consistent targets).
//! Checks that every frame converges, that DC gives the AP / IE loads back as reactions and
//! that the LDCS springs carry almost nothing; prints iterations and time per scenario.
//!
//! `cargo run --release -p arthro-scenarios --example ultra_congruent_sweep`

use std::path::Path;
use std::time::Instant;

use arthro_contact::{ContactModel, FemoralSurface, FreglyLaw, InsertLayer, Thickness};
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::{Dof, JointCoordinates, LengthUnit, StlOptions, read_stl};
use arthro_scenarios::{
    ContactJointModel, FrameSolution, FrameTargets, ScenarioPreset, SolverOptions, Wrench,
    solve_frame,
};
use nalgebra::Vector3;

/// Where the shared CAMS-Knee surfaces live on the development machines.
const CAMS_DIR: &str = "/work/shared/data/implants/cams-innex";

/// Frame `k` of 101: flexion 0 -> 60 deg, axial 600 -> 1800 -> 600 N, AP and IE loads.
fn loads(k: usize) -> (f64, Wrench) {
    let s = k as f64 / 100.0;
    let axial = 600.0 + 1200.0 * (std::f64::consts::PI * s).sin();
    (
        (60.0 * s).to_radians(),
        Wrench::from_newton_and_newton_metres([0.0, -30.0 * s, -axial], [0.0, 1.0, -1.0 + 2.0 * s]),
    )
}

fn run(
    model: &ContactModel<FreglyLaw>,
    preset: ScenarioPreset,
    targets: &[FrameTargets],
    start: JointCoordinates,
) -> Result<(Vec<FrameSolution>, f64), Box<dyn std::error::Error>> {
    let opts = SolverOptions::default();
    let mut cm = ContactJointModel::new(model);
    let mut q = start;
    let mut out = Vec::with_capacity(targets.len());
    let t0 = Instant::now();
    for (k, frame) in targets.iter().enumerate() {
        let sol = solve_frame(&mut cm, &preset.scenario(frame), &q, &opts)?;
        let sol = sol
            .require_converged(&opts)
            .map_err(|e| format!("{preset} frame {k}: {e}"))?;
        q = sol.coordinates;
        out.push(sol);
    }
    Ok((out, t0.elapsed().as_secs_f64()))
}

fn summary(name: &str, sols: &[FrameSolution], secs: f64) {
    let its: Vec<usize> = sols.iter().map(|s| s.iterations).collect();
    let mean = its.iter().sum::<usize>() as f64 / its.len() as f64;
    println!(
        "{name:>5}: {} frames converged, iterations mean {mean:.1} max {}, {secs:.2} s ({:.0} frames/s)",
        sols.len(),
        its.iter().max().unwrap_or(&0),
        sols.len() as f64 / secs
    );
}

/// lc from loads, then dc and ldcs from lc's kinematics; checks and prints.
fn sweep(
    model: &ContactModel<FreglyLaw>,
    nominal: JointCoordinates,
    start: JointCoordinates,
) -> Result<(), Box<dyn std::error::Error>> {
    let lc_targets: Vec<FrameTargets> = (0..=100)
        .map(|k| {
            let (fe, w) = loads(k);
            let mut q = nominal;
            q.fe = fe;
            FrameTargets {
                loads: w,
                coordinates: q,
            }
        })
        .collect();
    let (lc, t_lc) = run(model, ScenarioPreset::Lc, &lc_targets, start)?;
    summary("lc", &lc, t_lc);

    // Consistent targets: the loads and LC's kinematics.
    let targets: Vec<FrameTargets> = lc_targets
        .iter()
        .zip(&lc)
        .map(|(f, s)| FrameTargets {
            loads: f.loads,
            coordinates: s.coordinates,
        })
        .collect();
    let (dc, t_dc) = run(model, ScenarioPreset::Dc, &targets, start)?;
    summary("dc", &dc, t_dc);
    let (ldcs, t_ldcs) = run(model, ScenarioPreset::Ldcs, &targets, start)?;
    summary("ldcs", &ldcs, t_ldcs);

    let mut worst_reaction = [0.0f64; 2];
    let mut worst_spring = [0.0f64; 2];
    let mut worst_kin = 0.0f64;
    for k in 0..targets.len() {
        let applied = targets[k]
            .loads
            .generalized_force(&dc[k].coordinates.jacobian());
        for (n, dof) in [Dof::Ap, Dof::Ie].into_iter().enumerate() {
            let i = dof.index();
            worst_reaction[n] = worst_reaction[n].max((dc[k].reaction[i] - applied[i]).abs());
            worst_spring[n] = worst_spring[n].max(ldcs[k].spring_load[i].abs());
        }
        let (a, b) = (lc[k].coordinates.to_array(), dc[k].coordinates.to_array());
        for i in 0..6 {
            worst_kin = worst_kin.max((a[i] - b[i]).abs());
        }
    }
    println!(
        "dc vs lc: max coordinate difference {worst_kin:.2e} (mm or rad); max AP reaction error \
         {:.2e} N, IE {:.2e} N*mm",
        worst_reaction[0], worst_reaction[1]
    );
    println!(
        "ldcs: max |spring load| AP {:.2e} N, IE {:.2e} N*mm",
        worst_spring[0], worst_spring[1]
    );
    // Bounds as in tests/implant.rs: 10x the residual tolerances, and springs ~0.
    assert!(worst_reaction[0] < 1e-2 && worst_reaction[1] < 1e-1);
    assert!(worst_spring[0] < 1e-3 && worst_spring[1] < 1e-2);
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("parametric ultra-congruent implant (0.5 mm femur, 0.9 mm insert elements)");
    let implant = Implant::preset(ImplantPreset::UltraCongruent)?;
    let model = ContactModel::from_implant(&implant, FreglyLaw::default())?;
    let nominal = implant.nominal_coordinates();
    let mut start = nominal;
    start.si += 0.2;
    sweep(&model, nominal, start)?;

    // The CAMS-Knee Innex FIXUC contact surfaces (metres; uniform 6 mm layer), if present.
    let dir = Path::new(CAMS_DIR);
    let (femur, insert) = (
        dir.join("femur_implant_Mplus_JWI_contact.stl"),
        dir.join("tibia_inlay_JWI_contact.stl"),
    );
    if !(femur.exists() && insert.exists()) {
        println!("CAMS-Knee surfaces not found in {CAMS_DIR}: skipped");
        return Ok(());
    }
    println!("CAMS-Knee Innex FIXUC surfaces");
    let opts = StlOptions::new(LengthUnit::Metre);
    let (femur, _) = read_stl(&femur, &opts)?;
    let (insert, _) = read_stl(&insert, &opts)?;
    let mut layer = InsertLayer::new(&insert, Thickness::Uniform(6.0))?;
    layer.orient_toward(&Vector3::z());
    let model = ContactModel::new(layer, FemoralSurface::new(&femur)?, FreglyLaw::default());
    // The .osim's neutral AP (femoral origin 8 mm posterior), clear of the insert at 22 mm.
    let nominal = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, -8.0, 22.0);
    sweep(&model, nominal, nominal)
}
