//! The COMAK solver, unchanged, on a total-knee contact: OpenSim-JAM's CAMS-Knee Innex model
//! with the TKA convention (femoral component 210 GPa, layered formula, so `tf_contact` is
//! rigid on a layer), the tibia made heavy (200 kg) under a gravity along the femur frame's `+z`
//! (superior in the CAMS frames), so that the inlay is pressed up into the femoral component;
//! knee flexion primary, adduction and the superior translation secondary, the other knee
//! coordinates prescribed (the ultra-congruent inlay alone, without muscles or cruciates, does
//! not hold internal rotation and the tibia's weight acts 20 mm below the bearing surface). Every
//! frame converges, the secondary reserves carry next to nothing, and the contact carries the
//! tibia's weight and the collateral ligaments' pull.

mod common;

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
use arthro_musculo::comak_settings::ComakSettings;

fn set_in(text: &str, block: &str, tag: &str, value: &str) -> String {
    let start = text
        .find(block)
        .unwrap_or_else(|| panic!("{block} in the model"));
    let open = format!("<{tag}>");
    let a = start + text[start..].find(&open).unwrap() + open.len();
    let b = a + text[a..].find(&format!("</{tag}>")).unwrap();
    format!("{}{value}{}", &text[..a], &text[b..])
}

/// A reserve (unbounded control) of optimal force `f` on `coordinate`.
fn reserve(coordinate: &str, f: f64) -> String {
    format!(
        "<CoordinateActuator name=\"{coordinate}_reserve\"><coordinate>{coordinate}</coordinate>\
         <optimal_force>{f}</optimal_force><min_control>-Inf</min_control>\
         <max_control>Inf</max_control></CoordinateActuator>"
    )
}

const SECONDARY: [&str; 2] = ["knee_add_r", "knee_sup_r"];

#[test]
fn comak_solves_a_rigid_on_layer_knee() {
    let Some(dir) = common::cams_dir() else {
        return;
    };
    let out = std::env::temp_dir().join(format!("arthro-comak-tka-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut text = std::fs::read_to_string(dir.join("cams_Mplus_right_contact.osim")).unwrap();
    for f in [
        "femur_implant_Mplus_JWI_contact.stl",
        "tibia_inlay_JWI_contact.stl",
    ] {
        let abs = dir.join(f).canonicalize().unwrap();
        text = text.replace(
            &format!("<mesh_file>{f}</mesh_file>"),
            &format!("<mesh_file>{}</mesh_file>", abs.display()),
        );
    }
    let text = set_in(
        &text,
        "<Smith2018ContactMesh name=\"femur_component\">",
        "elastic_modulus",
        "210000000000",
    );
    let text = set_in(
        &text,
        "<Smith2018ArticularContactForce name=\"tf_contact\">",
        "use_lumped_contact_model",
        "false",
    );
    let text = set_in(&text, "<Body name=\"tibia_proximal_r\">", "mass", "200");
    let text = text.replacen(
        "<Model name=\"cams_Mplus_right\">",
        "<Model name=\"cams_Mplus_right\">\n<gravity>0 0 9.80665</gravity>",
        1,
    );
    std::fs::write(out.join("tka.osim"), text).unwrap();
    // COMAK's reserves: the primary's, and the small ones arthro's COMAK needs on every
    // secondary (1 N or N m per unit control, at COMAK's cost 1000 u^2 for each).
    let reserves: String = std::iter::once(reserve("knee_flex_r", 100.0))
        .chain(SECONDARY.iter().map(|c| reserve(c, 1.0)))
        .collect();
    std::fs::write(
        out.join("reserves.xml"),
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\
             <ForceSet name=\"reserves\"><objects>{reserves}</objects></ForceSet></OpenSimDocument>"
        ),
    )
    .unwrap();
    let names = [
        "ground_femur_flex_r",
        "ground_femur_add_r",
        "ground_femur_rot_r",
        "ground_femur_lat_r",
        "ground_femur_ant_r",
        "ground_femur_sup_r",
        "knee_flex_r",
        "knee_add_r",
        "knee_rot_r",
        "knee_lat_r",
        "knee_ant_r",
        "knee_sup_r",
    ];
    let mut mot = format!(
        "Coordinates\nversion=1\nnRows=5\nnColumns={}\ninDegrees=no\nendheader\ntime\t{}\n",
        names.len() + 1,
        names.join("\t")
    );
    for k in 0..5 {
        let flex = (5.0 + 2.0 * k as f64).to_radians();
        mot.push_str(&format!(
            "{:.2}\t0\t0\t0\t0\t0\t0\t{flex}\t0\t0\t0\t0.008\t-0.02\n",
            k as f64 * 0.01
        ));
    }
    std::fs::write(out.join("tka.mot"), mot).unwrap();
    let secondary: String = SECONDARY
        .iter()
        .map(|c| {
            format!(
                "<COMAKSecondaryCoordinate name=\"{c}\"><coordinate>/jointset/knee_r/{c}</coordinate>\
                 <comak_damping>1</comak_damping><max_change>0.01</max_change></COMAKSecondaryCoordinate>"
            )
        })
        .collect();
    let prescribed: Vec<String> = names[..6]
        .iter()
        .map(|c| format!("/jointset/gnd_femur/{c}"))
        .chain(
            ["knee_rot_r", "knee_lat_r", "knee_ant_r"]
                .iter()
                .map(|c| format!("/jointset/knee_r/{c}")),
        )
        .collect();
    let settings = format!(
        r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><COMAKTool>
  <model_file>tka.osim</model_file>
  <coordinates_file>tka.mot</coordinates_file>
  <results_directory>results</results_directory>
  <force_set_file>reserves.xml</force_set_file>
  <start_time>0.01</start_time><stop_time>0.03</stop_time>
  <time_step>-1</time_step><lowpass_filter_frequency>-1</lowpass_filter_frequency>
  <prescribed_coordinates>{}</prescribed_coordinates>
  <primary_coordinates>/jointset/knee_r/knee_flex_r</primary_coordinates>
  <COMAKSecondaryCoordinateSet><objects>{secondary}</objects></COMAKSecondaryCoordinateSet>
  <settle_secondary_coordinates_at_start>true</settle_secondary_coordinates_at_start>
  <settle_threshold>1e-6</settle_threshold>
</COMAKTool></OpenSimDocument>"#,
        prescribed.join(" ")
    );
    std::fs::write(out.join("comak.xml"), settings).unwrap();

    let settings = ComakSettings::read(out.join("comak.xml")).unwrap();
    let inputs = ComakInputs::read(&settings).unwrap();
    let mut problem =
        ComakProblem::new(&inputs, &settings, ComakOptions::from_settings(&settings)).unwrap();
    let (settle, frames) = problem.run(|_, _, _| {}).unwrap();
    let settle = settle.unwrap();
    println!("settle: {settle:?}");
    assert!(settle.converged);
    let weight = 200.0 * 9.80665;
    assert_eq!(frames.len(), 3);
    for f in &frames {
        let c = &f.contacts[0];
        println!(
            "t {:.2}: converged {} in {} iterations, secondary residual {:.2e}, contact {:?} N \
             ({:.0} mm^2, peak {:.1} MPa)",
            f.time,
            f.converged,
            f.iterations,
            f.secondary_residual_max,
            c.force,
            c.area * 1e6,
            c.peak_pressure * 1e-6
        );
        assert!(f.converged, "{f:?}");
        // The secondary reserves (1 N per unit control) carry next to nothing.
        for (k, c) in SECONDARY.iter().enumerate() {
            let r = problem
                .reserve_names()
                .iter()
                .position(|n| *n == format!("{c}_reserve"));
            let u = f.reserve_controls[r.unwrap()];
            assert!(u.abs() < 1e-2 * weight, "{c}: reserve {u} N ({k})");
        }
        // The inlay (casting, tibia frame) is pushed down (-z) by the femur with the tibia's
        // weight plus the collateral ligaments' pull (stretched as the tibia settles 2 mm).
        assert!(
            c.force.z < -weight && c.force.z > -3.0 * weight,
            "{:?}",
            c.force
        );
    }
    std::fs::remove_dir_all(&out).ok();
}
