//! Property-based fuzzing of the STL reader: random bytes, mutated binary and ASCII files and
//! token soup never panic, and end in a mesh or an error within the case.
//!
//! CI runs proptest's default 256 cases per property; the documented long run is
//! `PROPTEST_CASES=100000 cargo test --release -p arthro-geometry --test fuzz_stl`
//! (docs/conventions.md, "Input rules").

use arthro_geometry::stl::{parse_stl, write_stl_to};
use arthro_geometry::{DefectPolicy, LengthUnit, StlOptions};
use arthro_geometry::{PlanePatch, primitives::plane_patch};
use arthro_test_support::{edits, mutate, token_soup};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

fn seed_binary() -> Vec<u8> {
    let m = plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [2.0, 1.0],
        },
        1.0,
    )
    .unwrap();
    let mut out = Vec::new();
    write_stl_to(&mut out, &m, LengthUnit::Millimetre).unwrap();
    out
}

const SEED_ASCII: &str = "solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid s\n";

fn parse_all(bytes: &[u8]) {
    for unit in [LengthUnit::Millimetre, LengthUnit::Metre] {
        for defects in [
            DefectPolicy::SkipRepairable,
            DefectPolicy::Skip,
            DefectPolicy::Refuse,
        ] {
            let opts = StlOptions {
                defects,
                ..StlOptions::new(unit)
            };
            if let Ok((mesh, report)) = parse_stl(bytes, &opts) {
                assert_eq!(mesh.len(), report.triangles_kept);
                assert!(report.triangles_kept + report.skipped() == report.triangles_in_file);
                assert!(
                    mesh.vertices()
                        .iter()
                        .all(|p| p.coords.iter().all(|c| c.is_finite()))
                );
            }
        }
    }
}

const WORDS: [&str; 14] = [
    "solid", "endsolid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet", "0",
    "1e308", "-nan", "inf", "1.5",
];

proptest! {
    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        parse_all(&bytes);
    }

    #[test]
    fn mutated_binary(edits in edits(1..8)) {
        parse_all(&mutate(seed_binary(), &edits));
    }

    #[test]
    fn mutated_ascii(edits in edits(1..8)) {
        parse_all(&mutate(SEED_ASCII.as_bytes().to_vec(), &edits));
    }

    #[test]
    fn keywords_in_any_order(text in token_soup(&WORDS, 0..60)) {
        parse_all(text.as_bytes());
    }
}
