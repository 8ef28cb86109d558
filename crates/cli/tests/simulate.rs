//! `arthro simulate` run as a binary on exactly the examples of `docs/simulate.md` (every
//! fenced block whose info string has `file=NAME` is written to a temporary folder as NAME).

use std::path::Path;
use std::process::{Command, Output};

use arthro_data::{ReadOptions, Trial};

mod common;

const DOC: &str = include_str!("../../../docs/simulate.md");

/// Writes the documented example files into `dir`; returns their names.
fn write_examples(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    let mut current: Option<(String, String)> = None;
    for line in DOC.lines() {
        match current.as_mut() {
            Some((name, body)) => {
                if line.starts_with("```") {
                    std::fs::write(dir.join(&*name), &*body).unwrap();
                    names.push(name.clone());
                    current = None;
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
            None => {
                if let Some(info) = line.strip_prefix("```")
                    && let Some(name) = info
                        .split_whitespace()
                        .find_map(|w| w.strip_prefix("file="))
                {
                    current = Some((name.to_string(), String::new()));
                }
            }
        }
    }
    names
}

fn arthro(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let names = write_examples(dir.path());
    assert_eq!(
        names,
        ["trial.csv", "model.toml", "model_stl.toml", "scenario.toml"]
    );
    // The STL example's surfaces, as the documentation says: written by `arthro mesh`.
    let out = arthro(
        &[
            "mesh",
            "implant",
            "--preset",
            "ultra-congruent",
            "--element-size",
            "2",
            "--out-dir",
            ".",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn read(path: &Path) -> Trial {
    Trial::read_csv_with(path, ReadOptions::allowing_nan()).unwrap()
}

#[test]
fn documented_models_and_scenarios_run_and_converge() {
    let dir = setup();
    let input = Trial::read_csv(dir.path().join("trial.csv")).unwrap();
    for model in ["model.toml", "model_stl.toml"] {
        for scenario in ["lc", "dc", "ldcs", "scenario.toml"] {
            let out = arthro(
                &[
                    "simulate",
                    "--model",
                    model,
                    "--trial",
                    "trial.csv",
                    "--scenario",
                    scenario,
                    "-o",
                    "out.csv",
                ],
                dir.path(),
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{model} {scenario}: {stderr}");
            let sim = read(&dir.path().join("out.csv"));
            assert_eq!(sim.time_s(), input.time_s());
            assert_eq!(sim.metadata.subject.as_deref(), Some("example"));
            assert!(sim.values("status").unwrap().iter().all(|s| *s == 0.0));
            let has_mcl = sim.values("ligament_MCL_N").is_some();
            assert_eq!(has_mcl, model == "model_stl.toml");
            if model == "model.toml" && scenario != "scenario.toml" {
                // Contact only, SI under load in all three presets: the contact's F_z is the
                // measured force_si_N (e3 = z) to the 1e-3 N residual tolerance.
                let (a, b) = (
                    sim.values("force_si_N").unwrap(),
                    input.values("force_si_N").unwrap(),
                );
                for (x, y) in a.iter().zip(b) {
                    assert!((x - y).abs() <= 1e-3, "{scenario}: {x} vs {y}");
                }
            }
            if scenario == "dc" {
                // Prescribed AP: the output is the input (deg/mm round trip aside).
                let (a, b) = (sim.values("ap_mm").unwrap(), input.values("ap_mm").unwrap());
                assert_eq!(a, b);
            }
        }
    }
}

#[test]
fn a_failed_frame_is_written_marked_and_fails_the_command() {
    let dir = setup();
    // Frame 3 puts the femur 80 mm anterior of the insert under displacement control.
    let text = std::fs::read_to_string(dir.path().join("trial.csv")).unwrap();
    let bad = text.replace("0.03,15,0,1.5,0,-0.6,", "0.03,15,0,1.5,0,80,");
    assert_ne!(bad, text);
    std::fs::write(dir.path().join("bad.csv"), bad).unwrap();
    let out = arthro(
        &[
            "simulate",
            "--model",
            "model.toml",
            "--trial",
            "bad.csv",
            "--scenario",
            "dc",
            "-o",
            "out.csv",
        ],
        dir.path(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("arthro: frame 3 (t = 0.03 s): no contact"),
        "{stderr}"
    );
    assert!(stderr.contains("1 of 6 frames failed"), "{stderr}");
    let sim = read(&dir.path().join("out.csv"));
    assert_eq!(
        sim.values("status").unwrap(),
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0]
    );
}

#[test]
fn a_left_knee_is_mirrored_in_and_out() {
    let dir = setup();
    // The documented trial as a left knee: the odd channels negated (docs/conventions.md).
    let right = Trial::read_csv(dir.path().join("trial.csv")).unwrap();
    let mut left = right.mirrored_x();
    left.metadata.mirrored_x = false;
    left.metadata.side = Some(arthro_data::Side::Left);
    left.write_csv_atomic(dir.path().join("left.csv")).unwrap();
    for (trial, out) in [("trial.csv", "right_out.csv"), ("left.csv", "left_out.csv")] {
        let o = arthro(
            &[
                "simulate",
                "--model",
                "model.toml",
                "--trial",
                trial,
                "--scenario",
                "lc",
                "-o",
                out,
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (r, l) = (
        read(&dir.path().join("right_out.csv")),
        read(&dir.path().join("left_out.csv")),
    );
    // Mirroring negates exactly, so the left run solves the right run's problem bit for bit.
    for (name, sign) in [
        ("cop_ml_mm", -1.0),
        ("cop_ap_mm", 1.0),
        ("ml_mm", -1.0),
        ("ie_deg", -1.0),
        ("force_si_N", 1.0),
        ("moment_aa_Nm", -1.0),
    ] {
        let (a, b) = (r.values(name).unwrap(), l.values(name).unwrap());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(*y, sign * x, "{name}");
        }
    }
    assert_eq!(l.metadata.side, Some(arthro_data::Side::Left));
    assert!(!l.metadata.mirrored_x);
}

#[test]
fn friction_from_the_flag_or_the_model_file_changes_the_shear_and_is_checked() {
    let dir = setup();
    let run = |model: &str, extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--model",
            model,
            "--trial",
            "trial.csv",
            "--scenario",
            "dc",
            "-o",
            "out.csv",
        ];
        args.extend_from_slice(extra);
        let out = arthro(&args, dir.path());
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, stderr) = run("model.toml", &[]);
    assert!(ok, "{stderr}");
    let plain = read(&dir.path().join("out.csv"));
    let (ok, stderr) = run("model.toml", &["--friction", "0.04"]);
    assert!(ok, "{stderr}");
    let with = read(&dir.path().join("out.csv"));
    assert!(with.values("status").unwrap().iter().all(|s| *s == 0.0));
    // DC prescribes AP and IE; friction adds a tangential force on the insert, so the AP shear
    // differs in some frame (not the first: it has no slip history), while SI stays under its
    // load.
    let (a, b) = (
        plain.values("force_ap_N").unwrap(),
        with.values("force_ap_N").unwrap(),
    );
    assert_eq!(a[0], b[0]);
    assert!(a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-2));
    // The model file's key gives the same run as the flag.
    let text = std::fs::read_to_string(dir.path().join("model.toml")).unwrap();
    let keyed = if text.contains("[contact]") {
        text.replace("[contact]", "[contact]\nfriction = 0.04")
    } else {
        format!("{text}\n[contact]\nfriction = 0.04\n")
    };
    std::fs::write(dir.path().join("friction.toml"), keyed).unwrap();
    let (ok, stderr) = run("friction.toml", &[]);
    assert!(ok, "{stderr}");
    assert_eq!(read(&dir.path().join("out.csv")), with);
    // Out of range: refused, naming the key or the flag.
    let (ok, stderr) = run("model.toml", &["--friction", "-0.1"]);
    assert!(!ok && stderr.contains("--friction"), "{stderr}");
    let bad = std::fs::read_to_string(dir.path().join("friction.toml"))
        .unwrap()
        .replace("friction = 0.04", "friction = 3.0");
    std::fs::write(dir.path().join("bad.toml"), bad).unwrap();
    let (ok, stderr) = run("bad.toml", &[]);
    assert!(!ok && stderr.contains("contact.friction"), "{stderr}");
}

#[test]
fn the_earlier_implant_manifest_runs_as_the_same_model_in_the_current_format() {
    // docs/joint-model.md: a manifest (top-level unit, [femur]/[insert] placements) is read
    // as the STL implant with those placements and the Fregly law; written out in the current
    // format it gives the same output bytes.
    let dir = setup();
    let d = dir.path();
    std::fs::write(
        d.join("implant.toml"),
        "unit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[insert]\nrotation_deg = [0.0, 0.0, 0.3]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("current.toml"),
        "[implant]\nkind = \"stl\"\nfemur = \"femur.stl\"\ninsert = \"insert.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[implant.femur_placement]\n\n[implant.insert_placement]\nrotation_deg = [0.0, 0.0, 0.3]\n\n[law]\nkind = \"fregly\"\n",
    )
    .unwrap();
    let mut outputs = Vec::new();
    for model in ["implant.toml", "current.toml"] {
        let out = arthro(
            &[
                "simulate",
                "--model",
                model,
                "--trial",
                "trial.csv",
                "--scenario",
                "ldcs",
                "-o",
                "out.csv",
            ],
            d,
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        outputs.push(std::fs::read(d.join("out.csv")).unwrap());
    }
    assert_eq!(outputs[0], outputs[1]);
    // The placement matters: without it the insert is not turned and the output differs.
    std::fs::write(
        d.join("unturned.toml"),
        "unit = \"mm\"\ninsert_thickness_mm = 6.0\n",
    )
    .unwrap();
    let out = arthro(
        &[
            "simulate",
            "--model",
            "unturned.toml",
            "--trial",
            "trial.csv",
            "--scenario",
            "ldcs",
            "-o",
            "out.csv",
        ],
        d,
    );
    assert!(out.status.success());
    assert_ne!(std::fs::read(d.join("out.csv")).unwrap(), outputs[0]);
}

#[test]
fn pressure_maps_are_written_per_frame_with_their_time_series() {
    let dir = setup();
    let out = arthro(
        &[
            "simulate",
            "--model",
            "model.toml",
            "--trial",
            "trial.csv",
            "--scenario",
            "lc",
            "-o",
            "out.csv",
            "--pressure-maps",
            "maps",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sim = read(&dir.path().join("out.csv"));
    let times = sim.time_s();
    let pvd = std::fs::read_to_string(dir.path().join("maps/pressure_maps.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let sets: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(
        sets.len(),
        2 * times.len(),
        "an insert and a femur per frame"
    );
    let force_si = sim.values("force_si_N").unwrap();
    for (k, pair) in sets.chunks(2).enumerate() {
        for (part, node) in pair.iter().enumerate() {
            let t: f64 = node.attribute("timestep").unwrap().parse().unwrap();
            assert_eq!(t, times[k]);
            assert_eq!(node.attribute("part"), Some(part.to_string().as_str()));
        }
        // Each frame's insert map carries the frame's contact force: the femur pushes on the
        // insert with -sum p A n (outward normals, +z toward the femur), which is the output's
        // force_si_N (contact only in this model, frictionless).
        let map = common::vtp::read_vtp(
            &dir.path()
                .join("maps")
                .join(pair[0].attribute("file").unwrap()),
        );
        let p = &map.cells["pressure_MPa"];
        let fz: f64 = map
            .triangles
            .iter()
            .enumerate()
            .map(|(t, tri)| {
                let [a, b, c] = tri.map(|i| map.points[i]);
                -p[t] * common::vtp::sub(b, a).cross(&common::vtp::sub(c, a)).z / 2.0
            })
            .sum();
        assert!(
            (fz - force_si[k]).abs() < 1e-9 * force_si[k].abs(),
            "frame {k}: {fz} vs {}",
            force_si[k]
        );
        assert!(
            dir.path()
                .join("maps")
                .join(pair[1].attribute("file").unwrap())
                .is_file()
        );
    }
}
