//! `arthro contact` run as a binary on generated STL files.

use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use arthro_contact::nalgebra::{Point3, Vector3};
use arthro_geometry::primitives::{plane_patch, sphere_cap};
use arthro_geometry::{CapSize, Facing, LengthUnit, PlanePatch, SphereCap, write_stl_to};

mod common;
use common::vtp::{read_vtp, sub};

/// Writes a flat insert (z = 0, 0.5 mm elements) and a 30 mm sphere resting on the femoral
/// origin (0.25 mm elements) into `dir`, in `unit`.
fn write_meshes(dir: &Path, unit: LengthUnit) {
    let insert = plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: Vector3::z(),
            half_extents: [7.0, 7.0],
        },
        0.5,
    )
    .unwrap();
    let femur = sphere_cap(
        &SphereCap {
            centre: Point3::new(0.0, 0.0, 30.0),
            radius: 30.0,
            pole: -Vector3::z(),
            size: CapSize::PlanarRadius(7.0),
        },
        0.25,
        Facing::Outward,
    )
    .unwrap();
    arthro_data::write_atomic(&dir.join("insert.stl"), |w| write_stl_to(w, &insert, unit)).unwrap();
    arthro_data::write_atomic(&dir.join("femur.stl"), |w| write_stl_to(w, &femur, unit)).unwrap();
}

fn run(dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
        .arg("contact")
        .arg("--femur")
        .arg(dir.join("femur.stl"))
        .arg("--insert")
        .arg(dir.join("insert.stl"))
        .args(extra)
        .output()
        .unwrap()
}

fn json(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let out = run(dir, extra);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn contact_json_matches_sphere_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    let v = json(
        dir.path(),
        &[
            "--units",
            "mm",
            "--pose",
            "fe=0,aa=0,ie=0,ml=0,ap=0,si=-0.5",
            "--thickness",
            "8",
            "--json",
        ],
    );
    // Exact cap: F = (K/h) pi delta^2 (3R - delta) / 3 with K = (1 - nu) E / ((1 + nu)(1 - 2 nu)).
    let k = 0.54 * 463.0 / (1.46 * 0.08);
    let (r, h, d) = (30.0, 8.0, 0.5);
    let f_ref = k / h * PI * d * d * (3.0 * r - d) / 3.0;
    let fz = v["force_N"][2].as_f64().unwrap();
    // 0.5 mm insert elements and 0.25 mm femoral facets: centroid-rule and facet-sag errors of
    // a few 1e-4 (docs/validation.md); 3e-3 leaves room for the boundary ring.
    assert!((-fz / f_ref - 1.0).abs() < 3e-3, "Fz {fz} vs {f_ref}");
    let peak = v["peak_pressure_MPa"].as_f64().unwrap();
    assert!((peak / (k * d / h) - 1.0).abs() < 6e-3, "peak {peak}");
    // Moments in N*m: the contact is axisymmetric about z through the origin, so only the
    // meshes' asymmetry (checkerboard diagonals, staggered rings) leaves a moment; it is of the
    // order of the force error times the contact radius: below 3e-3 F a (a = 5.45 mm).
    let a = (2.0 * r * d - d * d).sqrt();
    for i in 0..3 {
        let m = v["moment_Nm"][i].as_f64().unwrap();
        assert!(m.abs() < 3e-3 * f_ref * a / 1000.0, "moment {i}: {m} N*m");
    }
    for key in [
        "cop_mm",
        "cop_medial_mm",
        "cop_lateral_mm",
        "force_medial_N",
        "force_lateral_N",
        "area_mm2",
        "area_medial_mm2",
        "area_lateral_mm2",
        "active_elements",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    let area = v["area_mm2"].as_f64().unwrap();
    // The active cells cover the exact disc pi a^2 to within a ring of one 0.5 mm cell:
    // 2 pi a 0.5 / (pi a^2) = 18 %; the centroid rule makes the error far smaller on average.
    assert!((area / (PI * a * a) - 1.0).abs() < 0.05, "area {area}");
}

#[test]
fn contact_units_in_metres_give_the_same_result() {
    let mm = tempfile::tempdir().unwrap();
    let m = tempfile::tempdir().unwrap();
    write_meshes(mm.path(), LengthUnit::Millimetre);
    write_meshes(m.path(), LengthUnit::Metre);
    let a = json(
        mm.path(),
        &["--units", "mm", "--pose", "si=-0.3,ml=0.8", "--json"],
    );
    let b = json(
        m.path(),
        &["--units", "m", "--pose", "si=-0.3,ml=0.8", "--json"],
    );
    let fa = a["force_N"][2].as_f64().unwrap();
    let fb = b["force_N"][2].as_f64().unwrap();
    // STL stores f32: metres keep ~7 significant digits of a ~10 mm coordinate, i.e. ~1e-6 mm,
    // which changes 0.3 mm depths by ~3e-6 relative.
    assert!(fa < 0.0 && (fa / fb - 1.0).abs() < 1e-4, "{fa} vs {fb}");
    assert!(a["force_lateral_N"][2].as_f64().unwrap() < a["force_medial_N"][2].as_f64().unwrap());
}

#[test]
fn contact_reports_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    // The length unit is required: nothing guesses whether an STL is in metres or millimetres.
    let out = run(dir.path(), &["--pose", "si=-0.2"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--units"));
    let out = run(dir.path(), &["--units", "mm", "--pose", "flex=3"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown pose key"));
    let out = run(dir.path(), &["--units", "mm", "--poisson", "0.5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("poisson_ratio"));
    // The large-strain law refuses an overclosed layer: 1.5 mm into a 1 mm layer.
    let out = run(
        dir.path(),
        &[
            "--units",
            "mm",
            "--law",
            "log",
            "--thickness",
            "1",
            "--pose",
            "si=-1.5",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fully compressed"));
    // The table output runs too.
    let out = run(
        dir.path(),
        &["--units", "mm", "--law", "fregly", "--pose", "si=-0.2"],
    );
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("active elements"));
}

/// Parses the CSV that `--poses` writes into (header, rows).
fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn contact_poses_evaluates_a_trajectory_like_single_poses() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    // A trial-like file: time, the six pose columns in another order, and a column to ignore.
    let depths = [0.1, 0.3, 0.5, -1.0];
    let mut poses = String::from("time_s,si_mm,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,force_si_N\n");
    for (i, d) in depths.iter().enumerate() {
        poses += &format!("{},{},0,0,0,0.4,0,123\n", 0.01 * i as f64, -d);
    }
    let poses_path = dir.path().join("poses.csv");
    std::fs::write(&poses_path, poses).unwrap();
    let out_path = dir.path().join("out.csv");
    let out = run(
        dir.path(),
        &[
            "--units",
            "mm",
            "--thickness",
            "8",
            "--poses",
            poses_path.to_str().unwrap(),
            "-o",
            out_path.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = read_csv(&std::fs::read_to_string(&out_path).unwrap());
    assert_eq!(header[0], "time_s");
    assert_eq!(rows.len(), depths.len());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // Each row equals the single-pose evaluation of the same pose (a fresh cache there, the
    // carried cache here: the cache only speeds the search up).
    for (row, d) in rows.iter().zip(depths) {
        let single = json(
            dir.path(),
            &[
                "--units",
                "mm",
                "--thickness",
                "8",
                "--pose",
                &format!("si={},ml=0.4", -d),
                "--json",
            ],
        );
        for (k, key) in ["force_x_N", "force_y_N", "force_z_N"].iter().enumerate() {
            let a = row[col(key)];
            let b = single["force_N"][k].as_f64().unwrap();
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{key}: {a} vs {b}");
        }
        assert_eq!(
            row[col("active_elements")],
            single["active_elements"].as_f64().unwrap()
        );
    }
    // Depth 0.5 mm against the sphere-on-layer closed form (as in the single-pose test).
    let k = 0.54 * 463.0 / (1.46 * 0.08);
    let (r, h, d) = (30.0, 8.0, 0.5);
    let f_ref = k / h * PI * d * d * (3.0 * r - d) / 3.0;
    assert!((-rows[2][col("force_z_N")] / f_ref - 1.0).abs() < 3e-3);
    // The last pose lifts the femur 1 mm clear: no force, no centre of pressure.
    assert_eq!(rows[3][col("force_z_N")], 0.0);
    assert!(rows[3][col("cop_x_mm")].is_nan());
}

#[test]
fn contact_poses_reports_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    let poses_path = dir.path().join("poses.csv");
    // A missing pose column is named, with the columns a poses file needs.
    std::fs::write(&poses_path, "fe_deg,aa_deg,ie_deg,ml_mm,ap_mm\n0,0,0,0,0\n").unwrap();
    let poses = poses_path.to_str().unwrap();
    let out = run(dir.path(), &["--units", "mm", "--poses", poses]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no `si_mm` column"), "{err}");
    // --pose and --poses together are refused rather than one silently winning.
    let out = run(
        dir.path(),
        &["--units", "mm", "--poses", poses, "--pose", "si=-0.2"],
    );
    assert!(!out.status.success());
    // A pose the contact model cannot evaluate names its data row: row 2 overcloses a 1 mm
    // layer under the large-strain law (1.5 mm deep).
    std::fs::write(
        &poses_path,
        "fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm\n0,0,0,0,0,-0.2\n0,0,0,0,0,-1.5\n",
    )
    .unwrap();
    let out = run(
        dir.path(),
        &[
            "--units",
            "mm",
            "--law",
            "log",
            "--thickness",
            "1",
            "--poses",
            poses,
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("data row 2"), "{err}");
    // The output may not overwrite the poses file.
    let out = run(
        dir.path(),
        &["--units", "mm", "--poses", poses, "-o", poses],
    );
    assert!(!out.status.success());
}

#[test]
fn contact_vtp_map_agrees_with_the_json_output() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    let map = dir.path().join("map.vtp");
    let pose = "fe=0,aa=0,ie=0,ml=1,ap=-0.5,si=-0.4";
    let v = json(
        dir.path(),
        &[
            "--units",
            "mm",
            "--pose",
            pose,
            "--thickness",
            "8",
            "--json",
            "--vtp",
            map.to_str().unwrap(),
        ],
    );
    let insert = read_vtp(&map);
    let p = &insert.cells["pressure_MPa"];
    let depth = &insert.cells["depth_mm"];
    // The JSON's totals from the map's cells: sum of p A n is the force on the insert, the cells
    // with pressure are the active elements, their area the contact area, the largest the peak.
    let mut force = Vector3::zeros();
    let (mut area, mut active) = (0.0, 0);
    for (t, tri) in insert.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|i| insert.points[i]);
        let n2 = sub(b, a).cross(&sub(c, a));
        if p[t] > 0.0 {
            // The insert's outward normal points to +z (toward the femur); the femur pushes down.
            force -= p[t] * n2 / 2.0;
            area += n2.norm() / 2.0;
            active += 1;
            assert!(depth[t] > 0.0, "pressure without depth at {t}");
        }
    }
    let fz = v["force_N"][2].as_f64().unwrap();
    assert!(
        (force.z - fz).abs() < 1e-9 * fz.abs(),
        "{} vs {fz}",
        force.z
    );
    assert!((area - v["area_mm2"].as_f64().unwrap()).abs() < 1e-9 * area);
    assert_eq!(active, v["active_elements"].as_u64().unwrap() as usize);
    let peak = p.iter().cloned().fold(0.0, f64::max);
    // The contact pass takes its peak in the compartment reduction, apart from the per-element
    // vector: the two agree to rounding.
    let peak_json = v["peak_pressure_MPa"].as_f64().unwrap();
    assert!(
        (peak - peak_json).abs() < 1e-12 * peak_json,
        "{peak} vs {peak_json}"
    );
    // The femur file is the sphere moved by the pose: its lowest point is the pole at
    // (ml, ap, si) = (1, -0.5, -0.4) mm in the tibial frame (zero rotations).
    let femur = read_vtp(&map.with_file_name("map_femur.vtp"));
    assert!(femur.cells.is_empty());
    let low = femur
        .points
        .iter()
        .cloned()
        .min_by(|a, b| a[2].total_cmp(&b[2]))
        .unwrap();
    assert!(
        (low[0] - 1.0).abs() < 1e-9 && (low[1] + 0.5).abs() < 1e-9,
        "{low:?}"
    );
    assert!((low[2] + 0.4).abs() < 1e-9, "{low:?}");
}

#[test]
fn contact_svg_colours_exactly_the_active_elements() {
    let dir = tempfile::tempdir().unwrap();
    write_meshes(dir.path(), LengthUnit::Millimetre);
    let svg_path = dir.path().join("map.svg");
    let v = json(
        dir.path(),
        &[
            "--units",
            "mm",
            "--pose",
            "si=-0.4",
            "--thickness",
            "8",
            "--json",
            "--svg",
            svg_path.to_str().unwrap(),
        ],
    );
    let text = std::fs::read_to_string(&svg_path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let fills: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polygon"))
        .map(|n| n.attribute("fill").unwrap())
        .collect();
    // One polygon per insert triangle (the 14 x 14 mm patch at 0.5 mm: 28 x 28 x 2), grey
    // (#E1E1E1, arthro-plot's NO_CONTACT) where the pressure is 0.
    assert_eq!(fills.len(), 28 * 28 * 2);
    let coloured = fills
        .iter()
        .filter(|f| !f.eq_ignore_ascii_case("#E1E1E1"))
        .count();
    assert_eq!(coloured, v["active_elements"].as_u64().unwrap() as usize);
    assert!(text.contains("pressure (MPa)"));
}
