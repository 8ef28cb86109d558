use std::collections::HashSet;

use super::*;

fn button(element_size_mm: f64) -> PatellarButton {
    PatellarButton::build(PatellarButtonParams {
        element_size_mm,
        ..PatellarButtonParams::typical()
    })
    .unwrap()
}

/// Signed volume by the divergence theorem, `sum p0 . (p1 x p2) / 6` (mm^3): positive for a
/// closed surface whose normals point outward.
fn signed_volume(m: &TriMesh) -> f64 {
    (0..m.len())
        .map(|t| {
            let [a, b, c] = m.corners(t);
            a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
        })
        .sum()
}

#[test]
fn dome_height_and_radius_are_the_closed_forms() {
    // h = R - sqrt(R^2 - r^2) for the typical button: 25 - sqrt(625 - 306.25) mm.
    let p = PatellarButtonParams::typical();
    let closed = 25.0 - (625.0f64 - 17.5 * 17.5).sqrt();
    assert!((p.dome_height_mm() - closed).abs() < 1e-12);
    let b = button(0.8);
    let dome = b.dome();
    let zs: Vec<f64> = dome.vertices().iter().map(|v| v.z).collect();
    let top = zs.iter().cloned().fold(f64::MIN, f64::max);
    let bottom = zs.iter().cloned().fold(f64::MAX, f64::min);
    // Apex at T, rim at T - h: vertices, so exact up to rounding of 10 mm lengths.
    assert!((top - p.thickness_mm).abs() < 1e-12);
    assert!((top - bottom - closed).abs() < 1e-12, "{}", top - bottom);
    // Every dome vertex lies on the sphere of radius R about (0, 0, T - R).
    let c = p.sphere_centre();
    for v in dome.vertices() {
        assert!(((v - c).norm() - 25.0).abs() < 1e-12, "{v}");
    }
    // The rim ring has radius r = D / 2.
    for v in dome
        .vertices()
        .iter()
        .filter(|v| (v.z - bottom).abs() < 1e-12)
    {
        assert!((v.coords.xy().norm() - 17.5).abs() < 1e-12);
    }
}

#[test]
fn button_is_closed_and_consistently_outward() {
    for h in [2.0, 1.0, 0.5] {
        let m = button(h).mesh().clone();
        // Closed manifold: every undirected edge used by exactly two triangles.
        assert!(m.boundary_edges().is_empty());
        assert!(m.edge_use().iter().all(|&(_, n)| n == 2));
        // Consistent winding: each directed edge occurs once (its reverse in the neighbour).
        let mut directed = HashSet::new();
        for t in m.triangles() {
            for k in 0..3 {
                assert!(
                    directed.insert((t[k], t[(k + 1) % 3])),
                    "edge used twice one way"
                );
            }
        }
        // A sphere-like surface: Euler characteristic 2.
        let euler = m.vertices().len() as i64 - m.edge_use().len() as i64 + m.len() as i64;
        assert_eq!(euler, 2);
        // Outward: positive enclosed volume, and each normal points away from the axis point
        // at mid-height (the button is convex, so this holds triangle by triangle).
        assert!(signed_volume(&m) > 0.0);
        let inside = Point3::new(0.0, 0.0, 4.5);
        for t in 0..m.len() {
            assert!(
                m.area_vector(t).dot(&(m.centroid(t) - inside)) > 0.0,
                "triangle {t}"
            );
        }
        assert!(m.degenerate_triangles().is_empty());
    }
}

#[test]
fn volume_and_area_converge_to_the_closed_forms() {
    // Convex solid with every vertex on its surface: the faceted volume and area are below the
    // exact ones; the shortfall is of order (h_e / r)^2 (chord sagitta over radius), so we
    // bound it by (h_e / r)^2 and ask it to shrink at least 3-fold when h_e halves.
    let p = PatellarButtonParams::typical();
    let r = p.radius_mm();
    let mut last: Option<(f64, f64)> = None;
    for h in [2.0, 1.0, 0.5, 0.25] {
        let b = button(h);
        let dv = 1.0 - signed_volume(b.mesh()) / p.volume_mm3();
        let da = 1.0 - b.mesh().surface_area() / p.surface_area_mm2();
        let dd = 1.0 - b.dome().surface_area() / p.dome_area_mm2();
        let bound = (h / r).powi(2);
        for (what, e) in [("volume", dv), ("area", da), ("dome area", dd)] {
            assert!(
                e > 0.0 && e < bound,
                "{what} at {h} mm: relative error {e}, bound {bound}"
            );
        }
        if let Some((v0, a0)) = last {
            assert!(
                dv < v0 / 3.0 && da < a0 / 3.0,
                "{h} mm: {dv} {da} after {v0} {a0}"
            );
        }
        last = Some((dv, da));
    }
}

#[test]
fn dome_is_the_open_articulating_surface() {
    let b = button(1.0);
    let d = b.dome();
    // One boundary loop: the rim ring.
    let rim = (2.0 * std::f64::consts::PI * 17.5f64 / 1.0).ceil() as usize;
    assert_eq!(d.boundary_edges().len(), rim);
    for t in 0..d.len() {
        assert!(d.normal(t).unwrap().z > 0.0);
    }
}

#[test]
fn invalid_buttons_are_refused_naming_the_parameter() {
    let p = PatellarButtonParams::typical();
    let cases = [
        (
            PatellarButtonParams {
                dome_radius_mm: 10.0,
                ..p
            },
            "patella.dome_radius_mm",
        ),
        (
            PatellarButtonParams {
                thickness_mm: 7.0,
                ..p
            },
            "patella.thickness_mm",
        ),
        (
            PatellarButtonParams {
                element_size_mm: 8.0,
                ..p
            },
            "patella.element_size_mm",
        ),
        (
            PatellarButtonParams {
                diameter_mm: f64::NAN,
                ..p
            },
            "patella.diameter_mm",
        ),
    ];
    for (bad, name) in cases {
        let e = PatellarButton::build(bad).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}
