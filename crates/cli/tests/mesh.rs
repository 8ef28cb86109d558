//! `arthro mesh implant` and `arthro mesh stats`, run as the real binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use arthro_geometry::implant::{Implant, ImplantParams, ImplantPreset};
use arthro_geometry::{LengthUnit, StlOptions, read_stl};

fn arthro(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
        .args(args)
        .output()
        .expect("the arthro binary runs")
}

fn stats_json(file: &Path, units: &str) -> serde_json::Value {
    let out = arthro(&[
        "mesh",
        "stats",
        file.to_str().unwrap(),
        "--units",
        units,
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.trim().lines().count(),
        1,
        "a single JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

#[test]
fn mesh_implant_writes_stl_and_json_that_match_the_library() {
    let dir = tempfile::tempdir().unwrap();
    for preset in ImplantPreset::ALL {
        let out_dir = dir.path().join(preset.name());
        let out = arthro(&[
            "mesh",
            "implant",
            "--preset",
            preset.name(),
            "--out-dir",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Reference: the library's own build of the same preset (the command only wires it).
        let imp = Implant::preset(preset).unwrap();
        let mm = StlOptions::new(LengthUnit::Millimetre);
        let (femur, r) = read_stl(out_dir.join("femur.stl"), &mm).unwrap();
        assert_eq!((femur.len(), r.skipped()), (imp.femur().len(), 0));
        let (insert, _) = read_stl(out_dir.join("insert.stl"), &mm).unwrap();
        assert_eq!(insert.len(), imp.insert().len());
        // f32 storage of ~50 mm coordinates: relative 6e-8, so the area agrees to 1e-6.
        let rel = (insert.surface_area() - imp.insert().surface_area()).abs()
            / imp.insert().surface_area();
        assert!(rel < 1e-6);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("implant.json")).unwrap())
                .unwrap();
        let params: ImplantParams = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(params, preset.params());
        assert_eq!(json["contact_height_mm"], imp.contact_height_mm());
        let csv = std::fs::read_to_string(out_dir.join("insert_elements.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + imp.insert().len());
    }
}

#[test]
fn mesh_implant_element_size_changes_the_resolution() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro(&[
        "mesh",
        "implant",
        "--preset",
        "ultra-congruent",
        "--element-size",
        "2",
        "--out-dir",
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = stats_json(&dir.path().join("femur.stl"), "mm");
    // Cells at most 2 mm on a side: edges at most the diagonal 2 sqrt 2, plus f32 rounding.
    assert!(s["edge_max_mm"].as_f64().unwrap() <= 2.0 * 2f64.sqrt() + 1e-4);
    let expect = Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0))
        .unwrap()
        .femur()
        .len();
    assert_eq!(s["triangles"].as_u64().unwrap() as usize, expect);
    let bad = arthro(&[
        "mesh",
        "implant",
        "--preset",
        "ultra-congruent",
        "--element-size",
        "0",
        "--out-dir",
        dir.path().to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("element_size"));
}

#[test]
fn mesh_stats_json_has_exactly_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    assert!(
        arthro(&[
            "mesh",
            "implant",
            "--preset",
            "cruciate-retaining",
            "--out-dir",
            dir.path().to_str().unwrap()
        ])
        .status
        .success()
    );
    let s = stats_json(&dir.path().join("insert.stl"), "mm");
    let mut keys: Vec<&str> = s.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "area_mm2",
            "bbox_max_mm",
            "bbox_min_mm",
            "boundary_edges",
            "degenerate_skipped",
            "duplicate_skipped",
            "edge_max_mm",
            "edge_mean_mm",
            "edge_min_mm",
            "non_finite_skipped",
            "triangles",
            "vertices"
        ]
    );
    let imp = Implant::preset(ImplantPreset::CruciateRetaining).unwrap();
    assert_eq!(
        s["triangles"].as_u64().unwrap() as usize,
        imp.insert().len()
    );
    assert_eq!(s["degenerate_skipped"], 0);
    assert_eq!(s["boundary_edges"], imp.insert().boundary_edges().len());
    // The dish lowest points are at z = 0 (tibial frame); f32 storage keeps 0 exactly.
    assert!(s["bbox_min_mm"][2].as_f64().unwrap().abs() < 1e-5);
}

#[test]
fn mesh_stats_reads_the_real_cams_femur_in_metres() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/implants/cams-innex/femur_implant_Mplus_JWI_contact.stl");
    if !path.exists() {
        println!("skipped: {} is absent", path.display());
        return;
    }
    let s = stats_json(&path, "m");
    // The file announces 28 532 triangles (u32 at byte 80); in mm its bounding box spans
    // about 70 mm medio-laterally (measured by crates/geometry/scripts/cams_geometry.py:
    // x from -35.05 to 34.95 mm).
    let kept = s["triangles"].as_u64().unwrap();
    assert!(kept <= 28_532 && kept > 28_000);
    let dx = s["bbox_max_mm"][0].as_f64().unwrap() - s["bbox_min_mm"][0].as_f64().unwrap();
    assert!((dx - 70.0).abs() < 0.05, "{dx}");
    let text = arthro(&["mesh", "stats", path.to_str().unwrap(), "--units", "m"]);
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("Binary"));
}

#[test]
fn mesh_stats_errors_say_what_and_where() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("cut.stl");
    let mut bytes = vec![b' '; 80];
    bytes.extend_from_slice(&3u32.to_le_bytes());
    bytes.extend_from_slice(&[0u8; 70]);
    std::fs::write(&bad, &bytes).unwrap();
    let out = arthro(&["mesh", "stats", bad.to_str().unwrap(), "--units", "mm"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    // 70 bytes after the header hold one full triangle; the second starts at byte 134.
    assert!(
        err.contains("byte 134") && err.contains("truncated"),
        "{err}"
    );
    // The unit is required: nothing guesses silently.
    let out = arthro(&["mesh", "stats", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let out = arthro(&[
        "mesh",
        "implant",
        "--preset",
        "posterior-stabilised",
        "--out-dir",
        "x",
    ]);
    assert!(!out.status.success());
}
