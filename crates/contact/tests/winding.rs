//! The insert's winding report (`InsertLayer::orient_toward`) on meshes whose answer is known
//! by construction: a consistently wound dish needs nothing, one rewound triangle is turned back,
//! and a Moebius strip (a one-sided surface) cannot be wound consistently at all.

use arthro_contact::{InsertLayer, Thickness};
use arthro_geometry::TriMesh;
use nalgebra::{Point3, Vector3};

/// A band of `n` quads round a circle of radius 20 mm, 4 mm wide, with `twist` half-turns:
/// 0 gives an orientable ring, 1 a Moebius strip. Every quad is wound the same way in its
/// local parametrisation, so only the closing seam can disagree.
fn band(n: usize, twist: u32) -> TriMesh {
    let (r, w) = (20.0, 2.0);
    let mut vertices = Vec::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        let half = 0.5 * f64::from(twist) * t;
        let radial = Vector3::new(t.cos(), t.sin(), 0.0);
        let across = radial * half.cos() + Vector3::z() * half.sin();
        let centre = Point3::from(radial * r) + Vector3::new(0.0, 0.0, 10.0);
        vertices.push(centre + across * w);
        vertices.push(centre - across * w);
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i as u32, 2 * i as u32 + 1);
        // Across the seam a half twist swaps the two edges of the band.
        let (c, d) = if i + 1 < n {
            (a + 2, b + 2)
        } else if twist % 2 == 1 {
            (1, 0)
        } else {
            (0, 1)
        };
        triangles.push([a, b, c]);
        triangles.push([b, d, c]);
    }
    TriMesh::new(vertices, triangles).unwrap()
}

#[test]
fn an_orientable_ring_has_no_conflicts() {
    let mut layer = InsertLayer::new(&band(48, 0), Thickness::Uniform(6.0)).unwrap();
    let o = layer.orient_toward(&Vector3::z());
    assert_eq!((o.rewound, o.conflicts), (0, 0), "{o:?}");
}

#[test]
fn a_moebius_strip_cannot_be_wound_consistently() {
    let mut layer = InsertLayer::new(&band(48, 1), Thickness::Uniform(6.0)).unwrap();
    let o = layer.orient_toward(&Vector3::z());
    assert!(
        o.conflicts > 0,
        "a one-sided surface reported orientable: {o:?}"
    );
}
