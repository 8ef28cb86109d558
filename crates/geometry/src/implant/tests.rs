use nalgebra::{Point3, Vector3};

use super::*;

fn uc() -> Implant {
    Implant::preset(ImplantPreset::UltraCongruent).unwrap()
}

#[test]
fn presets_match_their_documented_design_numbers() {
    // Issue 3: UC distal 37 / insert 37.3 / spacing 47.5 / 6 mm; CR conformity 0.6, 43 mm.
    let u = ImplantParams::ultra_congruent();
    assert_eq!(u.femur.distal_radius_mm, 37.0);
    assert_eq!(u.insert.sagittal_radius_mm, 37.3);
    assert_eq!((u.condyle_spacing_mm, u.insert.thickness_mm), (47.5, 6.0));
    let c = ImplantParams::cruciate_retaining();
    assert!((c.sagittal_conformity() - 0.6).abs() < 1e-12);
    assert!(c.frontal_conformity() < 0.2);
    assert_eq!(c.condyle_spacing_mm, 43.0);
    assert!(c.insert.posterior_lip.is_some());
    for p in ImplantPreset::ALL {
        assert_eq!(p.name().parse::<ImplantPreset>().unwrap(), p);
        assert_eq!(
            (
                p.params().femur.element_size_mm,
                p.params().insert.element_size_mm
            ),
            (0.5, 0.9)
        );
    }
    assert!("posterior-stabilised".parse::<ImplantPreset>().is_err());
}

#[test]
fn ultra_congruent_surfaces_are_the_measured_spheres() {
    // Closed form: with R_f = R_d the distal femur is a sphere of radius 37 about (x_k, 0, 0);
    // with R_fr = R_s the dish is a sphere of radius 37.3 about (x_k, 0, 37.3) (CAMS-Knee
    // meshes measured by scripts/cams_geometry.py). Rounding of O(40 mm) lengths: 1e-12 * 40.
    let imp = uc();
    for (k, v) in imp.femur().vertices().iter().enumerate() {
        let c = Point3::new(23.75 * v.x.signum(), 0.0, 0.0);
        // Distal region: the point lies within 25 deg of straight down from the arc centre.
        // Only the spherical part: inside the 2 mm edge fillets, |x - x_k| <= 35 sin phi_c = 9.
        let d = v - c;
        let theta = (-d.y).atan2(-d.z);
        if theta <= 25f64.to_radians() && d.x.abs() <= 9.0 - 1e-9 {
            assert!((d.norm() - 37.0).abs() < 1e-11, "vertex {k}: {}", d.norm());
        }
    }
    for v in imp.insert().vertices() {
        let c = Point3::new(23.75 * v.x.signum(), 0.0, 37.3);
        assert!(((v - c).norm() - 37.3).abs() < 1e-11);
    }
}

#[test]
fn femoral_normals_point_outward_and_insert_normals_up() {
    for p in ImplantPreset::ALL {
        let imp = Implant::preset(p).unwrap();
        let f = imp.femur();
        let fp = &imp.params().femur;
        // A point inside the component: the posterior arc centre c_p = (R_d - R_p) d(theta_t)
        // (femur module docs). Every point of the J-curve lies outside both arcs' centres in
        // the direction of its normal, so outward normals point away from c_p:
        // (C - c_p) . d = R_d - (R_d - R_p) cos(theta - theta_t) > 0 on the distal arc, R_p on
        // the posterior arc.
        let tt = fp.transition_deg.to_radians();
        let cp = Vector3::new(0.0, -tt.sin(), -tt.cos())
            * (fp.distal_radius_mm - fp.posterior_radius_mm);
        let s = imp.params().condyle_spacing_mm;
        for t in 0..f.len() {
            let n = f.normal(t).unwrap();
            let c = f.centroid(t);
            let inside = Point3::new(0.5 * s * c.x.signum(), cp.y, cp.z);
            assert!(
                n.dot(&(c - inside)) > 0.0,
                "{} femur triangle {t}",
                p.name()
            );
            // At the distal lowest region the normal points down toward the insert (the central
            // frontal circle, within 2 mm of the condyle centre plane; the edge fillets turn
            // up to horizontal).
            let dx = c.x - 0.5 * s * c.x.signum();
            if c.y.abs() < 5.0 && c.z < -fp.distal_radius_mm + 2.0 && dx.abs() < 2.0 {
                assert!(n.z < -0.9);
            }
        }
        let ins = imp.insert();
        for t in 0..ins.len() {
            assert!(ins.normal(t).unwrap().z > 0.0);
        }
    }
}

#[test]
fn condyles_just_touch_the_dishes_at_the_nominal_height() {
    for p in ImplantPreset::ALL {
        let imp = Implant::preset(p).unwrap();
        let params = imp.params();
        let femur = imp
            .femur()
            .transformed(&imp.nominal_coordinates().to_pose());
        // The lowest femoral vertices are exact grid nodes at z = 0 (1e-12: rounding of 40 mm).
        let zmin = femur
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::MAX, f64::min);
        assert!(zmin.abs() < 1e-12, "{}: {zmin}", p.name());
        let imin = imp
            .insert()
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::MAX, f64::min);
        assert!(imin.abs() < 1e-12);
        // No femoral vertex above the footprint is below the dish (the insert height field is
        // checked against the sphere closed form above). 1e-12 mm: rounding.
        let s = params.condyle_spacing_mm;
        let mut min_gap = f64::MAX;
        for v in femur.vertices() {
            let dx = v.x - 0.5 * s * v.x.signum();
            if dx.abs() <= 0.5 * params.insert.width_mm
                && v.y >= -params.insert.posterior_mm
                && v.y <= params.insert.anterior_mm
            {
                min_gap = min_gap.min(v.z - params.insert.height(dx, v.y));
            }
        }
        assert!(
            min_gap > -1e-12 && min_gap < 1e-12,
            "{}: {min_gap}",
            p.name()
        );
        // 0.1 mm lower, the lowest points interpenetrate by exactly 0.1 mm.
        let mut q = imp.nominal_coordinates();
        q.si -= 0.1;
        let lower = imp.femur().transformed(&q.to_pose());
        let zmin = lower
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::MAX, f64::min);
        assert!((zmin + 0.1).abs() < 1e-12);
    }
}

#[test]
fn the_lowest_femoral_point_at_flexion_follows_the_j_curve() {
    // Closed form: at flexion fe the lowest point is S(theta = fe, phi = 0), at height
    // si0 + (Rx(fe) c(fe)).z - R(fe) with c, R the centre and radius of the arc holding fe.
    let imp = uc();
    let f = &imp.params().femur;
    for fe_deg in [-30.0, 0.0, 20.0, 45.0, 90.0, 115.0] {
        let fe = f64::to_radians(fe_deg);
        let (c, r) = if fe_deg <= f.transition_deg {
            (Vector3::zeros(), f.distal_radius_mm)
        } else {
            let t = f.transition_deg.to_radians();
            (
                Vector3::new(0.0, -t.sin(), -t.cos())
                    * (f.distal_radius_mm - f.posterior_radius_mm),
                f.posterior_radius_mm,
            )
        };
        let q = JointCoordinates {
            fe,
            ..imp.nominal_coordinates()
        };
        let rot = q.rotation();
        let expected = imp.contact_height_mm() + (rot * c).z - r;
        let zmin = imp
            .femur()
            .transformed(&q.to_pose())
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::MAX, f64::min);
        // The nearest vertex is at most h / 2 (0.25 mm) of arc from the lowest point: a chord
        // sag of (h/2)^2 / (2 R_p) = 1.6e-3 mm at R_p = 19 mm.
        let tol = 0.25f64.powi(2) / (2.0 * f.posterior_radius_mm);
        assert!(
            zmin >= expected - 1e-12 && zmin - expected <= tol,
            "{fe_deg} deg: {zmin} vs {expected}"
        );
    }
}

#[test]
fn insert_thickness_and_compartments_are_per_triangle() {
    for p in ImplantPreset::ALL {
        let imp = Implant::preset(p).unwrap();
        let ins = imp.insert();
        let t0 = imp.params().insert.thickness_mm;
        assert_eq!(imp.insert_thickness_mm().len(), ins.len());
        assert_eq!(imp.insert_compartments().len(), ins.len());
        assert_eq!(imp.femur_compartments().len(), imp.femur().len());
        let tmin = imp
            .insert_thickness_mm()
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min);
        // Triangles touching the lowest point have centroids within h of it: at most
        // h^2 / (2 R_s) above it (0.9^2 / 74.6 = 0.011 mm for UC).
        let h = imp.params().insert.element_size_mm;
        assert!(tmin > t0 && tmin < t0 + h * h / (2.0 * imp.params().insert.sagittal_radius_mm));
        for (t, c) in imp.insert_compartments().iter().enumerate() {
            assert_eq!(ins.centroid(t).x.signum(), c.sign());
        }
        for (t, c) in imp.femur_compartments().iter().enumerate() {
            assert_eq!(imp.femur().centroid(t).x.signum(), c.sign());
        }
        let medial = imp
            .insert_compartments()
            .iter()
            .filter(|c| **c == Compartment::Medial)
            .count();
        assert_eq!(2 * medial, ins.len());
        // Open surfaces with no degenerate triangles.
        assert!(imp.femur().degenerate_triangles().is_empty());
        assert!(ins.degenerate_triangles().is_empty());
        assert!(!ins.boundary_edges().is_empty());
        // Each surface is two separate manifold discs (one per compartment): Euler
        // characteristic V - E + F = 2 and no edge shared by more than two triangles.
        for m in [imp.femur(), ins] {
            let e = m.edge_use();
            assert!(e.iter().all(|&(_, n)| n <= 2));
            assert_eq!(
                m.vertices().len() as i64 - e.len() as i64 + m.len() as i64,
                2
            );
        }
    }
}

#[test]
fn posterior_lip_raises_the_posterior_edge() {
    let p = ImplantParams::cruciate_retaining();
    let ins = &p.insert;
    let lip = ins.posterior_lip.unwrap();
    let mut flat = ins.clone();
    flat.posterior_lip = None;
    let y = -ins.posterior_mm;
    assert!((ins.height(0.0, y) - flat.height(0.0, y) - lip.height_mm).abs() < 1e-12);
    // The lowest point is exactly 0 (the dish formula is written without cancellation).
    assert_eq!(ins.height(0.0, 0.0), 0.0);
}

#[test]
fn default_meshes_have_the_expected_sizes() {
    // The LDCS paper's element sizes (0.5 mm femur, 0.9 mm insert). Femur: grid cells at most
    // h on a side in arc length, so edges at most the diagonal sqrt 2 h. Insert: plan-view
    // cells at most h, so plan-view edges at most sqrt 2 h.
    for p in ImplantPreset::ALL {
        let imp = Implant::preset(p).unwrap();
        let sf = crate::stats::MeshStats::of(imp.femur(), 0).unwrap();
        assert!(sf.edge_max_mm <= 0.5 * 2f64.sqrt() + 1e-9, "{sf:?}");
        assert!(sf.triangles > 10_000 && sf.triangles < 100_000);
        let ins = imp.insert();
        for t in 0..ins.len() {
            let [a, b, c] = ins.corners(t);
            for e in [b - a, c - b, a - c] {
                assert!(e.xy().norm() <= 0.9 * 2f64.sqrt() + 1e-9);
            }
        }
    }
    // UC in 3D: the dish is a sphere of R = 37.3 mm, so its slope at plan radius r is
    // asin(r / R); the farthest corner (w / 2, l_a) stretches edges by at most
    // 1 / cos(asin(r / R)).
    let p = ImplantParams::ultra_congruent();
    let si = crate::stats::MeshStats::of(uc().insert(), 0).unwrap();
    let r = (0.5 * p.insert.width_mm).hypot(p.insert.anterior_mm);
    let stretch = 1.0 / (r / p.insert.sagittal_radius_mm).asin().cos();
    assert!(si.edge_max_mm <= 0.9 * 2f64.sqrt() * stretch, "{si:?}");
}

#[test]
fn invalid_parameters_are_refused() {
    let mut p = ImplantParams::ultra_congruent();
    p.insert.sagittal_radius_mm = 30.0;
    assert!(Implant::build(p).is_err());
    let mut p = ImplantParams::ultra_congruent();
    p.femur.posterior_radius_mm = 1.0;
    assert!(Implant::build(p).is_err());
    let mut p = ImplantParams::ultra_congruent();
    p.femur.element_size_mm = 0.0;
    assert!(Implant::build(p).is_err());
    // A tiny element size is refused before anything large is allocated (1e-9 mm would need
    // some 1e20 triangles).
    for h in [1e-6, 1e-9, f64::MIN_POSITIVE] {
        let p = ImplantParams::ultra_congruent().with_element_size(h);
        assert!(Implant::build(p).is_err());
    }
    let mut p = ImplantParams::cruciate_retaining();
    p.insert.posterior_lip = Some(PosteriorLip {
        height_mm: 1.0,
        length_mm: 50.0,
    });
    assert!(Implant::build(p).is_err());
}

#[test]
fn params_round_trip_through_json() {
    let p = ImplantParams::cruciate_retaining();
    let s = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<ImplantParams>(&s).unwrap(), p);
}

#[test]
fn conformity_sets_the_insert_radii() {
    let p = ImplantParams::ultra_congruent()
        .with_conformity(0.8, 0.0)
        .unwrap();
    assert!((p.insert.sagittal_radius_mm - 37.0 / 0.8).abs() < 1e-12);
    assert_eq!(p.insert.frontal_radius_mm, None);
    assert!((p.sagittal_conformity() - 0.8).abs() < 1e-12);
    assert_eq!(p.frontal_conformity(), 0.0);
    let flat = Implant::build(p).unwrap();
    // Flat frontally: along x at y = 0 the dish height is exactly 0 (a cylinder along x).
    for v in flat.insert().vertices() {
        if v.y == 0.0 {
            assert_eq!(v.z, 0.0);
        }
    }
    assert!(
        ImplantParams::ultra_congruent()
            .with_conformity(1.2, 0.5)
            .is_err()
    );
    assert!(
        ImplantParams::ultra_congruent()
            .with_conformity(0.5, -0.1)
            .is_err()
    );
}
