//! Bad input through the `arthro` binary (issue 15): every case ends in a non-zero exit and a
//! message that says what was wrong, and no output is clobbered.

use std::path::Path;
use std::process::{Command, Output};

use arthro_contact::nalgebra::{Point3, Vector3};
use arthro_geometry::primitives::{plane_patch, sphere_cap};
use arthro_geometry::{CapSize, Facing, LengthUnit, PlanePatch, SphereCap, TriMesh, write_stl_to};

fn arthro(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Runs and expects failure; returns stderr.
fn fails(args: &[&str], dir: &Path) -> String {
    let out = arthro(args, dir);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{args:?} succeeded: {err}");
    assert!(err.contains("error"), "{err}");
    err
}

fn succeeds(args: &[&str], dir: &Path) -> Output {
    let out = arthro(args, dir);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn insert_patch() -> TriMesh {
    plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [7.0, 7.0],
        },
        0.5,
    )
    .unwrap()
}

fn femur_cap() -> TriMesh {
    sphere_cap(
        &SphereCap {
            centre: Point3::new(0.0, 0.0, 30.0),
            radius: 30.0,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(12.0),
        },
        0.25,
        Facing::Outward,
    )
    .unwrap()
}

/// A flat insert and a 30 mm sphere (mm) in `dir`.
fn meshes(dir: &Path) {
    arthro_data::write_atomic(&dir.join("insert.stl"), |w| {
        write_stl_to(w, &insert_patch(), LengthUnit::Millimetre)
    })
    .unwrap();
    arthro_data::write_atomic(&dir.join("femur.stl"), |w| {
        write_stl_to(w, &femur_cap(), LengthUnit::Millimetre)
    })
    .unwrap();
}

fn contact(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["contact", "--femur", "femur.stl", "--insert", "insert.stl"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn an_overlap_deeper_than_the_window_is_an_error_naming_depth_and_window() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    // The sphere 5 mm into the insert with a 3 mm window: before, 0 N.
    let a = contact(&["--units", "mm", "--pose", "si=-5"]);
    let err = fails(&refs(&a), dir.path());
    assert!(err.contains("deeper than the search window"), "{err}");
    assert!(err.contains("search window is 3 mm"), "{err}");
    // The deepest element is at the pole: 5 mm.
    assert!(
        err.contains("the femur is 5") || err.contains("the femur is 4.99"),
        "{err}"
    );
    // With a window that reaches, the linear law gives the contact (5 mm < 6 mm thickness).
    let a = contact(&[
        "--units", "mm", "--pose", "si=-5", "--window", "8", "--json",
    ]);
    let out = succeeds(&refs(&a), dir.path());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["force_N"][2].as_f64().unwrap() < -1000.0, "{v}");
}

#[test]
fn the_linear_law_past_full_compression_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    let a = contact(&[
        "--units",
        "mm",
        "--pose",
        "si=-5",
        "--window",
        "8",
        "--thickness",
        "4",
    ]);
    let err = fails(&refs(&a), dir.path());
    assert!(err.contains("fully compressed"), "{err}");
    assert!(err.contains("layer thickness 4 mm"), "{err}");
}

#[test]
fn non_finite_triangles_are_refused_and_counted_by_mesh_stats() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    // NaN in the first coordinate of every second triangle of the insert.
    let path = dir.path().join("insert.stl");
    let mut bytes = std::fs::read(&path).unwrap();
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    for t in (1..n).step_by(2) {
        let o = 84 + 50 * t + 12;
        bytes[o..o + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    }
    std::fs::write(&path, &bytes).unwrap();
    let a = contact(&["--units", "mm", "--pose", "si=-0.5"]);
    let err = fails(&refs(&a), dir.path());
    let count = n / 2;
    assert!(
        err.contains(&format!("{count} of {n} stl triangles have a non-finite")),
        "{err}"
    );
    assert!(err.contains("the first is triangle 1"), "{err}");
    // mesh stats reads what the file holds and says what it skipped, in text and JSON.
    let out = succeeds(
        &["mesh", "stats", "insert.stl", "--units", "mm"],
        dir.path(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(&format!("{count} non-finite")), "{text}");
    let out = succeeds(
        &["mesh", "stats", "insert.stl", "--units", "mm", "--json"],
        dir.path(),
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["non_finite_skipped"], count);
    assert_eq!(v["triangles"], n - count);
    assert_eq!(v["duplicate_skipped"], 0);
    assert_eq!(v["degenerate_skipped"], 0);
}

#[test]
fn a_file_whose_triangles_are_all_skipped_says_so() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("flat.stl"),
        "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0\nendloop\nendfacet\nendsolid s\n",
    )
    .unwrap();
    let err = fails(&["mesh", "stats", "flat.stl", "--units", "mm"], dir.path());
    assert!(
        err.contains("all 1 triangles of the file were skipped (1 degenerate"),
        "{err}"
    );
}

#[test]
fn a_mesh_of_implausible_size_for_its_unit_is_refused_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    // A millimetre mesh read as metres: the 24 mm femoral cap is 24 m across.
    let a = contact(&["--units", "m", "--pose", "si=-500"]);
    let err = fails(&refs(&a), dir.path());
    assert!(
        err.contains("femur.stl: the mesh is 24000 mm across"),
        "{err}"
    );
    assert!(err.contains("read in m"), "{err}");
    assert!(err.contains("--allow-any-size"), "{err}");
    // A metre mesh read as millimetres: 0.014 mm across.
    arthro_data::write_atomic(&dir.path().join("insert.stl"), |w| {
        write_stl_to(w, &insert_patch(), LengthUnit::Metre)
    })
    .unwrap();
    arthro_data::write_atomic(&dir.path().join("femur.stl"), |w| {
        write_stl_to(w, &femur_cap(), LengthUnit::Metre)
    })
    .unwrap();
    let a = contact(&["--units", "mm"]);
    let err = fails(&refs(&a), dir.path());
    assert!(err.contains("read in mm"), "{err}");
    // Explicitly allowed, it runs (and the femur rests clear of the insert: 0 N).
    let a = contact(&["--units", "mm", "--allow-any-size", "--json"]);
    succeeds(&refs(&a), dir.path());
}

#[test]
fn nonsense_poses_and_parameters_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    let cases: [(&[&str], &str); 7] = [
        (&["--pose", "si=1,si=2"], "given twice"),
        (&["--pose", ","], "is empty"),
        (&["--pose", "si=1,,fe=2"], "entry 2"),
        (&["--modulus", "1e308"], "youngs_modulus"),
        (&["--window", "1e308"], "window"),
        (&["--thickness", "1e308"], "thickness"),
        // A negative number is taken as a value, then refused for its meaning.
        (&["--window", "-6"], "window"),
    ];
    for (extra, want) in cases {
        let mut a = contact(&["--units", "mm"]);
        a.extend(extra.iter().map(|s| s.to_string()));
        let err = fails(&refs(&a), dir.path());
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{err}");
    }
    // Negative pose values are fine.
    let a = contact(&["--units", "mm", "--pose", "si=-0.5,fe=-2"]);
    succeeds(&refs(&a), dir.path());
    let err = fails(
        &[
            "ligament",
            "--stiffness",
            "1e308",
            "--transition-strain",
            "0.06",
            "--slack-length",
            "10",
            "--lengths",
            "1e308",
        ],
        dir.path(),
    );
    assert!(err.contains("overflows"), "{err}");
    let err = fails(
        &[
            "mesh",
            "implant",
            "--preset",
            "ultra-congruent",
            "--element-size",
            "500",
            "--out-dir",
            "out",
        ],
        dir.path(),
    );
    assert!(err.contains("element_size_mm"), "{err}");
    assert!(!dir.path().join("out").join("insert.stl").exists());
}

#[test]
fn a_wrongly_wound_insert_triangle_is_turned_and_never_pulls() {
    let dir = tempfile::tempdir().unwrap();
    meshes(dir.path());
    let reference = contact(&["--units", "mm", "--pose", "si=-0.5", "--json"]);
    let good: serde_json::Value =
        serde_json::from_slice(&succeeds(&refs(&reference), dir.path()).stdout).unwrap();
    // Reverse the winding of the two triangles under the pole (swap corners 2 and 3).
    let mesh = insert_patch();
    let centre: Vec<usize> = (0..mesh.len())
        .filter(|&t| mesh.centroid(t).coords.xy().norm() < 0.4)
        .collect();
    assert!(!centre.is_empty());
    let path = dir.path().join("insert.stl");
    let mut bytes = std::fs::read(&path).unwrap();
    for &t in &centre {
        let o = 84 + 50 * t + 12;
        let (b, c): (Vec<u8>, Vec<u8>) = (
            bytes[o + 12..o + 24].to_vec(),
            bytes[o + 24..o + 36].to_vec(),
        );
        bytes[o + 12..o + 24].copy_from_slice(&c);
        bytes[o + 24..o + 36].copy_from_slice(&b);
    }
    std::fs::write(&path, &bytes).unwrap();
    let out = succeeds(&refs(&reference), dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "{} insert triangle(s) were wound against",
            centre.len()
        )),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["force_N"], good["force_N"]);
}

#[test]
fn outputs_that_are_inputs_links_or_read_only_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = "time_s,a\n".to_string()
        + &(0..200)
            .map(|i| format!("{},{}\n", i as f64 * 0.01, (i as f64 * 0.3).sin()))
            .collect::<String>();
    std::fs::write(d.join("in.csv"), &csv).unwrap();
    let filter = |out: &str| {
        vec![
            "filter",
            "in.csv",
            "-o",
            out,
            "--cutoff",
            "6",
            "--order",
            "4",
            "--zero-phase",
            "scipy",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let err = fails(&refs(&filter("in.csv")), d);
    assert!(err.contains("is the input"), "{err}");
    let roundabout = format!("../{}/in.csv", d.file_name().unwrap().to_string_lossy());
    let err = fails(&refs(&filter(&roundabout)), d);
    assert!(err.contains("is the input"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("in.csv")).unwrap(), csv);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::os::unix::fs::symlink(d.join("target.csv"), d.join("link.csv")).unwrap();
        let err = fails(&refs(&filter("link.csv")), d);
        assert!(err.contains("symbolic link"), "{err}");
        assert!(
            std::fs::symlink_metadata(d.join("link.csv"))
                .unwrap()
                .file_type()
                .is_symlink()
        );
        std::fs::write(d.join("ro.csv"), "keep").unwrap();
        std::fs::set_permissions(d.join("ro.csv"), std::fs::Permissions::from_mode(0o444)).unwrap();
        let err = fails(&refs(&filter("ro.csv")), d);
        assert!(err.contains("read-only"), "{err}");
        assert_eq!(std::fs::read_to_string(d.join("ro.csv")).unwrap(), "keep");
        if Path::new("/dev/null").exists() {
            let err = fails(&refs(&filter("/dev/null")), d);
            assert!(err.contains("not a regular file"), "{err}");
        }
        // A fresh output gets 0666 less the umask (the test process's umask, inherited),
        // not the 0600 of a temporary file: at least owner read-write plus what the umask
        // lets through. With the usual umask 022 that is 0644.
        succeeds(&refs(&filter("out.csv")), d);
        let mode = std::fs::metadata(d.join("out.csv"))
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        let probe = d.join("probe");
        std::fs::write(&probe, "").unwrap();
        let expected = std::fs::metadata(&probe).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode, expected,
            "{mode:o} vs a plain new file's {expected:o}"
        );
        // mesh implant writes its files the same way.
        succeeds(
            &[
                "mesh",
                "implant",
                "--preset",
                "cruciate-retaining",
                "--element-size",
                "2",
                "--out-dir",
                "imp",
            ],
            d,
        );
        for f in [
            "femur.stl",
            "insert.stl",
            "implant.json",
            "insert_elements.csv",
        ] {
            let m = std::fs::metadata(d.join("imp").join(f))
                .unwrap()
                .permissions()
                .mode()
                & 0o777;
            assert_eq!(m, expected, "{f}: {m:o}");
        }
        // ... and refuses a symbolic link at a mesh's path as every output (arthro-data's one
        // path check), leaving the link as it was.
        std::fs::remove_file(d.join("imp").join("femur.stl")).unwrap();
        std::os::unix::fs::symlink(d.join("elsewhere.stl"), d.join("imp").join("femur.stl"))
            .unwrap();
        let err = fails(
            &[
                "mesh",
                "implant",
                "--preset",
                "cruciate-retaining",
                "--element-size",
                "2",
                "--out-dir",
                "imp",
            ],
            d,
        );
        assert!(
            err.contains("femur.stl") && err.contains("symbolic link"),
            "{err}"
        );
        assert!(!d.join("elsewhere.stl").exists());
    }
    // The missing-folder error comes before any work and names the folder.
    let err = fails(&refs(&filter("nowhere/out.csv")), d);
    assert!(err.contains("does not exist"), "{err}");
}

#[test]
fn filter_refuses_a_non_monotonic_time_column_and_unbounded_orders() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut csv = "time_s,a\n".to_string();
    for i in 0..100 {
        let t = if i == 50 { 0.2 } else { i as f64 * 0.01 };
        csv += &format!("{t},{}\n", i as f64);
    }
    std::fs::write(d.join("in.csv"), &csv).unwrap();
    let base = [
        "filter",
        "in.csv",
        "-o",
        "out.csv",
        "--cutoff",
        "6",
        "--zero-phase",
        "scipy",
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    }
    let err = fails(&with(&base, &["--order", "4", "--fs", "100"]), d);
    assert!(
        err.contains("does not increase between data rows 50 and 51"),
        "{err}"
    );
    let good: String = "time_s,a\n".to_string()
        + &(0..100)
            .map(|i| format!("{},{}\n", i as f64 * 0.01, i))
            .collect::<String>();
    std::fs::write(d.join("in.csv"), &good).unwrap();
    for order in ["4000000000", "100000", "1000"] {
        let start = std::time::Instant::now();
        let err = fails(&with(&base, &["--order", order]), d);
        assert!(
            start.elapsed().as_secs() < 10,
            "order {order} took {:?}",
            start.elapsed()
        );
        assert!(err.contains("order"), "{err}");
        assert!(!err.contains("NaN"), "{err}");
    }
    let low = [
        "filter",
        "in.csv",
        "-o",
        "out.csv",
        "--cutoff",
        "1e-9",
        "--zero-phase",
        "scipy",
    ];
    let err = fails(&with(&low, &["--order", "4"]), d);
    assert!(!err.contains("pole at z = 1"), "{err}");
    assert!(err.contains("cut-off"), "{err}");
}

#[test]
fn scenario_files_refuse_unknown_keys_and_steep_springs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let head = "fe = { control = \"displacement\" }\naa = { control = \"displacement\" }\nie = { control = \"displacement\" }\nml = { control = \"displacement\" }\nap = { control = \"displacement\" }\n";
    let cases = [
        (
            "si = { control = \"load\" }\nbogus = 1\n",
            "unknown field `bogus`",
        ),
        ("si = { control = \"load\", stiffnes = 1 }\n", "stiffnes"),
        (
            "si = { control = \"load\", stiffness = 1 }\n",
            "does not apply",
        ),
        (
            "si = { control = \"tracked\", stiffness = 1, bound = 1, exponent = 1000 }\n",
            "spring exponent",
        ),
    ];
    std::fs::write(d.join("model.toml"), "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\nelement_size_mm = 2.0\n\n[law]\nkind = \"fregly\"\n").unwrap();
    std::fs::write(d.join("trial.csv"), "time_s,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm,force_ml_N,force_ap_N,force_si_N,moment_fe_Nm,moment_aa_Nm,moment_ie_Nm\n0,0,0,0,0,0,37,0,0,-1000,0,0,0\n").unwrap();
    for (tail, want) in cases {
        std::fs::write(d.join("s.toml"), format!("{head}{tail}")).unwrap();
        let start = std::time::Instant::now();
        let err = fails(
            &[
                "simulate",
                "--model",
                "model.toml",
                "--trial",
                "trial.csv",
                "--scenario",
                "s.toml",
                "-o",
                "o.csv",
            ],
            d,
        );
        assert!(start.elapsed().as_secs() < 10);
        assert!(err.contains(want), "{tail}: {err}");
        assert!(err.contains("s.toml"), "{err}");
    }
    // A NaN start value is refused at reading, naming the file.
    std::fs::write(d.join("nan.toml"), "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\nelement_size_mm = 2.0\n\n[law]\nkind = \"fregly\"\n\n[start]\nsi_mm = nan\n").unwrap();
    let err = fails(
        &[
            "simulate",
            "--model",
            "nan.toml",
            "--trial",
            "trial.csv",
            "--scenario",
            "dc",
            "-o",
            "o.csv",
        ],
        d,
    );
    assert!(
        err.contains("nan.toml") && err.contains("start.si_mm"),
        "{err}"
    );
}

#[test]
fn a_simulated_frame_deeper_than_the_window_is_marked_failed_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Displacement control at si = 20 mm: the femur some 17 mm inside the insert.
    std::fs::write(d.join("model.toml"), "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\nelement_size_mm = 2.0\n\n[law]\nkind = \"fregly\"\n").unwrap();
    std::fs::write(d.join("trial.csv"), "time_s,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm,force_ml_N,force_ap_N,force_si_N,moment_fe_Nm,moment_aa_Nm,moment_ie_Nm\n0,0,0,0,0,0,20,0,0,-1000,0,0,0\n").unwrap();
    let err = fails(
        &[
            "simulate",
            "--model",
            "model.toml",
            "--trial",
            "trial.csv",
            "--scenario",
            "dc",
            "-o",
            "o.csv",
        ],
        d,
    );
    assert!(err.contains("deeper than the search window"), "{err}");
    assert!(err.contains("1 of 1 frames failed"), "{err}");
}

#[test]
fn model_file_errors_name_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("trial.csv"), "time_s,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm,force_ml_N,force_ap_N,force_si_N,moment_fe_Nm,moment_aa_Nm,moment_ie_Nm\n0,0,0,0,0,0,37,0,0,-1000,0,0,0\n").unwrap();
    let head = "[implant]\nkind = \"preset\"\npreset = \"ultra-congruent\"\nelement_size_mm = 2.0\n\n[law]\nkind = \"fregly\"\n";
    let ligament = |name: &str, stiffness: &str| {
        format!(
            "\n[[ligament]]\nname = \"{name}\"\nstiffness_N = {stiffness}\ntransition_strain = 0.06\nfemoral_point_mm = [40.0, 0.0, 0.0]\ntibial_point_mm = [45.0, -5.0, -30.0]\nslack_length_mm = 45.0\n"
        )
    };
    let cases = [
        (
            format!("{head}{}{}", ligament("a", "2000"), ligament("b", "\"stiff\"")),
            "key `ligament[1].stiffness_N` (line 19, column 15)",
        ),
        (
            format!("{head}{}{}", ligament("a", "2000"), ligament("b", "-1")),
            "key `ligament[1].stiffness_N`",
        ),
        (
            head.replace("kind = \"fregly\"", "kind = \"linear\"\nmodulus_MPa = 0"),
            "key `law.modulus_MPa`",
        ),
        (
            head.replace("preset = \"ultra-congruent\"", "preset = \"ultra\""),
            "key `implant.preset`",
        ),
        (
            "[implant]\nkind = \"stl\"\nfemur = \"gone.stl\"\ninsert = \"gone.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6\n\n[law]\nkind = \"fregly\"\n".into(),
            "key `implant.femur`",
        ),
        (
            "unit = \"mm\"\ninsert_thickness_mm = -6\n".into(),
            "key `insert_thickness_mm`",
        ),
    ];
    for (text, want) in cases {
        std::fs::write(d.join("m.toml"), &text).unwrap();
        let err = fails(
            &[
                "simulate",
                "--model",
                "m.toml",
                "--trial",
                "trial.csv",
                "--scenario",
                "dc",
                "-o",
                "o.csv",
            ],
            d,
        );
        assert!(err.contains("joint model file m.toml"), "{err}");
        assert!(err.contains(want), "{want}: {err}");
    }
}
