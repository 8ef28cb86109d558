//! The parametric implants of arthro-geometry at a gait-like axial force.

use arthro_contact::{ContactModel, FreglyLaw, PressureLaw};
use arthro_geometry::{Implant, ImplantPreset};

fn model<L: PressureLaw>(implant: &Implant, law: L) -> ContactModel<L> {
    ContactModel::from_implant(implant, law).unwrap()
}

#[test]
fn parametric_implants_at_2000_n_are_symmetric_and_gait_like() {
    let mut peaks = Vec::new();
    for preset in [
        ImplantPreset::UltraCongruent,
        ImplantPreset::CruciateRetaining,
    ] {
        let implant = Implant::preset(preset).unwrap();
        let m = model(&implant, FreglyLaw::default());
        let mut cache = m.new_cache();
        let mut q = implant.nominal_coordinates();
        let si0 = q.si;
        // Bisection on si in [si0 - 1, si0 + 0.1]: in contact 1 mm below the touching height,
        // clear 0.1 mm above it.
        let (mut lo, mut hi) = (si0 - 1.0, si0 + 0.1);
        for _ in 0..50 {
            q.si = 0.5 * (lo + hi);
            if m.evaluate(&q.to_pose(), &mut cache)
                .unwrap()
                .total
                .axial_force()
                > 2000.0
            {
                lo = q.si;
            } else {
                hi = q.si;
            }
        }
        q.si = lo;
        let r = m.evaluate(&q.to_pose(), &mut cache).unwrap();
        println!(
            "{}: depth {:.4} mm, F med / lat {:.0} / {:.0} N, area {:.1} mm2, peak {:.2} MPa, active {}",
            preset.name(),
            si0 - q.si,
            r.medial.axial_force(),
            r.lateral.axial_force(),
            r.total.area,
            r.total.peak_pressure,
            r.total.active_elements
        );
        assert!((r.total.axial_force() - 2000.0).abs() < 1.0);
        // The implant is mirror-symmetric in x; its meshes are too up to the generator's
        // rounding, so the compartments share the load equally within a few elements' share.
        let share = r.medial.axial_force() / r.total.axial_force();
        assert!((share - 0.5).abs() < 0.01, "medial share {share}");
        peaks.push((r.total.peak_pressure, r.total.area));
    }
    // The cruciate-retaining insert: the plausibility band of the CAMS-Knee test (10-30 MPa
    // reported for gait, widened by the EF-versus-FE spread of papers.md).
    let (uc, cr) = (peaks[0], peaks[1]);
    assert!(cr.0 > 6.0 && cr.0 < 42.0, "CR peak {} MPa", cr.0);
    // Conformity spreads the load: the ultra-congruent insert has the larger area and the lower
    // peak.
    assert!(uc.1 > cr.1 && uc.0 < cr.0);
}

/// Largest second difference of the contact force (all three components, N) along an ML
/// sweep of the femur at a deep-squat pose where the sharp-edged femur stalled the solver (76 deg
/// flexion, 6.4 deg external rotation, 11.7 mm posterior: frame 160 of the synthetic K1L squat),
/// at the height where the axial force is 2600 N; and that force.
fn ml_sweep_roughness(implant: &Implant) -> (f64, f64) {
    let m = model(implant, FreglyLaw::default());
    let mut cache = m.new_cache();
    let mut q = implant.nominal_coordinates();
    q.fe = 76.2f64.to_radians();
    q.aa = 0.88f64.to_radians();
    q.ie = -6.41f64.to_radians();
    q.ap = -11.66;
    q.ml = 0.1;
    let (mut lo, mut hi) = (q.si - 15.0, q.si + 1.0);
    for _ in 0..60 {
        q.si = 0.5 * (lo + hi);
        let f = m
            .evaluate(&q.to_pose(), &mut cache)
            .unwrap()
            .total
            .axial_force();
        if f > 2600.0 {
            lo = q.si;
        } else {
            hi = q.si;
        }
    }
    let forces: Vec<_> = (0..=500)
        .map(|i| {
            q.ml = -0.15 + 1e-3 * i as f64;
            m.evaluate(&q.to_pose(), &mut cache).unwrap().wrench.force
        })
        .collect();
    let second = forces
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).amax())
        .fold(0.0, f64::max);
    (second, -forces[250].z)
}

#[test]
fn contact_force_is_continuous_across_the_condyle_edges() {
    // With sharp condyle edges inside the conforming dish's contact patch, an insert element
    // whose ray passes over the edge jumps from full pressure to none (the EF residual is
    // discontinuous, and Newton's method cycles between two poses: issue 5). The edge fillets
    // of the presets keep the force continuous. One 0.9 mm insert element (0.4 mm^2) at
    // 10 MPa carries 4 N: a jump of that size shows in the second difference of the force
    // along ML steps of 1e-3 mm, while a continuous force (whose slope changes only where
    // elements enter contact at zero pressure or rays cross facet edges) stays well below it.
    let rounded = Implant::preset(ImplantPreset::UltraCongruent).unwrap();
    let mut params = ImplantPreset::UltraCongruent.params();
    params.femur.edge_radius_mm = 0.0;
    let sharp = Implant::build(params).unwrap();
    let (r, f) = ml_sweep_roughness(&rounded);
    let (s, fs) = ml_sweep_roughness(&sharp);
    println!("second difference: rounded {r:.4} N at {f:.0} N, sharp {s:.4} N at {fs:.0} N");
    assert!(s > 4.0, "the sharp edge shows its jumps ({s} N)");
    assert!(r < 1.0, "rounded edges: {r} N");
}

#[test]
fn evaluate_takes_joint_coordinates_or_a_pose_with_the_same_result() {
    // The two spellings of one pose, and the derivative pass at the same coordinates, give the
    // same bits: all three run the same element pass on `q.to_pose()`.
    let implant = Implant::build(
        ImplantPreset::UltraCongruent
            .params()
            .with_element_size(2.0),
    )
    .unwrap();
    let m = model(&implant, FreglyLaw::default());
    let mut q = implant.nominal_coordinates();
    q.si -= 0.3;
    q.fe = 0.4;
    let by_q = m.evaluate(&q, &mut m.new_cache()).unwrap();
    let by_pose = m.evaluate(&q.to_pose(), &mut m.new_cache()).unwrap();
    let (with_derivative, _) = m.evaluate_with_derivative(&q, &mut m.new_cache()).unwrap();
    assert!(by_q.total.axial_force() > 0.0);
    assert_eq!(by_q.wrench, by_pose.wrench);
    assert_eq!(by_q.wrench, with_derivative.wrench);
    assert_eq!(by_q.total.area, with_derivative.total.area);
}
