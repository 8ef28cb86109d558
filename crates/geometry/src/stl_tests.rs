use std::path::PathBuf;

use proptest::prelude::*;

use super::*;
use crate::primitives::{CapSize, Facing, SphereCap, sphere_cap};

fn mm() -> StlOptions {
    StlOptions::new(LengthUnit::Millimetre)
}

fn binary(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![b' '; 80];
    b[..header.len()].copy_from_slice(header);
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for c in t.iter().flatten() {
            b.extend_from_slice(&c.to_le_bytes());
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

const SQUARE: [[[f32; 3]; 3]; 2] = [
    [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.]],
    [[0., 0., 0.], [1., 1., 0.], [0., 1., 0.]],
];

const ASCII_SQUARE: &str = "solid square patch\n\
  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0\n\
    endloop\n  endfacet\n\
  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n      vertex 0 1 0\n\
    endloop\n  endfacet\nendsolid square patch\n";

fn cams(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/implants/cams-innex")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        println!(
            "skipped: {} is absent (needs the shared data beside the repo)",
            p.display()
        );
        None
    }
}

#[test]
fn binary_square_welds_to_four_vertices() {
    let (m, r) = parse_stl(&binary(b"test", &SQUARE), &mm()).unwrap();
    assert_eq!(r.format, StlFormat::Binary);
    assert_eq!((m.len(), m.vertices().len()), (2, 4));
    assert_eq!(r.corners_welded, 2);
    assert_eq!(m.surface_area(), 1.0);
    assert_eq!(r.header, "test");
}

#[test]
fn binary_file_starting_with_solid_is_read_as_binary() {
    let (m, r) = parse_stl(&binary(b"solid exported by some CAD tool", &SQUARE), &mm()).unwrap();
    assert_eq!(r.format, StlFormat::Binary);
    assert_eq!(m.len(), 2);
}

#[test]
fn ascii_square_reads_in_metres_as_millimetres() {
    let (m, r) = parse_stl(ASCII_SQUARE.as_bytes(), &StlOptions::new(LengthUnit::Metre)).unwrap();
    assert_eq!(r.format, StlFormat::Ascii);
    assert_eq!(r.header, "square patch");
    assert_eq!((m.len(), m.vertices().len()), (2, 4));
    // 1 m x 1 m = 1e6 mm^2 exactly (powers of ten times small integers are exact in f64).
    assert_eq!(m.surface_area(), 1e6);
    assert_eq!(r.normals_disagreeing, 0);
}

#[test]
fn defects_are_counted_and_skipped_or_refused() {
    let nan = f32::NAN;
    let tris = [
        SQUARE[0],
        [[0., 0., 0.], [1., 0., 0.], [2., 0., 0.]], // collinear: zero area
        [[1., 0., 0.], [1., 1., 0.], [0., 0., 0.]], // SQUARE[0] again, rotated corners
        [[0., 0., 0.], [nan, 0., 0.], [0., 1., 0.]],
        SQUARE[1],
    ];
    let bytes = binary(b"messy", &tris);
    // By default the non-finite triangle is refused, with the count and the first index.
    assert!(matches!(
        parse_stl(&bytes, &mm()),
        Err(GeometryError::NonFiniteTriangles {
            count: 1,
            first: 3,
            triangles: 5
        })
    ));
    let skip = StlOptions {
        defects: DefectPolicy::Skip,
        ..mm()
    };
    let (m, r) = parse_stl(&bytes, &skip).unwrap();
    assert_eq!(m.len(), 2);
    assert_eq!(
        (
            r.degenerate_skipped,
            r.duplicate_skipped,
            r.non_finite_skipped
        ),
        (1, 1, 1)
    );
    assert_eq!(r.skipped(), 3);
    // The vertex only used by the collinear triangle is dropped.
    assert_eq!(m.vertices().len(), 4);
    let refuse = StlOptions {
        defects: DefectPolicy::Refuse,
        ..mm()
    };
    match parse_stl(&bytes, &refuse) {
        Err(GeometryError::StlDefect { index, kind }) => {
            // The first defective triangle in file order.
            assert_eq!((index, kind), (1, "degenerate"));
        }
        other => panic!("expected a defect error, got {other:?}"),
    }
    let only_nan = binary(b"", &[SQUARE[0], tris[3]]);
    assert!(matches!(
        parse_stl(&only_nan, &refuse),
        Err(GeometryError::StlDefect {
            index: 1,
            kind: "non-finite"
        })
    ));
}

#[test]
fn tolerance_welding_collapses_slivers_into_degenerates() {
    let tris = [SQUARE[0], [[0., 0., 0.], [1., 0., 0.], [0.5, 1e-4, 0.]]];
    // A thin sliver whose corners are >= 0.5 mm apart does not weld at 1e-3 mm and its area
    // (5e-5 mm^2, |cross| / l^2 = 1e-4) is far above the degeneracy threshold: it is kept.
    let opts = StlOptions {
        weld_tolerance_mm: 1e-3,
        ..mm()
    };
    let (m, _) = parse_stl(&binary(b"", &tris), &opts).unwrap();
    assert_eq!(m.len(), 2);
    // Two corners 1e-4 mm apart weld at 1e-3 mm and the triangle is degenerate.
    let tris = [SQUARE[0], [[0., 0., 0.], [1e-4, 0., 0.], [0., 1., 0.]]];
    let (m, r) = parse_stl(&binary(b"", &tris), &opts).unwrap();
    assert_eq!((m.len(), r.degenerate_skipped), (1, 1));
}

#[test]
fn truncated_binary_names_the_incomplete_triangle_offset() {
    let mut bytes = binary(b"cut", &SQUARE);
    bytes.truncate(84 + 50 + 17);
    match parse_stl(&bytes, &mm()) {
        Err(GeometryError::Stl { offset, reason }) => {
            assert_eq!(offset, 134, "{reason}");
            assert!(reason.contains("truncated"), "{reason}");
        }
        other => panic!("expected an stl error, got {other:?}"),
    }
}

#[test]
fn wrong_triangle_count_names_the_end_of_the_announced_data() {
    let mut bytes = binary(b"count", &SQUARE);
    bytes[80..84].copy_from_slice(&1u32.to_le_bytes());
    match parse_stl(&bytes, &mm()) {
        Err(GeometryError::Stl { offset, reason }) => {
            assert_eq!(offset, 134);
            assert!(reason.contains("wrong triangle count"), "{reason}");
        }
        other => panic!("expected an stl error, got {other:?}"),
    }
}

#[test]
fn ascii_syntax_error_names_the_line() {
    let bad = ASCII_SQUARE.replace("vertex 1 0 0", "vertex 1 zero 0");
    match parse_stl(bad.as_bytes(), &mm()) {
        Err(GeometryError::Stl { offset, reason }) => {
            assert!(reason.starts_with("line 5:"), "{reason}");
            assert_eq!(&bad[offset..offset + 12], "      vertex");
        }
        other => panic!("expected an stl error, got {other:?}"),
    }
    let cut = &ASCII_SQUARE[..ASCII_SQUARE.len() - 25];
    assert!(matches!(
        parse_stl(cut.as_bytes(), &mm()),
        Err(GeometryError::Stl { .. })
    ));
}

#[test]
fn write_then_read_round_trips_within_f32_rounding() {
    let spec = SphereCap {
        centre: nalgebra::Point3::new(10.0, -20.0, 60.0),
        radius: 37.0,
        pole: -nalgebra::Vector3::z(),
        size: CapSize::HalfAngle(0.7),
    };
    let mesh = sphere_cap(&spec, 1.0, Facing::Outward).unwrap();
    for unit in [LengthUnit::Millimetre, LengthUnit::Metre] {
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &mesh, unit).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * mesh.len());
        let (back, r) = parse_stl(&bytes, &StlOptions::new(unit)).unwrap();
        assert_eq!(r.format, StlFormat::Binary);
        assert_eq!(back.triangles(), mesh.triangles());
        assert_eq!(r.normals_disagreeing, 0);
        for (a, b) in back.vertices().iter().zip(mesh.vertices()) {
            // f32 keeps 24 bits: relative rounding 2^-24 = 6e-8 of coordinates up to ~100 mm,
            // plus the metre conversion's own rounding; 1e-5 mm bounds both.
            assert!((a - b).norm() < 1e-5, "{a} vs {b}");
        }
    }
}

#[test]
fn written_bytes_in_a_file_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("square.stl");
    let (m, _) = parse_stl(ASCII_SQUARE.as_bytes(), &mm()).unwrap();
    let mut file = std::fs::File::create(&path).unwrap();
    write_stl_to(&mut file, &m, LengthUnit::Millimetre).unwrap();
    drop(file);
    let (back, r) = read_stl(&path, &mm()).unwrap();
    assert_eq!((back.len(), r.format), (2, StlFormat::Binary));
    assert!(matches!(
        read_stl(dir.path().join("absent.stl"), &mm()),
        Err(GeometryError::Io { .. })
    ));
}

#[test]
fn real_cams_meshes_load_in_metres() {
    // Reference sizes from the file headers (u32 count at byte 80; file sizes 84 + 50 n) and the
    // implant's dimensions: a femoral contact surface some 60-80 mm wide (Innex size ~M).
    for (name, n) in [
        ("femur_implant_Mplus_JWI_contact.stl", 28532),
        ("tibia_inlay_JWI_contact.stl", 8374),
    ] {
        let Some(path) = cams(name) else { return };
        let (m, r) = read_stl(&path, &StlOptions::new(LengthUnit::Metre)).unwrap();
        assert_eq!(r.format, StlFormat::Binary);
        assert_eq!(r.triangles_in_file, n);
        assert_eq!(r.triangles_kept + r.skipped(), n);
        assert!(r.skipped() < n / 100, "{name}: {r:?}");
        let (lo, hi) = m.bounding_box().unwrap();
        let size = hi - lo;
        assert!(size.x > 40.0 && size.x < 100.0, "{name}: width {size}");
        // Round trip through a millimetre file.
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &m, LengthUnit::Millimetre).unwrap();
        let (back, r2) = parse_stl(&bytes, &mm()).unwrap();
        assert_eq!(back.len(), m.len());
        assert_eq!(r2.skipped(), 0);
        // Same f32 argument as above.
        assert!((back.surface_area() - m.surface_area()).abs() < 1e-5 * m.surface_area());
    }
}

#[test]
fn ascii_keywords_are_case_insensitive() {
    let upper = ASCII_SQUARE.to_uppercase();
    let (m, r) = parse_stl(upper.as_bytes(), &mm()).unwrap();
    assert_eq!((m.len(), r.format), (2, StlFormat::Ascii));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_triangle_soups_round_trip_through_binary_stl(
        tris in proptest::collection::vec(
            proptest::array::uniform3(proptest::array::uniform3(-100i32..100)), 1..40),
    ) {
        // Integer-valued mm coordinates are exact in f32, so what was written is read back
        // exactly; the cleaning must keep exactly the non-degenerate, non-duplicate triangles,
        // counted here by brute force.
        let pts: Vec<nalgebra::Point3<f64>> = tris.iter().flatten()
            .map(|c| nalgebra::Point3::new(c[0] as f64, c[1] as f64, c[2] as f64)).collect();
        let soup = TriMesh::new(pts, (0..tris.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect()).unwrap();
        let mut bytes = Vec::new();
        write_stl_to(&mut bytes, &soup, LengthUnit::Millimetre).unwrap();
        let (m, r) = parse_stl(&bytes, &mm()).unwrap();
        let mut seen: Vec<[[i32; 3]; 3]> = Vec::new();
        let mut expect = Vec::new();
        for t in &tris {
            let [a, b, c] = t.map(|p| nalgebra::Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            if (b - a).cross(&(c - a)).norm() == 0.0 { continue; } // integers: zero area exactly
            let mut key = *t;
            key.sort_unstable();
            if seen.contains(&key) { continue; }
            seen.push(key);
            expect.push(*t);
        }
        prop_assert_eq!(m.len(), expect.len());
        prop_assert_eq!(r.triangles_kept + r.skipped(), tris.len());
        for (k, t) in expect.iter().enumerate() {
            let got = m.corners(k).map(|p| [p.x as i32, p.y as i32, p.z as i32]);
            prop_assert_eq!(&got, t);
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_stl(&bytes, &mm());
    }

    #[test]
    fn random_text_after_solid_never_panics(s in "solid[ a-z0-9.\\-\\n]{0,300}") {
        let _ = parse_stl(s.as_bytes(), &mm());
    }

    #[test]
    fn mutated_valid_files_never_panic(
        cut in 0usize..200,
        flips in proptest::collection::vec((0usize..184, any::<u8>()), 0..6),
        ascii in any::<bool>(),
    ) {
        let mut bytes = if ascii { ASCII_SQUARE.as_bytes().to_vec() } else { binary(b"", &SQUARE) };
        for (i, b) in flips {
            if i < bytes.len() { bytes[i] = b; }
        }
        bytes.truncate(bytes.len().saturating_sub(cut));
        let _ = parse_stl(&bytes, &mm());
    }
}

#[test]
fn utf16_text_is_named_as_such() {
    let text = "solid s\nendsolid s\n";
    let mut le: Vec<u8> = vec![0xFF, 0xFE];
    le.extend(text.encode_utf16().flat_map(u16::to_le_bytes));
    let mut be_no_bom: Vec<u8> = Vec::new();
    be_no_bom.extend(text.encode_utf16().flat_map(u16::to_be_bytes));
    for bytes in [le, be_no_bom] {
        let e = parse_stl(&bytes, &mm()).unwrap_err().to_string();
        assert!(e.contains("utf-16 text"), "{e}");
    }
}
